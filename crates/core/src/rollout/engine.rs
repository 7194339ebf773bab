//! The block driver: every model, method and controller, in lanes.
//!
//! A chunk of robots is cut into blocks of `R::LANES` lanes (the last one padded with
//! copies of a live robot, never written out). Each block gathers its robots'
//! parameters into lanes once ([`Dynamics::params`], [`FixedStep::coefficients`],
//! [`Controller::params`]) and runs the time loop in tiles of [`TILE`] steps: the
//! tile's controls are read (and checked admissible, [`Dynamics::check_input`]) into
//! structure-of-arrays form on the stack, the method advances all lanes, and (mode A)
//! the tile's states are written back into the robots' rows of the output (both
//! moves by register transposes on the AVX2 and AVX-512 levels, `transpose.rs`).
//! Nothing is allocated; the stack holds one tile per thread.
//!
//! The driver is generic over the number type: with [`Lanes<L>`](crate::lanes::Lanes)
//! (and on the AVX-512 level its register form, `lanes::avx512::Zmm`) it is the SIMD
//! path, compiled once per instruction set ([`Level`]) and chosen at run time; with
//! `f64` (one lane) it is the scalar reference path.

// Lane and step loops index several same-length arrays at once (states, tiles,
// per-lane failures); iterator chains over zipped arrays obscure that.
#![allow(clippy::needless_range_loop)]

use std::marker::PhantomData;

use super::dispatch::Level;
use super::team::{MAX_CHUNKS, SharedMut, Team};
use super::transpose;

use super::{CANCEL_CHECK_STEPS, Plan, ROBOTS_PER_TASK, earliest, for_each_chunk};
use crate::error::{Error, Result};
use crate::integrate::{Controller, Dynamics, FixedStep, Input, heading_of};
use crate::lanes::{Gather, Lanes, MAX_LANES, Real, SinCos};

/// Steps per tile of the block driver; also the granularity of the finite check.
pub(super) const TILE: usize = 32;

/// How far ahead of a tile's first control value each lane's controls are
/// prefetched when blocks are stepped side by side ([`drive_side_by_side`]), in
/// values: 512 bytes, two tiles of one input, one of two. Chosen by measurement
/// among 32, 64, 96, 128 and 256 (a one-state exact step, one thread: 64 fastest).
/// A streamed open-loop trajectory issues them while it writes the tile's rows
/// ([`transpose::Fetch`]), not where it reads the tile's controls.
pub(super) const PREFETCH_AHEAD: usize = 64;

/// Controls of fewer bytes than this (8 MiB) are not prefetched: a quarter of
/// this host's L3, they are in cache or soon there, and the prefetches only
/// took issue slots and load ports. A one-state exact step (Rust, 2 threads, one
/// process, prefetching on / off, M robot-steps/s, trajectories and final
/// states): 1024 robots × 10 steps 401 / 478 and 661 / 853, 4096 × 20 904 / 985
/// and 1774 / 2162, 1024 × 50 1253 / 1454 and 1537 / 2325, 8192 × 100 1882 /
/// 2276 and 3879 / 5192, 64 × 1000 1242 / 1680 and 1645 / 1975; 1024 × 1000 (8 MB)
/// 2229 / 2225 and 3687 / 4357. From 13 MB on prefetching won: 2048 × 1000
/// 2015 / 1375 and 3857 / 3668, 4096 × 1000 2277 / 1451 and 3866 / 2385,
/// 10⁵ × 40 1208 / 953 and 2586 / 1667 (16384 × 100, 13 MB: 1730 / 1523 and
/// 3320 / 4083).
pub(super) const PREFETCH_FROM_BYTES: usize = 8 << 20;

/// Rollouts of at most this many steps prefetch the controls of the next group of
/// blocks instead of those further along the rows ([`drive_side_by_side`]): a row
/// that short has nothing [`PREFETCH_AHEAD`] values on, so every group began with
/// its controls out of cache. A one-state exact step's final states (Rust, 2
/// threads, M robot-steps/s, two alternated rounds): 10⁵ robots × 40 steps
/// 825–1031 → 1077–1277, 4·10⁴ × 100 steps 1165–1380 → 1673–1938.
pub(super) const SHORT_ROWS_STEPS: usize = 4 * TILE;

/// Steps between exact recomputations of a carried heading's sine and cosine:
/// rounding drift is bounded by this many small rotations.
pub(super) const RESYNC_STEPS: usize = 32;

/// Where a block's inputs come from.
pub(super) enum Inputs<'c, C> {
    /// The plan's open-loop controls.
    Open,
    /// A state-feedback law evaluated at the start of every step.
    Closed(&'c C),
}

/// A controller that is never called: the type of [`Inputs::Open`].
pub(super) struct NoController;

impl<const NX: usize, const NU: usize> Controller<NX, NU> for NoController {
    type Params<'a, R: Real> = ();
    fn params<R: Real>(&self, _: &[usize]) {}
    fn eval<R: Real>(&self, _: &(), _: f64, _: &[R; NX], _: &SinCos<R>) -> [R; NU] {
        [R::splat(f64::NAN); NU]
    }
}

/// One rollout's work: models, method (a type), input source and plan.
pub(super) struct Job<'j, M, S, C> {
    pub models: &'j [M],
    pub inputs: Inputs<'j, C>,
    pub plan: &'j Plan<'j>,
    pub method: PhantomData<S>,
}

/// Run `job` over the whole batch on the SIMD path, in parallel over chunks, with the
/// block loop compiled for `level`, in blocks of 8 lanes of [`Eight`]'s types: one
/// AVX-512 register per quantity, two AVX registers, or four SSE2 registers. 16 lanes
/// measured slower on AVX-512, spilling registers. Lane types and widths give the
/// same bits (tested), so the choice is free.
pub(super) fn run_lanes<M, S, C, const NX: usize, const NU: usize>(
    job: &Job<'_, M, S, C>,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
    level: Level,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
{
    run_chunks::<M, S, C, Eight, NX, NU>(job, output, controls, level)
}

/// The lane types of the block loops compiled for each instruction set.
trait LaneTypes {
    /// On the AVX-512 level.
    type Avx512: Real;
    /// On the AVX2 level.
    type Avx2: Real;
    /// On the baseline (the build target's own level).
    type Baseline: Real;
}

/// The SIMD path's 8 lanes: in one AVX-512 register, in two AVX registers, or as
/// [`Lanes<8>`] (SSE2), whose loops LLVM vectorises. The register types'
/// arithmetic, comparisons and selects are one instruction each whatever LLVM's
/// vectoriser makes of a model's body (it split the UAV emulator's table search
/// into 2- and 4-lane pieces); all three give the same bits (tested on every model).
struct Eight;

impl LaneTypes for Eight {
    #[cfg(avx512_kernel)]
    type Avx512 = crate::lanes::avx512::Zmm;
    #[cfg(not(avx512_kernel))]
    type Avx512 = Lanes<8>;
    #[cfg(avx2_kernel)]
    type Avx2 = crate::lanes::avx2::Ymm;
    #[cfg(not(avx2_kernel))]
    type Avx2 = Lanes<8>;
    #[cfg(all(target_arch = "x86_64", target_has_avx512))]
    type Baseline = crate::lanes::avx512::Zmm;
    #[cfg(all(target_arch = "x86_64", target_has_avx2, not(target_has_avx512)))]
    type Baseline = crate::lanes::avx2::Ymm;
    #[cfg(not(all(target_arch = "x86_64", target_has_avx2)))]
    type Baseline = Lanes<8>;
}

/// `R` on every level (the tests that compare widths and instruction sets).
#[cfg(test)]
struct Uniform<R>(PhantomData<R>);

#[cfg(test)]
impl<R: Real> LaneTypes for Uniform<R> {
    type Avx512 = R;
    type Avx2 = R;
    type Baseline = R;
}

/// Run `job` on the scalar path (one robot per block, `f64`), in parallel over chunks.
pub(super) fn run_scalar<M, S, C, const NX: usize, const NU: usize>(
    job: &Job<'_, M, S, C>,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
{
    for_each_chunk(job.plan, NX, NU, output, controls, |first, chunk, rec| {
        drive::<M, S, C, f64, NX, NU, false>(job, first, chunk, rec, None)
    })
}

/// Run `job` in blocks of `R::LANES` robots with the block loop compiled for `level`
/// (the tests that compare widths and instruction sets).
#[cfg(test)]
pub(super) fn run_with<M, S, C, R, const NX: usize, const NU: usize>(
    job: &Job<'_, M, S, C>,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
    level: Level,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
    R: Real,
{
    run_chunks::<M, S, C, Uniform<R>, NX, NU>(job, output, controls, level)
}

/// Run `job` in blocks of robots with the block loop compiled for `level`, in lanes
/// of `T`'s type for that level.
fn run_chunks<M, S, C, T, const NX: usize, const NU: usize>(
    job: &Job<'_, M, S, C>,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
    level: Level,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
    T: LaneTypes,
{
    for_each_chunk(job.plan, NX, NU, output, controls, |first, chunk, rec| {
        on_level(
            level,
            Chunk::<M, S, C, T, NX, NU> {
                job,
                first,
                chunk,
                rec,
                level,
                lanes: PhantomData,
            },
        )
    })
}

/// Work compiled into the block loop of every instruction set ([`on_level`]): a
/// chunk of an ordinary rollout ([`Chunk`]) or a segment of resident blocks
/// ([`Segment`]). `run` is `#[inline(always)]` in every implementation, so its body
/// is compiled with the caller's target features.
pub(crate) trait Kernel: Sized {
    /// The work, on the baseline level.
    fn run(self) -> Result<()>;
    /// `run` on the AVX-512 level, which may use another lane type.
    #[cfg_attr(not(avx512_kernel), allow(dead_code))]
    #[inline(always)]
    fn run_avx512(self) -> Result<()> {
        self.run()
    }
    /// `run` on the AVX2 level, which may use another lane type.
    #[cfg_attr(not(avx2_kernel), allow(dead_code))]
    #[inline(always)]
    fn run_avx2(self) -> Result<()> {
        self.run()
    }
}

/// Run `kernel` compiled for `level`.
///
/// A level whose features the build target already has (`-C target-cpu=native` on
/// an AVX2 machine, say) is not compiled a second time: the baseline kernel is that
/// level's code. With `--cfg diffdrive_no_avx512` the AVX-512 kernel is not compiled
/// at all and [`Level`] never detects it (a third less code to build).
#[inline(always)]
fn on_level<K: Kernel>(level: Level, kernel: K) -> Result<()> {
    #[cfg(avx512_kernel)]
    if level.is_avx512() {
        // SAFETY: a `Level` is only made by run-time detection, and `is_avx512`
        // holds only after `Level::best` found every feature `on_avx512` is
        // compiled with (AVX512F, AVX512DQ, AVX2, FMA; the test
        // `target_features_match_the_detected_ones` keeps the lists equal).
        return unsafe { on_avx512(kernel) };
    }
    #[cfg(avx2_kernel)]
    if level.is_avx2() {
        // SAFETY: as above, for AVX2 and FMA.
        return unsafe { on_avx2(kernel) };
    }
    let _ = level;
    on_baseline(kernel)
}

/// The kernel at the baseline instruction set. Not inlined, like the two others: an
/// inlined baseline kernel would be compiled again into every caller of
/// [`on_level`] (measured: the policy loop's three call sites tripled it, a sixth
/// of the extension's build time).
#[inline(never)]
fn on_baseline<K: Kernel>(kernel: K) -> Result<()> {
    kernel.run()
}

#[cfg(avx512_kernel)]
#[target_feature(enable = "avx512f,avx512dq,avx2,fma")]
fn on_avx512<K: Kernel>(kernel: K) -> Result<()> {
    kernel.run_avx512()
}

#[cfg(avx2_kernel)]
#[target_feature(enable = "avx2,fma")]
fn on_avx2<K: Kernel>(kernel: K) -> Result<()> {
    kernel.run_avx2()
}

/// Whether the baseline kernel steps blocks side by side ([`drive`]): when the
/// build target has AVX-512 (`-C target-cpu=native` on such a CPU), that kernel
/// is the AVX-512 level's code and no other is compiled.
const BASELINE_SIDE_BY_SIDE: bool = cfg!(all(target_arch = "x86_64", target_has_avx512));

/// The robots `first ..` of a rollout whose output rows are `chunk` ([`drive`]), in
/// lanes of `T`'s type for the level.
struct Chunk<'a, 'j, M, S, C, T, const NX: usize, const NU: usize> {
    job: &'a Job<'j, M, S, C>,
    first: usize,
    chunk: &'a mut [f64],
    rec: Option<&'a mut [f64]>,
    level: Level,
    lanes: PhantomData<T>,
}

impl<M, S, C, T, const NX: usize, const NU: usize> Chunk<'_, '_, M, S, C, T, NX, NU>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
{
    /// [`drive`] in lanes of `R`; `SIDE`: blocks may be stepped side by side.
    #[inline(always)]
    fn drive<R: Real, const SIDE: bool>(self) -> Result<()> {
        drive::<M, S, C, R, NX, NU, SIDE>(
            self.job,
            self.first,
            self.chunk,
            self.rec,
            Some(self.level),
        )
    }
}

impl<M, S, C, T, const NX: usize, const NU: usize> Kernel for Chunk<'_, '_, M, S, C, T, NX, NU>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
    T: LaneTypes,
{
    #[inline(always)]
    fn run(self) -> Result<()> {
        self.drive::<T::Baseline, BASELINE_SIDE_BY_SIDE>()
    }
    #[inline(always)]
    fn run_avx512(self) -> Result<()> {
        self.drive::<T::Avx512, true>()
    }
    #[inline(always)]
    fn run_avx2(self) -> Result<()> {
        self.drive::<T::Avx2, false>()
    }
}

/// The first step at which a lane's state left the admissible range, with the
/// offending component and its value.
#[derive(Clone, Copy)]
struct Failure {
    step: usize,
    component: usize,
    value: f64,
}

/// Whether `v` is NaN, infinite or beyond `limit` in magnitude.
// The negated comparison is the point: it is true for NaN as well.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline(always)]
fn out_of_range(v: f64, limit: f64) -> bool {
    !(v.abs() <= limit)
}

/// Whether every lane of `x` is within range, in one branch-free pass (padded lanes
/// included: they repeat a live lane's arithmetic, so they are in range with it).
#[inline(always)]
fn all_in_range<R: Real, const NX: usize>(x: &[R; NX], limit: f64) -> bool {
    let mut ok = true;
    for j in 0..NX {
        for l in 0..R::LANES {
            ok &= x[j].lane(l).abs() <= limit;
        }
    }
    ok
}

/// Row `l` of `rows` (`(live, N)` row-major, `1 ≤ live ≤ R::LANES`) into lane `l`
/// of `x`, the lanes past `live` repeating the last row: the inverse of
/// [`transpose::lanes_to_rows`] with stride `N`, unrolled for a full block.
#[inline(always)]
fn rows_to_lanes<R: Real, const N: usize>(rows: &[f64], x: &mut [R; N]) {
    if N == 0 {
        return;
    }
    let (rows, _) = rows.as_chunks::<N>();
    let live = rows.len();
    if live == R::LANES {
        for l in 0..R::LANES {
            for j in 0..N {
                x[j].set_lane(l, rows[l][j]);
            }
        }
    } else {
        for l in 0..R::LANES {
            let row = &rows[l.min(live - 1)];
            for j in 0..N {
                x[j].set_lane(l, row[j]);
            }
        }
    }
}

/// The first component of lane `l` of `x` that is out of range.
#[inline(always)]
fn bad_component<R: Real, const NX: usize>(x: &[R; NX], l: usize, limit: f64) -> Option<usize> {
    (0..NX).find(|&j| out_of_range(x[j].lane(l), limit))
}

/// Recompute a carried heading's `(sin, cos)` from the state at every
/// [`RESYNC_STEPS`]-th step `k` (counted from the rollout's start), bounding the
/// drift of the small rotations that carry it.
#[inline(always)]
fn resync<M, R, const NX: usize, const NU: usize>(k: usize, x: &[R; NX], heading: &mut SinCos<R>)
where
    M: Dynamics<NX, NU>,
    R: Real,
{
    if let Some(i) = M::HEADING
        && k.is_multiple_of(RESYNC_STEPS)
        && k > 0
    {
        *heading = SinCos::of(x[i]);
    }
}

/// One step of every lane: the input (held, or from the controller at the start of
/// every control period, else the one it gave last, in `held`), then the method.
/// `held` ends as the input applied over the step.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn step<'p, M, S, C, R, const NX: usize, const NU: usize>(
    job: &Job<'_, M, S, C>,
    params: &M::Params<'p, R>,
    coefficients: &S::Coefficients<R>,
    control: Option<&C::Params<'p, R>>,
    k: usize,
    x: &mut [R; NX],
    heading: &mut SinCos<R>,
    held: &mut [R; NU],
) where
    M: Dynamics<NX, NU> + 'p,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU> + 'p,
    R: Real,
{
    // The resync comes before the controller, which reads the carried heading.
    resync::<M, R, NX, NU>(k, x, heading);
    let dt = job.plan.dt;
    if let (Inputs::Closed(c), Some(cp)) = (&job.inputs, control)
        && k.is_multiple_of(job.plan.control_period)
    {
        let law_heading = if C::HEADING == M::HEADING {
            *heading
        } else {
            match C::HEADING {
                Some(i) => SinCos::of(x[i]),
                None => SinCos::none(),
            }
        };
        *held = c.eval(cp, k as f64 * dt, x, &law_heading);
    }
    S::advance(params, coefficients, x, heading, held, dt);
}

/// Step `k` of every lane under the input `held`: the carried heading resynced,
/// then the method. The whole step of an open loop; [`step`] does the same with its
/// controller in between (after the resync: the law reads the resynced heading).
#[inline(always)]
fn advance<'p, M, S, R, const NX: usize, const NU: usize>(
    params: &M::Params<'p, R>,
    coefficients: &S::Coefficients<R>,
    k: usize,
    x: &mut [R; NX],
    heading: &mut SinCos<R>,
    held: &[R; NU],
    dt: f64,
) where
    M: Dynamics<NX, NU> + 'p,
    S: FixedStep<M, NX, NU>,
    R: Real,
{
    resync::<M, R, NX, NU>(k, x, heading);
    S::advance(params, coefficients, x, heading, held, dt);
}

/// Read the controls of steps `k0 .. k0 + tile` of every lane into `u_tile`, each row
/// checked admissible for its lane's model; with `ahead`, first prefetch each lane's
/// controls that many values further on ([`PREFETCH_AHEAD`]). `starts[l]`: where
/// lane `l`'s controls begin (its step 0).
///
/// The rows of all lanes are read into the tile by
/// [`Values::lanes_of_rows`](super::Values) (register transposes of whole blocks on
/// the AVX2 and AVX-512 levels), with no admissibility check in between: filling the
/// tile a lane at a time (each value to another entry, a check per row) bound a
/// one-state model's exact step. The checks then read the tile, lane by lane; for a
/// model that checks nothing (the default [`Dynamics::check_input`]) that pass
/// compiles to nothing.
#[inline(always)]
fn load_controls<M, R, const NX: usize, const NU: usize>(
    plan: &Plan<'_>,
    (models, robots): (&[M], &[usize; MAX_LANES]),
    starts: &[usize; MAX_LANES],
    (k0, tile, ahead): (usize, usize, Option<usize>),
    u_tile: &mut [[R; NU]; TILE],
    level: Option<Level>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    R: Real,
{
    let rows = if plan.controls_shared_steps { 1 } else { tile };
    // `plan.control_offset(robot, k0, NU)` of each lane: its start plus the step's
    // offset (robot 0's, whose row starts at 0), not recomputed in every tile.
    let step = plan.control_offset(0, k0, NU);
    let at: [usize; MAX_LANES] = std::array::from_fn(|l| starts[l] + step);
    if let Some(ahead) = ahead
        && !plan.controls_shared_steps
    {
        plan.controls.prefetch(&at, R::LANES, ahead, rows * NU);
    }
    plan.controls.lanes_of_rows(level, &at, rows, u_tile);
    let shared = models.len() == 1;
    for l in 0..R::LANES {
        let model = &models[if shared { 0 } else { robots[l] }];
        for kk in 0..rows {
            let row: [f64; NU] = std::array::from_fn(|j| u_tile[kk][j].lane(l));
            if let Err(e) = model.check_input(&Input::<NU>::from(row)) {
                return Err(super::inadmissible(plan, robots[l], k0 + kk, e));
            }
        }
    }
    if rows == 1 {
        // Inputs held for every step: the tile's first row, whole lanes at a time.
        let first = u_tile[0];
        for u in &mut u_tile[1..tile] {
            *u = first;
        }
    }
    Ok(())
}

/// The robots of a block whose first robot is `start`, `live` of its `lanes` lanes
/// live: lane `l` holds robot `start + l`; padded lanes repeat the last live robot
/// (computed, never written out).
#[inline(always)]
fn block_robots(start: usize, live: usize, lanes: usize) -> [usize; MAX_LANES] {
    let mut list = [0usize; MAX_LANES];
    for (l, robot) in list[..lanes].iter_mut().enumerate() {
        *robot = start + l.min(live - 1);
    }
    list
}

/// The initial states of `robots` (one per lane), in lanes.
#[inline(always)]
fn initial_lanes<R: Real, const NX: usize>(plan: &Plan<'_>, robots: &[usize]) -> [R; NX] {
    let mut x = [R::splat(0.0); NX];
    for (l, &robot) in robots.iter().enumerate() {
        let mut x0 = [[0.0; NX]];
        plan.initial
            .copy_rows(plan.initial_offset(robot, NX), &mut x0);
        for j in 0..NX {
            x[j].set_lane(l, x0[0][j]);
        }
    }
    x
}

/// The block driver over robots `first ..` whose output rows are `chunk`, compiled
/// for `level` (`None` on the scalar path).
///
/// With `SIDE` (the AVX-512 level, compiled as its own kernel or as the baseline
/// of a build whose target has AVX-512), an open loop of a model with one state steps
/// four blocks side by side, of two states two ([`drive_side_by_side`]): four
/// blocks' states in flight, every other rollout one block at a time. Such a
/// model's step is a short chain of dependent operations (one state's exact step is
/// a multiply and an add), and one block at a time waits on that chain and on its
/// controls: the CPU's reorder window holds little more than one tile, so a tile's
/// loads start only as the last tile's chain ends. Independent blocks in one loop,
/// and controls prefetched [`PREFETCH_AHEAD`] values ahead, fill both waits.
///
/// Measured through Python (4096 robots, 1000 steps, 2 threads, the same process
/// alternating; M robot-steps/s, final states / trajectories):
///
/// | model, method | one block | two blocks | four blocks |
/// |---|---|---|---|
/// | DC motor, RK4 | 711 / 608 | 1148 / 961 | 1559 / 1221 |
/// | DC motor, exact | 2013 / 1592 | 2437 / 1743 | 2607 / 1668 |
/// | first-order motor, RK4 | 729 / 661 | 1068 / 1081 | 1355 / 1295 |
/// | master-slave, RK4 | 659 / 537 | 1121 / 849 | 1291 / 854 |
/// | master-slave, exact | 1519 / 1172 | 1814 / 1221 | 1711 / 1009 |
///
/// With three states or more the step has independent work of its own, and two
/// blocks only spilled registers: the RK4 unicycle 0.93×, its Euler step 0.75×,
/// the coupled drive 0.9×. Closed loops stay at one block (two: the hand tracker
/// 0.88×). The AVX2 (16 registers, two per value) and portable levels stay at one
/// block too: two made the one-state exact step 0.97× and 0.86×, four 0.76× and
/// 0.66×, though RK4 gained (AVX2 1.26×). The rule asks nothing of the model, so a
/// user's one- or two-state model gets it as the library's do; the bits are the
/// same as one block at a time (each block's operations are unchanged), which
/// every_model's digests check across levels.
#[inline(always)]
fn drive<M, S, C, R, const NX: usize, const NU: usize, const SIDE: bool>(
    job: &Job<'_, M, S, C>,
    first: usize,
    chunk: &mut [f64],
    rec: Option<&mut [f64]>,
    level: Option<Level>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
    R: Real,
{
    if R::LANES > 1 && chunk.len() == job.plan.out_stride(NX) {
        // One robot (a batch of one, or a batch's last alone in its chunk): a block
        // of one lane does the same operations on the same values as a lane of
        // eight, so it gives the same bits, without computing and moving seven
        // copies of the robot. One robot, Rust, one process, one lane against
        // eight (M robot-steps/s, trajectory): 10⁵ steps of the exact motor 135 →
        // 360, of the master-slave exact step 117 → 224, of W1 (RK4 unicycle) 31 →
        // 69, of the coupled drive 20 → 27; 10 steps of W1 17 → 37. Compiled at
        // the baseline level only (once, not per instruction set), the
        // master-slave step's loop came out at half the speed.
        return drive_side_by_side::<M, S, C, Lanes<1>, NX, NU, 1>(job, first, chunk, rec, level);
    }
    if SIDE && matches!(job.inputs, Inputs::Open) {
        // A chunk of fewer blocks than a group steps fewer side by side rather than
        // repeats of its last block, whose reads and steps bought nothing (a
        // one-state exact step's trajectory, 2 threads, in one process: 8 robots
        // × 10⁵ steps 710 → 942 M robot-steps/s, 16 robots 961 → 1432, 20 robots
        // 986 → 1236). Three blocks stay in a group of four: two groups, of two
        // and one, took longer.
        let blocks = (chunk.len() / job.plan.out_stride(NX)).div_ceil(R::LANES);
        if NX == 1 && blocks >= 3 {
            return drive_side_by_side::<M, S, C, R, NX, NU, 4>(job, first, chunk, rec, level);
        }
        if NX <= 2 && blocks >= 2 {
            return drive_side_by_side::<M, S, C, R, NX, NU, 2>(job, first, chunk, rec, level);
        }
    }
    drive_side_by_side::<M, S, C, R, NX, NU, 1>(job, first, chunk, rec, level)
}

/// [`drive`] with `G` blocks of lanes stepped side by side: the blocks of robots
/// `first + g · R::LANES ..` of each group, each with its own state, parameters and
/// tiles, in the same step loop. A group's blocks past the chunk's last block
/// repeat it (computed, never written). Errors are those of one block at a time: a
/// refused control of the group's first block returns at once; a later block's is
/// kept, and returned at the group's end only if no earlier block failed.
#[inline(always)]
fn drive_side_by_side<M, S, C, R, const NX: usize, const NU: usize, const G: usize>(
    job: &Job<'_, M, S, C>,
    first: usize,
    chunk: &mut [f64],
    mut rec: Option<&mut [f64]>,
    level: Option<Level>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
    R: Real,
{
    let plan = job.plan;
    let lanes = R::LANES;
    assert!(
        lanes <= MAX_LANES,
        "a block holds at most {MAX_LANES} lanes"
    );
    let stride = plan.out_stride(NX);
    let count = chunk.len() / stride;
    let zero = R::splat(0.0);
    let ustride = plan.control_stride(NU);
    let mut u_tile = [[[zero; NU]; TILE]; G];
    let mut x_tile = [[[zero; NX]; TILE]; G];
    let mut held = [[zero; NU]; G];
    let _fence = plan.stream.then_some(transpose::Fence);
    // Prefetching pays beside other blocks; alone it cost compute-bound models
    // 5–10 % (W1's Euler step, the constrained unicycle). Under
    // `PREFETCH_FROM_BYTES` of controls it costs more than it saves.
    // (Blocks side by side are open loops only, see `drive`.)
    let prefetching = G > 1
        && !plan.controls_shared_steps
        && plan.controls.len() * size_of::<f64>() >= PREFETCH_FROM_BYTES;
    // Rows of at most `SHORT_ROWS_STEPS` steps have too little ahead of a tile to
    // prefetch: the next group's rows are fetched instead, a share per tile.
    let short = prefetching && plan.steps <= SHORT_ROWS_STEPS && !plan.controls_shared_robots;
    let ahead = (prefetching && !short).then_some(PREFETCH_AHEAD);
    // A streamed open-loop trajectory fetches those controls while it writes the
    // rows, a row's lines before its stores ([`transpose::Fetch`]), not in a burst
    // where the tile's controls are read.
    let spread =
        ahead.is_some() && plan.trajectory && plan.stream && matches!(job.inputs, Inputs::Open);
    let load_ahead = if spread { None } else { ahead };
    // Control values per 8 trajectory values written (G > 1: `NX` is 1 or 2).
    let per_block = (8 * NU).div_ceil(NX);
    // A short row's values, and the share of them each tile fetches.
    let row = plan.steps * NU;
    let share = row
        .div_ceil(plan.steps.div_ceil(TILE).max(1))
        .next_multiple_of(8);
    // Per block of a group: a refused control, each lane's first failure.
    let mut failed: [[Option<Failure>; MAX_LANES]; G] = [[None; MAX_LANES]; G];
    let mut refused: [Option<Error>; G] = std::array::from_fn(|_| None);
    let mut out_rows: [transpose::Streamed; G] =
        std::array::from_fn(|_| transpose::Streamed::new(plan.stream));
    // One model shared by every robot: its parameters, a function of the model
    // alone (see `Gather`), and the method's constants are the same for every
    // block, so they are gathered once here rather than per group (for a cheap
    // step over 10–20 steps, e.g. the exact motor's `exp` per block, that set-up
    // was a tenth to a quarter of the call).
    let once: Option<(M::Params<'_, R>, S::Coefficients<R>)> = (job.models.len() == 1).then(|| {
        let p = M::params::<R>(&Gather::new(job.models, &[first; MAX_LANES][..lanes]));
        (p, S::coefficients(&p, plan.dt))
    });
    for group_start in (0..count).step_by(lanes * G) {
        // Blocks `0 .. blocks` of the group are real; the rest repeat the last real
        // one (computed, never written).
        let blocks = (count - group_start).div_ceil(lanes).min(G);
        let block_start: [usize; G] =
            std::array::from_fn(|g| group_start + g.min(blocks - 1) * lanes);
        let live: [usize; G] = std::array::from_fn(|g| lanes.min(count - block_start[g]));
        for writer in &mut out_rows {
            writer.restart(plan.stream);
        }
        let robot_list: [[usize; MAX_LANES]; G] =
            std::array::from_fn(|g| block_robots(first + block_start[g], live[g], lanes));
        let mut x: [[R; NX]; G] =
            std::array::from_fn(|g| initial_lanes::<R, NX>(plan, &robot_list[g][..lanes]));
        if plan.trajectory {
            for g in 0..blocks {
                for l in 0..live[g] {
                    let row = &mut chunk[(block_start[g] + l) * stride..][..NX];
                    for j in 0..NX {
                        row[j] = x[g][j].lane(l);
                    }
                }
            }
        }
        // Each block's parameters (per-robot models), from lanes gathered for the
        // purpose: kept in an array, the gathers were copied around for a sixth of
        // a 40-step rollout's time; the rest of the loop needs only the robots.
        let params: [M::Params<'_, R>; G] = match once {
            Some((p, _)) => [p; G],
            None => std::array::from_fn(|g| {
                M::params::<R>(&Gather::new(job.models, &robot_list[g][..lanes]))
            }),
        };
        let coefficients: [S::Coefficients<R>; G] = match once {
            Some((_, c)) => [c; G],
            None => std::array::from_fn(|g| S::coefficients(&params[g], plan.dt)),
        };
        let control: [Option<C::Params<'_, R>>; G] = std::array::from_fn(|g| match &job.inputs {
            Inputs::Closed(c) => Some(c.params::<R>(&robot_list[g][..lanes])),
            Inputs::Open => None,
        });
        let mut heading: [SinCos<R>; G] =
            std::array::from_fn(|g| heading_of::<M, R, NX, NU>(&x[g]));
        // Where each lane's row in the next group starts (`short` only).
        let next_rows: [[usize; MAX_LANES]; G] = std::array::from_fn(|g| {
            std::array::from_fn(|l| {
                let robot = robot_list[g][l.min(lanes - 1)];
                let next = plan.control_offset(robot, 0, NU) + lanes * G * plan.control_row;
                if short { next } else { 0 }
            })
        });
        // Where each lane's controls start (its step 0).
        let row_starts: [[usize; MAX_LANES]; G] = std::array::from_fn(|g| {
            std::array::from_fn(|l| plan.control_offset(robot_list[g][l.min(lanes - 1)], 0, NU))
        });
        // Whether a block of the group had a control refused or a lane out of
        // range (then `refused` or `failed` holds it, and the group returns it).
        let mut troubled = false;
        for k0 in (0..plan.steps).step_by(TILE) {
            if k0.is_multiple_of(CANCEL_CHECK_STEPS) && k0 > 0 && plan.cancelled() {
                return Err(Error::Interrupted);
            }
            let tile = TILE.min(plan.steps - k0);
            if short {
                // Tile j fetches values [j·share, (j + 1)·share) of each row of the
                // next group (past the last group: a hint, harmless).
                let from = k0 / TILE * share;
                if from < row {
                    for rows in &next_rows {
                        plan.controls
                            .prefetch(rows, lanes, from, share.min(row - from));
                    }
                }
            }
            if matches!(job.inputs, Inputs::Open) {
                for g in 0..G {
                    if refused[g].is_some() {
                        continue;
                    }
                    if let Err(e) = load_controls::<M, R, NX, NU>(
                        plan,
                        (job.models, &robot_list[g]),
                        &row_starts[g],
                        (k0, tile, load_ahead),
                        &mut u_tile[g],
                        level,
                    ) {
                        if g == 0 {
                            return Err(e);
                        }
                        refused[g] = Some(e);
                        troubled = true;
                    }
                }
            }
            // The tile's starting point, for the replay of a failed check. Written
            // as an unconditional copy, it met an LLVM miscompilation (the SLP
            // vectorizer of LLVM 22.1, opt-level 3 with more than one codegen unit,
            // Cargo's default release profile): an RK4 closed-loop step of the hand
            // tracker started each tile's y from zero, with the check on or off.
            // `make test`'s wheel is built with that profile to catch such things.
            let start: [_; G] =
                std::array::from_fn(|g| plan.finite_check.then_some((x[g], heading[g], held[g])));
            // Open loop: `advance` without `step`'s controller branches, in a loop
            // of its own. In a cheap model's loop (a multiply and an add per step)
            // those loop-invariant branches were most of the instructions: one
            // state's exact step, mode B, one thread, measured 1785 → 2265–2422 M
            // robot-steps/s. Same operations, same bits (the replay runs `step`).
            // The blocks of a group take turns within each step.
            if matches!(job.inputs, Inputs::Open) {
                let mut xs = x;
                let mut hs = heading;
                for kk in 0..tile {
                    for g in 0..G {
                        advance::<M, S, R, NX, NU>(
                            &params[g],
                            &coefficients[g],
                            k0 + kk,
                            &mut xs[g],
                            &mut hs[g],
                            &u_tile[g][kk],
                            plan.dt,
                        );
                        if plan.trajectory {
                            x_tile[g][kk] = xs[g];
                        }
                    }
                }
                x = xs;
                heading = hs;
                for g in 0..G {
                    held[g] = u_tile[g][tile - 1];
                }
            } else {
                for kk in 0..tile {
                    for g in 0..G {
                        step::<M, S, C, R, NX, NU>(
                            job,
                            &params[g],
                            &coefficients[g],
                            control[g].as_ref(),
                            k0 + kk,
                            &mut x[g],
                            &mut heading[g],
                            &mut held[g],
                        );
                        if plan.trajectory {
                            x_tile[g][kk] = x[g];
                        }
                        if rec.is_some() {
                            u_tile[g][kk] = held[g];
                        }
                    }
                }
            }
            for g in 0..G {
                if let Some((x_start, heading_start, held_start)) = start[g] {
                    // One branch-free pass over the block first: a tile with every
                    // lane in range, the rule, skips the scan lane by lane (perf: a
                    // sixth of the block loop's samples in a two-state exact step).
                    let fresh = !all_in_range(&x[g], plan.state_limit)
                        && (0..live[g]).any(|l| {
                            failed[g][l].is_none()
                                && bad_component(&x[g], l, plan.state_limit).is_some()
                        });
                    if fresh {
                        troubled = true;
                        replay_tile::<M, S, C, R, NX, NU>(
                            job,
                            &params[g],
                            &coefficients[g],
                            control[g].as_ref(),
                            (k0, tile, live[g]),
                            (x_start, heading_start, held_start),
                            &u_tile[g],
                            &mut failed[g],
                        );
                    }
                }
            }
            for g in 0..blocks {
                if let Some(rec) = rec.as_deref_mut() {
                    let rows = &mut rec[block_start[g] * ustride..];
                    if plan.trajectory {
                        let tile_values = &u_tile[g].as_flattened()[..tile * NU];
                        let rows = &mut rows[k0 * NU..];
                        transpose::lanes_to_rows(level, tile_values, live[g], rows, ustride);
                    } else if k0 + tile == plan.steps {
                        transpose::lanes_to_rows(
                            level,
                            &u_tile[g][tile - 1],
                            live[g],
                            rows,
                            ustride,
                        );
                    }
                }
                if plan.trajectory {
                    let tile_values = &x_tile[g].as_flattened()[..tile * NX];
                    let rows = &mut chunk[block_start[g] * stride + (k0 + 1) * NX..];
                    let last = k0 + tile == plan.steps;
                    let fetch = spread.then(|| transpose::Fetch {
                        from: plan.controls.addresses(
                            &row_starts[g],
                            lanes,
                            k0 * NU + PREFETCH_AHEAD,
                        ),
                        per_block,
                    });
                    out_rows[g].write(
                        level,
                        tile_values,
                        live[g],
                        rows,
                        stride,
                        last,
                        fetch.as_ref(),
                    );
                }
            }
        }
        // Lanes hold robots in increasing order, blocks too, and earlier groups had
        // no failure, so the lowest block's error is the chunk's lowest robot's.
        // (A group without trouble skips the scan: a few per cent of a 40-step
        // rollout's time went to it and to clearing both arrays, now cleared
        // once per chunk, since a troubled group always returns.)
        if troubled {
            for g in 0..blocks {
                if let Some(e) = refused[g].take() {
                    return Err(e);
                }
                if let Some((l, f)) = (0..live[g]).find_map(|l| failed[g][l].map(|f| (l, f))) {
                    return Err(Error::NonFiniteState {
                        robot: robot_list[g][l],
                        step: f.step,
                        component: f.component,
                        value: f.value,
                        cause: String::new(),
                    });
                }
            }
        }
        if !plan.trajectory {
            // Mode B: one row of NX per robot (`stride` is NX).
            for g in 0..blocks {
                transpose::lanes_to_rows(
                    level,
                    &x[g],
                    live[g],
                    &mut chunk[block_start[g] * stride..],
                    NX,
                );
            }
        }
    }
    Ok(())
}

/// Record step `k` as the first failure of each lane of `0 .. live` of `x` that is
/// out of range and not yet in `failed` (the replays' bookkeeping).
#[inline(always)]
fn record_failures<R: Real, const NX: usize>(
    x: &[R; NX],
    live: usize,
    k: usize,
    limit: f64,
    failed: &mut [Option<Failure>; MAX_LANES],
) {
    for l in 0..live {
        if failed[l].is_none()
            && let Some(j) = bad_component(x, l, limit)
        {
            failed[l] = Some(Failure {
                step: k,
                component: j,
                value: x[j].lane(l),
            });
        }
    }
}

/// Replay a tile of [`drive`] from its start `(x, heading, held)`, step by step, to
/// find the first bad step of each lane of `0 .. live` not yet in `failed`: the
/// arithmetic is the same, so are the bits. Only a diverged tile comes here, so it
/// is cold and not inlined: one copy per model, method and controller, compiled
/// for the baseline instruction set whatever the tile was computed with (results
/// are identical across instruction sets, tested), where an inlined replay would
/// repeat the step's code in each of them.
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn replay_tile<'p, M, S, C, R, const NX: usize, const NU: usize>(
    job: &Job<'_, M, S, C>,
    params: &M::Params<'p, R>,
    coefficients: &S::Coefficients<R>,
    control: Option<&C::Params<'p, R>>,
    (k0, tile, live): (usize, usize, usize),
    (mut x, mut heading, mut held): ([R; NX], SinCos<R>, [R; NU]),
    u_tile: &[[R; NU]; TILE],
    failed: &mut [Option<Failure>; MAX_LANES],
) where
    M: Dynamics<NX, NU> + 'p,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU> + 'p,
    R: Real,
{
    let plan = job.plan;
    let open = matches!(job.inputs, Inputs::Open);
    for kk in 0..tile {
        if open {
            held = u_tile[kk];
        }
        step::<M, S, C, R, NX, NU>(
            job,
            params,
            coefficients,
            control,
            k0 + kk,
            &mut x,
            &mut heading,
            &mut held,
        );
        record_failures(&x, live, k0 + kk, plan.state_limit, failed);
    }
}

/// One block of lanes kept between the segments of a policy loop ([`Resident`]):
/// its live lane count, state, carried heading, and the parameters and method
/// constants gathered once.
struct Block<'m, M, S, R, const NX: usize, const NU: usize>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
    R: Real,
{
    live: usize,
    x: [R; NX],
    heading: SinCos<R>,
    params: M::Params<'m, R>,
    coefficients: S::Coefficients<R>,
}

/// Fewest robots for which a policy rollout's segments run on a [`Team`]: below,
/// a step of every robot (~9 µs for 512 unicycles under RK4 on one core) is not
/// worth a second core spinning between segments. (Under Miri, a few tasks' worth,
/// so that its small tests reach the team.)
const TEAM_FROM_ROBOTS: usize = if cfg!(miri) { 2 * ROBOTS_PER_TASK } else { 512 };

/// Chunks per team thread in one segment, so that a thread slowed down (by another
/// process, or a slower model) hands its share to the others.
const CHUNKS_PER_THREAD: usize = 8;

/// A lane type of resident blocks ([`Resident`]) and the block loop it runs in.
pub(crate) trait BlockLanes: Real {
    /// Run `kernel` in the block loop of `level` compiled for this lane type.
    fn run_on<K: Kernel>(level: Level, kernel: K) -> Result<()>;
}

/// [`Lanes<L>`] run in the baseline loop, which every level can run (the resident
/// path uses them only on the baseline level, see [`AnyResident`]).
impl<const L: usize> BlockLanes for Lanes<L> {
    #[inline(always)]
    fn run_on<K: Kernel>(_: Level, kernel: K) -> Result<()> {
        on_baseline(kernel)
    }
}

/// [`BlockLanes`] for the register type `$t` (cfg `$lanes`): the loop `$on` of its
/// level, which `level.$is()` must be, or the baseline when the build target has the
/// level's features (no `$kernel` compiled).
///
/// # Panics
/// `run_on` on another level (the register type needs its level's instructions).
macro_rules! register_block_lanes {
    ($t:ty, $lanes:meta, $kernel:meta, $is:ident, $on:ident, $name:literal) => {
        #[cfg($lanes)]
        impl BlockLanes for $t {
            #[inline(always)]
            fn run_on<K: Kernel>(level: Level, kernel: K) -> Result<()> {
                #[cfg($kernel)]
                {
                    assert!(level.$is(), concat!($name, " lanes on {}"), level.name());
                    // SAFETY: the level holds only after detection (see `on_level`).
                    unsafe { $on(kernel) }
                }
                #[cfg(not($kernel))]
                {
                    let _ = level;
                    on_baseline(kernel)
                }
            }
        }
    };
}
register_block_lanes!(
    crate::lanes::avx512::Zmm,
    zmm_lanes,
    avx512_kernel,
    is_avx512,
    on_avx512,
    "AVX-512"
);
register_block_lanes!(
    crate::lanes::avx2::Ymm,
    ymm_lanes,
    avx2_kernel,
    is_avx2,
    on_avx2,
    "AVX2"
);

/// Resident blocks in the lane type of their level, as [`run_lanes`] picks it
/// ([`Eight`]): one AVX-512 register per value, two AVX registers, or
/// [`Lanes<8>`]. Each variant's block loop is compiled for its level alone.
pub(crate) enum AnyResident<'m, M, S, const NX: usize, const NU: usize>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
{
    #[cfg(not(all(target_arch = "x86_64", target_has_avx2)))]
    Lanes(Resident<'m, M, S, Lanes<8>, NX, NU>),
    #[cfg(zmm_lanes)]
    Zmm(Resident<'m, M, S, crate::lanes::avx512::Zmm, NX, NU>),
    #[cfg(ymm_lanes)]
    Ymm(Resident<'m, M, S, crate::lanes::avx2::Ymm, NX, NU>),
}

impl<'m, M, S, const NX: usize, const NU: usize> AnyResident<'m, M, S, NX, NU>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
{
    /// [`Resident::new`] in the lane type of `level`.
    pub(crate) fn new(models: &'m [M], plan: &Plan<'_>, robots: usize, level: Level) -> Self {
        #[cfg(avx512_kernel)]
        if level.is_avx512() {
            return Self::Zmm(Resident::new(models, plan, robots, level));
        }
        #[cfg(avx2_kernel)]
        if level.is_avx2() {
            return Self::Ymm(Resident::new(models, plan, robots, level));
        }
        // The baseline level: its register type when the build target has it.
        #[cfg(all(target_arch = "x86_64", target_has_avx512))]
        return Self::Zmm(Resident::new(models, plan, robots, level));
        #[cfg(all(target_arch = "x86_64", target_has_avx2, not(target_has_avx512)))]
        return Self::Ymm(Resident::new(models, plan, robots, level));
        #[cfg(not(all(target_arch = "x86_64", target_has_avx2)))]
        Self::Lanes(Resident::new(models, plan, robots, level))
    }

    /// [`Resident::serve`], the segments lent to `body` behind [`SegmentStep`].
    pub(crate) fn serve<T>(
        &mut self,
        plan: &Plan<'_>,
        body: impl FnOnce(&mut dyn SegmentStep) -> T,
    ) -> T {
        match self {
            #[cfg(not(all(target_arch = "x86_64", target_has_avx2)))]
            Self::Lanes(r) => r.serve(plan, |s| body(s)),
            #[cfg(zmm_lanes)]
            Self::Zmm(r) => r.serve(plan, |s| body(s)),
            #[cfg(ymm_lanes)]
            Self::Ymm(r) => r.serve(plan, |s| body(s)),
        }
    }
}

/// One segment of a resident set ([`Segments::advance`]), whatever its lane type.
pub(crate) trait SegmentStep {
    /// See [`Segments::advance`].
    fn advance(
        &mut self,
        inputs: &[f64],
        k0: usize,
        seg: usize,
        states: &mut [f64],
        trajectory: Option<&mut [f64]>,
    ) -> Result<()>;
}

impl<'m, M, S, R, const NX: usize, const NU: usize> SegmentStep
    for Segments<'_, '_, '_, 'm, M, S, R, NX, NU>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
    R: BlockLanes,
{
    fn advance(
        &mut self,
        inputs: &[f64],
        k0: usize,
        seg: usize,
        states: &mut [f64],
        trajectory: Option<&mut [f64]>,
    ) -> Result<()> {
        Segments::advance(self, inputs, k0, seg, states, trajectory)
    }
}

/// Every robot of a batch in blocks of `R::LANES` lanes, resident between calls: a
/// closed loop through a [`Policy`](crate::policy::Policy) advances them one
/// segment (control period) at a time without gathering parameters, reading
/// initial states or recomputing headings again, so a segment costs its steps and
/// nothing else. Segments continue the step count, so the heading resynchronises
/// at the same steps as in one open-loop rollout: a policy rollout and the
/// open-loop rollout of the inputs it applied give the same bits.
pub(crate) struct Resident<'m, M, S, R, const NX: usize, const NU: usize>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
    R: BlockLanes,
{
    blocks: Vec<Block<'m, M, S, R, NX, NU>>,
    robots: usize,
    level: Level,
}

impl<'m, M, S, R, const NX: usize, const NU: usize> Resident<'m, M, S, R, NX, NU>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
    R: BlockLanes,
{
    /// The `robots` robots of `plan` (initial states, step) with models `models`
    /// (one per robot or one shared), their block loop compiled for `level`.
    pub(crate) fn new(models: &'m [M], plan: &Plan<'_>, robots: usize, level: Level) -> Self {
        let lanes = R::LANES;
        assert!(
            lanes <= MAX_LANES && ROBOTS_PER_TASK.is_multiple_of(lanes),
            "a block holds at most {MAX_LANES} lanes and divides a task"
        );
        let blocks = (0..robots.div_ceil(lanes))
            .map(|b| {
                let start = b * lanes;
                let live = lanes.min(robots - start);
                let list = block_robots(start, live, lanes);
                let x = initial_lanes::<R, NX>(plan, &list[..lanes]);
                let params = M::params::<R>(&Gather::new(models, &list[..lanes]));
                Block {
                    live,
                    x,
                    heading: heading_of::<M, R, NX, NU>(&x),
                    params,
                    coefficients: S::coefficients(&params, plan.dt),
                }
            })
            .collect();
        Self {
            blocks,
            robots,
            level,
        }
    }

    /// Run `body` with the [`Segments`] that advance these robots: on a [`Team`] of
    /// the current rayon pool's threads (the caller among them) when the pool has
    /// more than one and the batch at least [`TEAM_FROM_ROBOTS`] robots, else on the
    /// calling thread. `body` itself runs on the calling thread.
    pub(crate) fn serve<T>(
        &mut self,
        plan: &Plan<'_>,
        body: impl FnOnce(&mut Segments<'_, '_, '_, 'm, M, S, R, NX, NU>) -> T,
    ) -> T {
        let threads = super::available_threads();
        if threads < 2 || self.robots < TEAM_FROM_ROBOTS {
            return body(&mut Segments {
                resident: self,
                plan,
                team: None,
            });
        }
        let team = Team::new(threads - 1);
        rayon::in_place_scope(|scope| {
            // Helpers leave at once when the body returns or unwinds.
            let _stop = StopOnDrop(&team);
            body(&mut Segments {
                resident: self,
                plan,
                team: Some((&team, scope, threads)),
            })
        })
    }
}

/// Stops a [`Team`] when dropped.
struct StopOnDrop<'t>(&'t Team);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.stop();
    }
}

/// A [`Resident`] set being advanced, one segment at a time ([`Resident::serve`]).
pub(crate) struct Segments<'r, 'p, 's, 'm, M, S, R, const NX: usize, const NU: usize>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
    R: BlockLanes,
{
    resident: &'r mut Resident<'m, M, S, R, NX, NU>,
    plan: &'r Plan<'p>,
    /// The team, its scope and its size (the caller included).
    team: Option<(&'s Team, &'r rayon::Scope<'s>, usize)>,
}

impl<'m, M, S, R, const NX: usize, const NU: usize> Segments<'_, '_, '_, 'm, M, S, R, NX, NU>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
    R: BlockLanes,
{
    /// Advance every robot over steps `k0 .. k0 + seg` with `inputs` `(N, NU)` held,
    /// writing the new states into `states` `(N, NX)` and, given `trajectory` (the
    /// rollout's whole `(N, T + 1, NX)` output), rows `k0 + 1 ..= k0 + seg` of it.
    /// On entry `states` must hold the states at `k0` as the previous call left them
    /// (or the initial states): a divergence is replayed from there. Which thread
    /// advances which robots does not change any result.
    ///
    /// # Errors
    /// [`Error::Interrupted`] (checked every [`CANCEL_CHECK_STEPS`] steps of a long
    /// segment); [`Error::NonFiniteState`] (without its cause) for the lowest robot
    /// out of range at the segment's end, at its first bad step.
    pub(crate) fn advance(
        &mut self,
        inputs: &[f64],
        k0: usize,
        seg: usize,
        states: &mut [f64],
        trajectory: Option<&mut [f64]>,
    ) -> Result<()> {
        let (level, plan, robots) = (self.resident.level, self.plan, self.resident.robots);
        let segment = |first, blocks, states, trajectory| Segment::<M, S, R, NX, NU> {
            blocks,
            first,
            plan,
            inputs,
            k0,
            seg,
            states,
            trajectory,
        };
        let Some((team, scope, threads)) = self.team else {
            return R::run_on(
                level,
                segment(0, &mut self.resident.blocks[..], states, trajectory),
            );
        };
        // Chunks of whole tasks (so of whole blocks), a few per thread.
        let per_chunk = robots
            .div_ceil(threads * CHUNKS_PER_THREAD)
            .max(robots.div_ceil(MAX_CHUNKS))
            .next_multiple_of(ROBOTS_PER_TASK);
        let chunks = robots.div_ceil(per_chunk);
        let stride = plan.out_stride(NX);
        let blocks = SharedMut::new(&mut self.resident.blocks[..]);
        let rows = SharedMut::new(states);
        let out = trajectory.map(SharedMut::new);
        let failure = std::sync::Mutex::new(None);
        team.run(scope, chunks, &|c| {
            let first = c * per_chunk;
            let live = per_chunk.min(robots - first);
            // SAFETY: chunk `c`'s blocks, state rows and output rows belong to no
            // other chunk, and the team runs each chunk once per segment.
            let (blocks, states, trajectory) = unsafe {
                (
                    blocks.slice(first / R::LANES, live.div_ceil(R::LANES)),
                    rows.slice(first * NX, live * NX),
                    out.as_ref().map(|o| o.slice(first * stride, live * stride)),
                )
            };
            if let Err(e) = R::run_on(level, segment(first, blocks, states, trajectory)) {
                let mut failed = failure
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                *failed = earliest(failed.take(), Some((c, e)));
            }
        });
        let failed = failure
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        failed.map_or(Ok(()), |(_, e)| Err(e))
    }
}

/// A segment of resident blocks whose first robot is `first` ([`advance_blocks`]).
struct Segment<'a, 'm, M, S, R, const NX: usize, const NU: usize>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
    R: Real,
{
    blocks: &'a mut [Block<'m, M, S, R, NX, NU>],
    first: usize,
    plan: &'a Plan<'a>,
    inputs: &'a [f64],
    k0: usize,
    seg: usize,
    states: &'a mut [f64],
    trajectory: Option<&'a mut [f64]>,
}

impl<M, S, R, const NX: usize, const NU: usize> Kernel for Segment<'_, '_, M, S, R, NX, NU>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    R: Real,
{
    #[inline(always)]
    fn run(self) -> Result<()> {
        advance_blocks(self)
    }
}

/// The resident block loop: each block's inputs are read once into lanes, its steps
/// run with [`resync`] and the method as in [`step`] (same arithmetic, same bits),
/// and its rows are written as they are computed.
#[inline(always)]
fn advance_blocks<M, S, R, const NX: usize, const NU: usize>(
    mut s: Segment<'_, '_, M, S, R, NX, NU>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    R: Real,
{
    let plan = s.plan;
    let (lanes, dt) = (R::LANES, plan.dt);
    let stride = plan.out_stride(NX);
    let end = s.k0 + s.seg;
    for (b, block) in s.blocks.iter_mut().enumerate() {
        let base = b * lanes;
        let live = block.live;
        let mut held = [R::splat(0.0); NU];
        rows_to_lanes(&s.inputs[(s.first + base) * NU..][..live * NU], &mut held);
        // The state at `k0` is also in `states` (not yet overwritten), so only the
        // carried heading is kept for a replay.
        let heading_start = block.heading;
        for k in s.k0..end {
            if k > s.k0 && (k - s.k0).is_multiple_of(CANCEL_CHECK_STEPS) && plan.cancelled() {
                return Err(Error::Interrupted);
            }
            resync::<M, R, NX, NU>(k, &block.x, &mut block.heading);
            S::advance(
                &block.params,
                &block.coefficients,
                &mut block.x,
                &mut block.heading,
                &held,
                dt,
            );
            if let Some(out) = s.trajectory.as_deref_mut() {
                for l in 0..live {
                    let row = &mut out[(base + l) * stride + (k + 1) * NX..][..NX];
                    for j in 0..NX {
                        row[j] = block.x[j].lane(l);
                    }
                }
            }
        }
        if plan.finite_check && !all_in_range(&block.x, plan.state_limit) {
            let start = &s.states[base * NX..][..live * NX];
            if let Some((l, f)) = replay_segment::<M, S, R, NX, NU>(
                block,
                plan,
                start,
                heading_start,
                &held,
                (s.k0, end),
            ) {
                return Err(Error::NonFiniteState {
                    robot: s.first + base + l,
                    step: f.step,
                    component: f.component,
                    value: f.value,
                    cause: String::new(),
                });
            }
        }
        // Once per segment: the value-by-value moves (no level here) are enough.
        transpose::lanes_to_rows(None, &block.x, live, &mut s.states[base * NX..], NX);
    }
    Ok(())
}

/// Replay a diverged block's segment `k0 .. end` step by step from its start (the
/// states `start`, one row per live lane, and the carried heading) with `held`
/// inputs, to find each lane's first bad step: the lowest failed lane and its
/// failure. Cold and not inlined, at the baseline instruction set, like
/// [`replay_tile`].
#[cold]
#[inline(never)]
fn replay_segment<M, S, R, const NX: usize, const NU: usize>(
    block: &Block<'_, M, S, R, NX, NU>,
    plan: &Plan<'_>,
    start: &[f64],
    mut heading: SinCos<R>,
    held: &[R; NU],
    (k0, end): (usize, usize),
) -> Option<(usize, Failure)>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    R: Real,
{
    let live = block.live;
    let mut x = [R::splat(0.0); NX];
    rows_to_lanes(&start[..live * NX], &mut x);
    let mut failed: [Option<Failure>; MAX_LANES] = [None; MAX_LANES];
    for k in k0..end {
        resync::<M, R, NX, NU>(k, &x, &mut heading);
        S::advance(
            &block.params,
            &block.coefficients,
            &mut x,
            &mut heading,
            held,
            plan.dt,
        );
        record_failures(&x, live, k, plan.state_limit, &mut failed);
    }
    (0..live).find_map(|l| failed[l].map(|f| (l, f)))
}

#[cfg(test)]
mod tests {
    use super::super::dispatch::{AVX2_FEATURES, AVX512_FEATURES};

    /// The `#[target_feature]` lists above are the ones `Level::best` checks: a
    /// feature compiled in but not detected would be undefined behaviour on a CPU
    /// without it.
    #[test]
    fn target_features_match_the_detected_ones() {
        let source = include_str!("engine.rs");
        let compiled: Vec<&str> = source
            .lines()
            .filter_map(|l| l.trim().strip_prefix("#[target_feature(enable = \""))
            .map(|l| l.trim_end_matches("\")]"))
            .collect();
        assert_eq!(
            compiled,
            [AVX512_FEATURES.join(","), AVX2_FEATURES.join(",")]
        );
    }
}
