//! `Unicycle` (notes §6, eq. (10)–(12)).

use diffdrive_core::kinematics::Unicycle;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::integrate;

/// Unicycle kinematics (notes §6, eq. (10)–(12)).
///
/// State ``(x, y, psi)`` in (m, m, rad), input ``(v, omega)`` in (m/s, rad/s)::
///
///     dx/dt = v cos(psi),  dy/dt = v sin(psi),  dpsi/dt = omega
///
/// It has no parameters. ``step`` supports ``method="exact"``: the closed-form
/// circular arc (a line when ``omega = 0``) under a constant input.
#[pyclass(frozen, eq, module = "diffdrive", name = "Unicycle")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PyUnicycle(pub Unicycle);

#[pymethods]
impl PyUnicycle {
    #[new]
    fn new() -> Self {
        Self(Unicycle)
    }

    /// Time derivative ``(dx/dt, dy/dt, dpsi/dt)`` (m/s, m/s, rad/s) at ``state``
    /// ``(x, y, psi)`` under ``input`` ``(v, omega)``.
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        integrate::derivative(py, &self.0, state, input)
    }

    /// The state after ``dt`` seconds (> 0) with ``input`` held constant, by
    /// ``method`` ``"rk4"`` (default), ``"euler"`` or ``"exact"``.
    #[pyo3(signature = (state, input, dt, method = "rk4"))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
        dt: f64,
        method: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        integrate::step_with_exact(py, &self.0, "Unicycle", state, input, dt, method)
    }

    /// Number of states, 3.
    #[classattr]
    const STATE_SIZE: usize = 3;
    /// Number of inputs, 2.
    #[classattr]
    const INPUT_SIZE: usize = 2;

    fn __repr__(&self) -> &'static str {
        "Unicycle()"
    }

    fn __hash__(&self) -> isize {
        // Every unicycle equals every other: one hash for all.
        0x756e_6963
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> Bound<'py, PyTuple> {
        PyTuple::empty(py)
    }
}
