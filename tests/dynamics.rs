//! Tests of `diffdrive::dynamics` (notes §5).

use diffdrive::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive::motor::{DcMotor, DcMotorParams, WheelAssembly};
use diffdrive::pwm::PwmMotor;
use diffdrive::{Dynamics, Error, Exact, FixedStep, Input, Rk4, State};
use proptest::prelude::*;

const R: f64 = 0.03;
const B: f64 = 0.06;
const MASS: f64 = 1.5;

fn right_wheel() -> WheelDrive {
    WheelDrive::new(2e-5, 0.3, 0.02).unwrap()
}
fn left_wheel() -> WheelDrive {
    WheelDrive::new(3.5e-5, 0.25, 0.03).unwrap()
}

/// Per-wheel closed form of notes eq. (8) with the decoupled load J_e + M r²/2:
/// ω(t) = (a/c) e (1 − exp(−c t / (J_e + M r²/2))).
fn per_wheel(w: &WheelDrive, e: f64, t: f64) -> f64 {
    let load = w.effective_inertia() + MASS * R * R / 2.0;
    w.voltage_gain() / w.damping() * e * (1.0 - (-w.damping() * t / load).exp())
}

#[test]
fn decoupled_when_yaw_inertia_is_m_b_squared() {
    let chassis = Chassis::new(MASS, MASS * B * B, R, B).unwrap();
    let model = CoupledDrive::new(chassis, right_wheel(), left_wheel());
    let m = model.mass_matrix();
    assert!(m[(0, 1)].abs() < 1e-18, "B = {}", m[(0, 1)]);
    let (er, el) = (6.0, -2.5);
    let u = Input::<2>::new(er, el);
    let dt = 1e-4;
    let mut x = State::<5>::zeros();
    let mut worst: f64 = 0.0;
    for k in 1..=3000 {
        x = Rk4.step(&model, &x, &u, dt);
        let t = k as f64 * dt;
        worst = worst
            .max((x[3] - per_wheel(&right_wheel(), er, t)).abs())
            .max((x[4] - per_wheel(&left_wheel(), el, t)).abs());
    }
    println!("J = M b²: worst |ω − closed form| = {worst:.2e} rad/s");
    assert!(worst < 1e-9);
}

#[test]
fn decoupled_model_is_the_notes_per_wheel_motor() {
    // A motor whose load is the notes' J_L = J_hub + J_wheel + J_robot (J_robot = M r²/2
    // with M the robot's mass) gives the same wheel speed as the coupled model.
    let wheel = WheelAssembly::new(0.01, 0.02, MASS, 0.01, R).unwrap();
    let params = DcMotorParams::illustrative_soccer().with_viscous_friction(1e-4);
    let motor = DcMotor::new(params.with_load_inertia(wheel.load_inertia())).unwrap();
    let drive = WheelDrive::from_motor(&motor, wheel.wheel_inertia_without_robot()).unwrap();
    let chassis = Chassis::new(MASS, MASS * B * B, R, B).unwrap();
    let model = CoupledDrive::new(chassis, drive, drive);
    let u = Input::<2>::new(5.0, 5.0);
    let (mut x, mut w) = (State::<5>::zeros(), State::<1>::zeros());
    for _ in 0..200 {
        x = Rk4.step(&model, &x, &u, 1e-3);
        w = Exact.step(&motor, &w, &Input::<1>::new(5.0), 1e-3);
        assert!(
            (x[3] - w[0]).abs() < 1e-9 * (1.0 + w[0].abs()),
            "{} vs {}",
            x[3],
            w[0]
        );
    }
    // from_motor: J_e = J_hub + J_wheel + k_g² J_m, a = k_g K_i/R, c = k_g² K_i K_s/R + β.
    let (kg, ki, ks, res) = (19.0, 0.01, 0.01, 2.0);
    assert!(
        (drive.effective_inertia() - (wheel.wheel_inertia_without_robot() + kg * kg * 1e-6)).abs()
            < 1e-18
    );
    assert!((drive.voltage_gain() - kg * ki / res).abs() < 1e-15);
    assert!((drive.damping() - (kg * kg * ki * ks / res + 1e-4)).abs() < 1e-15);
}

#[test]
fn force_map_inverts_and_has_the_corrected_signs() {
    let c = Chassis::new(MASS, 0.004, R, B).unwrap();
    let f = c.force_map();
    assert_eq!(f[(0, 0)], 1.0 / MASS);
    assert_eq!(f[(1, 1)], -B / 0.004);
    assert!((f.determinant() - (-2.0 * B / (MASS * 0.004))).abs() < 1e-9);
    for &(vd, wd) in &[(1.0, 0.0), (0.0, 3.0), (-0.7, 2.2)] {
        let (fr, fl) = c.wheel_forces(vd, wd);
        let (vd2, wd2) = c.accelerations(fr, fl);
        assert!((vd2 - vd).abs() < 1e-12 && (wd2 - wd).abs() < 1e-12);
        let via_matrix = f * nalgebra::Vector2::new(fr, fl);
        assert!((via_matrix[0] - vd).abs() < 1e-12 && (via_matrix[1] - wd).abs() < 1e-12);
    }
    // Equal forces: pure acceleration; opposite forces: pure turning, right > left turns left.
    let (vd, wd) = c.accelerations(1.0, 1.0);
    assert!((vd - 2.0 / MASS).abs() < 1e-15 && wd == 0.0);
    let (vd, wd) = c.accelerations(1.0, -1.0);
    assert!(vd == 0.0 && (wd - 2.0 * B / 0.004).abs() < 1e-12);
    // f = τ / r.
    assert!((c.rim_force(0.3) - 10.0).abs() < 1e-12);
}

fn coupled() -> CoupledDrive {
    CoupledDrive::new(
        Chassis::new(MASS, 0.004, R, B).unwrap(),
        right_wheel(),
        left_wheel(),
    )
}

proptest! {
    #[test]
    fn inverse_dynamics_round_trip(
        psi in -3.0..3.0f64, wr in -50.0..50.0f64, wl in -50.0..50.0f64,
        vd in -5.0..5.0f64, wd in -50.0..50.0f64,
    ) {
        let model = coupled();
        let x = State::<5>::new(0.1, 0.2, psi, wr, wl);
        let (er, el) = model.voltages_for(&x, vd, wd);
        let d = model.derivative(&x, &Input::<2>::new(er, el));
        // Body accelerations from the wheel accelerations by eq. (13)–(14), written out.
        let vd2 = R * (d[3] + d[4]) / 2.0;
        let wd2 = R * (d[3] - d[4]) / (2.0 * B);
        prop_assert!((vd2 - vd).abs() < 1e-9 * (1.0 + vd.abs()), "{vd2} vs {vd}");
        prop_assert!((wd2 - wd).abs() < 1e-9 * (1.0 + wd.abs()), "{wd2} vs {wd}");
    }

    #[test]
    fn ground_forces_explain_the_body_accelerations(
        wr in -50.0..50.0f64, wl in -50.0..50.0f64, er in -10.0..10.0f64, el in -10.0..10.0f64,
    ) {
        let model = coupled();
        let x = State::<5>::new(0.0, 0.0, 0.4, wr, wl);
        let u = Input::<2>::new(er, el);
        let (fr, fl) = model.ground_forces(&x, &u);
        let (vd, wd) = model.chassis().accelerations(fr, fl);
        let (vd2, wd2) = model.body_accelerations(&x, &u);
        prop_assert!((vd - vd2).abs() < 1e-9 * (1.0 + vd.abs()));
        prop_assert!((wd - wd2).abs() < 1e-9 * (1.0 + wd.abs()));
    }

    #[test]
    fn power_balance(wr in -50.0..50.0f64, wl in -50.0..50.0f64, er in -10.0..10.0f64, el in -10.0..10.0f64) {
        // d/dt (½ M v² + ½ J ω² + ½ Σ J_e ω_w²) = Σ (a e_w − c ω_w) ω_w: an energy
        // check of the mass matrix that does not reuse it.
        let model = coupled();
        let x = State::<5>::new(0.0, 0.0, 0.0, wr, wl);
        let u = Input::<2>::new(er, el);
        let d = model.derivative(&x, &u);
        let (v, w) = model.body_velocity(&x);
        let (vd, wd) = (R * (d[3] + d[4]) / 2.0, R * (d[3] - d[4]) / (2.0 * B));
        let (rw, lw) = (right_wheel(), left_wheel());
        let kinetic_rate = MASS * v * vd + 0.004 * w * wd
            + rw.effective_inertia() * wr * d[3] + lw.effective_inertia() * wl * d[4];
        let power = (rw.voltage_gain() * er - rw.damping() * wr) * wr
            + (lw.voltage_gain() * el - lw.damping() * wl) * wl;
        prop_assert!((kinetic_rate - power).abs() < 1e-9 * (1.0 + power.abs()));
    }
}

#[test]
fn decoupled_inverse_dynamics_is_the_notes_k2_formula() {
    // J = M b²: e_w = K₂⁻¹ f_w − K₂⁻¹ K₁ ω_w with f_w = τ_w/r, τ_w = J_w ω̇_w,
    // K₁ = diag(−c/r), K₂ = diag(a/r), i.e. e_w = (J_w ω̇_w + c ω_w)/a, J_w = J_e + M r²/2.
    let model = CoupledDrive::new(
        Chassis::new(MASS, MASS * B * B, R, B).unwrap(),
        right_wheel(),
        left_wheel(),
    );
    let x = State::<5>::new(0.0, 0.0, 0.0, 12.0, -3.0);
    let (vd, wd) = (0.8, -4.0);
    let (er, el) = model.voltages_for(&x, vd, wd);
    let (ar, al) = ((vd + B * wd) / R, (vd - B * wd) / R);
    for (e, w, acc, speed) in [(er, right_wheel(), ar, 12.0), (el, left_wheel(), al, -3.0)] {
        let load = w.effective_inertia() + MASS * R * R / 2.0;
        let f = load * acc / R;
        let (k1, k2) = (-w.damping() / R, w.voltage_gain() / R);
        let notes = f / k2 - k1 / k2 * speed;
        assert!((e - notes).abs() < 1e-12, "{e} vs {notes}");
    }
}

#[test]
fn steady_wheel_speeds_are_a_e_over_c_with_different_motors() {
    let model = coupled();
    let u = Input::<2>::new(6.0, 4.0);
    let mut x = State::<5>::zeros();
    for _ in 0..3000 {
        x = Rk4.step(&model, &x, &u, 1e-3);
    }
    let (sr, sl) = (0.3 * 6.0 / 0.02, 0.25 * 4.0 / 0.03);
    assert!((x[3] - sr).abs() < 1e-9 * sr && (x[4] - sl).abs() < 1e-9 * sl);
    let (mr, ml) = model.steady_wheel_speeds(&u);
    assert!((mr - sr).abs() < 1e-12 && (ml - sl).abs() < 1e-12);
    // Different motors on each side: equal voltages make the robot turn.
    let y = (0..3000).fold(State::<5>::zeros(), |x, _| {
        Rk4.step(&model, &x, &Input::<2>::new(5.0, 5.0), 1e-3)
    });
    assert!(y[3] > y[4] && model.body_velocity(&y).1 > 0.0);
}

#[test]
fn pwm_coupled_drive_steady_speed_and_per_wheel_match() {
    let wheel = WheelAssembly::new(0.01, 0.02, MASS, 0.01, R).unwrap();
    let params = DcMotorParams::illustrative_soccer()
        .with_viscous_friction(2e-4)
        .with_load_inertia(wheel.load_inertia());
    let motor = DcMotor::new(params).unwrap();
    let chassis = Chassis::new(MASS, MASS * B * B, R, B).unwrap();
    let model = PwmCoupledDrive::from_motors(
        chassis,
        &motor,
        &motor,
        wheel.wheel_inertia_without_robot(),
        7.2,
    )
    .unwrap();
    let pwm = PwmMotor::new(motor, 7.2).unwrap();
    let duties = Input::<2>::new(60.0, -25.0);
    let (mut x, mut wr, mut wl) = (
        State::<5>::zeros(),
        State::<1>::zeros(),
        State::<1>::zeros(),
    );
    for _ in 0..6000 {
        x = Rk4.step(&model, &x, &duties, 1e-3);
        wr = Exact.step(&pwm, &wr, &Input::<1>::new(60.0), 1e-3);
        wl = Exact.step(&pwm, &wl, &Input::<1>::new(-25.0), 1e-3);
    }
    assert!((x[3] - wr[0]).abs() < 1e-8 && (x[4] - wl[0]).abs() < 1e-8);
    // Steady state: notes §9's f(d) = k1 V_s (d/100)/(k2 |d|/100 + β/J).
    let f = |d: f64| {
        motor.k1() * 7.2 * d / 100.0 / (motor.k2() * d.abs() / 100.0 + motor.friction_rate())
    };
    assert!(
        (x[3] - f(60.0)).abs() < 1e-6 * f(60.0),
        "{} vs {}",
        x[3],
        f(60.0)
    );
    assert!((x[4] - f(-25.0)).abs() < 1e-6 * f(25.0));
    // Duty inverse dynamics round trip.
    let s = State::<5>::new(0.0, 0.0, 0.0, 3.0, 2.0);
    let (dr, dl) = model.duties_for(&s, 0.5, 1.0).unwrap();
    assert!(!dr.saturated && !dl.saturated);
    let d = model.derivative(&s, &Input::<2>::new(dr.duty, dl.duty));
    assert!((R * (d[3] + d[4]) / 2.0 - 0.5).abs() < 1e-9);
    assert!((R * (d[3] - d[4]) / (2.0 * B) - 1.0).abs() < 1e-9);
    let v = model.voltages(&s, &Input::<2>::new(150.0, f64::NAN));
    assert_eq!(v[0], 7.2);
    assert!(v[1].is_nan());
}

#[test]
fn constructors_reject_bad_values() {
    assert!(matches!(
        Chassis::new(0.0, 1.0, 1.0, 1.0),
        Err(Error::NotPositive { name: "mass", .. })
    ));
    assert!(matches!(
        Chassis::new(1.0, -1.0, 1.0, 1.0),
        Err(Error::NotPositive {
            name: "yaw_inertia",
            ..
        })
    ));
    assert!(matches!(
        Chassis::new(1.0, 1.0, f64::NAN, 1.0),
        Err(Error::NotFinite {
            name: "wheel_radius",
            ..
        })
    ));
    assert!(matches!(
        Chassis::new(1.0, 1.0, 1.0, f64::INFINITY),
        Err(Error::NotFinite {
            name: "half_track",
            ..
        })
    ));
    assert!(matches!(
        WheelDrive::new(-1.0, 1.0, 1.0),
        Err(Error::Negative {
            name: "effective_inertia",
            ..
        })
    ));
    assert!(matches!(
        WheelDrive::new(0.0, 0.0, 1.0),
        Err(Error::NotPositive {
            name: "voltage_gain",
            ..
        })
    ));
    assert!(matches!(
        WheelDrive::new(0.0, 1.0, f64::NAN),
        Err(Error::NotFinite {
            name: "damping",
            ..
        })
    ));
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    assert!(matches!(
        WheelDrive::from_motor(&motor, -1e-6),
        Err(Error::Negative {
            name: "hub_and_wheel_inertia",
            ..
        })
    ));
    let chassis = Chassis::new(MASS, 0.004, R, B).unwrap();
    assert!(PwmCoupledDrive::from_motors(chassis, &motor, &motor, 1e-5, 0.0).is_err());
}

const MU: f64 = 0.5;
const G: f64 = 9.8;

fn resisted() -> CoupledDrive {
    coupled().with_rolling_resistance(MU, G).unwrap()
}

#[test]
fn lossless_derivative_is_unchanged_by_a_zero_coefficient() {
    // The μ = 0 path must be the lossless arithmetic bit for bit (the SIMD rollout
    // kernels reproduce it): M⁻¹ (a e − c ω) written out here in the same order.
    let base = coupled();
    let zero = base.with_rolling_resistance(0.0, G).unwrap();
    assert!(!base.has_rolling_resistance() && !zero.has_rolling_resistance());
    assert!(resisted().has_rolling_resistance());
    let m = base.mass_matrix_inverse();
    let (rw, lw) = (right_wheel(), left_wheel());
    for (wr, wl, er, el) in [
        (3.0, 2.0, 5.0, -1.0),
        (-7.5, 0.25, 0.1, 9.0),
        (0.0, 0.0, 1.0, 1.0),
    ] {
        let x = State::<5>::new(0.3, -0.2, 1.1, wr, wl);
        let u = Input::<2>::new(er, el);
        let tr = rw.voltage_gain() * er - rw.damping() * wr;
        let tl = lw.voltage_gain() * el - lw.damping() * wl;
        let d = zero.derivative(&x, &u);
        assert_eq!(d[3].to_bits(), (m[(0, 0)] * tr + m[(0, 1)] * tl).to_bits());
        assert_eq!(d[4].to_bits(), (m[(1, 0)] * tr + m[(1, 1)] * tl).to_bits());
        assert_eq!(d, base.derivative(&x, &u));
        assert_eq!(zero.rolling_resistance_force(&x), 0.0);
    }
}

#[test]
fn steady_voltages_supply_the_rolling_loss() {
    // At constant wheel speeds the drives' net mechanical power Σ (a e − c ω) ω is
    // exactly the rolling loss μ M g |v| (notes §4), beyond the back-EMF balance.
    let model = resisted();
    let (rw, lw) = (right_wheel(), left_wheel());
    for (wr, wl) in [
        (10.0, 8.0),
        (-6.0, -9.0),
        (12.0, -3.0),
        (5.0, -5.0),
        (0.0, 0.0),
    ] {
        let x = State::<5>::new(0.0, 0.0, 0.0, wr, wl);
        let (er, el) = model.voltages_for(&x, 0.0, 0.0);
        let power = (rw.voltage_gain() * er - rw.damping() * wr) * wr
            + (lw.voltage_gain() * el - lw.damping() * wl) * wl;
        let v = R * (wr + wl) / 2.0;
        let loss = MU * MASS * G * v.abs();
        println!("ω = ({wr}, {wl}): drive power {power:.6} W, μ M g |v| = {loss:.6} W");
        assert!((power - loss).abs() < 1e-12 * (1.0 + loss));
        // And those voltages do hold the speeds.
        let d = model.derivative(&x, &Input::<2>::new(er, el));
        assert!(d[3].abs() < 1e-9 && d[4].abs() < 1e-9, "{d:?}");
    }
}

#[test]
fn coasting_deceleration_is_mu_g_over_the_effective_mass() {
    // Identical undamped wheels at zero voltage: the sum mode (1, 1) has inertia
    // J_e + r² M/2, so v̇ = −μ M g / (M + 2 J_e / r²), whatever J and b are.
    let je = 2e-5;
    let wheel = WheelDrive::new(je, 0.3, 0.0).unwrap();
    let model = CoupledDrive::new(Chassis::new(MASS, 0.004, R, B).unwrap(), wheel, wheel)
        .with_rolling_resistance(MU, G)
        .unwrap();
    let expected = MU * MASS * G / (MASS + 2.0 * je / (R * R));
    for (wr, wl, sign) in [(4.0, 2.0, -1.0), (-1.0, -3.0, 1.0), (1.0, -1.0, 0.0)] {
        let x = State::<5>::new(0.0, 0.0, 0.0, wr, wl);
        let (vd, wd) = model.body_accelerations(&x, &Input::<2>::zeros());
        assert!(
            (vd - sign * expected).abs() < 1e-12,
            "{vd} vs {}",
            sign * expected
        );
        assert!(wd.abs() < 1e-9);
    }
}

#[test]
fn rolling_resistance_rejects_bad_values() {
    let m = coupled();
    assert!(matches!(
        m.with_rolling_resistance(-0.1, G),
        Err(Error::Negative {
            name: "rolling_resistance",
            ..
        })
    ));
    assert!(matches!(
        m.with_rolling_resistance(f64::NAN, G),
        Err(Error::NotFinite {
            name: "rolling_resistance",
            ..
        })
    ));
    assert!(matches!(
        m.with_rolling_resistance(0.1, 0.0),
        Err(Error::NotPositive {
            name: "gravity",
            ..
        })
    ));
    assert!(matches!(
        m.with_rolling_resistance(0.1, f64::INFINITY),
        Err(Error::NotFinite {
            name: "gravity",
            ..
        })
    ));
    let r = resisted();
    assert_eq!((r.rolling_resistance(), r.gravity()), (MU, G));
    assert_eq!(coupled().rolling_resistance(), 0.0);
}

proptest! {
    #[test]
    fn rolling_energy_balance(
        wr in -50.0..50.0f64, wl in -50.0..50.0f64, er in -10.0..10.0f64, el in -10.0..10.0f64,
    ) {
        // d(KE)/dt = Σ τ_w ω_w − μ M g |v|, KE from the body and wheel inertias.
        let model = resisted();
        let x = State::<5>::new(0.0, 0.0, 0.0, wr, wl);
        let u = Input::<2>::new(er, el);
        let d = model.derivative(&x, &u);
        let (v, w) = model.body_velocity(&x);
        let (vd, wd) = (R * (d[3] + d[4]) / 2.0, R * (d[3] - d[4]) / (2.0 * B));
        let (rw, lw) = (right_wheel(), left_wheel());
        let kinetic_rate = MASS * v * vd + 0.004 * w * wd
            + rw.effective_inertia() * wr * d[3] + lw.effective_inertia() * wl * d[4];
        let power = (rw.voltage_gain() * er - rw.damping() * wr) * wr
            + (lw.voltage_gain() * el - lw.damping() * wl) * wl
            - MU * MASS * G * v.abs();
        prop_assert!((kinetic_rate - power).abs() < 1e-9 * (1.0 + power.abs()));
        // Ground forces plus the resistance explain the body accelerations.
        let (fr, fl) = model.ground_forces(&x, &u);
        let f = model.rolling_resistance_force(&x);
        let (vd2, wd2) = model.chassis().accelerations(fr + f / 2.0, fl + f / 2.0);
        prop_assert!((vd - vd2).abs() < 1e-9 * (1.0 + vd.abs()));
        prop_assert!((wd - wd2).abs() < 1e-9 * (1.0 + wd.abs()));
    }
}

/// The largest |eigenvalue| of the model's state Jacobian by central differences
/// (exact for the linear wheel dynamics up to rounding), with nalgebra's general
/// eigenvalue solver: independent of the closed form under test.
fn numerical_fastest_rate<M: Dynamics<5, 2>>(model: &M, x: &State<5>, u: &Input<2>) -> f64 {
    let h = 1e-3;
    let jac = nalgebra::SMatrix::<f64, 5, 5>::from_fn(|i, j| {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        (model.derivative(&xp, u)[i] - model.derivative(&xm, u)[i]) / (2.0 * h)
    });
    // Only the wheel block matters for the rate (pose rows are kinematic).
    let block = jac.fixed_view::<2, 2>(3, 3).into_owned();
    block
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

#[test]
fn fastest_rate_is_the_wheel_eigenvalue_and_limits_rk4() {
    let model = coupled();
    let x = State::<5>::new(0.0, 0.0, 0.3, 2.0, 1.0);
    let lambda = model.fastest_rate().unwrap();
    let numeric = numerical_fastest_rate(&model, &x, &Input::<2>::new(1.0, 2.0));
    println!("coupled: λ = {lambda:.9} 1/s, numerical {numeric:.9}");
    assert!((lambda - numeric).abs() < 1e-6 * lambda);
    let bound = <Rk4 as FixedStep<CoupledDrive, 5, 2>>::STABILITY_BOUND;
    assert!(diffdrive::integrate::check_stable_step(Rk4, &model, bound / lambda * 0.999).is_ok());
    assert!(matches!(
        diffdrive::integrate::check_stable_step(Rk4, &model, bound / lambda * 1.001),
        Err(Error::StepTooLarge { .. })
    ));
    // Near the bound RK4 indeed grows on the fastest mode: a step just past it
    // amplifies a zero-input transient, one just below damps it.
    let run = |dt: f64| {
        let x0 = State::<5>::new(0.0, 0.0, 0.0, 1.0, -1.0);
        let xf =
            diffdrive::integrate::integrate_fixed(Rk4, &model, &x0, &Input::<2>::zeros(), dt, 4000);
        xf[3].abs() + xf[4].abs()
    };
    assert!(run(bound / lambda * 0.99) < 2.0 && run(bound / lambda * 1.01) > 2.0);
    // Undamped drives have no decay: an unlimited step is "stable" for this check.
    let free = WheelDrive::new(1e-5, 0.3, 0.0).unwrap();
    let m0 = CoupledDrive::new(*model.chassis(), free, free);
    assert_eq!(m0.fastest_rate(), Some(0.0));
    assert!(diffdrive::integrate::check_stable_step(Rk4, &m0, 1e6).is_ok());
    // Rolling resistance leaves the rate alone.
    assert_eq!(resisted().fastest_rate(), model.fastest_rate());
}

#[test]
fn pwm_drive_fastest_rate_is_the_full_duty_one() {
    let wheel = WheelAssembly::new(0.01, 0.02, MASS, 0.01, R).unwrap();
    let params = DcMotorParams::illustrative_soccer()
        .with_viscous_friction(2e-4)
        .with_load_inertia(wheel.load_inertia());
    let motor = DcMotor::new(params).unwrap();
    let chassis = Chassis::new(MASS, 0.004, R, B).unwrap();
    let model = PwmCoupledDrive::from_motors(
        chassis,
        &motor,
        &motor,
        wheel.wheel_inertia_without_robot(),
        7.2,
    )
    .unwrap();
    let lambda = model.fastest_rate().unwrap();
    let x = State::<5>::new(0.0, 0.0, 0.0, 20.0, 15.0);
    let full = numerical_fastest_rate(&model, &x, &Input::<2>::new(100.0, -100.0));
    let half = numerical_fastest_rate(&model, &x, &Input::<2>::new(50.0, 30.0));
    println!("pwm coupled: λ = {lambda:.6}, at |d| = 100 {full:.6}, at d = (50, 30) {half:.6}");
    assert!((lambda - full).abs() < 1e-6 * lambda);
    assert!(half < lambda);
    let bound = <Rk4 as FixedStep<PwmCoupledDrive, 5, 2>>::STABILITY_BOUND;
    assert!(diffdrive::integrate::check_stable_step(Rk4, &model, bound / lambda * 0.999).is_ok());
    assert!(diffdrive::integrate::check_stable_step(Rk4, &model, bound / lambda * 1.001).is_err());
}

#[test]
fn mass_matrix_inverse_survives_extreme_valid_chassis() {
    // M ≫ J/b²: A and B round to the same value, so m00 m11 − B² would cancel to 0.
    // The determinant is r⁴ M J/(4b²) here (J_e = 0), from the factored form.
    let chassis = Chassis::new(1e6, 1e-6, 1.0, 1e6).unwrap();
    let wheel = WheelDrive::new(0.0, 1.0, 1.0).unwrap();
    let model = CoupledDrive::new(chassis, wheel, wheel);
    let inv = model.mass_matrix_inverse();
    assert!(inv.iter().all(|x| x.is_finite()), "{inv}");
    // (1, −1) is the difference mode with inertia A − B = r² J/(2b²), which M⁻¹ maps
    // to its reciprocal. (The sum mode, r² M/2, is 1e24 times stiffer — the matrix's
    // condition number — and below the rounding of the inverse's entries.)
    let diff = inv * nalgebra::Vector2::new(1.0, -1.0);
    let expected = 2.0 * 1e12 / 1e-6;
    assert!((diff[0] - expected).abs() < 1e-9 * expected, "{diff}");
    let d = model.derivative(
        &State::<5>::new(0.0, 0.0, 0.0, 1.0, 2.0),
        &Input::<2>::new(1.0, 0.0),
    );
    assert!(d.iter().all(|x| x.is_finite()));
}

#[test]
fn a_drive_whose_inverse_mass_matrix_overflows_is_refused() {
    // r = 1e-160: r⁴ underflows, so the determinant vanishes and the inverse mass
    // matrix would overflow (and with an undamped wheel ∞ · 0 made the rate NaN,
    // which every step check passed). `try_new` refuses it, naming the radius.
    let chassis = Chassis::new(1.0, 1.0, 1e-160, 1.0).unwrap();
    let undamped = WheelDrive::new(0.0, 1.0, 0.0).unwrap();
    let damped = WheelDrive::new(0.0, 1.0, 1.0).unwrap();
    match CoupledDrive::try_new(chassis, undamped, damped) {
        Err(Error::Invalid { name, rule, .. }) => {
            assert_eq!(name, "chassis.wheel_radius");
            assert!(rule.contains("determinant"), "{rule}");
        }
        other => panic!("{other:?}"),
    }
    let panicked = std::panic::catch_unwind(|| CoupledDrive::new(chassis, undamped, damped));
    assert!(
        panicked.is_err(),
        "the infallible constructor panics with the error"
    );
}

/// Issue 11, item 5: a chassis whose force map or mass matrix would overflow is
/// refused, naming the parameter given; so is a wheel drive whose gain overflows.
#[test]
fn chassis_with_derived_quantities_out_of_range_names_the_parameter() {
    for (args, name) in [
        ((5e-324, 0.004, R, B), "mass"),
        ((MASS, 5e-324, R, B), "yaw_inertia"),
        ((MASS, 0.004, 5e-324, B), "wheel_radius"),
        ((MASS, 0.004, 1e200, B), "wheel_radius"),
        ((MASS, 1e308, R, 1e-10), "yaw_inertia"),
    ] {
        match Chassis::new(args.0, args.1, args.2, args.3) {
            Err(diffdrive::Error::Invalid {
                name: got, rule, ..
            }) => {
                assert_eq!(got, name, "{args:?}: {rule}")
            }
            other => panic!("{args:?}: {other:?}"),
        }
    }
    let motor = diffdrive::motor::DcMotor::new(diffdrive::motor::DcMotorParams {
        resistance: 1e-300,
        torque_constant: 1e10,
        load_inertia: 1e20,
        ..diffdrive::motor::DcMotorParams::illustrative_soccer()
    })
    .unwrap();
    match WheelDrive::from_motor(&motor, 1e-5) {
        Err(diffdrive::Error::Invalid { name, .. }) => assert_eq!(name, "motor.resistance"),
        other => panic!("{other:?}"),
    }
}
