//! Motor identification and speed-map calibration (notes §2, §9 A2).

use diffdrive::identification::{calibrate_speed_map, fit_step_response, identify_motor};
use diffdrive::motor::{DcMotor, DcMotorParams, FirstOrderMotor};
use diffdrive::pwm::PwmMotor;
use diffdrive::{Error, ExactStep, Input, State};

/// xorshift64* with Box–Muller: a small deterministic Gaussian source for the tests.
pub struct Gaussian {
    state: u64,
}

impl Gaussian {
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
        }
    }
    fn uniform(&mut self) -> f64 {
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        let bits = self.state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        // In (0, 1): never 0, so the logarithm below is finite.
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn uniform_in(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.uniform()
    }
    pub fn standard_normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// A log of `n` samples at uneven steps in `[1, 3]` ms, voltages switching every
/// ~60 ms between levels in `[−4, 6]` V, speeds from the exact ZOH step of `motor`
/// with input `e − offset`, plus Gaussian noise of `noise` rad/s.
fn simulated_log(
    motor: &FirstOrderMotor,
    offset: f64,
    noise: f64,
    n: usize,
    seed: u64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = Gaussian::new(seed);
    let (mut times, mut voltages, mut speeds) = (vec![0.0], vec![], vec![0.0]);
    let mut level = 3.0;
    for k in 0..n - 1 {
        if k % 30 == 0 {
            level = rng.uniform_in(-4.0, 6.0);
        }
        voltages.push(level);
        let dt = rng.uniform_in(0.001, 0.003);
        let w = motor.exact_step(
            &State::<1>::new(speeds[k]),
            &Input::<1>::new(level - offset),
            dt,
        );
        times.push(times[k] + dt);
        speeds.push(w[0]);
    }
    voltages.push(level);
    for w in &mut speeds {
        *w += noise * rng.standard_normal();
    }
    (times, voltages, speeds)
}

fn soccer_motor() -> FirstOrderMotor {
    DcMotor::new(DcMotorParams::illustrative_soccer())
        .unwrap()
        .first_order()
}

#[test]
fn noise_free_uneven_log_is_recovered_to_rounding() {
    let truth = soccer_motor();
    let (t, e, w) = simulated_log(&truth, 0.0, 0.0, 400, 1);
    let fit = identify_motor(&t, &e, &w, false).unwrap();
    assert!((fit.k1.value / truth.k1() - 1.0).abs() < 1e-8, "{fit:?}");
    assert!((fit.k2.value / truth.k2() - 1.0).abs() < 1e-8);
    assert!(fit.residual_rms < 1e-9 && fit.samples == 400);
    assert!((fit.time_constant.value - truth.time_constant()).abs() < 1e-9);
    assert!((fit.dc_gain.value - truth.dc_gain()).abs() < 1e-9);
}

/// Over eight seeds the estimates fall within their reported standard errors as a
/// Gaussian would: all within 4 SE, most within 1 SE, and the spread across seeds
/// matches the mean reported SE.
#[test]
fn noisy_estimates_are_covered_by_their_standard_errors() {
    let truth = soccer_motor();
    let noise = 0.05;
    let mut z_scores = vec![];
    let (mut k1s, mut k2s, mut se1, mut se2) = (vec![], vec![], 0.0, 0.0);
    for seed in 0..8 {
        let (t, e, w) = simulated_log(&truth, 0.0, noise, 600, 100 + seed);
        let fit = identify_motor(&t, &e, &w, false).unwrap();
        z_scores.push((fit.k1.value - truth.k1()) / fit.k1.standard_error);
        z_scores.push((fit.k2.value - truth.k2()) / fit.k2.standard_error);
        k1s.push(fit.k1.value);
        k2s.push(fit.k2.value);
        se1 += fit.k1.standard_error / 8.0;
        se2 += fit.k2.standard_error / 8.0;
        // The residual is the sensor noise: the model is right.
        assert!(
            (fit.residual_rms / noise - 1.0).abs() < 0.15,
            "rms {}",
            fit.residual_rms
        );
    }
    assert!(z_scores.iter().all(|z| z.abs() < 4.0), "{z_scores:?}");
    let within_one = z_scores.iter().filter(|z| z.abs() < 1.0).count();
    assert!(within_one >= 6, "{within_one}/16 within 1 SE: {z_scores:?}");
    let spread = |xs: &[f64]| {
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
    };
    for (ratio, name) in [(spread(&k1s) / se1, "k1"), (spread(&k2s) / se2, "k2")] {
        assert!((0.4..1.8).contains(&ratio), "{name}: spread/SE = {ratio}");
    }
}

#[test]
fn bias_is_identified_when_asked_and_missed_otherwise() {
    let truth = soccer_motor();
    let bias = 40.0; // rad/s², a constant friction deceleration
    let (t, e, w) = simulated_log(&truth, bias / truth.k1(), 0.02, 600, 7);
    let fit = identify_motor(&t, &e, &w, true).unwrap();
    let b = fit.bias.unwrap();
    assert_eq!(fit.parameters(), 4);
    assert_eq!(fit.covariance.len(), 16);
    assert!(((b.value - bias) / b.standard_error).abs() < 4.0, "{b:?}");
    assert!(((fit.k1.value - truth.k1()) / fit.k1.standard_error).abs() < 4.0);
    assert!(((fit.k2.value - truth.k2()) / fit.k2.standard_error).abs() < 4.0);
    // The fitted curve reproduces the fit's own residual.
    let curve = fit.predict(&t, &e).unwrap();
    let rss: f64 = curve.iter().zip(&w).map(|(c, m)| (c - m).powi(2)).sum();
    assert!(((rss / w.len() as f64).sqrt() / fit.residual_rms - 1.0).abs() < 1e-6);
    assert!(matches!(
        fit.predict(&t, &e[..10]),
        Err(Error::Shape {
            name: "voltages",
            ..
        })
    ));
    let without = identify_motor(&t, &e, &w, false).unwrap();
    assert!(without.bias.is_none());
    assert!(without.residual_rms > 3.0 * fit.residual_rms);
}

#[test]
fn step_response_gives_time_constant_and_dc_gain() {
    let truth = soccer_motor();
    let step = 4.0;
    let mut rng = Gaussian::new(3);
    let times: Vec<f64> = (0..300).map(|k| 0.001 * k as f64).collect();
    // Closed form from rest, not the code's recursion.
    let speeds: Vec<f64> = times
        .iter()
        .map(|&t| {
            truth.dc_gain() * step * (1.0 - (-truth.k2() * t).exp()) + 0.03 * rng.standard_normal()
        })
        .collect();
    let fit = fit_step_response(&times, &speeds, step).unwrap();
    let z_tau =
        (fit.time_constant.value - truth.time_constant()) / fit.time_constant.standard_error;
    let z_gain = (fit.dc_gain.value - truth.dc_gain()) / fit.dc_gain.standard_error;
    assert!(
        z_tau.abs() < 4.0 && z_gain.abs() < 4.0,
        "{z_tau} {z_gain} {fit:?}"
    );
    assert!(fit.initial_speed.value.abs() < 4.0 * fit.initial_speed.standard_error);
    assert!(matches!(
        fit_step_response(&times, &speeds, 0.0),
        Err(Error::Invalid {
            name: "step_voltage",
            ..
        })
    ));
}

#[test]
fn known_back_emf_constant_separates_viscous_friction() {
    let params = DcMotorParams::illustrative_soccer().with_viscous_friction(2.0e-3);
    let motor = DcMotor::new(params).unwrap();
    let (t, e, w) = simulated_log(&motor.first_order(), 0.0, 0.02, 600, 11);
    let fit = identify_motor(&t, &e, &w, false).unwrap();
    let friction = fit.friction_rate(motor.back_emf_per_speed()).unwrap();
    let z = (friction.value - motor.friction_rate()) / friction.standard_error;
    assert!(z.abs() < 4.0, "{friction:?} vs {}", motor.friction_rate());
    assert!(
        friction.value > 3.0 * friction.standard_error,
        "friction is resolved"
    );
}

#[test]
fn bad_logs_are_rejected_with_the_reason() {
    let truth = soccer_motor();
    let (t, e, w) = simulated_log(&truth, 0.0, 0.0, 50, 5);
    assert!(matches!(
        identify_motor(&t[..4], &e[..4], &w[..4], false),
        Err(Error::Shape { name: "times", .. })
    ));
    assert!(matches!(
        identify_motor(&t, &e[..49], &w, false),
        Err(Error::Shape {
            name: "voltages",
            ..
        })
    ));
    let mut bad = w.clone();
    bad[7] = f64::NAN;
    assert!(matches!(
        identify_motor(&t, &e, &bad, false),
        Err(Error::NotFinite { name: "speeds", .. })
    ));
    let mut late = t.clone();
    late[20] = late[19];
    assert!(matches!(
        identify_motor(&late, &e, &w, false),
        Err(Error::NotMonotone {
            name: "times",
            index: 20,
            ..
        })
    ));
    assert!(matches!(
        identify_motor(&t, &vec![0.0; 50], &w, false),
        Err(Error::Invalid {
            name: "voltages",
            ..
        })
    ));
    assert!(matches!(
        identify_motor(&t, &e, &vec![2.0; 50], false),
        Err(Error::Invalid { name: "speeds", .. })
    ));
    // A pure ramp under a constant voltage is an integrator (k2 → 0): no decay rate.
    let ramp: Vec<f64> = t.iter().map(|&x| 100.0 * x).collect();
    let err = identify_motor(&t, &vec![1.0; 50], &ramp, false).unwrap_err();
    assert!(
        matches!(err, Error::Invalid { name: "speeds", .. }),
        "{err}"
    );
    // Speed falling as the voltage rises: k1 < 0.
    let negated: Vec<f64> = w.iter().map(|x| -x).collect();
    assert!(matches!(
        identify_motor(&t, &e, &negated, false),
        Err(Error::Invalid {
            name: "voltages",
            ..
        })
    ));
}

/// A measured map with a dead band `|d| ≤ 10`, linear between, saturating beyond
/// `|d| = 80`; every duty measured twice (noise cancelling in the mean), shuffled.
fn dead_band_samples() -> (Vec<f64>, Vec<f64>) {
    let truth = |d: f64| {
        let m = (d.abs() - 10.0).clamp(0.0, 70.0);
        0.4 * m * d.signum()
    };
    let mut rng = Gaussian::new(9);
    let (mut duties, mut speeds) = (vec![], vec![]);
    for i in 0..=40 {
        let d = -100.0 + 5.0 * i as f64;
        let jitter = 0.004 * rng.standard_normal();
        duties.extend([d, d]);
        speeds.extend([truth(d) + jitter, truth(d) - jitter]);
    }
    // Reverse-interleave so the input is not sorted.
    let n = duties.len();
    let order: Vec<usize> = (0..n).map(|i| (i * 37) % n).collect();
    (
        order.iter().map(|&i| duties[i]).collect(),
        order.iter().map(|&i| speeds[i]).collect(),
    )
}

#[test]
fn calibrated_map_inverts_on_its_samples_and_reports_dead_band_and_saturation() {
    let (duties, speeds) = dead_band_samples();
    let cal = calibrate_speed_map(&duties, &speeds, 0.01).unwrap();
    assert_eq!(cal.duties.len(), 41);
    let band = cal.dead_band.unwrap();
    assert_eq!((band.lower_duty, band.upper_duty), (-10.0, 10.0));
    let top = cal.positive_saturation.unwrap();
    let bottom = cal.negative_saturation.unwrap();
    assert_eq!((top.duty, bottom.duty), (80.0, -80.0));
    assert!((top.speed - 28.0).abs() < 1e-9 && (bottom.speed + 28.0).abs() < 1e-9);
    let map = &cal.speed_map;
    for (&d, &w) in map.duties().iter().zip(map.speeds()) {
        let back = map.duty(w);
        assert!(
            (back.duty - d).abs() < 1e-9 && !back.saturated,
            "{d}: {back:?}"
        );
    }
    // Between band and plateaus the map is the averaged measurement itself.
    for (&d, &w) in cal.duties.iter().zip(&cal.speeds) {
        if d.abs() > 10.0 && d.abs() <= 80.0 {
            assert!((map.speed(d) - w).abs() < 1e-12, "f({d})");
            assert!((w - 0.4 * (d.abs() - 10.0) * d.signum()).abs() < 1e-12);
        }
    }
    // Dead-band compensation: a small wanted speed asks for a duty past the band.
    assert!(map.duty(0.5).duty > 10.0 && map.duty(-0.5).duty < -10.0);
    assert!(map.duty(0.0).duty.abs() < 1e-12);
    assert!(map.duty(30.0).saturated);
}

#[test]
fn non_monotone_data_are_reported_with_the_index() {
    let duties = [0.0, 20.0, 40.0, 60.0, 80.0, 100.0];
    let speeds = [0.0, 5.0, 9.0, 8.0, 12.0, 14.0];
    let err = calibrate_speed_map(&duties, &speeds, 0.01).unwrap_err();
    assert_eq!(
        err,
        Error::NotMonotone {
            name: "speeds",
            index: 3,
            value: 8.0,
            previous: 9.0
        }
    );
    // Scatter within the tolerance on a plateau is not a violation.
    let flat = [0.0, 5.0, 9.0, 12.0, 11.995, 12.002];
    let cal = calibrate_speed_map(&duties, &flat, 0.01).unwrap();
    assert_eq!(cal.positive_saturation.unwrap().duty, 60.0);
    assert!(cal.dead_band.is_none() && cal.negative_saturation.is_none());
    assert_eq!(cal.speed_map.duties(), &[0.0, 20.0, 40.0, 60.0]);
}

#[test]
fn model_based_steady_speeds_calibrate_without_band_or_plateau() {
    let motor =
        DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(5e-3)).unwrap();
    let drive = PwmMotor::new(motor, 6.0).unwrap();
    let duties: Vec<f64> = (0..=20).map(|i| -100.0 + 10.0 * i as f64).collect();
    let speeds: Vec<f64> = duties
        .iter()
        .map(|&d| drive.steady_speed(d).unwrap())
        .collect();
    let cal = calibrate_speed_map(&duties, &speeds, 1e-6).unwrap();
    assert!(cal.dead_band.is_none() && cal.positive_saturation.is_none());
    assert_eq!(cal.speed_map.duties(), duties.as_slice());
    for (&d, &w) in duties.iter().zip(&speeds) {
        assert!((cal.speed_map.duty(w).duty - d).abs() < 1e-9);
    }
}

#[test]
fn bad_calibration_inputs_are_rejected() {
    assert!(matches!(
        calibrate_speed_map(&[0.0, 150.0], &[0.0, 1.0], 0.1),
        Err(Error::OutOfRange { name: "duties", .. })
    ));
    assert!(matches!(
        calibrate_speed_map(&[0.0, 50.0], &[0.0, 1.0], 0.0),
        Err(Error::NotPositive {
            name: "speed_tolerance",
            ..
        })
    ));
    assert!(matches!(
        calibrate_speed_map(&[0.0, 50.0], &[0.0], 0.1),
        Err(Error::Shape { name: "speeds", .. })
    ));
    assert!(matches!(
        calibrate_speed_map(&[50.0, 50.0], &[1.0, 1.1], 0.1),
        Err(Error::Shape { name: "duties", .. })
    ));
}

mod identify_motor_example {
    include!("../examples/identify_motor.rs");
    #[test]
    fn example_runs() {
        main().unwrap();
    }
}

/// Fuzzer findings: a time base spanning ±1e308 overflowed the search grid's size, and
/// a step voltage of −f64::MAX put NaN into the least-squares matrix (nalgebra's SVD
/// panics on NaN). Both must be typed errors.
#[test]
fn fuzz_findings_extreme_logs_are_errors_not_panics() {
    let r = identify_motor(
        &[-1e308, -1., 0., 1., 1e308, 1.5e308],
        &[1.; 6],
        &[0., 1., 2., 2.5, 2.7, 2.8],
        false,
    );
    assert!(
        matches!(r, Err(Error::Invalid { name: "times", .. })),
        "{r:?}"
    );
    let r = fit_step_response(
        &[
            -1.0,
            -0.9988539581298828,
            0.0011460418701172426,
            1.0011460418701172,
            2.0011460418701175,
            3.0011460418701175,
        ],
        &[
            0.0016226043701171875,
            -0.0010631256103515625,
            0.0010941162109375001,
            0.0,
            0.0,
            -1.0,
        ],
        -f64::MAX,
    );
    assert!(r.is_err(), "{r:?}");
}

/// A step response the fit cannot explain with a positive gain is reported against
/// `step_voltage`, the argument the caller gave, not the internal voltage column.
#[test]
fn step_response_errors_name_step_voltage() {
    let times: Vec<f64> = (0..12).map(|k| 0.25 * k as f64).collect();
    let speeds: Vec<f64> = times.iter().map(|t| -(1.0 - (-t).exp())).collect();
    let err = fit_step_response(&times, &speeds, 1.0).unwrap_err();
    assert!(
        matches!(
            err,
            Error::Invalid {
                name: "step_voltage",
                ..
            }
        ),
        "{err:?}"
    );
}
