//! Energy along a trajectory and battery life (notes §4 with §2, §3).
//!
//! The notes estimate battery life from the rolling-resistance power `μ m g v` at a
//! constant speed ([`crate::battery`]). This module computes what the motors draw
//! along a simulated trajectory instead, so the two can be set side by side:
//!
//! - [`wheel_power`]: the electrical power of one motor at terminal voltage `e` and
//!   output-shaft speed `ω`, from the armature circuit `e = iR + K_s k_g ω` (eq. (3),
//!   (4)): `i = (e − K_s k_g ω)/R`, `P = e i = i²R + K_s k_g ω i` — copper loss plus
//!   the power converted at the back-EMF (the mechanical power when `K_i = K_s`, as
//!   in SI units).
//! - [`pwm_wheel_power`]: the same under the switched PWM drive of §3, where the
//!   current flows in pulses and the copper loss is larger than at the averaged
//!   voltage.
//! - [`wheel_energy`], [`trajectory_energy`]: the energies over a time series, with
//!   the mechanical-loss model ([`RollingResistance`]) as a parameter.
//! - [`battery_life`] and [`TrajectoryEnergy::compare`]: how long a [`Battery`] lasts
//!   when the mission is repeated, by the notes' figure, by the rolling-resistance work
//!   along the path, and by the electrical draw.
//!
//! # Integration rule
//! Voltages are held over each step (zero-order hold, as in every rollout), so on
//! the step `[t_k, t_{k+1}]` the power `P(e_k, ω)` is affine in `ω`. The energy of
//! the step is the trapezoid `Δt (P(e_k, ω_k) + P(e_k, ω_{k+1}))/2`, exact when `ω`
//! moves linearly across the step and second order in `Δt` otherwise (for a motor's
//! exponential, the relative error is about `(k2 Δt)²/12` of the transient's share).
//! The power is evaluated on each side of a voltage switch with the voltage that
//! holds on that step, so the jumps of a ZOH input cost no accuracy.

use crate::battery::{Battery, RollingResistance};
use crate::error::{Error, Result, check};
use crate::identification::strictly_increasing;
use crate::motor::DcMotor;
use crate::pwm::PwmMotor;

/// Instantaneous electrical power of one motor (notes §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelPower {
    /// Armature current `i`, A (averaged over the PWM period for
    /// [`pwm_wheel_power`]).
    pub current: f64,
    /// Electrical power drawn at the terminals `e i`, W (negative when the shaft is
    /// driven faster than the voltage alone would turn it: energy flows back).
    pub electrical: f64,
    /// Copper loss `i² R`, W (≥ 0).
    pub copper_loss: f64,
    /// Power converted at the back-EMF `K_s k_g ω i`, W: the mechanical power
    /// `τ_L ω` at the output shaft when `K_i = K_s`.
    pub back_emf: f64,
}

/// Electrical power of `motor` at terminal `voltage` `e` (V) and output-shaft
/// `speed` `ω` (rad/s): `i = (e − K_s k_g ω)/R`, `P = e i = i²R + K_s k_g ω i`
/// (notes §2, eq. (3)–(5)). Viscous friction is part of the mechanical power.
pub fn wheel_power(motor: &DcMotor, voltage: f64, speed: f64) -> WheelPower {
    let current = motor.current(voltage, speed);
    WheelPower {
        current,
        electrical: voltage * current,
        copper_loss: current * current * motor.resistance(),
        back_emf: motor.back_emf(speed) * current,
    }
}

/// Battery power of a PWM-driven motor (notes §3) at `duty` `d` (percent) and
/// output-shaft `speed` `ω` (rad/s), averaged over a switching period.
///
/// During the on part (a fraction `|d|/100` of each period) the terminals see
/// `s V_s`, `s = sign(d)`, and carry `i_on = (s V_s − K_s k_g ω)/R`; during the off
/// part no current flows. So the mean current is `(|d|/100) i_on` — the current of
/// [`wheel_power`] at the averaged voltage `f(d, ω)` — but the copper loss is
/// `(|d|/100) i_on² R`, larger than `R` times the squared mean current by the factor
/// `100/|d|`: pulsed current heats the winding more. The electrical power is
/// `(|d|/100) s V_s i_on`, what the supply delivers, assuming the ripple within a
/// period does not change `ω` (`T_2 ≪` the motor's time constant).
///
/// # Errors
/// [`Error::OutOfRange`] or [`Error::NotFinite`] naming `duty`; [`Error::NotFinite`]
/// naming `speed`.
pub fn pwm_wheel_power(drive: &PwmMotor, duty: f64, speed: f64) -> Result<WheelPower> {
    let duty = check::in_range("duty", duty, -100.0, 100.0)?;
    let speed = check::finite("speed", speed)?;
    let motor = drive.motor();
    let fraction = duty.abs() / 100.0;
    let terminal = drive.driver().supply_voltage() * duty.signum();
    let on_current = motor.current(terminal, speed);
    let current = fraction * on_current;
    Ok(WheelPower {
        current,
        electrical: fraction * terminal * on_current,
        copper_loss: fraction * on_current * on_current * motor.resistance(),
        back_emf: motor.back_emf(speed) * current,
    })
}

/// Energies of one motor over a time series, J (see the module's integration rule).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelEnergy {
    /// Net electrical energy `∫ e i dt`, J (energy returned counts negative).
    pub electrical: f64,
    /// Energy drawn from the supply `∫ max(e i, 0) dt`, J: the net figure when
    /// nothing is recovered.
    pub drawn: f64,
    /// Copper loss `∫ i² R dt`, J.
    pub copper_loss: f64,
    /// Energy converted at the back-EMF `∫ K_s k_g ω i dt`, J.
    pub back_emf: f64,
}

impl WheelEnergy {
    fn add_step(&mut self, dt: f64, start: WheelPower, end: WheelPower) {
        let half = 0.5 * dt;
        self.electrical += half * (start.electrical + end.electrical);
        self.drawn += half * (start.electrical.max(0.0) + end.electrical.max(0.0));
        self.copper_loss += half * (start.copper_loss + end.copper_loss);
        self.back_emf += half * (start.back_emf + end.back_emf);
    }
}

fn check_series(times: &[f64]) -> Result<()> {
    if times.len() < 2 {
        return Err(Error::Shape {
            name: "times",
            expected: "at least 2 samples".into(),
            got: format!("({},)", times.len()),
        });
    }
    for &t in times {
        check::finite("times", t)?;
    }
    strictly_increasing("times", times)
}

fn check_length(name: &'static str, got: usize, expected: usize, what: &str) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(Error::Shape {
            name,
            expected: format!("({expected},) {what}"),
            got: format!("({got},)"),
        })
    }
}

/// Energy of `motor` over a time series: output-shaft `speeds` `ω_k` (rad/s) at
/// `times` `t_k` (s, strictly increasing, `n ≥ 2`) and terminal `voltages` `e_k`
/// (V), one per step (`n − 1` of them), each held from `t_k` to `t_{k+1}` — the
/// shapes of a rollout's states and inputs.
///
/// # Errors
/// [`Error::Shape`] naming `times` (fewer than two), `speeds` (not `n`) or
/// `voltages` (not `n − 1`); [`Error::NotFinite`] naming the column;
/// [`Error::NotMonotone`] naming `times`.
pub fn wheel_energy(
    motor: &DcMotor,
    times: &[f64],
    speeds: &[f64],
    voltages: &[f64],
) -> Result<WheelEnergy> {
    check_series(times)?;
    let n = times.len();
    check_length("speeds", speeds.len(), n, "to match `times`")?;
    check_length("voltages", voltages.len(), n - 1, "one per step of `times`")?;
    for &w in speeds {
        check::finite("speeds", w)?;
    }
    for &e in voltages {
        check::finite("voltages", e)?;
    }
    let mut energy = WheelEnergy::default();
    for k in 0..n - 1 {
        let e = voltages[k];
        energy.add_step(
            times[k + 1] - times[k],
            wheel_power(motor, e, speeds[k]),
            wheel_power(motor, e, speeds[k + 1]),
        );
    }
    Ok(energy)
}

/// Energies of a differential-drive robot over a trajectory (notes §4 against §2),
/// from [`trajectory_energy`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryEnergy {
    /// Duration `t_last − t_first`, s.
    pub duration: f64,
    /// Distance rolled by the centre `∫ |v| dt`, `v = r(ω_r + ω_l)/2`, m.
    pub distance: f64,
    /// The right motor's energies, J.
    pub right: WheelEnergy,
    /// The left motor's energies, J.
    pub left: WheelEnergy,
    /// Work against the mechanical-loss model along the path, J: each wheel carries
    /// half the weight, so `∫ (μ m g / 2)(|r ω_r| + |r ω_l|) dt` (equal to the notes'
    /// `μ m g ∫|v| dt` when the robot does not turn).
    pub rolling_resistance: f64,
    /// The notes' estimate for the same mission: `μ m g v̄ · duration` with the mean
    /// speed `v̄ = distance/duration` (notes §4), J.
    pub notes_estimate: f64,
}

/// Battery life for a repeated mission.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryLife {
    /// Hours until the battery is empty (notes §4: `V · Ah / P̄`).
    pub hours: f64,
    /// How many times the mission can be run, `V · Ah · 3600 / E_mission`
    /// (fractional).
    pub missions: f64,
    /// The mean power of the mission, W.
    pub mean_power: f64,
}

/// Battery life side by side (notes §4 against the motor model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyComparison {
    /// From the notes' `μ m g v̄` at the mission's mean speed.
    pub notes: BatteryLife,
    /// From the rolling-resistance work along the path (both wheels).
    pub rolling_resistance: BatteryLife,
    /// From the electrical energy drawn by both motors (copper losses included,
    /// nothing recovered).
    pub electrical: BatteryLife,
}

impl TrajectoryEnergy {
    /// Net electrical energy of both motors, J.
    pub fn electrical(&self) -> f64 {
        self.right.electrical + self.left.electrical
    }
    /// Electrical energy drawn by both motors with nothing recovered, J.
    pub fn drawn(&self) -> f64 {
        self.right.drawn + self.left.drawn
    }
    /// Copper loss of both motors, J.
    pub fn copper_loss(&self) -> f64 {
        self.right.copper_loss + self.left.copper_loss
    }
    /// Mean electrical power drawn, W.
    pub fn mean_drawn_power(&self) -> f64 {
        self.drawn() / self.duration
    }

    /// Battery life of `battery` with this trajectory as a repeated mission, by the
    /// notes' figure, by the rolling-resistance work, and by the electrical draw.
    ///
    /// # Errors
    /// [`Error::NotPositive`] naming `mission_energy` when an estimate is zero (the
    /// robot did not move, or the loss model has `μ m g = 0`).
    pub fn compare(&self, battery: &Battery) -> Result<EnergyComparison> {
        Ok(EnergyComparison {
            notes: battery_life(battery, self.notes_estimate, self.duration)?,
            rolling_resistance: battery_life(battery, self.rolling_resistance, self.duration)?,
            electrical: battery_life(battery, self.drawn(), self.duration)?,
        })
    }
}

/// Energies of a differential-drive robot over a trajectory: `times` (s, strictly
/// increasing, `n ≥ 2`), `states` `(x, y, ψ, ω_r, ω_l)` at those times (the
/// [`CoupledDrive`](crate::dynamics::CoupledDrive) state; m, m, rad, rad/s, rad/s),
/// and `inputs` `(e_r, e_l)` (V), one per step (`n − 1`), held over it.
/// `right_motor`/`left_motor` give the electrical side, `wheel_radius` `r` (m, > 0)
/// and `loss` the rolling resistance (notes §4).
///
/// # Errors
/// [`Error::Shape`] naming `times`, `states` (not `n`) or `inputs` (not `n − 1`);
/// [`Error::NotFinite`] naming `states` or `inputs`; [`Error::NotMonotone`] naming
/// `times`; [`Error::NotPositive`] naming `wheel_radius`.
pub fn trajectory_energy(
    right_motor: &DcMotor,
    left_motor: &DcMotor,
    wheel_radius: f64,
    loss: &RollingResistance,
    times: &[f64],
    states: &[[f64; 5]],
    inputs: &[[f64; 2]],
) -> Result<TrajectoryEnergy> {
    let r = check::positive("wheel_radius", wheel_radius)?;
    check_series(times)?;
    let n = times.len();
    check_length("states", states.len(), n, "to match `times`")?;
    check_length("inputs", inputs.len(), n - 1, "one per step of `times`")?;
    for x in states.iter().flatten() {
        check::finite("states", *x)?;
    }
    for u in inputs.iter().flatten() {
        check::finite("inputs", *u)?;
    }
    let (mut right, mut left) = (WheelEnergy::default(), WheelEnergy::default());
    let (mut distance, mut wheel_path) = (0.0, 0.0);
    for k in 0..n - 1 {
        let dt = times[k + 1] - times[k];
        let (start, end) = (&states[k], &states[k + 1]);
        let [e_r, e_l] = inputs[k];
        right.add_step(
            dt,
            wheel_power(right_motor, e_r, start[3]),
            wheel_power(right_motor, e_r, end[3]),
        );
        left.add_step(
            dt,
            wheel_power(left_motor, e_l, start[4]),
            wheel_power(left_motor, e_l, end[4]),
        );
        let speed = |x: &[f64; 5]| 0.5 * r * (x[3] + x[4]).abs();
        let rim = |x: &[f64; 5]| r * (x[3].abs() + x[4].abs());
        distance += 0.5 * dt * (speed(start) + speed(end));
        wheel_path += 0.5 * dt * (rim(start) + rim(end));
    }
    Ok(TrajectoryEnergy {
        duration: times[n - 1] - times[0],
        distance,
        right,
        left,
        rolling_resistance: 0.5 * loss.force() * wheel_path,
        notes_estimate: loss.force() * distance,
    })
}

/// Battery life when a mission costing `mission_energy` (J, > 0) over
/// `mission_duration` (s, > 0) is repeated until `battery` is empty (notes §4,
/// `T = V · Ah / P̄` with the mission's mean power `P̄`).
///
/// ```
/// use diffdrive_core::battery::Battery;
/// use diffdrive_core::energy::battery_life;
/// // The notes' example: 2.94 W for an hour, from 5 V · 1.5 Ah.
/// let life = battery_life(&Battery::new(5.0, 1.5)?, 2.94 * 3600.0, 3600.0)?;
/// assert!((life.hours - 2.55).abs() < 0.005);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotFinite`] or [`Error::NotPositive`] naming `mission_energy` or
/// `mission_duration`.
pub fn battery_life(
    battery: &Battery,
    mission_energy: f64,
    mission_duration: f64,
) -> Result<BatteryLife> {
    let energy = check::positive("mission_energy", mission_energy)?;
    let duration = check::positive("mission_duration", mission_duration)?;
    // Missions first, then hours from them: `V·Ah / (E/T)` written as
    // `(battery energy / E) · T` neither overflows nor underflows the mean power
    // for extreme but valid (E, T), which `life_hours(E/T)` refused.
    let missions = battery.energy_joules() / energy;
    Ok(BatteryLife {
        hours: missions * (duration / 3600.0),
        missions,
        mean_power: energy / duration,
    })
}
