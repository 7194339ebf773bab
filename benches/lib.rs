//! Criterion benchmarks of batched rollouts: every model, method and controller of the
//! library (and a user's own model) through the one lane engine, each in mode A (full
//! trajectory, `(N, T+1, nx)`) and B (final states, `(N, nx)`), N = 4096 robots,
//! T = 1000 steps, float64. The workloads are defined on the crate's
//! [benchmarks](diffdrive::benchmarks) page; W1–W3 are the reference workloads.
//!
//! Each group times the whole call a user makes, output allocation included, input
//! generation excluded, on the SIMD path (`lanes`, the instruction set chosen for this
//! CPU) and the scalar path (`scalar`, one robot at a time) side by side; in mode A
//! also `lanes-reused-output`, the lane path writing into one buffer reused across
//! calls (no page faults). Throughput is in robot-steps (`N·T`).
//! `DIFFDRIVE_SIMD=avx2` or `=portable` lowers the instruction set for comparison;
//! `RAYON_NUM_THREADS` sets the thread count. Select workloads with criterion's
//! filter, e.g. `cargo bench -- W2-pwm`.
//!
//! The `policy` group closes the loop through a [`Policy`] (a discrete controller of
//! the whole batch, as a user's own or foreign code is) called every step and every
//! 10 steps, side by side with the open-loop rollout of the same size: `constant`
//! only copies the open loop's inputs, so its difference from `open-loop` is what a
//! call costs the library; `homing` is a small law of its own (a bearing and a
//! distance per robot).
//!
//! The `small` groups time rollouts of 64 to 4096 robots over 10 or 20 steps, where
//! handing the work to the pool costs more than its arithmetic, with the default
//! (small rollouts on the calling thread) and with every batch on the pool; the
//! `one-robot` groups a single robot (a block of one lane) beside the scalar path.
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use diffdrive::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive::hand_point::{
    CircleReference, FigureEightReference, HandPoint, HandPointUnicycle, HandTracker,
};
use diffdrive::kinematics::{Unicycle, WheelGeometry};
use diffdrive::master_slave::{MasterSlave, MasterSlaveDrive};
use diffdrive::motor::{CurrentDrivenMotor, DcMotor, DcMotorParams, FirstOrderMotor};
use diffdrive::policy::{Policy, rollout_policy};
use diffdrive::pwm::PwmMotor;
use diffdrive::rollout::{
    Batch, Controller, Controls, InitialStates, Output, rollout, rollout_closed_loop,
    rollout_closed_loop_scalar, rollout_scalar,
};
use diffdrive::uav::{
    ConstrainedUnicycle, OrbitDirection, OrbitGuidance, SpeedMap, UavDrive, UavEmulator,
};
use diffdrive::{Dynamics, Euler, Exact, FixedStep, Rk4};
use nalgebra::Vector2;

#[path = "../examples/user_model.rs"]
#[allow(dead_code)]
mod user_model;

/// The workloads' batch: N = 4096 robots, T = 1000 steps under `cargo bench`. Under
/// `cargo test --benches` (criterion's test mode, each benchmark run once to check it
/// works; no `--bench` argument) a small batch keeps the unoptimised build quick.
fn size() -> (usize, usize) {
    if std::env::args().any(|a| a == "--bench") {
        (4096, 1000)
    } else {
        (64, 20)
    }
}

/// `f(n, t)` for robot `n`, step `t`, component `j`, as a `(N, T, nu)` buffer.
fn controls(nu: usize, f: impl Fn(f64, f64, usize) -> f64) -> Vec<f64> {
    let (robots, steps) = size();
    let mut u = Vec::with_capacity(robots * steps * nu);
    for n in 0..robots {
        for t in 0..steps {
            for j in 0..nu {
                u.push(f(n as f64, t as f64, j));
            }
        }
    }
    u
}

/// `f(n, j)` for robot `n`, component `j`, as a `(N, nx)` buffer.
fn initial(nx: usize, f: impl Fn(f64, usize) -> f64) -> Vec<f64> {
    let (robots, _) = size();
    (0..robots)
        .flat_map(|n| (0..nx).map(move |j| (n, j)))
        .map(|(n, j)| f(n as f64, j))
        .collect()
}

/// W1 inputs: x0 = (0.001 n, −0.002 n, 0.0005 n), v = 0.5 + 0.1 sin(0.01 t + 0.001 n),
/// ω = 0.8 cos(0.013 t + 0.0005 n).
fn w1() -> (Vec<f64>, Vec<f64>) {
    let x0 = initial(3, |n, j| [0.001, -0.002, 0.0005][j] * n);
    let u = controls(2, |n, t, j| {
        if j == 0 {
            0.5 + 0.1 * (0.01 * t + 0.001 * n).sin()
        } else {
            0.8 * (0.013 * t + 0.0005 * n).cos()
        }
    });
    (x0, u)
}

/// W2 inputs: x0 = (0.001 n, 0, 0, 0, 0), e_r = 6 + 2 sin(0.002 t + 0.001 n),
/// e_l = 6 + 2 cos(0.003 t + 0.0007 n).
fn w2() -> (Vec<f64>, Vec<f64>) {
    let x0 = initial(5, |n, j| if j == 0 { 0.001 * n } else { 0.0 });
    let u = controls(2, |n, t, j| {
        if j == 0 {
            6.0 + 2.0 * (0.002 * t + 0.001 * n).sin()
        } else {
            6.0 + 2.0 * (0.003 * t + 0.0007 * n).cos()
        }
    });
    (x0, u)
}

fn w2_chassis(mass: f64) -> Chassis {
    Chassis::new(mass, 0.004, 0.03, 0.06).expect("W2 chassis")
}

fn w2_model() -> CoupledDrive {
    let wheel = WheelDrive::new(2e-5, 0.3, 0.02).expect("W2 wheel");
    CoupledDrive::new(w2_chassis(1.5), wheel, wheel)
}

fn motor() -> DcMotor {
    DcMotor::new(DcMotorParams::illustrative_soccer()).expect("preset motor")
}

/// Master-slave drive: x0 = 0, e = 6 + 2 sin(0.002 t + 0.001 n) V.
fn master_slave_inputs() -> (Vec<f64>, Vec<f64>) {
    (
        initial(2, |_, _| 0.0),
        controls(1, |n, t, _| 6.0 + 2.0 * (0.002 * t + 0.001 * n).sin()),
    )
}

/// Motor voltages e = 6 sin(0.01 t + 0.001 n) V.
fn motor_voltage() -> Vec<f64> {
    controls(1, |n, t, _| 6.0 * (0.01 * t + 0.001 * n).sin())
}

/// Duty cycles d = 120 sin(0.003 t + 0.02 n) % clipped to ±100 (full duty on some
/// steps).
fn motor_duty() -> Vec<f64> {
    controls(1, |n, t, _| {
        (120.0 * (0.003 * t + 0.02 * n).sin()).clamp(-100.0, 100.0)
    })
}

/// One workload: its name, state size, step, and a run on either path.
struct Workload {
    name: &'static str,
    nx: usize,
    dt: f64,
    #[allow(clippy::type_complexity)]
    run: Box<dyn Fn(bool, &Batch<'_>, &mut [f64])>,
}

fn open<M, S, const NX: usize, const NU: usize>(
    name: &'static str,
    method: S,
    models: Vec<M>,
    dt: f64,
    (x0, u): (Vec<f64>, Vec<f64>),
) -> Workload
where
    M: Dynamics<NX, NU> + 'static,
    S: FixedStep<M, NX, NU> + Default + 'static,
{
    let (robots, steps) = size();
    let rows = if x0.len() == NX { 1 } else { robots };
    Workload {
        name,
        nx: NX,
        dt,
        run: Box::new(move |lanes, batch, out| {
            let (i, c) = (
                InitialStates::new(&x0, rows),
                Controls::new(&u, robots, steps),
            );
            let r = if lanes {
                rollout(method, &models, i, c, batch, out)
            } else {
                rollout_scalar(method, &models, i, c, batch, out)
            };
            r.expect("rollout");
        }),
    }
}

fn closed<M, S, C, const NX: usize, const NU: usize>(
    name: &'static str,
    method: S,
    model: M,
    controller: C,
    dt: f64,
    x0: Vec<f64>,
) -> Workload
where
    M: Dynamics<NX, NU> + 'static,
    S: FixedStep<M, NX, NU> + Default + 'static,
    C: Controller<NX, NU> + 'static,
{
    let (robots, _) = size();
    let rows = if x0.len() == NX { 1 } else { robots };
    Workload {
        name,
        nx: NX,
        dt,
        run: Box::new(move |lanes, batch, out| {
            let i = InitialStates::new(&x0, rows);
            let models = std::slice::from_ref(&model);
            let r = if lanes {
                rollout_closed_loop(method, models, &controller, i, batch, out)
            } else {
                rollout_closed_loop_scalar(method, models, &controller, i, batch, out)
            };
            r.expect("rollout");
        }),
    }
}

fn workloads() -> Vec<Workload> {
    let (robots, _) = size();
    let m = motor();
    let circle = CircleReference::new(Vector2::zeros(), 1.0, 0.5, robots).expect("circle");
    let eight = FigureEightReference::new(Vector2::zeros(), 1.0, 0.5, 0.5, robots).expect("eight");
    let hand = HandPoint::new(0.1).expect("offset");
    let gain = Vector2::new(2.0, 2.0);
    let uav_map = SpeedMap::from_gains(430.0, 28.8, 2.0, 7.2, 41).expect("speed map");
    let emulator = UavEmulator::new(
        UavDrive::new(uav_map, WheelGeometry::new(0.03, 0.06).expect("geometry")),
        0.5,
    )
    .expect("emulator");
    let orbit = OrbitGuidance::new(
        [0.0, 0.0],
        1.0,
        OrbitDirection::CounterClockwise,
        emulator.speed(),
        1.0,
        2.0,
    )
    .expect("orbit");
    let pwm_motor = PwmMotor::new(m, 12.0).expect("PWM motor");
    let constrained = ConstrainedUnicycle::new(0.45, 0.55, 0.6).expect("limits");
    let pwm = PwmCoupledDrive::from_motors(w2_chassis(1.5), &m, &m, 2e-6, 7.2).expect("pwm");
    let master_slave = MasterSlaveDrive::from_motor(
        MasterSlave::new(0.5, WheelGeometry::new(0.03, 0.06).expect("geometry")).expect("α"),
        &m,
    );
    let (fleet, fleet_x0, fleet_u) = user_model::fleet(size().0, size().1);
    let x0_origin = vec![0.0; 3];
    vec![
        open::<_, _, 3, 2>("W1", Rk4, vec![Unicycle], 0.01, w1()),
        open::<_, _, 3, 2>("W1-euler", Euler, vec![Unicycle], 0.01, w1()),
        open::<_, _, 3, 2>("W1-exact", Exact, vec![Unicycle], 0.01, w1()),
        open::<_, _, 5, 2>("W2", Rk4, vec![w2_model()], 0.001, w2()),
        open::<_, _, 5, 2>(
            "W2-rolling",
            Rk4,
            vec![w2_model().with_rolling_resistance(0.01, 9.81).expect("μ")],
            0.001,
            w2(),
        ),
        open::<_, _, 5, 2>(
            "W2-per-robot",
            Rk4,
            (0..robots)
                .map(|n| {
                    let wheel =
                        WheelDrive::new(2e-5 * (1.0 + 1e-4 * n as f64), 0.3, 0.02).expect("wheel");
                    CoupledDrive::new(w2_chassis(1.0 + 1e-3 * n as f64), wheel, wheel)
                })
                .collect(),
            0.001,
            w2(),
        ),
        open::<_, _, 5, 2>(
            "W2-pwm",
            Rk4,
            vec![pwm],
            0.001,
            (
                w2().0,
                controls(2, |n, t, j| {
                    let phase = if j == 0 {
                        0.002 * t + 0.001 * n
                    } else {
                        0.003 * t + 0.0007 * n
                    };
                    (120.0 * phase.sin()).clamp(-100.0, 100.0)
                }),
            ),
        ),
        open::<_, _, 1, 1>(
            "motor",
            Rk4,
            vec![m],
            0.5 * m.rk4_stability_limit(),
            (initial(1, |_, _| 0.0), motor_voltage()),
        ),
        open::<_, _, 1, 1>(
            "motor-exact",
            Exact,
            vec![m],
            0.01,
            (initial(1, |_, _| 0.0), motor_voltage()),
        ),
        open::<_, _, 1, 1>(
            "first-order",
            Rk4,
            vec![FirstOrderMotor::new(50.0, 20.0).expect("first-order motor")],
            0.001,
            (initial(1, |n, _| 0.001 * n), motor_voltage()),
        ),
        open::<_, _, 1, 1>(
            "current",
            Rk4,
            vec![CurrentDrivenMotor::new(200.0, 0.5).expect("current-driven motor")],
            0.001,
            (
                initial(1, |n, _| 0.001 * n),
                controls(1, |n, t, _| 0.2 * (0.01 * t + 0.001 * n).sin()),
            ),
        ),
        open::<_, _, 1, 1>(
            "pwm-motor",
            Rk4,
            vec![pwm_motor],
            0.5 * m.rk4_stability_limit(),
            (initial(1, |n, _| 0.001 * n), motor_duty()),
        ),
        open::<_, _, 1, 1>(
            "pwm-motor-exact",
            Exact,
            vec![pwm_motor],
            0.001,
            (initial(1, |n, _| 0.001 * n), motor_duty()),
        ),
        open::<_, _, 2, 1>(
            "master-slave-exact",
            Exact,
            vec![master_slave],
            0.001,
            master_slave_inputs(),
        ),
        open::<_, _, 3, 2>(
            "hand-point",
            Rk4,
            vec![HandPointUnicycle::new(hand)],
            0.01,
            (
                w1().0,
                controls(2, |n, t, j| {
                    if j == 0 {
                        0.3 * (0.01 * t + 0.001 * n).cos()
                    } else {
                        0.3 * (0.013 * t + 0.0005 * n).sin()
                    }
                }),
            ),
        ),
        open::<_, _, 3, 2>("constrained", Rk4, vec![constrained], 0.01, w1()),
        open::<_, _, 3, 2>("constrained-exact", Exact, vec![constrained], 0.01, w1()),
        open::<_, _, 2, 1>(
            "master-slave",
            Rk4,
            vec![master_slave],
            0.001,
            master_slave_inputs(),
        ),
        closed::<_, _, _, 3, 2>(
            "W3",
            Rk4,
            Unicycle,
            HandTracker::new(hand, gain, circle).expect("tracker"),
            0.01,
            x0_origin.clone(),
        ),
        closed::<_, _, _, 3, 2>(
            "W3-eight",
            Rk4,
            Unicycle,
            HandTracker::new(hand, gain, eight).expect("tracker"),
            0.01,
            x0_origin.clone(),
        ),
        open::<_, _, 3, 1>(
            "uav-emulator",
            Rk4,
            vec![emulator.clone()],
            0.01,
            (
                initial(3, |n, j| [0.001, -0.002, 0.0005][j] * n),
                controls(1, |n, t, _| 12.0 * (0.01 * t + 0.001 * n).sin()),
            ),
        ),
        closed::<_, _, _, 3, 2>(
            "uav-orbit",
            Rk4,
            Unicycle,
            emulator.with_command(orbit),
            0.01,
            initial(3, |n, j| [0.5 + 1e-4 * n, -0.2, 0.3][j]),
        ),
        open::<_, _, 5, 2>("user-model", Rk4, fleet, 0.01, (fleet_x0, fleet_u)),
    ]
}

fn rollouts(c: &mut Criterion) {
    let (robots, steps) = size();
    for w in workloads() {
        for (mode, suffix) in [(Output::Trajectory, "A"), (Output::Final, "B")] {
            let batch = Batch::new(robots, steps, w.dt, mode).expect("batch");
            let mut group = c.benchmark_group(format!("{}/{suffix}", w.name));
            group
                .sample_size(10)
                .warm_up_time(Duration::from_millis(300))
                .measurement_time(Duration::from_secs(2))
                .throughput(Throughput::Elements((robots * steps) as u64));
            for (lanes, path) in [(true, "lanes"), (false, "scalar")] {
                group.bench_function(BenchmarkId::new(path, robots), |b| {
                    b.iter(|| {
                        let mut out = batch.zeroed_output(w.nx).expect("size");
                        (w.run)(lanes, &batch, &mut out);
                        out
                    })
                });
            }
            // A caller-provided buffer reused across calls: no allocation and no page
            // faults, the steady state of a simulation loop (mode A, where it matters).
            if mode == Output::Trajectory {
                let mut reused = batch.zeroed_output(w.nx).expect("size");
                group.bench_function(BenchmarkId::new("lanes-reused-output", robots), |b| {
                    b.iter(|| (w.run)(true, &batch, &mut reused))
                });
            }
            group.finish();
        }
    }
}

/// A cheap homing law toward one point per robot, as a policy of the whole batch.
struct Homing;

impl Policy for Homing {
    fn control(&mut self, t: f64, states: &[f64], controls: &mut [f64]) -> diffdrive::Result<()> {
        for (x, u) in states.chunks_exact(3).zip(controls.chunks_exact_mut(2)) {
            let (dx, dy) = ((0.5 * t).cos() - x[0], (0.5 * t).sin() - x[1]);
            u[0] = dx.hypot(dy);
            u[1] = 2.0 * (dy.atan2(dx) - x[2]).sin();
        }
        Ok(())
    }
}

fn policies(c: &mut Criterion) {
    let (robots, steps) = size();
    let x0 = initial(3, |n, j| [1e-3 * n, 0.0, 0.0][j]);
    let held = [1.0, 0.3];
    let mut group = c.benchmark_group("policy/B");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements((robots * steps) as u64));
    let batch = Batch::new(robots, steps, 0.01, Output::Final).expect("batch");
    let mut out = batch.zeroed_output(3).expect("size");
    group.bench_function(BenchmarkId::new("open-loop", robots), |b| {
        b.iter(|| {
            let i = InitialStates::new(&x0, robots);
            rollout(
                Rk4,
                &[Unicycle],
                i,
                Controls::new(&held, 1, 1),
                &batch,
                &mut out,
            )
            .expect("rollout")
        })
    });
    // The open loop's own inputs through a policy that only copies them: what is
    // left beyond the open loop is the library's cost per call.
    let mut constant = |_t: f64, _x: &[f64], u: &mut [f64]| {
        for row in u.chunks_exact_mut(2) {
            row.copy_from_slice(&held);
        }
        Ok(())
    };
    for period in [1, 10] {
        let batch = batch.with_control_period(period).expect("period");
        group.bench_function(
            BenchmarkId::new(format!("constant-every-{period}"), robots),
            |b| {
                b.iter(|| {
                    let i = InitialStates::new(&x0, robots);
                    rollout_policy(Rk4, &[Unicycle], &mut constant, i, &batch, &mut out, None)
                        .expect("rollout")
                })
            },
        );
        group.bench_function(
            BenchmarkId::new(format!("homing-every-{period}"), robots),
            |b| {
                b.iter(|| {
                    let i = InitialStates::new(&x0, robots);
                    rollout_policy(Rk4, &[Unicycle], &mut Homing, i, &batch, &mut out, None)
                        .expect("rollout")
                })
            },
        );
    }
    group.finish();
}

/// A group of calls of microseconds: 20 samples of about a second, throughput in
/// `robot_steps` per call.
fn quick_group(
    c: &mut Criterion,
    name: String,
    robot_steps: usize,
) -> criterion::BenchmarkGroup<'_, criterion::measurement::WallTime> {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(1))
        .throughput(Throughput::Elements(robot_steps as u64));
    group
}

/// Small rollouts, as a planner's samples every control period: the default (timed
/// on the first robots, kept on the calling thread when the rest would take under
/// 50 µs, `Batch::with_serial_below`) side by side with the pool for every batch
/// (`Duration::ZERO`). Mode A into a reused buffer; back-to-back calls, so the pool's
/// workers are still awake (a planner's own work between calls lets them sleep and
/// costs the pool more).
fn small(c: &mut Criterion) {
    let m = motor();
    for (robots, steps) in [(64, 10), (1024, 10), (4096, 20)] {
        let x0: Vec<f64> = (0..robots).map(|n| 0.001 * n as f64).collect();
        let volts: Vec<f64> = (0..robots * steps)
            .map(|i| 6.0 + 3.0 * (0.005 * (i % steps) as f64 + 0.001 * (i / steps) as f64).sin())
            .collect();
        let x1: Vec<f64> = (0..robots * 3).map(|i| 1e-3 * i as f64).collect();
        let u1: Vec<f64> = (0..robots * steps * 2)
            .map(|i| 0.5 + 0.1 * (0.01 * i as f64).sin())
            .collect();
        for (name, nx) in [("motor-exact", 1), ("W1", 3)] {
            let mut group = quick_group(
                c,
                format!("small/{name}/{robots}x{steps}/A"),
                robots * steps,
            );
            for (path, serial) in [
                ("default", diffdrive::rollout::DEFAULT_SERIAL_BELOW),
                ("pool", Duration::ZERO),
            ] {
                let batch = Batch::new(robots, steps, 1e-3, Output::Trajectory)
                    .expect("batch")
                    .with_serial_below(serial);
                let mut out = batch.zeroed_output(nx).expect("size");
                group.bench_function(BenchmarkId::new(path, robots), |b| {
                    b.iter(|| {
                        let r = if nx == 1 {
                            let c = Controls::new(&volts, robots, steps);
                            rollout(
                                Exact,
                                &[m],
                                InitialStates::new(&x0, robots),
                                c,
                                &batch,
                                &mut out,
                            )
                        } else {
                            let c = Controls::new(&u1, robots, steps);
                            let i = InitialStates::new(&x1, robots);
                            rollout(Rk4, &[Unicycle], i, c, &batch, &mut out)
                        };
                        r.expect("rollout")
                    })
                });
            }
            group.finish();
        }
    }
}

/// One robot over 1000 steps (a block of one lane), side by side with the scalar
/// path (`f64`, the standard library's functions): the exact motor and W1.
fn one_robot(c: &mut Criterion) {
    let m = motor();
    let steps = 1000;
    let volts: Vec<f64> = (0..steps)
        .map(|k| 6.0 + 3.0 * (0.005 * k as f64).sin())
        .collect();
    let u1: Vec<f64> = (0..steps * 2)
        .map(|i| 0.5 + 0.1 * (0.01 * i as f64).sin())
        .collect();
    let batch = Batch::new(1, steps, 1e-3, Output::Trajectory).expect("batch");
    for (name, nx) in [("motor-exact", 1), ("W1", 3)] {
        let mut group = quick_group(c, format!("one-robot/{name}/1x{steps}/A"), steps);
        let mut out = batch.zeroed_output(nx).expect("size");
        for (path, lanes) in [("lanes", true), ("scalar", false)] {
            group.bench_function(path, |b| {
                b.iter(|| {
                    let r = if nx == 1 {
                        let (i, c) = (
                            InitialStates::new(&[0.0], 1),
                            Controls::new(&volts, 1, steps),
                        );
                        if lanes {
                            rollout(Exact, &[m], i, c, &batch, &mut out)
                        } else {
                            rollout_scalar(Exact, &[m], i, c, &batch, &mut out)
                        }
                    } else {
                        let (i, c) = (
                            InitialStates::new(&[0.0; 3], 1),
                            Controls::new(&u1, 1, steps),
                        );
                        if lanes {
                            rollout(Rk4, &[Unicycle], i, c, &batch, &mut out)
                        } else {
                            rollout_scalar(Rk4, &[Unicycle], i, c, &batch, &mut out)
                        }
                    };
                    r.expect("rollout")
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, rollouts, policies, small, one_robot);
criterion_main!(benches);
