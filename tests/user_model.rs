//! A user's own model (`examples/user_model.rs`) gets the lane path: checked against
//! its closed-form solution under constant commands, and lanes against the scalar
//! path with per-robot parameters.

#[path = "../examples/user_model.rs"]
mod example;

use diffdrive::rollout::{Batch, Controls, InitialStates, Output, rollout, rollout_scalar};
use diffdrive::{Dynamics, FixedStep, Input, Rk4, State};
use example::{LaggedUnicycle, fleet};

/// Under constant commands the lags are exponentials, `v(t) = v_c + (v0 − v_c) e^{−t/τ}`,
/// and the heading integrates `ω`: `ψ(t) = ψ0 + ω_c t + (ω0 − ω_c) τ_ω (1 − e^{−t/τ_ω})`.
#[test]
fn lagged_speeds_and_heading_follow_the_closed_form() {
    let m = LaggedUnicycle {
        speed_lag: 0.3,
        turn_lag: 0.15,
    };
    let (vc, wc, v0, w0, psi0) = (0.8, -0.6, 0.1, 0.4, 0.2);
    let (robots, steps, dt) = (19, 400, 0.005);
    let batch = Batch::new(robots, steps, dt, Output::Final).unwrap();
    let x0 = [0.0, 0.0, psi0, v0, w0];
    let mut out = batch.zeroed_output(5).unwrap();
    rollout(
        Rk4,
        &[m],
        InitialStates::new(&x0, 1),
        Controls::new(&[vc, wc], 1, 1),
        &batch,
        &mut out,
    )
    .unwrap();
    let t = steps as f64 * dt;
    let v = vc + (v0 - vc) * (-t / m.speed_lag).exp();
    let w = wc + (w0 - wc) * (-t / m.turn_lag).exp();
    let psi = psi0 + wc * t + (w0 - wc) * m.turn_lag * (1.0 - (-t / m.turn_lag).exp());
    for robot in out.chunks_exact(5) {
        assert!((robot[3] - v).abs() < 1e-9, "v {} vs {v}", robot[3]);
        assert!((robot[4] - w).abs() < 1e-9, "ω {} vs {w}", robot[4]);
        assert!((robot[2] - psi).abs() < 1e-9, "ψ {} vs {psi}", robot[2]);
    }
    // One robot by the scalar step: the same definition.
    let mut x = State::<5>::from(x0);
    for _ in 0..steps {
        x = Rk4.step(&m, &x, &Input::<2>::new(vc, wc), dt);
    }
    assert!((x[2] - out[2]).abs() < 1e-12 && (x[0] - out[0]).abs() < 1e-12);
    assert_eq!(m.derivative(&x, &Input::<2>::new(vc, wc))[2], x[4]);
}

#[test]
fn per_robot_user_models_take_the_lane_path_and_agree_with_the_scalar_one() {
    let (robots, steps) = (45, 130);
    let (models, x0, u) = fleet(robots, steps);
    for mode in [Output::Trajectory, Output::Final] {
        let batch = Batch::new(robots, steps, 0.01, mode).unwrap();
        let (i, c) = (
            InitialStates::new(&x0, robots),
            Controls::new(&u, robots, steps),
        );
        let mut lanes = batch.zeroed_output(5).unwrap();
        let mut scalar = batch.zeroed_output(5).unwrap();
        rollout(Rk4, &models, i, c, &batch, &mut lanes).unwrap();
        rollout_scalar(Rk4, &models, i, c, &batch, &mut scalar).unwrap();
        let worst = lanes
            .iter()
            .zip(scalar.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{mode:?}: {worst:e}");
        assert!(lanes.iter().any(|v| *v != 0.0));
    }
    // Its rate bounds the step like a built-in model's.
    let batch = Batch::new(robots, steps, 0.6, Output::Final).unwrap();
    let mut out = batch.zeroed_output(5).unwrap();
    let e = rollout(
        Rk4,
        &models,
        InitialStates::new(&x0, robots),
        Controls::new(&u, robots, steps),
        &batch,
        &mut out,
    )
    .unwrap_err();
    assert!(matches!(e, diffdrive::Error::StepTooLarge { .. }), "{e}");
}
