//! Tests of `diffdrive::battery` (notes §4).

use diffdrive::Error;
use diffdrive::battery::{
    Battery, RollingResistance, STANDARD_GRAVITY, energy_of_power_profile, rolling_resistance_power,
};
use proptest::prelude::*;

#[test]
fn notes_example_gives_2_94_watts_and_2_55_hours() {
    let p = rolling_resistance_power(0.5, 2.0, 9.8, 0.3).unwrap();
    assert!((p - 2.94).abs() < 1e-12, "{p}");
    let battery = Battery::new(5.0, 1.5).unwrap();
    let hours = battery.life_hours(p).unwrap();
    assert!((hours - 2.55).abs() < 0.005, "{hours}");
    assert!((hours - 7.5 / 2.94).abs() < 1e-12);
    assert!((battery.energy_joules() - 5.0 * 1.5 * 3600.0).abs() < 1e-9);
    assert_eq!(battery.energy_watt_hours(), 7.5);
}

#[test]
fn constant_speed_profile_reproduces_the_constant_estimate() {
    let loss = RollingResistance::new(0.5, 2.0, 9.8).unwrap();
    let times: Vec<f64> = (0..=10).map(|k| 0.7 * k as f64).collect();
    let speeds = vec![-0.3; times.len()];
    let battery = Battery::new(5.0, 1.5).unwrap();
    let hours = battery
        .life_hours_for_profile(&loss, &times, &speeds)
        .unwrap();
    assert!((hours - 7.5 / 2.94).abs() < 1e-12, "{hours}");
    let energy = loss.profile_energy(&times, &speeds).unwrap();
    assert!((energy - 2.94 * 7.0).abs() < 1e-12);
}

#[test]
fn stop_and_go_mission_lasts_as_long_as_its_mean_speed_says() {
    // 0.3 m/s for 60 s, a 1 s ramp down, 59 s stopped: mean |v| = 0.3 (60.5/120).
    let times = [0.0, 60.0, 61.0, 120.0];
    let speeds = [0.3, 0.3, 0.0, 0.0];
    let loss = RollingResistance::new(0.5, 2.0, 9.8).unwrap();
    let battery = Battery::new(5.0, 1.5).unwrap();
    let mean_power = loss.force() * 0.3 * 60.5 / 120.0;
    let hours = battery
        .life_hours_for_profile(&loss, &times, &speeds)
        .unwrap();
    assert!((hours - 7.5 / mean_power).abs() < 1e-12);
    assert!(
        hours > 1.9 * 2.55,
        "stopping half the time nearly doubles the life"
    );
}

#[test]
fn trapezoid_energy_is_exact_for_ramps_and_second_order_for_curves() {
    let loss = RollingResistance::new(0.02, 1.5, STANDARD_GRAVITY).unwrap();
    // v = 0.4 t on [0, 3]: E = μ m g · 0.4 · 9/2, exact for a piecewise-linear rule.
    let times = [0.0, 0.5, 2.0, 3.0];
    let speeds: Vec<f64> = times.iter().map(|t| 0.4 * t).collect();
    let e = loss.profile_energy(&times, &speeds).unwrap();
    assert!((e - loss.force() * 0.4 * 4.5).abs() < 1e-14);
    // v = 1 + 0.5 sin t on [0, π]: ∫ = π + 1; error quarters when the step halves.
    let err = |n: usize| {
        let times: Vec<f64> = (0..=n)
            .map(|k| std::f64::consts::PI * k as f64 / n as f64)
            .collect();
        let powers: Vec<f64> = times.iter().map(|t| 1.0 + 0.5 * t.sin()).collect();
        (energy_of_power_profile(&times, &powers).unwrap() - (std::f64::consts::PI + 1.0)).abs()
    };
    let order = (err(32) / err(64)).log2();
    assert!((order - 2.0).abs() < 0.05, "trapezoid order {order}");
}

#[test]
fn negative_power_counts_as_energy_returned() {
    let e = energy_of_power_profile(&[0.0, 1.0, 2.0], &[2.0, 2.0, -2.0]).unwrap();
    assert!((e - 2.0).abs() < 1e-15);
}

#[test]
fn bad_inputs_are_rejected_by_name() {
    assert!(matches!(
        Battery::new(0.0, 1.5),
        Err(Error::NotPositive {
            name: "voltage",
            ..
        })
    ));
    assert!(matches!(
        Battery::new(5.0, f64::NAN),
        Err(Error::NotFinite {
            name: "capacity_amp_hours",
            ..
        })
    ));
    let b = Battery::new(5.0, 1.5).unwrap();
    assert!(matches!(
        b.life_hours(0.0),
        Err(Error::NotPositive {
            name: "power_watts",
            ..
        })
    ));
    assert!(matches!(
        b.life_hours(f64::INFINITY),
        Err(Error::NotFinite {
            name: "power_watts",
            ..
        })
    ));
    for (mu, m, g, name) in [
        (-0.1, 2.0, 9.8, "rolling_resistance"),
        (0.5, -2.0, 9.8, "mass"),
        (0.5, 2.0, f64::NAN, "gravity"),
    ] {
        let e = rolling_resistance_power(mu, m, g, 0.3).unwrap_err();
        assert!(
            matches!(e, Error::Negative { name: n, .. } | Error::NotFinite { name: n, .. } if n == name),
            "{e}"
        );
    }
    assert!(matches!(
        rolling_resistance_power(0.5, 2.0, 9.8, f64::NAN),
        Err(Error::NotFinite { name: "speed", .. })
    ));
    let loss = RollingResistance::new(0.5, 2.0, 9.8).unwrap();
    assert!(matches!(
        loss.profile_energy(&[0.0, 1.0], &[0.3]),
        Err(Error::Shape { name: "speeds", .. })
    ));
    assert!(matches!(
        loss.profile_energy(&[0.0], &[0.3]),
        Err(Error::Shape { .. })
    ));
    assert!(matches!(
        loss.profile_energy(&[0.0, 1.0, 1.0], &[0.3, 0.3, 0.3]),
        Err(Error::NotMonotone {
            name: "times",
            index: 2,
            ..
        })
    ));
    assert!(matches!(
        loss.profile_energy(&[0.0, f64::NAN], &[0.3, 0.3]),
        Err(Error::NotFinite { name: "times", .. })
    ));
    assert!(matches!(
        energy_of_power_profile(&[0.0, 1.0], &[0.3, f64::INFINITY]),
        Err(Error::NotFinite { name: "powers", .. })
    ));
    assert!(matches!(
        b.life_hours_for_profile(&loss, &[0.0, 1.0], &[0.0, 0.0]),
        Err(Error::NotPositive {
            name: "power_watts",
            ..
        })
    ));
}

proptest! {
    #[test]
    fn life_times_power_is_the_stored_energy(
        volts in 0.1..48.0f64,
        amp_hours in 0.01..20.0f64,
        power in 1e-3..500.0f64,
    ) {
        let b = Battery::new(volts, amp_hours).unwrap();
        let hours = b.life_hours(power).unwrap();
        prop_assert!((hours * power - volts * amp_hours).abs() <= 1e-12 * volts * amp_hours);
    }

    #[test]
    fn profile_energy_is_linear_in_mu_and_additive_in_time(
        mu in 0.0..1.0f64,
        steps in proptest::collection::vec((1e-3..2.0f64, -1.0..1.0f64), 3..20),
    ) {
        let mut t = 0.0;
        let (mut times, mut speeds) = (vec![0.0], vec![0.0]);
        for (dt, v) in steps {
            t += dt;
            times.push(t);
            speeds.push(v);
        }
        let unit = RollingResistance::new(1.0, 2.0, 9.8).unwrap();
        let scaled = RollingResistance::new(mu, 2.0, 9.8).unwrap();
        let e1 = unit.profile_energy(&times, &speeds).unwrap();
        prop_assert!((scaled.profile_energy(&times, &speeds).unwrap() - mu * e1).abs() <= 1e-12 * (1.0 + e1));
        let k = times.len() / 2;
        let left = unit.profile_energy(&times[..=k], &speeds[..=k]).unwrap();
        let right = unit.profile_energy(&times[k..], &speeds[k..]).unwrap();
        prop_assert!((left + right - e1).abs() <= 1e-12 * (1.0 + e1));
    }
}

/// Issue 11, item 5: a battery or a loss whose derived energy or force overflows is
/// refused, naming the parameter given.
#[test]
fn derived_energy_and_force_that_overflow_name_the_parameter() {
    match diffdrive::battery::Battery::new(1e300, 1e10) {
        Err(diffdrive::Error::Invalid { name, .. }) => assert_eq!(name, "voltage"),
        other => panic!("{other:?}"),
    }
    match diffdrive::battery::RollingResistance::new(0.5, 1e308, 9.8) {
        Err(diffdrive::Error::Invalid { name, .. }) => assert_eq!(name, "mass"),
        other => panic!("{other:?}"),
    }
    match diffdrive::motor::WheelAssembly::new(0.01, 0.02, 1e300, 0.01, 1e10) {
        Err(diffdrive::Error::Invalid { name, .. }) => assert_eq!(name, "robot_mass"),
        other => panic!("{other:?}"),
    }
}
