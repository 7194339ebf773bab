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

/// A thruster on a damped mass: `ẋ = v`, `v̇ = g(u) − c v` with the saturating,
/// cubic actuator map `g(u) = clamp(u, −1, 1)³` (N/kg). `Held` computes `g` once
/// per step in `hold_input`; `Inline` computes it in `eval`, at every stage.
mod thruster {
    use diffdrive::Dynamics;
    use diffdrive::lanes::{Gather, Real, SinCos};

    #[derive(Debug, Clone, Copy)]
    pub struct Inline {
        /// c, 1/s.
        pub damping: f64,
    }
    #[derive(Debug, Clone, Copy)]
    pub struct Held {
        /// c, 1/s.
        pub damping: f64,
    }

    #[inline(always)]
    fn actuator<R: Real>(u: R) -> R {
        let s = u.max(R::splat(-1.0)).min(R::splat(1.0));
        s * s * s
    }

    impl Dynamics<2, 1> for Inline {
        type Params<'a, R: Real> = R;
        fn params<'a, R: Real>(g: &Gather<'a, Self>) -> R {
            g.get(|m| m.damping)
        }
        #[inline(always)]
        fn eval<R: Real>(c: &R, x: &[R; 2], u: &[R; 1], _: &SinCos<R>) -> [R; 2] {
            [x[1], actuator(u[0]) - *c * x[1]]
        }
    }

    impl Dynamics<2, 1> for Held {
        /// (c, g(u) of the step: NaN until `hold_input`).
        type Params<'a, R: Real> = (R, R);
        fn params<'a, R: Real>(g: &Gather<'a, Self>) -> (R, R) {
            (g.get(|m| m.damping), R::splat(f64::NAN))
        }
        #[inline(always)]
        fn hold_input<'a, R: Real>(p: &(R, R), u: &[R; 1]) -> (R, R)
        where
            Self: 'a,
        {
            (p.0, actuator(u[0]))
        }
        #[inline(always)]
        fn eval<R: Real>(p: &(R, R), x: &[R; 2], _: &[R; 1], _: &SinCos<R>) -> [R; 2] {
            [x[1], p.1 - p.0 * x[1]]
        }
    }
}

/// A model that computes part of its derivative once per step in `hold_input` gets
/// the same bits as the one that computes it at every stage, on every path: one
/// step of each method, the lane and scalar rollouts, `derivative` and the exact
/// (dual-number) linearisation. Its placeholder is NaN, so a path that skipped
/// `hold_input` would show.
#[test]
fn a_model_holding_its_input_map_matches_the_one_evaluating_it_per_stage() {
    use diffdrive::linearize::linearize;
    use diffdrive::{Euler, Rk4};
    use thruster::{Held, Inline};

    let (robots, steps, dt) = (37, 60, 0.02);
    let inline: Vec<Inline> = (0..robots)
        .map(|n| Inline {
            damping: 0.5 + 0.05 * n as f64,
        })
        .collect();
    let held: Vec<Held> = inline.iter().map(|m| Held { damping: m.damping }).collect();
    let x0: Vec<f64> = (0..robots).flat_map(|n| [0.01 * n as f64, -0.2]).collect();
    // Inputs from -2 to 2: some saturate.
    let u: Vec<f64> = (0..robots * steps)
        .map(|i| 2.0 * (0.37 * i as f64).sin())
        .collect();
    let (i, c) = (
        InitialStates::new(&x0, robots),
        Controls::new(&u, robots, steps),
    );
    for mode in [Output::Trajectory, Output::Final] {
        let batch = Batch::new(robots, steps, dt, mode).unwrap();
        let run = |lanes: bool, of_held: bool, euler: bool| {
            // One rollout of `models` by `method`, on the lane or the scalar path.
            fn roll<M: Dynamics<2, 1>, S: FixedStep<M, 2, 1> + Default>(
                method: S,
                models: &[M],
                lanes: bool,
                (i, c, batch): (InitialStates, Controls, &Batch),
            ) -> Vec<f64> {
                let mut out = batch.zeroed_output(2).unwrap();
                if lanes {
                    rollout(method, models, i, c, batch, &mut out).unwrap();
                } else {
                    rollout_scalar(method, models, i, c, batch, &mut out).unwrap();
                }
                out.to_vec()
            }
            let setup = (i, c, &batch);
            match (of_held, euler) {
                (true, false) => roll(Rk4, &held, lanes, setup),
                (false, false) => roll(Rk4, &inline, lanes, setup),
                (true, true) => roll(Euler, &held, lanes, setup),
                (false, true) => roll(Euler, &inline, lanes, setup),
            }
        };
        for euler in [false, true] {
            for lanes in [true, false] {
                let (a, b) = (run(lanes, true, euler), run(lanes, false, euler));
                assert!(a.iter().all(|v| v.is_finite()), "{mode:?}: not finite");
                assert!(
                    a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()),
                    "{mode:?} lanes={lanes} euler={euler}: held and per-stage differ"
                );
            }
        }
    }
    let (x, v) = (State::<2>::new(0.3, -0.4), Input::<1>::new(0.7));
    let (a, b) = (held[3], inline[3]);
    assert_eq!(a.derivative(&x, &v), b.derivative(&x, &v));
    assert_eq!(Rk4.step(&a, &x, &v, dt), Rk4.step(&b, &x, &v, dt));
    let (la, lb) = (linearize(&a, &x, &v), linearize(&b, &x, &v));
    assert!(la.exact && lb.exact);
    assert_eq!((la.a, la.b), (lb.a, lb.b));
    // ∂v̇/∂u = 3 u² inside the saturation.
    assert!((la.b[(1, 0)] - 3.0 * 0.49).abs() < 1e-15, "{}", la.b);
}
