//! `HandPoint`, `HandPointUnicycle`, the references and `HandTracker` (notes §8).

use diffdrive_core::hand_point::{
    CircleReference, FigureEightReference, HandPoint, HandPointUnicycle, HandReference, HandTracker,
};
use diffdrive_core::integrate::{Input, State};
use diffdrive_core::rollout::Controller;
use nalgebra::Vector2;
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyInt, PyTuple};

use crate::convert::{elementwise, tuple, vector};
use crate::error::CoreError;
use crate::kinematics::matrix_of;
use crate::model::{self, Field, Fields, frozen_class};

/// The hand point at ``offset`` L ahead of the axle midpoint (notes §8, Fig. 10):
/// ``z = (x, y) + L (cos psi, sin psi)``, ``dz/dt = T(psi) (v, omega)`` with
/// ``T = [[cos psi, -L sin psi], [sin psi, L cos psi]]``, ``det T = L``.
///
/// ``offset`` (m) must be finite and non-zero (negative puts the point behind the
/// axle). The maps accept scalars or arrays and broadcast like NumPy ufuncs.
#[pyclass(frozen, eq, module = "diffdrive", name = "HandPoint")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyHandPoint(pub HandPoint);

impl Fields for PyHandPoint {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![model::float(py, "offset", self.0.offset())])
    }
}

frozen_class!(PyHandPoint {
    #[new]
    #[pyo3(signature = (*, offset))]
    fn new(#[pyo3(from_py_with = crate::convert::named::offset)] offset: f64) -> PyResult<Self> {
        Ok(Self(HandPoint::new(offset).map_err(CoreError)?))
    }
    /// The offset L, m.
    #[getter]
    fn offset(&self) -> f64 {
        self.0.offset()
    }
    /// Hand position ``(z1, z2)`` (m) of a robot at ``x``, ``y`` (m) with
    /// ``heading`` psi (rad).
    fn position<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
        heading: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let hand = self.0;
        elementwise(
            py,
            [(x, "x"), (y, "y"), (heading, "heading")],
            move |[x, y, psi]| hand.position(&State::<3>::new(x, y, psi)).into(),
        )
    }
    /// Hand velocity ``(dz1, dz2) = T(psi) (v, omega)`` (m/s) at ``heading`` psi
    /// (rad) for body velocity ``v`` (m/s), ``omega`` (rad/s).
    fn hand_velocity<'py>(
        &self,
        py: Python<'py>,
        heading: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        omega: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let hand = self.0;
        elementwise(
            py,
            [(heading, "heading"), (v, "v"), (omega, "omega")],
            move |[psi, v, w]| {
                hand.hand_velocity(&State::<3>::new(0.0, 0.0, psi), &Input::<2>::new(v, w))
                    .into()
            },
        )
    }
    /// ``(v, omega) = T(psi)⁻¹ u`` (m/s, rad/s) that moves the hand at ``u = (u1,
    /// u2)`` (m/s) from ``heading`` psi (rad).
    fn unicycle_input<'py>(
        &self,
        py: Python<'py>,
        heading: &Bound<'py, PyAny>,
        u1: &Bound<'py, PyAny>,
        u2: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let hand = self.0;
        elementwise(
            py,
            [(heading, "heading"), (u1, "u1"), (u2, "u2")],
            move |[psi, u1, u2]| hand.unicycle_input(psi, &Vector2::new(u1, u2)).into(),
        )
    }
    /// The internal dynamics ``dpsi/dt = (-sin psi u1 + cos psi u2)/L`` (rad/s) at
    /// ``heading`` psi (rad) under hand velocity ``(u1, u2)`` (m/s).
    fn heading_rate<'py>(
        &self,
        py: Python<'py>,
        heading: &Bound<'py, PyAny>,
        u1: &Bound<'py, PyAny>,
        u2: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let hand = self.0;
        elementwise(
            py,
            [(heading, "heading"), (u1, "u1"), (u2, "u2")],
            move |[psi, u1, u2]| [hand.heading_rate(psi, &Vector2::new(u1, u2))],
        )
    }
    /// ``T(psi)`` (2×2 array) at ``heading`` psi (rad).
    fn input_matrix<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::named::heading)] heading: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        matrix_of(py, &self.0.input_matrix(heading))
    }
    /// ``T(psi)⁻¹ = [[cos psi, sin psi], [-sin psi/L, cos psi/L]]`` (2×2 array) at
    /// ``heading`` psi (rad).
    fn input_matrix_inverse<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::named::heading)] heading: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        matrix_of(py, &self.0.input_matrix_inverse(heading))
    }
});

/// The feedback-linearised unicycle as a plant (notes §8): state ``(x, y, psi)``,
/// input the hand velocity ``u`` (m/s), applied through ``(v, omega) = T(psi)⁻¹ u``,
/// so that ``dz/dt = u`` exactly. Keyword argument: ``hand`` (``HandPoint``).
#[pyclass(frozen, eq, module = "diffdrive", name = "HandPointUnicycle")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyHandPointUnicycle(pub HandPointUnicycle);

impl Fields for PyHandPointUnicycle {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        Ok(vec![model::object(
            py,
            "hand",
            PyHandPoint(*self.0.hand()),
        )?])
    }
}

frozen_class!(PyHandPointUnicycle, dynamics(3, 2, step) {
    #[new]
    #[pyo3(signature = (*, hand))]
    fn new(hand: &Bound<'_, PyHandPoint>) -> Self {
        Self(HandPointUnicycle::new(hand.get().0))
    }
    /// The hand point.
    #[getter]
    fn hand(&self) -> PyHandPoint {
        PyHandPoint(*self.0.hand())
    }
});

/// The value and rate of a reference, as Python tuples.
fn reference_tuple<'py>(
    py: Python<'py>,
    (z, dz): (Vector2<f64>, Vector2<f64>),
) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
    Ok((tuple(py, [z[0], z[1]])?, tuple(py, [dz[0], dz[1]])?))
}

/// A circle reference for the hand points of a batch of robots (benchmark W3).
///
/// Keyword arguments: ``center`` (x, y) in m (finite), ``radius`` (m, > 0),
/// ``angular_rate`` along the circle (rad/s, finite) and ``robots`` (≥ 1), the number
/// of robots the start phases ``phi_n = 2 pi n / robots`` are spread over.
#[pyclass(frozen, eq, module = "diffdrive", name = "CircleReference")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyCircleReference(pub CircleReference);

impl Fields for PyCircleReference {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let c = &self.0;
        let mut fields = vec![
            (
                "center",
                tuple(py, [c.center()[0], c.center()[1]])?.into_any(),
            ),
            model::float(py, "radius", c.radius()),
            model::float(py, "angular_rate", c.angular_rate()),
            ("robots", c.robots().into_pyobject(py)?.into_any()),
        ];
        // Listed only when set, so the repr of a whole-formation reference is unchanged.
        if c.first_robot() != 0 {
            fields.push(("first_robot", c.first_robot().into_pyobject(py)?.into_any()));
        }
        Ok(fields)
    }
}

frozen_class!(PyCircleReference {
    #[new]
    #[pyo3(signature = (*, center, radius, angular_rate, robots, first_robot = 0))]
    fn new(
        center: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::radius)] radius: f64,
        #[pyo3(from_py_with = crate::convert::named::angular_rate)] angular_rate: f64,
        #[pyo3(from_py_with = crate::convert::robots)] robots: usize,
        #[pyo3(from_py_with = crate::convert::first_robot)] first_robot: usize,
    ) -> PyResult<Self> {
        let [cx, cy] = vector::<2>(center, "center")?;
        Ok(Self(
            CircleReference::new(Vector2::new(cx, cy), radius, angular_rate, robots)
                .map_err(CoreError)?
                .with_first_robot(first_robot),
        ))
    }
    /// Centre (x, y), m.
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        tuple(py, [self.0.center()[0], self.0.center()[1]])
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
    /// Index in the formation of the batch's robot 0: robot ``n`` of a rollout gets
    /// the phase of robot ``first_robot + n`` (0 for a whole formation; set for one
    /// slice of it rolled out on its own).
    #[getter]
    fn first_robot(&self) -> usize {
        self.0.first_robot()
    }
    /// Start phase ``phi_n = 2 pi n / robots`` of robot ``robot``, rad.
    fn phase(&self, #[pyo3(from_py_with = crate::convert::robot)] robot: usize) -> f64 {
        self.0.phase(robot)
    }
    /// Wanted hand position ``z_d`` (m) and velocity ``dz_d/dt`` (m/s) of robot
    /// ``robot`` at time ``t`` (s): ``((z1, z2), (dz1, dz2))``.
    fn reference<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::robot)] robot: usize,
        #[pyo3(from_py_with = crate::convert::named::t)] t: f64,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
        reference_tuple(py, self.0.reference(robot, t))
    }
});

/// A figure-eight (lemniscate of Gerono) for the hand point:
/// ``z_d(t) = c + (a sin theta, h sin 2 theta)``, ``theta = Omega t + phi_n``.
///
/// Keyword arguments: ``center`` (m), ``half_width`` a and ``half_height`` h (m,
/// > 0), ``angular_rate`` Omega (rad/s), ``robots`` (≥ 1).
#[pyclass(frozen, eq, module = "diffdrive", name = "FigureEightReference")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyFigureEightReference(pub FigureEightReference);

impl Fields for PyFigureEightReference {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let c = &self.0;
        let mut fields = vec![
            (
                "center",
                tuple(py, [c.center()[0], c.center()[1]])?.into_any(),
            ),
            model::float(py, "half_width", c.half_width()),
            model::float(py, "half_height", c.half_height()),
            model::float(py, "angular_rate", c.angular_rate()),
            ("robots", c.robots().into_pyobject(py)?.into_any()),
        ];
        // Listed only when set, so the repr of a whole-formation reference is unchanged.
        if c.first_robot() != 0 {
            fields.push(("first_robot", c.first_robot().into_pyobject(py)?.into_any()));
        }
        Ok(fields)
    }
}

frozen_class!(PyFigureEightReference {
    #[new]
    #[pyo3(signature = (*, center, half_width, half_height, angular_rate, robots, first_robot = 0))]
    fn new(
        center: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::half_width)] half_width: f64,
        #[pyo3(from_py_with = crate::convert::named::half_height)] half_height: f64,
        #[pyo3(from_py_with = crate::convert::named::angular_rate)] angular_rate: f64,
        #[pyo3(from_py_with = crate::convert::robots)] robots: usize,
        #[pyo3(from_py_with = crate::convert::first_robot)] first_robot: usize,
    ) -> PyResult<Self> {
        let [cx, cy] = vector::<2>(center, "center")?;
        Ok(Self(
            FigureEightReference::new(
                Vector2::new(cx, cy),
                half_width,
                half_height,
                angular_rate,
                robots,
            )
            .map_err(CoreError)?
            .with_first_robot(first_robot),
        ))
    }
    /// Centre (x, y), m.
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        tuple(py, [self.0.center()[0], self.0.center()[1]])
    }
    /// Half the x extent a, m.
    #[getter]
    fn half_width(&self) -> f64 {
        self.0.half_width()
    }
    /// Half the y extent h, m.
    #[getter]
    fn half_height(&self) -> f64 {
        self.0.half_height()
    }
    /// Rate Omega of the curve parameter, rad/s.
    #[getter]
    fn angular_rate(&self) -> f64 {
        self.0.angular_rate()
    }
    /// Number of robots the phases are spread over.
    #[getter]
    fn robots(&self) -> usize {
        self.0.robots()
    }
    /// Index in the formation of the batch's robot 0: robot ``n`` of a rollout gets
    /// the phase of robot ``first_robot + n`` (0 for a whole formation; set for one
    /// slice of it rolled out on its own).
    #[getter]
    fn first_robot(&self) -> usize {
        self.0.first_robot()
    }
    /// Start phase of robot ``robot``, rad.
    fn phase(&self, #[pyo3(from_py_with = crate::convert::robot)] robot: usize) -> f64 {
        self.0.phase(robot)
    }
    /// Wanted hand position (m) and velocity (m/s) of robot ``robot`` at time ``t``.
    fn reference<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::robot)] robot: usize,
        #[pyo3(from_py_with = crate::convert::named::t)] t: f64,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
        reference_tuple(py, self.0.reference(robot, t))
    }
});

/// The tracker over either reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tracker {
    /// Tracking a `CircleReference`.
    Circle(HandTracker<CircleReference>),
    /// Tracking a `FigureEightReference`.
    FigureEight(HandTracker<FigureEightReference>),
}

/// Hand-point tracker (notes §8): ``u = dz_d/dt + K (z_d - z)``,
/// ``(v, omega) = T(psi)⁻¹ u``, so the hand error decays as ``exp(-K t)`` per axis.
///
/// Keyword arguments: ``hand`` (``HandPoint``), ``gain`` K (1/s, > 0; one number for
/// both axes or a pair ``(K1, K2)``) and ``reference`` (``CircleReference`` or
/// ``FigureEightReference``). A controller for ``rollout_closed_loop`` over the
/// ``Unicycle``.
#[pyclass(frozen, eq, module = "diffdrive", name = "HandTracker")]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PyHandTracker(pub Tracker);

impl PyHandTracker {
    fn parts(&self) -> (HandPoint, Vector2<f64>) {
        match &self.0 {
            Tracker::Circle(t) => (*t.hand(), t.gain()),
            Tracker::FigureEight(t) => (*t.hand(), t.gain()),
        }
    }
}

impl Fields for PyHandTracker {
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Vec<Field<'py>>> {
        let (hand, gain) = self.parts();
        let reference = match &self.0 {
            Tracker::Circle(t) => Bound::new(py, PyCircleReference(*t.reference()))?.into_any(),
            Tracker::FigureEight(t) => {
                Bound::new(py, PyFigureEightReference(*t.reference()))?.into_any()
            }
        };
        Ok(vec![
            model::object(py, "hand", PyHandPoint(hand))?,
            ("gain", tuple(py, [gain[0], gain[1]])?.into_any()),
            ("reference", reference),
        ])
    }
}

frozen_class!(PyHandTracker {
    #[new]
    #[pyo3(signature = (*, hand, gain, reference))]
    fn new(
        hand: &Bound<'_, PyHandPoint>,
        gain: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let gain = if gain.is_instance_of::<PyFloat>() || gain.is_instance_of::<PyInt>() {
            let k = crate::convert::real(gain)?;
            Vector2::new(k, k)
        } else {
            Vector2::from(vector::<2>(gain, "gain")?)
        };
        let hand = hand.get().0;
        let tracker = if let Ok(circle) = reference.cast::<PyCircleReference>() {
            Tracker::Circle(HandTracker::new(hand, gain, circle.get().0).map_err(CoreError)?)
        } else if let Ok(eight) = reference.cast::<PyFigureEightReference>() {
            Tracker::FigureEight(HandTracker::new(hand, gain, eight.get().0).map_err(CoreError)?)
        } else {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "`reference` must be a CircleReference or a FigureEightReference, got {}",
                crate::rollout::type_name(reference)
            )));
        };
        Ok(Self(tracker))
    }
    /// The hand point.
    #[getter]
    fn hand(&self) -> PyHandPoint {
        PyHandPoint(self.parts().0)
    }
    /// Per-axis gain ``(K1, K2)``, 1/s.
    #[getter]
    fn gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let g = self.parts().1;
        tuple(py, [g[0], g[1]])
    }
    /// The reference.
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &self.0 {
            Tracker::Circle(t) => Bound::new(py, PyCircleReference(*t.reference()))?.into_any(),
            Tracker::FigureEight(t) => {
                Bound::new(py, PyFigureEightReference(*t.reference()))?.into_any()
            }
        })
    }
    /// The unicycle input ``(v, omega)`` (m/s, rad/s) for robot ``robot`` at time
    /// ``t`` (s) in ``state`` ``(x, y, psi)``.
    fn control<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::robot)] robot: usize,
        #[pyo3(from_py_with = crate::convert::named::t)] t: f64,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let x = State::<3>::from(vector::<3>(state, "state")?);
        let u = match &self.0 {
            Tracker::Circle(c) => c.control(robot, t, &x),
            Tracker::FigureEight(c) => c.control(robot, t, &x),
        };
        tuple(py, [u[0], u[1]])
    }
});
