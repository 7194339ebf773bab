//! Tests of `diffdrive::battery_load`: the notes' 2.55 h at zero resistance, closed
//! forms for flat and linear curves, a time-domain discharge simulated here, the
//! published open-circuit fit typed in again, and the supply solve against a
//! bisection of the circuit equation written here.

use diffdrive::Error;
use diffdrive::battery::Battery;
use diffdrive::battery_load::{LoadedBattery, OcvCurve, PwmLoad};
use diffdrive::energy::pwm_wheel_power;
use diffdrive::motor::{DcMotor, DcMotorParams};
use diffdrive::pwm::PwmMotor;

fn motor() -> DcMotor {
    DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap()
}

#[test]
fn zero_resistance_reproduces_the_notes_2_55_hours() {
    let battery = LoadedBattery::flat(5.0, 1.5, 0.0).unwrap();
    let hours = battery.life_hours_at_power(2.94, 0.0).unwrap();
    assert!((hours - 7.5 / 2.94).abs() < 1e-12, "{hours}");
    assert!((hours - 2.55).abs() < 0.005);
    let notes = Battery::new(5.0, 1.5).unwrap().life_hours(2.94).unwrap();
    assert!((hours - notes).abs() < 1e-12);
}

#[test]
fn flat_curve_with_resistance_lasts_capacity_over_the_quadratic_current() {
    let (v, q, r, p) = (5.0, 1.5, 0.4, 2.94);
    let battery = LoadedBattery::flat(v, q, r).unwrap();
    // R I² − V I + P = 0, the smaller root.
    let current = (v - (v * v - 4.0 * r * p).sqrt()) / (2.0 * r);
    let hours = battery.life_hours_at_power(p, 0.0).unwrap();
    assert!((hours - q / current).abs() < 1e-12 * hours);
    assert!(hours < 7.5 / 2.94, "resistance shortens the life");
    assert!((battery.current_for_power(0.5, p).unwrap() - current).abs() < 1e-14);
    // Above V²/(4R) no current delivers the power.
    let most = v * v / (4.0 * r);
    assert!(matches!(
        battery.current_for_power(0.5, most * 1.001),
        Err(Error::Invalid {
            name: "power_watts",
            ..
        })
    ));
    assert_eq!(battery.life_hours_at_power(most * 1.001, 0.0).unwrap(), 0.0);
}

#[test]
fn zero_resistance_life_is_the_stored_energy_over_the_power() {
    // T = Q ∫ V_oc ds / P, with the integral of the points by the trapezoid rule here.
    let cell = OcvCurve::lithium_ion_cell();
    let (s, v) = (cell.soc(), cell.voltages());
    let integral: f64 = (1..s.len())
        .map(|j| 0.5 * (s[j] - s[j - 1]) * (v[j] + v[j - 1]))
        .sum();
    let battery = LoadedBattery::new(cell.clone(), 0.85, 0.0).unwrap();
    let hours = battery.life_hours_at_power(1.2, 0.0).unwrap();
    assert!((hours - 0.85 * integral / 1.2).abs() < 1e-12);
    assert!((cell.mean_voltage() - integral).abs() < 1e-14);
}

/// Discharge at constant terminal power simulated in time: RK4 on
/// `ds/dt = −I(s)/(3600 Q)`, `I` the smaller root of `R I² − V_oc(s) I + P = 0`,
/// until the terminal voltage falls below `cutoff`; returns hours.
fn simulated_life(battery: &LoadedBattery, power: f64, cutoff: f64, dt: f64) -> f64 {
    let r = battery.internal_resistance();
    let q = battery.capacity_amp_hours();
    let current = |s: f64| {
        let v = battery.open_circuit_voltage(s);
        (v - (v * v - 4.0 * r * power).sqrt()) / (2.0 * r)
    };
    let terminal = |s: f64| battery.open_circuit_voltage(s) - r * current(s);
    let rate = |s: f64| -current(s) / (3600.0 * q);
    let (mut s, mut t) = (1.0f64, 0.0);
    loop {
        let k1 = rate(s);
        let k2 = rate(s + 0.5 * dt * k1);
        let k3 = rate(s + 0.5 * dt * k2);
        let k4 = rate(s + dt * k3);
        let next = s + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        let ok = |x: f64| {
            let v = battery.open_circuit_voltage(x);
            x >= 0.0 && v * v >= 4.0 * r * power && terminal(x) >= cutoff
        };
        if !ok(next) {
            // The crossing inside the step, by bisection on the fraction of it.
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if ok(s + mid * (next - s)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return (t + lo * dt) / 3600.0;
        }
        s = next;
        t += dt;
    }
}

#[test]
fn constant_power_life_matches_a_time_domain_discharge() {
    let battery = LoadedBattery::illustrative_two_cell();
    for (power, cutoff) in [(5.0, 0.0), (12.0, 6.4), (30.0, 6.0)] {
        let got = battery.life_hours_at_power(power, cutoff).unwrap();
        let reference = simulated_life(&battery, power, cutoff, 0.5);
        assert!(
            (got - reference).abs() < 2e-5 * reference,
            "P = {power}, cutoff {cutoff}: {got} h vs simulated {reference} h"
        );
    }
}

#[test]
fn default_curve_is_the_published_fit_within_5_millivolts_and_monotone() {
    // Chen & Rincón-Mora (2006), IEEE Trans. Energy Conversion 21(2), the fitted V_oc.
    let fit = |s: f64| {
        -1.031 * (-35.0 * s).exp() + 3.685 + 0.2156 * s - 0.1178 * s * s + 0.3201 * s.powi(3)
    };
    let cell = OcvCurve::lithium_ion_cell();
    let worst = (0..=10_000)
        .map(|k| {
            let s = k as f64 / 10_000.0;
            (cell.voltage(s) - fit(s)).abs()
        })
        .fold(0.0, f64::max);
    assert!(worst < 5e-3, "{worst} V");
    assert!((cell.voltage(0.0) - 2.654).abs() < 1e-3);
    assert!((cell.voltage(1.0) - 4.1029).abs() < 1e-3);
    assert!(cell.voltages().windows(2).all(|w| w[1] > w[0]));
    // Clamped outside [0, 1].
    assert_eq!(cell.voltage(-0.5), cell.voltage(0.0));
    assert_eq!(cell.voltage(1.5), cell.voltage(1.0));
    assert!(cell.voltage(f64::NAN).is_nan());
}

#[test]
fn user_curves_are_validated_naming_the_rule() {
    assert!(OcvCurve::new(&[0.0, 0.5, 1.0], &[3.0, 3.5, 4.0]).is_ok());
    assert!(
        OcvCurve::new(&[0.0, 1.0], &[3.0, 3.0]).is_ok(),
        "flat is allowed"
    );
    let falling = OcvCurve::new(&[0.0, 0.5, 1.0], &[3.0, 3.6, 3.5]).unwrap_err();
    assert!(matches!(
        falling,
        Error::Invalid {
            name: "voltage",
            ..
        }
    ));
    assert!(falling.to_string().contains("must not fall"), "{falling}");
    assert!(matches!(
        OcvCurve::new(&[0.1, 1.0], &[3.0, 4.0]),
        Err(Error::Invalid { name: "soc", .. })
    ));
    assert!(matches!(
        OcvCurve::new(&[0.0, 0.9], &[3.0, 4.0]),
        Err(Error::Invalid { name: "soc", .. })
    ));
    assert!(matches!(
        OcvCurve::new(&[0.0, 0.6, 0.5, 1.0], &[3.0, 3.1, 3.2, 4.0]),
        Err(Error::NotMonotone { name: "soc", .. })
    ));
    assert!(matches!(
        OcvCurve::new(&[0.0, 1.0], &[3.0]),
        Err(Error::Shape {
            name: "voltage",
            ..
        })
    ));
    assert!(matches!(
        OcvCurve::new(&[0.0, 1.0], &[0.0, 4.0]),
        Err(Error::NotPositive {
            name: "voltage",
            ..
        })
    ));
    assert!(matches!(
        OcvCurve::new(&[0.0, f64::NAN], &[3.0, 4.0]),
        Err(Error::NotFinite { name: "soc", .. })
    ));
    assert!(matches!(
        LoadedBattery::flat(5.0, 1.5, -0.1),
        Err(Error::Negative {
            name: "internal_resistance",
            ..
        })
    ));
    assert!(matches!(
        LoadedBattery::flat(5.0, 0.0, 0.1),
        Err(Error::NotPositive {
            name: "capacity_amp_hours",
            ..
        })
    ));
}

/// The supply by bisection of `V_s = V_oc − R_b Σ (|d| V_s − d e)/R` written here.
fn bisected_supply(ocv: f64, rb: f64, loads: &[(f64, f64, f64)]) -> f64 {
    let residual = |vs: f64| {
        let current: f64 = loads
            .iter()
            .map(|&(duty, e, r)| {
                let (d, s) = (duty / 100.0, duty.signum());
                // On for |d| of the period at s·V_s, carrying (s V_s − e)/R.
                d.abs() * s * (s * vs - e) / r
            })
            .sum();
        ocv - rb * current - vs
    };
    let (mut lo, mut hi) = (-100.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn pwm_supply_solves_the_circuit_equation() {
    let m = motor();
    let battery = LoadedBattery::illustrative_two_cell();
    for &(soc, dr, wr, dl, wl) in &[
        (1.0, 80.0, 10.0, 80.0, 10.0),
        (0.3, 100.0, 0.0, -100.0, 0.0),
        (0.05, 40.0, 30.0, 20.0, -5.0),
        (0.7, 0.0, 12.0, 0.0, 3.0),
    ] {
        let loads = [
            PwmLoad::new(&m, dr, wr).unwrap(),
            PwmLoad::new(&m, dl, wl).unwrap(),
        ];
        let got = battery.pwm_supply(soc, &loads).unwrap();
        let ocv = battery.open_circuit_voltage(soc);
        let reference = bisected_supply(
            ocv,
            battery.internal_resistance(),
            &[
                (dr, m.back_emf(wr), m.resistance()),
                (dl, m.back_emf(wl), m.resistance()),
            ],
        );
        assert!(
            (got.supply_voltage - reference).abs() < 1e-12 * ocv,
            "{got:?}"
        );
        assert!((got.sag() - battery.internal_resistance() * got.current).abs() < 1e-12);
    }
    // At stall with both bridges full on, V_s = V_oc / (1 + 2 R_b / R).
    let stall = [
        PwmLoad::new(&m, 100.0, 0.0).unwrap(),
        PwmLoad::new(&m, 100.0, 0.0).unwrap(),
    ];
    let s = battery.pwm_supply(1.0, &stall).unwrap();
    let expected = battery.open_circuit_voltage(1.0) / (1.0 + 2.0 * 0.15 / 2.0);
    assert!((s.supply_voltage - expected).abs() < 1e-12);
    assert!(matches!(
        battery.pwm_supply(1.2, &stall),
        Err(Error::OutOfRange { name: "soc", .. })
    ));
}

#[test]
fn without_resistance_the_battery_current_carries_the_motors_pwm_power() {
    // energy::pwm_wheel_power (the notes' §3 drive at a stiff supply) is a separate
    // derivation of the same power: V_s I = Σ P_k.
    let m = motor();
    let battery = LoadedBattery::flat(7.2, 1.5, 0.0).unwrap();
    let drive = PwmMotor::new(m, 7.2).unwrap();
    for &(dr, wr, dl, wl) in &[(60.0, 15.0, -30.0, -8.0), (100.0, 40.0, 5.0, 39.0)] {
        let loads = [
            PwmLoad::new(&m, dr, wr).unwrap(),
            PwmLoad::new(&m, dl, wl).unwrap(),
        ];
        let s = battery.pwm_supply(0.5, &loads).unwrap();
        let p = pwm_wheel_power(&drive, dr, wr).unwrap().electrical
            + pwm_wheel_power(&drive, dl, wl).unwrap().electrical;
        assert_eq!(s.supply_voltage, 7.2);
        assert!(
            (s.power() - p).abs() < 1e-12 * p.abs().max(1.0),
            "{} vs {p}",
            s.power()
        );
    }
}

#[test]
fn brown_out_is_the_first_sample_below_the_threshold() {
    // At stall with equal duties d on both wheels, V_s = V_oc / (1 + 2 R_b |d| / R):
    // below V_th from |d| = (V_oc/V_th − 1) R / (2 R_b).
    let m = motor();
    let battery = LoadedBattery::flat(7.2, 1.5, 0.5).unwrap();
    let threshold = 6.1;
    let critical = 100.0 * (7.2 / threshold - 1.0) * m.resistance() / (2.0 * 0.5);
    let n = 101;
    let times: Vec<f64> = (0..n).map(|k| 0.01 * k as f64).collect();
    let speeds = vec![[0.0, 0.0]; n];
    let duties: Vec<[f64; 2]> = (0..n - 1).map(|k| [k as f64, k as f64]).collect();
    let drain = battery
        .drain(&m, &m, &times, &speeds, &duties, 1.0, threshold)
        .unwrap();
    let first = drain.brown_out.expect("the ramp browns out");
    // Duty k on step k: step ⌈d*⌉ is the first below, from its start sample on.
    assert!(
        critical.fract() > 0.01 && critical.fract() < 0.99,
        "{critical}"
    );
    assert_eq!(first.index, critical.ceil() as usize);
    assert!(first.supply_voltage < threshold);
    assert!(drain.start[first.index - 1].supply_voltage >= threshold);
    assert!((first.time - times[first.index]).abs() < 1e-15);
    let none = battery
        .drain(&m, &m, &times, &speeds, &duties, 1.0, 1.0)
        .unwrap();
    assert!(none.brown_out.is_none() && none.min_supply_voltage() > 1.0);
}

#[test]
fn drain_follows_the_closed_form_on_a_linear_curve() {
    // At stall, no resistance, both duties D: I = 2 D V_oc(s)/R, and on a linear curve
    // V_oc = α + β s, s(t) = −α/β + (s0 + α/β) exp(−c β t), c = 2D/(3600 Q R).
    let m = motor();
    let (alpha, beta) = (6.0, 2.0);
    let curve = OcvCurve::new(&[0.0, 1.0], &[alpha, alpha + beta]).unwrap();
    let q = 0.2;
    let battery = LoadedBattery::new(curve, q, 0.0).unwrap();
    let d = 0.6;
    let n = 2001;
    let times: Vec<f64> = (0..n).map(|k| 0.05 * k as f64).collect();
    let drain = battery
        .drain(
            &m,
            &m,
            &times,
            &vec![[0.0, 0.0]; n],
            &vec![[100.0 * d, -100.0 * d]; n - 1],
            0.9,
            0.0,
        )
        .unwrap();
    let c = 2.0 * d / (3600.0 * q * m.resistance());
    for (k, &t) in times.iter().enumerate().step_by(100) {
        let exact = -alpha / beta + (0.9 + alpha / beta) * (-c * beta * t).exp();
        // Heun's global error on y' = −λ y: t λ³ dt²/6 · |y| to leading order.
        let lambda = c * beta;
        let bound = 1.5 * t * lambda.powi(3) * 0.05f64.powi(2) / 6.0 * (0.9 + alpha / beta);
        assert!(
            (drain.soc[k] - exact).abs() <= bound + 1e-15,
            "t = {t}: {} vs {exact}",
            drain.soc[k]
        );
    }
    assert!(
        drain.soc[n - 1] < 0.5,
        "the test drains a good part of the charge"
    );
}

#[test]
fn life_along_a_trajectory_three_ways_agree_for_the_notes_battery() {
    // Flat, no resistance: the constant-power, stiff-supply and charge figures coincide.
    let m = motor();
    let battery = LoadedBattery::flat(5.0, 1.5, 0.0).unwrap();
    let rated = Battery::new(5.0, 1.5).unwrap();
    let n = 201;
    let times: Vec<f64> = (0..n).map(|k| 0.01 * k as f64).collect();
    let speeds: Vec<[f64; 2]> = (0..n).map(|k| [0.1 * k as f64, 0.05 * k as f64]).collect();
    let duties: Vec<[f64; 2]> = (0..n - 1).map(|k| [50.0 + 0.2 * k as f64, 40.0]).collect();
    let drain = battery
        .drain(&m, &m, &times, &speeds, &duties, 1.0, 0.0)
        .unwrap();
    let life = drain.life(&rated).unwrap();
    assert!((life.constant_power - life.charge).abs() < 1e-9 * life.charge);
    assert!((life.stiff_supply - life.charge).abs() < 1e-9 * life.charge);
    // And a sagging pack lasts longer per mission than the stiff-supply figure says
    // only because the same duties then draw less current.
    let sagging = LoadedBattery::flat(5.0, 1.5, 0.5).unwrap();
    let sag = sagging
        .drain(&m, &m, &times, &speeds, &duties, 1.0, 0.0)
        .unwrap();
    assert!(sag.min_supply_voltage() < 5.0);
    assert!(sag.charge_amp_hours < drain.charge_amp_hours);
}

#[test]
fn drain_refuses_bad_shapes_and_values_naming_them() {
    let m = motor();
    let b = LoadedBattery::illustrative_two_cell();
    let t = [0.0, 0.1, 0.2];
    let w = [[0.0; 2]; 3];
    let d = [[10.0; 2]; 2];
    assert!(matches!(
        b.drain(&m, &m, &t, &w[..2], &d, 1.0, 0.0),
        Err(Error::Shape { name: "speeds", .. })
    ));
    assert!(matches!(
        b.drain(&m, &m, &t, &w, &d[..1], 1.0, 0.0),
        Err(Error::Shape { name: "duties", .. })
    ));
    assert!(matches!(
        b.drain(&m, &m, &[0.0, 0.2, 0.1], &w, &d, 1.0, 0.0),
        Err(Error::NotMonotone { name: "times", .. })
    ));
    assert!(matches!(
        b.drain(&m, &m, &t, &w, &[[10.0, 120.0]; 2], 1.0, 0.0),
        Err(Error::OutOfRange { name: "duty", .. })
    ));
    assert!(matches!(
        b.drain(&m, &m, &t, &w, &d, 1.5, 0.0),
        Err(Error::OutOfRange {
            name: "initial_soc",
            ..
        })
    ));
    assert!(matches!(
        b.drain(&m, &m, &t, &w, &d, 1.0, -1.0),
        Err(Error::Negative {
            name: "brown_out_voltage",
            ..
        })
    ));
}

fn chassis() -> diffdrive::dynamics::Chassis {
    diffdrive::dynamics::Chassis::new(1.5, 0.004, 0.03, 0.06).unwrap()
}

#[test]
fn battery_drive_derivative_is_the_coupled_drive_at_the_sagging_supply() {
    use diffdrive::Dynamics;
    use diffdrive::battery_load::BatteryPwmDrive;
    use diffdrive::dynamics::CoupledDrive;
    let m = motor();
    let battery = LoadedBattery::illustrative_two_cell();
    let model = BatteryPwmDrive::from_motors(chassis(), &m, &m, 2e-6, battery.clone()).unwrap();
    let drive: &CoupledDrive = model.drive();
    for k in 0..20 {
        let f = k as f64;
        let x = [
            0.1 * f,
            -0.2,
            0.3 * f,
            40.0 * (0.7 * f).sin(),
            25.0 * (0.3 * f).cos(),
            0.05 * f,
        ];
        let u = [100.0 * (0.9 * f).sin(), 80.0 * (1.3 * f).cos()];
        let loads = [
            PwmLoad::new(&m, u[0], x[3]).unwrap(),
            PwmLoad::new(&m, u[1], x[4]).unwrap(),
        ];
        let supply = battery.pwm_supply(x[5], &loads).unwrap();
        // The notes' averaged voltage f(d, ω) at that supply.
        let f_of = |d: f64, w: f64| {
            supply.supply_voltage * d / 100.0 + m.back_emf(w) * (1.0 - d.abs() / 100.0)
        };
        let e = diffdrive::Input::<2>::new(f_of(u[0], x[3]), f_of(u[1], x[4]));
        let pose = diffdrive::State::<5>::from_column_slice(&x[..5]);
        let expected = drive.derivative(&pose, &e);
        let got = model.derivative(
            &diffdrive::State::<6>::from_column_slice(&x),
            &diffdrive::Input::<2>::new(u[0], u[1]),
        );
        for c in 0..5 {
            assert!(
                (got[c] - expected[c]).abs() <= 1e-12 * expected[c].abs().max(1.0),
                "component {c}: {} vs {}",
                got[c],
                expected[c]
            );
        }
        let ds = -supply.current / (3600.0 * battery.capacity_amp_hours());
        assert!((got[5] - ds).abs() <= 1e-12 * ds.abs());
        let s = model.supply(&x, &u);
        assert!((s.supply_voltage - supply.supply_voltage).abs() < 1e-12);
    }
}

#[test]
fn lossless_flat_battery_drive_is_the_pwm_coupled_drive_plus_its_charge() {
    use diffdrive::battery_load::BatteryPwmDrive;
    use diffdrive::dynamics::PwmCoupledDrive;
    use diffdrive::rollout::{Batch, Controls, InitialStates, Output, rollout};
    let m = motor();
    let battery = LoadedBattery::flat(7.2, 0.01, 0.0).unwrap();
    let with_battery =
        BatteryPwmDrive::from_motors(chassis(), &m, &m, 2e-6, battery.clone()).unwrap();
    let stiff = PwmCoupledDrive::from_motors(chassis(), &m, &m, 2e-6, 7.2).unwrap();
    let (steps, dt) = (2000, 1e-3);
    let duties: Vec<f64> = (0..steps)
        .flat_map(|k| {
            let t = k as f64 * dt;
            [60.0 + 40.0 * (3.0 * t).sin(), 50.0 - 30.0 * (2.0 * t).cos()]
        })
        .collect();
    let batch = Batch::new(1, steps, dt, Output::Trajectory).unwrap();
    let mut six = batch.zeroed_output(6).unwrap();
    let mut five = batch.zeroed_output(5).unwrap();
    let c = Controls::new(&duties, 1, steps);
    rollout(
        diffdrive::Rk4,
        &[with_battery],
        InitialStates::new(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0], 1),
        c,
        &batch,
        &mut six,
    )
    .unwrap();
    rollout(
        diffdrive::Rk4,
        &[stiff],
        InitialStates::new(&[0.0; 5], 1),
        c,
        &batch,
        &mut five,
    )
    .unwrap();
    let rows = six.len() / 6;
    for k in 0..rows {
        for j in 0..5 {
            let (a, b) = (six[k * 6 + j], five[k * 5 + j]);
            assert!(
                (a - b).abs() <= 1e-11 * b.abs().max(1.0),
                "step {k}, state {j}"
            );
        }
    }
    // The charge against drain() over the same speeds (trapezoid against RK4: the
    // difference is second order in dt, a part in 1e3 of the charge drawn here).
    let times: Vec<f64> = (0..rows).map(|k| k as f64 * dt).collect();
    let speeds: Vec<[f64; 2]> = (0..rows)
        .map(|k| [six[k * 6 + 3], six[k * 6 + 4]])
        .collect();
    let held: Vec<[f64; 2]> = duties
        .chunks(2)
        .take(rows - 1)
        .map(|d| [d[0], d[1]])
        .collect();
    let drain = battery
        .drain(&m, &m, &times, &speeds, &held, 1.0, 0.0)
        .unwrap();
    let (by_model, by_drain) = (1.0 - six[rows * 6 - 1], 1.0 - drain.soc[rows - 1]);
    assert!(by_model > 1e-3, "the mission draws charge: {by_model}");
    assert!(
        (by_model - by_drain).abs() < 1e-3 * by_drain,
        "{by_model} vs {by_drain}"
    );
}
