//! Tests of `diffdrive::kinematics` (notes §6, §9 A1).

use diffdrive::integrate::integrate_fixed;
use diffdrive::kinematics::{Unicycle, WheelGeometry, controllability_matrix, is_controllable};
use diffdrive::{Dynamics, Error, Exact, ExactStep, Input, Rk4, State};
use nalgebra::{Matrix3, Matrix3x2};
use proptest::prelude::*;

/// Central finite-difference Jacobians of the unicycle derivative, an independent
/// reference for the analytic ones.
fn fd_jacobians(x: &State<3>, u: &Input<2>) -> (Matrix3<f64>, Matrix3x2<f64>) {
    let h = 1e-6;
    let mut a = Matrix3::zeros();
    let mut b = Matrix3x2::zeros();
    for j in 0..3 {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        let d = (Unicycle.derivative(&xp, u) - Unicycle.derivative(&xm, u)) / (2.0 * h);
        a.set_column(j, &d);
    }
    for j in 0..2 {
        let mut up = *u;
        let mut um = *u;
        up[j] += h;
        um[j] -= h;
        let d = (Unicycle.derivative(x, &up) - Unicycle.derivative(x, &um)) / (2.0 * h);
        b.set_column(j, &d);
    }
    (a, b)
}

proptest! {
    #[test]
    fn jacobians_match_central_differences(
        x in -5.0..5.0f64, y in -5.0..5.0f64, psi in -7.0..7.0f64,
        v in -2.0..2.0f64, w in -3.0..3.0f64,
    ) {
        let s = State::<3>::new(x, y, psi);
        let u = Input::<2>::new(v, w);
        let (a, b) = Unicycle::linearize(&s, &u);
        let (fa, fb) = fd_jacobians(&s, &u);
        prop_assert!((a - fa).amax() < 1e-7, "A error {}", (a - fa).amax());
        prop_assert!((b - fb).amax() < 1e-7, "B error {}", (b - fb).amax());
    }

    #[test]
    fn wheel_body_round_trip(
        r in 0.005..0.5f64, half in 0.01..1.0f64,
        wr in -100.0..100.0f64, wl in -100.0..100.0f64,
    ) {
        let g = WheelGeometry::new(r, half).unwrap();
        let (v, w) = g.body_velocity(wr, wl);
        let (wr2, wl2) = g.wheel_speeds(v, w);
        prop_assert!((wr2 - wr).abs() <= 1e-12 * (1.0 + wr.abs()));
        prop_assert!((wl2 - wl).abs() <= 1e-12 * (1.0 + wl.abs()));
        let (v2, w2) = g.body_velocity(wr2, wl2);
        prop_assert!((v2 - v).abs() <= 1e-12 * (1.0 + v.abs()));
        prop_assert!((w2 - w).abs() <= 1e-12 * (1.0 + w.abs()));
    }

    #[test]
    fn controllable_iff_moving(psi in -7.0..7.0f64, v in 0.01..3.0f64, sign in prop::bool::ANY, w in -3.0..3.0f64) {
        let v = if sign { v } else { -v };
        let s = State::<3>::new(0.0, 0.0, psi);
        let (a, b) = Unicycle::linearize(&s, &Input::<2>::new(v, w));
        prop_assert!(is_controllable(&a, &b, 1e-9).unwrap());
        let (a0, b0) = Unicycle::linearize(&s, &Input::<2>::new(0.0, w));
        prop_assert!(!is_controllable(&a0, &b0, 1e-9).unwrap());
    }
}

#[test]
fn wheel_speeds_follow_eq_13_14() {
    let g = WheelGeometry::new(0.03, 0.06).unwrap();
    // Spin in place: equal and opposite wheels, v = 0, ω = r ω_r / b.
    let (v, w) = g.body_velocity(4.0, -4.0);
    assert!(v.abs() < 1e-15);
    assert!((w - 0.03 * 4.0 / 0.06).abs() < 1e-14);
    // Pivot about the left wheel: ω_l = 0 puts the instantaneous centre b to the left.
    let (v, w) = g.body_velocity(10.0, 0.0);
    assert!((v / w - 0.06).abs() < 1e-14);
}

#[test]
fn geometry_rejects_bad_values() {
    assert!(matches!(
        WheelGeometry::new(0.0, 0.1),
        Err(Error::NotPositive {
            name: "wheel_radius",
            ..
        })
    ));
    assert!(matches!(
        WheelGeometry::new(0.03, -0.1),
        Err(Error::NotPositive {
            name: "half_track",
            ..
        })
    ));
    assert!(matches!(
        WheelGeometry::new(f64::NAN, 0.1),
        Err(Error::NotFinite {
            name: "wheel_radius",
            ..
        })
    ));
    assert!(matches!(
        WheelGeometry::new(0.03, f64::INFINITY),
        Err(Error::NotFinite {
            name: "half_track",
            ..
        })
    ));
}

#[test]
fn controllability_matrix_layout_and_tolerance() {
    let s = State::<3>::new(0.0, 0.0, 0.0);
    let (a, b) = Unicycle::linearize(&s, &Input::<2>::new(2.0, 0.0));
    let c = controllability_matrix(&a, &b);
    assert_eq!(c.shape(), (3, 6));
    // AB's second column is A·(0,0,1) = (−v sin ψ, v cos ψ, 0) = (0, 2, 0).
    assert_eq!(c[(1, 3)], 2.0);
    assert_eq!(c.columns(4, 2).amax(), 0.0, "A²B = 0 for the unicycle");
    // A speed far below the tolerance reads as standing still.
    let (a, b) = Unicycle::linearize(&s, &Input::<2>::new(1e-12, 0.0));
    assert!(!is_controllable(&a, &b, 1e-9).unwrap());
    assert!(is_controllable(&a, &b, 0.0).unwrap());
    assert!(matches!(
        is_controllable(&a, &b, -1.0),
        Err(Error::Negative {
            name: "tolerance",
            ..
        })
    ));
    let mut bad = a;
    bad[(0, 0)] = f64::NAN;
    assert!(is_controllable(&bad, &b, 1e-9).is_err());
}

/// The closed-form arc, written independently of `exact_step` from the centre of
/// rotation: `x(t) = x0 + (v/ω)(sin(ψ0 + ωt) − sin ψ0)`, `y = y0 − (v/ω)(cos(ψ0 + ωt) − cos ψ0)`.
fn arc(x0: &State<3>, v: f64, w: f64, t: f64) -> State<3> {
    let p = x0[2] + w * t;
    State::<3>::new(
        x0[0] + v / w * (p.sin() - x0[2].sin()),
        x0[1] - v / w * (p.cos() - x0[2].cos()),
        p,
    )
}

#[test]
fn exact_step_is_the_arc_and_the_line() {
    let x0 = State::<3>::new(0.3, -0.2, 0.7);
    let u = Input::<2>::new(0.8, 1.3);
    let e = Unicycle.exact_step(&x0, &u, 2.0);
    assert!((e - arc(&x0, 0.8, 1.3, 2.0)).amax() < 1e-14);
    // ω = 0: straight line along the heading.
    let e = Unicycle.exact_step(&x0, &Input::<2>::new(0.8, 0.0), 2.0);
    let line = State::<3>::new(0.3 + 1.6 * 0.7f64.cos(), -0.2 + 1.6 * 0.7f64.sin(), 0.7);
    assert!((e - line).amax() < 1e-15);
    // Tiny ω goes through the series branch and must agree with the arc.
    let w = 1e-5;
    let e = Unicycle.exact_step(&x0, &Input::<2>::new(0.8, w), 2.0);
    assert!((e - arc(&x0, 0.8, w, 2.0)).amax() < 1e-10);
    // Many exact steps compose to one.
    let many = integrate_fixed(Exact, &Unicycle, &x0, &u, 0.02, 100);
    assert!((many - arc(&x0, 0.8, 1.3, 2.0)).amax() < 1e-13);
}

#[test]
fn rk4_global_error_slope_against_the_exact_arc() {
    let x0 = State::<3>::new(0.1, 0.2, 0.4);
    let (v, w) = (1.0, 1.5);
    let u = Input::<2>::new(v, w);
    let horizon = 4.0; // heading turns through 6 rad
    let reference = arc(&x0, v, w, horizon);
    let dts = [0.1, 0.05, 0.025, 0.0125];
    let points: Vec<(f64, f64)> = dts
        .iter()
        .map(|&dt| {
            let n = (horizon / dt).round() as usize;
            let x = integrate_fixed(Rk4, &Unicycle, &x0, &u, dt, n);
            (dt.ln(), (x - reference).norm().ln())
        })
        .collect();
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let slope = sxy / sxx;
    println!("RK4 vs exact arc: global-error slope {slope:.4}");
    assert!((3.8..=4.2).contains(&slope), "slope {slope}");
}
