//! Tests of `diffdrive::uav` (notes §9).

use diffdrive::kinematics::{Unicycle, WheelGeometry};
use diffdrive::rollout::Controller;
use diffdrive::uav::{
    ConstrainedUnicycle, HeadingCommand, OrbitDirection, OrbitGuidance, SpeedMap, UavDrive,
    UavEmulator,
};
use diffdrive::{Dynamics, Error, FixedStep, Input, Rk4, State};
use proptest::prelude::*;

const R: f64 = 0.03;
const B: f64 = 0.06;
// Illustrative motor: k1 = 430 rad/(s²·V), k2 = 28.8 1/s, β/J = 2 1/s, V_s = 7.2 V.
const K1: f64 = 430.0;
const K2: f64 = 28.8;
const FRICTION: f64 = 2.0;
const VS: f64 = 7.2;

fn drive() -> UavDrive {
    let map = SpeedMap::from_gains(K1, K2, FRICTION, VS, 41).unwrap();
    UavDrive::new(map, WheelGeometry::new(R, B).unwrap())
}

/// The analytic f(d) of notes §9, written out independently.
fn f_model(d: f64) -> f64 {
    K1 * VS * (d / 100.0) / (K2 * d.abs() / 100.0 + FRICTION)
}

#[test]
fn max_speed_and_turn_rate_follow_eq_19_20() {
    let drive = drive();
    let v_max = R * f_model(100.0);
    assert!((drive.max_speed() - v_max).abs() < 1e-12);
    for alpha in [0.1, 0.25, 0.5, 0.9, 1.0] {
        let w_max = drive.max_turn_rate(alpha);
        assert!((w_max - (1.0 - alpha) * v_max / B).abs() < 1e-12);
        // At ω_max the right wheel is exactly at full duty (the derivation of (20)).
        let d = drive.duty_cycles(alpha * v_max, w_max);
        assert!(
            (d.right - 100.0).abs() < 1e-9,
            "alpha {alpha}: d_r = {}",
            d.right
        );
        assert!(!d.saturated);
    }
}

#[test]
fn speed_map_interpolates_and_inverts() {
    let map = SpeedMap::new(&[(-100.0, -50.0), (0.0, 0.0), (20.0, 5.0), (100.0, 45.0)]).unwrap();
    assert_eq!(map.speed(10.0), 2.5);
    assert_eq!(map.speed(60.0), 25.0);
    assert_eq!(map.speed(-50.0), -25.0);
    assert_eq!(map.duty(25.0).duty, 60.0);
    assert!(!map.duty(25.0).saturated);
    // Outside the measured range: clamped and flagged; strict variant errors.
    let d = map.duty(60.0);
    assert!(d.saturated && d.duty == 100.0);
    assert!(matches!(
        map.duty_strict(60.0),
        Err(Error::Saturated { limit, .. }) if limit == 45.0
    ));
    assert!(map.duty_strict(-51.0).is_err());
    assert_eq!(map.duty_strict(45.0).unwrap(), 100.0);
    // The model-based map passes through f(d) at its samples and is close in between.
    let m = SpeedMap::from_gains(K1, K2, FRICTION, VS, 201).unwrap();
    for (&d, &w) in m.duties().iter().zip(m.speeds()) {
        assert!((w - f_model(d)).abs() < 1e-12);
        assert!((m.duty(w).duty - d).abs() < 1e-9);
    }
    assert!((m.speed(33.3) - f_model(33.3)).abs() < 0.05);
}

#[test]
fn non_monotone_samples_rejected_naming_the_index() {
    let e = SpeedMap::new(&[(0.0, 0.0), (10.0, 3.0), (20.0, 3.0), (30.0, 5.0)]).unwrap_err();
    assert_eq!(
        e,
        Error::NotMonotone {
            name: "speed",
            index: 2,
            value: 3.0,
            previous: 3.0
        }
    );
    assert!(e.to_string().contains("sample 2"));
    let e = SpeedMap::new(&[(0.0, 0.0), (30.0, 3.0), (20.0, 4.0)]).unwrap_err();
    assert!(matches!(
        e,
        Error::NotMonotone {
            name: "duty",
            index: 2,
            ..
        }
    ));
    assert!(matches!(
        SpeedMap::new(&[(0.0, 0.0)]),
        Err(Error::Shape { .. })
    ));
    assert!(matches!(
        SpeedMap::new(&[(0.0, 0.0), (120.0, 1.0)]),
        Err(Error::OutOfRange { name: "duty", .. })
    ));
    assert!(SpeedMap::new(&[(0.0, f64::NAN), (10.0, 1.0)]).is_err());
    // Frictionless PWM has no usable f (notes §9): rejected.
    assert!(matches!(
        SpeedMap::from_gains(K1, K2, 0.0, VS, 11),
        Err(Error::NotPositive {
            name: "friction_rate",
            ..
        })
    ));
    assert!(SpeedMap::from_gains(K1, K2, FRICTION, VS, 1).is_err());
}

proptest! {
    #[test]
    fn duties_within_limits_and_round_trip(alpha in 0.01..=1.0f64, fraction in -1.0..=1.0f64) {
        let drive = drive();
        let v = alpha * drive.max_speed();
        let w = fraction * drive.max_turn_rate(alpha);
        let d = drive.duty_cycles(v, w);
        prop_assert!(!d.saturated);
        prop_assert!(d.right.abs() <= 100.0 + 1e-9 && d.left.abs() <= 100.0 + 1e-9);
        let (v2, w2) = drive.body_velocity(d.right, d.left);
        prop_assert!((v2 - v).abs() < 1e-9 * (1.0 + v.abs()), "v {v} -> {v2}");
        prop_assert!((w2 - w).abs() < 1e-9 * (1.0 + w.abs()), "ω {w} -> {w2}");
    }

    #[test]
    fn emulator_clips_to_omega_max(alpha in 0.05..=1.0f64, request in -100.0..100.0f64) {
        let emu = UavEmulator::new(drive(), alpha).unwrap();
        let c = emu.command(request);
        let limit = (1.0 - alpha) * emu.drive().max_speed() / B;
        prop_assert!(c.commanded_turn_rate.abs() <= limit + 1e-12);
        prop_assert_eq!(c.turn_rate_clipped, request.abs() > limit);
        prop_assert!((c.angular_speed - request.clamp(-limit, limit)).abs() < 1e-9);
        prop_assert!((c.linear_speed - alpha * emu.drive().max_speed()).abs() < 1e-9);
        prop_assert!(c.duties.right.abs() <= 100.0 + 1e-9 && c.duties.left.abs() <= 100.0 + 1e-9);
    }
}

#[test]
fn constrained_unicycle_clips_and_validates() {
    let c = ConstrainedUnicycle::new(0.5, 2.0, 1.0).unwrap();
    let x = State::<3>::new(0.0, 0.0, 0.3);
    let d = c.derivative(&x, &Input::<2>::new(5.0, -3.0));
    let free = Unicycle.derivative(&x, &Input::<2>::new(2.0, -1.0));
    assert_eq!(d, free);
    assert_eq!(
        c.clip(&Input::<2>::new(0.1, 0.5)),
        Input::<2>::new(0.5, 0.5)
    );
    assert!(matches!(
        ConstrainedUnicycle::new(2.0, 1.0, 1.0),
        Err(Error::Invalid {
            name: "max_speed",
            ..
        })
    ));
    assert!(ConstrainedUnicycle::new(0.0, 1.0, -1.0).is_err());
    assert!(ConstrainedUnicycle::new(f64::NAN, 1.0, 1.0).is_err());
    assert!(UavEmulator::new(drive(), 0.0).is_err());
    assert!(UavEmulator::new(drive(), 1.5).is_err());
    let emu = UavEmulator::new(drive(), 0.4).unwrap();
    let limits = emu.limits();
    assert_eq!(limits.max_turn_rate(), emu.max_turn_rate());
    assert_eq!(limits.min_speed(), emu.speed());
}

#[test]
fn orbit_emulation_converges_to_its_circle() {
    let emu = UavEmulator::new(drive(), 0.5).unwrap();
    let orbit = OrbitGuidance::new(
        [1.0, -0.5],
        1.0,
        OrbitDirection::CounterClockwise,
        emu.speed(),
        2.0,
        20.0,
    )
    .unwrap();
    // The orbit needs v/R ≤ ω_max.
    assert!(emu.speed() / orbit.radius() < emu.max_turn_rate());
    let uav = emu.clone().with_command(orbit);
    let dt = 1e-3;
    let mut x = State::<3>::new(-2.0, 1.0, 2.5);
    let mut clipped = 0;
    let mut late_worst: f64 = 0.0;
    for k in 0..20_000 {
        let t = k as f64 * dt;
        if emu.command(orbit.heading_rate(0, t, &x)).turn_rate_clipped {
            clipped += 1;
        }
        let u = uav.control(0, t, &x);
        x = Rk4.step(&Unicycle, &x, &u, dt);
        if k > 15_000 {
            late_worst = late_worst.max(orbit.distance_error(&x).abs());
        }
    }
    // Counter-clockwise on the circle: heading leads the bearing by π/2.
    let bearing = (x[1] + 0.5).atan2(x[0] - 1.0);
    let lead = (x[2] - bearing).rem_euclid(std::f64::consts::TAU);
    println!("orbit: worst |d − R| over the last 5 s {late_worst:.2e} m, {clipped} clipped steps");
    assert!(late_worst < 1e-4, "{late_worst}");
    assert!(clipped > 0, "the initial turn should hit ω_max");
    assert!(
        (lead - std::f64::consts::FRAC_PI_2).abs() < 1e-2,
        "lead {lead}"
    );
    // The emulator as a plant with ω input reaches the same orbit.
    let law = |x: &State<3>| Input::<1>::new(orbit.heading_rate(0, 0.0, x));
    let mut y = State::<3>::new(-2.0, 1.0, 2.5);
    for _ in 0..20_000 {
        y = Rk4.step(&emu, &y, &law(&y), dt);
    }
    assert!(orbit.distance_error(&y).abs() < 1e-4);
}

#[test]
fn motor_model_map_agrees_with_the_pwm_motor_steady_speed() {
    use diffdrive::motor::{DcMotor, DcMotorParams};
    use diffdrive::pwm::PwmMotor;
    let params = DcMotorParams::illustrative_soccer().with_viscous_friction(2e-4);
    let motor = DcMotor::new(params).unwrap();
    let map = SpeedMap::from_motor_model(&motor, 7.2, 21).unwrap();
    let pwm = PwmMotor::new(motor, 7.2).unwrap();
    for (&d, &w) in map.duties().iter().zip(map.speeds()) {
        let reference = pwm.steady_speed(d).unwrap();
        assert!(
            (w - reference).abs() < 1e-12 * (1.0 + reference.abs()),
            "d = {d}"
        );
    }
    let frictionless = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    assert!(matches!(
        SpeedMap::from_motor_model(&frictionless, 7.2, 21),
        Err(Error::NotPositive {
            name: "friction_rate",
            ..
        })
    ));
}

#[test]
fn speed_map_spanning_more_than_f64_max_stays_in_range() {
    // Found by fuzz_uav: speeds −1 and f64::MAX have a difference that overflows, and
    // the plain interpolation returned +∞ for a duty inside the map.
    let map = SpeedMap::new(&[(-100.0, -1.0), (100.0, f64::MAX)]).unwrap();
    let mid = map.speed(0.0);
    // Exactly halfway: (−1 + MAX)/2, computed without the overflowing sum.
    assert!(
        mid.is_finite() && (mid - f64::MAX / 2.0).abs() <= f64::MAX * 1e-15,
        "{mid}"
    );
    assert_eq!(map.speed(-100.0), -1.0);
    assert_eq!(map.speed(100.0), f64::MAX);
    let back = map.duty(mid);
    assert!(!back.saturated && back.duty.abs() < 1e-9, "{back:?}");
    let wide = SpeedMap::new(&[(-100.0, -f64::MAX), (100.0, f64::MAX)]).unwrap();
    assert!(wide.speed(50.0).is_finite() && wide.duty(f64::MAX / 2.0).duty.is_finite());
}

/// A model-based table larger than `MAX_MODEL_SAMPLES` is refused before allocating
/// (10¹² samples once aborted the Python interpreter), and a saturated strict request
/// names its argument `speed`.
#[test]
fn model_map_sample_count_is_bounded_and_strict_duty_names_speed() {
    use diffdrive::uav::MAX_MODEL_SAMPLES;
    let too_many = SpeedMap::from_gains(50.0, 20.0, 1.0, 12.0, 1_000_000_000_000);
    assert!(
        matches!(too_many, Err(Error::OutOfRange { name: "samples", max, .. }) if max == MAX_MODEL_SAMPLES as f64),
        "{too_many:?}"
    );
    assert!(SpeedMap::from_gains(50.0, 20.0, 1.0, 12.0, 1).is_err());
    let map = SpeedMap::from_gains(50.0, 20.0, 1.0, 12.0, 21).unwrap();
    let e = map.duty_strict(1e6).unwrap_err();
    assert!(matches!(e, Error::Saturated { name: "speed", .. }), "{e:?}");
}
