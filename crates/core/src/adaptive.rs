//! Adaptive Dormand–Prince 5(4) integration (see [models](crate::models), integration).
//!
//! The embedded explicit Runge–Kutta pair of Dormand and Prince (1980) in the form of
//! Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*, §II.4–5
//! (their DOPRI5): the fifth-order solution is propagated, the difference to the
//! embedded fourth-order one estimates the local error, and the last stage is the
//! first of the next step (FSAL), so an accepted step costs six evaluations.
//!
//! With the input held constant over the whole interval (zero-order hold), it gives a
//! reference solution to a chosen tolerance for models without a closed form, and a
//! check on the fixed-step methods of [`crate::integrate`]. Each step works on
//! stack-allocated [`State`]s: nothing is allocated while integrating.

use crate::error::{Error, Result, check};
use crate::integrate::{Dynamics, Input, State};

// Butcher tableau of DOPRI5 (Hairer, Nørsett & Wanner, Table 5.2).
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Fifth- minus fourth-order weights: the local error estimate.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Step-size controller constants (Hairer's defaults): safety factor, and the
/// bounds on the ratio of successive steps.
const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;

/// The adaptive Dormand–Prince 5(4) integrator with its tolerances and limits.
///
/// A step is accepted when the RMS norm of the local error, component `i` scaled by
/// `atol + rtol · max(|x_i|, |x_new_i|)`, is at most 1; the next step is
/// `h · clamp(0.9 · err^(−1/5), 0.2, 10)` (no growth right after a rejection).
///
/// ```
/// use diffdrive_core::adaptive::DormandPrince;
/// use diffdrive_core::motor::{DcMotor, DcMotorParams};
/// use diffdrive_core::{Input, State};
/// let motor = DcMotor::new(DcMotorParams::illustrative_soccer())?;
/// let sol = DormandPrince::new(1e-9, 1e-9)?
///     .integrate(&motor, &State::<1>::zeros(), &Input::<1>::new(5.0), 0.0, 0.2)?;
/// let exact = motor.dc_gain() * 5.0 * (1.0 - (-motor.decay_rate() * 0.2).exp());
/// assert!((sol.state[0] - exact).abs() < 1e-7);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DormandPrince {
    rtol: f64,
    atol: f64,
    max_steps: usize,
    initial_step: Option<f64>,
    min_step: f64,
}

/// The result of an adaptive integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution<const NX: usize> {
    /// State at the final time (model units).
    pub state: State<NX>,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected step attempts.
    pub rejected: usize,
    /// Evaluations of the model's derivative.
    pub evaluations: usize,
}

impl DormandPrince {
    /// Default limit on step attempts (accepted + rejected) per call.
    pub const DEFAULT_MAX_STEPS: usize = 100_000;

    /// An integrator with relative tolerance `rtol` (dimensionless, in `[0, 1]`) and
    /// absolute tolerance `atol` (state units, ≥ 0), not both zero. The initial step
    /// is chosen automatically (Hairer's starting-step algorithm), the minimum step
    /// is 0 (only a step too small to advance time fails) and at most
    /// [`DEFAULT_MAX_STEPS`](Self::DEFAULT_MAX_STEPS) attempts are made.
    ///
    /// # Errors
    /// [`Error::NotFinite`], [`Error::OutOfRange`] naming `rtol`,
    /// [`Error::Negative`] naming `atol`, or [`Error::Invalid`] naming `atol` when
    /// both are zero.
    pub fn new(rtol: f64, atol: f64) -> Result<Self> {
        let rtol = check::in_range("rtol", rtol, 0.0, 1.0)?;
        let atol = check::non_negative("atol", atol)?;
        if rtol == 0.0 && atol == 0.0 {
            return Err(Error::Invalid {
                name: "atol",
                value: atol,
                rule: "rtol and atol cannot both be zero".into(),
            });
        }
        Ok(Self {
            rtol,
            atol,
            max_steps: Self::DEFAULT_MAX_STEPS,
            initial_step: None,
            min_step: 0.0,
        })
    }

    /// The same integrator allowed `max_steps` (≥ 1) step attempts per call.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming `max_steps` when it is zero.
    pub fn with_max_steps(self, max_steps: usize) -> Result<Self> {
        if max_steps == 0 {
            return Err(Error::Invalid {
                name: "max_steps",
                value: 0.0,
                rule: "must be at least 1".into(),
            });
        }
        Ok(Self { max_steps, ..self })
    }

    /// The same integrator starting with step `initial_step` (s, > 0) instead of the
    /// automatic choice (it is still cut to the interval).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `initial_step`.
    pub fn with_initial_step(self, initial_step: f64) -> Result<Self> {
        Ok(Self {
            initial_step: Some(check::positive("initial_step", initial_step)?),
            ..self
        })
    }

    /// The same integrator failing when the controller wants a step below
    /// `min_step` (s, ≥ 0), except for the final step cut to reach the end time.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::Negative`] naming `min_step`.
    pub fn with_min_step(self, min_step: f64) -> Result<Self> {
        Ok(Self {
            min_step: check::non_negative("min_step", min_step)?,
            ..self
        })
    }

    /// Relative tolerance.
    pub fn rtol(&self) -> f64 {
        self.rtol
    }
    /// Absolute tolerance, state units.
    pub fn atol(&self) -> f64 {
        self.atol
    }
    /// Largest number of step attempts per call.
    pub fn max_steps(&self) -> usize {
        self.max_steps
    }
    /// The fixed initial step, s, if one was set.
    pub fn initial_step(&self) -> Option<f64> {
        self.initial_step
    }
    /// Smallest step the controller may take, s.
    pub fn min_step(&self) -> f64 {
        self.min_step
    }

    /// Integrate `model` from `state` at time `t0` to `t1` (s, `t0 ≤ t1`) with
    /// `input` held constant.
    ///
    /// # Errors
    /// [`Error::NotFinite`] naming `t0`, `t1` or `state`; [`Error::Invalid`] naming
    /// `t1` when `t1 < t0`; [`Error::IntegrationFailed`] when the step attempts run
    /// out, the step falls below the minimum or stops advancing time (e.g. the model
    /// produces NaN or blows up).
    pub fn integrate<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        state: &State<NX>,
        input: &Input<NU>,
        t0: f64,
        t1: f64,
    ) -> Result<Solution<NX>>
    where
        M: Dynamics<NX, NU>,
    {
        let mut run = self.start(model, state, input, t0, &[t1], "t1")?;
        run.advance_to(self, model, input, t1)?;
        Ok(run.solution())
    }

    /// Integrate from `state` at `t0` and return the states at each of `times`
    /// (s, non-decreasing, none before `t0`), with `input` held constant. One run
    /// covers all of them: the step size carries over from one time to the next,
    /// and steps are cut to land on each requested time.
    ///
    /// # Errors
    /// As [`integrate`](Self::integrate), with [`Error::NotFinite`] naming `times`
    /// and [`Error::NotMonotone`] naming `times` when they decrease (or start before
    /// `t0`).
    pub fn integrate_to_times<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        state: &State<NX>,
        input: &Input<NU>,
        t0: f64,
        times: &[f64],
    ) -> Result<Vec<State<NX>>>
    where
        M: Dynamics<NX, NU>,
    {
        let mut run = self.start(model, state, input, t0, times, "times")?;
        let mut out = Vec::with_capacity(times.len());
        for &t in times {
            run.advance_to(self, model, input, t)?;
            out.push(run.state);
        }
        Ok(out)
    }

    /// Validate the arguments and set up a run at `t0` (evaluating `f(x0)`, plus one
    /// more evaluation for the automatic initial step). `name` is how errors call
    /// `times`.
    fn start<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        state: &State<NX>,
        input: &Input<NU>,
        t0: f64,
        times: &[f64],
        name: &'static str,
    ) -> Result<Run<NX>>
    where
        M: Dynamics<NX, NU>,
    {
        let t0 = check::finite("t0", t0)?;
        for &x in state.iter() {
            check::finite("state", x)?;
        }
        let mut previous = t0;
        for (index, &t) in times.iter().enumerate() {
            check::finite(name, t)?;
            if t < previous {
                if index == 0 {
                    return Err(Error::Invalid {
                        name,
                        value: t,
                        rule: format!("must not be before t0 = {t0}"),
                    });
                }
                return Err(Error::NotMonotone {
                    name,
                    index,
                    value: t,
                    previous,
                });
            }
            previous = t;
        }
        let derivative = model.derivative(state, input);
        let mut run = Run {
            t: t0,
            state: *state,
            derivative,
            h: 0.0,
            steps: 0,
            rejected: 0,
            evaluations: 1,
            reject_last: false,
        };
        let span = times.last().map_or(0.0, |&t| t - t0);
        run.h = match self.initial_step {
            Some(h) => h,
            None if span > 0.0 => self.starting_step(model, input, &mut run, span),
            None => 0.0,
        };
        Ok(run)
    }

    /// Hairer, Nørsett & Wanner's starting-step algorithm (§II.4): a step whose
    /// explicit-Euler error estimate meets the tolerance, capped by the span.
    fn starting_step<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        input: &Input<NU>,
        run: &mut Run<NX>,
        span: f64,
    ) -> f64
    where
        M: Dynamics<NX, NU>,
    {
        let scale = run.state.map(|x| self.atol + self.rtol * x.abs());
        let d0 = rms_scaled(&run.state, &scale);
        let d1 = rms_scaled(&run.derivative, &scale);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        }
        .min(span);
        let probe = run.state + run.derivative * h0;
        let f1 = model.derivative(&probe, input);
        run.evaluations += 1;
        let d2 = rms_scaled(&(f1 - run.derivative), &scale) / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (1e-6f64).max(h0 * 1e-3)
        } else {
            (0.01 / d1.max(d2)).powf(0.2)
        };
        let h = (100.0 * h0).min(h1).min(span);
        if h.is_finite() && h > 0.0 { h } else { span }
    }
}

/// The state of one integration run between requested times.
struct Run<const NX: usize> {
    t: f64,
    state: State<NX>,
    /// `f(state)`: the first stage of the next step (FSAL).
    derivative: State<NX>,
    /// The step the controller proposes next, s.
    h: f64,
    steps: usize,
    rejected: usize,
    evaluations: usize,
    reject_last: bool,
}

impl<const NX: usize> Run<NX> {
    fn solution(&self) -> Solution<NX> {
        Solution {
            state: self.state,
            steps: self.steps,
            rejected: self.rejected,
            evaluations: self.evaluations,
        }
    }

    fn fail(&self, reason: String) -> Error {
        Error::IntegrationFailed { t: self.t, reason }
    }

    /// Step until `t_end`, the last step cut to land on it exactly.
    fn advance_to<M, const NU: usize>(
        &mut self,
        method: &DormandPrince,
        model: &M,
        input: &Input<NU>,
        t_end: f64,
    ) -> Result<()>
    where
        M: Dynamics<NX, NU>,
    {
        while self.t < t_end {
            if self.steps + self.rejected >= method.max_steps {
                return Err(self.fail(format!(
                    "max_steps = {} step attempts used before reaching t = {t_end} s",
                    method.max_steps
                )));
            }
            let remaining = t_end - self.t;
            let proposed = self.h;
            let last = proposed >= remaining;
            let h = if last { remaining } else { proposed };
            if !last && h < method.min_step {
                return Err(self.fail(format!(
                    "step {h} s is below min_step = {} s",
                    method.min_step
                )));
            }
            if h.is_nan() || h <= 0.0 || self.t + h == self.t {
                return Err(self.fail(format!(
                    "step size {h} s no longer advances time (tolerance rtol = {}, atol = {} \
                     not attainable, or the state is not finite)",
                    method.rtol, method.atol
                )));
            }
            let (candidate, derivative, err) = self.attempt(method, model, input, h);
            if err <= 1.0 {
                self.t = if last { t_end } else { self.t + h };
                self.state = candidate;
                self.derivative = derivative;
                self.steps += 1;
                let growth = if self.reject_last { 1.0 } else { MAX_FACTOR };
                self.h = h * (SAFETY * err.powf(-0.2)).clamp(MIN_FACTOR, growth);
                if last && h < proposed {
                    // A step cut to land on t_end says little about the step the
                    // solution allows: carry the earlier proposal to the next time.
                    self.h = proposed;
                }
                self.reject_last = false;
            } else {
                self.rejected += 1;
                self.reject_last = true;
                // NaN error (a non-finite stage) shrinks as hard as allowed.
                let factor = if err.is_finite() {
                    (SAFETY * err.powf(-0.2)).clamp(MIN_FACTOR, 1.0)
                } else {
                    MIN_FACTOR
                };
                self.h = h * factor;
            }
        }
        Ok(())
    }

    /// One DOPRI5 step of `h`: the fifth-order candidate, its derivative (the next
    /// first stage) and the scaled RMS error estimate (NaN-safe: NaN compares as
    /// rejected).
    fn attempt<M, const NU: usize>(
        &mut self,
        method: &DormandPrince,
        model: &M,
        input: &Input<NU>,
        h: f64,
    ) -> (State<NX>, State<NX>, f64)
    where
        M: Dynamics<NX, NU>,
    {
        let x = &self.state;
        let k1 = self.derivative;
        let k2 = model.derivative(&(x + k1 * (h * A21)), input);
        let k3 = model.derivative(&(x + (k1 * A31 + k2 * A32) * h), input);
        let k4 = model.derivative(&(x + (k1 * A41 + k2 * A42 + k3 * A43) * h), input);
        let k5 = model.derivative(
            &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
            input,
        );
        let k6 = model.derivative(
            &(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
            input,
        );
        let candidate = x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
        let k7 = model.derivative(&candidate, input);
        self.evaluations += 6;
        let error = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let scale = x.zip_map(&candidate, |a, b| {
            method.atol + method.rtol * a.abs().max(b.abs())
        });
        let err = rms_scaled(&error, &scale);
        (
            candidate,
            k7,
            if err.is_nan() { f64::INFINITY } else { err },
        )
    }
}

/// `sqrt(mean((v_i / scale_i)²))`, Hairer's error norm. A zero component counts as
/// zero even where its scale is zero (pure relative tolerance at a zero state).
fn rms_scaled<const NX: usize>(v: &State<NX>, scale: &State<NX>) -> f64 {
    let sum: f64 = v
        .iter()
        .zip(scale.iter())
        .map(|(&a, &s)| if a == 0.0 { 0.0 } else { (a / s).powi(2) })
        .sum();
    (sum / NX as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tableau_rows_sum_to_their_nodes_and_weights_are_consistent() {
        let rows = [
            (A21, 0.2),
            (A31 + A32, 0.3),
            (A41 + A42 + A43, 0.8),
            (A51 + A52 + A53 + A54, 8.0 / 9.0),
            (A61 + A62 + A63 + A64 + A65, 1.0),
        ];
        for (sum, c) in rows {
            assert!((sum - c).abs() < 1e-14, "{sum} vs {c}");
        }
        assert!((B1 + B3 + B4 + B5 + B6 - 1.0).abs() < 1e-15);
        assert!((E1 + E3 + E4 + E5 + E6 + E7).abs() < 1e-15);
        // Quadrature conditions Σ w c^k = 1/(k+1): up to k = 4 for the fifth-order
        // weights b, up to k = 3 for the embedded fourth-order b* = b − e.
        let c: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
        let b = [B1, 0.0, B3, B4, B5, B6, 0.0];
        let e = [E1, 0.0, E3, E4, E5, E6, E7];
        let dot =
            |w: &[f64; 7], p: i32| -> f64 { w.iter().zip(&c).map(|(w, c)| w * c.powi(p)).sum() };
        let b_star: [f64; 7] = std::array::from_fn(|i| b[i] - e[i]);
        for k in 0..=4 {
            let exact = 1.0 / f64::from(k + 1);
            assert!((dot(&b, k) - exact).abs() < 1e-15, "b, k = {k}");
            if k <= 3 {
                assert!((dot(&b_star, k) - exact).abs() < 1e-15, "b*, k = {k}");
            }
        }
        assert!(
            (dot(&b_star, 4) - 0.2).abs() > 1e-6,
            "b* is not fifth order"
        );
    }
}
