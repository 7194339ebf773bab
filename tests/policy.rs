//! Closed loops through user code: a [`Policy`] around compiled models, runtime-size
//! [`BatchDynamics`] models, `control_period`, recorded inputs, and the exact
//! linearisation of every model. References are written here step by step with the
//! scalar methods (`FixedStep::step`), independent of the batch drivers.

use diffdrive::batch::{self, BatchDynamics, Compiled, Inputs, linearize_batch, rollout_batch};
use diffdrive::calibration::{WheelCalibration, WheelKinematics};
use diffdrive::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive::hand_point::{CircleReference, HandPoint, HandPointUnicycle, HandTracker};
use diffdrive::kinematics::{Unicycle, WheelGeometry};
use diffdrive::linearize::linearize;
use diffdrive::master_slave::{MasterSlave, MasterSlaveDrive};
use diffdrive::motor::{CurrentDrivenMotor, DcMotor, DcMotorParams, FirstOrderMotor};
use diffdrive::policy::{Exchange, Policy, Sampled, rollout_policy};
use diffdrive::pwm::PwmMotor;
use diffdrive::rollout::{
    Batch, Controls, InitialStates, Output, rollout, rollout_closed_loop,
    rollout_closed_loop_recorded,
};
use diffdrive::uav::{ConstrainedUnicycle, SpeedMap, UavDrive, UavEmulator};
use diffdrive::{Controller, Dynamics, Error, Euler, FixedStep, Input, Rk4, State};
use nalgebra::{DMatrix, Vector2};

const N: usize = 13;
const T: usize = 57;
const DT: f64 = 0.01;

fn initial() -> Vec<f64> {
    (0..N * 3).map(|i| (0.7 * i as f64).cos()).collect()
}

/// A PD-like law toward the origin, with a state of its own (a step counter that
/// shifts the gain), so that a policy differs from a pure feedback law.
struct Homing {
    calls: usize,
}

impl Homing {
    fn law(calls: usize, x: &[f64]) -> [f64; 2] {
        let gain = 0.5 + 0.01 * calls as f64;
        let dist = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let bearing = (-x[1]).atan2(-x[0]) - x[2];
        [gain * dist, 2.0 * bearing.sin()]
    }
}

impl Policy for Homing {
    fn control(&mut self, _t: f64, states: &[f64], controls: &mut [f64]) -> diffdrive::Result<()> {
        for (x, u) in states.chunks_exact(3).zip(controls.chunks_exact_mut(2)) {
            u.copy_from_slice(&Self::law(self.calls, x));
        }
        self.calls += 1;
        Ok(())
    }
}

/// The closed loop written out robot by robot with the scalar RK4 step.
fn reference(period: usize) -> (Vec<f64>, Vec<f64>) {
    let x0 = initial();
    let mut out = vec![0.0; N * (T + 1) * 3];
    let mut applied = vec![0.0; N * T * 2];
    for n in 0..N {
        let mut x = State::<3>::from_column_slice(&x0[n * 3..n * 3 + 3]);
        out[n * (T + 1) * 3..][..3].copy_from_slice(x.as_slice());
        let mut u = [0.0; 2];
        for k in 0..T {
            if k % period == 0 {
                u = Homing::law(k / period, x.as_slice());
            }
            applied[(n * T + k) * 2..][..2].copy_from_slice(&u);
            x = Rk4.step(&Unicycle, &x, &Input::<2>::from(u), DT);
            out[(n * (T + 1) + k + 1) * 3..][..3].copy_from_slice(x.as_slice());
        }
    }
    (out, applied)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_policy_closes_the_loop_as_the_step_by_step_reference_for_every_period() {
    for period in [1, 3, 32, 100] {
        let (want, want_u) = reference(period);
        let batch = Batch::new(N, T, DT, Output::Trajectory)
            .unwrap()
            .with_control_period(period)
            .unwrap();
        let mut out = batch.zeroed_output(3).unwrap();
        let mut applied = vec![0.0; batch.controls_len(2)];
        let x0 = initial();
        rollout_policy(
            Rk4,
            &[Unicycle],
            &mut Homing { calls: 0 },
            InitialStates::new(&x0, N),
            &batch,
            &mut out,
            Some(&mut applied),
        )
        .unwrap();
        assert!(
            max_diff(&out, &want) < 1e-12,
            "period {period}: {}",
            max_diff(&out, &want)
        );
        // The law reads states that agree to 1e-12 (lanes round their sines and carry
        // the heading), so its inputs agree to that order too; one step off would
        // differ by ~1e-2.
        let du = max_diff(&applied, &want_u);
        assert!(du < 1e-12, "period {period}: {du}");
        // Held for `period` steps: a change only at multiples of the period.
        for n in 0..N {
            for k in 1..T {
                if k % period != 0 {
                    assert_eq!(
                        applied[(n * T + k) * 2..][..2],
                        applied[(n * T + k - 1) * 2..][..2]
                    );
                }
            }
        }
        // Mode B: the final states and the last input.
        let batch_b = Batch::new(N, T, DT, Output::Final)
            .unwrap()
            .with_control_period(period)
            .unwrap();
        let mut fin = batch_b.zeroed_output(3).unwrap();
        let mut last = vec![0.0; batch_b.controls_len(2)];
        rollout_policy(
            Rk4,
            &[Unicycle],
            &mut Homing { calls: 0 },
            InitialStates::new(&x0, N),
            &batch_b,
            &mut fin,
            Some(&mut last),
        )
        .unwrap();
        for n in 0..N {
            assert!(max_diff(&fin[n * 3..][..3], &want[(n * (T + 1) + T) * 3..][..3]) < 1e-12);
            assert!(max_diff(&last[n * 2..][..2], &want_u[(n * T + T - 1) * 2..][..2]) < 1e-12);
        }
    }
}

#[test]
fn a_runtime_size_model_reproduces_the_compiled_one() {
    let x0 = initial();
    let u: Vec<f64> = (0..N * T * 2).map(|i| (0.31 * i as f64).sin()).collect();
    for (method, name) in [(batch::Method::Rk4, "rk4"), (batch::Method::Euler, "euler")] {
        let batch = Batch::new(N, T, DT, Output::Trajectory).unwrap();
        let mut compiled = batch.zeroed_output(3).unwrap();
        let (i, c) = (InitialStates::new(&x0, N), Controls::new(&u, N, T));
        match method {
            batch::Method::Rk4 => rollout(Rk4, &[Unicycle], i, c, &batch, &mut compiled),
            batch::Method::Euler => rollout(Euler, &[Unicycle], i, c, &batch, &mut compiled),
        }
        .unwrap();
        let mut runtime = batch.zeroed_output(3).unwrap();
        let mut model = Compiled::new(&[Unicycle]).unwrap();
        let mut applied = vec![0.0; batch.controls_len(2)];
        rollout_batch(
            method,
            &mut model,
            Inputs::Open(c),
            i,
            &batch,
            &mut runtime,
            Some(&mut applied),
        )
        .unwrap();
        assert!(max_diff(&runtime, &compiled) < 1e-12, "{name}");
        assert_eq!(applied, u, "{name}: applied inputs are the controls");
    }
    // Closed loop through the same policy.
    let (want, want_u) = reference(4);
    let batch = Batch::new(N, T, DT, Output::Trajectory)
        .unwrap()
        .with_control_period(4)
        .unwrap();
    let mut out = batch.zeroed_output(3).unwrap();
    let mut applied = vec![0.0; batch.controls_len(2)];
    let mut model = Compiled::new(&[Unicycle]).unwrap();
    rollout_batch(
        batch::Method::Rk4,
        &mut model,
        Inputs::Closed(&mut Homing { calls: 0 }),
        InitialStates::new(&x0, N),
        &batch,
        &mut out,
        Some(&mut applied),
    )
    .unwrap();
    assert!(max_diff(&out, &want) < 1e-12);
    assert!(max_diff(&applied, &want_u) < 1e-15);
}

fn tracker() -> HandTracker<CircleReference> {
    let reference = CircleReference::new(Vector2::new(0.2, -0.1), 1.0, 0.5, N).unwrap();
    HandTracker::new(
        HandPoint::new(0.1).unwrap(),
        Vector2::new(2.0, 3.0),
        reference,
    )
    .unwrap()
}

#[test]
fn recorded_controls_are_the_laws_output_at_the_recorded_states() {
    let law = tracker();
    let x0 = initial();
    for period in [1, 5] {
        let batch = Batch::new(N, T, DT, Output::Trajectory)
            .unwrap()
            .with_control_period(period)
            .unwrap();
        let mut out = batch.zeroed_output(3).unwrap();
        let mut applied = vec![0.0; batch.controls_len(2)];
        rollout_closed_loop_recorded(
            Rk4,
            &[Unicycle],
            &law,
            InitialStates::new(&x0, N),
            &batch,
            &mut out,
            &mut applied,
        )
        .unwrap();
        for n in 0..N {
            for k in 0..T {
                let held = k - k % period;
                let x = State::<3>::from_column_slice(&out[(n * (T + 1) + held) * 3..][..3]);
                let u = law.control(n, held as f64 * DT, &x);
                let got = &applied[(n * T + k) * 2..][..2];
                assert!((got[0] - u[0]).abs() < 1e-12 && (got[1] - u[1]).abs() < 1e-12);
            }
        }
        // The same law sampled as a policy gives the same trajectory.
        let mut through_policy = batch.zeroed_output(3).unwrap();
        rollout_policy(
            Rk4,
            &[Unicycle],
            &mut Sampled::new(&law),
            InitialStates::new(&x0, N),
            &batch,
            &mut through_policy,
            None,
        )
        .unwrap();
        assert!(max_diff(&through_policy, &out) < 1e-12, "period {period}");
        if period == 1 {
            let mut plain = batch.zeroed_output(3).unwrap();
            rollout_closed_loop(
                Rk4,
                &[Unicycle],
                &law,
                InitialStates::new(&x0, N),
                &batch,
                &mut plain,
            )
            .unwrap();
            assert_eq!(plain, out);
        }
    }
}

#[test]
fn policy_failures_and_bad_inputs_name_the_step() {
    let x0 = initial();
    let batch = Batch::new(N, T, DT, Output::Final).unwrap();
    let mut out = batch.zeroed_output(3).unwrap();
    let mut calls = 0;
    let mut failing = |_t: f64, _x: &[f64], u: &mut [f64]| {
        calls += 1;
        if calls == 5 {
            return Err(Error::Invalid {
                name: "gain",
                value: -1.0,
                rule: "broken".into(),
            });
        }
        u.fill(0.1);
        Ok(())
    };
    let e = rollout_policy(
        Rk4,
        &[Unicycle],
        &mut failing,
        InitialStates::new(&x0, N),
        &batch,
        &mut out,
        None,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Callback {
                what: "policy",
                step: 4,
                ..
            }
        ),
        "{e}"
    );
    let mut nan = |_t: f64, _x: &[f64], u: &mut [f64]| {
        u.fill(0.0);
        u[7] = f64::NAN;
        Ok(())
    };
    let e = rollout_policy(
        Rk4,
        &[Unicycle],
        &mut nan,
        InitialStates::new(&x0, N),
        &batch,
        &mut out,
        None,
    )
    .unwrap_err();
    assert!(e.to_string().contains("robot 3"), "{e}");
    // A duty beyond 100 % is refused by the PWM motor's input check.
    let motor = PwmMotor::new(
        DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap(),
        7.2,
    )
    .unwrap();
    let mut over = |_t: f64, _x: &[f64], u: &mut [f64]| {
        u.fill(150.0);
        Ok(())
    };
    let b1 = Batch::new(2, 10, 1e-4, Output::Final).unwrap();
    let mut o1 = b1.zeroed_output(1).unwrap();
    let e = rollout_policy(
        Rk4,
        &[motor],
        &mut over,
        InitialStates::new(&[0.0], 1),
        &b1,
        &mut o1,
        None,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Invalid {
                name: "controls",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn divergence_steps_are_counted_from_the_start_across_policy_segments() {
    let motor = FirstOrderMotor::new(100.0, 10.0).unwrap();
    // Euler at rate·dt = 1.9 is stable; a growing input makes the state blow up.
    let mut growing = |t: f64, _x: &[f64], u: &mut [f64]| {
        u.fill((t * 40.0).exp());
        Ok(())
    };
    let batch = Batch::new(1, 2000, 0.019, Output::Final)
        .unwrap()
        .with_control_period(7)
        .unwrap()
        .with_state_limit(1e6)
        .unwrap();
    let mut out = batch.zeroed_output(1).unwrap();
    let e = rollout_policy(
        Euler,
        &[motor],
        &mut growing,
        InitialStates::new(&[0.0], 1),
        &batch,
        &mut out,
        None,
    )
    .unwrap_err();
    let Error::NonFiniteState { step, .. } = e else {
        panic!("{e}")
    };
    // The reference: the first step whose state exceeds 1e6, written out.
    let (mut w, mut first) = (0.0f64, None);
    for k in 0..2000 {
        let u = ((k - k % 7) as f64 * 0.019 * 40.0).exp();
        w += 0.019 * (-100.0 * w + 10.0 * u);
        if w.abs() > 1e6 {
            first = Some(k);
            break;
        }
    }
    assert_eq!(Some(step), first);
}

fn assert_close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64, what: &str) {
    let scale = b.amax().max(1.0);
    let d = (a - b).amax();
    assert!(d <= tol * scale, "{what}: {d:e}\n{a}\n{b}");
}

/// Central differences of the scalar derivative, written here.
fn numeric<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    m: &M,
    x: &State<NX>,
    u: &Input<NU>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut a = DMatrix::zeros(NX, NX);
    let mut b = DMatrix::zeros(NX, NU);
    for j in 0..NX + NU {
        let h = 1e-6 * if j < NX { x[j] } else { u[j - NX] }.abs().max(1.0);
        let (mut xp, mut xm, mut up, mut um) = (*x, *x, *u, *u);
        if j < NX {
            xp[j] += h;
            xm[j] -= h;
        } else {
            up[j - NX] += h;
            um[j - NX] -= h;
        }
        let d = (m.derivative(&xp, &up) - m.derivative(&xm, &um)) / (2.0 * h);
        for i in 0..NX {
            if j < NX {
                a[(i, j)] = d[i];
            } else {
                b[(i, j - NX)] = d[i];
            }
        }
    }
    (a, b)
}

fn check<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    name: &str,
    m: &M,
    x: &[f64],
    u: &[f64],
    exact: bool,
) {
    let (x, u) = (
        State::<NX>::from_column_slice(x),
        Input::<NU>::from_column_slice(u),
    );
    let lin = linearize(m, &x, &u);
    assert_eq!(lin.exact, exact, "{name}");
    let (a, b) = numeric(m, &x, &u);
    let a_lin = DMatrix::from_column_slice(NX, NX, lin.a.as_slice());
    let b_lin = DMatrix::from_column_slice(NX, NU, lin.b.as_slice());
    assert_close(&a_lin, &a, 1e-7, name);
    assert_close(&b_lin, &b, 1e-7, name);
    assert_eq!(M::STATE_NAMES.len(), NX, "{name}: state names");
    assert_eq!(M::STATE_UNITS.len(), NX, "{name}: state units");
    assert_eq!(M::INPUT_NAMES.len(), NU, "{name}: input names");
    assert_eq!(M::INPUT_UNITS.len(), NU, "{name}: input units");
}

#[test]
fn every_model_linearises_exactly_and_names_its_states() {
    // The unicycle: dual numbers give the analytic Jacobians of notes §6 exactly.
    let (x, u) = (State::<3>::new(0.3, -0.2, 0.7), Input::<2>::new(1.2, -0.4));
    let lin = linearize(&Unicycle, &x, &u);
    let (a, b) = Unicycle::linearize(&x, &u);
    assert!((lin.a - a).amax() < 1e-15 && (lin.b - b).amax() < 1e-15);
    check("unicycle", &Unicycle, &[0.3, -0.2, 0.7], &[1.2, -0.4], true);
    let m = DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap();
    check("dc motor", &m, &[40.0], &[3.0], true);
    check(
        "first order",
        &FirstOrderMotor::new(400.0, 20.0).unwrap(),
        &[5.0],
        &[1.0],
        true,
    );
    check(
        "current driven",
        &CurrentDrivenMotor::new(30.0, 0.1).unwrap(),
        &[5.0],
        &[1.0],
        true,
    );
    check(
        "pwm motor",
        &PwmMotor::new(m, 7.2).unwrap(),
        &[40.0],
        &[35.0],
        true,
    );
    let chassis = Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap();
    let wheel = WheelDrive::new(2e-5, 0.3, 0.02).unwrap();
    let coupled = CoupledDrive::new(chassis, wheel, wheel);
    let xc = [0.1, 0.2, 0.3, 20.0, 15.0];
    check("coupled", &coupled, &xc, &[3.0, 2.0], true);
    let rolling = coupled.with_rolling_resistance(0.05, 9.81).unwrap();
    check("coupled rolling", &rolling, &xc, &[3.0, 2.0], true);
    let pwm = PwmCoupledDrive::from_motors(chassis, &m, &m, 2e-6, 7.2).unwrap();
    check("pwm coupled", &pwm, &xc, &[40.0, -20.0], true);
    let ms = MasterSlaveDrive::new(
        MasterSlave::new(0.4, WheelGeometry::new(0.03, 0.06).unwrap()).unwrap(),
        400.0,
        20.0,
    )
    .unwrap();
    check("master slave", &ms, &[0.5, 30.0], &[2.0], true);
    let hand = HandPointUnicycle::new(HandPoint::new(0.1).unwrap());
    check("hand point", &hand, &[0.1, 0.2, 0.3], &[0.3, -0.2], true);
    // Inside the limits the constrained unicycle is the unicycle.
    let limits = ConstrainedUnicycle::new(0.1, 0.8, 1.5).unwrap();
    check("constrained", &limits, &[0.1, 0.2, 0.3], &[0.5, 0.4], true);
    let wheels = WheelCalibration::new(0.031, 0.029, 0.1).unwrap();
    check(
        "wheel kinematics",
        &WheelKinematics::new(wheels),
        &[0.1, 0.2, 0.3],
        &[9.0, 7.0],
        true,
    );
    let inductive =
        diffdrive::inductive_motor::InductiveMotor::new(DcMotorParams::illustrative_soccer(), 1e-4)
            .unwrap();
    check("inductive motor", &inductive, &[0.3, 40.0], &[3.0], true);
    let on_battery = diffdrive::battery_load::BatteryPwmDrive::from_motors(
        chassis,
        &m,
        &m,
        2e-6,
        diffdrive::battery_load::LoadedBattery::illustrative_two_cell(),
    )
    .unwrap();
    // Its open-circuit voltage is a table read lane by lane (`set_lane`): central
    // differences, and it says so.
    check(
        "battery pwm drive",
        &on_battery,
        &[0.1, 0.2, 0.3, 20.0, 15.0, 0.8],
        &[40.0, -20.0],
        false,
    );
    // The UAV emulator's command goes through a measured table lane by lane: no
    // dual-number derivative, so central differences, and it says so.
    let map = SpeedMap::from_gains(430.0, 28.8, 2.0, 7.2, 41).unwrap();
    let drive = UavDrive::new(map, WheelGeometry::new(0.03, 0.06).unwrap());
    let uav = UavEmulator::new(drive, 0.5).unwrap();
    let lin = linearize(&uav, &State::<3>::new(0.1, 0.2, 0.3), &Input::<1>::new(0.7));
    let (a, b) = numeric(&uav, &State::<3>::new(0.1, 0.2, 0.3), &Input::<1>::new(0.7));
    assert!(!lin.exact, "the table lookup has no dual-number derivative");
    assert_close(
        &DMatrix::from_column_slice(3, 3, lin.a.as_slice()),
        &a,
        1e-7,
        "uav",
    );
    assert_close(
        &DMatrix::from_column_slice(3, 1, lin.b.as_slice()),
        &b,
        1e-6,
        "uav b",
    );
}

/// The unicycle written as a runtime-size model, as a user would.
struct UserUnicycle;

impl BatchDynamics for UserUnicycle {
    fn state_size(&self) -> usize {
        3
    }
    fn input_size(&self) -> usize {
        2
    }
    fn derivatives(&mut self, x: &[f64], u: &[f64], d: &mut [f64]) -> diffdrive::Result<()> {
        for ((x, u), d) in x
            .chunks_exact(3)
            .zip(u.chunks_exact(2))
            .zip(d.chunks_exact_mut(3))
        {
            d.copy_from_slice(&[u[0] * x[2].cos(), u[0] * x[2].sin(), u[1]]);
        }
        Ok(())
    }
}

#[test]
fn runtime_size_models_linearise_by_central_differences_to_1e_7() {
    let states: Vec<f64> = (0..N * 3).map(|i| (0.9 * i as f64).sin() * 3.0).collect();
    let inputs: Vec<f64> = (0..N * 2).map(|i| (0.4 * i as f64).cos() * 2.0).collect();
    let (a, b) = linearize_batch(&mut UserUnicycle, &states, &inputs).unwrap();
    for n in 0..N {
        let x = State::<3>::from_column_slice(&states[n * 3..][..3]);
        let u = Input::<2>::from_column_slice(&inputs[n * 2..][..2]);
        let (aa, bb) = Unicycle::linearize(&x, &u);
        assert_close(
            &a[n],
            &DMatrix::from_column_slice(3, 3, aa.as_slice()),
            1e-7,
            "A",
        );
        assert_close(
            &b[n],
            &DMatrix::from_column_slice(3, 2, bb.as_slice()),
            1e-7,
            "B",
        );
    }
}

/// The robots stay resident in lanes between the policy's calls and continue one
/// step count, so the states are bit for bit those of the open-loop rollout of the
/// recorded inputs: on the calling thread (a pool of one thread) and on a team of
/// three threads (more than this machine may have cores), in both modes, with
/// shared and per-robot models.
#[test]
fn a_policy_rollout_is_the_open_loop_rollout_of_its_inputs_bit_for_bit() {
    fn check<M: Dynamics<NX, 2>, const NX: usize>(models: &[M], x0: &[f64], n: usize) {
        let t = 40;
        for period in [1, 7, 40] {
            let mut law = |time: f64, x: &[f64], u: &mut [f64]| {
                for (i, (x, u)) in x.chunks_exact(NX).zip(u.chunks_exact_mut(2)).enumerate() {
                    u[0] = 0.4 * (x[0] - 1.0).tanh() + 0.1 * (time + i as f64).sin();
                    u[1] = 0.3 * (x[1] * 2.0 + time).cos();
                }
                Ok(())
            };
            let batch = Batch::new(n, t, DT, Output::Trajectory)
                .unwrap()
                .with_control_period(period)
                .unwrap();
            let mut closed = batch.zeroed_output(NX).unwrap();
            let mut applied = vec![0.0; batch.controls_len(2)];
            let initial = InitialStates::new(x0, x0.len() / NX);
            rollout_policy(
                Rk4,
                models,
                &mut law,
                initial,
                &batch,
                &mut closed,
                Some(&mut applied),
            )
            .unwrap();
            let open = replays_bit_for_bit(models, initial, &batch, &closed, &applied);
            let batch_b = Batch::new(n, t, DT, Output::Final)
                .unwrap()
                .with_control_period(period)
                .unwrap();
            let mut fin = batch_b.zeroed_output(NX).unwrap();
            rollout_policy(Rk4, models, &mut law, initial, &batch_b, &mut fin, None).unwrap();
            for robot in 0..n {
                let last = &open[(robot * (t + 1) + t) * NX..][..NX];
                assert_eq!(
                    &fin[robot * NX..][..NX],
                    last,
                    "period {period}, robot {robot}"
                );
            }
        }
    }
    // 1003 robots: 125 full blocks of 8 and one of 3, in chunks of whole tasks.
    let n = 1003;
    let x0: Vec<f64> = (0..n * 3).map(|i| (0.37 * i as f64).sin()).collect();
    let wheel = WheelDrive::new(2e-5, 0.3, 0.02).unwrap();
    let drives: Vec<CoupledDrive> = (0..n)
        .map(|i| {
            let chassis = Chassis::new(1.0 + 0.01 * i as f64, 0.004, 0.03, 0.06).unwrap();
            CoupledDrive::new(chassis, wheel, wheel)
        })
        .collect();
    for threads in [1, 3] {
        pool(threads).install(|| {
            check(&[Unicycle], &x0, n);
            check(&drives, &[0.0; 5], n);
        });
    }
}

/// The open-loop RK4 rollout of the inputs `applied` (`(N, T, NU)`) that a policy
/// rollout recorded beside its trajectory `closed`: asserted equal to it bit for
/// bit, and returned.
pub(crate) fn replays_bit_for_bit<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    models: &[M],
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    closed: &[f64],
    applied: &[f64],
) -> diffdrive::rollout::OutputBuffer {
    let mut open = batch.zeroed_output(NX).unwrap();
    let controls = Controls::new(applied, batch.robots(), batch.steps());
    rollout(Rk4, models, initial, controls, batch, &mut open).unwrap();
    assert!(
        closed
            .iter()
            .zip(open.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "period {}: differs by {}",
        batch.control_period(),
        max_diff(closed, &open)
    );
    open
}

/// A rayon pool of `threads` threads.
fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// A divergence on a team of threads names the lowest robot that diverged in the
/// segment, at its own first bad step, whichever thread found it first.
#[test]
fn a_divergence_among_many_robots_names_the_lowest_one_at_its_first_step() {
    let n = 600;
    let motor = FirstOrderMotor::new(100.0, 10.0).unwrap();
    // From step 180 on, robot 503 (task 15) is driven toward 1e10 rad/s, robot 417
    // (task 13) to 4e6: both cross the limit 1e6 within the segment 180..240 (run
    // on the team), robot 503 first.
    let input = |robot: usize, k: usize| match (robot, k >= 180) {
        (503, true) => 1e9,
        (417, true) => 4e5,
        _ => 0.0,
    };
    let mut step_inputs = |t: f64, _x: &[f64], u: &mut [f64]| {
        let k = (t / 0.005).round() as usize;
        for (robot, u) in u.iter_mut().enumerate() {
            *u = input(robot, k);
        }
        Ok(())
    };
    let batch = Batch::new(n, 500, 0.005, Output::Trajectory)
        .unwrap()
        .with_control_period(60)
        .unwrap()
        .with_state_limit(1e6)
        .unwrap();
    let mut out = batch.zeroed_output(1).unwrap();
    let e = pool(3)
        .install(|| {
            rollout_policy(
                Rk4,
                &[motor],
                &mut step_inputs,
                InitialStates::new(&[0.0], 1),
                &batch,
                &mut out,
                None,
            )
        })
        .unwrap_err();
    let Error::NonFiniteState { robot, step, .. } = e else {
        panic!("{e}")
    };
    let first_bad = |robot: usize| {
        let mut w = State::<1>::zeros();
        (0..500)
            .find(|&k| {
                w = Rk4.step(&motor, &w, &Input::<1>::new(input(robot, k)), 0.005);
                w[0].abs() > 1e6
            })
            .unwrap()
    };
    let (k503, k417) = (first_bad(503), first_bad(417));
    assert!(180 <= k503 && k503 < k417 && k417 < 240, "{k503} {k417}");
    assert_eq!((robot, step), (417, k417));
}

/// A policy that keeps its own exchange buffers ([`Exchange`]) around the law
/// `law`, moving to a new states buffer (with the same contents) every other call,
/// as a foreign policy does when its caller kept the old one. `short` makes its
/// inputs buffer one value short.
struct Lending<F> {
    law: F,
    states: Vec<f64>,
    inputs: Vec<f64>,
    calls: usize,
    short: bool,
}

impl<F> Lending<F> {
    fn new(law: F) -> Self {
        Self {
            law,
            states: Vec::new(),
            inputs: Vec::new(),
            calls: 0,
            short: false,
        }
    }
}

impl<F: FnMut(f64, &[f64], &mut [f64]) -> diffdrive::Result<()>> Policy for Lending<F> {
    fn control(&mut self, _: f64, _: &[f64], _: &mut [f64]) -> diffdrive::Result<()> {
        unreachable!("a rollout calls a lending policy through its exchange")
    }

    fn exchange(&mut self) -> Option<&mut dyn Exchange> {
        Some(self)
    }
}

impl<F: FnMut(f64, &[f64], &mut [f64]) -> diffdrive::Result<()>> Exchange for Lending<F> {
    fn start(&mut self, robots: usize, nx: usize, nu: usize) -> diffdrive::Result<()> {
        self.states = vec![f64::NAN; robots * nx];
        self.inputs = vec![f64::NAN; robots * nu - usize::from(self.short)];
        Ok(())
    }

    fn buffers(&mut self) -> (&mut [f64], &[f64]) {
        (&mut self.states, &self.inputs)
    }

    fn decide(&mut self, t: f64) -> diffdrive::Result<()> {
        if self.calls % 2 == 1 {
            self.states = self.states.clone();
        }
        self.calls += 1;
        (self.law)(t, &self.states, &mut self.inputs)
    }
}

/// A policy that lends its own buffers closes the loop bit for bit as the same law
/// through [`Policy::control`], on one thread and on a team, in both output modes,
/// recording the same inputs; a divergence is found from its buffer; buffers of the
/// wrong size are refused, naming the sizes.
#[test]
fn a_policy_lending_its_buffers_is_the_policy_that_does_not() {
    let n = 1003;
    let x0: Vec<f64> = (0..n * 3).map(|i| (0.61 * i as f64).cos()).collect();
    let law = |time: f64, x: &[f64], u: &mut [f64]| {
        for (i, (x, u)) in x.chunks_exact(3).zip(u.chunks_exact_mut(2)).enumerate() {
            u[0] = 0.5 + 0.2 * (x[2] - time).cos();
            u[1] = 0.3 * x[1] + 1e-3 * i as f64;
        }
        Ok(())
    };
    for threads in [1, 3] {
        for (period, output) in [(1, Output::Trajectory), (7, Output::Final)] {
            let batch = Batch::new(n, 30, DT, output)
                .unwrap()
                .with_control_period(period)
                .unwrap();
            let initial = InitialStates::new(&x0, n);
            let run = |policy: &mut (dyn Policy + Send)| {
                let mut out = batch.zeroed_output(3).unwrap();
                let mut applied = vec![0.0; batch.controls_len(2)];
                pool(threads)
                    .install(|| {
                        rollout_policy(
                            Rk4,
                            &[Unicycle],
                            policy,
                            initial,
                            &batch,
                            &mut out,
                            Some(&mut applied),
                        )
                    })
                    .unwrap();
                (out.to_vec(), applied)
            };
            let mut plain = law;
            let mut lending = Lending::new(law);
            let want = run(&mut plain);
            let got = run(&mut lending);
            assert_eq!(lending.calls, 30usize.div_ceil(period));
            let same =
                |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(
                same(&got.0, &want.0),
                "states, {threads} threads, period {period}"
            );
            assert!(
                same(&got.1, &want.1),
                "inputs, {threads} threads, period {period}"
            );
        }
    }
    // Robot 700 is driven off to infinity from step 9 on; the first step out of
    // range is found by replaying the segment from the policy's (moved) buffer.
    let motor = FirstOrderMotor::new(100.0, 10.0).unwrap();
    let drive = |t: f64, _x: &[f64], u: &mut [f64]| {
        for (robot, u) in u.iter_mut().enumerate() {
            *u = if robot == 700 && t > 8.5 * 0.005 {
                1e9
            } else {
                0.0
            };
        }
        Ok(())
    };
    let batch = Batch::new(n, 60, 0.005, Output::Final)
        .unwrap()
        .with_control_period(3)
        .unwrap()
        .with_state_limit(1e6)
        .unwrap();
    let fail = |policy: &mut (dyn Policy + Send)| {
        let mut out = batch.zeroed_output(1).unwrap();
        pool(2).install(|| {
            rollout_policy(
                Rk4,
                &[motor],
                policy,
                InitialStates::new(&[0.0], 1),
                &batch,
                &mut out,
                None,
            )
            .unwrap_err()
        })
    };
    let (mut plain, mut lending) = (drive, Lending::new(drive));
    let (want, got) = (fail(&mut plain), fail(&mut lending));
    assert!(
        matches!(want, Error::NonFiniteState { robot: 700, .. }),
        "{want}"
    );
    assert_eq!(got.to_string(), want.to_string());
    let mut short = Lending::new(drive);
    short.short = true;
    let e = fail(&mut short);
    assert!(
        matches!(e, Error::Callback { step: 0, .. })
            && e.to_string()
                .contains("1002 inputs, expected 1003 and 1003"),
        "{e}"
    );
}
