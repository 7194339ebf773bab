//! `MasterSlave` and `MasterSlaveDrive` (notes §7).

use diffdrive_core::integrate::State;
use diffdrive_core::master_slave::{MasterSlave, MasterSlaveDrive};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{elementwise, tuple, vector};
use crate::error::CoreError;
use crate::kinematics::{PyWheelGeometry, matrix_of};
use crate::model::{self, Field, Fields, frozen_class};
use crate::motor::PyDcMotor;

/// Master-slave wheels (notes §7): the left voltage follows the right,
/// ``e_l = ratio · e_r`` with ``ratio`` alpha in [-1, 1], identical motors; in steady
/// state the robot runs on a circle of radius ``b (1 + alpha)/(1 - alpha)``.
/// Keyword arguments: ``ratio``, ``geometry`` (``WheelGeometry``).
#[pyclass(frozen, eq, module = "diffdrive", name = "MasterSlave")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyMasterSlave(pub MasterSlave);

impl Fields for PyMasterSlave {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "ratio", self.0.ratio()),
            model::object(py, "geometry", PyWheelGeometry(*self.0.geometry()))?,
        ])
    }
}

frozen_class!(PyMasterSlave {
    #[new]
    #[pyo3(signature = (*, ratio, geometry))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::ratio)] ratio: f64,
        geometry: &Bound<'_, PyWheelGeometry>,
    ) -> PyResult<Self> {
        Ok(Self(
            MasterSlave::new(ratio, geometry.get().0).map_err(CoreError)?,
        ))
    }
    /// Slave ratio alpha = e_l / e_r (dimensionless, in [-1, 1]).
    #[getter]
    fn ratio(&self) -> f64 {
        self.0.ratio()
    }
    /// Wheel geometry (r, b).
    #[getter]
    fn geometry(&self) -> PyWheelGeometry {
        PyWheelGeometry(*self.0.geometry())
    }
    /// Steady turning radius ``b (1 + alpha)/(1 - alpha)`` (m): ``inf`` at alpha = 1,
    /// 0 at alpha = -1.
    #[getter]
    fn turning_radius(&self) -> f64 {
        self.0.turning_radius()
    }
    /// Arc length per radian of the right wheel ``r (1 + alpha)/2``, m/rad.
    #[getter]
    fn arc_gain(&self) -> f64 {
        self.0.arc_gain()
    }
    /// Slave voltage ``e_l = alpha e_r`` (V) for master ``right_voltage`` (V).
    fn left_voltage<'py>(
        &self,
        py: Python<'py>,
        right_voltage: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(py, [(right_voltage, "right_voltage")], move |[e]| {
            [m.left_voltage(e)]
        })
    }
    /// Arc speed ``r omega_r (1 + alpha)/2`` (m/s) at right wheel ``right_speed``
    /// (rad/s).
    fn arc_speed<'py>(
        &self,
        py: Python<'py>,
        right_speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(py, [(right_speed, "right_speed")], move |[w]| {
            [m.arc_speed(w)]
        })
    }
    /// Heading rate ``r omega_r (1 - alpha)/(2b)`` (rad/s) at ``right_speed`` (rad/s).
    fn angular_rate<'py>(
        &self,
        py: Python<'py>,
        right_speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(py, [(right_speed, "right_speed")], move |[w]| {
            [m.angular_rate(w)]
        })
    }
    /// The pose ``(x, y, psi)`` reached from ``initial`` after the right wheel turned
    /// through ``right_wheel_angle`` (rad), whatever its time profile.
    fn pose_after<'py>(
        &self,
        py: Python<'py>,
        initial: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::right_wheel_angle)] right_wheel_angle: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let x = State::<3>::from(vector::<3>(initial, "initial")?);
        tuple(py, self.0.pose_after(&x, right_wheel_angle).into())
    }
});

/// The reduced master-slave model (notes §7 exercise): state ``(s, omega_r)``, arc
/// length (m) and right wheel speed (rad/s); input ``e_r`` (V)::
///
///     ds/dt = r (1 + alpha)/2 omega_r,   domega_r/dt = -k2 omega_r + k1 e_r
///
/// Keyword arguments: ``configuration`` (``MasterSlave``), ``input_gain`` k1 and
/// ``decay_rate`` k2 (> 0); ``MasterSlaveDrive.from_motor`` takes them from a motor.
#[pyclass(frozen, eq, module = "diffdrive", name = "MasterSlaveDrive")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyMasterSlaveDrive(pub MasterSlaveDrive);

impl Fields for PyMasterSlaveDrive {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::object(py, "configuration", PyMasterSlave(*self.0.configuration()))?,
            model::float(py, "input_gain", self.0.input_gain()),
            model::float(py, "decay_rate", self.0.decay_rate()),
        ])
    }
}

frozen_class!(PyMasterSlaveDrive, dynamics(2, 1, step_with_exact) {
    #[new]
    #[pyo3(signature = (*, configuration, input_gain, decay_rate))]
    fn new(
        configuration: &Bound<'_, PyMasterSlave>,
        #[pyo3(from_py_with = crate::convert::named::input_gain)] input_gain: f64,
        #[pyo3(from_py_with = crate::convert::named::decay_rate)] decay_rate: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            MasterSlaveDrive::new(configuration.get().0, input_gain, decay_rate)
                .map_err(CoreError)?,
        ))
    }
    /// The reduced model with ``motor``'s k1 and total decay rate. Raises
    /// ``ParameterError`` naming the motor's gain when the steady gain k1/k2 or the
    /// arc speed per volt overflows with the configuration's wheel radius.
    #[staticmethod]
    #[pyo3(signature = (configuration, motor))]
    fn from_motor(
        configuration: &Bound<'_, PyMasterSlave>,
        motor: &Bound<'_, PyDcMotor>,
    ) -> PyResult<Self> {
        Ok(Self(
            MasterSlaveDrive::try_from_motor(configuration.get().0, &motor.get().0)
                .map_err(CoreError)?,
        ))
    }
    /// The configuration.
    #[getter]
    fn configuration(&self) -> PyMasterSlave {
        PyMasterSlave(*self.0.configuration())
    }
    /// Motor input gain k1, rad/(s²·V).
    #[getter]
    fn input_gain(&self) -> f64 {
        self.0.input_gain()
    }
    /// Motor decay rate k2, 1/s.
    #[getter]
    fn decay_rate(&self) -> f64 {
        self.0.decay_rate()
    }
    /// ``s(s)/e_r(s) = (r(1+alpha)/2) k1 / (s (s + k2))`` as ``(numerator,
    /// denominator)`` in descending powers (m/V; the ``scipy.signal`` convention).
    fn transfer_function(&self) -> (Vec<f64>, Vec<f64>) {
        let (n, d) = self.0.transfer_function();
        (n.to_vec(), d.to_vec())
    }
    /// State-space ``(A, B)`` of ``d(s, omega_r)/dt = A (s, omega_r) + B e_r``, arrays
    /// of shape (2, 2) and (2, 1).
    fn state_matrices<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (a, b) = self.0.state_matrices();
        Ok((matrix_of(py, &a)?, matrix_of(py, &b)?))
    }
    /// Steady arc speed ``r (1+alpha)/2 (k1/k2) e_r`` (m/s) at ``right_voltage`` (V).
    fn steady_arc_speed<'py>(
        &self,
        py: Python<'py>,
        right_voltage: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(py, [(right_voltage, "right_voltage")], move |[e]| {
            [m.steady_arc_speed(e)]
        })
    }
});
