//! The analysis tools a user runs on real hardware: motor identification and
//! speed-map calibration ([`diffdrive_core::identification`], notes §2 and §9 A2),
//! energy along a trajectory ([`diffdrive_core::energy`], notes §4), and the PWM check
//! ([`diffdrive_core::pwm_check`], notes §3).
//!
//! Each function extracts its arrays, releases the GIL for the work, calls the core
//! and wraps the result in a frozen, read-only result class with a `repr`.

use diffdrive_core::energy::{
    self, BatteryLife, EnergyComparison, TrajectoryEnergy, WheelEnergy, WheelPower,
};
use diffdrive_core::identification::{
    self, DeadBand, Estimate, MotorFit, SpeedCalibration, SpeedSaturation,
};
use diffdrive_core::pwm_check::{self, PwmCheck, PwmComparison};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::IntoPyObjectExt;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::battery::{PyBattery, PyRollingResistance};
use crate::convert::{float_array, float_vec, guarded, matrix, shape_str, try_elementwise};
use crate::error::CoreError;
use crate::motor::{PyDcMotor, PyFirstOrderMotor};
use crate::pwm::{PyPwmMotor, PySwitchedPwm};
use crate::uav::PySpeedMap;

/// Register the analysis classes and functions on the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEstimate>()?;
    m.add_class::<PyMotorFit>()?;
    m.add_class::<PyDeadBand>()?;
    m.add_class::<PySpeedSaturation>()?;
    m.add_class::<PySpeedCalibration>()?;
    m.add_class::<PyWheelPower>()?;
    m.add_class::<PyWheelEnergy>()?;
    m.add_class::<PyTrajectoryEnergy>()?;
    m.add_class::<PyBatteryLife>()?;
    m.add_class::<PyEnergyComparison>()?;
    m.add_class::<PyPwmComparison>()?;
    m.add_class::<PyPwmCheck>()?;
    m.add_function(wrap_pyfunction!(_restore_result, m)?)?;
    m.add_function(wrap_pyfunction!(identify_motor, m)?)?;
    m.add_function(wrap_pyfunction!(fit_step_response, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_speed_map, m)?)?;
    m.add_function(wrap_pyfunction!(wheel_power, m)?)?;
    m.add_function(wrap_pyfunction!(pwm_wheel_power, m)?)?;
    m.add_function(wrap_pyfunction!(wheel_energy, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_energy, m)?)?;
    m.add_function(wrap_pyfunction!(battery_life, m)?)?;
    m.add_function(wrap_pyfunction!(compare_pwm, m)?)?;
    m.add_function(wrap_pyfunction!(check_pwm, m)?)?;
    m.add_function(wrap_pyfunction!(largest_switching_period, m)?)?;
    Ok(())
}

/// Run core work with the GIL released; a panic becomes `RuntimeError`, a core error
/// its Python exception.
fn detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> diffdrive_core::Result<T> + Send,
) -> PyResult<T> {
    Ok(py.detach(|| guarded(work))?.map_err(CoreError)?)
}

/// `Name(field=value, ...)` from already formatted values.
fn repr(class: &str, fields: &[(&str, String)]) -> String {
    let parts: Vec<String> = fields.iter().map(|(k, v)| format!("{k}={v}")).collect();
    format!("{class}({})", parts.join(", "))
}

fn repr_option<T>(value: Option<T>, show: impl Fn(T) -> String) -> String {
    value.map_or_else(|| "None".to_owned(), show)
}

/// A `(rows, COLS)` float64 array (any real dtype, any memory order) as rows.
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

// ---------------------------------------------------------------------------------
// Identification (notes §2, eq. (8); notes §9 A2)
// ---------------------------------------------------------------------------------

/// A fitted parameter: ``value`` and its ``standard_error`` (same units), from
/// ``σ² (JᵀJ)⁻¹`` at the least-squares optimum; unpacks as
/// ``value, standard_error = estimate``.
#[pyclass(frozen, eq, module = "diffdrive", name = "Estimate")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyEstimate(pub Estimate);

#[pymethods]
impl PyEstimate {
    /// The least-squares estimate, in the units of the parameter it estimates.
    #[getter]
    fn value(&self) -> f64 {
        self.0.value
    }
    /// Its standard error, in the same units.
    #[getter]
    fn standard_error(&self) -> f64 {
        self.0.standard_error
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "Estimate", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        format!(
            "Estimate(value={:?}, standard_error={:?})",
            self.0.value, self.0.standard_error
        )
    }
    fn __float__(&self) -> f64 {
        self.0.value
    }
    /// An estimate unpacks as the pair ``(value, standard_error)``.
    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyIterator>> {
        pyo3::types::PyTuple::new(py, [self.0.value, self.0.standard_error])?.try_iter()
    }
    fn __len__(&self) -> usize {
        2
    }
    fn __getitem__(&self, index: isize) -> PyResult<f64> {
        match index {
            0 | -2 => Ok(self.0.value),
            1 | -1 => Ok(self.0.standard_error),
            _ => Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "Estimate index {index} out of range: 0 is the value, 1 the standard error"
            ))),
        }
    }
}

/// The result of ``identify_motor`` or ``fit_step_response`` (notes §2, eq. (8)):
/// the estimates of ``omega' = -k2 omega + k1 e - bias`` with standard errors, the
/// residual and the identified ``FirstOrderMotor``.
#[pyclass(frozen, eq, module = "diffdrive", name = "MotorFit")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyMotorFit(pub MotorFit);

#[pymethods]
impl PyMotorFit {
    /// Voltage gain k1, rad/s² per V.
    #[getter]
    fn k1(&self) -> PyEstimate {
        PyEstimate(self.0.k1)
    }
    /// Decay rate k2 (including any viscous friction β/J), 1/s.
    #[getter]
    fn k2(&self) -> PyEstimate {
        PyEstimate(self.0.k2)
    }
    /// Fitted speed at the first sample time, rad/s.
    #[getter]
    fn initial_speed(&self) -> PyEstimate {
        PyEstimate(self.0.initial_speed)
    }
    /// Constant deceleration b, rad/s² (``None`` unless ``fit_bias=True``).
    #[getter]
    fn bias(&self) -> Option<PyEstimate> {
        self.0.bias.map(PyEstimate)
    }
    /// Time constant 1/k2, s (standard error by the delta method).
    #[getter]
    fn time_constant(&self) -> PyEstimate {
        PyEstimate(self.0.time_constant)
    }
    /// DC gain k1/k2, rad/s per V (standard error by the delta method).
    #[getter]
    fn dc_gain(&self) -> PyEstimate {
        PyEstimate(self.0.dc_gain)
    }
    /// Root-mean-square residual ``sqrt(RSS/n)``, rad/s.
    #[getter]
    fn residual_rms(&self) -> f64 {
        self.0.residual_rms
    }
    /// Number of samples used.
    #[getter]
    fn samples(&self) -> usize {
        self.0.samples
    }
    /// Number of fitted parameters p (3, or 4 with the bias).
    #[getter]
    fn parameters(&self) -> usize {
        self.0.parameters()
    }
    /// Parameter covariance, shape (p, p), order ``(k1, k2, initial_speed[, bias])``.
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
    /// The fitted model's speed (rad/s) at ``times`` (s, strictly increasing) under
    /// ``voltages`` (V, one per time, each held to the next), from the fitted initial
    /// speed and with the bias: the curve to plot against the measurement.
    fn predict<'py>(
        &self,
        py: Python<'py>,
        times: &Bound<'py, PyAny>,
        voltages: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (t, e) = (float_vec(times, "times")?, float_vec(voltages, "voltages")?);
        let fit = &self.0;
        let out = detached(py, || fit.predict(&t, &e))?;
        Ok(PyArray1::from_vec(py, out))
    }
    /// The viscous-friction rate ``β/J = k2 - k1 K_s k_g`` (1/s) for a motor of known
    /// ``back_emf_per_speed`` K_s k_g (V·s/rad, > 0).
    fn friction_rate(&self, back_emf_per_speed: f64) -> PyResult<PyEstimate> {
        Ok(PyEstimate(
            self.0
                .friction_rate(back_emf_per_speed)
                .map_err(CoreError)?,
        ))
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "MotorFit", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        let f = &self.0;
        let est = |e: Estimate| PyEstimate(e).__repr__();
        repr(
            "MotorFit",
            &[
                ("k1", est(f.k1)),
                ("k2", est(f.k2)),
                ("initial_speed", est(f.initial_speed)),
                ("bias", repr_option(f.bias, est)),
                ("residual_rms", format!("{:?}", f.residual_rms)),
                ("samples", f.samples.to_string()),
            ],
        )
    }
}

/// Fit k1, k2 (and a constant ``bias`` when ``fit_bias``) of
/// ``omega' = -k2 omega + k1 e - bias`` (notes §2, eq. (8)) to logged ``times`` (s,
/// strictly increasing, uneven spacing allowed), ``voltages`` (V, held from each time
/// to the next) and measured output-shaft ``speeds`` (rad/s), by output-error least
/// squares on the exact zero-order-hold model.
#[pyfunction]
#[pyo3(signature = (times, voltages, speeds, *, fit_bias = false))]
fn identify_motor(
    py: Python<'_>,
    times: &Bound<'_, PyAny>,
    voltages: &Bound<'_, PyAny>,
    speeds: &Bound<'_, PyAny>,
    fit_bias: bool,
) -> PyResult<PyMotorFit> {
    let t = float_vec(times, "times")?;
    let e = float_vec(voltages, "voltages")?;
    let w = float_vec(speeds, "speeds")?;
    detached(py, || identification::identify_motor(&t, &e, &w, fit_bias)).map(PyMotorFit)
}

/// Fit a step response: ``speeds`` (rad/s) at ``times`` (s) after ``step_voltage``
/// (V, non-zero) was applied from ``times[0]`` on (initial speed fitted). The result's
/// ``time_constant`` and ``dc_gain`` are the step response's two figures.
#[pyfunction]
#[pyo3(signature = (times, speeds, step_voltage))]
fn fit_step_response(
    py: Python<'_>,
    times: &Bound<'_, PyAny>,
    speeds: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::convert::named::step_voltage)] step_voltage: f64,
) -> PyResult<PyMotorFit> {
    let t = float_vec(times, "times")?;
    let w = float_vec(speeds, "speeds")?;
    detached(py, || {
        identification::fit_step_response(&t, &w, step_voltage)
    })
    .map(PyMotorFit)
}

/// A dead band found by ``calibrate_speed_map``: the measured duties (percent)
/// between which the wheel did not turn.
#[pyclass(frozen, eq, module = "diffdrive", name = "DeadBand")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyDeadBand(pub DeadBand);

#[pymethods]
impl PyDeadBand {
    /// Lowest duty of the band, percent.
    #[getter]
    fn lower_duty(&self) -> f64 {
        self.0.lower_duty
    }
    /// Highest duty of the band, percent.
    #[getter]
    fn upper_duty(&self) -> f64 {
        self.0.upper_duty
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "DeadBand", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        format!(
            "DeadBand(lower_duty={:?}, upper_duty={:?})",
            self.0.lower_duty, self.0.upper_duty
        )
    }
}

/// Saturation found by ``calibrate_speed_map``: from ``duty`` (percent) on, towards
/// ±100, the speed stays at ``speed`` (rad/s) within the tolerance.
#[pyclass(frozen, eq, module = "diffdrive", name = "SpeedSaturation")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PySpeedSaturation(pub SpeedSaturation);

#[pymethods]
impl PySpeedSaturation {
    /// The first duty on the plateau, percent.
    #[getter]
    fn duty(&self) -> f64 {
        self.0.duty
    }
    /// The speed measured there, rad/s.
    #[getter]
    fn speed(&self) -> f64 {
        self.0.speed
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "SpeedSaturation", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        format!(
            "SpeedSaturation(duty={:?}, speed={:?})",
            self.0.duty, self.0.speed
        )
    }
}

/// The result of ``calibrate_speed_map`` (notes §9 A2): the invertible ``SpeedMap``,
/// the averaged samples, and the dead band and saturations found.
#[pyclass(frozen, eq, module = "diffdrive", name = "SpeedCalibration")]
#[derive(Debug, Clone, PartialEq)]
pub struct PySpeedCalibration(pub SpeedCalibration);

#[pymethods]
impl PySpeedCalibration {
    /// ``f(d)`` on its invertible part, for ``UavDrive``.
    #[getter]
    fn speed_map(&self) -> PySpeedMap {
        PySpeedMap(self.0.speed_map.clone())
    }
    /// The distinct measured duties in increasing order, percent.
    #[getter]
    fn duties<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.duties)
    }
    /// The mean measured speed at each duty, rad/s.
    #[getter]
    fn speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.speeds)
    }
    /// The dead band around d = 0, or ``None``.
    #[getter]
    fn dead_band(&self) -> Option<PyDeadBand> {
        self.0.dead_band.map(PyDeadBand)
    }
    /// Saturation towards d = +100, or ``None``.
    #[getter]
    fn positive_saturation(&self) -> Option<PySpeedSaturation> {
        self.0.positive_saturation.map(PySpeedSaturation)
    }
    /// Saturation towards d = -100, or ``None``.
    #[getter]
    fn negative_saturation(&self) -> Option<PySpeedSaturation> {
        self.0.negative_saturation.map(PySpeedSaturation)
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "SpeedCalibration", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        let c = &self.0;
        let band = |b: DeadBand| PyDeadBand(b).__repr__();
        let sat = |s: SpeedSaturation| PySpeedSaturation(s).__repr__();
        repr(
            "SpeedCalibration",
            &[
                ("duties", format!("<{} distinct>", c.duties.len())),
                ("dead_band", repr_option(c.dead_band, band)),
                (
                    "positive_saturation",
                    repr_option(c.positive_saturation, sat),
                ),
                (
                    "negative_saturation",
                    repr_option(c.negative_saturation, sat),
                ),
            ],
        )
    }
}

/// Build the UAV emulator's speed map ``f(d)`` (notes §9 A2, eq. (15)) from measured
/// ``duties`` (percent, within ±100, any order, repeats averaged) and steady wheel
/// ``speeds`` (rad/s); ``speed_tolerance`` (rad/s, > 0) is the speed the measurement
/// cannot tell from zero or from a plateau. ``ParameterError`` when the averaged
/// speeds are not monotone outside the dead band and the plateaus.
#[pyfunction]
#[pyo3(signature = (duties, speeds, *, speed_tolerance))]
fn calibrate_speed_map(
    py: Python<'_>,
    duties: &Bound<'_, PyAny>,
    speeds: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::convert::named::speed_tolerance)] speed_tolerance: f64,
) -> PyResult<PySpeedCalibration> {
    let d = float_vec(duties, "duties")?;
    let w = float_vec(speeds, "speeds")?;
    detached(py, || {
        identification::calibrate_speed_map(&d, &w, speed_tolerance)
    })
    .map(PySpeedCalibration)
}

// ---------------------------------------------------------------------------------
// Energy (notes §4 with §2, §3)
// ---------------------------------------------------------------------------------

/// Instantaneous electrical power of one motor (notes §2): fields are floats for
/// scalar inputs, arrays of the broadcast shape otherwise.
#[pyclass(frozen, module = "diffdrive", name = "WheelPower")]
pub struct PyWheelPower {
    current: Py<PyAny>,
    electrical: Py<PyAny>,
    copper_loss: Py<PyAny>,
    back_emf: Py<PyAny>,
}

impl PyWheelPower {
    fn from_elementwise(result: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (current, electrical, copper_loss, back_emf) = result.extract()?;
        Ok(Self {
            current,
            electrical,
            copper_loss,
            back_emf,
        })
    }
}

impl PyWheelPower {
    fn values(&self) -> [&Py<PyAny>; 4] {
        [
            &self.current,
            &self.electrical,
            &self.copper_loss,
            &self.back_emf,
        ]
    }
}

fn power_row(p: WheelPower) -> [f64; 4] {
    [p.current, p.electrical, p.copper_loss, p.back_emf]
}

#[pymethods]
impl PyWheelPower {
    /// Armature current i, A (averaged over the period under PWM).
    #[getter]
    fn current(&self, py: Python<'_>) -> Py<PyAny> {
        self.current.clone_ref(py)
    }
    /// Electrical power at the terminals e i, W (negative when energy flows back).
    #[getter]
    fn electrical(&self, py: Python<'_>) -> Py<PyAny> {
        self.electrical.clone_ref(py)
    }
    /// Copper loss i² R, W.
    #[getter]
    fn copper_loss(&self, py: Python<'_>) -> Py<PyAny> {
        self.copper_loss.clone_ref(py)
    }
    /// Power converted at the back-EMF K_s k_g omega i, W.
    #[getter]
    fn back_emf(&self, py: Python<'_>) -> Py<PyAny> {
        self.back_emf.clone_ref(py)
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "WheelPower", Pickle::state(self, py)?)
    }
    /// Equal when every field is (``numpy.array_equal``: same shape and values, NaN
    /// unequal, as for floats).
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = other.py();
        let Ok(other) = other.cast::<PyWheelPower>() else {
            return Ok(py.NotImplemented());
        };
        let other = other.get();
        let equal = py.import("numpy")?.getattr("array_equal")?;
        for (a, b) in self.values().iter().zip(other.values()) {
            if !equal.call1((a, b))?.is_truthy()? {
                return false.into_py_any(py);
            }
        }
        true.into_py_any(py)
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let show = |v: &Py<PyAny>| -> PyResult<String> { Ok(v.bind(py).repr()?.to_string()) };
        Ok(repr(
            "WheelPower",
            &[
                ("current", show(&self.current)?),
                ("electrical", show(&self.electrical)?),
                ("copper_loss", show(&self.copper_loss)?),
                ("back_emf", show(&self.back_emf)?),
            ],
        ))
    }
}

/// Electrical power of ``motor`` (``DcMotor``) at terminal ``voltage`` (V) and
/// output-shaft ``speed`` (rad/s): ``i = (e - K_s k_g omega)/R``,
/// ``P = e i = i² R + K_s k_g omega i`` (notes §2, eq. (3)–(5)). Broadcasts.
#[pyfunction]
fn wheel_power<'py>(
    py: Python<'py>,
    motor: &Bound<'py, PyDcMotor>,
    voltage: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
) -> PyResult<PyWheelPower> {
    let m = motor.get().0;
    let result = try_elementwise(
        py,
        [(voltage, "voltage"), (speed, "speed")],
        move |[e, w]| {
            let e = diffdrive_core::error::check::finite("voltage", e)?;
            let w = diffdrive_core::error::check::finite("speed", w)?;
            Ok(power_row(energy::wheel_power(&m, e, w)))
        },
    )?;
    PyWheelPower::from_elementwise(&result)
}

/// Battery power of a PWM-driven motor (``PwmMotor``, notes §3) at ``duty``
/// (percent) and output-shaft ``speed`` (rad/s), averaged over a switching period:
/// pulsed current makes the copper loss ``100/|d|`` times that of the averaged
/// voltage. Broadcasts.
#[pyfunction]
fn pwm_wheel_power<'py>(
    py: Python<'py>,
    drive: &Bound<'py, PyPwmMotor>,
    duty: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
) -> PyResult<PyWheelPower> {
    let d = drive.get().0;
    let result = try_elementwise(py, [(duty, "duty"), (speed, "speed")], move |[u, w]| {
        Ok(power_row(energy::pwm_wheel_power(&d, u, w)?))
    })?;
    PyWheelPower::from_elementwise(&result)
}

/// Energies of one motor over a time series, J.
#[pyclass(frozen, eq, module = "diffdrive", name = "WheelEnergy")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyWheelEnergy(pub WheelEnergy);

#[pymethods]
impl PyWheelEnergy {
    /// Net electrical energy ∫ e i dt, J (energy returned counts negative).
    #[getter]
    fn electrical(&self) -> f64 {
        self.0.electrical
    }
    /// Energy drawn from the supply ∫ max(e i, 0) dt, J.
    #[getter]
    fn drawn(&self) -> f64 {
        self.0.drawn
    }
    /// Copper loss ∫ i² R dt, J.
    #[getter]
    fn copper_loss(&self) -> f64 {
        self.0.copper_loss
    }
    /// Energy converted at the back-EMF, J.
    #[getter]
    fn back_emf(&self) -> f64 {
        self.0.back_emf
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "WheelEnergy", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        let e = &self.0;
        format!(
            "WheelEnergy(electrical={:?}, drawn={:?}, copper_loss={:?}, back_emf={:?})",
            e.electrical, e.drawn, e.copper_loss, e.back_emf
        )
    }
}

/// Energy of ``motor`` (``DcMotor``) over a time series: output-shaft ``speeds``
/// (rad/s) at ``times`` (s, strictly increasing, n ≥ 2) and terminal ``voltages``
/// (V), n - 1 of them, each held over its step (a rollout's shapes). Trapezoid rule on
/// each zero-order-hold step.
#[pyfunction]
fn wheel_energy(
    py: Python<'_>,
    motor: &Bound<'_, PyDcMotor>,
    times: &Bound<'_, PyAny>,
    speeds: &Bound<'_, PyAny>,
    voltages: &Bound<'_, PyAny>,
) -> PyResult<PyWheelEnergy> {
    let m = motor.get().0;
    let t = float_vec(times, "times")?;
    let w = float_vec(speeds, "speeds")?;
    let e = float_vec(voltages, "voltages")?;
    detached(py, || energy::wheel_energy(&m, &t, &w, &e)).map(PyWheelEnergy)
}

/// Battery life for a repeated mission (notes §4: ``T = V · Ah / P̄``).
#[pyclass(frozen, eq, module = "diffdrive", name = "BatteryLife")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyBatteryLife(pub BatteryLife);

#[pymethods]
impl PyBatteryLife {
    /// Hours until the battery is empty.
    #[getter]
    fn hours(&self) -> f64 {
        self.0.hours
    }
    /// How many times the mission can be run (fractional).
    #[getter]
    fn missions(&self) -> f64 {
        self.0.missions
    }
    /// The mission's mean power, W.
    #[getter]
    fn mean_power(&self) -> f64 {
        self.0.mean_power
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "BatteryLife", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        let l = &self.0;
        format!(
            "BatteryLife(hours={:?}, missions={:?}, mean_power={:?})",
            l.hours, l.missions, l.mean_power
        )
    }
}

/// Battery life side by side: the notes' ``μ m g v̄`` figure, the rolling-resistance
/// work along the path, and the motors' electrical draw.
#[pyclass(frozen, eq, module = "diffdrive", name = "EnergyComparison")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyEnergyComparison(pub EnergyComparison);

#[pymethods]
impl PyEnergyComparison {
    /// From the notes' ``μ m g v̄`` at the mission's mean speed.
    #[getter]
    fn notes(&self) -> PyBatteryLife {
        PyBatteryLife(self.0.notes)
    }
    /// From the rolling-resistance work along the path (both wheels).
    #[getter]
    fn rolling_resistance(&self) -> PyBatteryLife {
        PyBatteryLife(self.0.rolling_resistance)
    }
    /// From the electrical energy drawn by both motors (copper losses included).
    #[getter]
    fn electrical(&self) -> PyBatteryLife {
        PyBatteryLife(self.0.electrical)
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "EnergyComparison", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        let c = &self.0;
        format!(
            "EnergyComparison(notes={:.4} h, rolling_resistance={:.4} h, electrical={:.4} h)",
            c.notes.hours, c.rolling_resistance.hours, c.electrical.hours
        )
    }
}

/// Energies of a differential-drive robot over a trajectory (notes §4 against §2),
/// from ``trajectory_energy``.
#[pyclass(frozen, eq, module = "diffdrive", name = "TrajectoryEnergy")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyTrajectoryEnergy(pub TrajectoryEnergy);

#[pymethods]
impl PyTrajectoryEnergy {
    /// Duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.0.duration
    }
    /// Distance rolled by the centre ∫ |v| dt, m.
    #[getter]
    fn distance(&self) -> f64 {
        self.0.distance
    }
    /// The right motor's energies.
    #[getter]
    fn right(&self) -> PyWheelEnergy {
        PyWheelEnergy(self.0.right)
    }
    /// The left motor's energies.
    #[getter]
    fn left(&self) -> PyWheelEnergy {
        PyWheelEnergy(self.0.left)
    }
    /// Work against rolling resistance along the path (half the weight per wheel), J.
    #[getter]
    fn rolling_resistance(&self) -> f64 {
        self.0.rolling_resistance
    }
    /// The notes' estimate ``μ m g v̄ · duration`` for the same mission, J.
    #[getter]
    fn notes_estimate(&self) -> f64 {
        self.0.notes_estimate
    }
    /// Net electrical energy of both motors, J.
    #[getter]
    fn electrical(&self) -> f64 {
        self.0.electrical()
    }
    /// Electrical energy drawn by both motors with nothing recovered, J.
    #[getter]
    fn drawn(&self) -> f64 {
        self.0.drawn()
    }
    /// Copper loss of both motors, J.
    #[getter]
    fn copper_loss(&self) -> f64 {
        self.0.copper_loss()
    }
    /// Mean electrical power drawn, W.
    #[getter]
    fn mean_drawn_power(&self) -> f64 {
        self.0.mean_drawn_power()
    }
    /// Battery life of ``battery`` with this trajectory as a repeated mission, three
    /// ways; ``ParameterError`` when an estimate is zero (the robot did not move).
    fn compare(&self, battery: &Bound<'_, PyBattery>) -> PyResult<PyEnergyComparison> {
        Ok(PyEnergyComparison(
            self.0.compare(&battery.get().0).map_err(CoreError)?,
        ))
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "TrajectoryEnergy", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        let e = &self.0;
        format!(
            "TrajectoryEnergy(duration={:?}, distance={:?}, drawn={:?}, copper_loss={:?}, \
             rolling_resistance={:?}, notes_estimate={:?})",
            e.duration,
            e.distance,
            e.drawn(),
            e.copper_loss(),
            e.rolling_resistance,
            e.notes_estimate
        )
    }
}

/// Energies of a robot over a trajectory: ``times`` (s, strictly increasing, n ≥ 2),
/// ``states`` shape (n, 5) ``(x, y, psi, omega_r, omega_l)`` (the ``CoupledDrive``
/// state) and ``inputs`` shape (n - 1, 2) ``(e_r, e_l)`` (V) held over each step;
/// ``right_motor``/``left_motor`` (``DcMotor``) give the electrical side,
/// ``wheel_radius`` (m, > 0) and ``loss`` (``RollingResistance``) the mechanical one.
#[pyfunction]
#[pyo3(signature = (*, right_motor, left_motor, wheel_radius, loss, times, states, inputs))]
#[allow(clippy::too_many_arguments)]
fn trajectory_energy(
    py: Python<'_>,
    right_motor: &Bound<'_, PyDcMotor>,
    left_motor: &Bound<'_, PyDcMotor>,
    #[pyo3(from_py_with = crate::convert::named::wheel_radius)] wheel_radius: f64,
    loss: &Bound<'_, PyRollingResistance>,
    times: &Bound<'_, PyAny>,
    states: &Bound<'_, PyAny>,
    inputs: &Bound<'_, PyAny>,
) -> PyResult<PyTrajectoryEnergy> {
    let (right, left, loss) = (right_motor.get().0, left_motor.get().0, loss.get().0);
    let t = float_vec(times, "times")?;
    let x = rows::<5>(states, "states")?;
    let u = rows::<2>(inputs, "inputs")?;
    detached(py, || {
        energy::trajectory_energy(&right, &left, wheel_radius, &loss, &t, &x, &u)
    })
    .map(PyTrajectoryEnergy)
}

/// Battery life when a mission costing ``mission_energy`` (J, > 0) over
/// ``mission_duration`` (s, > 0) is repeated until ``battery`` is empty (notes §4).
#[pyfunction]
fn battery_life(
    battery: &Bound<'_, PyBattery>,
    #[pyo3(from_py_with = crate::convert::named::mission_energy)] mission_energy: f64,
    #[pyo3(from_py_with = crate::convert::named::mission_duration)] mission_duration: f64,
) -> PyResult<PyBatteryLife> {
    Ok(PyBatteryLife(
        energy::battery_life(&battery.get().0, mission_energy, mission_duration)
            .map_err(CoreError)?,
    ))
}

// ---------------------------------------------------------------------------------
// PWM check (notes §3)
// ---------------------------------------------------------------------------------

/// Both PWM responses at every switching instant (from ``compare_pwm``).
#[pyclass(frozen, eq, module = "diffdrive", name = "PwmComparison")]
#[derive(Debug, Clone, PartialEq)]
pub struct PyPwmComparison(pub PwmComparison);

#[pymethods]
impl PyPwmComparison {
    /// Sample times, s.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.times)
    }
    /// Output-shaft speed under the switched waveform, rad/s.
    #[getter]
    fn switched<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.switched)
    }
    /// The averaged model's speed at the same times, rad/s.
    #[getter]
    fn averaged<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.0.averaged)
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "PwmComparison", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        format!("PwmComparison(<{} samples>)", self.0.times.len())
    }
}

/// Summary of a switched-versus-averaged PWM run (from ``check_pwm``).
#[pyclass(frozen, eq, module = "diffdrive", name = "PwmCheck")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyPwmCheck(pub PwmCheck);

#[pymethods]
impl PyPwmCheck {
    /// Command period T_1, s.
    #[getter]
    fn command_period(&self) -> f64 {
        self.0.command_period
    }
    /// Switching period T_2, s.
    #[getter]
    fn switching_period(&self) -> f64 {
        self.0.switching_period
    }
    /// Largest |omega_switched - omega_averaged| over the sampled instants, rad/s.
    #[getter]
    fn max_error(&self) -> f64 {
        self.0.max_error
    }
    /// When it occurred, s.
    #[getter]
    fn max_error_time(&self) -> f64 {
        self.0.max_error_time
    }
    /// Peak-to-peak of the error over the last command period, rad/s.
    #[getter]
    fn steady_ripple(&self) -> f64 {
        self.0.steady_ripple
    }
    /// Pickling (and `copy`): rebuilt from its fields by `_restore_result`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        reduced(py, "PwmCheck", Pickle::state(self, py)?)
    }
    fn __repr__(&self) -> String {
        let c = &self.0;
        format!(
            "PwmCheck(command_period={:?}, switching_period={:?}, max_error={:?}, \
             max_error_time={:?}, steady_ripple={:?})",
            c.command_period, c.switching_period, c.max_error, c.max_error_time, c.steady_ripple
        )
    }
}

/// Both responses of ``drive`` (``PwmMotor``) to ``duties`` (percent, one per command
/// period) from ``initial_speed`` (rad/s), switched by ``waveform`` (``SwitchedPwm``)
/// and averaged, sampled at every switching instant.
#[pyfunction]
fn compare_pwm(
    py: Python<'_>,
    drive: &Bound<'_, PyPwmMotor>,
    waveform: &Bound<'_, PySwitchedPwm>,
    #[pyo3(from_py_with = crate::convert::named::initial_speed)] initial_speed: f64,
    duties: &Bound<'_, PyAny>,
) -> PyResult<PyPwmComparison> {
    let (d, w) = (drive.get().0, waveform.get().0);
    let duties = float_vec(duties, "duties")?;
    detached(py, || {
        pwm_check::compare_pwm(&d, &w, initial_speed, &duties)
    })
    .map(PyPwmComparison)
}

/// The largest error and the steady ripple of the switched waveform against the
/// averaged model (arguments as ``compare_pwm``).
#[pyfunction]
fn check_pwm(
    py: Python<'_>,
    drive: &Bound<'_, PyPwmMotor>,
    waveform: &Bound<'_, PySwitchedPwm>,
    #[pyo3(from_py_with = crate::convert::named::initial_speed)] initial_speed: f64,
    duties: &Bound<'_, PyAny>,
) -> PyResult<PyPwmCheck> {
    let (d, w) = (drive.get().0, waveform.get().0);
    let duties = float_vec(duties, "duties")?;
    detached(py, || pwm_check::check_pwm(&d, &w, initial_speed, &duties)).map(PyPwmCheck)
}

/// The largest switching period ``T_2 = command_period / n`` (whole n ≥ 1) whose
/// ``check_pwm`` error stays within ``error_bound`` (rad/s, > 0), with its check.
#[pyfunction]
#[pyo3(signature = (drive, command_period, initial_speed, duties, *, error_bound))]
fn largest_switching_period(
    py: Python<'_>,
    drive: &Bound<'_, PyPwmMotor>,
    #[pyo3(from_py_with = crate::convert::named::command_period)] command_period: f64,
    #[pyo3(from_py_with = crate::convert::named::initial_speed)] initial_speed: f64,
    duties: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::convert::named::error_bound)] error_bound: f64,
) -> PyResult<PyPwmCheck> {
    let d = drive.get().0;
    let duties = float_vec(duties, "duties")?;
    detached(py, || {
        pwm_check::largest_switching_period(&d, command_period, initial_speed, &duties, error_bound)
    })
    .map(PyPwmCheck)
}

// ---------------------------------------------------------------------------------
// Pickling, copy and deepcopy of the result classes
// ---------------------------------------------------------------------------------

/// What `__reduce__` returns: `_restore_result` and its arguments `(class, state)`.
type Reduced<'py> = (Bound<'py, PyAny>, (&'static str, Bound<'py, PyTuple>));

fn reduced<'py>(
    py: Python<'py>,
    class: &'static str,
    state: Bound<'py, PyTuple>,
) -> PyResult<Reduced<'py>> {
    let restore = py
        .import(pyo3::intern!(py, "diffdrive._diffdrive"))?
        .getattr(pyo3::intern!(py, "_restore_result"))?;
    Ok((restore, (class, state)))
}

/// A result class's fields as a tuple of plain Python values (floats, ints, tuples,
/// `None`, the models' own picklable classes), and back.
trait Pickle: Sized {
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>>;
    fn restore(state: &Bound<'_, PyTuple>) -> PyResult<Self>;
}

fn estimate_from(pair: (f64, f64)) -> Estimate {
    Estimate {
        value: pair.0,
        standard_error: pair.1,
    }
}

fn estimate_pair(e: Estimate) -> (f64, f64) {
    (e.value, e.standard_error)
}

/// [`Pickle`] for a wrapper of a core struct whose fields are all `f64`.
macro_rules! pickle_floats {
    ($class:ident, $core:ident, [$($field:ident),+]) => {
        impl Pickle for $class {
            fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
                PyTuple::new(py, [$(self.0.$field),+])
            }
            fn restore(state: &Bound<'_, PyTuple>) -> PyResult<Self> {
                let ($($field,)+) = state.extract()?;
                Ok(Self($core { $($field),+ }))
            }
        }
    };
}

pickle_floats!(PyEstimate, Estimate, [value, standard_error]);
pickle_floats!(PyDeadBand, DeadBand, [lower_duty, upper_duty]);
pickle_floats!(PySpeedSaturation, SpeedSaturation, [duty, speed]);
pickle_floats!(
    PyWheelEnergy,
    WheelEnergy,
    [electrical, drawn, copper_loss, back_emf]
);
pickle_floats!(PyBatteryLife, BatteryLife, [hours, missions, mean_power]);
pickle_floats!(
    PyPwmCheck,
    PwmCheck,
    [
        command_period,
        switching_period,
        max_error,
        max_error_time,
        steady_ripple
    ]
);

impl Pickle for PyMotorFit {
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = &self.0;
        (
            estimate_pair(f.k1),
            estimate_pair(f.k2),
            estimate_pair(f.initial_speed),
            f.bias.map(estimate_pair),
            estimate_pair(f.time_constant),
            estimate_pair(f.dc_gain),
            f.residual_rms,
            f.samples,
            PyTuple::new(py, &f.covariance)?,
            (f.motor.k1(), f.motor.k2()),
        )
            .into_pyobject(py)
    }
    fn restore(state: &Bound<'_, PyTuple>) -> PyResult<Self> {
        #[allow(clippy::type_complexity)]
        let (
            k1,
            k2,
            initial_speed,
            bias,
            time_constant,
            dc_gain,
            residual_rms,
            samples,
            covariance,
            motor,
        ): (
            (f64, f64),
            (f64, f64),
            (f64, f64),
            Option<(f64, f64)>,
            (f64, f64),
            (f64, f64),
            f64,
            usize,
            Vec<f64>,
            (f64, f64),
        ) = state.extract()?;
        let motor =
            diffdrive_core::motor::FirstOrderMotor::new(motor.0, motor.1).map_err(CoreError)?;
        Ok(Self(MotorFit {
            k1: estimate_from(k1),
            k2: estimate_from(k2),
            initial_speed: estimate_from(initial_speed),
            bias: bias.map(estimate_from),
            time_constant: estimate_from(time_constant),
            dc_gain: estimate_from(dc_gain),
            residual_rms,
            samples,
            covariance,
            motor,
        }))
    }
}

impl Pickle for PySpeedCalibration {
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let c = &self.0;
        let pair = |a: f64, b: f64| (a, b);
        (
            PyTuple::new(py, c.speed_map.duties())?,
            PyTuple::new(py, c.speed_map.speeds())?,
            PyTuple::new(py, &c.duties)?,
            PyTuple::new(py, &c.speeds)?,
            c.dead_band.map(|b| pair(b.lower_duty, b.upper_duty)),
            c.positive_saturation.map(|s| pair(s.duty, s.speed)),
            c.negative_saturation.map(|s| pair(s.duty, s.speed)),
        )
            .into_pyobject(py)
    }
    fn restore(state: &Bound<'_, PyTuple>) -> PyResult<Self> {
        #[allow(clippy::type_complexity)]
        let (map_duties, map_speeds, duties, speeds, dead_band, positive, negative): (
            Vec<f64>,
            Vec<f64>,
            Vec<f64>,
            Vec<f64>,
            Option<(f64, f64)>,
            Option<(f64, f64)>,
            Option<(f64, f64)>,
        ) = state.extract()?;
        let samples: Vec<(f64, f64)> = map_duties.into_iter().zip(map_speeds).collect();
        let saturation = |(duty, speed)| SpeedSaturation { duty, speed };
        Ok(Self(SpeedCalibration {
            speed_map: diffdrive_core::uav::SpeedMap::new(&samples).map_err(CoreError)?,
            duties,
            speeds,
            dead_band: dead_band.map(|(lower_duty, upper_duty)| DeadBand {
                lower_duty,
                upper_duty,
            }),
            positive_saturation: positive.map(saturation),
            negative_saturation: negative.map(saturation),
        }))
    }
}

impl Pickle for PyWheelPower {
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.values().map(|v| v.bind(py)))
    }
    fn restore(state: &Bound<'_, PyTuple>) -> PyResult<Self> {
        let (current, electrical, copper_loss, back_emf) = state.extract()?;
        Ok(Self {
            current,
            electrical,
            copper_loss,
            back_emf,
        })
    }
}

impl Pickle for PyEnergyComparison {
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let c = &self.0;
        PyTuple::new(
            py,
            [c.notes, c.rolling_resistance, c.electrical]
                .map(|life| PyBatteryLife(life).state(py))
                .into_iter()
                .collect::<PyResult<Vec<_>>>()?,
        )
    }
    fn restore(state: &Bound<'_, PyTuple>) -> PyResult<Self> {
        let (notes, rolling_resistance, electrical): (
            Bound<'_, PyTuple>,
            Bound<'_, PyTuple>,
            Bound<'_, PyTuple>,
        ) = state.extract()?;
        Ok(Self(EnergyComparison {
            notes: PyBatteryLife::restore(&notes)?.0,
            rolling_resistance: PyBatteryLife::restore(&rolling_resistance)?.0,
            electrical: PyBatteryLife::restore(&electrical)?.0,
        }))
    }
}

impl Pickle for PyTrajectoryEnergy {
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let e = &self.0;
        (
            e.duration,
            e.distance,
            PyWheelEnergy(e.right).state(py)?,
            PyWheelEnergy(e.left).state(py)?,
            e.rolling_resistance,
            e.notes_estimate,
        )
            .into_pyobject(py)
    }
    fn restore(state: &Bound<'_, PyTuple>) -> PyResult<Self> {
        let (duration, distance, right, left, rolling_resistance, notes_estimate): (
            f64,
            f64,
            Bound<'_, PyTuple>,
            Bound<'_, PyTuple>,
            f64,
            f64,
        ) = state.extract()?;
        Ok(Self(TrajectoryEnergy {
            duration,
            distance,
            right: PyWheelEnergy::restore(&right)?.0,
            left: PyWheelEnergy::restore(&left)?.0,
            rolling_resistance,
            notes_estimate,
        }))
    }
}

impl Pickle for PyPwmComparison {
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let c = &self.0;
        (
            PyTuple::new(py, &c.times)?,
            PyTuple::new(py, &c.switched)?,
            PyTuple::new(py, &c.averaged)?,
        )
            .into_pyobject(py)
    }
    fn restore(state: &Bound<'_, PyTuple>) -> PyResult<Self> {
        let (times, switched, averaged) = state.extract()?;
        Ok(Self(PwmComparison {
            times,
            switched,
            averaged,
        }))
    }
}

/// Rebuild a result object from `__reduce__`'s `(class, state)`: what `pickle`,
/// `copy.copy` and `copy.deepcopy` call. Not meant to be called directly.
#[pyfunction]
fn _restore_result(py: Python<'_>, name: &str, state: &Bound<'_, PyTuple>) -> PyResult<Py<PyAny>> {
    fn new<T: Pickle + pyo3::PyClass + Into<pyo3::PyClassInitializer<T>>>(
        py: Python<'_>,
        state: &Bound<'_, PyTuple>,
    ) -> PyResult<Py<PyAny>> {
        Ok(Bound::new(py, T::restore(state)?)?.into_any().unbind())
    }
    match name {
        "Estimate" => new::<PyEstimate>(py, state),
        "MotorFit" => new::<PyMotorFit>(py, state),
        "DeadBand" => new::<PyDeadBand>(py, state),
        "SpeedSaturation" => new::<PySpeedSaturation>(py, state),
        "SpeedCalibration" => new::<PySpeedCalibration>(py, state),
        "WheelPower" => new::<PyWheelPower>(py, state),
        "WheelEnergy" => new::<PyWheelEnergy>(py, state),
        "BatteryLife" => new::<PyBatteryLife>(py, state),
        "EnergyComparison" => new::<PyEnergyComparison>(py, state),
        "TrajectoryEnergy" => new::<PyTrajectoryEnergy>(py, state),
        "PwmComparison" => new::<PyPwmComparison>(py, state),
        "PwmCheck" => new::<PyPwmCheck>(py, state),
        "SaturationReport" => {
            let (saturated, first_saturated) = state.extract()?;
            let report = diffdrive_core::pwm::SaturationReport {
                saturated,
                first_saturated,
            };
            Ok(Bound::new(py, crate::pwm::PySaturationReport(report))?
                .into_any()
                .unbind())
        }
        _ => Err(PyValueError::new_err(format!(
            "`name`: {name:?} is not a diffdrive result class"
        ))),
    }
}
