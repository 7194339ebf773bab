//! Pulse-width-modulated motor drive (notes §3).
//!
//! The H-bridge driver is a current source: during the "on" part of each switching
//! period it applies the supply `±V_s`, during the "off" part no current flows and the
//! terminal voltage is the back-EMF `e_emf = K_s k_g ω` (ω at the output shaft). With
//! the duty cycle `d` in percent, `−100 ≤ d ≤ 100`, the terminal voltage averaged over
//! a command period `T_1` is
//!
//! ```text
//! e = f(d, ω) = V_s d/100 + e_emf (1 − |d|/100)
//! ```
//!
//! and its inverse (for achievable `e`), with `s = sign(e − e_emf)`, is
//!
//! ```text
//! |d| = 100 (e − e_emf) / (V_s s − e_emf),   d = g(e, ω) = s |d|.
//! ```
//!
//! # Erratum
//! The notes' closed form for `d = g(e, ω)` (end of §3) is `|d|` — it drops the factor
//! `s` — so for `e < e_emf` it returns `+|d|` where `−|d|` is needed, and
//! `f(g(e, ω), ω) ≠ e`. [`PwmDriver::duty_cycle`] returns `d = s|d|` (and `d = 0` at
//! `e = e_emf`), and the tests check `f(g(e, ω), ω) = e` on both branches.
//!
//! The notes also call `ω[k]` in `f` "the angular speed of the motor shaft", but
//! write `e_emf = K_s k_g ω`, which is the back-EMF only for the output-shaft speed
//! (`ω_m = k_g ω_L`, eq. (2), (4)). Here `ω` is the output-shaft speed throughout,
//! as in the motor model.
//!
//! [`PwmMotor`] is the averaged model (a [`DcMotor`] fed `f(d, ω)`, input `d`) and
//! [`SwitchedPwm`] simulates the bang-off-bang waveform itself (notes Fig. 4, 6, 7)
//! exactly, sub-interval by sub-interval, so the two can be compared (the notes'
//! own question: does the switched signal make the motor respond "in the same way"?).

use crate::error::{Error, Result, check};
use crate::integrate::{Dynamics, ExactStep, Input, State, zoh_first_order};
use crate::lanes::{Gather, Real, SinCos};
use crate::motor::{DcMotor, ZohCoefficients};

/// Largest number of switching periods per command period [`SwitchedPwm`] accepts,
/// so that one command cannot make a simulation run for hours.
pub const MAX_PULSES_PER_COMMAND: usize = 10_000_000;

/// Largest output [`SwitchedPwm::switched_edges`] allocates, bytes.
pub const MAX_RESPONSE_BYTES: u128 = 1 << 30;

/// The averaging relation of a PWM driver (notes §3): supply `V_s` and the motor's
/// back-EMF constant `K_s k_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmDriver {
    supply_voltage: f64,
    back_emf_per_speed: f64,
}

/// A duty-cycle command (notes §3): `duty` in percent, `−100 ≤ duty ≤ 100`, and
/// whether the requested voltage was out of reach and had to be saturated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DutyCommand {
    /// Duty cycle `d`, percent in `[−100, 100]`.
    pub duty: f64,
    /// `true` when the requested average voltage could not be produced and `duty`
    /// gives the nearest achievable one instead.
    pub saturated: bool,
}

/// How many requests of a batch conversion ([`PwmDriver::duty_cycles`]) were out
/// of reach and saturated (notes §3: `|e| > V_s` while `|e_emf| ≤ V_s`), so that a
/// saturated command is counted and reported rather than hidden in the duties.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SaturationReport {
    /// Number of saturated requests.
    pub saturated: usize,
    /// Index of the first saturated request, `None` when none was.
    pub first_saturated: Option<usize>,
}

impl SaturationReport {
    /// Count request `index` as saturated (indices arrive in increasing order).
    fn record(&mut self, index: usize) {
        self.saturated += 1;
        self.first_saturated.get_or_insert(index);
    }
}

impl PwmDriver {
    /// A driver with supply `supply_voltage` `V_s` (V, > 0) for a motor whose back-EMF
    /// per output-shaft speed is `back_emf_per_speed` `K_s k_g` (V·s/rad, > 0)
    /// (notes §3).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming the parameter;
    /// [`Error::Invalid`] naming the more extreme of the two when a derived quantity
    /// the driver computes with leaves `(0, ∞)`: the voltage per percent of duty
    /// `V_s/100` (V), the span `200 V_s` of the duty formula's numerator (V), or the
    /// no-load speed `V_s/(K_s k_g)` (rad/s).
    pub fn new(supply_voltage: f64, back_emf_per_speed: f64) -> Result<Self> {
        let supply_voltage = check::positive("supply_voltage", supply_voltage)?;
        let back_emf_per_speed = check::positive("back_emf_per_speed", back_emf_per_speed)?;
        let inputs = [
            ("supply_voltage", supply_voltage),
            ("back_emf_per_speed", back_emf_per_speed),
        ];
        for (quantity, formula, value) in [
            (
                "voltage per percent of duty",
                "supply_voltage / 100",
                supply_voltage / 100.0,
            ),
            (
                "span of the duty formula",
                "200 · supply_voltage",
                200.0 * supply_voltage,
            ),
            (
                "no-load speed",
                "supply_voltage / back_emf_per_speed",
                supply_voltage / back_emf_per_speed,
            ),
        ] {
            check::derived_positive(quantity, formula, value, &inputs)?;
        }
        Ok(Self {
            supply_voltage,
            back_emf_per_speed,
        })
    }

    /// A driver for `motor` (`K_s k_g` = [`DcMotor::back_emf_per_speed`]) with supply
    /// `supply_voltage` (V, > 0). The motor comes first, as in [`PwmMotor::new`] and
    /// the Python `PwmDriver.for_motor(motor, supply_voltage=...)`.
    ///
    /// # Errors
    /// As [`new`](Self::new), naming `supply_voltage`.
    pub fn for_motor(motor: &DcMotor, supply_voltage: f64) -> Result<Self> {
        Self::new(supply_voltage, motor.back_emf_per_speed())
    }

    /// Supply voltage `V_s`, V.
    pub fn supply_voltage(&self) -> f64 {
        self.supply_voltage
    }
    /// Back-EMF constant `K_s k_g`, V per rad/s of output-shaft speed.
    pub fn back_emf_per_speed(&self) -> f64 {
        self.back_emf_per_speed
    }

    /// Average terminal voltage `e = f(d, ω) = V_s d/100 + K_s k_g ω (1 − |d|/100)`
    /// (notes §3), V, for `duty` `d` (percent) and output-shaft `speed` `ω` (rad/s).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] naming `duty` outside `[−100, 100]`;
    /// [`Error::NotFinite`] naming `duty` or `speed`; [`Error::Invalid`] naming
    /// `speed` when the back-EMF overflows.
    pub fn average_voltage(&self, duty: f64, speed: f64) -> Result<f64> {
        let duty = check::in_range("duty", duty, -100.0, 100.0)?;
        let e_emf = self.back_emf(speed)?;
        Ok(self.supply_voltage * duty / 100.0 + e_emf * (1.0 - duty.abs() / 100.0))
    }

    /// `e_emf = K_s k_g ω`, V, refusing a speed whose back-EMF overflows (which
    /// would turn every later formula into NaN).
    fn back_emf(&self, speed: f64) -> Result<f64> {
        let e_emf = self.back_emf_per_speed * check::finite("speed", speed)?;
        if e_emf.is_finite() {
            Ok(e_emf)
        } else {
            Err(Error::Invalid {
                name: "speed",
                value: speed,
                rule: format!(
                    "back-EMF back_emf_per_speed · speed overflows (back_emf_per_speed = {})",
                    self.back_emf_per_speed
                ),
            })
        }
    }

    /// The interval of average voltages the driver can produce at output-shaft
    /// `speed` (rad/s): `f(d, ω)` over `d ∈ [−100, 100]`, which is
    /// `[min(−V_s, e_emf), max(V_s, e_emf)]`, V.
    ///
    /// While `|e_emf| ≤ V_s` this is `[−V_s, V_s]`, the range `|e| ≤ V_s` of notes §3.
    /// When the
    /// shaft is driven faster than the supply could drive it (`|e_emf| > V_s`, e.g.
    /// by the other wheel or a slope), coasting (`d = 0`) averages to `e_emf` itself,
    /// so the interval reaches out to `e_emf`.
    ///
    /// # Errors
    /// [`Error::NotFinite`] naming `speed`, or [`Error::Invalid`] naming it when the
    /// back-EMF overflows.
    pub fn achievable_voltage_range(&self, speed: f64) -> Result<(f64, f64)> {
        let e_emf = self.back_emf(speed)?;
        Ok((
            e_emf.min(-self.supply_voltage),
            e_emf.max(self.supply_voltage),
        ))
    }

    /// The duty cycle `d = g(e, ω) = s |d|` whose average voltage is `voltage` `e`
    /// (V) at output-shaft `speed` `ω` (rad/s) (notes §3, eq. (9), corrected: see the
    /// module's erratum).
    ///
    /// `d = 0` when `e = e_emf`.
    ///
    /// **Two duties for one voltage.** While `|e_emf| ≤ V_s`, `f(·, ω)` is monotone
    /// in `d` and `g` is its inverse. When the back-EMF exceeds the supply
    /// (`|e_emf| > V_s`, the shaft driven from outside), `f` rises from `−V_s` to
    /// `e_emf` and falls back to `+V_s` (for `e_emf > V_s`; mirrored below `−V_s`),
    /// so every voltage between `V_s` and `e_emf` is produced by two duties, one of
    /// each sign: `d_s = s · 100 |e − e_emf| / (V_s + |e_emf|)` with `s = sign(e −
    /// e_emf)` (the notes' branch, returned) and `d_o = −s · 100 |e − e_emf| / (|e_emf|
    /// − V_s)`. The one returned has the smaller magnitude (`V_s + |e_emf| > |e_emf|
    /// − V_s`), so `g(f(d)) = d` only for the duty of that branch: for example
    /// `g(f(100))` is `−100 (e_emf − V_s)/(e_emf + V_s)`, not 100. Both average to
    /// the same voltage (which is all the averaged model sees), the request is met,
    /// and `saturated` is `false`. A `voltage` outside
    /// [`achievable_voltage_range`](Self::achievable_voltage_range) is replaced by the
    /// nearest achievable voltage and the command says `saturated: true`; while
    /// `|e_emf| ≤ V_s` that means `d = ±100` for `|e| > V_s`. With the back-EMF above
    /// the supply and `e` beyond it, the nearest achievable voltage is `e_emf`, so the
    /// saturated command is `d = 0` (full duty would pull the average back to `±V_s`,
    /// further from `e`).
    ///
    /// ```
    /// use diffdrive_core::pwm::PwmDriver;
    /// let driver = PwmDriver::new(5.0, 0.19)?;
    /// // Below the back-EMF the duty is negative (the notes' formula says +10.3).
    /// let cmd = driver.duty_cycle(1.0, 10.0)?;
    /// assert!(cmd.duty < 0.0 && !cmd.saturated);
    /// assert!((driver.average_voltage(cmd.duty, 10.0)? - 1.0).abs() < 1e-12);
    /// # Ok::<(), diffdrive_core::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotFinite`] naming `voltage` or `speed`; [`Error::Invalid`] naming
    /// `speed` when the back-EMF overflows.
    pub fn duty_cycle(&self, voltage: f64, speed: f64) -> Result<DutyCommand> {
        let voltage = check::finite("voltage", voltage)?;
        let (low, high) = self.achievable_voltage_range(speed)?;
        let reachable = voltage.clamp(low, high);
        Ok(DutyCommand {
            duty: self.duty_for_reachable(reachable, speed),
            saturated: reachable != voltage,
        })
    }

    /// [`duty_cycle`](Self::duty_cycle) over a batch: `duties[k] = g(voltages[k],
    /// speeds[k])` (percent), saturating out-of-reach requests, and the count of those
    /// that saturated with the index of the first.
    ///
    /// ```
    /// use diffdrive_core::pwm::PwmDriver;
    /// let driver = PwmDriver::new(6.0, 0.2)?;
    /// let mut duties = [0.0; 4];
    /// let report = driver.duty_cycles(&[3.0, 7.0, -2.0, -9.0], &[0.0; 4], &mut duties)?;
    /// assert_eq!((report.saturated, report.first_saturated), (2, Some(1)));
    /// assert_eq!(duties, [50.0, 100.0, -100.0 / 3.0, -100.0]);
    /// # Ok::<(), diffdrive_core::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Shape`] naming `speeds` or `duties` when its length differs from
    /// `voltages`'s; otherwise the first error of [`duty_cycle`](Self::duty_cycle)
    /// in index order (`duties` then holds the commands before it).
    pub fn duty_cycles(
        &self,
        voltages: &[f64],
        speeds: &[f64],
        duties: &mut [f64],
    ) -> Result<SaturationReport> {
        check_batch(voltages.len(), "speeds", speeds.len())?;
        check_batch(voltages.len(), "duties", duties.len())?;
        self.convert_batch(voltages, speeds, |k, command| duties[k] = command.duty)
    }

    /// [`duty_cycles`](Self::duty_cycles) that also writes each request's
    /// `saturated` flag into `saturated[k]`.
    ///
    /// # Errors
    /// As [`duty_cycles`](Self::duty_cycles), and [`Error::Shape`] naming
    /// `saturated` when its length differs from `voltages`'s.
    pub fn duty_cycles_with_flags(
        &self,
        voltages: &[f64],
        speeds: &[f64],
        duties: &mut [f64],
        saturated: &mut [bool],
    ) -> Result<SaturationReport> {
        check_batch(voltages.len(), "speeds", speeds.len())?;
        check_batch(voltages.len(), "duties", duties.len())?;
        check_batch(voltages.len(), "saturated", saturated.len())?;
        self.convert_batch(voltages, speeds, |k, command| {
            duties[k] = command.duty;
            saturated[k] = command.saturated;
        })
    }

    /// Convert equal-length batches, handing each command to `store` and counting
    /// the saturated ones.
    fn convert_batch(
        &self,
        voltages: &[f64],
        speeds: &[f64],
        mut store: impl FnMut(usize, DutyCommand),
    ) -> Result<SaturationReport> {
        let mut report = SaturationReport::default();
        for (k, (&voltage, &speed)) in voltages.iter().zip(speeds).enumerate() {
            let command = self.duty_cycle(voltage, speed)?;
            if command.saturated {
                report.record(k);
            }
            store(k, command);
        }
        Ok(report)
    }

    /// As [`duty_cycle`](Self::duty_cycle), but a voltage out of reach is an error
    /// instead of a saturated command. Returns the duty cycle, percent.
    ///
    /// # Errors
    /// [`Error::Saturated`] naming `voltage`, with the bound of the achievable
    /// interval it passed as `limit` (its magnitude); [`Error::NotFinite`] naming
    /// `voltage` or `speed`; [`Error::Invalid`] naming `speed` when the back-EMF
    /// overflows.
    pub fn duty_cycle_strict(&self, voltage: f64, speed: f64) -> Result<f64> {
        let voltage = check::finite("voltage", voltage)?;
        let (low, high) = self.achievable_voltage_range(speed)?;
        if voltage > high || voltage < low {
            let limit = if voltage > high { high } else { low };
            return Err(Error::Saturated {
                name: "voltage",
                value: voltage,
                limit: limit.abs(),
            });
        }
        Ok(self.duty_for_reachable(voltage, speed))
    }

    /// `g(e, ω)` for `e` inside the achievable interval. There the denominator
    /// `V_s s − e_emf` has the sign of `s` and does not vanish (e.g. `e > e_emf` is
    /// only reachable when `e_emf < V_s`); the clamp only absorbs rounding.
    fn duty_for_reachable(&self, voltage: f64, speed: f64) -> f64 {
        let e_emf = self.back_emf_per_speed * speed;
        let difference = voltage - e_emf;
        if difference == 0.0 {
            return 0.0;
        }
        let s = difference.signum();
        let magnitude = 100.0 * difference / (self.supply_voltage * s - e_emf);
        s * magnitude.clamp(0.0, 100.0)
    }
}

/// A batch buffer `name` must have `expected` elements (the length of `voltages`).
fn check_batch(expected: usize, name: &'static str, len: usize) -> Result<()> {
    if len == expected {
        Ok(())
    } else {
        Err(Error::Shape {
            name,
            expected: format!("({expected},), the length of `voltages`"),
            got: format!("({len},)"),
        })
    }
}

/// The averaged PWM-driven motor (notes §3 with eq. (8)): state `ω` (rad/s, output
/// shaft), input the duty cycle `d` (percent), with the motor fed `e = f(d, ω)`:
///
/// ```text
/// ω̇ = −k2 ω + k1 f(d, ω) − (β/J) ω = −(k2 |d|/100 + β/J) ω + k1 V_s d/100,
/// ```
///
/// since `k1 K_s k_g = k2`. For a fixed `d` it is linear in `ω`, so it has an exact
/// zero-order-hold step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmMotor {
    motor: DcMotor,
    driver: PwmDriver,
}

impl PwmMotor {
    /// `motor` driven by a PWM driver with supply `supply_voltage` `V_s` (V, > 0)
    /// (notes §3 with eq. (8)).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `supply_voltage`; as
    /// [`PwmDriver::new`]; [`Error::Invalid`] naming the most extreme of
    /// `supply_voltage` and the motor's parameters (`motor.resistance`, …) when the
    /// full-duty forcing `k1 V_s` (rad/s²) or the full-duty steady speed
    /// `k1 V_s/(k2 + β/J)` (rad/s) overflows or underflows to 0.
    pub fn new(motor: DcMotor, supply_voltage: f64) -> Result<Self> {
        let driver = PwmDriver::for_motor(&motor, supply_voltage)?;
        let vs = driver.supply_voltage;
        let inputs = [
            ("supply_voltage", vs),
            ("motor.resistance", motor.resistance()),
            ("motor.torque_constant", motor.torque_constant()),
            ("motor.speed_constant", motor.speed_constant()),
            ("motor.gear_ratio", motor.gear_ratio()),
            ("motor.rotor_inertia", motor.rotor_inertia()),
            ("motor.load_inertia", motor.load_inertia()),
            ("motor.viscous_friction", motor.viscous_friction()),
        ];
        let forcing = check::derived_positive(
            "full-duty forcing k1 V_s",
            "motor.k1 · supply_voltage",
            motor.k1() * vs,
            &inputs,
        )?;
        check::derived_positive(
            "full-duty steady speed k1 V_s/(k2 + β/J)",
            "motor.k1 · supply_voltage / motor.decay_rate",
            forcing / motor.decay_rate(),
            &inputs,
        )?;
        Ok(Self { driver, motor })
    }
    /// The motor.
    pub fn motor(&self) -> &DcMotor {
        &self.motor
    }
    /// The driver (`V_s` and the motor's `K_s k_g`).
    pub fn driver(&self) -> &PwmDriver {
        &self.driver
    }

    /// The steady output-shaft speed at a constant `duty` (percent), rad/s:
    /// `k1 V_s (d/100) / (k2 |d|/100 + β/J)` (notes §9's model-based `f(d)`).
    ///
    /// Without friction it is the no-load speed `±V_s/(K_s k_g)` for every `d ≠ 0`
    /// (the notes' reason for measuring `f` instead); at `d = 0` without friction
    /// every speed is an equilibrium, and `0` (a robot at rest stays at rest) is
    /// returned.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] or [`Error::NotFinite`] naming `duty`.
    pub fn steady_speed(&self, duty: f64) -> Result<f64> {
        let duty = check::in_range("duty", duty, -100.0, 100.0)?;
        let p = Self::params::<f64>(&Gather::one(self));
        let (decay, forcing) = averaged_rates(&p, duty);
        Ok(if forcing == 0.0 { 0.0 } else { forcing / decay })
    }
}

/// Per-lane constants of [`PwmMotor`]: `k2` and `β/J` (1/s), `k1 V_s` (rad/s²).
#[derive(Debug, Clone, Copy)]
pub struct PwmMotorParams<R> {
    k2: R,
    friction_rate: R,
    forcing_gain: R,
}

/// Decay rate `k2 |d|/100 + β/J` (1/s) and forcing `k1 V_s d/100` (rad/s²) of the
/// averaged model at duty `d` (percent), clamped to `[−100, 100]` as the driver would.
#[inline(always)]
fn averaged_rates<R: Real>(p: &PwmMotorParams<R>, duty: R) -> (R, R) {
    let fraction = duty.clamp(-100.0, 100.0) / 100.0;
    (
        p.k2 * fraction.abs() + p.friction_rate,
        p.forcing_gain * fraction,
    )
}

impl Dynamics<1, 1> for PwmMotor {
    const STATE_NAMES: &'static [&'static str] = &["omega"];
    const STATE_UNITS: &'static [&'static str] = &["rad/s"];
    const INPUT_NAMES: &'static [&'static str] = &["d"];
    const INPUT_UNITS: &'static [&'static str] = &["%"];
    type Params<'a, R: Real> = PwmMotorParams<R>;

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> PwmMotorParams<R> {
        PwmMotorParams {
            k2: g.get(|m| m.motor.k2()),
            friction_rate: g.get(|m| m.motor.friction_rate()),
            forcing_gain: g.get(|m| m.motor.k1() * m.driver.supply_voltage),
        }
    }
    /// `ω̇ = −k2 ω + k1 f(d, ω) − (β/J) ω`, rad/s², with `d` clamped to `[−100, 100]`.
    #[inline(always)]
    fn eval<R: Real>(p: &PwmMotorParams<R>, x: &[R; 1], u: &[R; 1], _: &SinCos<R>) -> [R; 1] {
        let (decay, forcing) = averaged_rates(p, u[0]);
        [forcing - decay * x[0]]
    }
    /// `k2 + β/J` (1/s), the decay rate at full duty `|d| = 100`, the largest the
    /// averaged model reaches (it grows with `|d|`), so the worst case for a step.
    fn fastest_rate(&self) -> Option<f64> {
        Some(self.motor.decay_rate())
    }
    /// The duty cycle must lie in `[−100, 100]` % (notes §3).
    #[inline]
    fn check_input(&self, input: &Input<1>) -> Result<()> {
        check::in_range("duty", input[0], -100.0, 100.0).map(drop)
    }
}

impl ExactStep<1, 1> for PwmMotor {
    type Coefficients<R: Real> = ();
    #[inline(always)]
    fn exact_coefficients<R: Real>(_: &PwmMotorParams<R>, _: f64) {}
    /// The averaged model is linear in `ω` at a held duty: its zero-order-hold
    /// solution, with coefficients that depend on the duty of the step.
    #[inline(always)]
    fn exact<R: Real>(
        p: &PwmMotorParams<R>,
        _: &(),
        x: &[R; 1],
        u: &[R; 1],
        _: &SinCos<R>,
        dt: f64,
    ) -> [R; 1] {
        let (decay, forcing) = averaged_rates(p, u[0]);
        let (a, b) = zoh_first_order(decay, R::splat(1.0), dt);
        [a * x[0] + b * forcing]
    }
}

/// The switched (bang-off-bang) PWM waveform (notes §3, Fig. 4, 6, 7): a duty
/// command per command period `T_1`; inside it the driver repeats a switching period
/// `T_2 ≪ T_1`, on for `|d|/100` of it at the start of each period (terminal voltage
/// `sign(d) V_s`) and off for the rest (zero current).
///
/// With a [`DcMotor`] each sub-interval is linear and is stepped exactly:
/// on, `ω̇ = −(k2 + β/J) ω ± k1 V_s`; off, no current so no motor torque,
/// `ω̇ = −(β/J) ω` (`ω̇ = 0` in the notes, which have no friction).
///
/// Without friction the off part leaves `ω` unchanged and the on parts add up to
/// `|d| T/100`, so at the end of every pulse the switched speed equals the averaged
/// one ([`PwmMotor`]) exactly: what differs is the ripple inside each pulse, which
/// shrinks linearly with `T_2`. With friction the on and off steps no longer commute
/// and the speeds at command boundaries differ by `O(T_2)` as well.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchedPwm {
    command_period: f64,
    switching_period: f64,
    pulses_per_command: usize,
}

impl SwitchedPwm {
    /// A waveform with command period `command_period` `T_1` (s, > 0) and switching
    /// period `switching_period` `T_2` (s, > 0), where `T_1` must be a whole number
    /// `n` of switching periods (to a relative 1e-9; the driver restarts its counter
    /// at every command), `1 ≤ n ≤` [`MAX_PULSES_PER_COMMAND`].
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming the parameter;
    /// [`Error::Invalid`] naming `switching_period` when it exceeds `T_1`, does not
    /// divide it, or divides it into too many pulses.
    pub fn new(command_period: f64, switching_period: f64) -> Result<Self> {
        let command_period = check::positive("command_period", command_period)?;
        let switching_period = check::positive("switching_period", switching_period)?;
        let invalid = |rule: String| Error::Invalid {
            name: "switching_period",
            value: switching_period,
            rule,
        };
        let ratio = command_period / switching_period;
        if ratio < 1.0 - 1e-9 {
            return Err(invalid(format!(
                "must not exceed command_period = {command_period}"
            )));
        }
        if ratio > MAX_PULSES_PER_COMMAND as f64 + 0.5 {
            return Err(invalid(format!(
                "command_period / switching_period = {ratio} exceeds \
                 {MAX_PULSES_PER_COMMAND} pulses per command"
            )));
        }
        let pulses = ratio.round();
        if (pulses * switching_period - command_period).abs() > 1e-9 * command_period {
            return Err(invalid(format!(
                "must divide command_period = {command_period} a whole number of times \
                 (ratio {ratio})"
            )));
        }
        Ok(Self {
            command_period,
            switching_period,
            pulses_per_command: pulses as usize,
        })
    }

    /// Command period `T_1`, s.
    pub fn command_period(&self) -> f64 {
        self.command_period
    }
    /// Switching period `T_2`, s.
    pub fn switching_period(&self) -> f64 {
        self.switching_period
    }
    /// Number of switching periods per command period, `T_1/T_2`.
    pub fn pulses_per_command(&self) -> usize {
        self.pulses_per_command
    }

    /// Speeds (rad/s) of the switched waveform at every command boundary
    /// `t = k T_1`, `k = 0..=duties.len()`, starting from `initial_speed` with duty
    /// `duties[k]` (percent) over period `k`.
    ///
    /// # Errors
    /// [`Error::NotFinite`] naming `initial_speed`; [`Error::OutOfRange`] or
    /// [`Error::NotFinite`] naming `duties` for any command outside `[−100, 100]`.
    pub fn switched_response(
        &self,
        drive: &PwmMotor,
        initial_speed: f64,
        duties: &[f64],
    ) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(duties.len() + 1);
        self.run_switched(drive, initial_speed, duties, |_, w, command_end| {
            if command_end {
                out.push(w);
            }
        })?;
        Ok(out)
    }

    /// `(time, speed)` samples (s, rad/s) of the switched waveform at every switching
    /// instant: the start, then for each pulse the end of its on part and the end of
    /// the pulse. Between these instants the speed is monotone (one exponential), so
    /// the samples bound the ripple inside each command period. A pulse at `d = 0`
    /// or `|d| = 100` gives two samples at the same time.
    ///
    /// # Errors
    /// As [`switched_response`](Self::switched_response), and [`Error::TooLarge`]
    /// naming `response` when the output would exceed [`MAX_RESPONSE_BYTES`].
    pub fn switched_edges(
        &self,
        drive: &PwmMotor,
        initial_speed: f64,
        duties: &[f64],
    ) -> Result<Vec<(f64, f64)>> {
        let len = 2 * (duties.len() as u128) * (self.pulses_per_command as u128) + 1;
        let bytes = len * std::mem::size_of::<(f64, f64)>() as u128;
        if bytes > MAX_RESPONSE_BYTES {
            return Err(Error::TooLarge {
                name: "response",
                bytes,
                limit: MAX_RESPONSE_BYTES,
            });
        }
        let mut out = Vec::with_capacity(len as usize);
        self.run_switched(drive, initial_speed, duties, |t, w, _| out.push((t, w)))?;
        Ok(out)
    }

    /// Speeds (rad/s) of the averaged model ([`PwmMotor`], exact step) at every
    /// command boundary, for the same arguments as
    /// [`switched_response`](Self::switched_response).
    ///
    /// # Errors
    /// As [`switched_response`](Self::switched_response).
    pub fn averaged_response(
        &self,
        drive: &PwmMotor,
        initial_speed: f64,
        duties: &[f64],
    ) -> Result<Vec<f64>> {
        let mut w = check::finite("initial_speed", initial_speed)?;
        let mut out = Vec::with_capacity(duties.len() + 1);
        out.push(w);
        for &duty in duties {
            let duty = check::in_range("duties", duty, -100.0, 100.0)?;
            w = drive.exact_step(
                &State::<1>::new(w),
                &Input::<1>::new(duty),
                self.command_period,
            )[0];
            out.push(w);
        }
        Ok(out)
    }

    /// Steps the switched waveform exactly, calling `sample(t, ω, command_end)` at
    /// the start and at every switching instant (`command_end` at `t = k T_1`).
    /// All commands are validated before the first sample.
    fn run_switched(
        &self,
        drive: &PwmMotor,
        initial_speed: f64,
        duties: &[f64],
        mut sample: impl FnMut(f64, f64, bool),
    ) -> Result<()> {
        let mut w = check::finite("initial_speed", initial_speed)?;
        for &duty in duties {
            check::in_range("duties", duty, -100.0, 100.0)?;
        }
        sample(0.0, w, true);
        let m = drive.motor();
        let v_s = drive.driver().supply_voltage();
        let n = self.pulses_per_command;
        let period = self.command_period / n as f64;
        for (k, &duty) in duties.iter().enumerate() {
            let on_time = period * duty.abs() / 100.0;
            let on = ZohCoefficients::first_order(m.decay_rate(), m.k1(), on_time);
            let off = ZohCoefficients::first_order(m.friction_rate(), 0.0, period - on_time);
            let voltage = v_s * duty.signum();
            let command_start = k as f64 * self.command_period;
            for j in 0..n {
                // Times from the command start keep rounding from accumulating.
                let pulse_start = command_start + j as f64 * period;
                w = on.step(w, voltage);
                sample(pulse_start + on_time, w, false);
                w = off.step(w, 0.0);
                let end = if j + 1 == n {
                    (k + 1) as f64 * self.command_period
                } else {
                    pulse_start + period
                };
                sample(end, w, j + 1 == n);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A request is out of reach when it lies outside `[min(−V_s, e_emf),
    /// max(V_s, e_emf)]`, written out here from the notes' average `f(d, ω)` over
    /// `d ∈ [−100, 100]` rather than taken from the driver.
    fn out_of_reach(supply: f64, k: f64, voltage: f64, speed: f64) -> bool {
        let e_emf = k * speed;
        voltage > supply.max(e_emf) || voltage < (-supply).min(e_emf)
    }

    #[test]
    fn batch_counts_every_request_beyond_the_achievable_range() {
        let (supply, k) = (6.0, 0.2);
        let driver = PwmDriver::new(supply, k).unwrap();
        // Voltages across ±2 V_s against speeds whose back-EMF runs past the supply
        // (e_emf up to ±10 V), so both the |e| > V_s and the coasting cases occur.
        let n = 997;
        // The first seven requests are 0 V, always reachable, so the first saturated
        // index is not trivially 0.
        let voltages: Vec<f64> = (0..n)
            .map(|i| {
                if i < 7 {
                    0.0
                } else {
                    -12.0 + 24.0 * ((i * 37) % n) as f64 / (n - 1) as f64
                }
            })
            .collect();
        let speeds: Vec<f64> = (0..n)
            .map(|i| -50.0 + 100.0 * ((i * 11) % n) as f64 / (n - 1) as f64)
            .collect();
        let expected: Vec<bool> = voltages
            .iter()
            .zip(&speeds)
            .map(|(&e, &w)| out_of_reach(supply, k, e, w))
            .collect();
        let count = expected.iter().filter(|&&b| b).count();
        assert!(count > 100 && count < n - 100, "{count} of {n}");
        let mut duties = vec![f64::NAN; n];
        let mut flags = vec![false; n];
        let report = driver
            .duty_cycles_with_flags(&voltages, &speeds, &mut duties, &mut flags)
            .unwrap();
        assert_eq!(report.saturated, count);
        assert_eq!(report.first_saturated, expected.iter().position(|&b| b));
        assert!(report.first_saturated.unwrap() >= 7);
        assert_eq!(flags, expected);
        let mut plain = vec![f64::NAN; n];
        assert_eq!(
            driver.duty_cycles(&voltages, &speeds, &mut plain).unwrap(),
            report
        );
        for k in 0..n {
            let single = driver.duty_cycle(voltages[k], speeds[k]).unwrap();
            assert_eq!((duties[k], plain[k]), (single.duty, single.duty));
            // Reachable requests are met exactly by the averaged voltage.
            if !expected[k] {
                let e = driver.average_voltage(duties[k], speeds[k]).unwrap();
                assert!((e - voltages[k]).abs() < 1e-12 * supply, "k = {k}");
            }
        }
    }

    #[test]
    fn batch_without_saturation_reports_none_and_first_index_is_the_first() {
        let driver = PwmDriver::new(5.0, 0.19).unwrap();
        let mut duties = [0.0; 3];
        let report = driver
            .duty_cycles(&[1.0, -4.0, 5.0], &[0.0, 3.0, 1.0], &mut duties)
            .unwrap();
        assert_eq!(report, SaturationReport::default());
        let report = driver
            .duty_cycles(&[1.0, 5.5, -9.0], &[0.0; 3], &mut duties)
            .unwrap();
        assert_eq!((report.saturated, report.first_saturated), (2, Some(1)));
        assert_eq!(&duties[1..], &[100.0, -100.0]);
        let empty = driver.duty_cycles(&[], &[], &mut []).unwrap();
        assert_eq!(empty, SaturationReport::default());
    }

    #[test]
    fn batch_refuses_mismatched_lengths_and_bad_values_by_name() {
        let driver = PwmDriver::new(5.0, 0.19).unwrap();
        let mut duties = [0.0; 2];
        assert!(matches!(
            driver.duty_cycles(&[1.0, 2.0], &[0.0], &mut duties),
            Err(Error::Shape { name: "speeds", .. })
        ));
        assert!(matches!(
            driver.duty_cycles(&[1.0], &[0.0], &mut duties),
            Err(Error::Shape { name: "duties", .. })
        ));
        assert!(matches!(
            driver.duty_cycles_with_flags(&[1.0, 2.0], &[0.0; 2], &mut duties, &mut [false]),
            Err(Error::Shape {
                name: "saturated",
                ..
            })
        ));
        assert!(matches!(
            driver.duty_cycles(&[1.0, f64::NAN], &[0.0; 2], &mut duties),
            Err(Error::NotFinite {
                name: "voltage",
                ..
            })
        ));
        assert!(matches!(
            driver.duty_cycles(&[1.0, 2.0], &[0.0, f64::INFINITY], &mut duties),
            Err(Error::NotFinite { name: "speed", .. })
        ));
    }
}
