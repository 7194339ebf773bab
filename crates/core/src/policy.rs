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

    /// The policy's own exchange buffers, for a policy that keeps them
    /// ([`Exchange`]): [`rollout_policy`] then writes the states straight into the
    /// buffer the policy reads and reads the inputs straight from the one it gives,
    /// both in parallel on the team's threads, and calls [`Exchange::decide`]
    /// instead of [`control`](Policy::control). No copy of either runs on the
    /// calling thread between calls.
    ///
    /// By default `None`: the rollout keeps both buffers and calls `control`. The
    /// batch rollouts of runtime-size models
    /// ([`rollout_batch`](crate::batch::rollout_batch)) always call `control`.
    fn exchange(&mut self) -> Option<&mut dyn Exchange> {
        None
    }
}

/// The buffers of a [`Policy`] that keeps them itself ([`Policy::exchange`]):
/// foreign code whose argument and result live in memory of its own, such as the
/// NumPy array handed to a Python controller and the array it returns.
///
/// A rollout calls [`start`](Exchange::start) once, then for each control period
/// writes the states into [`buffers`](Exchange::buffers)'s first slice, calls
/// [`decide`](Exchange::decide), and reads the inputs from the second slice until
/// the next call.
pub trait Exchange {
    /// Prepare for `robots` robots of `nx` states and `nu` inputs, before the first
    /// [`decide`](Exchange::decide).
    ///
    /// # Errors
    /// Any error stops the rollout before its first step.
    fn start(&mut self, robots: usize, nx: usize, nu: usize) -> Result<()>;

    /// The states, row-major `(N, nx)` in the model's state units, and the inputs
    /// of the last decision, `(N, nu)` in its input units (any contents before the
    /// first).
    ///
    /// The rollout writes the states at the start of each control period into the
    /// first slice; between two calls of `buffers` the policy must keep its
    /// contents (a policy that moves to a new buffer copies them over), as a
    /// divergence is replayed from them.
    fn buffers(&mut self) -> (&mut [f64], &[f64]);

    /// Decide the inputs to apply from time `t` (s) on from the states now in the
    /// first buffer, into the second.
    ///
    /// # Errors
    /// Any error stops the rollout and is returned by it (wrapped with the step).
    fn decide(&mut self, t: f64) -> Result<()>;
}

/// The [`Exchange`] of a policy that keeps no buffers: the rollout's own, with
/// [`Policy::control`] between them.
struct Owned<'p, P: ?Sized> {
    policy: &'p mut P,
    states: Vec<f64>,
    inputs: Vec<f64>,
}

impl<P: Policy + ?Sized> Exchange for Owned<'_, P> {
    fn start(&mut self, robots: usize, nx: usize, nu: usize) -> Result<()> {
        self.states = vec![0.0; robots * nx];
        self.inputs = vec![0.0; robots * nu];
        Ok(())
    }

    fn buffers(&mut self) -> (&mut [f64], &[f64]) {
        (&mut self.states, &self.inputs)
    }

    fn decide(&mut self, t: f64) -> Result<()> {
        self.policy.control(t, &self.states, &mut self.inputs)
    }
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
use crate::rollout::{Batch, InitialStates, Output, Stepper, check_controls_len};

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
/// (zero-order hold) for the next `p` steps; in between, the models advance with
/// `method` on the SIMD path of [`rollout`](crate::rollout::rollout).
///
/// The robots stay resident in lanes between the policy's calls (state, carried
/// heading, gathered parameters), so a call costs the policy, the hand-over of the
/// `(N, NX)` states and the `(N, NU)` inputs, and the steps themselves. A policy
/// that lends its own buffers ([`Policy::exchange`]) saves the hand-over's copies
/// on the calling thread: the segments write the states into its buffer and read
/// its inputs in place.
///
/// From 512 robots on, and when the current rayon pool has more than one thread,
/// the segments run on a team of the pool's threads with the calling thread, whose
/// helpers wait for the next segment awake (spinning, yielding the core) for up to
/// 2 ms after each, so that a segment does not pay for waking a sleeping pool. The
/// steps are those of one open-loop rollout: [`rollout`](crate::rollout::rollout)
/// of the recorded inputs reproduces the states bit for bit.
///
/// - `models` `[M; N | 1]`, `initial` `(N | 1, NX)`, `output` as in
///   [`rollout`](crate::rollout::rollout) (`(N, T + 1, NX)` or `(N, NX)`).
/// - `controls`: where to write the inputs applied, `(N, T, NU)` (mode A) or the last
///   step's `(N, NU)` (mode B) ([`Batch::controls_len`]), or `None`.
///
/// The policy is called on the caller's thread, `⌈T/p⌉` times; the batch's
/// cancellation flag is read before each call.
///
/// # Errors
/// As [`rollout`](crate::rollout::rollout) (the divergence's step counted from the
/// rollout's start);
/// [`Error::Callback`] when the policy fails (its error's message, with the step) or
/// gives a non-finite input; [`Error::Invalid`] naming `controls` for an input the
/// model refuses ([`Dynamics::check_input`]).
pub fn rollout_policy<M, S, P, const NX: usize, const NU: usize>(
    _method: S,
    models: &[M],
    policy: &mut P,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
    P: Policy + ?Sized,
{
    let mut stepper = Stepper::<M, S, NX, NU>::new(models, batch, initial, output.len())?;
    if let Some(c) = controls.as_deref() {
        check_controls_len(batch, NU, c.len())?;
    }
    match policy.exchange() {
        Some(exchange) => exchanged(
            &mut stepper,
            models,
            exchange,
            initial,
            batch,
            output,
            controls,
        ),
        None => {
            let mut owned = Owned {
                policy,
                states: Vec::new(),
                inputs: Vec::new(),
            };
            exchanged(
                &mut stepper,
                models,
                &mut owned,
                initial,
                batch,
                output,
                controls,
            )
        }
    }
}

/// [`rollout_policy`]'s loop, through the policy's buffers.
fn exchanged<M, S, const NX: usize, const NU: usize>(
    stepper: &mut Stepper<'_, '_, M, S, NX, NU>,
    models: &[M],
    exchange: &mut dyn Exchange,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
    mut controls: Option<&mut [f64]>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
{
    let (n, steps, dt) = (batch.robots(), batch.steps(), batch.dt());
    let period = batch.control_period();
    let trajectory = batch.output() == Output::Trajectory;
    exchange
        .start(n, NX, NU)
        .map_err(|e| callback_error(0, e))?;
    let lent = |exchange: &mut dyn Exchange, k: usize| -> Result<()> {
        let (x, u) = exchange.buffers();
        if x.len() == n * NX && u.len() == n * NU {
            return Ok(());
        }
        Err(Error::Callback {
            what: "policy",
            step: k,
            message: format!(
                "its exchange buffers hold {} states and {} inputs, expected {} and {} \
                 ({n} robots)",
                x.len(),
                u.len(),
                n * NX,
                n * NU
            ),
        })
    };
    lent(exchange, 0)?;
    // The states the policy sees, `(N, NX)`, updated by each segment in place.
    let x = exchange.buffers().0;
    x.copy_from_slice(&initial.broadcast(n, NX));
    if trajectory {
        let stride = (steps + 1) * NX;
        for (robot, row) in x.chunks_exact(NX).enumerate() {
            output[robot * stride..][..NX].copy_from_slice(row);
        }
    }
    if let Some(c) = controls.as_deref_mut() {
        // Mode B with no step has no last input.
        c.fill(f64::NAN);
    }
    stepper.serve(|advance| -> Result<()> {
        for k0 in (0..steps).step_by(period) {
            if batch.is_cancelled() {
                return Err(Error::Interrupted);
            }
            exchange
                .decide(k0 as f64 * dt)
                .map_err(|e| callback_error(k0, e))?;
            lent(exchange, k0)?;
            let (x, u) = exchange.buffers();
            check_inputs(models, u, k0)?;
            let seg = period.min(steps - k0);
            if let Some(c) = controls.as_deref_mut() {
                record(c, u, n, steps, k0, seg, trajectory, NU);
            }
            advance(u, k0, seg, x, output)?;
        }
        Ok(())
    })?;
    if !trajectory {
        output.copy_from_slice(exchange.buffers().0);
    }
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

/// Every input finite and admissible for its robot's model.
fn check_inputs<M, const NX: usize, const NU: usize>(
    models: &[M],
    u: &[f64],
    k: usize,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
{
    check_finite_inputs(u, NU, k)?;
    for (robot, row) in u.chunks_exact(NU).enumerate() {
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

/// A policy's inputs `(N, nu)` at step `k` must be finite: one branch-free
/// (vectorised) pass over every value; the robot is looked for only when one is not.
pub(crate) fn check_finite_inputs(u: &[f64], nu: usize, k: usize) -> Result<()> {
    // `v · 0` is ±0 for a finite `v` and NaN otherwise; eight partial sums keep the
    // pass vectorised.
    let mut sums = [0.0f64; 8];
    let chunks = u.chunks_exact(8);
    let tail = chunks.remainder();
    for chunk in chunks {
        for (s, v) in sums.iter_mut().zip(chunk) {
            *s += v * 0.0;
        }
    }
    if sums.iter().chain(tail).all(|v| (v * 0.0) == 0.0) {
        return Ok(());
    }
    for (robot, row) in u.chunks_exact(nu.max(1)).enumerate() {
        check_finite_row(row, robot, k)?;
    }
    Ok(())
}

/// A policy's input row must be finite.
fn check_finite_row(row: &[f64], robot: usize, k: usize) -> Result<()> {
    if let Some((j, v)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::Callback {
            what: "policy",
            step: k,
            message: format!("input component {j} of robot {robot} is {v}, not finite"),
        });
    }
    Ok(())
}
