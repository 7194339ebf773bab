//! Every public type of the core crate is `Send + Sync` (issue 6, item 5): models are
//! shared by reference across rayon workers and across Python threads with the GIL
//! released, so losing either bound (an `Rc`, a `Cell`, a raw pointer) must break
//! the build, not a user's program.
//!
//! The check is at compile time; `every_public_type_is_listed` keeps the list honest
//! by scanning the core's sources for `pub struct` / `pub enum` names that are not in
//! it.

use std::collections::BTreeSet;
use std::path::Path;

use diffdrive::adaptive::{DormandPrince, Solution};
use diffdrive::batch::{Compiled, Method};
use diffdrive::battery::{Battery, RollingResistance};
use diffdrive::battery_load::{
    BatteryDrain, BatteryPwmDrive, BatteryPwmParams, BrownOut, LifeComparison, LoadedBattery,
    OcvCurve, PwmLoad, Supply,
};
use diffdrive::calibration::{
    CalibrationRun, WheelCalibration, WheelFit, WheelKinematics, WheelKinematicsParams,
};
use diffdrive::cascade::WheelSpeedCascade;
use diffdrive::dynamics::{
    Chassis, CoupledDrive, CoupledParams, PwmCoupledDrive, PwmCoupledParams, WheelDrive,
};
use diffdrive::energy::{BatteryLife, EnergyComparison, TrajectoryEnergy, WheelEnergy, WheelPower};
use diffdrive::hand_point::{
    CircleReference, FigureEightReference, HandPoint, HandPointUnicycle, HandTracker,
};
use diffdrive::identification::{DeadBand, Estimate, MotorFit, SpeedCalibration, SpeedSaturation};
use diffdrive::inductive_motor::{InductiveMotor, InductiveParams, PwmRipple};
use diffdrive::kinematics::{Unicycle, WheelGeometry};
use diffdrive::lanes::{Gather, LaneMask, Lanes, SinCos};
use diffdrive::limits::{AxisLimits, CommandLimiter, Limited};
use diffdrive::linearize::{Dual, Linearization};
use diffdrive::master_slave::{MasterSlave, MasterSlaveDrive, MasterSlaveParams};
use diffdrive::motor::{
    CurrentDrivenMotor, DcMotor, DcMotorParams, FirstOrderMotor, TransferFunction, WheelAssembly,
    ZohCoefficients,
};
use diffdrive::odometry::{Odometry, Twist};
use diffdrive::policy::Sampled;
use diffdrive::pwm::{
    DutyCommand, PwmDriver, PwmMotor, PwmMotorParams, SaturationReport, SwitchedPwm,
};
use diffdrive::pwm_check::{PwmCheck, PwmComparison};
use diffdrive::rollout::{Batch, Controls, InitialStates, Output};
use diffdrive::uav::{
    ConstrainedUnicycle, DutyRequest, EmulatedCommand, GuidedUav, LimitParams, OrbitDirection,
    OrbitGuidance, SpeedMap, UavDrive, UavEmulator, UavEmulatorParams, WheelDuties,
};
use diffdrive::{Error, Euler, Exact, Rk4};

const fn assert_send_sync<T: Send + Sync + ?Sized>() {}

/// Instantiating the const fn in a `const` item makes a missing bound a compile error
/// even if no test runs.
macro_rules! send_sync {
    ($($ty:ty),* $(,)?) => {
        const _: () = { $(assert_send_sync::<$ty>();)* };
        /// The names checked above, for the completeness test.
        const LISTED: &[&str] = &[$(stringify!($ty)),*];
    };
}

send_sync!(
    // adaptive
    DormandPrince,
    Solution<3>,
    Solution<5>,
    // batch
    Compiled<'static, Unicycle, 3, 2>,
    Method,
    // linearize
    Dual,
    Linearization<3, 2>,
    // policy
    Sampled<'static, HandTracker<CircleReference>, 3, 2>,
    // cascade
    WheelSpeedCascade<HandTracker<CircleReference>>,
    // calibration, limits, odometry
    WheelCalibration,
    WheelKinematics,
    WheelKinematicsParams<Lanes<8>>,
    CalibrationRun<'static>,
    WheelFit,
    AxisLimits,
    CommandLimiter,
    Limited<Sampled<'static, HandTracker<CircleReference>, 3, 2>>,
    Twist,
    Odometry,
    // battery
    Battery,
    RollingResistance,
    // battery_load
    BatteryDrain,
    BatteryPwmDrive,
    BatteryPwmParams<'static, Lanes<8>>,
    BrownOut,
    LifeComparison,
    LoadedBattery,
    OcvCurve,
    PwmLoad,
    Supply,
    // inductive_motor
    InductiveMotor,
    InductiveParams<Lanes<8>>,
    PwmRipple,
    // dynamics
    Chassis,
    CoupledDrive,
    CoupledParams<f64>,
    CoupledParams<Lanes<8>>,
    PwmCoupledDrive,
    PwmCoupledParams<Lanes<8>>,
    WheelDrive,
    // energy
    BatteryLife,
    EnergyComparison,
    TrajectoryEnergy,
    WheelEnergy,
    WheelPower,
    // error
    Error,
    // hand_point
    CircleReference,
    FigureEightReference,
    HandPoint,
    HandPointUnicycle,
    HandTracker<CircleReference>,
    HandTracker<FigureEightReference>,
    // identification
    DeadBand,
    Estimate,
    MotorFit,
    SpeedCalibration,
    SpeedSaturation,
    // integrate
    Euler,
    Exact,
    Rk4,
    // lanes
    Gather<'static, Unicycle>,
    Lanes<8>,
    LaneMask<8>,
    SinCos<f64>,
    // kinematics
    Unicycle,
    WheelGeometry,
    // master_slave
    MasterSlave,
    MasterSlaveDrive,
    MasterSlaveParams<Lanes<8>>,
    // motor
    CurrentDrivenMotor,
    DcMotor,
    DcMotorParams,
    FirstOrderMotor,
    TransferFunction,
    WheelAssembly,
    ZohCoefficients,
    // pwm
    DutyCommand,
    SaturationReport,
    PwmDriver,
    PwmMotor,
    PwmMotorParams<Lanes<8>>,
    SwitchedPwm,
    // pwm_check
    PwmCheck,
    PwmComparison,
    // rollout: the borrowed views and the batch (which holds the cancel flag) cross
    // into rayon workers too
    Batch<'static>,
    Controls<'static>,
    InitialStates<'static>,
    Output,
    // uav
    ConstrainedUnicycle,
    DutyRequest,
    EmulatedCommand,
    GuidedUav<OrbitGuidance>,
    LimitParams<Lanes<8>>,
    OrbitDirection,
    OrbitGuidance,
    SpeedMap,
    UavDrive,
    UavEmulator,
    UavEmulatorParams<'static, Lanes<8>>,
    WheelDuties,
);

/// The bare type name of a listed entry: `HandTracker<CircleReference>` →
/// `HandTracker`, `dyn Controller<3, 2>` → `Controller`.
fn bare_name(listed: &str) -> &str {
    let name = listed.trim_start_matches("dyn ").trim();
    name.split('<').next().unwrap_or(name).trim()
}

/// `pub struct`, `pub enum` and `pub trait` names declared at the top level of a
/// source file (indented items are inside private modules or impls).
fn declared_public_types(source: &str) -> Vec<String> {
    source
        .lines()
        .filter_map(|line| {
            ["pub struct ", "pub enum ", "pub trait "]
                .iter()
                .find_map(|kw| line.strip_prefix(kw))
        })
        .map(|rest| {
            rest.chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect()
        })
        .collect()
}

/// Traits that have no object type: the model, method, controller and reference
/// traits are generic over the number type (`Real`, whose lane type is listed) and
/// have generic associated types, so they are not dyn compatible; each implementing
/// type is listed instead, and each trait has `Send + Sync` as a supertrait.
const NOT_OBJECT_TYPES: &[&str] = &[
    "Dynamics",
    "ExactStep",
    "FixedStep",
    "Controller",
    "HandReference",
    "HeadingCommand",
    "Real",
    // User code called on the caller's thread only (a Python callable must not move
    // across threads without the GIL), so deliberately not `Send`: the policy and
    // runtime-size model traits, the buffers a policy lends, and the input source
    // that borrows a policy.
    "Policy",
    "Exchange",
    "BatchDynamics",
    "Inputs",
];

#[test]
fn every_public_type_is_listed() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/core/src");
    let listed: BTreeSet<&str> = LISTED.iter().map(|t| bare_name(t)).collect();
    let mut missing = Vec::new();
    let mut files: Vec<_> = std::fs::read_dir(&src)
        .expect("crates/core/src is readable")
        .map(|entry| entry.expect("directory entry").path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "rs"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "found only {files:?} under {src:?}");
    for file in files {
        let source = std::fs::read_to_string(&file).expect("source is readable");
        for name in declared_public_types(&source) {
            if !listed.contains(name.as_str()) && !NOT_OBJECT_TYPES.contains(&name.as_str()) {
                missing.push(format!("{name} ({})", file.display()));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "public types not checked for Send + Sync in tests/send_sync.rs: {missing:?}"
    );
}

#[test]
fn the_scanner_finds_what_it_should() {
    // The completeness test is only as good as its parser.
    let source = "pub struct A {\npub enum B<T> {\n    pub struct Hidden;\npub trait C: Send {\n";
    assert_eq!(declared_public_types(source), ["A", "B", "C"]);
    assert_eq!(bare_name("dyn Controller<3, 2>"), "Controller");
    assert_eq!(bare_name("HandTracker<CircleReference>"), "HandTracker");
}
