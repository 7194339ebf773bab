//! `DcMotor`, `FirstOrderMotor`, `CurrentDrivenMotor` and `WheelAssembly` (notes §2).

use diffdrive_core::motor::{
    CurrentDrivenMotor, DcMotor, DcMotorParams, FirstOrderMotor, TransferFunction, WheelAssembly,
    ZohCoefficients,
};
use pyo3::prelude::*;

use crate::convert::elementwise;
use crate::convert::try_elementwise;
use crate::error::CoreError;
use crate::model::{self, Field, Fields, frozen_class};

type Polynomials = (Vec<f64>, Vec<f64>);

fn polynomials(tf: TransferFunction) -> Polynomials {
    (tf.numerator.to_vec(), tf.denominator.to_vec())
}

fn zoh(z: ZohCoefficients) -> (f64, f64) {
    (z.a, z.b)
}

/// A core `step_response(input, time, initial_speed)` element-wise over broadcast
/// `input` (named `input_name`), `time` and `initial_speed` (0 when omitted). The
/// Python methods take the three by keyword only, in the core's order: `time` and
/// the input are both plain numbers, so a positional swap would go unnoticed.
fn step_response<'py>(
    py: Python<'py>,
    response: impl Fn(f64, f64, f64) -> diffdrive_core::Result<f64> + Sync,
    (input, input_name): (&Bound<'py, PyAny>, &'static str),
    time: &Bound<'py, PyAny>,
    initial_speed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let zero = pyo3::types::PyFloat::new(py, 0.0).into_any();
    try_elementwise(
        py,
        [
            (input, input_name),
            (time, "time"),
            (initial_speed.unwrap_or(&zero), "initial_speed"),
        ],
        |[u, t, w0]| Ok([response(u, t, w0)?]),
    )
}

/// A DC motor with gear head (notes §2, eq. (1)–(8)): state omega, the output-shaft
/// speed (rad/s); input e, the terminal voltage (V)::
///
///     domega/dt = -k2 omega + k1 e,  k1 = k_g K_i / (R J),  k2 = k_g² K_i K_s / (R J)
///
/// with J = J_L + k_g² J_m. Keyword arguments: ``resistance`` R (Ω, > 0),
/// ``torque_constant`` K_i (N·m/A, > 0), ``speed_constant`` K_s (V·s/rad, > 0),
/// ``gear_ratio`` k_g (> 0), ``rotor_inertia`` J_m and ``load_inertia`` J_L
/// (kg·m², ≥ 0, not both zero), ``viscous_friction`` β at the output shaft
/// (N·m·s/rad, ≥ 0; default 0 as in the notes).
///
/// The element-wise methods broadcast like NumPy ufuncs.
#[pyclass(frozen, eq, module = "diffdrive", name = "DcMotor")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyDcMotor(pub DcMotor);

impl Fields for PyDcMotor {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let m = &self.0;
        Ok(vec![
            model::float(py, "resistance", m.resistance()),
            model::float(py, "torque_constant", m.torque_constant()),
            model::float(py, "speed_constant", m.speed_constant()),
            model::float(py, "gear_ratio", m.gear_ratio()),
            model::float(py, "rotor_inertia", m.rotor_inertia()),
            model::float(py, "load_inertia", m.load_inertia()),
            model::float(py, "viscous_friction", m.viscous_friction()),
        ])
    }
}

frozen_class!(PyDcMotor, dynamics(1, 1, step_with_exact) {
    #[new]
    #[pyo3(signature = (
        *,
        resistance,
        torque_constant,
        speed_constant,
        gear_ratio,
        rotor_inertia,
        load_inertia,
        viscous_friction = 0.0,
    ))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::resistance)] resistance: f64,
        #[pyo3(from_py_with = crate::convert::named::torque_constant)] torque_constant: f64,
        #[pyo3(from_py_with = crate::convert::named::speed_constant)] speed_constant: f64,
        #[pyo3(from_py_with = crate::convert::named::gear_ratio)] gear_ratio: f64,
        #[pyo3(from_py_with = crate::convert::named::rotor_inertia)] rotor_inertia: f64,
        #[pyo3(from_py_with = crate::convert::named::load_inertia)] load_inertia: f64,
        #[pyo3(from_py_with = crate::convert::named::viscous_friction)] viscous_friction: f64,
    ) -> PyResult<Self> {
        let params = DcMotorParams::new(
            resistance,
            torque_constant,
            speed_constant,
            gear_ratio,
            rotor_inertia,
            load_inertia,
        )
        .with_viscous_friction(viscous_friction);
        Ok(Self(DcMotor::new(params).map_err(CoreError)?))
    }
    /// A small robot-soccer motor with a 19:1 gear head. **Illustrative values**, not
    /// from the kit's spec sheets (the notes do not include them).
    #[staticmethod]
    fn illustrative_soccer() -> PyResult<Self> {
        Ok(Self(
            DcMotor::new(DcMotorParams::illustrative_soccer()).map_err(CoreError)?,
        ))
    }
    /// Armature resistance R, Ω.
    #[getter]
    fn resistance(&self) -> f64 {
        self.0.resistance()
    }
    /// Torque constant K_i, N·m/A.
    #[getter]
    fn torque_constant(&self) -> f64 {
        self.0.torque_constant()
    }
    /// Speed (back-EMF) constant K_s, V·s/rad.
    #[getter]
    fn speed_constant(&self) -> f64 {
        self.0.speed_constant()
    }
    /// Gear ratio k_g (dimensionless): motor turns per output-shaft turn.
    #[getter]
    fn gear_ratio(&self) -> f64 {
        self.0.gear_ratio()
    }
    /// Rotor inertia J_m, kg·m².
    #[getter]
    fn rotor_inertia(&self) -> f64 {
        self.0.rotor_inertia()
    }
    /// Load inertia J_L at the output shaft, kg·m².
    #[getter]
    fn load_inertia(&self) -> f64 {
        self.0.load_inertia()
    }
    /// Viscous friction β at the output shaft, N·m·s/rad.
    #[getter]
    fn viscous_friction(&self) -> f64 {
        self.0.viscous_friction()
    }
    /// Total inertia J = J_L + k_g² J_m (eq. (6)), kg·m².
    #[getter]
    fn total_inertia(&self) -> f64 {
        self.0.total_inertia()
    }
    /// Voltage gain k1 = k_g K_i / (R J) (eq. (8)), rad/s² per V.
    #[getter]
    fn k1(&self) -> f64 {
        self.0.k1()
    }
    /// Back-EMF decay rate k2 = k_g² K_i K_s / (R J) (eq. (8)), 1/s.
    #[getter]
    fn k2(&self) -> f64 {
        self.0.k2()
    }
    /// Friction decay rate β/J, 1/s.
    #[getter]
    fn friction_rate(&self) -> f64 {
        self.0.friction_rate()
    }
    /// Total decay rate k2 + β/J, 1/s (the pole).
    #[getter]
    fn decay_rate(&self) -> f64 {
        self.0.decay_rate()
    }
    /// Time constant 1/(k2 + β/J), s.
    #[getter]
    fn time_constant(&self) -> f64 {
        self.0.time_constant()
    }
    /// DC gain k1/(k2 + β/J): steady output speed per volt, rad/s per V.
    #[getter]
    fn dc_gain(&self) -> f64 {
        self.0.dc_gain()
    }
    /// K_s k_g, V per rad/s of output-shaft speed (the PWM drive's constant).
    #[getter]
    fn back_emf_per_speed(&self) -> f64 {
        self.0.back_emf_per_speed()
    }
    /// The largest stable RK4 step 2.785.../(k2 + β/J), s.
    #[getter]
    fn rk4_stability_limit(&self) -> f64 {
        self.0.rk4_stability_limit()
    }
    /// Transfer function from voltage to output speed ``k1 / (s + k2 + β/J)`` as
    /// ``(numerator, denominator)`` coefficient lists, highest power first.
    fn transfer_function(&self) -> Polynomials {
        polynomials(self.0.transfer_function())
    }
    /// Exact zero-order-hold coefficients ``(a, b)`` for step ``dt`` (s, > 0):
    /// ``omega[k+1] = a omega[k] + b e[k]``, ``a = exp(-k2 dt)``.
    fn zoh_coefficients(
        &self,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    ) -> PyResult<(f64, f64)> {
        Ok(zoh(self.0.zoh_coefficients(dt).map_err(CoreError)?))
    }
    /// ``dt`` if RK4 is stable at that step, else ``ParameterError`` naming the limit.
    fn check_rk4_step(
        &self,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    ) -> PyResult<f64> {
        Ok(self.0.check_rk4_step(dt).map_err(CoreError)?)
    }
    /// The identified-form model (k1, k2 + β/J) of this motor.
    fn first_order(&self) -> PyFirstOrderMotor {
        PyFirstOrderMotor(self.0.first_order())
    }
    /// Steady output speed at a constant ``voltage`` (V) with no load, rad/s.
    fn no_load_speed<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(py, [(voltage, "voltage")], move |[e]| [m.no_load_speed(e)])
    }
    /// Stall torque at the output shaft ``k_g K_i e / R`` (N·m) at ``voltage`` (V).
    fn stall_torque<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(py, [(voltage, "voltage")], move |[e]| [m.stall_torque(e)])
    }
    /// Stall current ``e / R`` (A) at ``voltage`` (V).
    fn stall_current<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(py, [(voltage, "voltage")], move |[e]| [m.stall_current(e)])
    }
    /// The torque-speed line: output torque (N·m) at ``voltage`` (V) and output-shaft
    /// ``speed`` (rad/s), friction subtracted.
    fn torque_at_speed<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(
            py,
            [(voltage, "voltage"), (speed, "speed")],
            move |[e, w]| [m.torque_at_speed(e, w)],
        )
    }
    /// Armature current ``(e - K_s k_g omega) / R`` (A) at ``voltage`` (V) and
    /// ``speed`` (rad/s).
    fn current<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(
            py,
            [(voltage, "voltage"), (speed, "speed")],
            move |[e, w]| [m.current(e, w)],
        )
    }
    /// Back-EMF ``K_s k_g omega`` (V) at output-shaft ``speed`` (rad/s).
    fn back_emf<'py>(
        &self,
        py: Python<'py>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        elementwise(py, [(speed, "speed")], move |[w]| [m.back_emf(w)])
    }
    /// The same motor driven by its armature current (notes §2, after eq. (8)):
    /// ``current_gain`` k_g K_i / J and ``friction_rate`` β/J.
    fn current_driven(&self) -> PyCurrentDrivenMotor {
        PyCurrentDrivenMotor(self.0.current_driven())
    }
    /// Output speed (rad/s) after a ``voltage`` (V) step, at ``time`` t (s, ≥ 0),
    /// from ``initial_speed`` (rad/s, default 0): the exact solution
    /// ``omega(t) = a omega0 + (k1/λ)(1 - a) e``, ``a = exp(-λ t)``, λ = k2 + β/J.
    /// Keyword arguments only (``step_response(voltage=6.0, time=0.1)``), in the
    /// order of the Rust method.
    #[pyo3(signature = (*, voltage, time, initial_speed = None))]
    fn step_response<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
        time: &Bound<'py, PyAny>,
        initial_speed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        let response = move |e, t, w0| m.step_response(e, t, w0);
        step_response(py, response, (voltage, "voltage"), time, initial_speed)
    }
});

/// A motor given by its identified constants (notes §2, eq. (8)):
/// ``domega/dt = -k2 omega + k1 e``, state omega (rad/s), input e (V).
///
/// Keyword arguments: ``k1`` (rad/s² per V, > 0), ``k2`` (1/s, > 0).
#[pyclass(frozen, eq, module = "diffdrive", name = "FirstOrderMotor")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyFirstOrderMotor(pub FirstOrderMotor);

impl Fields for PyFirstOrderMotor {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "k1", self.0.k1()),
            model::float(py, "k2", self.0.k2()),
        ])
    }
}

frozen_class!(PyFirstOrderMotor, dynamics(1, 1, step_with_exact) {
    #[new]
    #[pyo3(signature = (*, k1, k2))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::k1)] k1: f64,
        #[pyo3(from_py_with = crate::convert::named::k2)] k2: f64,
    ) -> PyResult<Self> {
        Ok(Self(FirstOrderMotor::new(k1, k2).map_err(CoreError)?))
    }
    /// Voltage gain k1, rad/s² per V.
    #[getter]
    fn k1(&self) -> f64 {
        self.0.k1()
    }
    /// Decay rate k2, 1/s.
    #[getter]
    fn k2(&self) -> f64 {
        self.0.k2()
    }
    /// Time constant 1/k2, s.
    #[getter]
    fn time_constant(&self) -> f64 {
        self.0.time_constant()
    }
    /// DC gain k1/k2, rad/s per V.
    #[getter]
    fn dc_gain(&self) -> f64 {
        self.0.dc_gain()
    }
    /// The largest stable RK4 step 2.785.../k2, s.
    #[getter]
    fn rk4_stability_limit(&self) -> f64 {
        self.0.rk4_stability_limit()
    }
    /// Transfer function ``k1 / (s + k2)`` as ``(numerator, denominator)``.
    fn transfer_function(&self) -> Polynomials {
        polynomials(self.0.transfer_function())
    }
    /// Exact zero-order-hold coefficients ``(a, b)`` for step ``dt`` (s, > 0).
    fn zoh_coefficients(
        &self,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    ) -> PyResult<(f64, f64)> {
        Ok(zoh(self.0.zoh_coefficients(dt).map_err(CoreError)?))
    }
    /// ``dt`` if RK4 is stable at that step, else ``ParameterError`` naming the limit.
    fn check_rk4_step(
        &self,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    ) -> PyResult<f64> {
        Ok(self.0.check_rk4_step(dt).map_err(CoreError)?)
    }
    /// Speed (rad/s) after a ``voltage`` (V) step, at ``time`` t (s, ≥ 0), from
    /// ``initial_speed`` (rad/s, default 0), exactly:
    /// ``omega(t) = a omega0 + (k1/k2)(1 - a) e``, ``a = exp(-k2 t)``.
    /// Keyword arguments only (``step_response(voltage=6.0, time=0.1)``), in the
    /// order of the Rust method.
    #[pyo3(signature = (*, voltage, time, initial_speed = None))]
    fn step_response<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
        time: &Bound<'py, PyAny>,
        initial_speed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        let response = move |e, t, w0| m.step_response(e, t, w0);
        step_response(py, response, (voltage, "voltage"), time, initial_speed)
    }
});

/// The motor driven by its armature current (notes §2, after eq. (8)): state omega
/// (rad/s, output shaft), input the current i (A)::
///
///     domega/dt = (k_g K_i / J) i - (β/J) omega
///
/// Keyword arguments: ``current_gain`` k_g K_i / J (rad/s² per A, > 0) and
/// ``friction_rate`` β/J (1/s, ≥ 0; default 0 as in the notes, when the model is
/// a pure integrator). ``DcMotor.current_driven`` builds it from a motor.
#[pyclass(frozen, eq, module = "diffdrive", name = "CurrentDrivenMotor")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyCurrentDrivenMotor(pub CurrentDrivenMotor);

impl Fields for PyCurrentDrivenMotor {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "current_gain", self.0.current_gain()),
            model::float(py, "friction_rate", self.0.friction_rate()),
        ])
    }
}

frozen_class!(PyCurrentDrivenMotor, dynamics(1, 1, step_with_exact) {
    #[new]
    #[pyo3(signature = (*, current_gain, friction_rate = 0.0))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::current_gain)] current_gain: f64,
        #[pyo3(from_py_with = crate::convert::named::friction_rate)] friction_rate: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            CurrentDrivenMotor::new(current_gain, friction_rate).map_err(CoreError)?,
        ))
    }
    /// Current gain k_g K_i / J, rad/s² per A.
    #[getter]
    fn current_gain(&self) -> f64 {
        self.0.current_gain()
    }
    /// Friction decay rate β/J, 1/s.
    #[getter]
    fn friction_rate(&self) -> f64 {
        self.0.friction_rate()
    }
    /// The largest stable RK4 step 2.785.../(β/J), s (``inf`` without friction).
    #[getter]
    fn rk4_stability_limit(&self) -> f64 {
        self.0.rk4_stability_limit()
    }
    /// Exact zero-order-hold coefficients ``(a, b)`` for step ``dt`` (s, > 0):
    /// ``omega[k+1] = a omega[k] + b i[k]`` (``a = 1``, ``b = current_gain dt``
    /// without friction).
    fn zoh_coefficients(
        &self,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    ) -> PyResult<(f64, f64)> {
        Ok(zoh(self.0.zoh_coefficients(dt).map_err(CoreError)?))
    }
    /// ``dt`` if RK4 is stable at that step, else ``ParameterError`` naming the limit.
    fn check_rk4_step(
        &self,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    ) -> PyResult<f64> {
        Ok(self.0.check_rk4_step(dt).map_err(CoreError)?)
    }
    /// Output speed (rad/s) after a ``current`` (A) step, at ``time`` t (s, ≥ 0),
    /// from ``initial_speed`` (rad/s, default 0), exactly: the ramp
    /// ``omega0 + current_gain i t`` without friction, else
    /// ``a omega0 + (current_gain/friction_rate)(1 - a) i``,
    /// ``a = exp(-friction_rate t)``. Keyword arguments only
    /// (``step_response(current=0.5, time=0.1)``), in the order of the Rust method.
    #[pyo3(signature = (*, current, time, initial_speed = None))]
    fn step_response<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        time: &Bound<'py, PyAny>,
        initial_speed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        let response = move |i, t, w0| m.step_response(i, t, w0);
        step_response(py, response, (current, "current"), time, initial_speed)
    }
});

/// The load inertia of one wheel assembly (notes §2): hub, wheel and the share of
/// the robot's mass felt at the rim.
///
/// Keyword arguments: ``hub_mass``, ``wheel_mass``, ``robot_mass`` (kg, ≥ 0),
/// ``inner_radius`` r_in and ``outer_radius`` r_out (m, > 0, r_in ≤ r_out)::
///
///     J_hub = M_hub r_in²/2,  J_wheel = M_wheel (r_in² + r_out²)/2,
///     J_robot = M_robot r_out²/2,  J_L = J_hub + J_wheel + J_robot
#[pyclass(frozen, eq, module = "diffdrive", name = "WheelAssembly")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyWheelAssembly(pub WheelAssembly);

impl Fields for PyWheelAssembly {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let w = &self.0;
        Ok(vec![
            model::float(py, "hub_mass", w.hub_mass()),
            model::float(py, "wheel_mass", w.wheel_mass()),
            model::float(py, "robot_mass", w.robot_mass()),
            model::float(py, "inner_radius", w.inner_radius()),
            model::float(py, "outer_radius", w.outer_radius()),
        ])
    }
}

frozen_class!(PyWheelAssembly {
    #[new]
    #[pyo3(signature = (*, hub_mass, wheel_mass, robot_mass, inner_radius, outer_radius))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::hub_mass)] hub_mass: f64,
        #[pyo3(from_py_with = crate::convert::named::wheel_mass)] wheel_mass: f64,
        #[pyo3(from_py_with = crate::convert::named::robot_mass)] robot_mass: f64,
        #[pyo3(from_py_with = crate::convert::named::inner_radius)] inner_radius: f64,
        #[pyo3(from_py_with = crate::convert::named::outer_radius)] outer_radius: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            WheelAssembly::new(hub_mass, wheel_mass, robot_mass, inner_radius, outer_radius)
                .map_err(CoreError)?,
        ))
    }
    /// The wheel of ``DcMotor.illustrative_soccer`` (**illustrative values**).
    #[staticmethod]
    fn illustrative_soccer() -> Self {
        Self(WheelAssembly::illustrative_soccer())
    }
    /// Hub mass, kg.
    #[getter]
    fn hub_mass(&self) -> f64 {
        self.0.hub_mass()
    }
    /// Wheel mass, kg.
    #[getter]
    fn wheel_mass(&self) -> f64 {
        self.0.wheel_mass()
    }
    /// Robot mass, kg.
    #[getter]
    fn robot_mass(&self) -> f64 {
        self.0.robot_mass()
    }
    /// Hub radius r_in, m.
    #[getter]
    fn inner_radius(&self) -> f64 {
        self.0.inner_radius()
    }
    /// Wheel radius r_out, m.
    #[getter]
    fn outer_radius(&self) -> f64 {
        self.0.outer_radius()
    }
    /// J_hub = M_hub r_in²/2, kg·m².
    #[getter]
    fn hub_inertia(&self) -> f64 {
        self.0.hub_inertia()
    }
    /// J_wheel = M_wheel (r_in² + r_out²)/2, kg·m².
    #[getter]
    fn wheel_inertia(&self) -> f64 {
        self.0.wheel_inertia()
    }
    /// J_robot = M_robot r_out²/2, kg·m².
    #[getter]
    fn robot_inertia(&self) -> f64 {
        self.0.robot_inertia()
    }
    /// J_L = J_hub + J_wheel + J_robot, kg·m².
    #[getter]
    fn load_inertia(&self) -> f64 {
        self.0.load_inertia()
    }
    /// J_hub + J_wheel, kg·m² (for the coupled chassis model, which accounts for the
    /// robot's mass through the chassis).
    #[getter]
    fn wheel_inertia_without_robot(&self) -> f64 {
        self.0.wheel_inertia_without_robot()
    }
});
