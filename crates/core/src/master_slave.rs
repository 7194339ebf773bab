//! Master-slave wheels: the notes' exercise of §7 answered (see
//! [models](crate::models), §7).
//!
//! The notes (§7, "Linear Kinematics") slave the left motor to the right one,
//! `e_l = α e_r` with `α ∈ [−1, 1]`, and ask: *describe how to reduce the order of the
//! kinematics by configuring right and left wheels in a master-slave configuration.*
//!
//! # Answer
//!
//! With identical motors `ω̇_w = −k2 ω_w + k1 e_w` (notes eq. (8)) and decoupled wheels,
//! `e_l = α e_r` gives `ω_l(t) = α ω_r(t)` for all `t` once it holds initially (the
//! left wheel solves the same linear ODE with an input scaled by α), and in steady
//! state for any wheel coupling. Then eq. (13)–(14) give
//!
//! ```text
//! v = r ω_r (1 + α)/2,     ω = r ω_r (1 − α)/(2b),     v/ω = ρ = b (1 + α)/(1 − α)
//! ```
//!
//! so the ratio of linear to angular speed is fixed by α alone: whatever `e_r(t)` does,
//! the robot stays on **one circle of radius ρ** (a straight line at `α = 1`, a spin
//! in place at `α = −1`), tangent to its initial heading. The two-input, three-state
//! nonlinear kinematics (10)–(12) collapse to one input `e_r` and one configuration
//! coordinate, the arc length `s` travelled along that fixed circle, with `ṡ = v`:
//!
//! ```text
//! ṡ   = (r (1 + α)/2) ω_r
//! ω̇_r = −k2 ω_r + k1 e_r              ⇒   s(s)/e_r(s) = (r (1 + α)/2) · k1 / (s (s + k2))
//! ```
//!
//! This is linear (and time-invariant), so the tools of linear control apply to it —
//! the "trick" of notes §7. The pose is recovered from the right wheel's angle
//! `θ_r = ∫ω_r dt` alone ([`MasterSlave::pose_after`]). The price, and why the
//! notes call the trick "not as useful" as §8: α is fixed, so the robot can only move
//! along one circle; steering means changing α, which leaves the linear model.
//!
//! With coupled wheels (`J ≠ M b²`, notes §5) the sum and difference wheel modes
//! have different time constants, so `ω_l = α ω_r` holds only in steady state; the
//! steady path radius is still ρ (tested against the full coupled model).
//!
//! [`MasterSlave`] holds α and the wheel geometry; [`MasterSlaveDrive`] adds the motor
//! constants `k1`, `k2` and is the reduced model as a [`Dynamics<2, 1>`] with state
//! `(s, ω_r)` (m, rad/s) and input `e_r` (V).

use nalgebra::{Matrix2, Vector2};

use crate::error::{Result, check};
use crate::integrate::{Dynamics, ExactStep, Input, State};
use crate::kinematics::{Unicycle, WheelGeometry};
use crate::lanes::{Gather, Real, SinCos};
use crate::motor::DcMotor;

/// The master-slave wheel configuration `e_l = α e_r` (notes §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MasterSlave {
    ratio: f64,
    geometry: WheelGeometry,
}

impl MasterSlave {
    /// A configuration with slave ratio `ratio` `α = e_l/e_r ∈ [−1, 1]` (dimensionless)
    /// on wheels of `geometry` (radius `r`, half track `b`).
    ///
    /// # Errors
    /// [`Error::OutOfRange`](crate::Error::OutOfRange) (or
    /// [`Error::NotFinite`](crate::Error::NotFinite)) naming `"ratio"`;
    /// [`Error::Invalid`](crate::Error::Invalid) naming the most extreme of `ratio`,
    /// `geometry.wheel_radius` and `geometry.half_track` when the heading rate per
    /// right-wheel speed `r (1 − α)/(2b)` (rad/rad) overflows, or underflows to 0
    /// while `α < 1` (the robot would not turn although it should).
    pub fn new(ratio: f64, geometry: WheelGeometry) -> Result<Self> {
        let ratio = check::in_range("ratio", ratio, -1.0, 1.0)?;
        let (r, b) = (geometry.wheel_radius(), geometry.half_track());
        let inputs = [
            ("ratio", ratio),
            ("geometry.wheel_radius", r),
            ("geometry.half_track", b),
        ];
        let turn = 0.5 * r * (1.0 - ratio) / b;
        let formula = "0.5 · geometry.wheel_radius · (1 − ratio) / geometry.half_track";
        if ratio < 1.0 {
            check::derived_positive("heading rate per wheel speed", formula, turn, &inputs)?;
        } else {
            check::derived_finite("heading rate per wheel speed", formula, turn, &inputs)?;
        }
        Ok(Self { ratio, geometry })
    }
    /// Slave ratio `α = e_l/e_r`, dimensionless.
    pub fn ratio(&self) -> f64 {
        self.ratio
    }
    /// Wheel geometry `(r, b)`.
    pub fn geometry(&self) -> &WheelGeometry {
        &self.geometry
    }
    /// The slave (left) voltage `e_l = α e_r`, V, for the master (right) voltage `e_r`, V.
    #[inline]
    pub fn left_voltage(&self, right_voltage: f64) -> f64 {
        self.ratio * right_voltage
    }
    /// Radius `ρ = b (1 + α)/(1 − α)` (m) of the circle the robot runs on in steady
    /// state. It is `f64::INFINITY` at `α = 1` (a straight line) and `0` at `α = −1`
    /// (a spin in place). The centre lies to the left of the heading when the right
    /// wheel turns forward (`ω_r > 0`), to the right when it turns backward.
    ///
    /// ```
    /// use diffdrive_core::kinematics::WheelGeometry;
    /// use diffdrive_core::master_slave::MasterSlave;
    /// let g = WheelGeometry::new(0.03, 0.06)?;
    /// // e_l = e_r / 3: ρ = b (4/3)/(2/3) = 2b.
    /// let ms = MasterSlave::new(1.0 / 3.0, g)?;
    /// assert!((ms.turning_radius() - 0.12).abs() < 1e-12);
    /// assert_eq!(MasterSlave::new(1.0, g)?.turning_radius(), f64::INFINITY);
    /// # Ok::<(), diffdrive_core::Error>(())
    /// ```
    pub fn turning_radius(&self) -> f64 {
        if self.ratio == 1.0 {
            f64::INFINITY
        } else {
            self.geometry.half_track() * (1.0 + self.ratio) / (1.0 - self.ratio)
        }
    }
    /// Arc speed `v = r ω_r (1 + α)/2` (m/s) at right wheel speed `ω_r` (rad/s), with
    /// `ω_l = α ω_r` (eq. (13)).
    #[inline]
    pub fn arc_speed(&self, right_speed: f64) -> f64 {
        0.5 * self.geometry.wheel_radius() * right_speed * (1.0 + self.ratio)
    }
    /// Heading rate `ω = r ω_r (1 − α)/(2b)` (rad/s) at right wheel speed `ω_r` (rad/s),
    /// with `ω_l = α ω_r` (eq. (14)).
    #[inline]
    pub fn angular_rate(&self, right_speed: f64) -> f64 {
        0.5 * self.geometry.wheel_radius() * right_speed * (1.0 - self.ratio)
            / self.geometry.half_track()
    }
    /// Arc length per radian of the right wheel, `r (1 + α)/2` (m/rad): the gain from
    /// `ω_r` to `ṡ`, and the static factor of the reduced transfer function.
    #[inline]
    pub fn arc_gain(&self) -> f64 {
        0.5 * self.geometry.wheel_radius() * (1.0 + self.ratio)
    }
    /// The pose `(x, y, ψ)` (m, m, rad) reached from `initial` after the right wheel
    /// has turned through `right_wheel_angle` `θ_r` (rad) with `ω_l = α ω_r`
    /// throughout: the arc of length `r (1 + α) θ_r / 2` and turn `r (1 − α) θ_r / (2b)`
    /// — whatever the time profile of `ω_r` (the order reduction above).
    pub fn pose_after(&self, initial: &State<3>, right_wheel_angle: f64) -> State<3> {
        // The unicycle arc depends only on v·t and ω·t, so an arc at the per-radian
        // speeds "held for θ_r seconds" is exactly this displacement.
        let per_radian = Input::<2>::new(self.arc_speed(1.0), self.angular_rate(1.0));
        Unicycle.exact_step(initial, &per_radian, right_wheel_angle)
    }
}

/// The reduced master-slave model (notes §7): state `(s, ω_r)` — arc length (m)
/// and right wheel speed (rad/s) — input `e_r` (V),
///
/// ```text
/// ṡ = (r (1 + α)/2) ω_r,    ω̇_r = −k2 ω_r + k1 e_r
/// ```
///
/// with the per-wheel motor constants `k1` (rad/(s²·V)) and `k2` (1/s) of notes
/// eq. (8) (for a robot, computed with the wheel's share of the robot in the load,
/// `J_L` of notes §2). Exact for identical decoupled wheels started with
/// `ω_l = α ω_r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MasterSlaveDrive {
    configuration: MasterSlave,
    input_gain: f64,
    decay_rate: f64,
}

impl MasterSlaveDrive {
    /// The reduced model of `configuration` with motor `input_gain` `k1`
    /// (rad/(s²·V), > 0) and `decay_rate` `k2` (1/s, > 0) (notes eq. (8), §7).
    ///
    /// # Errors
    /// [`Error::NotFinite`](crate::Error::NotFinite) or
    /// [`Error::NotPositive`](crate::Error::NotPositive) naming the parameter;
    /// [`Error::Invalid`](crate::Error::Invalid) naming the most extreme of
    /// `input_gain`, `decay_rate` and the configuration's wheel radius when the
    /// motor's steady gain `k1/k2` (rad/(s·V)) leaves `(0, ∞)`, or the transfer
    /// function's gain `r (1 + α) k1/2` (m/(s²·V)) or the steady arc speed per volt
    /// `r (1 + α) k1/(2 k2)` (m/(s·V)) overflows.
    pub fn new(configuration: MasterSlave, input_gain: f64, decay_rate: f64) -> Result<Self> {
        let k1 = check::positive("input_gain", input_gain)?;
        let k2 = check::positive("decay_rate", decay_rate)?;
        Self::validated(configuration, ("input_gain", k1), ("decay_rate", k2))
    }
    /// The reduced model with `motor`'s `k1` and total decay rate `k2 + β/J` (notes
    /// eq. (8); [`DcMotor::decay_rate`]), as
    /// [`try_from_motor`](Self::try_from_motor) for a motor whose gains are in range
    /// (every motor of physical size).
    ///
    /// # Panics
    /// Where [`try_from_motor`](Self::try_from_motor) returns an error, with its
    /// message.
    pub fn from_motor(configuration: MasterSlave, motor: &DcMotor) -> Self {
        Self::try_from_motor(configuration, motor)
            .unwrap_or_else(|e| panic!("MasterSlaveDrive::from_motor: {e}"))
    }
    /// The reduced model with `motor`'s `k1` and total decay rate `k2 + β/J` (notes
    /// eq. (8); [`DcMotor::decay_rate`]). For a robot, build `motor` with the wheel's
    /// load including the robot's share, `J_L = J_hub + J_wheel + M r²/2`
    /// ([`WheelAssembly::load_inertia`](crate::motor::WheelAssembly::load_inertia)):
    /// the decoupled per-wheel load of notes §5.
    ///
    /// # Errors
    /// As [`new`](Self::new), naming `motor.input_gain` or `motor.decay_rate`.
    pub fn try_from_motor(configuration: MasterSlave, motor: &DcMotor) -> Result<Self> {
        Self::validated(
            configuration,
            ("motor.input_gain", motor.k1()),
            ("motor.decay_rate", motor.decay_rate()),
        )
    }
    fn validated(
        configuration: MasterSlave,
        (k1_name, k1): (&'static str, f64),
        (k2_name, k2): (&'static str, f64),
    ) -> Result<Self> {
        let r = configuration.geometry.wheel_radius();
        let inputs = [
            (k1_name, k1),
            (k2_name, k2),
            ("configuration.geometry.wheel_radius", r),
        ];
        let gain = configuration.arc_gain();
        let steady = check::derived_positive(
            "steady gain k1/k2",
            "input_gain / decay_rate",
            k1 / k2,
            &inputs,
        )?;
        check::derived_finite(
            "transfer-function gain r (1 + α) k1/2",
            "arc_gain · input_gain",
            gain * k1,
            &inputs,
        )?;
        check::derived_finite(
            "steady arc speed per volt r (1 + α) k1/(2 k2)",
            "arc_gain · input_gain / decay_rate",
            gain * steady,
            &inputs,
        )?;
        Ok(Self {
            configuration,
            input_gain: k1,
            decay_rate: k2,
        })
    }
    /// The master-slave configuration (α, r, b).
    pub fn configuration(&self) -> &MasterSlave {
        &self.configuration
    }
    /// Motor input gain `k1`, rad/(s²·V).
    pub fn input_gain(&self) -> f64 {
        self.input_gain
    }
    /// Motor decay rate `k2` (inverse time constant), 1/s.
    pub fn decay_rate(&self) -> f64 {
        self.decay_rate
    }
    /// Coefficients `(numerator, denominator)` of `s(s)/e_r(s) = (r(1+α)/2) k1 /
    /// (s (s + k2))` in descending powers of the Laplace variable:
    /// `([r(1+α)k1/2], [1, k2, 0])` (m/V; the `scipy.signal` convention).
    pub fn transfer_function(&self) -> ([f64; 1], [f64; 3]) {
        (
            [self.configuration.arc_gain() * self.input_gain],
            [1.0, self.decay_rate, 0.0],
        )
    }
    /// State-space matrices `(A, B)` of `(ṡ, ω̇_r) = A (s, ω_r) + B e_r`:
    /// `A = [[0, r(1+α)/2], [0, −k2]]`, `B = (0, k1)`.
    pub fn state_matrices(&self) -> (Matrix2<f64>, Vector2<f64>) {
        (
            Matrix2::new(0.0, self.configuration.arc_gain(), 0.0, -self.decay_rate),
            Vector2::new(0.0, self.input_gain),
        )
    }
    /// Steady arc speed `r (1+α)/2 · (k1/k2) e_r` (m/s) at constant `e_r` (V).
    pub fn steady_arc_speed(&self, right_voltage: f64) -> f64 {
        self.configuration
            .arc_speed(self.input_gain / self.decay_rate * right_voltage)
    }
}

/// Per-lane constants of [`MasterSlaveDrive`]: `r (1 + α)/2` (m/rad), `k1`
/// (rad/(s²·V)) and `k2` (1/s).
#[derive(Debug, Clone, Copy)]
pub struct MasterSlaveParams<R> {
    arc_gain: R,
    input_gain: R,
    decay_rate: R,
}

impl Dynamics<2, 1> for MasterSlaveDrive {
    const STATE_NAMES: &'static [&'static str] = &["s", "omega_r"];
    const STATE_UNITS: &'static [&'static str] = &["m", "rad/s"];
    const INPUT_NAMES: &'static [&'static str] = &["e_r"];
    const INPUT_UNITS: &'static [&'static str] = &["V"];
    type Params<'a, R: Real> = MasterSlaveParams<R>;

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> MasterSlaveParams<R> {
        MasterSlaveParams {
            arc_gain: g.get(|m| m.configuration.arc_gain()),
            input_gain: g.get(|m| m.input_gain),
            decay_rate: g.get(|m| m.decay_rate),
        }
    }
    /// `(ṡ, ω̇_r) = (r (1 + α)/2 · ω_r, −k2 ω_r + k1 e_r)`.
    #[inline(always)]
    fn eval<R: Real>(p: &MasterSlaveParams<R>, x: &[R; 2], u: &[R; 1], _: &SinCos<R>) -> [R; 2] {
        [p.arc_gain * x[1], p.input_gain * u[0] - p.decay_rate * x[1]]
    }
    /// `k2` (1/s): the eigenvalues of `A` are `0` and `−k2`.
    fn fastest_rate(&self) -> Option<f64> {
        Some(self.decay_rate)
    }
}

impl ExactStep<2, 1> for MasterSlaveDrive {
    /// `(k1/k2, (1 − a)/k2, a)` of each lane ((rad/s)/V, s, 1), with
    /// `1 − a = −expm1(−k2 dt)`: the step's divisions, done once per block rather
    /// than in every step.
    type Coefficients<R: Real> = (R, R, R);

    #[inline(always)]
    fn exact_coefficients<R: Real>(p: &MasterSlaveParams<R>, dt: f64) -> (R, R, R) {
        let k2 = p.decay_rate;
        let one_minus_a = -(k2 * -dt).exp_m1();
        (
            p.input_gain / k2,
            one_minus_a / k2,
            R::splat(1.0) - one_minus_a,
        )
    }
    /// Zero-order-hold solution: with `a = exp(−k2 dt)`, `ω∞ = (k1/k2) e_r`,
    /// `ω_r ← ω∞ + (ω_r − ω∞) a` and `s ← s + (r(1+α)/2)(ω∞ dt + (ω_r − ω∞)(1 − a)/k2)`.
    #[inline(always)]
    fn exact<R: Real>(
        p: &MasterSlaveParams<R>,
        &(steady_gain, transient_gain, a): &(R, R, R),
        x: &[R; 2],
        u: &[R; 1],
        _: &SinCos<R>,
        dt: f64,
    ) -> [R; 2] {
        let steady = steady_gain * u[0];
        let transient = x[1] - steady;
        [
            x[0] + p.arc_gain * (steady * dt + transient * transient_gain),
            steady + transient * a,
        ]
    }
}
