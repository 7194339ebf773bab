//! Tests of `diffdrive::inductive_motor`: every reference is written here — an RK4
//! of the 2×2 circuit at a fine step, the first-order closed form of notes eq. (8),
//! the characteristic polynomial, and a fine-step simulation of the switched circuit.

use diffdrive::inductive_motor::InductiveMotor;
use diffdrive::motor::DcMotorParams;
use diffdrive::{Dynamics, Error, ExactStep, FixedStep, Input, Rk4, State};

fn preset() -> DcMotorParams {
    DcMotorParams::illustrative_soccer()
}

/// The physical constants a test derives its references from: (R, K_e, K_t, J, β).
fn constants(p: &DcMotorParams) -> (f64, f64, f64, f64, f64) {
    let j = p.load_inertia + p.gear_ratio * p.gear_ratio * p.rotor_inertia;
    (
        p.resistance,
        p.speed_constant * p.gear_ratio,
        p.torque_constant * p.gear_ratio,
        j,
        p.viscous_friction,
    )
}

/// The circuit `L di/dt = e − R i − K_e ω`, `J ω̇ = K_t i − β ω`, by classic RK4 at
/// `n` substeps of `t/n`, written out here.
fn fine_rk4(p: &DcMotorParams, l: f64, e: f64, t: f64, x0: [f64; 2], n: usize) -> [f64; 2] {
    let (r, ke, kt, j, beta) = constants(p);
    let f = |x: [f64; 2]| {
        [
            (e - r * x[0] - ke * x[1]) / l,
            (kt * x[0] - beta * x[1]) / j,
        ]
    };
    let h = t / n as f64;
    let mut x = x0;
    for _ in 0..n {
        let k1 = f(x);
        let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
        let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
        let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
        for c in 0..2 {
            x[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
        }
    }
    x
}

#[test]
fn exact_step_matches_a_fine_rk4_for_stiff_underdamped_and_damped_motors() {
    let cases = [
        // The preset with 100 µH: ε ≈ 1e-3, stiff (fast pole ≈ 2e4 1/s).
        (preset(), 100e-6, [0.0, 0.0], 6.0, 2e-3),
        // With friction and a start away from rest, a long step (fast mode gone).
        (
            preset().with_viscous_friction(2e-4),
            1e-3,
            [1.5, 20.0],
            -3.0,
            0.05,
        ),
        // 0.2 H: ε ≈ 2.2, complex poles (the speed overshoots).
        (preset(), 0.2, [0.0, 5.0], 4.0, 0.08),
    ];
    for (p, l, x0, e, dt) in cases {
        let m = InductiveMotor::new(p, l).unwrap();
        // Fine enough that RK4's own error is far below the tolerance.
        let n = (dt
            / (0.01
                * m.electrical_time_constant()
                    .min(m.mechanical_time_constant())))
        .ceil() as usize;
        let reference = fine_rk4(&p, l, e, dt, x0, n.max(1000));
        let exact = m.exact_step(&State::<2>::new(x0[0], x0[1]), &Input::<1>::new(e), dt);
        let by_response = m.step_response(e, dt, (x0[0], x0[1])).unwrap();
        for c in 0..2 {
            let scale = reference[c].abs().max(1.0);
            assert!(
                (exact[c] - reference[c]).abs() <= 1e-10 * scale,
                "L = {l}, component {c}: exact {} vs fine RK4 {}",
                exact[c],
                reference[c]
            );
        }
        assert_eq!((exact[0], exact[1]), by_response);
    }
}

#[test]
fn the_underdamped_case_has_complex_poles_and_overshoots() {
    let m = InductiveMotor::new(preset(), 0.2).unwrap();
    assert!(!m.has_real_poles() && m.time_constant_ratio() > 0.25);
    let steady = m.steady_state(4.0).1;
    let peak = (1..400)
        .map(|k| m.step_response(4.0, 1e-3 * k as f64, (0.0, 0.0)).unwrap().1)
        .fold(f64::MIN, f64::max);
    assert!(peak > 1.05 * steady, "peak {peak} vs steady {steady}");
}

#[test]
fn poles_are_the_roots_of_the_characteristic_polynomial() {
    for (p, l) in [
        (preset(), 100e-6),
        (preset().with_viscous_friction(1e-3), 3e-3),
        (preset(), 0.2),
    ] {
        let (r, ke, kt, j, beta) = constants(&p);
        let m = InductiveMotor::new(p, l).unwrap();
        // λ² + (R/L + β/J) λ + (R β + K_e K_t)/(L J) = 0, in complex arithmetic.
        let (b, c) = (r / l + beta / j, (r * beta + ke * kt) / (l * j));
        for (re, im) in m.poles() {
            let (sq_re, sq_im) = (re * re - im * im, 2.0 * re * im);
            let (res_re, res_im) = (sq_re + b * re + c, sq_im + b * im);
            assert!(res_re.hypot(res_im) <= 1e-12 * c, "residual at L = {l}");
        }
        let [fast, slow] = m.poles();
        assert!(fast.0.hypot(fast.1) >= slow.0.hypot(slow.1));
    }
}

#[test]
fn poles_turn_complex_at_a_time_constant_ratio_of_one_quarter_without_friction() {
    // Without friction ε = τ_e/τ_m = (L/R)·k2, so ε = 1/4 at L = R/(4 k2).
    let (r, ke, kt, j, _) = constants(&preset());
    let k2 = ke * kt / (r * j);
    let critical = r / (4.0 * k2);
    let below = InductiveMotor::new(preset(), critical * (1.0 - 1e-6)).unwrap();
    let above = InductiveMotor::new(preset(), critical * (1.0 + 1e-6)).unwrap();
    assert!(below.has_real_poles() && !above.has_real_poles());
    assert!((below.time_constant_ratio() - 0.25).abs() < 1e-6);
}

/// The first-order model's step from rest, written from eq. (8): `ω = (k1/k2) e (1 − e^{−k2 t})`.
fn first_order_speed(p: &DcMotorParams, e: f64, t: f64) -> f64 {
    let (r, ke, kt, j, _) = constants(p);
    let (k1, k2) = (kt / (r * j), ke * kt / (r * j));
    k1 / k2 * e * (1.0 - (-k2 * t).exp())
}

#[test]
fn converges_to_the_first_order_model_at_first_order_in_the_inductance() {
    // The largest gap between the two step responses from rest, over a grid fine
    // enough for the electrical transient, divided by the final speed: ε to leading
    // order (see the module docs), so it falls tenfold with L.
    let e = 6.0;
    let steady = first_order_speed(&preset(), e, f64::INFINITY);
    let gap = |l: f64| {
        let m = InductiveMotor::new(preset(), l).unwrap();
        let tau_e = m.electrical_time_constant();
        let times = (1..=4000)
            .map(|k| tau_e * 0.01 * k as f64)
            .chain((1..=2000).map(|k| m.mechanical_time_constant() * 5e-3 * k as f64));
        let worst = times
            .map(|t| {
                let w2 = m.step_response(e, t, (0.0, 0.0)).unwrap().1;
                (first_order_speed(&preset(), e, t) - w2).abs()
            })
            .fold(0.0, f64::max);
        (worst / steady, m.time_constant_ratio())
    };
    // The next term is O(ε ln(1/ε)) (1e-3 allows for the time grid).
    let next_order = |eps: f64| 2.0 * eps * (1.0 / eps).ln() + 1e-3;
    let mut previous: Option<(f64, f64)> = None;
    for l in [1e-3, 1e-4, 1e-5, 1e-6] {
        let (g, eps) = gap(l);
        assert!(
            (g / eps - 1.0).abs() < next_order(eps),
            "L = {l}: gap {g:e} vs ε = {eps:e}"
        );
        if let Some((prev, prev_eps)) = previous {
            let rate = prev / g;
            assert!(
                (rate - 10.0).abs() < 10.0 * next_order(prev_eps),
                "L = {l}: gap fell by {rate}"
            );
        }
        previous = Some((g, eps));
    }
}

#[test]
fn rk4_limit_is_where_rk4_turns_unstable_for_real_and_complex_poles() {
    // 0.09 H puts the complex poles at 120° from the positive real axis.
    for l in [100e-6, 0.09] {
        let m = InductiveMotor::new(preset(), l).unwrap();
        let limit = m.rk4_stability_limit();
        let [fast, _] = m.poles();
        let modulus = fast.0.hypot(fast.1);
        if m.has_real_poles() {
            assert!((limit * modulus - 2.785_293_563_405_282).abs() < 1e-12);
            // The first-order model's limit is 1/ε times larger (to leading order).
            let ratio = m.first_order().rk4_stability_limit() / limit;
            assert!(
                (ratio * m.time_constant_ratio() - 1.0).abs() < 0.01,
                "{ratio}"
            );
        } else {
            // Around 120° from the positive real axis RK4's region is narrower than on it.
            assert!(limit * modulus < 2.7, "{}", limit * modulus);
        }
        // Zero input from a displaced state: RK4 just inside the limit decays, just
        // outside it grows (on the library's integrator).
        let run = |dt: f64| {
            let mut x = State::<2>::new(1.0, 1.0);
            for _ in 0..2_000 {
                x = Rk4.step(&m, &x, &Input::<1>::new(0.0), dt);
            }
            x.norm()
        };
        assert!(run(0.99 * limit) < 1.5, "L = {l}");
        let outside = run(1.01 * limit);
        assert!(outside > 1e3 || outside.is_nan(), "L = {l}: {outside}");
        assert!(m.check_rk4_step(0.99 * limit).is_ok());
        assert!(matches!(
            m.check_rk4_step(1.01 * limit),
            Err(Error::StepTooLarge { .. })
        ));
    }
}

#[test]
fn steady_state_is_where_the_derivative_vanishes() {
    let m = InductiveMotor::new(preset().with_viscous_friction(5e-4), 1e-3).unwrap();
    let (i, w) = m.steady_state(5.0);
    let d = m.derivative(&State::<2>::new(i, w), &Input::<1>::new(5.0));
    assert!(d[0].abs() < 1e-9 && d[1].abs() < 1e-9, "{d:?}");
    let far = m.step_response(5.0, 50.0, (0.0, 0.0)).unwrap();
    assert!((far.0 - i).abs() < 1e-12 && (far.1 - w).abs() < 1e-9);
    // No current at steady state without friction; the first-order no-load speed.
    let ideal = InductiveMotor::new(preset(), 1e-3).unwrap();
    let (i0, w0) = ideal.steady_state(5.0);
    assert_eq!(i0, 0.0);
    assert!((w0 - ideal.first_order().no_load_speed(5.0)).abs() < 1e-12);
}

/// The switched circuit `L di/dt = v(t) − R i − e_b` (on: `s V_s`, off: 0) with the
/// back-EMF frozen, by RK4 at `per_period` steps per period aligned with the edges,
/// over `periods` periods from `i = 0`. Returns (end of on, end of off, min, max,
/// mean) over the last period.
fn switched(
    (r, l): (f64, f64),
    (vs, duty, back_emf, period): (f64, f64, f64, f64),
    periods: usize,
    per_period: usize,
) -> [f64; 5] {
    let fraction = duty.abs() / 100.0;
    let v_on = vs * duty.signum();
    let on_steps = (fraction * per_period as f64).round() as usize;
    let f = |i: f64, v: f64| (v - r * i - back_emf) / l;
    let mut i = 0.0;
    let mut out = [0.0; 5];
    for p in 0..periods {
        let last = p + 1 == periods;
        let (mut lo, mut hi, mut area) = (i, i, 0.0);
        for (phase, steps, v) in [(0, on_steps, v_on), (1, per_period - on_steps, 0.0)] {
            let length = if phase == 0 { fraction } else { 1.0 - fraction } * period;
            if steps == 0 {
                if last {
                    out[phase] = i;
                }
                continue;
            }
            let h = length / steps as f64;
            for _ in 0..steps {
                let k1 = f(i, v);
                let k2 = f(i + 0.5 * h * k1, v);
                let k3 = f(i + 0.5 * h * k2, v);
                let k4 = f(i + h * k3, v);
                let next = i + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                area += 0.5 * h * (i + next);
                i = next;
                lo = lo.min(i);
                hi = hi.max(i);
            }
            if last {
                out[phase] = i;
            }
        }
        if last {
            out[2] = lo;
            out[3] = hi;
            out[4] = area / period;
        }
    }
    out
}

#[test]
fn ripple_closed_form_matches_a_simulation_of_the_switched_circuit() {
    let m = InductiveMotor::new(preset(), 100e-6).unwrap();
    let (r, l) = (m.first_order().resistance(), m.inductance());
    let tau = m.electrical_time_constant();
    let speed = 12.0;
    let back_emf = m.first_order().back_emf(speed);
    for &(duty, period) in &[
        (50.0, 50e-6),
        (25.0, 50e-6),
        (-60.0, 20e-6),
        (80.0, 200e-6),
        (100.0, 50e-6),
        (0.0, 50e-6),
    ] {
        let got = m.pwm_ripple(7.2, duty, speed, period).unwrap();
        // Long enough for the start from 0 A to decay (40 τ_e), and 1e-9 of RK4 error.
        let periods = ((40.0 * tau / period).ceil() as usize).max(4);
        let sim = switched((r, l), (7.2, duty, back_emf, period), periods, 2000);
        let scale = 7.2 / r;
        let close = |a: f64, b: f64, what: &str| {
            assert!(
                (a - b).abs() <= 1e-8 * scale,
                "d = {duty}, T2 = {period}: {what} {a} vs simulated {b}"
            )
        };
        close(got.end_of_on, sim[0], "end of on");
        close(got.end_of_off, sim[1], "end of off");
        close(got.peak_to_peak, sim[3] - sim[2], "peak-to-peak");
        // The simulated mean is a trapezoid over 2000 substeps: O(1e-7) of the ripple.
        assert!((got.mean - sim[4]).abs() <= 1e-6 * scale, "mean {}", sim[4]);
    }
}

#[test]
fn ripple_approaches_the_small_period_estimate_and_peaks_at_half_duty() {
    let m = InductiveMotor::new(preset(), 100e-6).unwrap();
    let tau = m.electrical_time_constant();
    for ratio in [1e-2, 1e-3] {
        let period = ratio * tau;
        let got = m.pwm_ripple(7.2, 50.0, 3.0, period).unwrap();
        // p2p = (V_s/R)(1−a)(1−b)/(1−ab) = V_s T_2/(4L) (1 − T_2²/(48 τ_e²) + …) at D = 1/2.
        let rel = (got.peak_to_peak - got.small_period_estimate) / got.small_period_estimate;
        assert!(rel < 0.0 && rel.abs() < ratio * ratio / 40.0, "{rel:e}");
        assert!((got.small_period_estimate - 7.2 * period / (4.0 * 100e-6)).abs() < 1e-12);
    }
    let at = |d: f64| m.pwm_ripple(7.2, d, 0.0, 50e-6).unwrap().peak_to_peak;
    assert!(at(50.0) > at(40.0) && at(50.0) > at(60.0));
    assert!((at(30.0) - at(70.0)).abs() < 1e-12 && (at(-30.0) - at(30.0)).abs() < 1e-12);
    assert_eq!(at(100.0), 0.0);
    assert_eq!(at(0.0), 0.0);
}

#[test]
fn bad_parameters_are_refused_naming_them() {
    for bad in [0.0, -1e-3] {
        assert!(matches!(
            InductiveMotor::new(preset(), bad),
            Err(Error::NotPositive {
                name: "inductance",
                ..
            })
        ));
    }
    assert!(matches!(
        InductiveMotor::new(preset(), f64::NAN),
        Err(Error::NotFinite {
            name: "inductance",
            ..
        })
    ));
    assert!(matches!(
        InductiveMotor::new(preset(), 5e-324),
        Err(Error::Invalid { .. })
    ));
    let m = InductiveMotor::new(preset(), 1e-4).unwrap();
    assert!(matches!(
        m.pwm_ripple(7.2, 101.0, 0.0, 1e-5),
        Err(Error::OutOfRange { name: "duty", .. })
    ));
    assert!(matches!(
        m.pwm_ripple(7.2, 50.0, 0.0, 0.0),
        Err(Error::NotPositive {
            name: "switching_period",
            ..
        })
    ));
    assert!(matches!(
        m.step_response(1.0, -1.0, (0.0, 0.0)),
        Err(Error::Negative { name: "time", .. })
    ));
    assert!(matches!(
        m.zoh_matrices(0.0),
        Err(Error::NotPositive { name: "dt", .. })
    ));
}

#[test]
fn linearisation_is_the_circuit_matrix_and_states_are_named() {
    let p = preset().with_viscous_friction(3e-4);
    let (r, ke, kt, j, beta) = constants(&p);
    let l = 2e-3;
    let m = InductiveMotor::new(p, l).unwrap();
    let lin =
        diffdrive::linearize::linearize(&m, &State::<2>::new(0.4, 12.0), &Input::<1>::new(3.0));
    let a = [[-r / l, -ke / l], [kt / j, -beta / j]];
    for (row, expected) in a.iter().enumerate() {
        for (col, &v) in expected.iter().enumerate() {
            assert!(
                (lin.a[(row, col)] - v).abs() <= 1e-12 * v.abs(),
                "A[{row}, {col}]"
            );
        }
    }
    assert!((lin.b[(0, 0)] - 1.0 / l).abs() < 1e-12 && lin.b[(1, 0)] == 0.0 && lin.exact);
    assert_eq!(InductiveMotor::STATE_NAMES, ["i", "omega"]);
    assert_eq!(InductiveMotor::STATE_UNITS, ["A", "rad/s"]);
    assert_eq!(InductiveMotor::INPUT_NAMES.len(), 1);
    assert_eq!(InductiveMotor::INPUT_UNITS, ["V"]);
}
