//! Batched rollouts of many robots (open and closed loop).

use crate::integrate::{Input, State};

/// A state-feedback law evaluated once per step inside a closed-loop rollout.
///
/// It is a pure function of the robot index (for per-robot references), the time at
/// the start of the step `t = k·dt` (s) and the state at that time; the returned input
/// is held over the step (zero-order hold). Being pure, it gives the same results
/// whatever the thread count.
pub trait Controller<const NX: usize, const NU: usize>: Send + Sync {
    /// The input to hold over the step that starts at time `t` for robot `robot`.
    fn control(&self, robot: usize, t: f64, state: &State<NX>) -> Input<NU>;
}
