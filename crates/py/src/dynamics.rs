//! `Chassis`, `WheelDrive` and `CoupledDrive` (notes §5, corrected: MODELS.md §4).

use diffdrive_core::dynamics::{Chassis, CoupledDrive, WheelDrive};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::matrix;
use crate::error::CoreError;
use crate::integrate;
use crate::model::{self, Field};

/// Rigid-body parameters of the chassis (notes §5, Fig. 8).
///
/// Keyword arguments (all finite and > 0): ``mass`` M (kg), ``yaw_inertia`` J about
/// the axle midpoint (kg·m²), ``wheel_radius`` r (m), ``half_track`` b, the distance
/// from the centre to each wheel (m).
///
/// Raises ``ParameterError`` naming the parameter, its value and the rule.
#[pyclass(frozen, eq, module = "diffdrive", name = "Chassis")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyChassis(pub Chassis);

impl PyChassis {
    fn fields<'py>(&self, py: Python<'py>) -> [Field<'py>; 4] {
        let c = &self.0;
        [
            model::float(py, "mass", c.mass()),
            model::float(py, "yaw_inertia", c.yaw_inertia()),
            model::float(py, "wheel_radius", c.wheel_radius()),
            model::float(py, "half_track", c.half_track()),
        ]
    }
}

#[pymethods]
impl PyChassis {
    #[new]
    #[pyo3(signature = (*, mass, yaw_inertia, wheel_radius, half_track))]
    fn new(mass: f64, yaw_inertia: f64, wheel_radius: f64, half_track: f64) -> PyResult<Self> {
        Ok(Self(
            Chassis::new(mass, yaw_inertia, wheel_radius, half_track).map_err(CoreError)?,
        ))
    }
    /// Robot mass M, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.0.mass()
    }
    /// Yaw inertia J about the axle midpoint, kg·m².
    #[getter]
    fn yaw_inertia(&self) -> f64 {
        self.0.yaw_inertia()
    }
    /// Wheel radius r, m.
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.0.wheel_radius()
    }
    /// Half the track b (centre to each wheel), m.
    #[getter]
    fn half_track(&self) -> f64 {
        self.0.half_track()
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        model::repr("Chassis", &self.fields(py))
    }
    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        model::hash(py, &self.fields(py))
    }
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        model::newargs_ex(py, &self.fields(py))
    }
}

/// One wheel's drive as seen at the output shaft (MODELS.md §4).
///
/// Keyword arguments: ``effective_inertia`` J_e = J_hub + J_wheel + k_g² J_m
/// (kg·m², ≥ 0), ``voltage_gain`` a = k_g K_i / R (N·m/V, > 0) and ``damping``
/// c = k_g² K_i K_s / R (+ viscous friction β) (N·m·s/rad, ≥ 0).
///
/// Raises ``ParameterError`` naming the parameter, its value and the rule.
#[pyclass(frozen, eq, module = "diffdrive", name = "WheelDrive")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyWheelDrive(pub WheelDrive);

impl PyWheelDrive {
    fn fields<'py>(&self, py: Python<'py>) -> [Field<'py>; 3] {
        let w = &self.0;
        [
            model::float(py, "effective_inertia", w.effective_inertia()),
            model::float(py, "voltage_gain", w.voltage_gain()),
            model::float(py, "damping", w.damping()),
        ]
    }
}

#[pymethods]
impl PyWheelDrive {
    #[new]
    #[pyo3(signature = (*, effective_inertia, voltage_gain, damping))]
    fn new(effective_inertia: f64, voltage_gain: f64, damping: f64) -> PyResult<Self> {
        Ok(Self(
            WheelDrive::new(effective_inertia, voltage_gain, damping).map_err(CoreError)?,
        ))
    }
    /// Effective inertia J_e at the output shaft, kg·m².
    #[getter]
    fn effective_inertia(&self) -> f64 {
        self.0.effective_inertia()
    }
    /// Voltage gain a = k_g K_i / R, N·m/V.
    #[getter]
    fn voltage_gain(&self) -> f64 {
        self.0.voltage_gain()
    }
    /// Damping c = k_g² K_i K_s / R (+ β), N·m·s/rad.
    #[getter]
    fn damping(&self) -> f64 {
        self.0.damping()
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        model::repr("WheelDrive", &self.fields(py))
    }
    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        model::hash(py, &self.fields(py))
    }
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        model::newargs_ex(py, &self.fields(py))
    }
}

/// The coupled motor + chassis model (MODELS.md §4, the consistent form of notes §5
/// with §2).
///
/// State ``(x, y, psi, omega_r, omega_l)`` in (m, m, rad, rad/s, rad/s), wheel speeds
/// at the output shaft; input ``(e_r, e_l)``, the motor terminal voltages in V::
///
///     [[J_e,r + A, B], [B, J_e,l + A]] d(omega_r, omega_l)/dt
///         = (a_r e_r - c_r omega_r, a_l e_l - c_l omega_l)
///     A = r² (M/4 + J/(4b²)),  B = r² (M/4 - J/(4b²))
///
/// with the unicycle kinematics driven by v = r(omega_r + omega_l)/2 and
/// omega = r(omega_r - omega_l)/(2b).
///
/// Keyword arguments: ``chassis`` (``Chassis``), ``right`` and ``left``
/// (``WheelDrive``; ``left`` defaults to ``right``, identical motors).
#[pyclass(frozen, eq, module = "diffdrive", name = "CoupledDrive")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyCoupledDrive(pub CoupledDrive);

impl PyCoupledDrive {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<[Field<'py>; 3]> {
        let d = &self.0;
        Ok([
            (
                "chassis",
                Bound::new(py, PyChassis(*d.chassis()))?.into_any(),
            ),
            (
                "right",
                Bound::new(py, PyWheelDrive(*d.right()))?.into_any(),
            ),
            ("left", Bound::new(py, PyWheelDrive(*d.left()))?.into_any()),
        ])
    }
}

#[pymethods]
impl PyCoupledDrive {
    #[new]
    #[pyo3(signature = (*, chassis, right, left = None))]
    fn new(
        chassis: &Bound<'_, PyChassis>,
        right: &Bound<'_, PyWheelDrive>,
        left: Option<&Bound<'_, PyWheelDrive>>,
    ) -> Self {
        let right = right.get().0;
        let left = left.map_or(right, |l| l.get().0);
        Self(CoupledDrive::new(chassis.get().0, right, left))
    }
    /// The chassis parameters.
    #[getter]
    fn chassis(&self) -> PyChassis {
        PyChassis(*self.0.chassis())
    }
    /// The right wheel's drive.
    #[getter]
    fn right(&self) -> PyWheelDrive {
        PyWheelDrive(*self.0.right())
    }
    /// The left wheel's drive.
    #[getter]
    fn left(&self) -> PyWheelDrive {
        PyWheelDrive(*self.0.left())
    }
    /// The wheel mass matrix ``[[J_e,r + A, B], [B, J_e,l + A]]`` (2×2), kg·m².
    #[getter]
    fn mass_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0.mass_matrix();
        Ok(matrix(py, 2, 2, &[m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]])?.into_any())
    }
    /// Its inverse (2×2), 1/(kg·m²).
    #[getter]
    fn mass_matrix_inverse<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0.mass_matrix_inverse();
        Ok(matrix(py, 2, 2, &[m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]])?.into_any())
    }

    /// Time derivative of ``state`` ``(x, y, psi, omega_r, omega_l)`` under ``input``
    /// ``(e_r, e_l)`` (V): (m/s, m/s, rad/s, rad/s², rad/s²).
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        integrate::derivative(py, &self.0, state, input)
    }

    /// The state after ``dt`` seconds (> 0) with ``input`` held constant, by
    /// ``method`` ``"rk4"`` (default) or ``"euler"``.
    #[pyo3(signature = (state, input, dt, method = "rk4"))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
        dt: f64,
        method: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        integrate::step(py, &self.0, "CoupledDrive", state, input, dt, method)
    }

    /// Number of states, 5.
    #[classattr]
    const STATE_SIZE: usize = 5;
    /// Number of inputs, 2.
    #[classattr]
    const INPUT_SIZE: usize = 2;

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        model::repr("CoupledDrive", &self.fields(py)?)
    }
    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        model::hash(py, &self.fields(py)?)
    }
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        model::newargs_ex(py, &self.fields(py)?)
    }
}
