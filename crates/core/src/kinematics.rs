//! Differential-drive kinematics (notes §6, eq. (10)–(12); §9 A1, eq. (13)–(14);
//! the [models](crate::models) page).
//!
//! The unicycle `ẋ = v cos ψ, ẏ = v sin ψ, ψ̇ = ω` with state `(x, y, ψ)` in
//! (m, m, rad) and input `(v, ω)` in (m/s, rad/s); the wheel geometry that maps the
//! wheel speeds `(ω_r, ω_l)` (rad/s) to `(v, ω)` and back; the Jacobian linearisation
//! of notes §6 and a controllability test for it.

use nalgebra::{DMatrix, Matrix3, Matrix3x2, SMatrix};

use crate::error::{Result, check};
use crate::integrate::{Dynamics, ExactStep, Input, State};
use crate::lanes::{Gather, Real, SinCos};

/// Unicycle kinematics (notes eq. (10)–(12)): state `(x, y, ψ)` (m, m, rad), input
/// `(v, ω)` (m/s, rad/s). It has no parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Unicycle;

impl Unicycle {
    /// The Jacobians `(A, B) = (∂f/∂x, ∂f/∂u)` of the unicycle at `(state, input)`
    /// (notes §6, the linearisation below eq. (12)):
    ///
    /// ```text
    /// A = [[0, 0, −v0 sin ψ0], [0, 0, v0 cos ψ0], [0, 0, 0]]   (1/s, m/(s·rad))
    /// B = [[cos ψ0, 0], [sin ψ0, 0], [0, 1]]                    (dimensionless)
    /// ```
    ///
    /// so that `δẋ ≈ A δx + B δu` near `(state, input)`.
    ///
    /// ```
    /// use diffdrive_core::kinematics::{Unicycle, is_controllable};
    /// use diffdrive_core::{Input, State};
    /// let (a, b) = Unicycle::linearize(&State::<3>::new(0.0, 0.0, 0.3), &Input::<2>::new(0.0, 0.1));
    /// // Standing still, the linearisation loses the sideways direction (notes §6).
    /// assert!(!is_controllable(&a, &b, 1e-9).unwrap());
    /// ```
    pub fn linearize(state: &State<3>, input: &Input<2>) -> (Matrix3<f64>, Matrix3x2<f64>) {
        let (s, c) = state[2].sin_cos();
        let v = input[0];
        #[rustfmt::skip]
        let a = Matrix3::new(
            0.0, 0.0, -v * s,
            0.0, 0.0, v * c,
            0.0, 0.0, 0.0,
        );
        #[rustfmt::skip]
        let b = Matrix3x2::new(
            c, 0.0,
            s, 0.0,
            0.0, 1.0,
        );
        (a, b)
    }
}

impl Dynamics<3, 2> for Unicycle {
    const STATE_NAMES: &'static [&'static str] = &["x", "y", "psi"];
    const STATE_UNITS: &'static [&'static str] = &["m", "m", "rad"];
    const INPUT_NAMES: &'static [&'static str] = &["v", "omega"];
    const INPUT_UNITS: &'static [&'static str] = &["m/s", "rad/s"];
    type Params<'a, R: Real> = ();
    const HEADING: Option<usize> = Some(2);

    #[inline(always)]
    fn params<'a, R: Real>(_: &Gather<'a, Self>) {}

    /// `(v cos ψ, v sin ψ, ω)` (notes eq. (10)–(12)).
    #[inline(always)]
    fn eval<R: Real>(_: &(), _: &[R; 3], u: &[R; 2], heading: &SinCos<R>) -> [R; 3] {
        [u[0] * heading.cos, u[0] * heading.sin, u[1]]
    }
}

impl ExactStep<3, 2> for Unicycle {
    type Coefficients<R: Real> = ();

    #[inline(always)]
    fn exact_coefficients<R: Real>(_: &(), _: f64) {}

    /// The exact constant-input motion: a circular arc of radius `v/ω`, or a straight
    /// line when `ω = 0` (notes §6; the [models](crate::models) page). In chord form,
    /// displacement `= v dt · sinc(ω dt/2) · (cos, sin)(ψ + ω dt/2)`; for small
    /// `|ω dt|` a series keeps full precision where `sin(ω dt/2)/(ω dt/2)` would
    /// cancel.
    #[inline(always)]
    fn exact<R: Real>(
        _: &(),
        _: &(),
        x: &[R; 3],
        u: &[R; 2],
        heading: &SinCos<R>,
        dt: f64,
    ) -> [R; 3] {
        let (v, w) = (u[0], u[1]);
        let psi = x[2];
        let h = w * dt;
        let half = h * 0.5;
        let h2 = half * half;
        let series = R::splat(1.0) - h2 / 6.0 * (R::splat(1.0) - h2 / 20.0);
        let sinc = R::select(half.abs().lt(R::splat(1e-4)), series, half.sin() / half);
        let chord = v * dt * sinc;
        let mid = R::turn_to(psi + half, psi, *heading);
        [x[0] + chord * mid.cos, x[1] + chord * mid.sin, psi + h]
    }
}

/// Wheel radius and half track of a differential-drive robot (notes §9 A1,
/// eq. (13)–(14)): the map between wheel speeds `(ω_r, ω_l)` at the wheel (rad/s)
/// and body velocity `(v, ω)` (m/s, rad/s), assuming the wheels roll without slip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelGeometry {
    wheel_radius: f64,
    half_track: f64,
}

impl WheelGeometry {
    /// Geometry with `wheel_radius` `r` (m, > 0) and `half_track` `b`, the distance
    /// from the axle midpoint to each wheel (m, > 0; the notes call it "the radius of
    /// the wheel axle").
    ///
    /// # Errors
    /// [`Error::NotFinite`](crate::Error::NotFinite) or
    /// [`Error::NotPositive`](crate::Error::NotPositive) naming the parameter.
    pub fn new(wheel_radius: f64, half_track: f64) -> Result<Self> {
        Ok(Self {
            wheel_radius: check::positive("wheel_radius", wheel_radius)?,
            half_track: check::positive("half_track", half_track)?,
        })
    }
    /// Geometry from values another constructor has already checked positive.
    pub(crate) fn from_validated(wheel_radius: f64, half_track: f64) -> Self {
        Self {
            wheel_radius,
            half_track,
        }
    }
    /// Wheel radius `r`, m.
    pub fn wheel_radius(&self) -> f64 {
        self.wheel_radius
    }
    /// Half the track `b` (axle midpoint to each wheel), m.
    pub fn half_track(&self) -> f64 {
        self.half_track
    }
    /// Body velocity `(v, ω)` (m/s, rad/s) from the right and left wheel speeds
    /// (rad/s): `v = r(ω_r + ω_l)/2` (eq. (13)), `ω = r(ω_r − ω_l)/(2b)` (eq. (14)).
    ///
    /// ```
    /// use diffdrive_core::kinematics::WheelGeometry;
    /// let g = WheelGeometry::new(0.03, 0.06).unwrap();
    /// let (v, w) = g.body_velocity(10.0, 10.0);
    /// assert!((v - 0.3).abs() < 1e-15 && w == 0.0);
    /// ```
    #[inline]
    pub fn body_velocity(&self, right_speed: f64, left_speed: f64) -> (f64, f64) {
        let r = self.wheel_radius;
        (
            0.5 * r * (right_speed + left_speed),
            0.5 * r * (right_speed - left_speed) / self.half_track,
        )
    }
    /// Wheel speeds `(ω_r, ω_l)` (rad/s) for a body velocity `(v, ω)` (m/s, rad/s),
    /// the inverse of [`body_velocity`](Self::body_velocity):
    /// `ω_r = (v + b ω)/r`, `ω_l = (v − b ω)/r` (the arguments of eq. (18), (17)).
    #[inline]
    pub fn wheel_speeds(&self, linear_speed: f64, angular_speed: f64) -> (f64, f64) {
        let bw = self.half_track * angular_speed;
        (
            (linear_speed + bw) / self.wheel_radius,
            (linear_speed - bw) / self.wheel_radius,
        )
    }
}

/// The controllability matrix `[B, AB, A²B, …, A^{N−1}B]` (N × N·M) of the linear
/// system `δẋ = A δx + B δu` (notes §6; units are those of `A` and `B`).
pub fn controllability_matrix<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
) -> DMatrix<f64> {
    let mut out = DMatrix::<f64>::zeros(N, N * M);
    let mut block = *b;
    for k in 0..N {
        out.view_mut((0, k * M), (N, M)).copy_from(&block);
        block = a * block;
    }
    out
}

/// Whether `δẋ = A δx + B δu` is controllable: the controllability matrix
/// ([`controllability_matrix`]) has full rank `N` (notes §6: the unicycle's
/// linearisation is controllable iff `v0 ≠ 0`, notes §6).
///
/// The rank is the number of singular values `σ_i > tolerance · max(σ_max, 1)`:
/// `tolerance` is relative to the largest singular value, floored at an absolute
/// `tolerance` so that a matrix of tiny entries is not declared full-rank by noise.
/// `1e-9` suits matrices built from O(1) physical quantities.
///
/// # Errors
/// [`Error::NotFinite`](crate::Error::NotFinite) or
/// [`Error::Negative`](crate::Error::Negative) for a bad `tolerance`;
/// [`Error::NotFinite`](crate::Error::NotFinite) (named `"controllability_matrix"`) if
/// `A` or `B` holds NaN or infinity.
pub fn is_controllable<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    tolerance: f64,
) -> Result<bool> {
    let tolerance = check::non_negative("tolerance", tolerance)?;
    let c = controllability_matrix(a, b);
    if let Some(bad) = c.iter().find(|x| !x.is_finite()) {
        return Err(crate::Error::NotFinite {
            name: "controllability_matrix",
            value: *bad,
        });
    }
    let sv = c.singular_values();
    let largest = sv.iter().copied().fold(0.0, f64::max);
    let threshold = tolerance * largest.max(1.0);
    Ok(sv.iter().filter(|&&s| s > threshold).count() == N)
}

/// The rank of the controllability matrix `[B, AB, …, A^(n−1) B]` of any `A` `(n, n)`
/// and `B` `(n, m)` (sizes known at run time, e.g. from a user's model): the number
/// of singular values `σ_i > tolerance · max(σ_max, 1)`, as [`is_controllable`]
/// counts them. The pair is controllable when the rank is `n`.
///
/// # Errors
/// [`Error::Shape`](crate::Error::Shape) naming `a` or `b` for sizes that do not
/// fit (`a` not square, `b` without `n` rows, `n = 0`);
/// [`Error::NotFinite`](crate::Error::NotFinite) or
/// [`Error::Negative`](crate::Error::Negative) for a bad `tolerance`, or
/// `controllability_matrix` not finite.
pub fn controllability_rank(a: &DMatrix<f64>, b: &DMatrix<f64>, tolerance: f64) -> Result<usize> {
    let tolerance = check::non_negative("tolerance", tolerance)?;
    let n = a.nrows();
    if n == 0 || a.ncols() != n {
        return Err(crate::Error::Shape {
            name: "a",
            expected: "(n, n) with n >= 1".into(),
            got: format!("({}, {})", a.nrows(), a.ncols()),
        });
    }
    if b.nrows() != n {
        return Err(crate::Error::Shape {
            name: "b",
            expected: format!("({n}, m)"),
            got: format!("({}, {})", b.nrows(), b.ncols()),
        });
    }
    let m = b.ncols();
    let mut c = DMatrix::<f64>::zeros(n, n * m);
    let mut block = b.clone();
    for k in 0..n {
        c.view_mut((0, k * m), (n, m)).copy_from(&block);
        block = a * block;
    }
    if let Some(bad) = c.iter().find(|x| !x.is_finite()) {
        return Err(crate::Error::NotFinite {
            name: "controllability_matrix",
            value: *bad,
        });
    }
    if m == 0 {
        return Ok(0);
    }
    let sv = c.singular_values();
    let largest = sv.iter().copied().fold(0.0, f64::max);
    let threshold = tolerance * largest.max(1.0);
    Ok(sv.iter().filter(|&&s| s > threshold).count())
}
