//! A battery under load: internal resistance, an open-circuit voltage that falls with
//! the state of charge, the supply the PWM drivers actually see, brown-out, and the
//! life along a trajectory (beyond notes §4, which take the voltage as constant).
//!
//! # Model
//! The battery is an ideal source `V_oc(s)` behind an internal resistance `R_b` (Ω),
//! with state of charge `s ∈ [0, 1]` and capacity `Q` (A·h):
//!
//! ```text
//! V_t = V_oc(s) − R_b I,        ds/dt = −I / (3600 Q),
//! ```
//!
//! `I` the current drawn (A, negative when charging), `V_t` the terminal voltage (V).
//! `V_oc(s)` is an [`OcvCurve`]: piecewise linear through user points, validated
//! non-decreasing (a battery's voltage falls as it drains). The default,
//! [`OcvCurve::lithium_ion_cell`], samples the fit that M. Chen and G. A.
//! Rincón-Mora published for a 850 mA·h lithium-ion polymer cell ("Accurate
//! electrical battery model capable of predicting runtime and I–V performance",
//! *IEEE Trans. Energy Conversion* 21(2), 504–511, 2006):
//! `V_oc(s) = −1.031 e^{−35 s} + 3.685 + 0.2156 s − 0.1178 s² + 0.3201 s³` V, from
//! 2.654 V empty to 4.103 V full. The same paper's series resistance is
//! `0.07446 + 0.1562 e^{−24.37 s}` Ω, about 0.075 Ω above 20 % charge; here `R_b` is
//! one constant.
//!
//! # The supply the PWM drivers see
//! Each averaged H-bridge of notes §3 connects its motor to the supply `V_s` for
//! `|d_k|` of each period (`d_k` = duty/100, sign `s_k`) and lets no current flow
//! otherwise, so with the on-current `i_k = (s_k V_s − e_k)/R_k` (back-EMF
//! `e_k = K_s k_g ω_k`, armature resistance `R_k`) the battery delivers on average
//!
//! ```text
//! I = Σ_k |d_k| s_k i_k = Σ_k (|d_k| V_s − d_k e_k) / R_k .
//! ```
//!
//! With `V_s = V_oc − R_b I` this is linear in `V_s`:
//!
//! ```text
//! V_s = (V_oc + R_b Σ_k d_k e_k / R_k) / (1 + R_b Σ_k |d_k| / R_k),
//! ```
//!
//! always solvable (the denominator is ≥ 1) and equal to `V_oc` when `R_b = 0` or no
//! bridge conducts ([`LoadedBattery::pwm_supply`]). A wheel driven faster than its
//! duty alone would turn it (`d_k e_k > |d_k| V_s`) returns current and lifts `V_s`.
//! (A bridge whose off part shorts the winding and a winding inductive enough to keep
//! the current ripple-free, see [`crate::inductive_motor`], would instead draw
//! `d_k (d_k V_s − e_k)/R_k`; the notes' model, used throughout the library, is the
//! one above.)
//!
//! # Brown-out and life along a trajectory
//! [`LoadedBattery::drain`] integrates `s` over a rollout's wheel speeds and duty
//! cycles (the trapezoid rule on `I` with each step's duties held, a Heun predictor
//! for the state of charge), records the supply at both ends of every step, and
//! reports the first sample where `V_s` falls below a brown-out threshold. The wheel
//! speeds are taken as given (from a rollout at a fixed supply, for instance), so the
//! result is what the battery sees along that trajectory: to first order in the sag.
//! [`BatteryDrain::life`] sets the mission, repeated until the charge is spent, side
//! by side with the notes' constant-power figure `V · Ah / P̄` and the stiff-supply
//! electrical figure of [`crate::energy`].
//!
//! [`BatteryPwmDrive`] is the same circuit inside the dynamics: the coupled PWM drive
//! of notes §3 + §5 whose drivers switch the sagging `V_s`, with the state of charge
//! as a sixth state, so a batched rollout integrates the battery with the robot.
//!
//! At a constant power `P` (W) the current is the smaller root of `R_b I² − V_oc I +
//! P = 0`, so the terminal voltage is `V_t = (V_oc + √(V_oc² − 4 R_b P))/2` and the
//! life is `T = (Q/P) ∫ V_t ds` hours ([`LoadedBattery::life_hours_at_power`]): the
//! notes' `V · Ah / P` when `R_b = 0` and the curve is flat.

use crate::battery::Battery;
use crate::dynamics::{Chassis, CoupledDrive, CoupledParams, WheelDrive};
use crate::error::{Error, Result, check};
use crate::identification::strictly_increasing;
use crate::integrate::{Dynamics, Input};
use crate::lanes::{Gather, Real, SinCos};
use crate::motor::DcMotor;

/// Seconds per hour.
const SECONDS_PER_HOUR: f64 = 3600.0;

/// Open-circuit voltage against state of charge: piecewise linear through points
/// `(s_j, V_j)`, `s` from 0 (empty) to 1 (full), `V` in volts, non-decreasing.
#[derive(Debug, Clone, PartialEq)]
pub struct OcvCurve {
    soc: Vec<f64>,
    voltage: Vec<f64>,
}

/// The fit of Chen and Rincón-Mora (2006) for one lithium-ion polymer cell, V (see
/// the [module docs](self)).
fn chen_rincon_mora(s: f64) -> f64 {
    -1.031 * (-35.0 * s).exp() + 3.685 + 0.2156 * s - 0.1178 * s * s + 0.3201 * s * s * s
}

impl OcvCurve {
    /// The curve through `soc` (dimensionless, strictly increasing from exactly 0 to
    /// exactly 1) and `voltage` (V, finite, > 0, non-decreasing), equal lengths ≥ 2.
    ///
    /// # Errors
    /// [`Error::Shape`] naming `voltage` when the lengths differ or there are fewer
    /// than two points; [`Error::NotFinite`] naming `soc` or `voltage`;
    /// [`Error::Invalid`] naming `soc` when it does not start at 0 or end at 1;
    /// [`Error::NotMonotone`] naming `soc`; [`Error::NotPositive`] naming `voltage`;
    /// [`Error::Invalid`] naming `voltage` at the first point below its predecessor.
    pub fn new(soc: &[f64], voltage: &[f64]) -> Result<Self> {
        if soc.len() != voltage.len() || soc.len() < 2 {
            return Err(Error::Shape {
                name: "voltage",
                expected: format!("({},) to match `soc`, at least 2 points", soc.len()),
                got: format!("({},)", voltage.len()),
            });
        }
        for &s in soc {
            check::finite("soc", s)?;
        }
        for &v in voltage {
            check::positive("voltage", v)?;
        }
        let (first, last) = (soc[0], soc[soc.len() - 1]);
        if first != 0.0 || last != 1.0 {
            let value = if first != 0.0 { first } else { last };
            return Err(Error::Invalid {
                name: "soc",
                value,
                rule: format!(
                    "the points must span the whole charge, from soc = 0 (empty) to soc = 1 \
                     (full); they run from {first} to {last}"
                ),
            });
        }
        strictly_increasing("soc", soc)?;
        if let Some(j) = voltage.windows(2).position(|w| w[1] < w[0]) {
            return Err(Error::Invalid {
                name: "voltage",
                value: voltage[j + 1],
                rule: format!(
                    "the open-circuit voltage must not fall as the charge rises, but point {} \
                     (soc = {}) is below point {j} ({} V)",
                    j + 1,
                    soc[j + 1],
                    voltage[j]
                ),
            });
        }
        Ok(Self {
            soc: soc.to_vec(),
            voltage: voltage.to_vec(),
        })
    }

    /// A flat curve at `voltage` (V, > 0): the notes' constant-voltage battery.
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `voltage`.
    pub fn flat(voltage: f64) -> Result<Self> {
        Self::new(&[0.0, 1.0], &[voltage, voltage])
    }

    /// One lithium-ion cell: the published fit of Chen and Rincón-Mora (2006, see the
    /// [module docs](self)) sampled at 41 points (every 0.005 below `s = 0.1`, where
    /// the exponential bends the curve, every 0.025 up to 0.2 and every 0.05 above);
    /// the straight lines stay within 5 mV of the fit. 2.654 V empty, 4.103 V full.
    pub fn lithium_ion_cell() -> Self {
        let mut soc: Vec<f64> = (0..20).map(|k| 0.005 * k as f64).collect();
        soc.extend((0..4).map(|k| 0.1 + 0.025 * k as f64));
        soc.extend((0..=16).map(|k| 0.2 + 0.05 * k as f64));
        let last = soc.len() - 1;
        soc[last] = 1.0;
        let voltage = soc.iter().map(|&s| chen_rincon_mora(s)).collect();
        Self { soc, voltage }
    }

    /// The curve of `cells` identical cells in series (voltages times `cells`, > 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `cells`; as
    /// [`new`](Self::new) naming `voltage` if a product overflows.
    pub fn in_series(&self, cells: f64) -> Result<Self> {
        let cells = check::positive("cells", cells)?;
        let voltage: Vec<f64> = self.voltage.iter().map(|v| v * cells).collect();
        Self::new(&self.soc, &voltage)
    }

    /// The points' states of charge (dimensionless, 0 to 1).
    pub fn soc(&self) -> &[f64] {
        &self.soc
    }
    /// The points' open-circuit voltages, V.
    pub fn voltages(&self) -> &[f64] {
        &self.voltage
    }
    /// `V_oc(s)`, V, by linear interpolation; `s` outside `[0, 1]` is clamped to it
    /// (NaN gives NaN).
    pub fn voltage(&self, soc: f64) -> f64 {
        if soc.is_nan() {
            return f64::NAN;
        }
        let s = soc.clamp(0.0, 1.0);
        // The segment [s_j, s_{j+1}] holding s (the last one for s = 1).
        let j = self
            .soc
            .partition_point(|&x| x <= s)
            .clamp(1, self.soc.len() - 1)
            - 1;
        let (s0, s1) = (self.soc[j], self.soc[j + 1]);
        let (v0, v1) = (self.voltage[j], self.voltage[j + 1]);
        v0 + (v1 - v0) * (s - s0) / (s1 - s0)
    }
    /// `∫₀¹ V_oc(s) ds`, V: the mean open-circuit voltage over a full discharge (the
    /// trapezoid rule, exact for the piecewise-linear curve). Times `3600 Q` it is the
    /// stored energy in joules.
    pub fn mean_voltage(&self) -> f64 {
        self.soc
            .windows(2)
            .zip(self.voltage.windows(2))
            .map(|(s, v)| 0.5 * (s[1] - s[0]) * (v[0] + v[1]))
            .sum()
    }
}

/// A battery with internal resistance and a state-of-charge-dependent open-circuit
/// voltage (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedBattery {
    ocv: OcvCurve,
    capacity_amp_hours: f64,
    internal_resistance: f64,
}

/// The supply of the PWM drivers at one instant, from [`LoadedBattery::pwm_supply`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supply {
    /// Open-circuit voltage `V_oc(s)`, V.
    pub open_circuit_voltage: f64,
    /// The terminal voltage the drivers switch, `V_s`, V.
    pub supply_voltage: f64,
    /// The battery current `I`, A (negative when the wheels return energy).
    pub current: f64,
}

impl Supply {
    /// The sag `V_oc − V_s = R_b I`, V.
    pub fn sag(&self) -> f64 {
        self.open_circuit_voltage - self.supply_voltage
    }
    /// Power delivered at the terminals `V_s I`, W.
    pub fn power(&self) -> f64 {
        self.supply_voltage * self.current
    }
}

/// One PWM-driven motor as a load on the supply: `duty` `d` (percent, in
/// `[−100, 100]`), back-EMF `e = K_s k_g ω` (V) and armature resistance `R` (Ω, > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmLoad {
    duty: f64,
    back_emf: f64,
    resistance: f64,
}

impl PwmLoad {
    /// The load of `motor` at `duty` (percent, in `[−100, 100]`) and output-shaft
    /// `speed` `ω` (rad/s).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] or [`Error::NotFinite`] naming `duty`;
    /// [`Error::NotFinite`] naming `speed`.
    pub fn new(motor: &DcMotor, duty: f64, speed: f64) -> Result<Self> {
        Ok(Self {
            duty: check::in_range("duty", duty, -100.0, 100.0)?,
            back_emf: motor.back_emf(check::finite("speed", speed)?),
            resistance: motor.resistance(),
        })
    }
    /// Duty cycle, percent.
    pub fn duty(&self) -> f64 {
        self.duty
    }
    /// Back-EMF `K_s k_g ω`, V.
    pub fn back_emf(&self) -> f64 {
        self.back_emf
    }
    /// The current this load draws from a supply at `supply_voltage` `V_s` (V):
    /// `(|d| V_s − d e)/R` with `d` = duty/100, A.
    pub fn battery_current(&self, supply_voltage: f64) -> f64 {
        let d = self.duty / 100.0;
        (d.abs() * supply_voltage - d * self.back_emf) / self.resistance
    }
}

/// The first sample at which the supply fell below the brown-out threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrownOut {
    /// Index of the sample (into the trajectory's `times`).
    pub index: usize,
    /// Its time, s.
    pub time: f64,
    /// The supply voltage there, V.
    pub supply_voltage: f64,
}

/// Battery life of a repeated mission, hours, three ways (from [`BatteryDrain::life`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LifeComparison {
    /// The notes' `V · Ah / P̄` with the rated `V`, `Ah` of the battery given and the
    /// mission's mean power at the terminals `P̄` (§4).
    pub constant_power: f64,
    /// The same with the power the motors would draw from a stiff supply at the
    /// open-circuit voltage of the start (no sag; [`crate::energy`]'s figure).
    pub stiff_supply: f64,
    /// From the charge: `Q (s_start − s_cutoff)` over the mission's mean current, with
    /// the supply sagging; `s_cutoff` = 0.
    pub charge: f64,
}

/// A battery's state along a trajectory, from [`LoadedBattery::drain`].
#[derive(Debug, Clone, PartialEq)]
pub struct BatteryDrain {
    /// Sample times `t_k`, s (`n` of them).
    pub times: Vec<f64>,
    /// The battery's capacity `Q`, A·h.
    pub capacity_amp_hours: f64,
    /// State of charge at each sample (dimensionless, `n`).
    pub soc: Vec<f64>,
    /// Supply at the start of each step, with that step's duties (`n − 1`).
    pub start: Vec<Supply>,
    /// Supply at the end of each step, still with that step's duties (`n − 1`).
    pub end: Vec<Supply>,
    /// Charge drawn, A·h (`Q (s_0 − s_{n−1})`).
    pub charge_amp_hours: f64,
    /// Energy delivered at the terminals `∫ V_s I dt`, J.
    pub energy: f64,
    /// Energy the same duties would draw at a stiff supply `V_oc(s_0)`, J.
    pub stiff_supply_energy: f64,
    /// The first sample where `V_s` fell below the threshold, if any.
    pub brown_out: Option<BrownOut>,
}

impl BatteryDrain {
    /// Duration `t_{n−1} − t_0`, s.
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }
    /// Lowest supply voltage along the trajectory, V.
    pub fn min_supply_voltage(&self) -> f64 {
        self.start
            .iter()
            .chain(&self.end)
            .map(|s| s.supply_voltage)
            .fold(f64::INFINITY, f64::min)
    }
    /// Mean battery current `charge / duration`, A.
    pub fn mean_current(&self) -> f64 {
        self.charge_amp_hours * SECONDS_PER_HOUR / self.duration()
    }
    /// Battery life, hours, when the mission is repeated, three ways (see
    /// [`LifeComparison`]); `rated` gives the notes' `V · Ah`, and the charge-based
    /// figure spends the charge `s_0` of the first sample.
    ///
    /// # Errors
    /// [`Error::NotPositive`] naming `mission_energy` or `mission_charge` when the
    /// mission draws nothing (or returns more than it draws).
    pub fn life(&self, rated: &Battery) -> Result<LifeComparison> {
        let duration = self.duration();
        let energy = check::positive("mission_energy", self.energy)?;
        let stiff = check::positive("mission_energy", self.stiff_supply_energy)?;
        let charge = check::positive("mission_charge", self.charge_amp_hours)?;
        let hours = duration / SECONDS_PER_HOUR;
        Ok(LifeComparison {
            constant_power: rated.energy_joules() / energy * hours,
            stiff_supply: rated.energy_joules() / stiff * hours,
            charge: self.capacity_amp_hours * self.soc[0] / charge * hours,
        })
    }
}

/// Gauss–Legendre nodes on [−1, 1] and weights, 5 points (exact for degree 9).
const GAUSS: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

impl LoadedBattery {
    /// A battery of open-circuit curve `ocv`, `capacity_amp_hours` `Q` (A·h, > 0) and
    /// `internal_resistance` `R_b` (Ω, ≥ 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`], [`Error::NotPositive`] or [`Error::Negative`] naming the
    /// parameter.
    pub fn new(ocv: OcvCurve, capacity_amp_hours: f64, internal_resistance: f64) -> Result<Self> {
        Ok(Self {
            ocv,
            capacity_amp_hours: check::positive("capacity_amp_hours", capacity_amp_hours)?,
            internal_resistance: check::non_negative("internal_resistance", internal_resistance)?,
        })
    }
    /// The notes' battery of rated `voltage` (V) and `capacity_amp_hours` (A·h), flat,
    /// with `internal_resistance` `R_b` (Ω, ≥ 0).
    ///
    /// # Errors
    /// As [`OcvCurve::flat`] and [`new`](Self::new).
    pub fn flat(voltage: f64, capacity_amp_hours: f64, internal_resistance: f64) -> Result<Self> {
        Self::new(
            OcvCurve::flat(voltage)?,
            capacity_amp_hours,
            internal_resistance,
        )
    }
    /// Two lithium-ion cells in series ([`OcvCurve::lithium_ion_cell`], 5.3–8.2 V,
    /// 7.4 V nominal), 1.5 A·h as the notes' example, `R_b` = 0.15 Ω (twice the
    /// published cell's 0.075 Ω). Illustrative: a pack of its kind, not a datasheet.
    pub fn illustrative_two_cell() -> Self {
        Self {
            ocv: OcvCurve::lithium_ion_cell()
                .in_series(2.0)
                .expect("a valid curve times 2 is valid"),
            capacity_amp_hours: 1.5,
            internal_resistance: 0.15,
        }
    }
    /// The open-circuit curve.
    pub fn ocv(&self) -> &OcvCurve {
        &self.ocv
    }
    /// Capacity `Q`, A·h.
    pub fn capacity_amp_hours(&self) -> f64 {
        self.capacity_amp_hours
    }
    /// Internal resistance `R_b`, Ω.
    pub fn internal_resistance(&self) -> f64 {
        self.internal_resistance
    }
    /// Open-circuit voltage `V_oc(s)` at state of charge `soc` (clamped to `[0, 1]`), V.
    pub fn open_circuit_voltage(&self, soc: f64) -> f64 {
        self.ocv.voltage(soc)
    }
    /// Terminal voltage `V_oc(s) − R_b I` (V) at state of charge `soc` while drawing
    /// `current` `I` (A).
    pub fn terminal_voltage(&self, soc: f64, current: f64) -> f64 {
        self.ocv.voltage(soc) - self.internal_resistance * current
    }
    /// The supply `V_s` and battery current of PWM drivers with `loads` at state of
    /// charge `soc`: the linear solve of the [module docs](self#the-supply-the-pwm-drivers-see).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] or [`Error::NotFinite`] naming `soc` (in `[0, 1]`).
    pub fn pwm_supply(&self, soc: f64, loads: &[PwmLoad]) -> Result<Supply> {
        let soc = check::in_range("soc", soc, 0.0, 1.0)?;
        Ok(self.supply_unchecked(soc, loads))
    }

    fn supply_unchecked(&self, soc: f64, loads: &[PwmLoad]) -> Supply {
        let ocv = self.ocv.voltage(soc);
        let rb = self.internal_resistance;
        let (mut conductance, mut forcing) = (0.0, 0.0);
        for load in loads {
            let d = load.duty / 100.0;
            conductance += d.abs() / load.resistance;
            forcing += d * load.back_emf / load.resistance;
        }
        let supply_voltage = (ocv + rb * forcing) / (1.0 + rb * conductance);
        Supply {
            open_circuit_voltage: ocv,
            supply_voltage,
            current: conductance * supply_voltage - forcing,
        }
    }

    /// The current (A) that delivers `power_watts` `P` (W, ≥ 0) at the terminals at
    /// state of charge `soc`: the smaller root of `R_b I² − V_oc I + P = 0`
    /// (`P/V_oc` when `R_b = 0`).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] naming `soc`; [`Error::NotFinite`] or [`Error::Negative`]
    /// naming `power_watts`; [`Error::Invalid`] naming `power_watts` above the most the
    /// battery can deliver there, `V_oc² / (4 R_b)`.
    pub fn current_for_power(&self, soc: f64, power_watts: f64) -> Result<f64> {
        let soc = check::in_range("soc", soc, 0.0, 1.0)?;
        let power = check::non_negative("power_watts", power_watts)?;
        let v = self.ocv.voltage(soc);
        match self.terminal_at_power(v, power) {
            Some(vt) => Ok(power / vt),
            None => Err(Error::Invalid {
                name: "power_watts",
                value: power,
                rule: format!(
                    "exceeds the most the battery delivers at soc = {soc}, V_oc² / (4 R_b) = {} W",
                    v * v / (4.0 * self.internal_resistance)
                ),
            }),
        }
    }

    /// `V_t = (V + √(V² − 4 R_b P))/2` at open-circuit `v`, or `None` when `P` exceeds
    /// `V²/(4 R_b)`.
    fn terminal_at_power(&self, v: f64, power: f64) -> Option<f64> {
        let disc = v * v - 4.0 * self.internal_resistance * power;
        (disc >= 0.0).then(|| 0.5 * (v + disc.sqrt()))
    }

    /// Battery life (hours) from full charge at a constant terminal power `power_watts`
    /// `P` (W, > 0) until the terminal voltage falls below `cutoff_voltage` (V, ≥ 0;
    /// 0 to drain it completely) or the power can no longer be delivered:
    /// `T = (Q/P) ∫ V_t(s) ds` over the charge above the cutoff (5-point
    /// Gauss–Legendre on each segment of the curve). With `R_b = 0` and a flat curve it
    /// is the notes' `V · Ah / P` (2.55 h for their 5 V, 1.5 A·h, 2.94 W).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `power_watts`;
    /// [`Error::NotFinite`] or [`Error::Negative`] naming `cutoff_voltage`.
    pub fn life_hours_at_power(&self, power_watts: f64, cutoff_voltage: f64) -> Result<f64> {
        let power = check::positive("power_watts", power_watts)?;
        let cutoff = check::non_negative("cutoff_voltage", cutoff_voltage)?;
        let terminal = |s: f64| {
            self.terminal_at_power(self.ocv.voltage(s), power)
                .filter(|&vt| vt >= cutoff)
        };
        if terminal(1.0).is_none() {
            return Ok(0.0);
        }
        // The lowest charge that still delivers: V_t rises with s, so bisect.
        let start = if terminal(0.0).is_some() {
            0.0
        } else {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if terminal(mid).is_some() {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        };
        let mut integral = 0.0;
        for w in self.ocv.soc.windows(2) {
            let (a, b) = (w[0].max(start), w[1]);
            if b <= a {
                continue;
            }
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            for (x, weight) in GAUSS {
                integral += weight * half * terminal(mid + half * x).unwrap_or(0.0);
            }
        }
        Ok(self.capacity_amp_hours * integral / power)
    }

    /// The battery along a trajectory of a two-wheeled robot driven by PWM (see the
    /// [module docs](self#brown-out-and-life-along-a-trajectory)): `times` `t_k` (s,
    /// strictly increasing, `n ≥ 2`), output-shaft `speeds` `(ω_r, ω_l)` (rad/s) at
    /// those times, `duties` `(d_r, d_l)` (percent, in `[−100, 100]`), one per step
    /// (`n − 1`), held over it; motors `right_motor` and `left_motor`; starting state
    /// of charge `initial_soc` (in `[0, 1]`); `brown_out_voltage` (V, ≥ 0) the supply
    /// below which the electronics reset.
    ///
    /// # Errors
    /// [`Error::Shape`] naming `times`, `speeds` or `duties`; [`Error::NotFinite`]
    /// naming `times` or `speed`; [`Error::NotMonotone`] naming `times`;
    /// [`Error::OutOfRange`] naming `duty` or `initial_soc`; [`Error::Negative`]
    /// naming `brown_out_voltage`. The state of charge is clamped at 0: past empty,
    /// the curve's first voltage holds.
    #[allow(clippy::too_many_arguments)]
    pub fn drain(
        &self,
        right_motor: &DcMotor,
        left_motor: &DcMotor,
        times: &[f64],
        speeds: &[[f64; 2]],
        duties: &[[f64; 2]],
        initial_soc: f64,
        brown_out_voltage: f64,
    ) -> Result<BatteryDrain> {
        let soc0 = check::in_range("initial_soc", initial_soc, 0.0, 1.0)?;
        let threshold = check::non_negative("brown_out_voltage", brown_out_voltage)?;
        let n = times.len();
        if n < 2 {
            return Err(Error::Shape {
                name: "times",
                expected: "at least 2 samples".into(),
                got: format!("({n},)"),
            });
        }
        for &t in times {
            check::finite("times", t)?;
        }
        strictly_increasing("times", times)?;
        if speeds.len() != n {
            return Err(Error::Shape {
                name: "speeds",
                expected: format!("({n}, 2) to match `times`"),
                got: format!("({}, 2)", speeds.len()),
            });
        }
        if duties.len() != n - 1 {
            return Err(Error::Shape {
                name: "duties",
                expected: format!("({}, 2), one per step of `times`", n - 1),
                got: format!("({}, 2)", duties.len()),
            });
        }
        let loads = |k: usize, at: usize| -> Result<[PwmLoad; 2]> {
            Ok([
                PwmLoad::new(right_motor, duties[k][0], speeds[at][0])?,
                PwmLoad::new(left_motor, duties[k][1], speeds[at][1])?,
            ])
        };
        let charge_rate = 1.0 / (SECONDS_PER_HOUR * self.capacity_amp_hours);
        let stiff = Self {
            internal_resistance: 0.0,
            ocv: OcvCurve::flat(self.ocv.voltage(soc0))?,
            ..self.clone()
        };
        let mut soc = Vec::with_capacity(n);
        let (mut start, mut end) = (Vec::with_capacity(n - 1), Vec::with_capacity(n - 1));
        let (mut energy, mut stiff_energy) = (0.0, 0.0);
        let mut brown_out = None;
        let mut s = soc0;
        soc.push(s);
        for k in 0..n - 1 {
            let dt = times[k + 1] - times[k];
            let (at_start, at_end) = (loads(k, k)?, loads(k, k + 1)?);
            let a = self.supply_unchecked(s, &at_start);
            // Heun: the end of the step at the charge predicted by its start.
            let predicted = (s - dt * a.current * charge_rate).clamp(0.0, 1.0);
            let b = self.supply_unchecked(predicted, &at_end);
            s = (s - 0.5 * dt * (a.current + b.current) * charge_rate).clamp(0.0, 1.0);
            energy += 0.5 * dt * (a.power() + b.power());
            let (sa, sb) = (
                stiff.supply_unchecked(soc0, &at_start),
                stiff.supply_unchecked(soc0, &at_end),
            );
            stiff_energy += 0.5 * dt * (sa.power() + sb.power());
            if brown_out.is_none() {
                for (index, supply) in [(k, a), (k + 1, b)] {
                    if supply.supply_voltage < threshold {
                        brown_out = Some(BrownOut {
                            index,
                            time: times[index],
                            supply_voltage: supply.supply_voltage,
                        });
                        break;
                    }
                }
            }
            soc.push(s);
            start.push(a);
            end.push(b);
        }
        Ok(BatteryDrain {
            times: times.to_vec(),
            capacity_amp_hours: self.capacity_amp_hours,
            charge_amp_hours: self.capacity_amp_hours * (soc0 - s),
            soc,
            start,
            end,
            energy,
            stiff_supply_energy: stiff_energy,
            brown_out,
        })
    }
}

/// The coupled PWM drive (notes §3 + §5, as
/// [`PwmCoupledDrive`](crate::dynamics::PwmCoupledDrive)) fed by a [`LoadedBattery`]:
/// state `(x, y, ψ, ω_r, ω_l, s)` (m, m, rad, rad/s, rad/s, state of charge),
/// input `(d_r, d_l)` (percent, in `[−100, 100]`).
///
/// At every evaluation the drivers' supply is the `V_s` of the
/// [module docs](self#the-supply-the-pwm-drivers-see) at the current charge and wheel
/// speeds, each wheel sees the notes' averaged voltage
/// `f(d, ω) = V_s d/100 + K_s k_g ω (1 − |d|/100)` of that `V_s`, and
/// `ṡ = −I/(3600 Q)`. With `R_b = 0` and a flat curve it is `PwmCoupledDrive` on a
/// constant supply, plus the charge. Below `s = 0` the battery is past empty and the
/// curve's first voltage holds.
#[derive(Debug, Clone, PartialEq)]
pub struct BatteryPwmDrive {
    drive: CoupledDrive,
    battery: LoadedBattery,
    chassis: Chassis,
    motors: [DcMotor; 2],
    hub_and_wheel_inertia: f64,
    /// `K_s k_g` of the right and left motors, V·s/rad.
    back_emf_per_speed: [f64; 2],
    /// Armature resistances of the right and left motors, Ω.
    resistance: [f64; 2],
}

impl BatteryPwmDrive {
    /// Chassis, wheels and drivers from two motors (which may differ), each turning a
    /// wheel of own inertia `hub_and_wheel_inertia` `J_hub + J_wheel` (kg·m², ≥ 0), both
    /// drivers on `battery`.
    ///
    /// # Errors
    /// As [`WheelDrive::from_motor`] and [`CoupledDrive::try_new`].
    pub fn from_motors(
        chassis: Chassis,
        right_motor: &DcMotor,
        left_motor: &DcMotor,
        hub_and_wheel_inertia: f64,
        battery: LoadedBattery,
    ) -> Result<Self> {
        let drive = CoupledDrive::try_new(
            chassis,
            WheelDrive::from_motor(right_motor, hub_and_wheel_inertia)?,
            WheelDrive::from_motor(left_motor, hub_and_wheel_inertia)?,
        )?;
        Ok(Self {
            drive,
            battery,
            chassis,
            motors: [*right_motor, *left_motor],
            hub_and_wheel_inertia,
            back_emf_per_speed: [
                right_motor.back_emf_per_speed(),
                left_motor.back_emf_per_speed(),
            ],
            resistance: [right_motor.resistance(), left_motor.resistance()],
        })
    }
    /// The voltage-driven model underneath.
    pub fn drive(&self) -> &CoupledDrive {
        &self.drive
    }
    /// The battery.
    pub fn battery(&self) -> &LoadedBattery {
        &self.battery
    }
    /// The chassis.
    pub fn chassis(&self) -> &Chassis {
        &self.chassis
    }
    /// The right wheel's motor.
    pub fn right_motor(&self) -> &DcMotor {
        &self.motors[0]
    }
    /// The left wheel's motor.
    pub fn left_motor(&self) -> &DcMotor {
        &self.motors[1]
    }
    /// Each wheel's own inertia `J_hub + J_wheel`, kg·m².
    pub fn hub_and_wheel_inertia(&self) -> f64 {
        self.hub_and_wheel_inertia
    }
    /// The supply at `state` (its wheel speeds and charge, clamped to `[0, 1]`) for
    /// duties `input` (percent, clamped to ±100).
    pub fn supply(&self, state: &[f64; 6], input: &[f64; 2]) -> Supply {
        let p = Self::params::<f64>(&Gather::one(self));
        let (supply, _) = sagging_supply(&p, state, input);
        Supply {
            open_circuit_voltage: self.battery.open_circuit_voltage(state[5]),
            supply_voltage: supply[0],
            current: supply[1],
        }
    }
}

/// Per-lane constants of [`BatteryPwmDrive`].
#[derive(Debug, Clone, Copy)]
pub struct BatteryPwmParams<'a, R> {
    drive: CoupledParams<R>,
    back_emf_per_speed: [R; 2],
    conductance: [R; 2],
    internal_resistance: R,
    /// `1/(3600 Q)`, per A·s.
    charge_rate: R,
    /// The batteries of the lanes, whose curves are looked up lane by lane.
    batteries: Gather<'a, BatteryPwmDrive>,
}

/// `([V_s, I], [e_r, e_l])` at the state's speeds and charge for duties `u`.
#[inline(always)]
fn sagging_supply<R: Real>(
    p: &BatteryPwmParams<'_, R>,
    x: &[R; 6],
    u: &[R; 2],
) -> ([R; 2], [R; 2]) {
    let mut ocv = x[5];
    for l in 0..R::LANES {
        let s = x[5].lane(l);
        ocv.set_lane(l, p.batteries.model(l).battery.ocv.voltage(s));
    }
    let speeds = [x[3], x[4]];
    let mut duty = *u;
    let mut emf = *u;
    let (mut conductance, mut forcing) = (R::splat(0.0), R::splat(0.0));
    for w in 0..2 {
        duty[w] = u[w].clamp(-100.0, 100.0) / 100.0;
        emf[w] = p.back_emf_per_speed[w] * speeds[w];
        conductance += duty[w].abs() * p.conductance[w];
        forcing += duty[w] * emf[w] * p.conductance[w];
    }
    let rb = p.internal_resistance;
    let supply = (ocv + rb * forcing) / (R::splat(1.0) + rb * conductance);
    let current = conductance * supply - forcing;
    let mut e = emf;
    for w in 0..2 {
        e[w] = supply * duty[w] + emf[w] * (R::splat(1.0) - duty[w].abs());
    }
    ([supply, current], e)
}

impl Dynamics<6, 2> for BatteryPwmDrive {
    const STATE_NAMES: &'static [&'static str] = &["x", "y", "psi", "omega_r", "omega_l", "soc"];
    const STATE_UNITS: &'static [&'static str] = &["m", "m", "rad", "rad/s", "rad/s", "1"];
    const INPUT_NAMES: &'static [&'static str] = &["d_r", "d_l"];
    const INPUT_UNITS: &'static [&'static str] = &["%", "%"];
    type Params<'a, R: Real> = BatteryPwmParams<'a, R>;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> BatteryPwmParams<'a, R> {
        BatteryPwmParams {
            drive: CoupledDrive::params(&g.map(|m| &m.drive)),
            back_emf_per_speed: [
                g.get(|m| m.back_emf_per_speed[0]),
                g.get(|m| m.back_emf_per_speed[1]),
            ],
            conductance: [
                g.get(|m| 1.0 / m.resistance[0]),
                g.get(|m| 1.0 / m.resistance[1]),
            ],
            internal_resistance: g.get(|m| m.battery.internal_resistance),
            charge_rate: g.get(|m| 1.0 / (SECONDS_PER_HOUR * m.battery.capacity_amp_hours)),
            batteries: *g,
        }
    }
    /// The coupled derivative at the averaged voltages of the sagging supply, and
    /// `ṡ = −I/(3600 Q)` (1/s).
    #[inline(always)]
    fn eval<R: Real>(
        p: &BatteryPwmParams<'_, R>,
        x: &[R; 6],
        u: &[R; 2],
        heading: &SinCos<R>,
    ) -> [R; 6] {
        let ([_, current], e) = sagging_supply(p, x, u);
        let pose = [x[0], x[1], x[2], x[3], x[4]];
        let d = CoupledDrive::eval(&p.drive, &pose, &e, heading);
        [d[0], d[1], d[2], d[3], d[4], -current * p.charge_rate]
    }
    /// The drive's [`fastest_wheel_rate`](CoupledDrive::fastest_wheel_rate): as for
    /// the stiff supply, full duty is the worst case, and the sag only lowers each
    /// wheel's effective damping (the supply rises with the back-EMF it carries).
    fn fastest_rate(&self) -> Option<f64> {
        Some(self.drive.fastest_wheel_rate())
    }
    /// Both duty cycles must lie in `[−100, 100]` % (notes §3).
    #[inline]
    fn check_input(&self, input: &Input<2>) -> Result<()> {
        check::in_range("right_duty", input[0], -100.0, 100.0)?;
        check::in_range("left_duty", input[1], -100.0, 100.0).map(drop)
    }
}
