//! Feedback linearisation of the hand point (notes §8).
//!
//! The hand point `z = (x, y) + L (cos ψ, sin ψ)` of a unicycle at offset `L ≠ 0` (m)
//! obeys `ż = T(ψ)(v, ω)ᵀ` with `det T = L`, so `(v, ω) = T(ψ)⁻¹ u` gives `ż = u`.
//! The heading is then left to the internal dynamics `ψ̇ = (−sin ψ u1 + cos ψ u2)/L`
//! ([`HandPoint::heading_rate`]).
//!
//! [`HandTracker`] closes the loop with `u = ż_d + K (z_d − z)` on a [`HandReference`]
//! ([`CircleReference`], [`FigureEightReference`]); [`HandPointUnicycle`] is the
//! linearised plant itself, a unicycle driven by the hand velocity `u`.
//!
//! # Erratum
//! The notes (§8, last display) print the linearised system as `z1 = u1, z2 = u2`. An
//! input cannot equal a position; what the inversion gives is `ż1 = u1, ż2 = u2`,
//! i.e. `ż = u`, which is what this module implements and tests.

use std::f64::consts::TAU;

use nalgebra::{Matrix2, Vector2};

use crate::error::{Result, check};
use crate::integrate::{Controller, Dynamics, Input, State};
use crate::lanes::{Gather, Real, SinCos};

/// The hand point at offset `L` ahead of the axle midpoint (notes §8, Fig. 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPoint {
    offset: f64,
}

impl HandPoint {
    /// A hand point `offset` `L` metres ahead of the axle midpoint (finite, ≠ 0;
    /// negative puts it behind), with `|L|` a [`check::length`] (within `2^±511` m,
    /// so that `1/L` in `T(ψ)⁻¹` and the products of `L` with the other lengths of a
    /// tracker stay finite).
    ///
    /// # Errors
    /// [`Error::Invalid`](crate::Error::Invalid) for `L = 0`, where `T(ψ)` is
    /// singular, or `|L|` outside `[2^-511, 2^511]`;
    /// [`Error::NotFinite`](crate::Error::NotFinite) for NaN or infinity.
    pub fn new(offset: f64) -> Result<Self> {
        Ok(Self {
            offset: check::length("offset", offset)?,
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
    /// Its inverse `T(ψ)⁻¹ = [[cos ψ, sin ψ], [−sin ψ/L, cos ψ/L]]` (notes §8), which
    /// exists because `det T = L ≠ 0`.
    pub fn input_matrix_inverse(&self, heading: f64) -> Matrix2<f64> {
        let (s, c) = heading.sin_cos();
        let l = self.offset;
        Matrix2::new(c, s, -s / l, c / l)
    }
    /// Hand velocity `ż = T(ψ)(v, ω)ᵀ` (m/s) of a unicycle at `state` (m, m, rad)
    /// driven by `input` `(v, ω)` (m/s, rad/s) (notes §8, the display after `z`).
    #[inline]
    pub fn hand_velocity(&self, state: &State<3>, input: &Input<2>) -> Vector2<f64> {
        let (s, c) = state[2].sin_cos();
        let (v, w) = (input[0], input[1]);
        let l = self.offset;
        Vector2::new(v * c - l * s * w, v * s + l * c * w)
    }
    /// The internal (zero) dynamics left over by the linearisation, `ψ̇ = ω =
    /// (−sin ψ u1 + cos ψ u2)/L` (rad/s), for heading `ψ` (rad) and hand velocity `u`
    /// (m/s) (notes §8).
    #[inline]
    pub fn heading_rate(&self, heading: f64, hand_velocity: &Vector2<f64>) -> f64 {
        let (s, c) = heading.sin_cos();
        (c * hand_velocity[1] - s * hand_velocity[0]) / self.offset
    }
    /// `(v, ω) = T(ψ)⁻¹ u = [[cos ψ, sin ψ], [−sin ψ/L, cos ψ/L]] u` (m/s, rad/s) for a
    /// wanted hand velocity `u` (m/s).
    #[inline]
    pub fn unicycle_input(&self, heading: f64, hand_velocity: &Vector2<f64>) -> Input<2> {
        let (v, w) = unicycle_input(
            self.offset,
            &SinCos::of(heading),
            [hand_velocity[0], hand_velocity[1]],
        );
        Input::<2>::new(v, w)
    }
}

/// `(v, ω) = T(ψ)⁻¹ u = (cos ψ u1 + sin ψ u2, (cos ψ u2 − sin ψ u1)/L)` (m/s, rad/s)
/// for hand offset `L` (m), heading `(sin ψ, cos ψ)` and hand velocity `u` (m/s).
#[inline(always)]
fn unicycle_input<R: Real>(offset: R, heading: &SinCos<R>, u: [R; 2]) -> (R, R) {
    let (s, c) = (heading.sin, heading.cos);
    (c * u[0] + s * u[1], (c * u[1] - s * u[0]) / offset)
}

/// A reference path for the hand point of each robot in a batch, written once for
/// every number type ([`Real`]) like a model.
pub trait HandReference: Send + Sync {
    /// Per-robot data, one value per lane (e.g. each robot's phase).
    type Params<R: Real>: Copy;
    /// The per-robot data of the robots `robots` (lane `l` holds `robots[l]`).
    fn params<R: Real>(&self, robots: &[usize]) -> Self::Params<R>;
    /// Wanted hand position `z_d` (m) and velocity `ż_d` (m/s) of every lane at time
    /// `t` (s).
    fn eval<R: Real>(&self, params: &Self::Params<R>, t: f64) -> ([R; 2], [R; 2]);
    /// Wanted hand position `z_d` (m) and velocity `ż_d` (m/s) of robot `robot` at
    /// time `t` (s).
    fn reference(&self, robot: usize, t: f64) -> (Vector2<f64>, Vector2<f64>) {
        let (z, z_dot) = self.eval(&self.params::<f64>(&[robot]), t);
        (Vector2::from(z), Vector2::from(z_dot))
    }
}

/// The reference speed (size × rate, m/s) must be finite, else the rate is named.
fn speed_is_finite(name: &'static str, rate: f64, speed: f64) -> Result<()> {
    if speed.is_finite() {
        Ok(())
    } else {
        Err(crate::Error::Invalid {
            name,
            value: rate,
            rule: format!(
                "makes the reference speed (size × {name}) = {speed}, which must be finite"
            ),
        })
    }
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
    first_robot: usize,
}

impl CircleReference {
    /// A circle reference; `radius` > 0 (a [`check::length`], at most `2^511` m),
    /// `angular_rate` finite with `radius · angular_rate` finite, `robots` ≥ 1.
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
        let radius = check::positive("radius", radius)?;
        check::length("radius", radius)?;
        let angular_rate = check::finite("angular_rate", angular_rate)?;
        speed_is_finite("angular_rate", angular_rate, radius * angular_rate)?;
        Ok(Self {
            center,
            radius,
            angular_rate,
            robots,
            first_robot: 0,
        })
    }
    /// Phase `φ_n = 2π (first_robot + n) / robots` of robot `n` of the batch, rad.
    #[inline]
    pub fn phase(&self, robot: usize) -> f64 {
        TAU * self.first_robot.saturating_add(robot) as f64 / self.robots as f64
    }
    /// The same reference for a batch whose robot 0 is robot `first_robot` of the
    /// formation: robot `n` of the batch then gets the phase of robot
    /// `first_robot + n`, so a slice of a formation rolled out on its own (one chunk
    /// of a distributed rollout) tracks exactly what it tracks in the whole batch.
    pub fn with_first_robot(mut self, first_robot: usize) -> Self {
        self.first_robot = first_robot;
        self
    }
    /// Index in the formation of the batch's robot 0 (0 unless set by
    /// [`with_first_robot`](Self::with_first_robot)).
    pub fn first_robot(&self) -> usize {
        self.first_robot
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
    /// The phase `φ_n` of each lane's robot, rad.
    type Params<R: Real> = R;

    #[inline(always)]
    fn params<R: Real>(&self, robots: &[usize]) -> R {
        R::from_fn(|l| self.phase(robots[l]))
    }
    #[inline(always)]
    fn eval<R: Real>(&self, phase: &R, t: f64) -> ([R; 2], [R; 2]) {
        let (s, c) = (*phase + self.angular_rate * t).sin_cos();
        let r = self.radius;
        let speed = -r * self.angular_rate;
        (
            [c * r + self.center[0], s * r + self.center[1]],
            [s * speed, c * (r * self.angular_rate)],
        )
    }
}

/// A figure-eight (lemniscate of Gerono) for the hand point:
/// `z_d(t) = c + (a sin θ, h sin 2θ)`, `θ = Ω t + φ_n`, `φ_n = 2π n / robots`, with
/// `ż_d = (a Ω cos θ, 2 h Ω cos 2θ)` — a reference that turns both ways, for tracking
/// demonstrations of notes §8.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FigureEightReference {
    center: Vector2<f64>,
    half_width: f64,
    half_height: f64,
    angular_rate: f64,
    robots: usize,
    first_robot: usize,
}

impl FigureEightReference {
    /// A figure eight about `center` (m) spanning `±half_width` `a` in x and
    /// `±half_height` `h` in y (m, > 0), its parameter advancing at `angular_rate` `Ω`
    /// (rad/s, finite; one lap takes `2π/|Ω|` s), robot `n` of `robots` (≥ 1) starting at
    /// phase `2π n / robots`.
    ///
    /// # Errors
    /// A typed [`Error`](crate::Error) naming the bad parameter.
    pub fn new(
        center: Vector2<f64>,
        half_width: f64,
        half_height: f64,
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
        let half_width = check::positive("half_width", half_width)?;
        check::length("half_width", half_width)?;
        let half_height = check::positive("half_height", half_height)?;
        check::length("half_height", half_height)?;
        let angular_rate = check::finite("angular_rate", angular_rate)?;
        speed_is_finite(
            "angular_rate",
            angular_rate,
            half_width.max(2.0 * half_height) * angular_rate,
        )?;
        Ok(Self {
            center,
            half_width,
            half_height,
            angular_rate,
            robots,
            first_robot: 0,
        })
    }
    /// Phase `φ_n = 2π (first_robot + n) / robots` of robot `n` of the batch, rad.
    #[inline]
    pub fn phase(&self, robot: usize) -> f64 {
        TAU * self.first_robot.saturating_add(robot) as f64 / self.robots as f64
    }
    /// The same reference for a batch whose robot 0 is robot `first_robot` of the
    /// formation: robot `n` of the batch then gets the phase of robot
    /// `first_robot + n`, so a slice of a formation rolled out on its own (one chunk
    /// of a distributed rollout) tracks exactly what it tracks in the whole batch.
    pub fn with_first_robot(mut self, first_robot: usize) -> Self {
        self.first_robot = first_robot;
        self
    }
    /// Index in the formation of the batch's robot 0 (0 unless set by
    /// [`with_first_robot`](Self::with_first_robot)).
    pub fn first_robot(&self) -> usize {
        self.first_robot
    }
    /// Centre, m.
    pub fn center(&self) -> Vector2<f64> {
        self.center
    }
    /// Half the x extent `a`, m.
    pub fn half_width(&self) -> f64 {
        self.half_width
    }
    /// Half the y extent `h`, m.
    pub fn half_height(&self) -> f64 {
        self.half_height
    }
    /// Rate `Ω` of the curve parameter, rad/s.
    pub fn angular_rate(&self) -> f64 {
        self.angular_rate
    }
    /// Number of robots the phases are spread over.
    pub fn robots(&self) -> usize {
        self.robots
    }
}

impl HandReference for FigureEightReference {
    /// The phase `φ_n` of each lane's robot, rad.
    type Params<R: Real> = R;

    #[inline(always)]
    fn params<R: Real>(&self, robots: &[usize]) -> R {
        R::from_fn(|l| self.phase(robots[l]))
    }
    /// `sin 2θ, cos 2θ` by the double-angle identities from `sin θ, cos θ`.
    #[inline(always)]
    fn eval<R: Real>(&self, phase: &R, t: f64) -> ([R; 2], [R; 2]) {
        let (s1, c1) = (*phase + self.angular_rate * t).sin_cos();
        let s2 = s1 * c1 * 2.0;
        let c2 = (c1 - s1) * (c1 + s1);
        let (a, h, w) = (self.half_width, self.half_height, self.angular_rate);
        (
            [s1 * a + self.center[0], s2 * h + self.center[1]],
            [c1 * (a * w), c2 * (2.0 * h * w)],
        )
    }
}

/// The feedback-linearised unicycle as a plant (notes §8): state `(x, y, ψ)` (m, m,
/// rad), input the hand velocity `u` (m/s), applied through `(v, ω) = T(ψ)⁻¹ u`, so
/// that the hand obeys `ż = u` exactly and `ψ̇` follows
/// [`HandPoint::heading_rate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPointUnicycle {
    hand: HandPoint,
}

impl HandPointUnicycle {
    /// The linearised plant of `hand`.
    pub fn new(hand: HandPoint) -> Self {
        Self { hand }
    }
    /// The hand point.
    pub fn hand(&self) -> &HandPoint {
        &self.hand
    }
}

impl Dynamics<3, 2> for HandPointUnicycle {
    const STATE_NAMES: &'static [&'static str] = &["x", "y", "psi"];
    const STATE_UNITS: &'static [&'static str] = &["m", "m", "rad"];
    const INPUT_NAMES: &'static [&'static str] = &["u_1", "u_2"];
    const INPUT_UNITS: &'static [&'static str] = &["m/s", "m/s"];
    /// The hand offset `L` of each lane, m.
    type Params<'a, R: Real> = R;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> R {
        g.get(|m| m.hand.offset)
    }
    /// The unicycle driven by `(v, ω) = T(ψ)⁻¹ u`.
    #[inline(always)]
    fn eval<R: Real>(offset: &R, _: &[R; 3], u: &[R; 2], heading: &SinCos<R>) -> [R; 3] {
        let (v, w) = unicycle_input(*offset, heading, *u);
        [v * heading.cos, v * heading.sin, w]
    }
}

/// Hand-point tracker `u = ż_d + K (z_d − z)`, `(v, ω) = T(ψ)⁻¹ u` (notes §8): the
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

impl<Ref: HandReference> Controller<3, 2> for HandTracker<Ref> {
    type Params<'a, R: Real>
        = Ref::Params<R>
    where
        Self: 'a;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<R: Real>(&self, robots: &[usize]) -> Ref::Params<R> {
        self.reference.params(robots)
    }
    /// `u = ż_d + K (z_d − z)`, `(v, ω) = T(ψ)⁻¹ u`.
    #[inline(always)]
    fn eval<R: Real>(&self, p: &Ref::Params<R>, t: f64, x: &[R; 3], heading: &SinCos<R>) -> [R; 2] {
        let (zd, zd_dot) = self.reference.eval(p, t);
        let l = self.hand.offset;
        let z = [x[0] + heading.cos * l, x[1] + heading.sin * l];
        let u = [
            zd_dot[0] + (zd[0] - z[0]) * self.gain[0],
            zd_dot[1] + (zd[1] - z[1]) * self.gain[1],
        ];
        let (v, w) = unicycle_input(R::splat(l), heading, u);
        [v, w]
    }
    /// The larger per-axis gain `K` (1/s): the hand error decays as `exp(−K t)`.
    fn closed_loop_rate(&self) -> Option<f64> {
        Some(self.gain[0].max(self.gain[1]))
    }
}
