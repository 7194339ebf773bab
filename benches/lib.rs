//! Criterion benchmarks of batched rollouts on the benchmark workloads: W1
//! (unicycle), W2 (coupled motor + chassis), W3 (closed-loop hand-point tracking),
//! each in mode A (full trajectory, `(N, T+1, nx)`) and B (final states, `(N, nx)`),
//! N = 4096 robots, T = 1000 steps, RK4, float64.
//!
//! Each group times the whole call a user makes, output allocation included, input
//! generation excluded, through the routed entry point (`fast`: the SIMD kernel for
//! this CPU) and the generic scalar path (`generic`) side by side; in mode A also
//! `fast-reused-output`, the fast path writing into one buffer reused across calls.
//! Throughput is in robot-steps (`N·T`). `DIFFDRIVE_SIMD=avx2` or `=portable` lowers
//! the instruction set for comparison; `RAYON_NUM_THREADS` sets the thread count.
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use diffdrive::dynamics::{Chassis, CoupledDrive, WheelDrive};
use diffdrive::hand_point::{CircleReference, HandPoint, HandTracker};
use diffdrive::kinematics::Unicycle;
use diffdrive::rollout::{
    Batch, Controls, InitialStates, Output, rollout, rollout_closed_loop,
    rollout_closed_loop_generic, rollout_generic,
};
use diffdrive::{Dynamics, Rk4};
use nalgebra::Vector2;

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

/// W1 inputs: x0 = (0.001 n, −0.002 n, 0.0005 n), v = 0.5 + 0.1 sin(0.01 t + 0.001 n),
/// ω = 0.8 cos(0.013 t + 0.0005 n).
fn w1() -> (Vec<f64>, Vec<f64>) {
    let (robots, steps) = size();
    let mut x0 = Vec::with_capacity(3 * robots);
    let mut u = Vec::with_capacity(2 * robots * steps);
    for n in 0..robots {
        let nf = n as f64;
        x0.extend([0.001 * nf, -0.002 * nf, 0.0005 * nf]);
        for t in 0..steps {
            let tf = t as f64;
            u.push(0.5 + 0.1 * (0.01 * tf + 0.001 * nf).sin());
            u.push(0.8 * (0.013 * tf + 0.0005 * nf).cos());
        }
    }
    (x0, u)
}

/// W2 inputs: x0 = (0.001 n, 0, 0, 0, 0), e_r = 6 + 2 sin(0.002 t + 0.001 n),
/// e_l = 6 + 2 cos(0.003 t + 0.0007 n).
fn w2() -> (Vec<f64>, Vec<f64>) {
    let (robots, steps) = size();
    let mut x0 = Vec::with_capacity(5 * robots);
    let mut u = Vec::with_capacity(2 * robots * steps);
    for n in 0..robots {
        let nf = n as f64;
        x0.extend([0.001 * nf, 0.0, 0.0, 0.0, 0.0]);
        for t in 0..steps {
            let tf = t as f64;
            u.push(6.0 + 2.0 * (0.002 * tf + 0.001 * nf).sin());
            u.push(6.0 + 2.0 * (0.003 * tf + 0.0007 * nf).cos());
        }
    }
    (x0, u)
}

fn w2_model() -> CoupledDrive {
    let chassis = Chassis::new(1.5, 0.004, 0.03, 0.06).expect("W2 chassis");
    let wheel = WheelDrive::new(2e-5, 0.3, 0.02).expect("W2 wheel");
    CoupledDrive::new(chassis, wheel, wheel)
}

fn configure<'a>(
    c: &'a mut Criterion,
    name: &str,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let (n, t) = size();
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements((n * t) as u64));
    group
}

fn open_loop<M, const NX: usize>(
    c: &mut Criterion,
    name: &str,
    model: M,
    dt: f64,
    (x0, u): &(Vec<f64>, Vec<f64>),
) where
    M: Dynamics<NX, 2> + 'static,
{
    let (robots, steps) = size();
    for (mode, suffix) in [(Output::Trajectory, "A"), (Output::Final, "B")] {
        let batch = Batch::new(robots, steps, dt, mode).expect("batch");
        let initial = InitialStates::new(x0, robots);
        let controls = Controls::new(u, robots, steps);
        let mut group = configure(c, &format!("{name}{suffix}"));
        group.bench_function(BenchmarkId::new("fast", robots), |b| {
            b.iter(|| {
                let mut out = batch.zeroed_output(NX).expect("size");
                rollout(
                    Rk4,
                    std::slice::from_ref(&model),
                    initial,
                    controls,
                    &batch,
                    &mut out,
                )
                .expect("rollout");
                out
            })
        });
        // A caller-provided buffer reused across calls: no allocation and no page
        // faults, the steady state of a simulation loop (mode A, where it matters).
        if mode == Output::Trajectory {
            let mut reused = batch.zeroed_output(NX).expect("size");
            group.bench_function(BenchmarkId::new("fast-reused-output", robots), |b| {
                b.iter(|| {
                    rollout(
                        Rk4,
                        std::slice::from_ref(&model),
                        initial,
                        controls,
                        &batch,
                        &mut reused,
                    )
                    .expect("rollout")
                })
            });
        }
        group.bench_function(BenchmarkId::new("generic", robots), |b| {
            b.iter(|| {
                let mut out = batch.zeroed_output(NX).expect("size");
                rollout_generic(
                    Rk4,
                    std::slice::from_ref(&model),
                    initial,
                    controls,
                    &batch,
                    &mut out,
                )
                .expect("rollout");
                out
            })
        });
        group.finish();
    }
}

fn w1_bench(c: &mut Criterion) {
    open_loop::<_, 3>(c, "W1", Unicycle, 0.01, &w1());
}

fn w2_bench(c: &mut Criterion) {
    open_loop::<_, 5>(c, "W2", w2_model(), 0.001, &w2());
}

/// W3: L = 0.1 m, K = 2 /s both axes, z_d = (cos(0.5 t + φ_n), sin(0.5 t + φ_n)) with
/// φ_n = 2π n / N, x0 = 0 for every robot, dt = 0.01.
fn w3_bench(c: &mut Criterion) {
    let (robots, steps) = size();
    let reference = CircleReference::new(Vector2::zeros(), 1.0, 0.5, robots).expect("reference");
    let tracker = HandTracker::new(
        HandPoint::new(0.1).expect("offset"),
        Vector2::new(2.0, 2.0),
        reference,
    )
    .expect("tracker");
    let x0 = [0.0; 3];
    for (mode, suffix) in [(Output::Trajectory, "A"), (Output::Final, "B")] {
        let batch = Batch::new(robots, steps, 0.01, mode).expect("batch");
        let initial = InitialStates::new(&x0, 1);
        let mut group = configure(c, &format!("W3{suffix}"));
        group.bench_function(BenchmarkId::new("fast", robots), |b| {
            b.iter(|| {
                let mut out = batch.zeroed_output(3).expect("size");
                rollout_closed_loop(Rk4, &[Unicycle], &tracker, initial, &batch, &mut out)
                    .expect("rollout");
                out
            })
        });
        group.bench_function(BenchmarkId::new("generic", robots), |b| {
            b.iter(|| {
                let mut out = batch.zeroed_output(3).expect("size");
                rollout_closed_loop_generic(Rk4, &[Unicycle], &tracker, initial, &batch, &mut out)
                    .expect("rollout");
                out
            })
        });
        group.finish();
    }
}

criterion_group!(benches, w1_bench, w2_bench, w3_bench);
criterion_main!(benches);
