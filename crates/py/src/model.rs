//! What every frozen model class shares: a keyword-argument `repr`, pickling through
//! `__getnewargs_ex__`, and a hash consistent with `==`.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// One constructor argument of a model: its keyword and its value as a Python object.
pub type Field<'py> = (&'static str, Bound<'py, PyAny>);

/// `Name(keyword=value, ...)`, with each value's own `repr`, so that
/// `eval(repr(model)) == model`.
pub fn repr(class: &str, fields: &[Field<'_>]) -> PyResult<String> {
    let mut parts = Vec::with_capacity(fields.len());
    for (name, value) in fields {
        parts.push(format!("{name}={}", value.repr()?));
    }
    Ok(format!("{class}({})", parts.join(", ")))
}

/// `((), {keyword: value})`: the arguments `pickle` and `copy` pass back to the
/// keyword-only constructor.
pub fn newargs_ex<'py>(
    py: Python<'py>,
    fields: &[Field<'py>],
) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
    let kwargs = PyDict::new(py);
    for (name, value) in fields {
        kwargs.set_item(name, value)?;
    }
    Ok((PyTuple::empty(py), kwargs))
}

/// The hash of the tuple of field values (equal models hash equally, since equality
/// compares the same values).
pub fn hash(py: Python<'_>, fields: &[Field<'_>]) -> PyResult<isize> {
    PyTuple::new(py, fields.iter().map(|(_, v)| v))?.hash()
}

/// A float field.
pub fn float<'py>(py: Python<'py>, name: &'static str, value: f64) -> Field<'py> {
    (name, pyo3::types::PyFloat::new(py, value).into_any())
}
