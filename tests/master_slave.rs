//! Tests of `diffdrive::master_slave` (notes §7 exercise).

use diffdrive::dynamics::{Chassis, CoupledDrive, WheelDrive};
use diffdrive::integrate::integrate_fixed;
use diffdrive::kinematics::WheelGeometry;
use diffdrive::lanes::{Gather, Real, SinCos};
use diffdrive::master_slave::{MasterSlave, MasterSlaveDrive};
use diffdrive::{Dynamics, Error, Exact, FixedStep, Input, Rk4, State};
use nalgebra::{DMatrix, DVector};

const R: f64 = 0.03;
const B: f64 = 0.06;
const MASS: f64 = 1.5;

fn geometry() -> WheelGeometry {
    WheelGeometry::new(R, B).unwrap()
}

/// The full coupled model with the arc length `s = ∫ v dt` appended as a sixth state,
/// driven by `e_r` with `e_l = α e_r`.
struct WithArcLength {
    drive: CoupledDrive,
    ratio: f64,
}

/// Written once for `f64` and lanes, composed from `CoupledDrive`'s own definition.
impl Dynamics<6, 1> for WithArcLength {
    type Params<'a, R: Real> = (<CoupledDrive as Dynamics<5, 2>>::Params<'a, R>, R);
    const HEADING: Option<usize> = Some(2);
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> Self::Params<'a, R> {
        (
            CoupledDrive::params(&g.map(|m| &m.drive)),
            g.get(|m| m.ratio),
        )
    }
    fn eval<R: Real>(p: &Self::Params<'_, R>, x: &[R; 6], u: &[R; 1], h: &SinCos<R>) -> [R; 6] {
        let inner = [x[0], x[1], x[2], x[3], x[4]];
        let d = CoupledDrive::eval(&p.0, &inner, &[u[0], p.1 * u[0]], h);
        let v = (x[3] + x[4]) * (0.5 * R);
        [d[0], d[1], d[2], d[3], d[4], v]
    }
}

fn drive(yaw_inertia: f64) -> CoupledDrive {
    let chassis = Chassis::new(MASS, yaw_inertia, R, B).unwrap();
    let wheel = WheelDrive::new(2e-5, 0.3, 0.02).unwrap();
    CoupledDrive::new(chassis, wheel, wheel)
}

/// Algebraic (Kåsa) least-squares circle fit: returns the radius.
fn fit_circle_radius(points: &[(f64, f64)]) -> f64 {
    let n = points.len();
    let a = DMatrix::from_fn(n, 3, |i, j| match j {
        0 => points[i].0,
        1 => points[i].1,
        _ => 1.0,
    });
    let rhs = DVector::from_fn(n, |i, _| -(points[i].0.powi(2) + points[i].1.powi(2)));
    let sol = a.svd(true, true).solve(&rhs, 1e-14).unwrap();
    let (cx, cy) = (-sol[0] / 2.0, -sol[1] / 2.0);
    (cx * cx + cy * cy - sol[2]).sqrt()
}

#[test]
fn steady_state_radius_of_the_coupled_model_is_b_1_plus_alpha_over_1_minus_alpha() {
    // J ≠ M b²: wheels coupled, so only the steady state obeys ω_l = α ω_r.
    for &ratio in &[-0.6, -0.2, 0.0, 0.3, 0.7] {
        let model = WithArcLength {
            drive: drive(0.004),
            ratio,
        };
        let u = Input::<1>::new(6.0);
        let dt = 1e-3;
        let mut x = State::<6>::zeros();
        let mut path = Vec::new();
        for k in 0..4000 {
            x = Rk4.step(&model, &x, &u, dt);
            if k >= 3000 {
                path.push((x[0], x[1]));
            }
        }
        let expected = MasterSlave::new(ratio, geometry())
            .unwrap()
            .turning_radius();
        assert!((expected - B * (1.0 + ratio) / (1.0 - ratio)).abs() < 1e-15);
        let fitted = fit_circle_radius(&path);
        let (v, w) = geometry().body_velocity(x[3], x[4]);
        println!(
            "alpha {ratio}: fitted radius {fitted:.9}, v/ω {:.9}, ρ {expected:.9}",
            v / w
        );
        assert!(
            (fitted - expected).abs() < 1e-6 * (1.0 + expected),
            "fit {fitted}"
        );
        assert!((v / w - expected).abs() < 1e-9 * (1.0 + expected));
        assert!((x[4] - ratio * x[3]).abs() < 1e-9 * x[3].abs());
    }
}

#[test]
fn reduced_model_matches_the_full_model_for_decoupled_wheels() {
    let full = WithArcLength {
        drive: drive(MASS * B * B),
        ratio: 0.4,
    };
    // Per-wheel load with decoupled wheels: J_e + M r²/2 (notes §5).
    let load = 2e-5 + MASS * R * R / 2.0;
    let (k1, k2) = (0.3 / load, 0.02 / load);
    let config = MasterSlave::new(0.4, geometry()).unwrap();
    let reduced = MasterSlaveDrive::new(config, k1, k2).unwrap();
    let dt = 1e-3;
    let mut xf = State::<6>::zeros();
    let mut xr = State::<2>::zeros();
    let mut xe = State::<2>::zeros();
    let mut worst: f64 = 0.0;
    for k in 0..3000 {
        let e = Input::<1>::new(4.0 + 3.0 * (0.004 * k as f64).sin());
        xf = Rk4.step(&full, &xf, &e, dt);
        xr = Rk4.step(&reduced, &xr, &e, dt);
        xe = Exact.step(&reduced, &xe, &e, dt);
        worst = worst.max((xf[5] - xr[0]).abs()).max((xf[5] - xe[0]).abs());
        assert!((xf[3] - xr[1]).abs() < 1e-9 * (1.0 + xf[3].abs()));
    }
    println!(
        "reduced vs full arc length: worst |Δs| = {worst:.3e} m (s = {:.4} m)",
        xf[5]
    );
    assert!(worst < 1e-9);
    // The pose follows from the wheel angle alone: on the circle of radius ρ.
    let pose = config.pose_after(&State::<3>::zeros(), xf[5] / config.arc_gain());
    assert!((pose - State::<3>::new(xf[0], xf[1], xf[2])).amax() < 1e-9);
}

#[test]
fn transfer_function_and_state_space_agree() {
    let config = MasterSlave::new(0.5, geometry()).unwrap();
    let m = MasterSlaveDrive::new(config, 40.0, 3.0).unwrap();
    let (num, den) = m.transfer_function();
    assert!((num[0] - R * 1.5 / 2.0 * 40.0).abs() < 1e-14);
    assert_eq!(den, [1.0, 3.0, 0.0]);
    let (a, b) = m.state_matrices();
    // C (sI − A)⁻¹ B at a test frequency equals num / den.
    let s = 0.7;
    let g = (nalgebra::Matrix2::identity() * s - a)
        .try_inverse()
        .unwrap()
        * b;
    assert!((g[0] - num[0] / (s * s + 3.0 * s)).abs() < 1e-12);
    // Exact step reaches the steady arc speed.
    let x = integrate_fixed(
        Exact,
        &m,
        &State::<2>::zeros(),
        &Input::<1>::new(2.0),
        1.0,
        20,
    );
    assert!((m.derivative(&x, &Input::<1>::new(2.0))[0] - m.steady_arc_speed(2.0)).abs() < 1e-12);
}

#[test]
fn edge_ratios_line_and_spin() {
    let line = MasterSlave::new(1.0, geometry()).unwrap();
    assert_eq!(line.turning_radius(), f64::INFINITY);
    assert_eq!(line.angular_rate(10.0), 0.0);
    assert!((line.arc_speed(10.0) - R * 10.0).abs() < 1e-15);
    let spin = MasterSlave::new(-1.0, geometry()).unwrap();
    assert_eq!(spin.turning_radius(), 0.0);
    assert_eq!(spin.arc_speed(10.0), 0.0);
    assert!((spin.angular_rate(10.0) - R * 10.0 / B).abs() < 1e-14);
    assert_eq!(spin.left_voltage(5.0), -5.0);
    // Spin in place: pose changes heading only.
    let p = spin.pose_after(&State::<3>::new(1.0, 2.0, 0.3), 7.0);
    assert!((p[0] - 1.0).abs() < 1e-15 && (p[1] - 2.0).abs() < 1e-15);
    assert!((p[2] - 0.3 - R * 7.0 / B).abs() < 1e-14);
    // Full model at α = −1 spins in place too.
    let model = WithArcLength {
        drive: drive(0.004),
        ratio: -1.0,
    };
    let x = integrate_fixed(
        Rk4,
        &model,
        &State::<6>::zeros(),
        &Input::<1>::new(6.0),
        1e-3,
        2000,
    );
    assert!(x[0].abs() < 1e-12 && x[1].abs() < 1e-12 && x[2] > 1.0);
}

#[test]
fn ratio_out_of_range_rejected() {
    for bad in [1.0000001, -1.5, 2.0] {
        assert!(matches!(
            MasterSlave::new(bad, geometry()),
            Err(Error::OutOfRange { name: "ratio", .. })
        ));
    }
    assert!(matches!(
        MasterSlave::new(f64::NAN, geometry()),
        Err(Error::NotFinite { name: "ratio", .. })
    ));
    let c = MasterSlave::new(0.0, geometry()).unwrap();
    assert!(matches!(
        MasterSlaveDrive::new(c, 0.0, 1.0),
        Err(Error::NotPositive {
            name: "input_gain",
            ..
        })
    ));
    assert!(matches!(
        MasterSlaveDrive::new(c, 1.0, -1.0),
        Err(Error::NotPositive {
            name: "decay_rate",
            ..
        })
    ));
    assert!(MasterSlaveDrive::new(c, 1.0, f64::INFINITY).is_err());
}

#[test]
fn reduced_model_from_a_motor_uses_k1_and_the_total_decay_rate() {
    use diffdrive::motor::{DcMotor, DcMotorParams};
    let motor =
        DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(1e-4)).unwrap();
    let config = MasterSlave::new(0.2, geometry()).unwrap();
    let m = MasterSlaveDrive::from_motor(config, &motor);
    assert_eq!(m.input_gain(), motor.k1());
    assert!((m.decay_rate() - (motor.k2() + 1e-4 / motor.total_inertia())).abs() < 1e-12);
}

#[test]
fn reduced_model_fastest_rate_is_k2() {
    let model =
        MasterSlaveDrive::new(MasterSlave::new(0.4, geometry()).unwrap(), 80.0, 37.5).unwrap();
    let (a, _) = model.state_matrices();
    let numeric = a
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    let lambda = model.fastest_rate().unwrap();
    assert!(
        (lambda - numeric).abs() < 1e-12 * numeric,
        "{lambda} vs {numeric}"
    );
    let bound = <Rk4 as FixedStep<MasterSlaveDrive, 2, 1>>::STABILITY_BOUND;
    assert!(diffdrive::integrate::check_stable_step(Rk4, &model, bound / lambda * 0.999).is_ok());
    assert!(matches!(
        diffdrive::integrate::check_stable_step(Rk4, &model, bound / lambda * 1.001),
        Err(Error::StepTooLarge { .. })
    ));
    assert!(diffdrive::integrate::check_stable_step(Exact, &model, 1e3).is_ok());
}
