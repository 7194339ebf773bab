//! `SpeedMap`, `UavDrive`, `ConstrainedUnicycle`, `UavEmulator`, `OrbitGuidance` and
//! `GuidedUav` (notes §9).

use diffdrive_core::integrate::{Input, State};
use diffdrive_core::rollout::Controller;
use diffdrive_core::uav::{
    ConstrainedUnicycle, GuidedUav, HeadingCommand, OrbitDirection, OrbitGuidance, SpeedMap,
    UavDrive, UavEmulator,
};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{elementwise, flag_output, float_vec, try_elementwise, tuple, vector};
use crate::error::CoreError;
use crate::kinematics::PyWheelGeometry;
use crate::model::{self, Field, Fields, frozen_class};
use crate::motor::PyDcMotor;

/// The measured steady-state wheel speed ``omega = f(d)`` (rad/s) against duty cycle
/// d (percent), notes §9 A2, eq. (15): piecewise linear through the samples, strictly
/// increasing, with the exact inverse used by eq. (16)–(18).
///
/// Keyword arguments: ``duties`` (percent, within ±100) and ``speeds`` (rad/s), equal
/// lengths ≥ 2, both strictly increasing. ``SpeedMap.from_gains`` and
/// ``SpeedMap.from_motor_model`` build the model-based map of a motor with friction.
#[pyclass(frozen, eq, module = "diffdrive", name = "SpeedMap")]
#[derive(Debug, Clone, PartialEq)]
pub struct PySpeedMap(pub SpeedMap);

impl Fields for PySpeedMap {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            ("duties", PyTuple::new(py, self.0.duties())?.into_any()),
            ("speeds", PyTuple::new(py, self.0.speeds())?.into_any()),
        ])
    }
}

frozen_class!(PySpeedMap {
    #[new]
    #[pyo3(signature = (*, duties, speeds))]
    fn new(duties: &Bound<'_, PyAny>, speeds: &Bound<'_, PyAny>) -> PyResult<Self> {
        let d = float_vec(duties, "duties")?;
        let s = float_vec(speeds, "speeds")?;
        if d.len() != s.len() {
            return Err(PyValueError::new_err(format!(
                "`duties` has {} samples and `speeds` {}; they must pair up",
                d.len(),
                s.len()
            )));
        }
        let samples: Vec<(f64, f64)> = d.into_iter().zip(s).collect();
        Ok(Self(SpeedMap::new(&samples).map_err(CoreError)?))
    }
    /// The model-based map ``f(d) = k1 V_s (d/100) / (k2 |d|/100 + β/J)`` sampled at
    /// ``samples`` duties, from ``input_gain`` k1, ``decay_rate`` k2,
    /// ``friction_rate`` β/J (> 0: without friction f does not depend on d) and
    /// ``supply_voltage`` V_s.
    #[staticmethod]
    #[pyo3(signature = (*, input_gain, decay_rate, friction_rate, supply_voltage, samples = 201))]
    fn from_gains(
        #[pyo3(from_py_with = crate::convert::named::input_gain)] input_gain: f64,
        #[pyo3(from_py_with = crate::convert::named::decay_rate)] decay_rate: f64,
        #[pyo3(from_py_with = crate::convert::named::friction_rate)] friction_rate: f64,
        #[pyo3(from_py_with = crate::convert::named::supply_voltage)] supply_voltage: f64,
        #[pyo3(from_py_with = crate::convert::samples)] samples: usize,
    ) -> PyResult<Self> {
        Ok(Self(
            SpeedMap::from_gains(
                input_gain,
                decay_rate,
                friction_rate,
                supply_voltage,
                samples,
            )
            .map_err(CoreError)?,
        ))
    }
    /// ``from_gains`` with the constants of ``motor`` (which needs viscous friction).
    #[staticmethod]
    #[pyo3(signature = (motor, *, supply_voltage, samples = 201))]
    fn from_motor_model(
        motor: &Bound<'_, PyDcMotor>,
        #[pyo3(from_py_with = crate::convert::named::supply_voltage)] supply_voltage: f64,
        #[pyo3(from_py_with = crate::convert::samples)] samples: usize,
    ) -> PyResult<Self> {
        Ok(Self(
            SpeedMap::from_motor_model(&motor.get().0, supply_voltage, samples)
                .map_err(CoreError)?,
        ))
    }
    /// Sampled duty cycles, percent.
    #[getter]
    fn duties<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.0.duties())
    }
    /// Sampled speeds, rad/s.
    #[getter]
    fn speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.0.speeds())
    }
    /// ``(f(d_first), f(d_last))``, rad/s.
    #[getter]
    fn speed_range(&self) -> (f64, f64) {
        self.0.speed_range()
    }
    /// ``f(duty)`` (rad/s), clamped to the sampled duties.
    fn speed<'py>(&self, py: Python<'py>, duty: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let map = &self.0;
        elementwise(py, [(duty, "duty")], |[d]| [map.speed(d)])
    }
    /// ``f⁻¹(speed)`` as ``(duty, saturated)``: a speed outside the map's range is
    /// clamped to its nearest end and flagged.
    fn duty<'py>(&self, py: Python<'py>, speed: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let map = &self.0;
        let out = elementwise(py, [(speed, "speed")], |[w]| {
            let r = map.duty(w);
            [r.duty, if r.saturated { 1.0 } else { 0.0 }]
        })?;
        flag_output(out, 1)
    }
    /// ``f⁻¹(speed)`` (percent), raising ``SaturationError`` outside the range.
    fn duty_strict<'py>(
        &self,
        py: Python<'py>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let map = &self.0;
        try_elementwise(py, [(speed, "speed")], |[w]| Ok([map.duty_strict(w)?]))
    }
});

/// A robot driven through its speed map (notes §9, A1–A3): both wheels at ``f(d)``,
/// body velocity by eq. (13)–(14). Keyword arguments: ``speed_map`` (``SpeedMap``),
/// ``geometry`` (``WheelGeometry``).
///
/// Raises ``ParameterError`` naming ``geometry.wheel_radius``, ``geometry.half_track``
/// or ``speed_map.speed`` when the body speed or turn rate they give overflows.
#[pyclass(frozen, eq, module = "diffdrive", name = "UavDrive")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyUavDrive(pub UavDrive);

impl Fields for PyUavDrive {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::object(py, "speed_map", PySpeedMap(self.0.speed_map().clone()))?,
            model::object(py, "geometry", PyWheelGeometry(*self.0.geometry()))?,
        ])
    }
}

frozen_class!(PyUavDrive {
    #[new]
    #[pyo3(signature = (*, speed_map, geometry))]
    fn new(
        speed_map: &Bound<'_, PySpeedMap>,
        geometry: &Bound<'_, PyWheelGeometry>,
    ) -> PyResult<Self> {
        Ok(Self(
            UavDrive::try_new(speed_map.get().0.clone(), geometry.get().0).map_err(CoreError)?,
        ))
    }
    /// The speed map.
    #[getter]
    fn speed_map(&self) -> PySpeedMap {
        PySpeedMap(self.0.speed_map().clone())
    }
    /// The wheel geometry.
    #[getter]
    fn geometry(&self) -> PyWheelGeometry {
        PyWheelGeometry(*self.0.geometry())
    }
    /// ``v_max = r f(100)`` (eq. (19)), m/s.
    #[getter]
    fn max_speed(&self) -> f64 {
        self.0.max_speed()
    }
    /// ``omega_max = (1 - alpha) v_max / b`` (eq. (20)), rad/s, at ``speed_fraction``
    /// alpha.
    fn max_turn_rate<'py>(
        &self,
        py: Python<'py>,
        speed_fraction: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let drive = &self.0;
        elementwise(py, [(speed_fraction, "speed_fraction")], |[a]| {
            [drive.max_turn_rate(a)]
        })
    }
    /// Duty cycles ``(d_r, d_l, saturated)`` (percent) for ``linear_speed`` (m/s) and
    /// ``angular_speed`` (rad/s), eq. (17)–(18).
    fn duty_cycles<'py>(
        &self,
        py: Python<'py>,
        linear_speed: &Bound<'py, PyAny>,
        angular_speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let drive = &self.0;
        let out = elementwise(
            py,
            [
                (linear_speed, "linear_speed"),
                (angular_speed, "angular_speed"),
            ],
            |[v, w]| {
                let d = drive.duty_cycles(v, w);
                [d.right, d.left, if d.saturated { 1.0 } else { 0.0 }]
            },
        )?;
        flag_output(out, 2)
    }
    /// Body velocity ``(v, omega)`` (m/s, rad/s) at duty cycles ``right_duty``,
    /// ``left_duty`` (percent).
    fn body_velocity<'py>(
        &self,
        py: Python<'py>,
        right_duty: &Bound<'py, PyAny>,
        left_duty: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let drive = &self.0;
        elementwise(
            py,
            [(right_duty, "right_duty"), (left_duty, "left_duty")],
            |[r, l]| drive.body_velocity(r, l).into(),
        )
    }
});

/// Constant-altitude UAV kinematics (notes §9): the unicycle with ``min_speed ≤ v ≤
/// max_speed`` (m/s) and ``|omega| ≤ max_turn_rate`` (rad/s), inputs clipped.
/// State ``(x, y, psi)``, input ``(v, omega)``.
#[pyclass(frozen, eq, module = "diffdrive", name = "ConstrainedUnicycle")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyConstrainedUnicycle(pub ConstrainedUnicycle);

impl Fields for PyConstrainedUnicycle {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "min_speed", self.0.min_speed()),
            model::float(py, "max_speed", self.0.max_speed()),
            model::float(py, "max_turn_rate", self.0.max_turn_rate()),
        ])
    }
}

frozen_class!(PyConstrainedUnicycle, dynamics(3, 2, step_with_exact) {
    #[new]
    #[pyo3(signature = (*, min_speed, max_speed, max_turn_rate))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::min_speed)] min_speed: f64,
        #[pyo3(from_py_with = crate::convert::named::max_speed)] max_speed: f64,
        #[pyo3(from_py_with = crate::convert::named::max_turn_rate)] max_turn_rate: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            ConstrainedUnicycle::new(min_speed, max_speed, max_turn_rate).map_err(CoreError)?,
        ))
    }
    /// Minimum speed, m/s.
    #[getter]
    fn min_speed(&self) -> f64 {
        self.0.min_speed()
    }
    /// Maximum speed, m/s.
    #[getter]
    fn max_speed(&self) -> f64 {
        self.0.max_speed()
    }
    /// Maximum turn rate, rad/s.
    #[getter]
    fn max_turn_rate(&self) -> f64 {
        self.0.max_turn_rate()
    }
    /// ``input`` ``(v, omega)`` clipped to the limits.
    fn clip<'py>(
        &self,
        py: Python<'py>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let u = self.0.clip(&Input::<2>::from(vector::<2>(input, "input")?));
        tuple(py, [u[0], u[1]])
    }
});

/// The UAV emulator of notes §9: speed fraction alpha (``v = alpha v_max``), heading
/// rate as the input, clipped to ``±omega_max(alpha)`` (eq. (20)), wheels driven by
/// eq. (17)–(18). State ``(x, y, psi)`` (m, m, rad), input the requested heading rate
/// (rad/s). Keyword arguments: ``drive`` (``UavDrive``), ``speed_fraction`` alpha in
/// (0, 1].
#[pyclass(frozen, eq, module = "diffdrive", name = "UavEmulator")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyUavEmulator(pub UavEmulator);

impl Fields for PyUavEmulator {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::object(py, "drive", PyUavDrive(self.0.drive().clone()))?,
            model::float(py, "speed_fraction", self.0.speed_fraction()),
        ])
    }
}

frozen_class!(PyUavEmulator, dynamics(3, 1, step) {
    #[new]
    #[pyo3(signature = (*, drive, speed_fraction))]
    fn new(
        drive: &Bound<'_, PyUavDrive>,
        #[pyo3(from_py_with = crate::convert::named::speed_fraction)] speed_fraction: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            UavEmulator::new(drive.get().0.clone(), speed_fraction).map_err(CoreError)?,
        ))
    }
    /// The drive.
    #[getter]
    fn drive(&self) -> PyUavDrive {
        PyUavDrive(self.0.drive().clone())
    }
    /// Speed fraction alpha = v / v_max (dimensionless, in (0, 1]).
    #[getter]
    fn speed_fraction(&self) -> f64 {
        self.0.speed_fraction()
    }
    /// Flight speed ``alpha v_max``, m/s.
    #[getter]
    fn speed(&self) -> f64 {
        self.0.speed()
    }
    /// ``omega_max(alpha)``, rad/s.
    #[getter]
    fn max_turn_rate(&self) -> f64 {
        self.0.max_turn_rate()
    }
    /// The equivalent ``ConstrainedUnicycle`` limits.
    #[getter]
    fn limits(&self) -> PyConstrainedUnicycle {
        PyConstrainedUnicycle(self.0.limits())
    }
    /// What the emulator does with a ``turn_rate`` request (rad/s): a dict with
    /// ``right_duty``, ``left_duty`` (percent), ``saturated``,
    /// ``commanded_turn_rate`` (rad/s), ``turn_rate_clipped``, ``linear_speed`` (m/s)
    /// and ``angular_speed`` (rad/s).
    fn command<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::named::turn_rate)] turn_rate: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = self.0.command(turn_rate);
        let d = PyDict::new(py);
        d.set_item("right_duty", c.duties.right)?;
        d.set_item("left_duty", c.duties.left)?;
        d.set_item("saturated", c.duties.saturated)?;
        d.set_item("commanded_turn_rate", c.commanded_turn_rate)?;
        d.set_item("turn_rate_clipped", c.turn_rate_clipped)?;
        d.set_item("linear_speed", c.linear_speed)?;
        d.set_item("angular_speed", c.angular_speed)?;
        Ok(d)
    }
});

fn direction_of(name: &str) -> PyResult<OrbitDirection> {
    match name {
        "counterclockwise" => Ok(OrbitDirection::CounterClockwise),
        "clockwise" => Ok(OrbitDirection::Clockwise),
        other => Err(PyValueError::new_err(format!(
            "`direction` = '{other}'; expected 'counterclockwise' or 'clockwise'"
        ))),
    }
}

fn direction_name(d: OrbitDirection) -> &'static str {
    match d {
        OrbitDirection::CounterClockwise => "counterclockwise",
        OrbitDirection::Clockwise => "clockwise",
    }
}

/// A guidance law that flies an orbit (notes §9 emulation): heading-rate requests
/// that turn the course onto a circle of ``radius`` (m) about ``center`` (m),
/// travelled in ``direction`` (``"counterclockwise"`` or ``"clockwise"``) at
/// ``speed`` (m/s), with ``convergence_gain`` k_o (> 0) and ``heading_gain`` k_psi
/// (1/s, > 0).
#[pyclass(frozen, eq, module = "diffdrive", name = "OrbitGuidance")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyOrbitGuidance(pub OrbitGuidance);

impl Fields for PyOrbitGuidance {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let law = &self.0;
        Ok(vec![
            ("center", tuple(py, law.center())?.into_any()),
            model::float(py, "radius", law.radius()),
            (
                "direction",
                pyo3::types::PyString::new(py, direction_name(law.direction())).into_any(),
            ),
            model::float(py, "speed", law.speed()),
            model::float(py, "convergence_gain", law.convergence_gain()),
            model::float(py, "heading_gain", law.heading_gain()),
        ])
    }
}

frozen_class!(PyOrbitGuidance {
    #[new]
    #[pyo3(signature = (
        *,
        center,
        radius,
        speed,
        convergence_gain,
        heading_gain,
        direction = "counterclockwise",
    ))]
    fn new(
        center: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::radius)] radius: f64,
        #[pyo3(from_py_with = crate::convert::named::speed)] speed: f64,
        #[pyo3(from_py_with = crate::convert::named::convergence_gain)] convergence_gain: f64,
        #[pyo3(from_py_with = crate::convert::named::heading_gain)] heading_gain: f64,
        direction: &str,
    ) -> PyResult<Self> {
        let law = OrbitGuidance::new(
            vector::<2>(center, "center")?,
            radius,
            direction_of(direction)?,
            speed,
            convergence_gain,
            heading_gain,
        )
        .map_err(CoreError)?;
        Ok(Self(law))
    }
    /// Centre, m.
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        tuple(py, self.0.center())
    }
    /// Radius, m.
    #[getter]
    fn radius(&self) -> f64 {
        self.0.radius()
    }
    /// ``"counterclockwise"`` or ``"clockwise"``.
    #[getter]
    fn direction(&self) -> &'static str {
        direction_name(self.0.direction())
    }
    /// Flight speed assumed by the feedforward, m/s.
    #[getter]
    fn speed(&self) -> f64 {
        self.0.speed()
    }
    /// Convergence gain k_o (dimensionless): how sharply the course turns toward the
    /// circle.
    #[getter]
    fn convergence_gain(&self) -> f64 {
        self.0.convergence_gain()
    }
    /// Heading gain k_psi, 1/s.
    #[getter]
    fn heading_gain(&self) -> f64 {
        self.0.heading_gain()
    }
    /// Distance of ``state``'s position from the orbit ``|p - c| - R`` (m).
    fn distance_error(&self, state: &Bound<'_, PyAny>) -> PyResult<f64> {
        Ok(self
            .0
            .distance_error(&State::<3>::from(vector::<3>(state, "state")?)))
    }
    /// The requested heading rate (rad/s) for robot ``robot`` at time ``t`` (s) in
    /// ``state`` ``(x, y, psi)``.
    fn heading_rate(
        &self,
        #[pyo3(from_py_with = crate::convert::robot)] robot: usize,
        #[pyo3(from_py_with = crate::convert::named::t)] t: f64,
        state: &Bound<'_, PyAny>,
    ) -> PyResult<f64> {
        Ok(self
            .0
            .heading_rate(robot, t, &State::<3>::from(vector::<3>(state, "state")?)))
    }
});

/// A ``UavEmulator`` steered by an ``OrbitGuidance``: the controller that
/// ``rollout_closed_loop`` runs for the ``Unicycle``, returning the ``(v, omega)``
/// (m/s, rad/s) the emulated duty cycles produce for the clipped heading-rate
/// request. Keyword arguments: ``emulator``, ``law``.
#[pyclass(frozen, eq, module = "diffdrive", name = "GuidedUav")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyGuidedUav {
    /// The controller the rollout runs.
    pub controller: GuidedUav<OrbitGuidance>,
}

impl Fields for PyGuidedUav {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::object(
                py,
                "emulator",
                PyUavEmulator(self.controller.emulator().clone()),
            )?,
            model::object(py, "law", PyOrbitGuidance(*self.controller.law()))?,
        ])
    }
}

frozen_class!(PyGuidedUav {
    #[new]
    #[pyo3(signature = (*, emulator, law))]
    fn new(emulator: &Bound<'_, PyUavEmulator>, law: &Bound<'_, PyOrbitGuidance>) -> Self {
        Self {
            controller: emulator.get().0.clone().with_command(law.get().0),
        }
    }
    /// The emulator.
    #[getter]
    fn emulator(&self) -> PyUavEmulator {
        PyUavEmulator(self.controller.emulator().clone())
    }
    /// The guidance law.
    #[getter]
    fn law(&self) -> PyOrbitGuidance {
        PyOrbitGuidance(*self.controller.law())
    }
    /// The unicycle input ``(v, omega)`` (m/s, rad/s) for robot ``robot`` at time
    /// ``t`` (s) in ``state``.
    fn control<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::robot)] robot: usize,
        #[pyo3(from_py_with = crate::convert::named::t)] t: f64,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let u = self
            .controller
            .control(robot, t, &State::<3>::from(vector::<3>(state, "state")?));
        tuple(py, [u[0], u[1]])
    }
});
