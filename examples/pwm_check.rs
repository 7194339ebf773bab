// Does a switched PWM signal drive the motor like its average (notes §3)? Compare
// them, report ripple and error, and find the largest switching period T2 that keeps
// the error under 0.05 rad/s.
//
//     cargo run --example pwm_check

use diffdrive::motor::{DcMotor, DcMotorParams};
use diffdrive::pwm::{PwmMotor, SwitchedPwm};
use diffdrive::pwm_check::{check_pwm, largest_switching_period};

fn main() -> Result<(), diffdrive::Error> {
    // A little viscous friction, so the steady state keeps a ripple.
    let params = DcMotorParams::illustrative_soccer().with_viscous_friction(2e-3);
    let drive = PwmMotor::new(DcMotor::new(params)?, 6.0)?;
    let command_period = 0.02;
    let duties: Vec<f64> = (0..20).map(|k| if k < 12 { 60.0 } else { -20.0 }).collect();

    for pulses in [2, 8, 32] {
        let waveform = SwitchedPwm::new(command_period, command_period / pulses as f64)?;
        let check = check_pwm(&drive, &waveform, 0.0, &duties)?;
        println!(
            "T2 = {:7.3} ms: max error {:.4} rad/s at t = {:.4} s, steady ripple {:.4} rad/s",
            1e3 * check.switching_period,
            check.max_error,
            check.max_error_time,
            check.steady_ripple
        );
    }
    let best = largest_switching_period(&drive, command_period, 0.0, &duties, 0.05)?;
    println!(
        "largest T2 with error <= 0.05 rad/s: {:.4} ms ({} pulses per command), error {:.4}",
        1e3 * best.switching_period,
        (command_period / best.switching_period).round(),
        best.max_error
    );
    Ok(())
}
