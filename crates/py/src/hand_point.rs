//! `HandPoint`, `CircleReference` and `HandTracker` (notes §8, MODELS.md §7).

use diffdrive_core::hand_point::{CircleReference, HandPoint, HandReference, HandTracker};
use diffdrive_core::integrate::State;
use diffdrive_core::rollout::Controller;
use nalgebra::Vector2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyTuple};

use crate::convert::{elementwise, matrix, tuple, vector};
use crate::error::CoreError;
use crate::model::{self, Field};

/// The hand point at ``offset`` L ahead of the axle midpoint (notes §8, Fig. 10).
///
/// ``offset`` (m) must be finite and non-zero (negative puts the point behind the
/// axle): the input map T(psi) has determinant L.
///
/// The maps accept scalars or arrays and broadcast like NumPy ufuncs.
#[pyclass(frozen, eq, module = "diffdrive", name = "HandPoint")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyHandPoint(pub HandPoint);

impl PyHandPoint {
    fn fields<'py>(&self, py: Python<'py>) -> [Field<'py>; 1] {
        [model::float(py, "offset", self.0.offset())]
    }
}

#[pymethods]
impl PyHandPoint {
    #[new]
    #[pyo3(signature = (*, offset))]
    fn new(offset: f64) -> PyResult<Self> {
        Ok(Self(HandPoint::new(offset).map_err(CoreError)?))
    }
    /// The offset L, m.
    #[getter]
    fn offset(&self) -> f64 {
        self.0.offset()
    }
    /// Hand position ``z = (x, y) + L (cos psi, sin psi)`` (m) of a robot at ``x``,
    /// ``y`` (m) with heading ``psi`` (rad); returns ``(z1, z2)``.
    fn position<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
        psi: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let hand = self.0;
        elementwise(
            py,
            [(x, "x"), (y, "y"), (psi, "psi")],
            move |[x, y, psi]| hand.position(&State::<3>::new(x, y, psi)).into(),
        )
    }
    /// Hand velocity ``dz/dt = T(psi) (v, omega)`` (m/s) for body velocity ``v``
    /// (m/s), ``omega`` (rad/s) at heading ``psi`` (rad); returns ``(dz1, dz2)``.
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        omega: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let hand = self.0;
        elementwise(
            py,
            [(psi, "psi"), (v, "v"), (omega, "omega")],
            move |[psi, v, w]| (hand.input_matrix(psi) * Vector2::new(v, w)).into(),
        )
    }
    /// ``(v, omega) = T(psi)⁻¹ u`` (m/s, rad/s) that makes the hand move at ``u =
    /// (u1, u2)`` (m/s) from heading ``psi`` (rad).
    fn unicycle_input<'py>(
        &self,
        py: Python<'py>,
        psi: &Bound<'py, PyAny>,
        u1: &Bound<'py, PyAny>,
        u2: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let hand = self.0;
        elementwise(
            py,
            [(psi, "psi"), (u1, "u1"), (u2, "u2")],
            move |[psi, u1, u2]| hand.unicycle_input(psi, &Vector2::new(u1, u2)).into(),
        )
    }
    /// The input map ``T(psi) = [[cos psi, -L sin psi], [sin psi, L cos psi]]``
    /// (2×2 array; columns in 1 and m/rad) at heading ``psi`` (rad).
    fn input_matrix<'py>(&self, py: Python<'py>, psi: f64) -> PyResult<Bound<'py, PyAny>> {
        let t = self.0.input_matrix(psi);
        Ok(matrix(py, 2, 2, &[t[(0, 0)], t[(0, 1)], t[(1, 0)], t[(1, 1)]])?.into_any())
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        model::repr("HandPoint", &self.fields(py))
    }
    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        model::hash(py, &self.fields(py))
    }
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        model::newargs_ex(py, &self.fields(py))
    }
}

/// A circle reference for the hand points of a batch of robots (benchmark W3).
///
/// Keyword arguments: ``center`` (x, y) in m (finite), ``radius`` (m, > 0),
/// ``angular_rate`` along the circle (rad/s, finite) and ``robots`` (≥ 1), the number
/// of robots the start phases ``phi_n = 2 pi n / robots`` are spread over.
#[pyclass(frozen, eq, module = "diffdrive", name = "CircleReference")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyCircleReference(pub CircleReference);

impl PyCircleReference {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<[Field<'py>; 4]> {
        let c = &self.0;
        let center = c.center();
        Ok([
            ("center", tuple(py, [center[0], center[1]])?.into_any()),
            model::float(py, "radius", c.radius()),
            model::float(py, "angular_rate", c.angular_rate()),
            ("robots", c.robots().into_pyobject(py)?.into_any()),
        ])
    }
}

#[pymethods]
impl PyCircleReference {
    #[new]
    #[pyo3(signature = (*, center, radius, angular_rate, robots))]
    fn new(
        center: &Bound<'_, PyAny>,
        radius: f64,
        angular_rate: f64,
        robots: usize,
    ) -> PyResult<Self> {
        let [cx, cy] = vector::<2>(center, "center")?;
        Ok(Self(
            CircleReference::new(Vector2::new(cx, cy), radius, angular_rate, robots)
                .map_err(CoreError)?,
        ))
    }
    /// Centre (x, y), m.
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let c = self.0.center();
        tuple(py, [c[0], c[1]])
    }
    /// Radius, m.
    #[getter]
    fn radius(&self) -> f64 {
        self.0.radius()
    }
    /// Angular rate along the circle, rad/s.
    #[getter]
    fn angular_rate(&self) -> f64 {
        self.0.angular_rate()
    }
    /// Number of robots the phases are spread over.
    #[getter]
    fn robots(&self) -> usize {
        self.0.robots()
    }
    /// Start phase ``phi_n = 2 pi n / robots`` of robot ``robot``, rad.
    fn phase(&self, robot: usize) -> f64 {
        self.0.phase(robot)
    }
    /// Wanted hand position ``z_d`` (m) and velocity ``dz_d/dt`` (m/s) of robot
    /// ``robot`` at time ``t`` (s): ``((z1, z2), (dz1, dz2))``.
    fn reference<'py>(
        &self,
        py: Python<'py>,
        robot: usize,
        t: f64,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
        let (z, dz) = self.0.reference(robot, t);
        Ok((tuple(py, [z[0], z[1]])?, tuple(py, [dz[0], dz[1]])?))
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        model::repr("CircleReference", &self.fields(py)?)
    }
    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        model::hash(py, &self.fields(py)?)
    }
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        model::newargs_ex(py, &self.fields(py)?)
    }
}

/// Hand-point tracker (MODELS.md §7): ``u = dz_d/dt + K (z_d - z)``,
/// ``(v, omega) = T(psi)⁻¹ u``, so the hand error decays as ``exp(-K t)`` per axis.
///
/// Keyword arguments: ``hand`` (``HandPoint``), ``gain`` K (1/s, > 0; one number for
/// both axes or a pair ``(K1, K2)``) and ``reference`` (``CircleReference``).
/// A controller for ``rollout_closed_loop`` over the ``Unicycle``.
#[pyclass(frozen, eq, module = "diffdrive", name = "HandTracker")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyHandTracker(pub HandTracker<CircleReference>);

impl PyHandTracker {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<[Field<'py>; 3]> {
        let t = &self.0;
        let gain = t.gain();
        Ok([
            ("hand", Bound::new(py, PyHandPoint(*t.hand()))?.into_any()),
            ("gain", tuple(py, [gain[0], gain[1]])?.into_any()),
            (
                "reference",
                Bound::new(py, PyCircleReference(*t.reference()))?.into_any(),
            ),
        ])
    }
}

#[pymethods]
impl PyHandTracker {
    #[new]
    #[pyo3(signature = (*, hand, gain, reference))]
    fn new(
        hand: &Bound<'_, PyHandPoint>,
        gain: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyCircleReference>,
    ) -> PyResult<Self> {
        let gain =
            if gain.is_instance_of::<PyFloat>() || gain.is_instance_of::<pyo3::types::PyInt>() {
                let k: f64 = gain.extract()?;
                [k, k]
            } else {
                vector::<2>(gain, "gain")?
            };
        Ok(Self(
            HandTracker::new(hand.get().0, Vector2::from(gain), reference.get().0)
                .map_err(CoreError)?,
        ))
    }
    /// The hand point.
    #[getter]
    fn hand(&self) -> PyHandPoint {
        PyHandPoint(*self.0.hand())
    }
    /// Per-axis gain ``(K1, K2)``, 1/s.
    #[getter]
    fn gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let g = self.0.gain();
        tuple(py, [g[0], g[1]])
    }
    /// The reference.
    #[getter]
    fn reference(&self) -> PyCircleReference {
        PyCircleReference(*self.0.reference())
    }
    /// The unicycle input ``(v, omega)`` (m/s, rad/s) for robot ``robot`` at time
    /// ``t`` (s) in ``state`` ``(x, y, psi)``.
    fn control<'py>(
        &self,
        py: Python<'py>,
        robot: usize,
        t: f64,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let x = State::<3>::from(vector::<3>(state, "state")?);
        tuple(py, self.0.control(robot, t, &x).into())
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        model::repr("HandTracker", &self.fields(py)?)
    }
    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        model::hash(py, &self.fields(py)?)
    }
    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        model::newargs_ex(py, &self.fields(py)?)
    }
}
