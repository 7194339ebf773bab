// Energy of a mission (start, cruise, slow down) against the notes' battery figure
// (notes §4): rolling resistance alone versus what the motors draw.
//
//     cargo run --example energy

use diffdrive::battery::{Battery, RollingResistance};
use diffdrive::dynamics::{Chassis, CoupledDrive, WheelDrive};
use diffdrive::energy::trajectory_energy;
use diffdrive::integrate::rk4_step;
use diffdrive::motor::{DcMotor, DcMotorParams, WheelAssembly};
use diffdrive::{Input, State};

fn main() -> Result<(), diffdrive::Error> {
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer())?;
    let wheel = WheelDrive::from_motor(
        &motor,
        WheelAssembly::illustrative_soccer().wheel_inertia_without_robot(),
    )?;
    let (radius, mass, mu, gravity) = (0.03, 2.0, 0.5, 9.8); // the notes' robot, μ and g
    let chassis = Chassis::new(mass, 0.004, radius, 0.06)?;
    let drive = CoupledDrive::new(chassis, wheel, wheel).with_rolling_resistance(mu, gravity)?;
    let loss = RollingResistance::new(mu, mass, gravity)?;

    // 2 s at 5 V, 6 s at 3.45 V (about 0.3 m/s), 2 s at 2.5 V; 1 ms steps.
    let dt = 1e-3;
    let mut x = State::<5>::zeros();
    let (mut times, mut states, mut inputs) = (vec![0.0], vec![[0.0; 5]], vec![]);
    for k in 0..10_000 {
        let t = k as f64 * dt;
        let e = if t < 2.0 {
            5.0
        } else if t < 8.0 {
            3.45
        } else {
            2.5
        };
        x = rk4_step(&drive, &x, &Input::<2>::new(e, e), dt);
        times.push(t + dt);
        states.push([x[0], x[1], x[2], x[3], x[4]]);
        inputs.push([e, e]);
    }

    let energy = trajectory_energy(&motor, &motor, radius, &loss, &times, &states, &inputs)?;
    let life = energy.compare(&Battery::new(5.0, 1.5)?)?;
    println!(
        "mission: {:.2} m in {:.1} s (mean {:.3} m/s)",
        energy.distance,
        energy.duration,
        energy.distance / energy.duration
    );
    println!("{:<34} {:>8} {:>8}", "estimate", "power W", "life h");
    for (name, l) in [
        ("notes: mu m g v at the mean speed", life.notes),
        ("rolling resistance along the path", life.rolling_resistance),
        ("motors' electrical draw", life.electrical),
    ] {
        println!("{name:<34} {:>8.3} {:>8.3}", l.mean_power, l.hours);
    }
    println!(
        "copper loss {:.1} J of {:.1} J drawn",
        energy.copper_loss(),
        energy.drawn()
    );
    Ok(())
}
