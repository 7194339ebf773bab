//! `Unicycle`, `WheelGeometry` and the controllability test (notes §6, eq.
//! (10)–(14)).

use diffdrive_core::integrate::{Input, State};
use diffdrive_core::kinematics::{self, Unicycle, WheelGeometry};
use nalgebra::SMatrix;
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{elementwise, float_array, matrix, shape_str, vector};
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

    /// The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` ``(x, y, psi)`` and
    /// ``input`` ``(v, omega)`` (notes §6)::
    ///
    ///     A = [[0, 0, -v sin psi], [0, 0, v cos psi], [0, 0, 0]]
    ///     B = [[cos psi, 0], [sin psi, 0], [0, 1]]
    ///
    /// as float64 arrays of shape (3, 3) and (3, 2); ``to_statespace(A, B)`` makes a
    /// ``control.StateSpace`` of them.
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        input: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let x = State::<3>::from(vector::<3>(state, "state")?);
        let u = Input::<2>::from(vector::<2>(input, "input")?);
        let (a, b) = Unicycle::linearize(&x, &u);
        Ok((matrix_of(py, &a)?, matrix_of(py, &b)?))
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

/// Fixed-size matrices from NumPy for the shapes the library's models produce.
fn static_matrix<const R: usize, const C: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<SMatrix<f64, R, C>> {
    let array = float_array(obj, name, false)?;
    let read = array.readonly();
    let view = read.as_array();
    if view.shape() != [R, C] {
        return Err(PyValueError::new_err(format!(
            "`{name}` has shape {}, expected ({R}, {C})",
            shape_str(view.shape())
        )));
    }
    Ok(SMatrix::<f64, R, C>::from_fn(|i, j| view[[i, j]]))
}

fn controllable<const N: usize, const M: usize>(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    tolerance: f64,
) -> PyResult<bool> {
    let a = static_matrix::<N, N>(a, "a")?;
    let b = static_matrix::<N, M>(b, "b")?;
    Ok(kinematics::is_controllable(&a, &b, tolerance).map_err(CoreError)?)
}

/// Whether ``dx/dt = A x + B u`` is controllable: the controllability matrix
/// ``[B, AB, ..., A^(n-1) B]`` has full rank n (notes §6: the unicycle's
/// linearisation is controllable iff v0 ≠ 0). Singular values below
/// ``tolerance · max(sigma_max, 1)`` count as zero. Sizes (n, m) of the library's
/// models: (1, 1), (2, 1), (2, 2), (3, 1), (3, 2), (5, 2).
#[pyfunction]
#[pyo3(signature = (a, b, tolerance = 1e-9))]
pub fn is_controllable(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::convert::named::tolerance)] tolerance: f64,
) -> PyResult<bool> {
    let shape_of = |obj: &Bound<'_, PyAny>, name: &str| -> PyResult<Vec<usize>> {
        Ok(float_array(obj, name, false)?.shape().to_vec())
    };
    let (sa, sb) = (shape_of(a, "a")?, shape_of(b, "b")?);
    match (sa.as_slice(), sb.as_slice()) {
        ([1, 1], [1, 1]) => controllable::<1, 1>(a, b, tolerance),
        ([2, 2], [2, 1]) => controllable::<2, 1>(a, b, tolerance),
        ([2, 2], [2, 2]) => controllable::<2, 2>(a, b, tolerance),
        ([3, 3], [3, 1]) => controllable::<3, 1>(a, b, tolerance),
        ([3, 3], [3, 2]) => controllable::<3, 2>(a, b, tolerance),
        ([5, 5], [5, 2]) => controllable::<5, 2>(a, b, tolerance),
        _ => Err(PyValueError::new_err(format!(
            "`a` has shape {} and `b` {}; supported (n, n) and (n, m) pairs: (1, 1), \
             (2, 1), (2, 2), (3, 1), (3, 2), (5, 2)",
            shape_str(&sa),
            shape_str(&sb)
        ))),
    }
}
