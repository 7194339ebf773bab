//! `WheelCalibration`, `WheelKinematics`, `calibrate_wheels` and its `WheelFit`
//! ([`diffdrive_core::calibration`]).

use diffdrive_core::calibration::{
    self, CalibrationRun, WheelCalibration, WheelFit, WheelKinematics,
};
use diffdrive_core::identification::Estimate;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PySequence, PyTuple};

use crate::analysis::PyEstimate;
use crate::convert::{elementwise, float_vec, guarded, real_named, vector};
use crate::error::CoreError;
use crate::kinematics::PyWheelGeometry;
use crate::model::{self, Field, Fields, frozen_class};

/// A real argument named `name` (for `from_py_with`).
macro_rules! named {
    ($($name:ident),*) => {
        $(
            pub(crate) fn $name(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
                real_named(obj, stringify!($name))
            }
        )*
    };
}
named!(
    right_radius,
    left_radius,
    half_track,
    right_scale,
    left_scale,
    track_scale,
    position_sd,
    heading_sd
);

/// Right and left wheel radii and the half track of a differential-drive robot:
/// the calibrated form of ``WheelGeometry``, with one radius per wheel.
///
/// Keyword arguments (m, finite, > 0): ``right_radius`` r_r, ``left_radius`` r_l,
/// ``half_track`` b (axle midpoint to each wheel). Wheel speeds (rad/s) map to body
/// velocity as ``v = (r_r omega_r + r_l omega_l)/2``,
/// ``omega = (r_r omega_r - r_l omega_l)/(2b)``; the maps broadcast like ufuncs.
#[pyclass(frozen, eq, module = "diffdrive", name = "WheelCalibration")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyWheelCalibration(pub WheelCalibration);

impl Fields for PyWheelCalibration {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "right_radius", self.0.right_radius()),
            model::float(py, "left_radius", self.0.left_radius()),
            model::float(py, "half_track", self.0.half_track()),
        ])
    }
}

frozen_class!(PyWheelCalibration {
    #[new]
    #[pyo3(signature = (*, right_radius, left_radius, half_track))]
    fn new(
        #[pyo3(from_py_with = self::right_radius)] right_radius: f64,
        #[pyo3(from_py_with = self::left_radius)] left_radius: f64,
        #[pyo3(from_py_with = self::half_track)] half_track: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            WheelCalibration::new(right_radius, left_radius, half_track).map_err(CoreError)?,
        ))
    }
    /// The nominal ``geometry`` (``WheelGeometry``): its radius for both wheels.
    #[staticmethod]
    fn nominal(geometry: &Bound<'_, PyWheelGeometry>) -> Self {
        Self(WheelCalibration::nominal(&geometry.get().0))
    }
    /// The nominal ``geometry`` with the right radius times ``right_scale``, the left
    /// times ``left_scale`` and the track times ``track_scale`` (dimensionless,
    /// > 0), e.g. ``right_scale=0.99`` for a right tyre worn by 1 %.
    #[staticmethod]
    fn scaled(
        geometry: &Bound<'_, PyWheelGeometry>,
        #[pyo3(from_py_with = self::right_scale)] right_scale: f64,
        #[pyo3(from_py_with = self::left_scale)] left_scale: f64,
        #[pyo3(from_py_with = self::track_scale)] track_scale: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            WheelCalibration::scaled(&geometry.get().0, right_scale, left_scale, track_scale)
                .map_err(CoreError)?,
        ))
    }
    /// Right wheel radius r_r, m.
    #[getter]
    fn right_radius(&self) -> f64 {
        self.0.right_radius()
    }
    /// Left wheel radius r_l, m.
    #[getter]
    fn left_radius(&self) -> f64 {
        self.0.left_radius()
    }
    /// Half track b, m.
    #[getter]
    fn half_track(&self) -> f64 {
        self.0.half_track()
    }
    /// Body velocity ``(v, omega)`` (m/s, rad/s) from the wheel speeds
    /// ``right_speed``, ``left_speed`` (rad/s).
    fn body_velocity<'py>(
        &self,
        py: Python<'py>,
        right_speed: &Bound<'py, PyAny>,
        left_speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.0;
        elementwise(
            py,
            [(right_speed, "right_speed"), (left_speed, "left_speed")],
            move |[r, l]| c.body_velocity(r, l).into(),
        )
    }
    /// Arc length ``ds`` (m) and turn ``dpsi`` (rad) of the axle midpoint when the
    /// wheels turn by ``right_angle``, ``left_angle`` (rad).
    fn body_increment<'py>(
        &self,
        py: Python<'py>,
        right_angle: &Bound<'py, PyAny>,
        left_angle: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.0;
        elementwise(
            py,
            [(right_angle, "right_angle"), (left_angle, "left_angle")],
            move |[r, l]| c.body_increment(r, l).into(),
        )
    }
    /// Wheel speeds ``(omega_r, omega_l)`` (rad/s) for ``linear_speed`` (m/s) and
    /// ``angular_speed`` (rad/s): ``((v + b omega)/r_r, (v - b omega)/r_l)``.
    fn wheel_speeds<'py>(
        &self,
        py: Python<'py>,
        linear_speed: &Bound<'py, PyAny>,
        angular_speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.0;
        elementwise(
            py,
            [
                (linear_speed, "linear_speed"),
                (angular_speed, "angular_speed"),
            ],
            move |[v, w]| c.wheel_speeds(v, w).into(),
        )
    }
});

/// The unicycle driven by its wheel speeds through a ``WheelCalibration``.
///
/// State ``(x, y, psi)`` in (m, m, rad), input ``(omega_r, omega_l)`` in rad/s::
///
///     v = (r_r omega_r + r_l omega_l)/2,  omega = (r_r omega_r - r_l omega_l)/(2b)
///     dx/dt = v cos(psi),  dy/dt = v sin(psi),  dpsi/dt = omega
///
/// Keyword argument: ``calibration``. ``step`` and ``rollout`` support
/// ``method="exact"`` (the arc of constant wheel speeds).
#[pyclass(frozen, eq, module = "diffdrive", name = "WheelKinematics")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyWheelKinematics(pub WheelKinematics);

impl Fields for PyWheelKinematics {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![model::object(
            py,
            "calibration",
            PyWheelCalibration(self.0.calibration),
        )?])
    }
}

frozen_class!(PyWheelKinematics, dynamics(3, 2, step_with_exact) {
    #[new]
    #[pyo3(signature = (*, calibration))]
    fn new(calibration: &Bound<'_, PyWheelCalibration>) -> Self {
        Self(WheelKinematics::new(calibration.get().0))
    }
    /// The wheel radii and half track.
    #[getter]
    fn calibration(&self) -> PyWheelCalibration {
        PyWheelCalibration(self.0.calibration)
    }
});

/// The result of ``calibrate_wheels``: the right and left wheel radii and the half
/// track with standard errors (m), the same as multiples of the nominal calibration
/// (dimensionless), the residuals and the fitted ``WheelCalibration``.
#[pyclass(frozen, eq, module = "diffdrive", name = "WheelFit")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyWheelFit(pub WheelFit);

fn pair(e: Estimate) -> (f64, f64) {
    (e.value, e.standard_error)
}

fn estimate(p: (f64, f64)) -> Estimate {
    Estimate {
        value: p.0,
        standard_error: p.1,
    }
}

#[pymethods]
impl PyWheelFit {
    /// Right wheel radius r_r, m.
    #[getter]
    fn right_radius(&self) -> PyEstimate {
        PyEstimate(self.0.right_radius)
    }
    /// Left wheel radius r_l, m.
    #[getter]
    fn left_radius(&self) -> PyEstimate {
        PyEstimate(self.0.left_radius)
    }
    /// Half track b, m.
    #[getter]
    fn half_track(&self) -> PyEstimate {
        PyEstimate(self.0.half_track)
    }
    /// r_r over the nominal right radius (dimensionless).
    #[getter]
    fn right_scale(&self) -> PyEstimate {
        PyEstimate(self.0.right_scale)
    }
    /// r_l over the nominal left radius (dimensionless).
    #[getter]
    fn left_scale(&self) -> PyEstimate {
        PyEstimate(self.0.left_scale)
    }
    /// b over the nominal half track: the track-width multiplier (dimensionless).
    #[getter]
    fn track_scale(&self) -> PyEstimate {
        PyEstimate(self.0.track_scale)
    }
    /// Root-mean-square end-position residual, m.
    #[getter]
    fn position_rms(&self) -> f64 {
        self.0.position_rms
    }
    /// Root-mean-square end-heading residual, rad.
    #[getter]
    fn heading_rms(&self) -> f64 {
        self.0.heading_rms
    }
    /// Number of runs used.
    #[getter]
    fn runs(&self) -> usize {
        self.0.runs
    }
    /// Gauss-Newton iterations taken.
    #[getter]
    fn iterations(&self) -> usize {
        self.0.iterations
    }
    /// Covariance of ``(right_radius, left_radius, half_track)``, shape (3, 3), m².
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(crate::convert::matrix(py, 3, 3, &self.0.covariance)?.into_any())
    }
    /// The fitted calibration.
    #[getter]
    fn calibration(&self) -> PyWheelCalibration {
        PyWheelCalibration(self.0.calibration)
    }
    fn __repr__(&self) -> String {
        let f = &self.0;
        let e = |e: Estimate| {
            format!(
                "Estimate(value={:?}, standard_error={:?})",
                e.value, e.standard_error
            )
        };
        format!(
            "WheelFit(right_radius={}, left_radius={}, half_track={}, position_rms={:?}, \
             heading_rms={:?}, runs={}, iterations={})",
            e(f.right_radius),
            e(f.left_radius),
            e(f.half_track),
            f.position_rms,
            f.heading_rms,
            f.runs,
            f.iterations
        )
    }
    /// Pickling (and ``copy``): rebuilt from its fields by ``_restore_wheel_fit``.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyTuple>,))> {
        let f = &self.0;
        let c = f.calibration;
        let state = (
            (
                pair(f.right_radius),
                pair(f.left_radius),
                pair(f.half_track),
            ),
            (pair(f.right_scale), pair(f.left_scale), pair(f.track_scale)),
            (f.position_rms, f.heading_rms, f.runs, f.iterations),
            PyTuple::new(py, &f.covariance)?,
            (c.right_radius(), c.left_radius(), c.half_track()),
        )
            .into_pyobject(py)?;
        let restore = py
            .import(pyo3::intern!(py, "diffdrive._diffdrive"))?
            .getattr(pyo3::intern!(py, "_restore_wheel_fit"))?;
        Ok((restore, (state,)))
    }
}

/// Rebuild a ``WheelFit`` from the state its ``__reduce__`` gives (for ``pickle``).
#[pyfunction]
pub fn _restore_wheel_fit(state: &Bound<'_, PyTuple>) -> PyResult<PyWheelFit> {
    #[allow(clippy::type_complexity)]
    let (radii, scales, (position_rms, heading_rms, runs, iterations), covariance, c): (
        ((f64, f64), (f64, f64), (f64, f64)),
        ((f64, f64), (f64, f64), (f64, f64)),
        (f64, f64, usize, usize),
        Vec<f64>,
        (f64, f64, f64),
    ) = state.extract()?;
    if covariance.len() != 9 {
        return Err(PyValueError::new_err(
            "`state`: the covariance must have 9 entries",
        ));
    }
    Ok(PyWheelFit(WheelFit {
        right_radius: estimate(radii.0),
        left_radius: estimate(radii.1),
        half_track: estimate(radii.2),
        right_scale: estimate(scales.0),
        left_scale: estimate(scales.1),
        track_scale: estimate(scales.2),
        position_rms,
        heading_rms,
        runs,
        iterations,
        covariance,
        calibration: WheelCalibration::new(c.0, c.1, c.2).map_err(CoreError)?,
    }))
}

/// One run's columns, owned.
struct OwnedRun {
    right: Vec<f64>,
    left: Vec<f64>,
    start: [f64; 3],
    end: [f64; 3],
}

fn owned_run(item: &Bound<'_, PyAny>) -> PyResult<OwnedRun> {
    let parts = item.cast::<PySequence>().map_err(|_| {
        PyTypeError::new_err(
            "`runs`: each run must be a tuple (right_angles, left_angles, start_pose, end_pose)",
        )
    })?;
    if parts.len()? != 4 {
        return Err(PyValueError::new_err(format!(
            "`runs`: each run must have 4 items (right_angles, left_angles, start_pose, \
             end_pose), got {}",
            parts.len()?
        )));
    }
    Ok(OwnedRun {
        right: float_vec(&parts.get_item(0)?, "right_angles")?,
        left: float_vec(&parts.get_item(1)?, "left_angles")?,
        start: vector::<3>(&parts.get_item(2)?, "start_pose")?,
        end: vector::<3>(&parts.get_item(3)?, "end_pose")?,
    })
}

/// Fit the wheel radii and half track to logged runs (UMBmark-style: straight runs
/// and in-place spins), starting from ``nominal`` (``WheelCalibration``).
///
/// Args:
///     runs: a sequence of ``(right_angles, left_angles, start_pose, end_pose)``:
///         cumulative wheel angles (rad, 1-D, equal lengths >= 2) logged along the
///         run and the measured poses ``(x, y, psi)`` (m, m, rad) at its first and
///         last sample. At least two runs, with a straight run and a spin among
///         them.
///     nominal: the calibration the iterations start from and the scales refer to.
///     position_sd: end-position measurement noise, m (> 0).
///     heading_sd: end-heading measurement noise, rad (> 0).
///
/// The residuals are the measured end poses minus those odometry predicts from the
/// angle logs, weighted by the two noise levels; the fit is Gauss-Newton least
/// squares, standard errors from ``sigma² (JᵀJ)⁻¹``. Returns a ``WheelFit``.
#[pyfunction]
pub fn calibrate_wheels(
    py: Python<'_>,
    runs: &Bound<'_, PyAny>,
    nominal: &Bound<'_, PyWheelCalibration>,
    #[pyo3(from_py_with = self::position_sd)] position_sd: f64,
    #[pyo3(from_py_with = self::heading_sd)] heading_sd: f64,
) -> PyResult<PyWheelFit> {
    let sequence = runs.cast::<PySequence>().map_err(|_| {
        PyTypeError::new_err(
            "`runs` must be a sequence of (right_angles, left_angles, start_pose, end_pose)",
        )
    })?;
    let mut owned = Vec::new();
    for i in 0..sequence.len()? {
        owned.push(owned_run(&sequence.get_item(i)?)?);
    }
    let nominal = nominal.get().0;
    let fit = py
        .detach(|| {
            guarded(|| {
                let borrowed: Vec<CalibrationRun<'_>> = owned
                    .iter()
                    .map(|r| CalibrationRun {
                        right_angles: &r.right,
                        left_angles: &r.left,
                        start_pose: r.start,
                        end_pose: r.end,
                    })
                    .collect();
                calibration::calibrate_wheels(&borrowed, &nominal, position_sd, heading_sd)
            })
        })?
        .map_err(CoreError)?;
    Ok(PyWheelFit(fit))
}
