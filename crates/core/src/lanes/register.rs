//! What the register lane types (`avx512::Zmm`, `avx2::Ymm`) share: each defines its
//! storage, `to_array`/`from_array` and the operations that are one instruction; these
//! macros add the rest, which goes through [`Lanes<8>`](super::Lanes) (the same lane
//! code, so the same bits) or through the type's own `+ − × ÷`.

/// The conversions to and from [`Lanes<8>`](super::Lanes), `Debug`, the operators
/// with an `f64` on the right and the assigning operators, for a register lane type
/// `$t` that has `to_array`, `from_array`, `splat`, `+ − × ÷` between two `$t` and
/// `all(mask)`.
macro_rules! register_lanes_common {
    ($t:ty) => {
        impl $t {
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
            /// `eˣ − 1` by the Taylor series of `super::exp_m1_series`, the same
            /// operations in the same order, in register arithmetic.
            #[inline(always)]
            fn exp_m1_series(self) -> Self {
                let (x, c) = (self, <$t as Real>::splat);
                let t = c(1.0 / 5040.0) + x * c(1.0 / 40320.0);
                let t = c(1.0 / 720.0) + x * t;
                let t = c(1.0 / 120.0) + x * t;
                let t = c(1.0 / 24.0) + x * t;
                let t = c(1.0 / 6.0) + x * t;
                let tail = c(1.0 / 2.0) + x * t;
                x * (c(1.0) + x * tail)
            }
            /// `series`, replaced by `full` (on [`Lanes<8>`]) in the lanes beyond
            /// `super::EXP_SERIES_LIMIT` or NaN, `full` evaluated only when there
            /// are such lanes: `super::with_series` in register form.
            #[inline(always)]
            fn with_series(self, series: Self, full: impl Fn(Lanes<8>) -> Lanes<8>) -> Self {
                let inside = self.abs().le(<$t as Real>::splat(super::EXP_SERIES_LIMIT));
                if Self::all(inside) {
                    return series;
                }
                <$t as Real>::select(inside, series, Self::narrow(full(self.wide())))
            }
        }

        impl std::fmt::Debug for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_list().entries(self.to_array().iter()).finish()
            }
        }

        register_lanes_common!(@ops $t, Add, add, AddAssign, add_assign);
        register_lanes_common!(@ops $t, Sub, sub, SubAssign, sub_assign);
        register_lanes_common!(@ops $t, Mul, mul, MulAssign, mul_assign);
        register_lanes_common!(@ops $t, Div, div, DivAssign, div_assign);
    };
    (@ops $t:ty, $trait:ident, $method:ident, $assign:ident, $assign_method:ident) => {
        impl std::ops::$trait<f64> for $t {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: f64) -> Self {
                std::ops::$trait::$method(self, <$t as Real>::splat(other))
            }
        }
        impl std::ops::$assign for $t {
            #[inline(always)]
            fn $assign_method(&mut self, other: Self) {
                *self = std::ops::$trait::$method(*self, other);
            }
        }
    };
}

/// The [`Real`](super::Real) methods of a register lane type that are not single
/// instructions: lane access and the transcendentals through
/// [`Lanes<8>`](super::Lanes) (`exp` and `exp_m1` of small arguments, the exact
/// steps' case, by their series in registers), and `is_finite` from `abs` and a
/// compare. Expands inside the
/// type's `impl Real`.
macro_rules! register_lanes_real {
    () => {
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
        fn store_lanes(self, out: &mut [f64]) {
            out[..8].copy_from_slice(&self.to_array());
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
            self.with_series(self.exp_m1_series() + 1.0, |w| w.exp())
        }
        #[inline(always)]
        fn exp_m1(self) -> Self {
            self.with_series(self.exp_m1_series(), |w| w.exp_m1())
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
        fn is_finite(self) -> Self::Mask {
            self.abs().lt(Self::splat(f64::INFINITY))
        }
    };
}
