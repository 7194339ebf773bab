//! RK4 kernel of the coupled motor + chassis model (notes §5, workload W2) with
//! per-robot parameters.
//!
//! The four stage headings are `ψ + δ` with small `δ` (`dt/2·ω₁`, `dt/2·ω₂`, `dt·ω₃`),
//! so each stage's `sin, cos` is a rotation of the step's `sin ψ, cos ψ` by the
//! kernel-only `sin, cos δ`; the step's own heading increment rotates them into the
//! next step's, recomputed from the stored `ψ` every [`RESYNC_STEPS`] steps.

use super::super::simd::{V, rotate, sin_cos, sin_cos_small};
use super::{Kernel, RESYNC_STEPS};
use crate::dynamics::CoupledDrive;

/// Coupled drive + RK4 over `models` (`[_; N]` or `[_; 1]`) with step `dt` (s).
pub(crate) struct Coupled<'a> {
    pub models: &'a [CoupledDrive],
    pub dt: f64,
}

/// Per-lane constants of the derivative, and the carried heading.
pub(crate) struct Block<const L: usize> {
    /// `r/2` (m): `v = r/2 (ω_r + ω_l)`.
    half_radius: V<L>,
    /// `r/(2b)`: `ω = r/(2b) (ω_r − ω_l)`.
    yaw_gain: V<L>,
    gain_right: V<L>,
    damping_right: V<L>,
    gain_left: V<L>,
    damping_left: V<L>,
    /// Inverse mass matrix, row-major.
    inverse: [V<L>; 4],
    sin: V<L>,
    cos: V<L>,
}

/// `(ẋ, ẏ, ψ̇, ω̇_r, ω̇_l)` of every lane at wheel speeds `wr, wl`, heading `(s, c)`,
/// voltages `u`, as [`CoupledDrive`]'s `derivative`.
#[inline(always)]
fn derivative<const L: usize>(
    b: &Block<L>,
    wr: &V<L>,
    wl: &V<L>,
    s: &V<L>,
    c: &V<L>,
    u: &[V<L>; 2],
) -> [V<L>; 5] {
    let mut d = [[0.0; L]; 5];
    for l in 0..L {
        let v = b.half_radius[l] * (wr[l] + wl[l]);
        let w = b.yaw_gain[l] * (wr[l] - wl[l]);
        let tr = b.gain_right[l] * u[0][l] - b.damping_right[l] * wr[l];
        let tl = b.gain_left[l] * u[1][l] - b.damping_left[l] * wl[l];
        d[0][l] = v * c[l];
        d[1][l] = v * s[l];
        d[2][l] = w;
        d[3][l] = b.inverse[0][l] * tr + b.inverse[1][l] * tl;
        d[4][l] = b.inverse[2][l] * tr + b.inverse[3][l] * tl;
    }
    d
}

/// Wheel speeds and heading of the stage `x + h·k`.
#[inline(always)]
fn stage<const L: usize>(b: &Block<L>, x: &[V<L>; 5], k: &[V<L>; 5], h: f64) -> [V<L>; 4] {
    let mut delta = [0.0; L];
    let mut wr = [0.0; L];
    let mut wl = [0.0; L];
    for l in 0..L {
        delta[l] = k[2][l] * h;
        wr[l] = x[3][l] + k[3][l] * h;
        wl[l] = x[4][l] + k[4][l] * h;
    }
    let (sd, cd) = sin_cos_small(&delta);
    let (s, c) = rotate(&b.sin, &b.cos, &sd, &cd);
    [wr, wl, s, c]
}

impl<const L: usize> Kernel<5, 2, L> for Coupled<'_> {
    type Block = Block<L>;

    #[inline(always)]
    fn start(&self, robots: &[usize; L], x: &[V<L>; 5]) -> Block<L> {
        let model = |l: usize| &self.models[if self.models.len() == 1 { 0 } else { robots[l] }];
        let each =
            |f: &dyn Fn(&CoupledDrive) -> f64| -> V<L> { std::array::from_fn(|l| f(model(l))) };
        let (sin, cos) = sin_cos(&x[2]);
        Block {
            half_radius: each(&|m| 0.5 * m.chassis().wheel_radius()),
            yaw_gain: each(&|m| 0.5 * m.chassis().wheel_radius() / m.chassis().half_track()),
            gain_right: each(&|m| m.right().voltage_gain()),
            damping_right: each(&|m| m.right().damping()),
            gain_left: each(&|m| m.left().voltage_gain()),
            damping_left: each(&|m| m.left().damping()),
            inverse: [(0, 0), (0, 1), (1, 0), (1, 1)]
                .map(|ij| each(&|m| m.mass_matrix_inverse()[ij])),
            sin,
            cos,
        }
    }

    #[inline(always)]
    fn step(&self, b: &mut Block<L>, x: &mut [V<L>; 5], u: &[V<L>; 2], k: usize) {
        if k.is_multiple_of(RESYNC_STEPS) && k > 0 {
            (b.sin, b.cos) = sin_cos(&x[2]);
        }
        let (dt, half, sixth) = (self.dt, 0.5 * self.dt, self.dt / 6.0);
        let k1 = derivative(b, &x[3], &x[4], &b.sin, &b.cos, u);
        let [wr, wl, s, c] = stage(b, x, &k1, half);
        let k2 = derivative(b, &wr, &wl, &s, &c, u);
        let [wr, wl, s, c] = stage(b, x, &k2, half);
        let k3 = derivative(b, &wr, &wl, &s, &c, u);
        let [wr, wl, s, c] = stage(b, x, &k3, dt);
        let k4 = derivative(b, &wr, &wl, &s, &c, u);
        let mut increment = [[0.0; L]; 5];
        for j in 0..5 {
            for l in 0..L {
                increment[j][l] = (k1[j][l] + (k2[j][l] + k3[j][l]) * 2.0 + k4[j][l]) * sixth;
                x[j][l] += increment[j][l];
            }
        }
        let (sd, cd) = sin_cos_small(&increment[2]);
        (b.sin, b.cos) = rotate(&b.sin, &b.cos, &sd, &cd);
    }
}
