//! Tests of `diffdrive::hand_point` (notes §8).

use diffdrive::hand_point::{
    CircleReference, FigureEightReference, HandPoint, HandPointUnicycle, HandReference, HandTracker,
};
use diffdrive::kinematics::Unicycle;
use diffdrive::rollout::Controller;
use diffdrive::{Dynamics, Error, FixedStep, Input, Rk4, State};
use nalgebra::{Matrix2, Vector2};
use proptest::prelude::*;

proptest! {
    #[test]
    fn input_matrix_times_its_inverse_is_identity(psi in -10.0..10.0f64, l in prop_oneof![-2.0..-0.01f64, 0.01..2.0f64]) {
        let h = HandPoint::new(l).unwrap();
        let p = h.input_matrix(psi) * h.input_matrix_inverse(psi);
        prop_assert!((p - Matrix2::identity()).amax() < 1e-12);
        prop_assert!((h.input_matrix(psi).determinant() - l).abs() < 1e-12);
        // `unicycle_input` is the inverse applied to u, and `hand_velocity` the forward map.
        let u = Vector2::new(0.3, -0.7);
        let vw = h.unicycle_input(psi, &u);
        let back = h.hand_velocity(&State::<3>::new(1.0, 2.0, psi), &vw);
        prop_assert!((back - u).amax() < 1e-12);
        prop_assert!((h.heading_rate(psi, &u) - vw[1]).abs() < 1e-12);
    }
}

#[test]
fn zero_or_non_finite_offset_rejected() {
    assert!(matches!(
        HandPoint::new(0.0),
        Err(Error::Invalid { name: "offset", .. })
    ));
    assert!(matches!(
        HandPoint::new(f64::NAN),
        Err(Error::NotFinite { .. })
    ));
    let c = Vector2::zeros();
    assert!(FigureEightReference::new(c, 0.0, 1.0, 1.0, 1).is_err());
    assert!(FigureEightReference::new(c, 1.0, -1.0, 1.0, 1).is_err());
    assert!(FigureEightReference::new(c, 1.0, 1.0, f64::NAN, 1).is_err());
    assert!(FigureEightReference::new(c, 1.0, 1.0, 1.0, 0).is_err());
    assert!(FigureEightReference::new(Vector2::new(f64::INFINITY, 0.0), 1.0, 1.0, 1.0, 1).is_err());
}

/// An arbitrary, non-smooth hand-velocity command (m/s).
fn command(t: f64) -> Vector2<f64> {
    Vector2::new(
        0.4 * (1.7 * t).sin() + 0.2,
        0.3 * (0.9 * t).cos() - 0.1 * (t > 2.0) as i32 as f64,
    )
}

#[test]
fn hand_velocity_equals_the_commanded_u() {
    // Through the linearised plant, z must integrate u exactly: z(T) = z(0) + Σ u_k dt
    // (an independent reference: no robot model in it).
    let hand = HandPoint::new(0.15).unwrap();
    let plant = HandPointUnicycle::new(hand);
    let dt = 0.01;
    let mut x = State::<3>::new(0.2, -0.1, 0.5);
    let mut z_ref = hand.position(&x);
    for k in 0..500 {
        let u = command(k as f64 * dt);
        let z0 = hand.position(&x);
        x = Rk4.step(&plant, &x, &u, dt);
        // Per step, the finite difference of z is the commanded u (to RK4 accuracy).
        let fd = (hand.position(&x) - z0) / dt;
        assert!((fd - u).amax() < 1e-8, "step {k}: {fd} vs {u}");
        z_ref += u * dt;
    }
    assert!((hand.position(&x) - z_ref).amax() < 1e-8);
}

#[test]
fn hand_velocity_matches_finite_difference_along_open_loop_path() {
    // Arbitrary (v, ω)(t), fine steps: central difference of z equals T(ψ)(v, ω).
    let hand = HandPoint::new(-0.2).unwrap();
    let dt = 1e-3;
    let vw = |t: f64| Input::<2>::new(0.5 + 0.3 * (2.0 * t).sin(), 1.2 * (1.3 * t).cos());
    let mut x = State::<3>::new(0.0, 0.0, 0.0);
    let mut prev = x;
    for k in 0..3000 {
        let t = k as f64 * dt;
        let next = Rk4.step(&Unicycle, &x, &vw(t), dt);
        if k > 0 && k % 100 == 0 {
            // Input is constant over [t-dt, t+dt] only to O(dt); compare at O(dt) tolerance.
            let fd = (hand.position(&next) - hand.position(&prev)) / (2.0 * dt);
            let model = hand.hand_velocity(&x, &vw(t));
            assert!((fd - model).amax() < 5e-3, "t = {t}: {fd} vs {model}");
        }
        prev = x;
        x = next;
    }
}

/// Closed-loop run of the tracker; returns (t, |z − z_d|) samples.
fn track<R: HandReference>(
    tracker: &HandTracker<R>,
    x0: State<3>,
    dt: f64,
    steps: usize,
) -> Vec<(f64, f64)> {
    let mut x = x0;
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * dt;
        let (zd, _) = tracker.reference().reference(0, t);
        out.push((t, (tracker.hand().position(&x) - zd).norm()));
        let u = tracker.control(0, t, &x);
        x = Rk4.step(&Unicycle, &x, &u, dt);
    }
    out
}

/// Least-squares slope of ln(error) against t over `[t0, t1]`: minus the decay rate.
fn decay_rate(samples: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let pts: Vec<(f64, f64)> = samples
        .iter()
        .filter(|(t, _)| (t0..=t1).contains(t))
        .map(|&(t, e)| (t, e.ln()))
        .collect();
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    -sxy / sxx
}

#[test]
fn tracking_error_decays_at_rate_k_on_a_circle() {
    let k = 2.0;
    let hand = HandPoint::new(0.1).unwrap();
    let circle = CircleReference::new(Vector2::zeros(), 1.0, 0.5, 1).unwrap();
    let tracker = HandTracker::new(hand, Vector2::new(k, k), circle).unwrap();
    let samples = track(&tracker, State::<3>::new(-0.5, 0.3, 2.0), 1e-4, 25_000);
    let rate = decay_rate(&samples, 0.1, 2.5);
    println!("circle: measured decay rate {rate:.4} (K = {k})");
    assert!((rate - k).abs() < 0.02 * k, "rate {rate}");
}

#[test]
fn tracking_error_decays_at_rate_k_on_a_figure_eight() {
    let k = 3.0;
    let hand = HandPoint::new(0.1).unwrap();
    let eight = FigureEightReference::new(Vector2::new(0.5, 0.0), 1.0, 0.5, 0.4, 1).unwrap();
    let tracker = HandTracker::new(hand, Vector2::new(k, k), eight).unwrap();
    let samples = track(&tracker, State::<3>::new(0.0, 0.8, -1.0), 1e-4, 20_000);
    let rate = decay_rate(&samples, 0.1, 2.0);
    println!("figure eight: measured decay rate {rate:.4} (K = {k})");
    assert!((rate - k).abs() < 0.02 * k, "rate {rate}");
}

#[test]
fn figure_eight_velocity_is_the_derivative_of_its_position() {
    let eight = FigureEightReference::new(Vector2::new(0.5, -1.0), 1.2, 0.4, 0.7, 4).unwrap();
    let h = 1e-6;
    for robot in 0..4 {
        for i in 0..20 {
            let t = 0.37 * i as f64;
            let (_, v) = eight.reference(robot, t);
            let fd =
                (eight.reference(robot, t + h).0 - eight.reference(robot, t - h).0) / (2.0 * h);
            assert!((fd - v).amax() < 1e-8);
        }
    }
    // Crosses itself at the centre: θ = 0 and θ = π.
    let (z0, _) = eight.reference(0, 0.0);
    let (zpi, _) = eight.reference(0, std::f64::consts::PI / 0.7);
    assert!((z0 - Vector2::new(0.5, -1.0)).amax() < 1e-12);
    assert!((zpi - z0).amax() < 1e-12);
}

#[test]
fn hand_point_plant_heading_follows_internal_dynamics() {
    let hand = HandPoint::new(0.3).unwrap();
    let plant = HandPointUnicycle::new(hand);
    let x = State::<3>::new(1.0, 2.0, 0.8);
    let u = Vector2::new(-0.2, 0.5);
    let d = plant.derivative(&x, &u);
    let expected = (-(0.8f64).sin() * -0.2 + 0.8f64.cos() * 0.5) / 0.3;
    assert!((d[2] - expected).abs() < 1e-14);
    assert!((hand.heading_rate(0.8, &u) - expected).abs() < 1e-14);
}

/// A slice of a formation rolled out on its own with `with_first_robot` gives the same
/// bits as those robots in the whole batch: on the SIMD path (circle, RK4) and the
/// generic one (figure eight, Euler), from a slice start that is not a block multiple.
#[test]
fn first_robot_makes_a_slice_of_a_formation_roll_out_as_in_the_whole() {
    use diffdrive::Euler;
    use diffdrive::rollout::{Batch, InitialStates, Output, rollout_closed_loop};
    let (robots, steps, dt) = (45, 200, 0.01);
    let (first, len) = (13, 21);
    let hand = HandPoint::new(0.1).unwrap();
    let x0: Vec<f64> = (0..robots)
        .flat_map(|n| [0.01 * n as f64, -0.02 * n as f64, 0.05 * n as f64])
        .collect();
    let circle = CircleReference::new(Vector2::new(0.2, -0.1), 1.0, 0.5, robots).unwrap();
    let eight = FigureEightReference::new(Vector2::zeros(), 1.0, 0.5, 0.4, robots).unwrap();
    assert_eq!(circle.first_robot(), 0);
    assert_eq!(circle.with_first_robot(first).first_robot(), first);
    for n in 0..len {
        assert_eq!(
            circle.with_first_robot(first).phase(n).to_bits(),
            circle.phase(first + n).to_bits()
        );
    }
    let whole = Batch::new(robots, steps, dt, Output::Final).unwrap();
    let part = Batch::new(len, steps, dt, Output::Final).unwrap();
    let slice_x0 = &x0[3 * first..3 * (first + len)];

    let tracker = HandTracker::new(hand, Vector2::new(2.0, 3.0), circle).unwrap();
    let sliced =
        HandTracker::new(hand, Vector2::new(2.0, 3.0), circle.with_first_robot(first)).unwrap();
    let mut all = whole.zeroed_output(3).unwrap();
    let mut some = part.zeroed_output(3).unwrap();
    let init = InitialStates::new(&x0, robots);
    rollout_closed_loop(Rk4, &[Unicycle], &tracker, init, &whole, &mut all).unwrap();
    let init = InitialStates::new(slice_x0, len);
    rollout_closed_loop(Rk4, &[Unicycle], &sliced, init, &part, &mut some).unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&some), bits(&all[3 * first..3 * (first + len)]));

    let tracker = HandTracker::new(hand, Vector2::new(2.0, 3.0), eight).unwrap();
    let sliced =
        HandTracker::new(hand, Vector2::new(2.0, 3.0), eight.with_first_robot(first)).unwrap();
    let init = InitialStates::new(&x0, robots);
    rollout_closed_loop(Euler, &[Unicycle], &tracker, init, &whole, &mut all).unwrap();
    let init = InitialStates::new(slice_x0, len);
    rollout_closed_loop(Euler, &[Unicycle], &sliced, init, &part, &mut some).unwrap();
    assert_eq!(bits(&some), bits(&all[3 * first..3 * (first + len)]));
    // Without the offset the slice would track other robots' phases.
    let init = InitialStates::new(slice_x0, len);
    rollout_closed_loop(Euler, &[Unicycle], &tracker, init, &part, &mut some).unwrap();
    assert_ne!(bits(&some), bits(&all[3 * first..3 * (first + len)]));
}

/// Issue 11, item 5: lengths whose reciprocal or products overflow are refused at
/// construction, naming the parameter (each of these made every output NaN).
#[test]
fn lengths_whose_derived_quantities_overflow_are_refused_by_name() {
    for offset in [5e-324, -5e-324, 1e308, -1e308, 1e200] {
        match HandPoint::new(offset) {
            Err(Error::Invalid { name, .. }) => assert_eq!(name, "offset"),
            other => panic!("offset {offset}: {other:?}"),
        }
    }
    let center = Vector2::zeros();
    match CircleReference::new(center, 1e308, 0.5, 1) {
        Err(Error::Invalid { name, .. }) => assert_eq!(name, "radius"),
        other => panic!("radius 1e308: {other:?}"),
    }
    match CircleReference::new(center, 1e150, 1e200, 1) {
        Err(Error::Invalid { name, .. }) => assert_eq!(name, "angular_rate"),
        other => panic!("radius · rate overflow: {other:?}"),
    }
    match FigureEightReference::new(center, 1e308, 1.0, 0.5, 1) {
        Err(Error::Invalid { name, .. }) => assert_eq!(name, "half_width"),
        other => panic!("half_width 1e308: {other:?}"),
    }
    // The bounds are 2^±511: inside, accepted; the tracker then stays finite.
    assert!(HandPoint::new(1e-150).is_ok() && HandPoint::new(-1e150).is_ok());
    let tracker = HandTracker::new(
        HandPoint::new(1e150).unwrap(),
        Vector2::new(2.0, 2.0),
        CircleReference::new(center, 1e150, 0.5, 1).unwrap(),
    )
    .unwrap();
    let u = tracker.control(0, 0.3, &State::<3>::new(1.0, 2.0, 0.4));
    assert!(u.iter().all(|x| x.is_finite()), "{u:?}");
}
