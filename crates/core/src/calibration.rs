//! Wheel calibration: left and right wheel radii that differ and a track that is not
//! the nominal one, the kinematics they give, and their estimation from logged runs.
//!
//! # Kinematics with calibrated wheels
//!
//! With right and left wheel radii `r_r`, `r_l` (m) and half track `b` (m), wheel
//! speeds `(ω_r, ω_l)` (rad/s) give the body velocity
//!
//! ```text
//! v = (r_r ω_r + r_l ω_l) / 2   (m/s),     ω = (r_r ω_r − r_l ω_l) / (2b)   (rad/s),
//! ```
//!
//! which is notes eq. (13)–(14) with one radius per wheel. [`WheelKinematics`] is the
//! unicycle driven by wheel speeds through these relations: state `(x, y, ψ)`
//! (m, m, rad), input `(ω_r, ω_l)` (rad/s), with an exact step (the arc of the
//! [`odometry`](crate::odometry) module) and per-robot calibrations in batched
//! rollouts.
//!
//! # Estimation (UMBmark-style runs)
//!
//! Borenstein and Feng's UMBmark drives a robot along known paths and measures where
//! it really ends up; the systematic odometry errors, chiefly unequal wheel radii
//! and an uncertain track, show as end-pose errors. [`calibrate_wheels`] takes any
//! set of such runs — typically straight runs and in-place spins — each with its
//! log of cumulative wheel angles and its measured start and end poses (e.g. from a
//! motion-capture system or marks on the floor), and fits `(r_r, r_l, b)` by
//! weighted nonlinear least squares: the residuals are the measured end poses minus
//! the end poses that [`odometry_path`](crate::odometry::odometry_path) predicts
//! from the angle logs with the trial calibration, positions divided by
//! `position_sd` (m) and headings (reduced to `[−π, π]`) by `heading_sd` (rad).
//! Gauss–Newton iterations from the nominal calibration, with a central-difference
//! Jacobian, converge in a few steps. Standard errors come from `σ² (JᵀJ)⁻¹` with
//! `σ² = RSS/(n − 3)` at the optimum (`n = 3 ×` runs), as for
//! [`identify_motor`](crate::identification::identify_motor).
//!
//! A straight run fixes the mean radius through its distance and the radius
//! difference over the track through its heading drift; a spin fixes the mean
//! radius over the track through its turn. Both kinds are needed; runs that cannot
//! separate the three parameters are reported as an error.

use nalgebra::{DMatrix, DVector, Matrix3};

use crate::error::{Error, Result, check};
use crate::identification::Estimate;
use crate::integrate::{Dynamics, ExactStep};
use crate::kinematics::WheelGeometry;
use crate::lanes::{Gather, Real, SinCos};
use crate::odometry::{path_unchecked, sinc};

/// Right and left wheel radii and half track of a differential-drive robot (all in
/// m and positive): the calibrated form of [`WheelGeometry`], which has one radius for both
/// wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelCalibration {
    right_radius: f64,
    left_radius: f64,
    half_track: f64,
}

impl WheelCalibration {
    /// A calibration with `right_radius` `r_r`, `left_radius` `r_l` and
    /// `half_track` `b` (axle midpoint to each wheel's contact point), all m.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::Invalid`] naming the parameter when it is not
    /// a length in `[2^-511, 2^511]` m, or negative.
    pub fn new(right_radius: f64, left_radius: f64, half_track: f64) -> Result<Self> {
        Ok(Self {
            right_radius: length("right_radius", right_radius)?,
            left_radius: length("left_radius", left_radius)?,
            half_track: length("half_track", half_track)?,
        })
    }

    /// A calibration from lengths another constructor has already checked positive
    /// (e.g. a [`Chassis`](crate::dynamics::Chassis)'s, whose own checks bound the
    /// products the models form).
    pub(crate) fn from_validated(right_radius: f64, left_radius: f64, half_track: f64) -> Self {
        Self {
            right_radius,
            left_radius,
            half_track,
        }
    }

    /// The nominal geometry's wheel radius for both wheels and its half track.
    pub fn nominal(geometry: &WheelGeometry) -> Self {
        Self {
            right_radius: geometry.wheel_radius(),
            left_radius: geometry.wheel_radius(),
            half_track: geometry.half_track(),
        }
    }

    /// The nominal `geometry` with each wheel radius multiplied by `right_scale`,
    /// `left_scale` and the track by `track_scale` (dimensionless, > 0): e.g. a
    /// right tyre worn by 1 % has `right_scale = 0.99`.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming the scale;
    /// [`Error::Invalid`] when a scaled length leaves `[2^-511, 2^511]` m.
    pub fn scaled(
        geometry: &WheelGeometry,
        right_scale: f64,
        left_scale: f64,
        track_scale: f64,
    ) -> Result<Self> {
        let right_scale = check::positive("right_scale", right_scale)?;
        let left_scale = check::positive("left_scale", left_scale)?;
        let track_scale = check::positive("track_scale", track_scale)?;
        Ok(Self {
            right_radius: length("right_scale", geometry.wheel_radius() * right_scale)?,
            left_radius: length("left_scale", geometry.wheel_radius() * left_scale)?,
            half_track: length("track_scale", geometry.half_track() * track_scale)?,
        })
    }

    /// Right wheel radius `r_r`, m.
    pub fn right_radius(&self) -> f64 {
        self.right_radius
    }
    /// Left wheel radius `r_l`, m.
    pub fn left_radius(&self) -> f64 {
        self.left_radius
    }
    /// Half track `b`, m.
    pub fn half_track(&self) -> f64 {
        self.half_track
    }

    /// Body velocity `(v, ω)` (m/s, rad/s) from the wheel speeds `right_speed`,
    /// `left_speed` (rad/s): `v = (r_r ω_r + r_l ω_l)/2`, `ω = (r_r ω_r − r_l ω_l)/(2b)`.
    #[inline]
    pub fn body_velocity(&self, right_speed: f64, left_speed: f64) -> (f64, f64) {
        self.body_increment(right_speed, left_speed)
    }

    /// Arc length `Δs` (m) and turn `Δψ` (rad) of the axle midpoint when the wheels
    /// turn by `right_angle`, `left_angle` (rad), the same relations as
    /// [`body_velocity`](Self::body_velocity).
    #[inline]
    pub fn body_increment(&self, right_angle: f64, left_angle: f64) -> (f64, f64) {
        let (right, left) = (
            self.right_radius * right_angle,
            self.left_radius * left_angle,
        );
        (0.5 * (right + left), 0.5 * (right - left) / self.half_track)
    }

    /// Wheel speeds `(ω_r, ω_l)` (rad/s) for a body velocity `(v, ω)` (m/s, rad/s),
    /// the inverse of [`body_velocity`](Self::body_velocity):
    /// `ω_r = (v + bω)/r_r`, `ω_l = (v − bω)/r_l`.
    #[inline]
    pub fn wheel_speeds(&self, linear_speed: f64, angular_speed: f64) -> (f64, f64) {
        let bw = self.half_track * angular_speed;
        (
            (linear_speed + bw) / self.right_radius,
            (linear_speed - bw) / self.left_radius,
        )
    }
}

/// A length check that names the parameter and allows no sign but `+`.
fn length(name: &'static str, value: f64) -> Result<f64> {
    check::positive(name, value)?;
    check::length(name, value)
}

/// The unicycle driven by its wheel speeds through a [`WheelCalibration`] (see the
/// [module docs](self)): state `(x, y, ψ)` (m, m, rad), input `(ω_r, ω_l)` (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelKinematics {
    /// The wheel radii and half track.
    pub calibration: WheelCalibration,
}

impl WheelKinematics {
    /// The kinematics of a robot with these wheels.
    pub fn new(calibration: WheelCalibration) -> Self {
        Self { calibration }
    }
}

/// Per-lane constants of [`WheelKinematics`]: `r_r/2`, `r_l/2` (m) and `1/b` (1/m).
#[derive(Debug, Clone, Copy)]
pub struct WheelKinematicsParams<R> {
    half_right: R,
    half_left: R,
    inverse_half_track: R,
}

impl Dynamics<3, 2> for WheelKinematics {
    const STATE_NAMES: &'static [&'static str] = &["x", "y", "psi"];
    const STATE_UNITS: &'static [&'static str] = &["m", "m", "rad"];
    const INPUT_NAMES: &'static [&'static str] = &["omega_r", "omega_l"];
    const INPUT_UNITS: &'static [&'static str] = &["rad/s", "rad/s"];
    type Params<'a, R: Real> = WheelKinematicsParams<R>;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> WheelKinematicsParams<R> {
        WheelKinematicsParams {
            half_right: g.get(|m| 0.5 * m.calibration.right_radius),
            half_left: g.get(|m| 0.5 * m.calibration.left_radius),
            inverse_half_track: g.get(|m| 1.0 / m.calibration.half_track),
        }
    }

    /// `(v cos ψ, v sin ψ, ω)` with `(v, ω)` from the wheel speeds.
    #[inline(always)]
    fn eval<R: Real>(
        p: &WheelKinematicsParams<R>,
        _: &[R; 3],
        u: &[R; 2],
        heading: &SinCos<R>,
    ) -> [R; 3] {
        let (right, left) = (p.half_right * u[0], p.half_left * u[1]);
        let v = right + left;
        let w = (right - left) * p.inverse_half_track;
        [v * heading.cos, v * heading.sin, w]
    }
}

impl ExactStep<3, 2> for WheelKinematics {
    type Coefficients<R: Real> = ();

    #[inline(always)]
    fn exact_coefficients<R: Real>(_: &WheelKinematicsParams<R>, _: f64) {}

    /// The arc of constant wheel speeds: chord `v dt · sinc(ω dt/2)` along
    /// `ψ + ω dt/2` (see the [odometry](crate::odometry) module docs).
    #[inline(always)]
    fn exact<R: Real>(
        p: &WheelKinematicsParams<R>,
        _: &(),
        x: &[R; 3],
        u: &[R; 2],
        heading: &SinCos<R>,
        dt: f64,
    ) -> [R; 3] {
        let (right, left) = (p.half_right * u[0], p.half_left * u[1]);
        let v = right + left;
        let h = (right - left) * p.inverse_half_track * dt;
        let half = h * 0.5;
        let chord = v * dt * sinc(half);
        let psi = x[2];
        let mid = R::turn_to(psi + half, psi, *heading);
        [x[0] + chord * mid.cos, x[1] + chord * mid.sin, psi + h]
    }
}

/// One logged calibration run: cumulative wheel angles (rad, sampled along the
/// run, at least two samples, the first at the start) and the measured poses
/// `(x, y, ψ)` (m, m, rad) at its first and last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationRun<'a> {
    /// Cumulative right wheel angle at each sample, rad.
    pub right_angles: &'a [f64],
    /// Cumulative left wheel angle at each sample, rad.
    pub left_angles: &'a [f64],
    /// Measured pose at the first sample (m, m, rad).
    pub start_pose: [f64; 3],
    /// Measured pose at the last sample (m, m, rad).
    pub end_pose: [f64; 3],
}

/// The result of [`calibrate_wheels`]. The covariance is `3 × 3`, row-major, in the
/// order `(right_radius, left_radius, half_track)`.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelFit {
    /// Right wheel radius `r_r`, m.
    pub right_radius: Estimate,
    /// Left wheel radius `r_l`, m.
    pub left_radius: Estimate,
    /// Half track `b`, m.
    pub half_track: Estimate,
    /// `r_r` over the nominal calibration's right radius (dimensionless).
    pub right_scale: Estimate,
    /// `r_l` over the nominal calibration's left radius (dimensionless).
    pub left_scale: Estimate,
    /// `b` over the nominal calibration's half track: the track-width multiplier
    /// (dimensionless).
    pub track_scale: Estimate,
    /// Root-mean-square end-position residual, m.
    pub position_rms: f64,
    /// Root-mean-square end-heading residual, rad.
    pub heading_rms: f64,
    /// Number of runs used.
    pub runs: usize,
    /// Gauss–Newton iterations taken.
    pub iterations: usize,
    /// Parameter covariance `σ² (JᵀJ)⁻¹`, row-major `3 × 3` (order above), m².
    pub covariance: Vec<f64>,
    /// The fitted calibration.
    pub calibration: WheelCalibration,
}

/// Relative step of the central differences of the Jacobian.
const DERIVATIVE_STEP: f64 = 1e-6;
/// Relative parameter change below which the iterations stop.
const CONVERGED: f64 = 1e-13;
/// Iterations allowed.
const MAX_ITERATIONS: usize = 100;
/// Smallest reciprocal condition number of the column-scaled `JᵀJ` still called
/// identifiable.
const MIN_RECIPROCAL_CONDITION: f64 = 1e-12;

/// Fit the wheel radii and half track to logged `runs` (see the
/// [module docs](self#estimation-umbmark-style-runs)), starting from `nominal`, with
/// end-position noise `position_sd` (m, > 0) and end-heading noise `heading_sd`
/// (rad, > 0) setting the relative weights of the residuals (their overall scale is
/// estimated from the fit).
///
/// # Errors
/// - [`Error::Shape`] naming `runs` when there are fewer than two, or naming
///   `left_angles` or `right_angles` of a run whose columns differ in length or
///   hold fewer than two samples.
/// - [`Error::NotFinite`] naming the column or pose; [`Error::NotFinite`] or
///   [`Error::NotPositive`] naming `position_sd` or `heading_sd`.
/// - [`Error::Invalid`] naming `runs` when they cannot separate the three
///   parameters (e.g. only straight runs), or when the fit leaves positive radii
///   and track.
pub fn calibrate_wheels(
    runs: &[CalibrationRun<'_>],
    nominal: &WheelCalibration,
    position_sd: f64,
    heading_sd: f64,
) -> Result<WheelFit> {
    let position_sd = check::positive("position_sd", position_sd)?;
    let heading_sd = check::positive("heading_sd", heading_sd)?;
    if runs.len() < 2 {
        return Err(Error::Shape {
            name: "runs",
            expected: "at least 2 runs (a straight run and an in-place spin)".into(),
            got: format!("{} run(s)", runs.len()),
        });
    }
    for run in runs {
        let n = run.right_angles.len();
        if n < 2 {
            return Err(Error::Shape {
                name: "right_angles",
                expected: "(n,) with n >= 2 samples per run".into(),
                got: format!("({n},)"),
            });
        }
        if run.left_angles.len() != n {
            return Err(Error::Shape {
                name: "left_angles",
                expected: format!("({n},) to match `right_angles`"),
                got: format!("({},)", run.left_angles.len()),
            });
        }
        for (name, column) in [
            ("right_angles", run.right_angles),
            ("left_angles", run.left_angles),
            ("start_pose", &run.start_pose[..]),
            ("end_pose", &run.end_pose[..]),
        ] {
            for &x in column {
                check::finite(name, x)?;
            }
        }
    }

    let residuals = |theta: &[f64; 3]| -> DVector<f64> {
        let c = WheelCalibration {
            right_radius: theta[0],
            left_radius: theta[1],
            half_track: theta[2],
        };
        let mut r = DVector::zeros(3 * runs.len());
        for (k, run) in runs.iter().enumerate() {
            let path = path_unchecked(&c, run.start_pose, run.right_angles, run.left_angles, None);
            let end = path[path.len() - 1];
            r[3 * k] = (run.end_pose[0] - end[0]) / position_sd;
            r[3 * k + 1] = (run.end_pose[1] - end[1]) / position_sd;
            r[3 * k + 2] = wrap(run.end_pose[2] - end[2]) / heading_sd;
        }
        r
    };
    let jacobian = |theta: &[f64; 3]| -> DMatrix<f64> {
        let mut j = DMatrix::zeros(3 * runs.len(), 3);
        for i in 0..3 {
            let h = DERIVATIVE_STEP * theta[i];
            let (mut up, mut down) = (*theta, *theta);
            up[i] += h;
            down[i] -= h;
            // r = measured − predicted, so ∂r/∂θ = −∂pred/∂θ: keep the sign of r.
            let column = (residuals(&up) - residuals(&down)) / (up[i] - down[i]);
            j.set_column(i, &column);
        }
        j
    };

    let mut theta = [
        nominal.right_radius,
        nominal.left_radius,
        nominal.half_track,
    ];
    let mut r = residuals(&theta);
    let mut cost = r.norm_squared();
    let mut iterations = 0;
    let mut j = jacobian(&theta);
    identifiable(&j)?;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        // Gauss–Newton: minimise |r + J δ|² (r = measured − predicted).
        let step = j
            .clone()
            .svd(true, true)
            .solve(&(-&r), 1e-14)
            .map_err(|_| not_identifiable(f64::NAN))?;
        let mut scale = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let trial = [
                theta[0] + scale * step[0],
                theta[1] + scale * step[1],
                theta[2] + scale * step[2],
            ];
            if trial.iter().all(|&x| x.is_finite() && x > 0.0) {
                let rt = residuals(&trial);
                let ct = rt.norm_squared();
                if ct <= cost {
                    accepted = Some((trial, rt, ct));
                    break;
                }
            }
            scale *= 0.5;
        }
        let Some((trial, rt, ct)) = accepted else {
            break;
        };
        let change = (0..3)
            .map(|i| ((trial[i] - theta[i]) / theta[i]).abs())
            .fold(0.0, f64::max);
        theta = trial;
        r = rt;
        cost = ct;
        j = jacobian(&theta);
        if change < CONVERGED {
            break;
        }
    }
    identifiable(&j)?;
    for (name, value) in [
        ("right_radius", theta[0]),
        ("left_radius", theta[1]),
        ("half_track", theta[2]),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(Error::Invalid {
                name: "runs",
                value,
                rule: format!("the fit gives {name} = {value}, which must be > 0"),
            });
        }
    }

    let n = r.len();
    let sigma2 = cost / (n - 3).max(1) as f64;
    let jtj: Matrix3<f64> = {
        let m = j.transpose() * &j;
        Matrix3::from_fn(|a, b| m[(a, b)])
    };
    let inverse = jtj
        .try_inverse()
        .ok_or_else(|| not_identifiable(f64::NAN))?;
    let covariance: Vec<f64> = (0..9).map(|k| sigma2 * inverse[(k / 3, k % 3)]).collect();
    let estimate = |i: usize| Estimate {
        value: theta[i],
        standard_error: covariance[4 * i].max(0.0).sqrt(),
    };
    let ratio = |e: Estimate, nominal: f64| Estimate {
        value: e.value / nominal,
        standard_error: e.standard_error / nominal,
    };
    let (rr, rl, b) = (estimate(0), estimate(1), estimate(2));
    let (mut position_ss, mut heading_ss) = (0.0, 0.0);
    for k in 0..runs.len() {
        position_ss += (r[3 * k] * position_sd).powi(2) + (r[3 * k + 1] * position_sd).powi(2);
        heading_ss += (r[3 * k + 2] * heading_sd).powi(2);
    }
    Ok(WheelFit {
        right_radius: rr,
        left_radius: rl,
        half_track: b,
        right_scale: ratio(rr, nominal.right_radius),
        left_scale: ratio(rl, nominal.left_radius),
        track_scale: ratio(b, nominal.half_track),
        position_rms: (position_ss / (2 * runs.len()) as f64).sqrt(),
        heading_rms: (heading_ss / runs.len() as f64).sqrt(),
        runs: runs.len(),
        iterations,
        covariance,
        calibration: WheelCalibration {
            right_radius: theta[0],
            left_radius: theta[1],
            half_track: theta[2],
        },
    })
}

/// An angle (rad) reduced into `[−π, π]`.
fn wrap(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if angle.abs() <= PI {
        angle
    } else {
        (angle - TAU * (angle / TAU).round()).clamp(-PI, PI)
    }
}

fn not_identifiable(value: f64) -> Error {
    Error::Invalid {
        name: "runs",
        value,
        rule: "the runs cannot separate the right radius, the left radius and the track: \
               include at least one straight run and one in-place spin"
            .into(),
    }
}

/// The column-scaled `JᵀJ` must be well conditioned.
fn identifiable(j: &DMatrix<f64>) -> Result<()> {
    let mut scaled = j.clone();
    for mut column in scaled.column_iter_mut() {
        let norm = column.norm();
        if norm == 0.0 || !norm.is_finite() {
            return Err(not_identifiable(norm));
        }
        column /= norm;
    }
    let sv = scaled.singular_values();
    let (lo, hi) = sv.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &s| {
        (lo.min(s), hi.max(s))
    });
    let reciprocal_condition = (lo / hi).powi(2);
    if reciprocal_condition < MIN_RECIPROCAL_CONDITION || !reciprocal_condition.is_finite() {
        return Err(not_identifiable(reciprocal_condition));
    }
    Ok(())
}
