//! `WheelSpeedCascade`: a kinematic controller driving the coupled models through
//! per-wheel speed loops ([`diffdrive_core::cascade`]).

use diffdrive_core::Controller;
use diffdrive_core::cascade::WheelSpeedCascade;
use diffdrive_core::hand_point::{CircleReference, FigureEightReference, HandTracker};
use diffdrive_core::integrate::State;
use diffdrive_core::uav::{GuidedUav, OrbitGuidance};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{tuple, vector};
use crate::dynamics::{PyCoupledDrive, PyPwmCoupledDrive};
use crate::error::CoreError;
use crate::hand_point::{PyHandTracker, Tracker};
use crate::rollout::type_name;
use crate::uav::PyGuidedUav;

type Circle = WheelSpeedCascade<HandTracker<CircleReference>>;
type Eight = WheelSpeedCascade<HandTracker<FigureEightReference>>;
type Guided = WheelSpeedCascade<GuidedUav<OrbitGuidance>>;

/// The outer law and the model family the cascade was built for.
#[derive(Debug, Clone)]
enum Law {
    CoupledCircle(Circle),
    CoupledEight(Eight),
    CoupledGuided(Guided),
    PwmCircle(Circle),
    PwmEight(Eight),
    PwmGuided(Guided),
}

/// A robot's control stack as one closed loop for ``CoupledDrive`` or
/// ``PwmCoupledDrive``: the kinematic ``controller`` (``HandTracker`` or
/// ``GuidedUav``) gives ``(v, omega)`` from the pose, the wheel-speed set points are
/// ``(v ± b omega)/r_w`` (rad/s, r_w the right or left radius of the drive's
/// chassis), and per wheel a proportional loop with feedforward,
/// ``clamp(k_ff w* + gain (w* - w), -limit, limit)``, gives the model's input: volts
/// for ``CoupledDrive`` (``limit`` in V), duty for ``PwmCoupledDrive`` (``limit`` in
/// percent, <= 100; volts turned into duty by the supply). ``gain`` is in V per
/// rad/s; the feedforward holds each unloaded wheel at its set point (damping over
/// voltage gain). Pass it to ``rollout_closed_loop`` with the drive it was built for.
///
/// Keyword arguments: ``controller``, ``drive``, ``gain`` (> 0), ``limit`` (> 0).
#[pyclass(frozen, module = "diffdrive", name = "WheelSpeedCascade")]
pub struct PyWheelSpeedCascade(Law, Spec);

/// The constructor's arguments, for `==`, `repr` and pickling.
struct Spec {
    controller: Py<PyAny>,
    drive: Py<PyAny>,
    gain: f64,
    limit: f64,
}

#[pymethods]
impl PyWheelSpeedCascade {
    #[new]
    #[pyo3(signature = (*, controller, drive, gain, limit))]
    fn new(
        controller: &Bound<'_, PyAny>,
        drive: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::named::gain)] gain: f64,
        #[pyo3(from_py_with = crate::convert::named::limit)] limit: f64,
    ) -> PyResult<Self> {
        let outer = if let Ok(t) = controller.cast::<PyHandTracker>() {
            match &t.get().0 {
                Tracker::Circle(c) => Outer::Circle(*c),
                Tracker::FigureEight(c) => Outer::Eight(*c),
            }
        } else if let Ok(g) = controller.cast::<PyGuidedUav>() {
            Outer::Guided(g.get().controller.clone())
        } else {
            return Err(PyTypeError::new_err(format!(
                "`controller` must be a HandTracker or a GuidedUav, got {}",
                type_name(controller)
            )));
        };
        let law = if let Ok(d) = drive.cast::<PyCoupledDrive>() {
            let d = &d.get().0;
            match outer {
                Outer::Circle(c) => Law::CoupledCircle(
                    WheelSpeedCascade::for_coupled_drive(c, d, gain, limit).map_err(CoreError)?,
                ),
                Outer::Eight(c) => Law::CoupledEight(
                    WheelSpeedCascade::for_coupled_drive(c, d, gain, limit).map_err(CoreError)?,
                ),
                Outer::Guided(c) => Law::CoupledGuided(
                    WheelSpeedCascade::for_coupled_drive(c, d, gain, limit).map_err(CoreError)?,
                ),
            }
        } else if let Ok(d) = drive.cast::<PyPwmCoupledDrive>() {
            let d = &d.get().0;
            match outer {
                Outer::Circle(c) => Law::PwmCircle(
                    WheelSpeedCascade::for_pwm_coupled_drive(c, d, gain, limit)
                        .map_err(CoreError)?,
                ),
                Outer::Eight(c) => Law::PwmEight(
                    WheelSpeedCascade::for_pwm_coupled_drive(c, d, gain, limit)
                        .map_err(CoreError)?,
                ),
                Outer::Guided(c) => Law::PwmGuided(
                    WheelSpeedCascade::for_pwm_coupled_drive(c, d, gain, limit)
                        .map_err(CoreError)?,
                ),
            }
        } else {
            return Err(PyTypeError::new_err(format!(
                "`drive` must be a CoupledDrive or a PwmCoupledDrive, got {}",
                type_name(drive)
            )));
        };
        let spec = Spec {
            controller: controller.clone().unbind(),
            drive: drive.clone().unbind(),
            gain,
            limit,
        };
        Ok(Self(law, spec))
    }

    /// Equal when built from equal controllers, drives, gains and limits.
    fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(other) = other.cast::<PyWheelSpeedCascade>() else {
            return Ok(false);
        };
        let (a, b) = (&self.1, &other.get().1);
        Ok(a.gain == b.gain
            && a.limit == b.limit
            && a.controller.bind(py).eq(b.controller.bind(py))?
            && a.drive.bind(py).eq(b.drive.bind(py))?)
    }

    fn __hash__(&self, py: Python<'_>) -> PyResult<isize> {
        PyTuple::new(
            py,
            [
                self.1.controller.bind(py).clone(),
                self.1.drive.bind(py).clone(),
                self.1.gain.into_pyobject(py)?.into_any(),
                self.1.limit.into_pyobject(py)?.into_any(),
            ],
        )?
        .hash()
    }

    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, pyo3::types::PyDict>)> {
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("controller", self.1.controller.bind(py))?;
        kwargs.set_item("drive", self.1.drive.bind(py))?;
        kwargs.set_item("gain", self.1.gain)?;
        kwargs.set_item("limit", self.1.limit)?;
        Ok((PyTuple::empty(py), kwargs))
    }

    /// The wheel commands ``(u_r, u_l)`` (V or percent) for robot ``robot`` at time
    /// ``t`` (s) in ``state`` ``(x, y, psi, omega_r, omega_l)``.
    fn control<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::convert::robot)] robot: usize,
        #[pyo3(from_py_with = crate::convert::named::t)] t: f64,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let x = State::<5>::from(vector::<5>(state, "state")?);
        let u = match &self.0 {
            Law::CoupledCircle(c) | Law::PwmCircle(c) => c.control(robot, t, &x),
            Law::CoupledEight(c) | Law::PwmEight(c) => c.control(robot, t, &x),
            Law::CoupledGuided(c) | Law::PwmGuided(c) => c.control(robot, t, &x),
        };
        tuple(py, [u[0], u[1]])
    }

    /// Proportional gain as given, V per rad/s (for a ``PwmCoupledDrive`` turned into
    /// duty by the supply).
    #[getter]
    fn gain(&self) -> f64 {
        self.1.gain
    }

    /// Command limit in the model's input units (V or percent).
    #[getter]
    fn limit(&self) -> f64 {
        self.1.limit
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "WheelSpeedCascade(controller={}, drive={}, gain={:?}, limit={:?})",
            self.1.controller.bind(py).repr()?,
            self.1.drive.bind(py).repr()?,
            self.1.gain,
            self.1.limit
        ))
    }
}

/// The kinematic controller before it is wrapped.
enum Outer {
    Circle(HandTracker<CircleReference>),
    Eight(HandTracker<FigureEightReference>),
    Guided(GuidedUav<OrbitGuidance>),
}

impl PyWheelSpeedCascade {
    /// The law, if built around a circle tracker for a `CoupledDrive`.
    pub fn coupled_circle(&self) -> Option<Circle> {
        match &self.0 {
            Law::CoupledCircle(c) => Some(c.clone()),
            _ => None,
        }
    }
    /// The law, if built around a figure-eight tracker for a `CoupledDrive`.
    pub fn coupled_eight(&self) -> Option<Eight> {
        match &self.0 {
            Law::CoupledEight(c) => Some(c.clone()),
            _ => None,
        }
    }
    /// The law, if built around UAV guidance for a `CoupledDrive`.
    pub fn coupled_guided(&self) -> Option<Guided> {
        match &self.0 {
            Law::CoupledGuided(c) => Some(c.clone()),
            _ => None,
        }
    }
    /// The law, if built around a circle tracker for a `PwmCoupledDrive`.
    pub fn pwm_circle(&self) -> Option<Circle> {
        match &self.0 {
            Law::PwmCircle(c) => Some(c.clone()),
            _ => None,
        }
    }
    /// The law, if built around a figure-eight tracker for a `PwmCoupledDrive`.
    pub fn pwm_eight(&self) -> Option<Eight> {
        match &self.0 {
            Law::PwmEight(c) => Some(c.clone()),
            _ => None,
        }
    }
    /// The law, if built around UAV guidance for a `PwmCoupledDrive`.
    pub fn pwm_guided(&self) -> Option<Guided> {
        match &self.0 {
            Law::PwmGuided(c) => Some(c.clone()),
            _ => None,
        }
    }
}
