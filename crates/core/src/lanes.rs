//! One body of model code for one robot and for a block of robots: the [`Real`]
//! number trait, implemented by `f64` (one robot) and by [`Lanes<L>`] (`L` robots in
//! lock-step, each lane one robot), and the [`Gather`] that puts per-robot
//! parameters into lanes.
//!
//! Every model's dynamics ([`Dynamics::eval`](crate::Dynamics::eval)), every
//! integrator and every controller is written once against [`Real`]. The same source
//! then runs on a scalar `f64` (single steps, `derivative`, the Python `step`) and on
//! an `L`-lane block inside batched rollouts, where LLVM turns each lane loop into
//! SIMD instructions of the instruction set the rollout engine selected at run time.
//! This is the style of simba's `SimdRealField` (one generic body for `f64` and
//! `f64x4`/`f64x8`, in which rapier's SIMD solver is written); the lane type here is
//! the project's own so that it can guarantee what simba does not promise:
//!
//! - **Bit-identical across instruction sets.** Lane arithmetic uses only `+ − × ÷`,
//!   `sqrt`, comparisons and bit operations, never a fused multiply-add, so AVX-512,
//!   AVX2 and SSE2 builds of a rollout give the same bits, and so do lane widths 1,
//!   8 and 16 (a rollout runs a robot alone in its chunk in a block of one lane).
//! - **Transcendentals with a stated accuracy.** [`Real::sin_cos`],
//!   [`Real::exp`] and [`Real::exp_m1`] on lanes are fdlibm's algorithms in vector
//!   form (≤ 2 ulp against glibc over the whole range, tested); functions without a
//!   vector form here ([`Real::atan2`], [`Real::hypot`], …) are evaluated lane by
//!   lane with the C library, so they are exact to libm and still identical across
//!   instruction sets.
//!
//! In the rollout engine's AVX-512 block loop the eight lanes are one register
//! (a crate-private type, `lanes::avx512::Zmm`), whose arithmetic, comparisons and
//! selects are AVX-512 instructions rather than lane loops left to LLVM's
//! vectoriser, which splits the lanes of a long model body into pieces of two and
//! four (measured on the UAV emulator's table search: 1.8× faster in one register).
//! It gives the same bits as `Lanes<8>` (tested on every model).
//!
//! On `f64` every function is the standard library's, so the scalar path is the
//! textbook evaluation and the lane path agrees with it to rounding (the rollout
//! tests bound the difference by 1e-12 on every model).
//!
//! # Writing model code against `Real`
//! Arithmetic between two `R` and between an `R` and an `f64` on the right works as
//! usual (`x * 2.0 + p`); a literal on the left needs [`Real::splat`]. Branches become
//! lane selects: `R::select(x.gt(R::splat(0.0)), a, b)` rather than `if`. Anything
//! with no lane form can be written per lane with [`Real::map`] / [`Real::zip_map`]
//! (correct, but scalar speed for that expression).
//!
//! ```
//! use diffdrive_core::lanes::{Lanes, Real};
//!
//! // A damped pendulum's derivative, written once.
//! fn pendulum<R: Real>(gain: R, damping: R, angle: R, rate: R) -> [R; 2] {
//!     [rate, -gain * angle.sin() - damping * rate]
//! }
//! let one = pendulum(9.81, 0.1, 0.3, 0.0);
//! let eight = pendulum(Lanes::<8>::splat(9.81), Lanes::splat(0.1), Lanes::splat(0.3), Lanes::splat(0.0));
//! assert!((eight[1].lane(5) - one[1]).abs() < 1e-15);
//! ```

// Lane loops index several same-length arrays at once; that is the shape LLVM
// vectorises, which iterator chains over zipped arrays obscure.
#![allow(clippy::needless_range_loop)]
// The constants below are fdlibm's, with the digits fdlibm publishes.
#![allow(clippy::excessive_precision)]

#[cfg(any(zmm_lanes, ymm_lanes))]
#[macro_use]
mod register;
#[cfg(ymm_lanes)]
pub(crate) mod avx2;
#[cfg(zmm_lanes)]
pub(crate) mod avx512;

use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// A real number type the models are written in: `f64` (one robot) or [`Lanes<L>`]
/// (`L` robots, lane-wise). See the [module docs](self).
///
/// All operations are lane-wise. Units are those of the quantity the value holds.
pub trait Real:
    Copy
    + Send
    + Sync
    + Debug
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// Lane-wise truth values, from comparisons; consumed by [`select`](Real::select).
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Number of lanes (1 for `f64`).
    const LANES: usize;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lane `l` is `f(l)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// The value of lane `l` (`l < LANES`).
    fn lane(self, l: usize) -> f64;
    /// Set lane `l` (`l < LANES`) to `v`.
    fn set_lane(&mut self, l: usize, v: f64);
    /// The lanes in order into `out[..LANES]`: `out[l] = self.lane(l)`, for moving
    /// whole blocks of values (the rollout engine's transposes). The register
    /// types store all lanes at once; lane by lane, LLVM rebuilt an AVX-512
    /// register from eight pieces before each transpose.
    ///
    /// # Panics
    /// If `out` holds fewer than [`LANES`](Real::LANES) values.
    #[inline(always)]
    fn store_lanes(self, out: &mut [f64]) {
        for (l, o) in out[..Self::LANES].iter_mut().enumerate() {
            *o = self.lane(l);
        }
    }
    /// `f` applied to each lane (scalar speed; for functions with no lane form).
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    /// `f` applied to each pair of lanes.
    fn zip_map(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self;

    /// `(sin x, cos x)`, x in rad. Lanes: ≤ 2 ulp for every `x` (fdlibm kernel).
    fn sin_cos(self) -> (Self, Self);
    /// `sin x`.
    #[inline(always)]
    fn sin(self) -> Self {
        self.sin_cos().0
    }
    /// `cos x`.
    #[inline(always)]
    fn cos(self) -> Self {
        self.sin_cos().1
    }
    /// `(sin, cos)` of the angle `to`, given `(sin, cos)` of a nearby angle `from`.
    /// On `f64` it is `to.sin_cos()`; on lanes it rotates `from_trig` by the small
    /// angle `to − from` (a short series and the angle-addition identities), which
    /// is how the integrators carry a heading's sine and cosine across stages and
    /// steps without a full `sin_cos` each time.
    fn turn_to(to: Self, from: Self, from_trig: SinCos<Self>) -> SinCos<Self>;
    /// As [`turn_to`](Real::turn_to), for angles expected to be within about `1e-5`
    /// rad of each other (e.g. RK4's last stage heading and the step's result): on
    /// lanes, `sin ε ≈ ε`, `cos ε ≈ 1 − ε²/2` for each lane with `|ε| ≤ 2⁻¹⁷`
    /// (the omitted terms below 2⁻⁵³), [`turn_to`](Real::turn_to) for the others.
    #[inline(always)]
    fn turn_to_near(to: Self, from: Self, from_trig: SinCos<Self>) -> SinCos<Self> {
        Self::turn_to(to, from, from_trig)
    }

    /// `|x|`.
    fn abs(self) -> Self;
    /// `√x` (correctly rounded on every instruction set).
    fn sqrt(self) -> Self;
    /// `eˣ`. On `f64` the C library's; on lanes fdlibm's algorithm in vector form,
    /// ≤ 2 ulp for every `x`.
    #[inline(always)]
    fn exp(self) -> Self {
        self.map(f64::exp)
    }
    /// `eˣ − 1`, accurate near 0. On `f64` the C library's; on lanes fdlibm's
    /// algorithm in vector form, ≤ 2 ulp for every `x`.
    #[inline(always)]
    fn exp_m1(self) -> Self {
        self.map(f64::exp_m1)
    }
    /// `atan x` in rad. On `f64` the C library's; on lanes fdlibm's algorithm in
    /// vector form, ≤ 2 ulp for every `x`.
    #[inline(always)]
    fn atan(self) -> Self {
        self.map(f64::atan)
    }
    /// `atan2(self, x)` in rad, `(−π, π]`. On `f64` the C library's; on lanes
    /// fdlibm's algorithm in vector form (≤ 2 ulp), the C library's for lanes with a
    /// zero, infinite or NaN argument or a ratio beyond `2^±59`.
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        self.zip_map(x, f64::atan2)
    }
    /// `√(x² + y²)` without overflow. On `f64` the C library's; on lanes
    /// `√(x² + y²)` evaluated directly (≤ 2 ulp) where neither square can overflow
    /// or underflow, the C library's elsewhere.
    #[inline(always)]
    fn hypot(self, other: Self) -> Self {
        self.zip_map(other, f64::hypot)
    }
    /// The smaller of the two (the other when one is NaN, as `f64::min`).
    fn min(self, other: Self) -> Self;
    /// The larger of the two (the other when one is NaN, as `f64::max`).
    fn max(self, other: Self) -> Self;
    /// `x` limited to `[lo, hi]`; NaN stays NaN (as `f64::clamp`).
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        let (lo, hi) = (Self::splat(lo), Self::splat(hi));
        Self::select(self.lt(lo), lo, Self::select(self.gt(hi), hi, self))
    }
    /// `+1`, `−1` or `0` by the sign of `x` (0 for ±0 and NaN).
    #[inline(always)]
    fn sign(self) -> Self {
        let zero = Self::splat(0.0);
        Self::select(
            self.gt(zero),
            Self::splat(1.0),
            Self::select(self.lt(zero), Self::splat(-1.0), zero),
        )
    }

    /// `self < other`, lane-wise.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self > other`, lane-wise.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self <= other`, lane-wise.
    fn le(self, other: Self) -> Self::Mask;
    /// `self >= other`, lane-wise.
    fn ge(self, other: Self) -> Self::Mask;
    /// Lanes that are neither NaN nor infinite.
    fn is_finite(self) -> Self::Mask;
    /// `if mask { a } else { b }`, lane-wise.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
}

/// The sine and cosine of one angle (e.g. a robot's heading ψ), carried together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinCos<R> {
    /// `sin ψ`.
    pub sin: R,
    /// `cos ψ`.
    pub cos: R,
}

impl<R: Real> SinCos<R> {
    /// `(sin, cos)` of `angle` (rad).
    #[inline(always)]
    pub fn of(angle: R) -> Self {
        let (sin, cos) = angle.sin_cos();
        Self { sin, cos }
    }
    /// NaN in every lane: what a model without a heading receives.
    #[inline(always)]
    pub fn none() -> Self {
        Self {
            sin: R::splat(f64::NAN),
            cos: R::splat(f64::NAN),
        }
    }
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
    #[inline(always)]
    fn zip_map(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        f(self, other)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn turn_to(to: Self, _: Self, _: SinCos<Self>) -> SinCos<Self> {
        SinCos::of(to)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn ge(self, other: Self) -> bool {
        self >= other
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask { a } else { b }
    }
}

/// `L` values of `f64`, one per robot of a block, operated on lane-wise.
///
/// `#[repr(transparent)]` over `[f64; L]`; every operation is a loop over the lanes
/// that LLVM vectorises for the instruction set of the function it is inlined into.
#[derive(Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const L: usize>(pub [f64; L]);

impl<const L: usize> Debug for Lanes<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.0.iter()).finish()
    }
}

impl<const L: usize> Default for Lanes<L> {
    fn default() -> Self {
        Self([0.0; L])
    }
}

/// Lane-wise truth values of a [`Lanes<L>`] comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(transparent)]
pub struct LaneMask<const L: usize>(pub [bool; L]);

impl<const L: usize> LaneMask<L> {
    /// Whether any lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        let mut any = false;
        for l in 0..L {
            any |= self.0[l];
        }
        any
    }
}

macro_rules! mask_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const L: usize> $trait for LaneMask<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                let mut m = [false; L];
                for l in 0..L {
                    m[l] = self.0[l] $op other.0[l];
                }
                Self(m)
            }
        }
    };
}
mask_op!(BitAnd, bitand, &);
mask_op!(BitOr, bitor, |);

impl<const L: usize> Not for LaneMask<L> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        let mut m = self.0;
        for b in &mut m {
            *b = !*b;
        }
        Self(m)
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $op:tt) => {
        impl<const L: usize> $trait for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                let mut r = [0.0; L];
                for l in 0..L {
                    r[l] = self.0[l] $op other.0[l];
                }
                Self(r)
            }
        }
        impl<const L: usize> $trait<f64> for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: f64) -> Self {
                let mut r = [0.0; L];
                for l in 0..L {
                    r[l] = self.0[l] $op other;
                }
                Self(r)
            }
        }
        impl<const L: usize> $trait<Lanes<L>> for f64 {
            type Output = Lanes<L>;
            #[inline(always)]
            fn $method(self, other: Lanes<L>) -> Lanes<L> {
                let mut r = [0.0; L];
                for l in 0..L {
                    r[l] = self $op other.0[l];
                }
                Lanes(r)
            }
        }
        impl<const L: usize> $assign for Lanes<L> {
            #[inline(always)]
            fn $assign_method(&mut self, other: Self) {
                for l in 0..L {
                    self.0[l] = self.0[l] $op other.0[l];
                }
            }
        }
    };
}
lane_op!(Add, add, AddAssign, add_assign, +);
lane_op!(Sub, sub, SubAssign, sub_assign, -);
lane_op!(Mul, mul, MulAssign, mul_assign, *);
lane_op!(Div, div, DivAssign, div_assign, /);

/// `[expr(l) for l in 0..L]` as a plain lane loop (which LLVM keeps in registers and
/// vectorises; `std::array::from_fn` and `array::map` may stay out of line).
macro_rules! lanes {
    ($l:ident, $L:expr, $e:expr) => {{
        let mut r = [0.0; $L];
        for $l in 0..$L {
            r[$l] = $e;
        }
        r
    }};
}

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(lanes!(l, L, -self.0[l]))
    }
}

macro_rules! lane_cmp {
    ($method:ident, $op:tt) => {
        #[inline(always)]
        fn $method(self, other: Self) -> LaneMask<L> {
            let mut m = [false; L];
            for l in 0..L {
                m[l] = self.0[l] $op other.0[l];
            }
            LaneMask(m)
        }
    };
}

impl<const L: usize> Real for Lanes<L> {
    type Mask = LaneMask<L>;
    const LANES: usize = L;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; L])
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        Self(lanes!(l, L, f(l)))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn set_lane(&mut self, l: usize, v: f64) {
        self.0[l] = v;
    }
    #[inline(always)]
    fn store_lanes(self, out: &mut [f64]) {
        out[..L].copy_from_slice(&self.0);
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self(lanes!(l, L, f(self.0[l])))
    }
    #[inline(always)]
    fn zip_map(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self(lanes!(l, L, f(self.0[l], other.0[l])))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = sin_cos(&self.0);
        (Self(s), Self(c))
    }
    #[inline(always)]
    fn exp(self) -> Self {
        Self(with_series(&self.0, |x| 1.0 + exp_m1_series(x), exp))
    }
    #[inline(always)]
    fn atan(self) -> Self {
        Self(atan(&self.0))
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        Self(atan2(&self.0, &x.0))
    }
    #[inline(always)]
    fn hypot(self, other: Self) -> Self {
        Self(hypot(&self.0, &other.0))
    }
    #[inline(always)]
    fn exp_m1(self) -> Self {
        Self(with_series(&self.0, exp_m1_series, exp_m1))
    }
    #[inline(always)]
    fn turn_to(to: Self, from: Self, from_trig: SinCos<Self>) -> SinCos<Self> {
        let delta = to - from;
        let (sd, cd) = sin_cos_small(&delta.0);
        let mut s = [0.0; L];
        let mut c = [0.0; L];
        for l in 0..L {
            let (fs, fc) = (from_trig.sin.0[l], from_trig.cos.0[l]);
            s[l] = fs * cd[l] + fc * sd[l];
            c[l] = fc * cd[l] - fs * sd[l];
        }
        SinCos {
            sin: Self(s),
            cos: Self(c),
        }
    }
    #[inline(always)]
    fn turn_to_near(to: Self, from: Self, from_trig: SinCos<Self>) -> SinCos<Self> {
        let e = to - from;
        let mut s = [0.0; L];
        let mut c = [0.0; L];
        let mut far = false;
        for l in 0..L {
            far |= beyond(e.0[l], NEAR_LIMIT);
            let (sd, cd) = (e.0[l], 1.0 - 0.5 * e.0[l] * e.0[l]);
            let (fs, fc) = (from_trig.sin.0[l], from_trig.cos.0[l]);
            s[l] = fs * cd + fc * sd;
            c[l] = fc * cd - fs * sd;
        }
        if far {
            // Lane by lane, so that no lane's result depends on its neighbours (and so
            // on how robots are grouped into blocks).
            let full = Self::turn_to(to, from, from_trig);
            for l in 0..L {
                if beyond(e.0[l], NEAR_LIMIT) {
                    s[l] = full.sin.0[l];
                    c[l] = full.cos.0[l];
                }
            }
        }
        SinCos {
            sin: Self(s),
            cos: Self(c),
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(lanes!(l, L, self.0[l].abs()))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(lanes!(l, L, self.0[l].sqrt()))
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        Self(lanes!(l, L, f64::min(self.0[l], other.0[l])))
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        Self(lanes!(l, L, f64::max(self.0[l], other.0[l])))
    }
    lane_cmp!(lt, <);
    lane_cmp!(gt, >);
    lane_cmp!(le, <=);
    lane_cmp!(ge, >=);
    #[inline(always)]
    fn is_finite(self) -> LaneMask<L> {
        let mut m = [false; L];
        for l in 0..L {
            m[l] = self.0[l].is_finite();
        }
        LaneMask(m)
    }
    #[inline(always)]
    fn select(mask: LaneMask<L>, a: Self, b: Self) -> Self {
        let mut r = [0.0; L];
        for l in 0..L {
            r[l] = if mask.0[l] { a.0[l] } else { b.0[l] };
        }
        Self(r)
    }
}

/// The most lanes a [`Gather`] (and so a rollout block) holds.
pub const MAX_LANES: usize = 16;

/// Which model each lane of a block holds: what a model's
/// [`Dynamics::params`](crate::Dynamics::params) reads its per-lane parameters from.
///
/// Lane `l` holds model [`model(l)`](Self::model), and nothing else: a `Gather`
/// does not say which robots the lanes are, so a model's parameters are a function
/// of its models alone. With one model [`shared`](Self::shared) by a batch, every
/// block's parameters are the same, and rollouts gather them once per chunk of
/// robots. Quantities that differ from robot to robot belong in per-robot models
/// (one per robot), or in a [`Controller`](crate::Controller)'s parameters, which
/// are given the robots' indices. A model built from other models gathers their
/// parameters through [`map`](Self::map) (e.g. a PWM drive reads its inner coupled
/// drive's parameters with `CoupledDrive::params(&g.map(|m| m.drive()))`).
#[derive(Debug)]
pub struct Gather<'a, M> {
    models: [Option<&'a M>; MAX_LANES],
    lanes: usize,
    shared: bool,
}

impl<M> Clone for Gather<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Gather<'_, M> {}

impl<'a, M> Gather<'a, M> {
    /// Lanes holding robots `robots` (at most [`MAX_LANES`]), whose models are
    /// `models[robot]` when `models` has one per robot, or `models[0]` for all when
    /// it has one.
    ///
    /// # Panics
    /// If `models` is empty, `robots` has more than [`MAX_LANES`] entries, or a robot
    /// index is beyond `models` (with more than one model).
    pub fn new(models: &'a [M], robots: &[usize]) -> Self {
        assert!(!models.is_empty(), "Gather needs at least one model");
        assert!(robots.len() <= MAX_LANES, "at most {MAX_LANES} lanes");
        let shared = models.len() == 1;
        let mut g = Self {
            models: [None; MAX_LANES],
            lanes: robots.len(),
            shared,
        };
        for (l, &n) in robots.iter().enumerate() {
            g.models[l] = Some(if shared { &models[0] } else { &models[n] });
        }
        g
    }
    /// One model in one lane (robot 0): the scalar path.
    pub fn one(model: &'a M) -> Self {
        Self::new(std::slice::from_ref(model), &[0])
    }
    /// The same lanes with each model replaced by a part of it.
    pub fn map<N>(&self, part: impl Fn(&'a M) -> &'a N) -> Gather<'a, N> {
        Gather {
            models: self.models.map(|m| m.map(&part)),
            lanes: self.lanes,
            shared: self.shared,
        }
    }
    /// Number of lanes.
    #[inline(always)]
    pub fn lanes(&self) -> usize {
        self.lanes
    }
    /// The model of lane `l`.
    ///
    /// # Panics
    /// If `l` is not below [`lanes`](Self::lanes).
    #[inline(always)]
    pub fn model(&self, l: usize) -> &'a M {
        self.models[..self.lanes][l].expect("every live lane has a model")
    }
    /// Whether every lane reads one shared model.
    #[inline(always)]
    pub fn shared(&self) -> bool {
        self.shared
    }
    /// A parameter `f(model)` of each lane's model, as lanes of `R`.
    ///
    /// # Panics
    /// If `R::LANES` differs from [`lanes`](Self::lanes).
    #[inline(always)]
    pub fn get<R: Real>(&self, f: impl Fn(&M) -> f64) -> R {
        assert_eq!(R::LANES, self.lanes, "lane count mismatch");
        if R::LANES == 1 {
            // A parameter is a constant (also for dual numbers, whose `from_fn`
            // marks a lane-by-lane value as having no known derivative).
            return R::splat(f(self.model(0)));
        }
        R::from_fn(|l| f(self.model(l)))
    }
}

/// `f(l)` for each lane `l`, transposed into `N` values of `R`: the escape hatch for
/// scalar code (a table lookup, a library call) inside a model written against
/// [`Real`]. Correct on every number type, at scalar speed.
///
/// ```
/// use diffdrive_core::lanes::{per_lane, Lanes, Real};
/// let x = Lanes::<4>([0.0, 1.0, 2.0, 3.0]);
/// let [square, cube]: [Lanes<4>; 2] = per_lane(|l| {
///     let v = x.lane(l);
///     [v * v, v * v * v]
/// });
/// assert_eq!((square.lane(3), cube.lane(2)), (9.0, 8.0));
/// ```
#[inline(always)]
pub fn per_lane<R: Real, const N: usize>(mut f: impl FnMut(usize) -> [f64; N]) -> [R; N] {
    let mut out = [R::splat(0.0); N];
    for l in 0..R::LANES {
        let v = f(l);
        for j in 0..N {
            out[j].set_lane(l, v[j]);
        }
    }
    out
}

/// `[f64; L]` lane blocks for the math below.
type V<const L: usize> = [f64; L];

/// `π/4`: the range of the sin/cos kernels.
const FRAC_PI_4: f64 = std::f64::consts::FRAC_PI_4;
/// Largest `|x|` reduced in vector code: `2^19 π/2`, so that `n·PIO2_1` and
/// `n·PIO2_2` are exact products (33-bit constants times a ≤ 20-bit `n`).
const MAX_REDUCED: f64 = 823_549.655_631_898_3;
/// `1.5·2^52`: adding it rounds to the nearest integer and leaves that integer in
/// the low mantissa bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
// π/2 split as in fdlibm's `__ieee754_rem_pio2`: 33 + 33 bits, then the tail.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
// fdlibm's minimax coefficients for sin and cos on [−π/4, π/4] (< 1 ulp).
const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `|x| > limit`, or `x` is NaN.
// The negated comparison is the point: it is true for NaN as well.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline(always)]
fn beyond(x: f64, limit: f64) -> bool {
    !(x.abs() <= limit)
}

/// `(sin x, cos x)` for `|x| ≤ π/4` (fdlibm's `__kernel_sin`/`__kernel_cos` with no
/// tail), < 1 ulp.
#[inline(always)]
fn kernel(x: f64) -> (f64, f64) {
    let z = x * x;
    let w = z * z;
    let rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let sin = x + z * x * (S1 + z * rs);
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let cos = one_minus + (((1.0 - one_minus) - hz) + z * rc);
    (sin, cos)
}

/// `(sin x, cos x)` lane-wise for any `x`, within 2 ulp of the correctly rounded
/// values: Cody–Waite reduction by π/2 (two rounds, as fdlibm) for
/// `|x| ≤ 2^19 π/2` in vector code, the C library for larger, NaN or infinite lanes.
/// (Arguments within ~1e-18 of a multiple of π/2, which only large `|x|` can be,
/// lose relative accuracy, keeping an absolute error below 1e-30.)
#[inline(always)]
fn sin_cos<const L: usize>(x: &V<L>) -> (V<L>, V<L>) {
    let mut sin = [0.0; L];
    let mut cos = [0.0; L];
    let mut outside = false;
    for l in 0..L {
        let xl = x[l];
        outside |= beyond(xl, MAX_REDUCED);
        let shifted = xl * std::f64::consts::FRAC_2_PI + ROUNDER;
        let quadrant = shifted.to_bits();
        let n = shifted - ROUNDER;
        let r1 = xl - n * PIO2_1;
        let w = n * PIO2_2;
        let r = r1 - w;
        let tail = n * PIO2_2T - ((r1 - r) - w);
        let (s, c) = kernel(r - tail);
        let (s, c) = if quadrant & 1 == 0 { (s, c) } else { (c, s) };
        sin[l] = f64::from_bits(s.to_bits() ^ ((quadrant & 2) << 62));
        cos[l] = f64::from_bits(c.to_bits() ^ ((quadrant.wrapping_add(1) & 2) << 62));
    }
    if outside {
        for l in 0..L {
            if beyond(x[l], MAX_REDUCED) {
                (sin[l], cos[l]) = x[l].sin_cos();
            }
        }
    }
    (sin, cos)
}

/// Largest `|ε|` for [`Real::turn_to_near`]'s two-term series: `ε³/6` and `ε⁴/24`
/// are below 2⁻⁵³ there.
const NEAR_LIMIT: f64 = 1.0 / 131_072.0;

/// Largest `|x|` for [`taylor`]: the first omitted terms, `x⁹/9!` and `x¹⁰/10!`,
/// are below 2^-60 relative there.
const TAYLOR_LIMIT: f64 = 1.0 / 32.0;

/// `(sin x, cos x)` for `|x| ≤ 1/32` by their Taylor series to `x⁷` and `x⁸`
/// (< 1 ulp): the per-stage heading increments of the integrators are this small.
#[inline(always)]
fn taylor(x: f64) -> (f64, f64) {
    let z = x * x;
    let sin = x + x * z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0)));
    let cos = 1.0 + z * (-0.5 + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40320.0))));
    (sin, cos)
}

/// `(sin x, cos x)` lane-wise, fastest for `|x| ≤ 1/32` (a short series), then for
/// `|x| ≤ π/4` (the kernel alone, no reduction); lanes beyond take [`sin_cos`], so
/// any `x` is handled.
#[inline(always)]
fn sin_cos_small<const L: usize>(x: &V<L>) -> (V<L>, V<L>) {
    let mut sin = [0.0; L];
    let mut cos = [0.0; L];
    let mut outside = false;
    for l in 0..L {
        outside |= beyond(x[l], TAYLOR_LIMIT);
        (sin[l], cos[l]) = taylor(x[l]);
    }
    if outside {
        let mut far = false;
        for l in 0..L {
            far |= beyond(x[l], FRAC_PI_4);
            if beyond(x[l], TAYLOR_LIMIT) {
                (sin[l], cos[l]) = kernel(x[l]);
            }
        }
        if far {
            let (s, c) = sin_cos(x);
            for l in 0..L {
                if beyond(x[l], FRAC_PI_4) {
                    sin[l] = s[l];
                    cos[l] = c[l];
                }
            }
        }
    }
    (sin, cos)
}

// ln 2 split as in fdlibm's `__ieee754_exp` and `expm1`: 32 significant bits (so
// `k·LN2_HI` is exact for |k| < 2^21), then the rest.
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
const INV_LN2: f64 = std::f64::consts::LOG2_E;
// fdlibm's minimax coefficients of `__ieee754_exp` on [−ln2/2, ln2/2] (< 1 ulp).
const P1: f64 = 1.666_666_666_666_660_190_37e-1;
const P2: f64 = -2.777_777_777_701_559_338_42e-3;
const P3: f64 = 6.613_756_321_437_934_361_17e-5;
const P4: f64 = -1.653_390_220_546_525_153_90e-6;
const P5: f64 = 4.138_136_797_057_238_460_39e-8;
// fdlibm's coefficients of `expm1` on [−ln2/2, ln2/2] (< 1 ulp).
const Q1: f64 = -3.333_333_333_333_313_164_28e-2;
const Q2: f64 = 1.587_301_587_254_814_601_65e-3;
const Q3: f64 = -7.936_507_578_674_879_424_73e-5;
const Q4: f64 = 4.008_217_827_329_362_395_52e-6;
const Q5: f64 = -2.010_992_181_836_243_713_26e-7;
/// `ln(f64::MAX)`: above it `eˣ` overflows to infinity.
const EXP_OVERFLOW: f64 = 7.097_827_128_933_839_730_96e2;
/// Below it `eˣ` is under half the smallest subnormal and rounds to 0.
const EXP_UNDERFLOW: f64 = -7.451_332_191_019_411_084_20e2;
/// `−56 ln 2`: below it `eˣ − 1` rounds to −1.
const EXP_M1_FLOOR: f64 = -3.881_624_211_135_693_732_74e1;

/// `2^k` for an integer-valued `k` in `[−1022, 1023]`, built from its exponent bits
/// (any other `k` gives some finite value or infinity, no trap).
#[inline(always)]
fn pow2(k: f64) -> f64 {
    let k_bits = (k + ROUNDER).to_bits().wrapping_sub(ROUNDER.to_bits());
    f64::from_bits(k_bits.wrapping_add(1023) << 52)
}

/// `y·2^k` lane-wise for integer-valued `k` in `[−1076, 1025]`: two exact
/// power-of-two factors, so that a product in the subnormal range is rounded once.
#[inline(always)]
fn scale<const L: usize>(y: &V<L>, k: &V<L>) -> V<L> {
    let half = lanes!(l, L, (k[l] * 0.5 + ROUNDER) - ROUNDER);
    lanes!(l, L, y[l] * pow2(half[l]) * pow2(k[l] - half[l]))
}

/// `x = k ln2 + r` lane-wise, `k` the nearest integer to `x/ln2` and `|r| ≤ ln2/2`
/// (up to rounding), with `x` first clamped to `[lo, hi]` (NaN stays NaN): `(k, hi,
/// lo)` with `r = hi − lo` and `k·LN2_HI` exact.
#[inline(always)]
fn reduce_ln2<const L: usize>(x: &V<L>, lo: f64, hi: f64) -> (V<L>, V<L>, V<L>) {
    let xc = lanes!(l, L, x[l].clamp(lo, hi));
    let k = lanes!(l, L, (xc[l] * INV_LN2 + ROUNDER) - ROUNDER);
    let high = lanes!(l, L, xc[l] - k[l] * LN2_HI);
    let low = lanes!(l, L, k[l] * LN2_LO);
    (k, high, low)
}

/// Largest `|x|` for [`exp_m1_series`]: the first omitted term, `x⁹/9!`, is below
/// 2⁻⁵⁸ of `x` there. The exponentials of a first-order system over one step of an
/// accurate integration (`λ dt ≪ 1`) have arguments this small.
const EXP_SERIES_LIMIT: f64 = 1.0 / 32.0;

/// `eˣ − 1` for `|x| ≤ 1/32` by its Taylor series to `x⁸` (< 1 ulp: `x` times a
/// factor within 2 % of 1, so `±0` keeps its sign).
#[inline(always)]
fn exp_m1_series(x: f64) -> f64 {
    let tail = 1.0 / 2.0
        + x * (1.0 / 6.0
            + x * (1.0 / 24.0
                + x * (1.0 / 120.0
                    + x * (1.0 / 720.0 + x * (1.0 / 5040.0 + x * (1.0 / 40320.0))))));
    x * (1.0 + x * tail)
}

/// `series` of each lane with `|x| ≤` [`EXP_SERIES_LIMIT`], `full` of the others
/// (and of NaN lanes); `full` runs only when the block has such a lane, and each
/// lane's result depends on its own argument alone.
#[inline(always)]
fn with_series<const L: usize>(
    x: &V<L>,
    series: impl Fn(f64) -> f64,
    full: impl Fn(&V<L>) -> V<L>,
) -> V<L> {
    let mut r = [0.0; L];
    let mut outside = false;
    for l in 0..L {
        outside |= beyond(x[l], EXP_SERIES_LIMIT);
        r[l] = series(x[l]);
    }
    if outside {
        let f = full(x);
        for l in 0..L {
            if beyond(x[l], EXP_SERIES_LIMIT) {
                r[l] = f[l];
            }
        }
    }
    r
}

// The two functions below are written a statement per lane loop, as the arithmetic
// operators of `Lanes` are: LLVM unrolls each short loop and the SLP vectoriser
// turns it into vector instructions. (A whole kernel inside one lane loop was
// unrolled into scalar code when the loop was small enough, as `exp`'s is.)

/// `eˣ` lane-wise as fdlibm's `__ieee754_exp` computes it (< 1 ulp), without
/// branches: `x = k ln2 + r`, a rational approximation of `eʳ`, then `2^k`. Infinite
/// beyond [`EXP_OVERFLOW`], 0 below [`EXP_UNDERFLOW`], NaN for NaN.
#[inline(always)]
fn exp<const L: usize>(x: &V<L>) -> V<L> {
    // Clamped so that k stays within `scale`'s range.
    let (k, hi, lo) = reduce_ln2(x, EXP_UNDERFLOW - 1.0, EXP_OVERFLOW + 1.0);
    let r = lanes!(l, L, hi[l] - lo[l]);
    let t = lanes!(l, L, r[l] * r[l]);
    let c = lanes!(
        l,
        L,
        r[l] - t[l] * (P1 + t[l] * (P2 + t[l] * (P3 + t[l] * (P4 + t[l] * P5))))
    );
    let y = lanes!(l, L, 1.0 - ((lo[l] - (r[l] * c[l]) / (2.0 - c[l])) - hi[l]));
    // Beyond the thresholds the clamped argument's 2^k overflows to infinity or
    // underflows to 0 by itself.
    scale(&y, &k)
}

/// `eˣ − 1` lane-wise as fdlibm's `expm1` computes it (< 1 ulp, full relative
/// accuracy near 0), every case evaluated and the one for `k` selected: `x = k ln2
/// + r`, a rational approximation of `eʳ − 1` with the reduction's error `c`
/// carried, then the case of `k` that keeps the subtraction of 1 exact. Infinite
/// beyond [`EXP_OVERFLOW`], −1 below [`EXP_M1_FLOOR`], NaN for NaN.
#[inline(always)]
fn exp_m1<const L: usize>(x: &V<L>) -> V<L> {
    let (k, hi, lo) = reduce_ln2(x, EXP_M1_FLOOR - 1.0, EXP_OVERFLOW + 1.0);
    let r = lanes!(l, L, hi[l] - lo[l]);
    let c = lanes!(l, L, (hi[l] - r[l]) - lo[l]);
    let hfx = lanes!(l, L, 0.5 * r[l]);
    let hxs = lanes!(l, L, r[l] * hfx[l]);
    let h = hxs;
    let r1 = lanes!(
        l,
        L,
        1.0 + h[l] * (Q1 + h[l] * (Q2 + h[l] * (Q3 + h[l] * (Q4 + h[l] * Q5))))
    );
    let t = lanes!(l, L, 3.0 - r1[l] * hfx[l]);
    let e = lanes!(l, L, hxs[l] * ((r1[l] - t[l]) / (6.0 - r[l] * t[l])));
    // k = 0: no reduction (c = 0).
    let unreduced = lanes!(l, L, r[l] - (r[l] * e[l] - hxs[l]));
    let e = lanes!(l, L, (r[l] * (e[l] - c[l]) - c[l]) - hxs[l]);
    let k_minus_one = lanes!(l, L, 0.5 * (r[l] - e[l]) - 0.5);
    let k_one = lanes!(l, L, {
        let below = -2.0 * (e[l] - (r[l] + 0.5));
        let above = 1.0 + 2.0 * (r[l] - e[l]);
        if r[l] < -0.25 { below } else { above }
    });
    let far = lanes!(l, L, 1.0 - (e[l] - r[l]));
    let far = scale(&far, &k);
    let far = lanes!(l, L, far[l] - 1.0);
    let up_to_19 = lanes!(l, L, (1.0 - pow2(-k[l])) - (e[l] - r[l]));
    let up_to_56 = lanes!(l, L, (r[l] - (e[l] + pow2(-k[l]))) + 1.0);
    let near = lanes!(
        l,
        L,
        if k[l] < 20.0 {
            up_to_19[l]
        } else {
            up_to_56[l]
        }
    );
    let near = scale(&near, &k);
    lanes!(l, L, {
        let kl = k[l];
        let m = if kl <= -2.0 || kl > 56.0 {
            far[l]
        } else {
            near[l]
        };
        let m = if kl == 1.0 { k_one[l] } else { m };
        let m = if kl == -1.0 { k_minus_one[l] } else { m };
        // Beyond the thresholds the clamped argument's case `far` gives infinity
        // or −1 by itself.
        if kl == 0.0 { unreduced[l] } else { m }
    })
}

// fdlibm's `atan`: atan of the reduction points 0.5, 1, 1.5 and ∞, split in two.
const ATAN_HI: [f64; 4] = [
    4.636_476_090_008_060_935_15e-1,
    std::f64::consts::FRAC_PI_4,
    9.827_937_232_473_290_540_82e-1,
    std::f64::consts::FRAC_PI_2,
];
const ATAN_LO: [f64; 4] = [
    2.269_877_745_296_168_709_24e-17,
    3.061_616_997_868_383_017_93e-17,
    1.390_331_103_123_099_845_16e-17,
    6.123_233_995_736_766_035_87e-17,
];
// fdlibm's coefficients of `atan` on [−7/16, 7/16] (< 1 ulp).
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-1,
    -1.999_999_999_987_648_324_76e-1,
    1.428_571_427_250_346_637_11e-1,
    -1.111_111_040_546_235_578_80e-1,
    9.090_887_133_436_506_561_96e-2,
    -7.691_876_205_044_829_994_95e-2,
    6.661_073_137_387_531_206_69e-2,
    -5.833_570_133_790_573_486_45e-2,
    4.976_877_994_615_932_360_17e-2,
    -3.653_157_274_421_691_552_70e-2,
    1.628_582_011_536_578_236_23e-2,
];
/// `2^66`: from here on `atan x` rounds to `π/2`.
const ATAN_HUGE: f64 = 7.378_697_629_483_821e19;

/// `atan x` lane-wise as fdlibm computes it (< 1 ulp), without branches: `|x|` is
/// mapped into `[−7/16, 7/16]` by one of four Möbius transformations (chosen per
/// lane, one division), a polynomial in `t²` gives `atan t`, and the transform's
/// `atan` is added back in two parts. Odd; NaN for NaN.
#[inline(always)]
fn atan<const L: usize>(x: &V<L>) -> V<L> {
    let ax = lanes!(l, L, x[l].abs());
    // The reduction of each lane, t = num/den as fdlibm writes it, and the atan of
    // its point, selected by the lane's interval (a statement per lane loop, so
    // that each becomes vector selects).
    let mut num = ax;
    let mut den = [1.0; L];
    let mut hi = [0.0; L];
    let mut lo = [0.0; L];
    // Interval by interval, each a plain select per lane (NaN stays in the first).
    let intervals = [
        (0.4375, 2.0, -1.0, 2.0, 1.0, 0),
        (0.6875, 1.0, -1.0, 1.0, 1.0, 1),
        (1.1875, 1.0, -1.5, 1.0, 1.5, 2),
    ];
    for (from, a, b, c, d, id) in intervals {
        // t = (a |x| + b) / (c + d |x|), atan of the point (hi, lo).
        num = lanes!(l, L, if ax[l] >= from { a * ax[l] + b } else { num[l] });
        den = lanes!(l, L, if ax[l] >= from { c + d * ax[l] } else { den[l] });
        hi = lanes!(l, L, if ax[l] >= from { ATAN_HI[id] } else { hi[l] });
        lo = lanes!(l, L, if ax[l] >= from { ATAN_LO[id] } else { lo[l] });
    }
    // From 2.4375 on, t = −1/|x| about the point ∞.
    num = lanes!(l, L, if ax[l] >= 2.4375 { -1.0 } else { num[l] });
    den = lanes!(l, L, if ax[l] >= 2.4375 { ax[l] } else { den[l] });
    hi = lanes!(l, L, if ax[l] >= 2.4375 { ATAN_HI[3] } else { hi[l] });
    lo = lanes!(l, L, if ax[l] >= 2.4375 { ATAN_LO[3] } else { lo[l] });
    let t = lanes!(l, L, num[l] / den[l]);
    let z = lanes!(l, L, t[l] * t[l]);
    let w = lanes!(l, L, z[l] * z[l]);
    let s1 = lanes!(
        l,
        L,
        z[l] * (AT[0]
            + w[l] * (AT[2] + w[l] * (AT[4] + w[l] * (AT[6] + w[l] * (AT[8] + w[l] * AT[10])))))
    );
    let s2 = lanes!(
        l,
        L,
        w[l] * (AT[1] + w[l] * (AT[3] + w[l] * (AT[5] + w[l] * (AT[7] + w[l] * AT[9]))))
    );
    // hi − ((t (s1 + s2) − lo) − t); with hi = lo = 0 it is fdlibm's t − t (s1 + s2).
    lanes!(l, L, {
        let r = hi[l] - ((t[l] * (s1[l] + s2[l]) - lo[l]) - t[l]);
        let r = if ax[l] >= ATAN_HUGE {
            ATAN_HI[3] + ATAN_LO[3]
        } else {
            r
        };
        r.copysign(x[l])
    })
}

/// `π` and the rest of it, as fdlibm's `atan2` splits them.
const PI_LO: f64 = 1.224_646_799_147_353_177_2e-16;
/// Ratios `|y/x|` within `[2^−59, 2^59]` take fdlibm's main case of `atan2`.
const ATAN2_RATIO: f64 = 5.764_607_523_034_235e17;

/// `atan2(y, x)` lane-wise as fdlibm computes it for finite non-zero arguments with
/// `|y/x|` in `[2^−59, 2^59]` (`atan |y/x|` placed in the quadrant of `(x, y)`,
/// < 1 ulp); the C library's for the other lanes (zeros, infinities, NaN, extreme
/// ratios), which run only when the block has one.
#[inline(always)]
fn atan2<const L: usize>(y: &V<L>, x: &V<L>) -> V<L> {
    let ratio = lanes!(l, L, (y[l] / x[l]).abs());
    let z = atan(&ratio);
    // The quadrant of (x, y): z, −z, π − z or z − π, with π's rest carried.
    let signed = lanes!(l, L, z[l].copysign(y[l]));
    let pi_y = lanes!(l, L, std::f64::consts::PI.copysign(y[l]));
    let lo_y = lanes!(l, L, PI_LO.copysign(y[l]));
    let left = lanes!(l, L, pi_y[l] - (signed[l] - lo_y[l]));
    let mut r = lanes!(
        l,
        L,
        if x[l].is_sign_negative() {
            left[l]
        } else {
            signed[l]
        }
    );
    let mut special = false;
    for l in 0..L {
        special |= outside_ratio(ratio[l]);
    }
    if special {
        for l in 0..L {
            if outside_ratio(ratio[l]) {
                r[l] = y[l].atan2(x[l]);
            }
        }
    }
    r
}

/// `r` is not within `[2^−59, 2^59]` (or is NaN).
#[inline(always)]
fn outside_ratio(r: f64) -> bool {
    !(1.0 / ATAN2_RATIO..=ATAN2_RATIO).contains(&r)
}

/// Lanes of `hypot` whose larger magnitude is within `[2^−450, 2^450]` are computed
/// as `√(x² + y²)`: no square overflows or loses precision to underflow there.
const HYPOT_DIRECT: f64 = 2.907_354_897_182_427_6e135;

/// `√(x² + y²)` lane-wise: directly (≤ 2 ulp) where the larger magnitude is within
/// `[2^−450, 2^450]`, the C library's `hypot` for the other lanes (infinite, NaN,
/// huge or tiny), which run only when the block has one.
#[inline(always)]
fn hypot<const L: usize>(x: &V<L>, y: &V<L>) -> V<L> {
    let mut r = [0.0; L];
    let mut special = false;
    for l in 0..L {
        let big = x[l].abs().max(y[l].abs());
        special |= beyond(big, HYPOT_DIRECT) | (big < 1.0 / HYPOT_DIRECT);
        r[l] = (x[l] * x[l] + y[l] * y[l]).sqrt();
    }
    if special {
        for l in 0..L {
            let big = x[l].abs().max(y[l].abs());
            if beyond(big, HYPOT_DIRECT) || big < 1.0 / HYPOT_DIRECT {
                r[l] = x[l].hypot(y[l]);
            }
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    /// Uniform arguments in `[−scale, scale]`, 4000 per scale (16 under Miri), from
    /// a seeded xorshift64 generator.
    fn arguments_at_scales(mut seed: u64, scales: &[f64]) -> Vec<f64> {
        let mut uniform = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let per_scale = if cfg!(miri) { 16 } else { 4000 };
        let mut xs = Vec::new();
        for &scale in scales {
            for _ in 0..per_scale {
                xs.push(scale * (2.0 * uniform() - 1.0));
            }
        }
        xs
    }

    /// Against the C library (glibc: < 1 ulp) over the reduced range, moderate
    /// arguments, near multiples of π/2, and the scalar fallback's domain.
    #[test]
    fn sin_cos_is_within_2_ulp_of_libm_over_the_full_range() {
        let scales = [
            1e-300,
            1e-8,
            1e-3,
            1.0 / 32.0,
            0.1,
            1.0,
            3.0,
            100.0,
            1e4,
            8e5,
            1e7,
            1e300,
        ];
        let mut xs = arguments_at_scales(0x9E37_79B9_7F4A_7C15, &scales);
        let near_range = if cfg!(miri) { 8 } else { 2000 };
        for k in -near_range..near_range {
            let near = k as f64 * std::f64::consts::FRAC_PI_2;
            xs.extend([near, near + 1e-9, near.next_up(), near.next_down()]);
        }
        xs.extend([0.0, -0.0, FRAC_PI_4, -FRAC_PI_4, MAX_REDUCED, -MAX_REDUCED]);
        let mut worst = 0.0f64;
        let mut worst_small = 0.0f64;
        for chunk in xs.chunks_exact(8) {
            let x: V<8> = chunk.try_into().unwrap();
            let (s, c) = sin_cos(&x);
            let (ss, cs) = sin_cos_small(&x);
            for l in 0..8 {
                let (se, ce) = x[l].sin_cos();
                worst = worst.max(ulps(s[l], se)).max(ulps(c[l], ce));
                worst_small = worst_small.max(ulps(ss[l], se)).max(ulps(cs[l], ce));
                if x[l].abs() > FRAC_PI_4 {
                    assert_eq!((s[l], c[l]), (ss[l], cs[l]), "small path at {}", x[l]);
                }
            }
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert!(
            worst_small <= 2.0,
            "worst error of the small-angle path {worst_small} ulp"
        );
        let (s, c) = sin_cos(&[f64::NAN, f64::INFINITY, -f64::INFINITY, 0.5]);
        assert!(s[..3].iter().chain(&c[..3]).all(|v| v.is_nan()));
        assert_eq!((s[3], c[3]), kernel(0.5));
    }

    /// Against the C library (glibc: < 1 ulp) at every scale of both signs, around
    /// each case of `k` in `exp_m1`, near the overflow and underflow thresholds, into
    /// the subnormal range, and at the special values.
    #[test]
    fn exp_and_exp_m1_are_within_2_ulp_of_libm_over_the_full_range() {
        let scales = [
            1e-300, 1e-17, 1e-9, 1e-4, 0.1, 0.34, 0.5, 1.0, 1.1, 2.0, 5.0, 14.0, 20.0, 39.0, 40.0,
            100.0, 700.0, 709.7, 745.0,
        ];
        let mut xs = arguments_at_scales(0x2545_F491_4F6C_DD1D, &scales);
        // Around every boundary between reductions k (half-integers times ln 2),
        // which is where fdlibm's cases of k change.
        for k in -60..=60 {
            let edge = (k as f64 + 0.5) * std::f64::consts::LN_2;
            xs.extend([
                edge,
                edge.next_up(),
                edge.next_down(),
                edge + 1e-9,
                edge - 1e-9,
            ]);
        }
        for edge in [
            EXP_OVERFLOW,
            EXP_UNDERFLOW,
            EXP_M1_FLOOR,
            -708.4,
            -709.0,
            -740.0,
        ] {
            xs.extend([edge, edge.next_up(), edge.next_down()]);
        }
        xs.extend([
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -0.25,
            0.25,
        ]);
        let limit = EXP_SERIES_LIMIT;
        xs.extend([
            limit,
            -limit,
            limit.next_up(),
            -limit.next_up(),
            limit.next_down(),
        ]);
        while !xs.len().is_multiple_of(8) {
            xs.push(1.0);
        }
        let (mut worst_exp, mut worst_m1) = (0.0f64, 0.0f64);
        for chunk in xs.chunks_exact(8) {
            let x = Lanes::<8>(chunk.try_into().unwrap());
            let (e, m) = (x.exp(), x.exp_m1());
            // The full kernels as well where the series serves.
            let (full_e, full_m) = (exp(&x.0), exp_m1(&x.0));
            for l in 0..8 {
                let (ee, me) = (x.0[l].exp(), x.0[l].exp_m1());
                if ee >= f64::MIN_POSITIVE {
                    assert!(ulps(full_e[l], ee) <= 2.0, "full exp({:e})", x.0[l]);
                }
                assert!(ulps(full_m[l], me) <= 2.0, "full exp_m1({:e})", x.0[l]);
            }
            for l in 0..8 {
                let (ee, me) = (x.0[l].exp(), x.0[l].exp_m1());
                // Subnormal results have an absolute ulp of their own.
                let tiny = ee < f64::MIN_POSITIVE;
                let err = if tiny {
                    (e.0[l] - ee).abs() / 5e-324
                } else {
                    ulps(e.0[l], ee)
                };
                assert!(
                    err <= 2.0,
                    "exp({:e}) = {:e}, libm {:e}",
                    x.0[l],
                    e.0[l],
                    ee
                );
                assert!(
                    ulps(m.0[l], me) <= 2.0,
                    "exp_m1({:e}) = {:e}, libm {:e}",
                    x.0[l],
                    m.0[l],
                    me
                );
                worst_exp = worst_exp.max(err);
                worst_m1 = worst_m1.max(ulps(m.0[l], me));
            }
        }
        assert!(
            worst_exp <= 2.0 && worst_m1 <= 2.0,
            "{worst_exp} {worst_m1}"
        );
        let special = Lanes::<8>([
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            710.0,
            -746.0,
            -0.0,
            0.0,
            -40.0,
        ]);
        let (e, m) = (special.exp(), special.exp_m1());
        assert!(e.0[0].is_nan() && m.0[0].is_nan());
        assert_eq!(e.0[1..5], [f64::INFINITY, 0.0, f64::INFINITY, 0.0]);
        assert_eq!(m.0[1..5], [f64::INFINITY, -1.0, f64::INFINITY, -1.0]);
        assert_eq!((e.0[5], e.0[6]), (1.0, 1.0));
        assert!(m.0[5] == 0.0 && m.0[5].is_sign_negative() && m.0[6].is_sign_positive());
        assert_eq!(m.0[7], -1.0);
    }

    /// Arguments at every scale of both signs (and the pairs of every quadrant),
    /// around each reduction point of `atan`, and the special values.
    #[test]
    fn atan_atan2_and_hypot_are_within_2_ulp_of_libm() {
        let scales = [
            1e-310, 1e-200, 1e-20, 1e-8, 0.01, 0.3, 0.5, 1.0, 1.5, 2.4, 3.0, 10.0, 1e3, 1e10, 1e19,
            1e30, 1e150, 1e300,
        ];
        let mut xs = arguments_at_scales(0x9E6C_63D0_676A_9A99, &scales);
        for edge in [0.4375, 0.6875, 1.1875, 2.4375, ATAN_HUGE, 1.0] {
            for v in [edge, -edge] {
                xs.extend([v, v.next_up(), v.next_down()]);
            }
        }
        xs.extend([0.0, -0.0, f64::MIN_POSITIVE, 5e-324, f64::MAX, -f64::MAX]);
        xs.extend([f64::INFINITY, -f64::INFINITY, f64::NAN]);
        while !xs.len().is_multiple_of(8) {
            xs.push(0.5);
        }
        let same = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || ulps(a, b) <= 2.0;
        let mut worst = [0.0f64; 3];
        for (i, chunk) in xs.chunks_exact(8).enumerate() {
            let x = Lanes::<8>(chunk.try_into().unwrap());
            // The second argument: another chunk, scaled so that ratios of every size
            // occur, and sometimes the same magnitude.
            let other: V<8> = xs[(i * 8 + 8 * 37) % (xs.len() - 8)..][..8]
                .try_into()
                .unwrap();
            let y = Lanes::<8>(lanes!(l, 8, if l % 3 == 0 { -x.0[l] } else { other[l] }));
            let (a, a2, h) = (x.atan(), y.atan2(x), y.hypot(x));
            for l in 0..8 {
                let (xl, yl) = (x.0[l], y.0[l]);
                let expected = [xl.atan(), yl.atan2(xl), yl.hypot(xl)];
                for (k, (got, want)) in [a.0[l], a2.0[l], h.0[l]]
                    .into_iter()
                    .zip(expected)
                    .enumerate()
                {
                    assert!(
                        same(got, want),
                        "function {k} at ({yl:e}, {xl:e}): {got:e}, libm {want:e}"
                    );
                    if !want.is_nan() && want.is_finite() && want != 0.0 {
                        worst[k] = worst[k].max(ulps(got, want));
                    }
                }
                assert_eq!(
                    a.0[l].to_bits() >> 63,
                    xl.atan().to_bits() >> 63,
                    "sign of atan({xl:e})"
                );
            }
        }
        assert!(worst.iter().all(|&w| w <= 2.0), "{worst:?}");
    }

    #[test]
    fn turning_adds_angles() {
        // Sums exactly representable, so the reference has no rounding of its own.
        let a = Lanes([0.5, -2.0, 5.0, 100.0]);
        let d = Lanes([0.015625, -0.25, 0.75, 1.0 / 131_072.0]);
        let trig = SinCos::of(a);
        let turned = Lanes::turn_to(a + d, a, trig);
        for l in 0..4 {
            let (se, ce) = (a.0[l] + d.0[l]).sin_cos();
            assert!((turned.sin.0[l] - se).abs() < 4e-16 && (turned.cos.0[l] - ce).abs() < 4e-16);
        }
        // A near turn agrees with the full one to rounding.
        let b = Lanes([0.3, -1.0, 2.0, 4.0]);
        let e = Lanes([3e-6, -7e-6, 1e-18, 0.0]);
        let near = Lanes::turn_to_near(b + e, b, SinCos::of(b));
        let full = Lanes::turn_to(b + e, b, SinCos::of(b));
        for l in 0..4 {
            assert!((near.sin.0[l] - full.sin.0[l]).abs() < 3e-16, "lane {l}");
            assert!((near.cos.0[l] - full.cos.0[l]).abs() < 3e-16, "lane {l}");
        }
        // On f64 the turn is a fresh evaluation.
        let one = f64::turn_to(0.7, 0.6, SinCos::of(0.6));
        assert_eq!((one.sin, one.cos), 0.7f64.sin_cos());
    }

    #[test]
    fn selects_compare_and_clamp_lane_wise() {
        let x = Lanes([-2.0, -0.0, 0.5, 3.0, f64::NAN, 1.0, -1.0, 7.0]);
        let c = x.clamp(-1.0, 1.0);
        let expected = [-1.0, -0.0, 0.5, 1.0, f64::NAN, 1.0, -1.0, 1.0];
        for l in 0..8 {
            let e: f64 = expected[l];
            assert!(c.0[l] == e || (c.0[l].is_nan() && e.is_nan()), "lane {l}");
            assert_eq!(
                x.0[l].clamp(-1.0, 1.0).to_bits(),
                c.0[l].to_bits(),
                "lane {l} vs f64"
            );
            assert_eq!(x.sign().0[l], Real::sign(x.0[l]), "sign of lane {l}");
        }
        let m = x.gt(Lanes::splat(0.0)) & !x.is_finite();
        assert!(!m.any());
        assert_eq!(Lanes::select(x.ge(Lanes::splat(1.0)), x, -x).0[3], 3.0);
    }

    #[test]
    fn gather_reads_shared_and_per_robot_parameters() {
        let shared = [2.5];
        let per_robot = [1.0, 2.0, 3.0, 4.0];
        let robots = [3, 1, 0, 2];
        let s: Lanes<4> = Gather::new(&shared, &robots).get(|m| *m);
        let p: Lanes<4> = Gather::new(&per_robot, &robots).get(|m| *m);
        let pairs = [(1.0, 10.0), (2.0, 20.0)];
        let second: Lanes<2> = Gather::new(&pairs, &[1, 0]).map(|p| &p.1).get(|v| *v);
        assert_eq!(second.0, [20.0, 10.0]);
        assert_eq!(s.0, [2.5; 4]);
        assert_eq!(p.0, [4.0, 2.0, 1.0, 3.0]);
    }

    /// Every operation of a register lane type (`avx512::Zmm`, `avx2::Ymm`), made from
    /// arrays by `from`, gives the bits of `Lanes<8>`'s on every pair of awkward values:
    /// signed zeros, NaN, infinities, subnormals, ties, the largest finite value.
    #[cfg(any(zmm_lanes, ymm_lanes))]
    pub(super) fn registers_match_lanes<T: Real>(from: impl Fn([f64; 8]) -> T) {
        const SPECIAL: [f64; 16] = [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            5e-324,
            -5e-324,
            1.0,
            -1.0,
            1.0,
            0.1,
            -2.5,
            1e300,
            -1e-300,
            3.0,
            f64::MAX,
        ];
        let same = |a: Lanes<8>, z: T, what: &str| {
            for l in 0..8 {
                let (x, y) = (a.0[l], z.lane(l));
                assert!(
                    x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                    "{what}, lane {l}: {x:?} vs {y:?}"
                );
            }
        };
        // A mask as the lanes it selects from two distinct constants.
        let (one, zero) = (Lanes::<8>::splat(1.0), Lanes::<8>::splat(0.0));
        let (t_one, t_zero) = (T::splat(1.0), T::splat(0.0));
        let same_mask = |a: LaneMask<8>, z: T::Mask, what: &str| {
            same(
                Lanes::select(a, one, zero),
                T::select(z, t_one, t_zero),
                what,
            );
        };
        for i in 0..16 {
            for shift in 0..16 {
                let x: [f64; 8] = std::array::from_fn(|l| SPECIAL[(i + l) % 16]);
                let y: [f64; 8] = std::array::from_fn(|l| SPECIAL[(i + l * 3 + shift) % 16]);
                let (a, b) = (Lanes(x), Lanes(y));
                let (p, q) = (from(x), from(y));
                same(a + b, p + q, "+");
                same(a - b, p - q, "-");
                same(a * b, p * q, "*");
                same(a / b, p / q, "/");
                same(a * 0.3, p * 0.3, "* f64");
                same(a - 0.3, p - 0.3, "- f64");
                let (mut c, mut d) = (a, p);
                c += b;
                c /= b;
                d += q;
                d /= q;
                same(c, d, "+= /=");
                same(-a, -p, "neg");
                same(a.abs(), p.abs(), "abs");
                same(a.sqrt(), p.sqrt(), "sqrt");
                same(a.min(b), p.min(q), "min");
                same(a.max(b), p.max(q), "max");
                same(a.clamp(-1.0, 2.0), p.clamp(-1.0, 2.0), "clamp");
                same(a.sign(), p.sign(), "sign");
                same(a.sin(), p.sin(), "sin");
                same(a.exp(), p.exp(), "exp");
                same(a.atan2(b), p.atan2(q), "atan2");
                same(a.map(|v| v * v), p.map(|v| v * v), "map");
                same_mask(a.lt(b), p.lt(q), "lt");
                same_mask(a.le(b), p.le(q), "le");
                same_mask(a.gt(b), p.gt(q), "gt");
                same_mask(a.ge(b), p.ge(q), "ge");
                same_mask(a.is_finite(), p.is_finite(), "is_finite");
                let m = a.lt(b) | !a.is_finite();
                let n = p.lt(q) | !p.is_finite();
                same_mask(m & a.ge(b), n & p.ge(q), "mask ops");
                same(Lanes::select(m, a, b), T::select(n, p, q), "select");
                let mut s = p;
                s.set_lane(shift % 8, 7.0);
                assert_eq!(s.lane(shift % 8), 7.0);
                // Whole-block stores: every lane in order, nothing past LANES.
                let mut out = [-9.0; 9];
                p.store_lanes(&mut out);
                same(Lanes(std::array::from_fn(|l| out[l])), p, "store_lanes");
                assert_eq!(out[8], -9.0, "store_lanes wrote past its lanes");
                let other = (shift + 1) % 8;
                assert_eq!(s.lane(other).to_bits(), p.lane(other).to_bits());
            }
        }
        // `exp` and `exp_m1` around the edge of their series (|x| ≤ 1/32), blocks
        // wholly inside it and blocks mixing both sides.
        for i in 0..400 {
            let x: [f64; 8] = std::array::from_fn(|l| {
                let spread = if i % 2 == 0 { 1e-3 } else { 0.02 };
                (i as f64 - 200.0) * 1.7e-4 + (l as f64 - 3.5) * spread
            });
            let (a, p) = (Lanes(x), from(x));
            same(a.exp(), p.exp(), "exp near 0");
            same(a.exp_m1(), p.exp_m1(), "exp_m1 near 0");
        }
    }
}
