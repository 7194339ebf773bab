//! Battery life estimates (notes §4).
//!
//! The notes' estimate: the power to roll at speed `v` is `P = μ m g v`, and a
//! battery of `V` volts and `Ah` amp-hours lasts `T = V · Ah / P` hours (because
//! V · A · h = W · h). Their worked example, reproduced here:
//!
//! ```
//! use diffdrive_core::battery::{Battery, rolling_resistance_power};
//! // 5 V, 1.5 Ah; a 2 kg robot at 0.3 m/s with μ = 0.5 and g = 9.8 m/s².
//! let power = rolling_resistance_power(0.5, 2.0, 9.8, 0.3)?;
//! assert!((power - 2.94).abs() < 1e-12);
//! let hours = Battery::new(5.0, 1.5)?.life_hours(power)?;
//! assert!((hours - 2.55).abs() < 0.005);
//! # Ok::<(), diffdrive_core::Error>(())
//! ```
//!
//! The notes name the estimate's flaws: the speed is not constant, and the voltage
//! sags as the battery drains. [`RollingResistance::profile_energy`] and
//! [`Battery::life_hours_for_profile`] answer the first by integrating the power
//! over a speed profile; [`energy_of_power_profile`] integrates any power signal
//! (e.g. the motors' electrical power). The voltage is still taken as constant.
//!
//! # Erratum
//! The notes call `μ` "the coefficient of static friction". Static friction does no
//! work on a wheel that rolls without slipping; the loss `μ m g v` is rolling
//! resistance, so the parameter is named `rolling_resistance` here. The formula and
//! the example's numbers are unchanged.

use crate::error::{Error, Result, check};

/// Standard gravity, m/s² (the notes' example uses 9.8; every function here takes
/// `gravity` from the caller).
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// Seconds per hour, for converting watt-hours to joules.
const SECONDS_PER_HOUR: f64 = 3600.0;

/// The power `P = μ m g |v|` (notes §4), W, to roll a robot of `mass` `m` (kg, ≥ 0)
/// at `speed` `v` (m/s, any sign) against a `rolling_resistance` coefficient `μ`
/// (dimensionless, ≥ 0; the notes' "static friction") under `gravity` `g`
/// (m/s², ≥ 0).
///
/// # Errors
/// [`Error::NotFinite`] or [`Error::Negative`] naming the parameter.
pub fn rolling_resistance_power(
    rolling_resistance: f64,
    mass: f64,
    gravity: f64,
    speed: f64,
) -> Result<f64> {
    Ok(RollingResistance::new(rolling_resistance, mass, gravity)?
        .power(check::finite("speed", speed)?))
}

/// Rolling-resistance loss of a robot (notes §4): the force `μ m g` opposing motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingResistance {
    rolling_resistance: f64,
    mass: f64,
    gravity: f64,
}

impl RollingResistance {
    /// A loss with coefficient `rolling_resistance` `μ` (≥ 0), robot `mass` `m`
    /// (kg, ≥ 0) and `gravity` `g` (m/s², ≥ 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::Negative`] naming the parameter;
    /// [`Error::Invalid`] naming the most extreme one when the force `μ m g`
    /// overflows.
    pub fn new(rolling_resistance: f64, mass: f64, gravity: f64) -> Result<Self> {
        let loss = Self {
            rolling_resistance: check::non_negative("rolling_resistance", rolling_resistance)?,
            mass: check::non_negative("mass", mass)?,
            gravity: check::non_negative("gravity", gravity)?,
        };
        if !loss.force().is_finite() {
            check::derived_positive(
                "force",
                "rolling_resistance · mass · gravity",
                loss.force(),
                &[
                    ("rolling_resistance", rolling_resistance),
                    ("mass", mass),
                    ("gravity", gravity),
                ],
            )?;
        }
        Ok(loss)
    }
    /// Coefficient `μ` (dimensionless).
    pub fn rolling_resistance(&self) -> f64 {
        self.rolling_resistance
    }
    /// Robot mass `m`, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Gravity `g`, m/s².
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// The resisting force `μ m g`, N.
    pub fn force(&self) -> f64 {
        self.rolling_resistance * self.mass * self.gravity
    }
    /// The power `μ m g |v|` at `speed` `v` (m/s), W: dissipated whichever way the
    /// robot rolls.
    pub fn power(&self, speed: f64) -> f64 {
        self.force() * speed.abs()
    }
    /// Energy (J) over a speed profile: the trapezoid rule on `μ m g |v(t)|` at
    /// `times` (s, strictly increasing) and `speeds` (m/s), equal lengths ≥ 2.
    ///
    /// # Errors
    /// As [`energy_of_power_profile`] (naming `speeds` for the samples).
    pub fn profile_energy(&self, times: &[f64], speeds: &[f64]) -> Result<f64> {
        check_profile(times, speeds, "speeds")?;
        Ok(trapezoid(times, speeds, |v| self.power(v)))
    }
}

/// Energy (J) of a power signal: the trapezoid rule on `powers` (W) sampled at
/// `times` (s, strictly increasing); equal lengths ≥ 2. Negative power (e.g.
/// regenerative braking) counts as energy returned.
///
/// # Errors
/// [`Error::Shape`] naming `powers` when the lengths differ or there are fewer than
/// two samples; [`Error::NotFinite`] naming `times` or `powers`;
/// [`Error::NotMonotone`] naming `times` when they do not strictly increase.
pub fn energy_of_power_profile(times: &[f64], powers: &[f64]) -> Result<f64> {
    check_profile(times, powers, "powers")?;
    Ok(trapezoid(times, powers, |p| p))
}

fn check_profile(times: &[f64], samples: &[f64], name: &'static str) -> Result<()> {
    if times.len() != samples.len() || times.len() < 2 {
        return Err(Error::Shape {
            name,
            expected: format!("({},) to match `times`, at least 2 samples", times.len()),
            got: format!("({},)", samples.len()),
        });
    }
    for &t in times {
        check::finite("times", t)?;
    }
    for &s in samples {
        check::finite(name, s)?;
    }
    for (index, pair) in times.windows(2).enumerate() {
        if pair[1] <= pair[0] {
            return Err(Error::NotMonotone {
                name: "times",
                index: index + 1,
                value: pair[1],
                previous: pair[0],
            });
        }
    }
    Ok(())
}

fn trapezoid(times: &[f64], samples: &[f64], power: impl Fn(f64) -> f64) -> f64 {
    times
        .windows(2)
        .zip(samples.windows(2))
        .map(|(t, s)| 0.5 * (t[1] - t[0]) * (power(s[0]) + power(s[1])))
        .sum()
}

/// A battery rated in volts and amp-hours (notes §4), with constant voltage (the
/// notes' simplification: a real battery's voltage sags as it drains).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    voltage: f64,
    capacity_amp_hours: f64,
}

impl Battery {
    /// A battery of rated `voltage` (V, > 0) and `capacity_amp_hours` (A·h, > 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming the parameter;
    /// [`Error::Invalid`] naming the most extreme one when the stored energy
    /// `V · Ah · 3600` overflows or underflows to 0.
    pub fn new(voltage: f64, capacity_amp_hours: f64) -> Result<Self> {
        let battery = Self {
            voltage: check::positive("voltage", voltage)?,
            capacity_amp_hours: check::positive("capacity_amp_hours", capacity_amp_hours)?,
        };
        check::derived_positive(
            "stored energy",
            "voltage · capacity_amp_hours · 3600 s/h",
            battery.energy_joules(),
            &[
                ("voltage", voltage),
                ("capacity_amp_hours", capacity_amp_hours),
            ],
        )?;
        Ok(battery)
    }
    /// Rated voltage `V`, V.
    pub fn voltage(&self) -> f64 {
        self.voltage
    }
    /// Capacity, A·h.
    pub fn capacity_amp_hours(&self) -> f64 {
        self.capacity_amp_hours
    }
    /// Stored energy `V · Ah`, W·h.
    pub fn energy_watt_hours(&self) -> f64 {
        self.voltage * self.capacity_amp_hours
    }
    /// Stored energy `V · Ah · 3600`, J.
    pub fn energy_joules(&self) -> f64 {
        self.energy_watt_hours() * SECONDS_PER_HOUR
    }
    /// Battery life `T = V · Ah / P` (notes §4), hours, at a constant draw of
    /// `power_watts` (W, > 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::NotPositive`] naming `power_watts`.
    pub fn life_hours(&self, power_watts: f64) -> Result<f64> {
        Ok(self.energy_watt_hours() / check::positive("power_watts", power_watts)?)
    }
    /// Battery life, hours, for a mission repeated until the battery is empty: the
    /// speed profile (`times` in s, strictly increasing; `speeds` in m/s) costs
    /// [`RollingResistance::profile_energy`] per repetition, so the draw is its mean
    /// power over `times[last] − times[0]`.
    ///
    /// # Errors
    /// As [`RollingResistance::profile_energy`]; [`Error::NotPositive`] naming
    /// `power_watts` when the profile draws no power (the robot never moves, or
    /// `μ m g = 0`).
    pub fn life_hours_for_profile(
        &self,
        loss: &RollingResistance,
        times: &[f64],
        speeds: &[f64],
    ) -> Result<f64> {
        let energy = loss.profile_energy(times, speeds)?;
        let duration = times[times.len() - 1] - times[0];
        self.life_hours(energy / duration)
    }
}
