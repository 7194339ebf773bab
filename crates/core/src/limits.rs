//! Command limiting: velocity, acceleration and jerk limits on the body velocity
//! `(v, ω)` (m/s, rad/s), and wheel-speed desaturation that keeps the curvature.
//!
//! # Semantics (those of ROS 2's `diff_drive_controller`)
//!
//! Each axis (`v` and `ω`) is limited on its own by an [`AxisLimits`], step by step,
//! from the two previous *limited* commands `u₀` (last step) and `u₁` (the one
//! before), in the order of ROS 2's speed limiter (`control_toolbox::RateLimiter`):
//!
//! 1. **jerk**: when the request `u` would change the acceleration in the direction
//!    it moves (`(Δu − Δu₀)(u − u₀) > 0` with `Δu = u − u₀`, `Δu₀ = u₀ − u₁`), the
//!    change of `Δu` is clamped to `±j_max dt²`. Letting the acceleration fall back
//!    toward zero at once is what keeps a jerk-limited loop from oscillating (ROS
//!    `control_toolbox` issue 240).
//! 2. **acceleration**: `u − u₀` is clamped to `[−a⁻ dt, a⁺ dt]`, where, for
//!    `u₀ > 0` (moving forwards), `a⁺` is the acceleration limit and `a⁻` the
//!    deceleration limit; for `u₀ < 0` (moving backwards) they are the reverse
//!    deceleration and the reverse acceleration limits; for `u₀ = 0`, the forward
//!    acceleration and the reverse acceleration limits.
//! 3. **velocity**: `u` is clamped to `[u_min, u_max]`.
//!
//! All limits here are magnitudes (`≥ 0`) in SI units; ROS gives the deceleration
//! and the reverse acceleration as negative numbers (`max_deceleration`,
//! `max_acceleration_reverse`): the same limits with the sign dropped. An infinite
//! limit is no limit.
//!
//! # Wheel-speed desaturation
//!
//! A command `(v, ω)` within both axes' limits can still ask a wheel for more than
//! its motor gives. [`desaturate`] scales `v` and `ω` by the same factor
//! `s = ω_max / max(|ω_r|, |ω_l|) ≤ 1` so that the faster wheel turns at `ω_max`:
//! the curvature `ω/v` (the path) is kept and only the speed along it drops (what
//! ros2_controllers issue 470 asks of `diff_drive_controller`). [`CommandLimiter`]
//! applies it after the axis limits, as the last stage: the wheel limit is a hard
//! one, so when it acts it may cut the speed by more than the deceleration limit
//! allows in one step.
//!
//! Between a controller and a model in a closed-loop simulation, call
//! [`CommandLimiter::limit`] on each step's batch of commands before holding them
//! over the step; for [`rollout_policy`](crate::policy::rollout_policy), wrap the
//! controller's [`Policy`] in [`Limited`], which does exactly that.

use crate::calibration::WheelCalibration;
use crate::error::{Error, Result};
use crate::policy::Policy;

/// A limit magnitude: not NaN, `> 0`, `+∞` for none.
fn limit_magnitude(name: &'static str, value: f64) -> Result<f64> {
    if value.is_nan() {
        return Err(Error::NotFinite { name, value });
    }
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::Invalid {
            name,
            value,
            rule: "must be > 0 (f64::INFINITY for no limit)".into(),
        })
    }
}

/// Velocity, acceleration and jerk limits of one axis of the command (the forward
/// speed `v` in m/s, m/s², m/s³, or the turn rate `ω` in rad/s, rad/s², rad/s³),
/// with the semantics of ROS 2's speed limiter (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisLimits {
    min_velocity: f64,
    max_velocity: f64,
    max_acceleration: f64,
    max_deceleration: f64,
    max_acceleration_reverse: f64,
    max_deceleration_reverse: f64,
    max_jerk: f64,
}

impl Default for AxisLimits {
    fn default() -> Self {
        Self::unlimited()
    }
}

impl AxisLimits {
    /// No limit at all: [`limit`](Self::limit) returns the request.
    pub fn unlimited() -> Self {
        Self {
            min_velocity: f64::NEG_INFINITY,
            max_velocity: f64::INFINITY,
            max_acceleration: f64::INFINITY,
            max_deceleration: f64::INFINITY,
            max_acceleration_reverse: f64::INFINITY,
            max_deceleration_reverse: f64::INFINITY,
            max_jerk: f64::INFINITY,
        }
    }

    /// Limit the velocity to `[min_velocity, max_velocity]` (units of the axis;
    /// `min_velocity ≤ 0 ≤ max_velocity`, infinities allowed).
    ///
    /// # Errors
    /// [`Error::NotFinite`] for NaN; [`Error::Invalid`] naming `min_velocity` when it
    /// is positive or `max_velocity` when it is negative.
    pub fn with_velocity(mut self, min_velocity: f64, max_velocity: f64) -> Result<Self> {
        for (name, value) in [
            ("min_velocity", min_velocity),
            ("max_velocity", max_velocity),
        ] {
            if value.is_nan() {
                return Err(Error::NotFinite { name, value });
            }
        }
        if min_velocity > 0.0 {
            return Err(Error::Invalid {
                name: "min_velocity",
                value: min_velocity,
                rule: "must be <= 0 (standing still must be allowed)".into(),
            });
        }
        if max_velocity < 0.0 {
            return Err(Error::Invalid {
                name: "max_velocity",
                value: max_velocity,
                rule: "must be >= 0 (standing still must be allowed)".into(),
            });
        }
        self.min_velocity = min_velocity;
        self.max_velocity = max_velocity;
        Ok(self)
    }

    /// Limit the acceleration (speeding up, `> 0`) and the deceleration (slowing
    /// down, `> 0`, a magnitude), both ways: this sets the reverse limits to the
    /// same values (override them with
    /// [`with_reverse_acceleration`](Self::with_reverse_acceleration)). Units of the
    /// axis per second; `f64::INFINITY` for none.
    ///
    /// # Errors
    /// [`Error::NotFinite`] for NaN, [`Error::Invalid`] for a limit `≤ 0`, naming it.
    pub fn with_acceleration(
        mut self,
        max_acceleration: f64,
        max_deceleration: f64,
    ) -> Result<Self> {
        self.max_acceleration = limit_magnitude("max_acceleration", max_acceleration)?;
        self.max_deceleration = limit_magnitude("max_deceleration", max_deceleration)?;
        self.max_acceleration_reverse = self.max_acceleration;
        self.max_deceleration_reverse = self.max_deceleration;
        Ok(self)
    }

    /// Limit the acceleration and deceleration while moving backwards (`u₀ < 0`;
    /// magnitudes `> 0`, units of the axis per second): speeding up backwards by
    /// at most `max_acceleration_reverse`, slowing down by at most
    /// `max_deceleration_reverse`.
    ///
    /// # Errors
    /// [`Error::NotFinite`] for NaN, [`Error::Invalid`] for a limit `≤ 0`, naming it.
    pub fn with_reverse_acceleration(
        mut self,
        max_acceleration_reverse: f64,
        max_deceleration_reverse: f64,
    ) -> Result<Self> {
        self.max_acceleration_reverse =
            limit_magnitude("max_acceleration_reverse", max_acceleration_reverse)?;
        self.max_deceleration_reverse =
            limit_magnitude("max_deceleration_reverse", max_deceleration_reverse)?;
        Ok(self)
    }

    /// Limit the jerk (the rate of change of acceleration) to `max_jerk` (`> 0`,
    /// units of the axis per second squared) while the acceleration grows in the
    /// direction of the change (see the [module docs](self)).
    ///
    /// # Errors
    /// [`Error::NotFinite`] for NaN, [`Error::Invalid`] for `max_jerk ≤ 0`.
    pub fn with_jerk(mut self, max_jerk: f64) -> Result<Self> {
        self.max_jerk = limit_magnitude("max_jerk", max_jerk)?;
        Ok(self)
    }

    /// Lowest velocity, units of the axis.
    pub fn min_velocity(&self) -> f64 {
        self.min_velocity
    }
    /// Highest velocity, units of the axis.
    pub fn max_velocity(&self) -> f64 {
        self.max_velocity
    }
    /// Forward acceleration limit (speeding up while `u₀ ≥ 0`), units per second.
    pub fn max_acceleration(&self) -> f64 {
        self.max_acceleration
    }
    /// Forward deceleration limit (slowing down while `u₀ > 0`), units per second.
    pub fn max_deceleration(&self) -> f64 {
        self.max_deceleration
    }
    /// Reverse acceleration limit (speeding up backwards while `u₀ ≤ 0`), units per
    /// second.
    pub fn max_acceleration_reverse(&self) -> f64 {
        self.max_acceleration_reverse
    }
    /// Reverse deceleration limit (slowing down while `u₀ < 0`), units per second.
    pub fn max_deceleration_reverse(&self) -> f64 {
        self.max_deceleration_reverse
    }
    /// Jerk limit, units per second squared.
    pub fn max_jerk(&self) -> f64 {
        self.max_jerk
    }

    /// The allowed change of the command over one step of `dt` (s) from `previous`
    /// `u₀`: `(lowest, highest)` of `u − u₀`, units of the axis.
    #[inline]
    pub fn change_bounds(&self, previous: f64, dt: f64) -> (f64, f64) {
        let (down, up) = if previous > 0.0 {
            (self.max_deceleration, self.max_acceleration)
        } else if previous < 0.0 {
            (self.max_acceleration_reverse, self.max_deceleration_reverse)
        } else {
            (self.max_acceleration_reverse, self.max_acceleration)
        };
        (-down * dt, up * dt)
    }

    /// The limited command for the request `request`, given the last two limited
    /// commands `previous` (`u₀`, one step ago) and `before` (`u₁`, two steps ago),
    /// over a step of `dt` seconds (see the [module docs](self) for the order).
    /// All values in the units of the axis; `dt > 0` is not checked here.
    ///
    /// ```
    /// use diffdrive_core::limits::AxisLimits;
    /// let v = AxisLimits::unlimited().with_velocity(-0.5, 1.0)?.with_acceleration(2.0, 4.0)?;
    /// assert_eq!(v.limit(1.0, 0.0, 0.0, 0.1), 0.2); // +2 m/s² from rest
    /// assert_eq!(v.limit(0.0, 0.8, 0.8, 0.1), 0.4); // −4 m/s² while moving forwards
    /// # Ok::<(), diffdrive_core::Error>(())
    /// ```
    #[inline]
    pub fn limit(&self, request: f64, previous: f64, before: f64, dt: f64) -> f64 {
        let mut u = request;
        if self.max_jerk.is_finite() {
            let change = u - previous;
            let last_change = previous - before;
            if (change - last_change) * change > 0.0 {
                let most = self.max_jerk * dt * dt;
                u = previous + last_change + (change - last_change).clamp(-most, most);
            }
        }
        let (lo, hi) = self.change_bounds(previous, dt);
        u = previous + (u - previous).clamp(lo, hi);
        u.clamp(self.min_velocity, self.max_velocity)
    }
}

/// `command` `(v, ω)` (m/s, rad/s) scaled by one factor `s ≤ 1` so that neither
/// wheel of `calibration` turns faster than `max_wheel_speed` (rad/s), keeping the
/// curvature (see the [module docs](self#wheel-speed-desaturation)). Returns the
/// scaled command and `s` (1 when no wheel is too fast). `max_wheel_speed` must be
/// positive (not checked here; [`CommandLimiter::with_wheel_limit`] checks it).
///
/// ```
/// use diffdrive_core::calibration::WheelCalibration;
/// use diffdrive_core::limits::desaturate;
/// let wheels = WheelCalibration::new(0.05, 0.05, 0.2)?;
/// // v = 1 m/s, ω = 2 rad/s: the right wheel at (1 + 0.4)/0.05 = 28 rad/s.
/// let ([v, w], s) = desaturate(&wheels, 20.0, [1.0, 2.0]);
/// assert!((s - 20.0 / 28.0).abs() < 1e-15 && (w / v - 2.0).abs() < 1e-15);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
#[inline]
pub fn desaturate(
    calibration: &WheelCalibration,
    max_wheel_speed: f64,
    command: [f64; 2],
) -> ([f64; 2], f64) {
    let (right, left) = calibration.wheel_speeds(command[0], command[1]);
    let fastest = right.abs().max(left.abs());
    if fastest > max_wheel_speed {
        let s = max_wheel_speed / fastest;
        ([command[0] * s, command[1] * s], s)
    } else {
        (command, 1.0)
    }
}

/// The wheel-speed limit of a [`CommandLimiter`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct WheelLimit {
    calibration: WheelCalibration,
    max_wheel_speed: f64,
}

/// Limits on the commands `(v, ω)` (m/s, rad/s) of a batch of robots, each with its
/// own history of the last two limited commands: [`AxisLimits`] for `v` and for
/// `ω`, then optionally wheel-speed desaturation (see the [module docs](self)).
///
/// ```
/// use diffdrive_core::limits::{AxisLimits, CommandLimiter};
/// let v = AxisLimits::unlimited().with_velocity(-1.0, 1.0)?.with_acceleration(1.0, 2.0)?;
/// let w = AxisLimits::unlimited().with_velocity(-2.0, 2.0)?;
/// let mut limiter = CommandLimiter::new(v, w, 2)?;
/// let mut commands = [[5.0, 0.5], [-5.0, -3.0]];
/// limiter.limit(&mut commands, 0.1)?;
/// assert_eq!(commands, [[0.1, 0.5], [-0.1, -2.0]]);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CommandLimiter {
    linear: AxisLimits,
    angular: AxisLimits,
    wheels: Option<WheelLimit>,
    /// Per robot: `[previous, before]` limited commands `(v, ω)`.
    history: Vec<[[f64; 2]; 2]>,
}

impl CommandLimiter {
    /// A limiter for `robots` robots (at least one) with limits `linear` on `v`
    /// (m/s, m/s², m/s³) and `angular` on `ω` (rad/s, rad/s², rad/s³), every robot
    /// starting at rest (its previous commands zero).
    ///
    /// # Errors
    /// [`Error::Shape`] naming `robots` when it is zero.
    pub fn new(linear: AxisLimits, angular: AxisLimits, robots: usize) -> Result<Self> {
        if robots == 0 {
            return Err(Error::Shape {
                name: "robots",
                expected: "at least 1 robot".into(),
                got: "0".into(),
            });
        }
        Ok(Self {
            linear,
            angular,
            wheels: None,
            history: vec![[[0.0; 2]; 2]; robots],
        })
    }

    /// Also keep each wheel of `calibration` at or below `max_wheel_speed` (rad/s,
    /// positive) by [`desaturate`], after the axis limits.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::Invalid`] naming `max_wheel_speed` when it is
    /// NaN or `≤ 0`.
    pub fn with_wheel_limit(
        mut self,
        calibration: WheelCalibration,
        max_wheel_speed: f64,
    ) -> Result<Self> {
        let max_wheel_speed = limit_magnitude("max_wheel_speed", max_wheel_speed)?;
        self.wheels = Some(WheelLimit {
            calibration,
            max_wheel_speed,
        });
        Ok(self)
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.history.len()
    }

    /// The limits on `v`.
    pub fn linear(&self) -> &AxisLimits {
        &self.linear
    }

    /// The limits on `ω`.
    pub fn angular(&self) -> &AxisLimits {
        &self.angular
    }

    /// Each robot's last limited command `(v, ω)` (m/s, rad/s).
    pub fn previous(&self) -> Vec<[f64; 2]> {
        self.history.iter().map(|h| h[0]).collect()
    }

    /// Set every robot's history as if it had been commanded `commands[i]` (m/s,
    /// rad/s) for the last two steps (e.g. the speeds it is moving at when the
    /// limiter takes over; zero is at rest).
    ///
    /// # Errors
    /// [`Error::Shape`] naming `commands` when its length is not the number of
    /// robots; [`Error::NotFinite`] naming `commands`.
    pub fn reset(&mut self, commands: &[[f64; 2]]) -> Result<()> {
        self.check_commands(commands)?;
        for (h, c) in self.history.iter_mut().zip(commands) {
            *h = [*c, *c];
        }
        Ok(())
    }

    /// Set every robot's history: `previous[i]` was its last limited command and
    /// `before[i]` the one before (m/s, rad/s).
    ///
    /// # Errors
    /// [`Error::Shape`] or [`Error::NotFinite`] naming `previous` or `before`.
    pub fn set_history(&mut self, previous: &[[f64; 2]], before: &[[f64; 2]]) -> Result<()> {
        self.check_named("previous", previous)?;
        self.check_named("before", before)?;
        for ((h, p), b) in self.history.iter_mut().zip(previous).zip(before) {
            *h = [*p, *b];
        }
        Ok(())
    }

    /// Each robot's command before its last one `(v, ω)` (m/s, rad/s).
    pub fn before(&self) -> Vec<[f64; 2]> {
        self.history.iter().map(|h| h[1]).collect()
    }

    fn check_commands(&self, commands: &[[f64; 2]]) -> Result<()> {
        self.check_named("commands", commands)
    }

    fn check_named(&self, name: &'static str, commands: &[[f64; 2]]) -> Result<()> {
        if commands.len() != self.robots() {
            return Err(Error::Shape {
                name,
                expected: format!("({}, 2), one per robot", self.robots()),
                got: format!("({}, 2)", commands.len()),
            });
        }
        for c in commands {
            for &x in c {
                if !x.is_finite() {
                    return Err(Error::NotFinite { name, value: x });
                }
            }
        }
        Ok(())
    }

    /// Limit each robot's requested command `(v, ω)` (m/s, rad/s) in place, for a
    /// step of `dt` seconds, and remember the results as the robots' new previous
    /// commands. Nothing changes when an argument is rejected.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `dt`; [`Error::Shape`]
    /// naming `commands` when its length is not the number of robots;
    /// [`Error::NotFinite`] naming `commands`.
    pub fn limit(&mut self, commands: &mut [[f64; 2]], dt: f64) -> Result<()> {
        let dt = crate::error::check::time_step(dt)?;
        self.check_commands(commands)?;
        for (c, h) in commands.iter_mut().zip(self.history.iter_mut()) {
            let [previous, before] = *h;
            let mut out = [
                self.linear.limit(c[0], previous[0], before[0], dt),
                self.angular.limit(c[1], previous[1], before[1], dt),
            ];
            if let Some(w) = &self.wheels {
                out = desaturate(&w.calibration, w.max_wheel_speed, out).0;
            }
            *c = out;
            *h = [out, previous];
        }
        Ok(())
    }
}

/// A [`Policy`] whose commands `(v, ω)` (m/s, rad/s) pass through a
/// [`CommandLimiter`]: at each call the inner policy writes its commands, then the
/// limiter limits them in place over one control period, so that a closed-loop
/// [`rollout_policy`](crate::policy::rollout_policy) of a `(v, ω)`-driven model
/// (e.g. [`Unicycle`](crate::kinematics::Unicycle)) sees the limited commands.
///
/// `period` (s) is the time between two calls: `control_period · dt` of the
/// rollout's [`Batch`](crate::rollout::Batch).
///
/// ```
/// use diffdrive_core::kinematics::Unicycle;
/// use diffdrive_core::limits::{AxisLimits, CommandLimiter, Limited};
/// use diffdrive_core::policy::rollout_policy;
/// use diffdrive_core::rollout::{Batch, InitialStates, Output};
/// use diffdrive_core::Exact;
/// // A policy that asks for 2 m/s at once; the limiter allows 1 m/s².
/// let jump = |_: f64, _: &[f64], u: &mut [f64]| {
///     u.copy_from_slice(&[2.0, 0.0]);
///     Ok(())
/// };
/// let v = AxisLimits::unlimited().with_acceleration(1.0, 1.0)?;
/// let limiter = CommandLimiter::new(v, AxisLimits::unlimited(), 1)?;
/// let mut policy = Limited::new(jump, limiter, 0.1)?;
/// let batch = Batch::new(1, 10, 0.1, Output::Final)?;
/// let mut out = [0.0; 3];
/// let mut applied = [0.0; 2];
/// rollout_policy(Exact, &[Unicycle], &mut policy, InitialStates::new(&[0.0; 3], 1),
///                &batch, &mut out, Some(&mut applied))?;
/// assert!((applied[0] - 1.0).abs() < 1e-12); // 10 steps of 0.1 m/s
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Limited<P> {
    policy: P,
    limiter: CommandLimiter,
    period: f64,
    commands: Vec<[f64; 2]>,
}

impl<P: Policy> Limited<P> {
    /// `policy` followed by `limiter`, called every `period` seconds (> 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `period`.
    pub fn new(policy: P, limiter: CommandLimiter, period: f64) -> Result<Self> {
        let period = crate::error::check::positive("period", period)?;
        let robots = limiter.robots();
        Ok(Self {
            policy,
            limiter,
            period,
            commands: vec![[0.0; 2]; robots],
        })
    }

    /// The limiter (with each robot's last limited command).
    pub fn limiter(&self) -> &CommandLimiter {
        &self.limiter
    }

    /// The inner policy and the limiter, taken apart.
    pub fn into_parts(self) -> (P, CommandLimiter) {
        (self.policy, self.limiter)
    }
}

impl<P: Policy> Policy for Limited<P> {
    /// The inner policy's commands `(v, ω)`, limited.
    ///
    /// # Errors
    /// The inner policy's errors; [`Error::Shape`] naming `controls` unless they are
    /// `(robots, 2)` for the limiter's number of robots; the limiter's errors (e.g.
    /// [`Error::NotFinite`] naming `commands` for a non-finite command).
    fn control(&mut self, t: f64, states: &[f64], controls: &mut [f64]) -> Result<()> {
        self.policy.control(t, states, controls)?;
        if controls.len() != 2 * self.limiter.robots() {
            return Err(Error::Shape {
                name: "controls",
                expected: format!(
                    "({}, 2): (v, ω) for each robot of the limiter",
                    self.limiter.robots()
                ),
                got: format!("{} values", controls.len()),
            });
        }
        for (c, u) in self.commands.iter_mut().zip(controls.chunks_exact(2)) {
            *c = [u[0], u[1]];
        }
        self.limiter.limit(&mut self.commands, self.period)?;
        for (c, u) in self.commands.iter().zip(controls.chunks_exact_mut(2)) {
            u.copy_from_slice(c);
        }
        Ok(())
    }
}
