//! Switched PWM against the averaged model (notes §3).

use diffdrive::Error;
use diffdrive::motor::{DcMotor, DcMotorParams};
use diffdrive::pwm::{PwmMotor, SwitchedPwm};
use diffdrive::pwm_check::{check_pwm, compare_pwm, largest_switching_period};

fn drive(viscous_friction: f64) -> PwmMotor {
    let params = DcMotorParams::illustrative_soccer().with_viscous_friction(viscous_friction);
    PwmMotor::new(DcMotor::new(params).unwrap(), 6.0).unwrap()
}

/// With friction the steady state is a periodic orbit: on for `t_on`,
/// `ω ← a_on ω + b_on`; off, `ω ← a_off ω`. Its fixed point gives the ripple.
#[test]
fn steady_ripple_matches_the_periodic_orbit() {
    let drive = drive(4e-3);
    let m = drive.motor();
    let (t1, t2, duty) = (0.01, 0.002, 50.0);
    let waveform = SwitchedPwm::new(t1, t2).unwrap();
    let check = check_pwm(&drive, &waveform, 0.0, &[duty; 200]).unwrap();
    let (on, off) = (t2 * duty / 100.0, t2 * (1.0 - duty / 100.0));
    let a_on = (-m.decay_rate() * on).exp();
    let b_on = m.k1() * 6.0 * (1.0 - a_on) / m.decay_rate();
    let a_off = (-m.friction_rate() * off).exp();
    let trough = a_off * b_on / (1.0 - a_off * a_on);
    let peak = a_on * trough + b_on;
    assert!(
        ((check.steady_ripple - (peak - trough)) / (peak - trough)).abs() < 1e-9,
        "{check:?}"
    );
    assert!(check.max_error >= 0.5 * check.steady_ripple);
}

#[test]
fn without_friction_the_responses_agree_at_every_pulse_end() {
    let drive = drive(0.0);
    let waveform = SwitchedPwm::new(0.01, 0.001).unwrap();
    let duties = [30.0, 80.0, -40.0, 10.0];
    let c = compare_pwm(&drive, &waveform, 0.0, &duties).unwrap();
    assert_eq!(c.times.len(), 1 + 2 * 10 * duties.len());
    // Every second sample after the first ends a pulse.
    for i in (2..c.times.len()).step_by(2) {
        assert!(
            (c.switched[i] - c.averaged[i]).abs() < 1e-9,
            "t = {}",
            c.times[i]
        );
    }
    let worst = (0..c.times.len())
        .map(|i| (c.switched[i] - c.averaged[i]).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1e-3);
}

#[test]
fn largest_switching_period_meets_the_bound_and_the_next_larger_does_not() {
    let drive = drive(2e-3);
    let t1 = 0.02;
    let duties: Vec<f64> = (0..15).map(|k| if k < 8 { 60.0 } else { -20.0 }).collect();
    let bound = 0.05;
    let best = largest_switching_period(&drive, t1, 0.0, &duties, bound).unwrap();
    assert!(best.max_error <= bound);
    let n = (t1 / best.switching_period).round() as usize;
    assert!(n > 2, "{n}");
    let at = |pulses: usize| {
        let w = SwitchedPwm::new(t1, t1 / pulses as f64).unwrap();
        check_pwm(&drive, &w, 0.0, &duties).unwrap().max_error
    };
    assert!(at(n - 1) > bound);
    if n.is_multiple_of(2) {
        assert!(at(n / 2) > bound, "violated at 2 T2");
    }
    // The error is first order in T2.
    let ratio = at(2 * n) / at(n);
    assert!((ratio - 0.5).abs() < 0.1, "{ratio}");
}

#[test]
fn bad_requests_are_rejected() {
    let drive = drive(0.0);
    let waveform = SwitchedPwm::new(0.01, 0.001).unwrap();
    assert!(matches!(
        check_pwm(&drive, &waveform, 0.0, &[]),
        Err(Error::Shape { name: "duties", .. })
    ));
    assert!(matches!(
        largest_switching_period(&drive, 0.01, 0.0, &[50.0], -1.0),
        Err(Error::NotPositive {
            name: "error_bound",
            ..
        })
    ));
    assert!(matches!(
        check_pwm(&drive, &waveform, 0.0, &[101.0]),
        Err(Error::OutOfRange { name: "duties", .. })
    ));
}

mod pwm_check_example {
    include!("../examples/pwm_check.rs");
    #[test]
    fn example_runs() {
        main().unwrap();
    }
}

/// A bound no switching period can meet is reported against `error_bound` once the
/// search's pulse budget is spent, instead of doubling towards 10⁷ pulses per command
/// for every duty (a fuzzer timeout: seconds per call).
#[test]
fn an_unreachable_bound_is_reported_within_the_search_budget() {
    use diffdrive::pwm_check::MAX_SEARCH_PULSES;
    let drive = drive(0.0);
    let duties = [50.0; 5];
    match largest_switching_period(&drive, 0.01, 0.0, &duties, 1e-96) {
        Err(Error::Invalid {
            name: "error_bound",
            rule,
            ..
        }) => {
            let pulses: usize = rule
                .split("up to ")
                .nth(1)
                .and_then(|r| r.split(' ').next())
                .and_then(|n| n.parse().ok())
                .expect("the rule names the pulses tried");
            assert!(pulses * duties.len() <= MAX_SEARCH_PULSES, "{rule}");
        }
        other => panic!("{other:?}"),
    }
}
