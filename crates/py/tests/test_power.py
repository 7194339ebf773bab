"""The inductive motor and the battery under load, against references written here:
SciPy's ``solve_ivp`` on the equations typed in again, the switched RL circuit
iterated period by period, and the notes' 2.55 h."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import diffdrive

MOTOR = diffdrive.DcMotor.illustrative_soccer()


def constants(m: diffdrive.DcMotor) -> tuple[float, float, float, float, float]:
    """(R, K_e, K_t, J, β) at the output shaft."""
    return (
        m.resistance,
        m.speed_constant * m.gear_ratio,
        m.torque_constant * m.gear_ratio,
        m.total_inertia,
        m.viscous_friction,
    )


def circuit(m: diffdrive.DcMotor, inductance: float, voltage: float):  # noqa: ANN201
    r, ke, kt, j, beta = constants(m)

    def f(_t: float, x: np.ndarray) -> list[float]:
        return [(voltage - r * x[0] - ke * x[1]) / inductance, (kt * x[0] - beta * x[1]) / j]

    return f


@pytest.mark.parametrize("inductance", [1e-4, 2e-3, 0.2])
def test_inductive_rollout_matches_solve_ivp_under_exact_and_rk4(inductance: float) -> None:
    model = diffdrive.InductiveMotor(motor=MOTOR, inductance=inductance)
    dt, steps, volts = 1e-3, 60, 6.0
    reference = solve_ivp(
        circuit(MOTOR, inductance, volts), (0, dt * steps), [0.0, 0.0], method="Radau",
        rtol=1e-11, atol=1e-12, t_eval=dt * np.arange(steps + 1),
    ).y.T
    control = np.full((1, steps, 1), volts)
    exact = diffdrive.rollout(model, [0.0, 0.0], control, dt, method="exact")[0]
    np.testing.assert_allclose(exact, reference, rtol=1e-7, atol=1e-9)
    if dt < model.rk4_stability_limit:
        rk4 = diffdrive.rollout(model, [0.0, 0.0], control, dt)[0]
        np.testing.assert_allclose(rk4, reference, rtol=2e-2, atol=1e-2)
    else:
        # Past the electrical pole's limit RK4 is refused, naming the step.
        with pytest.raises(diffdrive.ParameterError, match="dt"):
            diffdrive.rollout(model, [0.0, 0.0], control, dt)


def test_first_order_limit_and_the_rk4_step_it_costs() -> None:
    for inductance in (1e-4, 1e-5):
        model = diffdrive.InductiveMotor(motor=MOTOR, inductance=inductance)
        eps = model.time_constant_ratio
        assert eps == pytest.approx(inductance / MOTOR.resistance / MOTOR.time_constant)
        # The step response tends to eq. (8)'s, the gap about eps of the final speed.
        times = np.concatenate(
            [np.linspace(0, 20 * model.electrical_time_constant, 400)[1:],
             np.linspace(0, 5 * MOTOR.time_constant, 400)[1:]]
        )
        gap = max(
            abs(model.step_response(voltage=6.0, time=t)[1] - MOTOR.step_response(voltage=6.0, time=t))
            for t in times
        )
        assert gap / (6.0 * MOTOR.dc_gain) == pytest.approx(eps, rel=0.15)
        # And RK4 needs a step about eps times the first-order model's.
        ratio = model.rk4_stability_limit / MOTOR.rk4_stability_limit
        assert ratio == pytest.approx(eps, rel=0.02)
        assert model.stiffness_ratio == pytest.approx(1 / eps, rel=0.02)


def test_ripple_matches_the_switched_circuit_iterated_to_its_periodic_state() -> None:
    inductance = 1e-4
    model = diffdrive.InductiveMotor(motor=MOTOR, inductance=inductance)
    r = MOTOR.resistance
    tau = inductance / r
    speed, vs = 10.0, 7.2
    back_emf = MOTOR.back_emf_per_speed * speed
    for duty, period in [(50.0, 5e-5), (30.0, 2e-4), (-70.0, 1e-5)]:
        got = model.pwm_ripple(supply_voltage=vs, duty=duty, speed=speed, switching_period=period)
        # Each phase relaxes toward its own steady current; iterate from 0 A.
        frac, v_on = abs(duty) / 100, math.copysign(vs, duty)
        i = 0.0
        for _ in range(int(60 * tau / period) + 10):
            i_on_end = (v_on - back_emf) / r + (i - (v_on - back_emf) / r) * math.exp(-frac * period / tau)
            i = -back_emf / r + (i_on_end + back_emf / r) * math.exp(-(1 - frac) * period / tau)
        assert got.end_of_on == pytest.approx(i_on_end, abs=1e-10)
        assert got.end_of_off == pytest.approx(i, abs=1e-10)
        assert got.peak_to_peak == pytest.approx(abs(i_on_end - i), abs=1e-10)
        assert got.mean == pytest.approx((duty / 100 * vs - back_emf) / r, abs=1e-12)


def test_zero_resistance_battery_gives_the_notes_2_55_hours() -> None:
    battery = diffdrive.LoadedBattery.flat(voltage=5.0, capacity_amp_hours=1.5)
    hours = battery.life_hours_at_power(2.94)
    assert hours == pytest.approx(2.55, abs=0.005)
    assert hours == pytest.approx(diffdrive.Battery(voltage=5.0, capacity_amp_hours=1.5).life_hours(2.94), rel=1e-12)


def test_constant_power_life_matches_a_solve_ivp_discharge_with_a_cutoff_event() -> None:
    battery = diffdrive.LoadedBattery.illustrative_two_cell()
    rb, q = battery.internal_resistance, battery.capacity_amp_hours
    power, cutoff = 15.0, 6.5

    def current(s: float) -> float:
        v = float(battery.open_circuit_voltage(s))
        return (v - math.sqrt(v * v - 4 * rb * power)) / (2 * rb)

    def rate(_t: float, s: np.ndarray) -> list[float]:
        return [-current(float(s[0])) / (3600 * q)]

    def below(_t: float, s: np.ndarray) -> float:
        return float(battery.terminal_voltage(float(s[0]), current(float(s[0])))) - cutoff

    below.terminal = True  # type: ignore[attr-defined]
    solution = solve_ivp(rate, (0, 1e6), [1.0], events=below, rtol=1e-10, atol=1e-12, max_step=20.0)
    reference = solution.t_events[0][0] / 3600
    assert battery.life_hours_at_power(power, cutoff) == pytest.approx(reference, rel=1e-5)


def test_pwm_supply_solves_the_sag_and_names_bad_loads() -> None:
    battery = diffdrive.LoadedBattery.illustrative_two_cell()
    loads = [(MOTOR, 80.0, 12.0), (MOTOR, -40.0, -3.0)]
    supply = battery.pwm_supply(0.4, loads)
    # Residual of V_s = V_oc - R_b Σ (|d| V_s - d e)/R, written here.
    current = sum(
        (abs(d) / 100 * supply.supply_voltage - d / 100 * MOTOR.back_emf_per_speed * w) / MOTOR.resistance
        for _, d, w in loads
    )
    assert supply.supply_voltage == pytest.approx(
        float(battery.open_circuit_voltage(0.4)) - battery.internal_resistance * current, abs=1e-12
    )
    assert supply.current == pytest.approx(current, abs=1e-12)
    with pytest.raises(TypeError, match="loads"):
        battery.pwm_supply(0.4, [(1.0, 2.0)])  # type: ignore[list-item]
    with pytest.raises(diffdrive.ParameterError, match="duty"):
        battery.pwm_supply(0.4, [(MOTOR, 120.0, 0.0)])
    with pytest.raises(diffdrive.ParameterError, match="inductance"):
        diffdrive.InductiveMotor(motor=MOTOR, inductance=0.0)
    with pytest.raises(diffdrive.ParameterError, match="voltage"):
        diffdrive.OcvCurve(soc=[0.0, 0.5, 1.0], voltage=[3.0, 3.6, 3.5])


def test_battery_drive_rollout_matches_solve_ivp_of_the_sagging_circuit() -> None:
    battery = diffdrive.LoadedBattery(
        ocv=diffdrive.OcvCurve(soc=[0.0, 0.5, 1.0], voltage=[6.0, 7.0, 8.4]),
        capacity_amp_hours=0.002, internal_resistance=0.4,
    )
    chassis = diffdrive.Chassis(mass=1.5, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06)
    model = diffdrive.BatteryPwmDrive(chassis=chassis, right_motor=MOTOR, hub_and_wheel_inertia=2e-6, battery=battery)
    drive = model.drive
    wheel = drive.right
    r, b, m_, jz = chassis.wheel_radius, chassis.half_track, chassis.mass, chassis.yaw_inertia
    big_a = r**2 * (m_ / 4 + jz / (4 * b**2))
    big_b = r**2 * (m_ / 4 - jz / (4 * b**2))
    mass = np.array([[wheel.effective_inertia + big_a, big_b], [big_b, wheel.effective_inertia + big_a]])
    ke, rm, q, rb = MOTOR.back_emf_per_speed, MOTOR.resistance, 0.002, 0.4
    duties = np.array([90.0, 60.0])

    def f(_t: float, x: np.ndarray) -> list[float]:
        d = duties / 100
        emf = ke * x[3:5]
        ocv = float(np.interp(min(max(x[5], 0.0), 1.0), [0.0, 0.5, 1.0], [6.0, 7.0, 8.4]))
        vs = (ocv + rb * np.sum(d * emf) / rm) / (1 + rb * np.sum(np.abs(d)) / rm)
        current = np.sum(np.abs(d) * vs - d * emf) / rm
        e = vs * d + emf * (1 - np.abs(d))  # the notes' f(d, omega) at V_s
        torque = wheel.voltage_gain * e - wheel.damping * x[3:5]
        wdot = np.linalg.solve(mass, torque)
        v, w = r * (x[3] + x[4]) / 2, r * (x[3] - x[4]) / (2 * b)
        return [v * math.cos(x[2]), v * math.sin(x[2]), w, wdot[0], wdot[1], -current / (3600 * q)]

    dt, steps = 1e-3, 400
    x0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.9]
    reference = solve_ivp(f, (0, dt * steps), x0, rtol=1e-10, atol=1e-12, t_eval=dt * np.arange(steps + 1)).y.T
    got = diffdrive.rollout(model, x0, np.broadcast_to(duties, (1, steps, 2)), dt)[0]
    np.testing.assert_allclose(got, reference, rtol=1e-6, atol=1e-8)
    assert got[-1, 5] < 0.89, "the run draws a visible share of the tiny battery"
    supply = model.supply(got[-1], duties)
    assert supply.supply_voltage < float(battery.open_circuit_voltage(got[-1, 5]))


def test_drain_reports_brown_out_and_three_lives() -> None:
    battery = diffdrive.LoadedBattery.flat(voltage=7.2, capacity_amp_hours=1.5, internal_resistance=0.5)
    n = 101
    times = 0.01 * np.arange(n)
    speeds = np.zeros((n, 2))
    duties = np.repeat(np.arange(n - 1, dtype=float)[:, None], 2, axis=1)
    drain = battery.drain(MOTOR, MOTOR, times, speeds, duties, brown_out_voltage=6.1)
    # At stall V_s = V_oc / (1 + 2 R_b d / R): below 6.1 V from d > (7.2/6.1 - 1) R / (2 R_b).
    critical = 100 * (7.2 / 6.1 - 1) * MOTOR.resistance / (2 * 0.5)
    assert drain.brown_out_index == math.ceil(critical)
    assert drain.brown_out_time == pytest.approx(times[math.ceil(critical)])
    assert drain.soc.shape == (n,) and drain.supply_start.shape == (n - 1,)
    life = drain.life(diffdrive.Battery(voltage=7.2, capacity_amp_hours=1.5))
    assert life.charge > 0 and life.constant_power > 0 and life.stiff_supply > 0
    with pytest.raises(ValueError, match="speeds"):
        battery.drain(MOTOR, MOTOR, times, speeds[:, :1], duties)
