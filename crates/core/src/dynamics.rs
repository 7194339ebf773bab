//! Differential-drive rigid-body dynamics (notes §5, corrected: see
//! [models](crate::models) and [errata](crate::errata)).
//!
//! Newton's law for the chassis, `M v̇ = f_r + f_l`, `J ω̇ = b (f_r − f_l)`
//! ([`Chassis::accelerations`]), and the coupled motor + chassis model
//! ([`CoupledDrive`]) with state `(x, y, ψ, ω_r, ω_l)` in (m, m, rad, rad/s, rad/s) —
//! wheel speeds at the output shaft — and input `(e_r, e_l)`, the motor terminal
//! voltages in V, with its inverse ([`CoupledDrive::voltages_for`]). The wheels may
//! have different radii `r_r`, `r_l` (m) ([`Chassis::with_wheel_radii`],
//! [`Chassis::from_calibration`]); the notes' single radius is the special case
//! `r_r = r_l = r`, reproduced bit for bit.
//!
//! # Erratum
//! The notes (§5) write
//!
//! 1. `F = (f_r + f_l)/2` and `τ = (f_r − f_l)/(2b)`. Two wheel forces on a rigid body
//!    add: `F = f_r + f_l`; and the torque of `±f` at lever arm `b` is
//!    `τ = b (f_r − f_l)` — the notes' `τ` has units N/m, not N·m.
//! 2. `(v, ω)ᵀ = 𝓜 (f_r, f_l)ᵀ`: forces give accelerations, so the left side is
//!    `(v̇, ω̇)ᵀ`.
//! 3. `𝓜 = [[1/(2M), 1/(2M)], [1/(2bJ), 1/(2bJ)]]`: this matrix is singular (equal
//!    rows), contradicting the stated `det = −1/(2MbJ) ≠ 0`; its lower row lacks a
//!    minus sign. The corrected map is `[[1/M, 1/M], [b/J, −b/J]]`, `det = −2b/(MJ)`
//!    ([`Chassis::force_map`]).
//! 4. `f_r = r τ_r`: a torque `τ_r` at a wheel of radius `r` exerts the rim force
//!    `f_r = τ_r / r` ([`Chassis::rim_force`]). The notes' chain
//!    `f_r = r J_r ω̇_r = r J_r (−k_2r ω_r + k_1r e_r)` also treats the wheel
//!    acceleration as free, whereas the chassis constrains it; eliminating the forces
//!    consistently gives the coupled model of [`CoupledDrive`].
//!
//! [`PwmCoupledDrive`] takes duty cycles (percent) instead of voltages, through the
//! averaged PWM relation `e = f(d, ω)` of notes §3 per wheel.
//!
//! The notes' voltage formula `e = 𝒦₂⁻¹ f − 𝒦₂⁻¹ 𝒦₁ ω` is the decoupled special
//! case of [`CoupledDrive::voltages_for`]: see there.

use nalgebra::Matrix2;

use crate::battery::STANDARD_GRAVITY;
use crate::calibration::WheelCalibration;
use crate::error::{Result, check};
use crate::integrate::{Dynamics, Input, State};
use crate::kinematics::WheelGeometry;
use crate::lanes::{Gather, Real, SinCos};
use crate::motor::DcMotor;
use crate::pwm::{DutyCommand, PwmDriver};

/// Rigid-body parameters of the chassis (notes §5, Fig. 8): mass, yaw inertia, the
/// right and left wheel radii and the half track.
///
/// The notes give both wheels one radius `r` ([`new`](Self::new)). A calibrated robot
/// has right and left radii `r_r`, `r_l` that differ
/// ([`with_wheel_radii`](Self::with_wheel_radii),
/// [`from_calibration`](Self::from_calibration)), with the names and conventions of
/// [`WheelCalibration`]: `v = (r_r ω_r + r_l ω_l)/2`, `ω = (r_r ω_r − r_l ω_l)/(2b)`.
/// Every model built on a chassis ([`CoupledDrive`], [`PwmCoupledDrive`],
/// [`BatteryPwmDrive`](crate::battery_load::BatteryPwmDrive), the
/// [`WheelSpeedCascade`](crate::cascade::WheelSpeedCascade) around them) uses both
/// radii.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chassis {
    mass: f64,
    yaw_inertia: f64,
    right_radius: f64,
    left_radius: f64,
    half_track: f64,
}

impl Chassis {
    /// A chassis of `mass` `M` (kg, > 0), `yaw_inertia` `J` about the axle midpoint
    /// (kg·m², > 0), `wheel_radius` `r` (m, > 0) for both wheels and `half_track` `b`,
    /// the distance from the centre to each wheel (m, > 0) (notes §5).
    ///
    /// # Errors
    /// [`Error::NotFinite`](crate::Error::NotFinite) or
    /// [`Error::NotPositive`](crate::Error::NotPositive) naming the parameter;
    /// [`Error::Invalid`](crate::Error::Invalid) naming the most extreme parameter
    /// when a derived quantity (`1/M`, `b/J`, `J/b`, `1/r`, `r² M`, `r² J/b²`)
    /// overflows or underflows.
    pub fn new(mass: f64, yaw_inertia: f64, wheel_radius: f64, half_track: f64) -> Result<Self> {
        Self::validated(
            mass,
            yaw_inertia,
            ("wheel_radius", wheel_radius),
            ("wheel_radius", wheel_radius),
            half_track,
        )
    }

    /// A chassis whose wheels have different radii (notes §5 with one radius per
    /// wheel, as [`WheelCalibration`]): `mass` `M` (kg, > 0), `yaw_inertia` `J` about
    /// the axle midpoint (kg·m², > 0), `right_radius` `r_r` and `left_radius` `r_l`
    /// (m, > 0) and `half_track` `b` (m, > 0). Equal radii give exactly
    /// [`new`](Self::new)'s chassis.
    ///
    /// # Errors
    /// [`Error::NotFinite`](crate::Error::NotFinite) or
    /// [`Error::NotPositive`](crate::Error::NotPositive) naming the parameter;
    /// [`Error::Invalid`](crate::Error::Invalid) naming the most extreme parameter
    /// when a derived quantity (`1/M`, `b/J`, `J/b`, and per wheel `1/r_w`, `r_w² M`,
    /// `r_w² J/b²`, and the radius ratios `r_l/r_r`, `r_r/r_l`) overflows or
    /// underflows.
    pub fn with_wheel_radii(
        mass: f64,
        yaw_inertia: f64,
        right_radius: f64,
        left_radius: f64,
        half_track: f64,
    ) -> Result<Self> {
        Self::validated(
            mass,
            yaw_inertia,
            ("right_radius", right_radius),
            ("left_radius", left_radius),
            half_track,
        )
    }

    /// A chassis of `mass` `M` (kg, > 0) and `yaw_inertia` `J` (kg·m², > 0) on the
    /// wheels of `calibration` (its radii `r_r`, `r_l` and half track `b`, m; e.g.
    /// the [`WheelFit::calibration`](crate::calibration::WheelFit::calibration) of
    /// [`calibrate_wheels`](crate::calibration::calibrate_wheels)) (notes §5, §6).
    ///
    /// # Errors
    /// As [`with_wheel_radii`](Self::with_wheel_radii), naming
    /// `calibration.right_radius`, `calibration.left_radius` or
    /// `calibration.half_track` when a derived quantity of theirs is out of range.
    pub fn from_calibration(
        mass: f64,
        yaw_inertia: f64,
        calibration: &WheelCalibration,
    ) -> Result<Self> {
        Self::validated_named(
            mass,
            yaw_inertia,
            ("calibration.right_radius", calibration.right_radius()),
            ("calibration.left_radius", calibration.left_radius()),
            ("calibration.half_track", calibration.half_track()),
        )
    }

    fn validated(
        mass: f64,
        yaw_inertia: f64,
        right: (&'static str, f64),
        left: (&'static str, f64),
        half_track: f64,
    ) -> Result<Self> {
        Self::validated_named(mass, yaw_inertia, right, left, ("half_track", half_track))
    }

    /// Checks every parameter and the derived quantities the models compute with.
    fn validated_named(
        mass: f64,
        yaw_inertia: f64,
        (right_name, right_radius): (&'static str, f64),
        (left_name, left_radius): (&'static str, f64),
        (track_name, half_track): (&'static str, f64),
    ) -> Result<Self> {
        let (m, j, r_r, r_l, b) = (
            check::positive("mass", mass)?,
            check::positive("yaw_inertia", yaw_inertia)?,
            check::positive(right_name, right_radius)?,
            check::positive(left_name, left_radius)?,
            check::positive(track_name, half_track)?,
        );
        let mut inputs = vec![("mass", m), ("yaw_inertia", j), (right_name, r_r)];
        if r_l != r_r || left_name != right_name {
            inputs.push((left_name, r_l));
        }
        inputs.push((track_name, b));
        // What the force map, the rim force and the coupled mass matrix compute.
        for (quantity, formula, value) in [
            ("1/M", "1 / mass".to_owned(), 1.0 / m),
            ("b/J", format!("{track_name} / yaw_inertia"), b / j),
            ("J/b", format!("yaw_inertia / {track_name}"), j / b),
        ] {
            check::derived_positive(quantity, &formula, value, &inputs)?;
        }
        let wheels: &[(&str, &str, f64)] = if right_name == left_name && r_r == r_l {
            &[("", right_name, r_r)]
        } else {
            &[("_r", right_name, r_r), ("_l", left_name, r_l)]
        };
        for &(w, name, r) in wheels {
            for (quantity, formula, value) in [
                (format!("1/r{w}"), format!("1 / {name}"), 1.0 / r),
                (format!("r{w}² M"), format!("{name}² · mass"), r * r * m),
                (
                    format!("r{w}² J/b²"),
                    format!("{name}² · yaw_inertia / {track_name}²"),
                    r * r * j / (b * b),
                ),
            ] {
                check::derived_positive(&quantity, &formula, value, &inputs)?;
            }
        }
        if wheels.len() == 2 {
            for (quantity, formula, value) in [
                ("r_l/r_r", format!("{left_name} / {right_name}"), r_l / r_r),
                ("r_r/r_l", format!("{right_name} / {left_name}"), r_r / r_l),
            ] {
                check::derived_positive(quantity, &formula, value, &inputs)?;
            }
        }
        Ok(Self {
            mass: m,
            yaw_inertia: j,
            right_radius: r_r,
            left_radius: r_l,
            half_track: b,
        })
    }
    /// Robot mass `M`, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Yaw inertia `J` about the axle midpoint, kg·m².
    pub fn yaw_inertia(&self) -> f64 {
        self.yaw_inertia
    }
    /// Wheel radius `r`, m: the mean `(r_r + r_l)/2` of the two radii, which is each
    /// radius exactly when they are equal (notes §5's single `r`).
    pub fn wheel_radius(&self) -> f64 {
        if self.has_equal_radii() {
            self.right_radius
        } else {
            0.5 * (self.right_radius + self.left_radius)
        }
    }
    /// Right wheel radius `r_r`, m.
    pub fn right_radius(&self) -> f64 {
        self.right_radius
    }
    /// Left wheel radius `r_l`, m.
    pub fn left_radius(&self) -> f64 {
        self.left_radius
    }
    /// Whether both wheels have the same radius (`r_r == r_l`, the notes' chassis).
    pub fn has_equal_radii(&self) -> bool {
        self.right_radius == self.left_radius
    }
    /// Half the track `b` (centre to each wheel), m.
    pub fn half_track(&self) -> f64 {
        self.half_track
    }
    /// The wheel geometry `(r, b)` of this chassis (notes eq. (13)–(14)), with the
    /// mean radius [`wheel_radius`](Self::wheel_radius) when the radii differ; the
    /// exact kinematics of unequal wheels is [`calibration`](Self::calibration).
    pub fn geometry(&self) -> WheelGeometry {
        WheelGeometry::from_validated(self.wheel_radius(), self.half_track)
    }
    /// The wheels of this chassis, `(r_r, r_l, b)` in m (notes eq. (13)–(14) with
    /// one radius per wheel; see [`calibration`](crate::calibration)).
    pub fn calibration(&self) -> WheelCalibration {
        WheelCalibration::from_validated(self.right_radius, self.left_radius, self.half_track)
    }
    /// The force-to-acceleration map (notes §5, corrected; see the module's
    /// [Erratum](self#erratum)): `(v̇, ω̇)ᵀ = [[1/M, 1/M], [b/J, −b/J]] (f_r, f_l)ᵀ`,
    /// entries in 1/kg and m/(kg·m²); its determinant `−2b/(MJ)` never vanishes.
    pub fn force_map(&self) -> Matrix2<f64> {
        let (im, bj) = (1.0 / self.mass, self.half_track / self.yaw_inertia);
        Matrix2::new(im, im, bj, -bj)
    }
    /// Accelerations `(v̇, ω̇)` (m/s², rad/s²) from the wheel forces on the robot
    /// `(f_r, f_l)` (N) along its heading: `M v̇ = f_r + f_l`, `J ω̇ = b (f_r − f_l)`
    /// (notes §5, corrected).
    #[inline]
    pub fn accelerations(&self, right_force: f64, left_force: f64) -> (f64, f64) {
        (
            (right_force + left_force) / self.mass,
            self.half_track * (right_force - left_force) / self.yaw_inertia,
        )
    }
    /// Wheel forces `(f_r, f_l)` (N) that produce the accelerations `(v̇, ω̇)`
    /// (m/s², rad/s²), the inverse of [`accelerations`](Self::accelerations):
    /// `f_r = (M v̇ + J ω̇/b)/2`, `f_l = (M v̇ − J ω̇/b)/2`.
    #[inline]
    pub fn wheel_forces(&self, linear_acceleration: f64, angular_acceleration: f64) -> (f64, f64) {
        let f = self.mass * linear_acceleration;
        let t = self.yaw_inertia * angular_acceleration / self.half_track;
        (0.5 * (f + t), 0.5 * (f - t))
    }
    /// The force at the rim, `f = τ / r` (N), of a torque `τ` (N·m) on a wheel of
    /// radius [`wheel_radius`](Self::wheel_radius) (notes §5, corrected: the notes
    /// write `f_r = r τ_r`). With unequal radii see
    /// [`rim_forces`](Self::rim_forces).
    #[inline]
    pub fn rim_force(&self, wheel_torque: f64) -> f64 {
        wheel_torque / self.wheel_radius()
    }
    /// The rim forces `(τ_r / r_r, τ_l / r_l)` (N) of the torques `right_torque` `τ_r`
    /// and `left_torque` `τ_l` (N·m) on the right and left wheels (notes §5,
    /// corrected `f = τ/r`, one radius per wheel).
    #[inline]
    pub fn rim_forces(&self, right_torque: f64, left_torque: f64) -> (f64, f64) {
        (
            right_torque / self.right_radius,
            left_torque / self.left_radius,
        )
    }
}

/// One wheel's drive as seen at the output shaft (notes §5): effective inertia
/// `J_e = J_hub + J_wheel + k_g² J_m`, voltage gain `a = k_g K_i / R` and back-EMF
/// damping `c = k_g² K_i K_s / R` (plus any viscous friction β).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelDrive {
    effective_inertia: f64,
    voltage_gain: f64,
    damping: f64,
}

impl WheelDrive {
    /// A wheel drive from `effective_inertia` `J_e` (kg·m², ≥ 0), `voltage_gain` `a`
    /// (N·m/V, > 0) and `damping` `c` (N·m·s/rad, ≥ 0).
    ///
    /// # Errors
    /// A typed [`Error`](crate::Error) naming the parameter that is not finite or
    /// out of range.
    pub fn new(effective_inertia: f64, voltage_gain: f64, damping: f64) -> Result<Self> {
        Ok(Self {
            effective_inertia: check::non_negative("effective_inertia", effective_inertia)?,
            voltage_gain: check::positive("voltage_gain", voltage_gain)?,
            damping: check::non_negative("damping", damping)?,
        })
    }
    /// Effective inertia `J_e` at the output shaft, kg·m².
    pub fn effective_inertia(&self) -> f64 {
        self.effective_inertia
    }
    /// Voltage gain `a = k_g K_i / R`, N·m/V.
    pub fn voltage_gain(&self) -> f64 {
        self.voltage_gain
    }
    /// Damping `c = k_g² K_i K_s / R` (+ β), N·m·s/rad.
    pub fn damping(&self) -> f64 {
        self.damping
    }
    /// The drive of a geared DC motor (notes §2) turning a wheel whose hub and tyre
    /// have inertia `hub_and_wheel_inertia` `J_hub + J_wheel` (kg·m², ≥ 0; e.g.
    /// [`WheelAssembly::wheel_inertia_without_robot`](crate::motor::WheelAssembly::wheel_inertia_without_robot)):
    ///
    /// ```text
    /// J_e = J_hub + J_wheel + k_g² J_m,   a = k_g K_i / R,   c = k_g² K_i K_s / R + β
    /// ```
    ///
    /// The motor's own `load_inertia` is not used: in the coupled model the robot's
    /// mass and yaw inertia enter through the [`Chassis`], not as the notes' `J_robot`.
    ///
    /// # Errors
    /// [`Error::NotFinite`](crate::Error::NotFinite) or
    /// [`Error::Negative`](crate::Error::Negative) naming `hub_and_wheel_inertia`;
    /// [`Error::Invalid`](crate::Error::Invalid) naming it or the most extreme motor
    /// parameter when `J_e`, `a` or `c` overflows (or `a` underflows to 0).
    pub fn from_motor(motor: &DcMotor, hub_and_wheel_inertia: f64) -> Result<Self> {
        let wheel = check::non_negative("hub_and_wheel_inertia", hub_and_wheel_inertia)?;
        let (kg, ki, r) = (
            motor.gear_ratio(),
            motor.torque_constant(),
            motor.resistance(),
        );
        let inputs = [
            ("hub_and_wheel_inertia", wheel),
            ("motor.gear_ratio", kg),
            ("motor.torque_constant", ki),
            ("motor.resistance", r),
            ("motor.rotor_inertia", motor.rotor_inertia()),
        ];
        let inertia = wheel + kg * kg * motor.rotor_inertia();
        if !inertia.is_finite() {
            return Err(crate::Error::Invalid {
                name: "hub_and_wheel_inertia",
                value: wheel,
                rule: format!(
                    "makes the effective inertia hub_and_wheel_inertia + gear_ratio² · \
                     rotor_inertia = {inertia:e}, which must be finite"
                ),
            });
        }
        let gain = check::derived_positive(
            "voltage gain",
            "motor.gear_ratio · motor.torque_constant / motor.resistance",
            kg * ki / r,
            &inputs,
        )?;
        let damping = kg * kg * ki * motor.speed_constant() / r + motor.viscous_friction();
        check::derived_positive(
            "damping",
            "motor.gear_ratio² · torque_constant · speed_constant / resistance + viscous_friction",
            damping,
            &inputs,
        )?;
        Self::new(inertia, gain, damping)
    }
    /// Net torque `a e − c ω` (N·m) the drive delivers at the output shaft at
    /// terminal `voltage` `e` (V) and wheel speed `ω` (rad/s) (notes §5).
    #[inline]
    pub fn torque(&self, voltage: f64, speed: f64) -> f64 {
        self.voltage_gain * voltage - self.damping * speed
    }
}

/// The coupled motor + chassis model (notes §5, with §2's motors), for wheels of
/// equal or unequal radii:
///
/// ```text
/// [[M_rr, M_rl], [M_rl, M_ll]] (ω̇_r, ω̇_l)ᵀ = (a_r e_r − c_r ω_r, a_l e_l − c_l ω_l)ᵀ
/// M_rr = J_e,r + r_r² (M/4 + J/(4b²)),   M_ll = J_e,l + r_l² (M/4 + J/(4b²)),
/// M_rl = r_r r_l (M/4 − J/(4b²))                                       (kg·m²)
/// ```
///
/// with the unicycle kinematics driven by `v = (r_r ω_r + r_l ω_l)/2` (m/s),
/// `ω = (r_r ω_r − r_l ω_l)/(2b)` (rad/s), the relations of
/// [`WheelCalibration`]. With one radius `r` (the notes' chassis) this is
/// `[[J_e,r + A, B], [B, J_e,l + A]]` with `A = r² (M/4 + J/(4b²))`,
/// `B = r² (M/4 − J/(4b²))`, computed with exactly the arithmetic of that form.
///
/// # Derivation (Lagrange)
/// Take the wheel angles `θ_r`, `θ_l` as coordinates, `ω_w = θ̇_w`. Rolling without
/// slip ties the chassis to them through the relations above; with the centre of
/// mass on the axle midpoint (as the notes assume) the kinetic energy of chassis and
/// wheels is
///
/// ```text
/// T = ½ M v² + ½ J ω² + ½ J_e,r ω_r² + ½ J_e,l ω_l² = ½ (ω_r, ω_l) 𝐌 (ω_r, ω_l)ᵀ
/// ```
///
/// and `𝐌 = ∂²T/∂ω∂ω` is the matrix above: `∂v/∂ω_r = r_r/2`, `∂ω/∂ω_r = r_r/(2b)`
/// give `M_rr = J_e,r + M r_r²/4 + J r_r²/(4b²)`; the mixed terms
/// `M (r_r/2)(r_l/2) + J (r_r/(2b))(−r_l/(2b))` give `M_rl`. `T` does not depend on
/// the pose or the wheel angles and the constraint forces do no virtual work
/// (Lagrange–d'Alembert; with the centre of mass on the axle there is no
/// velocity-product term), so `d/dt ∂T/∂ω_w = Q_w` reads `𝐌 ω̇ = Q`, `Q_w` the
/// generalised force on `θ_w`: the drive torque `τ_w = a_w e_w − c_w ω_w` (virtual
/// work `τ_w δθ_w`). The same follows from Newton–Euler per body:
/// `J_e,w ω̇_w = τ_w − r_w f_w` for each wheel with ground force `f_w`, and
/// `M v̇ = f_r + f_l`, `J ω̇ = b (f_r − f_l)` for the chassis
/// ([`Chassis::accelerations`]), eliminating `f_r`, `f_l`.
///
/// `𝐌` is symmetric positive definite: its determinant is
/// `J_e,r J_e,l + r_l² K₊ J_e,r + r_r² K₊ J_e,l + (r_r r_l)² (J/(2b²)) (M/2)`,
/// `K₊ = M/4 + J/(4b²)`, a sum of non-negative terms whose last is positive.
///
/// # Rolling resistance (optional)
/// [`with_rolling_resistance`](Self::with_rolling_resistance) adds the loss of notes
/// §4 (power `μ M g v`, the notes' only loss in the battery estimate) as
/// a force on the chassis opposing its speed, `M v̇ = f_r + f_l − μ M g sgn(v)`. Its
/// virtual power `−μ M g sgn(v) δv` with `v = (r_r ω_r + r_l ω_l)/2` gives wheel
/// coordinate `w` the generalised torque `∂v/∂ω_w · μ M g sgn(v) = r_w μ M g sgn(v)/2`
/// (N·m; the same `r μ M g sgn(v)/2` on both wheels when the radii are equal), which
/// its right-hand side above loses. Kinetic energy `½ ωᵀ 𝐌 ω` (chassis and wheels)
/// then obeys `d(KE)/dt = Σ_w τ_w ω_w − μ M g |v|` with `τ_w = a_w e_w − c_w ω_w`.
/// The term acts on the forward motion only: a spin in place (`v = 0`) is lossless.
///
/// At standstill `sgn(0) = 0`: the resistance is a kinetic (Coulomb-type) force, not
/// stiction. A drive force below `μ M g` therefore does not hold the robot exactly
/// still; a fixed-step integrator sets it creeping and the sign flips each step,
/// chattering about `v = 0` with an amplitude of order `μ g dt` (m/s). The default,
/// `μ = 0`, is the notes' lossless chassis, and its derivative is computed with
/// exactly the arithmetic of the lossless model (the loss term is `0 · sgn(v) = 0`,
/// subtracted exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoupledDrive {
    chassis: Chassis,
    right: WheelDrive,
    left: WheelDrive,
    /// Inverse of the 2×2 wheel mass matrix, kept so a derivative costs no solve.
    mass_matrix_inverse: Matrix2<f64>,
    rolling_resistance: f64,
    gravity: f64,
    /// `r_w μ M g / 2`, N·m, right then left: the resisting torque on each wheel
    /// coordinate while moving.
    rolling_torque: [f64; 2],
}

impl CoupledDrive {
    /// Couple a chassis with its right and left wheel drives (notes §5), as
    /// [`try_new`](Self::try_new) for parameters whose derived quantities are all in
    /// range (every chassis and drive of physical size).
    ///
    /// # Panics
    /// Where [`try_new`](Self::try_new) returns an error (parameters so extreme that
    /// the mass matrix, its inverse or the gains through it overflow or underflow),
    /// with that error's message. Use [`try_new`](Self::try_new) for parameters that
    /// are not known to be moderate.
    pub fn new(chassis: Chassis, right: WheelDrive, left: WheelDrive) -> Self {
        Self::try_new(chassis, right, left).unwrap_or_else(|e| panic!("CoupledDrive::new: {e}"))
    }

    /// Couple a chassis with its right and left wheel drives (notes §5): the mass
    /// matrix (kg·m²) of the [type docs](Self) and its inverse (1/(kg·m²)), which is
    /// always defined in exact arithmetic (see the [derivation](Self#derivation-lagrange)).
    ///
    /// # Errors
    /// [`Error::Invalid`](crate::Error::Invalid) naming the most extreme parameter
    /// given (`chassis.mass`, `chassis.yaw_inertia`, `chassis.wheel_radius` or
    /// `chassis.right_radius`/`chassis.left_radius`, `chassis.half_track`,
    /// `right.effective_inertia`, `right.voltage_gain`, `right.damping` and the same
    /// of `left`), with the derived quantity, its formula and its value, when in
    /// floating point a mass-matrix entry or its determinant overflows or vanishes,
    /// an entry of the inverse overflows (or a diagonal one underflows to 0), the
    /// kinematic gain `r/(2b)` of either wheel leaves `(0, ∞)`, an input gain
    /// `(𝐌⁻¹)_ww a_w` overflows or underflows to 0, or the fastest wheel rate
    /// ([`fastest_wheel_rate`](Self::fastest_wheel_rate)) overflows.
    pub fn try_new(chassis: Chassis, right: WheelDrive, left: WheelDrive) -> Result<Self> {
        let inputs = Self::named_inputs(&chassis, &right, &left);
        let inputs = inputs.as_slice();
        let m = Self::mass_matrix_of(&chassis, &right, &left);
        check::derived_positive(
            "mass matrix entry M_rr",
            "right.effective_inertia + r_r² (M/4 + J/(4b²))",
            m[(0, 0)],
            inputs,
        )?;
        check::derived_positive(
            "mass matrix entry M_ll",
            "left.effective_inertia + r_l² (M/4 + J/(4b²))",
            m[(1, 1)],
            inputs,
        )?;
        check::derived_finite(
            "mass matrix entry M_rl",
            "r_r r_l (M/4 − J/(4b²))",
            m[(0, 1)],
            inputs,
        )?;
        // det = J_r J_l + r_l² K₊ J_r + r_r² K₊ J_l + (A − B)(A + B) with
        // A − B = r_r r_l J/(2b²) and A + B = r_r r_l M/2: a sum of non-negative
        // terms. The textbook `m00 m11 − B²` cancels to zero when M ≫ J/b² (A and B
        // round to the same number), which made the inverse infinite for valid, if
        // extreme, chassis. Equal radii keep the form `A (J_r + J_l)` of the
        // single-radius model, bit for bit.
        let (r_r, r_l) = (chassis.right_radius, chassis.left_radius);
        let (j_r, j_l) = (right.effective_inertia, left.effective_inertia);
        let b2 = chassis.half_track * chassis.half_track;
        let k_plus = 0.25 * chassis.mass + chassis.yaw_inertia / (4.0 * b2);
        let a_r = r_r * r_r * k_plus;
        let wheels = if chassis.has_equal_radii() {
            a_r * (j_r + j_l)
        } else {
            r_l * r_l * k_plus * j_r + a_r * j_l
        };
        let rr = r_r * r_l;
        let a_minus_b = 0.5 * rr * chassis.yaw_inertia / b2;
        let a_plus_b = 0.5 * rr * chassis.mass;
        let det = check::derived_positive(
            "determinant of the mass matrix",
            "J_e,r J_e,l + r_l² K₊ J_e,r + r_r² K₊ J_e,l + (r_r r_l)² J M/(4b²)",
            j_r * j_l + wheels + a_minus_b * a_plus_b,
            inputs,
        )?;
        let mass_matrix_inverse = Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) / det;
        let inv = &mass_matrix_inverse;
        check::derived_positive(
            "inverse mass matrix entry (𝐌⁻¹)_rr",
            "M_ll / det",
            inv[(0, 0)],
            inputs,
        )?;
        check::derived_positive(
            "inverse mass matrix entry (𝐌⁻¹)_ll",
            "M_rr / det",
            inv[(1, 1)],
            inputs,
        )?;
        check::derived_finite(
            "inverse mass matrix entry (𝐌⁻¹)_rl",
            "−M_rl / det",
            inv[(0, 1)],
            inputs,
        )?;
        for (quantity, formula, value) in [
            (
                "yaw gain r_r/(2b)",
                "0.5 · r_r / b",
                0.5 * r_r / chassis.half_track,
            ),
            (
                "yaw gain r_l/(2b)",
                "0.5 · r_l / b",
                0.5 * r_l / chassis.half_track,
            ),
            (
                "input gain (𝐌⁻¹)_rr a_r",
                "(𝐌⁻¹)_rr · right.voltage_gain",
                inv[(0, 0)] * right.voltage_gain,
            ),
            (
                "input gain (𝐌⁻¹)_ll a_l",
                "(𝐌⁻¹)_ll · left.voltage_gain",
                inv[(1, 1)] * left.voltage_gain,
            ),
        ] {
            check::derived_positive(quantity, formula, value, inputs)?;
        }
        let q = inv[(0, 1)].abs();
        check::derived_finite(
            "cross input gain |(𝐌⁻¹)_rl| max(a_r, a_l)",
            "|(𝐌⁻¹)_rl| · max(right.voltage_gain, left.voltage_gain)",
            q * right.voltage_gain.max(left.voltage_gain),
            inputs,
        )?;
        let drive = Self {
            chassis,
            right,
            left,
            mass_matrix_inverse,
            rolling_resistance: 0.0,
            gravity: STANDARD_GRAVITY,
            rolling_torque: [0.0; 2],
        };
        check::derived_finite(
            "fastest wheel rate",
            "largest eigenvalue of 𝐌⁻¹ diag(right.damping, left.damping)",
            drive.fastest_wheel_rate(),
            inputs,
        )?;
        Ok(drive)
    }

    /// The parameters a user gave, as the errors of [`try_new`](Self::try_new) name
    /// them.
    fn named_inputs(
        chassis: &Chassis,
        right: &WheelDrive,
        left: &WheelDrive,
    ) -> Vec<(&'static str, f64)> {
        let mut inputs = vec![
            ("chassis.mass", chassis.mass),
            ("chassis.yaw_inertia", chassis.yaw_inertia),
        ];
        if chassis.has_equal_radii() {
            inputs.push(("chassis.wheel_radius", chassis.right_radius));
        } else {
            inputs.push(("chassis.right_radius", chassis.right_radius));
            inputs.push(("chassis.left_radius", chassis.left_radius));
        }
        inputs.extend([
            ("chassis.half_track", chassis.half_track),
            ("right.effective_inertia", right.effective_inertia),
            ("right.voltage_gain", right.voltage_gain),
            ("right.damping", right.damping),
            ("left.effective_inertia", left.effective_inertia),
            ("left.voltage_gain", left.voltage_gain),
            ("left.damping", left.damping),
        ]);
        inputs
    }

    /// This model with rolling resistance of coefficient `coefficient` `μ`
    /// (dimensionless, ≥ 0) under gravity `gravity` `g` (m/s², > 0): the force
    /// `−μ M g sgn(v)` on the chassis (notes §4; see the type's
    /// [rolling resistance](Self#rolling-resistance-optional) section). `μ = 0` is the
    /// lossless chassis.
    ///
    /// # Errors
    /// [`Error::NotFinite`](crate::Error::NotFinite),
    /// [`Error::Negative`](crate::Error::Negative) naming `"rolling_resistance"`, or
    /// [`Error::NotPositive`](crate::Error::NotPositive) naming `"gravity"`;
    /// [`Error::Invalid`](crate::Error::Invalid) naming the most extreme of
    /// `rolling_resistance`, `gravity` and the chassis' parameters when a wheel's
    /// resisting torque `r_w μ M g/2` or the wheel acceleration it causes overflows.
    pub fn with_rolling_resistance(self, coefficient: f64, gravity: f64) -> Result<Self> {
        let rolling_resistance = check::non_negative("rolling_resistance", coefficient)?;
        let gravity = check::positive("gravity", gravity)?;
        let c = &self.chassis;
        let rolling_torque = [
            0.5 * c.right_radius * rolling_resistance * c.mass * gravity,
            0.5 * c.left_radius * rolling_resistance * c.mass * gravity,
        ];
        let mut inputs = vec![
            ("rolling_resistance", rolling_resistance),
            ("gravity", gravity),
        ];
        inputs.extend(Self::named_inputs(c, &self.right, &self.left));
        let inv = &self.mass_matrix_inverse;
        let acceleration = inv.abs() * nalgebra::Vector2::from(rolling_torque);
        for (quantity, formula, value) in [
            (
                "rolling-resistance torque of the right wheel",
                "0.5 · chassis.right_radius · rolling_resistance · chassis.mass · gravity",
                rolling_torque[0],
            ),
            (
                "rolling-resistance torque of the left wheel",
                "0.5 · chassis.left_radius · rolling_resistance · chassis.mass · gravity",
                rolling_torque[1],
            ),
            (
                "wheel acceleration of the rolling resistance",
                "max(|𝐌⁻¹| (r_r, r_l)ᵀ) · rolling_resistance · chassis.mass · gravity / 2",
                acceleration.max(),
            ),
        ] {
            check::derived_finite(quantity, formula, value, &inputs)?;
        }
        Ok(Self {
            rolling_resistance,
            gravity,
            rolling_torque,
            ..self
        })
    }
    /// Rolling-resistance coefficient `μ`, dimensionless (0 unless set with
    /// [`with_rolling_resistance`](Self::with_rolling_resistance)).
    pub fn rolling_resistance(&self) -> f64 {
        self.rolling_resistance
    }
    /// Gravity `g`, m/s², used by the rolling resistance
    /// ([`STANDARD_GRAVITY`] unless set).
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// Whether the rolling-resistance term is active (`μ > 0`). When it is not, the
    /// derivative is bit-identical to the lossless model's.
    #[inline]
    pub fn has_rolling_resistance(&self) -> bool {
        self.rolling_resistance != 0.0
    }
    /// The sign of the forward speed `v = (r_r ω_r + r_l ω_l)/2` at `state`, as the
    /// derivative computes it (`sgn(ω_r + (r_l/r_r) ω_l)`, `sgn(0) = 0`).
    #[inline]
    fn speed_sign(&self, state: &State<5>) -> f64 {
        let p = Self::params::<f64>(&Gather::one(self));
        Real::sign(state[3] + p.ratio * state[4])
    }
    /// The rolling-resistance force `−μ M g sgn(v)` (N) on the chassis along its
    /// heading at `state`, `sgn(0) = 0`; its power is `−μ M g |v|` (W) (notes §4).
    #[inline]
    pub fn rolling_resistance_force(&self, state: &State<5>) -> f64 {
        if self.has_rolling_resistance() {
            -self.rolling_resistance * self.chassis.mass * self.gravity * self.speed_sign(state)
        } else {
            0.0
        }
    }
    /// The generalised torques `(r_r, r_l) μ M g sgn(v)/2` (N·m) the rolling
    /// resistance takes from the right and left wheel coordinates at `state` (notes
    /// §4; type-level [rolling resistance](Self#rolling-resistance-optional) section).
    #[inline]
    pub fn rolling_resistance_torques(&self, state: &State<5>) -> (f64, f64) {
        if self.has_rolling_resistance() {
            let s = self.speed_sign(state);
            (self.rolling_torque[0] * s, self.rolling_torque[1] * s)
        } else {
            (0.0, 0.0)
        }
    }

    fn mass_matrix_of(chassis: &Chassis, right: &WheelDrive, left: &WheelDrive) -> Matrix2<f64> {
        let (r_r, r_l) = (chassis.right_radius, chassis.left_radius);
        let jb = chassis.yaw_inertia / (4.0 * chassis.half_track * chassis.half_track);
        let plus = 0.25 * chassis.mass + jb;
        let minus = 0.25 * chassis.mass - jb;
        let cross = r_r * r_l * minus;
        Matrix2::new(
            right.effective_inertia + r_r * r_r * plus,
            cross,
            cross,
            left.effective_inertia + r_l * r_l * plus,
        )
    }

    /// The chassis parameters.
    pub fn chassis(&self) -> &Chassis {
        &self.chassis
    }
    /// The right wheel's drive.
    pub fn right(&self) -> &WheelDrive {
        &self.right
    }
    /// The left wheel's drive.
    pub fn left(&self) -> &WheelDrive {
        &self.left
    }
    /// The wheel mass matrix `[[M_rr, M_rl], [M_rl, M_ll]]` of the
    /// [type docs](Self) (`[[J_e,r + A, B], [B, J_e,l + A]]` for equal radii), kg·m².
    pub fn mass_matrix(&self) -> Matrix2<f64> {
        Self::mass_matrix_of(&self.chassis, &self.right, &self.left)
    }
    /// Its inverse, 1/(kg·m²).
    pub fn mass_matrix_inverse(&self) -> Matrix2<f64> {
        self.mass_matrix_inverse
    }
    /// The wheel geometry `(r, b)` (notes eq. (13)–(14)), with the mean radius when
    /// the radii differ ([`Chassis::geometry`]); the model's own kinematics is
    /// [`calibration`](Self::calibration).
    pub fn geometry(&self) -> WheelGeometry {
        self.chassis.geometry()
    }
    /// The wheels `(r_r, r_l, b)` (m) whose kinematics the model uses (notes
    /// eq. (13)–(14) with one radius per wheel).
    pub fn calibration(&self) -> WheelCalibration {
        self.chassis.calibration()
    }
    /// Body velocity `(v, ω)` (m/s, rad/s) at `state`: `v = (r_r ω_r + r_l ω_l)/2`,
    /// `ω = (r_r ω_r − r_l ω_l)/(2b)` (eq. (13)–(14); `v = r(ω_r + ω_l)/2`,
    /// `ω = r(ω_r − ω_l)/(2b)` for equal radii).
    #[inline]
    pub fn body_velocity(&self, state: &State<5>) -> (f64, f64) {
        let p = Self::params::<f64>(&Gather::one(self));
        body_velocity(&p, state[3], state[4])
    }
    /// Wheel accelerations `(ω̇_r, ω̇_l)` (rad/s²) at `state` under voltages `input`
    /// `(e_r, e_l)` (V): the mass matrix solved against the drive torques (notes §5).
    /// With rolling resistance each torque first loses its
    /// [`rolling_resistance_torques`](Self::rolling_resistance_torques).
    #[inline]
    pub fn wheel_accelerations(&self, state: &State<5>, input: &Input<2>) -> (f64, f64) {
        let p = Self::params::<f64>(&Gather::one(self));
        let [ar, al] = wheel_accelerations(&p, state[3], state[4], [input[0], input[1]]);
        (ar, al)
    }
    /// Body accelerations `(v̇, ω̇)` (m/s², rad/s²) at `state` under voltages `input`
    /// (V): eq. (13)–(14) applied to [`wheel_accelerations`](Self::wheel_accelerations)
    /// (with each wheel's radius).
    pub fn body_accelerations(&self, state: &State<5>, input: &Input<2>) -> (f64, f64) {
        let (ar, al) = self.wheel_accelerations(state, input);
        if self.chassis.has_equal_radii() {
            self.chassis.geometry().body_velocity(ar, al)
        } else {
            self.chassis.calibration().body_velocity(ar, al)
        }
    }
    /// The forces `(f_r, f_l)` (N) the ground exerts on the robot through each wheel
    /// at `state` under voltages `input` (V): what is left of each drive's torque after
    /// accelerating the wheel itself, at its rim, `f_w = (a e_w − c ω_w − J_e ω̇_w)/r_w`
    /// (notes §5, corrected `f = τ/r`). Fed to [`Chassis::accelerations`] they give
    /// [`body_accelerations`](Self::body_accelerations) — with rolling resistance,
    /// after adding [`rolling_resistance_force`](Self::rolling_resistance_force) to
    /// their sum (half to each wheel keeps `ω̇` unchanged).
    pub fn ground_forces(&self, state: &State<5>, input: &Input<2>) -> (f64, f64) {
        let (ar, al) = self.wheel_accelerations(state, input);
        let right = self.right.torque(input[0], state[3]) - self.right.effective_inertia * ar;
        let left = self.left.torque(input[1], state[4]) - self.left.effective_inertia * al;
        self.chassis.rim_forces(right, left)
    }
    /// Inverse dynamics: the voltages `(e_r, e_l)` (V) that give the accelerations
    /// `(v̇, ω̇)` (m/s², rad/s²) at `state` (notes §5). The wanted wheel
    /// accelerations `ω̇_r = (v̇ + b ω̇)/r_r`, `ω̇_l = (v̇ − b ω̇)/r_l` go through the
    /// mass matrix, and each drive is solved for its voltage:
    /// `e_w = ((𝐌 ω̇)_w + c_w ω_w) / a_w`.
    ///
    /// The notes' (§5) `(e_r, e_l) = 𝒦₂⁻¹ (f_r, f_l) − 𝒦₂⁻¹ 𝒦₁ (ω_r, ω_l)` is the special
    /// case of decoupled wheels (`J = M b²`, so `B = 0` and `𝐌` is diagonal), read with
    /// the corrected rim force `f = τ/r` and the wheel's full load in place of `J_r`.
    /// No limit on the voltages is applied; compare with the supply.
    ///
    /// With rolling resistance each drive also supplies its
    /// [`rolling_resistance_torques`](Self::rolling_resistance_torques) at the current
    /// speed's sign: `e_w = ((𝐌 ω̇)_w + c_w ω_w + r_w μ M g sgn(v)/2) / a_w`.
    pub fn voltages_for(
        &self,
        state: &State<5>,
        linear_acceleration: f64,
        angular_acceleration: f64,
    ) -> (f64, f64) {
        let (ar, al) = self
            .chassis
            .calibration()
            .wheel_speeds(linear_acceleration, angular_acceleration);
        let m = self.mass_matrix();
        let mut tr = m[(0, 0)] * ar + m[(0, 1)] * al;
        let mut tl = m[(1, 0)] * ar + m[(1, 1)] * al;
        if self.has_rolling_resistance() {
            let (loss_r, loss_l) = self.rolling_resistance_torques(state);
            tr += loss_r;
            tl += loss_l;
        }
        (
            (tr + self.right.damping * state[3]) / self.right.voltage_gain,
            (tl + self.left.damping * state[4]) / self.left.voltage_gain,
        )
    }
    /// Steady wheel speeds `(a_r e_r / c_r, a_l e_l / c_l)` (rad/s) at constant
    /// voltages `input` (V), where both drive torques vanish; `±∞` (or NaN at
    /// `e = 0`) for a drive with no damping.
    pub fn steady_wheel_speeds(&self, input: &Input<2>) -> (f64, f64) {
        (
            self.right.voltage_gain * input[0] / self.right.damping,
            self.left.voltage_gain * input[1] / self.left.damping,
        )
    }
    /// The largest decay rate `λ` (1/s) of the wheel dynamics
    /// `ω̇ = −𝐌⁻¹ diag(c_r, c_l) ω + …`: the larger eigenvalue of `P = 𝐌⁻¹ diag(c_r, c_l)`
    /// (real and ≥ 0, since `P` is similar to the symmetric `C^{1/2} 𝐌⁻¹ C^{1/2}`). In
    /// closed form, with `𝐌⁻¹ = [[p, q], [q, s]]`,
    /// `λ = (p c_r + s c_l)/2 + √(((p c_r − s c_l)/2)² + q² c_r c_l)`, where the square
    /// root's argument is a sum of squares (no cancellation). The rolling resistance
    /// is a bounded force, not a rate, and does not enter. `+∞` where extreme
    /// parameters overflow the inverse mass matrix (never NaN).
    pub fn fastest_wheel_rate(&self) -> f64 {
        let m = &self.mass_matrix_inverse;
        let (cr, cl) = (self.right.damping, self.left.damping);
        let (pr, sl, q) = (m[(0, 0)] * cr, m[(1, 1)] * cl, m[(0, 1)]);
        let half_sum = 0.5 * (pr + sl);
        let half_difference = 0.5 * (pr - sl);
        let rate = half_sum + (half_difference * half_difference + q * q * cr * cl).sqrt();
        // Only parameters so extreme that the inverse overflowed (∞ · 0) get here;
        // an infinite rate makes `check_stable_step` refuse every step rather than
        // pass a NaN comparison.
        if rate.is_nan() { f64::INFINITY } else { rate }
    }
}

/// Per-lane constants of [`CoupledDrive`]'s derivative.
#[derive(Debug, Clone, Copy)]
pub struct CoupledParams<R> {
    /// `r_r/2` (m): `v = r_r/2 (ω_r + (r_l/r_r) ω_l)`.
    half_radius: R,
    /// `r_r/(2b)`: `ω = r_r/(2b) (ω_r − (r_l/r_r) ω_l)`.
    yaw_gain: R,
    /// `r_l/r_r` (1 for equal radii, which then multiplies exactly).
    ratio: R,
    /// `a_w`, N·m/V, right then left.
    gain: [R; 2],
    /// `c_w`, N·m·s/rad, right then left.
    damping: [R; 2],
    /// `r_w μ M g / 2`, N·m, right then left (0 without rolling resistance).
    rolling_torque: [R; 2],
    /// Whether any lane has rolling resistance (the loss is skipped otherwise; it
    /// would subtract an exact zero).
    rolling: bool,
    /// The inverse mass matrix, row-major, 1/(kg·m²).
    inverse: [R; 4],
}

/// `(v, ω)` (m/s, rad/s) at wheel speeds `(ω_r, ω_l)` (eq. (13)–(14) with one
/// radius per wheel): `v = (r_r/2)(ω_r + κ ω_l)`, `ω = (r_r/(2b))(ω_r − κ ω_l)`,
/// `κ = r_l/r_r`. With equal radii `κ ω_l = ω_l` exactly, so this is the
/// single-radius `(r/2)(ω_r + ω_l)`, `(r/(2b))(ω_r − ω_l)` bit for bit, in every lane.
#[inline(always)]
fn body_velocity<R: Real>(p: &CoupledParams<R>, right: R, left: R) -> (R, R) {
    let left = p.ratio * left;
    (p.half_radius * (right + left), p.yaw_gain * (right - left))
}

/// `(ω̇_r, ω̇_l)` (rad/s²) at wheel speeds `(ω_r, ω_l)` under voltages `e` (V): the
/// mass matrix solved against the drive torques less the rolling resistance's.
#[inline(always)]
fn wheel_accelerations<R: Real>(p: &CoupledParams<R>, right: R, left: R, e: [R; 2]) -> [R; 2] {
    let mut tr = p.gain[0] * e[0] - p.damping[0] * right;
    let mut tl = p.gain[1] * e[1] - p.damping[1] * left;
    if p.rolling {
        // sgn(v) = sgn(ω_r + κ ω_l), r_r > 0.
        let sign = (right + p.ratio * left).sign();
        tr -= p.rolling_torque[0] * sign;
        tl -= p.rolling_torque[1] * sign;
    }
    let m = &p.inverse;
    [m[0] * tr + m[1] * tl, m[2] * tr + m[3] * tl]
}

/// The coupled derivative at voltages `e` (V).
#[inline(always)]
fn coupled_eval<R: Real>(
    p: &CoupledParams<R>,
    x: &[R; 5],
    e: [R; 2],
    heading: &SinCos<R>,
) -> [R; 5] {
    let (v, w) = body_velocity(p, x[3], x[4]);
    let [ar, al] = wheel_accelerations(p, x[3], x[4], e);
    [v * heading.cos, v * heading.sin, w, ar, al]
}

impl Dynamics<5, 2> for CoupledDrive {
    const STATE_NAMES: &'static [&'static str] = &["x", "y", "psi", "omega_r", "omega_l"];
    const STATE_UNITS: &'static [&'static str] = &["m", "m", "rad", "rad/s", "rad/s"];
    const INPUT_NAMES: &'static [&'static str] = &["e_r", "e_l"];
    const INPUT_UNITS: &'static [&'static str] = &["V", "V"];
    type Params<'a, R: Real> = CoupledParams<R>;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> CoupledParams<R> {
        CoupledParams {
            half_radius: g.get(|m| 0.5 * m.chassis.right_radius),
            yaw_gain: g.get(|m| 0.5 * m.chassis.right_radius / m.chassis.half_track),
            ratio: g.get(|m| m.chassis.left_radius / m.chassis.right_radius),
            gain: [
                g.get(|m| m.right.voltage_gain),
                g.get(|m| m.left.voltage_gain),
            ],
            damping: [g.get(|m| m.right.damping), g.get(|m| m.left.damping)],
            rolling_torque: [
                g.get(|m| m.rolling_torque[0]),
                g.get(|m| m.rolling_torque[1]),
            ],
            rolling: (0..g.lanes()).any(|l| g.model(l).has_rolling_resistance()),
            inverse: [(0, 0), (0, 1), (1, 0), (1, 1)]
                .map(|ij| g.get(|m| m.mass_matrix_inverse[ij])),
        }
    }
    /// `(v cos ψ, v sin ψ, ω, ω̇_r, ω̇_l)` with the wheel accelerations of
    /// [`wheel_accelerations`](CoupledDrive::wheel_accelerations).
    #[inline(always)]
    fn eval<R: Real>(p: &CoupledParams<R>, x: &[R; 5], u: &[R; 2], heading: &SinCos<R>) -> [R; 5] {
        coupled_eval(p, x, *u, heading)
    }
    /// [`fastest_wheel_rate`](CoupledDrive::fastest_wheel_rate): the pose states add
    /// zero eigenvalues only.
    fn fastest_rate(&self) -> Option<f64> {
        Some(self.fastest_wheel_rate())
    }
}

/// The coupled model driven by duty cycles (notes §3 + §5): state
/// `(x, y, ψ, ω_r, ω_l)` as [`CoupledDrive`], input `(d_r, d_l)` in percent, each
/// wheel fed the averaged terminal voltage `e_w = f(d_w, ω_w) = V_s d_w/100 +
/// K_s k_g ω_w (1 − |d_w|/100)` of its own [`PwmDriver`].
///
/// Duties outside `[−100, 100]` are clamped, as the driver would. For the average to
/// equal the switched drive's mean torque, each driver's `K_s k_g` must be the one of
/// the motor behind that wheel's [`WheelDrive`] (so that "off", zero current, is
/// `a e_emf − c ω = −β ω`); [`from_motors`](Self::from_motors) ensures it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmCoupledDrive {
    drive: CoupledDrive,
    right: PwmDriver,
    left: PwmDriver,
}

impl PwmCoupledDrive {
    /// `drive` with its right and left wheels behind the drivers `right_driver` and
    /// `left_driver` (the names of the accessors and of the Python keywords) (notes
    /// §3 + §5).
    ///
    /// # Errors
    /// [`Error::Invalid`](crate::Error::Invalid) naming the most extreme parameter
    /// given (`right_driver.supply_voltage`, `right_driver.back_emf_per_speed`, the
    /// same of `left_driver`, or the drive's `right.voltage_gain`/`left.voltage_gain`
    /// and `right.damping`/`left.damping`) when a wheel's full-duty torque
    /// `a_w V_s` (N·m), its back-EMF feedback `a_w K_s k_g` (N·m·s/rad), or the wheel
    /// acceleration `|𝐌⁻¹| (a_r V_r, a_l V_l)ᵀ` (rad/s²) at full duty overflows (or
    /// one of these underflows to 0).
    pub fn new(
        drive: CoupledDrive,
        right_driver: PwmDriver,
        left_driver: PwmDriver,
    ) -> Result<Self> {
        let (r, l) = (&drive.right, &drive.left);
        let inputs = [
            ("right_driver.supply_voltage", right_driver.supply_voltage()),
            (
                "right_driver.back_emf_per_speed",
                right_driver.back_emf_per_speed(),
            ),
            ("left_driver.supply_voltage", left_driver.supply_voltage()),
            (
                "left_driver.back_emf_per_speed",
                left_driver.back_emf_per_speed(),
            ),
            ("drive.right.voltage_gain", r.voltage_gain),
            ("drive.right.damping", r.damping),
            ("drive.left.voltage_gain", l.voltage_gain),
            ("drive.left.damping", l.damping),
        ];
        let full = nalgebra::Vector2::new(
            r.voltage_gain * right_driver.supply_voltage(),
            l.voltage_gain * left_driver.supply_voltage(),
        );
        for (quantity, formula, value) in [
            (
                "full-duty torque of the right wheel",
                "drive.right.voltage_gain · right_driver.supply_voltage",
                full[0],
            ),
            (
                "full-duty torque of the left wheel",
                "drive.left.voltage_gain · left_driver.supply_voltage",
                full[1],
            ),
            (
                "back-EMF feedback of the right wheel",
                "drive.right.voltage_gain · right_driver.back_emf_per_speed",
                r.voltage_gain * right_driver.back_emf_per_speed(),
            ),
            (
                "back-EMF feedback of the left wheel",
                "drive.left.voltage_gain · left_driver.back_emf_per_speed",
                l.voltage_gain * left_driver.back_emf_per_speed(),
            ),
            (
                "full-duty wheel acceleration",
                "max(|𝐌⁻¹| (a_r V_s,r, a_l V_s,l)ᵀ)",
                (drive.mass_matrix_inverse.abs() * full).max(),
            ),
        ] {
            check::derived_positive(quantity, formula, value, &inputs)?;
        }
        Ok(Self {
            drive,
            right: right_driver,
            left: left_driver,
        })
    }
    /// Build chassis, drives and drivers from two motors (which may differ), each
    /// turning a wheel of own inertia `hub_and_wheel_inertia` `J_hub + J_wheel`
    /// (kg·m², ≥ 0), both drivers on supply `supply_voltage` `V_s` (V, > 0).
    ///
    /// # Errors
    /// As [`WheelDrive::from_motor`], [`CoupledDrive::try_new`],
    /// [`PwmDriver::for_motor`] and [`new`](Self::new).
    pub fn from_motors(
        chassis: Chassis,
        right_motor: &DcMotor,
        left_motor: &DcMotor,
        hub_and_wheel_inertia: f64,
        supply_voltage: f64,
    ) -> Result<Self> {
        let drive = CoupledDrive::try_new(
            chassis,
            WheelDrive::from_motor(right_motor, hub_and_wheel_inertia)?,
            WheelDrive::from_motor(left_motor, hub_and_wheel_inertia)?,
        )?;
        Self::new(
            drive,
            PwmDriver::for_motor(right_motor, supply_voltage)?,
            PwmDriver::for_motor(left_motor, supply_voltage)?,
        )
    }
    /// The voltage-driven model underneath.
    pub fn drive(&self) -> &CoupledDrive {
        &self.drive
    }
    /// The right wheel's driver.
    pub fn right_driver(&self) -> &PwmDriver {
        &self.right
    }
    /// The left wheel's driver.
    pub fn left_driver(&self) -> &PwmDriver {
        &self.left
    }
    /// The averaged terminal voltages `(f(d_r, ω_r), f(d_l, ω_l))` (V) at `state` for
    /// duties `input` (percent, clamped to ±100). NaN where a duty or wheel speed is
    /// not finite.
    #[inline]
    pub fn voltages(&self, state: &State<5>, input: &Input<2>) -> Input<2> {
        let p = Self::params::<f64>(&Gather::one(self));
        let e = pwm_voltages(&p, state[3], state[4], [input[0], input[1]]);
        Input::<2>::new(e[0], e[1])
    }
    /// Inverse dynamics in duty cycles: the commands that give `(v̇, ω̇)` (m/s²,
    /// rad/s²) at `state` — [`CoupledDrive::voltages_for`] followed by each driver's
    /// corrected inverse `d = g(e, ω)` (notes §3), saturated (and flagged) where the
    /// voltage is out of reach.
    ///
    /// # Errors
    /// [`Error::NotFinite`](crate::Error::NotFinite) if the state or the
    /// accelerations are not finite.
    pub fn duties_for(
        &self,
        state: &State<5>,
        linear_acceleration: f64,
        angular_acceleration: f64,
    ) -> Result<(DutyCommand, DutyCommand)> {
        let (er, el) = self
            .drive
            .voltages_for(state, linear_acceleration, angular_acceleration);
        Ok((
            self.right.duty_cycle(er, state[3])?,
            self.left.duty_cycle(el, state[4])?,
        ))
    }
}

/// Per-lane constants of [`PwmCoupledDrive`]: the drive's, and each driver's
/// supply `V_s` (V) and back-EMF constant `K_s k_g` (V·s/rad), right then left.
#[derive(Debug, Clone, Copy)]
pub struct PwmCoupledParams<R> {
    drive: CoupledParams<R>,
    supply: [R; 2],
    back_emf_per_speed: [R; 2],
}

/// The averaged terminal voltages `f(d_w, ω_w) = V_s d/100 + K_s k_g ω (1 − |d|/100)`
/// (V) at wheel speeds `(ω_r, ω_l)` for duties `d` (percent, clamped to ±100).
#[inline(always)]
fn pwm_voltages<R: Real>(p: &PwmCoupledParams<R>, right: R, left: R, d: [R; 2]) -> [R; 2] {
    let speeds = [right, left];
    let mut e = d;
    for w in 0..2 {
        let duty = d[w].clamp(-100.0, 100.0);
        let e_emf = p.back_emf_per_speed[w] * speeds[w];
        e[w] = p.supply[w] * duty / 100.0 + e_emf * (R::splat(1.0) - duty.abs() / 100.0);
    }
    e
}

impl Dynamics<5, 2> for PwmCoupledDrive {
    const STATE_NAMES: &'static [&'static str] = &["x", "y", "psi", "omega_r", "omega_l"];
    const STATE_UNITS: &'static [&'static str] = &["m", "m", "rad", "rad/s", "rad/s"];
    const INPUT_NAMES: &'static [&'static str] = &["d_r", "d_l"];
    const INPUT_UNITS: &'static [&'static str] = &["%", "%"];
    type Params<'a, R: Real> = PwmCoupledParams<R>;
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> PwmCoupledParams<R> {
        PwmCoupledParams {
            drive: CoupledDrive::params(&g.map(|m| &m.drive)),
            supply: [
                g.get(|m| m.right.supply_voltage()),
                g.get(|m| m.left.supply_voltage()),
            ],
            back_emf_per_speed: [
                g.get(|m| m.right.back_emf_per_speed()),
                g.get(|m| m.left.back_emf_per_speed()),
            ],
        }
    }
    /// The coupled derivative at the averaged voltages
    /// [`voltages`](PwmCoupledDrive::voltages).
    #[inline(always)]
    fn eval<R: Real>(
        p: &PwmCoupledParams<R>,
        x: &[R; 5],
        u: &[R; 2],
        heading: &SinCos<R>,
    ) -> [R; 5] {
        coupled_eval(&p.drive, x, pwm_voltages(p, x[3], x[4], *u), heading)
    }
    /// The drive's [`fastest_wheel_rate`](CoupledDrive::fastest_wheel_rate), the rate at
    /// `|d| = 100`. Through `f(d, ω)` each wheel's effective damping is
    /// `c_w − a_w K_s k_g (1 − |d_w|/100)`, at most `c_w` (reached at full duty), and
    /// the rate grows with the damping, so full duty is the worst case for a step size.
    fn fastest_rate(&self) -> Option<f64> {
        self.drive.fastest_rate()
    }
    /// Both duty cycles must lie in `[−100, 100]` % (notes §3, §9 A3).
    #[inline]
    fn check_input(&self, input: &Input<2>) -> Result<()> {
        check::in_range("right_duty", input[0], -100.0, 100.0)?;
        check::in_range("left_duty", input[1], -100.0, 100.0).map(drop)
    }
}
