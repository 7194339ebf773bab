//! The DC motor with armature inductance: the second-order model the notes drop
//! (notes §2 neglect `L` to reach eq. (8)), its stiffness, the RK4 step it allows,
//! and the current ripple under switched PWM.
//!
//! # Equations
//! With the armature inductance `L` (H) kept, the circuit of notes eq. (3)–(4) and
//! the load of eq. (6) with the viscous friction `β` of [`crate::motor`] give, for the
//! armature current `i` (A) and the output-shaft speed `ω` (rad/s) driven by the
//! terminal voltage `e` (V),
//!
//! ```text
//! L di/dt = e − R i − K_e ω,        K_e = K_s k_g  (V·s/rad at the output shaft)
//! J dω/dt = K_t i − β ω,            K_t = k_g K_i  (N·m/A at the output shaft)
//! ```
//!
//! that is `ẋ = A x + B e` with `x = (i, ω)`,
//!
//! ```text
//! A = [ −R/L   −K_e/L ]      B = [ 1/L ]
//!     [ K_t/J  −β/J   ],         [  0  ].
//! ```
//!
//! Setting `L = 0` makes the first equation algebraic, `i = (e − K_e ω)/R`, and the
//! second becomes eq. (8), `ω̇ = −(k2 + β/J) ω + k1 e`: [`DcMotor`].
//!
//! # Poles, time constants and when the first-order model is adequate
//! The poles are the roots of `λ² + (R/L + β/J) λ + (R β + K_e K_t)/(L J) = 0`. Write
//! `τ_e = L/R` (electrical time constant, s), `τ_m = 1/(k2 + β/J)` (the first-order
//! model's, s) and `ε = τ_e/τ_m` ([`InductiveMotor::time_constant_ratio`]). Without
//! friction the characteristic polynomial is `τ_e τ_m λ² + τ_m λ + 1`, so
//!
//! - the poles are real when `ε ≤ 1/4` and then
//!   `λ = −(1 ∓ √(1 − 4ε))/(2 τ_e)`: a slow, mechanical pole `≈ −(1 + ε)/τ_m` and a
//!   fast, electrical one `≈ −(1 − ε)/τ_e`;
//! - the first-order model's step response from rest lags this one's by about `τ_e`,
//!   and the largest gap between the two speeds is `ε` of the final speed to leading
//!   order (the tests check the gap against `ε` and its first-order convergence as
//!   `L → 0`). So the first-order model is adequate when `ε` is below the accuracy
//!   wanted (`ε ≈ 1.1·10⁻³` for the preset motor with 100 µH: 0.1 %), and it is
//!   wrong in kind when `ε > 1/4` (the speed then overshoots; no first-order model
//!   does).
//!
//! # Stiffness and the RK4 step
//! The stiffness ratio, fast pole over slow, is about `1/ε`. An explicit method must
//! resolve the fast pole even where only the slow one matters: RK4 is stable for
//! `|λ_fast| dt ≤ 2.785…` ([`RK4_STABILITY_BOUND`]), i.e. `dt ≤ 2.785 τ_e` to leading
//! order, against `2.785 τ_m` for the first-order model — a step `1/ε` times smaller
//! ([`InductiveMotor::rk4_stability_limit`]). The closed-form zero-order-hold step
//! ([`ExactStep`], the 2×2 matrix exponential below) has no such limit. For complex
//! poles (`ε > 1/4`) the limit is where the ray through the pole leaves RK4's
//! stability region, whose radius there is as small as ≈ 2.62; it is computed, not
//! assumed.
//!
//! # Exact step
//! With `m = tr(A)/2`, `N = A − m I` satisfies `N² = δ I`, `δ = ((R/L − β/J)/2)² −
//! K_e K_t/(L J)`, so `exp(A T) = e^{mT} (cosh(√δ T) I + sinh(√δ T)/√δ · N)` (with
//! `cos`/`sin` when `δ < 0`), written with the two exponentials `e^{λ₁T}, e^{λ₂T}`
//! when `√δ T ≥ 1` so that a stiff motor over a long step neither overflows nor
//! loses the slow pole. The input is held: `x[k+1] = x_ss + e^{AT}(x[k] − x_ss)` with
//! the steady state `x_ss = −A⁻¹ B e`.
//!
//! # Current ripple under switched PWM
//! The notes' driver applies `s V_s` (`s = sign(d)`) for `|d|/100` of each switching
//! period `T_2` and no current for the rest; a winding with inductance cannot stop its
//! current at once, so here the off part shorts the terminals (an H-bridge's
//! "slow decay": `v = 0`, the current free-wheels through the low-side switches). With
//! `T_2 ≪ τ_m` the back-EMF `e_b = K_e ω` is frozen over a period, and the current is
//! the periodic solution of `L di/dt = v(t) − R i − e_b`: with `D = |d|/100`,
//! `a = e^{−D T_2/τ_e}`, `b = e^{−(1 − D) T_2/τ_e}`, `i_on = (s V_s − e_b)/R`,
//! `i_off = −e_b/R`,
//!
//! ```text
//! i(end of on)  = [i_on (1 − a) + i_off a (1 − b)] / (1 − a b)
//! i(end of off) = [i_off (1 − b) + i_on b (1 − a)] / (1 − a b)
//! peak-to-peak  = (V_s/R) (1 − a)(1 − b)/(1 − a b)  ≈  V_s D (1 − D) T_2 / L,
//! ```
//!
//! the approximation for `T_2 ≪ τ_e`, largest at `D = 1/2`: `V_s T_2/(4L)`. The mean
//! current is `(s D V_s − e_b)/R`, the current of the averaged voltage `d V_s/100`
//! ([`InductiveMotor::pwm_ripple`]).

use crate::error::{Error, Result, check};
use crate::integrate::{Dynamics, ExactStep, RK4_STABILITY_BOUND, Rk4, check_stable_step};
use crate::lanes::{Gather, Real, SinCos};
use crate::motor::{DcMotor, DcMotorParams};

/// A DC motor with gear head and armature inductance: state `(i, ω)`, the armature
/// current (A) and the output-shaft speed (rad/s); input `e`, the terminal voltage
/// (V). See the [module docs](self) for the equations.
///
/// ```
/// use diffdrive_core::inductive_motor::InductiveMotor;
/// use diffdrive_core::motor::DcMotorParams;
/// let motor = InductiveMotor::new(DcMotorParams::illustrative_soccer(), 100e-6)?;
/// // τ_e = L/R = 50 µs against τ_m ≈ 45 ms: ε ≈ 1.1e-3, the first-order model is fine,
/// // but RK4 needs steps below about 2.785 τ_e ≈ 0.14 ms.
/// assert!((motor.electrical_time_constant() - 50e-6).abs() < 1e-15);
/// assert!(motor.time_constant_ratio() < 2e-3);
/// assert!(motor.rk4_stability_limit() < 0.15e-3);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InductiveMotor {
    motor: DcMotor,
    inductance: f64,
    coefficients: Rates,
    poles: [(f64, f64); 2],
    rk4_limit: f64,
}

/// The entries of `A` and `B` (see the module docs), per second.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rates {
    /// `R/L`, 1/s.
    electrical: f64,
    /// `K_e/L`, A/s per rad/s.
    back_emf: f64,
    /// `1/L`, A/s per V.
    input: f64,
    /// `K_t/J`, rad/s² per A.
    torque: f64,
    /// `β/J`, 1/s.
    friction: f64,
}

/// The current of a switched PWM drive in its periodic steady state (see the
/// [module docs](self#current-ripple-under-switched-pwm)), from
/// [`InductiveMotor::pwm_ripple`]. Currents in A.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmRipple {
    /// The current at the end of the on part of each period, A (the maximum for
    /// `d > 0`, the minimum for `d < 0`).
    pub end_of_on: f64,
    /// The current at the end of the off part (the start of the next on part), A.
    pub end_of_off: f64,
    /// Largest minus smallest current over a period, A (≥ 0).
    pub peak_to_peak: f64,
    /// The current averaged over a period, `(d V_s/100 − K_e ω)/R`, A.
    pub mean: f64,
    /// The small-period approximation `V_s D (1 − D) T_2 / L` of `peak_to_peak`, A.
    pub small_period_estimate: f64,
}

impl InductiveMotor {
    /// The motor of `params` (validated as by [`DcMotor::new`]) with armature
    /// `inductance` `L` (H, > 0; `L = 0` is the first-order [`DcMotor`]).
    ///
    /// # Errors
    /// The errors of [`DcMotor::new`]; [`Error::NotFinite`] or [`Error::NotPositive`]
    /// naming `inductance`; [`Error::Invalid`] naming the most extreme parameter when
    /// a rate `R/L`, `K_e/L` or `1/L` overflows.
    pub fn new(params: DcMotorParams, inductance: f64) -> Result<Self> {
        Self::from_motor(DcMotor::new(params)?, inductance)
    }

    /// `motor` with armature `inductance` `L` (H, > 0).
    ///
    /// # Errors
    /// As [`new`](Self::new), without the motor's own.
    pub fn from_motor(motor: DcMotor, inductance: f64) -> Result<Self> {
        let inductance = check::positive("inductance", inductance)?;
        let inputs = [
            ("inductance", inductance),
            ("resistance", motor.resistance()),
            ("speed_constant", motor.speed_constant()),
            ("gear_ratio", motor.gear_ratio()),
        ];
        let electrical = check::derived_positive(
            "electrical rate",
            "resistance / inductance",
            motor.resistance() / inductance,
            &inputs,
        )?;
        let back_emf = check::derived_positive(
            "back-EMF rate",
            "speed_constant · gear_ratio / inductance",
            motor.back_emf_per_speed() / inductance,
            &inputs,
        )?;
        let input =
            check::derived_positive("input gain", "1 / inductance", 1.0 / inductance, &inputs)?;
        let rates = Rates {
            electrical,
            back_emf,
            input,
            torque: motor.gear_ratio() * motor.torque_constant() / motor.total_inertia(),
            friction: motor.friction_rate(),
        };
        let poles = poles_of(&rates);
        if !poles
            .iter()
            .all(|(re, im)| re.is_finite() && im.is_finite())
        {
            return Err(Error::Invalid {
                name: "inductance",
                value: inductance,
                rule: format!(
                    "the poles of the motor with this inductance overflow ({poles:?}); \
                     the rates R/L = {electrical:e} 1/s and K_e K_t/(L J) must stay finite"
                ),
            });
        }
        let rk4_limit = rk4_limit_of(&poles);
        Ok(Self {
            motor,
            inductance,
            coefficients: rates,
            poles,
            rk4_limit,
        })
    }

    /// The first-order motor (`L = 0`, notes eq. (8)) with the same constants.
    pub fn first_order(&self) -> &DcMotor {
        &self.motor
    }
    /// Armature inductance `L`, H.
    pub fn inductance(&self) -> f64 {
        self.inductance
    }
    /// Electrical time constant `τ_e = L/R`, s.
    pub fn electrical_time_constant(&self) -> f64 {
        self.inductance / self.motor.resistance()
    }
    /// Mechanical time constant `τ_m = 1/(k2 + β/J)`, s: the first-order model's.
    pub fn mechanical_time_constant(&self) -> f64 {
        self.motor.time_constant()
    }
    /// `ε = τ_e/τ_m` (dimensionless): the first-order model's step response is off
    /// by about `ε` of the final speed, and the poles are real for `ε ≤ 1/4`
    /// without friction (see the [module docs](self#poles-time-constants-and-when-the-first-order-model-is-adequate)).
    pub fn time_constant_ratio(&self) -> f64 {
        self.electrical_time_constant() / self.mechanical_time_constant()
    }
    /// The two poles `(real, imaginary)` of `A`, 1/s, fastest (largest modulus)
    /// first; complex conjugates when the motor is underdamped.
    pub fn poles(&self) -> [(f64, f64); 2] {
        self.poles
    }
    /// Whether the poles are real (the response from rest does not overshoot).
    pub fn has_real_poles(&self) -> bool {
        self.poles[0].1 == 0.0
    }
    /// Stiffness ratio `|λ_fast| / |λ_slow|` (dimensionless, ≥ 1): about `1/ε`.
    pub fn stiffness_ratio(&self) -> f64 {
        modulus(self.poles[0]) / modulus(self.poles[1])
    }
    /// The largest stable RK4 step, s: `2.785…/|λ_fast|` for real poles, and where the
    /// ray through the complex poles leaves RK4's stability region otherwise.
    pub fn rk4_stability_limit(&self) -> f64 {
        self.rk4_limit
    }
    /// `dt` if RK4 is stable at that step for this motor.
    ///
    /// # Errors
    /// [`Error::StepTooLarge`] past [`rk4_stability_limit`](Self::rk4_stability_limit),
    /// or the [`check::time_step`] errors for a non-finite or non-positive `dt`.
    pub fn check_rk4_step(&self, dt: f64) -> Result<f64> {
        check_stable_step(Rk4, self, dt)?;
        Ok(dt)
    }
    /// Steady state `(i, ω)` (A, rad/s) at a constant terminal `voltage` (V):
    /// `i = β e/(R β + K_e K_t)`, `ω = K_t e/(R β + K_e K_t)` — the first-order
    /// model's no-load speed, and no current without friction.
    pub fn steady_state(&self, voltage: f64) -> (f64, f64) {
        let g = steady_gains(&self.coefficients);
        (g.0 * voltage, g.1 * voltage)
    }
    /// The state `(i, ω)` (A, rad/s) at `time` `t` (s, ≥ 0) after a step to the
    /// constant terminal `voltage` `e` (V) from `initial_state` `(i0, ω0)` (A, rad/s):
    /// the closed form of the [module docs](self#exact-step).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::Negative`] naming `time`.
    pub fn step_response(
        &self,
        voltage: f64,
        time: f64,
        initial_state: (f64, f64),
    ) -> Result<(f64, f64)> {
        let time = check::non_negative("time", time)?;
        let (phi, gamma) = zoh(&self.coefficients, time);
        let (i0, w0) = initial_state;
        Ok((
            phi[0] * i0 + phi[1] * w0 + gamma[0] * voltage,
            phi[2] * i0 + phi[3] * w0 + gamma[1] * voltage,
        ))
    }
    /// The exact zero-order-hold discretisation at step `dt` (s):
    /// `x[k+1] = Φ x[k] + Γ e[k]`, returned as `(Φ` row-major, `Γ)`.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `dt`.
    pub fn zoh_matrices(&self, dt: f64) -> Result<([[f64; 2]; 2], [f64; 2])> {
        let dt = check::time_step(dt)?;
        let (phi, gamma) = zoh(&self.coefficients, dt);
        Ok(([[phi[0], phi[1]], [phi[2], phi[3]]], gamma))
    }

    /// The armature current of switched PWM in its periodic steady state (see the
    /// [module docs](self#current-ripple-under-switched-pwm)): supply
    /// `supply_voltage` `V_s` (V, > 0), `duty` `d` (percent, in `[−100, 100]`),
    /// output-shaft `speed` `ω` (rad/s, frozen over the period) and
    /// `switching_period` `T_2` (s, > 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`], [`Error::NotPositive`] or [`Error::OutOfRange`] naming
    /// the parameter.
    pub fn pwm_ripple(
        &self,
        supply_voltage: f64,
        duty: f64,
        speed: f64,
        switching_period: f64,
    ) -> Result<PwmRipple> {
        let vs = check::positive("supply_voltage", supply_voltage)?;
        let duty = check::in_range("duty", duty, -100.0, 100.0)?;
        let speed = check::finite("speed", speed)?;
        let period = check::positive("switching_period", switching_period)?;
        let r = self.motor.resistance();
        let tau = self.electrical_time_constant();
        let fraction = duty.abs() / 100.0;
        let sign = if duty < 0.0 { -1.0 } else { 1.0 };
        let back_emf = self.motor.back_emf(speed);
        let (i_on, i_off) = ((sign * vs - back_emf) / r, -back_emf / r);
        // 1 − a, 1 − b and 1 − ab by expm1: exact for the short periods PWM uses.
        let one_minus_a = -(-fraction * period / tau).exp_m1();
        let one_minus_b = -(-(1.0 - fraction) * period / tau).exp_m1();
        let one_minus_ab = -(-period / tau).exp_m1();
        let (a, b) = (1.0 - one_minus_a, 1.0 - one_minus_b);
        let end_of_on = (i_on * one_minus_a + i_off * a * one_minus_b) / one_minus_ab;
        let end_of_off = (i_off * one_minus_b + i_on * b * one_minus_a) / one_minus_ab;
        Ok(PwmRipple {
            end_of_on,
            end_of_off,
            peak_to_peak: vs / r * one_minus_a * one_minus_b / one_minus_ab,
            mean: (sign * fraction * vs - back_emf) / r,
            small_period_estimate: vs * fraction * (1.0 - fraction) * period / self.inductance,
        })
    }
}

fn modulus((re, im): (f64, f64)) -> f64 {
    re.hypot(im)
}

/// The poles of `A`, fastest first: the larger-modulus real root from the
/// quadratic formula without cancellation, the other as `det/λ_fast`.
fn poles_of(r: &Rates) -> [(f64, f64); 2] {
    let half_trace = -0.5 * (r.electrical + r.friction);
    let coupling = r.back_emf * r.torque;
    let det = r.electrical * r.friction + coupling;
    let half_gap = 0.5 * (r.electrical - r.friction);
    let delta = half_gap * half_gap - coupling;
    if delta >= 0.0 {
        let fast = half_trace - delta.sqrt();
        [(fast, 0.0), (det / fast, 0.0)]
    } else {
        let im = (-delta).sqrt();
        [(half_trace, im), (half_trace, -im)]
    }
}

/// The RK4 amplification factor `|1 + z + z²/2 + z³/6 + z⁴/24|` at `z = (re, im)`.
fn rk4_amplification(re: f64, im: f64) -> f64 {
    // Horner in complex arithmetic: ((((z/24 + 1/6) z + 1/2) z + 1) z + 1).
    let (mut pr, mut pi) = (1.0 / 24.0, 0.0);
    for c in [1.0 / 6.0, 0.5, 1.0, 1.0] {
        let (nr, ni) = (pr * re - pi * im, pr * im + pi * re);
        pr = nr + c;
        pi = ni;
    }
    pr.hypot(pi)
}

/// The largest `dt` with every pole's `λ dt` inside RK4's stability region (the
/// first exit along the ray from the origin).
fn rk4_limit_of(poles: &[(f64, f64); 2]) -> f64 {
    let mut limit = f64::INFINITY;
    for &(re, im) in poles {
        let size = modulus((re, im));
        let radius = if im == 0.0 {
            RK4_STABILITY_BOUND
        } else {
            let (ur, ui) = (re / size, im / size);
            let outside = |t: f64| rk4_amplification(t * ur, t * ui) > 1.0;
            // Scan for the first exit (the region's radius is ≥ 2.5 in the left
            // half-plane and ≤ 2√2 + ε near the imaginary axis), then bisect.
            let mut hi = 0.01;
            while hi < 4.0 && !outside(hi) {
                hi += 0.01;
            }
            let mut lo = hi - 0.01;
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if outside(mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            lo
        };
        limit = limit.min(radius / size);
    }
    limit
}

/// `(i, ω)` per volt at steady state, `−A⁻¹ B`.
fn steady_gains(r: &Rates) -> (f64, f64) {
    let det = r.electrical * r.friction + r.back_emf * r.torque;
    (r.friction * r.input / det, r.torque * r.input / det)
}

/// `exp(A T)` (row-major) and `Γ = (I − Φ)(−A⁻¹B)` for one motor.
fn zoh(r: &Rates, dt: f64) -> ([f64; 4], [f64; 2]) {
    let half_trace = -0.5 * (r.electrical + r.friction);
    let half_gap = 0.5 * (r.electrical - r.friction);
    let coupling = r.back_emf * r.torque;
    let delta = half_gap * half_gap - coupling;
    // e^{mT} cosh(√δ T) and e^{mT} sinh(√δ T)/√δ, or their trigonometric twins.
    let (c, s) = if delta >= 0.0 {
        let root = delta.sqrt();
        let x = root * dt;
        if x < 1.0 {
            let e = (half_trace * dt).exp();
            let sinhc = if x == 0.0 { 1.0 } else { x.sinh() / x };
            (e * x.cosh(), e * dt * sinhc)
        } else {
            let det = r.electrical * r.friction + coupling;
            let fast = half_trace - root;
            let slow = det / fast;
            let (ef, es) = ((fast * dt).exp(), (slow * dt).exp());
            (0.5 * (es + ef), (es - ef) / (2.0 * root))
        }
    } else {
        let root = (-delta).sqrt();
        let y = root * dt;
        let e = (half_trace * dt).exp();
        (e * y.cos(), e * dt * (y.sin() / y))
    };
    // N = A − m I = [[−half_gap, −K_e/L], [K_t/J, half_gap]].
    let phi = [
        c - s * half_gap,
        -s * r.back_emf,
        s * r.torque,
        c + s * half_gap,
    ];
    let (gi, gw) = steady_gains(r);
    let gamma = [
        (1.0 - phi[0]) * gi - phi[1] * gw,
        -phi[2] * gi + (1.0 - phi[3]) * gw,
    ];
    (phi, gamma)
}

/// Per-lane rates of [`InductiveMotor`]: `R/L`, `K_e/L`, `1/L`, `K_t/J`, `β/J`.
#[derive(Debug, Clone, Copy)]
pub struct InductiveParams<R> {
    electrical: R,
    back_emf: R,
    input: R,
    torque: R,
    friction: R,
}

impl<R: Real> InductiveParams<R> {
    fn lane(&self, l: usize) -> Rates {
        Rates {
            electrical: self.electrical.lane(l),
            back_emf: self.back_emf.lane(l),
            input: self.input.lane(l),
            torque: self.torque.lane(l),
            friction: self.friction.lane(l),
        }
    }
}

impl Dynamics<2, 1> for InductiveMotor {
    const STATE_NAMES: &'static [&'static str] = &["i", "omega"];
    const STATE_UNITS: &'static [&'static str] = &["A", "rad/s"];
    const INPUT_NAMES: &'static [&'static str] = &["e"];
    const INPUT_UNITS: &'static [&'static str] = &["V"];
    type Params<'a, R: Real> = InductiveParams<R>;

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> InductiveParams<R> {
        InductiveParams {
            electrical: g.get(|m| m.coefficients.electrical),
            back_emf: g.get(|m| m.coefficients.back_emf),
            input: g.get(|m| m.coefficients.input),
            torque: g.get(|m| m.coefficients.torque),
            friction: g.get(|m| m.coefficients.friction),
        }
    }
    /// `di/dt = (e − R i − K_e ω)/L` (A/s), `dω/dt = (K_t i − β ω)/J` (rad/s²).
    #[inline(always)]
    fn eval<R: Real>(p: &InductiveParams<R>, x: &[R; 2], u: &[R; 1], _: &SinCos<R>) -> [R; 2] {
        [
            p.input * u[0] - p.electrical * x[0] - p.back_emf * x[1],
            p.torque * x[0] - p.friction * x[1],
        ]
    }
    /// The rate whose product with a step RK4 needs within its real-axis bound
    /// 2.785…: `|λ_fast|` (1/s, the electrical pole) for real poles, and
    /// `2.785… / rk4_stability_limit` for complex ones, so that the rollouts' step
    /// check is RK4's exact limit either way.
    fn fastest_rate(&self) -> Option<f64> {
        Some(RK4_STABILITY_BOUND / self.rk4_limit)
    }
}

impl ExactStep<2, 1> for InductiveMotor {
    /// `Φ` (row-major) and `Γ` of each lane.
    type Coefficients<R: Real> = ([R; 4], [R; 2]);

    fn exact_coefficients<R: Real>(p: &InductiveParams<R>, dt: f64) -> ([R; 4], [R; 2]) {
        let mut phi = [p.electrical; 4];
        let mut gamma = [p.electrical; 2];
        for l in 0..R::LANES {
            let (f, g) = zoh(&p.lane(l), dt);
            for (k, v) in f.into_iter().enumerate() {
                phi[k].set_lane(l, v);
            }
            for (k, v) in g.into_iter().enumerate() {
                gamma[k].set_lane(l, v);
            }
        }
        (phi, gamma)
    }
    #[inline(always)]
    fn exact<R: Real>(
        _: &InductiveParams<R>,
        c: &([R; 4], [R; 2]),
        x: &[R; 2],
        u: &[R; 1],
        _: &SinCos<R>,
        _: f64,
    ) -> [R; 2] {
        let (phi, gamma) = c;
        [
            phi[0] * x[0] + phi[1] * x[1] + gamma[0] * u[0],
            phi[2] * x[0] + phi[3] * x[1] + gamma[1] * u[0],
        ]
    }
}
