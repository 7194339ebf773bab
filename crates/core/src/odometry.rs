//! Odometry from wheel encoders, and the SE(2) exponential and logarithm that join
//! a constant body velocity to the motion it produces.
//!
//! # The arc update
//!
//! Between two encoder samples the wheels turn by `Δφ_r`, `Δφ_l` (rad). With the
//! wheel radii `r_r`, `r_l` (m) and half track `b` (m) of a
//! [`WheelCalibration`], the axle midpoint travels the arc length and turns by
//!
//! ```text
//! Δs = (r_r Δφ_r + r_l Δφ_l) / 2      (m)
//! Δψ = (r_r Δφ_r − r_l Δφ_l) / (2b)   (rad)
//! ```
//!
//! and, assuming the wheel speeds were constant between the samples (the path is a
//! circular arc, or a straight line), the pose `(x, y, ψ)` (m, m, rad) moves by the
//! chord of that arc:
//!
//! ```text
//! Δx = Δs · sinc(Δψ/2) · cos(ψ + Δψ/2),   Δy = Δs · sinc(Δψ/2) · sin(ψ + Δψ/2),
//! ψ ← ψ + Δψ,                              sinc u = sin(u)/u.
//! ```
//!
//! This is the same motion as the literal arc `Δx = (Δs/Δψ)(sin(ψ + Δψ) − sin ψ)`,
//! but the literal form subtracts two nearly equal sines when `Δψ` is small and
//! loses about `|Δs|·ε/|Δψ|` (some 1e-10 m at `Δψ = 1e-6` rad for a 1 m step), which
//! is why ROS 2's `diff_drive_controller` switches to a second-order Runge–Kutta
//! step below a threshold. Here `sinc` is evaluated by its Taylor series
//! `1 − u²/6 + u⁴/120` for `|u| < 1e-4` (the next term is below `1e-28`) and as
//! `sin(u)/u` above, so the update is accurate to rounding for every turn, with no
//! switch to an approximate step. It is bit for bit the exact step of
//! [`Unicycle`](crate::kinematics::Unicycle) for `Δs = v·dt`, `Δψ = ω·dt`.
//!
//! # Headings from a gyro
//!
//! When a gyro (or any heading sensor) is given, its heading change over each
//! interval replaces the encoders' `Δψ`; the encoders still give `Δs`. Wheel slip
//! then no longer corrupts the heading, which is what drifts most in encoder-only
//! odometry.
//!
//! # SE(2)
//!
//! [`se2_exp`] moves a pose by a constant body twist `(v, v_⊥, ω)` (forward,
//! leftward, turn rate) over `dt`: in chord form the displacement is
//! `dt · sinc(ω dt/2) · R(ψ + ω dt/2) (v, v_⊥)`, with `R(α)` the rotation by `α`. With
//! `v_⊥ = 0` it is the unicycle's exact step. [`se2_log`] is its inverse: the twist
//! that joins two poses in `dt`, with the turn taken as the principal angle
//! `ω dt ∈ [−π, π]`. For two poses joined by a unicycle arc the lateral speed `v_⊥`
//! is zero (to rounding).

use crate::calibration::WheelCalibration;
use crate::error::{Error, Result, check};
use crate::lanes::Real;

/// Below this `|u|`, [`sinc`] uses its Taylor series (the first omitted term,
/// `u⁶/5040`, is below `2e-28`).
const SINC_SERIES_BELOW: f64 = 1e-4;

/// `sin(u)/u` (dimensionless) for `u` in rad, accurate to rounding near `u = 0`
/// (the series `1 − u²/6 + u⁴/120` below `|u| = 1e-4`), for every lane.
#[inline(always)]
pub fn sinc<R: Real>(u: R) -> R {
    let u2 = u * u;
    let series = R::splat(1.0) - u2 / 6.0 * (R::splat(1.0) - u2 / 20.0);
    R::select(u.abs().lt(R::splat(SINC_SERIES_BELOW)), series, u.sin() / u)
}

/// The pose `(x, y, ψ)` (m, m, rad) after the axle midpoint travels an arc of
/// length `arc_length` (m, signed: negative backwards) while the heading turns by
/// `turn` (rad), from `pose` (see the [module docs](self#the-arc-update)).
///
/// ```
/// use diffdrive_core::odometry::arc_step;
/// // A quarter circle of radius 1 m to the left.
/// let p = arc_step([0.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
/// assert!((p[0] - 1.0).abs() < 1e-15 && (p[1] - 1.0).abs() < 1e-15);
/// ```
#[inline]
pub fn arc_step(pose: [f64; 3], arc_length: f64, turn: f64) -> [f64; 3] {
    let half = turn * 0.5;
    let chord = arc_length * sinc(half);
    let (s, c) = (pose[2] + half).sin_cos();
    [pose[0] + chord * c, pose[1] + chord * s, pose[2] + turn]
}

/// A body twist: forward speed `linear` (m/s), leftward speed `lateral` (m/s, zero
/// for a wheeled robot that does not slip sideways) and turn rate `angular`
/// (rad/s), all in the body frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Forward speed `v`, m/s.
    pub linear: f64,
    /// Leftward speed `v_⊥`, m/s.
    pub lateral: f64,
    /// Turn rate `ω`, rad/s.
    pub angular: f64,
}

impl Twist {
    /// The twist of a unicycle: forward speed `linear` (m/s), turn rate `angular`
    /// (rad/s), no lateral speed.
    pub fn unicycle(linear: f64, angular: f64) -> Self {
        Self {
            linear,
            lateral: 0.0,
            angular,
        }
    }
}

/// The SE(2) exponential: the pose (m, m, rad) reached from `pose` by holding the
/// body `twist` for `dt` seconds (see the [module docs](self#se2)). With
/// `twist.lateral = 0` this is the unicycle's exact step
/// ([`Unicycle`](crate::kinematics::Unicycle) under
/// [`Exact`](crate::Exact)), bit for bit.
///
/// # Errors
/// [`Error::NotFinite`] naming `pose`, `twist` or `dt`; [`Error::NotPositive`]
/// naming `dt`.
pub fn se2_exp(pose: [f64; 3], twist: Twist, dt: f64) -> Result<[f64; 3]> {
    let dt = check::time_step(dt)?;
    finite_all("pose", &pose)?;
    finite_all("twist", &[twist.linear, twist.lateral, twist.angular])?;
    Ok(se2_exp_unchecked(pose, twist, dt))
}

/// [`se2_exp`] for inputs already known finite, `dt > 0`.
#[inline]
pub(crate) fn se2_exp_unchecked(pose: [f64; 3], twist: Twist, dt: f64) -> [f64; 3] {
    let h = twist.angular * dt;
    let half = h * 0.5;
    let scale = dt * sinc(half);
    let (forward, left) = (twist.linear * scale, twist.lateral * scale);
    let (s, c) = (pose[2] + half).sin_cos();
    [
        pose[0] + (forward * c - left * s),
        pose[1] + (forward * s + left * c),
        pose[2] + h,
    ]
}

/// The SE(2) logarithm: the constant body twist that takes `start` to `end` (poses
/// `(x, y, ψ)` in m, m, rad) in `dt` seconds, the inverse of [`se2_exp`]. The turn
/// `ω dt` is the heading change `end[2] − start[2]` when that lies in `[−π, π]`, and
/// otherwise that change reduced by whole turns into `[−π, π]` (the shortest turn).
///
/// ```
/// use diffdrive_core::odometry::{Twist, se2_exp, se2_log};
/// let start = [1.0, 2.0, 0.3];
/// let end = se2_exp(start, Twist::unicycle(0.5, 1.2), 0.1)?;
/// let twist = se2_log(start, end, 0.1)?;
/// assert!((twist.linear - 0.5).abs() < 1e-14 && (twist.angular - 1.2).abs() < 1e-13);
/// assert!(twist.lateral.abs() < 1e-14);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotFinite`] naming `start`, `end` or `dt`; [`Error::NotPositive`]
/// naming `dt`.
pub fn se2_log(start: [f64; 3], end: [f64; 3], dt: f64) -> Result<Twist> {
    let dt = check::time_step(dt)?;
    finite_all("start", &start)?;
    finite_all("end", &end)?;
    let h = principal_turn(end[2] - start[2]);
    let half = h * 0.5;
    // sinc(h/2) ≥ 2/π on [−π/2, π/2]: the division is well conditioned.
    let scale = dt * sinc(half);
    let (dx, dy) = (end[0] - start[0], end[1] - start[1]);
    let (s, c) = (start[2] + half).sin_cos();
    Ok(Twist {
        linear: (dx * c + dy * s) / scale,
        lateral: (dy * c - dx * s) / scale,
        angular: h / dt,
    })
}

/// `turn` (rad) unchanged when it lies in `[−π, π]`, otherwise reduced by whole
/// turns into that interval.
fn principal_turn(turn: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if turn.abs() <= PI {
        turn
    } else {
        let r = turn - TAU * (turn / TAU).round();
        // Rounding can leave r a hair outside [−π, π].
        r.clamp(-PI, PI)
    }
}

fn finite_all(name: &'static str, values: &[f64]) -> Result<()> {
    for &v in values {
        check::finite(name, v)?;
    }
    Ok(())
}

/// The poses (m, m, rad) of one robot along a log of cumulative wheel angles
/// `right_angles`, `left_angles` (rad, one per sample, `n ≥ 1`), starting at
/// `initial_pose` at the first sample, by the exact arc update between consecutive
/// samples (see the [module docs](self)). With `gyro_headings` (rad, `n` of them),
/// each interval's heading change is the gyro's instead of the encoders'. Returns
/// `n` poses, the first being `initial_pose`. Sample times do not enter the poses.
///
/// ```
/// use diffdrive_core::calibration::WheelCalibration;
/// use diffdrive_core::odometry::odometry_path;
/// let wheels = WheelCalibration::new(0.03, 0.03, 0.1)?;
/// // Both wheels turn 10 rad: 0.3 m straight ahead.
/// let poses = odometry_path(&wheels, [0.0; 3], &[0.0, 5.0, 10.0], &[0.0, 5.0, 10.0], None)?;
/// assert!((poses[2][0] - 0.3).abs() < 1e-15 && poses[2][2] == 0.0);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
///
/// # Errors
/// [`Error::Shape`] naming `left_angles` or `gyro_headings` when the lengths differ
/// from `right_angles`, or naming `right_angles` when it is empty;
/// [`Error::NotFinite`] naming the column or `initial_pose`.
pub fn odometry_path(
    calibration: &WheelCalibration,
    initial_pose: [f64; 3],
    right_angles: &[f64],
    left_angles: &[f64],
    gyro_headings: Option<&[f64]>,
) -> Result<Vec<[f64; 3]>> {
    let n = right_angles.len();
    if n == 0 {
        return Err(Error::Shape {
            name: "right_angles",
            expected: "(n,) with n >= 1".into(),
            got: "(0,)".into(),
        });
    }
    same_length("left_angles", left_angles, n)?;
    finite_all("initial_pose", &initial_pose)?;
    finite_all("right_angles", right_angles)?;
    finite_all("left_angles", left_angles)?;
    if let Some(g) = gyro_headings {
        same_length("gyro_headings", g, n)?;
        finite_all("gyro_headings", g)?;
    }
    Ok(path_unchecked(
        calibration,
        initial_pose,
        right_angles,
        left_angles,
        gyro_headings,
    ))
}

/// [`odometry_path`] on validated columns of equal, non-zero length.
pub(crate) fn path_unchecked(
    calibration: &WheelCalibration,
    initial_pose: [f64; 3],
    right_angles: &[f64],
    left_angles: &[f64],
    gyro_headings: Option<&[f64]>,
) -> Vec<[f64; 3]> {
    let mut pose = initial_pose;
    let mut out = Vec::with_capacity(right_angles.len());
    out.push(pose);
    for k in 1..right_angles.len() {
        let (ds, encoder_turn) = calibration.body_increment(
            right_angles[k] - right_angles[k - 1],
            left_angles[k] - left_angles[k - 1],
        );
        let turn = gyro_headings.map_or(encoder_turn, |g| g[k] - g[k - 1]);
        pose = arc_step(pose, ds, turn);
        out.push(pose);
    }
    out
}

fn same_length(name: &'static str, column: &[f64], n: usize) -> Result<()> {
    if column.len() == n {
        Ok(())
    } else {
        Err(Error::Shape {
            name,
            expected: format!("({n},)"),
            got: format!("({},)", column.len()),
        })
    }
}

/// The last sample of one robot's encoders (and gyro).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    time: f64,
    right: f64,
    left: f64,
    gyro: Option<f64>,
}

/// Wheel odometry of a batch of robots, updated sample by sample.
///
/// Each robot has its own pose `(x, y, ψ)` (m, m, rad), body velocity `(v, ω)`
/// (m/s, rad/s, the mean over the last interval) and last encoder sample; the
/// [`WheelCalibration`] is shared or per robot. Samples may come at irregular
/// times, different for each robot. [`update`](Self::update) takes cumulative wheel
/// angles (the first call for a robot only records its reference sample);
/// [`update_increments`](Self::update_increments) takes the angle increments since
/// the last call. Either may take a gyro heading, which then replaces the
/// encoders' heading change (see the [module docs](self)).
///
/// ```
/// use diffdrive_core::calibration::WheelCalibration;
/// use diffdrive_core::odometry::Odometry;
/// let wheels = WheelCalibration::new(0.03, 0.03, 0.1)?;
/// let mut odo = Odometry::new(&[wheels], &[[0.0; 3]; 2])?;
/// odo.update(&[0.0, 0.0], &[0.0, 0.0], &[0.0, 0.0], None)?; // reference samples
/// // Robot 0 spins in place, robot 1 drives straight, sampled at different times.
/// odo.update(&[0.1, 0.25], &[1.0, 2.0], &[-1.0, 2.0], None)?;
/// let [v, w] = odo.velocities()[0];
/// assert!(v.abs() < 1e-15 && (w - 0.03 / 0.1 / 0.1).abs() < 1e-12);
/// assert!((odo.poses()[1][0] - 0.06).abs() < 1e-15);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    calibrations: Vec<WheelCalibration>,
    poses: Vec<[f64; 3]>,
    velocities: Vec<[f64; 2]>,
    last: Vec<Option<Sample>>,
}

impl Odometry {
    /// Odometry of `initial_poses.len()` robots (at least one) starting at
    /// `initial_poses` (m, m, rad), with one shared calibration
    /// (`calibrations.len() == 1`) or one per robot. Velocities start at zero.
    ///
    /// # Errors
    /// [`Error::Shape`] naming `initial_poses` when empty or `calibrations` when its
    /// length is neither 1 nor the number of robots; [`Error::NotFinite`] naming
    /// `initial_poses`.
    pub fn new(calibrations: &[WheelCalibration], initial_poses: &[[f64; 3]]) -> Result<Self> {
        let robots = initial_poses.len();
        if robots == 0 {
            return Err(Error::Shape {
                name: "initial_poses",
                expected: "(robots, 3) with robots >= 1".into(),
                got: "(0, 3)".into(),
            });
        }
        if calibrations.len() != 1 && calibrations.len() != robots {
            return Err(Error::Shape {
                name: "calibrations",
                expected: format!("(1,) or ({robots},), one per robot"),
                got: format!("({},)", calibrations.len()),
            });
        }
        for p in initial_poses {
            finite_all("initial_poses", p)?;
        }
        Ok(Self {
            calibrations: calibrations.to_vec(),
            poses: initial_poses.to_vec(),
            velocities: vec![[0.0; 2]; robots],
            last: vec![None; robots],
        })
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.poses.len()
    }

    /// Each robot's pose `(x, y, ψ)` (m, m, rad). The heading is not wrapped.
    pub fn poses(&self) -> &[[f64; 3]] {
        &self.poses
    }

    /// Each robot's body velocity `(v, ω)` (m/s, rad/s): the arc length and the
    /// heading change of the last interval over its duration (zero before the
    /// first interval).
    pub fn velocities(&self) -> &[[f64; 2]] {
        &self.velocities
    }

    /// The calibration of robot `robot` (the shared one when there is one).
    ///
    /// # Panics
    /// If `robot >= self.robots()`.
    pub fn calibration(&self, robot: usize) -> &WheelCalibration {
        assert!(robot < self.robots(), "robot {robot} out of range");
        &self.calibrations[if self.calibrations.len() == 1 {
            0
        } else {
            robot
        }]
    }

    /// Put every robot back at `poses` (m, m, rad) with zero velocity and no
    /// reference sample (the next [`update`](Self::update) records one).
    ///
    /// # Errors
    /// [`Error::Shape`] naming `poses` when its length is not the number of robots;
    /// [`Error::NotFinite`] naming `poses`.
    pub fn reset(&mut self, poses: &[[f64; 3]]) -> Result<()> {
        self.batch_length("poses", poses.len())?;
        for p in poses {
            finite_all("poses", p)?;
        }
        self.poses.copy_from_slice(poses);
        self.velocities.fill([0.0; 2]);
        self.last.fill(None);
        Ok(())
    }

    fn batch_length(&self, name: &'static str, len: usize) -> Result<()> {
        if len == self.robots() {
            Ok(())
        } else {
            Err(Error::Shape {
                name,
                expected: format!("({},), one per robot", self.robots()),
                got: format!("({len},)"),
            })
        }
    }

    /// One sample per robot: `times` (s), cumulative wheel angles `right_angles`,
    /// `left_angles` (rad) and, optionally, `gyro_headings` (rad, e.g. the
    /// integrated yaw rate). A robot's first sample is its reference; each later
    /// one moves its pose by the exact arc since the previous sample and sets its
    /// velocity to that arc over the elapsed time. The gyro's heading change is used
    /// for an interval when both of its samples have a gyro heading, the encoders'
    /// otherwise. Nothing changes when an argument is rejected.
    ///
    /// # Errors
    /// [`Error::Shape`] naming the argument whose length is not the number of
    /// robots; [`Error::NotFinite`] naming the argument; [`Error::Invalid`] naming
    /// `times` when a robot's time does not exceed its previous sample's.
    pub fn update(
        &mut self,
        times: &[f64],
        right_angles: &[f64],
        left_angles: &[f64],
        gyro_headings: Option<&[f64]>,
    ) -> Result<()> {
        self.check_columns(
            ["times", "right_angles", "left_angles", "gyro_headings"],
            [times, right_angles, left_angles],
            gyro_headings,
        )?;
        for (i, &t) in times.iter().enumerate() {
            if let Some(last) = self.last[i]
                && t <= last.time
            {
                return Err(Error::Invalid {
                    name: "times",
                    value: t,
                    rule: format!(
                        "robot {i}'s sample time must exceed its previous one, {} s",
                        last.time
                    ),
                });
            }
        }
        for i in 0..self.robots() {
            let gyro = gyro_headings.map(|g| g[i]);
            let sample = Sample {
                time: times[i],
                right: right_angles[i],
                left: left_angles[i],
                gyro,
            };
            if let Some(last) = self.last[i] {
                let gyro_turn = gyro.zip(last.gyro).map(|(now, then)| now - then);
                self.advance(
                    i,
                    sample.time - last.time,
                    sample.right - last.right,
                    sample.left - last.left,
                    gyro_turn,
                );
            }
            self.last[i] = Some(sample);
        }
        Ok(())
    }

    /// One interval per robot: durations `dts` (s, > 0), wheel angle increments
    /// `right_increments`, `left_increments` (rad) and, optionally, the gyro's
    /// heading change `gyro_increments` (rad) over the interval. Moves each pose by
    /// the exact arc and sets each velocity. Nothing changes when an argument is
    /// rejected. (Independent of [`update`](Self::update)'s reference samples.)
    ///
    /// # Errors
    /// [`Error::Shape`] naming the argument whose length is not the number of
    /// robots; [`Error::NotFinite`] naming the argument; [`Error::NotPositive`]
    /// naming `dts`.
    pub fn update_increments(
        &mut self,
        dts: &[f64],
        right_increments: &[f64],
        left_increments: &[f64],
        gyro_increments: Option<&[f64]>,
    ) -> Result<()> {
        self.check_columns(
            [
                "dts",
                "right_increments",
                "left_increments",
                "gyro_increments",
            ],
            [dts, right_increments, left_increments],
            gyro_increments,
        )?;
        for &dt in dts {
            check::positive("dts", dt)?;
        }
        for i in 0..self.robots() {
            self.advance(
                i,
                dts[i],
                right_increments[i],
                left_increments[i],
                gyro_increments.map(|g| g[i]),
            );
        }
        Ok(())
    }

    /// Every column one value per robot, all finite; `names` in argument order.
    fn check_columns(
        &self,
        names: [&'static str; 4],
        columns: [&[f64]; 3],
        gyro: Option<&[f64]>,
    ) -> Result<()> {
        for (name, column) in names.into_iter().zip(columns) {
            self.batch_length(name, column.len())?;
            finite_all(name, column)?;
        }
        if let Some(g) = gyro {
            self.batch_length(names[3], g.len())?;
            finite_all(names[3], g)?;
        }
        Ok(())
    }

    fn advance(&mut self, i: usize, dt: f64, d_right: f64, d_left: f64, gyro_turn: Option<f64>) {
        let (ds, encoder_turn) = self.calibration(i).body_increment(d_right, d_left);
        let turn = gyro_turn.unwrap_or(encoder_turn);
        self.poses[i] = arc_step(self.poses[i], ds, turn);
        self.velocities[i] = [ds / dt, turn / dt];
    }
}
