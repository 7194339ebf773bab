//! `InductiveMotor` (the second-order motor) and the battery under load:
//! `OcvCurve`, `LoadedBattery`, `BatteryPwmDrive` and their result objects.

use diffdrive_core::battery_load::{
    BatteryDrain, BatteryPwmDrive, BrownOut, LifeComparison, LoadedBattery, OcvCurve, PwmLoad,
    Supply,
};
use diffdrive_core::inductive_motor::{InductiveMotor, PwmRipple};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::battery::PyBattery;
use crate::convert::{
    elementwise, float_array, float_vec, guarded, matrix, real_named, shape_str, vector,
};
use crate::dynamics::{PyChassis, PyCoupledDrive};
use crate::error::CoreError;
use crate::model::{self, Field, Fields, frozen_class};
use crate::motor::PyDcMotor;

/// What `__reduce__` returns: the restoring function and its arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (&'static str, Bound<'py, PyTuple>));

/// Register the classes of this module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyInductiveMotor>()?;
    m.add_class::<PyPwmRipple>()?;
    m.add_class::<PyOcvCurve>()?;
    m.add_class::<PyLoadedBattery>()?;
    m.add_class::<PySupply>()?;
    m.add_class::<PyBatteryDrain>()?;
    m.add_class::<PyLifeComparison>()?;
    m.add_class::<PyBatteryPwmDrive>()?;
    m.add_function(wrap_pyfunction!(_restore_power_result, m)?)?;
    Ok(())
}

/// `(restore, (class name, state))` for `__reduce__`: what `pickle` and `copy` call
/// to rebuild a result object of this module.
fn reduce<'py>(
    py: Python<'py>,
    name: &'static str,
    state: Bound<'py, PyTuple>,
) -> PyResult<Reduced<'py>> {
    let restore = py
        .import(pyo3::intern!(py, "diffdrive._diffdrive"))?
        .getattr(pyo3::intern!(py, "_restore_power_result"))?;
    Ok((restore, (name, state)))
}

type SupplyState = (f64, f64, f64);

fn supply_state(s: &Supply) -> SupplyState {
    (s.open_circuit_voltage, s.supply_voltage, s.current)
}

fn supply_from((open_circuit_voltage, supply_voltage, current): SupplyState) -> Supply {
    Supply {
        open_circuit_voltage,
        supply_voltage,
        current,
    }
}

type DrainState = (
    Vec<f64>,
    f64,
    Vec<f64>,
    Vec<SupplyState>,
    Vec<SupplyState>,
    f64,
    f64,
    f64,
    Option<(usize, f64, f64)>,
);

/// Rebuild a result object of the inductive-motor and battery classes from
/// `__reduce__`'s `(class, state)`: what `pickle`, `copy.copy` and `copy.deepcopy`
/// call. Not meant to be called directly.
#[pyfunction]
fn _restore_power_result(
    py: Python<'_>,
    name: &str,
    state: &Bound<'_, PyTuple>,
) -> PyResult<Py<PyAny>> {
    let object = match name {
        "PwmRipple" => {
            let (end_of_on, end_of_off, peak_to_peak, mean, small_period_estimate) =
                state.extract()?;
            Bound::new(
                py,
                PyPwmRipple(PwmRipple {
                    end_of_on,
                    end_of_off,
                    peak_to_peak,
                    mean,
                    small_period_estimate,
                }),
            )?
            .into_any()
        }
        "Supply" => Bound::new(py, PySupply(supply_from(state.extract()?)))?.into_any(),
        "LifeComparison" => {
            let (constant_power, stiff_supply, charge) = state.extract()?;
            Bound::new(
                py,
                PyLifeComparison(LifeComparison {
                    constant_power,
                    stiff_supply,
                    charge,
                }),
            )?
            .into_any()
        }
        "BatteryDrain" => {
            let (times, capacity, soc, start, end, charge, energy, stiff, brown_out): DrainState =
                state.extract()?;
            Bound::new(
                py,
                PyBatteryDrain(BatteryDrain {
                    times,
                    capacity_amp_hours: capacity,
                    soc,
                    start: start.into_iter().map(supply_from).collect(),
                    end: end.into_iter().map(supply_from).collect(),
                    charge_amp_hours: charge,
                    energy,
                    stiff_supply_energy: stiff,
                    brown_out: brown_out.map(|(index, time, supply_voltage)| BrownOut {
                        index,
                        time,
                        supply_voltage,
                    }),
                }),
            )?
            .into_any()
        }
        _ => {
            return Err(PyValueError::new_err(format!(
                "`name`: {name:?} is not a diffdrive power result class"
            )));
        }
    };
    Ok(object.unbind())
}

/// A real argument named `name` (its errors name it).
fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    real_named(obj, name)
}

fn inductance(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "inductance")
}

fn cells(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "cells")
}

fn internal_resistance(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "internal_resistance")
}

fn power_watts(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "power_watts")
}

fn cutoff_voltage(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "cutoff_voltage")
}

fn initial_soc(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "initial_soc")
}

fn brown_out_voltage(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "brown_out_voltage")
}

fn time(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "time")
}

fn soc(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "soc")
}

fn duty(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real(obj, "duty")
}

/// A `(rows, COLS)` float64 array as rows, else `ValueError` naming it.
fn rows<const COLS: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; COLS]>> {
    let array = float_array(obj, name, true)?;
    let readonly = array.readonly();
    let shape = readonly.shape().to_vec();
    if shape.len() != 2 || shape[1] != COLS {
        return Err(PyValueError::new_err(format!(
            "`{name}` has shape {}, expected (n, {COLS})",
            shape_str(&shape)
        )));
    }
    let flat = readonly
        .as_slice()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(flat
        .chunks_exact(COLS)
        .map(|chunk| {
            let mut row = [0.0; COLS];
            row.copy_from_slice(chunk);
            row
        })
        .collect())
}

fn floats<'py>(py: Python<'py>, values: &[f64]) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, values)
}

// ---------------------------------------------------------------------------------
// The inductive motor
// ---------------------------------------------------------------------------------

/// A DC motor with gear head and armature inductance L: the second-order model the
/// notes drop in §2. State ``(i, omega)``: the armature current (A) and the
/// output-shaft speed (rad/s); input e, the terminal voltage (V)::
///
///     L di/dt = e - R i - K_e omega,   J domega/dt = K_t i - β omega
///
/// with K_e = K_s k_g (V·s/rad) and K_t = k_g K_i (N·m/A) at the output shaft and
/// J, β of ``motor``. Keyword arguments: ``motor`` (``DcMotor``: R, K_i, K_s, k_g,
/// inertias, friction) and ``inductance`` L (H, > 0; L = 0 is ``motor`` itself).
/// The electrical pole makes it stiff: RK4 needs dt below about 2.785 L/R.
#[pyclass(frozen, eq, module = "diffdrive", name = "InductiveMotor")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyInductiveMotor(pub InductiveMotor);

impl Fields for PyInductiveMotor {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::object(py, "motor", PyDcMotor(*self.0.first_order()))?,
            model::float(py, "inductance", self.0.inductance()),
        ])
    }
}

frozen_class!(PyInductiveMotor, dynamics(2, 1, step_with_exact) {
    #[new]
    #[pyo3(signature = (*, motor, inductance))]
    fn new(
        motor: &Bound<'_, PyDcMotor>,
        #[pyo3(from_py_with = inductance)] inductance: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            InductiveMotor::from_motor(motor.get().0, inductance).map_err(CoreError)?,
        ))
    }
    /// The first-order motor (L = 0, notes eq. (8)) with the same constants.
    fn first_order(&self) -> PyDcMotor {
        PyDcMotor(*self.0.first_order())
    }
    /// Armature inductance L, H.
    #[getter]
    fn inductance(&self) -> f64 {
        self.0.inductance()
    }
    /// Electrical time constant tau_e = L/R, s.
    #[getter]
    fn electrical_time_constant(&self) -> f64 {
        self.0.electrical_time_constant()
    }
    /// Mechanical time constant tau_m = 1/(k2 + β/J), s (the first-order model's).
    #[getter]
    fn mechanical_time_constant(&self) -> f64 {
        self.0.mechanical_time_constant()
    }
    /// tau_e / tau_m (dimensionless): the first-order model's step response is off by
    /// about this fraction of the final speed; the poles are real below 1/4 (no
    /// friction).
    #[getter]
    fn time_constant_ratio(&self) -> f64 {
        self.0.time_constant_ratio()
    }
    /// The two poles (1/s) as complex numbers, fastest first.
    #[getter]
    fn poles(&self, py: Python<'_>) -> PyResult<Py<PyTuple>> {
        let [a, b] = self.0.poles();
        let complex = |(re, im): (f64, f64)| pyo3::types::PyComplex::from_doubles(py, re, im);
        Ok(PyTuple::new(py, [complex(a), complex(b)])?.unbind())
    }
    /// Whether the poles are real (no overshoot from rest).
    #[getter]
    fn has_real_poles(&self) -> bool {
        self.0.has_real_poles()
    }
    /// |fast pole| / |slow pole| (dimensionless): about 1/time_constant_ratio.
    #[getter]
    fn stiffness_ratio(&self) -> f64 {
        self.0.stiffness_ratio()
    }
    /// The largest stable RK4 step, s (set by the electrical pole).
    #[getter]
    fn rk4_stability_limit(&self) -> f64 {
        self.0.rk4_stability_limit()
    }
    /// ``dt`` (s) if RK4 is stable at that step, else ``ParameterError``.
    fn check_rk4_step(
        &self,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    ) -> PyResult<f64> {
        Ok(self.0.check_rk4_step(dt).map_err(CoreError)?)
    }
    /// Steady ``(i, omega)`` (A, rad/s) at a constant terminal ``voltage`` (V).
    fn steady_state(
        &self,
        #[pyo3(from_py_with = crate::convert::named::voltage)] voltage: f64,
    ) -> (f64, f64) {
        self.0.steady_state(voltage)
    }
    /// ``(i, omega)`` (A, rad/s) at ``time`` (s, ≥ 0) after a step to ``voltage`` (V)
    /// from ``initial_state`` ``(i0, omega0)`` (A, rad/s; ``None``, the default: at
    /// rest): the closed form (2×2 matrix exponential). Keywords only.
    #[pyo3(signature = (*, voltage, time, initial_state = None))]
    fn step_response(
        &self,
        #[pyo3(from_py_with = crate::convert::named::voltage)] voltage: f64,
        #[pyo3(from_py_with = time)] time: f64,
        initial_state: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(f64, f64)> {
        let [i0, w0] = match initial_state {
            Some(x) => vector::<2>(x, "initial_state")?,
            None => [0.0, 0.0],
        };
        Ok(self
            .0
            .step_response(voltage, time, (i0, w0))
            .map_err(CoreError)?)
    }
    /// The exact zero-order-hold step ``x[k+1] = Phi x[k] + Gamma e[k]`` at ``dt`` (s):
    /// ``(Phi, Gamma)`` as a 2×2 and a length-2 float64 array.
    fn zoh_matrices<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (phi, gamma) = self.0.zoh_matrices(dt).map_err(CoreError)?;
        let phi = matrix(py, 2, 2, &[phi[0][0], phi[0][1], phi[1][0], phi[1][1]])?;
        let gamma = PyArray1::from_slice(py, &gamma);
        PyTuple::new(py, [phi.into_any(), gamma.into_any()])
    }
    /// The armature current of switched PWM in its periodic steady state (the off
    /// part shorts the winding; the back-EMF is frozen at ``speed``): supply
    /// ``supply_voltage`` (V, > 0), ``duty`` (percent, in [-100, 100]), output-shaft
    /// ``speed`` (rad/s) and ``switching_period`` T2 (s, > 0). Keywords only.
    #[pyo3(signature = (*, supply_voltage, duty, speed, switching_period))]
    fn pwm_ripple(
        &self,
        #[pyo3(from_py_with = crate::convert::named::supply_voltage)] supply_voltage: f64,
        #[pyo3(from_py_with = duty)] duty: f64,
        #[pyo3(from_py_with = crate::convert::named::speed)] speed: f64,
        #[pyo3(from_py_with = crate::convert::named::switching_period)] switching_period: f64,
    ) -> PyResult<PyPwmRipple> {
        Ok(PyPwmRipple(
            self.0
                .pwm_ripple(supply_voltage, duty, speed, switching_period)
                .map_err(CoreError)?,
        ))
    }
});

/// The armature current of switched PWM in its periodic steady state (from
/// ``InductiveMotor.pwm_ripple``), A.
#[pyclass(frozen, eq, module = "diffdrive", name = "PwmRipple")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyPwmRipple(pub PwmRipple);

#[pymethods]
impl PyPwmRipple {
    /// The current at the end of the on part of each period, A.
    #[getter]
    fn end_of_on(&self) -> f64 {
        self.0.end_of_on
    }
    /// The current at the end of the off part, A.
    #[getter]
    fn end_of_off(&self) -> f64 {
        self.0.end_of_off
    }
    /// Largest minus smallest current over a period, A.
    #[getter]
    fn peak_to_peak(&self) -> f64 {
        self.0.peak_to_peak
    }
    /// The current averaged over a period, (d V_s/100 - K_e omega)/R, A.
    #[getter]
    fn mean(&self) -> f64 {
        self.0.mean
    }
    /// The small-period approximation V_s D (1 - D) T2 / L of the peak-to-peak, A.
    #[getter]
    fn small_period_estimate(&self) -> f64 {
        self.0.small_period_estimate
    }
    /// Pickling (and `copy`): rebuilt from its fields.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let r = &self.0;
        let state = PyTuple::new(
            py,
            [
                r.end_of_on,
                r.end_of_off,
                r.peak_to_peak,
                r.mean,
                r.small_period_estimate,
            ],
        )?;
        reduce(py, "PwmRipple", state)
    }
    fn __repr__(&self) -> String {
        let r = &self.0;
        format!(
            "PwmRipple(end_of_on={}, end_of_off={}, peak_to_peak={}, mean={}, \
             small_period_estimate={})",
            r.end_of_on, r.end_of_off, r.peak_to_peak, r.mean, r.small_period_estimate
        )
    }
}

// ---------------------------------------------------------------------------------
// The battery under load
// ---------------------------------------------------------------------------------

/// Open-circuit voltage against state of charge: piecewise linear through points
/// ``soc`` (strictly increasing from exactly 0, empty, to exactly 1, full) and
/// ``voltage`` (V, > 0, non-decreasing: the voltage falls as the battery drains).
/// ``OcvCurve.lithium_ion_cell()`` is the published fit of Chen and Rincón-Mora
/// (IEEE Trans. Energy Conversion 21(2), 2006) for one lithium-ion cell.
#[pyclass(frozen, eq, module = "diffdrive", name = "OcvCurve")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyOcvCurve(pub OcvCurve);

impl Fields for PyOcvCurve {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            ("soc", floats(py, self.0.soc())?.into_any()),
            ("voltage", floats(py, self.0.voltages())?.into_any()),
        ])
    }
}

frozen_class!(PyOcvCurve {
    #[new]
    #[pyo3(signature = (*, soc, voltage))]
    fn new(soc: &Bound<'_, PyAny>, voltage: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (s, v) = (float_vec(soc, "soc")?, float_vec(voltage, "voltage")?);
        Ok(Self(OcvCurve::new(&s, &v).map_err(CoreError)?))
    }
    /// A flat curve at ``voltage`` (V, > 0): the notes' constant-voltage battery.
    #[staticmethod]
    fn flat(
        #[pyo3(from_py_with = crate::convert::named::voltage)] voltage: f64,
    ) -> PyResult<Self> {
        Ok(Self(OcvCurve::flat(voltage).map_err(CoreError)?))
    }
    /// One lithium-ion cell (Chen and Rincón-Mora, 2006), sampled at 41 points within
    /// 5 mV of the published fit: 2.654 V empty, 4.103 V full.
    #[staticmethod]
    fn lithium_ion_cell() -> Self {
        Self(OcvCurve::lithium_ion_cell())
    }
    /// The curve of ``cells`` (> 0) identical cells in series.
    fn in_series(&self, #[pyo3(from_py_with = cells)] cells: f64) -> PyResult<Self> {
        Ok(Self(self.0.in_series(cells).map_err(CoreError)?))
    }
    /// The points' states of charge (dimensionless), a tuple.
    #[getter]
    fn soc<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        floats(py, self.0.soc())
    }
    /// The points' open-circuit voltages (V), a tuple.
    #[getter]
    fn voltages<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        floats(py, self.0.voltages())
    }
    /// V_oc at state of charge ``soc`` (clamped to [0, 1]), V; element-wise.
    fn voltage<'py>(
        &self,
        py: Python<'py>,
        soc: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let curve = &self.0;
        elementwise(py, [(soc, "soc")], |[s]| [curve.voltage(s)])
    }
    /// The mean open-circuit voltage over a full discharge, V (times 3600 Q: the
    /// stored energy in J).
    #[getter]
    fn mean_voltage(&self) -> f64 {
        self.0.mean_voltage()
    }
});

/// A battery with internal resistance R_b and an open-circuit voltage V_oc(s) that
/// falls with the state of charge s (0 empty, 1 full)::
///
///     V_t = V_oc(s) - R_b I,   ds/dt = -I / (3600 Q)
///
/// Keyword arguments: ``ocv`` (``OcvCurve``), ``capacity_amp_hours`` Q (A·h, > 0),
/// ``internal_resistance`` R_b (Ω, ≥ 0; default 0).
#[pyclass(frozen, eq, module = "diffdrive", name = "LoadedBattery")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyLoadedBattery(pub LoadedBattery);

impl Fields for PyLoadedBattery {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::object(py, "ocv", PyOcvCurve(self.0.ocv().clone()))?,
            model::float(py, "capacity_amp_hours", self.0.capacity_amp_hours()),
            model::float(py, "internal_resistance", self.0.internal_resistance()),
        ])
    }
}

/// `(motor, duty, speed)` triples as loads, naming `loads` in every error.
fn pwm_loads(loads: &Bound<'_, PyAny>) -> PyResult<Vec<PwmLoad>> {
    let refuse = || {
        PyTypeError::new_err(
            "`loads` must be a sequence of (motor, duty, speed) tuples: a DcMotor, the duty \
             cycle (percent) and the output-shaft speed (rad/s)",
        )
    };
    let mut out = Vec::new();
    for item in loads.try_iter().map_err(|_| refuse())? {
        let item = item?;
        let (motor, duty, speed): (Bound<'_, PyAny>, Bound<'_, PyAny>, Bound<'_, PyAny>) =
            item.extract().map_err(|_| refuse())?;
        let motor = motor.cast::<PyDcMotor>().map_err(|_| refuse())?.get().0;
        let (d, w) = (real(&duty, "duty")?, real(&speed, "speed")?);
        out.push(PwmLoad::new(&motor, d, w).map_err(CoreError)?);
    }
    Ok(out)
}

frozen_class!(PyLoadedBattery {
    #[new]
    #[pyo3(signature = (*, ocv, capacity_amp_hours, internal_resistance = 0.0))]
    fn new(
        ocv: &Bound<'_, PyOcvCurve>,
        #[pyo3(from_py_with = crate::convert::named::capacity_amp_hours)] capacity_amp_hours: f64,
        #[pyo3(from_py_with = internal_resistance)] internal_resistance: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            LoadedBattery::new(ocv.get().0.clone(), capacity_amp_hours, internal_resistance)
                .map_err(CoreError)?,
        ))
    }
    /// The notes' battery of rated ``voltage`` (V, > 0) and ``capacity_amp_hours``
    /// (A·h, > 0), flat, with ``internal_resistance`` (Ω, ≥ 0).
    #[staticmethod]
    #[pyo3(signature = (*, voltage, capacity_amp_hours, internal_resistance = 0.0))]
    fn flat(
        #[pyo3(from_py_with = crate::convert::named::voltage)] voltage: f64,
        #[pyo3(from_py_with = crate::convert::named::capacity_amp_hours)] capacity_amp_hours: f64,
        #[pyo3(from_py_with = internal_resistance)] internal_resistance: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            LoadedBattery::flat(voltage, capacity_amp_hours, internal_resistance)
                .map_err(CoreError)?,
        ))
    }
    /// Two lithium-ion cells in series (5.3–8.2 V), 1.5 A·h, R_b = 0.15 Ω.
    /// **Illustrative**: a pack of its kind, not a datasheet.
    #[staticmethod]
    fn illustrative_two_cell() -> Self {
        Self(LoadedBattery::illustrative_two_cell())
    }
    /// The open-circuit curve.
    #[getter]
    fn ocv(&self) -> PyOcvCurve {
        PyOcvCurve(self.0.ocv().clone())
    }
    /// Capacity Q, A·h.
    #[getter]
    fn capacity_amp_hours(&self) -> f64 {
        self.0.capacity_amp_hours()
    }
    /// Internal resistance R_b, Ω.
    #[getter]
    fn internal_resistance(&self) -> f64 {
        self.0.internal_resistance()
    }
    /// V_oc at state of charge ``soc`` (clamped to [0, 1]), V; element-wise.
    fn open_circuit_voltage<'py>(
        &self,
        py: Python<'py>,
        soc: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let b = &self.0;
        elementwise(py, [(soc, "soc")], |[s]| [b.open_circuit_voltage(s)])
    }
    /// Terminal voltage V_oc(soc) - R_b current (V) at state of charge ``soc`` while
    /// drawing ``current`` (A); element-wise.
    fn terminal_voltage<'py>(
        &self,
        py: Python<'py>,
        soc: &Bound<'py, PyAny>,
        current: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let b = &self.0;
        elementwise(py, [(soc, "soc"), (current, "current")], |[s, i]| {
            [b.terminal_voltage(s, i)]
        })
    }
    /// The supply V_s the PWM drivers see and the battery current at state of charge
    /// ``soc`` (in [0, 1]) with ``loads``, a sequence of ``(motor, duty, speed)``
    /// (``DcMotor``, percent, rad/s)::
    ///
    ///     V_s = (V_oc + R_b Σ d_k e_k / R_k) / (1 + R_b Σ |d_k| / R_k)
    ///
    /// with d_k = duty/100 and e_k = K_s k_g omega_k.
    fn pwm_supply(
        &self,
        #[pyo3(from_py_with = soc)] soc: f64,
        loads: &Bound<'_, PyAny>,
    ) -> PyResult<PySupply> {
        let loads = pwm_loads(loads)?;
        Ok(PySupply(self.0.pwm_supply(soc, &loads).map_err(CoreError)?))
    }
    /// The current (A) that delivers ``power_watts`` (W, ≥ 0) at the terminals at
    /// state of charge ``soc``: the smaller root of R_b I² - V_oc I + P = 0.
    fn current_for_power(
        &self,
        #[pyo3(from_py_with = soc)] soc: f64,
        #[pyo3(from_py_with = power_watts)] power_watts: f64,
    ) -> PyResult<f64> {
        Ok(self.0.current_for_power(soc, power_watts).map_err(CoreError)?)
    }
    /// Life (hours) from full charge at a constant terminal power ``power_watts``
    /// (W, > 0) until the terminal voltage falls below ``cutoff_voltage`` (V, ≥ 0;
    /// default 0) or the power can no longer be delivered. Flat and without
    /// resistance: the notes' V · Ah / P.
    #[pyo3(signature = (power_watts, cutoff_voltage = 0.0))]
    fn life_hours_at_power(
        &self,
        #[pyo3(from_py_with = power_watts)] power_watts: f64,
        #[pyo3(from_py_with = cutoff_voltage)] cutoff_voltage: f64,
    ) -> PyResult<f64> {
        Ok(self
            .0
            .life_hours_at_power(power_watts, cutoff_voltage)
            .map_err(CoreError)?)
    }
    /// The battery along a trajectory of a PWM-driven robot: ``times`` (s, strictly
    /// increasing, n ≥ 2), output-shaft ``speeds`` (n, 2) ``(omega_r, omega_l)``
    /// (rad/s), ``duties`` (n - 1, 2) (percent, held over each step), the motors
    /// ``right_motor`` and ``left_motor``, ``initial_soc`` (in [0, 1]; default 1) and
    /// ``brown_out_voltage`` (V, ≥ 0; default 0): the supply along the way, the charge
    /// used and the first sample below the brown-out voltage.
    #[pyo3(signature = (
        right_motor, left_motor, times, speeds, duties, initial_soc = 1.0, brown_out_voltage = 0.0
    ))]
    #[allow(clippy::too_many_arguments)]
    fn drain(
        &self,
        py: Python<'_>,
        right_motor: &Bound<'_, PyDcMotor>,
        left_motor: &Bound<'_, PyDcMotor>,
        times: &Bound<'_, PyAny>,
        speeds: &Bound<'_, PyAny>,
        duties: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = initial_soc)] initial_soc: f64,
        #[pyo3(from_py_with = brown_out_voltage)] brown_out_voltage: f64,
    ) -> PyResult<PyBatteryDrain> {
        let (right, left) = (right_motor.get().0, left_motor.get().0);
        let t = float_vec(times, "times")?;
        let w = rows::<2>(speeds, "speeds")?;
        let d = rows::<2>(duties, "duties")?;
        let battery = &self.0;
        let drain = py
            .detach(|| {
                guarded(|| {
                    battery.drain(&right, &left, &t, &w, &d, initial_soc, brown_out_voltage)
                })
            })?
            .map_err(CoreError)?;
        Ok(PyBatteryDrain(drain))
    }
});

/// The supply of the PWM drivers at one instant (from ``LoadedBattery.pwm_supply``
/// and ``BatteryPwmDrive.supply``).
#[pyclass(frozen, eq, module = "diffdrive", name = "Supply")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PySupply(pub Supply);

#[pymethods]
impl PySupply {
    /// Open-circuit voltage V_oc(s), V.
    #[getter]
    fn open_circuit_voltage(&self) -> f64 {
        self.0.open_circuit_voltage
    }
    /// The terminal voltage the drivers switch, V_s, V.
    #[getter]
    fn supply_voltage(&self) -> f64 {
        self.0.supply_voltage
    }
    /// Battery current, A (negative when the wheels return energy).
    #[getter]
    fn current(&self) -> f64 {
        self.0.current
    }
    /// The sag V_oc - V_s = R_b I, V.
    #[getter]
    fn sag(&self) -> f64 {
        self.0.sag()
    }
    /// Power at the terminals V_s I, W.
    #[getter]
    fn power(&self) -> f64 {
        self.0.power()
    }
    /// Pickling (and `copy`): rebuilt from its fields.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let (a, b, c) = supply_state(&self.0);
        reduce(py, "Supply", PyTuple::new(py, [a, b, c])?)
    }
    fn __repr__(&self) -> String {
        format!(
            "Supply(open_circuit_voltage={}, supply_voltage={}, current={})",
            self.0.open_circuit_voltage, self.0.supply_voltage, self.0.current
        )
    }
}

/// A battery's state along a trajectory (from ``LoadedBattery.drain``): arrays over
/// the n samples (``soc``) or the n - 1 steps (``supply_start``, ``supply_end``,
/// ``current_start``, ``current_end``, each with that step's duties held).
#[pyclass(frozen, eq, module = "diffdrive", name = "BatteryDrain")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyBatteryDrain(pub BatteryDrain);

impl PyBatteryDrain {
    fn column<'py>(
        &self,
        py: Python<'py>,
        supplies: &[Supply],
        f: impl Fn(&Supply) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, supplies.iter().map(f))
    }
}

#[pymethods]
impl PyBatteryDrain {
    /// Sample times, s (n).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.times)
    }
    /// State of charge at each sample (n).
    #[getter]
    fn soc<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.soc)
    }
    /// Supply voltage V_s at the start of each step, V (n - 1).
    #[getter]
    fn supply_start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, &self.0.start, |s| s.supply_voltage)
    }
    /// Supply voltage V_s at the end of each step, V (n - 1).
    #[getter]
    fn supply_end<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, &self.0.end, |s| s.supply_voltage)
    }
    /// Battery current at the start of each step, A (n - 1).
    #[getter]
    fn current_start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, &self.0.start, |s| s.current)
    }
    /// Battery current at the end of each step, A (n - 1).
    #[getter]
    fn current_end<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, &self.0.end, |s| s.current)
    }
    /// Charge drawn, A·h.
    #[getter]
    fn charge_amp_hours(&self) -> f64 {
        self.0.charge_amp_hours
    }
    /// Energy delivered at the terminals, J.
    #[getter]
    fn energy(&self) -> f64 {
        self.0.energy
    }
    /// Energy the same duties would draw from a stiff supply at the starting V_oc, J.
    #[getter]
    fn stiff_supply_energy(&self) -> f64 {
        self.0.stiff_supply_energy
    }
    /// Lowest supply voltage along the trajectory, V.
    #[getter]
    fn min_supply_voltage(&self) -> f64 {
        self.0.min_supply_voltage()
    }
    /// Mean battery current, A.
    #[getter]
    fn mean_current(&self) -> f64 {
        self.0.mean_current()
    }
    /// Index of the first sample whose supply fell below the brown-out voltage, or
    /// ``None``.
    #[getter]
    fn brown_out_index(&self) -> Option<usize> {
        self.0.brown_out.map(|b| b.index)
    }
    /// Time of that sample, s, or ``None``.
    #[getter]
    fn brown_out_time(&self) -> Option<f64> {
        self.0.brown_out.map(|b| b.time)
    }
    /// Battery life (hours) of the mission repeated, three ways: the notes'
    /// V · Ah / P̄ with ``rated`` (``Battery``), the stiff-supply figure, and the
    /// charge with the supply sagging.
    fn life(&self, rated: &Bound<'_, PyBattery>) -> PyResult<PyLifeComparison> {
        Ok(PyLifeComparison(
            self.0.life(&rated.get().0).map_err(CoreError)?,
        ))
    }
    /// Pickling (and `copy`): rebuilt from its fields.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let d = &self.0;
        let state: DrainState = (
            d.times.clone(),
            d.capacity_amp_hours,
            d.soc.clone(),
            d.start.iter().map(supply_state).collect(),
            d.end.iter().map(supply_state).collect(),
            d.charge_amp_hours,
            d.energy,
            d.stiff_supply_energy,
            d.brown_out.map(|b| (b.index, b.time, b.supply_voltage)),
        );
        let state = state.into_pyobject(py)?;
        reduce(py, "BatteryDrain", state)
    }
    fn __repr__(&self) -> String {
        format!(
            "BatteryDrain(samples={}, charge_amp_hours={}, min_supply_voltage={}, \
             brown_out_time={:?})",
            self.0.times.len(),
            self.0.charge_amp_hours,
            self.0.min_supply_voltage(),
            self.0.brown_out.map(|b| b.time)
        )
    }
}

/// Battery life of a repeated mission, hours, three ways (from
/// ``BatteryDrain.life``).
#[pyclass(frozen, eq, module = "diffdrive", name = "LifeComparison")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyLifeComparison(pub LifeComparison);

#[pymethods]
impl PyLifeComparison {
    /// The notes' V · Ah / P̄ with the mission's mean terminal power, h.
    #[getter]
    fn constant_power(&self) -> f64 {
        self.0.constant_power
    }
    /// The same with the power the duties draw from a stiff supply (no sag), h.
    #[getter]
    fn stiff_supply(&self) -> f64 {
        self.0.stiff_supply
    }
    /// From the charge, with the supply sagging, h.
    #[getter]
    fn charge(&self) -> f64 {
        self.0.charge
    }
    /// Pickling (and `copy`): rebuilt from its fields.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let l = &self.0;
        let state = PyTuple::new(py, [l.constant_power, l.stiff_supply, l.charge])?;
        reduce(py, "LifeComparison", state)
    }
    fn __repr__(&self) -> String {
        format!(
            "LifeComparison(constant_power={}, stiff_supply={}, charge={})",
            self.0.constant_power, self.0.stiff_supply, self.0.charge
        )
    }
}

/// The coupled PWM drive (as ``PwmCoupledDrive``) fed by a ``LoadedBattery``: state
/// ``(x, y, psi, omega_r, omega_l, soc)`` (m, m, rad, rad/s, rad/s, state of charge),
/// input the duty cycles ``(d_r, d_l)`` (percent, in [-100, 100]). The drivers
/// switch the sagging supply V_s of ``LoadedBattery.pwm_supply`` and
/// dsoc/dt = -I / (3600 Q). Keyword arguments: ``chassis``, ``right_motor``,
/// ``left_motor`` (default ``right_motor``), ``hub_and_wheel_inertia`` (kg·m², ≥ 0)
/// and ``battery``.
#[pyclass(frozen, eq, module = "diffdrive", name = "BatteryPwmDrive")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyBatteryPwmDrive(pub BatteryPwmDrive);

impl Fields for PyBatteryPwmDrive {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let d = &self.0;
        Ok(vec![
            model::object(py, "chassis", PyChassis(*d.chassis()))?,
            model::object(py, "right_motor", PyDcMotor(*d.right_motor()))?,
            model::object(py, "left_motor", PyDcMotor(*d.left_motor()))?,
            model::float(py, "hub_and_wheel_inertia", d.hub_and_wheel_inertia()),
            model::object(py, "battery", PyLoadedBattery(d.battery().clone()))?,
        ])
    }
}

frozen_class!(PyBatteryPwmDrive, dynamics(6, 2, step) {
    #[new]
    #[pyo3(signature = (*, chassis, right_motor, left_motor = None, hub_and_wheel_inertia, battery))]
    fn new(
        chassis: &Bound<'_, PyChassis>,
        right_motor: &Bound<'_, PyDcMotor>,
        left_motor: Option<&Bound<'_, PyDcMotor>>,
        #[pyo3(from_py_with = crate::convert::named::hub_and_wheel_inertia)] hub_and_wheel_inertia: f64,
        battery: &Bound<'_, PyLoadedBattery>,
    ) -> PyResult<Self> {
        let right = right_motor.get().0;
        let left = left_motor.map_or(right, |l| l.get().0);
        Ok(Self(
            BatteryPwmDrive::from_motors(
                chassis.get().0,
                &right,
                &left,
                hub_and_wheel_inertia,
                battery.get().0.clone(),
            )
            .map_err(CoreError)?,
        ))
    }
    /// The voltage-driven model underneath.
    #[getter]
    fn drive(&self) -> PyCoupledDrive {
        PyCoupledDrive(*self.0.drive())
    }
    /// The battery.
    #[getter]
    fn battery(&self) -> PyLoadedBattery {
        PyLoadedBattery(self.0.battery().clone())
    }
    /// The chassis.
    #[getter]
    fn chassis(&self) -> PyChassis {
        PyChassis(*self.0.chassis())
    }
    /// The right wheel's motor.
    #[getter]
    fn right_motor(&self) -> PyDcMotor {
        PyDcMotor(*self.0.right_motor())
    }
    /// The left wheel's motor.
    #[getter]
    fn left_motor(&self) -> PyDcMotor {
        PyDcMotor(*self.0.left_motor())
    }
    /// Each wheel's own inertia J_hub + J_wheel, kg·m².
    #[getter]
    fn hub_and_wheel_inertia(&self) -> f64 {
        self.0.hub_and_wheel_inertia()
    }
    /// The supply at ``state`` (6 values; the charge clamped to [0, 1]) for duties
    /// ``input`` (percent, clamped to ±100).
    fn supply(&self, state: &Bound<'_, PyAny>, input: &Bound<'_, PyAny>) -> PyResult<PySupply> {
        let x = vector::<6>(state, "state")?;
        let u = vector::<2>(input, "input")?;
        Ok(PySupply(self.0.supply(&x, &u)))
    }
});
