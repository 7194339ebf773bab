//! RK4 kernels of the unicycle (notes §6), open loop (workload W1) and under the
//! hand-point tracker with a circle reference (notes §8, workload W3).
//!
//! With `(v, ω)` held over the step, RK4's stage headings are `ψ`, `ψ + a`, `ψ + a`
//! and `ψ + 2a` with `a = ω dt/2`: the second and third stages coincide, and one
//! `sin, cos` of the small angle `a` plus two rotations give all of them. The last
//! stage heading `ψ + ω dt` is the next step's heading (RK4 integrates `ψ̇ = ω`
//! exactly), so its `sin, cos` carry over, recomputed from the stored `ψ` every
//! [`RESYNC_STEPS`] steps to bound rounding drift.

use super::super::simd::{V, rotate, sin_cos, sin_cos_small};
use super::{Kernel, RESYNC_STEPS};
use crate::hand_point::{CircleReference, HandTracker};

/// Open-loop unicycle + RK4 with step `dt` (s).
pub(crate) struct OpenLoop {
    pub dt: f64,
}

/// Carried `sin ψ, cos ψ` of each lane.
pub(crate) struct Heading<const L: usize> {
    sin: V<L>,
    cos: V<L>,
}

/// One RK4 step of every lane with inputs `(v, w)`; updates `x` and the carried
/// heading. The stage sums follow [`rk4_step`](crate::integrate::rk4_step)'s order.
#[inline(always)]
fn rk4<const L: usize>(x: &mut [V<L>; 3], h: &mut Heading<L>, v: &V<L>, w: &V<L>, dt: f64) {
    let half = 0.5 * dt;
    let sixth = dt / 6.0;
    let mut a = [0.0; L];
    for l in 0..L {
        a[l] = w[l] * half;
    }
    let (sa, ca) = sin_cos_small(&a);
    let (s2, c2) = rotate(&h.sin, &h.cos, &sa, &ca);
    let (s4, c4) = rotate(&s2, &c2, &sa, &ca);
    for l in 0..L {
        let (k1x, k1y) = (v[l] * h.cos[l], v[l] * h.sin[l]);
        let (k2x, k2y) = (v[l] * c2[l], v[l] * s2[l]);
        let (k4x, k4y) = (v[l] * c4[l], v[l] * s4[l]);
        x[0][l] += (k1x + (k2x + k2x) * 2.0 + k4x) * sixth;
        x[1][l] += (k1y + (k2y + k2y) * 2.0 + k4y) * sixth;
        x[2][l] += (w[l] + (w[l] + w[l]) * 2.0 + w[l]) * sixth;
    }
    h.sin = s4;
    h.cos = c4;
}

#[inline(always)]
fn resync<const L: usize>(x: &[V<L>; 3], h: &mut Heading<L>, k: usize) {
    if k.is_multiple_of(RESYNC_STEPS) && k > 0 {
        (h.sin, h.cos) = sin_cos(&x[2]);
    }
}

impl<const L: usize> Kernel<3, 2, L> for OpenLoop {
    type Block = Heading<L>;

    #[inline(always)]
    fn start(&self, _: &[usize; L], x: &[V<L>; 3]) -> Heading<L> {
        let (sin, cos) = sin_cos(&x[2]);
        Heading { sin, cos }
    }

    #[inline(always)]
    fn step(&self, h: &mut Heading<L>, x: &mut [V<L>; 3], u: &[V<L>; 2], k: usize) {
        resync(x, h, k);
        rk4(x, h, &u[0], &u[1], self.dt);
    }
}

/// Unicycle + RK4 under `HandTracker<CircleReference>`: the controller of
/// [`HandTracker`]'s `Controller` impl evaluated lane-wise at `t = k·dt` (with the
/// division by `L` done as a product with `1/L`), the heading's `sin, cos` shared
/// with RK4's first stage, and the reference phase's `sin, cos` carried by a fixed
/// rotation of `rate·dt` per step, recomputed from `rate·t + φ_n` every
/// [`RESYNC_STEPS`] steps.
pub(crate) struct Tracking {
    dt: f64,
    offset: f64,
    gain: [f64; 2],
    center: [f64; 2],
    radius: f64,
    rate: f64,
    /// `(sin, cos)` of `rate·dt`.
    advance: (f64, f64),
    reference: CircleReference,
}

impl Tracking {
    pub(crate) fn new(tracker: &HandTracker<CircleReference>, dt: f64) -> Self {
        let reference = *tracker.reference();
        let rate = reference.angular_rate();
        Self {
            dt,
            offset: tracker.hand().offset(),
            gain: [tracker.gain()[0], tracker.gain()[1]],
            center: [reference.center()[0], reference.center()[1]],
            radius: reference.radius(),
            rate,
            advance: (rate * dt).sin_cos(),
            reference,
        }
    }

    /// `sin, cos` of the reference phase `rate·t_k + φ_n`, computed as
    /// [`CircleReference`]'s `reference` does.
    #[inline(always)]
    fn phase<const L: usize>(&self, b: &TrackingBlock<L>, k: usize) -> (V<L>, V<L>) {
        let t = k as f64 * self.dt;
        let mut angle = [0.0; L];
        for l in 0..L {
            angle[l] = self.rate * t + b.phase[l];
        }
        sin_cos(&angle)
    }
}

/// Per-block data of [`Tracking`].
pub(crate) struct TrackingBlock<const L: usize> {
    heading: Heading<L>,
    phase: V<L>,
    ref_sin: V<L>,
    ref_cos: V<L>,
}

impl<const L: usize> Kernel<3, 2, L> for Tracking {
    type Block = TrackingBlock<L>;

    #[inline(always)]
    fn start(&self, robots: &[usize; L], x: &[V<L>; 3]) -> TrackingBlock<L> {
        let (sin, cos) = sin_cos(&x[2]);
        let mut b = TrackingBlock {
            heading: Heading { sin, cos },
            phase: robots.map(|n| self.reference.phase(n)),
            ref_sin: [0.0; L],
            ref_cos: [0.0; L],
        };
        (b.ref_sin, b.ref_cos) = self.phase(&b, 0);
        b
    }

    #[inline(always)]
    fn step(&self, b: &mut TrackingBlock<L>, x: &mut [V<L>; 3], _: &[V<L>; 2], k: usize) {
        resync(x, &mut b.heading, k);
        if k.is_multiple_of(RESYNC_STEPS) && k > 0 {
            (b.ref_sin, b.ref_cos) = self.phase(b, k);
        }
        let (r, rate) = (self.radius, self.rate);
        let inverse_offset = 1.0 / self.offset;
        let mut v = [0.0; L];
        let mut w = [0.0; L];
        for l in 0..L {
            let (s, c) = (b.heading.sin[l], b.heading.cos[l]);
            let (rs, rc) = (b.ref_sin[l], b.ref_cos[l]);
            let zd = [self.center[0] + r * rc, self.center[1] + r * rs];
            let zd_dot = [-r * rate * rs, r * rate * rc];
            let z = [x[0][l] + self.offset * c, x[1][l] + self.offset * s];
            let u1 = zd_dot[0] + self.gain[0] * (zd[0] - z[0]);
            let u2 = zd_dot[1] + self.gain[1] * (zd[1] - z[1]);
            v[l] = c * u1 + s * u2;
            w[l] = (c * u2 - s * u1) * inverse_offset;
        }
        rk4(x, &mut b.heading, &v, &w, self.dt);
        let (sa, ca) = ([self.advance.0; L], [self.advance.1; L]);
        (b.ref_sin, b.ref_cos) = rotate(&b.ref_sin, &b.ref_cos, &sa, &ca);
    }
}

/// The carried reference must track [`HandReference::reference`]: checked here since
/// the kernel reimplements it lane-wise.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand_point::HandReference;

    #[test]
    fn carried_reference_phase_tracks_the_reference() {
        let reference =
            CircleReference::new(nalgebra::Vector2::new(0.5, -1.0), 2.0, 0.7, 8).unwrap();
        let tracker = HandTracker::new(
            crate::hand_point::HandPoint::new(0.1).unwrap(),
            nalgebra::Vector2::new(1.0, 1.0),
            reference,
        )
        .unwrap();
        let kernel = Tracking::new(&tracker, 0.01);
        let robots = [0, 1, 2, 3, 4, 5, 6, 7];
        let mut x = [[0.0; 8]; 3];
        let mut b = <Tracking as Kernel<3, 2, 8>>::start(&kernel, &robots, &x);
        for k in 0..1000 {
            for (l, &n) in robots.iter().enumerate() {
                let (zd, _) = reference.reference(n, k as f64 * 0.01);
                let carried = [0.5 + 2.0 * b.ref_cos[l], -1.0 + 2.0 * b.ref_sin[l]];
                assert!((carried[0] - zd[0]).abs() < 1e-14, "step {k} robot {n}");
                assert!((carried[1] - zd[1]).abs() < 1e-14, "step {k} robot {n}");
            }
            Kernel::<3, 2, 8>::step(&kernel, &mut b, &mut x, &[[0.0; 8]; 2], k);
        }
    }
}
