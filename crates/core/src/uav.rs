//! UAV emulation on a differential-drive robot (notes §9, eq. (13)–(20)).
//!
//! A constant-altitude UAV is the unicycle (10)–(12) with `v_min ≤ v ≤ v_max` and
//! `|ω| ≤ ω_max` ([`ConstrainedUnicycle`]). The notes emulate one on a ground robot
//! whose wheels are driven at the steady-state speed `ω_w = f(d)` of their duty cycle
//! `d` (assumption A2, eq. (15); [`SpeedMap`]): pick the speed fraction
//! `α = v/v_max ∈ (0, 1]`, take the heading rate ω as the input, clip it to
//! `±ω_max(α)` and set the duty cycles by (17)–(18) ([`UavEmulator`]). With a
//! heading-rate law ([`HeadingCommand`], e.g. the loiter-circle law [`OrbitGuidance`])
//! the emulator becomes a [`Controller`] for closed-loop rollouts ([`GuidedUav`]).
//!
//! Duty cycles are in percent, `−100 ≤ d ≤ 100` (A3); wheel speeds in rad/s.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::error::{Error, Result, check};
use crate::integrate::{Controller, Dynamics, ExactStep, Input, State};
use crate::kinematics::{Unicycle, WheelGeometry};
use crate::lanes::{Gather, MAX_LANES, Real, SinCos};
use crate::motor::DcMotor;

/// Largest table [`SpeedMap::from_gains`] builds (10⁶ samples, 16 MB).
pub const MAX_MODEL_SAMPLES: usize = 1_000_000;

/// Largest duty-cycle magnitude, percent (notes §9 A3).
pub const MAX_DUTY: f64 = 100.0;

/// The steady-state wheel speed `ω = f(d)` (rad/s) against duty cycle `d` (percent),
/// notes §9 A2, eq. (15): piecewise-linear through measured samples, strictly
/// increasing, so that it has the exact inverse `f⁻¹` used by eq. (16)–(18).
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedMap {
    duty: Vec<f64>,
    speed: Vec<f64>,
}

/// A duty cycle from [`SpeedMap::duty`], with whether the requested speed lay outside
/// the map's range (then `duty` is the nearest end sample's duty, percent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DutyRequest {
    /// Duty cycle, percent, within the map's sampled duties.
    pub duty: f64,
    /// The requested speed was outside `[f(d_first), f(d_last)]` and was clamped.
    pub saturated: bool,
}

impl SpeedMap {
    /// A map through the measured `samples` `(d, ω)` — duty cycle (percent, within
    /// ±100) and the wheel speed reached after the transients died out (rad/s), as the
    /// notes prescribe measuring `f` (§9 A2). At least two samples; both columns
    /// strictly increasing.
    ///
    /// # Errors
    /// [`Error::Shape`] for fewer than two samples; [`Error::NotFinite`] or
    /// [`Error::OutOfRange`] for a bad duty (named `"duty"`) or speed (`"speed"`);
    /// [`Error::NotMonotone`] naming the column (`"duty"` or `"speed"`) and the index of
    /// the first sample that does not exceed its predecessor.
    pub fn new(samples: &[(f64, f64)]) -> Result<Self> {
        if samples.len() < 2 {
            return Err(Error::Shape {
                name: "samples",
                expected: "at least 2 (duty, speed) pairs".into(),
                got: samples.len().to_string(),
            });
        }
        let mut duty = Vec::with_capacity(samples.len());
        let mut speed = Vec::with_capacity(samples.len());
        for &(d, w) in samples {
            duty.push(check::in_range("duty", d, -MAX_DUTY, MAX_DUTY)?);
            speed.push(check::finite("speed", w)?);
        }
        strictly_increasing("duty", &duty)?;
        strictly_increasing("speed", &speed)?;
        Ok(Self { duty, speed })
    }

    /// The model-based map of notes §9 for a motor with viscous friction, sampled
    /// at `samples` (≥ 2) duties evenly spaced over `[−100, 100]`:
    ///
    /// ```text
    /// f(d) = k1 V_s (d/100) / (k2 |d|/100 + β/J)
    /// ```
    ///
    /// with `input_gain` `k1` (rad/(s²·V), > 0), `decay_rate` `k2` (1/s, ≥ 0),
    /// `friction_rate` `β/J` (1/s, > 0) and `supply_voltage` `V_s` (V, > 0). It is the
    /// steady state of `ω̇ = −k2 ω + k1 e − (β/J) ω` under the averaged PWM voltage
    /// `e = V_s d/100 + K_s k_g ω (1 − |d|/100)` of notes §3, using `k1 K_s k_g = k2`.
    ///
    /// Without friction (`β = 0`) the steady speed is `k1 V_s/k2` for every `d ≠ 0`,
    /// whatever `d`: the ideal current-source PWM model gives no usable `f`, which is
    /// why the notes measure it (notes §9). Hence `friction_rate > 0` is required.
    ///
    /// # Errors
    /// A typed [`Error`] naming the bad parameter; [`Error::OutOfRange`] for `samples`
    /// outside `[2, MAX_MODEL_SAMPLES]` (a larger table is refused rather than
    /// attempted: it would only cost memory, the map being smooth);
    /// [`Error::Invalid`] naming the most extreme of the four gains when `k1 V_s`,
    /// `k2 + β/J` or `f(100)` overflows or underflows to 0, or adjacent samples of
    /// `f` round to the same speed.
    pub fn from_gains(
        input_gain: f64,
        decay_rate: f64,
        friction_rate: f64,
        supply_voltage: f64,
        samples: usize,
    ) -> Result<Self> {
        let k1 = check::positive("input_gain", input_gain)?;
        let k2 = check::non_negative("decay_rate", decay_rate)?;
        let friction = check::positive("friction_rate", friction_rate)?;
        let vs = check::positive("supply_voltage", supply_voltage)?;
        if !(2..=MAX_MODEL_SAMPLES).contains(&samples) {
            return Err(Error::OutOfRange {
                name: "samples",
                value: samples as f64,
                min: 2.0,
                max: MAX_MODEL_SAMPLES as f64,
            });
        }
        let inputs = [
            ("input_gain", k1),
            ("decay_rate", k2),
            ("friction_rate", friction),
            ("supply_voltage", vs),
        ];
        let forcing = check::derived_positive(
            "full-duty forcing k1 V_s",
            "input_gain · supply_voltage",
            k1 * vs,
            &inputs,
        )?;
        check::derived_positive(
            "full-duty decay rate k2 + β/J",
            "decay_rate + friction_rate",
            k2 + friction,
            &inputs,
        )?;
        check::derived_positive(
            "full-duty steady speed f(100)",
            "input_gain · supply_voltage / (decay_rate + friction_rate)",
            forcing / (k2 + friction),
            &inputs,
        )?;
        let pairs: Vec<(f64, f64)> = (0..samples)
            .map(|i| {
                let d = -MAX_DUTY + 2.0 * MAX_DUTY * i as f64 / (samples - 1) as f64;
                let x = d / MAX_DUTY;
                (d, k1 * vs * x / (k2 * x.abs() + friction))
            })
            .collect();
        // The samples are increasing in exact arithmetic; one that rounds onto its
        // neighbour (speeds near the smallest subnormals) would be reported as a
        // non-monotone measured `speed`, which the user did not give.
        for w in pairs.windows(2) {
            if w[1].1 <= w[0].1 {
                return Err(check::derived_positive(
                    "step between adjacent samples of f(d)",
                    "f(d_{k+1}) − f(d_k), f(d) = input_gain · supply_voltage · (d/100) / \
                     (decay_rate |d|/100 + friction_rate)",
                    w[1].1 - w[0].1,
                    &inputs,
                )
                .unwrap_err());
            }
        }
        Self::new(&pairs)
    }

    /// The model-based map of [`from_gains`](Self::from_gains) for `motor` (which
    /// must have viscous friction `β > 0`) on supply `supply_voltage` `V_s` (V):
    /// `k1`, `k2` and `β/J` from the motor (notes §2 eq. (8), §9).
    ///
    /// # Errors
    /// [`Error::NotPositive`] naming `friction_rate` for a frictionless motor (the
    /// steady speed would not depend on `d`); otherwise as [`from_gains`](Self::from_gains).
    pub fn from_motor_model(motor: &DcMotor, supply_voltage: f64, samples: usize) -> Result<Self> {
        Self::from_gains(
            motor.k1(),
            motor.k2(),
            motor.friction_rate(),
            supply_voltage,
            samples,
        )
    }

    /// The sampled duties, percent.
    pub fn duties(&self) -> &[f64] {
        &self.duty
    }
    /// The sampled speeds, rad/s.
    pub fn speeds(&self) -> &[f64] {
        &self.speed
    }
    /// Range `(f(d_first), f(d_last))` of reachable steady speeds, rad/s.
    pub fn speed_range(&self) -> (f64, f64) {
        (self.speed[0], self.speed[self.speed.len() - 1])
    }

    /// Steady wheel speed `f(d)` (rad/s) at duty `d` (percent), eq. (15), by linear
    /// interpolation between samples; held at the end samples' speeds outside the
    /// sampled duties (a NaN duty gives NaN).
    pub fn speed(&self, duty: f64) -> f64 {
        interpolate(&self.duty, &self.speed, duty).0
    }

    /// The exact inverse `f⁻¹(ω)` (percent) of [`speed`](Self::speed) for a wanted
    /// wheel speed `ω` (rad/s), as in eq. (16)–(18). Outside the map's speed range the
    /// duty is clamped to the end sample and `saturated` is set (a request within a
    /// relative 1e-12 of an end counts as on it, absorbing rounding in (17)–(18)).
    pub fn duty(&self, speed: f64) -> DutyRequest {
        let (duty, saturated) = interpolate(&self.speed, &self.duty, speed);
        DutyRequest { duty, saturated }
    }

    /// Strict variant of [`duty`](Self::duty).
    ///
    /// # Errors
    /// [`Error::Saturated`] (named `"speed"`) when `speed` lies outside the
    /// map's range; [`Error::NotFinite`] for NaN or infinity.
    pub fn duty_strict(&self, speed: f64) -> Result<f64> {
        check::finite("speed", speed)?;
        let d = self.duty(speed);
        if d.saturated {
            let (lo, hi) = self.speed_range();
            Err(Error::Saturated {
                name: "speed",
                value: speed,
                limit: if speed > hi { hi } else { lo },
            })
        } else {
            Ok(d.duty)
        }
    }
}

fn strictly_increasing(name: &'static str, values: &[f64]) -> Result<()> {
    match values.windows(2).position(|w| w[1] <= w[0]) {
        None => Ok(()),
        Some(i) => Err(Error::NotMonotone {
            name,
            index: i + 1,
            value: values[i + 1],
            previous: values[i],
        }),
    }
}

/// Relative distance beyond an end of the map that still counts as reaching it, so
/// that a request computed in floating point to land exactly on an end (e.g. the
/// right wheel at `ω_max` of eq. (20)) is not reported as saturated.
const END_TOLERANCE: f64 = 1e-12;

/// Linear interpolation of `(xs, ys)` at `x`, `xs` strictly increasing; clamped to the
/// ends, returning whether it clamped by more than [`END_TOLERANCE`].
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> (f64, bool) {
    let last = xs.len() - 1;
    if x.is_nan() {
        return (f64::NAN, false);
    }
    let slack = |end: f64| END_TOLERANCE * end.abs().max(1.0);
    if x <= xs[0] {
        return (ys[0], x < xs[0] - slack(xs[0]));
    }
    if x >= xs[last] {
        return (ys[last], x > xs[last] + slack(xs[last]));
    }
    // First index with xs[i] > x; 1 ≤ i ≤ last here.
    let i = xs.partition_point(|&v| v <= x);
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    // Samples spanning more than f64::MAX (e.g. −1 and 1e308) overflow the plain
    // differences; halving them (exact above the subnormals) and the weighted form
    // keep every result inside [y0, y1] for any finite samples.
    let t = if (x1 - x0).is_finite() {
        (x - x0) / (x1 - x0)
    } else {
        (0.5 * x - 0.5 * x0) / (0.5 * x1 - 0.5 * x0)
    };
    let y = if (y1 - y0).is_finite() {
        y0 + (y1 - y0) * t
    } else {
        (1.0 - t) * y0 + t * y1
    };
    (y.clamp(y0.min(y1), y0.max(y1)), false)
}

/// Duty cycles for both wheels (percent), with whether either was clamped to the
/// speed map's range (eq. (17)–(18)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelDuties {
    /// Right duty `d_r`, percent.
    pub right: f64,
    /// Left duty `d_l`, percent.
    pub left: f64,
    /// Either wheel's wanted speed lay outside the speed map and was clamped.
    pub saturated: bool,
}

/// A robot driven through its speed map (notes §9, A1–A3): wheels at `f(d)`, body
/// velocity by eq. (13)–(14).
#[derive(Debug, Clone, PartialEq)]
pub struct UavDrive {
    speed_map: SpeedMap,
    geometry: WheelGeometry,
    /// `r f(100)`, m/s, kept: an emulated command asks for it twice (a table lookup
    /// each), and a rollout emulates a command per robot and stage.
    max_speed: f64,
}

impl UavDrive {
    /// Both wheels obeying `speed_map`, on `geometry` (notes §9, A1–A3), as
    /// [`try_new`](Self::try_new) for a map and geometry whose derived speeds are in
    /// range (every robot of physical size).
    ///
    /// # Panics
    /// Where [`try_new`](Self::try_new) returns an error, with its message.
    pub fn new(speed_map: SpeedMap, geometry: WheelGeometry) -> Self {
        Self::try_new(speed_map, geometry).unwrap_or_else(|e| panic!("UavDrive::new: {e}"))
    }
    /// Both wheels obeying `speed_map`, on `geometry` (notes §9, A1–A3).
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the most extreme of `geometry.wheel_radius`,
    /// `geometry.half_track` and the map's largest speed magnitude
    /// (`speed_map.speed`) when a body speed the drive computes overflows: the
    /// wheel's rim speed `r max|f|` (m/s), eq. (13)'s `r (f_r + f_l)/2` at the largest
    /// speeds, or the turn rate `r max|f| / b` (rad/s) of eq. (14) and (20).
    pub fn try_new(speed_map: SpeedMap, geometry: WheelGeometry) -> Result<Self> {
        let (r, b) = (geometry.wheel_radius(), geometry.half_track());
        let (low, high) = speed_map.speed_range();
        let fastest = low.abs().max(high.abs());
        let inputs = [
            ("geometry.wheel_radius", r),
            ("geometry.half_track", b),
            ("speed_map.speed", fastest),
        ];
        for (quantity, formula, value) in [
            (
                "largest rim speed r max|f|",
                "geometry.wheel_radius · max|speed_map.speed|",
                r * fastest,
            ),
            (
                "largest body speed r (f + f)/2 of eq. (13)",
                "0.5 · geometry.wheel_radius · 2 max|speed_map.speed|",
                0.5 * r * (fastest + fastest),
            ),
            (
                "largest turn rate r max|f| / b of eq. (14)",
                "geometry.wheel_radius · max|speed_map.speed| / geometry.half_track",
                r * fastest / b,
            ),
        ] {
            check::derived_finite(quantity, formula, value, &inputs)?;
        }
        Ok(Self {
            max_speed: r * speed_map.speed(MAX_DUTY),
            speed_map,
            geometry,
        })
    }
    /// The speed map `f`.
    pub fn speed_map(&self) -> &SpeedMap {
        &self.speed_map
    }
    /// Wheel geometry `(r, b)`.
    pub fn geometry(&self) -> &WheelGeometry {
        &self.geometry
    }
    /// `v_max = r f(100)` (m/s), eq. (19); `f(100)` is held at the last sample's speed
    /// if the samples stop short of 100 %.
    pub fn max_speed(&self) -> f64 {
        self.max_speed
    }
    /// `ω_max = (1 − α) v_max / b` (rad/s), eq. (20), at speed fraction
    /// `α = v/v_max` (for `α ∈ (0, 1]`; other values give the formula's value).
    ///
    /// ```
    /// use diffdrive_core::kinematics::WheelGeometry;
    /// use diffdrive_core::uav::{SpeedMap, UavDrive};
    /// // A measured map reaching 40 rad/s at full duty, on 3 cm wheels 6 cm off centre.
    /// let map = SpeedMap::new(&[(-100.0, -40.0), (0.0, 0.0), (100.0, 40.0)])?;
    /// let drive = UavDrive::new(map, WheelGeometry::new(0.03, 0.06)?);
    /// assert!((drive.max_speed() - 1.2).abs() < 1e-12); // v_max = r f(100)
    /// assert!((drive.max_turn_rate(0.5) - 10.0).abs() < 1e-12); // (1 − α) v_max / b
    /// // At ω_max the right wheel runs at full duty, eq. (18).
    /// let d = drive.duty_cycles(0.6, 10.0);
    /// assert!((d.right - 100.0).abs() < 1e-9 && !d.saturated);
    /// # Ok::<(), diffdrive_core::Error>(())
    /// ```
    pub fn max_turn_rate(&self, speed_fraction: f64) -> f64 {
        (1.0 - speed_fraction) * self.max_speed() / self.geometry.half_track()
    }
    /// Duty cycles for body velocity `(v, ω)` (m/s, rad/s):
    /// `d_l = f⁻¹(v/r − b ω/r)` (17), `d_r = f⁻¹(v/r + b ω/r)` (18).
    pub fn duty_cycles(&self, linear_speed: f64, angular_speed: f64) -> WheelDuties {
        let (wr, wl) = self.geometry.wheel_speeds(linear_speed, angular_speed);
        let (r, l) = (self.speed_map.duty(wr), self.speed_map.duty(wl));
        WheelDuties {
            right: r.duty,
            left: l.duty,
            saturated: r.saturated || l.saturated,
        }
    }
    /// Steady body velocity `(v, ω)` (m/s, rad/s) at duties `(d_r, d_l)` (percent):
    /// eq. (13)–(14) applied to `(f(d_r), f(d_l))`.
    pub fn body_velocity(&self, right_duty: f64, left_duty: f64) -> (f64, f64) {
        self.geometry.body_velocity(
            self.speed_map.speed(right_duty),
            self.speed_map.speed(left_duty),
        )
    }
}

/// Constant-altitude UAV kinematics (notes §9): the unicycle (10)–(12) with its input
/// clipped to `v_min ≤ v ≤ v_max` (m/s) and `|ω| ≤ ω_max` (rad/s) before it acts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstrainedUnicycle {
    min_speed: f64,
    max_speed: f64,
    max_turn_rate: f64,
}

impl ConstrainedUnicycle {
    /// Limits `v_min ≤ v_max` (m/s, finite) and `ω_max` (rad/s, ≥ 0).
    ///
    /// # Errors
    /// A typed [`Error`] naming the bad limit ([`Error::Invalid`] for
    /// `max_speed < min_speed`).
    pub fn new(min_speed: f64, max_speed: f64, max_turn_rate: f64) -> Result<Self> {
        let min_speed = check::finite("min_speed", min_speed)?;
        let max_speed = check::finite("max_speed", max_speed)?;
        if max_speed < min_speed {
            return Err(Error::Invalid {
                name: "max_speed",
                value: max_speed,
                rule: format!("must be >= min_speed = {min_speed}"),
            });
        }
        Ok(Self {
            min_speed,
            max_speed,
            max_turn_rate: check::non_negative("max_turn_rate", max_turn_rate)?,
        })
    }
    /// `v_min`, m/s.
    pub fn min_speed(&self) -> f64 {
        self.min_speed
    }
    /// `v_max`, m/s.
    pub fn max_speed(&self) -> f64 {
        self.max_speed
    }
    /// `ω_max`, rad/s.
    pub fn max_turn_rate(&self) -> f64 {
        self.max_turn_rate
    }
    /// The input actually applied: `(clamp(v, v_min, v_max), clamp(ω, −ω_max, ω_max))`
    /// (m/s, rad/s). NaN components stay NaN.
    #[inline]
    pub fn clip(&self, input: &Input<2>) -> Input<2> {
        Input::<2>::new(
            input[0].clamp(self.min_speed, self.max_speed),
            input[1].clamp(-self.max_turn_rate, self.max_turn_rate),
        )
    }
}

/// Per-lane limits of [`ConstrainedUnicycle`]: `v_min`, `v_max` (m/s), `ω_max`
/// (rad/s).
#[derive(Debug, Clone, Copy)]
pub struct LimitParams<R> {
    min_speed: R,
    max_speed: R,
    max_turn_rate: R,
}

/// `x` limited to `[lo, hi]` lane-wise, NaN kept (as `f64::clamp`).
#[inline(always)]
fn clamp_between<R: Real>(x: R, lo: R, hi: R) -> R {
    R::select(x.lt(lo), lo, R::select(x.gt(hi), hi, x))
}

/// The clipped input `(clamp(v, v_min, v_max), clamp(ω, −ω_max, ω_max))`.
#[inline(always)]
fn clip<R: Real>(p: &LimitParams<R>, u: &[R; 2]) -> [R; 2] {
    [
        clamp_between(u[0], p.min_speed, p.max_speed),
        clamp_between(u[1], -p.max_turn_rate, p.max_turn_rate),
    ]
}

impl Dynamics<3, 2> for ConstrainedUnicycle {
    const STATE_NAMES: &'static [&'static str] = &["x", "y", "psi"];
    const STATE_UNITS: &'static [&'static str] = &["m", "m", "rad"];
    const INPUT_NAMES: &'static [&'static str] = &["v", "omega"];
    const INPUT_UNITS: &'static [&'static str] = &["m/s", "rad/s"];
    type Params<'a, R: Real> = LimitParams<R>;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> LimitParams<R> {
        LimitParams {
            min_speed: g.get(|m| m.min_speed),
            max_speed: g.get(|m| m.max_speed),
            max_turn_rate: g.get(|m| m.max_turn_rate),
        }
    }
    /// The unicycle at the [`clip`](ConstrainedUnicycle::clip)ped input.
    #[inline(always)]
    fn eval<R: Real>(p: &LimitParams<R>, x: &[R; 3], u: &[R; 2], heading: &SinCos<R>) -> [R; 3] {
        Unicycle::eval(&(), x, &clip(p, u), heading)
    }
}

impl ExactStep<3, 2> for ConstrainedUnicycle {
    type Coefficients<R: Real> = ();
    #[inline(always)]
    fn exact_coefficients<R: Real>(_: &LimitParams<R>, _: f64) {}
    /// The unicycle's exact arc at the clipped input.
    #[inline(always)]
    fn exact<R: Real>(
        p: &LimitParams<R>,
        _: &(),
        x: &[R; 3],
        u: &[R; 2],
        heading: &SinCos<R>,
        dt: f64,
    ) -> [R; 3] {
        Unicycle::exact(&(), &(), x, &clip(p, u), heading, dt)
    }
}

/// What the emulator does with one heading-rate request (notes §9, eq. (17)–(20)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmulatedCommand {
    /// Duty cycles sent to the wheels, percent.
    pub duties: WheelDuties,
    /// The heading rate after clipping to `±ω_max`, rad/s.
    pub commanded_turn_rate: f64,
    /// Whether the request exceeded `ω_max` and was clipped.
    pub turn_rate_clipped: bool,
    /// Resulting linear speed `v` from `f(d_r), f(d_l)`, m/s.
    pub linear_speed: f64,
    /// Resulting heading rate `ω` from `f(d_r), f(d_l)`, rad/s.
    pub angular_speed: f64,
}

/// The UAV emulator of notes §9: speed fraction `α`, so `v = α v_max`, heading rate
/// as the input, clipped to `±ω_max(α)` (eq. (20)), wheels driven by (17)–(18).
///
/// As a [`Dynamics<3, 1>`] its state is the pose `(x, y, ψ)` (m, m, rad) and its input
/// the requested heading rate (rad/s); the pose moves at the `(v, ω)` the duty cycles
/// produce through `f`.
#[derive(Debug, Clone, PartialEq)]
pub struct UavEmulator {
    drive: UavDrive,
    speed_fraction: f64,
}

impl UavEmulator {
    /// An emulator flying at `speed_fraction` `α = v/v_max ∈ (0, 1]` on `drive`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] (or [`Error::NotPositive`] for `α ≤ 0`) naming
    /// `"speed_fraction"`; [`Error::NotPositive`] named `"max_speed"` if the speed map
    /// gives `f(100) ≤ 0`; [`Error::Invalid`] naming the most extreme of
    /// `speed_fraction` and the drive's geometry when the flight speed `α v_max` (m/s)
    /// underflows to 0.
    pub fn new(drive: UavDrive, speed_fraction: f64) -> Result<Self> {
        let alpha = check::positive("speed_fraction", speed_fraction)?;
        check::in_range("speed_fraction", alpha, 0.0, 1.0)?;
        let v_max = check::positive("max_speed", drive.max_speed())?;
        let inputs = [
            ("speed_fraction", alpha),
            ("drive.geometry.wheel_radius", drive.geometry.wheel_radius()),
            ("drive.geometry.half_track", drive.geometry.half_track()),
        ];
        check::derived_positive(
            "flight speed α v_max",
            "speed_fraction · drive.max_speed",
            alpha * v_max,
            &inputs,
        )?;
        Ok(Self {
            drive,
            speed_fraction: alpha,
        })
    }
    /// The drive (speed map and geometry).
    pub fn drive(&self) -> &UavDrive {
        &self.drive
    }
    /// Speed fraction `α`.
    pub fn speed_fraction(&self) -> f64 {
        self.speed_fraction
    }
    /// Flight speed `v = α v_max`, m/s.
    pub fn speed(&self) -> f64 {
        self.speed_fraction * self.drive.max_speed()
    }
    /// `ω_max(α) = (1 − α) v_max / b`, rad/s (eq. (20)).
    pub fn max_turn_rate(&self) -> f64 {
        self.drive.max_turn_rate(self.speed_fraction)
    }
    /// The UAV limits as a [`ConstrainedUnicycle`] with `v_min = v_max = α v_max`.
    pub fn limits(&self) -> ConstrainedUnicycle {
        let v = self.speed();
        ConstrainedUnicycle {
            min_speed: v,
            max_speed: v,
            max_turn_rate: self.max_turn_rate(),
        }
    }
    /// Clip `turn_rate` (rad/s) to `±ω_max`, set the duties by (17)–(18) and report the
    /// `(v, ω)` they produce. A NaN request is treated as 0 and flagged as clipped.
    pub fn command(&self, turn_rate: f64) -> EmulatedCommand {
        let limit = self.max_turn_rate();
        let wanted = if turn_rate.is_nan() { 0.0 } else { turn_rate };
        let clipped = wanted.clamp(-limit, limit);
        let duties = self.drive.duty_cycles(self.speed(), clipped);
        let (v, w) = self.drive.body_velocity(duties.right, duties.left);
        EmulatedCommand {
            duties,
            commanded_turn_rate: clipped,
            turn_rate_clipped: clipped != turn_rate,
            linear_speed: v,
            angular_speed: w,
        }
    }
    /// Pair the emulator with a heading-rate law, giving a closed-loop [`Controller`].
    pub fn with_command<H: HeadingCommand>(self, law: H) -> GuidedUav<H> {
        GuidedUav {
            emulator: self,
            law,
        }
    }
}

/// The body velocity `(v, ω)` (m/s, rad/s) each lane's emulator produces for the
/// heading-rate requests `turn_rate` (rad/s), as [`UavEmulator::command`] gives it:
/// lane-wise ([`shared_emulated_velocity`]) when every lane flies `shared` and its
/// map has at most [`LANE_LOOKUP_SAMPLES`] samples, lane by lane otherwise (and on
/// `f64` and dual numbers).
#[inline(always)]
fn emulated_velocity<'a, R: Real>(
    emulator: impl Fn(usize) -> &'a UavEmulator,
    shared: Option<&UavEmulator>,
    turn_rate: R,
) -> (R, R) {
    let small = |e: &&UavEmulator| e.drive.speed_map.duty.len() <= LANE_LOOKUP_SAMPLES;
    if let Some(e) = shared.filter(small).filter(|_| R::LANES > 1) {
        return shared_emulated_velocity(e, turn_rate);
    }
    let mut angular = [0.0; MAX_LANES];
    let linear = R::from_fn(|l| {
        let c = emulator(l).command(turn_rate.lane(l));
        angular[l] = c.angular_speed;
        c.linear_speed
    });
    (linear, R::from_fn(|l| angular[l]))
}

/// Largest speed map looked up in lane form: [`round_trip_lanes`] compares every
/// sample, a binary search per lane (the other path) wins on larger maps (up to
/// 10⁶ samples from [`SpeedMap::from_gains`]).
const LANE_LOOKUP_SAMPLES: usize = 64;

/// [`UavEmulator::command`]'s `(v, ω)` for every lane of one emulator, in lane
/// arithmetic: the same operations in the same order (so the same bits), with each
/// wheel's way through the speed map (duty of the wanted speed, then the speed of
/// that duty) done by [`round_trip_lanes`], one search of the map per wheel.
#[inline(always)]
fn shared_emulated_velocity<R: Real>(e: &UavEmulator, turn_rate: R) -> (R, R) {
    let limit = e.max_turn_rate();
    // A NaN request is treated as 0.
    let wanted = R::select(turn_rate.le(turn_rate), turn_rate, R::splat(0.0));
    let clipped = wanted.clamp(-limit, limit);
    let geometry = &e.drive.geometry;
    let (radius, half_track) = (geometry.wheel_radius(), geometry.half_track());
    // WheelGeometry::wheel_speeds, SpeedMap::duty (eq. (17)–(18)).
    let bw = clipped * half_track;
    let v = R::splat(e.speed());
    let map = &e.drive.speed_map;
    // Then UavDrive::body_velocity: SpeedMap::speed, WheelGeometry::body_velocity.
    let right = round_trip_lanes(map, (v + bw) / radius);
    let left = round_trip_lanes(map, (v - bw) / radius);
    let half_r = R::splat(0.5 * radius);
    (
        half_r * (right + left),
        half_r * (right - left) / half_track,
    )
}

/// The segment `[x0, x1] → [y0, y1]` of a table that [`interpolate`] uses at `x`,
/// lane-wise.
#[derive(Clone, Copy)]
struct Segment<R> {
    x0: R,
    x1: R,
    y0: R,
    y1: R,
}

/// [`interpolate`]'s segment of each lane, `xs` strictly increasing: the one from
/// sample `i − 1` to `i`, `i` the number of samples at or below `x` clamped to
/// `1 ..= last`, i.e. starting at the last interior sample at or below `x` (`xs[0]`
/// if none). Found by comparing `x` with every interior sample in order and
/// carrying the segment's ends along with lane selects, so no lane is read from
/// the tables by index. Lanes outside the samples or NaN get an end segment, which
/// [`evaluate_lanes`] replaces.
#[inline(always)]
fn segment_lanes<R: Real>(xs: &[f64], ys: &[f64], x: R) -> Segment<R> {
    let (mut x0, mut x1) = (R::splat(xs[0]), R::splat(xs[1]));
    let (mut y0, mut y1) = (R::splat(ys[0]), R::splat(ys[1]));
    for (xw, yw) in xs[1..].windows(2).zip(ys[1..].windows(2)) {
        let at_or_below = R::splat(xw[0]).le(x);
        x0 = R::select(at_or_below, R::splat(xw[0]), x0);
        x1 = R::select(at_or_below, R::splat(xw[1]), x1);
        y0 = R::select(at_or_below, R::splat(yw[0]), y0);
        y1 = R::select(at_or_below, R::splat(yw[1]), y1);
    }
    Segment { x0, x1, y0, y1 }
}

/// [`interpolate`]'s value on segment `s` at `x` lane-wise (the same arithmetic and
/// clamps, so the same bits), then `replace` (a value the caller knows better, e.g.
/// at a sample hit exactly), then the table's end values `(xs₀, ys₀)`,
/// `(xsₙ, ysₙ)` beyond its ends and NaN for NaN.
#[inline(always)]
fn evaluate_lanes<R: Real>(
    s: &Segment<R>,
    x: R,
    ends: [(f64, f64); 2],
    replace: impl FnOnce(R) -> R,
) -> R {
    let Segment { x0, x1, y0, y1 } = *s;
    let half = |v: R| v * 0.5;
    // One division: the plain or the halved differences, as `interpolate` picks.
    let plain = (x1 - x0).is_finite();
    let t = R::select(plain, x - x0, half(x) - half(x0))
        / R::select(plain, x1 - x0, half(x1) - half(x0));
    let y = R::select(
        (y1 - y0).is_finite(),
        y0 + (y1 - y0) * t,
        (R::splat(1.0) - t) * y0 + t * y1,
    );
    let (lo, hi) = (y0.min(y1), y0.max(y1));
    let y = R::select(y.lt(lo), lo, y);
    let y = R::select(y.gt(hi), hi, y);
    let y = replace(y);
    let [(first_x, first_y), (last_x, last_y)] = ends;
    let y = R::select(x.ge(R::splat(last_x)), R::splat(last_y), y);
    let y = R::select(x.le(R::splat(first_x)), R::splat(first_y), y);
    R::select(x.le(x), y, R::splat(f64::NAN))
}

/// [`interpolate`]'s value lane-wise, `xs` strictly increasing (the same bits).
#[cfg(test)]
#[inline(always)]
fn interpolate_lanes<R: Real>(xs: &[f64], ys: &[f64], x: R) -> R {
    let last = xs.len() - 1;
    let ends = [(xs[0], ys[0]), (xs[last], ys[last])];
    evaluate_lanes(&segment_lanes(xs, ys, x), x, ends, |y| y)
}

/// `map.speed(map.duty(ω).duty)` lane-wise (the same bits), searching the map once.
///
/// The duty `d` of a speed inside the map lies on the segment `[d_j, d_{j+1}]` found
/// for the speed, so [`SpeedMap::speed`] at `d` uses that segment back, unless `d`
/// rounded to `d_{j+1}` itself: then it starts the next segment, whose value there
/// is `ω_{j+1} + 0` (`t = 0` on finite or halved differences alike; `+ 0` turns
/// `−0` into `+0` as the arithmetic does), or `d` is the last duty and the end
/// value takes over. Speeds outside the map give an end duty exactly, whose speed
/// is the end value.
#[inline(always)]
fn round_trip_lanes<R: Real>(map: &SpeedMap, speed: R) -> R {
    let (speeds, duties) = (&map.speed, &map.duty);
    let last = speeds.len() - 1;
    let s = segment_lanes(speeds, duties, speed);
    let duty = evaluate_lanes(
        &s,
        speed,
        [(speeds[0], duties[0]), (speeds[last], duties[last])],
        |d| d,
    );
    let back = Segment {
        x0: s.y0,
        x1: s.y1,
        y0: s.x0,
        y1: s.x1,
    };
    let at_next = duty.ge(s.y1) & duty.le(s.y1);
    evaluate_lanes(
        &back,
        duty,
        [(duties[0], speeds[0]), (duties[last], speeds[last])],
        |w| R::select(at_next, s.x1 + 0.0, w),
    )
}

/// The [`Params`](Dynamics::Params) of [`UavEmulator`]: the lanes' emulators and,
/// once [`hold_input`](Dynamics::hold_input) has run for a step, the body velocity
/// their command produces for that step's held input.
#[derive(Debug, Clone, Copy)]
pub struct UavEmulatorParams<'a, R: Real> {
    /// The emulators of the lanes (one shared emulator's speed map is looked up in
    /// lane form, per-robot emulators' lane by lane).
    pub emulators: Gather<'a, UavEmulator>,
    /// The emulated `(v, ω)` (m/s, rad/s) of the held input; NaN before
    /// [`hold_input`](Dynamics::hold_input).
    pub velocity: (R, R),
}

impl Dynamics<3, 1> for UavEmulator {
    const STATE_NAMES: &'static [&'static str] = &["x", "y", "psi"];
    const STATE_UNITS: &'static [&'static str] = &["m", "m", "rad"];
    const INPUT_NAMES: &'static [&'static str] = &["omega"];
    const INPUT_UNITS: &'static [&'static str] = &["rad/s"];
    type Params<'a, R: Real> = UavEmulatorParams<'a, R>;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> UavEmulatorParams<'a, R> {
        let nan = R::splat(f64::NAN);
        UavEmulatorParams {
            emulators: *g,
            velocity: (nan, nan),
        }
    }
    /// The command depends on the held input alone: its four table interpolations
    /// run once per step, not at each of RK4's stages.
    #[inline(always)]
    fn hold_input<'a, R: Real>(p: &UavEmulatorParams<'a, R>, u: &[R; 1]) -> UavEmulatorParams<'a, R>
    where
        Self: 'a,
    {
        UavEmulatorParams {
            emulators: p.emulators,
            velocity: emulated_velocity(
                |l| p.emulators.model(l),
                p.emulators.shared().then(|| p.emulators.model(0)),
                u[0],
            ),
        }
    }
    /// The unicycle at the `(v, ω)` the emulated duty cycles produce.
    #[inline(always)]
    fn eval<R: Real>(
        p: &UavEmulatorParams<'_, R>,
        x: &[R; 3],
        _: &[R; 1],
        heading: &SinCos<R>,
    ) -> [R; 3] {
        Unicycle::eval(&(), x, &[p.velocity.0, p.velocity.1], heading)
    }
}

/// A heading-rate law for a UAV: the wanted `ω` (rad/s) of each robot at time `t`
/// (s) and pose `(x, y, ψ)` (m, m, rad), written once for every number type like a
/// [`Controller`]. Pure.
pub trait HeadingCommand: Send + Sync {
    /// Per-robot data, one value per lane (`()` when there is none).
    type Params<R: Real>: Copy;
    /// The per-robot data of the robots `robots` (lane `l` holds `robots[l]`).
    fn params<R: Real>(&self, robots: &[usize]) -> Self::Params<R>;
    /// The requested heading rate of every lane, rad/s (clipped later by the
    /// emulator); `heading` is `(sin ψ, cos ψ)`.
    fn eval<R: Real>(
        &self,
        params: &Self::Params<R>,
        t: f64,
        state: &[R; 3],
        heading: &SinCos<R>,
    ) -> R;
    /// The requested heading rate of robot `robot`, rad/s.
    fn heading_rate(&self, robot: usize, t: f64, state: &State<3>) -> f64 {
        let x: [f64; 3] = (*state).into();
        self.eval(&self.params::<f64>(&[robot]), t, &x, &SinCos::of(x[2]))
    }
}

/// Direction of travel around an orbit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrbitDirection {
    /// Counter-clockwise (positive yaw rate on the orbit).
    CounterClockwise,
    /// Clockwise.
    Clockwise,
}

/// Loiter-circle (orbit) guidance by a vector field: with distance `d` from the centre
/// and bearing `φ` of the robot seen from it, the wanted course is
///
/// ```text
/// χ_d = φ + λ (π/2 + atan(k_o (d − R)/R))            (λ = +1 counter-clockwise)
/// ω   = χ̇_d + k_ψ wrap(χ_d − ψ)
/// χ̇_d = (v/d) sin(ψ − φ) + λ (k_o v/R) cos(ψ − φ) / (1 + (k_o (d − R)/R)²)
/// ```
///
/// On the orbit `χ_d` is tangent; off it, it points inward or outward. The feedforward
/// `χ̇_d` (the field's rate along the motion at speed `v`) removes the steady heading
/// lag a pure proportional law would leave, so the heading error decays as
/// `exp(−k_ψ t)` and then `ḋ = −v sin(atan(k_o (d − R)/R))` drives `d → R`, provided
/// the turn limit allows it (`v/R < ω_max`; the request is clipped otherwise). Within
/// `10⁻⁹ R` of the centre, where the bearing is undefined, `d` is floored at `10⁻⁹ R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitGuidance {
    center: [f64; 2],
    radius: f64,
    direction: OrbitDirection,
    speed: f64,
    convergence_gain: f64,
    heading_gain: f64,
}

impl OrbitGuidance {
    /// An orbit of `radius` `R` (m, > 0) about `center` (m), travelled in `direction`
    /// at `speed` `v` (m/s, > 0; for an emulator, [`UavEmulator::speed`]), with
    /// `convergence_gain` `k_o` (dimensionless, > 0: how sharply the field turns toward
    /// the circle) and `heading_gain` `k_ψ` (1/s, > 0).
    ///
    /// # Errors
    /// A typed [`Error`] naming the bad parameter; [`Error::Invalid`] naming the most
    /// extreme of `radius`, `speed`, `convergence_gain` and `heading_gain` when a
    /// quantity of the guidance law leaves `(0, ∞)`: the smallest distance it divides
    /// by, `10⁻⁹ R` (m), the field's gain `k_o/R` (1/m), its turn rate `k_o v/R`
    /// (rad/s), the feedforward's largest turn rate `v/(10⁻⁹ R)` (rad/s), or the
    /// largest heading correction `2π k_ψ` (rad/s).
    pub fn new(
        center: [f64; 2],
        radius: f64,
        direction: OrbitDirection,
        speed: f64,
        convergence_gain: f64,
        heading_gain: f64,
    ) -> Result<Self> {
        check::finite("center.x", center[0])?;
        check::finite("center.y", center[1])?;
        let radius = check::positive("radius", radius)?;
        let speed = check::positive("speed", speed)?;
        let convergence_gain = check::positive("convergence_gain", convergence_gain)?;
        let heading_gain = check::positive("heading_gain", heading_gain)?;
        let inputs = [
            ("radius", radius),
            ("speed", speed),
            ("convergence_gain", convergence_gain),
            ("heading_gain", heading_gain),
        ];
        let (k, v, r) = (convergence_gain, speed, radius);
        for (quantity, formula, value) in [
            ("smallest distance 1e-9 R", "1e-9 · radius", 1e-9 * r),
            ("field gain k_o/R", "convergence_gain / radius", k / r),
            (
                "field turn rate k_o v/R",
                "convergence_gain · speed / radius",
                k * v / r,
            ),
            (
                "largest feedforward turn rate",
                "speed / (1e-9 · radius)",
                v / (1e-9 * r),
            ),
            (
                "largest heading correction",
                "2π · heading_gain",
                2.0 * PI * heading_gain,
            ),
        ] {
            check::derived_positive(quantity, formula, value, &inputs)?;
        }
        Ok(Self {
            center,
            radius,
            direction,
            speed,
            convergence_gain,
            heading_gain,
        })
    }
    /// Centre, m.
    pub fn center(&self) -> [f64; 2] {
        self.center
    }
    /// Radius `R`, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Direction of travel.
    pub fn direction(&self) -> OrbitDirection {
        self.direction
    }
    /// Flight speed `v` assumed by the feedforward, m/s.
    pub fn speed(&self) -> f64 {
        self.speed
    }
    /// Convergence gain `k_o` (dimensionless): how sharply the field turns toward
    /// the circle.
    pub fn convergence_gain(&self) -> f64 {
        self.convergence_gain
    }
    /// Heading gain `k_ψ`, 1/s: the rate at which the heading error decays.
    pub fn heading_gain(&self) -> f64 {
        self.heading_gain
    }
    /// Distance of `state`'s position from the orbit (m): `|p − c| − R`.
    pub fn distance_error(&self, state: &State<3>) -> f64 {
        (state[0] - self.center[0]).hypot(state[1] - self.center[1]) - self.radius
    }
}

impl HeadingCommand for OrbitGuidance {
    type Params<R: Real> = ();

    #[inline(always)]
    fn params<R: Real>(&self, _: &[usize]) {}

    #[inline(always)]
    fn eval<R: Real>(&self, _: &(), _: f64, x: &[R; 3], _: &SinCos<R>) -> R {
        let (dx, dy) = (x[0] - self.center[0], x[1] - self.center[1]);
        let bearing = dy.atan2(dx);
        let distance = dx.hypot(dy).max(R::splat(1e-9 * self.radius));
        let lambda = match self.direction {
            OrbitDirection::CounterClockwise => 1.0,
            OrbitDirection::Clockwise => -1.0,
        };
        let (k, v, r) = (self.convergence_gain, self.speed, self.radius);
        let q = (distance - r) * k / r;
        let course = bearing + (q.atan() + FRAC_PI_2) * lambda;
        let (s, c) = (x[2] - bearing).sin_cos();
        let feedforward = R::splat(v) / distance * s + c * (lambda * k * v / r) / (q * q + 1.0);
        let error = (course - x[2] + PI).map(|e| e.rem_euclid(2.0 * PI)) - PI;
        feedforward + error * self.heading_gain
    }
}

/// A [`UavEmulator`] steered by a [`HeadingCommand`]: as a [`Controller<3, 2>`] for
/// the unicycle it returns the `(v, ω)` (m/s, rad/s) the emulated duty cycles produce
/// for the law's clipped heading-rate request.
#[derive(Debug, Clone, PartialEq)]
pub struct GuidedUav<H> {
    emulator: UavEmulator,
    law: H,
}

impl<H: HeadingCommand> GuidedUav<H> {
    /// The emulator.
    pub fn emulator(&self) -> &UavEmulator {
        &self.emulator
    }
    /// The heading-rate law.
    pub fn law(&self) -> &H {
        &self.law
    }
}

impl<H: HeadingCommand> Controller<3, 2> for GuidedUav<H> {
    type Params<'a, R: Real>
        = H::Params<R>
    where
        Self: 'a;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<R: Real>(&self, robots: &[usize]) -> H::Params<R> {
        self.law.params(robots)
    }
    /// The `(v, ω)` of [`UavEmulator::command`] for the law's request.
    #[inline(always)]
    fn eval<R: Real>(&self, p: &H::Params<R>, t: f64, x: &[R; 3], heading: &SinCos<R>) -> [R; 2] {
        let request = self.law.eval(p, t, x, heading);
        let (v, w) = emulated_velocity(|_| &self.emulator, Some(&self.emulator), request);
        [v, w]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::Lanes;

    /// The same bits, or both NaN.
    fn same_bits(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// The lane form of the emulated command gives `command`'s bits lane by lane:
    /// inside the map, on and beyond its ends, at the clip limits, for NaN and
    /// infinite requests, with a map whose samples are unevenly spaced.
    #[test]
    fn the_lane_command_is_the_command_of_each_lane() {
        // Duties 100 (k/10)³, denser near 0.
        let samples: Vec<(f64, f64)> = (-10..=10)
            .map(|k| {
                let d = 100.0 * (k as f64 / 10.0).powi(3);
                (
                    d,
                    40.0 * (d / 100.0) / (0.3 + 0.7 * (d / 100.0).abs()) + 0.01 * d,
                )
            })
            .collect();
        let drive = UavDrive::try_new(
            SpeedMap::new(&samples).unwrap(),
            WheelGeometry::new(0.03, 0.06).unwrap(),
        )
        .unwrap();
        let emulator = UavEmulator::new(drive, 0.6).unwrap();
        let limit = emulator.max_turn_rate();
        let mut requests = vec![f64::NAN, f64::INFINITY, -f64::INFINITY, 0.0, -0.0];
        requests.extend([limit, -limit, limit.next_up(), -limit.next_down(), 1e300]);
        for k in 0..600 {
            requests.push(limit * (k as f64 / 300.0 - 1.0) * 1.1 + 1e-3 * (k % 7) as f64);
        }
        while !requests.len().is_multiple_of(8) {
            requests.push(0.25 * limit);
        }
        for chunk in requests.chunks_exact(8) {
            let u = Lanes::<8>(chunk.try_into().unwrap());
            let (v, w) = shared_emulated_velocity(&emulator, u);
            for (l, &request) in chunk.iter().enumerate() {
                let c = emulator.command(request);
                assert_eq!(v.0[l].to_bits(), c.linear_speed.to_bits(), "v at {request}");
                assert_eq!(
                    w.0[l].to_bits(),
                    c.angular_speed.to_bits(),
                    "w at {request}"
                );
            }
        }
        // And each lookup on its own, at and around every sample and beyond the ends.
        let map = &emulator.drive.speed_map;
        let mut speeds: Vec<f64> = map
            .speed
            .iter()
            .flat_map(|&s| [s, s.next_up(), s.next_down()])
            .collect();
        speeds.extend([-1e308, 1e308, f64::NAN, 3.3]);
        while !speeds.len().is_multiple_of(8) {
            speeds.push(1.0);
        }
        for chunk in speeds.chunks_exact(8) {
            let d = interpolate_lanes(&map.speed, &map.duty, Lanes::<8>(chunk.try_into().unwrap()));
            for (l, &speed) in chunk.iter().enumerate() {
                let (got, expected) = (d.0[l], map.duty(speed).duty);
                assert!(
                    same_bits(got, expected),
                    "duty at {speed}: {got} vs {expected}"
                );
            }
        }
        // The round trip (the duty of a speed, then the speed of that duty), also
        // where a speed's duty rounds onto the next sample's duty, on this map and
        // on maps through −0, with gaps beyond f64::MAX and with cancellation.
        let maps = [
            SpeedMap::new(&[(-50.0, -3.0), (0.0, -0.0), (10.0, 0.1), (100.0, 7.0)]).unwrap(),
            SpeedMap::new(&[(-100.0, -1e308), (0.0, 1e308), (100.0, 1.5e308)]).unwrap(),
            SpeedMap::new(&[(-100.0, -30.0), (100.0, 30.0)]).unwrap(),
            // ω₀ + (ω₁ − ω₀) falls short of ω₁ = 0.3: only the next segment gives it.
            SpeedMap::new(&[(-100.0, -1e16), (0.0, 0.3), (100.0, 1.0)]).unwrap(),
            map.clone(),
        ];
        for map in &maps {
            let mut at: Vec<f64> = map
                .speed
                .iter()
                .flat_map(|&s| {
                    let mut near = vec![s];
                    let (mut up, mut down) = (s, s);
                    for _ in 0..6 {
                        (up, down) = (up.next_up(), down.next_down());
                        near.extend([up, down]);
                    }
                    near
                })
                .collect();
            // Across the whole map (the weighted form: the span may overflow).
            let (first, last) = (map.speed[0], map.speed[map.speed.len() - 1]);
            at.extend((0..64).map(|k| {
                let t = k as f64 / 63.0;
                (1.0 - t) * first + t * last
            }));
            at.extend([0.0, -0.0, 1.0, -1.0, 1e300, -1e300, f64::NAN]);
            while !at.len().is_multiple_of(8) {
                at.push(0.5);
            }
            for chunk in at.chunks_exact(8) {
                let back = round_trip_lanes(map, Lanes::<8>(chunk.try_into().unwrap()));
                for (l, &speed) in chunk.iter().enumerate() {
                    let (got, expected) = (back.0[l], map.speed(map.duty(speed).duty));
                    assert!(
                        same_bits(got, expected),
                        "round trip at {speed}: {got:e} vs {expected:e}"
                    );
                }
            }
        }
        // Two samples (no interior one), and samples spanning more than f64::MAX
        // (the halved differences), against the scalar lookup.
        let tables: [(&[f64], &[f64]); 3] = [
            (&[-1.0, 2.0], &[5.0, -3.0]),
            (&[-1e308, 0.0, 1e308], &[1e308, -1e308, 2.0]),
            (&[-1.5e308, -1.0, 1.7e308], &[-1.0, 1.0, 0.5]),
        ];
        for (xs, ys) in tables {
            let mut at: Vec<f64> = xs
                .iter()
                .flat_map(|&s| [s, s.next_up(), s.next_down()])
                .collect();
            at.extend([
                f64::NAN,
                f64::INFINITY,
                -f64::INFINITY,
                0.3,
                -0.7,
                1.9,
                9e307,
                -9e307,
            ]);
            while !at.len().is_multiple_of(8) {
                at.push(0.0);
            }
            for chunk in at.chunks_exact(8) {
                let got = interpolate_lanes(xs, ys, Lanes::<8>(chunk.try_into().unwrap()));
                for (l, &x) in chunk.iter().enumerate() {
                    let expected = interpolate(xs, ys, x).0;
                    assert!(
                        same_bits(got.0[l], expected),
                        "{xs:?} at {x}: {} vs {expected}",
                        got.0[l]
                    );
                }
            }
        }
    }

    #[test]
    fn orbit_guidance_returns_the_parameters_it_was_built_from() {
        let law =
            OrbitGuidance::new([1.5, -2.0], 3.0, OrbitDirection::Clockwise, 0.4, 1.7, 2.3).unwrap();
        assert_eq!(law.center(), [1.5, -2.0]);
        assert_eq!((law.radius(), law.speed()), (3.0, 0.4));
        assert_eq!(law.direction(), OrbitDirection::Clockwise);
        assert_eq!((law.convergence_gain(), law.heading_gain()), (1.7, 2.3));
        // Rebuilding from the getters gives the same law (what pickling relies on).
        let rebuilt = OrbitGuidance::new(
            law.center(),
            law.radius(),
            law.direction(),
            law.speed(),
            law.convergence_gain(),
            law.heading_gain(),
        )
        .unwrap();
        assert_eq!(rebuilt, law);
    }
}
