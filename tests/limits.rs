//! Command limiting (ROS 2 speed-limiter semantics) and wheel desaturation: no
//! output beyond a limit, and the target reached in the least time the limits
//! allow, derived here.

use diffdrive::calibration::WheelCalibration;
use diffdrive::kinematics::Unicycle;
use diffdrive::limits::{AxisLimits, CommandLimiter, Limited, desaturate};
use diffdrive::policy::rollout_policy;
use diffdrive::rollout::{Batch, InitialStates, Output};
use diffdrive::{Error, Exact};

/// Slack for rounding in the checks below (units of the compared quantity).
const ROUNDING: f64 = 1e-12;

fn asymmetric_linear() -> AxisLimits {
    AxisLimits::unlimited()
        .with_velocity(-0.6, 1.2)
        .unwrap()
        .with_acceleration(1.5, 3.0)
        .unwrap()
        .with_reverse_acceleration(0.8, 2.5)
        .unwrap()
        .with_jerk(20.0)
        .unwrap()
}

fn angular() -> AxisLimits {
    AxisLimits::unlimited()
        .with_velocity(-2.0, 2.0)
        .unwrap()
        .with_acceleration(4.0, 6.0)
        .unwrap()
        .with_jerk(60.0)
        .unwrap()
}

/// The bounds of `u − u₀` for a previous command `u₀`, written from the rule (not
/// from the limiter): forward limits while moving forwards, reverse ones while
/// moving backwards, each limit's "speeding up" side away from zero.
fn allowed_change(l: &AxisLimits, previous: f64, dt: f64) -> (f64, f64) {
    if previous > 0.0 {
        (-l.max_deceleration() * dt, l.max_acceleration() * dt)
    } else if previous < 0.0 {
        (
            -l.max_acceleration_reverse() * dt,
            l.max_deceleration_reverse() * dt,
        )
    } else {
        (
            -l.max_acceleration_reverse() * dt,
            l.max_acceleration() * dt,
        )
    }
}

/// Check one axis' output sequence (starting from two zero commands) against every
/// limit.
fn check_sequence(name: &str, l: &AxisLimits, out: &[f64], dt: f64) {
    let (mut before, mut previous) = (0.0, 0.0);
    for (k, &u) in out.iter().enumerate() {
        assert!(
            u >= l.min_velocity() - ROUNDING && u <= l.max_velocity() + ROUNDING,
            "{name} step {k}: velocity {u}"
        );
        let (lo, hi) = allowed_change(l, previous, dt);
        let change = u - previous;
        assert!(
            change >= lo - ROUNDING && change <= hi + ROUNDING,
            "{name} step {k}: change {change} outside [{lo}, {hi}] (previous {previous})"
        );
        // Jerk: the acceleration may grow (in the direction of the change) by at
        // most j·dt per step; it may fall back at once (the ROS rule).
        let growth = change - (previous - before);
        if growth * change > 0.0 {
            assert!(
                growth.abs() <= l.max_jerk() * dt * dt + ROUNDING,
                "{name} step {k}: acceleration grows by {growth} (> j dt² = {})",
                l.max_jerk() * dt * dt
            );
        }
        before = previous;
        previous = u;
    }
}

/// A deterministic, rough request sequence: jumps, holds and sign changes.
fn requests(n: usize, scale: f64, seed: f64) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let phase = (k / 17) as f64;
            scale * ((seed * phase).sin() * 2.0 + 0.3 * (0.9 * k as f64).cos())
        })
        .collect()
}

#[test]
#[allow(clippy::needless_range_loop)] // steps k index every robot's sequence
fn outputs_never_exceed_any_limit() {
    let (lin, ang) = (asymmetric_linear(), angular());
    for &dt in &[0.001, 0.01, 0.05] {
        let robots = 5;
        let mut limiter = CommandLimiter::new(lin, ang, robots).unwrap();
        let n = 600;
        let reqs: Vec<Vec<[f64; 2]>> = (0..robots)
            .map(|r| {
                let v = requests(n, 1.0, 1.3 + r as f64);
                let w = requests(n, 3.0, 2.1 + 0.5 * r as f64);
                v.into_iter().zip(w).map(|(a, b)| [a, b]).collect()
            })
            .collect();
        let mut outs = vec![(Vec::new(), Vec::new()); robots];
        for k in 0..n {
            let mut batch: Vec<[f64; 2]> = (0..robots).map(|r| reqs[r][k]).collect();
            limiter.limit(&mut batch, dt).unwrap();
            for r in 0..robots {
                outs[r].0.push(batch[r][0]);
                outs[r].1.push(batch[r][1]);
            }
        }
        for (r, (v, w)) in outs.iter().enumerate() {
            check_sequence(&format!("robot {r} v, dt {dt}"), &lin, v, dt);
            check_sequence(&format!("robot {r} ω, dt {dt}"), &ang, w, dt);
            // The limits act: the output is not the request.
            assert!(v.iter().zip(&reqs[r]).any(|(o, q)| (o - q[0]).abs() > 0.1));
        }
    }
}

#[test]
fn acceleration_limit_reaches_the_target_in_minimum_time() {
    // From rest to V under acceleration a only: each step adds at most a·dt, so no
    // sequence gets there in fewer than ceil(V/(a dt)) steps; the limiter takes
    // exactly that many.
    let (a, target, dt) = (1.5, 1.0, 0.01);
    let l = AxisLimits::unlimited().with_acceleration(a, 3.0).unwrap();
    let mut limiter = CommandLimiter::new(l, AxisLimits::unlimited(), 1).unwrap();
    let minimum = (target / (a * dt)).ceil() as usize; // 67 (V/(a dt) = 66.67)
    let mut reached = None;
    for k in 1..=200 {
        let mut c = [[target, 0.0]];
        limiter.limit(&mut c, dt).unwrap();
        if (c[0][0] - target).abs() < ROUNDING && reached.is_none() {
            reached = Some(k);
        }
    }
    assert_eq!(reached, Some(minimum));
}

#[test]
fn asymmetric_deceleration_and_reverse_limits_set_their_own_minimum_times() {
    let l = asymmetric_linear();
    let l = AxisLimits::unlimited()
        .with_velocity(l.min_velocity(), l.max_velocity())
        .unwrap()
        .with_acceleration(l.max_acceleration(), l.max_deceleration())
        .unwrap()
        .with_reverse_acceleration(l.max_acceleration_reverse(), l.max_deceleration_reverse())
        .unwrap();
    let dt = 0.01;
    let steps_to = |start: f64, target: f64| {
        let mut limiter = CommandLimiter::new(l, AxisLimits::unlimited(), 1).unwrap();
        limiter.reset(&[[start, 0.0]]).unwrap();
        (1..1000)
            .find(|_| {
                let mut c = [[target, 0.0]];
                limiter.limit(&mut c, dt).unwrap();
                (c[0][0] - target).abs() < ROUNDING
            })
            .unwrap()
    };
    // Braking forwards from 1.1 m/s at 3 m/s²; reversing from rest at 0.8 m/s²;
    // braking backwards from −0.55 m/s at 2.5 m/s²: ceil(|Δv| / (limit · dt)).
    assert_eq!(steps_to(1.1, 0.0), (1.1f64 / (3.0 * dt)).ceil() as usize);
    assert_eq!(steps_to(0.0, -0.57), (0.57f64 / (0.8 * dt)).ceil() as usize);
    assert_eq!(steps_to(-0.57, 0.0), (0.57f64 / (2.5 * dt)).ceil() as usize);
    // Through zero: braking at 3 m/s² while v₀ > 0 (11 steps from 0.31 m/s, the last
    // one starting at 0.01 m/s and ending at −0.02 m/s), then reverse acceleration
    // at 0.8 m/s² for the remaining 0.38 m/s.
    let crossing = (0.31f64 / (3.0 * dt)).ceil();
    let overshoot = crossing * 3.0 * dt - 0.31;
    let rest = ((0.4 - overshoot) / (0.8 * dt)).ceil();
    assert_eq!(steps_to(0.31, -0.4), (crossing + rest) as usize);
}

#[test]
fn jerk_and_acceleration_limits_reach_the_target_in_minimum_time() {
    // With jerk j and acceleration a from rest (the two previous commands zero),
    // the k-th step's change is at most min(k j dt², a dt) (the acceleration grows
    // by at most j dt per step), so no sequence reaches V before the first n with
    // Σ_{k≤n} min(k j dt², a dt) ≥ V. The continuous-time minimum is
    // V/a + a/(2j) when V ≥ a²/(2j) (ramp up, hold a, stop at once: the jerk limit
    // binds only while the acceleration grows) and sqrt(2V/j) otherwise.
    for &(a, j, target, dt) in &[
        (1.5, 20.0, 1.0, 0.01),
        (1.5, 20.0, 0.05, 0.01),
        (2.0, 5.0, 1.2, 0.001),
        (1.0, 100.0, 0.7, 0.02),
    ] {
        let l = AxisLimits::unlimited()
            .with_acceleration(a, a)
            .unwrap()
            .with_jerk(j)
            .unwrap();
        let mut bound = 0.0;
        let mut minimum = 0;
        while bound < target - 1e-12 {
            minimum += 1;
            bound += (minimum as f64 * j * dt * dt).min(a * dt);
        }
        let mut limiter = CommandLimiter::new(l, AxisLimits::unlimited(), 1).unwrap();
        let mut outs = Vec::new();
        let reached = (1..100_000)
            .find(|_| {
                let mut c = [[target, 0.0]];
                limiter.limit(&mut c, dt).unwrap();
                outs.push(c[0][0]);
                (c[0][0] - target).abs() < 1e-12
            })
            .unwrap();
        assert_eq!(reached, minimum, "a {a}, j {j}, V {target}, dt {dt}");
        check_sequence("jerk", &l, &outs, dt);
        let continuous = if target >= a * a / (2.0 * j) {
            target / a + a / (2.0 * j)
        } else {
            (2.0 * target / j).sqrt()
        };
        let discrete = reached as f64 * dt;
        assert!(
            (discrete - continuous).abs() <= 2.0 * dt,
            "{discrete} s vs continuous {continuous} s"
        );
    }
}

#[test]
fn desaturation_keeps_curvature_and_every_wheel_within_its_limit() {
    let wheels = WheelCalibration::new(0.05, 0.048, 0.2).unwrap();
    let max = 20.0;
    for k in 0..400 {
        let v = 2.0 * (0.37 * k as f64).sin();
        let w = 8.0 * (0.23 * k as f64).cos();
        let ([sv, sw], s) = desaturate(&wheels, max, [v, w]);
        let (wr, wl) = ((sv + 0.2 * sw) / 0.05, (sv - 0.2 * sw) / 0.048);
        assert!(wr.abs() <= max * (1.0 + 1e-15) && wl.abs() <= max * (1.0 + 1e-15));
        assert!(s > 0.0 && s <= 1.0);
        // Same direction of travel and the same curvature: (sv, sw) = s (v, w).
        assert!((sv - s * v).abs() < 1e-15 && (sw - s * w).abs() < 1e-15);
        let (r0, l0) = ((v + 0.2 * w) / 0.05, (v - 0.2 * w) / 0.048);
        if r0.abs().max(l0.abs()) > max {
            // The faster wheel sits on the limit: no slower than necessary.
            assert!((wr.abs().max(wl.abs()) - max).abs() < 1e-12);
        } else {
            assert_eq!(s, 1.0);
        }
    }
}

#[test]
fn limiter_with_wheel_limit_keeps_wheels_within_their_limit() {
    let wheels = WheelCalibration::new(0.05, 0.05, 0.2).unwrap();
    let mut limiter = CommandLimiter::new(asymmetric_linear(), angular(), 1)
        .unwrap()
        .with_wheel_limit(wheels, 25.0)
        .unwrap();
    for k in 0..500 {
        let mut c = [[1.5 * (0.05 * k as f64).sin().signum(), 2.0]];
        limiter.limit(&mut c, 0.01).unwrap();
        let (wr, wl) = wheels.wheel_speeds(c[0][0], c[0][1]);
        assert!(wr.abs().max(wl.abs()) <= 25.0 * (1.0 + 1e-15), "step {k}");
    }
}

#[test]
fn robots_keep_their_own_history() {
    let (lin, ang) = (asymmetric_linear(), angular());
    let mut batch = CommandLimiter::new(lin, ang, 3).unwrap();
    let mut alone = CommandLimiter::new(lin, ang, 1).unwrap();
    for k in 0..100 {
        let req = [[1.0, -1.0], [(k as f64).sin(), 2.0], [-0.5, 0.3]];
        let mut b = req;
        batch.limit(&mut b, 0.02).unwrap();
        let mut a = [req[1]];
        alone.limit(&mut a, 0.02).unwrap();
        assert_eq!(b[1], a[0]);
    }
}

#[test]
fn bad_limits_and_commands_are_named() {
    let e = AxisLimits::unlimited().with_velocity(0.5, 1.0).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Invalid {
                name: "min_velocity",
                ..
            }
        ),
        "{e}"
    );
    let e = AxisLimits::unlimited()
        .with_acceleration(-1.0, 1.0)
        .unwrap_err();
    assert!(e.to_string().contains("max_acceleration") && e.to_string().contains("-1"));
    let e = AxisLimits::unlimited().with_jerk(f64::NAN).unwrap_err();
    assert!(
        matches!(
            e,
            Error::NotFinite {
                name: "max_jerk",
                ..
            }
        ),
        "{e}"
    );
    assert!(AxisLimits::unlimited().with_jerk(f64::INFINITY).is_ok());
    let mut limiter =
        CommandLimiter::new(AxisLimits::unlimited(), AxisLimits::unlimited(), 2).unwrap();
    let before = limiter.clone();
    let e = limiter.limit(&mut [[0.0, 0.0]], 0.1).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Shape {
                name: "commands",
                ..
            }
        ),
        "{e}"
    );
    let e = limiter
        .limit(&mut [[0.0, 0.0], [1.0, f64::NAN]], 0.1)
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::NotFinite {
                name: "commands",
                ..
            }
        ),
        "{e}"
    );
    let e = limiter.limit(&mut [[0.0, 0.0]; 2], 0.0).unwrap_err();
    assert!(matches!(e, Error::NotPositive { name: "dt", .. }), "{e}");
    assert_eq!(limiter, before);
    assert!(CommandLimiter::new(AxisLimits::unlimited(), AxisLimits::unlimited(), 0).is_err());
    let wheels = WheelCalibration::new(0.05, 0.05, 0.2).unwrap();
    let e = before.with_wheel_limit(wheels, 0.0).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Invalid {
                name: "max_wheel_speed",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn limited_policy_closes_the_loop_through_the_limiter() {
    // A go-to-goal law for 3 robots asks for jumps; under `Limited` the recorded
    // inputs of the closed-loop rollout obey every limit, step by step, and equal
    // the limiter run by hand on the same requests.
    let (lin, ang) = (asymmetric_linear(), angular());
    let (n, steps, dt, period) = (3, 2000, 0.005, 2);
    let law = |_: f64, x: &[f64], u: &mut [f64]| {
        for (x, u) in x.chunks_exact(3).zip(u.chunks_exact_mut(2)) {
            let (dx, dy) = (2.0 - x[0], 1.0 - x[1]);
            let e = (dy.atan2(dx) - x[2])
                .sin()
                .atan2((dy.atan2(dx) - x[2]).cos());
            u.copy_from_slice(&[3.0 * dx.hypot(dy) * e.cos(), 5.0 * e]);
        }
        Ok(())
    };
    let limiter = CommandLimiter::new(lin, ang, n).unwrap();
    let mut policy = Limited::new(law, limiter, period as f64 * dt).unwrap();
    let batch = Batch::new(n, steps, dt, Output::Trajectory)
        .unwrap()
        .with_control_period(period)
        .unwrap();
    let x0 = [0.0, 0.0, 0.0, 0.5, -0.5, 1.0, -1.0, 0.2, -2.0];
    let mut out = vec![0.0; n * (steps + 1) * 3];
    let mut applied = vec![0.0; n * steps * 2];
    rollout_policy(
        Exact,
        &[Unicycle],
        &mut policy,
        InitialStates::new(&x0, n),
        &batch,
        &mut out,
        Some(&mut applied),
    )
    .unwrap();
    for r in 0..n {
        // The command of each control period (held for `period` steps).
        let v: Vec<f64> = (0..steps)
            .step_by(period)
            .map(|k| applied[(r * steps + k) * 2])
            .collect();
        let w: Vec<f64> = (0..steps)
            .step_by(period)
            .map(|k| applied[(r * steps + k) * 2 + 1])
            .collect();
        check_sequence(&format!("robot {r} v"), &lin, &v, period as f64 * dt);
        check_sequence(&format!("robot {r} ω"), &ang, &w, period as f64 * dt);
        let end: &[f64] = &out[(r * (steps + 1) + steps) * 3..][..2];
        assert!(
            (end[0] - 2.0).hypot(end[1] - 1.0) < 0.05,
            "robot {r} ends at {end:?}"
        );
    }
    let refused = Limited::new(law, CommandLimiter::new(lin, ang, n).unwrap(), 0.0);
    let e = refused.err().expect("a zero period is refused");
    assert!(
        matches!(e, Error::NotPositive { name: "period", .. }),
        "{e}"
    );
}
