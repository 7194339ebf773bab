//! Argument conversion shared by every binding: fixed-size vectors from Python
//! sequences, float64 arrays from anything array-like, and the ufunc-like
//! element-wise driver.
//!
//! Dtype policy (the same everywhere): booleans, integers and floats are converted to
//! float64; complex, object, string, bytes, datetime and structured arrays are refused
//! with `TypeError`, since converting them would silently drop information or guess.
//! Nested sequences of Python ints too large for int64 (which NumPy turns into an
//! object array) are converted like ints; an int beyond float64 is a
//! `ParameterError` naming the argument.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex};

use numpy::ndarray::{ArrayViewD, IxDyn};
use numpy::{
    PyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyFloat, PyInt, PyList, PyTuple};
use pyo3::{IntoPyObjectExt, intern};

use diffdrive_core::Result as CoreResult;
use diffdrive_core::rollout::OutputBuffer;

use crate::error::CoreError;

/// Above this many elements an element-wise call releases the GIL; below it the
/// release costs more than it frees.
const DETACH_THRESHOLD: usize = 1 << 14;

static NUMPY: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

fn numpy(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    NUMPY
        .get_or_try_init(py, || py.import("numpy").map(Bound::unbind))
        .map(|m| m.bind(py))
}

/// Run `work` and turn a Rust panic into a `RuntimeError`, so that no input can
/// surface a `PanicException` (none is expected: this is a last line of defence).
pub fn guarded<T>(work: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(work)).map_err(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_owned());
        PyRuntimeError::new_err(format!(
            "internal error in diffdrive (please report it): {what}"
        ))
    })
}

/// Format a shape the way NumPy prints it: `(3,)`, `(4096, 1000, 2)`, `()`.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(usize::to_string).collect();
            format!("({})", parts.join(", "))
        }
    }
}

fn dtype_error(name: &str, dtype: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "`{name}` has dtype {dtype}; expected real numbers (bool, integer or float), \
         which are converted to float64"
    ))
}

/// Check that a NumPy array holds real numbers, else `TypeError` naming `name`.
fn check_real_dtype(array: &Bound<'_, PyUntypedArray>, name: &str) -> PyResult<()> {
    let dtype = array.dtype();
    match dtype.kind() {
        b'b' | b'i' | b'u' | b'f' => Ok(()),
        _ => Err(dtype_error(name, &dtype.str()?.to_string())),
    }
}

/// `obj` itself when it already is an aligned float64 array (C-contiguous if
/// `contiguous`): the case [`float_array`] takes without converting, checked
/// without naming anything (callers on a hot path build their error text only
/// when this fails).
pub fn ready_float_array<'py>(
    obj: &Bound<'py, PyAny>,
    contiguous: bool,
) -> Option<Bound<'py, PyArrayDyn<f64>>> {
    obj.cast::<PyArrayDyn<f64>>()
        .ok()
        .filter(|a| a.is_aligned() && (!contiguous || a.is_c_contiguous()))
        .cloned()
}

/// `obj` as a float64 NumPy array of any dimension.
///
/// An existing native float64 array is used as is (no copy); anything else goes
/// through `numpy.asarray` and, for real dtypes, a cast to float64. With
/// `contiguous`, the result is C-contiguous (copied if it was not).
///
/// # Errors
/// `TypeError` for non-real dtypes; whatever `numpy.asarray` raises (e.g.
/// `ValueError` for ragged nested sequences).
pub fn float_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    contiguous: bool,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = obj.py();
    if let Some(array) = ready_float_array(obj, contiguous) {
        return Ok(array);
    }
    let np = numpy(py)?;
    let array = np
        .call_method1(intern!(py, "asarray"), (obj,))
        .map_err(|e| name_error(py, e, name))?;
    let untyped = array.cast::<PyUntypedArray>()?;
    // Nested sequences whose ints exceed int64 come out of `asarray` as objects; an
    // object array the caller built is refused like any other object array.
    if untyped.dtype().kind() == b'O' && obj.cast::<PyUntypedArray>().is_err() {
        return object_array(untyped, name, contiguous);
    }
    check_real_dtype(untyped, name)?;
    // `require` also copies misaligned data, which Rust cannot borrow.
    let requirements = if contiguous {
        intern!(py, "CA")
    } else {
        intern!(py, "A")
    };
    let converted = np.call_method1(
        intern!(py, "require"),
        (array, intern!(py, "float64"), requirements),
    )?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

/// The object array `numpy.asarray` makes of nested sequences holding Python ints
/// beyond int64 (e.g. `[[[2**70, 0]]]`), converted to float64 when every element is
/// a bool, int or float, as the dtype policy converts integers (a scalar `2**70` is
/// accepted the same way); ints beyond float64 (about 1.8e308) are refused by name
/// rather than rounded to infinity.
///
/// # Errors
/// `ParameterError` naming `name` for an int too large for float64; the dtype
/// `TypeError` when an element is anything but a bool, int or float.
fn object_array<'py>(
    array: &Bound<'py, PyUntypedArray>,
    name: &str,
    contiguous: bool,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = array.py();
    for item in array.call_method0(intern!(py, "ravel"))?.try_iter()? {
        let item = item?;
        if !(item.is_instance_of::<PyInt>() || item.is_instance_of::<PyFloat>()) {
            return Err(dtype_error(name, "object"));
        }
        if item.is_instance_of::<PyInt>() && item.extract::<f64>().is_err() {
            return Err(int_overflow(name, &item));
        }
    }
    let order = if contiguous {
        intern!(py, "C")
    } else {
        intern!(py, "K")
    };
    Ok(array
        .call_method1(intern!(py, "astype"), (intern!(py, "float64"), order))?
        .cast_into::<PyArrayDyn<f64>>()?)
}

/// The error for a Python int beyond float64's range in argument `name`.
fn int_overflow(name: &str, item: &Bound<'_, PyAny>) -> PyErr {
    let digits = item.str().map(|s| s.to_string().len()).unwrap_or(0);
    crate::error::ParameterError::new_err(format!(
        "`{name}` holds an integer too large for float64 ({digits} digits; float64 ends \
         near 1.8e308)"
    ))
}

/// The error for an `out=` array whose dtype is not native float64: a byte-swapped
/// float64 (`>f8` on a little-endian machine) is named as such, since "expected
/// float64" would not tell what is wrong with it.
pub fn out_dtype_error(out: &Bound<'_, PyUntypedArray>) -> PyErr {
    let dtype = out.dtype();
    let shown = dtype.str().map(|s| s.to_string()).unwrap_or_default();
    if dtype.kind() == b'f' && dtype.itemsize() == 8 && !dtype.is_native_byteorder().unwrap_or(true)
    {
        PyTypeError::new_err(format!(
            "`out` has dtype {shown}: float64 in non-native byte order; expected native \
             float64 (it is written in place, so it cannot be byte-swapped on the way: pass \
             an array of dtype float64, e.g. out.astype('=f8'))"
        ))
    } else {
        PyTypeError::new_err(format!("`out` has dtype {shown}, expected float64"))
    }
}

/// `input` itself, or a C-contiguous copy of it when its memory may overlap `out`'s.
///
/// NumPy's promise for ufuncs since 1.13, kept by the rollouts: an output that
/// overlaps an input behaves as if the input had been copied first. The overlap is
/// found by address range (`numpy.may_share_memory`), so it is seen through any base
/// object: the same array, a view, a `memoryview`, two `numpy.frombuffer` views of
/// one `bytearray`, memory reached through `ctypes`. The check is by bounds, so an
/// input interleaved with `out` without touching it is copied too (harmless). The
/// copy is made here, with the GIL held, before any work starts.
///
/// # Errors
/// Whatever NumPy raises (e.g. `MemoryError` for the copy).
pub fn unaliased<'py>(
    out: &Bound<'py, PyArrayDyn<f64>>,
    input: Bound<'py, PyArrayDyn<f64>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = out.py();
    let overlaps = numpy(py)?
        .call_method1(intern!(py, "may_share_memory"), (out, &input))?
        .is_truthy()?;
    if !overlaps {
        return Ok(input);
    }
    Ok(input
        .call_method1(intern!(py, "copy"), (intern!(py, "C"),))?
        .cast_into::<PyArrayDyn<f64>>()?)
}

/// NumPy's conversion errors (e.g. a ragged nested sequence) with the argument's
/// name in front.
fn name_error(py: Python<'_>, error: PyErr, name: &str) -> PyErr {
    if error.is_instance_of::<PyValueError>(py) {
        PyValueError::new_err(format!("`{name}`: {}", error.value(py)))
    } else {
        error
    }
}

/// A Python number (not an array): the fast path of the element-wise functions.
pub fn python_scalar(obj: &Bound<'_, PyAny>) -> Option<f64> {
    if obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyInt>() {
        real(obj).ok()
    } else {
        None
    }
}

/// A fixed-size vector (a state or an input) from a tuple, list, NumPy array or any
/// sequence of real numbers.
///
/// # Errors
/// `ValueError` naming the expected and received length; `TypeError` for items that
/// are not real numbers.
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let mut out = [0.0; N];
    if let Ok(tuple) = obj.cast::<PyTuple>() {
        if tuple.len() != N {
            return Err(length_error(name, N, &[tuple.len()]));
        }
        for (slot, item) in out.iter_mut().zip(tuple.iter()) {
            *slot = item_as_f64(&item, name)?;
        }
        return Ok(out);
    }
    if let Ok(list) = obj.cast::<PyList>() {
        if list.len() != N {
            return Err(length_error(name, N, &[list.len()]));
        }
        for (slot, item) in out.iter_mut().zip(list.iter()) {
            *slot = item_as_f64(&item, name)?;
        }
        return Ok(out);
    }
    let array = float_array(obj, name, false)?;
    let readonly = array.readonly();
    let view = readonly.as_array();
    if view.shape() != [N] {
        return Err(length_error(name, N, view.shape()));
    }
    for (slot, value) in out.iter_mut().zip(view.iter()) {
        *slot = *value;
    }
    Ok(out)
}

fn item_as_f64(item: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    if item.is_instance_of::<PyInt>() && item.extract::<f64>().is_err() {
        // A state or input is not a parameter the core checks: an int beyond float64
        // would silently become ±inf, so it is refused here.
        return Err(int_overflow(name, item));
    }
    if let Some(x) = python_scalar(item) {
        return Ok(x);
    }
    // NumPy scalars and other real numbers; complex and strings are refused.
    if is_complex(item) || item.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "`{name}` holds {}, expected real numbers",
            item.get_type().name()?
        )));
    }
    let array = float_array(item, name, false)?;
    let readonly = array.readonly();
    let view = readonly.as_array();
    match (view.ndim(), view.iter().next()) {
        (0, Some(x)) => Ok(*x),
        _ => Err(PyValueError::new_err(format!(
            "`{name}` must be a flat sequence of numbers, but an item has shape {}",
            shape_str(view.shape())
        ))),
    }
}

fn length_error(name: &str, expected: usize, got: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "`{name}` has shape {}, expected ({expected},)",
        shape_str(got)
    ))
}

/// Convert a fixed-size result to a Python tuple of floats.
pub fn tuple<'py, const N: usize>(
    py: Python<'py>,
    values: [f64; N],
) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, values)
}

/// A 2-D float64 array from row-major data.
pub fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    row_major: &[f64],
) -> PyResult<Bound<'py, PyArray<f64, numpy::Ix2>>> {
    let array = PyArray::from_slice(py, row_major);
    array.reshape([rows, cols])
}

/// NumPy's broadcasting rule over the shapes of the named inputs.
fn broadcast_shape(shapes: &[(&str, Vec<usize>)]) -> PyResult<Vec<usize>> {
    let ndim = shapes.iter().map(|(_, s)| s.len()).max().unwrap_or(0);
    let mut out = vec![1usize; ndim];
    for (_, shape) in shapes {
        let offset = ndim - shape.len();
        for (axis, &len) in shape.iter().enumerate() {
            let slot = &mut out[offset + axis];
            if *slot == 1 {
                *slot = len;
            } else if len != 1 && len != *slot {
                let listed: Vec<String> = shapes
                    .iter()
                    .map(|(name, s)| format!("`{name}` {}", shape_str(s)))
                    .collect();
                return Err(PyValueError::new_err(format!(
                    "shapes cannot be broadcast together: {}",
                    listed.join(", ")
                )));
            }
        }
    }
    Ok(out)
}

/// Apply `f` element-wise over inputs that broadcast like a NumPy ufunc.
///
/// Python numbers in, Python floats out (a tuple of them when `O > 1`); otherwise
/// float64 arrays of the broadcast shape (a tuple of `O` arrays when `O > 1`). The
/// loop runs in Rust, with the GIL released for large inputs.
pub fn elementwise<'py, const I: usize, const O: usize>(
    py: Python<'py>,
    inputs: [(&Bound<'py, PyAny>, &'static str); I],
    f: impl Fn([f64; I]) -> [f64; O] + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    try_elementwise(py, inputs, |x| Ok(f(x)))
}

/// [`elementwise`] for a core function that can fail: the first error (in
/// row-major order) is raised as its Python exception.
pub fn try_elementwise<'py, const I: usize, const O: usize>(
    py: Python<'py>,
    inputs: [(&Bound<'py, PyAny>, &'static str); I],
    f: impl Fn([f64; I]) -> CoreResult<[f64; O]> + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    let mut scalars = [0.0; I];
    let all_scalar = inputs
        .iter()
        .zip(scalars.iter_mut())
        .all(|((obj, _), slot)| python_scalar(obj).map(|x| *slot = x).is_some());
    if all_scalar {
        let out = guarded(|| f(scalars))?.map_err(CoreError)?;
        return if O == 1 {
            out[0].into_bound_py_any(py)
        } else {
            tuple(py, out).map(Bound::into_any)
        };
    }

    let mut arrays = Vec::with_capacity(I);
    for (obj, name) in inputs {
        arrays.push((float_array(obj, name, false)?, name));
    }
    let readonly: Vec<_> = arrays.iter().map(|(a, _)| a.readonly()).collect();
    let shapes: Vec<(&str, Vec<usize>)> = arrays
        .iter()
        .zip(&readonly)
        .map(|((_, name), r)| (*name, r.as_array().shape().to_vec()))
        .collect();
    let shape = broadcast_shape(&shapes)?;
    let base: Vec<ArrayViewD<'_, f64>> = readonly.iter().map(|r| r.as_array()).collect();
    let views: Vec<ArrayViewD<'_, f64>> = base
        .iter()
        .map(|v| {
            v.broadcast(IxDyn(&shape))
                .ok_or_else(|| PyValueError::new_err("shapes cannot be broadcast together"))
        })
        .collect::<PyResult<_>>()?;

    let outputs: Vec<Bound<'py, PyArrayDyn<f64>>> =
        (0..O).map(|_| zeros(py, &shape)).collect::<PyResult<_>>()?;
    let mut writers: Vec<_> = outputs.iter().map(|a| a.readwrite()).collect();
    let mut slices: Vec<&mut [f64]> = writers
        .iter_mut()
        .map(|w| w.as_slice_mut())
        .collect::<Result<_, _>>()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;

    let count: usize = shape.iter().product();
    let work = || -> CoreResult<()> {
        let mut iters: Vec<_> = views.iter().map(|v| v.iter()).collect();
        for k in 0..count {
            let mut x = [0.0; I];
            for (slot, it) in x.iter_mut().zip(iters.iter_mut()) {
                if let Some(value) = it.next() {
                    *slot = *value;
                }
            }
            let y = f(x)?;
            for (out, value) in slices.iter_mut().zip(y) {
                out[k] = value;
            }
        }
        Ok(())
    };
    if count >= DETACH_THRESHOLD {
        py.detach(|| guarded(work))?
    } else {
        guarded(work)?
    }
    .map_err(CoreError)?;
    drop(writers);

    if shape.is_empty() {
        let values: Vec<f64> = outputs
            .iter()
            .map(|a| {
                a.readonly()
                    .as_array()
                    .iter()
                    .next()
                    .copied()
                    .unwrap_or(f64::NAN)
            })
            .collect();
        return if O == 1 {
            values[0].into_bound_py_any(py)
        } else {
            PyTuple::new(py, values).map(Bound::into_any)
        };
    }
    if O == 1 {
        Ok(outputs
            .into_iter()
            .next()
            .map(Bound::into_any)
            .unwrap_or_else(|| py.None().into_bound(py)))
    } else {
        PyTuple::new(py, outputs).map(Bound::into_any)
    }
}

/// Inputs broadcast against each other like a ufunc's operands, each copied in
/// row-major order into a vector over the broadcast shape: the equal-length slices
/// a core batch function (e.g. `PwmDriver::duty_cycles`) takes.
pub struct Columns<const I: usize> {
    /// The broadcast shape (`()` for scalars).
    pub shape: Vec<usize>,
    /// Each input's values over `shape`, row-major.
    pub values: [Vec<f64>; I],
}

impl<const I: usize> Columns<I> {
    /// Number of elements of the broadcast shape.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }
}

/// [`Columns`] of the named inputs.
///
/// # Errors
/// `ValueError` when the shapes do not broadcast, `TypeError` for non-real dtypes,
/// `MemoryError` when the broadcast copies cannot be allocated.
pub fn broadcast_columns<const I: usize>(
    inputs: [(&Bound<'_, PyAny>, &'static str); I],
) -> PyResult<Columns<I>> {
    let arrays = inputs
        .iter()
        .map(|(obj, name)| float_array(obj, name, false))
        .collect::<PyResult<Vec<_>>>()?;
    let readonly: Vec<_> = arrays.iter().map(|a| a.readonly()).collect();
    let shapes: Vec<(&str, Vec<usize>)> = inputs
        .iter()
        .zip(&readonly)
        .map(|((_, name), r)| (*name, r.as_array().shape().to_vec()))
        .collect();
    let shape = broadcast_shape(&shapes)?;
    let too_large = || {
        PyMemoryError::new_err(format!(
            "broadcasting {} to shape {} needs more memory than is available",
            shapes
                .iter()
                .map(|(n, _)| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", "),
            shape_str(&shape)
        ))
    };
    let count = shape
        .iter()
        .try_fold(1usize, |n, &len| n.checked_mul(len))
        .ok_or_else(too_large)?;
    let mut values: [Vec<f64>; I] = std::array::from_fn(|_| Vec::new());
    for (column, r) in values.iter_mut().zip(&readonly) {
        let view = r.as_array();
        let view = view
            .broadcast(IxDyn(&shape))
            .ok_or_else(|| PyValueError::new_err("shapes cannot be broadcast together"))?;
        column.try_reserve_exact(count).map_err(|_| too_large())?;
        column.extend(view.iter().copied());
    }
    Ok(Columns { shape, values })
}

/// Run `work` (guarded against panics), releasing the GIL when `count` elements
/// make the release worth its cost.
pub fn run_batch<T: Send>(
    py: Python<'_>,
    count: usize,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    if count >= DETACH_THRESHOLD {
        py.detach(|| guarded(work))
    } else {
        guarded(work)
    }
}

/// A zero-filled C-contiguous bool array from `numpy.zeros` (see [`zeros`]).
pub fn bool_zeros<'py>(py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
    let dims = PyTuple::new(py, shape)?;
    Ok(numpy(py)?
        .call_method1(intern!(py, "zeros"), (dims, intern!(py, "bool")))?
        .cast_into::<PyArrayDyn<bool>>()?)
}

/// Turn output `index` of an element-wise result (0.0 / 1.0) into booleans: a
/// Python `bool` for scalar results, a `bool` array otherwise.
pub fn flag_output<'py>(result: Bound<'py, PyAny>, index: usize) -> PyResult<Bound<'py, PyAny>> {
    let py = result.py();
    let tuple = result.cast_into::<PyTuple>()?;
    let mut items: Vec<Bound<'py, PyAny>> = tuple.iter().collect();
    let item = &items[index];
    let flag = if let Ok(x) = item.extract::<f64>()
        && item.is_instance_of::<PyFloat>()
    {
        pyo3::types::PyBool::new(py, x != 0.0).to_owned().into_any()
    } else {
        item.call_method1(intern!(py, "astype"), (intern!(py, "bool"),))?
    };
    items[index] = flag;
    PyTuple::new(py, items).map(Bound::into_any)
}

/// A 1-D float64 array copied into a `Vec` (for core functions that take slices).
pub fn float_vec(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let array = float_array(obj, name, false)?;
    let readonly = array.readonly();
    let view = readonly.as_array();
    if view.ndim() != 1 {
        return Err(PyValueError::new_err(format!(
            "`{name}` has shape {}, expected a 1-D sequence",
            shape_str(view.shape())
        )));
    }
    Ok(view.iter().copied().collect())
}

/// A real parameter: a Python int beyond float range becomes ±inf (which the core
/// then refuses, naming the parameter) instead of pyo3's unnamed `OverflowError`.
///
/// # Errors
/// As [`real_named`], with "a parameter" for the name.
pub fn real(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    real_named(obj, "a parameter")
}

/// [`real`] for the argument `name`, whose errors name it: `TypeError` for a
/// complex number, a string, an array with dimensions (e.g. `dt=np.array([0.01])`:
/// a scalar is wanted, so the array's shape is given) or anything else without a
/// real value. pyo3 only attaches the argument's name as a note, which `str(error)`
/// does not show.
///
/// # Errors
/// `TypeError` naming `name` as above.
pub fn real_named(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let refuse =
        |what: String| PyTypeError::new_err(format!("`{name}` must be a real number, got {what}"));
    if obj.is_exact_instance_of::<PyFloat>() {
        return obj.extract::<f64>();
    }
    if is_complex(obj) || obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(refuse(obj.get_type().name()?.to_string()));
    }
    if let Ok(array) = obj.cast::<PyUntypedArray>()
        && array.ndim() > 0
    {
        return Err(refuse(format!(
            "an array of shape {} (pass a scalar)",
            shape_str(array.shape())
        )));
    }
    match obj.extract::<f64>() {
        Ok(x) => Ok(x),
        Err(e)
            if obj.is_instance_of::<PyInt>()
                && e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) =>
        {
            let negative = obj.lt(0)?;
            Ok(if negative {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            })
        }
        Err(_) => Err(refuse(obj.get_type().name()?.to_string())),
    }
}

/// Extractors for `#[pyo3(from_py_with = crate::convert::named::NAME)]`: each is
/// [`real_named`] for the argument `NAME`, so that its errors name it.
pub mod named {
    use pyo3::prelude::*;

    macro_rules! named_reals {
        ($($name:ident),* $(,)?) => {
            $(
                #[doc = concat!("[`real_named`](super::real_named) for `", stringify!($name), "`.")]
                pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
                    super::real_named(obj, stringify!($name))
                }
            )*
        };
    }

    named_reals!(
        angular_acceleration,
        angular_rate,
        atol,
        back_emf_per_speed,
        capacity_amp_hours,
        command_period,
        convergence_gain,
        current_gain,
        damping,
        decay_rate,
        dt,
        effective_inertia,
        error_bound,
        friction_rate,
        gain,
        gear_ratio,
        gravity,
        heading,
        half_height,
        half_track,
        half_width,
        heading_gain,
        hub_and_wheel_inertia,
        hub_mass,
        initial_speed,
        inner_radius,
        input_gain,
        k1,
        k2,
        limit,
        linear_acceleration,
        load_inertia,
        mass,
        max_speed,
        max_turn_rate,
        min_speed,
        min_step,
        mission_duration,
        mission_energy,
        offset,
        outer_radius,
        radius,
        ratio,
        resistance,
        right_wheel_angle,
        robot_mass,
        rolling_resistance,
        rotor_inertia,
        rtol,
        speed,
        speed_constant,
        speed_fraction,
        speed_tolerance,
        step_voltage,
        supply_voltage,
        switching_period,
        t,
        t0,
        t1,
        tolerance,
        torque_constant,
        turn_rate,
        viscous_friction,
        voltage,
        voltage_gain,
        wheel_mass,
        wheel_radius,
        yaw_inertia,
    );
}

/// A Python or NumPy complex scalar (whose `__float__` would drop the imaginary
/// part with only a warning).
fn is_complex(obj: &Bound<'_, PyAny>) -> bool {
    if obj.is_exact_instance_of::<PyFloat>() || obj.is_exact_instance_of::<PyInt>() {
        return false;
    }
    if obj.is_instance_of::<pyo3::types::PyComplex>() {
        return true;
    }
    obj.getattr(intern!(obj.py(), "dtype"))
        .and_then(|d| d.getattr(intern!(obj.py(), "kind")))
        .and_then(|k| k.extract::<String>())
        .is_ok_and(|k| k == "c")
}

/// A count (robots, steps, samples): a non-negative integer, else `ParameterError`
/// naming it.
fn count(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<usize> {
    if !obj.is_instance_of::<PyInt>() && obj.getattr(intern!(obj.py(), "__index__")).is_err() {
        return Err(PyTypeError::new_err(format!(
            "`{name}` must be an integer, got {}",
            obj.get_type().name()?
        )));
    }
    obj.extract::<usize>().map_err(|_| {
        let shown = obj.repr().map(|r| r.to_string()).unwrap_or_default();
        crate::error::ParameterError::new_err(format!(
            "parameter `{name}` = {shown} must be a non-negative integer below 2**64"
        ))
    })
}

/// [`count`] named `robots`.
pub fn robots(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "robots")
}

/// [`count`] named `robots`, optional.
pub fn optional_robots(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        Ok(None)
    } else {
        count(obj, "robots").map(Some)
    }
}

/// [`count`] named `steps`.
pub fn steps(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "steps")
}

/// [`count`] named `steps`, optional.
pub fn optional_steps(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        Ok(None)
    } else {
        count(obj, "steps").map(Some)
    }
}

/// [`count`] named `samples`. Its upper bound is the core's (e.g.
/// `uav::MAX_MODEL_SAMPLES` for a model-based speed map), checked before it
/// allocates.
pub fn samples(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "samples")
}

/// [`count`] named `max_steps`.
pub fn max_steps(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "max_steps")
}

/// [`count`] named `first_robot` (an index).
pub fn first_robot(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "first_robot")
}

/// [`count`] named `robot` (an index).
pub fn robot(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    count(obj, "robot")
}

/// The most worker threads a `threads=` argument may ask for: far more than any
/// machine's cores, low enough that a typo cannot spawn a million threads.
pub const MAX_THREADS: usize = 1024;

/// The `threads=` argument of the rollouts: `None` (rayon's global pool, sized by
/// `RAYON_NUM_THREADS` or the number of cores) or an int in `1..=MAX_THREADS`.
///
/// # Errors
/// `TypeError` for a non-integer, `ParameterError` naming `threads` otherwise.
pub fn optional_threads(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        return Ok(None);
    }
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(
            "`threads` must be an integer or None, got bool",
        ));
    }
    let n = count(obj, "threads")?;
    if !(1..=MAX_THREADS).contains(&n) {
        return Err(crate::error::ParameterError::new_err(format!(
            "parameter `threads` = {n} must lie in [1, {MAX_THREADS}] (or be None for \
             rayon's global pool)"
        )));
    }
    Ok(Some(n))
}

/// How many pools of distinct sizes [`threads`] keeps; the least recently used
/// one beyond that is dropped (its threads end once no call uses it).
const KEPT_POOLS: usize = 4;

/// Where a rollout's work runs ([`threads`]); pass it to [`install`].
pub enum Threads {
    /// Rayon's global pool (`threads=None`).
    Global,
    /// The calling thread alone (`threads=1`), through the core's
    /// [`on_this_thread`](diffdrive_core::rollout::on_this_thread): a pool of one
    /// worker did the same work on its thread while the caller waited, and the
    /// hand-over cost more than a short rollout takes.
    Caller,
    /// A pool of that many workers (`threads=k`, k > 1).
    Pool(Arc<rayon::ThreadPool>),
}

/// Where a rollout with `threads=` runs: `None` on rayon's global pool, 1 on the
/// calling thread, k > 1 on a pool of k workers.
///
/// A pool is kept for later calls with the same count (up to [`KEPT_POOLS`]
/// counts): starting the threads anew on every call cost 0.8 ms per call here
/// (measured through Python: a 4096-robot, 1000-step one-state rollout took
/// 1.8 ms with `threads=2` against 1.0 ms with rayon's global pool of 2).
///
/// # Errors
/// `RuntimeError` when the OS refuses the threads.
pub fn threads(threads: Option<usize>) -> PyResult<Threads> {
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let n = match threads {
        None => return Ok(Threads::Global),
        Some(1) => return Ok(Threads::Caller),
        Some(n) => n,
    };
    // A panic elsewhere while the lock was held leaves a list that is still valid.
    let mut pools = POOLS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(at) = pools.iter().position(|(count, _)| *count == n) {
        let entry = pools.remove(at);
        let pool = Arc::clone(&entry.1);
        pools.push(entry);
        return Ok(Threads::Pool(pool));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| {
            PyRuntimeError::new_err(format!("`threads` = {n}: cannot start the threads: {e}"))
        })?;
    let pool = Arc::new(pool);
    if pools.len() == KEPT_POOLS {
        pools.remove(0);
    }
    pools.push((n, Arc::clone(&pool)));
    Ok(Threads::Pool(pool))
}

/// Run `work` where `threads` says: on the caller's pool, on the calling thread
/// alone, or inside a pool (its parallel loops then use that pool's threads).
pub fn install<T: Send>(threads: &Threads, work: impl FnOnce() -> T + Send) -> T {
    match threads {
        Threads::Global => work(),
        Threads::Caller => diffdrive_core::rollout::on_this_thread(work),
        Threads::Pool(pool) => pool.install(work),
    }
}

/// A C-contiguous float64 array of `shape` from the NumPy function `constructor`
/// (`numpy.empty` or `numpy.zeros`), so that a failed allocation is NumPy's
/// `MemoryError` (rust-numpy's constructor would panic).
fn numpy_array<'py>(
    py: Python<'py>,
    constructor: &Bound<'py, pyo3::types::PyString>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let dims = PyTuple::new(py, shape)?;
    Ok(numpy(py)?
        .call_method1(constructor, (dims,))?
        .cast_into::<PyArrayDyn<f64>>()?)
}

/// An uninitialised float64 array for a rollout's output: every rollout writes
/// each of its values before returning it (tested for every model, closed loop,
/// policy and user model) and drops it on an error, so none of its former contents
/// is ever seen. A large one is the core's [`OutputBuffer::recycled`] (the memory of
/// an output dropped earlier when one fits, its pages still resident), owned by an
/// [`OutputMemory`] as the array's base; a small one (below 4 MiB), or one the OS
/// refuses to map, is `numpy.empty`'s. `numpy.zeros` would cost a pass over it: its
/// `calloc` clears memory it reuses from the heap (sizes up to glibc's 32 MiB mmap
/// threshold), one core writing the whole output before the rollout writes it.
pub fn empty<'py>(py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let len = shape.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    match len.and_then(OutputBuffer::recycled) {
        Some(buffer) => {
            let memory = Bound::new(py, OutputMemory(buffer))?;
            let values: &[f64] = &memory.get().0;
            let view = ArrayViewD::from_shape(IxDyn(shape), values)
                .map_err(|e| PyRuntimeError::new_err(format!("output view: {e}")))?;
            // SAFETY: `memory` owns the mapping the view borrows and becomes the
            // array's base, so the mapping lives (and does not move: it is an OS
            // mapping, not the object's bytes) as long as the array and its views.
            // The array is the only way to the values: `OutputMemory` has no
            // Python-visible access to its buffer.
            let base = memory.clone().into_any();
            let array = unsafe { PyArrayDyn::borrow_from_array(&view, base) };
            Ok(array)
        }
        None => numpy_array(py, intern!(py, "empty"), shape),
    }
}

/// The memory of a rollout's output array (its `base`): a core [`OutputBuffer`],
/// whose mapping becomes a spare for the next output when the array and its views
/// are gone. Not constructible from Python.
#[pyclass(frozen, module = "diffdrive", name = "OutputMemory")]
pub struct OutputMemory(OutputBuffer);

/// A zero-filled float64 array from `numpy.zeros` (its `calloc` clears reused heap
/// memory; fresh pages come zeroed from the OS).
pub fn zeros<'py>(py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    numpy_array(py, intern!(py, "zeros"), shape)
}

/// [`count`] named `control_period`, at least 1.
pub fn control_period(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let k = count(obj, "control_period")?;
    if k == 0 {
        return Err(crate::error::ParameterError::new_err(
            "parameter `control_period` = 0 must be at least 1 (integrator steps between \
             controller calls)",
        ));
    }
    Ok(k)
}
