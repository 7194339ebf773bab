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

/// A frozen model class: the keyword arguments that rebuild it, in order.
pub trait Fields {
    /// `(keyword, value)` pairs such that `Class(**dict(fields))` equals `self`.
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>>;
}

/// The model's [`Dynamics::STATE_NAMES`](diffdrive_core::Dynamics::STATE_NAMES).
pub fn state_names<M: diffdrive_core::Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    _: &M,
) -> &'static [&'static str] {
    M::STATE_NAMES
}
/// The model's state units.
pub fn state_units<M: diffdrive_core::Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    _: &M,
) -> &'static [&'static str] {
    M::STATE_UNITS
}
/// The model's input names.
pub fn input_names<M: diffdrive_core::Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    _: &M,
) -> &'static [&'static str] {
    M::INPUT_NAMES
}
/// The model's input units.
pub fn input_units<M: diffdrive_core::Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    _: &M,
) -> &'static [&'static str] {
    M::INPUT_UNITS
}

/// A nested model as a field.
pub fn object<'py, T: pyo3::PyClass + Into<pyo3::PyClassInitializer<T>>>(
    py: Python<'py>,
    name: &'static str,
    value: T,
) -> PyResult<Field<'py>> {
    Ok((name, Bound::new(py, value)?.into_any()))
}

/// `#[pymethods]` of a frozen model class: `__repr__`, `__hash__` and
/// `__getnewargs_ex__` from its [`Fields`], plus the class's own methods; with
/// `dynamics(NX, NU, step_fn)` also `derivative`, `step` (through
/// [`crate::integrate`]'s `step_fn`) and the `STATE_SIZE` / `INPUT_SIZE` constants.
macro_rules! frozen_class {
    ($class:ty { $($body:tt)* }) => {
        #[pyo3::pymethods]
        impl $class {
            fn __repr__(&self, py: pyo3::Python<'_>) -> pyo3::PyResult<String> {
                $crate::model::repr(
                    <Self as pyo3::PyClass>::NAME,
                    &$crate::model::Fields::fields(self, py)?,
                )
            }
            fn __hash__(&self, py: pyo3::Python<'_>) -> pyo3::PyResult<isize> {
                $crate::model::hash(py, &$crate::model::Fields::fields(self, py)?)
            }
            fn __getnewargs_ex__<'py>(
                &self,
                py: pyo3::Python<'py>,
            ) -> pyo3::PyResult<(
                pyo3::Bound<'py, pyo3::types::PyTuple>,
                pyo3::Bound<'py, pyo3::types::PyDict>,
            )> {
                $crate::model::newargs_ex(py, &$crate::model::Fields::fields(self, py)?)
            }
            $($body)*
        }
    };
    ($class:ty, dynamics($nx:literal, $nu:literal, $step:ident) { $($body:tt)* }) => {
        $crate::model::frozen_class!($class {
            /// Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
            /// are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
            /// the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
            /// state units per second.
            fn derivative<'py>(
                &self,
                py: pyo3::Python<'py>,
                state: &pyo3::Bound<'py, pyo3::PyAny>,
                input: &pyo3::Bound<'py, pyo3::PyAny>,
            ) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyTuple>> {
                $crate::integrate::derivative::<_, $nx, $nu>(py, &self.0, state, input)
            }
            /// The state after ``dt`` seconds (> 0) with ``input`` held constant
            /// (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
            /// ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
            /// the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
            /// for a wrong length or an unknown or unavailable ``method``.
            #[pyo3(signature = (state, input, dt, method = "rk4"))]
            fn step<'py>(
                &self,
                py: pyo3::Python<'py>,
                state: &pyo3::Bound<'py, pyo3::PyAny>,
                input: &pyo3::Bound<'py, pyo3::PyAny>,
                #[pyo3(from_py_with = crate::convert::named::dt)] dt: f64,
                method: &str,
            ) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyTuple>> {
                $crate::integrate::$step::<_, $nx, $nu>(
                    py,
                    &self.0,
                    <Self as pyo3::PyClass>::NAME,
                    state,
                    input,
                    dt,
                    method,
                )
            }
            /// The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
            /// (forward-mode dual numbers through the same definition the rollouts
            /// integrate; central differences only where the model reads a measured
            /// table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
            /// (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
            /// ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
            fn linearize<'py>(
                &self,
                py: pyo3::Python<'py>,
                state: &pyo3::Bound<'py, pyo3::PyAny>,
                input: &pyo3::Bound<'py, pyo3::PyAny>,
            ) -> pyo3::PyResult<(pyo3::Bound<'py, pyo3::PyAny>, pyo3::Bound<'py, pyo3::PyAny>)> {
                $crate::integrate::linearize::<_, $nx, $nu>(py, &self.0, state, input)
            }
            /// Names of the state components, in order (e.g. ``("x", "y", "psi")``).
            #[getter]
            fn state_names<'py>(&self, py: pyo3::Python<'py>) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyTuple>> {
                $crate::integrate::names(py, $crate::model::state_names::<_, $nx, $nu>(&self.0))
            }
            /// SI units of the state components, in order (e.g. ``("m", "m", "rad")``).
            #[getter]
            fn state_units<'py>(&self, py: pyo3::Python<'py>) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyTuple>> {
                $crate::integrate::names(py, $crate::model::state_units::<_, $nx, $nu>(&self.0))
            }
            /// Names of the input components, in order (e.g. ``("v", "omega")``).
            #[getter]
            fn input_names<'py>(&self, py: pyo3::Python<'py>) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyTuple>> {
                $crate::integrate::names(py, $crate::model::input_names::<_, $nx, $nu>(&self.0))
            }
            /// SI units of the input components, in order (``"%"`` for a duty cycle).
            #[getter]
            fn input_units<'py>(&self, py: pyo3::Python<'py>) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyTuple>> {
                $crate::integrate::names(py, $crate::model::input_units::<_, $nx, $nu>(&self.0))
            }
            /// Number of states nx: the length of ``state``.
            #[classattr]
            const STATE_SIZE: usize = $nx;
            /// Number of inputs nu: the length of ``input``.
            #[classattr]
            const INPUT_SIZE: usize = $nu;
            $($body)*
        });
    };
}
pub(crate) use frozen_class;
