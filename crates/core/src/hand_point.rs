//! Feedback linearisation of the hand point (notes §8, MODELS.md §7).
//!
//! The hand point `z = (x, y) + L (cos ψ, sin ψ)` of a unicycle at offset `L ≠ 0` (m)
//! obeys `ż = T(ψ)(v, ω)ᵀ` with `det T = L`, so `(v, ω) = T(ψ)⁻¹ u` gives `ż = u`.

use std::f64::consts::TAU;

use nalgebra::{Matrix2, Vector2};

use crate::error::{Result, check};
use crate::integrate::{Input, State};
use crate::rollout::Controller;

/// The hand point at offset `L` ahead of the axle midpoint (notes §8, Fig. 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPoint {
    offset: f64,
}

impl HandPoint {
    /// A hand point `offset` `L` metres ahead of the axle midpoint (finite, ≠ 0;
    /// negative puts it behind).
    ///
    /// # Errors
    /// [`Error::Invalid`](crate::Error::Invalid) for `L = 0`, where `T(ψ)` is singular;
    /// [`Error::NotFinite`](crate::Error::NotFinite) for NaN or infinity.
    pub fn new(offset: f64) -> Result<Self> {
        Ok(Self {
            offset: check::non_zero("offset", offset)?,
        })
    }
    /// The offset `L`, m.
    pub fn offset(&self) -> f64 {
        self.offset
    }
    /// Hand position `z = (x, y) + L (cos ψ, sin ψ)`, m.
    #[inline]
    pub fn position(&self, state: &State<3>) -> Vector2<f64> {
        let (s, c) = state[2].sin_cos();
        Vector2::new(state[0] + self.offset * c, state[1] + self.offset * s)
    }
    /// The input map `T(ψ) = [[cos ψ, −L sin ψ], [sin ψ, L cos ψ]]` with `ż = T (v, ω)ᵀ`.
    pub fn input_matrix(&self, heading: f64) -> Matrix2<f64> {
        let (s, c) = heading.sin_cos();
        Matrix2::new(c, -self.offset * s, s, self.offset * c)
    }
    /// `(v, ω) = T(ψ)⁻¹ u = [[cos ψ, sin ψ], [−sin ψ/L, cos ψ/L]] u` (m/s, rad/s) for a
    /// wanted hand velocity `u` (m/s).
    #[inline]
    pub fn unicycle_input(&self, heading: f64, hand_velocity: &Vector2<f64>) -> Input<2> {
        let (s, c) = heading.sin_cos();
        let (u1, u2) = (hand_velocity[0], hand_velocity[1]);
        Input::<2>::new(c * u1 + s * u2, (c * u2 - s * u1) / self.offset)
    }
}

/// A reference path for the hand point of each robot in a batch.
pub trait HandReference: Send + Sync {
    /// Wanted hand position `z_d` (m) and velocity `ż_d` (m/s) of robot `robot` at
    /// time `t` (s).
    fn reference(&self, robot: usize, t: f64) -> (Vector2<f64>, Vector2<f64>);
}

/// A circle of `radius` (m) about `center` travelled at `angular_rate` (rad/s), robot
/// `n` of `robots` starting at phase `φ_n = 2π n / robots` — the reference of
/// benchmark workload W3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleReference {
    center: Vector2<f64>,
    radius: f64,
    angular_rate: f64,
    robots: usize,
}

impl CircleReference {
    /// A circle reference; `radius` > 0, `angular_rate` finite, `robots` ≥ 1.
    ///
    /// # Errors
    /// A typed [`Error`](crate::Error) naming the bad parameter.
    pub fn new(
        center: Vector2<f64>,
        radius: f64,
        angular_rate: f64,
        robots: usize,
    ) -> Result<Self> {
        check::finite("center.x", center[0])?;
        check::finite("center.y", center[1])?;
        if robots == 0 {
            return Err(crate::Error::NotPositive {
                name: "robots",
                value: 0.0,
            });
        }
        Ok(Self {
            center,
            radius: check::positive("radius", radius)?,
            angular_rate: check::finite("angular_rate", angular_rate)?,
            robots,
        })
    }
    /// Phase `φ_n = 2π n / robots` of robot `n`, rad.
    #[inline]
    pub fn phase(&self, robot: usize) -> f64 {
        TAU * robot as f64 / self.robots as f64
    }
    /// Centre, m.
    pub fn center(&self) -> Vector2<f64> {
        self.center
    }
    /// Radius, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Angular rate along the circle, rad/s.
    pub fn angular_rate(&self) -> f64 {
        self.angular_rate
    }
    /// Number of robots the phases are spread over.
    pub fn robots(&self) -> usize {
        self.robots
    }
}

impl HandReference for CircleReference {
    #[inline]
    fn reference(&self, robot: usize, t: f64) -> (Vector2<f64>, Vector2<f64>) {
        let (s, c) = (self.angular_rate * t + self.phase(robot)).sin_cos();
        let r = self.radius;
        (
            self.center + Vector2::new(r * c, r * s),
            Vector2::new(-r * self.angular_rate * s, r * self.angular_rate * c),
        )
    }
}

/// Hand-point tracker `u = ż_d + K (z_d − z)`, `(v, ω) = T(ψ)⁻¹ u` (MODELS.md §7): the
/// hand error decays as `exp(−K t)` per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandTracker<R> {
    hand: HandPoint,
    gain: Vector2<f64>,
    reference: R,
}

impl<R: HandReference> HandTracker<R> {
    /// A tracker with per-axis `gain` `K` (1/s, finite, > 0).
    ///
    /// # Errors
    /// A typed [`Error`](crate::Error) naming the bad gain.
    pub fn new(hand: HandPoint, gain: Vector2<f64>, reference: R) -> Result<Self> {
        check::positive("gain.x", gain[0])?;
        check::positive("gain.y", gain[1])?;
        Ok(Self {
            hand,
            gain,
            reference,
        })
    }
    /// The hand point.
    pub fn hand(&self) -> &HandPoint {
        &self.hand
    }
    /// Per-axis gain `K`, 1/s.
    pub fn gain(&self) -> Vector2<f64> {
        self.gain
    }
    /// The reference.
    pub fn reference(&self) -> &R {
        &self.reference
    }
}

impl<R: HandReference> Controller<3, 2> for HandTracker<R> {
    #[inline]
    fn control(&self, robot: usize, t: f64, state: &State<3>) -> Input<2> {
        let (zd, zd_dot) = self.reference.reference(robot, t);
        let z = self.hand.position(state);
        let u = zd_dot + self.gain.component_mul(&(zd - z));
        self.hand.unicycle_input(state[2], &u)
    }
}
