//! `Unicycle`, `WheelGeometry` and the controllability test (notes §6, eq.
//! (10)–(14)).

use diffdrive_core::kinematics::{self, Unicycle, WheelGeometry};
use nalgebra::SMatrix;
use numpy::PyArrayMethods;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{elementwise, float_array, matrix, shape_str};
use crate::error::CoreError;
use crate::model::{self, Field, Fields, frozen_class};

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

impl Fields for PyUnicycle {
    fn fields<'py>(&self, _: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(Vec::new())
    }
}

frozen_class!(PyUnicycle, dynamics(3, 2, step_with_exact) {
    #[new]
    fn new() -> Self {
        Self(Unicycle)
    }
});

/// A static matrix as a float64 array.
pub fn matrix_of<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &SMatrix<f64, R, C>,
) -> PyResult<Bound<'py, PyAny>> {
    let row_major: Vec<f64> = m.transpose().iter().copied().collect();
    Ok(matrix(py, R, C, &row_major)?.into_any())
}

/// Wheel radius and half track (notes §9 A1, eq. (13)–(14)): the map between wheel
/// speeds ``(omega_r, omega_l)`` (rad/s) and body velocity ``(v, omega)`` (m/s,
/// rad/s), rolling without slip.
///
/// Keyword arguments (finite, > 0): ``wheel_radius`` r (m), ``half_track`` b, the
/// distance from the axle midpoint to each wheel (m). The maps broadcast like ufuncs.
#[pyclass(frozen, eq, module = "diffdrive", name = "WheelGeometry")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyWheelGeometry(pub WheelGeometry);

impl Fields for PyWheelGeometry {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![
            model::float(py, "wheel_radius", self.0.wheel_radius()),
            model::float(py, "half_track", self.0.half_track()),
        ])
    }
}

frozen_class!(PyWheelGeometry {
    #[new]
    #[pyo3(signature = (*, wheel_radius, half_track))]
    fn new(
        #[pyo3(from_py_with = crate::convert::named::wheel_radius)] wheel_radius: f64,
        #[pyo3(from_py_with = crate::convert::named::half_track)] half_track: f64,
    ) -> PyResult<Self> {
        Ok(Self(
            WheelGeometry::new(wheel_radius, half_track).map_err(CoreError)?,
        ))
    }
    /// Wheel radius r, m.
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.0.wheel_radius()
    }
    /// Half track b, m.
    #[getter]
    fn half_track(&self) -> f64 {
        self.0.half_track()
    }
    /// Body velocity ``(v, omega)`` (m/s, rad/s) from wheel speeds (rad/s):
    /// ``v = r (omega_r + omega_l)/2`` (eq. (13)), ``omega = r (omega_r - omega_l)/(2b)``
    /// (eq. (14)).
    fn body_velocity<'py>(
        &self,
        py: Python<'py>,
        right_speed: &Bound<'py, PyAny>,
        left_speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let g = self.0;
        elementwise(
            py,
            [(right_speed, "right_speed"), (left_speed, "left_speed")],
            move |[r, l]| g.body_velocity(r, l).into(),
        )
    }
    /// Wheel speeds ``(omega_r, omega_l)`` (rad/s) for a body velocity
    /// ``linear_speed`` (m/s), ``angular_speed`` (rad/s): ``(v ± b omega)/r``.
    fn wheel_speeds<'py>(
        &self,
        py: Python<'py>,
        linear_speed: &Bound<'py, PyAny>,
        angular_speed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let g = self.0;
        elementwise(
            py,
            [
                (linear_speed, "linear_speed"),
                (angular_speed, "angular_speed"),
            ],
            move |[v, w]| g.wheel_speeds(v, w).into(),
        )
    }
});

/// A 2-D float64 array as a matrix, or a `ValueError` naming it.
fn dynamic_matrix(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<nalgebra::DMatrix<f64>> {
    let array = float_array(obj, name, false)?;
    let read = array.readonly();
    let view = read.as_array();
    match view.shape() {
        [r, c] => Ok(nalgebra::DMatrix::from_fn(*r, *c, |i, j| view[[i, j]])),
        other => Err(PyValueError::new_err(format!(
            "`{name}` has shape {}, expected a 2-D array",
            shape_str(other)
        ))),
    }
}

/// Whether ``dx/dt = A x + B u`` is controllable: the controllability matrix
/// ``[B, AB, ..., A^(n-1) B]`` has full rank n (notes §6: the unicycle's
/// linearisation is controllable iff v0 ≠ 0), for any ``a`` (n, n) and ``b``
/// (n, m). The rank counts the singular values above
/// ``tolerance · max(sigma_max, 1)`` (relative to the largest, floored at an
/// absolute ``tolerance`` so that a matrix of tiny entries is not full rank by
/// noise; ``1e-9`` suits O(1) physical quantities). ``ValueError`` for shapes
/// that do not fit; ``ParameterError`` for NaN or infinity in ``a`` or ``b``.
#[pyfunction]
#[pyo3(signature = (a, b, tolerance = 1e-9))]
pub fn is_controllable(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::convert::named::tolerance)] tolerance: f64,
) -> PyResult<bool> {
    let (a, b) = (dynamic_matrix(a, "a")?, dynamic_matrix(b, "b")?);
    let n = a.nrows();
    let rank = kinematics::controllability_rank(&a, &b, tolerance).map_err(CoreError)?;
    Ok(rank == n)
}
