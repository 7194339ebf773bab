//! Exact linearisation of every [`Dynamics`] model, from its one generic definition,
//! by forward-mode automatic differentiation ([`Dual`] numbers).
//!
//! A model's [`eval`](Dynamics::eval) is written against [`Real`]; [`Dual`] is a
//! `Real` that carries a value and one directional derivative, so evaluating the
//! model once per state and input component gives the columns of
//! `A = ∂f/∂x` and `B = ∂f/∂u` exactly (to rounding), with no step size to choose.
//! Parts of a model that leave the `Real` arithmetic for plain `f64` (the
//! lane-by-lane escape hatches [`per_lane`](crate::lanes::per_lane),
//! [`Real::map`], [`Real::from_fn`], [`Real::set_lane`]) have no known derivative: their tangent is NaN,
//! and [`linearize`] then falls back to central differences of the scalar
//! [`derivative`](Dynamics::derivative), saying so in [`Linearization::exact`].

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use nalgebra::SMatrix;

use crate::batch::CENTRAL_DIFFERENCE_STEP;
use crate::integrate::{Dynamics, Input, State};
use crate::lanes::{Gather, Real, SinCos};

/// A dual number `v + d·ε` (`ε² = 0`): a value and its derivative along one
/// direction, in the units of the value per unit of the direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: f64,
    /// The directional derivative (NaN when unknown, see the [module docs](self)).
    pub d: f64,
}

impl Dual {
    /// A constant (derivative 0).
    pub fn constant(v: f64) -> Self {
        Self { v, d: 0.0 }
    }
    /// The variable along which derivatives are taken (derivative 1).
    pub fn variable(v: f64) -> Self {
        Self { v, d: 1.0 }
    }
    #[inline]
    fn chain(self, value: f64, slope: f64) -> Self {
        Self {
            v: value,
            d: if self.d == 0.0 { 0.0 } else { slope * self.d },
        }
    }
}

macro_rules! dual_ops {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, |$a:ident, $b:ident| $body:expr, |$x:ident, $c:ident| $scalar:expr) => {
        impl $trait for Dual {
            type Output = Dual;
            #[inline]
            fn $method(self, other: Dual) -> Dual {
                let ($a, $b) = (self, other);
                $body
            }
        }
        impl $trait<f64> for Dual {
            type Output = Dual;
            #[inline]
            fn $method(self, other: f64) -> Dual {
                let ($x, $c) = (self, other);
                $scalar
            }
        }
        impl $assign for Dual {
            #[inline]
            fn $assign_method(&mut self, other: Dual) {
                *self = $trait::$method(*self, other);
            }
        }
    };
}

dual_ops!(
    Add,
    add,
    AddAssign,
    add_assign,
    |a, b| Dual {
        v: a.v + b.v,
        d: a.d + b.d
    },
    |x, c| Dual { v: x.v + c, d: x.d }
);
dual_ops!(
    Sub,
    sub,
    SubAssign,
    sub_assign,
    |a, b| Dual {
        v: a.v - b.v,
        d: a.d - b.d
    },
    |x, c| Dual { v: x.v - c, d: x.d }
);
dual_ops!(
    Mul,
    mul,
    MulAssign,
    mul_assign,
    |a, b| Dual {
        v: a.v * b.v,
        d: prod(a.d, b.v) + prod(b.d, a.v)
    },
    |x, c| Dual {
        v: x.v * c,
        d: prod(x.d, c)
    }
);
dual_ops!(
    Div,
    div,
    DivAssign,
    div_assign,
    |a, b| Dual {
        v: a.v / b.v,
        d: (prod(a.d, b.v) - prod(b.d, a.v)) / (b.v * b.v)
    },
    |x, c| Dual {
        v: x.v / c,
        d: x.d / c
    }
);

/// `d·v` with a zero tangent staying zero whatever `v` is (a constant times an
/// infinite or NaN value has no derivative to report).
#[inline]
fn prod(d: f64, v: f64) -> f64 {
    if d == 0.0 { 0.0 } else { d * v }
}

impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual {
            v: -self.v,
            d: -self.d,
        }
    }
}

impl Real for Dual {
    type Mask = bool;
    const LANES: usize = 1;

    fn splat(v: f64) -> Self {
        Dual::constant(v)
    }
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        // A value computed lane by lane from plain `f64` (parameters come through
        // `splat`): its derivative is unknown.
        Dual {
            v: f(0),
            d: f64::NAN,
        }
    }
    fn lane(self, _: usize) -> f64 {
        self.v
    }
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = Dual { v, d: f64::NAN };
    }
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Dual {
            v: f(self.v),
            d: if self.d == 0.0 { 0.0 } else { f64::NAN },
        }
    }
    fn zip_map(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Dual {
            v: f(self.v, other.v),
            d: if self.d == 0.0 && other.d == 0.0 {
                0.0
            } else {
                f64::NAN
            },
        }
    }
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    fn turn_to(to: Self, _: Self, _: SinCos<Self>) -> SinCos<Self> {
        SinCos::of(to)
    }
    fn abs(self) -> Self {
        if self.v < 0.0 { -self } else { self }
    }
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.chain(r, 0.5 / r)
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn exp_m1(self) -> Self {
        self.chain(self.v.exp_m1(), self.v.exp())
    }
    fn atan(self) -> Self {
        self.chain(self.v.atan(), 1.0 / (1.0 + self.v * self.v))
    }
    fn atan2(self, x: Self) -> Self {
        let (y, xv) = (self.v, x.v);
        let r2 = y * y + xv * xv;
        Dual {
            v: y.atan2(xv),
            d: (prod(self.d, xv) - prod(x.d, y)) / r2,
        }
    }
    fn hypot(self, other: Self) -> Self {
        let h = self.v.hypot(other.v);
        Dual {
            v: h,
            d: (prod(self.d, self.v) + prod(other.d, other.v)) / h,
        }
    }
    fn min(self, other: Self) -> Self {
        if other.v < self.v || self.v.is_nan() {
            other
        } else {
            self
        }
    }
    fn max(self, other: Self) -> Self {
        if other.v > self.v || self.v.is_nan() {
            other
        } else {
            self
        }
    }
    fn lt(self, other: Self) -> bool {
        self.v < other.v
    }
    fn gt(self, other: Self) -> bool {
        self.v > other.v
    }
    fn le(self, other: Self) -> bool {
        self.v <= other.v
    }
    fn ge(self, other: Self) -> bool {
        self.v >= other.v
    }
    fn is_finite(self) -> bool {
        self.v.is_finite()
    }
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask { a } else { b }
    }
}

/// The Jacobians of a model at one operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization<const NX: usize, const NU: usize> {
    /// `A = ∂f/∂x`, 1/s (state units per state unit per second).
    pub a: SMatrix<f64, NX, NX>,
    /// `B = ∂f/∂u`, state units per input unit per second.
    pub b: SMatrix<f64, NX, NU>,
    /// `true` when both came from dual numbers (exact to rounding); `false` when a
    /// part of the model has no derivative in `Real` arithmetic and central
    /// differences were used ([`CENTRAL_DIFFERENCE_STEP`], error about `1e-10`
    /// relative for smooth models).
    pub exact: bool,
}

/// `f(x, u)` of `model` on dual numbers, with the tangent seeded at component
/// `seed` of `(x, u)` stacked.
fn eval_dual<M, const NX: usize, const NU: usize>(
    params: &M::Params<'_, Dual>,
    x: &[f64; NX],
    u: &[f64; NU],
    seed: usize,
) -> [Dual; NX]
where
    M: Dynamics<NX, NU>,
{
    let xd: [Dual; NX] = std::array::from_fn(|i| Dual {
        v: x[i],
        d: if i == seed { 1.0 } else { 0.0 },
    });
    let ud: [Dual; NU] = std::array::from_fn(|i| Dual {
        v: u[i],
        d: if NX + i == seed { 1.0 } else { 0.0 },
    });
    let heading = match M::HEADING {
        Some(i) => SinCos::of(xd[i]),
        None => SinCos::none(),
    };
    M::eval(&M::hold_input(params, &ud), &xd, &ud, &heading)
}

/// The Jacobians `A = ∂f/∂x`, `B = ∂f/∂u` of `model` at `(state, input)`: exact,
/// by dual numbers through the model's generic [`eval`](Dynamics::eval) (the same
/// definition the rollouts integrate), or by central differences where the model
/// leaves `Real` arithmetic ([`Linearization::exact`] says which).
///
/// At a kink (a clamp's corner, the sign of a speed in rolling resistance) the
/// derivative is that of the branch the model's comparisons take.
pub fn linearize<M, const NX: usize, const NU: usize>(
    model: &M,
    state: &State<NX>,
    input: &Input<NU>,
) -> Linearization<NX, NU>
where
    M: Dynamics<NX, NU>,
{
    let params = M::params::<Dual>(&Gather::one(model));
    let x: [f64; NX] = (*state).into();
    let u: [f64; NU] = (*input).into();
    let mut a = SMatrix::<f64, NX, NX>::zeros();
    let mut b = SMatrix::<f64, NX, NU>::zeros();
    let mut exact = true;
    for j in 0..NX + NU {
        let f = eval_dual::<M, NX, NU>(&params, &x, &u, j);
        for i in 0..NX {
            if f[i].d.is_nan() && !f[i].v.is_nan() {
                exact = false;
            }
            if j < NX {
                a[(i, j)] = f[i].d;
            } else {
                b[(i, j - NX)] = f[i].d;
            }
        }
    }
    if exact {
        return Linearization { a, b, exact };
    }
    let mut z: Vec<f64> = x.iter().chain(u.iter()).copied().collect();
    for j in 0..NX + NU {
        let h = CENTRAL_DIFFERENCE_STEP * z[j].abs().max(1.0);
        let zj = z[j];
        z[j] = zj + h;
        let plus = eval_at(model, &z);
        z[j] = zj - h;
        let minus = eval_at(model, &z);
        z[j] = zj;
        for i in 0..NX {
            let d = (plus[i] - minus[i]) / (2.0 * h);
            if j < NX {
                a[(i, j)] = d;
            } else {
                b[(i, j - NX)] = d;
            }
        }
    }
    Linearization { a, b, exact }
}

fn eval_at<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    model: &M,
    z: &[f64],
) -> State<NX> {
    model.derivative(
        &State::<NX>::from_column_slice(&z[..NX]),
        &Input::<NU>::from_column_slice(&z[NX..]),
    )
}
