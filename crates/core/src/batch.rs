//! Models of runtime size, evaluated for a whole batch of robots at once
//! ([`BatchDynamics`]): the way foreign models (a Python function vectorised over
//! robots with NumPy) join the library's rollouts, steps and linearisations.
//!
//! A [`Dynamics`] model is compiled into the SIMD engine; a [`BatchDynamics`] model
//! is called by it, once per integrator stage for all `N` robots together, so the
//! per-call cost of foreign code is paid `stages × T` times, not `stages × T × N`.
//! The integration arithmetic (Euler, RK4 stages), the zero-order hold, the
//! divergence check and the recording of applied inputs are the library's, shared
//! with the compiled models.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::integrate::{Dynamics, Input, State};
use crate::policy::{Policy, callback_error, check_finite_inputs, record};
use crate::rollout::{Batch, Controls, InitialStates, Output, check_controls_len};

/// A continuous-time model `ẋ = f(x, u)` of `nx` states and `nu` inputs known at run
/// time, evaluated for `N` robots per call.
pub trait BatchDynamics {
    /// Number of states `nx` (≥ 1).
    fn state_size(&self) -> usize;
    /// Number of inputs `nu` (≥ 0).
    fn input_size(&self) -> usize;
    /// Write `f(x_n, u_n)` of every robot into `derivatives`: `states` row-major
    /// `(N, nx)`, `inputs` `(N, nu)`, `derivatives` `(N, nx)` (state units per
    /// second).
    ///
    /// # Errors
    /// Any error stops the computation and is returned (as [`Error::Callback`] with
    /// the step, in a rollout).
    fn derivatives(
        &mut self,
        states: &[f64],
        inputs: &[f64],
        derivatives: &mut [f64],
    ) -> Result<()>;
}

/// A compiled [`Dynamics`] model (one, or one per robot) seen as a [`BatchDynamics`]:
/// its scalar [`derivative`](Dynamics::derivative) robot by robot.
#[derive(Debug)]
pub struct Compiled<'m, M, const NX: usize, const NU: usize> {
    models: &'m [M],
}

impl<'m, M: Dynamics<NX, NU>, const NX: usize, const NU: usize> Compiled<'m, M, NX, NU> {
    /// `models`: one shared by every robot, or one per robot.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming `models` when empty.
    pub fn new(models: &'m [M]) -> Result<Self> {
        if models.is_empty() {
            return Err(Error::Invalid {
                name: "models",
                value: 0.0,
                rule: "at least one model is needed".into(),
            });
        }
        Ok(Self { models })
    }
}

impl<M: Dynamics<NX, NU>, const NX: usize, const NU: usize> BatchDynamics
    for Compiled<'_, M, NX, NU>
{
    fn state_size(&self) -> usize {
        NX
    }
    fn input_size(&self) -> usize {
        NU
    }
    fn derivatives(&mut self, states: &[f64], inputs: &[f64], out: &mut [f64]) -> Result<()> {
        let one = self.models.len() == 1;
        for (n, (x, d)) in states
            .chunks_exact(NX)
            .zip(out.chunks_exact_mut(NX))
            .enumerate()
        {
            let model = &self.models[if one { 0 } else { n }];
            let u = &inputs[n * NU..(n + 1) * NU];
            let f = model.derivative(
                &State::<NX>::from_column_slice(x),
                &Input::<NU>::from_column_slice(u),
            );
            d.copy_from_slice(f.as_slice());
        }
        Ok(())
    }
}

/// The fixed-step methods for [`BatchDynamics`] models (their closed forms, if any,
/// are unknown to the library).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Forward Euler, one evaluation per step, order 1.
    Euler,
    /// The classic fourth-order Runge–Kutta method, four evaluations per step.
    #[default]
    Rk4,
}

impl Method {
    /// `"euler"` or `"rk4"`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Euler => "euler",
            Method::Rk4 => "rk4",
        }
    }
}

/// Where a batch rollout's inputs come from.
pub enum Inputs<'a, 'p> {
    /// Open loop: `(N | 1, T | 1, nu)` controls, row `k` held over step `k`.
    Open(Controls<'a>),
    /// Closed loop: a policy called every [`Batch::control_period`] steps.
    Closed(&'p mut dyn Policy),
}

/// Work buffers of one step of `N` robots.
struct Stages {
    k: [Vec<f64>; 4],
    probe: Vec<f64>,
}

impl Stages {
    fn new(len: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; len]),
            probe: vec![0.0; len],
        }
    }
}

/// `x ← x + dt·f(x, u)` (Euler) or the RK4 step, for every robot at once.
fn advance(
    method: Method,
    model: &mut dyn BatchDynamics,
    x: &mut [f64],
    u: &[f64],
    dt: f64,
    w: &mut Stages,
) -> Result<()> {
    let [k1, k2, k3, k4] = &mut w.k;
    let probe = &mut w.probe;
    model.derivatives(x, u, k1)?;
    match method {
        Method::Euler => {
            for (xi, ki) in x.iter_mut().zip(k1.iter()) {
                *xi += dt * ki;
            }
        }
        Method::Rk4 => {
            let half = 0.5 * dt;
            for ((p, xi), ki) in probe.iter_mut().zip(x.iter()).zip(k1.iter()) {
                *p = xi + half * ki;
            }
            model.derivatives(probe, u, k2)?;
            for ((p, xi), ki) in probe.iter_mut().zip(x.iter()).zip(k2.iter()) {
                *p = xi + half * ki;
            }
            model.derivatives(probe, u, k3)?;
            for ((p, xi), ki) in probe.iter_mut().zip(x.iter()).zip(k3.iter()) {
                *p = xi + dt * ki;
            }
            model.derivatives(probe, u, k4)?;
            let sixth = dt / 6.0;
            for (i, xi) in x.iter_mut().enumerate() {
                *xi += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
        }
    }
    Ok(())
}

/// The first robot (then component) of `x` that is NaN, infinite or beyond `limit`.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn first_bad(x: &[f64], nx: usize, limit: f64) -> Option<(usize, usize, f64)> {
    x.iter()
        .position(|v| !(v.abs() <= limit))
        .map(|i| (i / nx, i % nx, x[i]))
}

fn shape(name: &'static str, expected: String, got: String) -> Error {
    Error::Shape {
        name,
        expected,
        got,
    }
}

/// Rollout of `N` robots of a [`BatchDynamics`] model with `method`, open loop
/// (`Inputs::Open`) or closed through a [`Policy`] (`Inputs::Closed`, called at the
/// start of every [`Batch::control_period`]-th step, its inputs held in between).
///
/// - `initial`: `(N | 1, nx)`; `output`: `(N, T + 1, nx)` or `(N, nx)` per
///   [`Batch::output`]; `controls`: where to write the inputs applied (`(N, T, nu)`
///   or the last step's `(N, nu)`, [`Batch::controls_len`]), or `None`.
///
/// The model is called on the caller's thread (`stages × T` times, every robot at
/// once); the batch's cancellation flag is read before every step.
///
/// # Errors
/// [`Error::Shape`] for a buffer of the wrong size; [`Error::Callback`] when the
/// model or the policy fails or the policy gives a non-finite input (with the step);
/// [`Error::NonFiniteState`] (when the batch's finite check is on) at the first step
/// a state leaves the admissible range; [`Error::Interrupted`].
pub fn rollout_batch(
    method: Method,
    model: &mut dyn BatchDynamics,
    mut inputs: Inputs<'_, '_>,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
    mut controls: Option<&mut [f64]>,
) -> Result<()> {
    let (nx, nu) = (model.state_size(), model.input_size());
    if nx == 0 {
        return Err(Error::Invalid {
            name: "state_size",
            value: 0.0,
            rule: "a model needs at least one state".into(),
        });
    }
    let (n, steps, dt) = (batch.robots(), batch.steps(), batch.dt());
    if (initial.rows() != 1 && initial.rows() != n) || initial.len() != initial.rows() * nx {
        return Err(shape(
            "initial_states",
            format!("({n}, {nx}) or (1, {nx})"),
            format!("{} values in {} rows", initial.len(), initial.rows()),
        ));
    }
    if let Inputs::Open(c) = &inputs
        && ((c.rows() != 1 && c.rows() != n)
            || (c.steps() != 1 && c.steps() != steps)
            || c.len() != c.rows() * c.steps() * nu)
    {
        return Err(shape(
            "controls",
            format!("({n} or 1, {steps} or 1, {nu})"),
            format!("{} values in ({}, {}, ·)", c.len(), c.rows(), c.steps()),
        ));
    }
    let expected = batch.output_len(nx)?;
    if output.len() != expected {
        return Err(shape(
            "output",
            format!("{expected} values"),
            format!("{} values", output.len()),
        ));
    }
    if let Some(c) = controls.as_deref_mut() {
        check_controls_len(batch, nu, c.len())?;
        c.fill(f64::NAN);
    }
    let trajectory = batch.output() == Output::Trajectory;
    let stride = (steps + 1) * nx;
    let mut x = initial.broadcast(n, nx);
    if trajectory {
        for (robot, row) in x.chunks_exact(nx).enumerate() {
            output[robot * stride..][..nx].copy_from_slice(row);
        }
    }
    let mut u = vec![0.0; n * nu];
    let mut work = Stages::new(n * nx);
    let period = batch.control_period();
    for k in 0..steps {
        if batch.is_cancelled() {
            return Err(Error::Interrupted);
        }
        match &mut inputs {
            Inputs::Open(c) => {
                for robot in 0..n {
                    c.copy_input(robot, k, nu, &mut u[robot * nu..]);
                }
            }
            Inputs::Closed(policy) => {
                if k % period == 0 {
                    policy
                        .control(k as f64 * dt, &x, &mut u)
                        .map_err(|e| callback_error(k, e))?;
                    check_finite_inputs(&u, nu, k)?;
                }
            }
        }
        if let Some(c) = controls.as_deref_mut() {
            record(c, &u, n, steps, k, 1, trajectory, nu);
        }
        advance(method, model, &mut x, &u, dt, &mut work).map_err(|e| match e {
            Error::Callback { .. } | Error::Interrupted => e,
            other => Error::Callback {
                what: "model",
                step: k,
                message: other.to_string(),
            },
        })?;
        if batch.finite_check()
            && let Some((robot, component, value)) = first_bad(&x, nx, batch.state_limit())
        {
            return Err(Error::NonFiniteState {
                robot,
                step: k,
                component,
                value,
                cause: format!(
                    "NaN, infinite or beyond the state limit {:e}; likely causes: dt = {dt} s \
                     too large for the model with {}, an extreme input or initial state, or a \
                     model that returns NaN",
                    batch.state_limit(),
                    method.name()
                ),
            });
        }
        if trajectory {
            for (robot, row) in x.chunks_exact(nx).enumerate() {
                output[robot * stride + (k + 1) * nx..][..nx].copy_from_slice(row);
            }
        }
    }
    if !trajectory {
        output.copy_from_slice(&x);
    }
    Ok(())
}

/// One step of `dt` seconds (> 0) of every robot with its input held: `states`
/// `(N, nx)` is advanced in place, `inputs` `(N, nu)`.
///
/// # Errors
/// [`Error::Shape`] for buffers that are not whole rows of one `N`; `dt` not finite
/// and > 0; the model's own errors.
pub fn step_batch(
    method: Method,
    model: &mut dyn BatchDynamics,
    states: &mut [f64],
    inputs: &[f64],
    dt: f64,
) -> Result<()> {
    crate::error::check::time_step(dt)?;
    let n = rows_of(model, states, inputs)?;
    let mut work = Stages::new(n * model.state_size());
    advance(method, model, states, inputs, dt, &mut work)
}

/// The common number of robots of `states` `(N, nx)` and `inputs` `(N, nu)`.
fn rows_of(model: &dyn BatchDynamics, states: &[f64], inputs: &[f64]) -> Result<usize> {
    let (nx, nu) = (model.state_size(), model.input_size());
    let n = states.len() / nx.max(1);
    if nx == 0 || states.len() != n * nx || inputs.len() != n * nu || n == 0 {
        return Err(shape(
            "states, inputs",
            format!("(N, {nx}) and (N, {nu}) with N >= 1"),
            format!("{} and {} values", states.len(), inputs.len()),
        ));
    }
    Ok(n)
}

/// Per-robot Jacobians `(A, B)` of [`linearize_batch`]: `N` matrices `nx × nx` and
/// `N` matrices `nx × nu`.
pub type Jacobians = (Vec<DMatrix<f64>>, Vec<DMatrix<f64>>);

/// Relative step of [`linearize_batch`]'s central differences: `ε^(1/3)` (about
/// 6e-6), which balances truncation (`h²`) against rounding (`ε/h`), so the
/// Jacobians are good to about `1e-10` relative for a smooth `f` of unit scale.
pub const CENTRAL_DIFFERENCE_STEP: f64 = 6.055_454_452_393_343e-6;

/// Jacobians `A = ∂f/∂x` (`(N, nx, nx)`, 1/s) and `B = ∂f/∂u` (`(N, nx, nu)`, state
/// units per input unit per second) of every robot at `(states, inputs)`, by central
/// differences with step `h_j = CENTRAL_DIFFERENCE_STEP · max(1, |z_j|)` per
/// component, all robots perturbed together: `2 (nx + nu)` model calls.
///
/// For compiled [`Dynamics`] models, [`crate::linearize::linearize`] is exact.
///
/// # Errors
/// As [`step_batch`] (shapes) and the model's own errors.
pub fn linearize_batch(
    model: &mut dyn BatchDynamics,
    states: &[f64],
    inputs: &[f64],
) -> Result<Jacobians> {
    let n = rows_of(model, states, inputs)?;
    let (nx, nu) = (model.state_size(), model.input_size());
    let mut a = vec![DMatrix::zeros(nx, nx); n];
    let mut b = vec![DMatrix::zeros(nx, nu); n];
    let (mut plus, mut minus) = (vec![0.0; n * nx], vec![0.0; n * nx]);
    let mut x = states.to_vec();
    let mut u = inputs.to_vec();
    let mut h = vec![0.0; n];
    for j in 0..nx + nu {
        let (values, width, col) = if j < nx {
            (&mut x, nx, j)
        } else {
            (&mut u, nu, j - nx)
        };
        for robot in 0..n {
            let v = values[robot * width + col];
            h[robot] = CENTRAL_DIFFERENCE_STEP * v.abs().max(1.0);
            values[robot * width + col] = v + h[robot];
        }
        model.derivatives(&x, &u, &mut plus)?;
        let values = if j < nx { &mut x } else { &mut u };
        for robot in 0..n {
            values[robot * width + col] -= 2.0 * h[robot];
        }
        model.derivatives(&x, &u, &mut minus)?;
        let (values, original) = if j < nx {
            (&mut x, states)
        } else {
            (&mut u, inputs)
        };
        for robot in 0..n {
            values[robot * width + col] = original[robot * width + col];
            for i in 0..nx {
                let d = (plus[robot * nx + i] - minus[robot * nx + i]) / (2.0 * h[robot]);
                if j < nx {
                    a[robot][(i, col)] = d;
                } else {
                    b[robot][(i, col)] = d;
                }
            }
        }
    }
    Ok((a, b))
}
