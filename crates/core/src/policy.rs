//! Discrete, stateful controllers of a whole batch of robots ([`Policy`]), and the
//! rollouts that close the loop through them.
//!
//! A [`Controller`] is a pure state-feedback law
//! written against [`Real`](crate::lanes::Real), evaluated inside the SIMD loop. A
//! [`Policy`] is the other kind a robot stack has: a digital controller that runs
//! every `control_period` integrator steps, sees the states of every robot at once,
//! may keep state of its own (filters, limiters, a planner, a neural network) and
//! may be foreign code (a Python callable). Its inputs are held (zero-order hold)
//! until it runs again.

use crate::error::Result;

/// A discrete controller of `N` robots at once: given the time and every robot's
/// state, it writes every robot's input.
///
/// `states` is row-major `(N, nx)` (robot `n`'s state is `states[n*nx..(n+1)*nx]`,
/// in the model's state units) and `controls` row-major `(N, nu)` (the model's input
/// units), both sized by the rollout. Closures `FnMut(f64, &[f64], &mut [f64]) ->
/// Result<()>` are policies.
pub trait Policy {
    /// Write the inputs to apply from time `t` (s) on into `controls`, from the
    /// states at `t`.
    ///
    /// # Errors
    /// Any error stops the rollout and is returned by it (wrapped with the step).
    fn control(&mut self, t: f64, states: &[f64], controls: &mut [f64]) -> Result<()>;
}

impl<F> Policy for F
where
    F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
{
    #[inline]
    fn control(&mut self, t: f64, states: &[f64], controls: &mut [f64]) -> Result<()> {
        self(t, states, controls)
    }
}

use crate::error::Error;
use crate::integrate::{Controller, Dynamics, FixedStep, Input, State};
use crate::rollout::{self, Batch, Controls, InitialStates, Output, check_controls_len};

/// A [`Controller`] run as a [`Policy`] of `NX` states and `NU` inputs: each
/// robot's input is the law's [`control`](Controller::control) at its state (the
/// scalar path), e.g. to close a built-in controller around a model of runtime size
/// ([`rollout_batch`](crate::batch::rollout_batch)) or to sample it every
/// `control_period` steps.
#[derive(Debug)]
pub struct Sampled<'c, C, const NX: usize, const NU: usize> {
    law: &'c C,
}

impl<'c, C: Controller<NX, NU>, const NX: usize, const NU: usize> Sampled<'c, C, NX, NU> {
    /// `law` as a policy.
    pub fn new(law: &'c C) -> Self {
        Self { law }
    }
}

impl<C, const NX: usize, const NU: usize> Policy for Sampled<'_, C, NX, NU>
where
    C: Controller<NX, NU>,
{
    fn control(&mut self, t: f64, states: &[f64], controls: &mut [f64]) -> Result<()> {
        for (n, (x, u)) in states
            .chunks_exact(NX)
            .zip(controls.chunks_exact_mut(NU))
            .enumerate()
        {
            let state = State::<NX>::from_column_slice(x);
            u.copy_from_slice(self.law.control(n, t, &state).as_slice());
        }
        Ok(())
    }
}

/// Closed-loop rollout of `N` robots under a [`Policy`]: at the start of step
/// `k = 0, p, 2p, …` (`p` = [`Batch::control_period`], time `t = k·dt`, s) the
/// policy gets every robot's state and gives every robot's input, which is held
/// (zero-order hold) for the next `p` steps; in between, the models advance on the
/// SIMD path ([`rollout::rollout`]) with `method`.
///
/// - `models` `[M; N | 1]`, `initial` `(N | 1, NX)`, `output` as in
///   [`rollout::rollout`] (`(N, T + 1, NX)` or `(N, NX)`).
/// - `controls`: where to write the inputs applied, `(N, T, NU)` (mode A) or the last
///   step's `(N, NU)` (mode B) ([`Batch::controls_len`]), or `None`.
///
/// The policy is called on the caller's thread, `⌈T/p⌉` times; the batch's
/// cancellation flag is read before each call.
///
/// # Errors
/// As [`rollout::rollout`] (the divergence's step counted from the rollout's start);
/// [`Error::Callback`] when the policy fails (its error's message, with the step) or
/// gives a non-finite input; [`Error::Invalid`] naming `controls` for an input the
/// model refuses ([`Dynamics::check_input`]).
pub fn rollout_policy<M, S, P, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    policy: &mut P,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
    mut controls: Option<&mut [f64]>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
    P: Policy + ?Sized,
{
    rollout::prepare::<M, S, NX, NU>(models, batch, initial, None, output.len())?;
    if let Some(c) = controls.as_deref() {
        check_controls_len(batch, NU, c.len())?;
    }
    let (n, steps, dt) = (batch.robots(), batch.steps(), batch.dt());
    let period = batch.control_period();
    let trajectory = batch.output() == Output::Trajectory;
    let mut x = initial.broadcast(n, NX);
    let stride = (steps + 1) * NX;
    if trajectory {
        for (robot, row) in x.chunks_exact(NX).enumerate() {
            output[robot * stride..][..NX].copy_from_slice(row);
        }
    }
    if let Some(c) = controls.as_deref_mut() {
        // Mode B with no step has no last input.
        c.fill(f64::NAN);
    }
    let mut u = vec![0.0; n * NU];
    let segment_len = period.min(steps.max(1));
    let mut scratch = vec![
        0.0;
        if trajectory {
            n * (segment_len + 1) * NX
        } else {
            n * NX
        }
    ];
    let cancelled = || batch.is_cancelled();
    for k0 in (0..steps).step_by(period) {
        if cancelled() {
            return Err(Error::Interrupted);
        }
        policy
            .control(k0 as f64 * dt, &x, &mut u)
            .map_err(|e| callback_error(k0, e))?;
        check_inputs(models, &u, k0)?;
        let seg = period.min(steps - k0);
        if let Some(c) = controls.as_deref_mut() {
            record(c, &u, n, steps, k0, seg, trajectory, NU);
        }
        let mode = if trajectory {
            Output::Trajectory
        } else {
            Output::Final
        };
        let mut sub = Batch::new(n, seg, dt, mode)?
            .with_finite_check(batch.finite_check())
            .with_state_limit(batch.state_limit())?;
        if let Some(flag) = batch.cancel_flag() {
            sub = sub.with_cancel(flag);
        }
        let len = sub.output_len(NX)?;
        rollout::rollout(
            S::default(),
            models,
            InitialStates::new(&x, n),
            Controls::new(&u, n, 1),
            &sub,
            &mut scratch[..len],
        )
        .map_err(|e| offset_step(e, k0))?;
        if trajectory {
            let seg_stride = (seg + 1) * NX;
            for robot in 0..n {
                let from = &scratch[robot * seg_stride + NX..][..seg * NX];
                output[robot * stride + (k0 + 1) * NX..][..seg * NX].copy_from_slice(from);
                x[robot * NX..][..NX].copy_from_slice(&from[(seg - 1) * NX..]);
            }
        } else {
            x.copy_from_slice(&scratch[..n * NX]);
        }
    }
    if !trajectory {
        output.copy_from_slice(&x);
    }
    let _ = method;
    Ok(())
}

/// Write the inputs `u` held over steps `k0 .. k0 + seg` into the recorded controls.
#[allow(clippy::too_many_arguments)]
pub(crate) fn record(
    controls: &mut [f64],
    u: &[f64],
    n: usize,
    steps: usize,
    k0: usize,
    seg: usize,
    trajectory: bool,
    nu: usize,
) {
    for robot in 0..n {
        let row = &u[robot * nu..][..nu];
        if trajectory {
            for k in k0..k0 + seg {
                controls[(robot * steps + k) * nu..][..nu].copy_from_slice(row);
            }
        } else if k0 + seg == steps {
            controls[robot * nu..][..nu].copy_from_slice(row);
        }
    }
}

/// A policy's failure at step `k`, as [`Error::Callback`] (kept as is when it already
/// is one).
pub(crate) fn callback_error(k: usize, e: Error) -> Error {
    match e {
        Error::Callback { .. } | Error::Interrupted => e,
        other => Error::Callback {
            what: "policy",
            step: k,
            message: other.to_string(),
        },
    }
}

/// A divergence found in a segment starting at step `k0`, counted from the start.
pub(crate) fn offset_step(e: Error, k0: usize) -> Error {
    match e {
        Error::NonFiniteState {
            robot,
            step,
            component,
            value,
            cause,
        } => Error::NonFiniteState {
            robot,
            step: step + k0,
            component,
            value,
            cause,
        },
        Error::Callback {
            what,
            step,
            message,
        } => Error::Callback {
            what,
            step: step + k0,
            message,
        },
        other => other,
    }
}

/// Every input finite and admissible for its robot's model.
fn check_inputs<M, const NX: usize, const NU: usize>(
    models: &[M],
    u: &[f64],
    k: usize,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
{
    for (robot, row) in u.chunks_exact(NU).enumerate() {
        check_finite_row(row, robot, k)?;
        let model = &models[if models.len() == 1 { 0 } else { robot }];
        model
            .check_input(&Input::<NU>::from_column_slice(row))
            .map_err(|e| Error::Invalid {
                name: "controls",
                value: row
                    .iter()
                    .copied()
                    .find(|v| !v.is_nan())
                    .unwrap_or(f64::NAN),
                rule: format!(
                    "the policy's input for robot {robot} at step {k} is not admissible: {e}"
                ),
            })?;
    }
    Ok(())
}

/// A policy's input row must be finite.
pub(crate) fn check_finite_row(row: &[f64], robot: usize, k: usize) -> Result<()> {
    if let Some((j, v)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::Callback {
            what: "policy",
            step: k,
            message: format!("input component {j} of robot {robot} is {v}, not finite"),
        });
    }
    Ok(())
}
