//! Energy along a trajectory and battery life (notes §4 against the motor model).

use diffdrive::battery::{Battery, RollingResistance};
use diffdrive::dynamics::{Chassis, CoupledDrive, WheelDrive};
use diffdrive::energy::{
    battery_life, pwm_wheel_power, trajectory_energy, wheel_energy, wheel_power,
};
use diffdrive::integrate::rk4_step;
use diffdrive::lanes::{Gather, Real, SinCos, per_lane};
use diffdrive::motor::{DcMotor, DcMotorParams, WheelAssembly};
use diffdrive::pwm::PwmMotor;
use diffdrive::{Dynamics, Error, ExactStep, Input, State};

/// The notes' §4 example: 2 kg at 0.3 m/s, μ = 0.5, g = 9.8, a 5 V 1.5 Ah battery.
const MASS: f64 = 2.0;
const SPEED: f64 = 0.3;
const WHEEL_RADIUS: f64 = 0.03;

fn motor() -> DcMotor {
    DcMotor::new(DcMotorParams::illustrative_soccer()).unwrap()
}

fn lossless_drive() -> CoupledDrive {
    let wheel = WheelDrive::from_motor(
        &motor(),
        WheelAssembly::illustrative_soccer().wheel_inertia_without_robot(),
    )
    .unwrap();
    let chassis = Chassis::new(MASS, 0.004, WHEEL_RADIUS, 0.06).unwrap();
    CoupledDrive::new(chassis, wheel, wheel)
}

fn loss() -> RollingResistance {
    RollingResistance::new(0.5, MASS, 9.8).unwrap()
}

/// The coupled drive plus, per wheel, the rolling-resistance torque `μ m g r/2`
/// against the wheel's rotation (each wheel carries half the weight), and a sixth
/// state integrating the electrical power `Σ e i` as an independent energy reference.
struct LoadedRobot {
    drive: CoupledDrive,
    motor: DcMotor,
    load_torque: f64,
}

impl LoadedRobot {
    fn new() -> Self {
        let m = motor();
        Self {
            drive: lossless_drive(),
            motor: m,
            load_torque: 0.5 * loss().force() * WHEEL_RADIUS,
        }
    }

    /// The voltage that holds both wheels at `SPEED/r` against the load.
    fn balancing_voltage(&self) -> f64 {
        let current = self.load_torque / (self.motor.gear_ratio() * self.motor.torque_constant());
        current * self.motor.resistance() + self.motor.back_emf(SPEED / WHEEL_RADIUS)
    }

    /// RK4 at `dt` over `steps` from steady cruise, voltages `input(t)` per step.
    fn run(&self, dt: f64, steps: usize, input: impl Fn(f64) -> [f64; 2]) -> Run {
        let w = SPEED / WHEEL_RADIUS;
        let mut x = State::<6>::from_column_slice(&[0.0, 0.0, 0.0, w, w, 0.0]);
        let (mut times, mut states, mut inputs) = (vec![0.0], vec![five(&x)], vec![]);
        for k in 0..steps {
            let u = input(k as f64 * dt);
            x = rk4_step(self, &x, &Input::<2>::new(u[0], u[1]), dt);
            times.push((k + 1) as f64 * dt);
            states.push(five(&x));
            inputs.push(u);
        }
        (times, states, inputs, x[5])
    }
}

/// Times, states `(x, y, ψ, ω_r, ω_l)`, inputs and the RK4-integrated energy (J).
type Run = (Vec<f64>, Vec<[f64; 5]>, Vec<[f64; 2]>, f64);

fn five(x: &State<6>) -> [f64; 5] {
    [x[0], x[1], x[2], x[3], x[4]]
}

/// Scalar code, evaluated lane by lane ([`per_lane`]) so the model still rolls out.
impl Dynamics<6, 2> for LoadedRobot {
    type Params<'a, R: Real> = Gather<'a, LoadedRobot>;
    fn params<'a, R: Real>(g: &Gather<'a, Self>) -> Gather<'a, LoadedRobot> {
        *g
    }
    fn eval<R: Real>(g: &Gather<'_, Self>, x: &[R; 6], u: &[R; 2], _: &SinCos<R>) -> [R; 6] {
        per_lane(|l| {
            let xl = State::<6>::from_fn(|j, _| x[j].lane(l));
            let ul = Input::<2>::new(u[0].lane(l), u[1].lane(l));
            g.model(l).scalar_derivative(&xl, &ul).into()
        })
    }
}

impl LoadedRobot {
    fn scalar_derivative(&self, x: &State<6>, u: &Input<2>) -> State<6> {
        let base = self
            .drive
            .derivative(&State::<5>::from_column_slice(&five(x)), u);
        let m = self.drive.mass_matrix_inverse();
        let (tr, tl) = (
            -self.load_torque * x[3].signum(),
            -self.load_torque * x[4].signum(),
        );
        let power = u[0] * self.motor.current(u[0], x[3]) + u[1] * self.motor.current(u[1], x[4]);
        State::<6>::from_column_slice(&[
            base[0],
            base[1],
            base[2],
            base[3] + m[(0, 0)] * tr + m[(0, 1)] * tl,
            base[4] + m[(1, 0)] * tr + m[(1, 1)] * tl,
            power,
        ])
    }
}

#[test]
fn constant_speed_reproduces_the_notes_figure_and_the_motors_draw_more() {
    let robot = LoadedRobot::new();
    let e = robot.balancing_voltage();
    let (times, states, inputs, _) = robot.run(1e-3, 10_000, |_| [e, e]);
    let w = SPEED / WHEEL_RADIUS;
    assert!(
        states
            .iter()
            .all(|x| (x[3] - w).abs() < 1e-9 && (x[4] - w).abs() < 1e-9)
    );

    let m = motor();
    let energy =
        trajectory_energy(&m, &m, WHEEL_RADIUS, &loss(), &times, &states, &inputs).unwrap();
    assert!((energy.distance - SPEED * 10.0).abs() < 1e-9);
    // Rolling resistance alone: the notes' 2.94 W and 2.55 h.
    let battery = Battery::new(5.0, 1.5).unwrap();
    let life = energy.compare(&battery).unwrap();
    assert!((life.notes.mean_power - 2.94).abs() < 1e-9, "{life:?}");
    assert!((life.rolling_resistance.mean_power - 2.94).abs() < 1e-9);
    assert!((life.notes.hours - 2.55).abs() < 0.005);
    assert!((life.rolling_resistance.hours - 7.5 / 2.94).abs() < 1e-9);
    // The motors: per wheel i = τ/(k_g K_i), P = e i = i²R + K_s k_g ω i.
    let i = robot.load_torque / (m.gear_ratio() * m.torque_constant());
    let per_wheel = i * i * m.resistance() + m.back_emf(w) * i;
    assert!((life.electrical.mean_power - 2.0 * per_wheel).abs() < 1e-9);
    assert!((energy.copper_loss() / 10.0 - 2.0 * i * i * m.resistance()).abs() < 1e-9);
    assert!(life.electrical.mean_power > 1.8 * life.notes.mean_power);
    assert!((life.electrical.hours - 7.5 / (2.0 * per_wheel)).abs() < 1e-9);
    assert!((life.electrical.missions - 5.0 * 1.5 * 3600.0 / energy.drawn()).abs() < 1e-9);
}

/// The chassis model's own optional rolling resistance (force `μ M g` against `v`)
/// agrees with the per-wheel load above on a straight run: the same balancing
/// voltage holds the cruise, and the energy tool gives the same figures.
#[test]
fn the_chassis_rolling_resistance_force_gives_the_same_cruise() {
    let robot = LoadedRobot::new();
    let e = robot.balancing_voltage();
    let drive = lossless_drive().with_rolling_resistance(0.5, 9.8).unwrap();
    let w = SPEED / WHEEL_RADIUS;
    let (dt, steps) = (1e-3, 5_000);
    let mut x = State::<5>::from_column_slice(&[0.0, 0.0, 0.0, w, w]);
    let (mut times, mut states, mut inputs) = (vec![0.0], vec![[0.0, 0.0, 0.0, w, w]], vec![]);
    for k in 0..steps {
        x = rk4_step(&drive, &x, &Input::<2>::new(e, e), dt);
        times.push((k + 1) as f64 * dt);
        states.push([x[0], x[1], x[2], x[3], x[4]]);
        inputs.push([e, e]);
    }
    assert!((x[3] - w).abs() < 1e-9 && (x[4] - w).abs() < 1e-9, "{x:?}");
    let m = motor();
    let energy =
        trajectory_energy(&m, &m, WHEEL_RADIUS, &loss(), &times, &states, &inputs).unwrap();
    let life = energy.compare(&Battery::new(5.0, 1.5).unwrap()).unwrap();
    assert!((life.notes.mean_power - 2.94).abs() < 1e-9);
    assert!((life.notes.hours - 2.55).abs() < 0.005);
    assert!(life.electrical.mean_power > 1.8 * life.notes.mean_power);
}

/// Same mean voltage, but a 2 Hz, ±1.5 V swing: the distance and hence the notes'
/// figure and the rolling-resistance work barely move, while the copper loss of the
/// accelerating current makes the motors draw clearly more.
#[test]
fn a_varying_speed_profile_costs_more_than_the_constant_one() {
    let robot = LoadedRobot::new();
    let e = robot.balancing_voltage();
    let m = motor();
    let (dt, steps) = (1e-3, 10_000);
    let (t0, s0, u0, _) = robot.run(dt, steps, |_| [e, e]);
    let swing = |t: f64| {
        let v = e + 1.5 * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
        [v, v]
    };
    let (t1, s1, u1, reference) = robot.run(dt, steps, swing);
    let steady = trajectory_energy(&m, &m, WHEEL_RADIUS, &loss(), &t0, &s0, &u0).unwrap();
    let varying = trajectory_energy(&m, &m, WHEEL_RADIUS, &loss(), &t1, &s1, &u1).unwrap();
    assert!(s1.iter().all(|x| x[3] > 0.0 && x[4] > 0.0));
    // The trapezoid agrees with the RK4-integrated power.
    assert!(((varying.electrical() - reference) / reference).abs() < 1e-5);
    let distance_change = varying.distance / steady.distance - 1.0;
    let electrical_change = varying.drawn() / steady.drawn() - 1.0;
    assert!(distance_change.abs() < 5e-3, "{distance_change}");
    assert!(
        (varying.rolling_resistance / varying.distance - loss().force()).abs() < 1e-9,
        "rolling resistance costs μ m g per metre whatever the profile"
    );
    assert!(electrical_change > 0.05, "{electrical_change}");
    assert!(varying.copper_loss() > 1.15 * steady.copper_loss());
}

#[test]
fn wheel_energy_matches_the_closed_form_step_response_to_second_order() {
    let m = motor();
    let (e, duration) = (4.0, 0.5);
    // ∫ e i dt = (e/R)(e T − K_s k_g ∫ω dt), ∫ω dt = G e (T − (1 − exp(−k2 T))/k2).
    let k2 = m.decay_rate();
    let angle = m.dc_gain() * e * (duration - (1.0 - (-k2 * duration).exp()) / k2);
    let exact = e / m.resistance() * (e * duration - m.back_emf_per_speed() * angle);
    let error = |steps: usize| {
        let dt = duration / steps as f64;
        let times: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
        let mut speeds = vec![0.0];
        for k in 0..steps {
            let next = m.exact_step(&State::<1>::new(speeds[k]), &Input::<1>::new(e), dt);
            speeds.push(next[0]);
        }
        let energy = wheel_energy(&m, &times, &speeds, &vec![e; steps]).unwrap();
        assert!((energy.electrical - energy.copper_loss - energy.back_emf).abs() < 1e-12);
        (energy.electrical - exact) / exact
    };
    let (coarse, fine) = (error(250), error(500));
    assert!(fine.abs() < 1e-4, "{fine}");
    let order = (coarse / fine).log2();
    assert!((order - 2.0).abs() < 0.1, "order {order}");
}

#[test]
fn pulsed_current_heats_the_winding_more_than_the_averaged_voltage_says() {
    let m = motor();
    let drive = PwmMotor::new(m, 6.0).unwrap();
    let (duty, speed) = (40.0, 8.0);
    let pulsed = pwm_wheel_power(&drive, duty, speed).unwrap();
    let averaged_voltage = drive.driver().average_voltage(duty, speed).unwrap();
    let averaged = wheel_power(&m, averaged_voltage, speed);
    assert!((pulsed.current - averaged.current).abs() < 1e-12);
    assert!((pulsed.copper_loss / averaged.copper_loss - 100.0 / duty).abs() < 1e-9);
    assert!((pulsed.electrical - pulsed.copper_loss - pulsed.back_emf).abs() < 1e-12);
    // On for 40 %: the supply's 6 V times the on-current (6 − K_s k_g ω)/R.
    let on_current = (6.0 - m.back_emf(speed)) / m.resistance();
    assert!((pulsed.electrical - 0.4 * 6.0 * on_current).abs() < 1e-12);
    assert!(matches!(
        pwm_wheel_power(&drive, 120.0, 0.0),
        Err(Error::OutOfRange { name: "duty", .. })
    ));
}

#[test]
fn bad_series_are_rejected() {
    let m = motor();
    let t = [0.0, 0.1, 0.2];
    assert!(matches!(
        wheel_energy(&m, &t, &[0.0, 1.0, 2.0], &[1.0, 1.0, 1.0]),
        Err(Error::Shape {
            name: "voltages",
            ..
        })
    ));
    assert!(matches!(
        wheel_energy(&m, &[0.0, 0.2, 0.1], &[0.0, 1.0, 2.0], &[1.0, 1.0]),
        Err(Error::NotMonotone {
            name: "times",
            index: 2,
            ..
        })
    ));
    assert!(matches!(
        wheel_energy(&m, &t, &[0.0, f64::NAN, 2.0], &[1.0, 1.0]),
        Err(Error::NotFinite { name: "speeds", .. })
    ));
    assert!(matches!(
        trajectory_energy(&m, &m, 0.03, &loss(), &t, &[[0.0; 5]; 2], &[[0.0; 2]; 2]),
        Err(Error::Shape { name: "states", .. })
    ));
    let battery = Battery::new(5.0, 1.5).unwrap();
    assert!(matches!(
        battery_life(&battery, 0.0, 1.0),
        Err(Error::NotPositive {
            name: "mission_energy",
            ..
        })
    ));
}

mod energy_example {
    include!("../examples/energy.rs");
    #[test]
    fn example_runs() {
        main().unwrap();
    }
}

mod demo_example {
    include!("../examples/demo.rs");
    #[test]
    fn example_runs() {
        main().unwrap();
    }
}

/// Extreme but valid missions: the mean power `E/T` overflows, but the battery life,
/// `(battery energy / E)·T`, is still the right finite number (it once went through
/// `life_hours(E/T)`, which refused the infinite power).
#[test]
fn battery_life_of_extreme_missions_does_not_go_through_the_mean_power() {
    let battery = Battery::new(12.0, 2.0).unwrap();
    let joules = battery.energy_joules();
    for (energy, duration) in [(1e300, 1e-9), (100.0, 60.0)] {
        let life = battery_life(&battery, energy, duration).unwrap();
        let expected = joules / energy * duration / 3600.0;
        assert!(
            (life.hours - expected).abs() <= 1e-12 * expected,
            "{life:?}"
        );
        assert_eq!(life.missions, joules / energy);
    }
}
