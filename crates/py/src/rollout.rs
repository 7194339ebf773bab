//! `rollout` and `rollout_closed_loop`: NumPy arrays onto the core's flat-buffer
//! rollout engine ([`diffdrive_core::rollout`]), with the GIL released.
//!
//! The binding only works out shapes (broadcasting of singleton dimensions, as in
//! MuJoCo's `rollout`), converts dtypes and memory order, allocates the output (or
//! checks the caller's `out=`), and hands flat slices to the core.

use diffdrive_core::integrate::{Dynamics, Euler, Rk4};
use diffdrive_core::policy::{Policy, rollout_policy};
use diffdrive_core::rollout::{
    self as core_rollout, Batch, Controller, Controls, InitialStates, Output,
};
use diffdrive_core::{Error, Result as CoreResult};
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::pyclass::PyClass;
use pyo3::types::{PyList, PyTuple};

use diffdrive_core::dynamics::CoupledDrive;
use diffdrive_core::hand_point::{CircleReference, FigureEightReference, HandTracker};
use diffdrive_core::kinematics::Unicycle;

use crate::cascade::PyWheelSpeedCascade;
use crate::convert::{empty, float_array, guarded, shape_str, unaliased, zeros};
use crate::dynamics::PyCoupledDrive;
use crate::error::CoreError;
use crate::hand_point::{PyHandTracker, Tracker};
use crate::integrate::Method;
use crate::kinematics::PyUnicycle;
use crate::uav::PyGuidedUav;
use crate::user::{Call, CallPolicy, PyModel};
use diffdrive_core::batch;

/// A model class whose Rust model can be rolled out with `NX` states and `NU` inputs.
pub trait Rollable<const NX: usize, const NU: usize>:
    Dynamics<NX, NU> + Clone + Send + Sync + 'static
{
    /// The Python class name, for messages.
    const NAME: &'static str;
    /// Whether `method="exact"` is available.
    const HAS_EXACT: bool;
    /// The open-loop rollout under the closed-form step (only called when
    /// [`HAS_EXACT`](Self::HAS_EXACT)).
    fn rollout_exact(
        models: &[Self],
        initial: InitialStates<'_>,
        controls: Controls<'_>,
        batch: &Batch<'_>,
        output: &mut [f64],
    ) -> CoreResult<()>;
    /// The closed-loop rollout under the closed-form step, recording the applied
    /// inputs into `controls` when given.
    fn rollout_closed_loop_exact<C: Controller<NX, NU> + 'static>(
        models: &[Self],
        controller: &C,
        initial: InitialStates<'_>,
        batch: &Batch<'_>,
        output: &mut [f64],
        controls: Option<&mut [f64]>,
    ) -> CoreResult<()>;
    /// The rollout closed through a policy under the closed-form step.
    fn rollout_policy_exact(
        models: &[Self],
        policy: &mut (dyn Policy + Send),
        initial: InitialStates<'_>,
        batch: &Batch<'_>,
        output: &mut [f64],
        controls: Option<&mut [f64]>,
    ) -> CoreResult<()>;
}

/// [`core_rollout::rollout_closed_loop`], or its recorded form when `controls` is
/// given.
pub fn closed_any<M, S, C, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    controller: &C,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
) -> CoreResult<()>
where
    M: Dynamics<NX, NU>,
    S: diffdrive_core::FixedStep<M, NX, NU> + Default,
    C: Controller<NX, NU>,
{
    match controls {
        Some(c) => core_rollout::rollout_closed_loop_recorded(
            method, models, controller, initial, batch, output, c,
        ),
        None => {
            core_rollout::rollout_closed_loop(method, models, controller, initial, batch, output)
        }
    }
}

/// A Python model class wrapping a [`Rollable`] Rust model.
pub trait ModelClass: PyClass<Frozen = pyo3::pyclass::boolean_struct::True> + Sync {
    /// The wrapped Rust model.
    type Inner: Clone;
    /// A copy of it.
    fn inner(&self) -> Self::Inner;
}

/// Implement [`Rollable`] for a model with a closed-form step.
macro_rules! rollable_with_exact {
    ($model:ty, $nx:literal, $nu:literal, $name:literal) => {
        impl $crate::rollout::Rollable<$nx, $nu> for $model {
            const NAME: &'static str = $name;
            const HAS_EXACT: bool = true;
            fn rollout_exact(
                models: &[Self],
                initial: diffdrive_core::rollout::InitialStates<'_>,
                controls: diffdrive_core::rollout::Controls<'_>,
                batch: &diffdrive_core::rollout::Batch<'_>,
                output: &mut [f64],
            ) -> diffdrive_core::Result<()> {
                diffdrive_core::rollout::rollout(
                    diffdrive_core::Exact,
                    models,
                    initial,
                    controls,
                    batch,
                    output,
                )
            }
            fn rollout_closed_loop_exact<C>(
                models: &[Self],
                controller: &C,
                initial: diffdrive_core::rollout::InitialStates<'_>,
                batch: &diffdrive_core::rollout::Batch<'_>,
                output: &mut [f64],
                controls: Option<&mut [f64]>,
            ) -> diffdrive_core::Result<()>
            where
                C: diffdrive_core::rollout::Controller<$nx, $nu> + 'static,
            {
                $crate::rollout::closed_any(
                    diffdrive_core::Exact,
                    models,
                    controller,
                    initial,
                    batch,
                    output,
                    controls,
                )
            }
            fn rollout_policy_exact(
                models: &[Self],
                policy: &mut (dyn diffdrive_core::policy::Policy + Send),
                initial: diffdrive_core::rollout::InitialStates<'_>,
                batch: &diffdrive_core::rollout::Batch<'_>,
                output: &mut [f64],
                controls: Option<&mut [f64]>,
            ) -> diffdrive_core::Result<()> {
                diffdrive_core::policy::rollout_policy(
                    diffdrive_core::Exact,
                    models,
                    policy,
                    initial,
                    batch,
                    output,
                    controls,
                )
            }
        }
    };
}

/// Implement [`Rollable`] for a model without a closed-form step.
macro_rules! rollable {
    ($model:ty, $nx:literal, $nu:literal, $name:literal) => {
        impl $crate::rollout::Rollable<$nx, $nu> for $model {
            const NAME: &'static str = $name;
            const HAS_EXACT: bool = false;
            fn rollout_exact(
                _: &[Self],
                _: diffdrive_core::rollout::InitialStates<'_>,
                _: diffdrive_core::rollout::Controls<'_>,
                _: &diffdrive_core::rollout::Batch<'_>,
                _: &mut [f64],
            ) -> diffdrive_core::Result<()> {
                Err($crate::rollout::no_exact($name))
            }
            fn rollout_closed_loop_exact<C>(
                _: &[Self],
                _: &C,
                _: diffdrive_core::rollout::InitialStates<'_>,
                _: &diffdrive_core::rollout::Batch<'_>,
                _: &mut [f64],
                _: Option<&mut [f64]>,
            ) -> diffdrive_core::Result<()>
            where
                C: diffdrive_core::rollout::Controller<$nx, $nu> + 'static,
            {
                Err($crate::rollout::no_exact($name))
            }
            fn rollout_policy_exact(
                _: &[Self],
                _: &mut (dyn diffdrive_core::policy::Policy + Send),
                _: diffdrive_core::rollout::InitialStates<'_>,
                _: &diffdrive_core::rollout::Batch<'_>,
                _: &mut [f64],
                _: Option<&mut [f64]>,
            ) -> diffdrive_core::Result<()> {
                Err($crate::rollout::no_exact($name))
            }
        }
    };
}

/// The error for `method="exact"` on a model without a closed-form step (kept for
/// completeness: [`Method::parse`] refuses it first).
pub fn no_exact(model: &'static str) -> Error {
    Error::Invalid {
        name: "method",
        value: f64::NAN,
        rule: format!("{model} has no closed-form step"),
    }
}

/// Models from one model object or a sequence of them (one per robot).
///
/// `Ok(None)` when `obj` is not (a sequence of) `P`.
fn models_of<P: ModelClass>(obj: &Bound<'_, PyAny>) -> PyResult<Option<Vec<P::Inner>>> {
    if let Ok(one) = obj.cast::<P>() {
        return Ok(Some(vec![one.get().inner()]));
    }
    let items: Vec<Bound<'_, PyAny>> = if let Ok(list) = obj.cast::<PyList>() {
        list.iter().collect()
    } else if let Ok(tuple) = obj.cast::<PyTuple>() {
        tuple.iter().collect()
    } else {
        return Ok(None);
    };
    match items.first() {
        Some(first) if first.cast::<P>().is_ok() => {}
        _ => return Ok(None),
    }
    let mut models = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let model = item.cast::<P>().map_err(|_| {
            PyTypeError::new_err(format!(
                "every model in a per-robot sequence must be of one class: item 0 is {}, \
                 item {i} is {}",
                <P as PyClass>::NAME,
                type_name(item)
            ))
        })?;
        models.push(model.get().inner());
    }
    Ok(Some(models))
}

/// The class name of `obj`, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".to_owned())
}

/// Shape and value checks shared by both rollouts; returns the validated number of
/// robots.
fn robots_of(named: &[(&str, usize)]) -> PyResult<usize> {
    let mut n = 1;
    for &(_, rows) in named {
        if rows != 1 {
            if n != 1 && rows != n {
                let listed: Vec<String> = named
                    .iter()
                    .map(|(name, r)| format!("{name}: {r}"))
                    .collect();
                return Err(PyValueError::new_err(format!(
                    "the numbers of robots disagree ({}); each must be N or 1",
                    listed.join(", ")
                )));
            }
            n = rows;
        }
    }
    if named.iter().any(|&(_, rows)| rows == 0) {
        let listed: Vec<String> = named
            .iter()
            .map(|(name, r)| format!("{name}: {r}"))
            .collect();
        return Err(PyValueError::new_err(format!(
            "a rollout needs at least one robot, got an empty batch ({})",
            listed.join(", ")
        )));
    }
    Ok(n)
}

/// The initial states as a C-contiguous `(rows, NX)` float64 array; a 1-D `(NX,)`
/// state is one row shared by every robot.
fn initial_states<'py, const NX: usize>(
    obj: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, usize)> {
    let array = float_array(obj, "initial_state", true)?;
    let shape = array.shape().to_vec();
    match shape.as_slice() {
        [nx] if *nx == NX => Ok((array, 1)),
        [rows, nx] if *nx == NX => Ok((array, *rows)),
        _ => Err(PyValueError::new_err(format!(
            "`initial_state` has shape {}, expected (N, {NX}), (1, {NX}) or ({NX},)",
            shape_str(&shape)
        ))),
    }
}

/// The caller's `out=` array, checked: float64, C-contiguous, writeable, exact shape.
fn checked_out<'py>(
    out: &Bound<'py, PyAny>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let untyped = out.cast::<PyUntypedArray>().map_err(|_| {
        PyTypeError::new_err(format!(
            "`out` must be a numpy.ndarray of float64, got {}",
            type_name(out)
        ))
    })?;
    let array = out
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| crate::convert::out_dtype_error(untyped))?;
    if array.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "`out` has shape {}, expected {}",
            shape_str(array.shape()),
            shape_str(shape)
        )));
    }
    if !array.is_c_contiguous() {
        return Err(PyValueError::new_err(
            "`out` must be C-contiguous (it is written in place; a copy would not be seen)",
        ));
    }
    Ok(array.clone())
}

/// Allocate the output, or check the caller's.
fn output_array<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    batch: &Batch<'_>,
    nx: usize,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    // Sizes the core refuses (overflow, beyond isize::MAX bytes) are refused before
    // NumPy is asked for the memory.
    let len = batch.output_len(nx).map_err(CoreError)?;
    let shape = batch.output_shape(nx);
    match out {
        Some(out) => checked_out(out, &shape),
        None => {
            diffdrive_core::rollout::check_output_fits(len).map_err(CoreError)?;
            empty(py, &shape)
        }
    }
}

/// Rollouts of at least this many robot-steps (2 Mi) watch for Ctrl-C: they run on
/// a thread of their own while this one polls for signals. Starting and joining
/// that thread cost 65 µs a call (through Python, a one-state exact step's final
/// states, 4096 robots: 90 µs for 63 steps unwatched, 156 µs for 64 steps watched,
/// when the line was 2¹⁸). Below the line a Ctrl-C waits for the rollout's end: at
/// most about 0.1 s for the slowest built-in model (the guided UAV, 25 M
/// robot-steps/s on one thread), 1–2 ms for the cheapest.
const WATCH_SIGNALS_FROM: u128 = 1 << 21;

/// How often a long rollout looks for pending Python signals.
const SIGNAL_POLL: Duration = Duration::from_millis(25);

/// Run `work` on the flat output with the GIL released, turning a panic into a
/// `RuntimeError` and a core error into its Python exception.
///
/// For large batches the work runs on a scoped thread while this thread polls for
/// Python signals; a pending signal (Ctrl-C) sets `cancel`, which the core reads
/// every few hundred steps, and the signal handler's exception (usually
/// `KeyboardInterrupt`) is raised. The output's contents are then unspecified, and
/// no result is returned.
fn run_detached<'py>(
    py: Python<'py>,
    output: &Bound<'py, PyArrayDyn<f64>>,
    batch: &Batch<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce(&mut [f64]) -> CoreResult<()> + Send,
) -> PyResult<()> {
    let mut writer = output.try_readwrite().map_err(|e| {
        PyValueError::new_err(format!(
            "`out` cannot be written: {e} (is it read-only, or does it share memory with \
             an input?)"
        ))
    })?;
    let slice = writer
        .as_slice_mut()
        .map_err(|e| PyValueError::new_err(format!("`out`: {e}")))?;
    let size = batch.robots() as u128 * batch.steps() as u128;
    // Whether the run got past its up-front checks: only then may `out=` hold a
    // partial result that must not pass for one.
    let started = AtomicBool::new(false);
    let work = |slice: &mut [f64]| {
        let result = work(slice);
        if result.as_ref().is_err_and(Error::arises_mid_run) {
            started.store(true, Ordering::Relaxed);
        }
        result
    };
    let outcome = if size < WATCH_SIGNALS_FROM {
        py.detach(|| guarded(|| work(slice)))
            .and_then(|r| r.map_err(|e| CoreError(e).into()))
    } else {
        watched(py, cancel, slice, work)
    };
    // A panic (a bug) or a signal leaves the output in an unknown state too.
    let unknown = outcome.as_ref().is_err_and(|e| {
        Python::attach(|py| {
            e.is_instance_of::<PyRuntimeError>(py)
                || e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py)
        })
    });
    if started.load(Ordering::Relaxed) || unknown {
        // A rollout that failed part-way leaves no partial state that could pass for
        // a result in a caller's `out=`; one refused up front leaves `out=` as it was.
        if let Ok(slice) = writer.as_slice_mut() {
            slice.fill(f64::NAN);
        }
    }
    outcome
}

/// The work on a scoped thread while this one polls for Python signals.
fn watched(
    py: Python<'_>,
    cancel: &AtomicBool,
    slice: &mut [f64],
    work: impl FnOnce(&mut [f64]) -> CoreResult<()> + Send,
) -> PyResult<()> {
    // Set before the worker's last unpark. Its thread is not finished yet then
    // (`is_finished` would still be false, and this thread would park again for a
    // whole poll interval, adding up to 25 ms to every call).
    let done = AtomicBool::new(false);
    let done = &done;
    let (result, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let waiter = std::thread::current();
            let worker = scope.spawn(move || {
                let result = guarded(|| work(slice));
                done.store(true, Ordering::Release);
                waiter.unpark();
                result
            });
            let mut signal = None;
            while !done.load(Ordering::Acquire) && !worker.is_finished() {
                std::thread::park_timeout(SIGNAL_POLL);
                if signal.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    cancel.store(true, Ordering::Relaxed);
                    signal = Some(e);
                }
            }
            let result = worker.join().unwrap_or_else(|_| {
                Err(PyRuntimeError::new_err(
                    "internal error in diffdrive: rollout thread panicked",
                ))
            });
            (result, signal)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    result?.map_err(|e| CoreError(e).into())
}

/// Arguments common to both rollouts, already converted.
pub struct Options<'py> {
    /// Integration method.
    pub method: String,
    /// Mode B instead of mode A.
    pub final_only: bool,
    /// Caller's output array.
    pub out: Option<Bound<'py, PyAny>>,
    /// Stop at the first NaN or infinity.
    pub check_finite: bool,
    /// The number of robots, when no array or model list gives it (closed loop).
    pub robots: Option<usize>,
    /// Worker threads for this call (`None`: rayon's global pool; 1: the calling
    /// thread alone, see [`crate::convert::threads`]).
    pub threads: Option<usize>,
    /// Closed loop: steps between controller evaluations.
    pub control_period: usize,
    /// Also return the inputs applied.
    pub return_controls: bool,
}

/// The states, or `(states, controls)` when the caller asked for the inputs.
fn result<'py>(
    states: Bound<'py, PyAny>,
    controls: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    match controls {
        None => Ok(states),
        Some(c) => Ok(PyTuple::new(states.py(), [states, c])?.into_any()),
    }
}

/// The applied-controls array of a closed loop, `(N, T, NU)` or `(N, NU)`, when the
/// caller asked for it.
fn applied_controls<'py>(
    py: Python<'py>,
    batch: &Batch<'_>,
    nu: usize,
    options: &Options<'_>,
) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
    if !options.return_controls {
        return Ok(None);
    }
    let shape = match batch.output() {
        Output::Trajectory => vec![batch.robots(), batch.steps(), nu],
        Output::Final => vec![batch.robots(), nu],
    };
    diffdrive_core::rollout::check_output_fits(batch.controls_len(nu)).map_err(CoreError)?;
    zeros(py, &shape).map(Some)
}

/// The batch of a closed loop: `N` from the `named` row counts and `robots=`, the
/// output mode, the finite check and the control period of `options`.
fn closed_batch<'a>(
    named: &[(&str, usize)],
    steps: usize,
    dt: f64,
    options: &Options<'_>,
) -> PyResult<Batch<'a>> {
    let mut named = named.to_vec();
    if let Some(n) = options.robots {
        named.push(("robots", n));
    }
    batch_of(robots_of(&named)?, steps, dt, options)
}

/// The `control` argument as the core reads it: broadcast axes (stride 0, as made by
/// `numpy.broadcast_to`) cut to length 1 so that they are read in place, not copied.
struct ControlArg<'py> {
    /// C-contiguous float64 `(rows, steps, NU)`.
    array: Bound<'py, PyArrayDyn<f64>>,
    rows: usize,
    steps: usize,
    /// The robot and step axes as the caller's shape gives them.
    declared_rows: usize,
    declared_steps: usize,
    /// One robot given as `initial_state (nx,)` with `control (T, nu)`.
    single: bool,
}

fn control_arg<'py>(
    control: &Bound<'py, PyAny>,
    nu: usize,
    one_robot: bool,
) -> PyResult<ControlArg<'py>> {
    let py = control.py();
    let np = py.import("numpy")?;
    let mut obj = control.clone();
    let mut single = false;
    if let Ok(untyped) = control.cast::<PyUntypedArray>() {
        if untyped.ndim() == 2 && one_robot {
            obj = np.call_method1("expand_dims", (control, 0))?;
            single = true;
        }
    } else if one_robot {
        let array = np.call_method1("asarray", (control,))?;
        if array.cast::<PyUntypedArray>()?.ndim() == 2 {
            obj = np.call_method1("expand_dims", (array, 0))?;
            single = true;
        }
    }
    let (mut declared_rows, mut declared_steps) = (0, 0);
    if let Ok(untyped) = obj.cast::<PyUntypedArray>()
        && untyped.ndim() == 3
    {
        let (shape, strides) = (untyped.shape().to_vec(), untyped.strides().to_vec());
        (declared_rows, declared_steps) = (shape[0], shape[1]);
        let all = pyo3::types::PySlice::full(py);
        let first = pyo3::types::PySlice::new(py, 0, 1, 1);
        if strides[0] == 0 && shape[0] > 1 {
            obj = obj.get_item((first.clone(), all.clone()))?;
        }
        if strides[1] == 0 && shape[1] > 1 {
            obj = obj.get_item((all, first))?;
        }
    }
    let array = float_array(&obj, "control", true)?;
    let shape = array.shape().to_vec();
    let (rows, steps) = match shape.as_slice() {
        [rows, t, n] if *n == nu => (*rows, *t),
        _ => {
            let got = shape_str(
                control
                    .cast::<PyUntypedArray>()
                    .map(|a| a.shape().to_vec())
                    .as_deref()
                    .unwrap_or(&shape),
            );
            return Err(PyValueError::new_err(format!(
                "`control` has shape {got}, expected (N, T, {nu}), with N or T possibly 1"
            )));
        }
    };
    if declared_rows == 0 && declared_steps == 0 {
        (declared_rows, declared_steps) = (rows, steps);
    }
    Ok(ControlArg {
        array,
        rows,
        steps,
        declared_rows,
        declared_steps,
        single,
    })
}

/// The number of steps from `steps=` and the control's step axis.
fn steps_of(arg: &ControlArg<'_>, steps: Option<usize>, shape: &str) -> PyResult<usize> {
    match steps {
        None if arg.declared_steps == 1 && arg.declared_rows == 1 => {
            Err(PyValueError::new_err(format!(
                "`control` has shape {shape}: one input for every robot and step is \
                 broadcast over `steps`, so pass steps=T (steps=1 for a single step)"
            )))
        }
        None => Ok(arg.declared_steps),
        Some(t) if arg.declared_steps == t || arg.declared_steps == 1 => Ok(t),
        Some(t) => Err(PyValueError::new_err(format!(
            "`control` has shape {shape}, which does not match steps={t}: its second axis \
             must be {t} or 1"
        ))),
    }
}

/// The inputs an open-loop rollout applies: the controls broadcast to `(N, T, nu)`,
/// or the last step's `(N, nu)` (NaN when `T = 0`).
fn open_loop_controls<'py>(
    py: Python<'py>,
    arg: &ControlArg<'py>,
    batch: &Batch<'_>,
    nu: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let np = py.import("numpy")?;
    let (n, t) = (batch.robots(), batch.steps());
    diffdrive_core::rollout::check_output_fits(n * t.max(1) * nu).map_err(CoreError)?;
    let full = np
        .call_method1("broadcast_to", (&arg.array, (n, t, nu)))?
        .call_method1("copy", ("C",))?;
    let controls = match batch.output() {
        Output::Trajectory => full,
        Output::Final if t == 0 => np.call_method1("full", ((n, nu), f64::NAN))?,
        Output::Final => full
            .get_item((pyo3::types::PySlice::full(py), t - 1))?
            .call_method1("copy", ("C",))?,
    };
    squeeze(controls, arg.single)
}

/// Row 0 of a one-robot result, given as `(T + 1, nx)`.
fn squeeze<'py>(array: Bound<'py, PyAny>, single: bool) -> PyResult<Bound<'py, PyAny>> {
    if single { array.get_item(0) } else { Ok(array) }
}

/// `out=` of a one-robot call, `(T + 1, nx)`, as the `(1, T + 1, nx)` view the
/// batch writes.
fn batched_out<'py>(
    out: Option<&Bound<'py, PyAny>>,
    single: bool,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    match out {
        Some(o) if single => {
            let np = o.py().import("numpy")?;
            Ok(Some(np.call_method1("expand_dims", (o, 0))?))
        }
        other => Ok(other.cloned()),
    }
}

/// Open-loop rollout for model type `M`.
#[allow(clippy::too_many_arguments)]
pub fn open_loop<'py, M, const NX: usize, const NU: usize>(
    py: Python<'py>,
    models: Vec<M>,
    initial_state: &Bound<'py, PyAny>,
    control: &Bound<'py, PyAny>,
    dt: f64,
    steps: Option<usize>,
    options: &Options<'py>,
) -> PyResult<Bound<'py, PyAny>>
where
    M: Rollable<NX, NU>,
{
    let method = Method::parse(&options.method, M::HAS_EXACT, M::NAME)?;
    let (x0, x0_rows) = initial_states::<NX>(initial_state)?;
    let one_robot = x0.ndim() == 1 && models.len() == 1;
    let arg = control_arg(control, NU, one_robot)?;
    let shape = shape_str(&[arg.declared_rows, arg.declared_steps, NU]);
    let steps = steps_of(&arg, steps, &shape)?;
    let robots = robots_of(&[
        ("model", models.len()),
        ("initial_state", x0_rows),
        ("control", arg.declared_rows),
    ])?;
    let output = if options.final_only {
        Output::Final
    } else {
        Output::Trajectory
    };
    let cancel = AtomicBool::new(false);
    let batch = Batch::new(robots, steps, dt, output)
        .map_err(CoreError)?
        .with_finite_check(options.check_finite)
        .with_cancel(&cancel);
    let user_out = batched_out(options.out.as_ref(), arg.single)?;
    let out = output_array(py, user_out.as_ref(), &batch, NX)?;
    let (x0, controls) = (unaliased(&out, x0)?, unaliased(&out, arg.array.clone())?);
    // Held until the rollout returns: no rust-numpy borrow may write these meanwhile.
    let (_x0_read, _c_read) = (x0.try_readonly()?, controls.try_readonly()?);
    // SAFETY: `float_array` returned aligned, C-contiguous float64 arrays, kept alive
    // by `x0` and `controls` (and their buffers in place) until the rollout returns.
    // Another Python thread may write them while the GIL is released, with whole
    // aligned 8-byte stores, which `shared` views read atomically (never as a slice).
    let initial = unsafe { InitialStates::shared(x0.data(), x0.len(), x0_rows) };
    // SAFETY: as above.
    let shared = unsafe { Controls::shared(controls.data(), controls.len(), arg.rows, arg.steps) };
    let threads = crate::convert::threads(options.threads)?;
    run_detached(py, &out, &batch, &cancel, |buffer| {
        crate::convert::install(&threads, || match method {
            Method::Rk4 => core_rollout::rollout(Rk4, &models, initial, shared, &batch, buffer),
            Method::Euler => core_rollout::rollout(Euler, &models, initial, shared, &batch, buffer),
            Method::Exact => M::rollout_exact(&models, initial, shared, &batch, buffer),
        })
    })?;
    let applied = if options.return_controls {
        Some(open_loop_controls(py, &arg, &batch, NU)?)
    } else {
        None
    };
    let states = match (&options.out, arg.single) {
        (Some(o), true) => o.clone(),
        _ => squeeze(out.into_any(), arg.single)?,
    };
    result(states, applied)
}

/// Closed-loop rollout for model type `M` under controller `C`.
#[allow(clippy::too_many_arguments)]
pub fn closed_loop<'py, M, C, const NX: usize, const NU: usize>(
    py: Python<'py>,
    models: Vec<M>,
    controller: &C,
    initial_state: &Bound<'py, PyAny>,
    steps: usize,
    dt: f64,
    options: &Options<'py>,
) -> PyResult<Bound<'py, PyAny>>
where
    M: Rollable<NX, NU>,
    C: Controller<NX, NU> + 'static,
{
    let method = Method::parse(&options.method, M::HAS_EXACT, M::NAME)?;
    let (x0, x0_rows) = initial_states::<NX>(initial_state)?;
    let cancel = AtomicBool::new(false);
    let named = [("model", models.len()), ("initial_state", x0_rows)];
    let batch = closed_batch(&named, steps, dt, options)?.with_cancel(&cancel);
    let out = output_array(py, options.out.as_ref(), &batch, NX)?;
    let x0 = unaliased(&out, x0)?;
    let _x0_read = x0.try_readonly()?;
    let applied = applied_controls(py, &batch, NU, options)?;
    let mut applied_write = applied.as_ref().map(|a| a.readwrite());
    let recorded = match applied_write.as_mut() {
        Some(w) => Some(w.as_slice_mut()?),
        None => None,
    };
    // SAFETY: as in `open_loop`.
    let initial = unsafe { InitialStates::shared(x0.data(), x0.len(), x0_rows) };
    let threads = crate::convert::threads(options.threads)?;
    run_detached(py, &out, &batch, &cancel, |buffer| {
        crate::convert::install(&threads, || match method {
            Method::Rk4 => closed_any(Rk4, &models, controller, initial, &batch, buffer, recorded),
            Method::Euler => closed_any(
                Euler, &models, controller, initial, &batch, buffer, recorded,
            ),
            Method::Exact => {
                M::rollout_closed_loop_exact(&models, controller, initial, &batch, buffer, recorded)
            }
        })
    })?;
    drop(applied_write);
    result(out.into_any(), applied.map(Bound::into_any))
}

/// Closed loop of model type `M` through a Python callable (a [`CallPolicy`]),
/// the models advancing with the GIL released between calls.
#[allow(clippy::too_many_arguments)]
pub fn policy_loop<'py, M, const NX: usize, const NU: usize>(
    py: Python<'py>,
    models: Vec<M>,
    controller: &Bound<'py, PyAny>,
    initial_state: &Bound<'py, PyAny>,
    steps: usize,
    dt: f64,
    options: &Options<'py>,
) -> PyResult<Bound<'py, PyAny>>
where
    M: Rollable<NX, NU>,
{
    let method = Method::parse(&options.method, M::HAS_EXACT, M::NAME)?;
    let (x0, x0_rows) = initial_states::<NX>(initial_state)?;
    let cancel = AtomicBool::new(false);
    let named = [("model", models.len()), ("initial_state", x0_rows)];
    let batch = closed_batch(&named, steps, dt, options)?.with_cancel(&cancel);
    let out = output_array(py, options.out.as_ref(), &batch, NX)?;
    let x0 = unaliased(&out, x0)?;
    let initial_values = x0.readonly().as_slice()?.to_vec();
    let applied = applied_controls(py, &batch, NU, options)?;
    let mut applied_write = applied.as_ref().map(|a| a.readwrite());
    let recorded = match applied_write.as_mut() {
        Some(w) => Some(w.as_slice_mut()?),
        None => None,
    };
    let mut policy = CallPolicy::new(controller.clone().unbind(), NX, NU, options.control_period);
    let threads = crate::convert::threads(options.threads)?;
    let outcome = run_detached(py, &out, &batch, &cancel, |buffer| {
        let initial = InitialStates::new(&initial_values, x0_rows);
        let policy: &mut (dyn Policy + Send) = &mut policy;
        crate::convert::install(&threads, || {
            crate::user::keep_thread_state(|| match method {
                Method::Rk4 => {
                    rollout_policy(Rk4, &models, policy, initial, &batch, buffer, recorded)
                }
                Method::Euler => {
                    rollout_policy(Euler, &models, policy, initial, &batch, buffer, recorded)
                }
                Method::Exact => {
                    M::rollout_policy_exact(&models, policy, initial, &batch, buffer, recorded)
                }
            })
        })
    });
    drop(applied_write);
    if let Err(e) = outcome {
        return Err(policy.take_error().unwrap_or(e));
    }
    result(out.into_any(), applied.map(Bound::into_any))
}

/// Open-loop rollout of a user [`PyModel`], with the GIL held (the model is
/// Python).
fn user_open_loop<'py>(
    py: Python<'py>,
    model: &PyModel,
    initial_state: &Bound<'py, PyAny>,
    control: &Bound<'py, PyAny>,
    dt: f64,
    steps: Option<usize>,
    options: &Options<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let method = crate::user::parse_method(&options.method)?;
    let (nx, nu) = model.sizes();
    let (x0, x0_rows) = dynamic_initial_states(initial_state, nx)?;
    let one_robot = x0.ndim() == 1;
    let arg = control_arg(control, nu, one_robot)?;
    let shape = shape_str(&[arg.declared_rows, arg.declared_steps, nu]);
    let steps = steps_of(&arg, steps, &shape)?;
    let robots = robots_of(&[("initial_state", x0_rows), ("control", arg.declared_rows)])?;
    let batch = batch_of(robots, steps, dt, options)?;
    let user_out = batched_out(options.out.as_ref(), arg.single)?;
    let out = output_array(py, user_out.as_ref(), &batch, nx)?;
    let (x0, controls) = (unaliased(&out, x0)?, unaliased(&out, arg.array.clone())?);
    let (_x0_read, _c_read) = (x0.try_readonly()?, controls.try_readonly()?);
    // SAFETY: as in `open_loop`: aligned, C-contiguous float64 arrays kept alive (and
    // their buffers in place) by `x0` and `controls` until the rollout returns. The
    // user's function, called meanwhile, may write them through Python with whole
    // aligned 8-byte stores, which `shared` views read atomically.
    let initial = unsafe { InitialStates::shared(x0.data(), x0.len(), x0_rows) };
    // SAFETY: as above.
    let shared = unsafe { Controls::shared(controls.data(), controls.len(), arg.rows, arg.steps) };
    let mut call = Call::new(py, model);
    let outcome = {
        let mut writer = out.try_readwrite()?;
        let buffer = writer.as_slice_mut()?;
        let r = batch::rollout_batch(
            method,
            &mut call,
            batch::Inputs::Open(shared),
            initial,
            &batch,
            buffer,
            None,
        );
        if r.as_ref().is_err_and(Error::arises_mid_run) {
            buffer.fill(f64::NAN);
        }
        r
    };
    call.finish(outcome)?;
    let applied = if options.return_controls {
        Some(open_loop_controls(py, &arg, &batch, nu)?)
    } else {
        None
    };
    let states = match (&options.out, arg.single) {
        (Some(o), true) => o.clone(),
        _ => squeeze(out.into_any(), arg.single)?,
    };
    result(states, applied)
}

/// Closed loop of a user [`PyModel`] through a Python callable.
#[allow(clippy::too_many_arguments)]
fn user_closed_loop<'py>(
    py: Python<'py>,
    model: &PyModel,
    controller: &Bound<'py, PyAny>,
    initial_state: &Bound<'py, PyAny>,
    steps: usize,
    dt: f64,
    options: &Options<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let method = crate::user::parse_method(&options.method)?;
    let (nx, nu) = model.sizes();
    let (x0, x0_rows) = dynamic_initial_states(initial_state, nx)?;
    let batch = closed_batch(&[("initial_state", x0_rows)], steps, dt, options)?;
    let out = output_array(py, options.out.as_ref(), &batch, nx)?;
    let x0 = unaliased(&out, x0)?;
    let x0v = x0.readonly().as_slice()?.to_vec();
    let applied = applied_controls(py, &batch, nu, options)?;
    let mut call = Call::new(py, model);
    let mut policy = CallPolicy::new(controller.clone().unbind(), nx, nu, options.control_period);
    let outcome = {
        let mut applied_write = applied.as_ref().map(|a| a.readwrite());
        let recorded = match applied_write.as_mut() {
            Some(w) => Some(w.as_slice_mut()?),
            None => None,
        };
        let mut writer = out.try_readwrite()?;
        let buffer = writer.as_slice_mut()?;
        let r = batch::rollout_batch(
            method,
            &mut call,
            batch::Inputs::Closed(&mut policy),
            InitialStates::new(&x0v, x0_rows),
            &batch,
            buffer,
            recorded,
        );
        if r.as_ref().is_err_and(Error::arises_mid_run) {
            buffer.fill(f64::NAN);
        }
        r
    };
    if let Err(e) = outcome {
        if let Some(err) = policy.take_error() {
            return Err(err);
        }
        return Err(call.finish::<()>(Err(e)).unwrap_err());
    }
    result(out.into_any(), applied.map(Bound::into_any))
}

/// The batch of `robots` robots: the output mode, the finite check and the control
/// period of `options`.
fn batch_of<'a>(
    robots: usize,
    steps: usize,
    dt: f64,
    options: &Options<'_>,
) -> PyResult<Batch<'a>> {
    let output = if options.final_only {
        Output::Final
    } else {
        Output::Trajectory
    };
    Ok(Batch::new(robots, steps, dt, output)
        .map_err(CoreError)?
        .with_finite_check(options.check_finite)
        .with_control_period(options.control_period)
        .map_err(CoreError)?)
}

/// `initial_state` for a model of runtime size `nx`: `(N, nx)`, `(1, nx)` or `(nx,)`.
fn dynamic_initial_states<'py>(
    obj: &Bound<'py, PyAny>,
    nx: usize,
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, usize)> {
    let array = float_array(obj, "initial_state", true)?;
    let shape = array.shape().to_vec();
    match shape.as_slice() {
        [n] if *n == nx => Ok((array, 1)),
        [rows, n] if *n == nx => Ok((array, *rows)),
        _ => Err(PyValueError::new_err(format!(
            "`initial_state` has shape {}, expected (N, {nx}), (1, {nx}) or ({nx},)",
            shape_str(&shape)
        ))),
    }
}

fn empty_models(model: &Bound<'_, PyAny>) -> PyResult<()> {
    let empty = match (model.cast::<PyList>(), model.cast::<PyTuple>()) {
        (Ok(list), _) => list.is_empty(),
        (_, Ok(tuple)) => tuple.is_empty(),
        _ => false,
    };
    if empty {
        return Err(PyValueError::new_err(
            "`model` is an empty sequence: a rollout needs at least one robot",
        ));
    }
    Ok(())
}

/// Batched open-loop rollout of N robots over T fixed steps of ``dt`` seconds.
///
/// Each step holds its input constant (zero-order hold) and advances every robot
/// inside Rust, on all cores, with the GIL released (a user ``Model`` is called
/// once per integrator stage for all robots, with the GIL held).
///
/// Args:
///     model: one model with dynamics (``Unicycle``, ``CoupledDrive``,
///         ``PwmCoupledDrive``, ``DcMotor``, ``FirstOrderMotor``,
///         ``CurrentDrivenMotor``, ``PwmMotor``, ``MasterSlaveDrive``,
///         ``HandPointUnicycle``, ``ConstrainedUnicycle``, ``UavEmulator``) shared by
///         every robot, a sequence of N models of one class (per-robot
///         parameters), or a user ``Model``. Its ``state_names`` and
///         ``input_names`` give the state (nx) and input (nu).
///     initial_state: shape (N, nx), (1, nx) or (nx,), in the model's state units;
///         a single row is shared by every robot.
///     control: shape (N, T, nu), with N or T possibly 1 (broadcast: one control
///         for every robot, or one input held for every step; a (1, 1, nu) control
///         needs ``steps=``), in the model's input units; ``control[n, k]`` is held over step
///         k. One robot: ``initial_state`` (nx,) with ``control`` (T, nu) returns
///         (T + 1, nx). Axes of stride 0 (``numpy.broadcast_to``) are read in
///         place, never copied.
///     dt: step, s (finite, > 0).
///     method: ``"rk4"`` (classic Runge–Kutta, default), ``"euler"`` (forward
///         Euler) or ``"exact"`` (the closed-form step; only for ``Unicycle``,
///         the motors, ``PwmMotor``, ``MasterSlaveDrive`` and
///         ``ConstrainedUnicycle``).
///     final_only: return only the final states, shape (N, nx).
///     out: a C-contiguous, writeable float64 array of exactly the result's shape
///         to write into (no allocation); it is returned.
///     steps: T, the number of steps; by default the length of the control's step
///         axis (required for a (1, 1, nu) control). When given, that axis must be
///         T or 1 (one input held for all T).
///     check_finite: (default on) stop when a state becomes NaN, infinite or larger
///         than 1e10 in magnitude and raise ``NonFiniteStateError`` naming the
///         robot, the step, the component, its value and the likely cause
///         (checked every 32 steps, then replayed to find the step: under 1 %).
///     return_controls: also return the inputs applied, (N, T, nu) (the control
///         as broadcast), or (N, nu) of the last step with ``final_only``.
///
/// Returns:
///     float64 array of shape (N, T + 1, nx), row 0 the initial states (mode A),
///     or (N, nx) with ``final_only`` (mode B); ``(states, controls)`` with
///     ``return_controls``. N is the common length of the non-singleton axes of
///     ``model``, ``initial_state`` and ``control`` (1 if all are single).
///
/// Raises:
///     ValueError: shapes that do not match (the message gives the expected and
///         the received shape), an empty model list, or an unknown ``method``.
///     ParameterError: ``dt`` not finite and > 0, ``steps`` not a non-negative
///         integer, or an output too large to allocate.
///     TypeError: a ``model`` that is not (a sequence of) one of the model
///         classes above, or arrays of a dtype that is not real.
///     NonFiniteStateError: with ``check_finite``, a state diverged.
///     ParameterError: a control row the model refuses (e.g. a duty beyond
///         ±100 %), found when the rollout reads it, naming ``controls[n, k]``.
///     KeyboardInterrupt: Ctrl-C during a long rollout (2**21 robot-steps or
///         more; a shorter one finishes first, within about 0.1 s).
///
/// Exceptions a user ``Model`` raises propagate with their traceback.
///
/// An error raised before the first step leaves ``out=`` as it was; one raised
/// during the run (divergence, an inadmissible control, Ctrl-C) fills it with NaN.
/// Every built-in model takes the SIMD path (blocks of 8 robots in lock-step,
/// AVX-512, AVX2 or SSE2 chosen at run time; ``DIFFDRIVE_SIMD=avx2|portable``
/// lowers it), with results identical for every instruction set and thread count.
///
/// ``out=`` overlapping an input (through any view, memoryview or buffer) acts as
/// if the input had been copied (NumPy's rule for ufuncs). ``threads``: None uses
/// rayon's global pool (sized by the environment variable ``RAYON_NUM_THREADS``,
/// else one thread per core), 1 the calling thread alone (no pool, no hand-over:
/// for callers that parallelise above the library), an int 2..=1024 a pool of that
/// many threads (kept for later calls with the same count, for the four most recent
/// counts); results are bit-identical for every count. A small rollout runs on the
/// calling thread: its first robots are advanced and timed there, and if the rest
/// would take under 50 µs it stays there, since waking the pool's workers costs
/// 10–60 µs; a larger one on the global pool starts there too, the pool's workers
/// joining as they wake.
///
/// A result of 4 MiB or more lives in memory the library reuses: once it and every
/// view of it are gone, its pages are kept (for the two most recent; beyond 384 MiB
/// of them, the older lazily freeable by the kernel under memory pressure) for the
/// next result that fits, so a loop of rollouts does not wait for the kernel to
/// zero fresh pages each call.
#[pyfunction]
#[pyo3(signature = (
    model,
    initial_state,
    control,
    dt,
    *,
    method = "rk4",
    final_only = false,
    out = None,
    steps = None,
    check_finite = true,
    threads = None,
    return_controls = false,
))]
#[allow(clippy::too_many_arguments)]
pub fn rollout<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    initial_state: &Bound<'py, PyAny>,
    control: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    method: &str,
    final_only: bool,
    out: Option<Bound<'py, PyAny>>,
    #[pyo3(from_py_with = crate::convert::optional_steps)] steps: Option<usize>,
    check_finite: bool,
    #[pyo3(from_py_with = crate::convert::optional_threads)] threads: Option<usize>,
    return_controls: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let options = Options {
        method: method.to_owned(),
        final_only,
        out,
        check_finite,
        robots: None,
        threads,
        control_period: 1,
        return_controls,
    };
    empty_models(model)?;
    if let Ok(user) = model.cast::<PyModel>() {
        return user_open_loop(py, user.get(), initial_state, control, dt, steps, &options);
    }
    macro_rules! try_model {
        ($class:ty, $nx:literal, $nu:literal) => {
            if let Some(models) = models_of::<$class>(model)? {
                return open_loop::<_, $nx, $nu>(
                    py,
                    models,
                    initial_state,
                    control,
                    dt,
                    steps,
                    &options,
                );
            }
        };
    }
    crate::rollout::for_each_model!(try_model);
    Err(PyTypeError::new_err(format!(
        "`model` must be a model with dynamics ({OPEN_LOOP_MODELS}) or a list of them, got {}",
        type_name(model)
    )))
}

/// The classes `rollout` accepts, for its error message.
const OPEN_LOOP_MODELS: &str = "Unicycle, CoupledDrive, PwmCoupledDrive, DcMotor, \
                                FirstOrderMotor, CurrentDrivenMotor, PwmMotor, MasterSlaveDrive, HandPointUnicycle, \
                                ConstrainedUnicycle, UavEmulator, WheelKinematics, InductiveMotor, \
                                BatteryPwmDrive";

/// Batched closed-loop rollout: the controller runs at the start of every
/// ``control_period``-th of ``steps`` steps of ``dt`` seconds, and its output is
/// held (zero-order hold) until it runs again.
///
/// Args:
///     model: any model ``rollout`` accepts (one shared, N of one class, or a user
///         ``Model``).
///     controller: a callable ``controller(t, states) -> inputs`` (``t`` in s,
///         ``states`` a read-only (N, nx) float64 array, the result array-like
///         (N, nu) in the model's input units), called with the GIL for the call
///         only; or a built-in law run in Rust inside the SIMD loop:
///         ``HandTracker`` (hand-point tracking of a ``CircleReference`` or
///         ``FigureEightReference``; robot n follows the reference's robot n) or
///         ``GuidedUav`` (a ``UavEmulator`` steered by ``OrbitGuidance``), both for
///         a ``Unicycle``, or ``WheelSpeedCascade`` (either of them driving a
///         ``CoupledDrive`` or ``PwmCoupledDrive`` through wheel-speed loops).
///         A built-in law's ``control(robot, t, state)`` gives the same input in
///         Python.
///     initial_state: shape (N, nx), (1, nx) or (nx,) in the model's state units;
///         a single row is shared by every robot.
///     steps: T, the number of steps (>= 1).
///     dt: step, s (finite, > 0).
///     method: ``"rk4"`` (default), ``"euler"`` or ``"exact"`` (the closed-form
///         step, where the model has one, with the controller's input held over
///         the step).
///     final_only: return only the final states, shape (N, nx).
///     out: a C-contiguous, writeable float64 array of exactly the result's shape
///         to write into; it is returned.
///     check_finite: (default on) stop when a state becomes NaN, infinite or larger
///         than 1e10 in magnitude and raise ``NonFiniteStateError`` naming the
///         robot, the step, the component, its value and the likely cause.
///     robots: N, when neither ``model`` nor ``initial_state`` gives it (they
///         must agree with it when they do).
///     control_period: integrator steps per controller call (>= 1): a digital
///         controller slower than the integrator.
///     return_controls: also return the inputs applied, (N, T, nu), or (N, nu) of
///         the last step with ``final_only``: the values the integrator used.
///
/// Returns:
///     float64 array of shape (N, T + 1, nx), row 0 the initial states, or (N, nx)
///     with ``final_only``; ``(states, controls)`` with ``return_controls``.
///
/// Raises:
///     ValueError: shapes that do not match, an unknown ``method``, or a
///         controller result of the wrong shape or not finite (naming the step).
///     ParameterError: ``dt`` not finite and > 0, ``steps``, ``robots`` or
///         ``control_period`` not a valid integer, or an input the model refuses.
///     TypeError: a controller or model the library does not know, a built-in
///         controller with a model it does not drive, or a controller result
///         that is not numeric.
///     NonFiniteStateError: with ``check_finite``, a state diverged.
///     ParameterError: also a step the closed loop cannot follow: the controller's
///         rate (e.g. a tracker's gain K) times ``dt`` beyond the method's bound.
///     KeyboardInterrupt: Ctrl-C during a long rollout (2**21 robot-steps or
///         more; a shorter one finishes first, within about 0.1 s) or inside the
///         controller.
///
/// Exceptions the controller (or a user ``Model``) raises propagate with their
/// traceback.
///
/// ``out=`` and ``threads`` as for ``rollout`` (``RAYON_NUM_THREADS`` sizes the
/// default pool; ``DIFFDRIVE_SIMD=avx2|portable`` lowers the instruction set, with
/// the same bits).
#[pyfunction]
#[pyo3(signature = (
    model,
    controller,
    initial_state,
    steps,
    dt,
    *,
    method = "rk4",
    final_only = false,
    out = None,
    check_finite = true,
    robots = None,
    threads = None,
    control_period = 1,
    return_controls = false,
))]
#[allow(clippy::too_many_arguments)]
pub fn rollout_closed_loop<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    controller: &Bound<'py, PyAny>,
    initial_state: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::steps)] steps: usize,
    #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
    method: &str,
    final_only: bool,
    out: Option<Bound<'py, PyAny>>,
    check_finite: bool,
    #[pyo3(from_py_with = crate::convert::optional_robots)] robots: Option<usize>,
    #[pyo3(from_py_with = crate::convert::optional_threads)] threads: Option<usize>,
    #[pyo3(from_py_with = crate::convert::control_period)] control_period: usize,
    return_controls: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let options = Options {
        method: method.to_owned(),
        final_only,
        out,
        check_finite,
        robots,
        threads,
        control_period,
        return_controls,
    };
    empty_models(model)?;
    let builtin = controller.cast::<PyHandTracker>().is_ok()
        || controller.cast::<PyGuidedUav>().is_ok()
        || controller.cast::<PyWheelSpeedCascade>().is_ok();
    if let Ok(user) = model.cast::<PyModel>() {
        if builtin || !controller.is_callable() {
            return Err(PyTypeError::new_err(format!(
                "a user Model is closed with a callable controller(t, states) -> inputs, got \
                 {} (call a built-in controller's control(robot, t, state) inside one)",
                type_name(controller)
            )));
        }
        return user_closed_loop(
            py,
            user.get(),
            controller,
            initial_state,
            steps,
            dt,
            &options,
        );
    }
    if !builtin && controller.is_callable() {
        macro_rules! try_policy {
            ($class:ty, $nx:literal, $nu:literal) => {
                if let Some(models) = models_of::<$class>(model)? {
                    return policy_loop::<_, $nx, $nu>(
                        py,
                        models,
                        controller,
                        initial_state,
                        steps,
                        dt,
                        &options,
                    );
                }
            };
        }
        crate::rollout::for_each_model!(try_policy);
        return Err(PyTypeError::new_err(format!(
            "`model` must be a model with dynamics ({OPEN_LOOP_MODELS}), a Model, or a list \
             of them, got {}",
            type_name(model)
        )));
    }
    macro_rules! try_controller {
        ($controller:ty, $extract:expr, $class:ty, $nx:literal, $nu:literal) => {
            if let Ok(c) = controller.cast::<$controller>() {
                if let Some(law) = $extract(c.get()) {
                    let models = models_of::<$class>(model)?.ok_or_else(|| {
                        PyTypeError::new_err(format!(
                            "`model` must be a {} (or a list of them) for a {}, got {}",
                            <$class as PyClass>::NAME,
                            <$controller as PyClass>::NAME,
                            type_name(model)
                        ))
                    })?;
                    return closed_loop::<_, _, $nx, $nu>(
                        py,
                        models,
                        &law,
                        initial_state,
                        steps,
                        dt,
                        &options,
                    );
                }
            }
        };
    }
    try_controller!(PyHandTracker, circle_tracker, PyUnicycle, 3, 2);
    try_controller!(PyHandTracker, eight_tracker, PyUnicycle, 3, 2);
    try_controller!(
        PyGuidedUav,
        |g: &PyGuidedUav| Some(g.controller.clone()),
        PyUnicycle,
        3,
        2
    );
    try_controller!(
        PyWheelSpeedCascade,
        |c: &PyWheelSpeedCascade| c.coupled_circle(),
        PyCoupledDrive,
        5,
        2
    );
    try_controller!(
        PyWheelSpeedCascade,
        |c: &PyWheelSpeedCascade| c.coupled_eight(),
        PyCoupledDrive,
        5,
        2
    );
    try_controller!(
        PyWheelSpeedCascade,
        |c: &PyWheelSpeedCascade| c.coupled_guided(),
        PyCoupledDrive,
        5,
        2
    );
    try_controller!(
        PyWheelSpeedCascade,
        |c: &PyWheelSpeedCascade| c.pwm_circle(),
        crate::dynamics::PyPwmCoupledDrive,
        5,
        2
    );
    try_controller!(
        PyWheelSpeedCascade,
        |c: &PyWheelSpeedCascade| c.pwm_eight(),
        crate::dynamics::PyPwmCoupledDrive,
        5,
        2
    );
    try_controller!(
        PyWheelSpeedCascade,
        |c: &PyWheelSpeedCascade| c.pwm_guided(),
        crate::dynamics::PyPwmCoupledDrive,
        5,
        2
    );
    Err(PyTypeError::new_err(format!(
        "`controller` must be a callable controller(t, states) -> inputs or one of the \
         library's controllers ({CONTROLLERS}), got {}",
        type_name(controller)
    )))
}

/// The controllers `rollout_closed_loop` accepts, for its error message.
const CONTROLLERS: &str = "HandTracker, GuidedUav, WheelSpeedCascade";

fn circle_tracker(t: &PyHandTracker) -> Option<HandTracker<CircleReference>> {
    match t.0 {
        Tracker::Circle(c) => Some(c),
        Tracker::FigureEight(_) => None,
    }
}

fn eight_tracker(t: &PyHandTracker) -> Option<HandTracker<FigureEightReference>> {
    match t.0 {
        Tracker::FigureEight(c) => Some(c),
        Tracker::Circle(_) => None,
    }
}

/// Call `$callback!(PyClass, NX, NU)` for every model class with dynamics.
macro_rules! for_each_model {
    ($callback:ident) => {
        $callback!(crate::kinematics::PyUnicycle, 3, 2);
        $callback!(crate::dynamics::PyCoupledDrive, 5, 2);
        $callback!(crate::dynamics::PyPwmCoupledDrive, 5, 2);
        $callback!(crate::motor::PyDcMotor, 1, 1);
        $callback!(crate::motor::PyFirstOrderMotor, 1, 1);
        $callback!(crate::motor::PyCurrentDrivenMotor, 1, 1);
        $callback!(crate::pwm::PyPwmMotor, 1, 1);
        $callback!(crate::master_slave::PyMasterSlaveDrive, 2, 1);
        $callback!(crate::hand_point::PyHandPointUnicycle, 3, 2);
        $callback!(crate::uav::PyConstrainedUnicycle, 3, 2);
        $callback!(crate::uav::PyUavEmulator, 3, 1);
        $callback!(crate::calibration::PyWheelKinematics, 3, 2);
        $callback!(crate::power::PyInductiveMotor, 2, 1);
        $callback!(crate::power::PyBatteryPwmDrive, 6, 2);
    };
}
pub(crate) use for_each_model;

/// [`ModelClass`] for a tuple-struct wrapper `Class(pub Inner)`.
macro_rules! model_class {
    ($class:ty, $inner:ty) => {
        impl ModelClass for $class {
            type Inner = $inner;
            fn inner(&self) -> $inner {
                self.0.clone()
            }
        }
    };
}

model_class!(PyUnicycle, Unicycle);
rollable_with_exact!(Unicycle, 3, 2, "Unicycle");
model_class!(PyCoupledDrive, CoupledDrive);
rollable!(CoupledDrive, 5, 2, "CoupledDrive");
model_class!(
    crate::dynamics::PyPwmCoupledDrive,
    diffdrive_core::dynamics::PwmCoupledDrive
);
rollable!(
    diffdrive_core::dynamics::PwmCoupledDrive,
    5,
    2,
    "PwmCoupledDrive"
);
model_class!(crate::motor::PyDcMotor, diffdrive_core::motor::DcMotor);
rollable_with_exact!(diffdrive_core::motor::DcMotor, 1, 1, "DcMotor");
model_class!(
    crate::motor::PyFirstOrderMotor,
    diffdrive_core::motor::FirstOrderMotor
);
rollable_with_exact!(
    diffdrive_core::motor::FirstOrderMotor,
    1,
    1,
    "FirstOrderMotor"
);
model_class!(
    crate::motor::PyCurrentDrivenMotor,
    diffdrive_core::motor::CurrentDrivenMotor
);
rollable_with_exact!(
    diffdrive_core::motor::CurrentDrivenMotor,
    1,
    1,
    "CurrentDrivenMotor"
);
model_class!(crate::pwm::PyPwmMotor, diffdrive_core::pwm::PwmMotor);
rollable_with_exact!(diffdrive_core::pwm::PwmMotor, 1, 1, "PwmMotor");
model_class!(
    crate::master_slave::PyMasterSlaveDrive,
    diffdrive_core::master_slave::MasterSlaveDrive
);
rollable_with_exact!(
    diffdrive_core::master_slave::MasterSlaveDrive,
    2,
    1,
    "MasterSlaveDrive"
);
model_class!(
    crate::hand_point::PyHandPointUnicycle,
    diffdrive_core::hand_point::HandPointUnicycle
);
rollable!(
    diffdrive_core::hand_point::HandPointUnicycle,
    3,
    2,
    "HandPointUnicycle"
);
model_class!(
    crate::uav::PyConstrainedUnicycle,
    diffdrive_core::uav::ConstrainedUnicycle
);
rollable_with_exact!(
    diffdrive_core::uav::ConstrainedUnicycle,
    3,
    2,
    "ConstrainedUnicycle"
);
model_class!(crate::uav::PyUavEmulator, diffdrive_core::uav::UavEmulator);
rollable!(diffdrive_core::uav::UavEmulator, 3, 1, "UavEmulator");
model_class!(
    crate::calibration::PyWheelKinematics,
    diffdrive_core::calibration::WheelKinematics
);
rollable_with_exact!(
    diffdrive_core::calibration::WheelKinematics,
    3,
    2,
    "WheelKinematics"
);
model_class!(
    crate::power::PyInductiveMotor,
    diffdrive_core::inductive_motor::InductiveMotor
);
rollable_with_exact!(
    diffdrive_core::inductive_motor::InductiveMotor,
    2,
    1,
    "InductiveMotor"
);
model_class!(
    crate::power::PyBatteryPwmDrive,
    diffdrive_core::battery_load::BatteryPwmDrive
);
rollable!(
    diffdrive_core::battery_load::BatteryPwmDrive,
    6,
    2,
    "BatteryPwmDrive"
);
