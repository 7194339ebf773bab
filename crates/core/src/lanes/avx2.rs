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
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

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
    /// Whether every lane of `mask` holds.
    #[inline(always)]
    fn all(mask: YmmMask) -> bool {
        let low = avx!(_mm256_movemask_pd(mask.0[0]));
        let high = avx!(_mm256_movemask_pd(mask.0[1]));
        low & high == 0b1111
    }
    /// Lanes that are NaN.
    #[inline(always)]
    fn is_nan(self) -> YmmMask {
        YmmMask(halves(|h| {
            avx!(_mm256_cmp_pd::<_CMP_UNORD_Q>(self.0[h], self.0[h]))
        }))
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
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Ymm {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                Self(halves(|h| avx!($intrinsic(self.0[h], other.0[h]))))
            }
        }
    };
}
ymm_op!(Add, add, _mm256_add_pd);
ymm_op!(Sub, sub, _mm256_sub_pd);
ymm_op!(Mul, mul, _mm256_mul_pd);
ymm_op!(Div, div, _mm256_div_pd);
register_lanes_common!(Ymm);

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
    register_lanes_real!();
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
