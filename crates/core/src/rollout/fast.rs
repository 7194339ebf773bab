//! Routing of recognised (model, method, controller) types to the SIMD kernels, and
//! the block driver they share.
//!
//! A chunk of robots is cut into blocks of `L` lanes (the last one padded with copies
//! of a live robot, never written out). Each block runs the time loop in tiles of
//! [`TILE`] steps: the tile's controls are transposed into structure-of-arrays form on
//! the stack, the kernel advances all lanes, and (mode A) the tile's states are
//! transposed back into the robots' rows of the output. Nothing is allocated; the
//! stack holds one tile per thread.

// Lane loops index several same-length arrays at once; that is the shape LLVM
// vectorises, which iterator chains over zipped arrays obscure.
#![allow(clippy::needless_range_loop)]

use std::any::{Any, TypeId};

use super::simd::Level;
use super::{CANCEL_CHECK_STEPS, Controller, Plan, for_each_chunk};
use crate::dynamics::CoupledDrive;
use crate::error::{Error, Result};
use crate::hand_point::{CircleReference, HandTracker};
use crate::integrate::Dynamics;
use crate::kinematics::Unicycle;

mod coupled;
mod unicycle;

/// Steps per tile of the block driver.
const TILE: usize = 32;

/// Steps between exact recomputations of carried sines and cosines (of the heading,
/// and of W3's reference phase): rounding drift is bounded by this many rotations.
pub(super) const RESYNC_STEPS: usize = 32;

/// One SIMD kernel: `L` robots advanced in lock-step.
pub(super) trait Kernel<const NX: usize, const NU: usize, const L: usize>: Sync {
    /// Per-block data: parameters and carried quantities.
    type Block;
    /// Set up a block for robots `robots` whose initial states are `x`.
    fn start(&self, robots: &[usize; L], x: &[[f64; L]; NX]) -> Self::Block;
    /// Advance all lanes by step `k` with inputs `u` (ignored in closed loop).
    fn step(&self, block: &mut Self::Block, x: &mut [[f64; L]; NX], u: &[[f64; L]; NU], k: usize);
}

/// `&[A]` as `&[B]` when `A` and `B` are the same type.
fn same_slice<A: 'static, B: 'static>(a: &[A]) -> Option<&[B]> {
    if TypeId::of::<A>() == TypeId::of::<B>() {
        // SAFETY: equal `TypeId`s mean `A` and `B` are one type, so the layout and
        // validity of the elements are unchanged; length and lifetime are kept.
        Some(unsafe { std::slice::from_raw_parts(a.as_ptr().cast::<B>(), a.len()) })
    } else {
        None
    }
}

/// The open-loop fast path for `M` (with RK4, checked by the caller), or `None`.
pub(super) fn open_loop<M, const NX: usize, const NU: usize>(
    models: &[M],
    plan: &Plan<'_>,
    output: &mut [f64],
) -> Option<Result<()>>
where
    M: Dynamics<NX, NU> + 'static,
{
    let level = Level::detect();
    if same_slice::<M, Unicycle>(models).is_some() {
        return Some(run::<_, 3, 2>(
            &unicycle::OpenLoop { dt: plan.dt },
            plan,
            output,
            level,
        ));
    }
    if let Some(models) = same_slice::<M, CoupledDrive>(models) {
        // The kernel is the lossless model; rolling resistance needs the generic path.
        if models.iter().any(CoupledDrive::has_rolling_resistance) {
            return None;
        }
        let kernel = coupled::Coupled {
            models,
            dt: plan.dt,
        };
        return Some(run::<_, 5, 2>(&kernel, plan, output, level));
    }
    None
}

/// The closed-loop fast path for `(M, C)` (with RK4, checked by the caller), or `None`.
pub(super) fn closed_loop<M, C, const NX: usize, const NU: usize>(
    models: &[M],
    controller: &C,
    plan: &Plan<'_>,
    output: &mut [f64],
) -> Option<Result<()>>
where
    M: Dynamics<NX, NU> + 'static,
    C: Controller<NX, NU> + 'static,
{
    let tracker = (controller as &dyn Any).downcast_ref::<HandTracker<CircleReference>>()?;
    same_slice::<M, Unicycle>(models)?;
    let kernel = unicycle::Tracking::new(tracker, plan.dt);
    Some(run::<_, 3, 2>(&kernel, plan, output, Level::detect()))
}

/// Run `kernel` over the whole batch at `level`, in parallel over chunks.
pub(super) fn run<K, const NX: usize, const NU: usize>(
    kernel: &K,
    plan: &Plan<'_>,
    output: &mut [f64],
    level: Level,
) -> Result<()>
where
    K: Kernel<NX, NU, 8> + Kernel<NX, NU, 4>,
{
    for_each_chunk(plan, NX, output, |first, chunk| match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Level::detect` returned Avx512 only after run-time detection of
        // AVX-512F and AVX-512DQ on this CPU (and Avx2 only after AVX2 and FMA).
        Level::Avx512 => unsafe { chunk_avx512::<K, NX, NU>(kernel, plan, first, chunk) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Level::Avx2 => unsafe { chunk_avx2::<K, NX, NU>(kernel, plan, first, chunk) },
        _ => drive::<K, NX, NU, 4>(kernel, plan, first, chunk),
    })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx2,fma")]
fn chunk_avx512<K, const NX: usize, const NU: usize>(
    kernel: &K,
    plan: &Plan<'_>,
    first: usize,
    chunk: &mut [f64],
) -> Result<()>
where
    K: Kernel<NX, NU, 8>,
{
    drive::<K, NX, NU, 8>(kernel, plan, first, chunk)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn chunk_avx2<K, const NX: usize, const NU: usize>(
    kernel: &K,
    plan: &Plan<'_>,
    first: usize,
    chunk: &mut [f64],
) -> Result<()>
where
    K: Kernel<NX, NU, 8>,
{
    drive::<K, NX, NU, 8>(kernel, plan, first, chunk)
}

/// The block driver: robots `first ..` whose output rows are `chunk`.
#[inline(always)]
fn drive<K, const NX: usize, const NU: usize, const L: usize>(
    kernel: &K,
    plan: &Plan<'_>,
    first: usize,
    chunk: &mut [f64],
) -> Result<()>
where
    K: Kernel<NX, NU, L>,
{
    let stride = plan.out_stride(NX);
    let count = chunk.len() / stride;
    let open_loop = !plan.controls.is_empty();
    let step_stride = if plan.controls_shared_steps { 0 } else { NU };
    let mut u_tile = [[[0.0; L]; NU]; TILE];
    let mut x_tile = [[[0.0; L]; NX]; TILE];
    for block_start in (0..count).step_by(L) {
        let live = L.min(count - block_start);
        let mut robots = [0; L];
        let mut x = [[0.0; L]; NX];
        for l in 0..L {
            robots[l] = first + block_start + l.min(live - 1);
            let x0 = plan.initial_of(robots[l], NX);
            for j in 0..NX {
                x[j][l] = x0[j];
            }
        }
        if plan.trajectory {
            for l in 0..live {
                let row = &mut chunk[(block_start + l) * stride..][..NX];
                for j in 0..NX {
                    row[j] = x[j][l];
                }
            }
        }
        let mut block = kernel.start(&robots, &x);
        let mut failed = [usize::MAX; L];
        let mut any_failed = false;
        for k0 in (0..plan.steps).step_by(TILE) {
            if k0.is_multiple_of(CANCEL_CHECK_STEPS) && k0 > 0 && plan.cancelled() {
                return Err(Error::Interrupted);
            }
            let tile = TILE.min(plan.steps - k0);
            if open_loop {
                let src: [&[f64]; L] = std::array::from_fn(|l| {
                    let at = plan.control_offset(robots[l], k0, NU);
                    &plan.controls[at..at + (tile - 1) * step_stride + NU]
                });
                // Step-major, so that each step's vectors are assembled long before
                // the kernel loads them (no store-forwarding stall on the last lanes).
                for (kk, u) in u_tile[..tile].iter_mut().enumerate() {
                    for l in 0..L {
                        for j in 0..NU {
                            u[j][l] = src[l][kk * step_stride + j];
                        }
                    }
                }
            }
            for kk in 0..tile {
                kernel.step(&mut block, &mut x, &u_tile[kk], k0 + kk);
                if plan.trajectory {
                    x_tile[kk] = x;
                }
                if plan.finite_check {
                    let mut bad = false;
                    for l in 0..L {
                        let mut lane_bad = false;
                        for xj in &x {
                            lane_bad |= !xj[l].is_finite();
                        }
                        bad |= lane_bad && failed[l] == usize::MAX;
                    }
                    if bad {
                        for l in 0..live {
                            if failed[l] == usize::MAX && x.iter().any(|xj| !xj[l].is_finite()) {
                                failed[l] = k0 + kk;
                                any_failed = true;
                            }
                        }
                    }
                }
            }
            if plan.trajectory {
                for l in 0..live {
                    let base = (block_start + l) * stride + (k0 + 1) * NX;
                    let rows = &mut chunk[base..base + tile * NX];
                    for (kk, row) in rows.chunks_exact_mut(NX).enumerate() {
                        for j in 0..NX {
                            row[j] = x_tile[kk][j][l];
                        }
                    }
                }
            }
        }
        if any_failed {
            // The lowest lane is the lowest robot; the driver keeps stepping after a
            // lane fails so that a lower lane failing later is still found first.
            if let Some(l) = (0..live).find(|&l| failed[l] != usize::MAX) {
                return Err(Error::NonFiniteState {
                    robot: first + block_start + l,
                    step: failed[l],
                });
            }
        }
        if !plan.trajectory {
            let row = &mut chunk[block_start * stride..];
            for l in 0..live {
                for j in 0..NX {
                    row[l * NX + j] = x[j][l];
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rollout::{Batch, Controls, InitialStates, Output, validate};

    /// The kernels use no fused multiply-add, so every instruction set computes the
    /// same bits (here W1-like inputs with a remainder block).
    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let (n, t) = (13, 70);
        let x0: Vec<f64> = (0..5 * n).map(|i| 0.01 * i as f64).collect();
        let u: Vec<f64> = (0..2 * n * t)
            .map(|i| 3.0 + (0.37 * i as f64).sin())
            .collect();
        let batch = Batch::new(n, t, 0.01, Output::Trajectory).unwrap();
        let drive = CoupledDrive::new(
            crate::dynamics::Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap(),
            crate::dynamics::WheelDrive::new(2e-5, 0.3, 0.02).unwrap(),
            crate::dynamics::WheelDrive::new(3e-5, 0.25, 0.03).unwrap(),
        );
        let models = [drive];
        let tracker = HandTracker::new(
            crate::hand_point::HandPoint::new(0.1).unwrap(),
            nalgebra::Vector2::new(2.0, 1.5),
            CircleReference::new(nalgebra::Vector2::zeros(), 1.0, 0.5, n).unwrap(),
        )
        .unwrap();
        let mut results = Vec::new();
        for level in Level::available() {
            let mut one = Vec::new();
            for nx in [3, 5] {
                let plan = validate(
                    &batch,
                    nx,
                    2,
                    1,
                    InitialStates::new(&x0[..nx * n], n),
                    Some(Controls::new(&u, n, t)),
                    batch.output_len(nx).unwrap(),
                )
                .unwrap();
                let mut out = batch.zeroed_output(nx).unwrap();
                if nx == 3 {
                    run(&unicycle::OpenLoop { dt: 0.01 }, &plan, &mut out, level).unwrap();
                } else {
                    let kernel = coupled::Coupled {
                        models: &models,
                        dt: 0.01,
                    };
                    run(&kernel, &plan, &mut out, level).unwrap();
                }
                one.push(out);
            }
            let plan = validate(
                &batch,
                3,
                2,
                1,
                InitialStates::new(&x0[..3 * n], n),
                None,
                batch.output_len(3).unwrap(),
            )
            .unwrap();
            let mut out = batch.zeroed_output(3).unwrap();
            run(
                &unicycle::Tracking::new(&tracker, 0.01),
                &plan,
                &mut out,
                level,
            )
            .unwrap();
            one.push(out);
            results.push((level, one));
        }
        for (level, r) in &results[1..] {
            assert!(
                r == &results[0].1,
                "{level:?} differs from {:?}",
                results[0].0
            );
        }
    }
}
