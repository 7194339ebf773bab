//! Tests of `diffdrive::pwm` (notes §3).

use diffdrive::motor::{DcMotor, DcMotorParams};
use diffdrive::pwm::{PwmDriver, PwmMotor, SwitchedPwm};
use diffdrive::{Dynamics, Error, ExactStep, Input, State};
use proptest::prelude::*;

const SUPPLY: f64 = 5.0;

fn motor(beta: f64) -> DcMotor {
    DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(beta)).unwrap()
}

/// Supply 5 V, `K_s k_g = 0.19` V·s/rad (the preset motor).
fn driver() -> PwmDriver {
    PwmDriver::for_motor(&motor(0.0), SUPPLY).unwrap()
}

#[test]
fn inverse_round_trips_on_both_branches_and_is_negative_below_the_back_emf() {
    let d = driver();
    let speed = 10.0; // e_emf = 1.9 V
    // Above e_emf: s = +1, |d| = 100 (4 − 1.9)/(5 − 1.9).
    let up = d.duty_cycle(4.0, speed).unwrap();
    assert!((up.duty - 100.0 * 2.1 / 3.1).abs() < 1e-12 && !up.saturated);
    // Below e_emf: s = −1, |d| = 100 (1 − 1.9)/(−5 − 1.9); the notes' formula gives +|d|.
    let down = d.duty_cycle(1.0, speed).unwrap();
    assert!((down.duty + 100.0 * 0.9 / 6.9).abs() < 1e-12 && !down.saturated);
    for e in [4.0, 1.0, -3.0, -5.0, 5.0] {
        let duty = d.duty_cycle(e, speed).unwrap().duty;
        let back = d.average_voltage(duty, speed).unwrap();
        assert!((back - e).abs() < 1e-12, "e = {e}: f(g) = {back}");
    }
    assert_eq!(d.duty_cycle(1.9, speed).unwrap().duty, 0.0);
    assert!(d.duty_cycle(1.8, speed).unwrap().duty < 0.0);
}

#[test]
fn average_voltage_matches_the_notes_formula() {
    let d = driver();
    for &(duty, w) in &[(50.0, 10.0), (-30.0, 4.0), (0.0, -7.0), (100.0, 3.0)] {
        let reference = 5.0 * duty / 100.0 + 0.19 * w * (1.0 - f64::abs(duty) / 100.0);
        assert!((d.average_voltage(duty, w).unwrap() - reference).abs() < 1e-12);
    }
}

#[test]
fn requests_beyond_the_supply_saturate_and_say_so() {
    let d = driver();
    let high = d.duty_cycle(6.0, 10.0).unwrap();
    assert_eq!((high.duty, high.saturated), (100.0, true));
    let low = d.duty_cycle(-7.0, 10.0).unwrap();
    assert_eq!((low.duty, low.saturated), (-100.0, true));
    assert_eq!(
        d.duty_cycle_strict(6.0, 10.0),
        Err(Error::Saturated {
            name: "voltage",
            value: 6.0,
            limit: 5.0
        })
    );
    assert!(matches!(
        d.duty_cycle_strict(-7.0, 10.0),
        Err(Error::Saturated { limit: 5.0, .. })
    ));
    assert!((d.duty_cycle_strict(4.0, 10.0).unwrap() - 100.0 * 2.1 / 3.1).abs() < 1e-12);
}

#[test]
fn back_emf_above_the_supply_widens_the_reachable_range_to_coasting() {
    let d = driver();
    let speed = 40.0; // e_emf = 7.6 V > V_s
    assert_eq!(
        d.achievable_voltage_range(speed).unwrap(),
        (-5.0, 0.19 * 40.0)
    );
    let between = d.duty_cycle(6.0, speed).unwrap();
    assert!(!between.saturated && between.duty < 0.0);
    assert!((d.average_voltage(between.duty, speed).unwrap() - 6.0).abs() < 1e-12);
    // Beyond e_emf the nearest reachable voltage is coasting, not full duty.
    let beyond = d.duty_cycle(8.0, speed).unwrap();
    assert_eq!((beyond.duty, beyond.saturated), (0.0, true));
    assert!(matches!(
        d.duty_cycle_strict(8.0, speed),
        Err(Error::Saturated { limit, .. }) if (limit - 7.6).abs() < 1e-12
    ));
    let reverse = d.duty_cycle(-6.0, speed).unwrap();
    assert_eq!((reverse.duty, reverse.saturated), (-100.0, true));
}

#[test]
fn bad_inputs_are_rejected_by_name() {
    let d = driver();
    for (duty, speed, name) in [
        (101.0, 0.0, "duty"),
        (-100.5, 0.0, "duty"),
        (f64::NAN, 0.0, "duty"),
        (10.0, f64::INFINITY, "speed"),
    ] {
        let e = d.average_voltage(duty, speed).unwrap_err();
        assert!(
            matches!(e, Error::OutOfRange { name: n, .. } | Error::NotFinite { name: n, .. } if n == name),
            "{e}"
        );
    }
    assert!(matches!(
        d.duty_cycle(f64::NAN, 0.0),
        Err(Error::NotFinite {
            name: "voltage",
            ..
        })
    ));
    assert!(matches!(
        d.duty_cycle(1.0, f64::NAN),
        Err(Error::NotFinite { name: "speed", .. })
    ));
    assert!(matches!(
        d.duty_cycle_strict(f64::INFINITY, 0.0),
        Err(Error::NotFinite {
            name: "voltage",
            ..
        })
    ));
    assert!(matches!(
        PwmDriver::new(0.0, 0.19),
        Err(Error::NotPositive {
            name: "supply_voltage",
            ..
        })
    ));
    assert!(matches!(
        PwmDriver::new(5.0, f64::NAN),
        Err(Error::NotFinite {
            name: "back_emf_per_speed",
            ..
        })
    ));
    assert!(matches!(
        PwmDriver::new(5.0, -0.1),
        Err(Error::NotPositive {
            name: "back_emf_per_speed",
            ..
        })
    ));
    assert!(matches!(
        PwmMotor::new(motor(0.0), -5.0),
        Err(Error::NotPositive {
            name: "supply_voltage",
            ..
        })
    ));
    for (t1, t2, name) in [
        (0.0, 1e-3, "command_period"),
        (1e-2, f64::NAN, "switching_period"),
        (1e-2, 2e-2, "switching_period"),
        (1e-2, 3e-3, "switching_period"),
        (1.0, 1e-8, "switching_period"),
    ] {
        let e = SwitchedPwm::new(t1, t2).unwrap_err();
        assert!(
            matches!(e, Error::NotPositive { name: n, .. } | Error::NotFinite { name: n, .. } | Error::Invalid { name: n, .. } if n == name),
            "{t1}, {t2}: {e}"
        );
    }
    // A back-EMF that overflows is refused rather than turned into a NaN duty.
    let stiff = PwmDriver::new(5.0, 1e10).unwrap();
    assert!(matches!(
        stiff.duty_cycle(1.0, 1e300),
        Err(Error::Invalid { name: "speed", .. })
    ));
    assert!(matches!(
        stiff.average_voltage(50.0, -1e300),
        Err(Error::Invalid { name: "speed", .. })
    ));
    let pwm = SwitchedPwm::new(1e-2, 1e-3).unwrap();
    assert_eq!(pwm.pulses_per_command(), 10);
    let drive = PwmMotor::new(motor(0.0), SUPPLY).unwrap();
    assert!(matches!(
        pwm.switched_response(&drive, 0.0, &[10.0, 120.0]),
        Err(Error::OutOfRange { name: "duties", .. })
    ));
    assert!(matches!(
        pwm.averaged_response(&drive, f64::NAN, &[10.0]),
        Err(Error::NotFinite {
            name: "initial_speed",
            ..
        })
    ));
}

#[test]
fn averaged_model_is_the_motor_fed_the_average_voltage() {
    let beta = 1e-3;
    let drive = PwmMotor::new(motor(beta), SUPPLY).unwrap();
    let m = drive.motor();
    for &(w, duty) in &[(0.0, 40.0), (12.0, -60.0), (-5.0, 0.0), (30.0, 100.0)] {
        let e = drive.driver().average_voltage(duty, w).unwrap();
        let expected = m.derivative(&State::<1>::new(w), &Input::<1>::new(e))[0];
        let got = drive.derivative(&State::<1>::new(w), &Input::<1>::new(duty))[0];
        assert!(
            (got - expected).abs() < 1e-10 * expected.abs().max(1.0),
            "{w}, {duty}"
        );
    }
    // Steady speed: k1 V_s (d/100) / (k2 |d|/100 + β/J), reached by the exact step.
    let duty = 40.0;
    let reference = m.k1() * SUPPLY * 0.4 / (m.k2() * 0.4 + beta / m.total_inertia());
    assert!((drive.steady_speed(duty).unwrap() - reference).abs() < 1e-12 * reference);
    let w = drive.exact_step(&State::<1>::new(0.0), &Input::<1>::new(duty), 10.0)[0];
    assert!((w - reference).abs() < 1e-9 * reference);
    // Without friction every non-zero duty settles at the no-load speed V_s/(K_s k_g).
    let ideal = PwmMotor::new(motor(0.0), SUPPLY).unwrap();
    for duty in [5.0, 50.0, -70.0] {
        let s = ideal.steady_speed(duty).unwrap();
        assert!((s - f64::signum(duty) * SUPPLY / 0.19).abs() < 1e-12);
    }
    assert_eq!(ideal.steady_speed(0.0).unwrap(), 0.0);
}

#[test]
fn full_and_zero_duty_switched_equal_averaged_exactly() {
    for beta in [0.0, 2e-3] {
        let drive = PwmMotor::new(motor(beta), SUPPLY).unwrap();
        let pwm = SwitchedPwm::new(1e-2, 1e-3).unwrap();
        let duties = [100.0, 100.0, 0.0, -100.0, 0.0];
        let sw = pwm.switched_response(&drive, 1.0, &duties).unwrap();
        let av = pwm.averaged_response(&drive, 1.0, &duties).unwrap();
        // And both equal the motor with the terminal voltage ±V_s or coasting.
        let m = drive.motor();
        let mut w = 1.0;
        for (k, &duty) in duties.iter().enumerate() {
            w = if duty == 0.0 {
                w * (-m.friction_rate() * 1e-2).exp()
            } else {
                m.exact_step(
                    &State::<1>::new(w),
                    &Input::<1>::new(SUPPLY * duty / 100.0),
                    1e-2,
                )[0]
            };
            assert!(
                (sw[k + 1] - w).abs() < 1e-11 * w.abs().max(1.0),
                "switched, β = {beta}"
            );
            assert!(
                (av[k + 1] - w).abs() < 1e-11 * w.abs().max(1.0),
                "averaged, β = {beta}"
            );
        }
    }
}

fn varied_duties() -> Vec<f64> {
    (0..40)
        .map(|k| 70.0 * (0.3 * k as f64).sin() + 20.0)
        .collect()
}

/// Max |switched − averaged| over every switching instant, the averaged speed
/// at each instant taken by the exact step from its command's start.
fn ripple_error(beta: f64, pulses: usize) -> f64 {
    let drive = PwmMotor::new(motor(beta), SUPPLY).unwrap();
    let t1 = 1e-2;
    let pwm = SwitchedPwm::new(t1, t1 / pulses as f64).unwrap();
    let duties = varied_duties();
    let edges = pwm.switched_edges(&drive, 0.0, &duties).unwrap();
    let av = pwm.averaged_response(&drive, 0.0, &duties).unwrap();
    assert_eq!(edges.len(), 2 * pulses * duties.len() + 1);
    edges[1..]
        .iter()
        .enumerate()
        .map(|(i, &(t, w))| {
            let k = i / (2 * pulses);
            let since = t - k as f64 * t1;
            let reference =
                drive.exact_step(&State::<1>::new(av[k]), &Input::<1>::new(duties[k]), since)[0];
            (w - reference).abs()
        })
        .fold(0.0, f64::max)
}

/// Max |switched − averaged| over the command boundaries only.
fn boundary_error(beta: f64, pulses: usize) -> f64 {
    let drive = PwmMotor::new(motor(beta), SUPPLY).unwrap();
    let pwm = SwitchedPwm::new(1e-2, 1e-2 / pulses as f64).unwrap();
    let duties = varied_duties();
    let sw = pwm.switched_response(&drive, 0.0, &duties).unwrap();
    let av = pwm.averaged_response(&drive, 0.0, &duties).unwrap();
    sw.iter()
        .zip(&av)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn switched_response_converges_to_averaged_linearly_in_t2() {
    for beta in [0.0, 2e-3] {
        let errors: Vec<f64> = [4, 8, 16, 32, 64]
            .iter()
            .map(|&n| ripple_error(beta, n))
            .collect();
        for pair in errors.windows(2) {
            let ratio = pair[0] / pair[1];
            assert!((1.8..2.2).contains(&ratio), "β = {beta}: errors {errors:?}");
        }
        // At T2 = T1/64 the speeds (up to ≈ 26 rad/s) agree to better than 0.1 rad/s.
        assert!(errors[4] < 0.1, "{errors:?}");
    }
}

#[test]
fn without_friction_command_boundaries_match_exactly_and_with_it_they_converge() {
    for n in [1, 4, 64] {
        let e = boundary_error(0.0, n);
        assert!(e < 1e-12, "β = 0, n = {n}: {e}");
    }
    let errors: Vec<f64> = [4, 8, 16, 32]
        .iter()
        .map(|&n| boundary_error(5e-3, n))
        .collect();
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((1.8..2.2).contains(&ratio), "boundary errors {errors:?}");
    }
}

#[test]
fn edges_contain_the_per_command_samples() {
    let drive = PwmMotor::new(motor(1e-3), SUPPLY).unwrap();
    let pwm = SwitchedPwm::new(1e-2, 2.5e-3).unwrap();
    let duties = [30.0, -60.0, 90.0];
    let edges = pwm.switched_edges(&drive, 2.0, &duties).unwrap();
    let coarse = pwm.switched_response(&drive, 2.0, &duties).unwrap();
    assert_eq!(edges.len(), 2 * 3 * 4 + 1);
    for (k, &w) in coarse.iter().enumerate() {
        assert_eq!(edges[8 * k], (k as f64 * 1e-2, w));
    }
    // First on part of the first pulse: 30 % of 2.5 ms.
    assert!((edges[1].0 - 0.3 * 2.5e-3).abs() < 1e-18);
}

proptest! {
    #[test]
    fn round_trip_f_of_g_is_identity_within_the_supply(
        e in -SUPPLY..=SUPPLY,
        speed in -60.0..60.0f64,
    ) {
        let d = driver();
        let cmd = d.duty_cycle(e, speed).unwrap();
        prop_assert!(!cmd.saturated);
        prop_assert!(cmd.duty.abs() <= 100.0);
        let e_emf = 0.19 * speed;
        prop_assert!(cmd.duty == 0.0 || cmd.duty.signum() == (e - e_emf).signum());
        let back = d.average_voltage(cmd.duty, speed).unwrap();
        prop_assert!((back - e).abs() <= 1e-12 * (1.0 + e_emf.abs()), "f(g) = {back}, e = {e}");
        prop_assert_eq!(d.duty_cycle_strict(e, speed).unwrap(), cmd.duty);
    }

    #[test]
    fn g_of_f_is_identity_while_back_emf_is_below_supply(
        duty in -100.0..=100.0f64,
        speed in -26.0..26.0f64,
    ) {
        let d = driver();
        let e = d.average_voltage(duty, speed).unwrap();
        let back = d.duty_cycle(e, speed).unwrap();
        prop_assert!((back.duty - duty).abs() <= 1e-9, "g(f) = {}, d = {duty}", back.duty);
    }
}

/// Issue 11, item 11: `g(e, ω)` against a brute-force search over the duty, in every
/// regime and in particular with the back-EMF beyond the supply, where voltages
/// between `V_s` and `e_emf` are produced by two duties (one of each sign). The
/// documented one is returned (sign of `e − e_emf`, the smaller magnitude), a
/// reachable request is never flagged saturated, and an unreachable one is, with the
/// nearest achievable voltage.
#[test]
fn inverse_matches_a_brute_force_search_over_the_duty() {
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut uniform = move |lo: f64, hi: f64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * (state >> 11) as f64 / (1u64 << 53) as f64
    };
    const GRID: usize = 20_000;
    let mut two_duty_cases = 0;
    for case in 0..300 {
        let supply = uniform(1.0, 24.0);
        let kappa = uniform(0.01, 0.5);
        // Half the cases with |e_emf| > V_s (the shaft driven from outside).
        let emf_over_supply = if case % 2 == 0 {
            uniform(-0.99, 0.99)
        } else {
            uniform(1.01, 4.0) * if case % 4 == 1 { 1.0 } else { -1.0 }
        };
        let speed = emf_over_supply * supply / kappa;
        let emf = kappa * speed;
        let voltage = uniform(-1.5, 1.5) * supply.max(emf.abs());
        let driver = PwmDriver::new(supply, kappa).unwrap();
        let f = |d: f64| driver.average_voltage(d, speed).unwrap();
        // Brute force: every duty of the grid, its residual, the achievable range.
        let duties = (0..=GRID).map(|i| -100.0 + 200.0 * i as f64 / GRID as f64);
        let (mut low, mut high, mut nearest) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY);
        let mut solutions = Vec::new();
        let slope = (supply + emf.abs()) / 100.0; // |df/dd| bound
        let step = 200.0 / GRID as f64;
        for d in duties {
            let e = f(d);
            low = low.min(e);
            high = high.max(e);
            nearest = nearest.min((e - voltage).abs());
            if (e - voltage).abs() <= slope * step {
                solutions.push((d, (e - voltage).abs()));
            }
        }
        let command = driver.duty_cycle(voltage, speed).unwrap();
        let reached = f(command.duty);
        let scale = 1e-9 * (supply + emf.abs() + voltage.abs());
        let what = format!(
            "V_s {supply}, e_emf {emf}, e {voltage}: duty {} saturated {}",
            command.duty, command.saturated
        );
        if (low..=high).contains(&voltage) {
            assert!(!command.saturated, "reachable but saturated: {what}");
            assert!(
                (reached - voltage).abs() <= scale,
                "f(g(e)) = {reached}: {what}"
            );
            // Each branch's root: the grid duty of least residual on that side of 0.
            let root = |side: f64| {
                solutions
                    .iter()
                    .filter(|(d, _)| d * side >= 0.0)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(d, _)| *d)
            };
            let roots: Vec<f64> = [root(1.0), root(-1.0)].into_iter().flatten().collect();
            let smallest = roots.iter().map(|d| d.abs()).fold(f64::INFINITY, f64::min);
            assert!(
                command.duty.abs() <= smallest + 2.0 * step,
                "not the smallest |d| of the roots {roots:?}: {what}"
            );
            assert!(
                command.duty == 0.0 || command.duty.signum() == (voltage - emf).signum(),
                "sign is not that of e − e_emf: {what}"
            );
            let signs = roots.iter().any(|&d| d > step) && roots.iter().any(|&d| d < -step);
            if signs {
                two_duty_cases += 1;
            }
        } else {
            assert!(command.saturated, "unreachable but not saturated: {what}");
            assert!(
                (reached - voltage).abs() <= nearest + scale,
                "not the nearest achievable voltage ({nearest} away): {what}"
            );
        }
    }
    // The regime of the issue (two duties for one voltage) was exercised.
    assert!(two_duty_cases > 10, "{two_duty_cases}");
}
