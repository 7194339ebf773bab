//! [`Ymm`]: eight lanes in two AVX registers, the lane type of the rollout engine's
//! AVX2 block loop; [`Zmm`](super::avx512::Zmm)'s counterpart (whose module docs
//! say why a register type rather than [`Lanes<8>`]), with the same operations in
//! the same order and so the same bits.
//!
//! # Safety
//! Every method executes AVX (AVX2-level) instructions. The type is crate-private,
//! and a value of it is made only inside the engine's AVX2 block loop, which runs
//! only after run-time detection found AVX2 and FMA (`rollout::dispatch::Level`),
//! and in tests that check the same first.

use std::arch::x86_64::*;
use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

use super::{Lanes, Real, SinCos};

/// Eight `f64` lanes in two AVX registers, lanes 0–3 and 4–7 (see the [module
/// docs](self), which also say when a value may exist).
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(crate) struct Ymm([__m256d; 2]);

/// Lane-wise truth values of a [`Ymm`] comparison: all bits set in a lane that holds,
/// none in one that does not (the form AVX compares produce and blends read).
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(crate) struct YmmMask([__m256d; 2]);

/// Run an AVX intrinsic. SAFETY: see the module docs: a [`Ymm`] exists only where the
/// CPU has AVX2.
macro_rules! avx {
    ($e:expr) => {{
        // SAFETY: see the module docs.
        #[allow(unused_unsafe)]
        let v = unsafe { $e };
        v
    }};
}

/// `f` on each of the two halves.
#[inline(always)]
fn halves(f: impl Fn(usize) -> __m256d) -> [__m256d; 2] {
    [f(0), f(1)]
}

impl Ymm {
    /// The eight lanes as an array.
    #[inline(always)]
    fn to_array(self) -> [f64; 8] {
        // SAFETY: two `__m256d` and `[f64; 8]` are both 64 bytes of eight `f64` in
        // lane order, every bit pattern valid.
        unsafe { std::mem::transmute::<[__m256d; 2], [f64; 8]>(self.0) }
    }
    /// The registers holding `a`.
    #[inline(always)]
    fn from_array(a: [f64; 8]) -> Self {
        // SAFETY: as in `to_array`.
        Self(unsafe { std::mem::transmute::<[f64; 8], [__m256d; 2]>(a) })
    }
    /// As [`Lanes<8>`], for the functions computed there.
    #[inline(always)]
    fn wide(self) -> Lanes<8> {
        Lanes(self.to_array())
    }
    /// Back from [`Lanes<8>`].
    #[inline(always)]
    fn narrow(l: Lanes<8>) -> Self {
        Self::from_array(l.0)
    }
    /// `(sin, cos)` back from [`Lanes<8>`].
    #[inline(always)]
    fn trig(t: SinCos<Lanes<8>>) -> SinCos<Self> {
        SinCos {
            sin: Self::narrow(t.sin),
            cos: Self::narrow(t.cos),
        }
    }
    /// `(sin, cos)` as [`Lanes<8>`].
    #[inline(always)]
    fn wide_trig(t: SinCos<Self>) -> SinCos<Lanes<8>> {
        SinCos {
            sin: t.sin.wide(),
            cos: t.cos.wide(),
        }
    }
    /// Lanes that are NaN.
    #[inline(always)]
    fn is_nan(self) -> YmmMask {
        YmmMask(halves(|h| {
            avx!(_mm256_cmp_pd::<_CMP_UNORD_Q>(self.0[h], self.0[h]))
        }))
    }
}

impl Debug for Ymm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.to_array().iter()).finish()
    }
}

impl Debug for YmmMask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let bits: [f64; 8] = Ymm(self.0).to_array();
        f.debug_list()
            .entries(bits.iter().map(|b| b.to_bits() != 0))
            .finish()
    }
}

impl BitAnd for YmmMask {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, other: Self) -> Self {
        Self(halves(|h| avx!(_mm256_and_pd(self.0[h], other.0[h]))))
    }
}
impl BitOr for YmmMask {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, other: Self) -> Self {
        Self(halves(|h| avx!(_mm256_or_pd(self.0[h], other.0[h]))))
    }
}
impl Not for YmmMask {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        let ones = avx!(_mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
        Self(halves(|h| avx!(_mm256_xor_pd(self.0[h], ones))))
    }
}

macro_rules! ymm_op {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $intrinsic:ident) => {
        impl $trait for Ymm {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                Self(halves(|h| avx!($intrinsic(self.0[h], other.0[h]))))
            }
        }
        impl $trait<f64> for Ymm {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: f64) -> Self {
                self.$method(Self::splat(other))
            }
        }
        impl $assign for Ymm {
            #[inline(always)]
            fn $assign_method(&mut self, other: Self) {
                *self = self.$method(other);
            }
        }
    };
}
ymm_op!(Add, add, AddAssign, add_assign, _mm256_add_pd);
ymm_op!(Sub, sub, SubAssign, sub_assign, _mm256_sub_pd);
ymm_op!(Mul, mul, MulAssign, mul_assign, _mm256_mul_pd);
ymm_op!(Div, div, DivAssign, div_assign, _mm256_div_pd);

impl Neg for Ymm {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let sign = avx!(_mm256_set1_pd(-0.0));
        Self(halves(|h| avx!(_mm256_xor_pd(self.0[h], sign))))
    }
}

macro_rules! ymm_cmp {
    ($method:ident, $predicate:ident) => {
        #[inline(always)]
        fn $method(self, other: Self) -> YmmMask {
            YmmMask(halves(|h| {
                avx!(_mm256_cmp_pd::<$predicate>(self.0[h], other.0[h]))
            }))
        }
    };
}

impl Real for Ymm {
    type Mask = YmmMask;
    const LANES: usize = 8;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        let r = avx!(_mm256_set1_pd(v));
        Self([r, r])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self::narrow(Lanes::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.to_array()[l]
    }
    #[inline(always)]
    fn set_lane(&mut self, l: usize, v: f64) {
        let mut a = self.to_array();
        a[l] = v;
        *self = Self::from_array(a);
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self::narrow(self.wide().map(f))
    }
    #[inline(always)]
    fn zip_map(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self::narrow(self.wide().zip_map(other.wide(), f))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.wide().sin_cos();
        (Self::narrow(s), Self::narrow(c))
    }
    #[inline(always)]
    fn turn_to(to: Self, from: Self, from_trig: SinCos<Self>) -> SinCos<Self> {
        Self::trig(Lanes::turn_to(
            to.wide(),
            from.wide(),
            Self::wide_trig(from_trig),
        ))
    }
    #[inline(always)]
    fn turn_to_near(to: Self, from: Self, from_trig: SinCos<Self>) -> SinCos<Self> {
        Self::trig(Lanes::turn_to_near(
            to.wide(),
            from.wide(),
            Self::wide_trig(from_trig),
        ))
    }
    #[inline(always)]
    fn exp(self) -> Self {
        Self::narrow(self.wide().exp())
    }
    #[inline(always)]
    fn exp_m1(self) -> Self {
        Self::narrow(self.wide().exp_m1())
    }
    #[inline(always)]
    fn atan(self) -> Self {
        Self::narrow(self.wide().atan())
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        Self::narrow(self.wide().atan2(x.wide()))
    }
    #[inline(always)]
    fn hypot(self, other: Self) -> Self {
        Self::narrow(self.wide().hypot(other.wide()))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        let sign = avx!(_mm256_set1_pd(-0.0));
        Self(halves(|h| avx!(_mm256_andnot_pd(sign, self.0[h]))))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(halves(|h| avx!(_mm256_sqrt_pd(self.0[h]))))
    }
    /// `f64::min` as LLVM lowers it on x86 (see [`Zmm`](super::avx512::Zmm)).
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        let m = Self(halves(|h| avx!(_mm256_min_pd(other.0[h], self.0[h]))));
        Self::select(self.is_nan(), other, m)
    }
    /// `f64::max` as LLVM lowers it on x86.
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        let m = Self(halves(|h| avx!(_mm256_max_pd(other.0[h], self.0[h]))));
        Self::select(self.is_nan(), other, m)
    }
    ymm_cmp!(lt, _CMP_LT_OQ);
    ymm_cmp!(gt, _CMP_GT_OQ);
    ymm_cmp!(le, _CMP_LE_OQ);
    ymm_cmp!(ge, _CMP_GE_OQ);
    #[inline(always)]
    fn is_finite(self) -> YmmMask {
        self.abs().lt(Self::splat(f64::INFINITY))
    }
    #[inline(always)]
    fn select(mask: YmmMask, a: Self, b: Self) -> Self {
        Self(halves(|h| {
            avx!(_mm256_blendv_pd(b.0[h], a.0[h], mask.0[h]))
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_operation_gives_the_bits_of_lanes() {
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            crate::lanes::tests::registers_match_lanes(Ymm::from_array);
        }
    }
}
