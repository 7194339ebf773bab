//! Constructors refuse parameters that are each valid but whose derived quantities
//! (products, quotients, sums the model computes with) overflow to infinity or
//! underflow to zero where a positive value is needed, naming the parameter the
//! user gave (not the derived quantity), its value and the rule (the pattern of
//! `DcMotor::new` and `Chassis::new`). Extreme inputs: `5e-324`, `1e308` and
//! mixtures of scales.

use diffdrive::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive::kinematics::WheelGeometry;
use diffdrive::master_slave::{MasterSlave, MasterSlaveDrive};
use diffdrive::motor::{DcMotor, DcMotorParams};
use diffdrive::pwm::{PwmDriver, PwmMotor, SwitchedPwm};
use diffdrive::uav::{OrbitDirection, OrbitGuidance, SpeedMap, UavDrive, UavEmulator};
use diffdrive::{Error, Result};

/// The error must be `Invalid`, name `name`, carry that parameter's value and state
/// the derived quantity's rule.
#[track_caller]
fn refused<T: std::fmt::Debug>(result: Result<T>, name: &str, value: f64, quantity: &str) {
    match result {
        Err(Error::Invalid {
            name: got,
            value: given,
            rule,
        }) => {
            assert_eq!(got, name, "{rule}");
            assert_eq!(given.to_bits(), value.to_bits(), "{got}: {rule}");
            assert!(rule.contains(quantity), "{rule} should mention {quantity}");
            assert!(rule.contains("which must be finite"), "{rule}");
            let message = Error::Invalid {
                name: got,
                value: given,
                rule: rule.clone(),
            }
            .to_string();
            assert!(
                message.starts_with(&format!("parameter `{name}` = ")),
                "{message}"
            );
        }
        other => panic!("expected Invalid naming {name}, got {other:?}"),
    }
}

fn chassis() -> Chassis {
    Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap()
}
fn wheel() -> WheelDrive {
    WheelDrive::new(2e-5, 0.3, 0.02).unwrap()
}

#[test]
fn coupled_drive_refuses_overflowing_mass_matrix_inverse_and_gains() {
    // J_e,r J_e,l overflows the determinant.
    let heavy = WheelDrive::new(1e308, 0.3, 0.02).unwrap();
    let less = WheelDrive::new(1e300, 0.3, 0.02).unwrap();
    refused(
        CoupledDrive::try_new(chassis(), heavy, less),
        "right.effective_inertia",
        1e308,
        "determinant",
    );
    // A voltage gain whose acceleration per volt overflows.
    let strong = WheelDrive::new(2e-5, 1e308, 0.02).unwrap();
    refused(
        CoupledDrive::try_new(chassis(), wheel(), strong),
        "left.voltage_gain",
        1e308,
        "input gain",
    );
    // A damping whose decay rate overflows.
    let stiff = WheelDrive::new(2e-5, 0.3, 1e308).unwrap();
    refused(
        CoupledDrive::try_new(chassis(), stiff, wheel()),
        "right.damping",
        1e308,
        "fastest wheel rate",
    );
    // The subnormal end: 5e-324 as an inertia is fine (J_e ≥ 0), as a radius not.
    let light = WheelDrive::new(5e-324, 0.3, 0.02).unwrap();
    assert!(CoupledDrive::try_new(chassis(), light, light).is_ok());
    let tiny = Chassis::new(1.0, 1.0, 1e-160, 1.0).unwrap();
    let bare = WheelDrive::new(0.0, 1.0, 1.0).unwrap();
    refused(
        CoupledDrive::try_new(tiny, bare, bare),
        "chassis.wheel_radius",
        1e-160,
        "determinant",
    );
    // Rolling resistance whose torque overflows.
    let drive = CoupledDrive::try_new(chassis(), wheel(), wheel()).unwrap();
    refused(
        drive.with_rolling_resistance(1e300, 1e10),
        "rolling_resistance",
        1e300,
        "rolling-resistance torque",
    );
    // Moderate drives are untouched.
    assert_eq!(CoupledDrive::new(chassis(), wheel(), wheel()), drive);
}

#[test]
fn pwm_coupled_drive_refuses_overflowing_torques_and_accelerations() {
    let drive = CoupledDrive::try_new(chassis(), wheel(), wheel()).unwrap();
    let ok = PwmDriver::new(7.2, 0.19).unwrap();
    assert!(PwmCoupledDrive::new(drive, ok, ok).is_ok());
    // V_s = 1e305 is a valid driver; through a = 1e3 and 𝐌⁻¹ the acceleration is not.
    let strong = WheelDrive::new(2e-5, 1e3, 0.02).unwrap();
    let strong_drive = CoupledDrive::try_new(chassis(), strong, strong).unwrap();
    let huge_supply = PwmDriver::new(1e305, 1.0).unwrap();
    refused(
        PwmCoupledDrive::new(strong_drive, huge_supply, ok),
        "right_driver.supply_voltage",
        1e305,
        "full-duty wheel acceleration",
    );
    // A back-EMF constant whose feedback torque a K overflows.
    let emf = PwmDriver::new(7.2, 1e308).unwrap();
    refused(
        PwmCoupledDrive::new(strong_drive, ok, emf),
        "left_driver.back_emf_per_speed",
        1e308,
        "back-EMF feedback",
    );
}

#[test]
fn pwm_driver_refuses_supplies_whose_duty_arithmetic_leaves_range() {
    refused(
        PwmDriver::new(5e-324, 1.0),
        "supply_voltage",
        5e-324,
        "voltage per percent",
    );
    refused(
        PwmDriver::new(1e308, 0.01),
        "supply_voltage",
        1e308,
        "span of the duty formula",
    );
    refused(
        PwmDriver::new(1e300, 1e-10),
        "supply_voltage",
        1e300,
        "no-load speed",
    );
    refused(
        PwmDriver::new(1e-320, 1e10),
        "supply_voltage",
        1e-320,
        "no-load speed",
    );
    assert!(
        PwmDriver::new(1e-300, 1e10).is_ok(),
        "subnormal no-load speed is > 0"
    );
}

#[test]
fn pwm_motor_refuses_forcing_that_overflows_or_vanishes() {
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    let eager = DcMotor::new(DcMotorParams {
        resistance: 1e-3,
        ..DcMotorParams::illustrative_soccer()
    })
    .unwrap();
    refused(
        PwmMotor::new(eager, 8e305),
        "supply_voltage",
        8e305,
        "full-duty forcing",
    );
    // k1 ~ 1e-18 (a huge load) times a supply of 1e-308 underflows to 0.
    let sluggish = DcMotor::new(DcMotorParams {
        load_inertia: 1e20,
        ..DcMotorParams::illustrative_soccer()
    })
    .unwrap();
    refused(
        PwmMotor::new(sluggish, 1e-308),
        "supply_voltage",
        1e-308,
        "full-duty forcing",
    );
    assert!(PwmMotor::new(motor, 7.2).is_ok());
}

#[test]
fn switched_pwm_extremes_are_refused_by_its_own_rules() {
    // Already sound before the sweep: the ratio T1/T2 overflowing or underflowing
    // is caught by its bounds, naming switching_period.
    for (t1, t2) in [(1e308, 5e-324), (5e-324, 1e308), (1.0, 1e-308)] {
        match SwitchedPwm::new(t1, t2) {
            Err(Error::Invalid { name, .. }) => assert_eq!(name, "switching_period"),
            other => panic!("({t1}, {t2}): {other:?}"),
        }
    }
    assert!(SwitchedPwm::new(5e-324, 5e-324).is_ok());
}

#[test]
fn speed_map_from_gains_names_the_gain_not_the_derived_speed() {
    refused(
        SpeedMap::from_gains(1e308, 1.0, 1.0, 10.0, 41),
        "input_gain",
        1e308,
        "full-duty forcing",
    );
    refused(
        SpeedMap::from_gains(1.0, 1e308, 9e307, 10.0, 41),
        "decay_rate",
        1e308,
        "decay rate",
    );
    // Speeds so small that adjacent samples round to the same subnormal.
    refused(
        SpeedMap::from_gains(5e-324, 0.0, 1.0, 1.0, 41),
        "input_gain",
        5e-324,
        "adjacent samples",
    );
    assert!(SpeedMap::from_gains(430.0, 28.8, 2.0, 7.2, 41).is_ok());
}

#[test]
fn uav_drive_and_emulator_refuse_speeds_that_overflow_or_vanish() {
    let huge = SpeedMap::new(&[(-100.0, -1e308), (100.0, 1e308)]).unwrap();
    refused(
        UavDrive::try_new(huge.clone(), WheelGeometry::new(10.0, 0.06).unwrap()),
        "speed_map.speed",
        1e308,
        "rim speed",
    );
    // 0.5 r (f + f) overflows at r = 1 although r f does not.
    refused(
        UavDrive::try_new(huge, WheelGeometry::new(1.0, 1.0).unwrap()),
        "speed_map.speed",
        1e308,
        "body speed",
    );
    let fast = SpeedMap::new(&[(-100.0, -1e300), (100.0, 1e300)]).unwrap();
    refused(
        UavDrive::try_new(fast, WheelGeometry::new(1.0, 1e-10).unwrap()),
        "speed_map.speed",
        1e300,
        "turn rate",
    );
    let slow = SpeedMap::new(&[(-100.0, -1e-10), (100.0, 1e-10)]).unwrap();
    let crawl = UavDrive::try_new(slow, WheelGeometry::new(1e-10, 0.06).unwrap()).unwrap();
    refused(
        UavEmulator::new(crawl, 5e-324),
        "speed_fraction",
        5e-324,
        "flight speed",
    );
}

#[test]
fn orbit_guidance_refuses_gains_whose_field_leaves_range() {
    let orbit = |r: f64, v: f64, k: f64, kpsi: f64| {
        OrbitGuidance::new([0.0, 0.0], r, OrbitDirection::Clockwise, v, k, kpsi)
    };
    refused(
        orbit(5e-324, 1.0, 1.0, 1.0),
        "radius",
        5e-324,
        "smallest distance",
    );
    refused(
        orbit(1e-300, 1e308, 1e-300, 1.0),
        "speed",
        1e308,
        "feedforward",
    );
    refused(
        orbit(1e-10, 1.0, 1e308, 1.0),
        "convergence_gain",
        1e308,
        "field gain",
    );
    refused(
        orbit(1.0, 1.0, 1.0, 1e308),
        "heading_gain",
        1e308,
        "heading correction",
    );
    assert!(orbit(1.0, 0.2, 1.0, 2.0).is_ok());
}

#[test]
fn master_slave_refuses_turn_rates_and_gains_out_of_range() {
    refused(
        MasterSlave::new(0.0, WheelGeometry::new(1e300, 1e-10).unwrap()),
        "geometry.wheel_radius",
        1e300,
        "heading rate",
    );
    refused(
        MasterSlave::new(0.5, WheelGeometry::new(5e-324, 1e10).unwrap()),
        "geometry.wheel_radius",
        5e-324,
        "heading rate",
    );
    // α = 1 runs straight: a zero heading rate is right there.
    assert!(MasterSlave::new(1.0, WheelGeometry::new(5e-324, 1e10).unwrap()).is_ok());
    let config = MasterSlave::new(0.5, WheelGeometry::new(0.03, 0.06).unwrap()).unwrap();
    refused(
        MasterSlaveDrive::new(config, 1e308, 1e-10),
        "input_gain",
        1e308,
        "steady gain",
    );
    let big = MasterSlave::new(0.5, WheelGeometry::new(1e300, 1e300).unwrap()).unwrap();
    refused(
        MasterSlaveDrive::new(big, 1e10, 1.0),
        "configuration.geometry.wheel_radius",
        1e300,
        "transfer-function gain",
    );
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    let giant = MasterSlave::new(0.5, WheelGeometry::new(3e306, 3e306).unwrap()).unwrap();
    refused(
        MasterSlaveDrive::try_from_motor(giant, &motor),
        "configuration.geometry.wheel_radius",
        3e306,
        "transfer-function gain",
    );
    assert!(MasterSlaveDrive::try_from_motor(config, &motor).is_ok());
}
