// The Rust demo: the motor, PWM, battery and tracking figures of a default
// robot-soccer-sized robot (2 kg, 3 cm wheels, 12 cm track, the illustrative motor of
// `DcMotorParams::illustrative_soccer` — values are illustrative, not a data sheet).
// The Python demo (`python -m diffdrive demo`) covers the same ground with plots.
//
//     cargo run --release --example demo

use diffdrive::battery::{Battery, RollingResistance};
use diffdrive::dynamics::{Chassis, CoupledDrive, WheelDrive};
use diffdrive::energy::trajectory_energy;
use diffdrive::hand_point::{FigureEightReference, HandPoint, HandReference, HandTracker};
use diffdrive::identification::fit_step_response;
use diffdrive::integrate::rk4_step;
use diffdrive::kinematics::{Unicycle, WheelGeometry};
use diffdrive::master_slave::MasterSlave;
use diffdrive::motor::{DcMotor, DcMotorParams, WheelAssembly};
use diffdrive::pwm::{PwmMotor, SwitchedPwm};
use diffdrive::pwm_check::{check_pwm, largest_switching_period};
use diffdrive::rollout::Controller;
use diffdrive::{ExactStep, Input, State};
use nalgebra::Vector2;

const MASS: f64 = 2.0; // kg (the notes' §4 robot)
const WHEEL_RADIUS: f64 = 0.03; // m
const HALF_TRACK: f64 = 0.06; // m

fn main() -> Result<(), diffdrive::Error> {
    println!("diffdrive demo (Rust) — illustrative robot-soccer-sized robot");
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer())?;

    // Motor (notes §2): eq. (8) constants, and a step-response fit to a noisy log.
    let truth = motor.first_order();
    let times: Vec<f64> = (0..200).map(|k| 0.0015 * k as f64).collect();
    let speeds: Vec<f64> = times
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let exact = truth.exact_step(&State::<1>::zeros(), &Input::<1>::new(5.0), t)[0];
            // Deterministic pseudo-noise of ±0.05 rad/s stands in for the sensor.
            exact + 0.05 * (((k * 2_654_435_761) % 1000) as f64 / 500.0 - 1.0)
        })
        .collect();
    let fit = fit_step_response(&times, &speeds, 5.0)?;
    println!(
        "motor:        k1 = {:.3} rad/s²/V, k2 = {:.3} 1/s",
        truth.k1(),
        truth.k2()
    );
    println!(
        "              time constant {:.4} s (fitted {:.4} ± {:.1e}), DC gain {:.3} rad/s/V (fitted {:.3})",
        truth.time_constant(),
        fit.time_constant.value,
        fit.time_constant.standard_error,
        truth.dc_gain(),
        fit.dc_gain.value
    );

    // PWM (notes §3): switched against averaged at T2 = T1/8, and the T2 for 0.05 rad/s.
    let pwm = PwmMotor::new(
        DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(2e-3))?,
        6.0,
    )?;
    let duties: Vec<f64> = (0..20).map(|k| if k < 12 { 60.0 } else { -20.0 }).collect();
    let check = check_pwm(&pwm, &SwitchedPwm::new(0.02, 0.0025)?, 0.0, &duties)?;
    let best = largest_switching_period(&pwm, 0.02, 0.0, &duties, 0.05)?;
    println!(
        "pwm:          T2 = 2.5 ms: max error {:.3} rad/s, ripple {:.3} rad/s; error <= 0.05 needs T2 <= {:.4} ms",
        check.max_error,
        check.steady_ripple,
        1e3 * best.switching_period
    );

    // Battery (notes §4): 0.3 m/s against μ = 0.5 on the coupled dynamics.
    let wheel = WheelDrive::from_motor(
        &motor,
        WheelAssembly::illustrative_soccer().wheel_inertia_without_robot(),
    )?;
    let chassis = Chassis::new(MASS, 0.004, WHEEL_RADIUS, HALF_TRACK)?;
    let drive = CoupledDrive::new(chassis, wheel, wheel).with_rolling_resistance(0.5, 9.8)?;
    let omega = 0.3 / WHEEL_RADIUS;
    let cruise = State::<5>::new(0.0, 0.0, 0.0, omega, omega);
    let (e_r, e_l) = drive.voltages_for(&cruise, 0.0, 0.0);
    let (mut x, dt) = (cruise, 1e-3);
    let (mut times, mut states, mut inputs) =
        (vec![0.0], vec![[0.0, 0.0, 0.0, omega, omega]], vec![]);
    for k in 0..5000 {
        x = rk4_step(&drive, &x, &Input::<2>::new(e_r, e_l), dt);
        times.push((k + 1) as f64 * dt);
        states.push([x[0], x[1], x[2], x[3], x[4]]);
        inputs.push([e_r, e_l]);
    }
    let loss = RollingResistance::new(0.5, MASS, 9.8)?;
    let energy = trajectory_energy(
        &motor,
        &motor,
        WHEEL_RADIUS,
        &loss,
        &times,
        &states,
        &inputs,
    )?;
    let life = energy.compare(&Battery::new(5.0, 1.5)?)?;
    println!(
        "battery:      notes' μ m g v = {:.2} W -> {:.2} h; the motors draw {:.2} W -> {:.2} h",
        life.notes.mean_power, life.notes.hours, life.electrical.mean_power, life.electrical.hours
    );

    // Tracking (notes §8): the hand point on a figure eight, two laps.
    let hand = HandPoint::new(0.05)?;
    let eight = FigureEightReference::new(Vector2::new(0.0, 0.0), 0.6, 0.3, 0.5, 1)?;
    let tracker = HandTracker::new(hand, Vector2::new(2.0, 2.0), eight)?;
    let (mut x, dt, steps) = (State::<3>::new(0.2, -0.3, 1.0), 0.005, 5000);
    for k in 0..steps {
        let u = tracker.control(0, k as f64 * dt, &x);
        x = rk4_step(&Unicycle, &x, &u, dt);
    }
    let wanted = eight.reference(0, steps as f64 * dt).0;
    println!(
        "tracking:     hand-point error after two laps of the eight {:.2e} m",
        (hand.position(&x) - wanted).norm()
    );

    // Master-slave (notes §7): e_l = e_r/3 turns on a circle of b(1 + α)/(1 − α).
    let ms = MasterSlave::new(1.0 / 3.0, WheelGeometry::new(WHEEL_RADIUS, HALF_TRACK)?)?;
    println!(
        "master-slave: turning radius {:.4} m (b(1+α)/(1−α) = {:.4} m)",
        ms.turning_radius(),
        HALF_TRACK * (1.0 + 1.0 / 3.0) / (1.0 - 1.0 / 3.0)
    );
    Ok(())
}
