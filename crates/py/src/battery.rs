//! `RollingResistance`, `Battery` and the energy of a power profile (notes §4).

use diffdrive_core::battery::{self, Battery, RollingResistance, STANDARD_GRAVITY};
use pyo3::prelude::*;

use crate::convert::{float_vec, try_elementwise};
use crate::error::CoreError;
use crate::model::{self, Field, Fields, frozen_class};

/// Rolling-resistance loss of a robot (notes §4): the force ``μ m g`` opposing
/// motion, power ``P = μ m g |v|``. Keyword arguments: ``rolling_resistance`` μ
/// (≥ 0; the notes' "static friction"), ``mass`` m (kg, ≥ 0), ``gravity`` g (m/s²,
/// ≥ 0; default 9.80665).
#[pyclass(frozen, eq, module = "diffdrive", name = "RollingResistance")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyRollingResistance(pub RollingResistance);

impl Fields for PyRollingResistance {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "rolling_resistance", self.0.rolling_resistance()),
            model::float(py, "mass", self.0.mass()),
            model::float(py, "gravity", self.0.gravity()),
        ])
    }
}

frozen_class!(PyRollingResistance {
    #[new]
    #[pyo3(signature = (*, rolling_resistance, mass, gravity = STANDARD_GRAVITY))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::rolling_resistance)] rolling_resistance: f64,
        #[pyo3(from_py_with = crate::convert::named::mass)] mass: f64,
        #[pyo3(from_py_with = crate::convert::named::gravity)] gravity: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            RollingResistance::new(rolling_resistance, mass, gravity).map_err(CoreError)?,
        ))
    }
    /// Rolling-resistance coefficient μ (dimensionless).
    #[getter]
    fn rolling_resistance(&self) -> f64 {
        self.0.rolling_resistance()
    }
    /// Robot mass m, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.0.mass()
    }
    /// Gravity g, m/s².
    #[getter]
    fn gravity(&self) -> f64 {
        self.0.gravity()
    }
    /// The resisting force ``μ m g``, N.
    #[getter]
    fn force(&self) -> f64 {
        self.0.force()
    }
    /// The power ``μ m g |v|`` (W) at ``speed`` (m/s).
    fn power<'py>(
        &self,
        py: Python<'py>,
        speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let loss = self.0;
        try_elementwise(py, [(speed, "speed")], move |[v]| {
            Ok([loss.power(diffdrive_core::error::check::finite("speed", v)?)])
        })
    }
    /// Energy (J) over a speed profile: the trapezoid rule on ``μ m g |v(t)|`` at
    /// ``times`` (s, strictly increasing) and ``speeds`` (m/s).
    fn profile_energy(&self, times: &Bound<'_, PyAny>, speeds: &Bound<'_, PyAny>) -> PyResult<f64> {
        let (t, v) = (float_vec(times, "times")?, float_vec(speeds, "speeds")?);
        Ok(self.0.profile_energy(&t, &v).map_err(CoreError)?)
    }
});

/// A battery (notes §4) of rated ``voltage`` (V, > 0) and ``capacity_amp_hours``
/// (A·h, > 0): life ``T = V · Ah / P`` hours at a constant draw P (W).
#[pyclass(frozen, eq, module = "diffdrive", name = "Battery")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyBattery(pub Battery);

impl Fields for PyBattery {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "voltage", self.0.voltage()),
            model::float(py, "capacity_amp_hours", self.0.capacity_amp_hours()),
        ])
    }
}

frozen_class!(PyBattery {
    #[new]
    #[pyo3(signature = (*, voltage, capacity_amp_hours))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::voltage)] voltage: f64,
        #[pyo3(from_py_with = crate::convert::named::capacity_amp_hours)] capacity_amp_hours: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            Battery::new(voltage, capacity_amp_hours).map_err(CoreError)?,
        ))
    }
    /// Rated voltage, V.
    #[getter]
    fn voltage(&self) -> f64 {
        self.0.voltage()
    }
    /// Capacity, A·h.
    #[getter]
    fn capacity_amp_hours(&self) -> f64 {
        self.0.capacity_amp_hours()
    }
    /// Stored energy ``V · Ah``, W·h.
    #[getter]
    fn energy_watt_hours(&self) -> f64 {
        self.0.energy_watt_hours()
    }
    /// Stored energy ``V · Ah · 3600``, J.
    #[getter]
    fn energy_joules(&self) -> f64 {
        self.0.energy_joules()
    }
    /// Life ``V · Ah / P`` (hours) at a constant draw ``power_watts`` (W, > 0).
    fn life_hours<'py>(
        &self,
        py: Python<'py>,
        power_watts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let b = self.0;
        try_elementwise(py, [(power_watts, "power_watts")], move |[p]| {
            Ok([b.life_hours(p)?])
        })
    }
    /// Life (hours) repeating a mission whose speed profile (``times`` in s,
    /// ``speeds`` in m/s) costs ``loss.profile_energy`` per repetition.
    fn life_hours_for_profile(
        &self,
        loss: &Bound<'_, PyRollingResistance>,
        times: &Bound<'_, PyAny>,
        speeds: &Bound<'_, PyAny>,
    ) -> PyResult<f64> {
        let (t, v) = (float_vec(times, "times")?, float_vec(speeds, "speeds")?);
        Ok(self
            .0
            .life_hours_for_profile(&loss.get().0, &t, &v)
            .map_err(CoreError)?)
    }
});

/// Energy (J) of a power signal: the trapezoid rule on ``powers`` (W) sampled at
/// ``times`` (s, strictly increasing), equal lengths ≥ 2.
#[pyfunction]
pub fn energy_of_power_profile(
    times: &Bound<'_, PyAny>,
    powers: &Bound<'_, PyAny>,
) -> PyResult<f64> {
    let (t, p) = (float_vec(times, "times")?, float_vec(powers, "powers")?);
    Ok(battery::energy_of_power_profile(&t, &p).map_err(CoreError)?)
}
