//! `PwmDriver`, `PwmMotor` and `SwitchedPwm` (notes §3).

use diffdrive_core::pwm::{DutyCommand, PwmDriver, PwmMotor, SaturationReport, SwitchedPwm};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyTuple};

use crate::convert::{
    bool_zeros, broadcast_columns, float_vec, guarded, matrix, python_scalar, run_batch,
    try_elementwise, zeros,
};
use crate::error::CoreError;
use crate::model::{self, Field, Fields, frozen_class};
use crate::motor::PyDcMotor;

/// A `DutyCommand` as the Python pair `(duty, saturated)`.
pub fn duty_command<'py>(py: Python<'py>, c: DutyCommand) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(
        py,
        [
            pyo3::types::PyFloat::new(py, c.duty).into_any(),
            PyBool::new(py, c.saturated).to_owned().into_any(),
        ],
    )
}

/// `g(e, ω)` over broadcast `voltage` and `speed` by the core's batch conversion:
/// the duties (percent) and saturation flags, as Python scalars for a 0-d result or
/// arrays of the broadcast shape, and the core's count of saturated requests.
fn duty_batch<'py>(
    py: Python<'py>,
    driver: PwmDriver,
    voltage: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, SaturationReport)> {
    let columns = broadcast_columns([(voltage, "voltage"), (speed, "speed")])?;
    let duties = zeros(py, &columns.shape)?;
    let flags = bool_zeros(py, &columns.shape)?;
    let report = {
        let mut duty_writer = duties.readwrite();
        let mut flag_writer = flags.readwrite();
        let duty_slice = duty_writer
            .as_slice_mut()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let flag_slice = flag_writer
            .as_slice_mut()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let [voltages, speeds] = &columns.values;
        run_batch(py, columns.len(), || {
            driver.duty_cycles_with_flags(voltages, speeds, duty_slice, flag_slice)
        })?
        .map_err(CoreError)?
    };
    if columns.shape.is_empty() {
        let duty = duties.readonly().as_array().iter().next().copied();
        let flag = flags.readonly().as_array().iter().next().copied();
        return Ok((
            duty.unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
            PyBool::new(py, flag.unwrap_or(false)).to_owned().into_any(),
            report,
        ));
    }
    Ok((duties.into_any(), flags.into_any(), report))
}

/// `("SaturationReport", (saturated, first_saturated))`: what pickling passes back.
type ReportState = (&'static str, (usize, Option<usize>));

/// How many requests of a ``PwmDriver.duty_cycles`` batch were out of reach of the
/// supply and saturated: ``saturated`` (the count) and ``first_saturated`` (the
/// flat, row-major index of the first into the broadcast shape, or ``None``;
/// ``numpy.unravel_index`` turns it into a position). A result object, built only
/// by ``duty_cycles``; it is falsy when nothing saturated.
#[pyclass(frozen, eq, hash, module = "diffdrive", name = "SaturationReport")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PySaturationReport(pub SaturationReport);

#[pymethods]
impl PySaturationReport {
    /// Number of saturated requests.
    #[getter]
    fn saturated(&self) -> usize {
        self.0.saturated
    }
    /// Row-major index of the first saturated request, or ``None``.
    #[getter]
    fn first_saturated(&self) -> Option<usize> {
        self.0.first_saturated
    }
    fn __bool__(&self) -> bool {
        self.0.saturated > 0
    }
    /// Pickling (and `copy`): rebuilt from its two fields.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, ReportState)> {
        let restore = py
            .import(pyo3::intern!(py, "diffdrive._diffdrive"))?
            .getattr(pyo3::intern!(py, "_restore_result"))?;
        Ok((
            restore,
            (
                "SaturationReport",
                (self.0.saturated, self.0.first_saturated),
            ),
        ))
    }
    fn __repr__(&self) -> String {
        let first = self
            .0
            .first_saturated
            .map_or_else(|| "None".to_owned(), |k| k.to_string());
        format!(
            "SaturationReport(saturated={}, first_saturated={first})",
            self.0.saturated
        )
    }
}

/// The averaging relation of a PWM driver (notes §3): an H-bridge acting as a
/// current source; when off no current flows and the terminal voltage is the
/// back-EMF. Average terminal voltage over a command period::
///
///     e = f(d, omega) = V_s d/100 + e_emf (1 - |d|/100),   e_emf = K_s k_g omega
///
/// Keyword arguments: ``supply_voltage`` V_s (V, > 0) and ``back_emf_per_speed``
/// K_s k_g (V·s/rad, > 0); ``PwmDriver.for_motor`` takes the latter from a motor.
/// Duty cycles d are in percent, -100 ≤ d ≤ 100. Methods broadcast like ufuncs.
#[pyclass(frozen, eq, module = "diffdrive", name = "PwmDriver")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyPwmDriver(pub PwmDriver);

impl Fields for PyPwmDriver {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "supply_voltage", self.0.supply_voltage()),
            model::float(py, "back_emf_per_speed", self.0.back_emf_per_speed()),
        ])
    }
}

frozen_class!(PyPwmDriver {
    #[new]
    #[pyo3(signature = (*, supply_voltage, back_emf_per_speed))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::supply_voltage)] supply_voltage: f64,
        #[pyo3(from_py_with = crate::convert::named::back_emf_per_speed)] back_emf_per_speed: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            PwmDriver::new(supply_voltage, back_emf_per_speed).map_err(CoreError)?,
        ))
    }
    /// A driver for ``motor`` (its K_s k_g) on ``supply_voltage`` (V, > 0).
    #[staticmethod]
    #[pyo3(signature = (motor, *, supply_voltage))]
    fn for_motor(
        motor: &Bound<'_, PyDcMotor>,
        #[pyo3(from_py_with = crate::convert::named::supply_voltage)] supply_voltage: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            PwmDriver::for_motor(&motor.get().0, supply_voltage).map_err(CoreError)?,
        ))
    }
    /// Supply voltage V_s, V.
    #[getter]
    fn supply_voltage(&self) -> f64 {
        self.0.supply_voltage()
    }
    /// Back-EMF constant K_s k_g, V per rad/s of output-shaft speed.
    #[getter]
    fn back_emf_per_speed(&self) -> f64 {
        self.0.back_emf_per_speed()
    }
    /// Average terminal voltage ``f(d, omega)`` (V) at ``duty`` (percent, within
    /// ±100; ``ParameterError`` outside) and output-shaft ``speed`` (rad/s).
    fn average_voltage<'py>(
        &self,
        py: Python<'py>,
        duty: &Bound<'py, PyAny>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let d = self.0;
        try_elementwise(py, [(duty, "duty"), (speed, "speed")], move |[duty, w]| {
            Ok([d.average_voltage(duty, w)?])
        })
    }
    /// The interval ``(low, high)`` (V) of average voltages reachable at ``speed``
    /// (rad/s).
    fn achievable_voltage_range<'py>(
        &self,
        py: Python<'py>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let d = self.0;
        try_elementwise(py, [(speed, "speed")], move |[w]| {
            let (lo, hi) = d.achievable_voltage_range(w)?;
            Ok([lo, hi])
        })
    }
    /// The corrected inverse ``d = g(e, omega) = s |d|`` with ``s = sign(e - e_emf)``
    /// (notes §3 erratum: the notes drop ``s``): returns ``(duty, saturated)``
    /// for ``voltage`` (V) at ``speed`` (rad/s). A voltage out of reach saturates
    /// (to ±100 while the back-EMF is below the supply) with ``saturated`` True (a
    /// bool array for array inputs); ``duty_cycles`` also counts them.
    fn duty_cycle<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if let (Some(e), Some(w)) = (python_scalar(voltage), python_scalar(speed)) {
            let command = guarded(|| self.0.duty_cycle(e, w))?.map_err(CoreError)?;
            return Ok(duty_command(py, command)?.into_any());
        }
        let (duty, saturated, _) = duty_batch(py, self.0, voltage, speed)?;
        Ok(PyTuple::new(py, [duty, saturated])?.into_any())
    }
    /// ``duty_cycle`` with the saturations counted: ``(duty, saturated, report)``,
    /// where ``report`` is a ``SaturationReport`` giving how many requests were out
    /// of reach and the row-major index of the first.
    fn duty_cycles<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (duty, saturated, report) = duty_batch(py, self.0, voltage, speed)?;
        let report = Bound::new(py, PySaturationReport(report))?.into_any();
        PyTuple::new(py, [duty, saturated, report])
    }
    /// As ``duty_cycle`` but raises ``SaturationError`` instead of saturating;
    /// returns the duty cycle (percent).
    fn duty_cycle_strict<'py>(
        &self,
        py: Python<'py>,
        voltage: &Bound<'py, PyAny>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let d = self.0;
        try_elementwise(
            py,
            [(voltage, "voltage"), (speed, "speed")],
            move |[e, w]| Ok([d.duty_cycle_strict(e, w)?]),
        )
    }
});

/// A DC motor behind an averaged PWM driver (notes §3): state omega (rad/s), input
/// the duty cycle d (percent, clamped to ±100)::
///
///     domega/dt = -k2 omega + k1 f(d, omega) - (β/J) omega
///
/// Keyword arguments: ``motor`` (``DcMotor``) and ``supply_voltage`` V_s (V, > 0).
#[pyclass(frozen, eq, module = "diffdrive", name = "PwmMotor")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyPwmMotor(pub PwmMotor);

impl Fields for PyPwmMotor {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::object(py, "motor", PyDcMotor(*self.0.motor()))?,
            model::float(py, "supply_voltage", self.0.driver().supply_voltage()),
        ])
    }
}

frozen_class!(PyPwmMotor, dynamics(1, 1, step_with_exact) {
    #[new]
    #[pyo3(signature = (*, motor, supply_voltage))]
    fn new(
        motor: &Bound<'_, PyDcMotor>,
        #[pyo3(from_py_with = crate::convert::named::supply_voltage)] supply_voltage: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            PwmMotor::new(motor.get().0, supply_voltage).map_err(CoreError)?,
        ))
    }
    /// The motor.
    #[getter]
    fn motor(&self) -> PyDcMotor {
        PyDcMotor(*self.0.motor())
    }
    /// The driver (V_s and the motor's K_s k_g).
    #[getter]
    fn driver(&self) -> PyPwmDriver {
        PyPwmDriver(*self.0.driver())
    }
    /// Steady output speed (rad/s) at constant ``duty`` (percent).
    fn steady_speed<'py>(
        &self,
        py: Python<'py>,
        duty: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.0;
        try_elementwise(py, [(duty, "duty")], move |[d]| Ok([m.steady_speed(d)?]))
    }
});

/// The switched PWM waveform (notes Fig. 4, 6, 7): inside each command period
/// ``command_period`` T_1 (s) the driver switches at ``switching_period`` T_2 (s,
/// dividing T_1); in each T_2 it is on (±V_s) for the fraction |d|/100 and off (zero
/// current) for the rest. Its response converges to the averaged one as T_2 → 0.
#[pyclass(frozen, eq, module = "diffdrive", name = "SwitchedPwm")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PySwitchedPwm(pub SwitchedPwm);

impl Fields for PySwitchedPwm {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "command_period", self.0.command_period()),
            model::float(py, "switching_period", self.0.switching_period()),
        ])
    }
}

frozen_class!(PySwitchedPwm {
    #[new]
    #[pyo3(signature = (*, command_period, switching_period))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::command_period)] command_period: f64,
        #[pyo3(from_py_with = crate::convert::named::switching_period)] switching_period: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            SwitchedPwm::new(command_period, switching_period).map_err(CoreError)?,
        ))
    }
    /// Command period T_1, s.
    #[getter]
    fn command_period(&self) -> f64 {
        self.0.command_period()
    }
    /// Switching period T_2, s.
    #[getter]
    fn switching_period(&self) -> f64 {
        self.0.switching_period()
    }
    /// Switching periods per command period, T_1/T_2.
    #[getter]
    fn pulses_per_command(&self) -> usize {
        self.0.pulses_per_command()
    }
    /// Speeds (rad/s) at the command boundaries, shape (K + 1,), of ``drive``
    /// (``PwmMotor``) from ``initial_speed`` under ``duties[k]`` (percent) over period
    /// k, simulating the switched waveform exactly.
    fn switched_response<'py>(
        &self,
        py: Python<'py>,
        drive: &Bound<'py, PyPwmMotor>,
        #[pyo3(from_py_with = crate::convert::named::initial_speed)] initial_speed: f64,
        duties: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let duties = float_vec(duties, "duties")?;
        let (pwm, motor) = (self.0, drive.get().0);
        let out = py
            .detach(|| guarded(|| pwm.switched_response(&motor, initial_speed, &duties)))?
            .map_err(CoreError)?;
        Ok(PyArray1::from_vec(py, out))
    }
    /// Every switching edge ``(t, omega)`` (s, rad/s) of the switched response, shape
    /// (M, 2): the waveform in full, for plotting against the averaged response.
    fn switched_edges<'py>(
        &self,
        py: Python<'py>,
        drive: &Bound<'py, PyPwmMotor>,
        #[pyo3(from_py_with = crate::convert::named::initial_speed)] initial_speed: f64,
        duties: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let duties = float_vec(duties, "duties")?;
        let (pwm, motor) = (self.0, drive.get().0);
        let edges = py
            .detach(|| guarded(|| pwm.switched_edges(&motor, initial_speed, &duties)))?
            .map_err(CoreError)?;
        let flat: Vec<f64> = edges.iter().flat_map(|&(t, w)| [t, w]).collect();
        Ok(matrix(py, edges.len(), 2, &flat)?.into_any())
    }
    /// The averaged model's speeds (rad/s) at the command boundaries, shape (K + 1,),
    /// for the same arguments as ``switched_response``.
    fn averaged_response<'py>(
        &self,
        py: Python<'py>,
        drive: &Bound<'py, PyPwmMotor>,
        #[pyo3(from_py_with = crate::convert::named::initial_speed)] initial_speed: f64,
        duties: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let duties = float_vec(duties, "duties")?;
        let out = self
            .0
            .averaged_response(&drive.get().0, initial_speed, &duties)
            .map_err(CoreError)?;
        Ok(PyArray1::from_vec(py, out))
    }
});
