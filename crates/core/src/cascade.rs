//! A robot's control stack as one closed loop: a kinematic controller's `(v, ω)`
//! turned into wheel commands for the dynamic models by per-wheel speed loops.
//!
//! The kinematic laws of the notes (the hand-point tracker of §8, the UAV guidance
//! of §9) command the unicycle's `(v, ω)`. A robot with motors needs the step the
//! notes leave to the reader: wheel-speed set points from the kinematics of §6,
//!
//! ```text
//! ω_r* = (v + b ω)/r_r,    ω_l* = (v − b ω)/r_l          (rad/s at the output shaft)
//! ```
//!
//! (one radius `r` for both wheels in the notes; the drive's right and left radii
//! when its [`Chassis`](crate::dynamics::Chassis) has wheels that differ),
//!
//! and per wheel a proportional speed loop with feedforward, limited to what the
//! driver can give,
//!
//! ```text
//! u_w = clamp(k_ff ω_w* + k_p (ω_w* − ω_w), −u_max, u_max)
//! ```
//!
//! in the dynamic model's input unit: volts for [`CoupledDrive`], percent duty for
//! [`PwmCoupledDrive`]. [`WheelSpeedCascade`] is a [`Controller`] of the five-state
//! coupled models `(x, y, ψ, ω_r, ω_l)` built around any [`Controller`] of the
//! three-state pose `(x, y, ψ)`, so it runs in the SIMD closed-loop engine like any
//! other law.

use crate::calibration::WheelCalibration;
use crate::dynamics::{CoupledDrive, PwmCoupledDrive};
use crate::error::{Result, check};
use crate::integrate::Controller;
use crate::kinematics::WheelGeometry;
use crate::lanes::{Real, SinCos};

/// A kinematic controller `outer` of the pose driving a coupled model's wheels
/// through proportional wheel-speed loops with feedforward and a command limit (see
/// the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelSpeedCascade<C> {
    outer: C,
    calibration: WheelCalibration,
    gain: f64,
    feedforward: [f64; 2],
    limit: f64,
    wheel_rate: Option<f64>,
}

impl<C: Controller<3, 2>> WheelSpeedCascade<C> {
    /// `outer` gives `(v, ω)` (m/s, rad/s) from the pose; `geometry` turns them into
    /// wheel-speed set points; `gain` `k_p` (> 0) and `feedforward` `k_ff` (≥ 0, for
    /// the right and left wheel) are in input units per rad/s, `limit` `u_max` (> 0)
    /// in input units.
    ///
    /// # Errors
    /// A typed [`Error`](crate::Error) naming `gain`, `feedforward` or `limit`.
    pub fn new(
        outer: C,
        geometry: WheelGeometry,
        gain: f64,
        feedforward: [f64; 2],
        limit: f64,
    ) -> Result<Self> {
        Ok(Self {
            outer,
            calibration: WheelCalibration::nominal(&geometry),
            gain: check::positive("gain", gain)?,
            feedforward: [
                check::non_negative("feedforward", feedforward[0])?,
                check::non_negative("feedforward", feedforward[1])?,
            ],
            limit: check::positive("limit", limit)?,
            wheel_rate: None,
        })
    }

    /// The same cascade reporting `rate` (1/s, > 0) as its wheel loops' speed, for the
    /// closed-loop step check ([`Controller::closed_loop_rate`]); the drive-specific
    /// constructors set it.
    ///
    /// # Errors
    /// A typed [`Error`](crate::Error) naming `wheel_rate`.
    pub fn with_wheel_rate(mut self, rate: f64) -> Result<Self> {
        self.wheel_rate = Some(check::positive("wheel_rate", rate)?);
        Ok(self)
    }

    /// The same cascade computing its set points with the right and left radii and
    /// the half track of `calibration` (m): `ω_r* = (v + bω)/r_r`,
    /// `ω_l* = (v − bω)/r_l` (notes §6 with one radius per wheel).
    pub fn with_calibration(mut self, calibration: WheelCalibration) -> Self {
        self.calibration = calibration;
        self
    }

    /// For a [`CoupledDrive`]: its chassis's wheels (both radii), the feedforward that holds
    /// each unloaded wheel at its set point (`c/a` V per rad/s: the damping torque
    /// over the voltage gain), `gain` in V per rad/s and `voltage_limit` in V.
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn for_coupled_drive(
        outer: C,
        drive: &CoupledDrive,
        gain: f64,
        voltage_limit: f64,
    ) -> Result<Self> {
        let ff = |w: &crate::dynamics::WheelDrive| w.damping() / w.voltage_gain();
        Self::new(
            outer,
            drive.geometry(),
            gain,
            [ff(drive.right()), ff(drive.left())],
            voltage_limit,
        )?
        .with_calibration(drive.calibration())
        .with_wheel_rate(wheel_loop_rate(drive, gain))
    }

    /// For a [`PwmCoupledDrive`]: as [`for_coupled_drive`](Self::for_coupled_drive)
    /// with volts turned into duty by each driver's supply (`100 e / V_s` percent),
    /// `gain` in V per rad/s and `duty_limit` in percent (≤ 100).
    ///
    /// # Errors
    /// As [`new`](Self::new); [`Error::OutOfRange`](crate::Error::OutOfRange) for a
    /// `duty_limit` above 100.
    pub fn for_pwm_coupled_drive(
        outer: C,
        drive: &PwmCoupledDrive,
        gain: f64,
        duty_limit: f64,
    ) -> Result<Self> {
        check::in_range("duty_limit", duty_limit, 0.0, 100.0)?;
        let coupled = drive.drive();
        let supply = drive
            .right_driver()
            .supply_voltage()
            .min(drive.left_driver().supply_voltage());
        let per_volt = 100.0 / supply;
        let ff = |w: &crate::dynamics::WheelDrive| per_volt * w.damping() / w.voltage_gain();
        Self::new(
            outer,
            coupled.geometry(),
            check::positive("gain", gain)? * per_volt,
            [ff(coupled.right()), ff(coupled.left())],
            duty_limit,
        )?
        .with_calibration(coupled.calibration())
        .with_wheel_rate(wheel_loop_rate(coupled, gain))
    }

    /// The kinematic controller.
    pub fn outer(&self) -> &C {
        &self.outer
    }
    /// The geometry the set points are computed with, with the mean radius
    /// `(r_r + r_l)/2` when the wheels differ (see [`calibration`](Self::calibration)).
    pub fn geometry(&self) -> WheelGeometry {
        let c = &self.calibration;
        let r = if c.right_radius() == c.left_radius() {
            c.right_radius()
        } else {
            0.5 * (c.right_radius() + c.left_radius())
        };
        WheelGeometry::from_validated(r, c.half_track())
    }
    /// The wheels `(r_r, r_l, b)` (m) the set points are computed with.
    pub fn calibration(&self) -> WheelCalibration {
        self.calibration
    }
    /// Proportional gain `k_p`, input units per rad/s.
    pub fn gain(&self) -> f64 {
        self.gain
    }
    /// Feedforward `k_ff` of the right and left wheel, input units per rad/s.
    pub fn feedforward(&self) -> [f64; 2] {
        self.feedforward
    }
    /// Command limit `u_max`, input units.
    pub fn limit(&self) -> f64 {
        self.limit
    }
}

/// `k_p · max(a_r, a_l) · λ_max(M⁻¹)` (1/s), `gain` `k_p` in V per rad/s: the decay
/// rate of a wheel-speed error under the proportional loop.
fn wheel_loop_rate(drive: &CoupledDrive, gain: f64) -> f64 {
    let a = drive
        .right()
        .voltage_gain()
        .max(drive.left().voltage_gain());
    let inverse = drive.mass_matrix_inverse();
    let largest = inverse
        .symmetric_eigenvalues()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    gain * a * largest
}

impl<C: Controller<3, 2>> Controller<5, 2> for WheelSpeedCascade<C> {
    type Params<'a, R: Real>
        = C::Params<'a, R>
    where
        Self: 'a;
    const HEADING: Option<usize> = C::HEADING;

    #[inline(always)]
    fn params<'a, R: Real>(&'a self, robots: &[usize]) -> C::Params<'a, R> {
        self.outer.params(robots)
    }

    /// `(u_r, u_l)` from the outer law's `(v, ω)` at the pose `x[0..3]` and the wheel
    /// speeds `x[3]`, `x[4]` (rad/s).
    #[inline(always)]
    fn eval<R: Real>(
        &self,
        p: &C::Params<'_, R>,
        t: f64,
        x: &[R; 5],
        heading: &SinCos<R>,
    ) -> [R; 2] {
        let [v, w] = self.outer.eval(p, t, &[x[0], x[1], x[2]], heading);
        let c = &self.calibration;
        let turn = w * c.half_track();
        let set = [(v + turn) / c.right_radius(), (v - turn) / c.left_radius()];
        let cmd = |i: usize| {
            (set[i] * self.feedforward[i] + (set[i] - x[3 + i]) * self.gain)
                .clamp(-self.limit, self.limit)
        };
        [cmd(0), cmd(1)]
    }

    /// The faster of the outer law's rate and the wheel loops' (`k_p a λ_max(M⁻¹)`
    /// for the drive-specific constructors: how fast a speed error decays under the
    /// proportional loop, which a sampled loop must resolve).
    fn closed_loop_rate(&self) -> Option<f64> {
        match (self.outer.closed_loop_rate(), self.wheel_rate) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        }
    }
}
