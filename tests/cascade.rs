//! The kinematic tracker driving the dynamic models through wheel-speed loops: the
//! hand point follows the circle with bounded error, the commands stay within their
//! limits, and the same cascade drives the PWM model.

use diffdrive::cascade::WheelSpeedCascade;
use diffdrive::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive::hand_point::{CircleReference, HandPoint, HandTracker};
use diffdrive::motor::{DcMotor, DcMotorParams};
use diffdrive::rollout::{Batch, InitialStates, Output, rollout_closed_loop_recorded};
use diffdrive::{Dynamics, Rk4};
use nalgebra::Vector2;

const ROBOTS: usize = 4;
const RADIUS: f64 = 1.0;
const RATE: f64 = 0.5;

fn tracker() -> HandTracker<CircleReference> {
    let reference = CircleReference::new(Vector2::zeros(), RADIUS, RATE, ROBOTS).unwrap();
    HandTracker::new(
        HandPoint::new(0.1).unwrap(),
        Vector2::new(2.0, 2.0),
        reference,
    )
    .unwrap()
}

/// The worst distance, after `settle` s, between the hand point and the circle's
/// point for each robot (`c + R (cos(ω t + φ_n), sin(ω t + φ_n))`, written here).
fn worst_tracking_error(out: &[f64], steps: usize, dt: f64, settle: f64) -> f64 {
    let nx = 5;
    let mut worst = 0.0f64;
    for n in 0..ROBOTS {
        let phase = 2.0 * std::f64::consts::PI * n as f64 / ROBOTS as f64;
        for k in (settle / dt) as usize..=steps {
            let x = &out[(n * (steps + 1) + k) * nx..][..nx];
            let hand = [x[0] + 0.1 * x[2].cos(), x[1] + 0.1 * x[2].sin()];
            let angle = RATE * k as f64 * dt + phase;
            let want = [RADIUS * angle.cos(), RADIUS * angle.sin()];
            worst = worst.max((hand[0] - want[0]).hypot(hand[1] - want[1]));
        }
    }
    worst
}

fn coupled() -> CoupledDrive {
    let chassis = Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap();
    let wheel = WheelDrive::new(2e-5, 0.3, 0.02).unwrap();
    CoupledDrive::new(chassis, wheel, wheel)
}

#[test]
fn the_tracker_drives_the_coupled_model_around_the_circle_through_the_wheel_loops() {
    let drive = coupled();
    let limit = 6.0;
    let cascade = WheelSpeedCascade::for_coupled_drive(tracker(), &drive, 0.5, limit).unwrap();
    let (steps, dt) = (4000, 0.005);
    let batch = Batch::new(ROBOTS, steps, dt, Output::Trajectory).unwrap();
    let mut out = batch.zeroed_output(5).unwrap();
    let mut volts = vec![0.0; batch.controls_len(2)];
    rollout_closed_loop_recorded(
        Rk4,
        &[drive],
        &cascade,
        InitialStates::new(&[0.3, -0.2, 0.0, 0.0, 0.0], 1),
        &batch,
        &mut out,
        &mut volts,
    )
    .unwrap();
    // On a circle at constant speed the feedforward holds each wheel exactly (no
    // acceleration torque), so the error decays to rounding, at the tracker's rate.
    let early = worst_tracking_error(&out, steps, dt, 5.0);
    let late = worst_tracking_error(&out, steps, dt, 15.0);
    assert!(
        late < 1e-9 && late < 1e-3 * early,
        "hand error after 5 s {early} m, 15 s {late} m"
    );
    assert!(volts.iter().all(|v| v.abs() <= limit));
    // The limit was reached during the transient: the test exercises it.
    assert!(volts.iter().any(|v| v.abs() == limit));
    assert!(
        drive
            .check_input(&nalgebra::Vector2::new(volts[0], volts[1]))
            .is_ok()
    );
}

#[test]
fn the_same_cascade_drives_the_pwm_model_within_its_duty_limit() {
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    let chassis = Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap();
    let drive = PwmCoupledDrive::from_motors(chassis, &motor, &motor, 2e-6, 7.2).unwrap();
    let cascade = WheelSpeedCascade::for_pwm_coupled_drive(tracker(), &drive, 2.0, 90.0).unwrap();
    let dt = (0.5 * 2.785 / drive.fastest_rate().unwrap()).min(0.005);
    let steps = (20.0 / dt) as usize;
    let batch = Batch::new(ROBOTS, steps, dt, Output::Trajectory).unwrap();
    let mut out = batch.zeroed_output(5).unwrap();
    let mut duties = vec![0.0; batch.controls_len(2)];
    rollout_closed_loop_recorded(
        Rk4,
        &[drive],
        &cascade,
        InitialStates::new(&[0.3, -0.2, 0.0, 0.0, 0.0], 1),
        &batch,
        &mut out,
        &mut duties,
    )
    .unwrap();
    // The averaged PWM voltage depends on the back-EMF, so the volts-based
    // feedforward is not exact and the proportional loop keeps a small steady error:
    // bounded, not growing.
    let (mid, late) = (
        worst_tracking_error(&out, steps, dt, 10.0),
        worst_tracking_error(&out, steps, dt, 15.0),
    );
    assert!(
        late < 0.03 && late <= mid,
        "hand error after 10 s {mid} m, 15 s {late} m"
    );
    assert!(duties.iter().all(|d| d.abs() <= 90.0));
}

#[test]
fn bad_cascade_parameters_are_named() {
    let drive = coupled();
    for (gain, limit, name) in [
        (0.0, 6.0, "gain"),
        (1.0, -1.0, "limit"),
        (f64::NAN, 1.0, "gain"),
    ] {
        let e = WheelSpeedCascade::for_coupled_drive(tracker(), &drive, gain, limit).unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
}

#[test]
fn a_wheel_loop_too_fast_for_the_sampling_step_is_refused() {
    let drive = coupled();
    // k_p a λ_max(M⁻¹) = 4 · 0.3 · (1/6.95e-4) ≈ 1700 1/s: 5 ms steps cannot follow.
    let cascade = WheelSpeedCascade::for_coupled_drive(tracker(), &drive, 4.0, 6.0).unwrap();
    let batch = Batch::new(ROBOTS, 10, 0.005, Output::Final).unwrap();
    let mut out = batch.zeroed_output(5).unwrap();
    let mut volts = vec![0.0; batch.controls_len(2)];
    let e = rollout_closed_loop_recorded(
        Rk4,
        &[drive],
        &cascade,
        InitialStates::new(&[0.0; 5], 1),
        &batch,
        &mut out,
        &mut volts,
    )
    .unwrap_err();
    assert!(matches!(e, diffdrive::Error::StepTooLarge { .. }), "{e}");
}
