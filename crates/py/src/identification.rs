//! `identify_motor`, `fit_step_response` and `calibrate_speed_map`: the motor and
//! speed-map identification of notes §2 and §9 A2.

use diffdrive_core::identification::{self, Estimate, MotorFit};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{float_vec, guarded, matrix};
use crate::error::CoreError;
use crate::motor::PyFirstOrderMotor;
use crate::uav::PySpeedMap;

fn estimate(e: Estimate) -> (f64, f64) {
    (e.value, e.standard_error)
}

/// The result of ``identify_motor`` or ``fit_step_response`` (notes §2, eq. (8)).
/// Each estimate is a pair ``(value, standard_error)``.
#[pyclass(frozen, module = "diffdrive", name = "MotorFit")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyMotorFit(pub MotorFit);

#[pymethods]
impl PyMotorFit {
    /// Voltage gain k1 (rad/s² per V) and its standard error.
    #[getter]
    fn k1(&self) -> (f64, f64) {
        estimate(self.0.k1)
    }
    /// Decay rate k2 (1/s, friction included) and its standard error.
    #[getter]
    fn k2(&self) -> (f64, f64) {
        estimate(self.0.k2)
    }
    /// Fitted speed at the first sample time (rad/s) and its standard error.
    #[getter]
    fn initial_speed(&self) -> (f64, f64) {
        estimate(self.0.initial_speed)
    }
    /// Constant deceleration b (rad/s²) when fitted, else None.
    #[getter]
    fn bias(&self) -> Option<(f64, f64)> {
        self.0.bias.map(estimate)
    }
    /// Time constant 1/k2 (s) and its standard error.
    #[getter]
    fn time_constant(&self) -> (f64, f64) {
        estimate(self.0.time_constant)
    }
    /// DC gain k1/k2 (rad/s per V) and its standard error.
    #[getter]
    fn dc_gain(&self) -> (f64, f64) {
        estimate(self.0.dc_gain)
    }
    /// Root-mean-square residual, rad/s.
    #[getter]
    fn residual_rms(&self) -> f64 {
        self.0.residual_rms
    }
    /// Number of samples used.
    #[getter]
    fn samples(&self) -> usize {
        self.0.samples
    }
    /// Parameter covariance (p × p) in the order (k1, k2, initial_speed[, bias]).
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p = self.0.parameters();
        Ok(matrix(py, p, p, &self.0.covariance)?.into_any())
    }
    /// The identified model, ready to simulate.
    #[getter]
    fn motor(&self) -> PyFirstOrderMotor {
        PyFirstOrderMotor(self.0.motor)
    }
    /// The fitted model's speed (rad/s) at ``times`` (s) under ``voltages`` (V, each
    /// held to the next time), from the fitted initial speed: the curve to plot
    /// against the measurement.
    fn predict<'py>(
        &self,
        py: Python<'py>,
        times: &Bound<'py, PyAny>,
        voltages: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (t, e) = (float_vec(times, "times")?, float_vec(voltages, "voltages")?);
        Ok(PyArray1::from_vec(
            py,
            self.0.predict(&t, &e).map_err(CoreError)?,
        ))
    }
    /// Viscous-friction rate ``beta/J = k2 - k1 K_s k_g`` (1/s) and its standard error
    /// for a motor of known ``back_emf_per_speed`` K_s k_g (V·s/rad).
    fn friction_rate(
        &self,
        #[pyo3(from_py_with = crate::convert::real)] back_emf_per_speed: f64,
    ) -> PyResult<(f64, f64)> {
        Ok(estimate(
            self.0
                .friction_rate(back_emf_per_speed)
                .map_err(CoreError)?,
        ))
    }
    fn __repr__(&self) -> String {
        let f = &self.0;
        format!(
            "MotorFit(k1={:?} ± {:?}, k2={:?} ± {:?}, samples={}, residual_rms={:?})",
            f.k1.value,
            f.k1.standard_error,
            f.k2.value,
            f.k2.standard_error,
            f.samples,
            f.residual_rms
        )
    }
}

/// Fit k1 and k2 (notes §2, eq. (8)) to logged ``times`` (s, strictly increasing),
/// ``voltages`` (V, each held to the next sample) and ``speeds`` (rad/s) by output-
/// error least squares on the exact ZOH model; ``fit_bias`` adds a constant
/// deceleration (e.g. Coulomb friction).
#[pyfunction]
#[pyo3(signature = (times, voltages, speeds, *, fit_bias = false))]
pub fn identify_motor(
    py: Python<'_>,
    times: &Bound<'_, PyAny>,
    voltages: &Bound<'_, PyAny>,
    speeds: &Bound<'_, PyAny>,
    fit_bias: bool,
) -> PyResult<PyMotorFit> {
    let (t, e, w) = (
        float_vec(times, "times")?,
        float_vec(voltages, "voltages")?,
        float_vec(speeds, "speeds")?,
    );
    let fit = py
        .detach(|| guarded(|| identification::identify_motor(&t, &e, &w, fit_bias)))?
        .map_err(CoreError)?;
    Ok(PyMotorFit(fit))
}

/// Fit a step response: ``speeds`` (rad/s) at ``times`` (s) after ``step_voltage``
/// (V, non-zero) was applied from ``times[0]`` on, from any initial speed.
#[pyfunction]
pub fn fit_step_response(
    py: Python<'_>,
    times: &Bound<'_, PyAny>,
    speeds: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::convert::real)] step_voltage: f64,
) -> PyResult<PyMotorFit> {
    let (t, w) = (float_vec(times, "times")?, float_vec(speeds, "speeds")?);
    let fit = py
        .detach(|| guarded(|| identification::fit_step_response(&t, &w, step_voltage)))?
        .map_err(CoreError)?;
    Ok(PyMotorFit(fit))
}

/// Build the speed map ``f(d)`` (notes §9 A2) from measured ``duties`` (percent) and
/// steady ``speeds`` (rad/s), repeated duties averaged; a dead band and saturation
/// (speeds within ``speed_tolerance`` rad/s) are detected and left out of the
/// invertible map. Returns a dict with ``speed_map``, ``duties``, ``speeds``,
/// ``dead_band`` ((lower, upper) or None), ``positive_saturation`` and
/// ``negative_saturation`` ((duty, speed) or None).
#[pyfunction]
#[pyo3(signature = (duties, speeds, *, speed_tolerance))]
pub fn calibrate_speed_map<'py>(
    py: Python<'py>,
    duties: &Bound<'py, PyAny>,
    speeds: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::real)] speed_tolerance: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (d, w) = (float_vec(duties, "duties")?, float_vec(speeds, "speeds")?);
    let c = identification::calibrate_speed_map(&d, &w, speed_tolerance).map_err(CoreError)?;
    let out = PyDict::new(py);
    out.set_item("speed_map", Bound::new(py, PySpeedMap(c.speed_map))?)?;
    out.set_item("duties", PyArray1::from_vec(py, c.duties))?;
    out.set_item("speeds", PyArray1::from_vec(py, c.speeds))?;
    out.set_item(
        "dead_band",
        c.dead_band.map(|b| (b.lower_duty, b.upper_duty)),
    )?;
    out.set_item(
        "positive_saturation",
        c.positive_saturation.map(|s| (s.duty, s.speed)),
    )?;
    out.set_item(
        "negative_saturation",
        c.negative_saturation.map(|s| (s.duty, s.speed)),
    )?;
    Ok(out)
}
