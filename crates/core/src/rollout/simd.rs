//! Lane-parallel math on `[f64; L]` blocks, written as plain loops over lanes so that
//! LLVM vectorises it for the instruction set of the function it is inlined into, and
//! the run-time choice of that instruction set.
//!
//! Only `+ − × ÷`, comparisons and bit operations are used (never `mul_add`), so the
//! AVX-512, AVX2 and portable builds of a kernel give bit-identical results.

// Lane loops index several same-length arrays at once; that is the shape LLVM
// vectorises, which iterator chains over zipped arrays obscure.
#![allow(clippy::needless_range_loop)]
// The constants below are fdlibm's, with the digits fdlibm publishes.
#![allow(clippy::excessive_precision)]

use std::sync::OnceLock;

/// The instruction set a fast kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Level {
    /// AVX-512F/DQ, 8 lanes of f64 per register.
    Avx512,
    /// AVX2 + FMA, 4 lanes per register.
    Avx2,
    /// Whatever the build target allows (SSE2 on generic x86-64).
    Portable,
}

impl Level {
    /// The best level this CPU supports, lowered by the environment variable
    /// `DIFFDRIVE_SIMD` = `avx2` or `portable` when set (for measurements). Detected
    /// once per process.
    pub(crate) fn detect() -> Self {
        static LEVEL: OnceLock<Level> = OnceLock::new();
        *LEVEL.get_or_init(|| {
            let best = Self::best();
            match std::env::var("DIFFDRIVE_SIMD").as_deref() {
                Ok("portable") => Self::Portable,
                Ok("avx2") if best != Self::Portable => Self::Avx2,
                _ => best,
            }
        })
    }

    fn best() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                return Self::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Self::Avx2;
            }
        }
        Self::Portable
    }

    /// Every level this CPU can run (for tests that compare them).
    #[cfg(test)]
    pub(crate) fn available() -> Vec<Self> {
        let best = Self::best();
        [Self::Avx512, Self::Avx2, Self::Portable]
            .into_iter()
            .filter(|l| match best {
                Self::Avx512 => true,
                Self::Avx2 => *l != Self::Avx512,
                Self::Portable => *l == Self::Portable,
            })
            .collect()
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::Avx512 => "avx512f",
            Self::Avx2 => "avx2",
            Self::Portable => "portable",
        }
    }
}

/// A block of `L` lanes.
pub(crate) type V<const L: usize> = [f64; L];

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
#[inline(always)]
fn beyond(x: f64, limit: f64) -> bool {
    x.is_nan() || x.abs() > limit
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
pub(crate) fn sin_cos<const L: usize>(x: &V<L>) -> (V<L>, V<L>) {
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

/// Largest `|x|` for [`taylor`]: the first omitted terms, `x⁹/9!` and `x¹⁰/10!`,
/// are below 2^-60 relative there.
const TAYLOR_LIMIT: f64 = 1.0 / 32.0;

/// `(sin x, cos x)` for `|x| ≤ 1/32` by their Taylor series to `x⁷` and `x⁸`
/// (< 1 ulp): the per-stage heading increments of the kernels are this small.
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
pub(crate) fn sin_cos_small<const L: usize>(x: &V<L>) -> (V<L>, V<L>) {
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

/// Rotate the unit vector `(cos θ, sin θ)` by the angle whose `(sin, cos)` is given:
/// returns `(sin(θ + δ), cos(θ + δ))` by the angle-addition identities.
#[inline(always)]
pub(crate) fn rotate<const L: usize>(
    sin: &V<L>,
    cos: &V<L>,
    sin_delta: &V<L>,
    cos_delta: &V<L>,
) -> (V<L>, V<L>) {
    let mut s = [0.0; L];
    let mut c = [0.0; L];
    for l in 0..L {
        s[l] = sin[l] * cos_delta[l] + cos[l] * sin_delta[l];
        c[l] = cos[l] * cos_delta[l] - sin[l] * sin_delta[l];
    }
    (s, c)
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

    /// Against the C library (glibc: < 1 ulp) over the reduced range, moderate
    /// arguments, near multiples of π/2, and the scalar fallback's domain.
    #[test]
    fn sin_cos_is_within_2_ulp_of_libm_over_the_full_range() {
        let mut xs = Vec::new();
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut uniform = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for scale in [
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
        ] {
            for _ in 0..4000 {
                xs.push(scale * (2.0 * uniform() - 1.0));
            }
        }
        for k in -2000..2000 {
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
        eprintln!("sin_cos: {worst} ulp, sin_cos_small: {worst_small} ulp (units of |f|·ε)");
        let (s, c) = sin_cos(&[f64::NAN, f64::INFINITY, -f64::INFINITY, 0.5]);
        assert!(s[..3].iter().chain(&c[..3]).all(|v| v.is_nan()));
        assert_eq!((s[3], c[3]), kernel(0.5));
    }

    #[test]
    fn rotation_adds_angles() {
        // Sums exactly representable, so the reference has no rounding of its own.
        let (a, d) = (
            [0.5, -2.0, 5.0, 100.0],
            [0.015625, -0.25, 0.75, 1.0 / 131_072.0],
        );
        let (s, c) = sin_cos(&a);
        let (sd, cd) = sin_cos_small(&d);
        let (sr, cr) = rotate(&s, &c, &sd, &cd);
        for l in 0..4 {
            let (se, ce) = (a[l] + d[l]).sin_cos();
            assert!((sr[l] - se).abs() < 4e-16 && (cr[l] - ce).abs() < 4e-16);
        }
    }
}
