//! Differential-drive rigid-body dynamics (notes §5, corrected: MODELS.md §4).
//!
//! The coupled motor + chassis model with state `(x, y, ψ, ω_r, ω_l)` in
//! (m, m, rad, rad/s, rad/s) — wheel speeds at the output shaft — and input
//! `(e_r, e_l)`, the motor terminal voltages in V.

use nalgebra::Matrix2;

use crate::error::{Result, check};
use crate::integrate::{Dynamics, Input, State};

/// Rigid-body parameters of the chassis (notes §5, Fig. 8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chassis {
    mass: f64,
    yaw_inertia: f64,
    wheel_radius: f64,
    half_track: f64,
}

impl Chassis {
    /// A chassis of `mass` `M` (kg, > 0), `yaw_inertia` `J` about the axle midpoint
    /// (kg·m², > 0), `wheel_radius` `r` (m, > 0) and `half_track` `b`, the distance
    /// from the centre to each wheel (m, > 0).
    ///
    /// # Errors
    /// [`Error::NotFinite`](crate::Error::NotFinite) or
    /// [`Error::NotPositive`](crate::Error::NotPositive) naming the parameter.
    pub fn new(mass: f64, yaw_inertia: f64, wheel_radius: f64, half_track: f64) -> Result<Self> {
        Ok(Self {
            mass: check::positive("mass", mass)?,
            yaw_inertia: check::positive("yaw_inertia", yaw_inertia)?,
            wheel_radius: check::positive("wheel_radius", wheel_radius)?,
            half_track: check::positive("half_track", half_track)?,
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
    /// Wheel radius `r`, m.
    pub fn wheel_radius(&self) -> f64 {
        self.wheel_radius
    }
    /// Half the track `b` (centre to each wheel), m.
    pub fn half_track(&self) -> f64 {
        self.half_track
    }
}

/// One wheel's drive as seen at the output shaft (MODELS.md §4): effective inertia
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
}

/// The coupled motor + chassis model (MODELS.md §4):
///
/// ```text
/// [[J_e,r + A, B], [B, J_e,l + A]] (ω̇_r, ω̇_l)ᵀ = (a_r e_r − c_r ω_r, a_l e_l − c_l ω_l)ᵀ
/// A = r² (M/4 + J/(4b²)),   B = r² (M/4 − J/(4b²))
/// ```
///
/// with the unicycle kinematics driven by `v = r(ω_r + ω_l)/2`, `ω = r(ω_r − ω_l)/(2b)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoupledDrive {
    chassis: Chassis,
    right: WheelDrive,
    left: WheelDrive,
    /// Inverse of the 2×2 wheel mass matrix, kept so a derivative costs no solve.
    mass_matrix_inverse: Matrix2<f64>,
}

impl CoupledDrive {
    /// Couple a chassis with its right and left wheel drives.
    ///
    /// The mass matrix is always invertible: its determinant is at least
    /// `(A − |B|)² > 0` with `A − |B| = r² min(M, J/b²)/2`.
    pub fn new(chassis: Chassis, right: WheelDrive, left: WheelDrive) -> Self {
        let m = Self::mass_matrix_of(&chassis, &right, &left);
        let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        let mass_matrix_inverse = Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) / det;
        Self {
            chassis,
            right,
            left,
            mass_matrix_inverse,
        }
    }

    fn mass_matrix_of(chassis: &Chassis, right: &WheelDrive, left: &WheelDrive) -> Matrix2<f64> {
        let r2 = chassis.wheel_radius * chassis.wheel_radius;
        let jb = chassis.yaw_inertia / (4.0 * chassis.half_track * chassis.half_track);
        let a = r2 * (0.25 * chassis.mass + jb);
        let b = r2 * (0.25 * chassis.mass - jb);
        Matrix2::new(
            right.effective_inertia + a,
            b,
            b,
            left.effective_inertia + a,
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
    /// The wheel mass matrix `[[J_e,r + A, B], [B, J_e,l + A]]`, kg·m².
    pub fn mass_matrix(&self) -> Matrix2<f64> {
        Self::mass_matrix_of(&self.chassis, &self.right, &self.left)
    }
    /// Its inverse, 1/(kg·m²).
    pub fn mass_matrix_inverse(&self) -> Matrix2<f64> {
        self.mass_matrix_inverse
    }
}

impl Dynamics<5, 2> for CoupledDrive {
    #[inline]
    fn derivative(&self, state: &State<5>, input: &Input<2>) -> State<5> {
        let r = self.chassis.wheel_radius;
        let (wr, wl) = (state[3], state[4]);
        let v = 0.5 * r * (wr + wl);
        let w = 0.5 * r * (wr - wl) / self.chassis.half_track;
        let (s, c) = state[2].sin_cos();
        let tr = self.right.voltage_gain * input[0] - self.right.damping * wr;
        let tl = self.left.voltage_gain * input[1] - self.left.damping * wl;
        let m = &self.mass_matrix_inverse;
        State::<5>::new(
            v * c,
            v * s,
            w,
            m[(0, 0)] * tr + m[(0, 1)] * tl,
            m[(1, 0)] * tr + m[(1, 1)] * tl,
        )
    }
}
