//! A user's own model (`diffdrive.Model`, a Python function vectorised over robots)
//! and controller (any callable `controller(t, states) -> inputs`), seen by the core
//! as a [`BatchDynamics`] and a [`Policy`]. The binding only moves arrays between
//! NumPy and the core and keeps the Python exception raised inside; the integration,
//! the hold, the checks and the recording are the core's.

use diffdrive_core::batch::{self, BatchDynamics};
use diffdrive_core::policy::{Exchange, Policy};
use diffdrive_core::{Error, Result as CoreResult};
use numpy::{PyArray, PyArray2, PyArrayMethods, PyUntypedArrayMethods, npyffi};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{float_array, ready_float_array, shape_str};
use crate::error::CoreError;
use crate::integrate::{jacobian_arrays, rows_of};

/// A new read-only `(rows, cols)` float64 array and its data, the elements not
/// yet written.
///
/// # Safety
/// The caller writes every element through the returned pointer before any
/// Python code can read the array.
unsafe fn frozen_uninit<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
) -> (Bound<'py, PyArray2<f64>>, *mut f64) {
    // SAFETY: the caller's contract.
    let array = unsafe { PyArray2::<f64>::new(py, [rows, cols], false) };
    let data = array.data();
    // Cleared through the C struct's flags: no Python attribute lookups per call.
    drop(array.readwrite().make_nonwriteable());
    (array, data)
}

/// A read-only `(rows, cols)` float64 array holding a copy of `values`.
fn frozen_array<'py>(
    py: Python<'py>,
    values: &[f64],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyAny>> {
    assert_eq!(
        values.len(),
        rows * cols,
        "a ({rows}, {cols}) array's values"
    );
    // SAFETY: every element is written just below, before Python can see the array.
    let (array, data) = unsafe { frozen_uninit(py, rows, cols) };
    // SAFETY: `data` holds `rows · cols` elements of a new allocation, distinct
    // from `values`, which holds as many.
    unsafe { std::ptr::copy_nonoverlapping(values.as_ptr(), data, values.len()) };
    Ok(array.into_any())
}

/// Copy a callable's result of shape `(rows, cols)` into `out`, or explain; `what`
/// names the result in an error (built only then: a controller is called every
/// step).
fn take_result(
    result: &Bound<'_, PyAny>,
    what: impl Fn() -> String,
    rows: usize,
    cols: usize,
    out: &mut [f64],
) -> PyResult<()> {
    let array = match ready_float_array(result, true) {
        Some(array) => array,
        None => {
            let what = what();
            float_array(result, &what, true).map_err(|e| {
                PyTypeError::new_err(format!(
                    "{what} must be array-like of float64 with shape ({rows}, {cols}): {e}"
                ))
            })?
        }
    };
    let shape = array.shape().to_vec();
    if !result_fits(&shape, rows, cols) {
        return Err(PyValueError::new_err(format!(
            "{} has shape {}, expected ({rows}, {cols})",
            what(),
            shape_str(&shape)
        )));
    }
    out.copy_from_slice(array.readonly().as_slice()?);
    Ok(())
}

/// A model defined by a Python function of every robot's state and input,
/// ``derivative(states, inputs) -> derivatives`` with ``states`` (N, nx),
/// ``inputs`` (N, nu) and the result (N, nx) (state units per second), vectorised
/// over robots with NumPy. It works wherever a built-in model does: ``rollout``,
/// ``rollout_closed_loop``, ``step``, ``linearize``, with ``method="rk4"`` or
/// ``"euler"`` (no closed form is known for it); the function is called once per
/// integrator stage for all robots (4 calls per RK4 step).
///
/// Args:
///     derivative: the callable. It receives read-only float64 arrays; a result of
///         another shape, a non-numeric result or an exception stops the caller
///         (the exception propagates with its traceback).
///     state_size: nx (>= 1).
///     input_size: nu (>= 0).
///     state_names, input_names, state_units, input_units: optional sequences of
///         str of lengths nx and nu (labels for plots); by default ``x0, x1, ...``,
///         ``u0, ...`` and empty units.
#[pyclass(frozen, module = "diffdrive", name = "Model")]
pub struct PyModel {
    derivative: Py<PyAny>,
    nx: usize,
    nu: usize,
    state_names: Vec<String>,
    input_names: Vec<String>,
    state_units: Vec<String>,
    input_units: Vec<String>,
}

fn labels(
    given: Option<Vec<String>>,
    len: usize,
    name: &str,
    default: impl Fn(usize) -> String,
) -> PyResult<Vec<String>> {
    match given {
        None => Ok((0..len).map(default).collect()),
        Some(v) if v.len() == len => Ok(v),
        Some(v) => Err(PyValueError::new_err(format!(
            "`{name}` has {} entries, expected {len}",
            v.len()
        ))),
    }
}

#[pymethods]
impl PyModel {
    #[new]
    #[pyo3(signature = (
        derivative, state_size, input_size, *,
        state_names = None, input_names = None, state_units = None, input_units = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        derivative: Bound<'_, PyAny>,
        state_size: i64,
        input_size: i64,
        state_names: Option<Vec<String>>,
        input_names: Option<Vec<String>>,
        state_units: Option<Vec<String>>,
        input_units: Option<Vec<String>>,
    ) -> PyResult<Self> {
        if !derivative.is_callable() {
            return Err(PyTypeError::new_err(format!(
                "`derivative` must be callable as derivative(states, inputs), got {}",
                crate::rollout::type_name(&derivative)
            )));
        }
        if !(1..=1 << 20).contains(&state_size) {
            return Err(PyValueError::new_err(format!(
                "`state_size` = {state_size} must be an integer in [1, 2^20]"
            )));
        }
        if !(0..=1 << 20).contains(&input_size) {
            return Err(PyValueError::new_err(format!(
                "`input_size` = {input_size} must be an integer in [0, 2^20]"
            )));
        }
        let (nx, nu) = (state_size as usize, input_size as usize);
        Ok(Self {
            derivative: derivative.unbind(),
            nx,
            nu,
            state_names: labels(state_names, nx, "state_names", |i| format!("x{i}"))?,
            input_names: labels(input_names, nu, "input_names", |i| format!("u{i}"))?,
            state_units: labels(state_units, nx, "state_units", |_| String::new())?,
            input_units: labels(input_units, nu, "input_units", |_| String::new())?,
        })
    }

    /// Number of states nx.
    #[getter(STATE_SIZE)]
    fn state_size(&self) -> usize {
        self.nx
    }
    /// Number of inputs nu.
    #[getter(INPUT_SIZE)]
    fn input_size(&self) -> usize {
        self.nu
    }
    /// Names of the state components.
    #[getter]
    fn state_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.state_names)
    }
    /// Names of the input components.
    #[getter]
    fn input_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.input_names)
    }
    /// Units of the state components (as given; empty strings by default).
    #[getter]
    fn state_units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.state_units)
    }
    /// Units of the input components (as given; empty strings by default).
    #[getter]
    fn input_units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.input_units)
    }
    /// The user's derivative function.
    #[getter]
    fn function(&self, py: Python<'_>) -> Py<PyAny> {
        self.derivative.clone_ref(py)
    }

    /// ``f(state, input)``: float64 array (nx,) for a state (nx,), or (N, nx) for
    /// states (N, nx) (the input (nu,) shared or (N, nu)).
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (x, u, n, batched) = self.arguments(state, input)?;
        let mut out = vec![0.0; n * self.nx];
        self.evaluate(py, &x, &u, &mut out)?;
        shaped(py, out, n, self.nx, batched)
    }

    /// The state after ``dt`` seconds (> 0) with the input held, by ``method``
    /// (``"rk4"``, default, or ``"euler"``): shapes as ``derivative``.
    #[pyo3(signature = (state, input, dt, method = "rk4"))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
        method: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let method = parse_method(method)?;
        let (mut x, u, n, batched) = self.arguments(state, input)?;
        let mut call = Call::new(py, self);
        let result = batch::step_batch(method, &mut call, &mut x, &u, dt);
        call.finish(result)?;
        shaped(py, x, n, self.nx, batched)
    }

    /// The Jacobians ``(A, B)`` at ``state`` and ``input`` by central differences
    /// (relative step about 6e-6 per component, all robots perturbed together:
    /// 2 (nx + nu) calls; good to about 1e-10 relative for a smooth function of unit
    /// scale), shapes as for the built-in models' ``linearize``.
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (x, u, n, batched) = self.arguments(state, input)?;
        let mut call = Call::new(py, self);
        let result = batch::linearize_batch(&mut call, &x, &u);
        let (a, b) = call.finish(result)?;
        let flat = |m: &[nalgebra::DMatrix<f64>]| -> Vec<f64> {
            m.iter()
                .flat_map(|m| m.transpose().iter().copied().collect::<Vec<_>>())
                .collect()
        };
        jacobian_arrays(py, flat(&a), flat(&b), n, self.nx, self.nu, batched)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "Model({}, state_size={}, input_size={})",
            self.derivative.bind(py).repr()?,
            self.nx,
            self.nu
        ))
    }

    /// Equal when the functions are equal (usually: the same object) and the sizes,
    /// names and units agree.
    fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(other) = other.cast::<PyModel>() else {
            return Ok(false);
        };
        let other = other.get();
        Ok(self.nx == other.nx
            && self.nu == other.nu
            && self.state_names == other.state_names
            && self.input_names == other.input_names
            && self.state_units == other.state_units
            && self.input_units == other.input_units
            && self.derivative.bind(py).eq(other.derivative.bind(py))?)
    }

    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        PyTuple::new(py, [self.derivative.bind(py).clone().into_any()])?.hash()
    }

    /// Pickling and copying rebuild the model from its function (which must itself
    /// pickle, e.g. a module-level function) and its sizes and labels.
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, pyo3::types::PyDict>)> {
        let args = PyTuple::new(
            py,
            [
                self.derivative.bind(py).clone(),
                self.nx.into_pyobject(py)?.into_any(),
                self.nu.into_pyobject(py)?.into_any(),
            ],
        )?;
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("state_names", self.state_names.clone())?;
        kwargs.set_item("input_names", self.input_names.clone())?;
        kwargs.set_item("state_units", self.state_units.clone())?;
        kwargs.set_item("input_units", self.input_units.clone())?;
        Ok((args, kwargs))
    }
}

/// `(values, rows, cols)` back into a `(cols,)` or `(rows, cols)` array.
fn shaped<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    rows: usize,
    cols: usize,
    batched: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let array = PyArray::from_vec(py, values);
    if batched {
        Ok(array.reshape([rows, cols])?.into_any())
    } else {
        Ok(array.into_any())
    }
}

/// `"rk4"` or `"euler"`.
pub fn parse_method(name: &str) -> PyResult<batch::Method> {
    match name {
        "rk4" => Ok(batch::Method::Rk4),
        "euler" => Ok(batch::Method::Euler),
        "exact" => Err(PyValueError::new_err(
            "method \"exact\" is not available for a user Model (no closed form is known); \
             use \"rk4\" or \"euler\"",
        )),
        other => Err(PyValueError::new_err(format!(
            "unknown method {other:?}; expected \"rk4\" or \"euler\""
        ))),
    }
}

impl PyModel {
    /// Number of states and inputs.
    pub fn sizes(&self) -> (usize, usize) {
        (self.nx, self.nu)
    }

    fn arguments(
        &self,
        state: &Bound<'_, PyAny>,
        input: &Bound<'_, PyAny>,
    ) -> PyResult<(Vec<f64>, Vec<f64>, usize, bool)> {
        let (x, n, batched) = rows_of(state, "state", self.nx)?;
        let (u, rows, u_batched) = rows_of(input, "input", self.nu)?;
        let u = if rows == n {
            u
        } else if rows == 1 {
            u.repeat(n)
        } else {
            return Err(PyValueError::new_err(format!(
                "`input` has {rows} rows but `state` has {n}: give one input or one per state"
            )));
        };
        Ok((x, u, n, batched || u_batched))
    }

    /// One call of the user's function on `N` robots.
    fn evaluate(&self, py: Python<'_>, x: &[f64], u: &[f64], out: &mut [f64]) -> PyResult<()> {
        let n = x.len() / self.nx;
        let states = frozen_array(py, x, n, self.nx)?;
        let inputs = frozen_array(py, u, n, self.nu)?;
        let result = self.derivative.bind(py).call1((states, inputs))?;
        take_result(&result, || "the model's derivative".into(), n, self.nx, out)
    }
}

/// A [`PyModel`] as the core's [`BatchDynamics`], keeping the first Python
/// exception for the caller.
pub struct Call<'a, 'py> {
    py: Python<'py>,
    model: &'a PyModel,
    error: Option<PyErr>,
}

impl<'a, 'py> Call<'a, 'py> {
    /// The model, called with the GIL held (`py`).
    pub fn new(py: Python<'py>, model: &'a PyModel) -> Self {
        Self {
            py,
            model,
            error: None,
        }
    }
    /// The core's result, or the Python exception that caused its error.
    pub fn finish<T>(self, result: CoreResult<T>) -> PyResult<T> {
        match (result, self.error) {
            (Ok(v), _) => Ok(v),
            (Err(_), Some(e)) => Err(e),
            (Err(e), None) => Err(CoreError(e).into()),
        }
    }
}

impl BatchDynamics for Call<'_, '_> {
    fn state_size(&self) -> usize {
        self.model.nx
    }
    fn input_size(&self) -> usize {
        self.model.nu
    }
    fn derivatives(&mut self, x: &[f64], u: &[f64], out: &mut [f64]) -> CoreResult<()> {
        self.model.evaluate(self.py, x, u, out).map_err(|e| {
            let message = e.to_string();
            self.error.get_or_insert(e);
            Error::Callback {
                what: "model",
                step: 0,
                message,
            }
        })
    }
}

/// Run `work`, which calls into Python many times through [`Python::attach`] (a
/// [`CallPolicy`]'s loop), with this thread's Python thread state kept for the
/// whole of it, the GIL released. On a thread Python did not start (the rollout's
/// worker, a pool thread) each `attach` would otherwise create a thread state and
/// delete it again, mapping and unmapping its frame stack every call.
pub fn keep_thread_state<T: Send>(work: impl FnOnce() -> T + Send) -> T {
    Python::attach(|py| py.detach(work))
}

/// A Python callable ``controller(t, states) -> inputs`` as the core's [`Policy`]:
/// ``states`` a read-only (N, nx) float64 array, the result (N, nu). The GIL is
/// taken for the call only; pending signals (Ctrl-C) are checked before each call.
///
/// Python runs signal handlers on its main thread only. When the loop runs on a
/// worker thread while the main thread watches for signals (large rollouts), the
/// policy wakes the watcher at most every [`WAKE_WATCHER`] after a call, so a
/// Ctrl-C raised during a call stops the loop within a few calls rather than
/// after the watcher's poll interval.
pub struct CallPolicy {
    callable: Py<PyAny>,
    nx: usize,
    nu: usize,
    period: usize,
    calls: usize,
    error: Option<PyErr>,
    watcher: std::thread::Thread,
    woken: std::time::Instant,
    lent: Option<Lent>,
}

/// The arrays a [`CallPolicy`] lends its rollout ([`Exchange`]), so that neither
/// the states nor the inputs are copied on the calling thread between calls.
///
/// - `states`: the read-only `(N, nx)` array handed to the controller at every
///   call. The rollout writes the next states into it while the GIL is released,
///   which is sound only while no Python object but this one refers to it: after
///   each call, if the controller kept it (a reference or a view), it keeps that
///   array as it saw it and a new one, holding the same states, is lent instead.
/// - the inputs: read in place from the controller's result when that is an
///   aligned, C-contiguous `(N, nu)` float64 array that owns its data and that
///   nothing else refers to (a fresh NumPy result), so no Python code can reach it
///   while the rollout reads it; otherwise copied (under the GIL) into `copied`.
struct Lent {
    states: Py<PyArray2<f64>>,
    states_data: *mut f64,
    /// The controller's last result when read in place, with its data.
    result: Option<(Py<PyAny>, *const f64)>,
    copied: Vec<f64>,
    rows: usize,
}

// SAFETY: the pointers point into the arrays this struct keeps alive (`states`,
// `result`), whose data neither moves nor is freed while they live, and which no
// other Python object refers to while the rollout (on any thread) uses them (see
// `Lent`). Everything else is `Send`.
unsafe impl Send for Lent {}

impl Lent {
    /// A new read-only `(rows, cols)` array for the states, and its data.
    fn states_array(py: Python<'_>, rows: usize, cols: usize) -> (Py<PyArray2<f64>>, *mut f64) {
        // SAFETY: the new array's elements are written (by the rollout, or the
        // copy in `renew_states`) before the controller can read them.
        let (array, data) = unsafe { frozen_uninit(py, rows, cols) };
        (array.unbind(), data)
    }

    /// Lend a new states array with the same contents, leaving the old one to the
    /// controller that kept it.
    fn renew_states(&mut self, py: Python<'_>, cols: usize) {
        let (array, data) = Self::states_array(py, self.rows, cols);
        let len = self.rows * cols;
        // SAFETY: both arrays hold `len` elements and are distinct allocations.
        unsafe { std::ptr::copy_nonoverlapping(self.states_data, data, len) };
        self.states = array;
        self.states_data = data;
    }

    /// Take the controller's `result` as the inputs: in place when it can be (see
    /// [`Lent`]), else copied, checked as [`take_result`] does.
    fn take(
        &mut self,
        result: Bound<'_, PyAny>,
        what: impl Fn() -> String,
        cols: usize,
    ) -> PyResult<()> {
        self.result = None;
        if let Some(array) = ready_float_array(&result, true) {
            // `array` is a second reference to the result, gone before the check.
            let (object, data) = (array.as_array_ptr(), array.data() as *const f64);
            let fits = result_fits(array.shape(), self.rows, cols);
            drop(array);
            if fits && owned_alone(object) {
                self.result = Some((result.unbind(), data));
                return Ok(());
            }
        }
        take_result(&result, what, self.rows, cols, &mut self.copied)
    }
}

/// Whether `shape` is a callable's result shape `(rows, cols)` (or `(cols,)` for
/// one robot).
fn result_fits(shape: &[usize], rows: usize, cols: usize) -> bool {
    match shape {
        [r, c] => *r == rows && *c == cols,
        [c] => rows == 1 && *c == cols,
        _ => false,
    }
}

/// Whether the array object at `array` owns its data, has no base object and no
/// weak reference (through which other Python code could reach it), and has one
/// (strong) reference: the caller's.
///
/// Reference counts mean this only where the GIL serialises Python threads: the
/// extension is built for the stable ABI (pyo3's `abi3`), which free-threaded
/// interpreters do not load.
fn owned_alone(array: *mut npyffi::PyArrayObject) -> bool {
    // SAFETY: `array` points to a live NumPy array object (the caller holds a
    // reference to it, and the GIL).
    unsafe {
        let fields = &(*array).fields;
        pyo3::ffi::Py_REFCNT(array.cast()) == 1
            && fields.flags & npyffi::NPY_ARRAY_OWNDATA != 0
            && fields.base.is_null()
            && fields.weakreflist.is_null()
    }
}

/// Shortest time between two wake-ups of the signal watcher by a [`CallPolicy`].
const WAKE_WATCHER: std::time::Duration = std::time::Duration::from_millis(2);

impl CallPolicy {
    /// `callable` for a model of `nx` states and `nu` inputs, called every `period`
    /// steps.
    pub fn new(callable: Py<PyAny>, nx: usize, nu: usize, period: usize) -> Self {
        Self {
            callable,
            nx,
            nu,
            period,
            calls: 0,
            error: None,
            // Made on the thread that calls the rollout, the one that watches.
            watcher: std::thread::current(),
            woken: std::time::Instant::now(),
            lent: None,
        }
    }
}

impl CallPolicy {
    /// The stored Python exception, if a call raised one.
    pub fn take_error(&mut self) -> Option<PyErr> {
        self.error.take()
    }
}

impl CallPolicy {
    /// Call the controller through `call` (given the GIL, the step and the
    /// controller; it makes the states argument and takes the result), then wake
    /// the signal watcher if it is due; a Python exception is kept, and returned
    /// as [`Error::Callback`] naming the step.
    fn call(
        &mut self,
        call: impl FnOnce(&mut Self, Python<'_>, usize) -> PyResult<()>,
    ) -> CoreResult<()> {
        let step = self.calls * self.period;
        self.calls += 1;
        let outcome = Python::attach(|py| -> PyResult<()> {
            py.check_signals()?;
            call(self, py, step)
        });
        if self.woken.elapsed() >= WAKE_WATCHER && std::thread::current().id() != self.watcher.id()
        {
            self.watcher.unpark();
            self.woken = std::time::Instant::now();
        }
        outcome.map_err(|e| {
            let message =
                Python::attach(|py| e.value(py).str().map(|s| s.to_string()).unwrap_or_default());
            self.error.get_or_insert(e);
            Error::Callback {
                what: "policy",
                step,
                message,
            }
        })
    }
}

/// What a controller's result is called in an error, at `step` (time `t`, s).
fn result_name(step: usize, t: f64) -> String {
    format!("the controller's result at step {step} (t = {t} s)")
}

impl Policy for CallPolicy {
    fn control(&mut self, t: f64, states: &[f64], controls: &mut [f64]) -> CoreResult<()> {
        let (nx, nu) = (self.nx, self.nu);
        let n = states.len() / nx;
        self.call(|this, py, step| {
            let x = frozen_array(py, states, n, nx)?;
            let result = this.callable.bind(py).call1((t, x))?;
            take_result(&result, || result_name(step, t), n, nu, controls)
        })
    }

    fn exchange(&mut self) -> Option<&mut dyn Exchange> {
        Some(self)
    }
}

impl Exchange for CallPolicy {
    fn start(&mut self, robots: usize, nx: usize, nu: usize) -> CoreResult<()> {
        debug_assert_eq!((nx, nu), (self.nx, self.nu), "the model's sizes");
        let (states, states_data) = Python::attach(|py| Lent::states_array(py, robots, nx));
        self.lent = Some(Lent {
            states,
            states_data,
            result: None,
            copied: vec![0.0; robots * nu],
            rows: robots,
        });
        Ok(())
    }

    fn buffers(&mut self) -> (&mut [f64], &[f64]) {
        let Some(lent) = self.lent.as_mut() else {
            return (&mut [], &[]);
        };
        let (states, inputs) = (lent.rows * self.nx, lent.rows * self.nu);
        // SAFETY: `Lent`'s pointers point to `states` and `inputs` elements of the
        // arrays it keeps alive, which no Python code can reach (see `Lent`); the
        // slices borrow `self`, so they end before the next call replaces them.
        unsafe {
            (
                std::slice::from_raw_parts_mut(lent.states_data, states),
                match lent.result {
                    Some((_, data)) => std::slice::from_raw_parts(data, inputs),
                    None => &lent.copied,
                },
            )
        }
    }

    fn decide(&mut self, t: f64) -> CoreResult<()> {
        let (nx, nu) = (self.nx, self.nu);
        self.call(|this, py, step| {
            let Some(lent) = this.lent.as_mut() else {
                return Err(PyRuntimeError::new_err(
                    "internal error in diffdrive: a controller called before its start",
                ));
            };
            let states = lent.states.bind(py).clone();
            let result = this.callable.bind(py).call1((t, states))?;
            // The controller kept the states it saw: they stay as they are.
            if !owned_alone(lent.states.bind(py).as_array_ptr()) {
                lent.renew_states(py, nx);
            }
            lent.take(result, || result_name(step, t), nu)
        })
    }
}
