//! Differential-drive kinematics (notes §6, eq. (10)–(12); §9 A1, eq. (13)–(14)).
//!
//! The unicycle `ẋ = v cos ψ, ẏ = v sin ψ, ψ̇ = ω` with state `(x, y, ψ)` in
//! (m, m, rad) and input `(v, ω)` in (m/s, rad/s).

use crate::integrate::{Dynamics, ExactStep, Input, State};

/// Unicycle kinematics (notes eq. (10)–(12)): state `(x, y, ψ)` (m, m, rad), input
/// `(v, ω)` (m/s, rad/s). It has no parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Unicycle;

impl Dynamics<3, 2> for Unicycle {
    #[inline]
    fn derivative(&self, state: &State<3>, input: &Input<2>) -> State<3> {
        let (s, c) = state[2].sin_cos();
        State::<3>::new(input[0] * c, input[0] * s, input[1])
    }
}

impl ExactStep<3, 2> for Unicycle {
    /// The exact constant-input motion: a circular arc of radius `v/ω`, or a straight
    /// line when `ω = 0` (MODELS.md §5). For small `|ω dt|` a series keeps full
    /// precision where `sin(ω dt)/ω` would cancel.
    fn exact_step(&self, state: &State<3>, input: &Input<2>, dt: f64) -> State<3> {
        let (v, w) = (input[0], input[1]);
        let psi = state[2];
        let h = w * dt;
        // Chord form: displacement = v dt · sinc(h/2) · (cos, sin)(ψ + h/2).
        let half = 0.5 * h;
        let sinc = if half.abs() < 1e-4 {
            let h2 = half * half;
            1.0 - h2 / 6.0 * (1.0 - h2 / 20.0)
        } else {
            half.sin() / half
        };
        let chord = v * dt * sinc;
        let (s, c) = (psi + half).sin_cos();
        State::<3>::new(state[0] + chord * c, state[1] + chord * s, psi + h)
    }
}
