//! Discrete, stateful controllers of a whole batch of robots ([`Policy`]), and the
//! rollouts that close the loop through them.
//!
//! A [`Controller`](crate::integrate::Controller) is a pure state-feedback law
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
