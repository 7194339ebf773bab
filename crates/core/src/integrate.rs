//! Time integration of the models (see [models](crate::models), integration).
//!
//! Every model is a time-invariant ODE `ẋ = f(x, u)` with the input `u` held constant
//! over each step (zero-order hold). State and input sizes are part of the type
//! ([`SVector<f64, NX>`](nalgebra::SVector)), so a step allocates nothing.
//!
//! Fixed-step methods implement [`FixedStep`]: [`Euler`] (order 1), [`Rk4`] (classic
//! fourth-order Runge–Kutta, the default everywhere) and [`Exact`] for models with a
//! closed-form zero-order-hold solution ([`ExactStep`]). The adaptive embedded
//! Dormand–Prince 5(4) method lives in [`crate::adaptive`].

use nalgebra::SVector;

/// A state vector of `N` components (SI units of the model in question).
pub type State<const N: usize> = SVector<f64, N>;
/// An input vector of `N` components, held constant over a step.
pub type Input<const N: usize> = SVector<f64, N>;

/// A continuous-time model `ẋ = f(x, u)` with `NX` states and `NU` inputs.
///
/// Implementations are pure functions of `(state, input)`: no hidden state, so one
/// model can be shared by many threads and many robots.
pub trait Dynamics<const NX: usize, const NU: usize>: Send + Sync {
    /// The time derivative `ẋ = f(x, u)` (state units per second).
    fn derivative(&self, state: &State<NX>, input: &Input<NU>) -> State<NX>;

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
    /// row before they start, so a request the actuator cannot meet is reported rather
    /// than silently clamped. The default accepts every input.
    ///
    /// # Errors
    /// A typed [`Error`](crate::Error) naming the input component and its rule.
    fn check_input(&self, input: &Input<NU>) -> crate::Result<()> {
        let _ = input;
        Ok(())
    }
}

/// A model whose zero-order-hold step has a closed form (e.g. the DC motor's
/// `ω[k+1] = a ω[k] + (k1/k2)(1 − a) e[k]`, or the unicycle's circular arc).
pub trait ExactStep<const NX: usize, const NU: usize>: Dynamics<NX, NU> {
    /// The exact state after `dt` seconds with `input` held constant.
    fn exact_step(&self, state: &State<NX>, input: &Input<NU>, dt: f64) -> State<NX>;
}

/// A fixed-step one-step method for models of type `M`.
///
/// `dt` is taken as given (callers validate it once, e.g. with
/// [`check::time_step`](crate::error::check::time_step)), so a step never fails.
pub trait FixedStep<M: ?Sized, const NX: usize, const NU: usize>: Copy + Send + Sync {
    /// Short name used in messages (`"euler"`, `"rk4"`, `"exact"`).
    const NAME: &'static str;
    /// The method's stability bound on the negative real axis: a linear decay
    /// `ẋ = −λx` is integrated stably for `0 < λ·dt ≤ STABILITY_BOUND`
    /// (2 for Euler, ≈ 2.785 for RK4, unbounded for the exact step).
    const STABILITY_BOUND: f64;
    /// Advance `state` by `dt` seconds with `input` held constant.
    fn step(&self, model: &M, state: &State<NX>, input: &Input<NU>, dt: f64) -> State<NX>;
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

impl<M, const NX: usize, const NU: usize> FixedStep<M, NX, NU> for Euler
where
    M: Dynamics<NX, NU> + ?Sized,
{
    const NAME: &'static str = "euler";
    const STABILITY_BOUND: f64 = 2.0;
    #[inline]
    fn step(&self, model: &M, state: &State<NX>, input: &Input<NU>, dt: f64) -> State<NX> {
        state + model.derivative(state, input) * dt
    }
}

impl<M, const NX: usize, const NU: usize> FixedStep<M, NX, NU> for Rk4
where
    M: Dynamics<NX, NU> + ?Sized,
{
    const NAME: &'static str = "rk4";
    const STABILITY_BOUND: f64 = RK4_STABILITY_BOUND;
    #[inline]
    fn step(&self, model: &M, state: &State<NX>, input: &Input<NU>, dt: f64) -> State<NX> {
        rk4_step(model, state, input, dt)
    }
}

impl<M, const NX: usize, const NU: usize> FixedStep<M, NX, NU> for Exact
where
    M: ExactStep<NX, NU> + ?Sized,
{
    const NAME: &'static str = "exact";
    const STABILITY_BOUND: f64 = f64::INFINITY;
    #[inline]
    fn step(&self, model: &M, state: &State<NX>, input: &Input<NU>, dt: f64) -> State<NX> {
        model.exact_step(state, input, dt)
    }
}

/// One classic RK4 step of `model` from `state` over `dt` seconds, input held.
///
/// The stage combination is written out in a fixed order,
/// `x + dt/6 (k1 + 2 k2 + 2 k3 + k4)`, which the fast rollout kernels reproduce
/// bit for bit where they can.
#[inline]
pub fn rk4_step<M, const NX: usize, const NU: usize>(
    model: &M,
    state: &State<NX>,
    input: &Input<NU>,
    dt: f64,
) -> State<NX>
where
    M: Dynamics<NX, NU> + ?Sized,
{
    let half = 0.5 * dt;
    let k1 = model.derivative(state, input);
    let k2 = model.derivative(&(state + k1 * half), input);
    let k3 = model.derivative(&(state + k2 * half), input);
    let k4 = model.derivative(&(state + k3 * dt), input);
    state + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0)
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
    M: Dynamics<NX, NU> + ?Sized,
{
    crate::error::check::time_step(dt)?;
    if let Some(rate) = model.fastest_rate() {
        let limit = S::STABILITY_BOUND / rate;
        if dt > limit {
            return Err(crate::Error::StepTooLarge {
                dt,
                limit,
                method: S::NAME,
                reason: format!(
                    "fastest decay rate {rate} 1/s; {} needs rate·dt <= {}",
                    S::NAME,
                    S::STABILITY_BOUND
                ),
            });
        }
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
    M: ?Sized,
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
        fn derivative(&self, x: &State<1>, u: &Input<1>) -> State<1> {
            State::<1>::new(u[0] - x[0])
        }
    }

    struct Stiff(f64);
    impl Dynamics<1, 1> for Stiff {
        fn derivative(&self, x: &State<1>, u: &Input<1>) -> State<1> {
            State::<1>::new(self.0 * (u[0] - x[0]))
        }
        fn fastest_rate(&self) -> Option<f64> {
            Some(self.0)
        }
    }

    impl ExactStep<1, 1> for Stiff {
        fn exact_step(&self, x: &State<1>, u: &Input<1>, dt: f64) -> State<1> {
            State::<1>::new(u[0] + (x[0] - u[0]) * (-self.0 * dt).exp())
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
}
