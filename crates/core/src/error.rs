//! The one error type of the crate.
//!
//! Every fallible function returns [`Result<T>`](Result). Messages name the parameter,
//! the value that was given and the rule it broke, so that a user who passed a bad
//! number sees which one and why without reading the source.

/// Result alias used throughout the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Whether this error can only arise while a rollout runs (after its first step
    /// has started): an interruption, a divergence, or a control found inadmissible
    /// when the engine read it. A rollout's output is then partly written; for every
    /// other error it is untouched.
    pub fn arises_mid_run(&self) -> bool {
        matches!(
            self,
            Error::Interrupted
                | Error::NonFiniteState { .. }
                | Error::Callback { .. }
                | Error::Invalid {
                    name: "controls",
                    ..
                }
        )
    }
}

/// Everything that can go wrong in `diffdrive-core`.
///
/// Variants carry the parameter name (as spelled in the Rust API, e.g.
/// `"torque_constant"`) and the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is NaN or ±infinity where a finite number is required.
    #[error("parameter `{name}` = {value} is not finite (NaN and infinity are not allowed)")]
    NotFinite {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter must be strictly positive (it divides, or is a physical size).
    #[error("parameter `{name}` = {value} must be > 0")]
    NotPositive {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter must be zero or positive.
    #[error("parameter `{name}` = {value} must be >= 0")]
    Negative {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter lies outside its closed interval `[min, max]`.
    #[error("parameter `{name}` = {value} must lie in [{min}, {max}]")]
    OutOfRange {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A parameter breaks a rule that is not a simple bound (stated in `rule`).
    #[error("parameter `{name}` = {value}: {rule}")]
    Invalid {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The rule that was broken, in words.
        rule: String,
    },
    /// A requested output cannot be produced by the actuator (e.g. a PWM request
    /// `|e| > V_s`); returned by the strict variants instead of saturating.
    #[error("requested `{name}` = {value} is beyond the achievable limit {limit}")]
    Saturated {
        /// Name of the requested quantity.
        name: &'static str,
        /// The requested value.
        value: f64,
        /// The limit that was exceeded (magnitude).
        limit: f64,
    },
    /// Samples that must be strictly increasing are not (e.g. a measured speed map
    /// `f(d)`, §9 A2 of the notes).
    #[error("`{name}` must be strictly increasing, but sample {index} ({value}) does not exceed sample {} ({previous})", index - 1)]
    NotMonotone {
        /// Name of the sampled quantity.
        name: &'static str,
        /// Index of the first offending sample.
        index: usize,
        /// The offending value.
        value: f64,
        /// The value before it.
        previous: f64,
    },
    /// A buffer or array has the wrong length or shape.
    #[error("`{name}` has shape {got}, expected {expected}")]
    Shape {
        /// Name of the buffer.
        name: &'static str,
        /// The shape that was expected, e.g. `"(4096, 3) or (1, 3)"`.
        expected: String,
        /// The shape that was given.
        got: String,
    },
    /// A fixed step is past the integrator's stability limit for the model's fastest
    /// time constant (e.g. `k2·dt` for the DC motor under RK4).
    #[error(
        "step `dt` = {dt} s is past the stability limit {limit} s of {method} for this model ({reason})"
    )]
    StepTooLarge {
        /// The step given, s.
        dt: f64,
        /// The largest stable step, s.
        limit: f64,
        /// Integrator name.
        method: &'static str,
        /// Which model constant sets the limit.
        reason: String,
    },
    /// A simulation diverged: a state became NaN, infinite or larger than the
    /// rollout's state limit.
    #[error(
        "state diverged for robot {robot} at step {step}: component {component} = {value} ({cause})"
    )]
    NonFiniteState {
        /// Robot index (0-based).
        robot: usize,
        /// Step index (0-based) at whose end the state first left the admissible range.
        step: usize,
        /// The first offending state component (0-based).
        component: usize,
        /// Its value (NaN, infinite, or beyond the limit).
        value: f64,
        /// The likely cause, worked out from the rollout's settings.
        cause: String,
    },
    /// The adaptive integrator could not meet its tolerance.
    #[error("adaptive integration failed at t = {t} s: {reason}")]
    IntegrationFailed {
        /// Time reached, s.
        t: f64,
        /// Why it stopped.
        reason: String,
    },
    /// A requested allocation is too large to be attempted.
    #[error("`{name}` would need {bytes} bytes, more than the limit of {limit} bytes")]
    TooLarge {
        /// What would have been allocated.
        name: &'static str,
        /// Bytes that would be needed.
        bytes: u128,
        /// Largest allowed.
        limit: u128,
    },
    /// A long computation was cancelled by the caller (e.g. Ctrl-C from Python).
    #[error("computation was interrupted")]
    Interrupted,
    /// A user's code called by a rollout (a [`Policy`](crate::policy::Policy) or a
    /// [`BatchDynamics`](crate::batch::BatchDynamics) model) failed or returned
    /// something the rollout cannot use.
    #[error("the {what} failed at step {step}: {message}")]
    Callback {
        /// `"policy"` or `"model"`.
        what: &'static str,
        /// The step (0-based) at whose start (policy) or within which (model) it was
        /// called.
        step: usize,
        /// What went wrong, as the user's code reported it or as the rollout found it.
        message: String,
    },
}

/// Validation helpers shared by every constructor.
///
/// Each returns the value on success so that constructors read as
/// `let r = check::positive("resistance", r)?;`.
pub mod check {
    use super::{Error, Result};

    /// `value` must be finite.
    #[inline]
    pub fn finite(name: &'static str, value: f64) -> Result<f64> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(Error::NotFinite { name, value })
        }
    }

    /// `value` must be finite and `> 0`.
    #[inline]
    pub fn positive(name: &'static str, value: f64) -> Result<f64> {
        finite(name, value)?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(Error::NotPositive { name, value })
        }
    }

    /// `value` must be finite and `>= 0`.
    #[inline]
    pub fn non_negative(name: &'static str, value: f64) -> Result<f64> {
        finite(name, value)?;
        if value >= 0.0 {
            Ok(value)
        } else {
            Err(Error::Negative { name, value })
        }
    }

    /// `value` must be finite and in `[min, max]`.
    #[inline]
    pub fn in_range(name: &'static str, value: f64, min: f64, max: f64) -> Result<f64> {
        finite(name, value)?;
        if (min..=max).contains(&value) {
            Ok(value)
        } else {
            Err(Error::OutOfRange {
                name,
                value,
                min,
                max,
            })
        }
    }

    /// `value` must be finite and non-zero.
    pub fn non_zero(name: &'static str, value: f64) -> Result<f64> {
        finite(name, value)?;
        if value != 0.0 {
            Ok(value)
        } else {
            Err(Error::Invalid {
                name,
                value,
                rule: "must be non-zero".into(),
            })
        }
    }

    /// Smallest magnitude [`length`] accepts, `2^-511` (about 1.5e-154).
    pub const MIN_LENGTH: f64 = 1.4916681462400413e-154;
    /// Largest magnitude [`length`] accepts, `2^511` (about 6.7e153).
    pub const MAX_LENGTH: f64 = 6.703903964971299e153;

    /// A length (or another scale) that enters products and quotients with other
    /// such scales: finite, non-zero, and with `|value|` in
    /// [[`MIN_LENGTH`], [`MAX_LENGTH`]], so that its square, its reciprocal and the
    /// product of two such values stay finite and non-zero. (At `5e-324` the
    /// reciprocal is infinite; at `1e308` a sum of two terms of its size is.)
    pub fn length(name: &'static str, value: f64) -> Result<f64> {
        non_zero(name, value)?;
        if (MIN_LENGTH..=MAX_LENGTH).contains(&value.abs()) {
            Ok(value)
        } else {
            Err(Error::Invalid {
                name,
                value,
                rule: format!(
                    "|{name}| must lie in [{MIN_LENGTH:e}, {MAX_LENGTH:e}] (2^-511 to 2^511), \
                     so that its square, its reciprocal and its products stay finite"
                ),
            })
        }
    }

    /// A quantity derived from validated parameters must be finite and `> 0`;
    /// otherwise the error names the parameter the user gave rather than the
    /// derived one: of `inputs` (name, value), the one furthest from 1 in magnitude
    /// (`|ln |x||` largest), the likeliest cause of an overflow or underflow. The rule
    /// shows the derived quantity, its formula and its value.
    ///
    /// # Errors
    /// [`Error::Invalid`] as above.
    pub fn derived_positive(
        quantity: &str,
        formula: &str,
        value: f64,
        inputs: &[(&'static str, f64)],
    ) -> Result<f64> {
        if value.is_finite() && value > 0.0 {
            return Ok(value);
        }
        Err(derived_error(
            quantity,
            formula,
            value,
            inputs,
            "finite and > 0",
        ))
    }

    /// As [`derived_positive`] for a derived quantity of either sign, or zero (an
    /// off-diagonal entry, a rate that vanishes without damping): it must be finite.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the most extreme of `inputs`, as
    /// [`derived_positive`].
    pub fn derived_finite(
        quantity: &str,
        formula: &str,
        value: f64,
        inputs: &[(&'static str, f64)],
    ) -> Result<f64> {
        if value.is_finite() {
            return Ok(value);
        }
        Err(derived_error(quantity, formula, value, inputs, "finite"))
    }

    fn derived_error(
        quantity: &str,
        formula: &str,
        value: f64,
        inputs: &[(&'static str, f64)],
        must_be: &str,
    ) -> Error {
        let extreme = |x: f64| {
            let l = x.abs().ln().abs();
            if l.is_nan() { 0.0 } else { l }
        };
        let (name, given) = inputs
            .iter()
            .copied()
            .filter(|&(_, x)| x != 0.0)
            .max_by(|a, b| extreme(a.1).total_cmp(&extreme(b.1)))
            .unwrap_or(("parameters", f64::NAN));
        Error::Invalid {
            name,
            value: given,
            rule: format!(
                "makes the derived {quantity} = {formula} = {value:e}, which must be {must_be}"
            ),
        }
    }

    /// A time step: finite and `> 0`.
    pub fn time_step(value: f64) -> Result<f64> {
        positive("dt", value)
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn messages_name_parameter_value_and_rule() {
            let e = positive("resistance", -1.0).unwrap_err();
            assert_eq!(e.to_string(), "parameter `resistance` = -1 must be > 0");
            let e = finite("gear_ratio", f64::NAN).unwrap_err();
            assert!(e.to_string().contains("`gear_ratio` = NaN is not finite"));
            let e = in_range("alpha", 2.0, -1.0, 1.0).unwrap_err();
            assert_eq!(e.to_string(), "parameter `alpha` = 2 must lie in [-1, 1]");
            assert!(non_negative("rotor_inertia", -0.0).is_ok());
            assert!(matches!(
                non_zero("hand_offset", 0.0),
                Err(Error::Invalid { .. })
            ));
            assert!(matches!(
                positive("dt", f64::INFINITY),
                Err(Error::NotFinite { .. })
            ));
        }
    }
}
