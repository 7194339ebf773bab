//! `DormandPrince`: the adaptive embedded 5(4) integrator (zero-order
//! hold; see the models page, integration).

use diffdrive_core::adaptive::DormandPrince;
use diffdrive_core::integrate::{Input, State};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{float_vec, guarded, matrix, tuple, vector};
use crate::error::CoreError;
use crate::model::{self, Field, Fields, frozen_class};
use crate::rollout::{ModelClass, type_name};

/// Adaptive Dormand–Prince 5(4) with the input held constant (zero-order hold).
///
/// Keyword arguments: ``rtol`` (in [0, 1]) and ``atol`` (state units, ≥ 0), not both
/// zero; ``max_steps`` (step attempts per call, default 100000), ``initial_step`` (s,
/// default automatic) and ``min_step`` (s, default 0).
#[pyclass(frozen, eq, module = "diffdrive", name = "DormandPrince")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyDormandPrince(pub DormandPrince);

impl Fields for PyDormandPrince {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let d = &self.0;
        Ok(vec![
            model::float(py, "rtol", d.rtol()),
            model::float(py, "atol", d.atol()),
            ("max_steps", d.max_steps().into_pyobject(py)?.into_any()),
            (
                "initial_step",
                d.initial_step().into_pyobject(py)?.into_any(),
            ),
            model::float(py, "min_step", d.min_step()),
        ])
    }
}

/// Run `$body` with `$m` bound to the Rust model of `model` and `$nx`, `$nu` its
/// sizes, for every model class with dynamics.
macro_rules! with_model {
    ($model:expr, |$m:ident, $nx:ident, $nu:ident| $body:block) => {{
        macro_rules! attempt {
            ($class:ty, $x:literal, $u:literal) => {
                if let Ok(bound) = $model.cast::<$class>() {
                    let $m = bound.get().inner();
                    const $nx: usize = $x;
                    const $nu: usize = $u;
                    return $body;
                }
            };
        }
        crate::rollout::for_each_model!(attempt);
    }};
}

frozen_class!(PyDormandPrince {
    #[new]
    #[pyo3(signature = (
        *,
        rtol,
        atol,
        max_steps = DormandPrince::DEFAULT_MAX_STEPS,
        initial_step = None,
        min_step = 0.0,
    ))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::rtol)] rtol: f64,
        #[pyo3(from_py_with = crate::convert::named::atol)] atol: f64,
        #[pyo3(from_py_with = crate::convert::max_steps)] max_steps: usize,
        initial_step: Option<f64>,
        #[pyo3(from_py_with = crate::convert::named::min_step)] min_step: f64,
    ) -> PyResult<Self> {
        let mut d = DormandPrince::new(rtol, atol)
            .and_then(|d| d.with_max_steps(max_steps))
            .and_then(|d| d.with_min_step(min_step))
            .map_err(CoreError)?;
        if let Some(h) = initial_step {
            d = d.with_initial_step(h).map_err(CoreError)?;
        }
        Ok(Self(d))
    }
    /// Relative tolerance (dimensionless).
    #[getter]
    fn rtol(&self) -> f64 {
        self.0.rtol()
    }
    /// Absolute tolerance, state units.
    #[getter]
    fn atol(&self) -> f64 {
        self.0.atol()
    }
    /// Limit on step attempts per call.
    #[getter]
    fn max_steps(&self) -> usize {
        self.0.max_steps()
    }
    /// First step tried, s (None: automatic).
    #[getter]
    fn initial_step(&self) -> Option<f64> {
        self.0.initial_step()
    }
    /// Smallest step allowed, s.
    #[getter]
    fn min_step(&self) -> f64 {
        self.0.min_step()
    }
    /// Integrate ``model`` from ``state`` at ``t0`` to ``t1`` (s) with ``input`` held;
    /// returns a dict with ``state`` (tuple), ``steps``, ``rejected`` and
    /// ``evaluations``. ``IntegrationError`` if the tolerance cannot be met.
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        model: &Bound<'py, PyAny>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::t0)] t0: f64,
        #[pyo3(from_py_with = crate::convert::named::t1)] t1: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let solver = self.0;
        with_model!(model, |m, NX, NU| {
            let x = State::<NX>::from(vector::<NX>(state, "state")?);
            let u = Input::<NU>::from(vector::<NU>(input, "input")?);
            let solution = py
                .detach(|| guarded(|| solver.integrate(&m, &x, &u, t0, t1)))?
                .map_err(CoreError)?;
            let out = PyDict::new(py);
            out.set_item("state", tuple(py, solution.state.into())?)?;
            out.set_item("steps", solution.steps)?;
            out.set_item("rejected", solution.rejected)?;
            out.set_item("evaluations", solution.evaluations)?;
            Ok(out)
        });
        Err(PyTypeError::new_err(format!(
            "`model` must be a model with dynamics, got {}",
            type_name(model)
        )))
    }
    /// The states at each of ``times`` (s, ≥ t0, non-decreasing) from ``state`` at
    /// ``t0`` with ``input`` held: an array of shape (len(times), nx).
    fn integrate_to_times<'py>(
        &self,
        py: Python<'py>,
        model: &Bound<'py, PyAny>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::t0)] t0: f64,
        times: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let solver = self.0;
        let times = float_vec(times, "times")?;
        with_model!(model, |m, NX, NU| {
            let x = State::<NX>::from(vector::<NX>(state, "state")?);
            let u = Input::<NU>::from(vector::<NU>(input, "input")?);
            let states = py
                .detach(|| guarded(|| solver.integrate_to_times(&m, &x, &u, t0, &times)))?
                .map_err(CoreError)?;
            let flat: Vec<f64> = states.iter().flat_map(|s| s.iter().copied()).collect();
            Ok(matrix(py, states.len(), NX, &flat)?.into_any())
        });
        Err(PyTypeError::new_err(format!(
            "`model` must be a model with dynamics, got {}",
            type_name(model)
        )))
    }
});
