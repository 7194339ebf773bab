//! [`Zmm`]: eight lanes in one AVX-512 register, the lane type of the rollout
//! engine's AVX-512 block loop.
//!
//! [`Lanes<8>`] leaves vectorisation to LLVM: each operation is a loop over an
//! array, unrolled and then regrouped into vector instructions by the SLP
//! vectoriser. In long model bodies (a table search of twenty selects per sample, a
//! division among many products) that regrouping is fragile: it splits the eight
//! lanes into pieces of two and four, and a compare and four blends per sample
//! become three compares and twelve blends. [`Zmm`] holds the eight lanes as one
//! `__m512d` and maps every arithmetic operation, comparison, select, `min`, `max`,
//! `abs` and `sqrt` to one AVX-512 instruction, so the block loop is full-width for
//! every model whatever the optimiser makes of its body. The transcendentals are
//! [`Lanes<8>`]'s (the same lane code, on the register's eight values).
//!
//! The same operations in the same order as [`Lanes<8>`], none fused, give the same
//! bits: `+ − × ÷` and `sqrt` are IEEE-754 on both, comparisons are ordered (false
//! with a NaN), and `min`/`max` follow the lowering LLVM gives `f64::min`/`f64::max`
//! on x86 (the other operand when one is NaN, the first on a tie of `±0`). The
//! rollout tests compare the AVX-512 loop with the AVX2 and portable ones (both on
//! [`Lanes<8>`]) bit for bit on every model.
//!
//! # Safety
//! Every method executes AVX-512F/DQ instructions. The type is crate-private, and a
//! value of it is made only inside the engine's AVX-512 block loop, which runs only
//! after run-time detection found those features (`rollout::dispatch::Level`), and in
//! tests that check the same first.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use super::{Lanes, Real, SinCos};

/// Eight `f64` lanes in one AVX-512 register (see the [module docs](self), which
/// also say when a value may exist).
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(crate) struct Zmm(__m512d);

/// Lane-wise truth values of a [`Zmm`] comparison: an AVX-512 mask register, bit `l`
/// for lane `l`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(transparent)]
pub(crate) struct ZmmMask(__mmask8);

/// Run an AVX-512 intrinsic. SAFETY: see the module docs: a [`Zmm`] exists only where
/// the CPU has AVX-512F/DQ.
macro_rules! avx512 {
    ($e:expr) => {{
        // SAFETY: see the module docs.
        #[allow(unused_unsafe)]
        let v = unsafe { $e };
        v
    }};
}

impl Zmm {
    /// The eight lanes as an array.
    #[inline(always)]
    fn to_array(self) -> [f64; 8] {
        // SAFETY: `__m512d` and `[f64; 8]` are both 64 bytes of eight `f64`, every
        // bit pattern valid.
        unsafe { std::mem::transmute::<__m512d, [f64; 8]>(self.0) }
    }
    /// The register holding `a`.
    #[inline(always)]
    fn from_array(a: [f64; 8]) -> Self {
        // SAFETY: as in `to_array`.
        Self(unsafe { std::mem::transmute::<[f64; 8], __m512d>(a) })
    }
    /// The lanes' bits with the sign bit cleared (`abs`) or flipped (`neg`).
    #[inline(always)]
    fn sign_bit(self, flip: bool) -> Self {
        let sign = avx512!(_mm512_set1_epi64(i64::MIN));
        let bits = avx512!(_mm512_castpd_si512(self.0));
        let out = if flip {
            avx512!(_mm512_xor_si512(bits, sign))
        } else {
            avx512!(_mm512_andnot_si512(sign, bits))
        };
        Self(avx512!(_mm512_castsi512_pd(out)))
    }
}

impl BitAnd for ZmmMask {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, other: Self) -> Self {
        Self(self.0 & other.0)
    }
}
impl BitOr for ZmmMask {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }
}
impl Not for ZmmMask {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Self(!self.0)
    }
}

macro_rules! zmm_op {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Zmm {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                Self(avx512!($intrinsic(self.0, other.0)))
            }
        }
    };
}
zmm_op!(Add, add, _mm512_add_pd);
zmm_op!(Sub, sub, _mm512_sub_pd);
zmm_op!(Mul, mul, _mm512_mul_pd);
zmm_op!(Div, div, _mm512_div_pd);
register_lanes_common!(Zmm);

impl Neg for Zmm {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.sign_bit(true)
    }
}

macro_rules! zmm_cmp {
    ($method:ident, $predicate:ident) => {
        #[inline(always)]
        fn $method(self, other: Self) -> ZmmMask {
            ZmmMask(avx512!(_mm512_cmp_pd_mask::<$predicate>(self.0, other.0)))
        }
    };
}

impl Real for Zmm {
    type Mask = ZmmMask;
    const LANES: usize = 8;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self(avx512!(_mm512_set1_pd(v)))
    }
    register_lanes_real!();
    #[inline(always)]
    fn abs(self) -> Self {
        self.sign_bit(false)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(avx512!(_mm512_sqrt_pd(self.0)))
    }
    /// `f64::min` as LLVM lowers it on x86: `minpd(other, self)` (which gives
    /// `self` when either is NaN or on a tie), then `other` where `self` is NaN.
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        let m = Self(avx512!(_mm512_min_pd(other.0, self.0)));
        Self::select(self.is_nan(), other, m)
    }
    /// `f64::max` as LLVM lowers it on x86 (as [`min`](Real::min)).
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        let m = Self(avx512!(_mm512_max_pd(other.0, self.0)));
        Self::select(self.is_nan(), other, m)
    }
    zmm_cmp!(lt, _CMP_LT_OQ);
    zmm_cmp!(gt, _CMP_GT_OQ);
    zmm_cmp!(le, _CMP_LE_OQ);
    zmm_cmp!(ge, _CMP_GE_OQ);
    #[inline(always)]
    fn select(mask: ZmmMask, a: Self, b: Self) -> Self {
        Self(avx512!(_mm512_mask_blend_pd(mask.0, b.0, a.0)))
    }
}

impl Zmm {
    /// Whether every lane of `mask` holds.
    #[inline(always)]
    fn all(mask: ZmmMask) -> bool {
        mask.0 == u8::MAX
    }
    /// Lanes that are NaN.
    #[inline(always)]
    fn is_nan(self) -> ZmmMask {
        ZmmMask(avx512!(_mm512_cmp_pd_mask::<_CMP_UNORD_Q>(self.0, self.0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_operation_gives_the_bits_of_lanes() {
        if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512dq") {
            crate::lanes::tests::registers_match_lanes(Zmm::from_array);
        }
    }
}
