//! A model the library does not ship, written once and rolled out at SIMD speed.
//!
//! A unicycle whose speed and turn rate follow their commands with first-order lags
//! (a common stand-in for a robot's velocity controllers): state
//! `(x, y, ψ, v, ω)` in (m, m, rad, m/s, rad/s), input the commands `(v_c, ω_c)`,
//!
//! ```text
//! ẋ = v cos ψ,  ẏ = v sin ψ,  ψ̇ = ω,  v̇ = (v_c − v)/τ_v,  ω̇ = (ω_c − ω)/τ_ω
//! ```
//!
//! Implementing [`Dynamics`] against [`Real`] is all it takes: the same `eval` runs on
//! one robot (`derivative`, `Rk4.step`) and on blocks of 8 robots in the batched
//! engine, with per-robot time constants gathered into lanes. Declaring the heading
//! (`HEADING = Some(2)`) lets the integrators carry `sin ψ, cos ψ` instead of
//! evaluating them four times a step.
//!
//! Run with `cargo run --release --example user_model`.

use std::time::Instant;

use diffdrive::lanes::{Gather, Real, SinCos};
use diffdrive::rollout::{Batch, Controls, InitialStates, Output, rollout, rollout_scalar};
use diffdrive::{Dynamics, Rk4};

/// A unicycle with first-order lags on its speed (`speed_lag` τ_v, s) and turn rate
/// (`turn_lag` τ_ω, s).
#[derive(Debug, Clone, Copy)]
pub struct LaggedUnicycle {
    /// τ_v, s (> 0).
    pub speed_lag: f64,
    /// τ_ω, s (> 0).
    pub turn_lag: f64,
}

impl Dynamics<5, 2> for LaggedUnicycle {
    /// `(1/τ_v, 1/τ_ω)` of each lane, 1/s.
    type Params<'a, R: Real> = [R; 2];
    const HEADING: Option<usize> = Some(2);

    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> [R; 2] {
        [g.get(|m| 1.0 / m.speed_lag), g.get(|m| 1.0 / m.turn_lag)]
    }

    #[inline(always)]
    fn eval<R: Real>(rate: &[R; 2], x: &[R; 5], u: &[R; 2], heading: &SinCos<R>) -> [R; 5] {
        [
            x[3] * heading.cos,
            x[3] * heading.sin,
            x[4],
            (u[0] - x[3]) * rate[0],
            (u[1] - x[4]) * rate[1],
        ]
    }

    /// The faster of the two lags sets RK4's step limit.
    fn fastest_rate(&self) -> Option<f64> {
        Some((1.0 / self.speed_lag).max(1.0 / self.turn_lag))
    }
}

/// Per-robot models (time constants spread over the fleet), initial states and
/// commands for `robots` robots over `steps` steps.
pub fn fleet(robots: usize, steps: usize) -> (Vec<LaggedUnicycle>, Vec<f64>, Vec<f64>) {
    let models = (0..robots)
        .map(|n| LaggedUnicycle {
            speed_lag: 0.2 + 0.001 * (n % 100) as f64,
            turn_lag: 0.1 + 0.0005 * (n % 50) as f64,
        })
        .collect();
    let x0 = (0..robots)
        .flat_map(|n| [0.001 * n as f64, 0.0, 0.0005 * n as f64, 0.0, 0.0])
        .collect();
    let mut u = Vec::with_capacity(robots * steps * 2);
    for n in 0..robots {
        for k in 0..steps {
            let (nf, kf) = (n as f64, k as f64);
            u.push(0.5 + 0.1 * (0.01 * kf + 0.001 * nf).sin());
            u.push(0.8 * (0.013 * kf + 0.0005 * nf).cos());
        }
    }
    (models, x0, u)
}

#[allow(dead_code)]
fn main() -> diffdrive::Result<()> {
    let (robots, steps, dt) = (4096, 1000, 0.01);
    let (models, x0, u) = fleet(robots, steps);
    let batch = Batch::new(robots, steps, dt, Output::Final)?;
    let (initial, controls) = (
        InitialStates::new(&x0, robots),
        Controls::new(&u, robots, steps),
    );
    let mut lanes = batch.zeroed_output(5)?;
    let mut scalar = batch.zeroed_output(5)?;
    rollout(Rk4, &models, initial, controls, &batch, &mut lanes)?;
    let start = Instant::now();
    rollout(Rk4, &models, initial, controls, &batch, &mut lanes)?;
    let fast = start.elapsed().as_secs_f64();
    let start = Instant::now();
    rollout_scalar(Rk4, &models, initial, controls, &batch, &mut scalar)?;
    let slow = start.elapsed().as_secs_f64();
    let worst = lanes
        .iter()
        .zip(scalar.iter())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let rate = |s: f64| (robots * steps) as f64 / s / 1e6;
    println!(
        "{robots} lagged unicycles x {steps} RK4 steps: lanes {:.0} M robot-steps/s, \
         scalar {:.0} M robot-steps/s; max |lanes - scalar| = {worst:.1e}",
        rate(fast),
        rate(slow)
    );
    Ok(())
}
