//! `AxisLimits`, `desaturate` and the command limiter ([`diffdrive_core::limits`]).

use diffdrive_core::limits::{self, AxisLimits, CommandLimiter};
use pyo3::prelude::*;

use crate::calibration::PyWheelCalibration;
use crate::convert::{elementwise, guarded, real_named};
use crate::error::CoreError;
use crate::model::{self, Field, Fields, frozen_class};
use crate::odometry::{rows, rows_out};

macro_rules! named {
    ($($name:ident),*) => {
        $(
            fn $name(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
                real_named(obj, stringify!($name))
            }
        )*
    };
}
named!(
    min_velocity,
    max_velocity,
    max_acceleration,
    max_deceleration,
    max_jerk,
    max_wheel_speed,
    dt
);

fn optional_named(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Option<f64>> {
    if obj.is_none() {
        Ok(None)
    } else {
        real_named(obj, name).map(Some)
    }
}
fn max_acceleration_reverse(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    optional_named(obj, "max_acceleration_reverse")
}
fn max_deceleration_reverse(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    optional_named(obj, "max_deceleration_reverse")
}

/// Velocity, acceleration and jerk limits of one axis of a command (the forward
/// speed v: m/s, m/s², m/s³; or the turn rate omega: rad/s, rad/s², rad/s³), with
/// the semantics of ROS 2's ``diff_drive_controller`` speed limiter.
///
/// Keyword arguments (``inf`` for no limit, the default): ``min_velocity`` (<= 0),
/// ``max_velocity`` (>= 0); ``max_acceleration`` (speeding up while moving forwards
/// or from rest) and ``max_deceleration`` (slowing down while moving forwards),
/// both > 0 magnitudes; ``max_acceleration_reverse`` and
/// ``max_deceleration_reverse`` (the same while moving backwards; default: the
/// forward values); ``max_jerk`` (> 0). ROS gives the deceleration and the reverse
/// acceleration as negative numbers: here all limits are magnitudes.
///
/// Per step, from the last two limited commands u0 and u1: the jerk limit clamps
/// the change of acceleration when the acceleration grows in the direction of the
/// change, then the acceleration limits clamp ``u - u0``, then the velocity limits
/// clamp ``u``.
#[pyclass(frozen, eq, module = "diffdrive", name = "AxisLimits")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyAxisLimits(pub AxisLimits);

impl Fields for PyAxisLimits {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let l = &self.0;
        Ok(vec![
            model::float(py, "min_velocity", l.min_velocity()),
            model::float(py, "max_velocity", l.max_velocity()),
            model::float(py, "max_acceleration", l.max_acceleration()),
            model::float(py, "max_deceleration", l.max_deceleration()),
            model::float(py, "max_acceleration_reverse", l.max_acceleration_reverse()),
            model::float(py, "max_deceleration_reverse", l.max_deceleration_reverse()),
            model::float(py, "max_jerk", l.max_jerk()),
        ])
    }
}

frozen_class!(PyAxisLimits {
    #[new]
    #[pyo3(signature = (
        *,
        min_velocity = f64::NEG_INFINITY,
        max_velocity = f64::INFINITY,
        max_acceleration = f64::INFINITY,
        max_deceleration = f64::INFINITY,
        max_acceleration_reverse = None,
        max_deceleration_reverse = None,
        max_jerk = f64::INFINITY,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        #[pyo3(from_py_with = self::min_velocity)] min_velocity: f64,
        #[pyo3(from_py_with = self::max_velocity)] max_velocity: f64,
        #[pyo3(from_py_with = self::max_acceleration)] max_acceleration: f64,
        #[pyo3(from_py_with = self::max_deceleration)] max_deceleration: f64,
        #[pyo3(from_py_with = self::max_acceleration_reverse)] max_acceleration_reverse: Option<f64>,
        #[pyo3(from_py_with = self::max_deceleration_reverse)] max_deceleration_reverse: Option<f64>,
        #[pyo3(from_py_with = self::max_jerk)] max_jerk: f64,
    ) -> PyResult<Self> {
        let l = AxisLimits::unlimited()
            .with_velocity(min_velocity, max_velocity)
            .and_then(|l| l.with_acceleration(max_acceleration, max_deceleration))
            .and_then(|l| {
                l.with_reverse_acceleration(
                    max_acceleration_reverse.unwrap_or(max_acceleration),
                    max_deceleration_reverse.unwrap_or(max_deceleration),
                )
            })
            .and_then(|l| l.with_jerk(max_jerk))
            .map_err(CoreError)?;
        Ok(Self(l))
    }
    /// Lowest velocity, units of the axis.
    #[getter]
    fn min_velocity(&self) -> f64 {
        self.0.min_velocity()
    }
    /// Highest velocity, units of the axis.
    #[getter]
    fn max_velocity(&self) -> f64 {
        self.0.max_velocity()
    }
    /// Forward acceleration limit, units per second.
    #[getter]
    fn max_acceleration(&self) -> f64 {
        self.0.max_acceleration()
    }
    /// Forward deceleration limit, units per second.
    #[getter]
    fn max_deceleration(&self) -> f64 {
        self.0.max_deceleration()
    }
    /// Reverse acceleration limit, units per second.
    #[getter]
    fn max_acceleration_reverse(&self) -> f64 {
        self.0.max_acceleration_reverse()
    }
    /// Reverse deceleration limit, units per second.
    #[getter]
    fn max_deceleration_reverse(&self) -> f64 {
        self.0.max_deceleration_reverse()
    }
    /// Jerk limit, units per second squared.
    #[getter]
    fn max_jerk(&self) -> f64 {
        self.0.max_jerk()
    }
    /// The limited command for ``request`` given the last two limited commands
    /// ``previous`` (u0) and ``before`` (u1), for a step of ``dt`` seconds (> 0);
    /// units of the axis; broadcasts like a ufunc.
    fn limit<'py>(
        &self,
        py: Python<'py>,
        request: &Bound<'py, PyAny>,
        previous: &Bound<'py, PyAny>,
        before: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = self::dt)] dt: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dt = diffdrive_core::error::check::time_step(dt).map_err(CoreError)?;
        let l = self.0;
        elementwise(
            py,
            [
                (request, "request"),
                (previous, "previous"),
                (before, "before"),
            ],
            move |[u, u0, u1]| [l.limit(u, u0, u1, dt)],
        )
    }
});

/// The command ``(linear_speed, angular_speed)`` (m/s, rad/s) scaled by one factor
/// ``s <= 1`` so that no wheel of ``calibration`` turns faster than
/// ``max_wheel_speed`` (rad/s, > 0): the curvature ``omega/v`` is kept. Returns
/// ``(v, omega, s)``; broadcasts like a ufunc.
#[pyfunction]
pub fn desaturate<'py>(
    py: Python<'py>,
    calibration: &Bound<'py, PyWheelCalibration>,
    #[pyo3(from_py_with = self::max_wheel_speed)] max_wheel_speed: f64,
    linear_speed: &Bound<'py, PyAny>,
    angular_speed: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    // The core checks the limit when a limiter is built; a bare call checks it here.
    CommandLimiter::new(AxisLimits::unlimited(), AxisLimits::unlimited(), 1)
        .and_then(|l| l.with_wheel_limit(calibration.get().0, max_wheel_speed))
        .map_err(CoreError)?;
    let c = calibration.get().0;
    elementwise(
        py,
        [
            (linear_speed, "linear_speed"),
            (angular_speed, "angular_speed"),
        ],
        move |[v, w]| {
            let ([v, w], s) = limits::desaturate(&c, max_wheel_speed, [v, w]);
            [v, w, s]
        },
    )
}

/// Limits on the commands ``(v, omega)`` of N robots, each with its own history of
/// the last two limited commands (a stateful object).
///
/// Args:
///     linear: ``AxisLimits`` on v (m/s, m/s², m/s³).
///     angular: ``AxisLimits`` on omega (rad/s, rad/s², rad/s³).
///     robots: N (>= 1); every robot starts at rest.
///     calibration, max_wheel_speed: optionally, a ``WheelCalibration`` and a wheel
///         speed limit (rad/s, > 0) enforced last by ``desaturate`` (keeping the
///         curvature; the wheel limit wins over the deceleration limit).
///
/// ``limit(commands, dt)`` takes the requested commands, shape (N, 2), and returns
/// the limited ones (remembered as the new history). Between a controller and a
/// model, call it once per step and hold its result over the step.
#[pyclass(module = "diffdrive.limits", name = "CommandLimiter")]
#[derive(Debug, Clone)]
pub struct PyCommandLimiter(pub CommandLimiter);

#[pymethods]
impl PyCommandLimiter {
    #[new]
    #[pyo3(signature = (linear, angular, robots = 1, calibration = None, max_wheel_speed = None))]
    fn new(
        linear: &Bound<'_, PyAxisLimits>,
        angular: &Bound<'_, PyAxisLimits>,
        #[pyo3(from_py_with = crate::convert::robots)] robots: usize,
        calibration: Option<&Bound<'_, PyWheelCalibration>>,
        max_wheel_speed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut limiter =
            CommandLimiter::new(linear.get().0, angular.get().0, robots).map_err(CoreError)?;
        match (calibration, max_wheel_speed) {
            (None, None) => {}
            (Some(c), Some(w)) => {
                let w = real_named(w, "max_wheel_speed")?;
                limiter = limiter.with_wheel_limit(c.get().0, w).map_err(CoreError)?;
            }
            _ => {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "`max_wheel_speed` and `calibration` go together: give both or neither",
                ));
            }
        }
        Ok(Self(limiter))
    }
    /// Number of robots N.
    #[getter]
    fn robots(&self) -> usize {
        self.0.robots()
    }
    /// The limits on v.
    #[getter]
    fn linear(&self) -> PyAxisLimits {
        PyAxisLimits(*self.0.linear())
    }
    /// The limits on omega.
    #[getter]
    fn angular(&self) -> PyAxisLimits {
        PyAxisLimits(*self.0.angular())
    }
    /// Each robot's last limited command ``(v, omega)``, shape (N, 2), a copy.
    #[getter]
    fn previous<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows_out(py, &self.0.previous(), false)
    }
    /// Limit the requested ``commands`` ``(v, omega)`` (m/s, rad/s; shape (N, 2))
    /// for a step of ``dt`` seconds (> 0); returns the limited commands, shape
    /// (N, 2). Rejected arguments raise and change nothing.
    fn limit<'py>(
        &mut self,
        py: Python<'py>,
        commands: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = self::dt)] dt: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (mut c, _) = rows::<2>(commands, "commands")?;
        guarded(|| self.0.limit(&mut c, dt))?.map_err(CoreError)?;
        rows_out(py, &c, false)
    }
    /// Set every robot's history as if ``commands`` (shape (N, 2)) had been sent for
    /// the last two steps (zero: at rest).
    fn reset(&mut self, commands: &Bound<'_, PyAny>) -> PyResult<()> {
        let (c, _) = rows::<2>(commands, "commands")?;
        guarded(|| self.0.reset(&c))?.map_err(CoreError)?;
        Ok(())
    }
    fn __repr__(&self) -> String {
        format!("CommandLimiter(robots={})", self.0.robots())
    }
}
