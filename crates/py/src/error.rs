//! Mapping of the core's [`Error`] onto Python exceptions.
//!
//! The orphan rule forbids `impl From<diffdrive_core::Error> for PyErr`, so the core
//! error travels through the [`CoreError`] newtype, which picks one Python exception
//! class per kind of failure and keeps the core's message (it names the parameter,
//! the value and the rule).

use diffdrive_core::Error;
use pyo3::PyErr;
use pyo3::exceptions::{
    PyArithmeticError, PyKeyboardInterrupt, PyMemoryError, PyRuntimeError, PyValueError,
};

pyo3::create_exception!(
    diffdrive,
    ParameterError,
    PyValueError,
    "A model parameter (or the time step `dt`) is NaN, infinite, or breaks its rule.\n\n\
     The message names the parameter, the value given and the rule, e.g.\n\
     ``parameter `mass` = -1 must be > 0``."
);

pyo3::create_exception!(
    diffdrive,
    SaturationError,
    PyValueError,
    "A request the actuator cannot meet, e.g. a PWM voltage beyond the supply\n\
     (raised by the strict variants instead of saturating)."
);

pyo3::create_exception!(
    diffdrive,
    NonFiniteStateError,
    PyArithmeticError,
    "A simulation produced NaN or infinity; the message gives the robot and step."
);

pyo3::create_exception!(
    diffdrive,
    IntegrationError,
    PyRuntimeError,
    "The adaptive integrator could not meet its tolerance."
);

/// A core [`Error`] on its way to Python.
#[derive(Debug)]
pub struct CoreError(pub Error);

impl From<Error> for CoreError {
    fn from(error: Error) -> Self {
        Self(error)
    }
}

/// The Python spelling of a core argument name: the Rust rollout takes
/// `initial_states` and `controls`, Python's `rollout` takes `initial_state` and
/// `control`, and a message must name the argument the caller wrote.
fn python_name(name: &'static str) -> &'static str {
    match name {
        "controls" => "control",
        "initial_states" => "initial_state",
        other => other,
    }
}

impl From<CoreError> for PyErr {
    fn from(CoreError(mut error): CoreError) -> Self {
        match &mut error {
            Error::NotFinite { name, .. }
            | Error::NotPositive { name, .. }
            | Error::Negative { name, .. }
            | Error::OutOfRange { name, .. }
            | Error::Invalid { name, .. }
            | Error::Saturated { name, .. }
            | Error::NotMonotone { name, .. }
            | Error::Shape { name, .. }
            | Error::TooLarge { name, .. } => *name = python_name(name),
            _ => {}
        }
        let message = error.to_string();
        match error {
            Error::NotFinite { .. }
            | Error::NotPositive { .. }
            | Error::Negative { .. }
            | Error::OutOfRange { .. }
            | Error::Invalid { .. }
            | Error::NotMonotone { .. }
            | Error::StepTooLarge { .. } => ParameterError::new_err(message),
            Error::Saturated { .. } => SaturationError::new_err(message),
            Error::Shape { .. } => PyValueError::new_err(message),
            Error::NonFiniteState { .. } => NonFiniteStateError::new_err(message),
            Error::IntegrationFailed { .. } => IntegrationError::new_err(message),
            Error::TooLarge { .. } => PyMemoryError::new_err(message),
            Error::Interrupted => PyKeyboardInterrupt::new_err(message),
            // The enum is non-exhaustive: a variant added later still reaches Python
            // with its message rather than being lost.
            _ => PyValueError::new_err(message),
        }
    }
}
