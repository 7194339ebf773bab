//! Unequal right and left wheel radii in the coupled dynamics (notes §5 with one
//! radius per wheel): the library's wheel-space model against an independent
//! body-frame Newton–Euler reference written here, the energy balance, the
//! single-radius model reproduced bit for bit, and the models built on the drive.

use diffdrive::calibration::WheelCalibration;
use diffdrive::cascade::WheelSpeedCascade;
use diffdrive::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive::hand_point::{CircleReference, HandPoint, HandTracker};
use diffdrive::rollout::{Batch, Controls, InitialStates, Output, rollout};
use diffdrive::{Controller, Dynamics, Error, FixedStep, Input, Rk4, State};
use nalgebra::{Matrix2, Vector2};

const MASS: f64 = 1.5;
const YAW: f64 = 0.004;
const B: f64 = 0.06;
const R_R: f64 = 0.0312;
const R_L: f64 = 0.0287;

fn right_wheel() -> WheelDrive {
    WheelDrive::new(2e-5, 0.3, 0.02).unwrap()
}
fn left_wheel() -> WheelDrive {
    WheelDrive::new(3.5e-5, 0.25, 0.03).unwrap()
}
fn chassis() -> Chassis {
    Chassis::with_wheel_radii(MASS, YAW, R_R, R_L, B).unwrap()
}
fn drive() -> CoupledDrive {
    CoupledDrive::try_new(chassis(), right_wheel(), left_wheel()).unwrap()
}

/// The reference: body-frame Newton–Euler with state `(x, y, ψ, v, ω)`, derived
/// here without the wheel-space mass matrix. Wheel `w` has speed
/// `ω_w = (v ± bω)/r_w`, torque `τ_w = a_w e_w − c_w ω_w`, and
/// `J_e,w ω̇_w = τ_w − r_w f_w` with `f_w` the ground force on the robot; the chassis
/// has `M v̇ = f_r + f_l − μ M g sgn(v)`, `J ω̇ = b (f_r − f_l)`. Eliminating `f_w`
/// with `ω̇_w = (v̇ ± bω̇)/r_w` and `ρ_w = J_e,w/r_w²` (the wheel inertias reflected
/// to the rim):
///
/// ```text
/// (M + ρ_r + ρ_l) v̇ + b (ρ_r − ρ_l) ω̇     = τ_r/r_r + τ_l/r_l − μ M g sgn(v)
/// b (ρ_r − ρ_l) v̇ + (J + b² (ρ_r + ρ_l)) ω̇ = b (τ_r/r_r − τ_l/r_l)
/// ```
struct NewtonEuler {
    mass: f64,
    yaw: f64,
    radii: [f64; 2],
    half_track: f64,
    drives: [WheelDrive; 2],
    /// `μ M g` (N).
    rolling_force: f64,
}

impl NewtonEuler {
    fn wheel_speeds(&self, v: f64, w: f64) -> [f64; 2] {
        let bw = self.half_track * w;
        [(v + bw) / self.radii[0], (v - bw) / self.radii[1]]
    }
    fn derivative(&self, s: &[f64; 5], e: [f64; 2]) -> [f64; 5] {
        let [_, _, psi, v, w] = *s;
        let speeds = self.wheel_speeds(v, w);
        let tau = [0, 1].map(|i| self.drives[i].torque(e[i], speeds[i]));
        let rho = [0, 1].map(|i| self.drives[i].effective_inertia() / self.radii[i].powi(2));
        let b = self.half_track;
        let (a11, a12) = (self.mass + rho[0] + rho[1], b * (rho[0] - rho[1]));
        let a22 = self.yaw + b * b * (rho[0] + rho[1]);
        let f = tau[0] / self.radii[0] + tau[1] / self.radii[1] - self.rolling_force * v.signum();
        let t = b * (tau[0] / self.radii[0] - tau[1] / self.radii[1]);
        let det = a11 * a22 - a12 * a12;
        let vd = (a22 * f - a12 * t) / det;
        let wd = (a11 * t - a12 * f) / det;
        [v * psi.cos(), v * psi.sin(), w, vd, wd]
    }
    fn rk4(&self, s: &[f64; 5], e: [f64; 2], dt: f64) -> [f64; 5] {
        let add = |a: &[f64; 5], k: &[f64; 5], h: f64| std::array::from_fn(|i| a[i] + h * k[i]);
        let k1 = self.derivative(s, e);
        let k2 = self.derivative(&add(s, &k1, dt / 2.0), e);
        let k3 = self.derivative(&add(s, &k2, dt / 2.0), e);
        let k4 = self.derivative(&add(s, &k3, dt), e);
        std::array::from_fn(|i| s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }
}

fn reference(mu: f64) -> NewtonEuler {
    NewtonEuler {
        mass: MASS,
        yaw: YAW,
        radii: [R_R, R_L],
        half_track: B,
        drives: [right_wheel(), left_wheel()],
        rolling_force: mu * MASS * 9.81,
    }
}

#[test]
fn mass_matrix_is_the_lagrangian_one() {
    let m = drive().mass_matrix();
    let (je_r, je_l) = (2e-5, 3.5e-5);
    let expected = [
        je_r + MASS * R_R * R_R / 4.0 + YAW * R_R * R_R / (4.0 * B * B),
        R_R * R_L * (MASS / 4.0 - YAW / (4.0 * B * B)),
        je_l + MASS * R_L * R_L / 4.0 + YAW * R_L * R_L / (4.0 * B * B),
    ];
    for (got, want) in [m[(0, 0)], m[(0, 1)], m[(1, 1)]].iter().zip(expected) {
        assert!((got - want).abs() <= 1e-15 * want.abs(), "{got} vs {want}");
    }
    assert_eq!(m[(0, 1)], m[(1, 0)]);
    let product = m * drive().mass_matrix_inverse();
    assert!(
        (product - Matrix2::identity()).abs().max() < 1e-13,
        "{product}"
    );
}

/// Library RK4 (wheel space) against the reference RK4 (body frame), both at a
/// fine step, for unequal radii and different motors, with and without rolling
/// resistance (forward motion throughout, so `sgn(v)` stays 1).
#[test]
fn trajectories_match_the_body_frame_newton_euler_reference() {
    for mu in [0.0, 0.05] {
        let model = drive().with_rolling_resistance(mu, 9.81).unwrap();
        let reference = reference(mu);
        let (wr, wl) = (20.0, 14.0);
        let mut x = State::<5>::new(0.2, -0.1, 0.3, wr, wl);
        let (v0, w0) = model.body_velocity(&x);
        assert!((v0 - (R_R * wr + R_L * wl) / 2.0).abs() < 1e-15);
        assert!((w0 - (R_R * wr - R_L * wl) / (2.0 * B)).abs() < 1e-13);
        let mut s = [0.2, -0.1, 0.3, v0, w0];
        let dt = 2e-5;
        let mut worst = 0.0f64;
        for k in 0..50_000 {
            let t = k as f64 * dt;
            // Voltages that change over the run (held over each step).
            let e = [4.0 + 2.0 * (3.0 * t).sin(), 3.0 - 1.5 * (5.0 * t).cos()];
            x = Rk4.step(&model, &x, &Input::<2>::new(e[0], e[1]), dt);
            s = reference.rk4(&s, e, dt);
            let (v, w) = model.body_velocity(&x);
            let speeds = reference.wheel_speeds(s[3], s[4]);
            for (got, want) in [
                (x[0], s[0]),
                (x[1], s[1]),
                (x[2], s[2]),
                (v, s[3]),
                (w, s[4]),
                (x[3], speeds[0]),
                (x[4], speeds[1]),
            ] {
                worst = worst.max((got - want).abs() / (1.0 + want.abs()));
            }
        }
        assert!(s[3] > 0.0, "the run stays forward");
        println!("μ = {mu}: worst relative difference {worst:.2e} over 1 s");
        assert!(worst < 1e-9, "μ = {mu}: {worst:e}");
    }
}

/// Kinetic energy of chassis and wheels, in the body frame (not the library's
/// `½ ωᵀ 𝐌 ω`).
fn kinetic_energy(x: &[f64]) -> f64 {
    let (wr, wl) = (x[3], x[4]);
    let v = (R_R * wr + R_L * wl) / 2.0;
    let w = (R_R * wr - R_L * wl) / (2.0 * B);
    0.5 * MASS * v * v + 0.5 * YAW * w * w + 0.5 * 2e-5 * wr * wr + 0.5 * 3.5e-5 * wl * wl
}

/// The drives' power less the damping's and the rolling resistance's:
/// `Σ_w (a_w e_w − c_w ω_w) ω_w − μ M g |v|`, W.
fn net_power(x: &[f64], e: [f64; 2], mu: f64) -> f64 {
    let v = (R_R * x[3] + R_L * x[4]) / 2.0;
    right_wheel().torque(e[0], x[3]) * x[3] + left_wheel().torque(e[1], x[4]) * x[4]
        - mu * MASS * 9.81 * v.abs()
}

#[test]
fn kinetic_energy_rate_is_input_power_less_the_losses() {
    for mu in [0.0, 0.08] {
        let model = drive().with_rolling_resistance(mu, 9.81).unwrap();
        // Instantaneous: d(KE)/dt from the library's derivative, through the chain
        // rule on the body-frame energy above.
        for k in 0..40 {
            let f = k as f64;
            let x = State::<5>::new(
                0.0,
                0.0,
                0.1 * f,
                30.0 * (0.7 * f).sin(),
                25.0 * (1.3 * f).cos(),
            );
            let e = [6.0 * (0.4 * f).cos(), -5.0 * (0.9 * f).sin()];
            let d = model.derivative(&x, &Input::<2>::new(e[0], e[1]));
            let h = |s: f64| {
                let y = [0.0, 0.0, 0.0, x[3] + s * d[3], x[4] + s * d[4]];
                kinetic_energy(&y)
            };
            // KE is quadratic in the wheel speeds: the central difference is exact up
            // to rounding.
            let rate = (h(1e-3) - h(-1e-3)) / 2e-3;
            let power = net_power(x.as_slice(), e, mu);
            let scale = right_wheel().torque(e[0], x[3]).abs() * x[3].abs()
                + left_wheel().torque(e[1], x[4]).abs() * x[4].abs()
                + mu * MASS * 9.81 * 2.0;
            assert!((rate - power).abs() <= 1e-9 * scale, "{rate} vs {power}");
        }
        // Integrated over a run that reverses (so |v| passes through zero): the work
        // done, integrated with the state as a sixth RK4 component, equals the change
        // of kinetic energy.
        let dt = 1e-4;
        let aug = |y: &[f64; 6], e: [f64; 2]| -> [f64; 6] {
            let d = model.derivative(
                &State::<5>::from_column_slice(&y[..5]),
                &Input::<2>::new(e[0], e[1]),
            );
            [d[0], d[1], d[2], d[3], d[4], net_power(&y[..5], e, mu)]
        };
        let add = |a: &[f64; 6], k: &[f64; 6], h: f64| std::array::from_fn(|i| a[i] + h * k[i]);
        let mut y = [0.0, 0.0, 0.0, 10.0, 12.0, 0.0];
        let ke0 = kinetic_energy(&y);
        for k in 0..20_000 {
            let e = if k < 10_000 { [3.0, 2.0] } else { [-4.0, -3.0] };
            let k1 = aug(&y, e);
            let k2 = aug(&add(&y, &k1, dt / 2.0), e);
            let k3 = aug(&add(&y, &k2, dt / 2.0), e);
            let k4 = aug(&add(&y, &k3, dt), e);
            y = std::array::from_fn(|i| {
                y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        let change = kinetic_energy(&y) - ke0;
        println!("μ = {mu}: ΔKE = {change:.9e} J, work = {:.9e} J", y[5]);
        // The rolling resistance's kink at v = 0 costs RK4 its order for one step.
        let tol = if mu == 0.0 { 1e-10 } else { 1e-7 };
        assert!(
            (change - y[5]).abs() <= tol * (ke0 + y[5].abs()),
            "{change} vs {}",
            y[5]
        );
    }
}

/// The pre-radii model, written out with its arithmetic (one radius `r`):
/// `A = r²(M/4 + J/(4b²))`, `B = r²(M/4 − J/(4b²))`, the factored determinant,
/// `v = (r/2)(ω_r + ω_l)`, `ω = (r/(2b))(ω_r − ω_l)`, loss `r μ M g/2 · sgn(ω_r + ω_l)`.
struct SingleRadius {
    m: [f64; 4],
    inverse: [f64; 4],
    half_radius: f64,
    yaw_gain: f64,
    loss: f64,
    drives: [WheelDrive; 2],
}

impl SingleRadius {
    fn new(c: &Chassis, right: WheelDrive, left: WheelDrive, mu: f64, g: f64) -> Self {
        let r2 = c.wheel_radius() * c.wheel_radius();
        let jb = c.yaw_inertia() / (4.0 * c.half_track() * c.half_track());
        let a = r2 * (0.25 * c.mass() + jb);
        let b = r2 * (0.25 * c.mass() - jb);
        let m = [
            right.effective_inertia() + a,
            b,
            b,
            left.effective_inertia() + a,
        ];
        let a_minus_b = 0.5 * r2 * c.yaw_inertia() / (c.half_track() * c.half_track());
        let a_plus_b = 0.5 * r2 * c.mass();
        let det = right.effective_inertia() * left.effective_inertia()
            + a * (right.effective_inertia() + left.effective_inertia())
            + a_minus_b * a_plus_b;
        let inverse = [m[3] / det, -m[1] / det, -m[2] / det, m[0] / det];
        Self {
            m,
            inverse,
            half_radius: 0.5 * c.wheel_radius(),
            yaw_gain: 0.5 * c.wheel_radius() / c.half_track(),
            loss: 0.5 * c.wheel_radius() * mu * c.mass() * g,
            drives: [right, left],
        }
    }
    fn derivative(&self, x: &State<5>, e: &Input<2>, rolling: bool) -> [f64; 5] {
        let (wr, wl) = (x[3], x[4]);
        let (v, w) = (self.half_radius * (wr + wl), self.yaw_gain * (wr - wl));
        let mut tr = self.drives[0].voltage_gain() * e[0] - self.drives[0].damping() * wr;
        let mut tl = self.drives[1].voltage_gain() * e[1] - self.drives[1].damping() * wl;
        if rolling {
            let sign = if wr + wl > 0.0 {
                1.0
            } else if wr + wl < 0.0 {
                -1.0
            } else {
                0.0
            };
            let loss = self.loss * sign;
            tr -= loss;
            tl -= loss;
        }
        let m = &self.inverse;
        [
            v * x[2].cos(),
            v * x[2].sin(),
            w,
            m[0] * tr + m[1] * tl,
            m[2] * tr + m[3] * tl,
        ]
    }
}

#[test]
fn equal_radii_reproduce_the_single_radius_model_bit_for_bit() {
    let (r, mu, g) = (0.03, 0.3, 9.8);
    let equal = Chassis::with_wheel_radii(MASS, YAW, r, r, B).unwrap();
    assert_eq!(equal, Chassis::new(MASS, YAW, r, B).unwrap());
    let calibrated = WheelCalibration::new(r, r, B).unwrap();
    assert_eq!(
        Chassis::from_calibration(MASS, YAW, &calibrated).unwrap(),
        equal
    );
    assert!(equal.has_equal_radii());
    assert_eq!(equal.wheel_radius().to_bits(), r.to_bits());
    for chassis in [
        equal,
        // Extreme, for the factored determinant (M ≫ J/b²).
        Chassis::new(1e6, 1e-6, 1.0, 1e6).unwrap(),
        Chassis::new(MASS, MASS * B * B, r, B).unwrap(),
    ] {
        for rolling in [false, true] {
            let base = CoupledDrive::try_new(chassis, right_wheel(), left_wheel()).unwrap();
            let model = if rolling {
                base.with_rolling_resistance(mu, g).unwrap()
            } else {
                base
            };
            let old = SingleRadius::new(
                &chassis,
                right_wheel(),
                left_wheel(),
                if rolling { mu } else { 0.0 },
                g,
            );
            let bits =
                |m: Matrix2<f64>| [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]].map(f64::to_bits);
            assert_eq!(bits(model.mass_matrix()), old.m.map(f64::to_bits));
            assert_eq!(
                bits(model.mass_matrix_inverse()),
                old.inverse.map(f64::to_bits)
            );
            for k in 0..50 {
                let f = k as f64;
                let x = State::<5>::new(
                    0.1 * f,
                    -0.3,
                    0.37 * f,
                    40.0 * (0.7 * f).sin(),
                    if k % 7 == 0 {
                        -40.0 * (0.7 * f).sin()
                    } else {
                        25.0 * (1.3 * f).cos()
                    },
                );
                let u = Input::<2>::new(6.0 * (0.4 * f).cos(), -5.0 * (0.9 * f).sin());
                let got = model.derivative(&x, &u);
                let want = old.derivative(&x, &u, rolling);
                for i in 0..5 {
                    // The pose rows go through the heading's sin/cos, which the
                    // integrators carry; the derivative's own arithmetic is the test.
                    assert_eq!(got[i].to_bits(), want[i].to_bits(), "row {i} at {x:?}");
                }
                let (v, w) = model.body_velocity(&x);
                assert_eq!(v.to_bits(), (old.half_radius * (x[3] + x[4])).to_bits());
                assert_eq!(w.to_bits(), (old.yaw_gain * (x[3] - x[4])).to_bits());
            }
        }
    }
}

/// In a batched rollout (SIMD lanes), robots with equal and unequal radii side by
/// side give exactly what each gives alone, step by step.
#[test]
fn batched_lanes_with_mixed_radii_match_single_steps() {
    let robots = 19;
    let models: Vec<CoupledDrive> = (0..robots)
        .map(|n| {
            let r_l = if n % 3 == 0 {
                0.03
            } else {
                0.03 * (1.0 + 0.01 * n as f64)
            };
            let c = Chassis::with_wheel_radii(MASS, YAW, 0.03, r_l, B).unwrap();
            CoupledDrive::try_new(c, right_wheel(), left_wheel())
                .unwrap()
                .with_rolling_resistance(if n % 2 == 0 { 0.0 } else { 0.1 }, 9.81)
                .unwrap()
        })
        .collect();
    let (steps, dt) = (300, 1e-3);
    let batch = Batch::new(robots, steps, dt, Output::Final).unwrap();
    let mut out = batch.zeroed_output(5).unwrap();
    let x0 = [0.0, 0.0, 0.2, 5.0, -3.0];
    let u = [4.0, 2.5];
    rollout(
        Rk4,
        &models,
        InitialStates::new(&x0, 1),
        Controls::new(&u, 1, 1),
        &batch,
        &mut out,
    )
    .unwrap();
    for (n, model) in models.iter().enumerate() {
        let mut x = State::<5>::from_column_slice(&x0);
        for _ in 0..steps {
            x = Rk4.step(model, &x, &Input::<2>::new(u[0], u[1]), dt);
        }
        let got = &out[n * 5..][..5];
        for i in 0..5 {
            // The rollout carries the heading by small rotations; the single step
            // takes sin/cos afresh: equal to rounding, compared with a tolerance.
            assert!(
                (got[i] - x[i]).abs() <= 1e-12 * (1.0 + x[i].abs()),
                "robot {n} component {i}: {} vs {}",
                got[i],
                x[i]
            );
        }
    }
}

#[test]
fn chassis_kinematics_and_rim_forces_use_each_radius() {
    let c = chassis();
    assert!(!c.has_equal_radii());
    assert_eq!((c.right_radius(), c.left_radius()), (R_R, R_L));
    assert!((c.wheel_radius() - 0.5 * (R_R + R_L)).abs() < 1e-17);
    assert_eq!(c.calibration(), WheelCalibration::new(R_R, R_L, B).unwrap());
    let (fr, fl) = c.rim_forces(0.3, -0.2);
    assert!((fr - 0.3 / R_R).abs() < 1e-12 && (fl + 0.2 / R_L).abs() < 1e-12);
    let model = drive();
    assert_eq!(model.calibration(), c.calibration());
    // Ground forces through Newton's law give the body accelerations (each wheel's
    // rim force at its own radius).
    let x = State::<5>::new(0.0, 0.0, 0.4, 12.0, -7.0);
    let u = Input::<2>::new(5.0, 3.0);
    let (gr, gl) = model.ground_forces(&x, &u);
    let (vd, wd) = c.accelerations(gr, gl);
    let (vd2, wd2) = model.body_accelerations(&x, &u);
    assert!(
        (vd - vd2).abs() < 1e-9 * vd2.abs().max(1.0),
        "{vd} vs {vd2}"
    );
    assert!(
        (wd - wd2).abs() < 1e-9 * wd2.abs().max(1.0),
        "{wd} vs {wd2}"
    );
    // Inverse dynamics round-trips with both radii, with rolling resistance too.
    let lossy = model.with_rolling_resistance(0.2, 9.81).unwrap();
    for m in [model, lossy] {
        let (er, el) = m.voltages_for(&x, 0.7, -2.0);
        let (a, w) = m.body_accelerations(&x, &Input::<2>::new(er, el));
        assert!((a - 0.7).abs() < 1e-9 && (w + 2.0).abs() < 1e-9, "{a}, {w}");
    }
    // Rolling resistance: each wheel coordinate loses r_w μ M g sgn(v)/2.
    let (tr, tl) = lossy.rolling_resistance_torques(&x);
    let force = 0.2 * MASS * 9.81;
    let v = (R_R * 12.0 - R_L * 7.0) / 2.0;
    assert!(v > 0.0);
    assert!((tr - R_R * force / 2.0).abs() < 1e-15 && (tl - R_L * force / 2.0).abs() < 1e-15);
    assert_eq!(lossy.rolling_resistance_force(&x), -force);
    // The sign is the speed's, not the wheel speeds' sum: here ω_r + ω_l > 0 but v < 0.
    let reversing = State::<5>::new(0.0, 0.0, 0.0, -10.0, 10.5);
    assert!(reversing[3] + reversing[4] > 0.0);
    assert!(lossy.body_velocity(&reversing).0 < 0.0);
    assert_eq!(lossy.rolling_resistance_force(&reversing), force);
}

#[test]
fn pwm_and_battery_drives_and_the_cascade_pick_up_both_radii() {
    let motor =
        diffdrive::motor::DcMotor::new(diffdrive::motor::DcMotorParams::illustrative_soccer())
            .unwrap();
    let pwm = PwmCoupledDrive::from_motors(chassis(), &motor, &motor, 2e-6, 7.2).unwrap();
    assert_eq!(pwm.drive().calibration(), chassis().calibration());
    let x = State::<5>::new(0.0, 0.0, 0.0, 30.0, 20.0);
    let d = pwm.derivative(&x, &Input::<2>::new(60.0, 40.0));
    assert!((d[0] - (R_R * 30.0 + R_L * 20.0) / 2.0).abs() < 1e-14);
    assert!((d[2] - (R_R * 30.0 - R_L * 20.0) / (2.0 * B)).abs() < 1e-12);

    let battery = diffdrive::battery_load::LoadedBattery::illustrative_two_cell();
    let on_battery = diffdrive::battery_load::BatteryPwmDrive::from_motors(
        chassis(),
        &motor,
        &motor,
        2e-6,
        battery,
    )
    .unwrap();
    assert_eq!(on_battery.drive(), pwm.drive());
    let d6 = on_battery.derivative(
        &State::<6>::from_column_slice(&[0.0, 0.0, 0.0, 30.0, 20.0, 0.9]),
        &Input::<2>::new(60.0, 40.0),
    );
    assert!((d6[0] - d[0]).abs() < 1e-14 && (d6[2] - d[2]).abs() < 1e-12);

    // The cascade's set points are (v ± bω)/r_w with each wheel's radius.
    let reference = CircleReference::new(Vector2::zeros(), 1.0, 0.5, 1).unwrap();
    let tracker = HandTracker::new(
        HandPoint::new(0.1).unwrap(),
        Vector2::new(2.0, 2.0),
        reference,
    )
    .unwrap();
    let model = drive();
    let cascade = WheelSpeedCascade::for_coupled_drive(tracker, &model, 0.5, 1e9).unwrap();
    assert_eq!(cascade.calibration(), model.calibration());
    let x: [f64; 5] = [0.3, -0.2, 0.5, 3.0, 4.0];
    let heading = diffdrive::SinCos {
        sin: x[2].sin(),
        cos: x[2].cos(),
    };
    let p = Controller::<3, 2>::params::<f64>(&tracker, &[0]);
    let [v, w] = Controller::<3, 2>::eval(&tracker, &p, 0.7, &[x[0], x[1], x[2]], &heading);
    let pc = Controller::<5, 2>::params::<f64>(&cascade, &[0]);
    let [ur, ul] = Controller::<5, 2>::eval(&cascade, &pc, 0.7, &x, &heading);
    let set = [(v + B * w) / R_R, (v - B * w) / R_L];
    let ff = [0.02 / 0.3, 0.03 / 0.25];
    for (i, got) in [ur, ul].into_iter().enumerate() {
        let want = ff[i] * set[i] + 0.5 * (set[i] - x[3 + i]);
        assert!(
            (got - want).abs() < 1e-12 * (1.0 + want.abs()),
            "{got} vs {want}"
        );
    }
}

#[test]
fn chassis_constructors_name_the_radius_given() {
    let invalid_name = |r: diffdrive::Result<Chassis>| match r {
        Err(Error::Invalid { name, .. }) => name,
        Err(Error::NotPositive { name, .. }) | Err(Error::NotFinite { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        invalid_name(Chassis::with_wheel_radii(MASS, YAW, -0.03, 0.03, B)),
        "right_radius"
    );
    assert_eq!(
        invalid_name(Chassis::with_wheel_radii(MASS, YAW, 0.03, f64::NAN, B)),
        "left_radius"
    );
    assert_eq!(
        invalid_name(Chassis::with_wheel_radii(MASS, YAW, 0.03, 1e200, B)),
        "left_radius"
    );
    // Each radius fine on its own (r² M, r² J/b², 1/r finite), their ratio not.
    let ratio = Chassis::with_wheel_radii(1.0, 1.0, 1e-155, 1e154, 1.0);
    match ratio {
        Err(Error::Invalid { rule, .. }) => assert!(rule.contains("r_l/r_r"), "{rule}"),
        other => panic!("{other:?}"),
    }
    let huge = WheelCalibration::new(1e150, 0.03, B).unwrap();
    assert_eq!(
        invalid_name(Chassis::from_calibration(1e10, YAW, &huge)),
        "calibration.right_radius"
    );
}
