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
/// ``(v ± b omega)/r`` (rad/s), and per wheel a proportional loop with feedforward,
/// ``clamp(k_ff w* + gain (w* - w), -limit, limit)``, gives the model's input: volts
/// for ``CoupledDrive`` (``limit`` in V), duty for ``PwmCoupledDrive`` (``limit`` in
/// percent, <= 100; volts turned into duty by the supply). ``gain`` is in V per
/// rad/s; the feedforward holds each unloaded wheel at its set point (damping over
/// voltage gain). Pass it to ``rollout_closed_loop`` with the drive it was built for.
///
/// Keyword arguments: ``controller``, ``drive``, ``gain`` (> 0), ``limit`` (> 0).
#[pyclass(frozen, module = "diffdrive", name = "WheelSpeedCascade")]
pub struct PyWheelSpeedCascade(Law);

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
                Tracker::Circle(c) => Outer::Circle(c.clone()),
                Tracker::FigureEight(c) => Outer::Eight(c.clone()),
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
        Ok(Self(law))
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

    /// Proportional gain in the model's input units per rad/s.
    #[getter]
    fn gain(&self) -> f64 {
        match &self.0 {
            Law::CoupledCircle(c) | Law::PwmCircle(c) => c.gain(),
            Law::CoupledEight(c) | Law::PwmEight(c) => c.gain(),
            Law::CoupledGuided(c) | Law::PwmGuided(c) => c.gain(),
        }
    }

    /// Command limit in the model's input units (V or percent).
    #[getter]
    fn limit(&self) -> f64 {
        match &self.0 {
            Law::CoupledCircle(c) | Law::PwmCircle(c) => c.limit(),
            Law::CoupledEight(c) | Law::PwmEight(c) => c.limit(),
            Law::CoupledGuided(c) | Law::PwmGuided(c) => c.limit(),
        }
    }

    fn __repr__(&self) -> String {
        let (drive, outer) = match &self.0 {
            Law::CoupledCircle(_) => ("CoupledDrive", "HandTracker(circle)"),
            Law::CoupledEight(_) => ("CoupledDrive", "HandTracker(figure eight)"),
            Law::CoupledGuided(_) => ("CoupledDrive", "GuidedUav"),
            Law::PwmCircle(_) => ("PwmCoupledDrive", "HandTracker(circle)"),
            Law::PwmEight(_) => ("PwmCoupledDrive", "HandTracker(figure eight)"),
            Law::PwmGuided(_) => ("PwmCoupledDrive", "GuidedUav"),
        };
        format!(
            "<WheelSpeedCascade of {outer} for a {drive}, gain={}, limit={}>",
            self.gain(),
            self.limit()
        )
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
