//! Wheel calibration: the calibrated kinematics against closed forms, and the
//! UMBmark-style estimation recovering known radii from simulated noisy runs within
//! its standard errors, over many seeds.

use super::identification::Gaussian;
use diffdrive::calibration::{CalibrationRun, WheelCalibration, WheelKinematics, calibrate_wheels};
use diffdrive::kinematics::WheelGeometry;
use diffdrive::{Error, Exact, FixedStep, Input, Rk4, State};

/// The end pose of a robot started at the origin whose wheels turn at constant
/// `(wr, wl)` rad/s for `t` s, written from the wheel relations and the circle.
fn true_end(c: &WheelCalibration, wr: f64, wl: f64, t: f64) -> [f64; 3] {
    let v = 0.5 * (c.right_radius() * wr + c.left_radius() * wl);
    let w = 0.5 * (c.right_radius() * wr - c.left_radius() * wl) / c.half_track();
    if w == 0.0 {
        return [v * t, 0.0, 0.0];
    }
    let psi = w * t;
    [v / w * psi.sin(), v / w * (1.0 - psi.cos()), psi]
}

#[test]
fn wheel_kinematics_exact_step_is_the_circle_and_rk4_converges_to_it() {
    let c = WheelCalibration::new(0.031, 0.029, 0.11).unwrap();
    let model = WheelKinematics::new(c);
    for &(wr, wl) in &[(10.0, 10.0), (8.0, -8.0), (12.0, 7.0), (-5.0, -9.0)] {
        let t = 1.3;
        let exact = Exact.step(&model, &State::<3>::zeros(), &Input::<2>::new(wr, wl), t);
        let closed = true_end(&c, wr, wl, t);
        let mut x = State::<3>::zeros();
        for _ in 0..1000 {
            x = Rk4.step(&model, &x, &Input::<2>::new(wr, wl), t / 1000.0);
        }
        for i in 0..3 {
            assert!((exact[i] - closed[i]).abs() < 1e-13, "({wr}, {wl}) {i}");
            assert!((x[i] - closed[i]).abs() < 1e-10, "rk4 ({wr}, {wl}) {i}");
        }
    }
}

#[test]
fn calibration_maps_body_velocity_and_wheel_speeds_both_ways() {
    let g = WheelGeometry::new(0.03, 0.1).unwrap();
    let c = WheelCalibration::scaled(&g, 1.01, 0.98, 1.05).unwrap();
    assert!((c.right_radius() - 0.0303).abs() < 1e-16);
    assert!((c.left_radius() - 0.0294).abs() < 1e-16);
    assert!((c.half_track() - 0.105).abs() < 1e-16);
    let (wr, wl) = c.wheel_speeds(0.4, -1.2);
    let (v, w) = c.body_velocity(wr, wl);
    assert!((v - 0.4).abs() < 1e-15 && (w + 1.2).abs() < 1e-15);
    // Equal radii: the nominal geometry's relations (notes eq. (13)–(14)).
    let n = WheelCalibration::nominal(&g);
    assert_eq!(n.body_velocity(3.0, 1.0), g.body_velocity(3.0, 1.0));
    assert!(matches!(
        WheelCalibration::new(0.03, -0.03, 0.1),
        Err(Error::NotPositive {
            name: "left_radius",
            ..
        })
    ));
    assert!(matches!(
        WheelCalibration::scaled(&g, 1.0, 1.0, 0.0),
        Err(Error::NotPositive {
            name: "track_scale",
            ..
        })
    ));
}

struct Simulated {
    angles: Vec<(Vec<f64>, Vec<f64>)>,
    ends: Vec<[f64; 3]>,
}

impl Simulated {
    fn runs(&self) -> Vec<CalibrationRun<'_>> {
        self.angles
            .iter()
            .zip(&self.ends)
            .map(|((r, l), e)| CalibrationRun {
                right_angles: r,
                left_angles: l,
                start_pose: [0.0; 3],
                end_pose: *e,
            })
            .collect()
    }
}

/// UMBmark-style runs of the robot `truth`: two straight runs each way (both wheels
/// at ±20 rad/s for 4 s) and two spins each way (±10 rad/s for 3 s), encoders
/// sampled every 20 ms with 4096 counts per turn, end poses measured with Gaussian
/// noise `position_sd` (m) and `heading_sd` (rad).
fn simulate(truth: &WheelCalibration, position_sd: f64, heading_sd: f64, seed: u64) -> Simulated {
    let mut noise = Gaussian::new(seed);
    let count = std::f64::consts::TAU / 4096.0;
    let quantise = |a: f64| (a / count).round() * count;
    let mut angles = Vec::new();
    let mut ends = Vec::new();
    for &(wr, wl, t) in &[
        (20.0, 20.0, 4.0),
        (20.0, 20.0, 4.0),
        (-20.0, -20.0, 4.0),
        (-20.0, -20.0, 4.0),
        (10.0, -10.0, 3.0),
        (10.0, -10.0, 3.0),
        (-10.0, 10.0, 3.0),
        (-10.0, 10.0, 3.0),
    ] {
        let n = (t / 0.02f64).round() as usize;
        let times: Vec<f64> = (0..=n).map(|k| t * k as f64 / n as f64).collect();
        angles.push((
            times.iter().map(|s| quantise(wr * s)).collect(),
            times.iter().map(|s| quantise(wl * s)).collect(),
        ));
        let e = true_end(truth, wr, wl, t);
        ends.push([
            e[0] + position_sd * noise.standard_normal(),
            e[1] + position_sd * noise.standard_normal(),
            e[2] + heading_sd * noise.standard_normal(),
        ]);
    }
    Simulated { angles, ends }
}

fn nominal() -> WheelCalibration {
    WheelCalibration::new(0.03, 0.03, 0.1).unwrap()
}

fn truth() -> WheelCalibration {
    WheelCalibration::new(0.0306, 0.0296, 0.1045).unwrap()
}

#[test]
fn noise_free_runs_give_back_the_radii_and_track() {
    // Noise-free but for the encoder quantisation (below 1e-4 rad per reading).
    let data = simulate(&truth(), 0.0, 0.0, 1);
    let fit = calibrate_wheels(&data.runs(), &nominal(), 1e-3, 1e-3).unwrap();
    let t = truth();
    assert!(
        (fit.right_radius.value - t.right_radius()).abs() < 1e-7,
        "{fit:?}"
    );
    assert!(
        (fit.left_radius.value - t.left_radius()).abs() < 1e-7,
        "{fit:?}"
    );
    assert!(
        (fit.half_track.value - t.half_track()).abs() < 1e-6,
        "{fit:?}"
    );
    assert!((fit.track_scale.value - 1.045).abs() < 1e-5);
    assert!(fit.iterations < 20);
}

#[test]
fn estimates_fall_within_their_standard_errors_over_many_seeds() {
    // Over 200 simulated campaigns, each parameter's error is within 2 standard
    // errors in about 94 % of them (Student's t with 24 − 3 = 21 degrees of
    // freedom); the standard errors match the estimates' spread across seeds.
    let (position_sd, heading_sd) = (0.003, 0.004);
    let t = truth();
    let truth_values = [t.right_radius(), t.left_radius(), t.half_track()];
    let seeds = 200;
    let mut inside = [0usize; 3];
    let mut errors = [Vec::new(), Vec::new(), Vec::new()];
    let mut standard_errors = [0.0; 3];
    for seed in 0..seeds {
        let data = simulate(&t, position_sd, heading_sd, 1000 + seed);
        let fit = calibrate_wheels(&data.runs(), &nominal(), position_sd, heading_sd).unwrap();
        for (i, e) in [fit.right_radius, fit.left_radius, fit.half_track]
            .iter()
            .enumerate()
        {
            let error = e.value - truth_values[i];
            if error.abs() <= 2.0 * e.standard_error {
                inside[i] += 1;
            }
            errors[i].push(error);
            standard_errors[i] += e.standard_error / seeds as f64;
        }
    }
    for i in 0..3 {
        let coverage = inside[i] as f64 / seeds as f64;
        assert!(
            (0.88..=0.99).contains(&coverage),
            "parameter {i}: coverage {coverage}"
        );
        let n = errors[i].len() as f64;
        let mean = errors[i].iter().sum::<f64>() / n;
        let spread = (errors[i].iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let ratio = spread / standard_errors[i];
        assert!(
            (0.8..1.25).contains(&ratio),
            "parameter {i}: spread / SE = {ratio}"
        );
        // Unbiased: the mean error is within 3 standard errors of the mean.
        assert!(
            mean.abs() < 3.0 * spread / n.sqrt(),
            "parameter {i}: bias {mean:e}"
        );
    }
}

#[test]
fn runs_that_cannot_separate_the_parameters_are_refused() {
    let data = simulate(&truth(), 0.002, 0.003, 5);
    let runs = data.runs();
    // Straight runs alone fix the mean radius and the radius difference over the
    // track, not the track itself.
    let e = calibrate_wheels(&runs[..4], &nominal(), 0.002, 0.003).unwrap_err();
    assert!(matches!(e, Error::Invalid { name: "runs", .. }), "{e}");
    assert!(e.to_string().contains("spin"));
    let e = calibrate_wheels(&runs[..1], &nominal(), 0.002, 0.003).unwrap_err();
    assert!(matches!(e, Error::Shape { name: "runs", .. }), "{e}");
    let e = calibrate_wheels(&runs, &nominal(), 0.0, 0.003).unwrap_err();
    assert!(
        matches!(
            e,
            Error::NotPositive {
                name: "position_sd",
                ..
            }
        ),
        "{e}"
    );
    let short = [CalibrationRun {
        right_angles: &[0.0],
        left_angles: &[0.0],
        start_pose: [0.0; 3],
        end_pose: [0.0; 3],
    }; 2];
    let e = calibrate_wheels(&short, &nominal(), 0.002, 0.003).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Shape {
                name: "right_angles",
                ..
            }
        ),
        "{e}"
    );
}
