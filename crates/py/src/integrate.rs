//! The fixed-step methods as a Python `method=` string, and the single-step calls
//! every model class exposes (`derivative`, `step`).

use diffdrive_core::error::check;
use diffdrive_core::integrate::{Dynamics, Euler, ExactStep, FixedStep, Input, Rk4, State};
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
