//! Does the switched PWM signal make the motor "respond in the same way" as the
//! averaged voltage? (notes §3, Fig. 4, 6, 7).
//!
//! [`compare_pwm`] runs the switched waveform ([`SwitchedPwm`], stepped exactly
//! sub-interval by sub-interval) and the averaged model ([`PwmMotor`], exact ZOH
//! step) on the same duty commands and samples both at every switching instant.
//! [`check_pwm`] condenses that into the largest error and the steady-state speed
//! ripple; [`largest_switching_period`] searches the switching period `T_2` (a whole
//! fraction `T_1/n` of the command period) that keeps the error under a bound.
//!
//! Between switching instants each response is a single exponential, and once the
//! averaged response has settled the switched speed is monotone on every piece, so
//! its extremes lie on the sampled instants; during a transient the error between
//! instants can exceed the sampled one by a term of second order in `T_2`.

use crate::error::{Error, Result, check};
use crate::integrate::{ExactStep, Input, State};
use crate::pwm::{MAX_PULSES_PER_COMMAND, PwmMotor, SwitchedPwm};

/// Both responses at every switching instant (from [`compare_pwm`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PwmComparison {
    /// Sample times, s: the start, then the end of each on part and of each pulse.
    pub times: Vec<f64>,
    /// Output-shaft speed under the switched waveform, rad/s.
    pub switched: Vec<f64>,
    /// Output-shaft speed of the averaged model at the same times, rad/s.
    pub averaged: Vec<f64>,
}

/// Summary of a switched-versus-averaged run (from [`check_pwm`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmCheck {
    /// Command period `T_1`, s.
    pub command_period: f64,
    /// Switching period `T_2`, s.
    pub switching_period: f64,
    /// Largest `|ω_switched − ω_averaged|` over the sampled instants, rad/s.
    pub max_error: f64,
    /// When it occurred, s.
    pub max_error_time: f64,
    /// Peak-to-peak of `ω_switched − ω_averaged` over the last command period, rad/s:
    /// the speed ripple once the run has settled (with a steady averaged speed, the
    /// switched speed's own peak-to-peak).
    pub steady_ripple: f64,
}

/// Both responses to `duties` (percent, one per command period, non-empty) from
/// `initial_speed` (rad/s) with `drive`'s motor and supply, sampled at every
/// switching instant of `waveform`.
///
/// # Errors
/// [`Error::Shape`] naming `duties` when empty; as
/// [`SwitchedPwm::switched_edges`] otherwise.
pub fn compare_pwm(
    drive: &PwmMotor,
    waveform: &SwitchedPwm,
    initial_speed: f64,
    duties: &[f64],
) -> Result<PwmComparison> {
    let mut out = PwmComparison {
        times: vec![],
        switched: vec![],
        averaged: vec![],
    };
    for_each_sample(drive, waveform, initial_speed, duties, |t, s, a| {
        out.times.push(t);
        out.switched.push(s);
        out.averaged.push(a);
    })?;
    Ok(out)
}

/// The largest error and the steady ripple of the switched waveform against the
/// averaged model (arguments as [`compare_pwm`]). Hold the last duty for a few of
/// the motor's time constants for [`steady_ripple`](PwmCheck::steady_ripple) to be
/// the steady-state figure.
///
/// # Errors
/// As [`compare_pwm`].
pub fn check_pwm(
    drive: &PwmMotor,
    waveform: &SwitchedPwm,
    initial_speed: f64,
    duties: &[f64],
) -> Result<PwmCheck> {
    let (mut max_error, mut max_error_time) = (0.0, 0.0);
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut index = 0usize;
    let pulses = waveform.pulses_per_command();
    let first_of_last = 2 * pulses * (duties.len().max(1) - 1);
    for_each_sample(drive, waveform, initial_speed, duties, |t, s, a| {
        let error = s - a;
        if error.abs() > max_error {
            max_error = error.abs();
            max_error_time = t;
        }
        // Sample indices, not times, pick the last period, so rounding in `t` cannot.
        if index >= first_of_last {
            low = low.min(error);
            high = high.max(error);
        }
        index += 1;
    })?;
    Ok(PwmCheck {
        command_period: waveform.command_period(),
        switching_period: waveform.switching_period(),
        max_error,
        max_error_time,
        steady_ripple: high - low,
    })
}

/// Most switching periods (pulses per command × commands, summed over its trials)
/// [`largest_switching_period`] may simulate: 2²⁰ keeps a search that cannot succeed
/// to about half a second.
pub const MAX_SEARCH_PULSES: usize = 1 << 20;

/// The largest switching period `T_2 = T_1/n` (whole `n ≥ 1`) for which
/// [`check_pwm`]'s `max_error` stays within `error_bound` (rad/s, > 0), with its
/// check. `n` is doubled until the bound holds, then bisected between the last
/// failing and the first passing `n`, so the result passes and `n − 1` fails (the
/// error shrinks about linearly with `T_2`).
///
/// # Errors
/// [`Error::NotPositive`] naming `error_bound`; [`Error::Invalid`] naming
/// `error_bound` when even [`MAX_PULSES_PER_COMMAND`] pulses per command, or
/// [`MAX_SEARCH_PULSES`] pulses in all, miss it;
/// otherwise as [`compare_pwm`] and [`SwitchedPwm::new`].
pub fn largest_switching_period(
    drive: &PwmMotor,
    command_period: f64,
    initial_speed: f64,
    duties: &[f64],
    error_bound: f64,
) -> Result<PwmCheck> {
    let bound = check::positive("error_bound", error_bound)?;
    let command_period = check::positive("command_period", command_period)?;
    let run = |pulses: usize| {
        let waveform = SwitchedPwm::new(command_period, command_period / pulses as f64)?;
        check_pwm(drive, &waveform, initial_speed, duties)
    };
    let mut passing = 1usize;
    let mut result = run(passing)?;
    let mut failing = 0usize;
    let commands = duties.len().max(1);
    let mut work = commands;
    while result.max_error > bound {
        failing = passing;
        passing = passing.saturating_mul(2);
        // Every trial simulates `pulses × duties` switching periods; once the budget
        // is spent a bound the search has not met is reported rather than ground at.
        work = work.saturating_add(passing.saturating_mul(commands));
        if passing > MAX_PULSES_PER_COMMAND || work > MAX_SEARCH_PULSES {
            return Err(Error::Invalid {
                name: "error_bound",
                value: bound,
                rule: format!(
                    "cannot be met with up to {} switching periods per command for {} \
                     commands (error {} rad/s at {failing})",
                    failing,
                    duties.len(),
                    result.max_error
                ),
            });
        }
        result = run(passing)?;
    }
    while passing - failing > 1 && failing > 0 {
        let middle = failing + (passing - failing) / 2;
        let candidate = run(middle)?;
        if candidate.max_error <= bound {
            passing = middle;
            result = candidate;
        } else {
            failing = middle;
        }
    }
    Ok(result)
}

/// Calls `sample(t, ω_switched, ω_averaged)` at every switching instant.
fn for_each_sample(
    drive: &PwmMotor,
    waveform: &SwitchedPwm,
    initial_speed: f64,
    duties: &[f64],
    mut sample: impl FnMut(f64, f64, f64),
) -> Result<()> {
    if duties.is_empty() {
        return Err(Error::Shape {
            name: "duties",
            expected: "at least one duty command".into(),
            got: "(0)".into(),
        });
    }
    let edges = waveform.switched_edges(drive, initial_speed, duties)?;
    let boundaries = waveform.averaged_response(drive, initial_speed, duties)?;
    let per_command = 2 * waveform.pulses_per_command();
    let period = waveform.command_period();
    for (index, &(t, switched)) in edges.iter().enumerate() {
        let averaged = if index == 0 {
            boundaries[0]
        } else {
            let k = (index - 1) / per_command;
            let elapsed = (t - k as f64 * period).max(0.0);
            drive.exact_step(
                &State::<1>::new(boundaries[k]),
                &Input::<1>::new(duties[k]),
                elapsed,
            )[0]
        };
        sample(t, switched, averaged);
    }
    Ok(())
}
