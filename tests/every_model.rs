//! Every model, method and controller the library has, through the one lane engine:
//! the SIMD path (`rollout`, `Lanes<8>`) against the scalar path (`rollout_scalar`,
//! one robot at a time in `f64`, the textbook evaluation) to 1e-12 (relative to the
//! state's magnitude when it exceeds 1), in both output modes, with shared and
//! per-robot parameters. Batches of 37 robots (a remainder block) over 75 steps (a
//! remainder tile, past a heading resynchronisation) exercise every edge of the
//! block driver. The SIMD path's output of each is also compared bit for bit
//! across the instruction sets the CPU has
//! ([`every_model_gives_the_same_bits_on_every_instruction_set`]).

use diffdrive::calibration::{WheelCalibration, WheelKinematics};
use diffdrive::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive::hand_point::{
    CircleReference, FigureEightReference, HandPoint, HandPointUnicycle, HandTracker,
};
use diffdrive::kinematics::{Unicycle, WheelGeometry};
use diffdrive::master_slave::{MasterSlave, MasterSlaveDrive};
use diffdrive::motor::{CurrentDrivenMotor, DcMotor, DcMotorParams, FirstOrderMotor};
use diffdrive::pwm::PwmMotor;
use diffdrive::rollout::{
    Batch, Controller, Controls, InitialStates, Output, rollout, rollout_closed_loop,
    rollout_closed_loop_scalar, rollout_scalar,
};
use diffdrive::uav::{
    ConstrainedUnicycle, OrbitDirection, OrbitGuidance, SpeedMap, UavDrive, UavEmulator,
};
use diffdrive::{Dynamics, Euler, Exact, FixedStep, Rk4};
use nalgebra::Vector2;

const N: usize = 37;
const T: usize = 75;

/// Largest difference, relative to the magnitude where that exceeds 1.
fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            if x == y {
                0.0
            } else {
                (x - y).abs() / y.abs().max(1.0)
            }
        })
        .fold(0.0, f64::max)
}

/// Deterministic inputs in `[lo, hi]`, varying with robot, step and component.
fn inputs(nu: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..N * T * nu)
        .map(|i| {
            let s = (0.37 * i as f64).sin() * 0.5 + 0.5;
            lo + (hi - lo) * s
        })
        .collect()
}

fn states(nx: usize, scale: f64) -> Vec<f64> {
    (0..N * nx)
        .map(|i| scale * (0.71 * i as f64).cos())
        .collect()
}

/// With this variable set, [`open`] and [`closed`] print a digest of each SIMD
/// output (what [`every_model_gives_the_same_bits_on_every_instruction_set`] reads
/// from its child processes).
const PRINT_DIGESTS: &str = "DIFFDRIVE_TEST_PRINT_DIGESTS";

/// Print `name`'s digest (FNV-1a of the output's bits) when asked to.
fn digest(name: &str, mode: Output, out: &[f64]) {
    if std::env::var_os(PRINT_DIGESTS).is_none() {
        return;
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in out {
        for b in v.to_bits().to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    println!("digest {name} ({mode:?}, {} values): {h:016x}", out.len());
}

/// Lanes against scalar, both modes; returns the worst difference.
fn open<M, S, const NX: usize, const NU: usize>(
    name: &str,
    method: S,
    models: &[M],
    x0: &[f64],
    u: &[f64],
    dt: f64,
) -> f64
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
{
    let mut worst = 0.0f64;
    for mode in [Output::Trajectory, Output::Final] {
        let batch = Batch::new(N, T, dt, mode).unwrap();
        let (i, c) = (InitialStates::new(x0, N), Controls::new(u, N, T));
        let mut lanes = batch.zeroed_output(NX).unwrap();
        let mut scalar = batch.zeroed_output(NX).unwrap();
        rollout(method, models, i, c, &batch, &mut lanes).unwrap_or_else(|e| panic!("{name}: {e}"));
        rollout_scalar(method, models, i, c, &batch, &mut scalar).unwrap();
        digest(name, mode, &lanes);
        // A robot alone (a block of one lane) gives the bits of its lane in the batch.
        for r in [0, N - 1] {
            let one = Batch::new(1, T, dt, mode).unwrap();
            let model = if models.len() == 1 {
                models
            } else {
                &models[r..=r]
            };
            let x0_row = if x0.len() == NX {
                x0
            } else {
                &x0[r * NX..(r + 1) * NX]
            };
            let (i1, c1) = (
                InitialStates::new(x0_row, 1),
                Controls::new(&u[r * T * NU..(r + 1) * T * NU], 1, T),
            );
            let mut alone = one.zeroed_output(NX).unwrap();
            rollout(method, model, i1, c1, &one, &mut alone).unwrap();
            let row = alone.len();
            assert!(
                alone[..] == lanes[r * row..(r + 1) * row],
                "{name} ({mode:?}): robot {r} alone differs from its lane in the batch"
            );
        }
        assert!(scalar.iter().all(|v| v.is_finite()), "{name}: not finite");
        let d = max_rel_diff(&lanes, &scalar);
        assert!(
            d <= 1e-12,
            "{name} ({mode:?}): lanes differ from scalar by {d:e}"
        );
        worst = worst.max(d);
    }
    worst
}

fn closed<M, S, C, const NX: usize, const NU: usize>(
    name: &str,
    method: S,
    models: &[M],
    controller: &C,
    x0: &[f64],
    dt: f64,
) -> f64
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
    C: Controller<NX, NU>,
{
    let mut worst = 0.0f64;
    for mode in [Output::Trajectory, Output::Final] {
        let batch = Batch::new(N, T, dt, mode).unwrap();
        let i = InitialStates::new(x0, N);
        let mut lanes = batch.zeroed_output(NX).unwrap();
        let mut scalar = batch.zeroed_output(NX).unwrap();
        rollout_closed_loop(method, models, controller, i, &batch, &mut lanes)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        rollout_closed_loop_scalar(method, models, controller, i, &batch, &mut scalar).unwrap();
        digest(name, mode, &lanes);
        // Robot 0 alone (a block of one lane) gives the bits of its lane in the batch.
        let one = Batch::new(1, T, dt, mode).unwrap();
        let mut alone = one.zeroed_output(NX).unwrap();
        let i1 = InitialStates::new(&x0[..NX], 1);
        rollout_closed_loop(method, &models[..1], controller, i1, &one, &mut alone).unwrap();
        assert!(
            alone[..] == lanes[..alone.len()],
            "{name} ({mode:?}): robot 0 alone differs from its lane in the batch"
        );
        let d = max_rel_diff(&lanes, &scalar);
        assert!(
            d <= 1e-12,
            "{name} ({mode:?}): lanes differ from scalar by {d:e}"
        );
        worst = worst.max(d);
    }
    worst
}

fn motor() -> DcMotor {
    DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap()
}

fn chassis(mass: f64) -> Chassis {
    Chassis::new(mass, 0.004, 0.03, 0.06).unwrap()
}

fn coupled(mass: f64) -> CoupledDrive {
    let wheel = WheelDrive::new(2e-5, 0.3, 0.02).unwrap();
    CoupledDrive::new(
        chassis(mass),
        wheel,
        WheelDrive::new(3e-5, 0.28, 0.025).unwrap(),
    )
}

fn uav_drive() -> UavDrive {
    let map = SpeedMap::from_gains(430.0, 28.8, 2.0, 7.2, 41).unwrap();
    UavDrive::new(map, WheelGeometry::new(0.03, 0.06).unwrap())
}

#[test]
fn unicycle_under_every_method() {
    let (x0, u) = (states(3, 1.0), inputs(2, -1.0, 2.0));
    open("unicycle euler", Euler, &[Unicycle], &x0, &u, 0.01);
    open("unicycle rk4", Rk4, &[Unicycle], &x0, &u, 0.01);
    open("unicycle exact", Exact, &[Unicycle], &x0, &u, 0.01);
    // Turn rates up to 800 rad/s: stage increments from the series to full reduction.
    let fast = inputs(2, -800.0, 800.0);
    open(
        "unicycle rk4, fast turns",
        Rk4,
        &[Unicycle],
        &x0,
        &fast,
        0.01,
    );
    open(
        "unicycle exact, fast turns",
        Exact,
        &[Unicycle],
        &x0,
        &fast,
        0.01,
    );
}

#[test]
fn wheel_kinematics_shared_and_per_robot() {
    let (x0, u) = (states(3, 1.0), inputs(2, -30.0, 40.0));
    let shared = [WheelKinematics::new(
        WheelCalibration::new(0.031, 0.029, 0.1).unwrap(),
    )];
    let per_robot: Vec<_> = (0..N)
        .map(|n| {
            let c = WheelCalibration::new(0.03 + 1e-4 * n as f64, 0.03, 0.1 + 1e-3 * n as f64);
            WheelKinematics::new(c.unwrap())
        })
        .collect();
    open("wheel kinematics euler", Euler, &shared, &x0, &u, 0.01);
    open("wheel kinematics rk4", Rk4, &shared, &x0, &u, 0.01);
    open("wheel kinematics exact", Exact, &shared, &x0, &u, 0.01);
    open(
        "wheel kinematics per-robot rk4",
        Rk4,
        &per_robot,
        &x0,
        &u,
        0.01,
    );
    open(
        "wheel kinematics per-robot exact",
        Exact,
        &per_robot,
        &x0,
        &u,
        0.01,
    );
}

#[test]
fn coupled_drives_with_and_without_rolling_resistance_shared_and_per_robot() {
    let x0: Vec<f64> = states(5, 0.5);
    let u = inputs(2, -8.0, 8.0);
    open("coupled euler", Euler, &[coupled(1.5)], &x0, &u, 1e-3);
    open("coupled rk4", Rk4, &[coupled(1.5)], &x0, &u, 1e-3);
    let rolling = coupled(1.5).with_rolling_resistance(0.05, 9.81).unwrap();
    open("coupled + rolling rk4", Rk4, &[rolling], &x0, &u, 1e-3);
    let per_robot: Vec<CoupledDrive> = (0..N)
        .map(|n| {
            coupled(1.0 + 0.05 * n as f64)
                .with_rolling_resistance(0.002 * n as f64, 9.81)
                .unwrap()
        })
        .collect();
    open("coupled per-robot rk4", Rk4, &per_robot, &x0, &u, 1e-3);
    open("coupled per-robot euler", Euler, &per_robot, &x0, &u, 1e-3);
}

#[test]
fn pwm_coupled_drive_with_saturated_duties() {
    let m = motor();
    let inertia = 2e-6;
    let model = PwmCoupledDrive::from_motors(chassis(1.5), &m, &m, inertia, 7.2).unwrap();
    let x0 = states(5, 0.5);
    // Duties at ±100 on some steps (the clamp's edges), fractional elsewhere.
    let u: Vec<f64> = inputs(2, -140.0, 140.0)
        .into_iter()
        .map(|d| d.clamp(-100.0, 100.0))
        .collect();
    assert!(u.iter().filter(|d| d.abs() == 100.0).count() > 100);
    let dt = 0.5 * m.rk4_stability_limit().min(1e-3);
    open("pwm coupled rk4", Rk4, &[model], &x0, &u, dt);
    open("pwm coupled euler", Euler, &[model], &x0, &u, dt.min(1e-4));
    let per_robot: Vec<_> = (0..N)
        .map(|n| {
            PwmCoupledDrive::from_motors(
                chassis(1.0 + 0.1 * n as f64),
                &m,
                &m,
                inertia,
                6.0 + 0.1 * n as f64,
            )
            .unwrap()
        })
        .collect();
    open("pwm coupled per-robot rk4", Rk4, &per_robot, &x0, &u, dt);
}

#[test]
fn motors_under_every_method() {
    let m = motor();
    let x0 = states(1, 50.0);
    let volts = inputs(1, -6.0, 6.0);
    let dt = 0.5 * m.rk4_stability_limit();
    for (name, method) in [("euler", 0), ("rk4", 1), ("exact", 2)] {
        let dt = if method == 0 { dt * 0.5 } else { dt };
        macro_rules! all {
            ($models:expr, $u:expr) => {
                match method {
                    0 => open(name, Euler, $models, &x0, $u, dt),
                    1 => open(name, Rk4, $models, &x0, $u, dt),
                    _ => open(name, Exact, $models, &x0, $u, dt),
                }
            };
        }
        all!(&[m], &volts);
        all!(&[m.first_order()], &volts);
        all!(&[m.current_driven()], &inputs(1, -2.0, 2.0));
        all!(
            &[CurrentDrivenMotor::new(30.0, 0.0).unwrap()],
            &inputs(1, -2.0, 2.0)
        );
        all!(&[PwmMotor::new(m, 7.2).unwrap()], &inputs(1, -100.0, 100.0));
        let per_robot: Vec<FirstOrderMotor> = (0..N)
            .map(|n| FirstOrderMotor::new(400.0 + n as f64, 20.0 + 0.5 * n as f64).unwrap())
            .collect();
        all!(&per_robot, &volts);
    }
}

#[test]
fn master_slave_hand_point_and_constrained_unicycles() {
    let ms = MasterSlaveDrive::new(
        MasterSlave::new(0.4, WheelGeometry::new(0.03, 0.06).unwrap()).unwrap(),
        430.0,
        30.0,
    )
    .unwrap();
    let (x0, u) = (states(2, 1.0), inputs(1, -6.0, 6.0));
    open("master-slave euler", Euler, &[ms], &x0, &u, 0.01);
    open("master-slave rk4", Rk4, &[ms], &x0, &u, 0.01);
    open("master-slave exact", Exact, &[ms], &x0, &u, 0.01);

    let hand = HandPointUnicycle::new(HandPoint::new(0.1).unwrap());
    let (x0, u) = (states(3, 1.0), inputs(2, -0.5, 0.5));
    open("hand-point rk4", Rk4, &[hand], &x0, &u, 0.01);
    open("hand-point euler", Euler, &[hand], &x0, &u, 0.01);

    let limits = ConstrainedUnicycle::new(0.1, 0.8, 1.5).unwrap();
    let u = inputs(2, -3.0, 3.0);
    open("constrained rk4", Rk4, &[limits], &x0, &u, 0.01);
    open("constrained exact", Exact, &[limits], &x0, &u, 0.01);
    let per_robot: Vec<_> = (0..N)
        .map(|n| {
            ConstrainedUnicycle::new(0.0, 0.5 + 0.01 * n as f64, 1.0 + 0.02 * n as f64).unwrap()
        })
        .collect();
    open("constrained per-robot rk4", Rk4, &per_robot, &x0, &u, 0.01);
}

#[test]
fn uav_emulator_open_and_closed_loop() {
    let emulator = UavEmulator::new(uav_drive(), 0.5).unwrap();
    let (x0, u) = (states(3, 1.0), inputs(1, -20.0, 20.0));
    open(
        "uav emulator rk4",
        Rk4,
        std::slice::from_ref(&emulator),
        &x0,
        &u,
        0.01,
    );
    open(
        "uav emulator euler",
        Euler,
        std::slice::from_ref(&emulator),
        &x0,
        &u,
        0.01,
    );
    let law = OrbitGuidance::new(
        [0.2, -0.1],
        0.5,
        OrbitDirection::Clockwise,
        emulator.speed(),
        1.5,
        3.0,
    )
    .unwrap();
    let guided = emulator.with_command(law);
    closed(
        "guided uav rk4",
        Rk4,
        &[Unicycle],
        &guided,
        &states(3, 2.0),
        0.01,
    );
    closed(
        "guided uav exact",
        Exact,
        &[Unicycle],
        &guided,
        &states(3, 2.0),
        0.01,
    );
}

#[test]
fn hand_trackers_on_every_reference_under_every_method() {
    let hand = HandPoint::new(0.1).unwrap();
    let gain = Vector2::new(2.0, 3.0);
    let circle = HandTracker::new(
        hand,
        gain,
        CircleReference::new(Vector2::new(0.5, 0.0), 1.0, 0.5, N).unwrap(),
    )
    .unwrap();
    let eight = HandTracker::new(
        hand,
        gain,
        FigureEightReference::new(Vector2::zeros(), 1.5, 0.75, 0.4, N).unwrap(),
    )
    .unwrap();
    let x0 = states(3, 0.3);
    for dt in [0.01, 0.05] {
        closed("circle rk4", Rk4, &[Unicycle], &circle, &x0, dt);
        closed("circle euler", Euler, &[Unicycle], &circle, &x0, dt);
        closed("circle exact", Exact, &[Unicycle], &circle, &x0, dt);
        closed("eight rk4", Rk4, &[Unicycle], &eight, &x0, dt);
        closed("eight exact", Exact, &[Unicycle], &eight, &x0, dt);
        let limits = ConstrainedUnicycle::new(-1.0, 1.0, 4.0).unwrap();
        closed(
            "eight on a constrained unicycle",
            Rk4,
            &[limits],
            &eight,
            &x0,
            dt,
        );
    }
}

/// A tracker gain the sampled loop cannot follow at `dt` is refused up front, on the
/// same rule as an open-loop model's rate (`K dt` within the method's bound).
#[test]
fn closed_loop_step_is_checked_against_the_controller_gain() {
    let tracker = HandTracker::new(
        HandPoint::new(0.1).unwrap(),
        Vector2::new(300.0, 300.0),
        CircleReference::new(Vector2::zeros(), 1.0, 0.5, 4).unwrap(),
    )
    .unwrap();
    let batch = Batch::new(4, 10, 0.01, Output::Final).unwrap();
    let mut out = batch.zeroed_output(3).unwrap();
    let before = out.to_vec();
    let e = rollout_closed_loop(
        Rk4,
        &[Unicycle],
        &tracker,
        InitialStates::new(&[0.0; 3], 1),
        &batch,
        &mut out,
    )
    .unwrap_err();
    assert!(matches!(e, diffdrive::Error::StepTooLarge { .. }), "{e}");
    assert!(e.to_string().contains("closed-loop rate is 300"), "{e}");
    // Refused before any step: the output is untouched.
    assert_eq!(out.to_vec(), before);
    let slow = Batch::new(4, 10, 0.009, Output::Final).unwrap();
    assert!(
        rollout_closed_loop(
            Rk4,
            &[Unicycle],
            &tracker,
            InitialStates::new(&[0.0; 3], 1),
            &slow,
            &mut out
        )
        .is_ok()
    );
    // The exact step holds the input too: the sampled loop's Euler bound K dt <= 2.
    assert!(
        rollout_closed_loop(
            Exact,
            &[Unicycle],
            &tracker,
            InitialStates::new(&[0.0; 3], 1),
            &slow,
            &mut out
        )
        .is_err()
    );
}

/// A diverging state is reported with the robot, the step, the component, the value
/// and a likely cause — at the exact step, whether or not it falls on a tile edge.
#[test]
fn divergence_is_reported_at_its_step_with_a_cause() {
    let m = FirstOrderMotor::new(1.0, 1.0).unwrap();
    for bad_step in [0, 5, 31, 32, 33, 70] {
        let mut u = vec![1.0; N * T];
        u[20 * T + bad_step] = 1e300;
        u[21 * T + 3] = f64::NAN;
        let batch = Batch::new(N, T, 0.01, Output::Final).unwrap();
        let mut out = batch.zeroed_output(1).unwrap();
        let e = rollout(
            Rk4,
            &[m],
            InitialStates::new(&[0.0], 1),
            Controls::new(&u, N, T),
            &batch,
            &mut out,
        )
        .unwrap_err();
        match e {
            diffdrive::Error::NonFiniteState {
                robot,
                step,
                component,
                value,
                ref cause,
            } => {
                assert_eq!((robot, step, component), (20, bad_step, 0), "{e}");
                assert!(value.abs() > 1e10, "{e}");
                assert!(cause.contains("fastest rate 1 1/s"), "{e}");
            }
            other => panic!("unexpected {other}"),
        }
    }
    // With a higher limit the same inputs run (1e300 · dt stays finite), and with the
    // check off nothing is reported.
    let mut u = vec![1.0; N * T];
    u[20 * T + 5] = 1e300;
    let batch = Batch::new(N, T, 0.01, Output::Final)
        .unwrap()
        .with_state_limit(f64::INFINITY)
        .unwrap();
    let mut out = batch.zeroed_output(1).unwrap();
    assert!(
        rollout(
            Rk4,
            &[m],
            InitialStates::new(&[0.0], 1),
            Controls::new(&u, N, T),
            &batch,
            &mut out
        )
        .is_ok()
    );
    assert!(
        Batch::new(N, T, 0.01, Output::Final)
            .unwrap()
            .with_state_limit(0.0)
            .is_err()
    );
}

/// A robot's result does not depend on which robots share its block of lanes: the
/// same robots rolled out from an offset that is not a multiple of the lane count
/// (as one chunk of a distributed rollout would be) give the same bits, here with
/// headings that turn fast enough for some lanes to leave the small-angle paths.
#[test]
fn lanes_do_not_depend_on_their_block_neighbours() {
    let (x0, u) = (states(3, 1.0), inputs(2, -400.0, 400.0));
    let hand = HandPointUnicycle::new(HandPoint::new(0.1).unwrap());
    let batch = Batch::new(N, T, 0.01, Output::Final).unwrap();
    let mut whole = batch.zeroed_output(3).unwrap();
    rollout(
        Rk4,
        &[hand],
        InitialStates::new(&x0, N),
        Controls::new(&u, N, T),
        &batch,
        &mut whole,
    )
    .unwrap();
    for skip in [1, 3, 5] {
        let part = Batch::new(N - skip, T, 0.01, Output::Final).unwrap();
        let mut out = part.zeroed_output(3).unwrap();
        let (i, c) = (
            InitialStates::new(&x0[3 * skip..], N - skip),
            Controls::new(&u[2 * T * skip..], N - skip, T),
        );
        rollout(Rk4, &[hand], i, c, &part, &mut out).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&out), bits(&whole[3 * skip..]), "offset {skip}");
    }
}

#[test]
fn inductive_motors_under_every_method() {
    use diffdrive::inductive_motor::InductiveMotor;
    let stiff = InductiveMotor::new(DcMotorParams::illustrative_soccer(), 100e-6).unwrap();
    let per_robot: Vec<InductiveMotor> = (0..N)
        .map(|n| {
            InductiveMotor::new(
                DcMotorParams::illustrative_soccer(),
                1e-4 * (1.0 + n as f64),
            )
            .unwrap()
        })
        .collect();
    let (x0, volts) = (states(2, 2.0), inputs(1, -6.0, 6.0));
    let dt = 0.5 * stiff.rk4_stability_limit();
    open("inductive rk4", Rk4, &[stiff], &x0, &volts, dt);
    open("inductive euler", Euler, &[stiff], &x0, &volts, 0.2 * dt);
    open("inductive exact", Exact, &[stiff], &x0, &volts, 1e-3);
    open("inductive per-robot rk4", Rk4, &per_robot, &x0, &volts, dt);
    open(
        "inductive per-robot exact",
        Exact,
        &per_robot,
        &x0,
        &volts,
        1e-3,
    );
}

#[test]
fn battery_pwm_drives_shared_and_per_robot() {
    use diffdrive::battery_load::{BatteryPwmDrive, LoadedBattery, OcvCurve};
    let m = motor();
    let shared = BatteryPwmDrive::from_motors(
        chassis(1.5),
        &m,
        &m,
        2e-6,
        LoadedBattery::illustrative_two_cell(),
    )
    .unwrap();
    let per_robot: Vec<BatteryPwmDrive> = (0..N)
        .map(|n| {
            let curve =
                OcvCurve::new(&[0.0, 0.3, 1.0], &[5.0, 6.5 + 0.01 * n as f64, 8.0]).unwrap();
            let battery =
                LoadedBattery::new(curve, 0.01 + 0.001 * n as f64, 0.05 * n as f64).unwrap();
            BatteryPwmDrive::from_motors(chassis(1.0 + 0.1 * n as f64), &m, &m, 2e-6, battery)
                .unwrap()
        })
        .collect();
    // Charges spread over [0, 1] (some lanes on different segments of their curves).
    let x0: Vec<f64> = (0..N)
        .flat_map(|n| {
            let mut x = [0.0; 6];
            x[..5].copy_from_slice(&states(5, 0.5)[n * 5..][..5]);
            x[5] = n as f64 / (N - 1) as f64;
            x
        })
        .collect();
    let u: Vec<f64> = inputs(2, -140.0, 140.0)
        .into_iter()
        .map(|d| d.clamp(-100.0, 100.0))
        .collect();
    let dt = 0.5 * m.rk4_stability_limit().min(1e-3);
    open(
        "battery pwm rk4",
        Rk4,
        std::slice::from_ref(&shared),
        &x0,
        &u,
        dt,
    );
    open(
        "battery pwm euler",
        Euler,
        std::slice::from_ref(&shared),
        &x0,
        &u,
        dt.min(1e-4),
    );
    open("battery pwm per-robot rk4", Rk4, &per_robot, &x0, &u, dt);
}

/// Every model, method and controller above gives the same bits on every instruction
/// set the CPU has (the AVX-512 and AVX2 block loops have register lane types of
/// their own, the portable one `Lanes<8>`): this binary's tests of this file run
/// again in child processes, at the best level and with `DIFFDRIVE_SIMD=avx2` and
/// `=portable`, each printing the digests of its outputs; the lists must be equal.
/// A level the CPU or the build cannot run is reported by the child (`diffdrive:
/// DIFFDRIVE_SIMD asks for ...`) and skipped. The same at the best level with
/// `DIFFDRIVE_STREAM=always`: trajectories written by streaming stores (only large
/// ones are, by default).
#[test]
#[cfg_attr(miri, ignore = "spawns processes")]
fn every_model_gives_the_same_bits_on_every_instruction_set() {
    if std::env::var_os(PRINT_DIGESTS).is_some() {
        return; // a child: only the other tests print
    }
    let run = |env: Option<(&str, &str)>| -> Option<Vec<String>> {
        let mut cmd = std::process::Command::new(std::env::current_exe().unwrap());
        cmd.args(["--test-threads=1", "--nocapture", "every_model::"])
            .env(PRINT_DIGESTS, "1")
            .env_remove("DIFFDRIVE_SIMD")
            .env_remove("DIFFDRIVE_STREAM");
        if let Some((name, value)) = env {
            cmd.env(name, value);
        }
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{env:?}: the child failed: {stderr}");
        if stderr.contains("diffdrive: DIFFDRIVE_SIMD") {
            eprintln!("{env:?} not available here: {stderr}");
            return None;
        }
        let stdout = String::from_utf8_lossy(&out.stdout);
        Some(
            stdout
                .lines()
                .filter(|l| l.starts_with("digest "))
                .map(str::to_owned)
                .collect(),
        )
    };
    let best = run(None).unwrap();
    assert!(best.len() > 100, "{} digests", best.len());
    let mut compared = 0;
    for env in [
        ("DIFFDRIVE_STREAM", "always"),
        ("DIFFDRIVE_SIMD", "avx2"),
        ("DIFFDRIVE_SIMD", "portable"),
    ] {
        let Some(other) = run(Some(env)) else {
            continue;
        };
        assert_eq!(other.len(), best.len(), "{env:?}");
        for (a, b) in best.iter().zip(&other) {
            assert_eq!(a, b, "the best level and {env:?} differ");
        }
        compared += 1;
    }
    eprintln!("compared the best level with {compared} other runs");
}
