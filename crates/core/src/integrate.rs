//! Time integration of the models (notes §9 "integration"; the [models](crate::models)
//! page), and the traits every model and controller implements.
//!
//! Every model is a time-invariant ODE `ẋ = f(x, u)` with the input `u` held constant
//! over each step (zero-order hold). A model's right-hand side is written **once**,
//! generic over the number type ([`Real`]): [`Dynamics::eval`] runs on `f64` for one
//! robot (single steps, [`Dynamics::derivative`]) and on [`Lanes<L>`](crate::lanes::Lanes)
//! for `L` robots in lock-step inside batched rollouts ([`crate::rollout`]), which
//! therefore need no model-specific code.
//!
//! Fixed-step methods implement [`FixedStep`]: [`Euler`] (order 1), [`Rk4`] (classic
//! fourth-order Runge–Kutta, the default everywhere) and [`Exact`] for models with a
//! closed-form zero-order-hold solution ([`ExactStep`]). They too are generic over
//! [`Real`]. The adaptive embedded Dormand–Prince 5(4) method lives in
//! [`crate::adaptive`].
//!
//! # Headings
//! A model whose state holds a heading `ψ` (rad) says where with
//! [`Dynamics::HEADING`]. The integrators then carry `(sin ψ, cos ψ)` across RK4's
//! stages and from step to step (on lanes by small rotations, the angle-addition
//! identities; on `f64` by fresh evaluation) and hand it to [`Dynamics::eval`], so a
//! model pays for one `sin_cos` of its heading every few dozen steps instead of four
//! per step. Any model with a heading can opt in; nothing else changes.
//!
//! # Inputs held over a step
//! The input is constant over a step (zero-order hold), so a part of the derivative
//! that depends on the input alone is the same at every stage. A model whose input
//! goes through a costly map first (a table lookup, a saturation chain: e.g. the
//! [UAV emulator](crate::uav::UavEmulator)'s heading rate → duty cycles → body
//! velocity) computes it once per step in [`Dynamics::hold_input`] and carries the
//! result in its [`Params`](Dynamics::Params); RK4 then pays for it once instead of
//! four times. Any model can opt in; the default holds nothing.
//!
//! # A model of your own
//! ```
//! use diffdrive_core::integrate::{Dynamics, Rk4, FixedStep, State, Input};
//! use diffdrive_core::lanes::{Gather, Real, SinCos};
//!
//! /// A cart on a spring: state (position m, speed m/s), input force N.
//! struct Cart { stiffness: f64, mass: f64 }
//!
//! impl Dynamics<2, 1> for Cart {
//!     type Params<'a, R: Real> = (R, R);
//!     fn params<'a, R: Real>(g: &Gather<'a, Self>) -> (R, R) {
//!         (g.get(|m| m.stiffness / m.mass), g.get(|m| 1.0 / m.mass))
//!     }
//!     #[inline(always)]
//!     fn eval<R: Real>(p: &(R, R), x: &[R; 2], u: &[R; 1], _: &SinCos<R>) -> [R; 2] {
//!         [x[1], u[0] * p.1 - x[0] * p.0]
//!     }
//! }
//!
//! let cart = Cart { stiffness: 4.0, mass: 1.0 };
//! let x = Rk4.step(&cart, &State::<2>::new(1.0, 0.0), &Input::<1>::new(0.0), 0.01);
//! assert!((x[0] - (2.0f64 * 0.01).cos()).abs() < 1e-10);
//! ```
//! The same `Cart` rolls out batched at SIMD speed through
//! [`rollout`](crate::rollout::rollout), with shared or per-robot parameters.
//! (`examples/user_model.rs` is a complete, benchmarked example.)

use nalgebra::SVector;

pub use crate::lanes::{Gather, Real, SinCos};

/// A state vector of `N` components (SI units of the model in question).
pub type State<const N: usize> = SVector<f64, N>;
/// An input vector of `N` components, held constant over a step.
pub type Input<const N: usize> = SVector<f64, N>;

/// A continuous-time model `ẋ = f(x, u)` with `NX` states and `NU` inputs, written
/// once for every number type ([`Real`]).
///
/// A model is plain data (its parameters); [`params`](Self::params) puts the
/// parameters of the robots of one block into lanes, and [`eval`](Self::eval) is a
/// pure function of those parameters, the state and the input: no hidden state, so
/// one model can be shared by many threads and many robots.
pub trait Dynamics<const NX: usize, const NU: usize>: Send + Sync + Sized {
    /// The parameters [`eval`](Self::eval) reads, one value per lane (e.g. `R` for
    /// one constant, a struct of `R` for several). It may borrow from the models
    /// (lifetime `'a`) when a parameter is a table. It is `Send + Sync` because a
    /// closed loop through a [`Policy`](crate::policy::Policy) keeps each block's
    /// gathered parameters between the policy's calls, on any worker thread.
    type Params<'a, R: Real>: Copy + Send + Sync
    where
        Self: 'a;

    /// Index of the heading `ψ` (rad) in the state, if the model has one: the
    /// integrators then pass `(sin ψ, cos ψ)` to [`eval`](Self::eval) (see the
    /// [module docs](self#headings)). `None` (the default): `eval` receives NaN there
    /// and must not use it.
    const HEADING: Option<usize> = None;

    /// Names of the state components in order (e.g. `["x", "y", "psi"]`), for
    /// labels and plots; empty (the default) when the model does not name them.
    /// Built-in models give all `NX`.
    const STATE_NAMES: &'static [&'static str] = &[];
    /// SI units of the state components in order (e.g. `["m", "m", "rad"]`; `"1"`
    /// for a dimensionless one); empty (the default) when not given.
    const STATE_UNITS: &'static [&'static str] = &[];
    /// Names of the input components in order (e.g. `["v", "omega"]`); empty (the
    /// default) when not given.
    const INPUT_NAMES: &'static [&'static str] = &[];
    /// SI units of the input components in order (e.g. `["m/s", "rad/s"]`, `"%"`
    /// for a duty cycle); empty (the default) when not given.
    const INPUT_UNITS: &'static [&'static str] = &[];

    /// The parameters of each lane's model (`models.model(l)`), gathered into lanes:
    /// a pure function of those models (a [`Gather`] does not tell which robots the
    /// lanes hold). With one model shared by a batch, rollouts call it once per
    /// chunk of robots and give every block the result.
    fn params<'a, R: Real>(models: &Gather<'a, Self>) -> Self::Params<'a, R>;

    /// The time derivative `ẋ = f(x, u)` (state units per second) of every lane.
    /// `heading` is `(sin, cos)` of `x[HEADING]` when [`HEADING`](Self::HEADING) is
    /// set. Mark it `#[inline(always)]`: the rollout engine compiles it into its
    /// SIMD loops.
    fn eval<R: Real>(
        params: &Self::Params<'_, R>,
        state: &[R; NX],
        input: &[R; NU],
        heading: &SinCos<R>,
    ) -> [R; NX];

    /// The parameters of one step over which `input` is held (zero-order hold):
    /// every method calls this once per step, before its stages, and passes what it
    /// returns to each [`eval`](Self::eval) of that step, as do
    /// [`derivative`](Self::derivative) and [`linearize`](crate::linearize::linearize).
    /// A model whose derivative depends on the input through a costly map of the
    /// input alone computes that map here, into fields of its `Params` which `eval`
    /// then reads (see the [module docs](self#inputs-held-over-a-step)). Anyone who
    /// calls `eval` directly must do the same. The default returns `params`
    /// unchanged, which the compiler removes.
    #[inline(always)]
    fn hold_input<'a, R: Real>(params: &Self::Params<'a, R>, input: &[R; NU]) -> Self::Params<'a, R>
    where
        Self: 'a,
    {
        let _ = input;
        *params
    }

    /// The largest decay rate `λ` (1/s) of the model's linear(ised) dynamics, if the
    /// model has a fixed one (e.g. `k2` for the DC motor, notes eq. (8)). Fixed-step
    /// methods are stable only for `λ·dt` within their stability bound
    /// ([`FixedStep::STABILITY_BOUND`]); [`check_stable_step`] uses this. `None`
    /// (the default) means the model has no such rate (e.g. the kinematic unicycle).
    fn fastest_rate(&self) -> Option<f64> {
        None
    }

    /// Check that `input` is one the model can be driven with (e.g. duty cycles within
    /// `[−100, 100]` %, notes §3). Batched rollouts call it on every open-loop control
    /// row as they read it, so a request the actuator cannot meet is reported rather
    /// than silently clamped. The default accepts every input.
    ///
    /// # Errors
    /// A typed [`Error`](crate::Error) naming the input component and its rule.
    fn check_input(&self, input: &Input<NU>) -> crate::Result<()> {
        let _ = input;
        Ok(())
    }

    /// The time derivative `ẋ = f(x, u)` of one robot ([`eval`](Self::eval) on `f64`).
    #[inline]
    fn derivative(&self, state: &State<NX>, input: &Input<NU>) -> State<NX> {
        let p = Self::params::<f64>(&Gather::one(self));
        let x: [f64; NX] = (*state).into();
        let u: [f64; NU] = (*input).into();
        let p = Self::hold_input(&p, &u);
        State::<NX>::from(Self::eval(&p, &x, &u, &heading_of::<Self, f64, NX, NU>(&x)))
    }
}

/// `(sin, cos)` of the model's heading in `x`, or NaN for a model without one.
#[inline(always)]
pub fn heading_of<M, R, const NX: usize, const NU: usize>(x: &[R; NX]) -> SinCos<R>
where
    M: Dynamics<NX, NU>,
    R: Real,
{
    match M::HEADING {
        Some(i) => SinCos::of(x[i]),
        None => SinCos::none(),
    }
}

/// A model whose zero-order-hold step has a closed form (e.g. the DC motor's
/// `ω[k+1] = a ω[k] + (k1/k2)(1 − a) e[k]`, or the unicycle's circular arc), written
/// once for every number type like [`Dynamics::eval`].
pub trait ExactStep<const NX: usize, const NU: usize>: Dynamics<NX, NU> {
    /// Per-lane constants of the step that depend on the parameters and `dt` only
    /// (e.g. `a = exp(−k2 dt)`), computed once per block of robots.
    type Coefficients<R: Real>: Copy + Send + Sync;

    /// The step's constants for step `dt` (s).
    fn exact_coefficients<R: Real>(params: &Self::Params<'_, R>, dt: f64) -> Self::Coefficients<R>;

    /// The exact state after `dt` seconds with `input` held constant, for every lane.
    /// `params` are those [`hold_input`](Dynamics::hold_input) returned for `input`.
    fn exact<R: Real>(
        params: &Self::Params<'_, R>,
        coefficients: &Self::Coefficients<R>,
        state: &[R; NX],
        input: &[R; NU],
        heading: &SinCos<R>,
        dt: f64,
    ) -> [R; NX];

    /// The exact state of one robot after `dt` seconds with `input` held constant.
    fn exact_step(&self, state: &State<NX>, input: &Input<NU>, dt: f64) -> State<NX> {
        Exact.step(self, state, input, dt)
    }
}

/// A state-feedback law evaluated once per step inside a closed-loop rollout,
/// written once for every number type like [`Dynamics::eval`].
///
/// It is a pure function of the robot (through per-robot
/// [`Params`](Self::Params), e.g. a reference's phase), the time at the start of the
/// step `t = k·dt` (s) and the state at that time; the returned input is held over
/// the step (zero-order hold). Being pure, it gives the same results whatever the
/// thread count.
pub trait Controller<const NX: usize, const NU: usize>: Send + Sync {
    /// Per-robot data of the law, one value per lane (`()` when there is none).
    type Params<'a, R: Real>: Copy
    where
        Self: 'a;

    /// Index of the heading `ψ` (rad) the law reads from the state, if any: it then
    /// receives `(sin ψ, cos ψ)` in [`eval`](Self::eval).
    const HEADING: Option<usize> = None;

    /// The per-robot data for the robots `robots` of one block (lane `l` holds robot
    /// `robots[l]`).
    fn params<'a, R: Real>(&'a self, robots: &[usize]) -> Self::Params<'a, R>;

    /// The input of every lane for the step that starts at time `t` (s).
    fn eval<R: Real>(
        &self,
        params: &Self::Params<'_, R>,
        t: f64,
        state: &[R; NX],
        heading: &SinCos<R>,
    ) -> [R; NU];

    /// The fastest rate (1/s) at which the law makes the loop respond, if it has one
    /// (e.g. the tracking gain `K` of a hand-point tracker: the error decays as
    /// `exp(−K t)`). Closed-loop rollouts check `rate·dt` against the method's
    /// stability bound, as open loop does with [`Dynamics::fastest_rate`].
    fn closed_loop_rate(&self) -> Option<f64> {
        None
    }

    /// The input of robot `robot` for the step that starts at time `t` (s) in
    /// `state` ([`eval`](Self::eval) on `f64`).
    fn control(&self, robot: usize, t: f64, state: &State<NX>) -> Input<NU> {
        let p = self.params::<f64>(&[robot]);
        let x: [f64; NX] = (*state).into();
        let heading = match Self::HEADING {
            Some(i) => SinCos::of(x[i]),
            None => SinCos::none(),
        };
        Input::<NU>::from(self.eval(&p, t, &x, &heading))
    }
}

/// A fixed-step one-step method for models of type `M`, generic over [`Real`].
///
/// `dt` is taken as given (callers validate it once, e.g. with
/// [`check::time_step`](crate::error::check::time_step)), so a step never fails.
pub trait FixedStep<M, const NX: usize, const NU: usize>: Copy + Send + Sync
where
    M: Dynamics<NX, NU>,
{
    /// Short name used in messages (`"euler"`, `"rk4"`, `"exact"`).
    const NAME: &'static str;
    /// The method's stability bound on the negative real axis: a linear decay
    /// `ẋ = −λx` is integrated stably for `0 < λ·dt ≤ STABILITY_BOUND`
    /// (2 for Euler, ≈ 2.785 for RK4, unbounded for the exact step).
    const STABILITY_BOUND: f64;

    /// Per-lane constants of the method for the model and `dt` (the exact step's
    /// `exp(−λ dt)`; nothing for Euler and RK4), computed once per block.
    type Coefficients<R: Real>: Copy + Send + Sync;

    /// The constants for step `dt` (s).
    fn coefficients<R: Real>(params: &M::Params<'_, R>, dt: f64) -> Self::Coefficients<R>;

    /// Advance every lane of `state` by `dt` seconds with `input` held constant.
    /// `heading` is `(sin, cos)` of the heading at the start (when
    /// [`M::HEADING`](Dynamics::HEADING) is set) and is updated to the new heading's.
    fn advance<R: Real>(
        params: &M::Params<'_, R>,
        coefficients: &Self::Coefficients<R>,
        state: &mut [R; NX],
        heading: &mut SinCos<R>,
        input: &[R; NU],
        dt: f64,
    );

    /// Advance one robot's `state` by `dt` seconds with `input` held constant.
    #[inline]
    fn step(&self, model: &M, state: &State<NX>, input: &Input<NU>, dt: f64) -> State<NX> {
        let p = M::params::<f64>(&Gather::one(model));
        let c = Self::coefficients(&p, dt);
        let mut x: [f64; NX] = (*state).into();
        let u: [f64; NU] = (*input).into();
        let mut heading = heading_of::<M, f64, NX, NU>(&x);
        Self::advance(&p, &c, &mut x, &mut heading, &u, dt);
        State::<NX>::from(x)
    }
}

/// The largest `h = λ dt` for which classic RK4 is stable on `ẋ = −λ x`, `λ > 0`:
/// the root of `|1 − h + h²/2 − h³/6 + h⁴/24| = 1` on the negative real axis.
/// A step past `RK4_STABILITY_BOUND / λ` makes the RK4 solution of a stable model grow
/// without bound.
pub const RK4_STABILITY_BOUND: f64 = 2.785_293_563_405_282;

/// Explicit (forward) Euler: `x + dt f(x, u)`. Global error O(dt).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Euler;

/// Classic fourth-order Runge–Kutta. Global error O(dt⁴).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Rk4;

/// The model's closed-form zero-order-hold step ([`ExactStep`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Exact;

/// `x + k·h`, component-wise.
#[inline(always)]
fn axpy<R: Real, const NX: usize>(x: &[R; NX], k: &[R; NX], h: f64) -> [R; NX] {
    let mut r = *x;
    for j in 0..NX {
        r[j] = x[j] + k[j] * h;
    }
    r
}

/// `(sin, cos)` of the heading of `to`, from those of `from` (see [`Real::turn_to`]).
#[inline(always)]
fn turn<M, R, const NX: usize, const NU: usize>(
    to: &[R; NX],
    from: &[R; NX],
    heading: &SinCos<R>,
) -> SinCos<R>
where
    M: Dynamics<NX, NU>,
    R: Real,
{
    match M::HEADING {
        Some(i) => R::turn_to(to[i], from[i], *heading),
        None => *heading,
    }
}

impl<M, const NX: usize, const NU: usize> FixedStep<M, NX, NU> for Euler
where
    M: Dynamics<NX, NU>,
{
    const NAME: &'static str = "euler";
    const STABILITY_BOUND: f64 = 2.0;
    type Coefficients<R: Real> = ();

    #[inline(always)]
    fn coefficients<R: Real>(_: &M::Params<'_, R>, _: f64) {}

    #[inline(always)]
    fn advance<R: Real>(
        params: &M::Params<'_, R>,
        _: &(),
        state: &mut [R; NX],
        heading: &mut SinCos<R>,
        input: &[R; NU],
        dt: f64,
    ) {
        let params = &M::hold_input(params, input);
        let x0 = *state;
        let k1 = M::eval(params, &x0, input, heading);
        *state = axpy(&x0, &k1, dt);
        *heading = turn::<M, R, NX, NU>(state, &x0, heading);
    }
}

impl<M, const NX: usize, const NU: usize> FixedStep<M, NX, NU> for Rk4
where
    M: Dynamics<NX, NU>,
{
    const NAME: &'static str = "rk4";
    const STABILITY_BOUND: f64 = RK4_STABILITY_BOUND;
    type Coefficients<R: Real> = ();

    #[inline(always)]
    fn coefficients<R: Real>(_: &M::Params<'_, R>, _: f64) {}

    /// The stages are combined in a fixed order, `x + dt/6 (k1 + 2 (k2 + k3) + k4)`,
    /// the same on every number type.
    #[inline(always)]
    fn advance<R: Real>(
        params: &M::Params<'_, R>,
        _: &(),
        state: &mut [R; NX],
        heading: &mut SinCos<R>,
        input: &[R; NU],
        dt: f64,
    ) {
        let (half, sixth) = (0.5 * dt, dt / 6.0);
        let params = &M::hold_input(params, input);
        let x0 = *state;
        let k1 = M::eval(params, &x0, input, heading);
        let x2 = axpy(&x0, &k1, half);
        let k2 = M::eval(params, &x2, input, &turn::<M, R, NX, NU>(&x2, &x0, heading));
        let x3 = axpy(&x0, &k2, half);
        let k3 = M::eval(params, &x3, input, &turn::<M, R, NX, NU>(&x3, &x0, heading));
        let x4 = axpy(&x0, &k3, dt);
        let h4 = turn::<M, R, NX, NU>(&x4, &x0, heading);
        let k4 = M::eval(params, &x4, input, &h4);
        for j in 0..NX {
            state[j] = x0[j] + (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * sixth;
        }
        // The result's heading is within O(dt·Δψ̇) of the last stage's: a near turn.
        if let Some(i) = M::HEADING {
            *heading = R::turn_to_near(state[i], x4[i], h4);
        }
    }
}

impl<M, const NX: usize, const NU: usize> FixedStep<M, NX, NU> for Exact
where
    M: ExactStep<NX, NU>,
{
    const NAME: &'static str = "exact";
    const STABILITY_BOUND: f64 = f64::INFINITY;
    type Coefficients<R: Real> = M::Coefficients<R>;

    #[inline(always)]
    fn coefficients<R: Real>(params: &M::Params<'_, R>, dt: f64) -> M::Coefficients<R> {
        M::exact_coefficients(params, dt)
    }

    #[inline(always)]
    fn advance<R: Real>(
        params: &M::Params<'_, R>,
        coefficients: &M::Coefficients<R>,
        state: &mut [R; NX],
        heading: &mut SinCos<R>,
        input: &[R; NU],
        dt: f64,
    ) {
        let params = &M::hold_input(params, input);
        let x0 = *state;
        *state = M::exact(params, coefficients, &x0, input, heading, dt);
        *heading = turn::<M, R, NX, NU>(state, &x0, heading);
    }
}

/// One classic RK4 step of `model` from `state` over `dt` seconds, input held
/// ([`Rk4`]'s [`step`](FixedStep::step)).
#[inline]
pub fn rk4_step<M, const NX: usize, const NU: usize>(
    model: &M,
    state: &State<NX>,
    input: &Input<NU>,
    dt: f64,
) -> State<NX>
where
    M: Dynamics<NX, NU>,
{
    Rk4.step(model, state, input, dt)
}

/// The zero-order-hold coefficients `(a, b)` of `ẋ = −λ x + g u` over a step `dt`
/// (s): `a = exp(−λ dt)`, `b = g (1 − a)/λ = −g exp_m1(−λ dt)/λ` (`g dt` at
/// `λ = 0`): `exp_m1` keeps full precision for small `λ dt`, where `1 − a` would
/// cancel, and is accurate for every `λ dt`, so one division serves every case.
/// `λ ≥ 0` (1/s). Lane-wise with the lanes' `exp` and `exp_m1` (which share their
/// series for `|λ dt| ≤ 1/32`).
#[inline(always)]
pub fn zoh_first_order<R: Real>(decay_rate: R, input_gain: R, dt: f64) -> (R, R) {
    let z = decay_rate * -dt;
    let b = R::select(
        z.abs().le(R::splat(0.0)),
        input_gain * dt,
        -(input_gain * z.exp_m1()) / decay_rate,
    );
    (z.exp(), b)
}

/// Check that `dt` is a valid step (finite, > 0) and within the stability bound of
/// `method` for `model`'s [`fastest_rate`](Dynamics::fastest_rate).
///
/// # Errors
/// [`Error::StepTooLarge`](crate::Error::StepTooLarge) naming the limit
/// `STABILITY_BOUND / λ` when `λ·dt` exceeds it; the errors of
/// [`check::time_step`](crate::error::check::time_step) for a bad `dt`.
pub fn check_stable_step<S, M, const NX: usize, const NU: usize>(
    _method: S,
    model: &M,
    dt: f64,
) -> crate::Result<()>
where
    S: FixedStep<M, NX, NU>,
    M: Dynamics<NX, NU>,
{
    crate::error::check::time_step(dt)?;
    if let Some(rate) = model.fastest_rate() {
        check_rate::<S, M, NX, NU>(rate, dt, "fastest decay rate")?;
    }
    Ok(())
}

/// Check a closed loop's step: the model's own rate as [`check_stable_step`], and the
/// controller's [`closed_loop_rate`](Controller::closed_loop_rate) against the
/// method's bound (for the exact step too: the controller's input is held over the
/// step, so `rate·dt` must stay within the bound of the explicit scheme the sampled
/// loop then is, taken as Euler's 2 for any method — a sampled proportional loop
/// `e[k+1] = (1 − K dt) e[k]` diverges for `K dt > 2`).
///
/// # Errors
/// As [`check_stable_step`], naming the controller's rate in the reason.
// Negated comparisons: a NaN limit or step refuses too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn check_stable_closed_loop<S, M, C, const NX: usize, const NU: usize>(
    method: S,
    model: &M,
    controller: &C,
    dt: f64,
) -> crate::Result<()>
where
    S: FixedStep<M, NX, NU>,
    M: Dynamics<NX, NU>,
    C: Controller<NX, NU>,
{
    check_stable_step(method, model, dt)?;
    if let Some(rate) = controller.closed_loop_rate() {
        let bound = if S::STABILITY_BOUND.is_finite() {
            S::STABILITY_BOUND
        } else {
            2.0
        };
        let limit = bound / rate;
        if !(dt <= limit) {
            return Err(crate::Error::StepTooLarge {
                dt,
                limit,
                method: S::NAME,
                reason: format!(
                    "the controller's closed-loop rate is {rate} 1/s (e.g. its gain); the \
                     sampled loop needs rate·dt <= {bound}"
                ),
            });
        }
    }
    Ok(())
}

#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn check_rate<S, M, const NX: usize, const NU: usize>(
    rate: f64,
    dt: f64,
    what: &str,
) -> crate::Result<()>
where
    S: FixedStep<M, NX, NU>,
    M: Dynamics<NX, NU>,
{
    let limit = S::STABILITY_BOUND / rate;
    // Negated so that a NaN rate (never produced by a validated model) refuses too.
    if !(dt <= limit) {
        return Err(crate::Error::StepTooLarge {
            dt,
            limit,
            method: S::NAME,
            reason: format!(
                "{what} {rate} 1/s; {} needs rate·dt <= {}",
                S::NAME,
                S::STABILITY_BOUND
            ),
        });
    }
    Ok(())
}

/// Integrate `steps` fixed steps of `dt` with a constant `input`, returning the final
/// state. A convenience for tests and examples; batched work goes through
/// [`crate::rollout`].
pub fn integrate_fixed<S, M, const NX: usize, const NU: usize>(
    method: S,
    model: &M,
    state: &State<NX>,
    input: &Input<NU>,
    dt: f64,
    steps: usize,
) -> State<NX>
where
    S: FixedStep<M, NX, NU>,
    M: Dynamics<NX, NU>,
{
    let mut x = *state;
    for _ in 0..steps {
        x = method.step(model, &x, input, dt);
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẋ = −x + u: exact solution known.
    struct Decay;
    impl Dynamics<1, 1> for Decay {
        type Params<'a, R: Real> = ();
        fn params<'a, R: Real>(_: &Gather<'a, Self>) {}
        fn eval<R: Real>(_: &(), x: &[R; 1], u: &[R; 1], _: &SinCos<R>) -> [R; 1] {
            [u[0] - x[0]]
        }
    }

    struct Stiff(f64);
    impl Dynamics<1, 1> for Stiff {
        type Params<'a, R: Real> = R;
        fn params<'a, R: Real>(g: &Gather<'a, Self>) -> R {
            g.get(|m| m.0)
        }
        fn eval<R: Real>(k: &R, x: &[R; 1], u: &[R; 1], _: &SinCos<R>) -> [R; 1] {
            [*k * (u[0] - x[0])]
        }
        fn fastest_rate(&self) -> Option<f64> {
            Some(self.0)
        }
    }

    impl ExactStep<1, 1> for Stiff {
        type Coefficients<R: Real> = R;
        fn exact_coefficients<R: Real>(k: &R, dt: f64) -> R {
            (*k * -dt).exp()
        }
        fn exact<R: Real>(_: &R, a: &R, x: &[R; 1], u: &[R; 1], _: &SinCos<R>, _: f64) -> [R; 1] {
            [u[0] + (x[0] - u[0]) * *a]
        }
    }

    #[test]
    fn rk4_stability_bound_is_where_the_amplification_factor_reaches_one() {
        let z = <Rk4 as FixedStep<Stiff, 1, 1>>::STABILITY_BOUND;
        let r = |z: f64| 1.0 - z + z * z / 2.0 - z.powi(3) / 6.0 + z.powi(4) / 24.0;
        assert!((r(z).abs() - 1.0).abs() < 1e-12);
        assert!(r(z * 0.99).abs() < 1.0 && r(z * 1.01).abs() > 1.0);
    }

    #[test]
    fn stable_step_check_names_the_limit() {
        let m = Stiff(100.0);
        assert!(check_stable_step(Rk4, &m, 0.027).is_ok());
        let e = check_stable_step(Rk4, &m, 0.03).unwrap_err();
        match e {
            crate::Error::StepTooLarge { limit, method, .. } => {
                assert!((limit - 0.02785293563405282).abs() < 1e-15);
                assert_eq!(method, "rk4");
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(check_stable_step(Euler, &m, 0.021).is_err());
        assert!(check_stable_step(Exact, &m, 1e9).is_ok());
        assert!(check_stable_step(Rk4, &m, -1.0).is_err());
        // A model without a rate only needs a valid step.
        assert!(check_stable_step(Rk4, &Decay, 10.0).is_ok());
    }

    #[test]
    fn rk4_and_euler_converge_at_their_orders() {
        let x0 = State::<1>::new(0.0);
        let u = Input::<1>::new(1.0);
        let exact = 1.0 - (-1.0f64).exp();
        let err = |s: &dyn Fn(usize) -> f64, n| (s(n) - exact).abs();
        let rk4 = |n: usize| integrate_fixed(Rk4, &Decay, &x0, &u, 1.0 / n as f64, n)[0];
        let eul = |n: usize| integrate_fixed(Euler, &Decay, &x0, &u, 1.0 / n as f64, n)[0];
        let p_rk4 = (err(&rk4, 10) / err(&rk4, 20)).log2();
        let p_eul = (err(&eul, 100) / err(&eul, 200)).log2();
        assert!((p_rk4 - 4.0).abs() < 0.15, "rk4 order {p_rk4}");
        assert!((p_eul - 1.0).abs() < 0.05, "euler order {p_eul}");
    }

    #[test]
    fn exact_step_is_the_closed_form() {
        let m = Stiff(3.0);
        let x = Exact.step(&m, &State::<1>::new(2.0), &Input::<1>::new(0.5), 0.2);
        assert!((x[0] - (0.5 + 1.5 * (-0.6f64).exp())).abs() < 1e-15);
    }

    #[test]
    fn zoh_coefficients_cover_zero_small_and_large_rates() {
        let (a, b) = zoh_first_order(0.0, 2.0, 0.1);
        assert_eq!((a, b), (1.0, 2.0 * 0.1));
        let (a, b) = zoh_first_order(1e-12, 1.0, 1.0);
        assert!((a - (1.0 - 1e-12)).abs() < 1e-20 && (b - (1.0 - 0.5e-12)).abs() < 1e-20);
        let (a, b) = zoh_first_order(50.0, 4.0, 0.1);
        assert!((a - (-5.0f64).exp()).abs() < 1e-18);
        assert!((b - 4.0 * (1.0 - (-5.0f64).exp()) / 50.0).abs() < 1e-16);
        // b to 8 ulp of g(1 − e^z)/λ over rates from 1e-9 to 3e8 (1/s).
        for k in 0..1400 {
            let rate = 1e-9 * 1.02f64.powi(k);
            let (_, b) = zoh_first_order(rate, 3.0, 0.01);
            let z = -rate * 0.01;
            // The series where its omitted terms are below 1e-20 relative, 1 − e^z
            // where it loses at most 4 bits; between them no independent value.
            let one_minus_a = if z.abs() < 1e-5 {
                -z * (1.0 + z / 2.0 + z * z / 6.0 + z * z * z / 24.0)
            } else if z.abs() > 0.1 {
                1.0 - z.exp()
            } else {
                continue;
            };
            let want = 3.0 * one_minus_a / rate;
            let ulp = f64::EPSILON * want.abs();
            assert!(
                (b - want).abs() <= 8.0 * ulp,
                "b at λ {rate:e}: {b:e} vs {want:e}"
            );
        }
    }
}
