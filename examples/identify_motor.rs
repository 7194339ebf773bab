// Identify a motor's k1 and k2 from a noisy, unevenly sampled log (notes §2), and
// calibrate a speed map f(d) with a dead band and saturation (notes §9 A2).
//
//     cargo run --example identify_motor

use diffdrive::identification::{calibrate_speed_map, identify_motor};
use diffdrive::motor::{DcMotor, DcMotorParams};
use diffdrive::{ExactStep, Input, State};

fn main() -> Result<(), diffdrive::Error> {
    // The "hardware": the illustrative soccer motor, logged at 1–2 ms with a
    // deterministic pseudo-noise of a few hundredths of a rad/s.
    let truth = DcMotor::new(DcMotorParams::illustrative_soccer())?.first_order();
    let (mut times, mut voltages, mut speeds) = (vec![0.0], vec![], vec![0.0]);
    for k in 0..499 {
        let voltage = if (k / 60) % 2 == 0 { 5.0 } else { -2.0 };
        let dt = 0.001 + 0.001 * ((k * 7919) % 13) as f64 / 13.0;
        let next = truth.exact_step(&State::<1>::new(speeds[k]), &Input::<1>::new(voltage), dt);
        voltages.push(voltage);
        times.push(times[k] + dt);
        speeds.push(next[0]);
    }
    voltages.push(0.0);
    for (k, w) in speeds.iter_mut().enumerate() {
        *w += 0.03 * (((k * 2_654_435_761) % 1000) as f64 / 500.0 - 1.0);
    }

    let fit = identify_motor(&times, &voltages, &speeds, false)?;
    println!("motor identification from {} samples", fit.samples);
    println!(
        "  k1 = {:8.3} ± {:.3} rad/s²/V   (true {:.3})",
        fit.k1.value,
        fit.k1.standard_error,
        truth.k1()
    );
    println!(
        "  k2 = {:8.3} ± {:.3} 1/s        (true {:.3})",
        fit.k2.value,
        fit.k2.standard_error,
        truth.k2()
    );
    println!(
        "  time constant {:.4} s, DC gain {:.3} rad/s/V, residual {:.4} rad/s",
        fit.time_constant.value, fit.dc_gain.value, fit.residual_rms
    );

    // A measured f(d): dead band below 8 %, saturation above 85 %.
    let duties: Vec<f64> = (0..=40).map(|i| -100.0 + 5.0 * i as f64).collect();
    let measured: Vec<f64> = duties
        .iter()
        .map(|&d: &f64| 0.35 * (d.abs() - 8.0).clamp(0.0, 77.0) * d.signum())
        .collect();
    let cal = calibrate_speed_map(&duties, &measured, 0.01)?;
    println!("speed map from {} duties", cal.duties.len());
    if let Some(band) = cal.dead_band {
        println!("  dead band {} % .. {} %", band.lower_duty, band.upper_duty);
    }
    if let Some(top) = cal.positive_saturation {
        println!("  saturates from {} % at {:.2} rad/s", top.duty, top.speed);
    }
    println!("  f⁻¹(10 rad/s) = {:.2} %", cal.speed_map.duty(10.0).duty);
    Ok(())
}
