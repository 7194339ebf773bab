//! Python bindings of diffdrive: the extension module `diffdrive._diffdrive`.
//!
//! The layer is thin on purpose: each binding extracts and validates arguments
//! (shapes, dtypes), releases the GIL for batched work, calls `diffdrive-core`, and
//! converts the result. Every model and every rule lives in the core.

mod convert;
mod dynamics;
mod error;
mod hand_point;
mod integrate;
mod kinematics;
mod model;
mod rollout;

use pyo3::prelude::*;

#[pymodule]
fn _diffdrive(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ParameterError", py.get_type::<error::ParameterError>())?;
    m.add("SaturationError", py.get_type::<error::SaturationError>())?;
    m.add(
        "NonFiniteStateError",
        py.get_type::<error::NonFiniteStateError>(),
    )?;
    m.add("IntegrationError", py.get_type::<error::IntegrationError>())?;
    m.add_class::<kinematics::PyUnicycle>()?;
    m.add_class::<dynamics::PyChassis>()?;
    m.add_class::<dynamics::PyWheelDrive>()?;
    m.add_class::<dynamics::PyCoupledDrive>()?;
    m.add_class::<hand_point::PyHandPoint>()?;
    m.add_class::<hand_point::PyCircleReference>()?;
    m.add_class::<hand_point::PyHandTracker>()?;
    m.add_function(wrap_pyfunction!(rollout::rollout, m)?)?;
    m.add_function(wrap_pyfunction!(rollout::rollout_closed_loop, m)?)?;
    Ok(())
}
