// Energy of a mission (start, cruise, slow down) against the notes' battery figure
// (notes §4): rolling resistance alone versus what the motors draw.
//
//     cargo run --example energy

use diffdrive::battery::{Battery, RollingResistance};
use diffdrive::dynamics::{Chassis, CoupledDrive, WheelDrive};
use diffdrive::energy::trajectory_energy;
use diffdrive::integrate::rk4_step;
use diffdrive::motor::{DcMotor, DcMotorParams, WheelAssembly};
use diffdrive::{Dynamics, Input, State};

/// The coupled drive with each wheel loaded by the rolling-resistance torque
/// `μ m g r / 2` against its rotation.
struct Rolling {
    drive: CoupledDrive,
    load_torque: f64,
}

impl Dynamics<5, 2> for Rolling {
    fn derivative(&self, x: &State<5>, u: &Input<2>) -> State<5> {
        let mut dx = self.drive.derivative(x, u);
        let m = self.drive.mass_matrix_inverse();
        let (tr, tl) = (
            -self.load_torque * x[3].signum(),
            -self.load_torque * x[4].signum(),
        );
        dx[3] += m[(0, 0)] * tr + m[(0, 1)] * tl;
        dx[4] += m[(1, 0)] * tr + m[(1, 1)] * tl;
        dx
    }
}

fn main() -> Result<(), diffdrive::Error> {
    let motor = DcMotor::new(DcMotorParams::illustrative_soccer())?;
    let (kg, ki, ks, r_a) = (
        motor.gear_ratio(),
        motor.torque_constant(),
        motor.speed_constant(),
        motor.resistance(),
    );
    let wheel = WheelDrive::new(
        WheelAssembly::illustrative_soccer().wheel_inertia_without_robot()
            + kg * kg * motor.rotor_inertia(),
        kg * ki / r_a,
        kg * kg * ki * ks / r_a,
    )?;
    let (radius, mass) = (0.03, 2.0);
    let loss = RollingResistance::new(0.5, mass, 9.8)?; // the notes' μ = 0.5, g = 9.8
    let robot = Rolling {
        drive: CoupledDrive::new(Chassis::new(mass, 0.004, radius, 0.06)?, wheel, wheel),
        load_torque: 0.5 * loss.force() * radius,
    };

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
        x = rk4_step(&robot, &x, &Input::<2>::new(e, e), dt);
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
