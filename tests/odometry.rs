//! Wheel odometry and the SE(2) exponential and logarithm, against references
//! written here: Gauss–Legendre quadrature of the arc integral, the closed-form
//! circle, and the unicycle's exact step.

use diffdrive::calibration::WheelCalibration;
use diffdrive::kinematics::Unicycle;
use diffdrive::odometry::{Odometry, Twist, arc_step, odometry_path, se2_exp, se2_log};
use diffdrive::{Error, Exact, FixedStep, Input, State};
use std::f64::consts::PI;

/// Nodes and weights of `n`-point Gauss–Legendre quadrature on `[0, 1]` (Newton's
/// method on the Legendre polynomial, from the Chebyshev guesses).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut derivative = 0.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let k = k as f64;
                    let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                derivative = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / derivative;
                x -= dx;
                if dx.abs() < 1e-17 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * derivative * derivative);
            (0.5 * (1.0 + x), 0.5 * w)
        })
        .collect()
}

/// The displacement of an arc of length `ds` turning by `turn` from heading `psi`,
/// `ds ∫₀¹ (cos, sin)(psi + turn·s) ds`, by 20-point Gauss–Legendre quadrature:
/// every term is positive-weighted and smooth, so nothing cancels however small the
/// turn (the rule is exact for polynomials of degree 39; the Taylor remainder of
/// the integrand is below 1e-40 for |turn| ≤ π).
fn arc_by_quadrature(psi: f64, ds: f64, turn: f64) -> (f64, f64) {
    let (mut x, mut y) = (0.0, 0.0);
    for (s, w) in gauss_legendre(20) {
        let (sn, cs) = (psi + turn * s).sin_cos();
        x += w * cs;
        y += w * sn;
    }
    (ds * x, ds * y)
}

#[test]
fn quadrature_reference_integrates_exactly() {
    // ∫₀¹ s^k ds = 1/(k+1) for every degree the rule is exact on.
    let rule = gauss_legendre(20);
    for k in 0..40 {
        let sum: f64 = rule.iter().map(|(s, w)| w * s.powi(k)).sum();
        assert!(
            (sum - 1.0 / (k as f64 + 1.0)).abs() < 1e-14,
            "degree {k}: {sum}"
        );
    }
}

#[test]
fn arc_update_is_accurate_at_every_turn_size() {
    let turns = [
        1e-12, 1e-9, 1e-7, 1e-6, 3e-6, 1e-5, 9.99e-5, 1.0001e-4, 2e-4, 1e-3, 0.01, 0.3, 1.0, 2.5,
        PI,
    ];
    for &psi in &[0.0, 0.7, -2.9, 40.0] {
        for &turn in &turns {
            for sign in [1.0, -1.0] {
                let turn = sign * turn;
                let ds = 1.3;
                let p = arc_step([0.5, -0.25, psi], ds, turn);
                let (dx, dy) = arc_by_quadrature(psi, ds, turn);
                let (ex, ey) = ((p[0] - 0.5) - dx, (p[1] + 0.25) - dy);
                // The reference's own rounding of the angle ψ + Δψ·s grows with |ψ|.
                let tolerance = 1e-15 * psi.abs().max(1.0);
                assert!(
                    ex.abs() < tolerance && ey.abs() < tolerance,
                    "psi {psi}, turn {turn}: error ({ex:e}, {ey:e})"
                );
                assert_eq!(p[2], psi + turn);
            }
        }
    }
}

#[test]
fn literal_arc_formula_loses_digits_where_the_update_does_not() {
    // The reference detects what the chord form avoids: (ds/Δψ)(sin(ψ+Δψ) − sin ψ)
    // cancels at Δψ = 1e-6 (up to about ds·ε/Δψ ≈ 1e-10 m for a 1 m step).
    let (ds, turn) = (1.0, 1e-6);
    let (mut literal_worst, mut chord_worst) = (0.0f64, 0.0f64);
    for k in 0..200 {
        let psi = -3.0 + 0.03 * k as f64;
        let (dx, _) = arc_by_quadrature(psi, ds, turn);
        let literal = ds / turn * ((psi + turn).sin() - psi.sin());
        let chord = arc_step([0.0, 0.0, psi], ds, turn)[0];
        literal_worst = literal_worst.max((literal - dx).abs());
        chord_worst = chord_worst.max((chord - dx).abs());
    }
    assert!(
        literal_worst > 1e-11,
        "literal formula's worst error {literal_worst:e}"
    );
    assert!(
        chord_worst < 1e-15,
        "chord form's worst error {chord_worst:e}"
    );
}

/// Cumulative wheel angles (rad) at `times` for constant body velocity `(v, w)` on
/// `wheels`, from the wheel relations inverted here: `ω_r = (v + bω)/r_r`,
/// `ω_l = (v − bω)/r_l`.
fn angles_for(wheels: &WheelCalibration, v: f64, w: f64, times: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let b = wheels.half_track();
    let (wr, wl) = (
        (v + b * w) / wheels.right_radius(),
        (v - b * w) / wheels.left_radius(),
    );
    (
        times.iter().map(|t| wr * t).collect(),
        times.iter().map(|t| wl * t).collect(),
    )
}

/// Irregular sample times from 0 to `end`: steps between 2 and 18 ms.
fn irregular_times(end: f64, seed: usize) -> Vec<f64> {
    let mut t = vec![0.0];
    let mut k = seed;
    while *t.last().unwrap() < end {
        k += 1;
        let step = 0.002 + 0.016 * (0.5 + 0.5 * (1.7 * k as f64).sin());
        t.push((t.last().unwrap() + step).min(end));
    }
    t
}

#[test]
fn straight_run_rotation_and_arc_equal_the_exact_step() {
    let wheels = WheelCalibration::new(0.031, 0.0297, 0.112).unwrap();
    let start = [0.4, -1.1, 0.9];
    // (v, ω): a straight run, a pure rotation, an arc; each against the closed form
    // written here and the unicycle's exact step over the whole run.
    for (name, v, w) in [
        ("straight", 0.8, 0.0),
        ("rotation", 0.0, -2.1),
        ("arc", 0.6, 0.75),
    ] {
        let times = irregular_times(2.0, 3);
        let (right, left) = angles_for(&wheels, v, w, &times);
        let path = odometry_path(&wheels, start, &right, &left, None).unwrap();
        let end = *path.last().unwrap();
        let t = *times.last().unwrap();
        let closed = if w == 0.0 {
            [
                start[0] + v * t * start[2].cos(),
                start[1] + v * t * start[2].sin(),
                start[2],
            ]
        } else {
            let psi = start[2] + w * t;
            let radius = v / w;
            [
                start[0] + radius * (psi.sin() - start[2].sin()),
                start[1] - radius * (psi.cos() - start[2].cos()),
                psi,
            ]
        };
        let exact = Exact.step(
            &Unicycle,
            &State::<3>::from(start),
            &Input::<2>::new(v, w),
            t,
        );
        for i in 0..3 {
            assert!(
                (end[i] - closed[i]).abs() < 1e-12,
                "{name}: component {i}: {} vs closed form {}",
                end[i],
                closed[i]
            );
            assert!(
                (end[i] - exact[i]).abs() < 1e-12,
                "{name}: component {i}: {} vs exact step {}",
                end[i],
                exact[i]
            );
        }
    }
}

#[test]
#[allow(clippy::needless_range_loop)] // sample k of every robot's log
fn batched_odometry_at_irregular_times_matches_each_robot_alone() {
    // Three robots, each its own calibration, motion and time grid.
    let wheels = [
        WheelCalibration::new(0.03, 0.03, 0.1).unwrap(),
        WheelCalibration::new(0.05, 0.049, 0.2).unwrap(),
        WheelCalibration::new(0.02, 0.021, 0.08).unwrap(),
    ];
    let motions = [(0.5, 0.0), (0.0, 1.5), (0.3, -0.4)];
    let grids: Vec<Vec<f64>> = (0..3).map(|i| irregular_times(1.0, 10 * i)).collect();
    let starts = [[0.0; 3], [1.0, 2.0, -0.5], [-3.0, 0.5, 2.0]];
    let mut odo = Odometry::new(&wheels, &starts).unwrap();
    let logs: Vec<(Vec<f64>, Vec<f64>)> = (0..3)
        .map(|i| angles_for(&wheels[i], motions[i].0, motions[i].1, &grids[i]))
        .collect();
    // Feed sample k of every robot together (the grids differ in length; a robot
    // past its end repeats nothing, so run up to the shortest grid).
    let n = grids.iter().map(Vec::len).min().unwrap();
    for k in 0..n {
        let times: Vec<f64> = (0..3).map(|i| grids[i][k]).collect();
        let right: Vec<f64> = (0..3).map(|i| logs[i].0[k]).collect();
        let left: Vec<f64> = (0..3).map(|i| logs[i].1[k]).collect();
        odo.update(&times, &right, &left, None).unwrap();
    }
    for i in 0..3 {
        let t = grids[i][n - 1];
        let (v, w) = motions[i];
        let exact = Exact.step(
            &Unicycle,
            &State::<3>::from(starts[i]),
            &Input::<2>::new(v, w),
            t,
        );
        for c in 0..3 {
            assert!((odo.poses()[i][c] - exact[c]).abs() < 1e-12, "robot {i}");
        }
        let [vm, wm] = odo.velocities()[i];
        assert!(
            (vm - v).abs() < 1e-12 && (wm - w).abs() < 1e-12,
            "robot {i}: {vm}, {wm}"
        );
    }
}

#[test]
fn increments_give_the_same_poses_as_cumulative_angles() {
    let wheels = WheelCalibration::new(0.03, 0.031, 0.1).unwrap();
    let times = irregular_times(1.0, 7);
    let right: Vec<f64> = times.iter().map(|t| 10.0 * t + (3.0 * t).sin()).collect();
    let left: Vec<f64> = times.iter().map(|t| 8.0 * t - (2.0 * t).cos()).collect();
    let path = odometry_path(&wheels, [0.0; 3], &right, &left, None).unwrap();
    let mut odo = Odometry::new(&[wheels], &[[0.0; 3]]).unwrap();
    for k in 1..times.len() {
        odo.update_increments(
            &[times[k] - times[k - 1]],
            &[right[k] - right[k - 1]],
            &[left[k] - left[k - 1]],
            None,
        )
        .unwrap();
    }
    assert_eq!(odo.poses()[0], *path.last().unwrap());
}

#[test]
fn gyro_heading_replaces_the_encoder_heading() {
    // The left wheel slips: the encoders report a turn the robot did not make. With
    // the gyro's heading (constant), odometry follows the straight line the robot
    // drove, its length from the encoders' mean.
    let wheels = WheelCalibration::new(0.03, 0.03, 0.1).unwrap();
    let right = [0.0, 10.0, 20.0, 30.0];
    let left = [0.0, 9.0, 18.0, 27.0];
    let gyro = [0.2, 0.2, 0.2, 0.2];
    let start = [0.0, 0.0, 0.2];
    let path = odometry_path(&wheels, start, &right, &left, Some(&gyro)).unwrap();
    let end = path[3];
    let distance = 0.5 * (0.03 * 30.0 + 0.03 * 27.0);
    assert!((end[0] - distance * 0.2f64.cos()).abs() < 1e-15);
    assert!((end[1] - distance * 0.2f64.sin()).abs() < 1e-15);
    assert_eq!(end[2], 0.2);
    let encoders_only = odometry_path(&wheels, start, &right, &left, None).unwrap();
    assert!((encoders_only[3][2] - 0.2 - 0.03 * 3.0 / 0.2).abs() < 1e-14);
    // The batched form agrees, including the velocity's ω from the gyro.
    let mut odo = Odometry::new(&[wheels], &[start]).unwrap();
    for k in 0..4 {
        let g = [gyro[k] + 0.0];
        odo.update(&[0.1 * k as f64], &[right[k]], &[left[k]], Some(&g))
            .unwrap();
    }
    assert_eq!(odo.poses()[0], end);
    assert_eq!(odo.velocities()[0][1], 0.0);
}

#[test]
fn se2_exp_is_the_unicycles_exact_step() {
    for &(v, w) in &[
        (0.0, 0.0),
        (1.2, 0.0),
        (0.0, -3.0),
        (0.7, 1e-7),
        (-0.4, 2.2),
        (2.0, 1e-3),
    ] {
        for &dt in &[1e-3, 0.1, 1.7] {
            let start = [0.3, -0.2, 1.1];
            let e = se2_exp(start, Twist::unicycle(v, w), dt).unwrap();
            let u = Exact.step(
                &Unicycle,
                &State::<3>::from(start),
                &Input::<2>::new(v, w),
                dt,
            );
            for i in 0..3 {
                assert!(
                    (e[i] - u[i]).abs() <= 1e-15 * u[i].abs().max(1.0),
                    "{v} {w} {dt}"
                );
            }
        }
    }
}

#[test]
fn log_and_exp_round_trip_for_turns_from_1e_minus_9_to_pi() {
    let mut turns: Vec<f64> = (0..=90)
        .map(|k| 1e-9 * 10f64.powf(k as f64 / 10.0))
        .collect();
    turns.retain(|t| *t < PI);
    turns.push(PI);
    for &turn in &turns {
        for sign in [1.0, -1.0] {
            for &(v, lateral) in &[(0.8, 0.0), (-1.3, 0.0), (0.5, 0.2)] {
                let dt = 0.25;
                let twist = Twist {
                    linear: v,
                    lateral,
                    angular: sign * turn / dt,
                };
                let start = [1.0, -2.0, 0.0];
                let end = se2_exp(start, twist, dt).unwrap();
                let back = se2_log(start, end, dt).unwrap();
                let scale = |x: f64| x.abs().max(1.0);
                assert!(
                    (back.linear - v).abs() < 1e-12 * scale(v)
                        && (back.lateral - lateral).abs() < 1e-12
                        && (back.angular - twist.angular).abs() < 1e-12 * scale(twist.angular),
                    "turn {turn:e}: {back:?} vs {twist:?}"
                );
                let again = se2_exp(start, back, dt).unwrap();
                for i in 0..3 {
                    assert!((again[i] - end[i]).abs() < 1e-12, "turn {turn:e}");
                }
            }
        }
    }
}

#[test]
fn log_takes_the_shortest_turn_and_joins_any_two_poses() {
    let start = [0.0, 0.0, 3.0];
    let end = [0.1, 0.2, -3.0]; // heading change −6 rad ≡ 0.283 rad
    let twist = se2_log(start, end, 2.0).unwrap();
    assert!((twist.angular * 2.0 - (2.0 * PI - 6.0)).abs() < 1e-15);
    let back = se2_exp(start, twist, 2.0).unwrap();
    assert!((back[0] - 0.1).abs() < 1e-15 && (back[1] - 0.2).abs() < 1e-15);
    assert!(((back[2] - end[2]) / (2.0 * PI) - 1.0).abs() < 1e-15);
}

#[test]
fn bad_input_is_named_and_leaves_the_state_alone() {
    let wheels = WheelCalibration::new(0.03, 0.03, 0.1).unwrap();
    let mut odo = Odometry::new(&[wheels], &[[0.0; 3], [1.0; 3]]).unwrap();
    odo.update(&[0.0, 0.0], &[0.0, 0.0], &[0.0, 0.0], None)
        .unwrap();
    let before = odo.clone();
    let e = odo
        .update(&[0.1, 0.0], &[1.0, 1.0], &[1.0, 1.0], None)
        .unwrap_err();
    assert!(matches!(e, Error::Invalid { name: "times", .. }), "{e}");
    assert!(e.to_string().contains("robot 1"), "{e}");
    let e = odo.update(&[0.1], &[1.0], &[1.0], None).unwrap_err();
    assert!(matches!(e, Error::Shape { name: "times", .. }), "{e}");
    let e = odo
        .update(&[0.1, 0.1], &[1.0, f64::NAN], &[1.0, 1.0], None)
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::NotFinite {
                name: "right_angles",
                ..
            }
        ),
        "{e}"
    );
    let e = odo
        .update_increments(&[0.1, -0.1], &[1.0, 1.0], &[1.0, 1.0], None)
        .unwrap_err();
    assert!(matches!(e, Error::NotPositive { name: "dts", .. }), "{e}");
    let e = odo
        .update(&[0.1, 0.1], &[1.0, 1.0], &[1.0, 1.0], Some(&[0.0]))
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Shape {
                name: "gyro_headings",
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(odo, before);
    assert!(Odometry::new(&[wheels; 3], &[[0.0; 3]; 2]).is_err());
    assert!(matches!(
        se2_log([0.0; 3], [1.0, 0.0, 0.0], 0.0),
        Err(Error::NotPositive { name: "dt", .. })
    ));
    assert!(matches!(
        se2_exp([0.0, f64::INFINITY, 0.0], Twist::default(), 1.0),
        Err(Error::NotFinite { name: "pose", .. })
    ));
    assert!(matches!(
        odometry_path(&wheels, [0.0; 3], &[0.0, 1.0], &[0.0], None),
        Err(Error::Shape {
            name: "left_angles",
            ..
        })
    ));
}
