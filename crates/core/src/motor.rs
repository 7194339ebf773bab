//! DC motor with gear head, and the wheel-assembly load inertia (notes §2; see
//! [models](crate::models)).
//!
//! The armature circuit `e = iR + e_emf` with `τ_m = K_i i` (eq. (3)),
//! `e_emf = K_s ω_m` (eq. (4)), a gear head `τ_L = k_g τ_m`, `ω_L = ω_m / k_g`
//! (eq. (1), (2)) and the inertia reflected to the output shaft
//! `J = J_L + k_g² J_m` (eq. (6)) give the first-order model of eq. (8),
//!
//! ```text
//! ω̇ = −k2 ω + k1 e,   k1 = k_g K_i / (R J),   k2 = k_g² K_i K_s / (R J),
//! ```
//!
//! with `ω` the output-shaft speed (rad/s) and `e` the terminal voltage (V).
//!
//! Beyond the notes, an optional viscous friction `β ≥ 0` at the output shaft
//! (`J ω̇ = τ_L − β ω`) adds `β/J` to the decay rate; with `β = 0` every formula here
//! is the notes' own.
//!
//! Three models implement [`Dynamics<1, 1>`] and [`ExactStep<1, 1>`]:
//! [`DcMotor`] (voltage input, from physical constants), [`FirstOrderMotor`] (voltage
//! input, from identified `k1`, `k2`) and [`CurrentDrivenMotor`] (current input).
//! All three share one exact zero-order-hold discretisation, [`ZohCoefficients`].

use crate::error::{Error, Result, check};
use crate::integrate::{
    Dynamics, ExactStep, RK4_STABILITY_BOUND, Rk4, check_stable_step, zoh_first_order,
};
use crate::lanes::{Gather, Real, SinCos};

/// Physical constants of a DC motor with gear head and load (notes §2, Fig. 1).
///
/// Plain data, validated by [`DcMotor::new`]. All quantities are SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotorParams {
    /// Armature resistance `R`, Ω (> 0).
    pub resistance: f64,
    /// Torque constant `K_i`, N·m/A (> 0), eq. (3): `τ_m = K_i i`.
    pub torque_constant: f64,
    /// Speed (back-EMF) constant `K_s`, V·s/rad (> 0), eq. (4): `e_emf = K_s ω_m`.
    pub speed_constant: f64,
    /// Gear ratio `k_g = r_2 / r_1` (> 0), eq. (1)–(2): motor turns per output turn.
    pub gear_ratio: f64,
    /// Rotor inertia `J_m` at the motor shaft, kg·m² (≥ 0).
    pub rotor_inertia: f64,
    /// Load inertia `J_L` at the output shaft, kg·m² (≥ 0), e.g.
    /// [`WheelAssembly::load_inertia`].
    pub load_inertia: f64,
    /// Viscous friction `β` at the output shaft, N·m·s/rad (≥ 0). Not in the notes;
    /// `0` reproduces them.
    pub viscous_friction: f64,
}

impl DcMotorParams {
    /// Parameters without viscous friction (`β = 0`, as in the notes). Units as in
    /// the field docs; validation happens in [`DcMotor::new`].
    pub fn new(
        resistance: f64,
        torque_constant: f64,
        speed_constant: f64,
        gear_ratio: f64,
        rotor_inertia: f64,
        load_inertia: f64,
    ) -> Self {
        Self {
            resistance,
            torque_constant,
            speed_constant,
            gear_ratio,
            rotor_inertia,
            load_inertia,
            viscous_friction: 0.0,
        }
    }

    /// The same parameters with viscous friction `β` (N·m·s/rad) at the output shaft.
    pub fn with_viscous_friction(self, viscous_friction: f64) -> Self {
        Self {
            viscous_friction,
            ..self
        }
    }

    /// The same parameters with load inertia `J_L` (kg·m²) at the output shaft.
    pub fn with_load_inertia(self, load_inertia: f64) -> Self {
        Self {
            load_inertia,
            ..self
        }
    }

    /// A small robot-soccer-sized motor with a 19:1 gear head driving the wheel of
    /// [`WheelAssembly::illustrative_soccer`].
    ///
    /// **The values are illustrative**, chosen to be plausible for a small brushed DC
    /// motor; they are not taken from the kit's spec sheets, which the notes refer
    /// to but do not include. `R = 2 Ω`, `K_i = 0.01 N·m/A`, `K_s = 0.01 V·s/rad`,
    /// `k_g = 19`, `J_m = 1e-6 kg·m²`, `J_L = 4.605e-4 kg·m²`, `β = 0`: time
    /// constant ≈ 45 ms, no-load output speed ≈ 5.3 rad/s per volt.
    pub fn illustrative_soccer() -> Self {
        Self::new(2.0, 0.01, 0.01, 19.0, 1.0e-6, 4.605e-4)
    }
}

/// A validated DC motor with gear head (notes §2, eq. (8)): state `ω`, the
/// output-shaft speed (rad/s); input `e`, the terminal voltage (V).
///
/// ```
/// use diffdrive_core::motor::{DcMotor, DcMotorParams};
/// let motor = DcMotor::new(DcMotorParams::illustrative_soccer())?;
/// // k1/k2 = 1/(k_g K_s): the no-load speed per volt.
/// assert!((motor.dc_gain() - 1.0 / (19.0 * 0.01)).abs() < 1e-12);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotor {
    params: DcMotorParams,
    total_inertia: f64,
    k1: f64,
    k2: f64,
    /// `k1` and the decay rate `k2 + β/J`: the dynamics as identification sees them.
    first_order: FirstOrderMotor,
}

impl DcMotor {
    /// Validate `params` and derive `J`, `k1`, `k2` (eq. (6), (8)).
    ///
    /// # Errors
    /// [`Error::NotFinite`] for NaN or ±∞, [`Error::NotPositive`] for `R`, `K_i`,
    /// `K_s` or `k_g` ≤ 0, [`Error::Negative`] for `J_m`, `J_L` or `β` < 0 (each
    /// naming the field), [`Error::Invalid`] naming `load_inertia` when the total
    /// inertia `J = J_L + k_g² J_m` is zero (or overflows), and [`Error::Invalid`]
    /// naming the most extreme of the parameters involved when the derived `k1`,
    /// `k2`, back-EMF constant `K_s k_g` or decay rate overflows or underflows
    /// (e.g. `resistance` = 5e-324 makes `k1` infinite).
    pub fn new(params: DcMotorParams) -> Result<Self> {
        let resistance = check::positive("resistance", params.resistance)?;
        let torque_constant = check::positive("torque_constant", params.torque_constant)?;
        let speed_constant = check::positive("speed_constant", params.speed_constant)?;
        let gear_ratio = check::positive("gear_ratio", params.gear_ratio)?;
        let rotor_inertia = check::non_negative("rotor_inertia", params.rotor_inertia)?;
        let load_inertia = check::non_negative("load_inertia", params.load_inertia)?;
        let viscous_friction = check::non_negative("viscous_friction", params.viscous_friction)?;
        let total_inertia = load_inertia + gear_ratio * gear_ratio * rotor_inertia;
        if !(total_inertia > 0.0 && total_inertia.is_finite()) {
            return Err(Error::Invalid {
                name: "load_inertia",
                value: load_inertia,
                rule: format!(
                    "total inertia J = load_inertia + gear_ratio² · rotor_inertia = {total_inertia} \
                     must be finite and > 0 (at least one inertia must be positive)"
                ),
            });
        }
        let inputs = [
            ("resistance", resistance),
            ("torque_constant", torque_constant),
            ("speed_constant", speed_constant),
            ("gear_ratio", gear_ratio),
            ("rotor_inertia", rotor_inertia),
            ("load_inertia", load_inertia),
        ];
        // Derived constants must be finite and > 0, each naming the parameter given.
        let k1 = check::derived_positive(
            "k1",
            "gear_ratio · torque_constant / (resistance · J)",
            gear_ratio * torque_constant / (resistance * total_inertia),
            &inputs,
        )?;
        let k2 = check::derived_positive(
            "k2",
            "gear_ratio² · torque_constant · speed_constant / (resistance · J)",
            gear_ratio * gear_ratio * torque_constant * speed_constant
                / (resistance * total_inertia),
            &inputs,
        )?;
        check::derived_positive(
            "back-EMF constant",
            "speed_constant · gear_ratio",
            speed_constant * gear_ratio,
            &inputs,
        )?;
        let decay_rate = k2 + viscous_friction / total_inertia;
        if !decay_rate.is_finite() {
            return Err(Error::Invalid {
                name: "viscous_friction",
                value: viscous_friction,
                rule: format!(
                    "makes the derived decay rate k2 + viscous_friction / J = {decay_rate:e}, \
                     which must be finite"
                ),
            });
        }
        let first_order = FirstOrderMotor::new(k1, decay_rate)?;
        Ok(Self {
            params,
            total_inertia,
            k1,
            k2,
            first_order,
        })
    }

    /// The parameters this motor was built from.
    pub fn params(&self) -> &DcMotorParams {
        &self.params
    }
    /// Armature resistance `R`, Ω.
    pub fn resistance(&self) -> f64 {
        self.params.resistance
    }
    /// Torque constant `K_i`, N·m/A.
    pub fn torque_constant(&self) -> f64 {
        self.params.torque_constant
    }
    /// Speed constant `K_s`, V·s/rad.
    pub fn speed_constant(&self) -> f64 {
        self.params.speed_constant
    }
    /// Gear ratio `k_g`.
    pub fn gear_ratio(&self) -> f64 {
        self.params.gear_ratio
    }
    /// Rotor inertia `J_m`, kg·m².
    pub fn rotor_inertia(&self) -> f64 {
        self.params.rotor_inertia
    }
    /// Load inertia `J_L`, kg·m².
    pub fn load_inertia(&self) -> f64 {
        self.params.load_inertia
    }
    /// Viscous friction `β` at the output shaft, N·m·s/rad.
    pub fn viscous_friction(&self) -> f64 {
        self.params.viscous_friction
    }

    /// Total inertia at the output shaft `J = J_L + k_g² J_m` (eq. (6)), kg·m².
    pub fn total_inertia(&self) -> f64 {
        self.total_inertia
    }
    /// Voltage gain `k1 = k_g K_i / (R J)` (eq. (8)), rad/s² per V.
    pub fn k1(&self) -> f64 {
        self.k1
    }
    /// Back-EMF decay rate `k2 = k_g² K_i K_s / (R J)` (eq. (8)), 1/s, as in the
    /// notes (without friction; see [`decay_rate`](Self::decay_rate)).
    pub fn k2(&self) -> f64 {
        self.k2
    }
    /// Friction decay rate `β/J`, 1/s (zero in the notes).
    pub fn friction_rate(&self) -> f64 {
        self.params.viscous_friction / self.total_inertia
    }
    /// Total decay rate `k2 + β/J`, 1/s: the pole of the model, which is `k2` of
    /// eq. (8) when `β = 0`.
    pub fn decay_rate(&self) -> f64 {
        self.first_order.k2
    }
    /// Time constant `1/(k2 + β/J)`, s.
    pub fn time_constant(&self) -> f64 {
        self.first_order.time_constant()
    }
    /// DC gain `k1/(k2 + β/J)`, rad/s per V: the steady output speed per volt with
    /// no load torque (`1/(k_g K_s)` when `β = 0`).
    pub fn dc_gain(&self) -> f64 {
        self.first_order.dc_gain()
    }
    /// Steady output-shaft speed at a constant terminal `voltage` (V) with no load
    /// torque, rad/s: `voltage · k1/(k2 + β/J)`.
    pub fn no_load_speed(&self, voltage: f64) -> f64 {
        self.dc_gain() * voltage
    }
    /// Stall torque at the output shaft at terminal `voltage` (V), N·m:
    /// `k_g K_i e / R` (eq. (5) at `ω = 0`).
    pub fn stall_torque(&self, voltage: f64) -> f64 {
        self.params.gear_ratio * self.params.torque_constant * voltage / self.params.resistance
    }
    /// Stall current at terminal `voltage` (V), A: `e / R`.
    pub fn stall_current(&self, voltage: f64) -> f64 {
        voltage / self.params.resistance
    }
    /// The torque-speed line at the output shaft (eq. (5) solved for `τ_L`), N·m:
    /// `τ_L = k_g K_i (e − K_s k_g ω) / R` at terminal `voltage` (V) and output-shaft
    /// `speed` `ω` (rad/s).
    ///
    /// This is the torque the gear head delivers, before viscous friction `β ω` is
    /// subtracted: it falls from [`stall_torque`](Self::stall_torque) at `ω = 0` to
    /// zero at `ω = e/(K_s k_g)`, which is [`no_load_speed`](Self::no_load_speed)
    /// when `β = 0`.
    pub fn torque_at_speed(&self, voltage: f64, speed: f64) -> f64 {
        self.params.gear_ratio * self.params.torque_constant * self.current(voltage, speed)
    }
    /// Armature current `i = (e − K_s k_g ω) / R`, A, at terminal `voltage` (V) and
    /// output-shaft `speed` (rad/s).
    pub fn current(&self, voltage: f64, speed: f64) -> f64 {
        (voltage - self.back_emf(speed)) / self.params.resistance
    }
    /// Back-EMF `e_emf = K_s k_g ω` (eq. (4) with (2)), V, at output-shaft `speed`
    /// (rad/s).
    pub fn back_emf(&self, speed: f64) -> f64 {
        self.back_emf_per_speed() * speed
    }
    /// `K_s k_g`, V per rad/s of output-shaft speed (the PWM drive's constant,
    /// notes §3).
    pub fn back_emf_per_speed(&self) -> f64 {
        self.params.speed_constant * self.params.gear_ratio
    }
    /// Transfer function from voltage to output speed, `k1 / (s + k2 + β/J)`.
    pub fn transfer_function(&self) -> TransferFunction {
        self.first_order.transfer_function()
    }
    /// The exact zero-order-hold discretisation at step `dt` (s) (notes §2),
    /// `ω[k+1] = a ω[k] + (k1/k2)(1 − a) e[k]`, `a = exp(−k2 T)`, with `k2` replaced
    /// by `k2 + β/J` when there is friction.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `dt`.
    pub fn zoh_coefficients(&self, dt: f64) -> Result<ZohCoefficients> {
        self.first_order.zoh_coefficients(dt)
    }
    /// The largest stable RK4 step, s: `2.785293563405…/(k2 + β/J)`
    /// ([`RK4_STABILITY_BOUND`]).
    pub fn rk4_stability_limit(&self) -> f64 {
        self.first_order.rk4_stability_limit()
    }
    /// `dt` if RK4 is stable at that step for this motor.
    ///
    /// # Errors
    /// [`Error::StepTooLarge`] past [`rk4_stability_limit`](Self::rk4_stability_limit),
    /// or the [`check::time_step`] errors for a non-finite or non-positive `dt`.
    pub fn check_rk4_step(&self, dt: f64) -> Result<f64> {
        self.first_order.check_rk4_step(dt)
    }
    /// The output-shaft speed (rad/s) at `time` `t` (s, ≥ 0) after a step to the
    /// constant terminal `voltage` `e` (V) from `initial_speed` `ω0` (rad/s): the
    /// exact solution of eq. (8),
    /// `ω(t) = e^{−λt} ω0 + (k1/λ)(1 − e^{−λt}) e` with `λ = k2 + β/J`.
    ///
    /// Non-finite `voltage` or `initial_speed` propagate into the result, as in
    /// the other element-wise formulas.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::Negative`] naming `time`.
    pub fn step_response(&self, voltage: f64, time: f64, initial_speed: f64) -> Result<f64> {
        self.first_order.step_response(voltage, time, initial_speed)
    }
    /// The identified-form model `ω̇ = −k2' ω + k1 e` with `k2' = k2 + β/J`.
    pub fn first_order(&self) -> FirstOrderMotor {
        self.first_order
    }
    /// The same motor driven by its current (notes §2, after eq. (8)):
    /// `ω̇ = (k_g K_i / J) i − (β/J) ω`.
    pub fn current_driven(&self) -> CurrentDrivenMotor {
        CurrentDrivenMotor {
            current_gain: self.params.gear_ratio * self.params.torque_constant / self.total_inertia,
            friction_rate: self.friction_rate(),
        }
    }
}

impl Dynamics<1, 1> for DcMotor {
    const STATE_NAMES: &'static [&'static str] = &["omega"];
    const STATE_UNITS: &'static [&'static str] = &["rad/s"];
    const INPUT_NAMES: &'static [&'static str] = &["e"];
    const INPUT_UNITS: &'static [&'static str] = &["V"];
    /// `(k1, k2 + β/J)` of each lane.
    type Params<'a, R: Real> = (R, R);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> (R, R) {
        (g.get(|m| m.first_order.k1), g.get(|m| m.first_order.k2))
    }
    /// `ω̇ = −(k2 + β/J) ω + k1 e` (eq. (8)), rad/s².
    #[inline(always)]
    fn eval<R: Real>(p: &(R, R), x: &[R; 1], u: &[R; 1], _: &SinCos<R>) -> [R; 1] {
        first_order_eval(p, x, u)
    }
    /// `k2 + β/J`, 1/s.
    fn fastest_rate(&self) -> Option<f64> {
        self.first_order.fastest_rate()
    }
}

impl ExactStep<1, 1> for DcMotor {
    type Coefficients<R: Real> = (R, R);
    #[inline(always)]
    fn exact_coefficients<R: Real>(p: &(R, R), dt: f64) -> (R, R) {
        zoh_first_order(p.1, p.0, dt)
    }
    #[inline(always)]
    fn exact<R: Real>(
        _: &(R, R),
        c: &(R, R),
        x: &[R; 1],
        u: &[R; 1],
        _: &SinCos<R>,
        _: f64,
    ) -> [R; 1] {
        [c.0 * x[0] + c.1 * u[0]]
    }
}

/// `ω̇ = −k2 ω + k1 e` with `p = (k1, k2)`.
#[inline(always)]
fn first_order_eval<R: Real>(p: &(R, R), x: &[R; 1], u: &[R; 1]) -> [R; 1] {
    [p.0 * u[0] - p.1 * x[0]]
}

/// A motor given by its identified constants (notes §2, eq. (8)):
/// `ω̇ = −k2 ω + k1 e`, state `ω` (rad/s, output shaft), input `e` (V).
///
/// System identification yields `k1` and `k2` directly; it cannot tell back-EMF
/// damping from viscous friction, so `k2` here is the total decay rate
/// (`k2 + β/J` of [`DcMotor`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderMotor {
    k1: f64,
    k2: f64,
}

impl FirstOrderMotor {
    /// A model with voltage gain `k1` (rad/s² per V, > 0) and decay rate `k2`
    /// (1/s, > 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `k1` or `k2`.
    pub fn new(k1: f64, k2: f64) -> Result<Self> {
        Ok(Self {
            k1: check::positive("k1", k1)?,
            k2: check::positive("k2", k2)?,
        })
    }
    /// Voltage gain `k1`, rad/s² per V.
    pub fn k1(&self) -> f64 {
        self.k1
    }
    /// Decay rate `k2`, 1/s.
    pub fn k2(&self) -> f64 {
        self.k2
    }
    /// Time constant `1/k2`, s.
    pub fn time_constant(&self) -> f64 {
        1.0 / self.k2
    }
    /// DC gain `k1/k2`, rad/s per V.
    pub fn dc_gain(&self) -> f64 {
        self.k1 / self.k2
    }
    /// Transfer function `k1 / (s + k2)`.
    pub fn transfer_function(&self) -> TransferFunction {
        TransferFunction {
            numerator: [self.k1],
            denominator: [1.0, self.k2],
        }
    }
    /// Exact zero-order-hold coefficients at step `dt` (s):
    /// `a = exp(−k2 T)`, `b = (k1/k2)(1 − a)`.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `dt`.
    pub fn zoh_coefficients(&self, dt: f64) -> Result<ZohCoefficients> {
        let dt = check::time_step(dt)?;
        Ok(ZohCoefficients::first_order(self.k2, self.k1, dt))
    }
    /// The largest stable RK4 step `2.785293563405…/k2`, s.
    pub fn rk4_stability_limit(&self) -> f64 {
        RK4_STABILITY_BOUND / self.k2
    }
    /// `dt` if RK4 is stable at that step.
    ///
    /// # Errors
    /// [`Error::StepTooLarge`] past [`rk4_stability_limit`](Self::rk4_stability_limit),
    /// or the [`check::time_step`] errors for a non-finite or non-positive `dt`.
    pub fn check_rk4_step(&self, dt: f64) -> Result<f64> {
        check_stable_step(Rk4, self, dt)?;
        Ok(dt)
    }
    /// The speed (rad/s) at `time` `t` (s, ≥ 0) after a step to the constant
    /// `voltage` `e` (V) from `initial_speed` `ω0` (rad/s): the exact solution
    /// `ω(t) = e^{−k2 t} ω0 + (k1/k2)(1 − e^{−k2 t}) e` of eq. (8).
    ///
    /// ```
    /// use diffdrive_core::motor::FirstOrderMotor;
    /// let motor = FirstOrderMotor::new(50.0, 20.0)?;
    /// // One time constant covers 1 − 1/e of the way to the steady speed k1 e / k2.
    /// let w = motor.step_response(4.0, motor.time_constant(), 0.0)?;
    /// assert!((w - 10.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    /// # Ok::<(), diffdrive_core::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::Negative`] naming `time`.
    pub fn step_response(&self, voltage: f64, time: f64, initial_speed: f64) -> Result<f64> {
        let time = check::non_negative("time", time)?;
        let zoh = ZohCoefficients::first_order(self.k2, self.k1, time);
        Ok(zoh.step(initial_speed, voltage))
    }
}

impl Dynamics<1, 1> for FirstOrderMotor {
    const STATE_NAMES: &'static [&'static str] = &["omega"];
    const STATE_UNITS: &'static [&'static str] = &["rad/s"];
    const INPUT_NAMES: &'static [&'static str] = &["e"];
    const INPUT_UNITS: &'static [&'static str] = &["V"];
    /// `(k1, k2)` of each lane.
    type Params<'a, R: Real> = (R, R);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> (R, R) {
        (g.get(|m| m.k1), g.get(|m| m.k2))
    }
    /// `ω̇ = −k2 ω + k1 e` (eq. (8)), rad/s².
    #[inline(always)]
    fn eval<R: Real>(p: &(R, R), x: &[R; 1], u: &[R; 1], _: &SinCos<R>) -> [R; 1] {
        first_order_eval(p, x, u)
    }
    /// `k2`, 1/s.
    fn fastest_rate(&self) -> Option<f64> {
        Some(self.k2)
    }
}

impl ExactStep<1, 1> for FirstOrderMotor {
    type Coefficients<R: Real> = (R, R);
    #[inline(always)]
    fn exact_coefficients<R: Real>(p: &(R, R), dt: f64) -> (R, R) {
        zoh_first_order(p.1, p.0, dt)
    }
    #[inline(always)]
    fn exact<R: Real>(
        _: &(R, R),
        c: &(R, R),
        x: &[R; 1],
        u: &[R; 1],
        _: &SinCos<R>,
        _: f64,
    ) -> [R; 1] {
        [c.0 * x[0] + c.1 * u[0]]
    }
}

/// The motor driven by its armature current (notes §2, after eq. (8)):
/// `ω̇ = (k_g K_i / J) i − (β/J) ω`, state `ω` (rad/s, output shaft), input `i` (A).
///
/// Built from a [`DcMotor`] by [`DcMotor::current_driven`], or from its two
/// constants by [`new`](Self::new). Without friction it is a pure integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentDrivenMotor {
    current_gain: f64,
    friction_rate: f64,
}

impl CurrentDrivenMotor {
    /// A model with current gain `current_gain` `k_g K_i / J` (rad/s² per A, > 0)
    /// and friction decay rate `friction_rate` `β/J` (1/s, ≥ 0; `0` as in the
    /// notes).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `current_gain`;
    /// [`Error::NotFinite`] or [`Error::Negative`] naming `friction_rate`.
    pub fn new(current_gain: f64, friction_rate: f64) -> Result<Self> {
        Ok(Self {
            current_gain: check::positive("current_gain", current_gain)?,
            friction_rate: check::non_negative("friction_rate", friction_rate)?,
        })
    }
    /// Current gain `k_g K_i / J`, rad/s² per A.
    pub fn current_gain(&self) -> f64 {
        self.current_gain
    }
    /// Friction decay rate `β/J`, 1/s.
    pub fn friction_rate(&self) -> f64 {
        self.friction_rate
    }
    /// Exact zero-order-hold coefficients at step `dt` (s):
    /// `ω[k+1] = a ω[k] + b i[k]`, `a = exp(−(β/J) T)`, `b = (k_g K_i/J) T` when
    /// `β = 0`.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `dt`.
    pub fn zoh_coefficients(&self, dt: f64) -> Result<ZohCoefficients> {
        let dt = check::time_step(dt)?;
        Ok(ZohCoefficients::first_order(
            self.friction_rate,
            self.current_gain,
            dt,
        ))
    }
    /// The largest stable RK4 step `2.785293563405…/(β/J)`, s; infinite without
    /// friction (an integrator is integrated exactly by RK4).
    pub fn rk4_stability_limit(&self) -> f64 {
        RK4_STABILITY_BOUND / self.friction_rate
    }
    /// `dt` if RK4 is stable at that step (every positive step without friction).
    ///
    /// # Errors
    /// [`Error::StepTooLarge`] past [`rk4_stability_limit`](Self::rk4_stability_limit),
    /// or the [`check::time_step`] errors for a non-finite or non-positive `dt`.
    pub fn check_rk4_step(&self, dt: f64) -> Result<f64> {
        check_stable_step(Rk4, self, dt)?;
        Ok(dt)
    }
    /// The output-shaft speed (rad/s) at `time` `t` (s, ≥ 0) after a step to the
    /// constant armature `current` `i` (A) from `initial_speed` `ω0` (rad/s):
    /// `ω(t) = e^{−(β/J) t} ω0 + (k_g K_i/β)(1 − e^{−(β/J) t}) i`, which is the ramp
    /// `ω0 + (k_g K_i/J) i t` without friction.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::Negative`] naming `time`.
    pub fn step_response(&self, current: f64, time: f64, initial_speed: f64) -> Result<f64> {
        let time = check::non_negative("time", time)?;
        let zoh = ZohCoefficients::first_order(self.friction_rate, self.current_gain, time);
        Ok(zoh.step(initial_speed, current))
    }
}

impl Dynamics<1, 1> for CurrentDrivenMotor {
    const STATE_NAMES: &'static [&'static str] = &["omega"];
    const STATE_UNITS: &'static [&'static str] = &["rad/s"];
    const INPUT_NAMES: &'static [&'static str] = &["i"];
    const INPUT_UNITS: &'static [&'static str] = &["A"];
    /// `(k_g K_i / J, β/J)` of each lane.
    type Params<'a, R: Real> = (R, R);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> (R, R) {
        (g.get(|m| m.current_gain), g.get(|m| m.friction_rate))
    }
    /// `ω̇ = (k_g K_i / J) i − (β/J) ω`, rad/s².
    #[inline(always)]
    fn eval<R: Real>(p: &(R, R), x: &[R; 1], u: &[R; 1], _: &SinCos<R>) -> [R; 1] {
        first_order_eval(p, x, u)
    }
    /// `β/J`, 1/s (`None` without friction: a pure integrator has no decay rate).
    fn fastest_rate(&self) -> Option<f64> {
        (self.friction_rate > 0.0).then_some(self.friction_rate)
    }
}

impl ExactStep<1, 1> for CurrentDrivenMotor {
    type Coefficients<R: Real> = (R, R);
    #[inline(always)]
    fn exact_coefficients<R: Real>(p: &(R, R), dt: f64) -> (R, R) {
        zoh_first_order(p.1, p.0, dt)
    }
    #[inline(always)]
    fn exact<R: Real>(
        _: &(R, R),
        c: &(R, R),
        x: &[R; 1],
        u: &[R; 1],
        _: &SinCos<R>,
        _: f64,
    ) -> [R; 1] {
        [c.0 * x[0] + c.1 * u[0]]
    }
}

/// A transfer function `numerator(s) / denominator(s)`, coefficients in descending
/// powers of `s`. For the motor: `[k1] / [1, k2 + β/J]`, i.e. `k1 / (s + k2)`
/// (notes §2), from V to rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransferFunction {
    /// Numerator coefficients, rad/s² per V.
    pub numerator: [f64; 1],
    /// Denominator coefficients `[1, pole rate]` (the second in 1/s).
    pub denominator: [f64; 2],
}

/// Exact zero-order-hold discretisation of `ẋ = −λ x + g u` over a step `T`:
/// `x[k+1] = a x[k] + b u[k]`, `a = exp(−λT)`, `b = g (1 − a)/λ` (`= g T` when
/// `λ = 0`). For the motor `λ = k2 (+β/J)`, `g = k1`, giving notes §2's
/// `ω[k+1] = a ω[k] + (k1/k2)(1 − a) e[k]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZohCoefficients {
    /// State multiplier `a = exp(−λT)` (dimensionless).
    pub a: f64,
    /// Input gain `b` (state units per input unit).
    pub b: f64,
}

impl ZohCoefficients {
    /// The coefficients for decay rate `decay_rate` `λ ≥ 0` (1/s), input gain `g`
    /// and step `dt` `T > 0` (s), taken as valid.
    ///
    /// `(1 − a)/λ = T (e^z − 1)/z` with `z = −λT` is evaluated with `exp_m1`, so a
    /// tiny `λT` keeps full precision and `λ = 0` gives the integrator `b = g T`.
    pub(crate) fn first_order(decay_rate: f64, input_gain: f64, dt: f64) -> Self {
        let (a, b) = zoh_first_order(decay_rate, input_gain, dt);
        Self { a, b }
    }

    /// One step: `a x + b u`.
    #[inline]
    pub fn step(&self, state: f64, input: f64) -> f64 {
        self.a * state + self.b * input
    }
}

/// A wheel assembly without gears (notes §2, Fig. 2) whose inertia loads the motor.
///
/// `J_hub = M_hub r_in²/2`, `J_wheel = M_wheel (r_in² + r_out²)/2`,
/// `J_robot = M_robot r_out²/2` (half the robot's weight felt at the rim) and
/// `J_L = J_hub + J_wheel + J_robot`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelAssembly {
    hub_mass: f64,
    wheel_mass: f64,
    robot_mass: f64,
    inner_radius: f64,
    outer_radius: f64,
}

impl WheelAssembly {
    /// A wheel assembly from `hub_mass` `M_hub`, `wheel_mass` `M_wheel` and
    /// `robot_mass` `M_robot` (kg, ≥ 0), the hub (inner) radius `r_in` and the wheel
    /// (outer) radius `r_out` (m, > 0, `r_in ≤ r_out`).
    ///
    /// # Errors
    /// [`Error::NotFinite`], [`Error::Negative`] (masses) or [`Error::NotPositive`]
    /// (radii) naming the parameter; [`Error::Invalid`] naming `inner_radius` when
    /// it exceeds `outer_radius`, or naming the most extreme parameter when the load
    /// inertia `J_L` overflows.
    pub fn new(
        hub_mass: f64,
        wheel_mass: f64,
        robot_mass: f64,
        inner_radius: f64,
        outer_radius: f64,
    ) -> Result<Self> {
        let hub_mass = check::non_negative("hub_mass", hub_mass)?;
        let wheel_mass = check::non_negative("wheel_mass", wheel_mass)?;
        let robot_mass = check::non_negative("robot_mass", robot_mass)?;
        let inner_radius = check::positive("inner_radius", inner_radius)?;
        let outer_radius = check::positive("outer_radius", outer_radius)?;
        if inner_radius > outer_radius {
            return Err(Error::Invalid {
                name: "inner_radius",
                value: inner_radius,
                rule: format!("must not exceed outer_radius = {outer_radius}"),
            });
        }
        let assembly = Self {
            hub_mass,
            wheel_mass,
            robot_mass,
            inner_radius,
            outer_radius,
        };
        // J_L sums products of a mass and a squared radius: it must be finite.
        let load = assembly.load_inertia();
        if !load.is_finite() {
            let inputs = [
                ("hub_mass", hub_mass),
                ("wheel_mass", wheel_mass),
                ("robot_mass", robot_mass),
                ("outer_radius", outer_radius),
            ];
            check::derived_positive("load inertia", "J_hub + J_wheel + J_robot", load, &inputs)?;
        }
        Ok(assembly)
    }

    /// An illustrative robot-soccer wheel: 10 g hub of radius 10 mm, 20 g wheel of
    /// radius 30 mm, 1 kg robot. **Illustrative values**, not from the kit's spec
    /// sheets; `J_L = 4.605e-4 kg·m²`, the load of
    /// [`DcMotorParams::illustrative_soccer`].
    pub fn illustrative_soccer() -> Self {
        Self {
            hub_mass: 0.01,
            wheel_mass: 0.02,
            robot_mass: 1.0,
            inner_radius: 0.01,
            outer_radius: 0.03,
        }
    }

    /// Hub mass `M_hub`, kg.
    pub fn hub_mass(&self) -> f64 {
        self.hub_mass
    }
    /// Wheel mass `M_wheel`, kg.
    pub fn wheel_mass(&self) -> f64 {
        self.wheel_mass
    }
    /// Robot mass `M_robot`, kg.
    pub fn robot_mass(&self) -> f64 {
        self.robot_mass
    }
    /// Hub radius `r_in`, m.
    pub fn inner_radius(&self) -> f64 {
        self.inner_radius
    }
    /// Wheel radius `r_out`, m.
    pub fn outer_radius(&self) -> f64 {
        self.outer_radius
    }
    /// `J_hub = M_hub r_in² / 2`, kg·m².
    pub fn hub_inertia(&self) -> f64 {
        0.5 * self.hub_mass * self.inner_radius * self.inner_radius
    }
    /// `J_wheel = M_wheel (r_in² + r_out²) / 2`, kg·m².
    pub fn wheel_inertia(&self) -> f64 {
        0.5 * self.wheel_mass
            * (self.inner_radius * self.inner_radius + self.outer_radius * self.outer_radius)
    }
    /// `J_robot = M_robot r_out² / 2`, kg·m² (the notes' share of the robot's mass
    /// seen by one wheel).
    pub fn robot_inertia(&self) -> f64 {
        0.5 * self.robot_mass * self.outer_radius * self.outer_radius
    }
    /// `J_L = J_hub + J_wheel + J_robot`, kg·m².
    pub fn load_inertia(&self) -> f64 {
        self.hub_inertia() + self.wheel_inertia() + self.robot_inertia()
    }
    /// `J_hub + J_wheel`, kg·m²: the wheel's own inertia, for the coupled chassis
    /// model (notes §5), which accounts for the robot's mass through the chassis
    /// instead of `J_robot`.
    pub fn wheel_inertia_without_robot(&self) -> f64 {
        self.hub_inertia() + self.wheel_inertia()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_bound_is_the_root_of_the_stability_polynomial() {
        let r = |h: f64| 1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0;
        let h = RK4_STABILITY_BOUND;
        assert!((r(h) - 1.0).abs() < 1e-14, "R(-h) = {}", r(h));
        assert!(r(h * (1.0 - 1e-9)) < 1.0 && r(h * (1.0 + 1e-9)) > 1.0);
    }

    #[test]
    fn zoh_coefficients_agree_across_their_three_branches() {
        // λT just below and above 1 straddles the exp_m1 / (1 − a) switch.
        for &lt in &[0.999_999, 1.000_001, 1e-12, 30.0] {
            let (lambda, dt) = (lt / 0.01, 0.01);
            let z = ZohCoefficients::first_order(lambda, 2.0, dt);
            // Two Taylor terms are exact to 1e-24 at λT = 1e-12, where 1 − exp cancels.
            let reference = if lt < 1e-6 {
                2.0 * dt * (1.0 - 0.5 * lt)
            } else {
                2.0 * (1.0 - (-lt).exp()) / lambda
            };
            assert!(((z.b - reference) / reference).abs() < 1e-9, "λT = {lt}");
        }
        let z = ZohCoefficients::first_order(0.0, 2.0, 0.01);
        assert_eq!((z.a, z.b), (1.0, 0.02));
    }

    #[test]
    fn zero_total_inertia_is_rejected_naming_load_inertia() {
        let p = DcMotorParams {
            rotor_inertia: 0.0,
            load_inertia: 0.0,
            ..DcMotorParams::illustrative_soccer()
        };
        assert!(matches!(
            DcMotor::new(p),
            Err(Error::Invalid {
                name: "load_inertia",
                ..
            })
        ));
    }

    #[test]
    fn step_response_is_the_closed_form_and_refuses_negative_time() {
        let m =
            DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(2e-4)).unwrap();
        let lambda = m.decay_rate();
        for &(e, t, w0) in &[(6.0, 0.0, 1.5), (6.0, 0.02, 0.0), (-3.0, 0.3, 4.0)] {
            // Written out independently of ZohCoefficients.
            let steady = m.k1() / lambda * e;
            let reference = steady + (w0 - steady) * (-lambda * t).exp();
            let got = m.step_response(e, t, w0).unwrap();
            assert!(
                (got - reference).abs() <= 1e-12 * reference.abs().max(1.0),
                "{got}"
            );
            assert_eq!(got, m.first_order().step_response(e, t, w0).unwrap());
        }
        assert!(matches!(
            m.step_response(6.0, -1e-3, 0.0),
            Err(Error::Negative { name: "time", .. })
        ));
        assert!(matches!(
            m.first_order().step_response(6.0, f64::NAN, 0.0),
            Err(Error::NotFinite { name: "time", .. })
        ));
    }

    #[test]
    fn current_driven_constructor_validates_and_matches_the_derived_model() {
        let m =
            DcMotor::new(DcMotorParams::illustrative_soccer().with_viscous_friction(1e-3)).unwrap();
        let derived = m.current_driven();
        let built =
            CurrentDrivenMotor::new(derived.current_gain(), derived.friction_rate()).unwrap();
        assert_eq!(built, derived);
        assert!(matches!(
            CurrentDrivenMotor::new(0.0, 0.0),
            Err(Error::NotPositive {
                name: "current_gain",
                ..
            })
        ));
        assert!(matches!(
            CurrentDrivenMotor::new(f64::INFINITY, 0.0),
            Err(Error::NotFinite {
                name: "current_gain",
                ..
            })
        ));
        assert!(matches!(
            CurrentDrivenMotor::new(1.0, -1e-9),
            Err(Error::Negative {
                name: "friction_rate",
                ..
            })
        ));
        assert!(matches!(
            CurrentDrivenMotor::new(1.0, f64::NAN),
            Err(Error::NotFinite {
                name: "friction_rate",
                ..
            })
        ));
    }

    #[test]
    fn current_step_response_is_a_ramp_without_friction_and_an_exponential_with() {
        let (gain, i, w0) = (412.0, 0.25, 3.0);
        let ideal = CurrentDrivenMotor::new(gain, 0.0).unwrap();
        for &t in &[0.0, 1e-3, 0.5, 20.0] {
            let ramp = w0 + gain * i * t;
            let got = ideal.step_response(i, t, w0).unwrap();
            assert!(
                (got - ramp).abs() <= 1e-13 * ramp,
                "t = {t}: {got} vs {ramp}"
            );
        }
        let rate = 2.5;
        let lossy = CurrentDrivenMotor::new(gain, rate).unwrap();
        for &t in &[0.0, 1e-3, 0.5, 20.0] {
            let steady = gain * i / rate;
            let reference = steady + (w0 - steady) * (-rate * t).exp();
            let got = lossy.step_response(i, t, w0).unwrap();
            assert!((got - reference).abs() <= 1e-13 * reference, "t = {t}");
        }
        assert!(matches!(
            lossy.step_response(i, -1.0, w0),
            Err(Error::Negative { name: "time", .. })
        ));
        assert_eq!(ideal.check_rk4_step(1e6).unwrap(), 1e6);
        assert!(matches!(
            lossy.check_rk4_step(2.0 * lossy.rk4_stability_limit()),
            Err(Error::StepTooLarge { .. })
        ));
    }

    #[test]
    fn preset_load_matches_the_preset_wheel() {
        let w = WheelAssembly::illustrative_soccer();
        let p = DcMotorParams::illustrative_soccer();
        assert!((w.load_inertia() - p.load_inertia).abs() < 1e-15);
        let m = DcMotor::new(p).unwrap();
        assert!(m.time_constant() > 0.01 && m.time_constant() < 0.1);
    }
}
