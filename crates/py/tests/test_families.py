"""Every model family against the notes' closed forms (as corrected) and worked examples."""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
import pytest
from conftest import w2_model

import diffdrive

MOTOR = dict(
    resistance=2.0,
    torque_constant=0.01,
    speed_constant=0.012,
    gear_ratio=19.0,
    rotor_inertia=1e-6,
    load_inertia=4e-4,
)


def motor(**overrides: float) -> diffdrive.DcMotor:
    return diffdrive.DcMotor(**{**MOTOR, **overrides})


# --- motor (notes §2) ---------------------------------------------------


def test_motor_constants_follow_eq_6_and_8() -> None:
    m = motor(viscous_friction=1e-4)
    j = MOTOR["load_inertia"] + MOTOR["gear_ratio"] ** 2 * MOTOR["rotor_inertia"]
    k1 = MOTOR["gear_ratio"] * MOTOR["torque_constant"] / (MOTOR["resistance"] * j)
    k2 = MOTOR["gear_ratio"] ** 2 * MOTOR["torque_constant"] * MOTOR["speed_constant"] / (MOTOR["resistance"] * j)
    assert m.total_inertia == pytest.approx(j, rel=1e-15)
    assert (m.k1, m.k2) == pytest.approx((k1, k2), rel=1e-14)
    assert m.decay_rate == pytest.approx(k2 + 1e-4 / j, rel=1e-14)
    assert m.time_constant == pytest.approx(1 / m.decay_rate)
    assert m.transfer_function() == ([pytest.approx(k1)], [1.0, pytest.approx(m.decay_rate)])
    ideal = motor()
    assert ideal.dc_gain == pytest.approx(1 / (MOTOR["gear_ratio"] * MOTOR["speed_constant"]), rel=1e-14)
    assert ideal.stall_torque(6.0) == pytest.approx(19 * 0.01 * 6 / 2)
    assert ideal.stall_current(6.0) == pytest.approx(3.0)
    assert ideal.back_emf(10.0) == pytest.approx(0.012 * 19 * 10)
    # The torque-speed line falls from the stall torque to zero at the no-load speed.
    assert ideal.torque_at_speed(6.0, ideal.no_load_speed(6.0)) == pytest.approx(0.0, abs=1e-15)
    assert ideal.current(6.0, 0.0) == ideal.stall_current(6.0)


def test_motor_step_response_is_the_closed_form_and_broadcasts() -> None:
    m = motor()
    t = np.linspace(0.0, 0.5, 11)[:, None]
    e = np.array([1.0, 6.0, -3.0])
    got = m.step_response(voltage=e, time=t, initial_speed=2.0)
    a = np.exp(-m.k2 * t)
    np.testing.assert_allclose(got, a * 2.0 + m.k1 / m.k2 * (1 - a) * e, rtol=1e-13, atol=1e-13)
    assert got.shape == (11, 3)
    assert isinstance(m.step_response(voltage=6.0, time=0.1), float)
    with pytest.raises(diffdrive.ParameterError, match="`time` = -1 must be >= 0"):
        m.step_response(voltage=6.0, time=-1.0)
    with pytest.raises(diffdrive.ParameterError, match="`time` = NaN"):
        m.first_order().step_response(voltage=6.0, time=np.array([0.1, np.nan]))
    a_dt, b_dt = m.zoh_coefficients(0.01)
    assert a_dt == pytest.approx(math.exp(-m.k2 * 0.01)) and b_dt == pytest.approx(m.k1 / m.k2 * (1 - a_dt))
    # The exact rollout is the ZOH recursion; RK4 agrees to its order.
    u = np.full((1, 50, 1), 6.0)
    exact = diffdrive.rollout(m, [0.0], u, 0.01, method="exact")[0, :, 0]
    np.testing.assert_allclose(exact, m.step_response(voltage=6.0, time=np.arange(51) * 0.01), rtol=1e-12)
    rk4 = diffdrive.rollout(m, [0.0], u, 0.01)[0, :, 0]
    assert np.max(np.abs(rk4 - exact)) < 1e-3 * np.max(exact)


def test_rk4_stability_limit_is_named() -> None:
    m = motor()
    assert m.rk4_stability_limit == pytest.approx(2.785293563405282 / m.k2)
    assert m.check_rk4_step(0.5 * m.rk4_stability_limit) == 0.5 * m.rk4_stability_limit
    with pytest.raises(diffdrive.ParameterError, match=r"past the stability limit .* of rk4"):
        m.check_rk4_step(2 * m.rk4_stability_limit)


def test_motor_parameters_are_validated() -> None:
    with pytest.raises(diffdrive.ParameterError, match="`gear_ratio` = NaN"):
        motor(gear_ratio=math.nan)
    with pytest.raises(diffdrive.ParameterError, match="`rotor_inertia` = -1 must be >= 0"):
        motor(rotor_inertia=-1.0)
    with pytest.raises(diffdrive.ParameterError, match="`load_inertia`"):
        motor(rotor_inertia=0.0, load_inertia=0.0)
    with pytest.raises(diffdrive.ParameterError, match="`k2` = 0 must be > 0"):
        diffdrive.FirstOrderMotor(k1=1.0, k2=0.0)


def test_first_order_motor_matches_the_physical_one() -> None:
    m = motor()
    f = m.first_order()
    assert (f.k1, f.k2) == (m.k1, m.k2)
    t = np.linspace(0, 0.3, 7)
    np.testing.assert_allclose(f.step_response(voltage=5.0, time=t), m.step_response(voltage=5.0, time=t), rtol=1e-15)


def test_current_driven_motor_is_a_ramp_without_friction() -> None:
    m = motor()
    c = m.current_driven()
    j = MOTOR["load_inertia"] + MOTOR["gear_ratio"] ** 2 * MOTOR["rotor_inertia"]
    gain = MOTOR["gear_ratio"] * MOTOR["torque_constant"] / j  # k_g K_i / J
    assert c == diffdrive.CurrentDrivenMotor(current_gain=c.current_gain)
    assert c.current_gain == pytest.approx(gain, rel=1e-15) and c.friction_rate == 0.0
    t = np.linspace(0.0, 2.0, 9)[:, None]
    i = np.array([0.5, -0.2, 0.0])
    got = c.step_response(current=i, time=t, initial_speed=3.0)
    np.testing.assert_allclose(got, 3.0 + gain * i * t, rtol=1e-14, atol=1e-12)
    assert got.shape == (9, 3) and isinstance(c.step_response(current=0.5, time=0.1), float)
    # An integrator is integrated exactly by RK4 and the closed-form step alike.
    assert c.step((3.0,), (0.5,), 0.4)[0] == pytest.approx(3.0 + gain * 0.5 * 0.4, rel=1e-14)
    assert c.step((3.0,), (0.5,), 0.4, method="exact")[0] == pytest.approx(3.0 + gain * 0.2, rel=1e-14)
    assert c.rk4_stability_limit == math.inf and c.check_rk4_step(1e3) == 1e3
    assert c.zoh_coefficients(0.01) == (1.0, pytest.approx(gain * 0.01, rel=1e-15))
    u = np.full((1, 20, 1), 0.5)
    exact = diffdrive.rollout(c, [3.0], u, 0.05, method="exact")[0, :, 0]
    np.testing.assert_allclose(exact, 3.0 + gain * 0.5 * 0.05 * np.arange(21), rtol=1e-13)
    with pytest.raises(diffdrive.ParameterError, match="`time` = -0.5 must be >= 0"):
        c.step_response(current=1.0, time=-0.5)


def test_current_driven_motor_with_friction_is_the_exponential() -> None:
    beta = 2e-4
    m = motor(viscous_friction=beta)
    j = m.total_inertia
    c = m.current_driven()
    assert c.friction_rate == pytest.approx(beta / j, rel=1e-15)
    gain, rate, i, w0 = c.current_gain, c.friction_rate, 0.3, -1.0
    t = np.linspace(0.0, 5.0 / rate, 11)
    steady = gain * i / rate
    np.testing.assert_allclose(
        c.step_response(current=i, time=t, initial_speed=w0), steady + (w0 - steady) * np.exp(-rate * t), rtol=1e-13
    )
    # The current of Kirchhoff's law gives the voltage-driven derivative (eq. (8)).
    e, w = 6.0, 12.0
    assert c.derivative((w,), (m.current(e, w),))[0] == pytest.approx(m.derivative((w,), (e,))[0], rel=1e-12)
    assert c.rk4_stability_limit == pytest.approx(2.785293563405282 / rate)
    with pytest.raises(diffdrive.ParameterError, match="past the stability limit"):
        c.check_rk4_step(2 * c.rk4_stability_limit)


def test_current_driven_motor_parameters_are_validated() -> None:
    with pytest.raises(diffdrive.ParameterError, match="`current_gain` = 0 must be > 0"):
        diffdrive.CurrentDrivenMotor(current_gain=0.0)
    with pytest.raises(diffdrive.ParameterError, match="`current_gain` = NaN"):
        diffdrive.CurrentDrivenMotor(current_gain=math.nan)
    with pytest.raises(diffdrive.ParameterError, match="`friction_rate` = -1 must be >= 0"):
        diffdrive.CurrentDrivenMotor(current_gain=1.0, friction_rate=-1.0)
    with pytest.raises(diffdrive.ParameterError, match="`friction_rate` = inf"):
        diffdrive.CurrentDrivenMotor(current_gain=1.0, friction_rate=math.inf)
    c = diffdrive.CurrentDrivenMotor(current_gain=400.0, friction_rate=2.0)
    assert eval(repr(c), {"CurrentDrivenMotor": diffdrive.CurrentDrivenMotor}) == c


def test_wheel_assembly_inertia() -> None:
    w = diffdrive.WheelAssembly(hub_mass=0.01, wheel_mass=0.02, robot_mass=1.0, inner_radius=0.01, outer_radius=0.03)
    hub, wheel, robot = 0.01 * 0.01**2 / 2, 0.02 * (0.01**2 + 0.03**2) / 2, 1.0 * 0.03**2 / 2
    assert (w.hub_inertia, w.wheel_inertia, w.robot_inertia) == pytest.approx((hub, wheel, robot), rel=1e-14)
    assert w.load_inertia == pytest.approx(hub + wheel + robot, rel=1e-14)
    assert w.wheel_inertia_without_robot == pytest.approx(hub + wheel, rel=1e-14)
    assert diffdrive.WheelAssembly.illustrative_soccer().load_inertia == pytest.approx(4.605e-4)


# --- PWM (notes §3) -------------------------------------------------------


def test_pwm_average_and_round_trip_on_both_branches() -> None:
    driver = diffdrive.PwmDriver(supply_voltage=6.0, back_emf_per_speed=0.2)
    speed = 10.0  # e_emf = 2 V
    duty = np.array([-80.0, -10.0, 0.0, 30.0, 100.0])
    np.testing.assert_allclose(
        driver.average_voltage(duty, speed), 6.0 * duty / 100 + 2.0 * (1 - np.abs(duty) / 100), rtol=1e-15
    )
    # e > e_emf (d > 0) and e < e_emf (the branch the notes get wrong: d < 0).
    voltages = np.array([5.0, 2.5, 1.0, -4.0])
    d, saturated = driver.duty_cycle(voltages, speed)
    assert saturated.dtype == np.bool_ and not saturated.any()
    assert (d[:2] > 0).all() and (d[2:] < 0).all()
    np.testing.assert_allclose(driver.average_voltage(d, speed), voltages, rtol=1e-14)
    assert driver.duty_cycle(2.0, speed) == (0.0, False)


def test_pwm_saturation_is_flagged_and_strict_raises() -> None:
    driver = diffdrive.PwmDriver.for_motor(motor(), supply_voltage=6.0)
    assert driver.duty_cycle(7.0, 0.0) == (100.0, True)
    assert driver.duty_cycle(-7.0, 0.0) == (-100.0, True)
    with pytest.raises(diffdrive.SaturationError, match="requested `voltage` = 7 is beyond the achievable limit"):
        driver.duty_cycle_strict(7.0, 0.0)
    assert issubclass(diffdrive.SaturationError, ValueError)
    lo, hi = driver.achievable_voltage_range(0.0)
    assert (lo, hi) == (-6.0, 6.0)
    with pytest.raises(diffdrive.ParameterError, match="`duty` = 150 must lie in"):
        driver.average_voltage(150.0, 0.0)


def test_pwm_batch_counts_requests_beyond_the_achievable_range() -> None:
    supply, k = 6.0, 0.2
    driver = diffdrive.PwmDriver(supply_voltage=supply, back_emf_per_speed=k)
    rng = np.random.default_rng(3)
    # Voltages over ±2 V_s and speeds whose back-EMF reaches ±10 V (past the supply).
    voltage = rng.uniform(-12.0, 12.0, (40, 25))
    voltage[0, :5] = 0.0  # always reachable: the first saturation is not at index 0
    speed = rng.uniform(-50.0, 50.0, (1, 25))
    # Out of reach, from f(d, omega) over d in [-100, 100]: outside
    # [min(-V_s, e_emf), max(V_s, e_emf)].
    e_emf = k * speed
    beyond = (voltage > np.maximum(supply, e_emf)) | (voltage < np.minimum(-supply, e_emf))
    assert 100 < beyond.sum() < beyond.size - 100
    duty, saturated, report = driver.duty_cycles(voltage, speed)
    assert duty.shape == saturated.shape == (40, 25) and saturated.dtype == np.bool_
    np.testing.assert_array_equal(saturated, beyond)
    assert report.saturated == int(beyond.sum())
    assert report.first_saturated == int(np.flatnonzero(beyond)[0]) >= 5
    assert bool(report) and repr(report) == (
        f"SaturationReport(saturated={report.saturated}, first_saturated={report.first_saturated})"
    )
    # The batch is the element-wise duty_cycle, and reachable requests are met exactly.
    plain, flags = driver.duty_cycle(voltage, speed)
    np.testing.assert_array_equal(plain, duty)
    np.testing.assert_array_equal(flags, saturated)
    reached = np.broadcast_to(driver.average_voltage(duty, speed), voltage.shape)
    np.testing.assert_allclose(reached[~beyond], voltage[~beyond], rtol=0, atol=1e-12)


def test_pwm_batch_report_for_scalars_and_no_saturation() -> None:
    driver = diffdrive.PwmDriver(supply_voltage=6.0, back_emf_per_speed=0.2)
    duty, saturated, report = driver.duty_cycles(7.0, 0.0)
    assert (duty, saturated) == (100.0, True)
    assert (report.saturated, report.first_saturated) == (1, 0)
    _, flags, none = driver.duty_cycles([1.0, -2.0, 5.9], 0.0)
    assert not flags.any() and not none
    assert (none.saturated, none.first_saturated) == (0, None)
    assert none == driver.duty_cycles(np.zeros(4), 1.0)[2] and hash(none) == hash(none)
    _, _, third = driver.duty_cycles([1.0, 2.0, 7.0, -8.0], 0.0)
    assert (third.saturated, third.first_saturated) == (2, 2)
    with pytest.raises(diffdrive.ParameterError, match="`voltage` = NaN"):
        driver.duty_cycles([1.0, np.nan], 0.0)
    with pytest.raises(ValueError, match="cannot be broadcast"):
        driver.duty_cycles(np.zeros(3), np.zeros(2))
    with pytest.raises(TypeError, match="cannot create|No constructor"):
        diffdrive.SaturationReport()  # type: ignore[call-arg]


def test_orbit_guidance_shows_the_gains_it_was_built_from() -> None:
    law = diffdrive.OrbitGuidance(center=(1.0, -2.0), radius=3.0, speed=0.4, convergence_gain=1.7,
                                  heading_gain=2.3, direction="clockwise")
    assert (law.convergence_gain, law.heading_gain) == (1.7, 2.3)
    assert "convergence_gain=1.7, heading_gain=2.3" in repr(law)


def test_switched_waveform_converges_to_the_averaged_model() -> None:
    drive = diffdrive.PwmMotor(motor=motor(viscous_friction=2e-4), supply_voltage=6.0)
    duties = [30.0, 70.0, -20.0, 50.0]
    averaged = diffdrive.SwitchedPwm(command_period=0.01, switching_period=0.01).averaged_response(drive, 0.0, duties)
    errors = []
    for pulses in (10, 20, 40):
        pwm = diffdrive.SwitchedPwm(command_period=0.01, switching_period=0.01 / pulses)
        switched = pwm.switched_response(drive, 0.0, duties)
        assert switched.shape == (5,)
        errors.append(np.max(np.abs(switched - averaged)))
    assert errors[0] > errors[1] > errors[2]
    assert 1.6 < errors[0] / errors[1] < 2.4
    edges = diffdrive.SwitchedPwm(command_period=0.01, switching_period=0.001).switched_edges(drive, 0.0, duties)
    assert edges.shape[1] == 2 and np.all(np.diff(edges[:, 0]) >= 0)
    assert drive.steady_speed(100.0) > drive.steady_speed(50.0) > 0


# --- battery (notes §4) ----------------------------------------------------


def test_battery_worked_example_of_the_notes() -> None:
    loss = diffdrive.RollingResistance(rolling_resistance=0.5, mass=2.0, gravity=9.8)
    battery = diffdrive.Battery(voltage=5.0, capacity_amp_hours=1.5)
    power = loss.power(0.3)
    assert power == pytest.approx(2.94, rel=1e-14)
    assert battery.life_hours(power) == pytest.approx(7.5 / 2.94, rel=1e-14)
    assert round(battery.life_hours(power), 2) == 2.55
    np.testing.assert_allclose(battery.life_hours(np.array([1.0, 2.0])), [7.5, 3.75])
    times = np.linspace(0.0, 10.0, 101)
    assert loss.profile_energy(times, np.full(101, 0.3)) == pytest.approx(29.4, rel=1e-12)
    assert battery.life_hours_for_profile(loss, times, np.full(101, 0.3)) == pytest.approx(7.5 / 2.94, rel=1e-12)
    assert diffdrive.energy_of_power_profile([0.0, 1.0, 3.0], [2.0, 2.0, 4.0]) == pytest.approx(8.0)
    with pytest.raises(diffdrive.ParameterError, match="`power_watts` = 0 must be > 0"):
        battery.life_hours(0.0)
    with pytest.raises(ValueError, match="`times`"):
        diffdrive.energy_of_power_profile([0.0, 0.0], [1.0, 1.0])


# --- rigid-body dynamics (notes §5) ----------------------------------------


def test_forces_to_accelerations_and_back() -> None:
    chassis = w2_model().chassis
    m, j, b = chassis.mass, chassis.yaw_inertia, chassis.half_track
    fr, fl = np.array([1.0, -0.5]), np.array([0.25, 0.75])
    a, w = chassis.accelerations(fr, fl)
    np.testing.assert_allclose(a, (fr + fl) / m, rtol=1e-15)
    np.testing.assert_allclose(w, b * (fr - fl) / j, rtol=1e-15)
    r_back, l_back = chassis.wheel_forces(a, w)
    np.testing.assert_allclose(r_back, fr, rtol=1e-14)
    np.testing.assert_allclose(l_back, fl, rtol=1e-13)
    np.testing.assert_allclose(chassis.force_map, [[1 / m, 1 / m], [b / j, -b / j]], rtol=1e-15)
    assert np.linalg.det(chassis.force_map) == pytest.approx(-2 * b / (m * j))
    assert chassis.rim_force(0.3) == pytest.approx(0.3 / chassis.wheel_radius)


def test_coupled_inverse_dynamics_round_trip() -> None:
    drive = w2_model()
    state = (0.0, 0.0, 0.2, 30.0, 20.0)
    er, el = drive.voltages_for(state, 0.4, -1.5)
    assert drive.body_accelerations(state, (er, el)) == pytest.approx((0.4, -1.5), rel=1e-12)
    v, w = drive.body_velocity(state)
    assert (v, w) == pytest.approx((0.03 * 50 / 2, 0.03 * 10 / 0.12))
    wr, wl = drive.steady_wheel_speeds((6.0, 6.0))
    assert wr == pytest.approx(0.3 * 6 / 0.02)
    lossy = diffdrive.CoupledDrive(chassis=drive.chassis, right=drive.right, rolling_resistance=0.1)
    assert lossy.rolling_resistance == 0.1 and lossy != drive
    assert lossy.body_accelerations(state, (6.0, 6.0))[0] < drive.body_accelerations(state, (6.0, 6.0))[0]


def test_pwm_coupled_drive_equals_the_voltage_model_at_the_averaged_voltage() -> None:
    m = motor(viscous_friction=1e-4)
    chassis = w2_model().chassis
    pwm = diffdrive.PwmCoupledDrive.from_motors(chassis=chassis, right_motor=m, hub_and_wheel_inertia=1e-5, supply_voltage=6.0)
    state, duties = (0.0, 0.0, 0.1, 5.0, 4.0), (40.0, -20.0)
    e = pwm.voltages(state, duties)
    assert pwm.derivative(state, duties) == pytest.approx(pwm.drive.derivative(state, e), rel=1e-14)
    (dr, sr), (dl, sl) = pwm.duties_for(state, 0.1, 0.2)
    assert not sr and not sl and -100 <= dr <= 100


# --- kinematics and linearisation (notes §6) --------------------------------


def test_wheel_geometry_maps_invert() -> None:
    g = diffdrive.WheelGeometry(wheel_radius=0.03, half_track=0.06)
    wr, wl = np.array([10.0, -3.0]), np.array([4.0, 8.0])
    v, w = g.body_velocity(wr, wl)
    np.testing.assert_allclose(v, 0.03 * (wr + wl) / 2)
    np.testing.assert_allclose(w, 0.03 * (wr - wl) / 0.12)
    back = g.wheel_speeds(v, w)
    np.testing.assert_allclose(back[0], wr, rtol=1e-14)
    np.testing.assert_allclose(back[1], wl, rtol=1e-14)


def test_linearisation_matches_finite_differences_and_controllability() -> None:
    u = diffdrive.Unicycle()
    x0, u0 = np.array([0.3, -0.1, 0.7]), np.array([0.8, 0.2])
    a, b = u.linearize(x0, u0)
    h = 1e-6
    fd_a = np.column_stack(
        [(np.array(u.derivative(x0 + h * e, u0)) - np.array(u.derivative(x0 - h * e, u0))) / (2 * h) for e in np.eye(3)]
    )
    fd_b = np.column_stack(
        [(np.array(u.derivative(x0, u0 + h * e)) - np.array(u.derivative(x0, u0 - h * e))) / (2 * h) for e in np.eye(2)]
    )
    np.testing.assert_allclose(a, fd_a, atol=1e-9)
    np.testing.assert_allclose(b, fd_b, atol=1e-9)
    assert diffdrive.is_controllable(a, b)
    assert not diffdrive.is_controllable(*u.linearize(x0, (0.0, 0.2)))
    # Any shape: a 4-state system with one input along (1, 1, 1, 1) and A = I
    # reaches only that direction.
    assert not diffdrive.is_controllable(np.eye(4), np.ones((4, 1)))


def test_to_statespace_with_and_without_python_control(monkeypatch: pytest.MonkeyPatch) -> None:
    a, b = diffdrive.Unicycle().linearize((0, 0, 0.3), (1.0, 0.0))
    pytest.importorskip("control")
    sys_ss: Any = diffdrive.to_statespace(a, b)
    np.testing.assert_array_equal(sys_ss.A, a)
    np.testing.assert_array_equal(sys_ss.B, b)
    assert sys_ss.C.shape == (3, 3)
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(ImportError, match=r"needs python-control; install it with `pip install 'diffdrive\[control\]'`"):
        diffdrive.to_statespace(a, b)


# --- master-slave (notes §7) ------------------------------------------------


def test_master_slave_circle_and_reduced_model() -> None:
    g = diffdrive.WheelGeometry(wheel_radius=0.03, half_track=0.06)
    alpha = 1 / 3
    ms = diffdrive.MasterSlave(ratio=alpha, geometry=g)
    assert ms.turning_radius == pytest.approx(0.06 * (1 + alpha) / (1 - alpha))
    assert diffdrive.MasterSlave(ratio=1.0, geometry=g).turning_radius == math.inf
    assert ms.left_voltage(6.0) == pytest.approx(2.0)
    assert ms.arc_speed(10.0) == pytest.approx(0.03 * 10 * (1 + alpha) / 2)
    # The pose after a wheel angle lies on the circle of that radius.
    x, y, psi = ms.pose_after((0, 0, 0), 40.0)
    rho = ms.turning_radius
    assert math.hypot(x, y - rho) == pytest.approx(rho, rel=1e-12)
    drive = diffdrive.MasterSlaveDrive.from_motor(ms, motor())
    num, den = drive.transfer_function()
    assert den == [1.0, pytest.approx(drive.decay_rate), 0.0]
    assert num[0] == pytest.approx(ms.arc_gain * drive.input_gain)
    a, b = drive.state_matrices()
    assert a.shape == (2, 2) and b.shape == (2, 1)
    assert diffdrive.is_controllable(a, b)
    final = diffdrive.rollout(drive, [0.0, 0.0], [[[6.0]]], 0.01, steps=500, method="exact", final_only=True)[0]
    assert final[1] == pytest.approx(drive.input_gain / drive.decay_rate * 6.0, rel=1e-9)
    assert drive.steady_arc_speed(6.0) == pytest.approx(ms.arc_gain * final[1], rel=1e-9)


# --- hand point (notes §8) --------------------------------------------------


def test_hand_point_plant_makes_the_hand_follow_its_input() -> None:
    hand = diffdrive.HandPoint(offset=0.2)
    plant = diffdrive.HandPointUnicycle(hand=hand)
    x0 = np.array([0.1, -0.3, 0.4])
    u = np.array([0.5, -0.2])
    out = diffdrive.rollout(plant, x0, u[None, None], 0.001, steps=2000)
    z0 = np.array(hand.position(*x0))
    z_end = np.array(hand.position(*out[0, -1]))
    np.testing.assert_allclose(z_end, z0 + 2.0 * u, atol=1e-10)
    t_inv = hand.input_matrix_inverse(0.4)
    np.testing.assert_allclose(t_inv @ hand.input_matrix(0.4), np.eye(2), atol=1e-15)
    assert hand.heading_rate(0.4, 0.5, -0.2) == pytest.approx((-math.sin(0.4) * 0.5 + math.cos(0.4) * -0.2) / 0.2)


def test_figure_eight_tracking_converges() -> None:
    eight = diffdrive.FigureEightReference(center=(0, 0), half_width=1.0, half_height=0.5, angular_rate=0.3, robots=4)
    tracker = diffdrive.HandTracker(hand=diffdrive.HandPoint(offset=0.1), gain=(2.0, 3.0), reference=eight)
    out = diffdrive.rollout_closed_loop(diffdrive.Unicycle(), tracker, np.zeros((4, 3)), 1000, 0.01, final_only=True)
    for n in range(4):
        (zx, zy), _ = eight.reference(n, 10.0)
        hx, hy = tracker.hand.position(*out[n])
        assert math.hypot(hx - zx, hy - zy) < 1e-3


# --- UAV emulation (notes §9) -----------------------------------------------


def test_speed_map_inverse_and_emulator_limits() -> None:
    m = motor(viscous_friction=2e-4)
    speed_map = diffdrive.SpeedMap.from_motor_model(m, supply_voltage=6.0, samples=101)
    d = np.array([-60.0, 5.0, 42.0])
    duty, saturated = speed_map.duty(speed_map.speed(d))
    np.testing.assert_allclose(duty, d, atol=1e-9)
    assert not saturated.any()
    assert speed_map.duty(1e9) == (100.0, True)
    with pytest.raises(diffdrive.SaturationError):
        speed_map.duty_strict(1e9)
    g = diffdrive.WheelGeometry(wheel_radius=0.03, half_track=0.06)
    drive = diffdrive.UavDrive(speed_map=speed_map, geometry=g)
    assert drive.max_speed == pytest.approx(0.03 * speed_map.speed(100.0))
    emulator = diffdrive.UavEmulator(drive=drive, speed_fraction=0.6)
    assert emulator.max_turn_rate == pytest.approx(0.4 * drive.max_speed / 0.06)
    command = emulator.command(10 * emulator.max_turn_rate)
    assert command["turn_rate_clipped"] and command["commanded_turn_rate"] == pytest.approx(emulator.max_turn_rate)
    assert command["linear_speed"] == pytest.approx(emulator.speed, rel=1e-6)
    with pytest.raises(diffdrive.ParameterError, match="`speed_fraction`"):
        diffdrive.UavEmulator(drive=drive, speed_fraction=1.5)
    with pytest.raises(diffdrive.ParameterError, match="`friction_rate`"):
        diffdrive.SpeedMap.from_motor_model(motor(), supply_voltage=6.0)


def test_guided_uav_flies_its_orbit() -> None:
    m = motor(viscous_friction=2e-4)
    speed_map = diffdrive.SpeedMap.from_motor_model(m, supply_voltage=6.0)
    drive = diffdrive.UavDrive(speed_map=speed_map, geometry=diffdrive.WheelGeometry(wheel_radius=0.03, half_track=0.06))
    emulator = diffdrive.UavEmulator(drive=drive, speed_fraction=0.5)
    law = diffdrive.OrbitGuidance(center=(0.0, 0.0), radius=1.0, speed=emulator.speed, convergence_gain=2.0, heading_gain=3.0)
    guided = diffdrive.GuidedUav(emulator=emulator, law=law)
    x0 = np.array([[2.0, 0.0, 0.0], [0.5, 0.0, 1.0]])
    steps = int(round(60.0 / 0.01))
    final = diffdrive.rollout_closed_loop(diffdrive.Unicycle(), guided, x0, steps, 0.01, final_only=True)
    for state in final:
        assert abs(law.distance_error(state)) < 1e-2
    # The emulator as a plant with a heading-rate input turns at the clipped rate.
    held = diffdrive.rollout(emulator, (0, 0, 0), [[[100.0]]], 0.01, steps=100, final_only=True)[0]
    assert held[2] == pytest.approx(emulator.max_turn_rate * 1.0, rel=1e-6)


# --- integrators (zero-order hold) ---------------------------------------------------------


def test_dormand_prince_meets_its_tolerance() -> None:
    m = motor()
    solver = diffdrive.DormandPrince(rtol=1e-10, atol=1e-12)
    solution = solver.integrate(m, (1.0,), (5.0,), 0.0, 0.2)
    assert solution["state"][0] == pytest.approx(m.step_response(voltage=5.0, time=0.2, initial_speed=1.0), rel=1e-9)
    assert solution["steps"] > 0 and solution["evaluations"] >= 6 * solution["steps"]
    times = np.array([0.5, 1.0, 2.0])
    states = solver.integrate_to_times(diffdrive.Unicycle(), (0, 0, 0), (1.0, 0.5), 0.0, times)
    exact = [diffdrive.Unicycle().step((0, 0, 0), (1.0, 0.5), t, method="exact") for t in times]
    np.testing.assert_allclose(states, exact, atol=1e-9)
    with pytest.raises(diffdrive.ParameterError, match="`rtol` = 2 must lie in"):
        diffdrive.DormandPrince(rtol=2.0, atol=0.0)
    with pytest.raises(diffdrive.IntegrationError):
        diffdrive.DormandPrince(rtol=1e-12, atol=1e-14, max_steps=3).integrate(m, (0.0,), (5.0,), 0.0, 10.0)
    with pytest.raises(TypeError, match="`model` must be a model with dynamics"):
        solver.integrate(diffdrive.HandPoint(offset=1.0), (0.0,), (1.0,), 0.0, 1.0)  # type: ignore[arg-type]
