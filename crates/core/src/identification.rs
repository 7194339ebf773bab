//! System identification from measured data: the motor constants `k1`, `k2` (notes
//! §2, "determined by system identification") and the UAV emulator's
//! steady-state speed map `f(d)` (notes §9 A2, "determined experimentally").
//!
//! # Motor identification
//!
//! [`identify_motor`] fits the identified form of eq. (8), `ω̇ = −k2 ω + k1 e`
//! (optionally `− bias`), to logged samples `(t_k, e_k, ω_k)` by least squares on the
//! exact zero-order-hold discretisation of notes §2,
//!
//! ```text
//! ω̂[k+1] = a_k ω̂[k] + (k1/k2)(1 − a_k) e[k],   a_k = exp(−k2 Δt_k),   Δt_k = t_{k+1} − t_k,
//! ```
//!
//! stepped with the motor module's own ZOH coefficients, so uneven sampling is
//! exact. The fit is *output error*: `ω̂` is simulated from the inputs and a fitted
//! initial speed, and `Σ (ω_k − ω̂_k)²` is minimised. Sensor noise on `ω` therefore
//! does not bias the estimates, as it would if the measured `ω[k]` were fed back as
//! the regressor (equation error). For a fixed `k2` the prediction is linear in
//! `(k1, ω̂_0, bias)`, so those are solved by linear least squares and only `k2` is
//! searched (variable projection): a logarithmic grid over the decay rates the
//! sampling can resolve, then a golden-section refinement. Standard errors come from
//! `σ² (JᵀJ)⁻¹` with `σ² = RSS/(n − p)` at the optimum.
//!
//! Viscous friction `β` cannot be told apart from back-EMF damping in these data
//! (it only adds `β/J` to the decay rate, see [`FirstOrderMotor`]); given the motor's
//! `K_s k_g`, [`MotorFit::friction_rate`] separates it.
//!
//! # Speed-map calibration
//!
//! [`calibrate_speed_map`] turns measured `(d, ω)` pairs into the
//! [`SpeedMap`] of the UAV emulator, detecting the dead band around `d = 0` and the
//! saturation at the ends, and reporting data that are not monotone.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result, check};
use crate::integrate::{ExactStep, Input, State};
use crate::motor::{FirstOrderMotor, ZohCoefficients};
use crate::uav::{MAX_DUTY, SpeedMap};

/// A fitted parameter and its standard error (same units as the parameter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The least-squares estimate.
    pub value: f64,
    /// Its standard error, from `σ² (JᵀJ)⁻¹`.
    pub standard_error: f64,
}

/// The result of [`identify_motor`] or [`fit_step_response`] (notes §2, eq. (8)).
///
/// The covariance is `p × p`, row-major, in the order `(k1, k2, initial_speed)` and,
/// when fitted, `bias` last.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorFit {
    /// Voltage gain `k1`, rad/s² per V.
    pub k1: Estimate,
    /// Decay rate `k2` (including any viscous friction `β/J`), 1/s.
    pub k2: Estimate,
    /// Speed at the first sample time, rad/s (fitted, not taken from the noisy
    /// first sample).
    pub initial_speed: Estimate,
    /// Constant deceleration `b` in `ω̇ = −k2 ω + k1 e − b`, rad/s² (e.g. a Coulomb
    /// friction torque over `J` while the shaft turns one way); `None` unless asked.
    pub bias: Option<Estimate>,
    /// Time constant `1/k2`, s (standard error by the delta method).
    pub time_constant: Estimate,
    /// DC gain `k1/k2`, rad/s per V (standard error by the delta method, with the
    /// `k1`–`k2` covariance).
    pub dc_gain: Estimate,
    /// Root-mean-square residual `sqrt(RSS/n)`, rad/s.
    pub residual_rms: f64,
    /// Number of samples `n` used.
    pub samples: usize,
    /// Parameter covariance `σ² (JᵀJ)⁻¹`, row-major `p × p` (order above).
    pub covariance: Vec<f64>,
    /// The identified model, ready to simulate.
    pub motor: FirstOrderMotor,
}

impl MotorFit {
    /// Number of fitted parameters `p` (3, or 4 with the bias).
    pub fn parameters(&self) -> usize {
        if self.bias.is_some() { 4 } else { 3 }
    }

    /// The fitted model's speed (rad/s) at `times` (s, strictly increasing, `n ≥ 1`)
    /// under `voltages` (V, `n` of them, each held to the next time; the last unused),
    /// starting from the fitted [`initial_speed`](Self::initial_speed) at `times[0]`
    /// and including the [`bias`](Self::bias) when fitted — the curve to plot against
    /// the measurement. Stepped with the exact ZOH discretisation (notes §2).
    ///
    /// # Errors
    /// [`Error::Shape`] naming `voltages` when the lengths differ or `times` is
    /// empty; [`Error::NotFinite`] naming the column; [`Error::NotMonotone`] naming
    /// `times`.
    pub fn predict(&self, times: &[f64], voltages: &[f64]) -> Result<Vec<f64>> {
        if voltages.len() != times.len() || times.is_empty() {
            return Err(Error::Shape {
                name: "voltages",
                expected: format!("({},) to match `times`, at least 1 sample", times.len()),
                got: format!("({},)", voltages.len()),
            });
        }
        for (name, column) in [("times", times), ("voltages", voltages)] {
            for &x in column {
                check::finite(name, x)?;
            }
        }
        strictly_increasing("times", times)?;
        let offset = self.bias.map_or(0.0, |b| b.value / self.k1.value);
        let mut speed = self.initial_speed.value;
        let mut out = Vec::with_capacity(times.len());
        out.push(speed);
        for k in 0..times.len() - 1 {
            let input = Input::<1>::new(voltages[k] - offset);
            speed = self
                .motor
                .exact_step(&State::<1>::new(speed), &input, times[k + 1] - times[k])[0];
            out.push(speed);
        }
        Ok(out)
    }

    /// The viscous-friction rate `β/J = k2 − k1 K_s k_g` (1/s), for a motor whose
    /// back-EMF constant `back_emf_per_speed` `K_s k_g` (V·s/rad) is known, e.g. from
    /// [`DcMotor::back_emf_per_speed`](crate::motor::DcMotor::back_emf_per_speed).
    /// Eq. (8) gives `k2 = k1 K_s k_g` without friction; the excess is friction.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `back_emf_per_speed`.
    pub fn friction_rate(&self, back_emf_per_speed: f64) -> Result<Estimate> {
        let c = check::positive("back_emf_per_speed", back_emf_per_speed)?;
        Ok(Estimate {
            value: self.k2.value - c * self.k1.value,
            standard_error: delta_standard_error(&self.covariance, self.parameters(), &[-c, 1.0]),
        })
    }
}

/// Standard error of `g · θ` for the leading `gradient.len()` parameters.
fn delta_standard_error(covariance: &[f64], p: usize, gradient: &[f64]) -> f64 {
    let mut variance = 0.0;
    for (i, gi) in gradient.iter().enumerate() {
        for (j, gj) in gradient.iter().enumerate() {
            variance += gi * gj * covariance[i * p + j];
        }
    }
    variance.max(0.0).sqrt()
}

/// Decades of decay rate searched beyond the sampling's resolution: from a time
/// constant this many times the record length down to this many times shorter than
/// the shortest step.
const SEARCH_MARGIN: f64 = 1.0e3;
/// Grid points per decade of `k2` before the golden-section refinement.
const GRID_PER_DECADE: f64 = 16.0;
/// Relative width in `k2` at which the refinement stops.
const REFINE_TOLERANCE: f64 = 1.0e-12;
/// Relative step of the central difference that gives `∂ω̂/∂k2`.
const DERIVATIVE_STEP: f64 = 1.0e-6;
/// Smallest reciprocal condition number of the scaled `JᵀJ` still called identifiable.
const MIN_RECIPROCAL_CONDITION: f64 = 1.0e-12;

/// Fit `k1`, `k2` (and a constant `bias` when `fit_bias`) of `ω̇ = −k2 ω + k1 e − b`
/// (notes §2, eq. (8)) to logged samples: `times` `t_k` (s, strictly
/// increasing, spacing may vary), `voltages` `e_k` (V, held from `t_k` to
/// `t_{k+1}`; the last one is not used) and measured output-shaft `speeds` `ω_k`
/// (rad/s). See the [module docs](self) for the method.
///
/// ```
/// use diffdrive_core::identification::identify_motor;
/// use diffdrive_core::motor::FirstOrderMotor;
/// use diffdrive_core::{ExactStep, Input, State};
/// let truth = FirstOrderMotor::new(120.0, 20.0)?;
/// let times: Vec<f64> = (0..200).map(|k| 0.002 * k as f64).collect();
/// let voltages: Vec<f64> = (0..200).map(|k| if k < 100 { 3.0 } else { -1.0 }).collect();
/// let mut speeds = vec![0.0];
/// for k in 0..199 {
///     let w = truth.exact_step(&State::<1>::new(speeds[k]), &Input::<1>::new(voltages[k]), 0.002);
///     speeds.push(w[0]);
/// }
/// let fit = identify_motor(&times, &voltages, &speeds, false)?;
/// assert!((fit.k1.value - 120.0).abs() < 1e-6 && (fit.k2.value - 20.0).abs() < 1e-6);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
///
/// # Errors
/// - [`Error::Shape`] naming `voltages` or `speeds` when the lengths differ from
///   `times`, or naming `times` when there are fewer than `p + 2` samples
///   (`p = 3`, or 4 with the bias).
/// - [`Error::NotFinite`] naming `times`, `voltages` or `speeds`.
/// - [`Error::NotMonotone`] naming `times` when they do not strictly increase.
/// - [`Error::Invalid`] when the data cannot identify the model: `voltages` all
///   zero (no input, so no `k1`), `speeds` constant (no transient, so no `k2`),
///   the best decay rate at the edge of the resolvable range, a singular `JᵀJ`,
///   or a fitted `k1 ≤ 0` or `k2 ≤ 0`.
pub fn identify_motor(
    times: &[f64],
    voltages: &[f64],
    speeds: &[f64],
    fit_bias: bool,
) -> Result<MotorFit> {
    let p = if fit_bias { 4 } else { 3 };
    validate_log(times, voltages, speeds, p)?;
    let n = times.len();
    if voltages[..n - 1].iter().all(|&e| e == 0.0) {
        return Err(Error::Invalid {
            name: "voltages",
            value: 0.0,
            rule: "all zero: without an input the voltage gain k1 cannot be identified".into(),
        });
    }
    let (lowest, highest) = speeds
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &w| {
            (lo.min(w), hi.max(w))
        });
    if lowest == highest {
        return Err(Error::Invalid {
            name: "speeds",
            value: lowest,
            rule: "constant: a speed that never changes carries no transient to identify k2 from"
                .into(),
        });
    }

    let problem = Problem {
        times,
        voltages,
        speeds,
        fit_bias,
    };
    let k2 = problem.search_decay_rate()?;
    problem.finish(k2)
}

/// Fit a step response: `speeds` (rad/s) at `times` (s, strictly increasing) after
/// a constant `step_voltage` (V, non-zero) was applied from `times[0]` on, from any
/// initial speed (fitted). Returns the same [`MotorFit`] as [`identify_motor`], whose
/// [`time_constant`](MotorFit::time_constant) `1/k2` and
/// [`dc_gain`](MotorFit::dc_gain) `k1/k2` are the step response's two figures
/// (notes §2: `ω(t) = (k1/k2) e (1 − exp(−k2 t))` from rest).
///
/// # Errors
/// [`Error::NotFinite`] or [`Error::Invalid`] naming `step_voltage` when it is not
/// finite or zero; otherwise as [`identify_motor`].
pub fn fit_step_response(times: &[f64], speeds: &[f64], step_voltage: f64) -> Result<MotorFit> {
    let e = check::non_zero("step_voltage", step_voltage)?;
    // The constant voltage column is this function's own: an error about it is an
    // error about `step_voltage`.
    identify_motor(times, &vec![e; times.len()], speeds, false).map_err(|err| match err {
        Error::Invalid {
            name: "voltages",
            value,
            rule,
        } => Error::Invalid {
            name: "step_voltage",
            value,
            rule,
        },
        other => other,
    })
}

fn validate_log(times: &[f64], voltages: &[f64], speeds: &[f64], p: usize) -> Result<()> {
    let n = times.len();
    for (name, column) in [("voltages", voltages), ("speeds", speeds)] {
        if column.len() != n {
            return Err(Error::Shape {
                name,
                expected: format!("({n},) to match `times`"),
                got: format!("({},)", column.len()),
            });
        }
    }
    if n < p + 2 {
        return Err(Error::Shape {
            name: "times",
            expected: format!("at least {} samples for {p} parameters", p + 2),
            got: format!("({n},)"),
        });
    }
    for (name, column) in [("times", times), ("voltages", voltages), ("speeds", speeds)] {
        for &x in column {
            check::finite(name, x)?;
        }
    }
    strictly_increasing("times", times)
}

/// [`Error::NotMonotone`] naming `name` at the first sample not above its predecessor.
pub(crate) fn strictly_increasing(name: &'static str, values: &[f64]) -> Result<()> {
    match values.windows(2).position(|w| w[1] <= w[0]) {
        None => Ok(()),
        Some(i) => Err(Error::NotMonotone {
            name,
            index: i + 1,
            value: values[i + 1],
            previous: values[i],
        }),
    }
}

/// A validated identification problem.
struct Problem<'a> {
    times: &'a [f64],
    voltages: &'a [f64],
    speeds: &'a [f64],
    fit_bias: bool,
}

/// The linear sub-problem at one decay rate.
struct LinearFit {
    /// `(k1, initial_speed[, bias])`.
    coefficients: DVector<f64>,
    /// Columns `∂ω̂/∂k1`, `∂ω̂/∂ω̂_0`, `∂ω̂/∂b`.
    basis: DMatrix<f64>,
    residual_sum_of_squares: f64,
}

impl Problem<'_> {
    /// The responses to unit `k1`, unit initial speed and unit bias at decay rate
    /// `k2`, each stepped with the motor's exact ZOH coefficients.
    fn basis(&self, k2: f64) -> DMatrix<f64> {
        let n = self.times.len();
        let columns = if self.fit_bias { 3 } else { 2 };
        let mut basis = DMatrix::<f64>::zeros(n, columns);
        basis[(0, 1)] = 1.0;
        for k in 0..n - 1 {
            let zoh = ZohCoefficients::first_order(k2, 1.0, self.times[k + 1] - self.times[k]);
            basis[(k + 1, 0)] = zoh.step(basis[(k, 0)], self.voltages[k]);
            basis[(k + 1, 1)] = zoh.step(basis[(k, 1)], 0.0);
            if self.fit_bias {
                basis[(k + 1, 2)] = zoh.step(basis[(k, 2)], -1.0);
            }
        }
        basis
    }

    fn linear_fit(&self, k2: f64) -> Option<LinearFit> {
        let basis = self.basis(k2);
        // Inputs near f64::MAX overflow the recursion; nalgebra's SVD panics on NaN.
        if !basis.iter().all(|v| v.is_finite()) {
            return None;
        }
        let y = DVector::from_column_slice(self.speeds);
        let coefficients = basis.clone().svd(true, true).solve(&y, 1e-14).ok()?;
        let residual_sum_of_squares = (&y - &basis * &coefficients).norm_squared();
        residual_sum_of_squares.is_finite().then_some(LinearFit {
            coefficients,
            basis,
            residual_sum_of_squares,
        })
    }

    fn cost(&self, log_k2: f64) -> f64 {
        self.linear_fit(log_k2.exp())
            .map_or(f64::INFINITY, |f| f.residual_sum_of_squares)
    }

    /// The decay rate minimising the residual: grid over the resolvable range, then a
    /// golden-section search in `ln k2` between the best grid point's neighbours.
    fn search_decay_rate(&self) -> Result<f64> {
        let n = self.times.len();
        let duration = self.times[n - 1] - self.times[0];
        let shortest = self
            .times
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let (low, high) = (
            (1.0 / (SEARCH_MARGIN * duration)).ln(),
            (SEARCH_MARGIN / shortest).ln(),
        );
        if !(low.is_finite() && high.is_finite() && high > low) {
            return Err(Error::Invalid {
                name: "times",
                value: duration,
                rule: "the record length and the shortest sampling interval must be finite and \
                       positive with a representable ratio (times span too wide a range)"
                    .into(),
            });
        }
        let points =
            (((high - low) / std::f64::consts::LN_10) * GRID_PER_DECADE).ceil() as usize + 1;
        let grid: Vec<f64> = (0..points)
            .map(|i| low + (high - low) * i as f64 / (points - 1) as f64)
            .collect();
        let costs: Vec<f64> = grid.iter().map(|&u| self.cost(u)).collect();
        let best = (0..points)
            .min_by(|&i, &j| costs[i].total_cmp(&costs[j]))
            .unwrap_or(0);
        if best == 0 || best == points - 1 || !costs[best].is_finite() {
            return Err(Error::Invalid {
                name: "speeds",
                value: grid[best].exp(),
                rule: format!(
                    "the decay rate k2 is not identifiable from these data: the best fit lies \
                     at the edge of the range [{:.3e}, {:.3e}] 1/s that the record length and \
                     sampling can resolve (too little excitation)",
                    low.exp(),
                    high.exp()
                ),
            });
        }
        let (mut a, mut b) = (grid[best - 1], grid[best + 1]);
        let ratio = 0.5 * (5.0_f64.sqrt() - 1.0);
        let mut c = b - ratio * (b - a);
        let mut d = a + ratio * (b - a);
        let (mut fc, mut fd) = (self.cost(c), self.cost(d));
        while b - a > REFINE_TOLERANCE {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - ratio * (b - a);
                fc = self.cost(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + ratio * (b - a);
                fd = self.cost(d);
            }
        }
        Ok((0.5 * (a + b)).exp())
    }

    /// Estimates, covariance and the model at the optimal decay rate `k2`.
    fn finish(&self, k2: f64) -> Result<MotorFit> {
        let unidentifiable = |detail: String| Error::Invalid {
            name: "speeds",
            value: k2,
            rule: format!("the model is not identifiable from these data: {detail}"),
        };
        let fit = self
            .linear_fit(k2)
            .ok_or_else(|| unidentifiable("the linear least-squares step failed".into()))?;
        let n = self.times.len();
        let p = fit.coefficients.len() + 1;
        let predict = |rate: f64| self.basis(rate) * &fit.coefficients;
        let h = DERIVATIVE_STEP * k2;
        let d_k2 = (predict(k2 + h) - predict(k2 - h)) / (2.0 * h);

        // Jacobian columns in the reported order (k1, k2, initial_speed[, bias]).
        let mut jacobian = DMatrix::<f64>::zeros(n, p);
        jacobian.set_column(0, &fit.basis.column(0));
        jacobian.set_column(1, &d_k2);
        jacobian.set_column(2, &fit.basis.column(1));
        if self.fit_bias {
            jacobian.set_column(3, &fit.basis.column(2));
        }
        let information = jacobian.transpose() * &jacobian;
        let scale: Vec<f64> = (0..p).map(|i| information[(i, i)].sqrt()).collect();
        if scale.iter().any(|&s| !(s > 0.0 && s.is_finite())) {
            return Err(unidentifiable(
                "a parameter does not affect the prediction".into(),
            ));
        }
        let scaled = DMatrix::from_fn(p, p, |i, j| information[(i, j)] / (scale[i] * scale[j]));
        let singular = scaled.clone().svd(false, false).singular_values;
        let reciprocal_condition = singular.min() / singular.max();
        if reciprocal_condition.is_nan() || reciprocal_condition < MIN_RECIPROCAL_CONDITION {
            return Err(unidentifiable(format!(
                "JᵀJ is singular (reciprocal condition {reciprocal_condition:.1e}): the \
                 parameters trade off against each other (too little excitation)"
            )));
        }
        let scaled_inverse = scaled
            .try_inverse()
            .ok_or_else(|| unidentifiable("JᵀJ cannot be inverted".into()))?;
        let variance = fit.residual_sum_of_squares / (n - p) as f64;
        let covariance: Vec<f64> = (0..p * p)
            .map(|index| {
                let (i, j) = (index / p, index % p);
                variance * scaled_inverse[(i, j)] / (scale[i] * scale[j])
            })
            .collect();
        let estimate = |i: usize, value: f64| Estimate {
            value,
            standard_error: covariance[i * p + i].max(0.0).sqrt(),
        };
        let k1 = fit.coefficients[0];
        let motor = FirstOrderMotor::new(k1, k2).map_err(|_| Error::Invalid {
            name: "voltages",
            value: k1,
            rule: format!(
                "the fitted voltage gain k1 = {k1} is not positive: the speed falls as the \
                 voltage rises (check the sign convention of the log)"
            ),
        })?;
        Ok(MotorFit {
            k1: estimate(0, k1),
            k2: estimate(1, k2),
            initial_speed: estimate(2, fit.coefficients[1]),
            bias: self.fit_bias.then(|| estimate(3, fit.coefficients[2])),
            time_constant: Estimate {
                value: 1.0 / k2,
                standard_error: delta_standard_error(&covariance, p, &[0.0, -1.0 / (k2 * k2)]),
            },
            dc_gain: Estimate {
                value: k1 / k2,
                standard_error: delta_standard_error(&covariance, p, &[1.0 / k2, -k1 / (k2 * k2)]),
            },
            residual_rms: (fit.residual_sum_of_squares / n as f64).sqrt(),
            samples: n,
            covariance,
            motor,
        })
    }
}

/// A dead band found by [`calibrate_speed_map`]: the measured duties, percent, between
/// which the wheel did not turn (`|ω| ≤ speed_tolerance`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeadBand {
    /// Lowest duty of the band, percent.
    pub lower_duty: f64,
    /// Highest duty of the band, percent.
    pub upper_duty: f64,
}

/// Saturation found by [`calibrate_speed_map`]: from `duty` on (towards ±100) the
/// speed stops growing by more than `speed_tolerance`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedSaturation {
    /// The first duty (percent) on the plateau, counted from the invertible side.
    pub duty: f64,
    /// The speed measured there, rad/s.
    pub speed: f64,
}

/// The result of [`calibrate_speed_map`] (notes §9 A2).
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedCalibration {
    /// `f(d)` on its invertible part, for [`UavDrive`](crate::uav::UavDrive).
    pub speed_map: SpeedMap,
    /// The distinct measured duties in increasing order, percent.
    pub duties: Vec<f64>,
    /// The mean measured speed at each of [`duties`](Self::duties), rad/s.
    pub speeds: Vec<f64>,
    /// The dead band around `d = 0`, if two or more duties gave `|ω| ≤ speed_tolerance`.
    pub dead_band: Option<DeadBand>,
    /// Saturation towards `d = +100`, if two or more duties gave the top speed.
    pub positive_saturation: Option<SpeedSaturation>,
    /// Saturation towards `d = −100`, if two or more duties gave the bottom speed.
    pub negative_saturation: Option<SpeedSaturation>,
}

/// Build the UAV emulator's steady-state speed map `f(d)` (notes §9 A2, eq. (15);
/// notes §9) from measured `duties` (percent, within ±100, in any order, repeats
/// allowed) and steady wheel `speeds` (rad/s). `speed_tolerance` (rad/s, > 0) is the
/// speed the measurements cannot tell from zero, or from each other on a plateau.
///
/// Repeated duties are averaged. A **dead band** is two or more duties with
/// `|ω| ≤ speed_tolerance`; a **saturation** plateau is two or more duties at the
/// top (bottom) whose speeds lie within `speed_tolerance` of the largest (smallest).
/// The returned [`SpeedMap`] is `f` on its invertible part: each plateau is cut
/// back to its first sample, and the dead band is kept as the segment from
/// `(lower_duty, −speed_tolerance)` to `(upper_duty, +speed_tolerance)`, so that
/// `f⁻¹` of a wanted speed beyond the tolerance lands outside the band (dead-band
/// compensation) and `f⁻¹(0)` at its middle. Elsewhere the map passes through the
/// averaged samples exactly.
///
/// # Errors
/// - [`Error::Shape`] naming `speeds` when the lengths differ, or `duties` when
///   fewer than two distinct duties remain.
/// - [`Error::NotFinite`] / [`Error::OutOfRange`] naming `duties` or `speeds` for a
///   bad sample; [`Error::NotPositive`] naming `speed_tolerance`.
/// - [`Error::NotMonotone`] naming `speeds` when, outside the dead band and the
///   plateaus, the averaged speed does not increase with the duty; `index` counts
///   the distinct duties in increasing order (as in
///   [`SpeedCalibration::duties`]).
pub fn calibrate_speed_map(
    duties: &[f64],
    speeds: &[f64],
    speed_tolerance: f64,
) -> Result<SpeedCalibration> {
    let tolerance = check::positive("speed_tolerance", speed_tolerance)?;
    if speeds.len() != duties.len() {
        return Err(Error::Shape {
            name: "speeds",
            expected: format!("({},) to match `duties`", duties.len()),
            got: format!("({},)", speeds.len()),
        });
    }
    for (&d, &w) in duties.iter().zip(speeds) {
        check::in_range("duties", d, -MAX_DUTY, MAX_DUTY)?;
        check::finite("speeds", w)?;
    }
    let mut order: Vec<usize> = (0..duties.len()).collect();
    order.sort_by(|&i, &j| duties[i].total_cmp(&duties[j]));
    let (mut d, mut w, mut count): (Vec<f64>, Vec<f64>, Vec<f64>) = (vec![], vec![], vec![]);
    for i in order {
        if let Some(last) = d.len().checked_sub(1).filter(|&l| d[l] == duties[i]) {
            w[last] += speeds[i];
            count[last] += 1.0;
        } else {
            d.push(duties[i]);
            w.push(speeds[i]);
            count.push(1.0);
        }
    }
    for (speed, n) in w.iter_mut().zip(&count) {
        *speed /= n;
    }
    let m = d.len();
    if m < 2 {
        return Err(Error::Shape {
            name: "duties",
            expected: "at least 2 distinct duties".into(),
            got: format!("{m} distinct"),
        });
    }

    let top = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let bottom = w.iter().copied().fold(f64::INFINITY, f64::min);
    let in_band = |s: f64| s.abs() <= tolerance;
    let on_top = |s: f64| s > tolerance && s >= top - tolerance;
    let on_bottom = |s: f64| s < -tolerance && s <= bottom + tolerance;
    for i in 1..m {
        let same_plateau = (in_band(w[i]) && in_band(w[i - 1]))
            || (on_top(w[i]) && on_top(w[i - 1]))
            || (on_bottom(w[i]) && on_bottom(w[i - 1]));
        if !same_plateau && w[i] <= w[i - 1] {
            return Err(Error::NotMonotone {
                name: "speeds",
                index: i,
                value: w[i],
                previous: w[i - 1],
            });
        }
    }

    let members = |test: &dyn Fn(f64) -> bool| -> Vec<usize> {
        (0..m).filter(|&i| test(w[i])).collect::<Vec<_>>()
    };
    let band = members(&in_band);
    let upper = members(&on_top);
    let lower = members(&on_bottom);
    let dead_band = (band.len() >= 2).then(|| DeadBand {
        lower_duty: d[band[0]],
        upper_duty: d[band[band.len() - 1]],
    });
    let positive_saturation = (upper.len() >= 2).then(|| SpeedSaturation {
        duty: d[upper[0]],
        speed: w[upper[0]],
    });
    let negative_saturation = (lower.len() >= 2).then(|| SpeedSaturation {
        duty: d[lower[lower.len() - 1]],
        speed: w[lower[lower.len() - 1]],
    });

    let mut samples = Vec::with_capacity(m);
    for i in 0..m {
        let dropped =
            (negative_saturation.is_some() && lower.contains(&i) && i != lower[lower.len() - 1])
                || (positive_saturation.is_some() && upper.contains(&i) && i != upper[0]);
        if dropped {
            continue;
        }
        if dead_band.is_some() && in_band(w[i]) {
            if i == band[0] {
                samples.push((d[i], -tolerance));
            } else if i == band[band.len() - 1] {
                samples.push((d[i], tolerance));
            }
            continue;
        }
        samples.push((d[i], w[i]));
    }
    let speed_map = SpeedMap::new(&samples)?;
    Ok(SpeedCalibration {
        speed_map,
        duties: d,
        speeds: w,
        dead_band,
        positive_saturation,
        negative_saturation,
    })
}
