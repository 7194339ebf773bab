//! Tests of `diffdrive::motor` (notes §2) against closed forms.

use diffdrive::integrate::{RK4_STABILITY_BOUND, integrate_fixed};
use diffdrive::motor::{DcMotor, DcMotorParams, FirstOrderMotor, WheelAssembly};
use diffdrive::{Dynamics, Error, Exact, ExactStep, Input, Rk4, State};
use proptest::prelude::*;

fn preset() -> DcMotor {
    DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap()
}

/// ω(t) = ω∞ + (ω0 − ω∞) exp(−λ t), ω∞ = (g/λ) u: the closed form of ω̇ = −λω + g u.
fn first_order_response(lambda: f64, gain: f64, input: f64, w0: f64, t: f64) -> f64 {
    let w_inf = gain / lambda * input;
    w_inf + (w0 - w_inf) * (-lambda * t).exp()
}

#[test]
fn k1_k2_match_the_hand_computed_values_of_eq_8() {
    let m = preset();
    // Preset: R = 2, K_i = K_s = 0.01, k_g = 19, J_m = 1e-6, J_L = 4.605e-4.
    let j = 4.605e-4 + 19.0 * 19.0 * 1e-6;
    assert!((m.total_inertia() - 8.215e-4).abs() < 1e-16);
    let k1 = 19.0 * 0.01 / (2.0 * j);
    let k2 = 361.0 * 0.01 * 0.01 / (2.0 * j);
    assert!((m.k1() - k1).abs() < 1e-12 * k1);
    assert!((m.k2() - k2).abs() < 1e-12 * k2);
    assert_eq!(m.decay_rate(), m.k2());
    assert!((m.time_constant() - 1.0 / k2).abs() < 1e-15);
    assert!((m.dc_gain() - 1.0 / 0.19).abs() < 1e-12);
    assert!((m.no_load_speed(5.0) - 5.0 / 0.19).abs() < 1e-12);
    assert!((m.stall_current(5.0) - 2.5).abs() < 1e-15);
    assert!((m.stall_torque(5.0) - 19.0 * 0.01 * 2.5).abs() < 1e-15);
    assert!((m.back_emf_per_speed() - 0.19).abs() < 1e-15);
    assert!((m.back_emf(10.0) - 1.9).abs() < 1e-14);
    assert!((m.current(5.0, 10.0) - (5.0 - 1.9) / 2.0).abs() < 1e-15);
    let tf = m.transfer_function();
    assert_eq!(tf.numerator, [m.k1()]);
    assert_eq!(tf.denominator, [1.0, m.k2()]);
    // Time constant of tens of ms, as the preset promises.
    assert!(
        (0.04..0.05).contains(&m.time_constant()),
        "{}",
        m.time_constant()
    );
}

#[test]
fn exact_step_matches_the_step_response_to_rounding() {
    let m = preset();
    let (e, dt, n) = (5.0, 1e-3, 200);
    let t = dt * n as f64;
    let reference = m.k1() / m.k2() * e * (1.0 - (-m.k2() * t).exp());
    let exact = integrate_fixed(Exact, &m, &State::<1>::zeros(), &Input::<1>::new(e), dt, n)[0];
    assert!(
        (exact - reference).abs() < 1e-12 * reference,
        "exact {exact} vs {reference}"
    );
    let zoh = m.zoh_coefficients(dt).unwrap();
    assert!((zoh.a - (-m.k2() * dt).exp()).abs() < 1e-15);
    assert!((zoh.b - m.k1() / m.k2() * (1.0 - zoh.a)).abs() < 1e-14 * zoh.b);
}

#[test]
fn rk4_matches_the_step_response_with_fourth_order_error() {
    let m = preset();
    let (e, t) = (5.0, 0.2);
    let reference = m.k1() / m.k2() * e * (1.0 - (-m.k2() * t).exp());
    let err = |n: usize| {
        let w = integrate_fixed(
            Rk4,
            &m,
            &State::<1>::zeros(),
            &Input::<1>::new(e),
            t / n as f64,
            n,
        )[0];
        (w - reference).abs()
    };
    // dt = 1 ms (k2 dt ≈ 0.022): relative error below 1e-9.
    assert!(err(200) < 1e-9 * reference, "rk4 error {}", err(200));
    let slope = (err(50) / err(100)).log2();
    assert!((3.8..4.2).contains(&slope), "rk4 order {slope}");
}

#[test]
fn viscous_friction_adds_beta_over_j_to_the_decay_rate() {
    let beta = 2e-3;
    let m = DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(beta)).unwrap();
    let lambda = m.k2() + beta / m.total_inertia();
    assert!((m.decay_rate() - lambda).abs() < 1e-12 * lambda);
    assert!((m.dc_gain() - m.k1() / lambda).abs() < 1e-12);
    assert!((m.rk4_stability_limit() - RK4_STABILITY_BOUND / lambda).abs() < 1e-15);
    let fo = m.first_order();
    assert_eq!((fo.k1(), fo.k2()), (m.k1(), m.decay_rate()));
    let (w0, e, t) = (3.0, 4.0, 0.07);
    let w = m.exact_step(&State::<1>::new(w0), &Input::<1>::new(e), t)[0];
    let reference = first_order_response(lambda, m.k1(), e, w0, t);
    assert!((w - reference).abs() < 1e-12 * reference.abs());
    // At the no-load speed the gear-head torque balances friction exactly.
    let wn = m.no_load_speed(e);
    assert!((m.torque_at_speed(e, wn) - beta * wn).abs() < 1e-12);
}

#[test]
fn current_input_model_is_eq_8_with_the_current_of_kirchhoffs_law() {
    let beta = 1e-3;
    let m = DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(beta)).unwrap();
    let c = m.current_driven();
    let j = m.total_inertia();
    assert!((c.current_gain() - 19.0 * 0.01 / j).abs() < 1e-12);
    assert!((c.friction_rate() - beta / j).abs() < 1e-15);
    for &(w, e) in &[(0.0, 5.0), (12.0, 3.0), (-7.0, -1.5)] {
        let i = m.current(e, w);
        let by_current = c.derivative(&State::<1>::new(w), &Input::<1>::new(i))[0];
        let by_voltage = m.derivative(&State::<1>::new(w), &Input::<1>::new(e))[0];
        assert!((by_current - by_voltage).abs() < 1e-10 * by_voltage.abs().max(1.0));
    }
    let (w0, i, t) = (2.0, 0.3, 0.5);
    let exact = c.exact_step(&State::<1>::new(w0), &Input::<1>::new(i), t)[0];
    let reference = first_order_response(beta / j, c.current_gain(), i, w0, t);
    assert!((exact - reference).abs() < 1e-12 * reference);
}

#[test]
fn frictionless_current_input_is_an_integrator() {
    let c = preset().current_driven();
    let (w0, i, t) = (1.0, 0.2, 0.3);
    let reference = w0 + c.current_gain() * i * t;
    let x0 = State::<1>::new(w0);
    let u = Input::<1>::new(i);
    let exact = c.exact_step(&x0, &u, t)[0];
    let rk4 = integrate_fixed(Rk4, &c, &x0, &u, t / 10.0, 10)[0];
    assert!((exact - reference).abs() < 1e-13 * reference);
    assert!((rk4 - reference).abs() < 1e-13 * reference);
    assert_eq!(c.rk4_stability_limit(), f64::INFINITY);
    assert_eq!(c.zoh_coefficients(t).unwrap().b, c.current_gain() * t);
}

#[test]
fn rk4_stability_limit_separates_decay_from_blow_up() {
    let m = preset();
    let limit = m.rk4_stability_limit();
    let run = |dt: f64| {
        integrate_fixed(
            Rk4,
            &m,
            &State::<1>::new(1.0),
            &Input::<1>::new(0.0),
            dt,
            2000,
        )[0]
        .abs()
    };
    assert!(run(0.99 * limit) < 1.0);
    assert!(run(1.01 * limit) > 1.0);
    assert_eq!(m.check_rk4_step(0.99 * limit), Ok(0.99 * limit));
    assert!(matches!(
        m.check_rk4_step(1.01 * limit),
        Err(Error::StepTooLarge { method: "rk4", .. })
    ));
    assert!(matches!(
        m.check_rk4_step(-1.0),
        Err(Error::NotPositive { name: "dt", .. })
    ));
}

#[test]
fn wheel_inertias_follow_the_notes_formulas() {
    let w = WheelAssembly::new(0.05, 0.08, 1.2, 0.012, 0.035).unwrap();
    let hub = 0.05 * 0.012f64.powi(2) / 2.0;
    let wheel = 0.08 * (0.012f64.powi(2) + 0.035f64.powi(2)) / 2.0;
    let robot = 1.2 * 0.035f64.powi(2) / 2.0;
    assert!((w.hub_inertia() - hub).abs() < 1e-18);
    assert!((w.wheel_inertia() - wheel).abs() < 1e-18);
    assert!((w.robot_inertia() - robot).abs() < 1e-18);
    assert!((w.load_inertia() - (hub + wheel + robot)).abs() < 1e-18);
    assert!((w.wheel_inertia_without_robot() - (hub + wheel)).abs() < 1e-18);
    assert!(WheelAssembly::new(0.0, 0.0, 0.0, 0.03, 0.03).is_ok());
}

#[test]
fn motor_constructor_rejects_each_bad_field_by_name() {
    type Set = fn(&mut DcMotorParams, f64);
    let fields: [(&str, Set, bool); 7] = [
        ("resistance", |p, v| p.resistance = v, true),
        ("torque_constant", |p, v| p.torque_constant = v, true),
        ("speed_constant", |p, v| p.speed_constant = v, true),
        ("gear_ratio", |p, v| p.gear_ratio = v, true),
        ("rotor_inertia", |p, v| p.rotor_inertia = v, false),
        ("load_inertia", |p, v| p.load_inertia = v, false),
        ("viscous_friction", |p, v| p.viscous_friction = v, false),
    ];
    for (field, set, strictly_positive) in fields {
        let with = |v: f64| {
            let mut p = DcMotorParams::illustrative_soccer();
            set(&mut p, v);
            DcMotor::new(p)
        };
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(
                matches!(with(bad), Err(Error::NotFinite { name, .. }) if name == field),
                "{field} = {bad}"
            );
        }
        if strictly_positive {
            for bad in [0.0, -1.0] {
                assert!(
                    matches!(with(bad), Err(Error::NotPositive { name, .. }) if name == field),
                    "{field} = {bad}"
                );
            }
        } else {
            assert!(
                matches!(with(-1e-9), Err(Error::Negative { name, .. }) if name == field),
                "{field} < 0"
            );
            assert!(with(0.0).is_ok(), "{field} = 0 is allowed");
        }
    }
    let no_inertia = DcMotorParams::illustrative_soccer().with_load_inertia(0.0);
    let no_inertia = DcMotorParams {
        rotor_inertia: 0.0,
        ..no_inertia
    };
    assert!(matches!(
        DcMotor::new(no_inertia),
        Err(Error::Invalid {
            name: "load_inertia",
            ..
        })
    ));
}

#[test]
fn other_constructors_reject_bad_values_by_name() {
    for (k1, k2, name) in [
        (f64::NAN, 1.0, "k1"),
        (0.0, 1.0, "k1"),
        (1.0, -2.0, "k2"),
        (1.0, f64::INFINITY, "k2"),
    ] {
        let e = FirstOrderMotor::new(k1, k2).unwrap_err();
        assert!(
            matches!(e, Error::NotFinite { name: n, .. } | Error::NotPositive { name: n, .. } if n == name),
            "{e}"
        );
    }
    let good = [0.01, 0.02, 1.0, 0.01, 0.03];
    let names = [
        "hub_mass",
        "wheel_mass",
        "robot_mass",
        "inner_radius",
        "outer_radius",
    ];
    let build = |a: [f64; 5]| WheelAssembly::new(a[0], a[1], a[2], a[3], a[4]);
    for (i, name) in names.iter().enumerate() {
        let mut a = good;
        a[i] = f64::NAN;
        assert!(matches!(build(a), Err(Error::NotFinite { name: n, .. }) if n == *name));
        a[i] = -1.0;
        let e = build(a).unwrap_err();
        if i < 3 {
            assert!(
                matches!(e, Error::Negative { name: n, .. } if n == *name),
                "{e}"
            );
        } else {
            assert!(
                matches!(e, Error::NotPositive { name: n, .. } if n == *name),
                "{e}"
            );
        }
    }
    assert!(matches!(
        build([0.01, 0.02, 1.0, 0.04, 0.03]),
        Err(Error::Invalid {
            name: "inner_radius",
            ..
        })
    ));
    assert!(matches!(
        preset().zoh_coefficients(0.0),
        Err(Error::NotPositive { name: "dt", .. })
    ));
}

proptest! {
    #[test]
    fn two_exact_steps_of_dt_equal_one_of_2dt(
        w0 in -100.0..100.0f64,
        e in -12.0..12.0f64,
        dt in 1e-5..0.5f64,
        beta in 0.0..1e-2f64,
    ) {
        let m = DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(beta)).unwrap();
        let x = State::<1>::new(w0);
        let u = Input::<1>::new(e);
        let twice = m.exact_step(&m.exact_step(&x, &u, dt), &u, dt)[0];
        let once = m.exact_step(&x, &u, 2.0 * dt)[0];
        prop_assert!((twice - once).abs() <= 1e-12 * (1.0 + w0.abs() + m.no_load_speed(e).abs()));
    }

    #[test]
    fn torque_speed_line_runs_from_stall_to_free_speed(
        e in -12.0..12.0f64,
        w in -100.0..100.0f64,
        k_g in 1.0..100.0f64,
    ) {
        let p = DcMotorParams { gear_ratio: k_g, ..DcMotorParams::illustrative_soccer() };
        let m = DcMotor::new(p).unwrap();
        prop_assert!((m.torque_at_speed(e, 0.0) - m.stall_torque(e)).abs() <= 1e-15 * (1.0 + m.stall_torque(e).abs()));
        prop_assert!(m.torque_at_speed(e, m.no_load_speed(e)).abs() <= 1e-12 * (1.0 + m.stall_torque(e).abs()));
        // A straight line: the torque at w interpolates the two endpoints.
        let wn = m.no_load_speed(e);
        if wn != 0.0 {
            let line = m.stall_torque(e) * (1.0 - w / wn);
            prop_assert!((m.torque_at_speed(e, w) - line).abs() <= 1e-9 * (1.0 + line.abs()));
        }
    }
}

/// Issue 11, item 5: a parameter whose derived constants are not finite is refused,
/// naming the parameter given (it used to name the derived `k1`).
#[test]
fn derived_constants_that_overflow_name_the_parameter_given() {
    let base = DcMotorParams::illustrative_soccer();
    let cases = [
        (
            DcMotorParams {
                resistance: 5e-324,
                ..base
            },
            "resistance",
        ),
        (
            DcMotorParams {
                torque_constant: 1e308,
                ..base
            },
            "torque_constant",
        ),
        (
            DcMotorParams {
                speed_constant: 1e300,
                gear_ratio: 1e10,
                ..base
            },
            "speed_constant",
        ),
    ];
    for (params, name) in cases {
        match DcMotor::new(params) {
            Err(Error::Invalid {
                name: got, rule, ..
            }) => {
                assert_eq!(got, name, "{rule}");
                assert!(rule.contains("derived"), "{rule}");
            }
            other => panic!("{name}: expected Invalid naming it, got {other:?}"),
        }
    }
    // Extreme but representable constants are still accepted.
    let m = DcMotor::new(DcMotorParams {
        resistance: 1e-100,
        ..base
    })
    .unwrap();
    assert!(m.k1().is_finite() && m.k2().is_finite());
}
