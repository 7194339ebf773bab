//! Tests of `diffdrive::adaptive` (integrators, zero-order hold): Dormand–Prince 5(4) against the
//! closed-form motor step response and the unicycle's exact arc.

use diffdrive::adaptive::DormandPrince;
use diffdrive::kinematics::Unicycle;
use diffdrive::lanes::{Gather, Real, SinCos};
use diffdrive::motor::{DcMotor, DcMotorParams};
use diffdrive::{Dynamics, Error, ExactStep, Input, State};

const TOLERANCES: [f64; 4] = [1e-4, 1e-6, 1e-8, 1e-10];

fn motor() -> DcMotor {
    DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(1e-3)).unwrap()
}

fn motor_response(m: &DcMotor, e: f64, t: f64) -> f64 {
    m.dc_gain() * e * (1.0 - (-m.decay_rate() * t).exp())
}

#[test]
fn motor_error_tracks_the_tolerance() {
    let m = motor();
    let (e, t1) = (5.0, 0.3);
    let reference = motor_response(&m, e, t1);
    let mut previous = f64::INFINITY;
    for tol in TOLERANCES {
        let sol = DormandPrince::new(tol, tol)
            .unwrap()
            .integrate(&m, &State::<1>::zeros(), &Input::<1>::new(e), 0.0, t1)
            .unwrap();
        let err = (sol.state[0] - reference).abs();
        let scale = tol * (1.0 + reference.abs());
        assert!(err < 10.0 * scale, "tol {tol}: error {err}");
        assert!(
            err < previous,
            "tol {tol}: error {err} not below {previous}"
        );
        previous = err;
        // FSAL: f(x0), one probe for the starting step, then six per attempt.
        assert_eq!(sol.evaluations, 2 + 6 * (sol.steps + sol.rejected));
    }
}

#[test]
fn unicycle_error_tracks_the_tolerance_on_an_exact_arc() {
    let x0 = State::<3>::new(0.3, -0.2, 0.5);
    let u = Input::<2>::new(1.2, 0.7);
    let t1 = 10.0;
    let reference = Unicycle.exact_step(&x0, &u, t1);
    let mut steps = Vec::new();
    for tol in TOLERANCES {
        let sol = DormandPrince::new(tol, tol)
            .unwrap()
            .integrate(&Unicycle, &x0, &u, 0.0, t1)
            .unwrap();
        let err = (sol.state - reference).amax();
        assert!(
            err < 20.0 * tol * (1.0 + reference.amax()),
            "tol {tol}: error {err}"
        );
        steps.push(sol.steps as f64);
    }
    // A fifth-order method needs ≈ tol^(−1/5) steps: ×10 over six decades ≈ 15.8.
    let growth = steps[3] / steps[0];
    assert!((8.0..32.0).contains(&growth), "steps {steps:?}");
}

#[test]
fn states_at_requested_times_match_the_closed_form() {
    let m = motor();
    let times = [0.0, 0.01, 0.05, 0.05, 0.2, 0.31];
    let w0 = 3.0;
    let dp = DormandPrince::new(1e-10, 1e-10).unwrap();
    let states = dp
        .integrate_to_times(&m, &State::<1>::new(w0), &Input::<1>::new(4.0), 0.0, &times)
        .unwrap();
    for (&t, x) in times.iter().zip(&states) {
        let reference = m.exact_step(&State::<1>::new(w0), &Input::<1>::new(4.0), t)[0];
        assert!((x[0] - reference).abs() < 1e-8, "t = {t}");
    }
}

#[test]
fn zero_length_interval_returns_the_initial_state() {
    let sol = DormandPrince::new(1e-6, 1e-6)
        .unwrap()
        .integrate(
            &motor(),
            &State::<1>::new(2.0),
            &Input::<1>::new(1.0),
            1.0,
            1.0,
        )
        .unwrap();
    assert_eq!((sol.state[0], sol.steps, sol.rejected), (2.0, 0, 0));
}

#[test]
fn bad_tolerances_and_settings_are_rejected_by_name() {
    for (rtol, atol, name) in [
        (f64::NAN, 1e-6, "rtol"),
        (-1e-6, 1e-6, "rtol"),
        (2.0, 1e-6, "rtol"),
        (1e-6, -1.0, "atol"),
        (1e-6, f64::INFINITY, "atol"),
        (0.0, 0.0, "atol"),
    ] {
        let e = DormandPrince::new(rtol, atol).unwrap_err();
        assert!(
            matches!(e, Error::NotFinite { name: n, .. } | Error::OutOfRange { name: n, .. }
                | Error::Negative { name: n, .. } | Error::Invalid { name: n, .. } if n == name),
            "{rtol}, {atol}: {e}"
        );
    }
    let dp = DormandPrince::new(1e-6, 0.0).unwrap();
    assert!(matches!(
        dp.with_max_steps(0),
        Err(Error::Invalid {
            name: "max_steps",
            ..
        })
    ));
    assert!(matches!(
        dp.with_initial_step(0.0),
        Err(Error::NotPositive {
            name: "initial_step",
            ..
        })
    ));
    assert!(matches!(
        dp.with_min_step(-1.0),
        Err(Error::Negative {
            name: "min_step",
            ..
        })
    ));
    let m = motor();
    let (x, u) = (State::<1>::zeros(), Input::<1>::new(1.0));
    assert!(matches!(
        dp.integrate(&m, &x, &u, 1.0, 0.5),
        Err(Error::Invalid { name: "t1", .. })
    ));
    assert!(matches!(
        dp.integrate(&m, &x, &u, f64::NAN, 0.5),
        Err(Error::NotFinite { name: "t0", .. })
    ));
    assert!(matches!(
        dp.integrate(&m, &State::<1>::new(f64::NAN), &u, 0.0, 0.5),
        Err(Error::NotFinite { name: "state", .. })
    ));
    assert!(matches!(
        dp.integrate_to_times(&m, &x, &u, 0.0, &[0.1, 0.05]),
        Err(Error::NotMonotone {
            name: "times",
            index: 1,
            ..
        })
    ));
}

#[test]
fn running_out_of_steps_or_below_min_step_fails_with_a_reason() {
    let m = motor();
    let (x, u) = (State::<1>::zeros(), Input::<1>::new(5.0));
    let few = DormandPrince::new(1e-12, 1e-12)
        .unwrap()
        .with_max_steps(3)
        .unwrap();
    assert!(matches!(
        few.integrate(&m, &x, &u, 0.0, 1.0),
        Err(Error::IntegrationFailed { .. })
    ));
    let coarse = DormandPrince::new(1e-12, 1e-12)
        .unwrap()
        .with_min_step(0.01)
        .unwrap();
    let e = coarse.integrate(&m, &x, &u, 0.0, 1.0).unwrap_err();
    assert!(e.to_string().contains("min_step"), "{e}");
}

/// `ẋ = x²` from x0 = 1 blows up at t = 1.
struct BlowUp;
impl Dynamics<1, 1> for BlowUp {
    type Params<'a, R: Real> = ();
    fn params<'a, R: Real>(_: &Gather<'a, Self>) {}
    fn eval<R: Real>(_: &(), x: &[R; 1], _: &[R; 1], _: &SinCos<R>) -> [R; 1] {
        [x[0] * x[0]]
    }
}

/// A model that returns NaN once the state passes 1.
struct NanBeyondOne;
impl Dynamics<1, 1> for NanBeyondOne {
    type Params<'a, R: Real> = ();
    fn params<'a, R: Real>(_: &Gather<'a, Self>) {}
    fn eval<R: Real>(_: &(), x: &[R; 1], _: &[R; 1], _: &SinCos<R>) -> [R; 1] {
        [R::select(
            x[0].gt(R::splat(1.0)),
            R::splat(f64::NAN),
            R::splat(1.0),
        )]
    }
}

#[test]
fn blow_up_and_nan_are_reported_not_returned() {
    let dp = DormandPrince::new(1e-8, 1e-8).unwrap();
    let (x, u) = (State::<1>::new(1.0), Input::<1>::zeros());
    assert!(matches!(
        dp.integrate(&BlowUp, &x, &u, 0.0, 2.0),
        Err(Error::IntegrationFailed { .. })
    ));
    // Up to t = 0.9 the solution 1/(1 − t) = 10 is met to the tolerance.
    let sol = dp.integrate(&BlowUp, &x, &u, 0.0, 0.9).unwrap();
    assert!((sol.state[0] - 10.0).abs() < 1e-5, "{}", sol.state[0]);
    let r = dp.integrate(&NanBeyondOne, &State::<1>::zeros(), &u, 0.0, 2.0);
    assert!(matches!(r, Err(Error::IntegrationFailed { .. })), "{r:?}");
}
