//! The properties the fuzz targets check, shared with the main workspace's regression
//! test (`tests/fuzz_regressions.rs` includes this file by path).
//!
//! Every check decodes raw fuzzer bytes into parameters ([`Bytes`]) and calls the
//! library with them. The properties, for every entry point:
//!
//! 1. **No panic, no hang**: every call returns (`Ok` or a typed [`Error`]); sizes
//!    drawn from the bytes are bounded so one input runs in milliseconds (libFuzzer's
//!    `-timeout` then catches a loop that does not end).
//! 2. **Validation**: a constructor given a NaN or infinite parameter returns `Err`.
//! 3. **No silent NaN**: when every decoded number was *moderate* — zero or
//!    `1e-6 ≤ |x| ≤ 1e6` — and the call's documented preconditions hold (for time
//!    stepping: a step within the method's stability bound), `Ok` results contain no
//!    NaN. Huge finite inputs may legitimately overflow to ±∞ (IEEE arithmetic, and
//!    the products of several 1e300s are not representable), and an unstable step
//!    legitimately grows without bound; neither is checked — that is the decision
//!    this file documents. Functions documented to return ±∞ or NaN at an edge
//!    (e.g. a steady speed with zero damping) are only called away from it.
//! 4. **Agreement**: the batched rollout's fast SIMD path and its generic path give
//!    the same result: the same error variant, or states within `1e-9` relative plus
//!    what the conditioning explains (see `same_outcome`), for moderate inputs, stable
//!    steps and — closed loop — a heading resolved by the step.

use std::mem::discriminant;
use std::sync::atomic::AtomicBool;

use diffdrive_core::adaptive::DormandPrince;
use diffdrive_core::battery::{
    Battery, RollingResistance, energy_of_power_profile, rolling_resistance_power,
};
use diffdrive_core::dynamics::{Chassis, CoupledDrive, PwmCoupledDrive, WheelDrive};
use diffdrive_core::energy::{
    battery_life, pwm_wheel_power, trajectory_energy, wheel_energy, wheel_power,
};
use diffdrive_core::hand_point::{
    CircleReference, FigureEightReference, HandPoint, HandPointUnicycle, HandReference, HandTracker,
};
use diffdrive_core::identification::{calibrate_speed_map, fit_step_response, identify_motor};
use diffdrive_core::integrate::{check_stable_step, rk4_step};
use diffdrive_core::kinematics::{Unicycle, WheelGeometry, is_controllable};
use diffdrive_core::master_slave::{MasterSlave, MasterSlaveDrive};
use diffdrive_core::motor::{DcMotor, DcMotorParams, FirstOrderMotor, WheelAssembly};
use diffdrive_core::pwm::{PwmDriver, PwmMotor, SwitchedPwm};
use diffdrive_core::pwm_check::{check_pwm, compare_pwm, largest_switching_period};
use diffdrive_core::rollout::{
    Batch, Controller, Controls, InitialStates, Output, rollout, rollout_closed_loop,
    rollout_closed_loop_scalar, rollout_scalar,
};
use diffdrive_core::uav::{
    ConstrainedUnicycle, HeadingCommand, OrbitDirection, OrbitGuidance, SpeedMap, UavDrive,
    UavEmulator,
};
use diffdrive_core::{Dynamics, Error, Euler, ExactStep, FixedStep, Input, Rk4, State};
use nalgebra::Vector2;

/// A reader of fuzzer bytes as numbers, biased towards interesting values. Past the
/// end of the data every read is zero, so any byte string decodes.
#[derive(Clone)]
pub struct Bytes<'a> {
    data: &'a [u8],
    moderate: bool,
}

/// Whether `x` is zero or of magnitude in `[1e-6, 1e6]`.
fn is_moderate(x: f64) -> bool {
    x == 0.0 || (1e-6..=1e6).contains(&x.abs())
}

impl<'a> Bytes<'a> {
    /// A reader over `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self {
            data,
            moderate: true,
        }
    }
    fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.byte(), self.byte()])
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(std::array::from_fn(|_| self.byte()))
    }
    /// Whether every number read so far was moderate.
    pub fn moderate(&self) -> bool {
        self.moderate
    }
    /// A number: special values (±0, ±1, NaN, ±∞, subnormal, ±MAX, any bit pattern)
    /// for 10 of 32 tags, otherwise a moderate `±(1 + m) 10^e`, `e ∈ [−6, 5]`.
    pub fn f64(&mut self) -> f64 {
        let tag = self.byte();
        let x = match tag % 32 {
            0 => 0.0,
            1 => -0.0,
            2 => 1.0,
            3 => -1.0,
            4 => f64::NAN,
            5 => f64::INFINITY,
            6 => f64::NEG_INFINITY,
            7 => f64::MIN_POSITIVE / 8.0,
            8 => {
                if tag & 0x80 == 0 {
                    f64::MAX
                } else {
                    f64::MIN
                }
            }
            9 => f64::from_bits(self.u64()),
            _ => {
                let mantissa = 1.0 + f64::from(self.u16()) / 65536.0;
                let exponent = i32::from(self.byte() % 12) - 6;
                let sign = if tag & 0x80 == 0 { 1.0 } else { -1.0 };
                sign * mantissa * 10f64.powi(exponent)
            }
        };
        if !is_moderate(x) {
            self.moderate = false;
        }
        x
    }
    /// `n` numbers.
    pub fn f64s<const N: usize>(&mut self) -> [f64; N] {
        std::array::from_fn(|_| self.f64())
    }
    /// An integer in `0..=max`.
    pub fn upto(&mut self, max: usize) -> usize {
        let raw = self.u16() as usize;
        if max == usize::MAX {
            raw
        } else {
            raw % (max + 1)
        }
    }
    /// A full-range integer, for sizes that must be rejected without allocation.
    pub fn any_usize(&mut self) -> usize {
        self.u64() as usize
    }
    /// A flag.
    pub fn flag(&mut self) -> bool {
        self.byte() & 1 == 1
    }
}

/// Display every error (its message must not panic) and pass the result on.
fn seen<T>(result: Result<T, Error>) -> Result<T, Error> {
    if let Err(e) = &result {
        let _ = e.to_string();
    }
    result
}

/// Property 2: a constructor given any non-finite parameter fails.
fn rejects_non_finite<T>(what: &str, params: &[f64], result: &Result<T, Error>) {
    if params.iter().any(|x| !x.is_finite()) {
        assert!(result.is_err(), "{what} accepted non-finite {params:?}");
    }
}

/// Property 3 for a set of values.
fn no_nan(strict: bool, what: &str, values: &[f64]) {
    if strict {
        assert!(
            values.iter().all(|x| !x.is_nan()),
            "{what} returned NaN: {values:?}"
        );
    }
}

fn motor_from(bytes: &mut Bytes<'_>) -> (Result<DcMotor, Error>, [f64; 7]) {
    let p = bytes.f64s::<7>();
    let params = DcMotorParams::new(p[0], p[1], p[2], p[3], p[4], p[5]).with_viscous_friction(p[6]);
    let motor = seen(DcMotor::new(params));
    rejects_non_finite("DcMotor::new", &p, &motor);
    (motor, p)
}

/// Whether `dt` is a valid RK4 step for `model`: the documented precondition for a
/// bounded fixed-step solution.
fn stable<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(model: &M, dt: f64) -> bool {
    check_stable_step(Rk4, model, dt).is_ok()
}

/// Motor, PWM, battery and Dormand–Prince (notes §2–§4; integrators).
pub fn check_motor_pwm(data: &[u8]) {
    let mut bytes = Bytes::new(data);
    let (motor, _) = motor_from(&mut bytes);
    let [dt, e, w, d, vs] = bytes.f64s::<5>();
    if let Ok(m) = motor {
        let strict = bytes.moderate();
        for (name, x) in [
            ("k1", m.k1()),
            ("k2", m.k2()),
            ("decay_rate", m.decay_rate()),
            ("total_inertia", m.total_inertia()),
        ] {
            assert!(x.is_finite() && x >= 0.0, "{name} = {x} for {m:?}");
        }
        no_nan(
            strict,
            "motor curves",
            &[
                m.time_constant(),
                m.dc_gain(),
                m.no_load_speed(e),
                m.stall_torque(e),
                m.stall_current(e),
                m.torque_at_speed(e, w),
                m.current(e, w),
                m.back_emf(w),
                m.rk4_stability_limit(),
            ],
        );
        let _ = m.transfer_function();
        let _ = seen(m.check_rk4_step(dt));
        if let Ok(z) = seen(m.zoh_coefficients(dt)) {
            no_nan(strict, "zoh step", &[z.step(w, e)]);
            let x = m.exact_step(&State::<1>::new(w), &Input::<1>::new(e), dt);
            no_nan(strict, "DcMotor::exact_step", x.as_slice());
        }
        let x = State::<1>::new(w);
        let u = Input::<1>::new(e);
        no_nan(
            strict,
            "DcMotor::derivative",
            m.derivative(&x, &u).as_slice(),
        );
        if stable(&m, dt) {
            no_nan(strict, "DcMotor rk4", rk4_step(&m, &x, &u, dt).as_slice());
        }
        let current = m.current_driven();
        let _ = seen(current.zoh_coefficients(dt));
        no_nan(
            strict,
            "current-driven",
            current.derivative(&x, &u).as_slice(),
        );
        let first = m.first_order();
        no_nan(strict, "first-order", first.derivative(&x, &u).as_slice());

        let driver = seen(PwmDriver::for_motor(&m, vs));
        rejects_non_finite("PwmDriver::for_motor", &[vs], &driver);
        if let Ok(pwm) = seen(PwmMotor::new(m, vs)) {
            let strict = bytes.moderate();
            if let Ok(s) = seen(pwm.steady_speed(d)) {
                no_nan(strict, "steady_speed", &[s]);
            }
            let y = pwm.derivative(&x, &Input::<1>::new(d));
            if (-100.0..=100.0).contains(&d) {
                no_nan(strict, "PwmMotor::derivative", y.as_slice());
            }
            if dt.is_finite() && dt > 0.0 && (-100.0..=100.0).contains(&d) {
                let y = pwm.exact_step(&x, &Input::<1>::new(d), dt);
                no_nan(strict, "PwmMotor::exact_step", y.as_slice());
            }
            check_switched(&mut bytes, &pwm, w);
        }
    }

    let [k1, k2] = bytes.f64s::<2>();
    let first = seen(FirstOrderMotor::new(k1, k2));
    rejects_non_finite("FirstOrderMotor::new", &[k1, k2], &first);
    if let Ok(f) = first {
        let _ = seen(f.check_rk4_step(dt));
        let _ = seen(f.zoh_coefficients(dt));
    }

    let wheel_params = bytes.f64s::<5>();
    let [a, b, c, r_in, r_out] = wheel_params;
    let wheel = seen(WheelAssembly::new(a, b, c, r_in, r_out));
    rejects_non_finite("WheelAssembly::new", &wheel_params, &wheel);
    if let Ok(wa) = wheel {
        no_nan(
            bytes.moderate(),
            "wheel inertias",
            &[
                wa.hub_inertia(),
                wa.wheel_inertia(),
                wa.robot_inertia(),
                wa.load_inertia(),
                wa.wheel_inertia_without_robot(),
            ],
        );
    }

    let [supply, emf, duty, speed, voltage] = bytes.f64s::<5>();
    let driver = seen(PwmDriver::new(supply, emf));
    rejects_non_finite("PwmDriver::new", &[supply, emf], &driver);
    if let Ok(p) = driver {
        let strict = bytes.moderate();
        if let Ok(v) = seen(p.average_voltage(duty, speed)) {
            no_nan(strict, "average_voltage", &[v]);
            // The corrected inverse recovers the duty where f(·, ω) is invertible:
            // |e_emf| well inside the supply.
            if strict && (emf * speed).abs() < 0.5 * supply {
                let back = seen(p.duty_cycle(v, speed)).expect("reachable voltage");
                assert!(
                    (back.duty - duty).abs() <= 1e-6 * (1.0 + duty.abs()),
                    "g(f({duty}, {speed})) = {} ({p:?})",
                    back.duty
                );
            }
        }
        if let Ok(range) = seen(p.achievable_voltage_range(speed)) {
            no_nan(strict, "voltage range", &[range.0, range.1]);
        }
        if let Ok(cmd) = seen(p.duty_cycle(voltage, speed)) {
            no_nan(strict, "duty_cycle", &[cmd.duty]);
            assert!(cmd.duty.abs() <= 100.0 || cmd.duty.is_nan(), "{cmd:?}");
        }
        if let Ok(dc) = seen(p.duty_cycle_strict(voltage, speed)) {
            no_nan(strict, "duty_cycle_strict", &[dc]);
        }
    }

    check_battery(&mut bytes);
    check_dormand_prince(&mut bytes);
}

fn check_switched(bytes: &mut Bytes<'_>, pwm: &PwmMotor, initial: f64) {
    let [t1, t2] = bytes.f64s::<2>();
    let switched = seen(SwitchedPwm::new(t1, t2));
    rejects_non_finite("SwitchedPwm::new", &[t1, t2], &switched);
    let Ok(s) = switched else { return };
    let n = bytes.upto(8);
    let duties: Vec<f64> = (0..n).map(|_| bytes.f64()).collect();
    let strict = bytes.moderate();
    // The switched waveform costs pulses × commands steps: bounded here so one input
    // stays fast (the library caps pulses per command, not the total).
    if s.pulses_per_command().saturating_mul(n.max(1)) > 20_000 {
        return;
    }
    if let Ok(out) = seen(s.switched_response(pwm, initial, &duties)) {
        assert_eq!(out.len(), n + 1);
        no_nan(strict, "switched_response", &out);
    }
    if let Ok(out) = seen(s.averaged_response(pwm, initial, &duties)) {
        no_nan(strict, "averaged_response", &out);
    }
    if let Ok(out) = seen(s.switched_edges(pwm, initial, &duties)) {
        assert_eq!(out.len(), 2 * n * s.pulses_per_command() + 1);
    }
}

fn check_battery(bytes: &mut Bytes<'_>) {
    let [v, c, p] = bytes.f64s::<3>();
    let battery = seen(Battery::new(v, c));
    rejects_non_finite("Battery::new", &[v, c], &battery);
    let [mu, m, g, speed] = bytes.f64s::<4>();
    let loss = seen(RollingResistance::new(mu, m, g));
    rejects_non_finite("RollingResistance::new", &[mu, m, g], &loss);
    let _ = seen(rolling_resistance_power(mu, m, g, speed));
    let n = bytes.upto(12);
    let m_len = if bytes.flag() { n } else { bytes.upto(12) };
    let mut t = 0.0;
    let times: Vec<f64> = (0..n)
        .map(|_| {
            // Mostly increasing times, sometimes arbitrary ones.
            let step = bytes.f64();
            t = if bytes.flag() { t + step.abs() } else { step };
            t
        })
        .collect();
    let samples: Vec<f64> = (0..m_len).map(|_| bytes.f64()).collect();
    let strict = bytes.moderate();
    if let Ok(e) = seen(energy_of_power_profile(&times, &samples)) {
        no_nan(strict, "energy_of_power_profile", &[e]);
    }
    if let Ok(l) = loss {
        if let Ok(e) = seen(l.profile_energy(&times, &samples)) {
            no_nan(strict, "profile_energy", &[e]);
            assert!(e >= 0.0 || e.is_nan(), "negative rolling energy {e}");
        }
        if let Ok(b) = &battery {
            let _ = seen(b.life_hours_for_profile(&l, &times, &samples));
        }
    }
    if let Ok(b) = battery {
        if let Ok(h) = seen(b.life_hours(p)) {
            no_nan(strict, "life_hours", &[h]);
        }
        no_nan(strict, "battery energy", &[b.energy_joules()]);
    }
}

fn check_dormand_prince(bytes: &mut Bytes<'_>) {
    let [rtol, atol, h0, hmin, t0, t1, w, e, k1, k2] = bytes.f64s::<10>();
    let max_steps = bytes.upto(2_000);
    let mut solver = seen(DormandPrince::new(rtol, atol));
    rejects_non_finite("DormandPrince::new", &[rtol, atol], &solver);
    solver = solver.and_then(|s| seen(s.with_max_steps(max_steps)));
    if bytes.flag() {
        solver = solver.and_then(|s| seen(s.with_initial_step(h0)));
    }
    if bytes.flag() {
        solver = solver.and_then(|s| seen(s.with_min_step(hmin)));
    }
    let (Ok(solver), Ok(model)) = (solver, FirstOrderMotor::new(k1, k2)) else {
        return;
    };
    let strict = bytes.moderate();
    let x = State::<1>::new(w);
    let u = Input::<1>::new(e);
    if let Ok(sol) = seen(solver.integrate(&model, &x, &u, t0, t1)) {
        assert!(sol.steps <= max_steps, "{} steps > {max_steps}", sol.steps);
        no_nan(strict, "DormandPrince::integrate", sol.state.as_slice());
    }
    let n = bytes.upto(6);
    let times: Vec<f64> = (0..n).map(|_| bytes.f64()).collect();
    let strict = bytes.moderate();
    if let Ok(out) = seen(solver.integrate_to_times(&model, &x, &u, t0, &times)) {
        assert_eq!(out.len(), n);
        for s in &out {
            no_nan(strict, "integrate_to_times", s.as_slice());
        }
    }
}

fn chassis_from(bytes: &mut Bytes<'_>) -> Result<Chassis, Error> {
    let p = bytes.f64s::<4>();
    let chassis = seen(Chassis::new(p[0], p[1], p[2], p[3]));
    rejects_non_finite("Chassis::new", &p, &chassis);
    chassis
}

fn wheel_drive_from(bytes: &mut Bytes<'_>) -> Result<WheelDrive, Error> {
    let p = bytes.f64s::<3>();
    let drive = seen(WheelDrive::new(p[0], p[1], p[2]));
    rejects_non_finite("WheelDrive::new", &p, &drive);
    drive
}

/// Chassis, wheel drives, coupled and duty-cycle coupled drives (notes §5).
pub fn check_chassis(data: &[u8]) {
    let mut bytes = Bytes::new(data);
    let chassis = chassis_from(&mut bytes);
    let right = wheel_drive_from(&mut bytes);
    let left = wheel_drive_from(&mut bytes);
    let [mu, g, dt] = bytes.f64s::<3>();
    let x = State::<5>::from(bytes.f64s::<5>());
    let u = Input::<2>::from(bytes.f64s::<2>());
    let [vd, wd] = bytes.f64s::<2>();
    let (Ok(chassis), Ok(right), Ok(left)) = (chassis, right, left) else {
        return;
    };
    let strict_all = bytes.moderate();
    let (fr, fl) = chassis.wheel_forces(vd, wd);
    let (a, b) = chassis.accelerations(fr, fl);
    no_nan(
        strict_all,
        "chassis forces",
        &[fr, fl, a, b, chassis.rim_force(u[0])],
    );
    if strict_all {
        // Each force mixes M v̇ and J ω̇/b; the smaller is lost to rounding in the
        // larger, so each acceleration is recovered to eps times the other's share.
        let (m, j, hb) = (chassis.mass(), chassis.yaw_inertia(), chassis.half_track());
        let tol_v = 1e-12 * (vd.abs() + wd.abs() * j / (hb * m)) + 1e-300;
        let tol_w = 1e-12 * (wd.abs() + vd.abs() * m * hb / j) + 1e-300;
        assert!(
            (a - vd).abs() <= tol_v && (b - wd).abs() <= tol_w,
            "accelerations(wheel_forces({vd}, {wd})) = ({a}, {b}) for {chassis:?}"
        );
    }
    no_nan(strict_all, "force_map", chassis.force_map().as_slice());

    let Ok(mut model) = seen(CoupledDrive::try_new(chassis, right, left)) else {
        return;
    };
    if bytes.flag() {
        let with = seen(model.with_rolling_resistance(mu, g));
        rejects_non_finite("with_rolling_resistance", &[mu, g], &with);
        if let Ok(m) = with {
            assert_eq!(m.has_rolling_resistance(), mu != 0.0);
            model = m;
        }
    }
    // A validated drive has a finite, invertible mass matrix whatever its scale.
    let inverse = model.mass_matrix_inverse();
    if strict_all {
        assert!(
            inverse.iter().all(|x| x.is_finite()),
            "mass matrix inverse {inverse} of {model:?}"
        );
    }
    let strict = strict_all;
    no_nan(
        strict,
        "CoupledDrive::derivative",
        model.derivative(&x, &u).as_slice(),
    );
    let (er, el) = model.voltages_for(&x, vd, wd);
    let (gr, gl) = model.ground_forces(&x, &u);
    let (ba, bw) = model.body_accelerations(&x, &u);
    no_nan(strict, "CoupledDrive outputs", &[er, el, gr, gl, ba, bw]);
    let rate = model.fastest_rate().expect("a coupled drive has a rate");
    if strict {
        assert!(rate.is_finite() && rate >= 0.0, "fastest rate {rate}");
    }
    let _ = seen(check_stable_step(Rk4, &model, dt));
    let _ = seen(check_stable_step(Euler, &model, dt));
    if stable(&model, dt) {
        no_nan(
            strict,
            "CoupledDrive rk4",
            rk4_step(&model, &x, &u, dt).as_slice(),
        );
    }

    let [s1, k1, s2, k2] = bytes.f64s::<4>();
    let right_driver = seen(PwmDriver::new(s1, k1));
    let left_driver = seen(PwmDriver::new(s2, k2));
    if let (Ok(rd), Ok(ld)) = (right_driver, left_driver)
        && let Ok(pwm) = seen(PwmCoupledDrive::new(model, rd, ld))
    {
        let strict = bytes.moderate();
        let y = pwm.derivative(&x, &u);
        no_nan(strict, "PwmCoupledDrive::derivative", y.as_slice());
        no_nan(
            strict,
            "PwmCoupledDrive::voltages",
            pwm.voltages(&x, &u).as_slice(),
        );
        if let Ok((dr, dl)) = seen(pwm.duties_for(&x, vd, wd)) {
            no_nan(strict, "duties_for", &[dr.duty, dl.duty]);
        }
        assert_eq!(
            pwm.fastest_rate().map(f64::to_bits),
            model.fastest_rate().map(f64::to_bits)
        );
    }

    let (motor, _) = motor_from(&mut bytes);
    let [hub, supply] = bytes.f64s::<2>();
    if let Ok(m) = motor {
        let drive = seen(WheelDrive::from_motor(&m, hub));
        rejects_non_finite("WheelDrive::from_motor", &[hub], &drive);
        let pwm = seen(PwmCoupledDrive::from_motors(chassis, &m, &m, hub, supply));
        rejects_non_finite("PwmCoupledDrive::from_motors", &[hub, supply], &pwm);
        if let Ok(p) = pwm {
            let strict = bytes.moderate();
            no_nan(
                strict,
                "from_motors derivative",
                p.derivative(&x, &u).as_slice(),
            );
        }
    }
}

/// Unicycle, wheel geometry, master-slave drive, hand point, references, tracker
/// (notes §6–§8).
pub fn check_kinematics_hand(data: &[u8]) {
    let mut bytes = Bytes::new(data);
    let x = State::<3>::from(bytes.f64s::<3>());
    let u = Input::<2>::from(bytes.f64s::<2>());
    let [dt, t] = bytes.f64s::<2>();
    let strict = bytes.moderate();
    no_nan(
        strict,
        "Unicycle::derivative",
        Unicycle.derivative(&x, &u).as_slice(),
    );
    if dt.is_finite() {
        no_nan(
            strict,
            "Unicycle::exact_step",
            Unicycle.exact_step(&x, &u, dt).as_slice(),
        );
    }
    let (a, b) = Unicycle::linearize(&x, &u);
    no_nan(strict, "jacobians", a.as_slice());
    if let Ok(c) = seen(is_controllable(&a, &b, dt)) {
        // The unicycle linearised about a moving point is controllable (notes §6).
        if strict && u[0] != 0.0 && dt.abs() < 1e-9 && u[0].abs() > 1e-3 {
            assert!(c, "unicycle at {x:?}, {u:?} reported uncontrollable");
        }
    }

    let [r, half_track, wr, wl, alpha, theta] = bytes.f64s::<6>();
    let geometry = seen(WheelGeometry::new(r, half_track));
    rejects_non_finite("WheelGeometry::new", &[r, half_track], &geometry);
    if let Ok(g) = geometry {
        let strict = bytes.moderate();
        let (v, w) = g.body_velocity(wr, wl);
        let (r2, l2) = g.wheel_speeds(v, w);
        no_nan(strict, "wheel geometry", &[v, w, r2, l2]);
        if strict {
            let scale = 1.0 + wr.abs() + wl.abs();
            assert!(
                (r2 - wr).abs() <= 1e-9 * scale && (l2 - wl).abs() <= 1e-9 * scale,
                "wheel_speeds(body_velocity({wr}, {wl})) = ({r2}, {l2}) for {g:?}"
            );
        }
        let ms = seen(MasterSlave::new(alpha, g));
        rejects_non_finite("MasterSlave::new", &[alpha], &ms);
        if let Ok(ms) = ms {
            no_nan(
                strict,
                "master-slave",
                &[
                    ms.turning_radius(),
                    ms.arc_speed(wr),
                    ms.angular_rate(wr),
                    ms.left_voltage(wl),
                ],
            );
            no_nan(strict, "pose_after", ms.pose_after(&x, theta).as_slice());
            let [k1, k2] = bytes.f64s::<2>();
            let drive = seen(MasterSlaveDrive::new(ms, k1, k2));
            rejects_non_finite("MasterSlaveDrive::new", &[k1, k2], &drive);
            if let Ok(d) = drive {
                let strict = bytes.moderate();
                let s = State::<2>::new(x[0], wr);
                let e = Input::<1>::new(u[0]);
                no_nan(
                    strict,
                    "MasterSlaveDrive::derivative",
                    d.derivative(&s, &e).as_slice(),
                );
                if dt.is_finite() && dt > 0.0 {
                    no_nan(
                        strict,
                        "MasterSlaveDrive::exact_step",
                        d.exact_step(&s, &e, dt).as_slice(),
                    );
                }
                if stable(&d, dt) {
                    no_nan(
                        strict,
                        "MasterSlaveDrive rk4",
                        rk4_step(&d, &s, &e, dt).as_slice(),
                    );
                }
                no_nan(strict, "steady_arc_speed", &[d.steady_arc_speed(u[0])]);
                assert_eq!(d.fastest_rate(), Some(d.decay_rate()));
            }
            if let Ok(m) = motor_from(&mut bytes).0
                && let Ok(d) = seen(MasterSlaveDrive::try_from_motor(ms, &m))
            {
                assert!(d.decay_rate() > 0.0 && d.input_gain() > 0.0);
            }
        }
    }

    let [offset, cx, cy, radius, rate, half_height] = bytes.f64s::<6>();
    let robots = if bytes.flag() {
        bytes.any_usize()
    } else {
        bytes.upto(64)
    };
    let robot = bytes.any_usize();
    let [gx, gy] = bytes.f64s::<2>();
    let hand = seen(HandPoint::new(offset));
    rejects_non_finite("HandPoint::new", &[offset], &hand);
    let circle = seen(CircleReference::new(
        Vector2::new(cx, cy),
        radius,
        rate,
        robots,
    ));
    rejects_non_finite("CircleReference::new", &[cx, cy, radius, rate], &circle);
    let eight = seen(FigureEightReference::new(
        Vector2::new(cx, cy),
        radius,
        half_height,
        rate,
        robots,
    ));
    rejects_non_finite(
        "FigureEightReference::new",
        &[cx, cy, radius, half_height, rate],
        &eight,
    );
    let strict = bytes.moderate();
    // Robot indices past the batch are the caller's business, but must not panic.
    if let Ok(c) = &circle {
        let (z, zd) = c.reference(robot, t);
        no_nan(
            strict,
            "circle reference",
            &[z[0], z[1], zd[0], zd[1], c.phase(robot)],
        );
    }
    if let Ok(e) = &eight {
        let (z, zd) = e.reference(robot, t);
        no_nan(
            strict,
            "figure-eight reference",
            &[z[0], z[1], zd[0], zd[1]],
        );
    }
    if let Ok(h) = hand {
        let p = h.position(&x);
        let v = h.hand_velocity(&x, &u);
        let back = h.unicycle_input(x[2], &v);
        no_nan(
            strict,
            "hand point",
            &[p[0], p[1], v[0], v[1], back[0], back[1]],
        );
        no_nan(strict, "heading_rate", &[h.heading_rate(x[2], &v)]);
        no_nan(strict, "T(ψ)⁻¹", h.input_matrix_inverse(x[2]).as_slice());
        if strict && x[2].abs() < 1e3 {
            let scale = 1.0 + u[0].abs() + u[1].abs() * (1.0 + offset.abs());
            assert!(
                (back[0] - u[0]).abs() <= 1e-9 * scale
                    && (back[1] - u[1]).abs() <= 1e-9 * scale / offset.abs().min(1.0),
                "T⁻¹ T u = {back:?} for u = {u:?}, {h:?}"
            );
        }
        let plant = HandPointUnicycle::new(h);
        no_nan(strict, "hand plant", plant.derivative(&x, &u).as_slice());
        let gain = Vector2::new(gx, gy);
        if let Ok(c) = circle {
            let tracker = seen(HandTracker::new(h, gain, c));
            rejects_non_finite("HandTracker::new", &[gx, gy], &tracker);
            if let Ok(tr) = tracker {
                no_nan(
                    bytes.moderate(),
                    "tracker",
                    tr.control(robot, t, &x).as_slice(),
                );
            }
        }
        if let Ok(e) = eight
            && let Ok(tr) = seen(HandTracker::new(h, gain, e))
        {
            no_nan(
                bytes.moderate(),
                "figure-eight tracker",
                tr.control(robot, t, &x).as_slice(),
            );
        }
    }
}

/// Speed map (from arbitrary samples) and its inverse, UAV drive, constrained unicycle,
/// emulator and orbit guidance (notes §9).
pub fn check_uav(data: &[u8]) {
    let mut bytes = Bytes::new(data);
    let n = bytes.upto(12);
    let mut duty = -100.0;
    let mut speed = -1.0;
    let samples: Vec<(f64, f64)> = (0..n)
        .map(|_| {
            // Mostly valid increasing samples, so the inverse gets exercised.
            if bytes.flag() {
                duty += 1.0 + bytes.f64().abs().min(50.0);
                speed += bytes.f64().abs();
                (duty, speed)
            } else {
                (bytes.f64(), bytes.f64())
            }
        })
        .collect();
    let map = seen(SpeedMap::new(&samples));
    let [d, w, r, b, frac, turn] = bytes.f64s::<6>();
    let strict = bytes.moderate();
    if let Ok(m) = &map {
        assert!(samples.iter().all(|(d, w)| d.is_finite() && w.is_finite()));
        // The inverse is exact on the samples (issue 5: to within 1e-9).
        for (i, (&sd, &sw)) in m.duties().iter().zip(m.speeds()).enumerate() {
            let back = m.duty(sw);
            assert!(!back.saturated, "sample {i} saturated");
            assert!(
                (back.duty - sd).abs() <= 1e-9 * (1.0 + sd.abs()),
                "duty(speed[{i}] = {sw}) = {} ≠ {sd}",
                back.duty
            );
            assert!((m.speed(sd) - sw).abs() <= 1e-9 * (1.0 + sw.abs()));
        }
        let s = m.speed(d);
        let back = m.duty(w);
        no_nan(strict, "speed map", &[s, back.duty]);
        if !d.is_nan() {
            let (lo, hi) = m.speed_range();
            assert!(
                (lo..=hi).contains(&s),
                "speed({d}) = {s} outside [{lo}, {hi}]"
            );
        }
        let _ = seen(m.duty_strict(w));
    }

    let [k1, k2, f, vs] = bytes.f64s::<4>();
    let count = bytes.upto(300);
    let gains = seen(SpeedMap::from_gains(k1, k2, f, vs, count));
    rejects_non_finite("SpeedMap::from_gains", &[k1, k2, f, vs], &gains);
    let map = map.or(gains);
    let geometry = seen(WheelGeometry::new(r, b));
    let (Ok(map), Ok(geometry)) = (map, geometry) else {
        return;
    };
    let Ok(drive) = seen(UavDrive::try_new(map, geometry)) else {
        return;
    };
    let strict = bytes.moderate();
    let duties = drive.duty_cycles(d, w);
    let (v, om) = drive.body_velocity(d, w);
    no_nan(
        strict,
        "UavDrive",
        &[drive.max_speed(), duties.right, duties.left, v, om],
    );
    let emulator = seen(UavEmulator::new(drive.clone(), frac));
    rejects_non_finite("UavEmulator::new", &[frac], &emulator);
    let [mn, mx, mt, cx, cy, radius, speed, ko, kpsi, t] = bytes.f64s::<10>();
    let limits = seen(ConstrainedUnicycle::new(mn, mx, mt));
    rejects_non_finite("ConstrainedUnicycle::new", &[mn, mx, mt], &limits);
    let x = State::<3>::from(bytes.f64s::<3>());
    let u = Input::<2>::from(bytes.f64s::<2>());
    let strict = bytes.moderate();
    if let Ok(c) = limits {
        let clipped = c.clip(&u);
        no_nan(strict, "clip", clipped.as_slice());
        no_nan(
            strict,
            "constrained derivative",
            c.derivative(&x, &u).as_slice(),
        );
    }
    let Ok(emu) = emulator else { return };
    let cmd = emu.command(turn);
    no_nan(
        strict,
        "emulated command",
        &[
            cmd.duties.right,
            cmd.duties.left,
            cmd.linear_speed,
            cmd.angular_speed,
        ],
    );
    assert!(cmd.commanded_turn_rate.abs() <= emu.max_turn_rate() || !strict);
    let _ = emu.limits();
    no_nan(
        strict,
        "emulator derivative",
        emu.derivative(&x, &Input::<1>::new(turn)).as_slice(),
    );
    let direction = if bytes.flag() {
        OrbitDirection::Clockwise
    } else {
        OrbitDirection::CounterClockwise
    };
    let orbit = seen(OrbitGuidance::new(
        [cx, cy],
        radius,
        direction,
        speed,
        ko,
        kpsi,
    ));
    rejects_non_finite(
        "OrbitGuidance::new",
        &[cx, cy, radius, speed, ko, kpsi],
        &orbit,
    );
    if let Ok(o) = orbit {
        let robot = bytes.any_usize();
        let strict = bytes.moderate();
        // At the centre the bearing is undefined; the law must still return a number.
        no_nan(
            strict,
            "orbit law",
            &[o.heading_rate(robot, t, &x), o.distance_error(&x)],
        );
        let guided = emu.with_command(o);
        no_nan(
            strict,
            "guided UAV",
            guided.control(robot, t, &x).as_slice(),
        );
    }
}

/// How a rollout's buffers are drawn: mostly consistent shapes, sometimes off.
struct Shapes {
    robots: usize,
    steps: usize,
    model_rows: usize,
    initial_rows: usize,
    initial_len_delta: usize,
    control_rows: usize,
    control_steps: usize,
    control_len_delta: usize,
    output_len_delta: usize,
}

fn pick(bytes: &mut Bytes<'_>, full: usize) -> usize {
    match bytes.byte() % 4 {
        0 | 1 => full,
        2 => 1,
        _ => bytes.upto(2 * full + 1),
    }
}

impl Shapes {
    fn draw(bytes: &mut Bytes<'_>) -> Self {
        let robots = bytes.upto(40);
        let steps = bytes.upto(48);
        let off = |bytes: &mut Bytes<'_>| {
            if bytes.byte().is_multiple_of(8) {
                bytes.upto(3)
            } else {
                0
            }
        };
        Self {
            robots,
            steps,
            model_rows: pick(bytes, robots),
            initial_rows: pick(bytes, robots),
            initial_len_delta: off(bytes),
            control_rows: pick(bytes, robots),
            control_steps: pick(bytes, steps),
            control_len_delta: off(bytes),
            output_len_delta: off(bytes),
        }
    }
}

/// A few values recycled to fill a buffer, so a short input fills a large batch.
fn fill(bytes: &mut Bytes<'_>, len: usize) -> Vec<f64> {
    let pool: Vec<f64> = (0..1 + bytes.upto(7)).map(|_| bytes.f64()).collect();
    (0..len).map(|i| pool[i % pool.len()]).collect()
}

/// Property 4. The states are compared only for moderate inputs and stable steps:
/// with huge ones the fast kernels' different (but equally valid) operation order and
/// `sin`/`cos` range reduction (e.g. at ψ = 1e302 rad) may overflow differently
/// (−∞ vs NaN from ∞ − ∞, or one path tripping the finite check and not the other),
/// which is not a defect. Errors of any other kind must match in every case.
///
/// `perturbed` is the generic result from initial states (and a closed loop's
/// reference rate) moved by a few ulps: a
/// discrete closed loop at a large step can be sensitive enough (measured: dt = 1 s,
/// K = 1/s, 17 steps turn 1 ulp into 1e-8) that any two roundings differ by more
/// than a fixed tolerance; 100 times the spread it shows is allowed on top.
/// `values` moved by 4 ulps each (zeros stay), for [`same_outcome`]'s spread.
fn nudge(values: &[f64]) -> Vec<f64> {
    values
        .iter()
        .map(|x| x * (1.0 + 4.0 * f64::EPSILON))
        .collect()
}

/// The largest heading-weighted distance (rad·m) any robot covers in `trajectory`,
/// a mode-A output of `nx` states per row with the pose `x`, `y`, `ψ` first: the sum
/// over steps of the step's displacement (`|Δx| + |Δy|`) times the larger `|ψ|` of its
/// two ends plus 64 rad. A direction computed from a heading `ψ` is known to about
/// ulp(ψ), so this sum, times a few ε, bounds how far two equally valid roundings of
/// the direction can move a position apart (see [`same_outcome`]); 0 for models
/// without a pose.
fn turned_path(trajectory: &[f64], nx: usize, rows_per_robot: usize) -> f64 {
    if nx < 3 || rows_per_robot == 0 {
        return 0.0;
    }
    trajectory
        .chunks(nx * rows_per_robot)
        .map(|robot| {
            robot
                .chunks_exact(nx)
                .zip(robot.chunks_exact(nx).skip(1))
                .map(|(p, q)| {
                    let turn = p[2].abs().max(q[2].abs()) + 64.0;
                    ((q[0] - p[0]).abs() + (q[1] - p[1]).abs()) * turn
                })
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// [`turned_path`] of the generic path's mode-A rollout of `batch`'s robots and
/// steps (whatever `batch`'s own mode), by `run` into a trajectory buffer; infinite
/// when that rollout cannot be made (the comparison is then not strict anyway).
fn generic_path(
    batch: &Batch<'_>,
    nx: usize,
    run: impl FnOnce(&Batch<'_>, &mut [f64]) -> bool,
) -> f64 {
    let Ok(traj) = Batch::new(
        batch.robots(),
        batch.steps(),
        batch.dt(),
        Output::Trajectory,
    ) else {
        return f64::INFINITY;
    };
    let Ok(mut out) = traj.zeroed_output(nx) else {
        return f64::INFINITY;
    };
    if !run(&traj, &mut out) {
        return f64::INFINITY;
    }
    turned_path(&out, nx, traj.rows_per_robot())
}

#[allow(clippy::too_many_arguments)]
fn same_outcome(
    what: &str,
    strict: bool,
    fast: &Result<(), Error>,
    generic: &Result<(), Error>,
    a: &[f64],
    b: &[f64],
    perturbed: &[f64],
    path: f64,
) {
    let spread = b
        .iter()
        .zip(perturbed)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    // The kernels may evaluate sin/cos of a stage heading ψ + δ by rotating (sin ψ,
    // cos ψ) by δ, the generic path of the rounded sum: the directions differ by
    // about ulp(ψ) per evaluation (plus the carried rotation's drift, a few ulps per
    // step between resyncs), and each step's displacement turns by that angle. So
    // the position error is bounded by that angle times the distance covered, step
    // by step, at the heading of that step (`path`, the generic trajectory's
    // `turned_path`), not by the size of the output: a robot circling near the
    // origin at speed covers far more than its largest coordinate (the first
    // regression input), and a heading of 1.8e8 rad midway through a rollout, known
    // to 3e-8 rad, turns a step of 2.4e8 m by metres though the final heading is
    // only 2.3e5 rad (the second).
    let nx = if what.starts_with("coupled") {
        5
    } else if what == "motor" {
        1
    } else {
        3
    };
    let heading = if nx >= 3 {
        a.chunks(nx)
            .chain(b.chunks(nx))
            .filter(|row| row.len() == nx)
            .map(|row| row[2].abs())
            .fold(0.0, f64::max)
    } else {
        0.0
    };
    let slack = 64.0 * f64::EPSILON * (heading + 64.0 + path) + 100.0 * spread;
    match (fast, generic) {
        (Ok(()), Ok(())) if !strict => {}
        // Likewise the finite check may trip on one path only.
        (Ok(()), Err(Error::NonFiniteState { .. }))
        | (Err(Error::NonFiniteState { .. }), Ok(()))
            if !strict => {}
        (Ok(()), Ok(())) => {
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                let agree = x.to_bits() == y.to_bits()
                    || (x - y).abs() <= 1e-9 * (1.0 + x.abs().max(y.abs())) + slack
                    || (x.is_nan() && y.is_nan());
                assert!(agree, "{what}: fast {x} vs generic {y} at output[{i}]");
            }
        }
        (Err(e), Err(f)) => assert_eq!(
            discriminant(e),
            discriminant(f),
            "{what}: fast {e} vs generic {f}"
        ),
        _ => panic!(
            "{what}: fast {fast:?} vs generic {generic:?}; outputs (first 30) fast {:?} generic {:?}",
            &a[..a.len().min(30)],
            &b[..b.len().min(30)]
        ),
    }
}

#[allow(clippy::too_many_arguments)]
fn run_open<M, const NX: usize, const NU: usize>(
    what: &str,
    bytes: &mut Bytes<'_>,
    shapes: &Shapes,
    models: &[M],
    batch: &Batch<'_>,
    euler: bool,
    strict_in: bool,
) where
    M: Dynamics<NX, NU> + 'static,
{
    let initial = fill(bytes, shapes.initial_rows * NX + shapes.initial_len_delta);
    let controls = fill(
        bytes,
        shapes.control_rows * shapes.control_steps * NU + shapes.control_len_delta,
    );
    let strict = strict_in && bytes.moderate();
    let Ok(len) = seen(batch.output_len(NX)) else {
        return;
    };
    let len = len + shapes.output_len_delta;
    let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
    let init = InitialStates::new(&initial, shapes.initial_rows);
    let ctrl = Controls::new(&controls, shapes.control_rows, shapes.control_steps);
    let (fast, generic) = if euler {
        (
            seen(rollout(Euler, models, init, ctrl, batch, &mut a)),
            seen(rollout_scalar(Euler, models, init, ctrl, batch, &mut b)),
        )
    } else {
        (
            seen(rollout(Rk4, models, init, ctrl, batch, &mut a)),
            seen(rollout_scalar(Rk4, models, init, ctrl, batch, &mut b)),
        )
    };
    let method_stable = models.iter().all(|m| {
        if euler {
            check_stable_step(Euler, m, batch.dt()).is_ok()
        } else {
            check_stable_step(Rk4, m, batch.dt()).is_ok()
        }
    });
    let strict = strict && method_stable;
    let mut c = vec![0.0; len];
    if strict && fast.is_ok() {
        let nudged = nudge(&initial);
        let init = InitialStates::new(&nudged, shapes.initial_rows);
        let again = if euler {
            rollout_scalar(Euler, models, init, ctrl, batch, &mut c)
        } else {
            rollout_scalar(Rk4, models, init, ctrl, batch, &mut c)
        };
        if again.is_err() {
            c.clone_from(&b);
        }
    }
    let path = if strict && fast.is_ok() {
        generic_path(batch, NX, |traj, out| {
            if euler {
                rollout_scalar(Euler, models, init, ctrl, traj, out).is_ok()
            } else {
                rollout_scalar(Rk4, models, init, ctrl, traj, out).is_ok()
            }
        })
    } else {
        0.0
    };
    same_outcome(what, strict, &fast, &generic, &a, &b, &c, path);
    if fast.is_ok() {
        no_nan(strict, what, &a);
    }
}

/// The batched rollout entry points with arbitrary N, T, shapes, broadcasting and
/// values, fast router against generic path (integrators).
pub fn check_rollout(data: &[u8]) {
    let mut bytes = Bytes::new(data);
    let kind = bytes.byte() % 6;
    let shapes = Shapes::draw(&mut bytes);
    let dt = bytes.f64();
    let output = if bytes.flag() {
        Output::Final
    } else {
        Output::Trajectory
    };
    // Sizes that must be refused up front (no allocation): a huge batch, up to
    // N = T = usize::MAX.
    if bytes.byte().is_multiple_of(16) {
        let (n, t) = (bytes.any_usize(), bytes.any_usize());
        if let Ok(batch) = seen(Batch::new(n, t, dt, output)) {
            let _ = seen(batch.output_len(5));
        }
        return;
    }
    let cancel = AtomicBool::new(bytes.byte().is_multiple_of(16));
    let mut batch = match seen(Batch::new(shapes.robots, shapes.steps, dt, output)) {
        Ok(b) => b.with_finite_check(bytes.flag()),
        Err(_) => return,
    };
    if bytes.byte().is_multiple_of(8) {
        batch = batch.with_cancel(&cancel);
    }
    let euler = bytes.byte().is_multiple_of(4);
    let strict = bytes.moderate();
    match kind {
        0 => {
            let models = vec![Unicycle; shapes.model_rows];
            run_open::<_, 3, 2>(
                "unicycle", &mut bytes, &shapes, &models, &batch, euler, strict,
            );
        }
        1 | 2 => {
            let models = coupled_models(&mut bytes, shapes.model_rows, kind == 2);
            if let Some(models) = models {
                let strict = strict && bytes.moderate();
                run_open::<_, 5, 2>(
                    if kind == 2 {
                        "coupled (rolling resistance)"
                    } else {
                        "coupled"
                    },
                    &mut bytes,
                    &shapes,
                    &models,
                    &batch,
                    euler,
                    strict,
                );
            }
        }
        3 => {
            let (Ok(m), _) = motor_from(&mut bytes) else {
                return;
            };
            let models = vec![m; shapes.model_rows];
            let strict = strict && bytes.moderate();
            run_open::<_, 1, 1>("motor", &mut bytes, &shapes, &models, &batch, euler, strict);
        }
        _ => check_closed_loop(&mut bytes, &shapes, &batch, kind == 5, strict),
    }
}

fn coupled_models(bytes: &mut Bytes<'_>, rows: usize, resisted: bool) -> Option<Vec<CoupledDrive>> {
    let chassis = chassis_from(bytes).ok()?;
    let right = wheel_drive_from(bytes).ok()?;
    let left = wheel_drive_from(bytes).ok()?;
    let base = CoupledDrive::try_new(chassis, right, left).ok()?;
    let model = if resisted {
        let [mu, g] = bytes.f64s::<2>();
        base.with_rolling_resistance(mu, g).ok()?
    } else {
        base
    };
    // Per-robot models differ in their damping, so a kernel mixing robots shows.
    Some(
        (0..rows)
            .map(|i| {
                let r = WheelDrive::new(
                    right.effective_inertia(),
                    right.voltage_gain(),
                    right.damping() * (1.0 + i as f64 / 64.0),
                )
                .unwrap_or(right);
                let m = CoupledDrive::try_new(chassis, r, left).unwrap_or(base);
                if resisted {
                    m.with_rolling_resistance(model.rolling_resistance(), model.gravity())
                        .unwrap_or(m)
                } else {
                    m
                }
            })
            .collect(),
    )
}

fn check_closed_loop(
    bytes: &mut Bytes<'_>,
    shapes: &Shapes,
    batch: &Batch<'_>,
    uav: bool,
    strict: bool,
) {
    let initial = fill(bytes, shapes.initial_rows * 3 + shapes.initial_len_delta);
    let models = vec![Unicycle; shapes.model_rows];
    let [offset, cx, cy, radius, rate, gx, gy] = bytes.f64s::<7>();
    let robots = if bytes.flag() {
        shapes.robots
    } else {
        bytes.upto(64)
    };
    let strict = strict && bytes.moderate();
    let closed = Closed {
        models: &models,
        initial: &initial,
        rows: shapes.initial_rows,
        batch,
        extra: shapes.output_len_delta,
    };
    if uav {
        // The sensitivity rerun nudges the orbit's radius and speed by a few ulps:
        // the loop switches (a clipped turn rate, the speed map's segments), and a
        // switch reached one rounding apart moves the path by far more than the
        // rounding (measured: 1e-9 m after 40 steps from initial states of 0, which
        // the nudge of the states cannot move).
        let nudge = 1.0 + 4.0 * f64::EPSILON;
        let mut again = bytes.clone();
        if let Some(law) = guided(bytes, [cx, cy], radius, rate, gx, gy) {
            let nudged = guided(&mut again, [cx, cy], radius * nudge, rate * nudge, gx, gy);
            // The guidance's turn rate is clipped: bounded growth at any step.
            closed.run(
                "guided uav",
                &law,
                nudged.as_ref().unwrap_or(&law),
                strict && bytes.moderate(),
            );
        }
        return;
    }
    let (Ok(h), Ok(c)) = (
        HandPoint::new(offset),
        CircleReference::new(Vector2::new(cx, cy), radius, rate, robots),
    ) else {
        return;
    };
    let Ok(tracker) = HandTracker::new(h, Vector2::new(gx, gy), c) else {
        return;
    };
    // A fast reference (Ω t of 1e5 rad and more) makes the loop sensitive to the
    // rounding of its phase: measured, one ulp of Ω moved the state by 2e-2 where
    // the two paths differed by 8e-3. The sensitivity rerun nudges Ω too.
    let nudged_rate = rate * (1.0 + 4.0 * f64::EPSILON);
    let nudged = CircleReference::new(Vector2::new(cx, cy), radius, nudged_rate, robots)
        .and_then(|c| HandTracker::new(h, Vector2::new(gx, gy), c))
        .unwrap_or(tracker);
    // The hand error decays at the gain: RK4 bounds it only within its bound.
    let bound = <Rk4 as FixedStep<Unicycle, 3, 2>>::STABILITY_BOUND;
    closed.run(
        "hand tracker",
        &tracker,
        &nudged,
        strict && gx.max(gy) * batch.dt() <= bound,
    );
}

impl Closed<'_> {
    /// The largest heading change over one step, rad, on the generic path.
    fn max_turn_per_step<C: Controller<3, 2>>(&self, controller: &C) -> f64 {
        let b = self.batch;
        let Ok(batch) = Batch::new(b.robots(), b.steps(), b.dt(), Output::Trajectory) else {
            return f64::INFINITY;
        };
        let Ok(mut out) = batch.zeroed_output(3) else {
            return f64::INFINITY;
        };
        let init = InitialStates::new(self.initial, self.rows);
        if rollout_closed_loop_scalar(Rk4, self.models, controller, init, &batch, &mut out).is_err()
        {
            return f64::INFINITY;
        }
        out.chunks(3 * batch.rows_per_robot())
            .flat_map(|robot| robot.chunks(3).zip(robot.chunks(3).skip(1)))
            .map(|(x, y)| (y[2] - x[2]).abs())
            .fold(
                0.0,
                |m, d| if d.is_nan() { f64::INFINITY } else { m.max(d) },
            )
    }
}

/// One closed-loop rollout of unicycles, fast router against generic path.
struct Closed<'a> {
    models: &'a [Unicycle],
    initial: &'a [f64],
    rows: usize,
    batch: &'a Batch<'a>,
    extra: usize,
}

impl Closed<'_> {
    /// `nudged` is `controller` with its parameters moved by a few ulps, for the
    /// sensitivity rerun of [`same_outcome`].
    fn run<C: Controller<3, 2> + 'static>(
        &self,
        what: &str,
        controller: &C,
        nudged_controller: &C,
        strict: bool,
    ) {
        let Ok(len) = seen(self.batch.output_len(3)) else {
            return;
        };
        let len = len + self.extra;
        let (mut a, mut b, mut c) = (vec![0.0; len], vec![0.0; len], vec![0.0; len]);
        let init = InitialStates::new(self.initial, self.rows);
        let (models, batch) = (self.models, self.batch);
        let fast = seen(rollout_closed_loop(
            Rk4, models, controller, init, batch, &mut a,
        ));
        let generic = seen(rollout_closed_loop_scalar(
            Rk4, models, controller, init, batch, &mut b,
        ));
        // RK4 resolves the loop only while the heading turns by less than about a
        // radian per step; past that (e.g. a hand offset of 2 mm chasing a point
        // 190 km away: ψ̇ ≈ 1e8 rad/s) the discrete loop is chaotic and any two
        // roundings part ways, so the paths are compared only within it.
        let resolved = strict && fast.is_ok() && self.max_turn_per_step(controller) <= 1.0;
        if resolved {
            let nudged = nudge(self.initial);
            let init = InitialStates::new(&nudged, self.rows);
            if rollout_closed_loop_scalar(Rk4, models, nudged_controller, init, batch, &mut c)
                .is_err()
            {
                c.clone_from(&b);
            }
        }
        let path = if resolved {
            generic_path(batch, 3, |traj, out| {
                rollout_closed_loop_scalar(Rk4, models, controller, init, traj, out).is_ok()
            })
        } else {
            0.0
        };
        same_outcome(what, resolved, &fast, &generic, &a, &b, &c, path);
        if fast.is_ok() {
            no_nan(strict, what, &a);
        }
    }
}

fn guided(
    bytes: &mut Bytes<'_>,
    center: [f64; 2],
    radius: f64,
    speed: f64,
    ko: f64,
    kpsi: f64,
) -> Option<impl Controller<3, 2> + 'static> {
    let [k1, k2, f, vs, r, b, frac] = bytes.f64s::<7>();
    let map = SpeedMap::from_gains(k1, k2, f, vs, 2 + bytes.upto(30)).ok()?;
    let drive = UavDrive::try_new(map, WheelGeometry::new(r, b).ok()?).ok()?;
    let emulator = UavEmulator::new(drive, frac).ok()?;
    let orbit = OrbitGuidance::new(
        center,
        radius,
        OrbitDirection::CounterClockwise,
        speed,
        ko,
        kpsi,
    )
    .ok()?;
    Some(emulator.with_command(orbit))
}

/// A time base: mostly increasing, sometimes arbitrary, `n` samples.
fn times_from(bytes: &mut Bytes<'_>, n: usize) -> Vec<f64> {
    let mut t = 0.0;
    (0..n)
        .map(|_| {
            let step = bytes.f64();
            t = if bytes.flag() { t + step.abs() } else { step };
            t
        })
        .collect()
}

/// Identification, speed-map calibration, energy and PWM-check tools (issue 5).
pub fn check_tools(data: &[u8]) {
    let mut bytes = Bytes::new(data);
    let n = bytes.upto(24);
    let times = times_from(&mut bytes, n);
    let volts: Vec<f64> = (0..n + bytes.upto(2)).map(|_| bytes.f64()).collect();
    let speeds: Vec<f64> = (0..n + bytes.upto(2)).map(|_| bytes.f64()).collect();
    let strict = bytes.moderate();
    let bias = bytes.flag();
    if let Ok(fit) = seen(identify_motor(&times, &volts, &speeds, bias)) {
        no_nan(strict, "identify_motor", &[fit.k1.value, fit.k2.value]);
        let _ = seen(fit.predict(&times, &volts));
        let _ = seen(fit.friction_rate(bytes.f64()));
    }
    let step = bytes.f64();
    if let Ok(fit) = seen(fit_step_response(&times, &speeds, step)) {
        no_nan(strict, "fit_step_response", &[fit.k1.value, fit.k2.value]);
    }
    let tolerance = bytes.f64();
    if let Ok(cal) = seen(calibrate_speed_map(&volts, &speeds, tolerance)) {
        let _ = cal;
    }

    let (motor, _) = motor_from(&mut bytes);
    let Ok(m) = motor else { return };
    let [e, w, d, vs, r] = bytes.f64s::<5>();
    let strict = bytes.moderate();
    let p = wheel_power(&m, e, w);
    no_nan(
        strict,
        "wheel_power",
        &[p.current, p.electrical, p.copper_loss],
    );
    if let Ok(pwm) = PwmMotor::new(m, vs) {
        if let Ok(p) = seen(pwm_wheel_power(&pwm, d, w)) {
            no_nan(strict, "pwm_wheel_power", &[p.current, p.electrical]);
        }
        check_pwm_tools(&mut bytes, &pwm, w);
    }
    let speeds_n: Vec<f64> = speeds.iter().copied().take(n).collect();
    let volts_n1: Vec<f64> = volts.iter().copied().take(n.saturating_sub(1)).collect();
    if let Ok(energy) = seen(wheel_energy(&m, &times, &speeds_n, &volts_n1)) {
        let _ = energy;
    }
    let [mu, mass, g] = bytes.f64s::<3>();
    if let Ok(loss) = RollingResistance::new(mu, mass, g) {
        let states: Vec<[f64; 5]> = (0..n)
            .map(|i| [0.0, 0.0, 0.0, speeds[i % speeds.len().max(1)], w])
            .collect();
        let inputs: Vec<[f64; 2]> = (0..n.saturating_sub(1)).map(|_| [e, d]).collect();
        if !speeds.is_empty()
            && let Ok(t) = seen(trajectory_energy(
                &m, &m, r, &loss, &times, &states, &inputs,
            ))
        {
            no_nan(
                bytes.moderate(),
                "trajectory energy",
                &[t.electrical(), t.drawn(), t.copper_loss()],
            );
            if let Ok(b) = Battery::new(vs, 1.5) {
                let _ = seen(t.compare(&b));
            }
        }
    }
    let [energy, duration, capacity] = bytes.f64s::<3>();
    if let Ok(b) = Battery::new(vs, capacity) {
        let _ = seen(battery_life(&b, energy, duration));
    }
}

fn check_pwm_tools(bytes: &mut Bytes<'_>, pwm: &PwmMotor, initial: f64) {
    let [t1, t2, bound] = bytes.f64s::<3>();
    let n = bytes.upto(4);
    let duties: Vec<f64> = (0..n).map(|_| bytes.f64()).collect();
    let strict = bytes.moderate();
    if let Ok(s) = SwitchedPwm::new(t1, t2)
        && s.pulses_per_command().saturating_mul(n.max(1)) <= 20_000
    {
        if let Ok(c) = seen(compare_pwm(pwm, &s, initial, &duties)) {
            no_nan(strict, "compare_pwm", &c.switched);
        }
        let _ = seen(check_pwm(pwm, &s, initial, &duties));
    }
    // The search may try up to MAX_PULSES_PER_COMMAND pulses per command; its cost
    // is the library's to bound (libFuzzer's -timeout flags it if not).
    if bytes.flag() {
        let _ = seen(largest_switching_period(pwm, t1, initial, &duties, bound));
    }
}
