//! Small rollouts for Miri (`make miri`, Tree Borrows): the lane (SIMD block) path
//! and the scalar path of the one engine, at sizes that exercise a full block of lanes
//! plus a padded remainder block and a full tile of steps plus a partial one. They
//! also run in `cargo test`, where they check lanes against scalar.
//!
//! Under Miri the run-time instruction-set detection finds only the baseline, so the
//! lane code runs without `target_feature` (the same source the AVX2/AVX-512 entry
//! points compile); the interpreter checks its pointer casts, slice splits and the
//! output buffer's accesses.

use diffdrive::dynamics::{Chassis, CoupledDrive, WheelDrive};
use diffdrive::hand_point::{CircleReference, HandPoint, HandTracker};
use diffdrive::kinematics::Unicycle;
use diffdrive::rollout::{
    Batch, Controls, InitialStates, Output, rollout, rollout_closed_loop,
    rollout_closed_loop_scalar, rollout_scalar,
};
use diffdrive::{Euler, Rk4};
use nalgebra::Vector2;

/// 8 lanes + 1 (a padded remainder block); 32 steps + 3 (a partial tile).
const ROBOTS: usize = 9;
const STEPS: usize = 35;

fn close(fast: &[f64], generic: &[f64]) {
    assert_eq!(fast.len(), generic.len());
    for (i, (a, b)) in fast.iter().zip(generic).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
            "output[{i}]: lanes {a} vs scalar {b}"
        );
    }
}

#[test]
fn miri_unicycle_lanes_and_scalar_agree() {
    let x0: Vec<f64> = (0..3 * ROBOTS).map(|i| 0.1 * i as f64).collect();
    let u: Vec<f64> = (0..2 * ROBOTS * STEPS)
        .map(|i| 0.5 + 0.01 * (i % 7) as f64)
        .collect();
    for output in [Output::Trajectory, Output::Final] {
        let batch = Batch::new(ROBOTS, STEPS, 0.01, output).unwrap();
        let (mut fast, mut generic) = (
            batch.zeroed_output(3).unwrap(),
            batch.zeroed_output(3).unwrap(),
        );
        let init = InitialStates::new(&x0, ROBOTS);
        let ctrl = Controls::new(&u, ROBOTS, STEPS);
        rollout(Rk4, &[Unicycle], init, ctrl, &batch, &mut fast).unwrap();
        rollout_scalar(Rk4, &[Unicycle], init, ctrl, &batch, &mut generic).unwrap();
        close(&fast, &generic);
        // Euler has no fast kernel: the router's fallback to the generic path.
        rollout(Euler, &[Unicycle], init, ctrl, &batch, &mut fast).unwrap();
        rollout_scalar(Euler, &[Unicycle], init, ctrl, &batch, &mut generic).unwrap();
        close(&fast, &generic);
    }
}

#[test]
fn miri_coupled_drive_lanes_and_scalar_agree() {
    let chassis = Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap();
    let models: Vec<CoupledDrive> = (0..ROBOTS)
        .map(|i| {
            let right = WheelDrive::new(2e-5, 0.3, 0.02 + 0.001 * i as f64).unwrap();
            let left = WheelDrive::new(3e-5, 0.25, 0.03).unwrap();
            CoupledDrive::new(chassis, right, left)
        })
        .collect();
    let x0 = [0.0, 0.0, 0.3, 1.0, -1.0];
    let u = [3.0, 2.5];
    let batch = Batch::new(ROBOTS, STEPS, 0.001, Output::Trajectory).unwrap();
    let (mut fast, mut generic) = (
        batch.zeroed_output(5).unwrap(),
        batch.zeroed_output(5).unwrap(),
    );
    // One shared initial state and one shared control: the broadcast reads.
    let init = InitialStates::new(&x0, 1);
    let ctrl = Controls::new(&u, 1, 1);
    rollout(Rk4, &models, init, ctrl, &batch, &mut fast).unwrap();
    rollout_scalar(Rk4, &models, init, ctrl, &batch, &mut generic).unwrap();
    close(&fast, &generic);
}

#[test]
fn miri_hand_tracker_lanes_and_scalar_agree() {
    let tracker = HandTracker::new(
        HandPoint::new(0.1).unwrap(),
        Vector2::new(2.0, 1.5),
        CircleReference::new(Vector2::zeros(), 1.0, 0.5, ROBOTS).unwrap(),
    )
    .unwrap();
    let x0 = [0.2, -0.1, 0.0];
    let batch = Batch::new(ROBOTS, STEPS, 0.01, Output::Trajectory).unwrap();
    let (mut fast, mut generic) = (
        batch.zeroed_output(3).unwrap(),
        batch.zeroed_output(3).unwrap(),
    );
    let init = InitialStates::new(&x0, 1);
    rollout_closed_loop(Rk4, &[Unicycle], &tracker, init, &batch, &mut fast).unwrap();
    rollout_closed_loop_scalar(Rk4, &[Unicycle], &tracker, init, &batch, &mut generic).unwrap();
    close(&fast, &generic);
}

#[test]
fn miri_recorded_controls_and_policy_segments() {
    // Recording splits a second buffer into per-task chunks beside the output, and a
    // policy rollout keeps its blocks resident and writes each segment's rows into
    // the output: both under Miri's eye, and both equal to the plain closed loop.
    let reference = CircleReference::new(Vector2::zeros(), 1.0, 0.5, ROBOTS).unwrap();
    let tracker = HandTracker::new(
        HandPoint::new(0.1).unwrap(),
        Vector2::new(2.0, 2.0),
        reference,
    )
    .unwrap();
    let x0 = [0.0; 3];
    let batch = Batch::new(ROBOTS, STEPS, 0.01, Output::Trajectory)
        .unwrap()
        .with_control_period(4)
        .unwrap();
    let mut out = batch.zeroed_output(3).unwrap();
    let mut applied = vec![0.0; batch.controls_len(2)];
    diffdrive::rollout::rollout_closed_loop_recorded(
        Rk4,
        &[Unicycle],
        &tracker,
        InitialStates::new(&x0, 1),
        &batch,
        &mut out,
        &mut applied,
    )
    .unwrap();
    let mut through_policy = batch.zeroed_output(3).unwrap();
    let mut recorded = vec![0.0; batch.controls_len(2)];
    diffdrive::policy::rollout_policy(
        Rk4,
        &[Unicycle],
        &mut diffdrive::policy::Sampled::new(&tracker),
        InitialStates::new(&x0, 1),
        &batch,
        &mut through_policy,
        Some(&mut recorded),
    )
    .unwrap();
    close(&through_policy, &out);
    close(&recorded, &applied);
}

#[test]
fn miri_policy_segments_on_a_team() {
    // Under Miri a policy rollout of 70 robots (three chunks of whole tasks, the
    // last with a padded block) runs its segments on a team of three threads, which
    // hand each other disjoint pieces of the blocks, states and output: the same
    // bits as the open-loop rollout of the inputs it applied.
    let n = 70;
    let steps = 6;
    let batch = Batch::new(n, steps, 0.01, Output::Trajectory)
        .unwrap()
        .with_control_period(2)
        .unwrap();
    let x0: Vec<f64> = (0..n * 3).map(|i| (0.37 * i as f64).sin()).collect();
    let mut law = |t: f64, x: &[f64], u: &mut [f64]| {
        for (x, u) in x.chunks_exact(3).zip(u.chunks_exact_mut(2)) {
            u[0] = 0.5 - 0.2 * x[0] + t;
            u[1] = 0.3 * x[1];
        }
        Ok(())
    };
    let mut closed = batch.zeroed_output(3).unwrap();
    let mut applied = vec![0.0; batch.controls_len(2)];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    pool.install(|| {
        diffdrive::policy::rollout_policy(
            Rk4,
            &[Unicycle],
            &mut law,
            InitialStates::new(&x0, n),
            &batch,
            &mut closed,
            Some(&mut applied),
        )
    })
    .unwrap();
    crate::policy::replays_bit_for_bit(
        &[Unicycle],
        InitialStates::new(&x0, n),
        &batch,
        &closed,
        &applied,
    );
}
