//! Tests of `diffdrive::rollout`: the lane (SIMD) path against the scalar path on
//! the reference workloads W1–W3, against closed forms and hand-written loops, and
//! the API's broadcasting, per-robot models, thread-count invariance and errors.

use std::f64::consts::TAU;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use diffdrive::dynamics::{Chassis, CoupledDrive, WheelDrive};
use diffdrive::hand_point::{CircleReference, HandPoint, HandTracker};
use diffdrive::integrate::rk4_step;
use diffdrive::kinematics::Unicycle;
use diffdrive::motor::FirstOrderMotor;
use diffdrive::rollout::{
    Batch, CANCEL_CHECK_STEPS, Controller, Controls, InitialStates, Output, rollout,
    rollout_closed_loop, rollout_closed_loop_scalar, rollout_scalar,
};
use diffdrive::{Error, Exact, ExactStep, Input, Rk4, State};
use nalgebra::Vector2;

const MODES: [Output; 2] = [Output::Trajectory, Output::Final];

/// W1 inputs (the reference workload, crates/core/doc/benchmarks.md): initial states (N, 3) and controls (N, T, 2).
fn w1(n: usize, t: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x0 = Vec::with_capacity(3 * n);
    let mut u = Vec::with_capacity(2 * n * t);
    for r in 0..n {
        let rf = r as f64;
        x0.extend([0.001 * rf, -0.002 * rf, 0.0005 * rf]);
        for k in 0..t {
            let kf = k as f64;
            u.push(0.5 + 0.1 * (0.01 * kf + 0.001 * rf).sin());
            u.push(0.8 * (0.013 * kf + 0.0005 * rf).cos());
        }
    }
    (x0, u)
}

/// W2 inputs: initial states (N, 5) and voltages (N, T, 2).
fn w2(n: usize, t: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x0 = Vec::with_capacity(5 * n);
    let mut u = Vec::with_capacity(2 * n * t);
    for r in 0..n {
        let rf = r as f64;
        x0.extend([0.001 * rf, 0.0, 0.0, 0.0, 0.0]);
        for k in 0..t {
            let kf = k as f64;
            u.push(6.0 + 2.0 * (0.002 * kf + 0.001 * rf).sin());
            u.push(6.0 + 2.0 * (0.003 * kf + 0.0007 * rf).cos());
        }
    }
    (x0, u)
}

/// The W2 robot: r = 0.03 m, b = 0.06 m, M = 1.5 kg, J = 0.004 kg·m², J_e = 2e-5
/// kg·m², a = 0.3 N·m/V, c = 0.02 N·m·s/rad.
fn w2_model() -> CoupledDrive {
    let chassis = Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap();
    let wheel = WheelDrive::new(2e-5, 0.3, 0.02).unwrap();
    CoupledDrive::new(chassis, wheel, wheel)
}

/// The W3 controller for `n` robots: L = 0.1 m, K = 2 /s, unit circle at 0.5 rad/s.
fn w3_tracker(n: usize) -> HandTracker<CircleReference> {
    let reference = CircleReference::new(Vector2::zeros(), 1.0, 0.5, n).unwrap();
    HandTracker::new(
        HandPoint::new(0.1).unwrap(),
        Vector2::new(2.0, 2.0),
        reference,
    )
    .unwrap()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn open<M, const NX: usize, const NU: usize>(
    fast: bool,
    models: &[M],
    x0: InitialStates<'_>,
    u: Controls<'_>,
    batch: &Batch<'_>,
) -> Vec<f64>
where
    M: diffdrive::Dynamics<NX, NU> + 'static,
{
    let mut out = batch.zeroed_output(NX).unwrap();
    if fast {
        rollout(Rk4, models, x0, u, batch, &mut out).unwrap();
    } else {
        rollout_scalar(Rk4, models, x0, u, batch, &mut out).unwrap();
    }
    out.into_vec()
}

#[test]
fn w1_lanes_match_the_scalar_path_to_1e_12() {
    let (n, t) = (257, 1000);
    let (x0, u) = w1(n, t);
    for mode in MODES {
        let batch = Batch::new(n, t, 0.01, mode).unwrap();
        let args = (InitialStates::new(&x0, n), Controls::new(&u, n, t));
        let fast = open(true, &[Unicycle], args.0, args.1, &batch);
        let slow = open(false, &[Unicycle], args.0, args.1, &batch);
        let d = max_abs_diff(&fast, &slow);
        assert!(d <= 1e-12, "W1 {mode:?}: max |lanes - scalar| = {d:e}");
        // Polynomial vs libm sin/cos round differently: d > 0 shows the kernel ran.
        assert!(d > 0.0, "W1 {mode:?}: lane path not taken");
        eprintln!("W1 {mode:?}: max |lanes - scalar| = {d:e}");
    }
}

#[test]
fn w2_lanes_match_the_scalar_path_to_1e_12() {
    let (n, t) = (131, 1000);
    let (x0, u) = w2(n, t);
    for mode in MODES {
        let batch = Batch::new(n, t, 0.001, mode).unwrap();
        let args = (InitialStates::new(&x0, n), Controls::new(&u, n, t));
        let fast = open(true, &[w2_model()], args.0, args.1, &batch);
        let slow = open(false, &[w2_model()], args.0, args.1, &batch);
        let d = max_abs_diff(&fast, &slow);
        assert!(d <= 1e-12, "W2 {mode:?}: max |lanes - scalar| = {d:e}");
        // Polynomial vs libm sin/cos round differently: d > 0 shows the kernel ran.
        assert!(d > 0.0, "W2 {mode:?}: lane path not taken");
        eprintln!("W2 {mode:?}: max |lanes - scalar| = {d:e}");
    }
}

#[test]
fn w3_lanes_match_the_scalar_closed_loop_to_1e_12() {
    let (n, t) = (67, 1000);
    let tracker = w3_tracker(n);
    let x0 = [0.0; 3];
    for mode in MODES {
        let batch = Batch::new(n, t, 0.01, mode).unwrap();
        let mut fast = batch.zeroed_output(3).unwrap();
        let mut slow = batch.zeroed_output(3).unwrap();
        let init = InitialStates::new(&x0, 1);
        rollout_closed_loop(Rk4, &[Unicycle], &tracker, init, &batch, &mut fast).unwrap();
        rollout_closed_loop_scalar(Rk4, &[Unicycle], &tracker, init, &batch, &mut slow).unwrap();
        let d = max_abs_diff(&fast, &slow);
        assert!(d <= 1e-12, "W3 {mode:?}: max |lanes - scalar| = {d:e}");
        // Polynomial vs libm sin/cos round differently: d > 0 shows the kernel ran.
        assert!(d > 0.0, "W3 {mode:?}: lane path not taken");
        eprintln!("W3 {mode:?}: max |lanes - scalar| = {d:e}");
    }
}

/// The scalar path is exactly `rk4_step` applied in a plain loop, and the closed loop
/// exactly "read state, call controller at t = k·dt, step".
#[test]
fn scalar_paths_equal_hand_written_loops_bit_for_bit() {
    let (n, t) = (5, 300);
    let (x0, u) = w1(n, t);
    let batch = Batch::new(n, t, 0.01, Output::Trajectory).unwrap();
    let out = open(
        false,
        &[Unicycle],
        InitialStates::new(&x0, n),
        Controls::new(&u, n, t),
        &batch,
    );
    let tracker = w3_tracker(n);
    let mut closed = batch.zeroed_output(3).unwrap();
    rollout_closed_loop_scalar(
        Rk4,
        &[Unicycle],
        &tracker,
        InitialStates::new(&x0, n),
        &batch,
        &mut closed,
    )
    .unwrap();
    for r in 0..n {
        let mut xo = State::<3>::from_column_slice(&x0[3 * r..3 * r + 3]);
        let mut xc = xo;
        for k in 0..t {
            let at = (r * t + k) * 2;
            xo = rk4_step(&Unicycle, &xo, &Input::<2>::new(u[at], u[at + 1]), 0.01);
            let uc = tracker.control(r, k as f64 * 0.01, &xc);
            xc = rk4_step(&Unicycle, &xc, &uc, 0.01);
            let row = (r * (t + 1) + k + 1) * 3;
            assert_eq!(
                &out[row..row + 3],
                xo.as_slice(),
                "open loop robot {r} step {k}"
            );
            assert_eq!(
                &closed[row..row + 3],
                xc.as_slice(),
                "closed robot {r} step {k}"
            );
        }
    }
}

/// Constant inputs: the unicycle's exact arc is an independent reference, and RK4's
/// global error at dt = 0.01 over 10 s is far below 1e-8 for these speeds.
#[test]
fn lane_unicycle_follows_the_exact_arc() {
    let (n, t, dt) = (19, 1000, 0.01);
    let mut u = Vec::new();
    for r in 0..n {
        u.extend([0.2 + 0.05 * r as f64, -1.5 + 0.17 * r as f64]);
    }
    let x0 = [0.3, -0.2, 2.5];
    let batch = Batch::new(n, t, dt, Output::Final).unwrap();
    let out = open(
        true,
        &[Unicycle],
        InitialStates::new(&x0, 1),
        Controls::new(&u, n, 1),
        &batch,
    );
    for r in 0..n {
        let input = Input::<2>::new(u[2 * r], u[2 * r + 1]);
        let exact = diffdrive::integrate::integrate_fixed(
            Exact,
            &Unicycle,
            &State::<3>::from_column_slice(&x0),
            &input,
            dt,
            t,
        );
        let one = Unicycle.exact_step(&State::<3>::from_column_slice(&x0), &input, t as f64 * dt);
        for j in 0..3 {
            assert!(
                (out[3 * r + j] - exact[j]).abs() < 1e-8,
                "robot {r} state {j}"
            );
            assert!(
                (exact[j] - one[j]).abs() < 1e-9,
                "arc composition, robot {r}"
            );
        }
    }
}

/// Broadcast inputs give exactly what the explicitly repeated arrays give.
#[test]
fn singleton_dimensions_broadcast_like_repeated_arrays() {
    let (n, t) = (37, 50);
    let x0 = [0.1, 0.2, 0.3, 1.0, -1.0];
    let step = [7.0, 5.0];
    let seq: Vec<f64> = (0..t).flat_map(|k| [6.0 + 0.01 * k as f64, 4.0]).collect();
    let x0_full: Vec<f64> = (0..n).flat_map(|_| x0).collect();
    let all_same: Vec<f64> = (0..n * t).flat_map(|_| step).collect();
    let seq_full: Vec<f64> = (0..n).flat_map(|_| seq.iter().copied()).collect();
    let per_robot: Vec<f64> = (0..n).flat_map(|r| [r as f64, 1.0]).collect();
    let per_robot_full: Vec<f64> = (0..n)
        .flat_map(|r| (0..t).flat_map(move |_| [r as f64, 1.0]))
        .collect();
    let m = [w2_model()];
    for fast in [true, false] {
        for mode in MODES {
            let b = Batch::new(n, t, 0.001, mode).unwrap();
            let full = InitialStates::new(&x0_full, n);
            let one = InitialStates::new(&x0, 1);
            let cases = [
                (Controls::new(&step, 1, 1), Controls::new(&all_same, n, t)),
                (Controls::new(&seq, 1, t), Controls::new(&seq_full, n, t)),
                (
                    Controls::new(&per_robot, n, 1),
                    Controls::new(&per_robot_full, n, t),
                ),
            ];
            for (i, (short, long)) in cases.into_iter().enumerate() {
                let a = open(fast, &m, one, short, &b);
                let c = open(fast, &m, full, long, &b);
                assert_eq!(a, c, "case {i}, fast = {fast}, {mode:?}");
            }
        }
    }
}

/// Monte Carlo over constants: robot n of a batch with per-robot models equals a
/// one-robot rollout of model n.
#[test]
fn per_robot_models_equal_single_robot_rollouts() {
    let (n, t) = (21, 400);
    let models: Vec<CoupledDrive> = (0..n)
        .map(|r| {
            let s = 1.0 + 0.02 * r as f64;
            let chassis = Chassis::new(1.5 * s, 0.004 / s, 0.03, 0.06 * s).unwrap();
            let right = WheelDrive::new(2e-5 * s, 0.3, 0.02 * s).unwrap();
            let left = WheelDrive::new(2e-5, 0.3 / s, 0.02).unwrap();
            CoupledDrive::new(chassis, right, left)
        })
        .collect();
    let (x0, u) = w2(n, t);
    let mut batches = Vec::new();
    for fast in [true, false] {
        let b = Batch::new(n, t, 0.001, Output::Trajectory).unwrap();
        let all = open(
            fast,
            &models,
            InitialStates::new(&x0, n),
            Controls::new(&u, n, t),
            &b,
        );
        let b1 = Batch::new(1, t, 0.001, Output::Trajectory).unwrap();
        let row = (t + 1) * 5;
        for r in 0..n {
            let one = open(
                fast,
                &models[r..r + 1],
                InitialStates::new(&x0[5 * r..5 * r + 5], 1),
                Controls::new(&u[2 * t * r..2 * t * (r + 1)], 1, t),
                &b1,
            );
            assert_eq!(one, all[row * r..row * (r + 1)], "robot {r}, fast = {fast}");
        }
        // The models really differ, so the comparison above is not vacuous.
        assert_ne!(all[row - 1], all[2 * row - 1]);
        batches.push(all);
    }
    // Per-lane parameters in the SIMD kernel agree with the generic path.
    let d = max_abs_diff(&batches[0], &batches[1]);
    assert!(d <= 1e-12, "per-robot models: max |lanes - scalar| = {d:e}");
}

/// A shared model's parameters are gathered once per chunk of robots, per-robot
/// models' once per block: the two give the same bits when every robot's model is
/// the same, exact step (whose constants hold an `exp`) and RK4, on the calling
/// thread and on the pool, with remainder blocks.
#[test]
fn a_shared_model_and_its_copies_per_robot_give_the_same_bits() {
    use diffdrive::motor::{DcMotor, DcMotorParams};
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    let drive = w2_model();
    for (n, t) in [(9, 10), (37, 75), (1024, 10), (3000, 40)] {
        let u_motor: Vec<f64> = (0..n * t).map(|i| (0.37 * i as f64).sin() * 6.0).collect();
        let x_motor: Vec<f64> = (0..n).map(|i| 0.01 * i as f64).collect();
        let (x2, u2) = w2(n, t);
        for serial in [Duration::ZERO, Duration::MAX] {
            for mode in MODES {
                let b = Batch::new(n, t, 0.001, mode)
                    .unwrap()
                    .with_serial_below(serial);
                let run = |models: &[DcMotor]| {
                    let mut out = b.zeroed_output(1).unwrap();
                    let (i, c) = (
                        InitialStates::new(&x_motor, n),
                        Controls::new(&u_motor, n, t),
                    );
                    rollout(Exact, models, i, c, &b, &mut out).unwrap();
                    out.into_vec()
                };
                let shared = run(&[motor]);
                assert!(shared.iter().any(|&v| v != 0.0));
                assert_eq!(shared, run(&vec![motor; n]), "motor {n} x {t} {mode:?}");
                let (i, c) = (InitialStates::new(&x2, n), Controls::new(&u2, n, t));
                assert_eq!(
                    open(true, &[drive], i, c, &b),
                    open(true, &vec![drive; n], i, c, &b),
                    "coupled drive {n} x {t} {mode:?}"
                );
            }
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // Tasks (`task_robots`) of 64, 56 and 40 robots for 1, 2 and 3 threads at 101
    // robots, of 24, 16 and 8 at 21: the chunking differs between the pools.
    for n in [101, 21] {
        results_do_not_depend_on_the_thread_count_for(n);
    }
}

fn results_do_not_depend_on_the_thread_count_for(n: usize) {
    let t = 600;
    let (x1, u1) = w1(n, t);
    let (x2, u2) = w2(n, t);
    let tracker = w3_tracker(n);
    let run = || {
        let mut outs = Vec::new();
        for fast in [true, false] {
            let b = Batch::new(n, t, 0.01, Output::Trajectory).unwrap();
            outs.push(open(
                fast,
                &[Unicycle],
                InitialStates::new(&x1, n),
                Controls::new(&u1, n, t),
                &b,
            ));
            let b2 = Batch::new(n, t, 0.001, Output::Final).unwrap();
            outs.push(open(
                fast,
                &[w2_model()],
                InitialStates::new(&x2, n),
                Controls::new(&u2, n, t),
                &b2,
            ));
            let mut c = b.zeroed_output(3).unwrap();
            let init = InitialStates::new(&[0.0; 3], 1);
            if fast {
                rollout_closed_loop(Rk4, &[Unicycle], &tracker, init, &b, &mut c).unwrap();
            } else {
                rollout_closed_loop_scalar(Rk4, &[Unicycle], &tracker, init, &b, &mut c).unwrap();
            }
            outs.push(c.into_vec());
        }
        outs
    };
    let results: Vec<_> = [1, 2, 3]
        .into_iter()
        .map(|threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(run)
        })
        .collect();
    assert_eq!(results[0], results[1], "1 vs 2 threads");
    assert_eq!(results[0], results[2], "1 vs 3 threads");
}

/// A rollout timed on its first robots and finished on the calling thread
/// (`with_serial_below`) computes the bits of one handed whole to the pool, for
/// batches whose timed robots are one block, several, or part of a group.
#[test]
fn the_calling_thread_and_the_pool_compute_the_same_bits() {
    use diffdrive::motor::{DcMotor, DcMotorParams};
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    for (n, t) in [(9, 10), (64, 10), (300, 7), (1024, 10), (200, 50)] {
        let (x1, u1) = w1(n, t);
        let u_motor: Vec<f64> = (0..n * t).map(|i| (0.37 * i as f64).sin() * 6.0).collect();
        let x_motor: Vec<f64> = (0..n).map(|i| 0.01 * i as f64).collect();
        let tracker = w3_tracker(n);
        let run = |serial: Duration| {
            let mut outs = Vec::new();
            for mode in MODES {
                let b = Batch::new(n, t, 0.01, mode)
                    .unwrap()
                    .with_serial_below(serial);
                outs.push(open(
                    true,
                    &[Unicycle],
                    InitialStates::new(&x1, n),
                    Controls::new(&u1, n, t),
                    &b,
                ));
                outs.push(open(
                    true,
                    &[motor],
                    InitialStates::new(&x_motor, n),
                    Controls::new(&u_motor, n, t),
                    &b,
                ));
                let mut c = b.zeroed_output(3).unwrap();
                let init = InitialStates::new(&[0.0; 3], 1);
                rollout_closed_loop(Rk4, &[Unicycle], &tracker, init, &b, &mut c).unwrap();
                outs.push(c.into_vec());
            }
            outs
        };
        let pool = run(Duration::ZERO);
        assert_eq!(pool, run(Duration::MAX), "{n} x {t}: calling thread");
        assert_eq!(pool, run(Duration::from_micros(50)), "{n} x {t}: default");
    }
}

#[test]
fn zero_steps_give_the_initial_states() {
    let x0 = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    for mode in MODES {
        let b = Batch::new(2, 0, 0.01, mode).unwrap();
        for fast in [true, false] {
            let out = open(
                fast,
                &[Unicycle],
                InitialStates::new(&x0, 2),
                Controls::new(&[], 2, 0),
                &b,
            );
            assert_eq!(out, x0);
            let out = open(
                fast,
                &[Unicycle],
                InitialStates::new(&x0, 2),
                Controls::new(&[1.0, 1.0], 1, 1),
                &b,
            );
            assert_eq!(out, x0);
        }
    }
}

fn shape_error_of(r: diffdrive::Result<()>) -> (&'static str, String, String) {
    match r {
        Err(Error::Shape {
            name,
            expected,
            got,
        }) => (name, expected, got),
        other => panic!("expected a shape error, got {other:?}"),
    }
}

#[test]
fn bad_shapes_and_sizes_are_typed_errors_naming_the_buffer() {
    let (n, t) = (4, 3);
    let b = Batch::new(n, t, 0.01, Output::Trajectory).unwrap();
    let x0 = [0.0; 12];
    let u = [0.0; 24];
    let mut out = vec![0.0; 48];
    let go = |models: &[Unicycle], x: InitialStates<'_>, c: Controls<'_>, o: &mut [f64]| {
        rollout(Rk4, models, x, c, &b, o)
    };
    let ok = |x, c| (InitialStates::new(x, n), Controls::new(c, n, t));
    let (i, c) = ok(&x0, &u);
    assert!(go(&[Unicycle], i, c, &mut out).is_ok());

    let e = shape_error_of(go(&[Unicycle], i, c, &mut out[..47]));
    assert_eq!(
        e,
        ("output", "(4, 4, 3) = 48 values".into(), "47 values".into())
    );
    let e = shape_error_of(go(
        &[Unicycle],
        InitialStates::new(&x0[..11], n),
        c,
        &mut out,
    ));
    assert_eq!(
        e,
        (
            "initial_states",
            "(4, 3) = 12 values".into(),
            "11 values".into()
        )
    );
    let e = shape_error_of(go(
        &[Unicycle],
        InitialStates::new(&x0[..6], 2),
        c,
        &mut out,
    ));
    assert_eq!(
        e,
        ("initial_states", "(4, 3) or (1, 3)".into(), "(2, 3)".into())
    );
    let e = shape_error_of(go(&[Unicycle], i, Controls::new(&u[..12], 2, t), &mut out));
    assert_eq!(
        e,
        ("controls", "(4 or 1, 3 or 1, 2)".into(), "(2, 3, 2)".into())
    );
    let e = shape_error_of(go(&[Unicycle], i, Controls::new(&u[..23], n, t), &mut out));
    assert_eq!(
        e,
        (
            "controls",
            "(4, 3, 2) = 24 values".into(),
            "23 values".into()
        )
    );
    let e = shape_error_of(go(&[Unicycle; 3], i, c, &mut out));
    assert_eq!(e, ("models", "(4,) or (1,)".into(), "(3,)".into()));
    // Absurd sizes are refused before anything is allocated or written.
    let huge = Batch::new(usize::MAX / 2, 10, 0.01, Output::Trajectory).unwrap();
    assert!(matches!(
        huge.output_len(3),
        Err(Error::TooLarge { name: "output", .. })
    ));
    assert!(matches!(huge.zeroed_output(3), Err(Error::TooLarge { .. })));
    let r = rollout(
        Rk4,
        &[Unicycle],
        InitialStates::new(&x0[..3], 1),
        Controls::new(&u[..2], 1, 1),
        &huge,
        &mut out,
    );
    assert!(matches!(r, Err(Error::TooLarge { .. })));

    assert!(matches!(
        Batch::new(0, 1, 0.01, Output::Final),
        Err(Error::Invalid { name: "robots", .. })
    ));
    // A step past RK4's stability bound 2.785/k2 for any one of the models is refused.
    let motors = [
        FirstOrderMotor::new(10.0, 100.0).unwrap(),
        FirstOrderMotor::new(10.0, 300.0).unwrap(),
    ];
    let b = Batch::new(2, 5, 0.01, Output::Final).unwrap();
    let mut o = b.zeroed_output(1).unwrap();
    let go = |b: &Batch<'_>, o: &mut [f64]| {
        rollout(
            Rk4,
            &motors,
            InitialStates::new(&[0.0], 1),
            Controls::new(&[1.0], 1, 1),
            b,
            o,
        )
    };
    match go(&b, &mut o) {
        Err(Error::StepTooLarge { dt, limit, .. }) => {
            assert_eq!(dt, 0.01);
            assert!((limit - 2.785_293_563_405_282 / 300.0).abs() < 1e-15);
        }
        other => panic!("expected StepTooLarge, got {other:?}"),
    }
    let b = Batch::new(2, 5, 0.009, Output::Final).unwrap();
    assert!(go(&b, &mut o).is_ok());
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        assert!(Batch::new(1, 1, dt, Output::Final).is_err(), "dt = {dt}");
    }
}

#[test]
fn a_raised_cancel_flag_interrupts_every_path() {
    let (n, t) = (70, 2 * CANCEL_CHECK_STEPS + 1);
    let (x0, u) = w1(n, t);
    let flag = AtomicBool::new(true);
    let b = Batch::new(n, t, 0.01, Output::Final)
        .unwrap()
        .with_cancel(&flag);
    let mut out = b.zeroed_output(3).unwrap();
    let (i, c) = (InitialStates::new(&x0, n), Controls::new(&u, n, t));
    assert_eq!(
        rollout(Rk4, &[Unicycle], i, c, &b, &mut out),
        Err(Error::Interrupted)
    );
    assert_eq!(
        rollout_scalar(Rk4, &[Unicycle], i, c, &b, &mut out),
        Err(Error::Interrupted)
    );
    let tr = w3_tracker(n);
    let i1 = InitialStates::new(&[0.0; 3], 1);
    assert_eq!(
        rollout_closed_loop(Rk4, &[Unicycle], &tr, i1, &b, &mut out),
        Err(Error::Interrupted)
    );
    let (x2, u2) = w2(n, t);
    let mut out5 = b.zeroed_output(5).unwrap();
    let r = rollout(
        Rk4,
        &[w2_model()],
        InitialStates::new(&x2, n),
        Controls::new(&u2, n, t),
        &b,
        &mut out5,
    );
    assert_eq!(r, Err(Error::Interrupted));
    // A lowered flag lets the same call finish.
    let down = AtomicBool::new(false);
    let b = b.with_cancel(&down);
    assert!(rollout(Rk4, &[Unicycle], i, c, &b, &mut out).is_ok());
}

#[test]
fn finite_check_reports_the_first_non_finite_robot_and_step() {
    let (n, t) = (45, 100);
    let (x0, mut u) = w1(n, t);
    // Robot 13 gets an infinite speed at step 40, robots 14 (same SIMD block) and 30 a
    // NaN at step 10: the lowest robot index is reported, at the step whose end is
    // first non-finite.
    u[(13 * t + 40) * 2] = f64::INFINITY;
    u[(14 * t + 10) * 2] = f64::NAN;
    u[(30 * t + 10) * 2] = f64::NAN;
    let (x2, mut u2) = w2(n, t);
    u2[(13 * t + 40) * 2] = f64::INFINITY;
    u2[(14 * t + 10) * 2] = f64::NAN;
    u2[(30 * t + 10) * 2] = f64::NAN;
    let expected = Some((13, 40));
    for mode in MODES {
        let b = Batch::new(n, t, 0.01, mode)
            .unwrap()
            .with_finite_check(true);
        let mut out = b.zeroed_output(3).unwrap();
        let (i, c) = (InitialStates::new(&x0, n), Controls::new(&u, n, t));
        assert_eq!(
            diverged(rollout(Rk4, &[Unicycle], i, c, &b, &mut out)),
            expected,
            "lanes W1"
        );
        assert_eq!(
            diverged(rollout_scalar(Rk4, &[Unicycle], i, c, &b, &mut out)),
            expected
        );
        let mut out = b.zeroed_output(5).unwrap();
        let (i, c) = (InitialStates::new(&x2, n), Controls::new(&u2, n, t));
        assert_eq!(
            diverged(rollout(Rk4, &[w2_model()], i, c, &b, &mut out)),
            expected,
            "lanes W2"
        );
        assert_eq!(
            diverged(rollout_scalar(Rk4, &[w2_model()], i, c, &b, &mut out)),
            expected
        );
        // Without the check the NaN simply propagates.
        let b = b.with_finite_check(false);
        assert!(rollout(Rk4, &[w2_model()], i, c, &b, &mut out).is_ok());
        assert!(out.iter().any(|v| v.is_nan()));
    }
    // Closed loop: a non-finite initial heading fails at step 0.
    let mut x = vec![0.0; 3 * n];
    x[3 * 7 + 2] = f64::NAN;
    let b = Batch::new(n, t, 0.01, Output::Final)
        .unwrap()
        .with_finite_check(true);
    let mut out = b.zeroed_output(3).unwrap();
    let tr = w3_tracker(n);
    let r = rollout_closed_loop(
        Rk4,
        &[Unicycle],
        &tr,
        InitialStates::new(&x, n),
        &b,
        &mut out,
    );
    assert_eq!(diverged(r), Some((7, 0)));
}

/// `(robot, step)` of a divergence error, `None` for success; panics on other errors.
fn diverged(r: diffdrive::Result<()>) -> Option<(usize, usize)> {
    match r {
        Ok(()) => None,
        Err(Error::NonFiniteState {
            robot, step, cause, ..
        }) => {
            assert!(cause.contains("likely causes"), "{cause}");
            Some((robot, step))
        }
        Err(e) => panic!("unexpected error {e}"),
    }
}

/// The phases of W3 are `2π n / N`: after 20 s (forty time constants of K = 2) every
/// hand point sits on its own reference point, up to the zero-order-hold lag
/// `dt |z̈_d| / (2K) = 0.01 · 0.25 / 4 ≈ 6e-4` m of a reference moving at 0.5 rad/s.
#[test]
fn w3_hand_points_converge_onto_their_references() {
    let (n, t, dt) = (33, 2000, 0.01);
    let tracker = w3_tracker(n);
    let b = Batch::new(n, t, dt, Output::Final).unwrap();
    let mut out = b.zeroed_output(3).unwrap();
    rollout_closed_loop(
        Rk4,
        &[Unicycle],
        &tracker,
        InitialStates::new(&[0.0; 3], 1),
        &b,
        &mut out,
    )
    .unwrap();
    for r in 0..n {
        let phase = 0.5 * t as f64 * dt + TAU * r as f64 / n as f64;
        let (x, y, psi) = (out[3 * r], out[3 * r + 1], out[3 * r + 2]);
        let hand = (x + 0.1 * psi.cos(), y + 0.1 * psi.sin());
        let err = ((hand.0 - phase.cos()).powi(2) + (hand.1 - phase.sin()).powi(2)).sqrt();
        assert!(err < 1e-3, "robot {r}: hand error {err:e}");
    }
}

/// Heading increments per stage from 5e-4 rad to 1 rad and beyond exercise every tier
/// of the kernels' small-angle sin/cos (series, polynomial kernel, full reduction);
/// all agree with the generic path.
#[test]
fn large_turn_rates_take_the_wider_sin_cos_paths_and_still_agree() {
    // Far beyond these (say 1e7 rad/s) the heading reaches 1e7 rad, whose own rounding
    // (2e-9 rad) limits any two correct methods to about 1e-11 m apart.
    let rates = [0.1, 5.0, 50.0, 200.0, -700.0, 5000.0, 0.0];
    let (n, t) = (rates.len(), 200);
    let u: Vec<f64> = rates.iter().flat_map(|&w| [1.0, w]).collect();
    let x0: Vec<f64> = (0..n).flat_map(|r| [0.0, 0.0, 0.3 * r as f64]).collect();
    for mode in MODES {
        let b = Batch::new(n, t, 0.01, mode).unwrap();
        let (i, c) = (InitialStates::new(&x0, n), Controls::new(&u, n, 1));
        let fast = open(true, &[Unicycle], i, c, &b);
        let slow = open(false, &[Unicycle], i, c, &b);
        for (k, (f, s)) in fast.iter().zip(&slow).enumerate() {
            // Headings reach 1e4 rad, whose own rounding is ~2e-12: compare relative.
            assert!(
                (f - s).abs() <= 1e-12 * s.abs().max(1.0),
                "W1 {mode:?} value {k}: {f} vs {s}"
            );
        }
    }
    // Coupled drive with a coarse step: wheel-speed differences of hundreds of rad/s
    // turn the heading by more than π/4 within a stage.
    let volts: Vec<f64> = [(12.0, -12.0), (24.0, -24.0), (6.0, 5.0), (-30.0, 30.0)]
        .iter()
        .flat_map(|&(r, l)| [r, l])
        .collect();
    let n = volts.len() / 2;
    let x0: Vec<f64> = (0..n)
        .flat_map(|r| [0.0, 0.0, r as f64, 300.0 * r as f64, 0.0])
        .collect();
    for mode in MODES {
        let b = Batch::new(n, 100, 0.02, mode).unwrap();
        let (i, c) = (InitialStates::new(&x0, n), Controls::new(&volts, n, 1));
        let fast = open(true, &[w2_model()], i, c, &b);
        let slow = open(false, &[w2_model()], i, c, &b);
        for (k, (f, s)) in fast.iter().zip(&slow).enumerate() {
            assert!(
                (f - s).abs() <= 1e-12 * s.abs().max(1.0),
                "W2 {mode:?} value {k}: {f} vs {s}"
            );
        }
    }
}

/// Duty cycles beyond ±100 % cannot be driven (notes §3): a PWM-driven model's
/// open-loop rollout refuses them up front, naming the control row, rather than
/// clamping them silently; ±100 exactly is fine.
#[test]
fn pwm_duty_controls_beyond_full_scale_are_reported_not_clamped() {
    use diffdrive::dynamics::PwmCoupledDrive;
    use diffdrive::motor::{DcMotor, DcMotorParams};
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    let chassis = Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap();
    let model = PwmCoupledDrive::from_motors(chassis, &motor, &motor, 2e-5, 6.0).unwrap();
    let (n, t) = (3, 4);
    let batch = Batch::new(n, t, 1e-3, Output::Final).unwrap();
    let x0 = [0.0; 5];
    let mut controls = vec![50.0; n * t * 2];
    let mut out = vec![0.0; n * 5];
    controls[0] = 100.0;
    controls[1] = -100.0;
    let ok = rollout(
        Rk4,
        &[model],
        InitialStates::new(&x0, 1),
        Controls::new(&controls, n, t),
        &batch,
        &mut out,
    );
    assert!(ok.is_ok(), "{ok:?}");
    // Robot 2, step 1, left wheel at 120 %.
    controls[(2 * t + 1) * 2 + 1] = 120.0;
    let err = rollout(
        Rk4,
        &[model],
        InitialStates::new(&x0, 1),
        Controls::new(&controls, n, t),
        &batch,
        &mut out,
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(
            err,
            Error::Invalid {
                name: "controls",
                value,
                ..
            } if value == 120.0
        ),
        "{err:?}"
    );
    assert!(
        text.contains("[2, 1]") && text.contains("left_duty"),
        "{text}"
    );
}

/// Sizes near `usize::MAX` are refused with the byte count, not an overflow panic
/// (a fuzzer finding: the error's byte count itself overflowed `u128`).
#[test]
fn huge_batches_are_refused_without_overflow() {
    let batch = Batch::new(usize::MAX, usize::MAX, 0.01, Output::Trajectory).unwrap();
    match batch.output_len(5) {
        Err(Error::TooLarge { bytes, .. }) => assert_eq!(bytes, u128::MAX),
        other => panic!("{other:?}"),
    }
}

/// An output larger than the memory the OS reports available is refused before any
/// allocation, with both sizes in the error.
#[test]
fn output_beyond_available_memory_is_refused_up_front() {
    use diffdrive::rollout::{available_memory_bytes, check_output_fits};
    let Some(available) = available_memory_bytes() else {
        return; // not Linux: nothing to compare against
    };
    assert!(available > 0);
    let values = usize::try_from(available / 8 + 1024).unwrap();
    match check_output_fits(values) {
        Err(Error::TooLarge { bytes, limit, .. }) => {
            assert_eq!(bytes, values as u128 * 8);
            assert!(limit <= u128::from(available) * 2);
        }
        other => panic!("{other:?}"),
    }
    assert!(check_output_fits(1024).is_ok());
    let (n, t) = (values / 3 / 4 + 1, 3);
    let batch = Batch::new(n, t, 0.01, Output::Trajectory).unwrap();
    assert!(matches!(
        batch.zeroed_output(3),
        Err(Error::TooLarge { name: "output", .. })
    ));
}

/// A refused control is reported for the lowest robot that has one, at its first
/// refused step, whatever other robots' blocks refuse earlier in time: the engine
/// steps blocks of lanes side by side, and a later block's refusal at step 1 must
/// not hide an earlier block's at step 90.
#[test]
fn a_refused_control_names_the_lowest_robot_whatever_the_steps_of_others() {
    use diffdrive::motor::{DcMotor, DcMotorParams};
    use diffdrive::pwm::PwmMotor;
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    let model = PwmMotor::new(motor, 12.0).unwrap();
    let (n, t) = (64, 100);
    let x0 = vec![0.0; n];
    // On the pool, and on the calling thread after the timed first robots.
    for (output, serial) in [Output::Final, Output::Trajectory]
        .into_iter()
        .flat_map(|o| [(o, Duration::ZERO), (o, Duration::MAX)])
    {
        let batch = Batch::new(n, t, 1e-3, output)
            .unwrap()
            .with_serial_below(serial);
        let mut out = vec![0.0; batch.output_len(1).unwrap()];
        let run = |refusals: &[(usize, usize)], out: &mut [f64]| {
            let mut controls = vec![50.0; n * t];
            for &(robot, step) in refusals {
                controls[robot * t + step] = 150.0;
            }
            rollout(
                Exact,
                &[model],
                InitialStates::new(&x0, n),
                Controls::new(&controls, n, t),
                &batch,
                out,
            )
            .unwrap_err()
            .to_string()
        };
        // Blocks 0, 1, 2 and 5 of 8 lanes, in a chunk of 32 robots and the next.
        let text = run(&[(3, 90), (12, 1), (20, 0), (41, 0)], &mut out);
        assert!(text.contains("[3, 90]"), "{output:?}: {text}");
        let text = run(&[(12, 60), (20, 2), (27, 0)], &mut out);
        assert!(text.contains("[12, 60]"), "{output:?}: {text}");
        let text = run(&[(23, 7), (41, 0)], &mut out);
        assert!(text.contains("[23, 7]"), "{output:?}: {text}");
    }
}

/// A divergence is reported for the lowest diverging robot at its first bad step,
/// whatever other robots' blocks, stepped side by side with it, do earlier: a
/// one-state and a two-state model (the engine groups four and two blocks).
#[test]
fn a_divergence_names_the_lowest_robot_whatever_the_blocks_beside_it_do() {
    use diffdrive::motor::{DcMotor, DcMotorParams};
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    let (n, t) = (64, 100);
    let run = |spikes: &[(usize, usize)], nu: usize, go: &dyn Fn(&[f64], &mut [f64]) -> Error| {
        let mut controls = vec![1.0; n * t * nu];
        for &(robot, step) in spikes {
            controls[(robot * t + step) * nu] = 1e300;
        }
        let mut out = vec![0.0; n * 2 * (t + 1)];
        match go(&controls, &mut out) {
            Error::NonFiniteState { robot, step, .. } => (robot, step),
            e => panic!("{e:?}"),
        }
    };
    let motor_run = |controls: &[f64], out: &mut [f64]| {
        let batch = Batch::new(n, t, 1e-3, Output::Final).unwrap();
        rollout(
            Exact,
            &[motor],
            InitialStates::new(&vec![0.0; n], n),
            Controls::new(controls, n, t),
            &batch,
            &mut out[..n],
        )
        .unwrap_err()
    };
    let alone = run(&[(3, 90)], 1, &motor_run);
    assert_eq!(alone.0, 3);
    assert_eq!(
        run(&[(3, 90), (12, 1), (20, 0), (41, 0)], 1, &motor_run),
        alone
    );
    let pair = diffdrive::master_slave::MasterSlaveDrive::new(
        diffdrive::master_slave::MasterSlave::new(
            0.5,
            diffdrive::kinematics::WheelGeometry::new(0.03, 0.06).unwrap(),
        )
        .unwrap(),
        20.0,
        5.0,
    )
    .unwrap();
    let pair_run = |controls: &[f64], out: &mut [f64]| {
        let batch = Batch::new(n, t, 1e-3, Output::Trajectory).unwrap();
        rollout(
            Exact,
            &[pair],
            InitialStates::new(&vec![0.0; 2 * n], n),
            Controls::new(controls, n, t),
            &batch,
            out,
        )
        .unwrap_err()
    };
    // Blocks 0 and 1 share a group of two, 2 and 3 the next.
    let alone = run(&[(5, 70)], 1, &pair_run);
    assert_eq!(alone.0, 5);
    assert_eq!(run(&[(5, 70), (11, 3), (16, 0)], 1, &pair_run), alone);
}

/// A closed-loop law with the model's heading reads it resynced from the state at
/// every 32nd step, not the value carried by small rotations up to it (a review
/// once moved the resync after the law, which took a figure-eight tracker's
/// trajectories from 5.7e-13 to 1.2e-12 of NumPy's). The law turns at 0.7 rad/s, and at 1000 rad/s for one
/// step if the heading it is given at a resync step differs from `SinCos::of` the
/// state's, which would move the final heading by about 10 rad.
#[test]
fn a_closed_loop_law_reads_the_resynced_heading() {
    use diffdrive::lanes::{Real, SinCos};
    use diffdrive::{Euler, FixedStep};
    struct Turn {
        dt: f64,
    }
    impl Controller<3, 2> for Turn {
        type Params<'a, R: Real> = ();
        const HEADING: Option<usize> = Some(2);
        fn params<R: Real>(&self, _: &[usize]) {}
        fn eval<R: Real>(&self, _: &(), t: f64, x: &[R; 3], heading: &SinCos<R>) -> [R; 2] {
            let k = (t / self.dt).round() as usize;
            let mut turn = R::splat(0.7);
            if k.is_multiple_of(32) {
                let exact = SinCos::of(x[2]);
                let off = (heading.sin - exact.sin).abs() + (heading.cos - exact.cos).abs();
                turn = R::select(off.gt(R::splat(0.0)), R::splat(1e3), turn);
            }
            [R::splat(0.3), turn]
        }
    }
    fn check<S: FixedStep<Unicycle, 3, 2> + Default>(method: S) {
        let (n, t, dt) = (64, 640, 0.01);
        let law = Turn { dt };
        let x0: Vec<f64> = (0..n)
            .flat_map(|r| [0.0, 0.0, 0.37 * r as f64 - 9.0])
            .collect();
        let batch = Batch::new(n, t, dt, Output::Final).unwrap();
        for lanes in [true, false] {
            let mut out = vec![0.0; n * 3];
            let init = InitialStates::new(&x0, n);
            if lanes {
                rollout_closed_loop(method, &[Unicycle], &law, init, &batch, &mut out).unwrap();
            } else {
                rollout_closed_loop_scalar(method, &[Unicycle], &law, init, &batch, &mut out)
                    .unwrap();
            }
            for r in 0..n {
                let expected = x0[3 * r + 2] + 0.7 * t as f64 * dt;
                let got = out[3 * r + 2];
                assert!(
                    (got - expected).abs() < 1e-9,
                    "lanes {lanes}, robot {r}: heading {got}, expected {expected}"
                );
            }
        }
    }
    check(Rk4);
    check(Euler);
}

/// Trajectories large enough to be written by streaming stores (1 MiB and more;
/// on AVX-512, whole lines from registers, with the controls prefetched between
/// the stores from 8 MiB of them): the scalar path's results, and each robot the
/// bits of a batch too small to stream, for one- and two-state models (stepped
/// four and two blocks side by side), shared and per-robot parameters, a batch
/// that is not whole groups of blocks and a horizon that is not whole tiles, with
/// controls below and above 8 MiB; and the scalar path's errors: a divergence and
/// a refused control past a lower robot's in time, and an interruption.
#[test]
fn streamed_trajectories_give_the_scalar_paths_bits_and_errors() {
    use diffdrive::master_slave::{MasterSlave, MasterSlaveDrive};
    use diffdrive::motor::{DcMotor, DcMotorParams};
    use diffdrive::pwm::PwmMotor;
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    let motors: Vec<DcMotor> = (0..300)
        .map(|r| {
            let mut p = DcMotorParams::illustrative_soccer();
            p.resistance *= 1.0 + 0.001 * r as f64;
            DcMotor::new(p).unwrap()
        })
        .collect();
    let ms = MasterSlaveDrive::new(
        MasterSlave::new(
            0.4,
            diffdrive::kinematics::WheelGeometry::new(0.03, 0.06).unwrap(),
        )
        .unwrap(),
        430.0,
        30.0,
    )
    .unwrap();
    let volts = |n: usize, t: usize| -> Vec<f64> {
        (0..n * t)
            .map(|i| 6.0 * (0.01 * (i % t) as f64 + 0.001 * (i / t) as f64).sin())
            .collect()
    };
    /// The scalar path's result to 1e-12 (or its error), and each robot's row the
    /// bits of its row in a batch of 8 robots too small to stream (the general
    /// loop; a lane's bits do not depend on its neighbours).
    fn same<M: diffdrive::Dynamics<NX, 1>, const NX: usize>(
        models: &[M],
        (n, t): (usize, usize),
        u: &[f64],
    ) -> Result<(), Error>
    where
        Exact: diffdrive::FixedStep<M, NX, 1>,
    {
        let b = Batch::new(n, t, 1e-3, Output::Trajectory).unwrap();
        let x0: Vec<f64> = (0..n * NX).map(|i| 0.1 + 1e-3 * i as f64).collect();
        let (i, c) = (InitialStates::new(&x0, n), Controls::new(u, n, t));
        let mut lanes = b.zeroed_output(NX).unwrap();
        let mut scalar = b.zeroed_output(NX).unwrap();
        let r = rollout(Exact, models, i, c, &b, &mut lanes);
        assert_eq!(r, rollout_scalar(Exact, models, i, c, &b, &mut scalar));
        r?;
        for (a, s) in lanes.iter().zip(scalar.iter()) {
            assert!((a - s).abs() <= 1e-12 * s.abs().max(1.0), "{a} against {s}");
        }
        let row = (t + 1) * NX;
        for w in [0, 40, 288, n - 8] {
            let b8 = Batch::new(8, t, 1e-3, Output::Trajectory).unwrap();
            let m8 = if models.len() == 1 {
                models
            } else {
                &models[w..w + 8]
            };
            let mut out8 = b8.zeroed_output(NX).unwrap();
            rollout(
                Exact,
                m8,
                InitialStates::new(&x0[w * NX..(w + 8) * NX], 8),
                Controls::new(&u[w * t..(w + 8) * t], 8, t),
                &b8,
                &mut out8,
            )
            .unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert!(
                bits(&out8) == bits(&lanes[w * row..(w + 8) * row]),
                "{n} × {t}, nx = {NX}, robots {w}.."
            );
        }
        Ok(())
    }
    // 300 robots (9 groups of 32 and 12 more; 18 of 16 and 12), 500 steps (15
    // tiles of 32 and 20): 1.2 MB of states per state component, streamed.
    let (n, t) = (300, 500);
    let u = volts(n, t);
    same::<_, 1>(&[motor], (n, t), &u).unwrap();
    same::<_, 1>(&motors, (n, t), &u).unwrap();
    same::<_, 2>(&[ms], (n, t), &u).unwrap();
    // Prefetched controls (8.8 MB).
    let (n2, t2) = (1100, 1000);
    same::<_, 1>(&[motor], (n2, t2), &volts(n2, t2)).unwrap();
    // A divergence at a step after another one's, of a robot later in the batch:
    // the lowest robot's first bad step, as on the scalar path.
    let mut spiked = u.clone();
    spiked[45 * t + 300] = 1e300;
    spiked[200 * t + 10] = 1e300;
    for nx2 in [false, true] {
        let r = if nx2 {
            same::<_, 2>(&[ms], (n, t), &spiked)
        } else {
            same::<_, 1>(&[motor], (n, t), &spiked)
        };
        match r {
            Err(Error::NonFiniteState { robot, step, .. }) => {
                assert_eq!((robot, step), (45, 300), "two states: {nx2}");
            }
            other => panic!("{other:?}"),
        }
    }
    // A refused duty cycle, likewise.
    let pwm = PwmMotor::new(motor, 12.0).unwrap();
    let mut duty: Vec<f64> = u.iter().map(|v| 10.0 * v).collect();
    duty[70 * t + 400] = 150.0;
    duty[290 * t + 3] = -150.0;
    match same::<_, 1>(&[pwm], (n, t), &duty) {
        Err(e @ Error::Invalid { .. }) => {
            let text = e.to_string();
            assert!(text.contains("[70, 400]"), "{text}");
        }
        other => panic!("{other:?}"),
    }
    // A raised cancel flag.
    let flag = AtomicBool::new(true);
    let b = Batch::new(n, t, 1e-3, Output::Trajectory)
        .unwrap()
        .with_cancel(&flag);
    let mut out = b.zeroed_output(1).unwrap();
    let r = rollout(
        Exact,
        &[motor],
        InitialStates::new(&[0.0], 1),
        Controls::new(&u, n, t),
        &b,
        &mut out,
    );
    assert_eq!(r, Err(Error::Interrupted));
}

/// `on_this_thread` keeps a rollout large enough for the pool (10⁶ robot-steps,
/// which goes to the pool untimed) on the calling thread: every block of it is set
/// up there, also when the call is made from inside a pool of 4 (where the pool's
/// other workers would take chunks). The bits are the pool's. (No control run
/// asserts that a pooled call leaves the calling thread: with the caller working
/// through the chunks from the start, whether a woken worker takes some is timing.)
#[test]
fn on_this_thread_keeps_a_large_rollout_on_the_calling_thread() {
    use diffdrive::lanes::{Gather, Real, SinCos};
    use diffdrive::rollout::on_this_thread;
    use std::collections::HashSet;
    use std::sync::Mutex;
    use std::thread::ThreadId;

    /// The threads that set up blocks of `Probe` (`Probe::params` there).
    static SEEN: Mutex<Option<HashSet<ThreadId>>> = Mutex::new(None);
    /// ẋ = u − x, whose parameters note where they are gathered.
    struct Probe;
    impl diffdrive::Dynamics<1, 1> for Probe {
        type Params<'a, R: Real> = ();
        fn params<'a, R: Real>(_: &Gather<'a, Self>) {
            let mut seen = SEEN
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            seen.get_or_insert_with(HashSet::new)
                .insert(std::thread::current().id());
        }
        fn eval<R: Real>(_: &(), x: &[R; 1], u: &[R; 1], _: &SinCos<R>) -> [R; 1] {
            [u[0] - x[0]]
        }
    }
    let seen = || {
        SEEN.lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take()
            .unwrap_or_default()
    };

    let (n, t) = (8192, 128);
    let x0: Vec<f64> = (0..n).map(|i| 0.001 * i as f64).collect();
    let u: Vec<f64> = (0..n * t).map(|i| (0.01 * i as f64).sin()).collect();
    let batch = Batch::new(n, t, 0.01, Output::Final).expect("batch");
    let run = |out: &mut [f64]| {
        rollout(
            Rk4,
            &[Probe],
            InitialStates::new(&x0, n),
            Controls::new(&u, n, t),
            &batch,
            out,
        )
        .expect("rollout");
    };
    let mut pooled = batch.zeroed_output(1).expect("output");
    run(&mut pooled);
    seen();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .expect("pool");
    for inside_a_pool in [false, true] {
        let mut here = batch.zeroed_output(1).expect("output");
        let caller = if inside_a_pool {
            pool.install(|| {
                on_this_thread(|| {
                    run(&mut here);
                    std::thread::current().id()
                })
            })
        } else {
            on_this_thread(|| run(&mut here));
            std::thread::current().id()
        };
        assert_eq!(
            seen(),
            HashSet::from([caller]),
            "inside a pool: {inside_a_pool}"
        );
        assert_eq!(
            pooled.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            here.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}

/// Rollouts started from several threads at once, each large enough for the pool
/// (2¹⁷ robot-steps): one at a time runs on the global pool's shared team, the
/// others meanwhile on their own threads. Every result is the scalar path's (to
/// 1e-12), and a divergence planted in one batch names its robot and step
/// whichever way that batch ran.
#[test]
fn concurrent_rollouts_agree_and_report_their_own_errors() {
    let (n, t, dt) = (4096, 32, 0.01);
    let (x0, u) = w1(n, t);
    let batch = Batch::new(n, t, dt, Output::Final).unwrap();
    let mut reference = batch.zeroed_output(3).unwrap();
    rollout_scalar(
        Rk4,
        &[Unicycle],
        InitialStates::new(&x0, n),
        Controls::new(&u, n, t),
        &batch,
        &mut reference,
    )
    .unwrap();
    // Robot 3001's speed is infinite from step 17 on.
    let mut bad = u.clone();
    for k in 17..t {
        bad[(3001 * t + k) * 2] = f64::INFINITY;
    }
    std::thread::scope(|scope| {
        for worker in 0..4 {
            let (x0, u, bad, reference, batch) = (&x0, &u, &bad, &reference, &batch);
            scope.spawn(move || {
                for round in 0..20 {
                    let mut out = batch.zeroed_output(3).unwrap();
                    let controls = if (worker + round) % 3 == 0 { bad } else { u };
                    let r = rollout(
                        Rk4,
                        &[Unicycle],
                        InitialStates::new(x0, n),
                        Controls::new(controls, n, t),
                        batch,
                        &mut out,
                    );
                    if std::ptr::eq(controls, bad) {
                        assert_eq!(
                            diverged(r),
                            Some((3001, 17)),
                            "worker {worker}, round {round}"
                        );
                    } else {
                        r.unwrap();
                        for (i, (a, b)) in out.iter().zip(reference.iter()).enumerate() {
                            assert!(
                                (a - b).abs() <= 1e-12,
                                "worker {worker}, round {round}, value {i}"
                            );
                        }
                    }
                }
            });
        }
    });
}
