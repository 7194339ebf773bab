//! Python bindings of diffdrive: the extension module `diffdrive._diffdrive`.
//!
//! The layer is thin on purpose: each binding extracts and validates arguments
//! (shapes, dtypes), releases the GIL for batched work, calls `diffdrive-core`, and
//! converts the result. Every model and every rule lives in the core.

mod adaptive;
mod analysis;
mod battery;
mod calibration;
mod cascade;
mod convert;
mod dynamics;
mod error;
mod hand_point;
mod integrate;
mod kinematics;
mod limits;
mod master_slave;
mod model;
mod motor;
mod odometry;
mod power;
mod pwm;
mod rollout;
mod uav;
mod user;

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
    m.add(
        "STANDARD_GRAVITY",
        diffdrive_core::battery::STANDARD_GRAVITY,
    )?;
    m.add_class::<kinematics::PyUnicycle>()?;
    m.add_class::<kinematics::PyWheelGeometry>()?;
    m.add_class::<dynamics::PyChassis>()?;
    m.add_class::<dynamics::PyWheelDrive>()?;
    m.add_class::<dynamics::PyCoupledDrive>()?;
    m.add_class::<dynamics::PyPwmCoupledDrive>()?;
    m.add_class::<motor::PyDcMotor>()?;
    m.add_class::<motor::PyFirstOrderMotor>()?;
    m.add_class::<motor::PyCurrentDrivenMotor>()?;
    m.add_class::<motor::PyWheelAssembly>()?;
    m.add_class::<pwm::PyPwmDriver>()?;
    m.add_class::<pwm::PySaturationReport>()?;
    m.add_class::<pwm::PyPwmMotor>()?;
    m.add_class::<pwm::PySwitchedPwm>()?;
    m.add_class::<battery::PyRollingResistance>()?;
    m.add_class::<battery::PyBattery>()?;
    m.add_class::<master_slave::PyMasterSlave>()?;
    m.add_class::<master_slave::PyMasterSlaveDrive>()?;
    m.add_class::<hand_point::PyHandPoint>()?;
    m.add_class::<hand_point::PyHandPointUnicycle>()?;
    m.add_class::<hand_point::PyCircleReference>()?;
    m.add_class::<hand_point::PyFigureEightReference>()?;
    m.add_class::<hand_point::PyHandTracker>()?;
    m.add_class::<uav::PySpeedMap>()?;
    m.add_class::<uav::PyUavDrive>()?;
    m.add_class::<uav::PyConstrainedUnicycle>()?;
    m.add_class::<uav::PyUavEmulator>()?;
    m.add_class::<uav::PyOrbitGuidance>()?;
    m.add_class::<uav::PyGuidedUav>()?;
    m.add_class::<adaptive::PyDormandPrince>()?;
    m.add_class::<user::PyModel>()?;
    m.add_class::<cascade::PyWheelSpeedCascade>()?;
    m.add_function(wrap_pyfunction!(kinematics::is_controllable, m)?)?;
    m.add_function(wrap_pyfunction!(battery::energy_of_power_profile, m)?)?;
    m.add_function(wrap_pyfunction!(rollout::rollout, m)?)?;
    m.add_function(wrap_pyfunction!(rollout::rollout_closed_loop, m)?)?;
    analysis::register(m)?;
    // Odometry, command limits and wheel calibration.
    m.add_class::<calibration::PyWheelCalibration>()?;
    m.add_class::<calibration::PyWheelKinematics>()?;
    m.add_class::<calibration::PyWheelFit>()?;
    m.add_class::<limits::PyAxisLimits>()?;
    m.add_function(wrap_pyfunction!(calibration::calibrate_wheels, m)?)?;
    m.add_function(wrap_pyfunction!(calibration::_restore_wheel_fit, m)?)?;
    m.add_function(wrap_pyfunction!(limits::desaturate, m)?)?;
    m.add_function(wrap_pyfunction!(odometry::se2_exp, m)?)?;
    m.add_function(wrap_pyfunction!(odometry::se2_log, m)?)?;
    m.add_function(wrap_pyfunction!(odometry::odometry_path, m)?)?;
    // The stateful classes live in `diffdrive.odometry` and `diffdrive.limits`.
    m.add("_Odometry", py.get_type::<odometry::PyOdometry>())?;
    m.add("_CommandLimiter", py.get_type::<limits::PyCommandLimiter>())?;
    power::register(m)?;
    Ok(())
}
