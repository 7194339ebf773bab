//! `Chassis`, `WheelDrive`, `CoupledDrive` and `PwmCoupledDrive` (notes §5,
//! corrected; the errata are on the docs' errata page).

use diffdrive_core::battery::STANDARD_GRAVITY;
use diffdrive_core::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive_core::integrate::{Input, State};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::calibration::PyWheelCalibration;
use crate::convert::{elementwise, tuple, vector};
use crate::error::CoreError;
use crate::kinematics::{PyWheelGeometry, matrix_of};
use crate::model::{self, Field, Fields, frozen_class};
use crate::motor::PyDcMotor;
use crate::pwm::{PyPwmDriver, duty_command};

/// Rigid-body parameters of the chassis (notes §5, Fig. 8).
///
/// Keyword arguments (all finite and > 0): ``mass`` M (kg), ``yaw_inertia`` J about
/// the axle midpoint (kg·m²), ``half_track`` b, the distance from the centre to each
/// wheel (m), and either ``wheel_radius`` r (m) for both wheels or ``right_radius``
/// r_r and ``left_radius`` r_l (m) for wheels that differ (the names of
/// ``WheelCalibration``; ``Chassis.from_calibration`` takes one). With two radii
/// the body velocity is ``v = (r_r omega_r + r_l omega_l)/2``,
/// ``omega = (r_r omega_r - r_l omega_l)/(2b)``, and every model built on the
/// chassis (``CoupledDrive``, ``PwmCoupledDrive``, ``BatteryPwmDrive``,
/// ``WheelSpeedCascade``) uses both radii.
///
/// Raises ``ParameterError`` naming the parameter, its value and the rule, and
/// ``TypeError`` unless exactly one of ``wheel_radius`` and the pair
/// ``right_radius``, ``left_radius`` is given.
#[pyclass(frozen, eq, module = "diffdrive", name = "Chassis")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyChassis(pub Chassis);

impl Fields for PyChassis {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let c = &self.0;
        let mut fields = vec![
            model::float(py, "mass", c.mass()),
            model::float(py, "yaw_inertia", c.yaw_inertia()),
        ];
        if c.has_equal_radii() {
            fields.push(model::float(py, "wheel_radius", c.wheel_radius()));
        } else {
            fields.push(model::float(py, "right_radius", c.right_radius()));
            fields.push(model::float(py, "left_radius", c.left_radius()));
        }
        fields.push(model::float(py, "half_track", c.half_track()));
        Ok(fields)
    }
}

fn optional_radius(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Option<f64>> {
    if obj.is_none() {
        Ok(None)
    } else {
        crate::convert::real_named(obj, name).map(Some)
    }
}
fn optional_wheel_radius(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    optional_radius(obj, "wheel_radius")
}
fn optional_right_radius(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    optional_radius(obj, "right_radius")
}
fn optional_left_radius(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    optional_radius(obj, "left_radius")
}

frozen_class!(PyChassis {
    #[new]
    #[pyo3(signature = (
        *,
        mass,
        yaw_inertia,
        wheel_radius = None,
        half_track,
        right_radius = None,
        left_radius = None,
    ))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::mass)] mass: f64,
        #[pyo3(from_py_with = crate::convert::named::yaw_inertia)] yaw_inertia: f64,
        #[pyo3(from_py_with = optional_wheel_radius)] wheel_radius: Option<f64>,
        #[pyo3(from_py_with = crate::convert::named::half_track)] half_track: f64,
        #[pyo3(from_py_with = optional_right_radius)] right_radius: Option<f64>,
        #[pyo3(from_py_with = optional_left_radius)] left_radius: Option<f64>,
    ) -> PyResult<Self> {
        let chassis = match (wheel_radius, right_radius, left_radius) {
            (Some(r), None, None) => Chassis::new(mass, yaw_inertia, r, half_track),
            (None, Some(r_r), Some(r_l)) => {
                Chassis::with_wheel_radii(mass, yaw_inertia, r_r, r_l, half_track)
            }
            (Some(_), _, _) => {
                return Err(PyTypeError::new_err(
                    "Chassis() takes either `wheel_radius` or `right_radius` and \
                     `left_radius`, not both",
                ));
            }
            _ => {
                return Err(PyTypeError::new_err(
                    "Chassis() needs `wheel_radius` (both wheels) or both `right_radius` \
                     and `left_radius`",
                ));
            }
        };
        Ok(Self(chassis.map_err(CoreError)?))
    }
    /// A chassis of ``mass`` M (kg, > 0) and ``yaw_inertia`` J (kg·m², > 0) on the
    /// wheels of ``calibration`` (a ``WheelCalibration``: radii r_r, r_l and half
    /// track b, m), e.g. ``calibrate_wheels(...).calibration``.
    #[staticmethod]
    #[pyo3(signature = (*, mass, yaw_inertia, calibration))]
    fn from_calibration(
        #[pyo3(from_py_with = crate::convert::named::mass)] mass: f64,
        #[pyo3(from_py_with = crate::convert::named::yaw_inertia)] yaw_inertia: f64,
        calibration: &Bound<'_, PyWheelCalibration>,
    ) -> PyResult<Self> {
        Ok(Self(
            Chassis::from_calibration(mass, yaw_inertia, &calibration.get().0)
                .map_err(CoreError)?,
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
    /// Wheel radius r, m: the mean (r_r + r_l)/2 of the two radii, each of them
    /// when they are equal.
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.0.wheel_radius()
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
    /// Half the track b (centre to each wheel), m.
    #[getter]
    fn half_track(&self) -> f64 {
        self.0.half_track()
    }
    /// The wheel geometry (r, b), with the mean radius when the radii differ.
    #[getter]
    fn geometry(&self) -> PyWheelGeometry {
        PyWheelGeometry(self.0.geometry())
    }
    /// The wheels (r_r, r_l, b) as a ``WheelCalibration``, m.
    #[getter]
    fn calibration(&self) -> PyWheelCalibration {
        PyWheelCalibration(self.0.calibration())
    }
    /// The corrected force map ``[[1/M, 1/M], [b/J, -b/J]]`` (2×2) from wheel forces
    /// ``(f_r, f_l)`` (N) to ``(dv/dt, domega/dt)`` (notes §5 erratum).
    #[getter]
    fn force_map<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix_of(py, &self.0.force_map())
    }
    /// ``(dv/dt, domega/dt)`` (m/s², rad/s²) from wheel forces ``right_force``,
    /// ``left_force`` (N): ``M dv/dt = f_r + f_l``, ``J domega/dt = b (f_r - f_l)``.
    fn accelerations<'py>(
        &self,
        py: Python<'py>,
        right_force: &Bound<'py, PyAny>,
        left_force: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.0;
        elementwise(
            py,
            [(right_force, "right_force"), (left_force, "left_force")],
            move |[r, l]| c.accelerations(r, l).into(),
        )
    }
    /// Wheel forces ``(f_r, f_l)`` (N) that give ``linear_acceleration`` (m/s²) and
    /// ``angular_acceleration`` (rad/s²): the inverse of ``accelerations``.
    fn wheel_forces<'py>(
        &self,
        py: Python<'py>,
        linear_acceleration: &Bound<'py, PyAny>,
        angular_acceleration: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.0;
        elementwise(
            py,
            [
                (linear_acceleration, "linear_acceleration"),
                (angular_acceleration, "angular_acceleration"),
            ],
            move |[a, w]| c.wheel_forces(a, w).into(),
        )
    }
    /// Force at the rim ``tau / r`` (N) of a wheel torque (N·m) on a wheel of radius
    /// ``wheel_radius`` (the notes write ``r tau``: notes §5 erratum).
    fn rim_force<'py>(
        &self,
        py: Python<'py>,
        wheel_torque: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.0;
        elementwise(py, [(wheel_torque, "wheel_torque")], move |[t]| {
            [c.rim_force(t)]
        })
    }
    /// Rim forces ``(tau_r / r_r, tau_l / r_l)`` (N) of the torques ``right_torque``
    /// and ``left_torque`` (N·m), each at its own wheel's radius.
    fn rim_forces<'py>(
        &self,
        py: Python<'py>,
        right_torque: &Bound<'py, PyAny>,
        left_torque: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = self.0;
        elementwise(
            py,
            [(right_torque, "right_torque"), (left_torque, "left_torque")],
            move |[r, l]| c.rim_forces(r, l).into(),
        )
    }
});

/// One wheel's drive as seen at the output shaft (notes §5).
///
/// Keyword arguments: ``effective_inertia`` J_e = J_hub + J_wheel + k_g² J_m
/// (kg·m², ≥ 0), ``voltage_gain`` a = k_g K_i / R (N·m/V, > 0) and ``damping``
/// c = k_g² K_i K_s / R (+ viscous friction β) (N·m·s/rad, ≥ 0).
///
/// Raises ``ParameterError`` naming the parameter, its value and the rule.
#[pyclass(frozen, eq, module = "diffdrive", name = "WheelDrive")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyWheelDrive(pub WheelDrive);

impl Fields for PyWheelDrive {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let w = &self.0;
        Ok(vec![
            model::float(py, "effective_inertia", w.effective_inertia()),
            model::float(py, "voltage_gain", w.voltage_gain()),
            model::float(py, "damping", w.damping()),
        ])
    }
}

frozen_class!(PyWheelDrive {
    #[new]
    #[pyo3(signature = (*, effective_inertia, voltage_gain, damping))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::effective_inertia)] effective_inertia: f64,
        #[pyo3(from_py_with = crate::convert::named::voltage_gain)] voltage_gain: f64,
        #[pyo3(from_py_with = crate::convert::named::damping)] damping: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            WheelDrive::new(effective_inertia, voltage_gain, damping).map_err(CoreError)?,
        ))
    }
    /// The drive of ``motor`` turning a wheel of own inertia
    /// ``hub_and_wheel_inertia`` J_hub + J_wheel (kg·m², ≥ 0): J_e = J_hub + J_wheel +
    /// k_g² J_m, a = k_g K_i / R, c = k_g² K_i K_s / R + β.
    #[staticmethod]
    #[pyo3(signature = (motor, *, hub_and_wheel_inertia))]
    fn from_motor(
        motor: &Bound<'_, PyDcMotor>,
        #[pyo3(from_py_with = crate::convert::named::hub_and_wheel_inertia)] hub_and_wheel_inertia: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            WheelDrive::from_motor(&motor.get().0, hub_and_wheel_inertia).map_err(CoreError)?,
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
    /// Drive torque ``a e - c omega`` (N·m) at ``voltage`` (V) and output-shaft
    /// ``speed`` (rad/s).
    fn torque<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let w = self.0;
        elementwise(
            py,
            [(voltage, "voltage"), (speed, "speed")],
            move |[e, s]| [w.torque(e, s)],
        )
    }
});

/// The coupled motor + chassis model (the consistent form of notes §5
/// with §2).
///
/// State ``(x, y, psi, omega_r, omega_l)`` in (m, m, rad, rad/s, rad/s), wheel speeds
/// at the output shaft; input ``(e_r, e_l)``, the motor terminal voltages in V::
///
///     [[M_rr, M_rl], [M_rl, M_ll]] d(omega_r, omega_l)/dt
///         = (a_r e_r - c_r omega_r, a_l e_l - c_l omega_l)
///     M_rr = J_e,r + r_r² (M/4 + J/(4b²)),  M_ll = J_e,l + r_l² (M/4 + J/(4b²)),
///     M_rl = r_r r_l (M/4 - J/(4b²))                                   (kg·m²)
///
/// with the unicycle kinematics driven by v = (r_r omega_r + r_l omega_l)/2 (m/s)
/// and omega = (r_r omega_r - r_l omega_l)/(2b) (rad/s), the right and left wheel
/// radii r_r, r_l (m) of the chassis (one radius r unless the chassis was built with
/// ``right_radius`` and ``left_radius``; with one radius the matrix is
/// ``[[J_e,r + A, B], [B, J_e,l + A]]``, A = r² (M/4 + J/(4b²)), B = r² (M/4 - J/(4b²))).
///
/// Keyword arguments: ``chassis`` (``Chassis``), ``right`` and ``left``
/// (``WheelDrive``; ``left`` defaults to ``right``, identical motors), and optionally
/// ``rolling_resistance`` μ (≥ 0, default 0: lossless) under ``gravity`` g (m/s²),
/// the force ``-μ M g sgn(v)`` on the chassis (a torque r_w μ M g sgn(v)/2, N·m, on
/// each wheel).
///
/// Raises ``ParameterError`` naming the parameter, its value and the rule, also when
/// the parameters are so extreme that the mass matrix, its inverse or the gains
/// through it overflow or underflow (it names e.g. ``chassis.wheel_radius``).
#[pyclass(frozen, eq, module = "diffdrive", name = "CoupledDrive")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyCoupledDrive(pub CoupledDrive);

impl Fields for PyCoupledDrive {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let d = &self.0;
        Ok(vec![
            model::object(py, "chassis", PyChassis(*d.chassis()))?,
            model::object(py, "right", PyWheelDrive(*d.right()))?,
            model::object(py, "left", PyWheelDrive(*d.left()))?,
            model::float(py, "rolling_resistance", d.rolling_resistance()),
            model::float(py, "gravity", d.gravity()),
        ])
    }
}

fn state5(state: &Bound<'_, PyAny>) -> PyResult<State<5>> {
    Ok(State::<5>::from(vector::<5>(state, "state")?))
}

fn input2(input: &Bound<'_, PyAny>) -> PyResult<Input<2>> {
    Ok(Input::<2>::from(vector::<2>(input, "input")?))
}

frozen_class!(PyCoupledDrive, dynamics(5, 2, step) {
    #[new]
    #[pyo3(signature = (
        *,
        chassis,
        right,
        left = None,
        rolling_resistance = 0.0,
        gravity = STANDARD_GRAVITY,
    ))]
    fn new(
        chassis: &Bound<'_, PyChassis>,
        right: &Bound<'_, PyWheelDrive>,
        left: Option<&Bound<'_, PyWheelDrive>>,
        #[pyo3(from_py_with = crate::convert::named::rolling_resistance)] rolling_resistance: f64,
        #[pyo3(from_py_with = crate::convert::named::gravity)] gravity: f64,
    ) -> PyResult<Self> {
        let right = right.get().0;
        let left = left.map_or(right, |l| l.get().0);
        let drive = CoupledDrive::try_new(chassis.get().0, right, left)
            .and_then(|d| d.with_rolling_resistance(rolling_resistance, gravity))
            .map_err(CoreError)?;
        Ok(Self(drive))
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
    /// Rolling-resistance coefficient μ (0: lossless).
    #[getter]
    fn rolling_resistance(&self) -> f64 {
        self.0.rolling_resistance()
    }
    /// Gravity g used by the rolling resistance, m/s².
    #[getter]
    fn gravity(&self) -> f64 {
        self.0.gravity()
    }
    /// The wheels (r_r, r_l, b) of the chassis as a ``WheelCalibration``, m.
    #[getter]
    fn calibration(&self) -> PyWheelCalibration {
        PyWheelCalibration(self.0.calibration())
    }
    /// The wheel mass matrix ``[[M_rr, M_rl], [M_rl, M_ll]]`` (2×2), kg·m².
    #[getter]
    fn mass_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix_of(py, &self.0.mass_matrix())
    }
    /// Its inverse (2×2), 1/(kg·m²).
    #[getter]
    fn mass_matrix_inverse<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix_of(py, &self.0.mass_matrix_inverse())
    }
    /// The largest decay rate of the wheel dynamics, 1/s (RK4 is stable for
    /// ``dt < 2.785 / rate``).
    #[getter]
    fn fastest_wheel_rate(&self) -> f64 {
        self.0.fastest_wheel_rate()
    }
    /// Body velocity ``(v, omega)`` (m/s, rad/s) at ``state``:
    /// ``v = (r_r omega_r + r_l omega_l)/2``, ``omega = (r_r omega_r - r_l omega_l)/(2b)``.
    fn body_velocity<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (v, w) = self.0.body_velocity(&state5(state)?);
        tuple(py, [v, w])
    }
    /// Wheel accelerations ``(domega_r/dt, domega_l/dt)`` (rad/s²) at ``state`` under
    /// voltages ``input`` (V).
    fn wheel_accelerations<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (r, l) = self.0.wheel_accelerations(&state5(state)?, &input2(input)?);
        tuple(py, [r, l])
    }
    /// Body accelerations ``(dv/dt, domega/dt)`` (m/s², rad/s²) at ``state`` under
    /// voltages ``input`` (V).
    fn body_accelerations<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (a, w) = self.0.body_accelerations(&state5(state)?, &input2(input)?);
        tuple(py, [a, w])
    }
    /// Ground forces ``(f_r, f_l)`` (N) the wheels exert on the chassis at ``state``
    /// under voltages ``input`` (V).
    fn ground_forces<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (r, l) = self.0.ground_forces(&state5(state)?, &input2(input)?);
        tuple(py, [r, l])
    }
    /// Inverse dynamics: voltages ``(e_r, e_l)`` (V) that give
    /// ``linear_acceleration`` (m/s²) and ``angular_acceleration`` (rad/s²) at
    /// ``state`` (no supply limit applied).
    fn voltages_for<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::linear_acceleration)] linear_acceleration: f64,
        #[pyo3(from_py_with = crate::convert::named::angular_acceleration)] angular_acceleration: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (r, l) =
            self.0
                .voltages_for(&state5(state)?, linear_acceleration, angular_acceleration);
        tuple(py, [r, l])
    }
    /// Steady wheel speeds ``(a_r e_r / c_r, a_l e_l / c_l)`` (rad/s) at constant
    /// voltages ``input`` (V).
    fn steady_wheel_speeds<'py>(
        &self,
        py: Python<'py>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (r, l) = self.0.steady_wheel_speeds(&input2(input)?);
        tuple(py, [r, l])
    }
});

/// The coupled drive behind two averaged PWM drivers (notes §3, §5): same state
/// as ``CoupledDrive``, input the duty cycles ``(d_r, d_l)`` in percent (clamped to
/// ±100), the terminal voltages being ``f(d, omega)`` of each driver.
///
/// Keyword arguments: ``drive`` (``CoupledDrive``), ``right_driver`` and
/// ``left_driver`` (``PwmDriver``; ``left_driver`` defaults to ``right_driver``).
/// ``PwmCoupledDrive.from_motors`` builds all of it from two ``DcMotor``.
///
/// Raises ``ParameterError`` naming the parameter (e.g.
/// ``right_driver.supply_voltage``) when a wheel's full-duty torque, its back-EMF
/// feedback or the full-duty wheel acceleration overflows.
#[pyclass(frozen, eq, module = "diffdrive", name = "PwmCoupledDrive")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyPwmCoupledDrive(pub PwmCoupledDrive);

impl Fields for PyPwmCoupledDrive {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let d = &self.0;
        Ok(vec![
            model::object(py, "drive", PyCoupledDrive(*d.drive()))?,
            model::object(py, "right_driver", PyPwmDriver(*d.right_driver()))?,
            model::object(py, "left_driver", PyPwmDriver(*d.left_driver()))?,
        ])
    }
}

frozen_class!(PyPwmCoupledDrive, dynamics(5, 2, step) {
    #[new]
    #[pyo3(signature = (*, drive, right_driver, left_driver = None))]
    fn new(
        drive: &Bound<'_, PyCoupledDrive>,
        right_driver: &Bound<'_, PyPwmDriver>,
        left_driver: Option<&Bound<'_, PyPwmDriver>>,
    ) -> PyResult<Self> {
        let right = right_driver.get().0;
        let left = left_driver.map_or(right, |l| l.get().0);
        Ok(Self(
            PwmCoupledDrive::new(drive.get().0, right, left).map_err(CoreError)?,
        ))
    }
    /// Chassis, drives and drivers from two motors (``left_motor`` defaults to
    /// ``right_motor``), each turning a wheel of own inertia ``hub_and_wheel_inertia``
    /// (kg·m², ≥ 0), both drivers on ``supply_voltage`` V_s (V, > 0).
    #[staticmethod]
    #[pyo3(signature = (
        *,
        chassis,
        right_motor,
        left_motor = None,
        hub_and_wheel_inertia,
        supply_voltage,
    ))]
    fn from_motors(
        chassis: &Bound<'_, PyChassis>,
        right_motor: &Bound<'_, PyDcMotor>,
        left_motor: Option<&Bound<'_, PyDcMotor>>,
        #[pyo3(from_py_with = crate::convert::named::hub_and_wheel_inertia)] hub_and_wheel_inertia: f64,
        #[pyo3(from_py_with = crate::convert::named::supply_voltage)] supply_voltage: f64,
    ) -> PyResult<Self> {
        let right = right_motor.get().0;
        let left = left_motor.map_or(right, |l| l.get().0);
        Ok(Self(
            PwmCoupledDrive::from_motors(
                chassis.get().0,
                &right,
                &left,
                hub_and_wheel_inertia,
                supply_voltage,
            )
            .map_err(CoreError)?,
        ))
    }
    /// The voltage-driven model underneath.
    #[getter]
    fn drive(&self) -> PyCoupledDrive {
        PyCoupledDrive(*self.0.drive())
    }
    /// The right wheel's driver.
    #[getter]
    fn right_driver(&self) -> PyPwmDriver {
        PyPwmDriver(*self.0.right_driver())
    }
    /// The left wheel's driver.
    #[getter]
    fn left_driver(&self) -> PyPwmDriver {
        PyPwmDriver(*self.0.left_driver())
    }
    /// The averaged terminal voltages ``(e_r, e_l)`` (V) at ``state`` for duties
    /// ``input`` (percent).
    fn voltages<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let e = self.0.voltages(&state5(state)?, &input2(input)?);
        tuple(py, [e[0], e[1]])
    }
    /// Inverse dynamics in duty cycles: ``((d_r, saturated_r), (d_l, saturated_l))``
    /// giving ``linear_acceleration`` (m/s²) and ``angular_acceleration`` (rad/s²) at
    /// ``state``, saturated (and flagged) where the voltage is out of reach.
    fn duties_for<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::linear_acceleration)] linear_acceleration: f64,
        #[pyo3(from_py_with = crate::convert::named::angular_acceleration)] angular_acceleration: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (r, l) = self
            .0
            .duties_for(&state5(state)?, linear_acceleration, angular_acceleration)
            .map_err(CoreError)?;
        PyTuple::new(py, [duty_command(py, r)?, duty_command(py, l)?])
    }
});
