//! The fixed-step methods as a Python `method=` string, and the single-step calls
//! every model class exposes (`derivative`, `step`).

use diffdrive_core::error::check;
use diffdrive_core::integrate::{Dynamics, Euler, ExactStep, FixedStep, Input, Rk4, State};
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{tuple, vector};
use crate::error::CoreError;

/// A fixed-step method chosen by name from Python.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Forward Euler.
    Euler,
    /// Classic RK4 (the default).
    Rk4,
    /// The model's closed-form zero-order-hold step.
    Exact,
}

impl Method {
    /// Parse `"euler"`, `"rk4"` or `"exact"`; `has_exact` says whether the model has a
    /// closed-form step, `model` names it in the message.
    pub fn parse(name: &str, has_exact: bool, model: &str) -> PyResult<Self> {
        match name {
            "rk4" => Ok(Self::Rk4),
            "euler" => Ok(Self::Euler),
            "exact" if has_exact => Ok(Self::Exact),
            "exact" => Err(PyValueError::new_err(format!(
                "method 'exact' is not available for {model} (it has no closed-form step); \
                 use 'rk4' or 'euler'"
            ))),
            other => Err(PyValueError::new_err(format!(
                "unknown method '{other}'; expected {}",
                if has_exact {
                    "'rk4', 'euler' or 'exact'"
                } else {
                    "'rk4' or 'euler'"
                }
            ))),
        }
    }
}

/// `ẋ = f(x, u)` of `model` for Python sequences, as a tuple.
pub fn derivative<'py, M, const NX: usize, const NU: usize>(
    py: Python<'py>,
    model: &M,
    state: &Bound<'py, PyAny>,
    input: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyTuple>>
where
    M: Dynamics<NX, NU>,
{
    let x = State::<NX>::from(vector::<NX>(state, "state")?);
    let u = Input::<NU>::from(vector::<NU>(input, "input")?);
    let dx = model.derivative(&x, &u);
    tuple(py, dx.into())
}

/// One fixed step of a model without a closed-form step.
pub fn step<'py, M, const NX: usize, const NU: usize>(
    py: Python<'py>,
    model: &M,
    name: &str,
    state: &Bound<'py, PyAny>,
    input: &Bound<'py, PyAny>,
    dt: f64,
    method: &str,
) -> PyResult<Bound<'py, PyTuple>>
where
    M: Dynamics<NX, NU>,
{
    let method = Method::parse(method, false, name)?;
    let (x, u, dt) = step_arguments::<NX, NU>(state, input, dt)?;
    let next = match method {
        Method::Euler => Euler.step(model, &x, &u, dt),
        Method::Rk4 | Method::Exact => Rk4.step(model, &x, &u, dt),
    };
    tuple(py, next.into())
}

/// One fixed step of a model that also has a closed-form step.
pub fn step_with_exact<'py, M, const NX: usize, const NU: usize>(
    py: Python<'py>,
    model: &M,
    name: &str,
    state: &Bound<'py, PyAny>,
    input: &Bound<'py, PyAny>,
    dt: f64,
    method: &str,
) -> PyResult<Bound<'py, PyTuple>>
where
    M: ExactStep<NX, NU>,
{
    let method = Method::parse(method, true, name)?;
    let (x, u, dt) = step_arguments::<NX, NU>(state, input, dt)?;
    let next = match method {
        Method::Euler => Euler.step(model, &x, &u, dt),
        Method::Rk4 => Rk4.step(model, &x, &u, dt),
        Method::Exact => model.exact_step(&x, &u, dt),
    };
    tuple(py, next.into())
}

fn step_arguments<const NX: usize, const NU: usize>(
    state: &Bound<'_, PyAny>,
    input: &Bound<'_, PyAny>,
    dt: f64,
) -> PyResult<(State<NX>, Input<NU>, f64)> {
    let dt = check::time_step(dt).map_err(CoreError)?;
    let x = State::<NX>::from(vector::<NX>(state, "state")?);
    let u = Input::<NU>::from(vector::<NU>(input, "input")?);
    Ok((x, u, dt))
}

/// Rows of a `(nx,)` or `(N, nx)` array argument, as `(values, rows, batched)`.
pub fn rows_of(
    obj: &Bound<'_, PyAny>,
    name: &str,
    width: usize,
) -> PyResult<(Vec<f64>, usize, bool)> {
    let array = crate::convert::float_array(obj, name, true)?;
    let shape = array.shape().to_vec();
    let values = array.readonly().as_slice()?.to_vec();
    match shape.as_slice() {
        [w] if *w == width => Ok((values, 1, false)),
        [n, w] if *w == width && *n >= 1 => Ok((values, *n, true)),
        _ => Err(PyValueError::new_err(format!(
            "`{name}` has shape {}, expected ({width},) or (N, {width})",
            crate::convert::shape_str(&shape)
        ))),
    }
}

/// `(A, B)` as float64 arrays `(nx, nx)`, `(nx, nu)`, or stacked `(N, ·, ·)` when
/// `batched`, from per-robot row-major blocks.
pub fn jacobian_arrays<'py>(
    py: Python<'py>,
    a: Vec<f64>,
    b: Vec<f64>,
    rows: usize,
    nx: usize,
    nu: usize,
    batched: bool,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let a = numpy::PyArray::from_vec(py, a);
    let b = numpy::PyArray::from_vec(py, b);
    if batched {
        Ok((
            a.reshape([rows, nx, nx])?.into_any(),
            b.reshape([rows, nx, nu])?.into_any(),
        ))
    } else {
        Ok((
            a.reshape([nx, nx])?.into_any(),
            b.reshape([nx, nu])?.into_any(),
        ))
    }
}

/// `model.linearize(state, input)`: the exact Jacobians of a compiled model
/// ([`diffdrive_core::linearize::linearize`]) at one `(nx,)` state or at each of
/// `(N, nx)` states (the input `(nu,)` shared or `(N, nu)`).
pub fn linearize<'py, M, const NX: usize, const NU: usize>(
    py: Python<'py>,
    model: &M,
    state: &Bound<'py, PyAny>,
    input: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)>
where
    M: Dynamics<NX, NU>,
{
    let (x, n, batched) = rows_of(state, "state", NX)?;
    let (u, nu_rows, u_batched) = rows_of(input, "input", NU)?;
    if nu_rows != n && nu_rows != 1 {
        return Err(PyValueError::new_err(format!(
            "`input` has {nu_rows} rows but `state` has {n}: give one input or one per state"
        )));
    }
    check_finite_values("state", &x)?;
    check_finite_values("input", &u)?;
    let (mut a, mut b) = (
        Vec::with_capacity(n * NX * NX),
        Vec::with_capacity(n * NX * NU),
    );
    for row in 0..n {
        let xr = State::<NX>::from_column_slice(&x[row * NX..][..NX]);
        let ur_at = if nu_rows == 1 { 0 } else { row * NU };
        let ur = Input::<NU>::from_column_slice(&u[ur_at..][..NU]);
        let lin = diffdrive_core::linearize::linearize(model, &xr, &ur);
        a.extend(lin.a.transpose().iter());
        b.extend(lin.b.transpose().iter());
    }
    jacobian_arrays(py, a, b, n, NX, NU, batched || u_batched)
}

/// Every value finite, or a `ValueError` naming the argument and the first bad one.
pub fn check_finite_values(name: &str, values: &[f64]) -> PyResult<()> {
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be finite: element {i} is {v}"
        )));
    }
    Ok(())
}

/// A model's state or input names or units as a Python tuple of str.
pub fn names<'py>(py: Python<'py>, names: &[&str]) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, names)
}
