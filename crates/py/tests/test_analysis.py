"""The analysis bindings: motor identification and speed-map calibration (notes §2,
§9 A2), energy along a trajectory (notes §4), and the PWM check (notes §3).

References are independent of the code under test: data simulated with the motor's
exact step, the notes' battery arithmetic, the armature-circuit formulas written out
in NumPy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

import diffdrive as dd

Array = NDArray[np.float64]

MOTOR = dd.DcMotor.illustrative_soccer()
TRUTH = MOTOR.first_order()


def simulate_log(seed: int, samples: int = 400, noise: float = 0.05) -> tuple[Array, Array, Array, Array]:
    """Uneven sampling (1-2 ms), a square wave 5 V / -2 V, noisy speed."""
    rng = np.random.default_rng(seed)
    tau = TRUTH.time_constant
    dts = tau / 40.0 * (1.0 + rng.random(samples - 1))
    times = np.concatenate([[0.0], np.cumsum(dts)])
    voltages = np.where((times // (1.5 * tau)) % 2 == 0, 5.0, -2.0)
    exact = np.empty(samples)
    exact[0] = 0.0
    for k in range(samples - 1):
        exact[k + 1] = TRUTH.step((exact[k],), (voltages[k],), float(dts[k]), method="exact")[0]
    return times, voltages, exact + rng.normal(0.0, noise, samples), exact


# ---------------------------------------------------------------- identification


def test_identification_recovers_k1_k2_within_their_standard_errors_over_seeds() -> None:
    z1, z2 = [], []
    for seed in range(10):
        times, voltages, speeds, _ = simulate_log(seed)
        fit = dd.identify_motor(times, voltages, speeds)
        z1.append((fit.k1.value - TRUTH.k1) / fit.k1.standard_error)
        z2.append((fit.k2.value - TRUTH.k2) / fit.k2.standard_error)
        assert fit.samples == len(times) and fit.parameters == 3
        assert fit.bias is None
        # The residual is the noise level (0.05 rad/s), not a misfit.
        assert 0.04 < fit.residual_rms < 0.06
    z1a, z2a = np.abs(z1), np.abs(z2)
    print(f"k1 |z| max {z1a.max():.2f}, k2 |z| max {z2a.max():.2f}")
    assert z1a.max() < 3.5 and z2a.max() < 3.5
    # The standard errors are calibrated: standardised errors have RMS about 1.
    for z in (z1, z2):
        rms = float(np.sqrt(np.mean(np.square(z))))
        assert 0.3 < rms < 2.0, rms


def test_identification_is_exact_without_noise_and_predicts_the_log() -> None:
    times, voltages, _, exact = simulate_log(0)
    fit = dd.identify_motor(times, voltages, exact)
    assert fit.k1.value == pytest.approx(TRUTH.k1, rel=1e-7)
    assert fit.k2.value == pytest.approx(TRUTH.k2, rel=1e-7)
    assert fit.time_constant.value == pytest.approx(TRUTH.time_constant, rel=1e-7)
    assert fit.dc_gain.value == pytest.approx(TRUTH.dc_gain, rel=1e-7)
    np.testing.assert_allclose(fit.predict(times, voltages), exact, atol=1e-6 * float(np.ptp(exact)))
    assert isinstance(fit.motor, dd.FirstOrderMotor)
    cov = fit.covariance
    assert cov.shape == (3, 3)
    np.testing.assert_allclose(cov, cov.T)


def test_identification_with_a_bias_and_friction_separation() -> None:
    times, voltages, _, _ = simulate_log(1)
    bias = 30.0  # rad/s^2 of constant deceleration (a Coulomb-like torque / J)
    speeds = np.empty(len(times))
    speeds[0] = 0.0
    for k in range(len(times) - 1):
        # omega' = -k2 omega + k1 (e - bias/k1): the bias as an input offset.
        speeds[k + 1] = TRUTH.step(
            (speeds[k],), (voltages[k] - bias / TRUTH.k1,), float(times[k + 1] - times[k]), method="exact"
        )[0]
    fit = dd.identify_motor(times, voltages, speeds, fit_bias=True)
    assert fit.parameters == 4 and fit.covariance.shape == (4, 4)
    assert fit.bias is not None and fit.bias.value == pytest.approx(bias, rel=1e-6)
    # Without viscous friction, k2 = k1 K_s k_g: the friction rate is zero.
    friction = fit.friction_rate(MOTOR.back_emf_per_speed)
    assert abs(friction.value) < 1e-6 * TRUTH.k2


def test_step_response_fit_gives_time_constant_and_dc_gain() -> None:
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 6.0 * TRUTH.time_constant, 300)
    speeds = TRUTH.step_response(voltage=5.0, time=t) + rng.normal(0.0, 0.05, t.size)
    fit = dd.fit_step_response(t, speeds, step_voltage=5.0)
    assert abs(fit.time_constant.value - TRUTH.time_constant) < 4 * fit.time_constant.standard_error
    assert abs(fit.dc_gain.value - TRUTH.dc_gain) < 4 * fit.dc_gain.standard_error
    assert float(fit.dc_gain) == fit.dc_gain.value


def test_identification_reprs_name_the_fields() -> None:
    times, voltages, speeds, _ = simulate_log(2)
    fit = dd.identify_motor(times, voltages, speeds)
    text = repr(fit)
    assert text.startswith("MotorFit(k1=Estimate(value=") and "samples=400" in text
    assert repr(fit.k2) == f"Estimate(value={fit.k2.value!r}, standard_error={fit.k2.standard_error!r})"
    value, error = fit.k2
    assert (value, error) == (fit.k2.value, fit.k2.standard_error) == (fit.k2[0], fit.k2[-1])
    assert len(fit.k2) == 2
    with pytest.raises(IndexError, match="out of range"):
        fit.k2[2]


def test_identification_errors() -> None:
    times, voltages, speeds, _ = simulate_log(3, samples=50)
    bad = speeds.copy()
    bad[4] = np.nan
    with pytest.raises(dd.ParameterError, match="speeds"):
        dd.identify_motor(times, voltages, bad)
    with pytest.raises(ValueError, match="voltages"):
        dd.identify_motor(times, voltages[:-1], speeds)
    with pytest.raises(dd.ParameterError, match="times"):
        dd.identify_motor(times[::-1], voltages, speeds)
    with pytest.raises(dd.ParameterError, match="voltages"):
        dd.identify_motor(times, np.zeros_like(voltages), speeds)
    with pytest.raises(TypeError, match="speeds"):
        dd.identify_motor(times, voltages, speeds.astype(np.complex128))
    with pytest.raises(dd.ParameterError, match="step_voltage"):
        dd.fit_step_response(times, speeds, step_voltage=0.0)
    # Integer and non-contiguous inputs are converted, not refused.
    fit = dd.identify_motor(times[::1], np.round(voltages).astype(np.int64), np.ascontiguousarray(speeds)[::1])
    wide = np.stack([speeds, speeds], axis=1)[:, 0]
    assert not wide.flags.c_contiguous
    assert dd.identify_motor(times, voltages, wide).k1 == fit.k1


# ---------------------------------------------------------------- speed map


def measured_speed_map() -> tuple[Array, Array]:
    """f(d) = 0.35 (|d| - 8) sgn d between a dead band |d| <= 8 and saturation at 85."""
    duties = np.linspace(-100.0, 100.0, 41)
    speeds = 0.35 * np.clip(np.abs(duties) - 8.0, 0.0, 77.0) * np.sign(duties)
    return duties, speeds


def test_calibrated_speed_map_inverts_on_its_samples() -> None:
    duties, speeds = measured_speed_map()
    cal = dd.calibrate_speed_map(duties, speeds, speed_tolerance=0.01)
    np.testing.assert_array_equal(cal.duties, duties)
    np.testing.assert_allclose(cal.speeds, speeds, atol=1e-15)
    assert cal.dead_band is not None
    assert (cal.dead_band.lower_duty, cal.dead_band.upper_duty) == (-5.0, 5.0)
    assert cal.positive_saturation is not None and cal.positive_saturation.duty == 85.0
    assert cal.negative_saturation is not None and cal.negative_saturation.duty == -85.0
    invertible = (np.abs(speeds) > 0.01) & (np.abs(duties) <= 85.0)
    assert invertible.sum() == 32
    smap = cal.speed_map
    recovered = np.array([smap.duty_strict(float(w)) for w in speeds[invertible]])
    np.testing.assert_allclose(recovered, duties[invertible], rtol=0, atol=1e-9)
    np.testing.assert_allclose(smap.speed(duties[invertible]), speeds[invertible], rtol=0, atol=1e-9)
    # Dead-band compensation: the middle of the band for zero speed.
    assert smap.duty_strict(0.0) == pytest.approx(0.0, abs=1e-12)
    assert "dead_band=DeadBand(lower_duty=-5.0, upper_duty=5.0)" in repr(cal)


def test_calibration_repeats_are_averaged_and_non_monotone_data_refused() -> None:
    duties = np.array([20.0, 10.0, 20.0, 30.0, 40.0])
    speeds = np.array([4.0, 1.0, 6.0, 8.0, 11.0])
    cal = dd.calibrate_speed_map(duties, speeds, speed_tolerance=0.1)
    np.testing.assert_array_equal(cal.duties, [10.0, 20.0, 30.0, 40.0])
    np.testing.assert_array_equal(cal.speeds, [1.0, 5.0, 8.0, 11.0])
    with pytest.raises(dd.ParameterError, match="speeds"):
        dd.calibrate_speed_map([10.0, 20.0, 30.0], [1.0, 3.0, 2.0], speed_tolerance=0.1)
    with pytest.raises(dd.ParameterError, match="speed_tolerance"):
        dd.calibrate_speed_map(duties, speeds, speed_tolerance=-1.0)
    with pytest.raises(dd.ParameterError, match="`duties` = 120"):
        dd.calibrate_speed_map([10.0, 120.0], [1.0, 2.0], speed_tolerance=0.1)
    with pytest.raises(dd.ParameterError, match="`speeds`"):
        dd.calibrate_speed_map([10.0, 20.0], [1.0, math.inf], speed_tolerance=0.1)


# ---------------------------------------------------------------- energy

# The notes' §4 example: 2 kg at 0.3 m/s, mu = 0.5, g = 9.8, a 5 V 1.5 Ah battery.
MASS, MU, G, SPEED = 2.0, 0.5, 9.8, 0.3
RADIUS, HALF_TRACK = 0.03, 0.06
BATTERY = dd.Battery(voltage=5.0, capacity_amp_hours=1.5)
LOSS = dd.RollingResistance(rolling_resistance=MU, mass=MASS, gravity=G)


def drive() -> dd.CoupledDrive:
    wheel = dd.WheelDrive.from_motor(
        MOTOR, hub_and_wheel_inertia=dd.WheelAssembly.illustrative_soccer().wheel_inertia_without_robot
    )
    chassis = dd.Chassis(mass=MASS, yaw_inertia=0.004, wheel_radius=RADIUS, half_track=HALF_TRACK)
    return dd.CoupledDrive(chassis=chassis, right=wheel, rolling_resistance=MU, gravity=G)


def mission(initial: Array, control: Array, dt: float = 1e-3) -> tuple[Array, Array, dd.analysis.TrajectoryEnergy]:
    states = dd.rollout(drive(), initial, control[None], dt)[0]
    times = dt * np.arange(len(states), dtype=np.float64)
    energy = dd.trajectory_energy(
        right_motor=MOTOR, left_motor=MOTOR, wheel_radius=RADIUS, loss=LOSS,
        times=times, states=states, inputs=control,
    )
    return times, states, energy


def stepped_rollout(model: dd.CoupledDrive, initial: Array, control: Array, dt: float) -> Array:
    """RK4 through the model's own ``step``, one step at a time: (T + 1, nx)."""
    states = np.empty((len(control) + 1, len(initial)))
    states[0] = initial
    for k, u in enumerate(control):
        states[k + 1] = model.step(states[k], u, dt)
    return states


def test_rollout_of_a_drive_with_rolling_resistance_matches_its_own_step() -> None:
    # The energy tests below rely on rollout keeping the rolling resistance.
    state, hold = cruise()
    control = np.tile(hold, (200, 1))
    np.testing.assert_allclose(
        dd.rollout(drive(), state, control[None], 1e-3)[0],
        stepped_rollout(drive(), state, control, 1e-3),
        rtol=1e-12,
        atol=1e-12,
    )


def cruise() -> tuple[Array, Array]:
    omega = SPEED / RADIUS
    state = np.array([0.0, 0.0, 0.0, omega, omega])
    return state, np.asarray(drive().voltages_for(state, 0.0, 0.0))


def test_notes_battery_life_from_rolling_resistance_alone() -> None:
    # mu m g v = 0.5 * 2 * 9.8 * 0.3 = 2.94 W; 5 V * 1.5 Ah / 2.94 W = 2.551 h.
    power = MU * MASS * G * SPEED
    life = dd.battery_life(BATTERY, power * 3600.0, 3600.0)
    assert life.hours == pytest.approx(7.5 / 2.94, rel=1e-12)
    assert round(life.hours, 2) == 2.55
    assert life.mean_power == pytest.approx(2.94, rel=1e-12)
    with pytest.raises(dd.ParameterError, match="mission_energy"):
        dd.battery_life(BATTERY, 0.0, 1.0)


def test_constant_speed_mission_reproduces_the_notes_and_the_motors_draw_more() -> None:
    state, hold = cruise()
    times, states, energy = mission(state, np.tile(hold, (5000, 1)))
    # The robot held 0.3 m/s: the voltages are those of the inverse dynamics.
    np.testing.assert_allclose(states[:, 3:], SPEED / RADIUS, rtol=1e-9)
    assert energy.distance == pytest.approx(SPEED * 5.0, rel=1e-9)
    life = energy.compare(BATTERY)
    assert life.notes.hours == pytest.approx(7.5 / 2.94, rel=1e-9)
    assert life.rolling_resistance.hours == pytest.approx(7.5 / 2.94, rel=1e-9)
    # Electrical power from the armature circuit, written out: i = (e - K_s k_g w)/R.
    current = (hold - MOTOR.back_emf_per_speed * SPEED / RADIUS) / MOTOR.resistance
    electrical = float(np.sum(hold * current))
    assert life.electrical.mean_power == pytest.approx(electrical, rel=1e-9)
    copper = float(np.sum(current**2)) * MOTOR.resistance
    assert energy.copper_loss == pytest.approx(copper * 5.0, rel=1e-9)
    assert life.electrical.mean_power > life.notes.mean_power
    assert life.electrical.hours < life.notes.hours
    print(f"notes {life.notes.hours:.3f} h, electrical {life.electrical.hours:.3f} h")


def test_a_varying_speed_profile_changes_the_figure() -> None:
    state, hold = cruise()
    _, _, steady = mission(state, np.tile(hold, (10000, 1)))
    profile = np.concatenate([np.full((1000, 2), 5.0), np.tile(hold, (6000, 1)), np.full((3000, 2), 1.0)])
    _, _, varying = mission(np.zeros(5), profile)
    steady_life, varying_life = steady.compare(BATTERY), varying.compare(BATTERY)
    # Acceleration and the coasting phase: a different mean power by the motor model,
    # and a different mean speed for the notes' figure.
    assert abs(varying_life.electrical.hours / steady_life.electrical.hours - 1.0) > 0.05
    assert abs(varying_life.notes.hours / steady_life.notes.hours - 1.0) > 0.05
    # Straight line: rolling-resistance work along the path equals the notes' figure.
    assert varying.rolling_resistance == pytest.approx(varying.notes_estimate, rel=1e-9)
    # Energy bookkeeping: drawn = electrical when nothing flows back, sum of wheels.
    assert varying.drawn == pytest.approx(varying.right.drawn + varying.left.drawn)
    assert varying.electrical <= varying.drawn + 1e-12


def test_wheel_power_broadcasts_and_matches_the_armature_circuit() -> None:
    voltage = np.array([[0.0], [3.0], [6.0]])
    speed = np.array([0.0, 20.0, 50.0])
    power = dd.wheel_power(MOTOR, voltage, speed)
    current = (voltage - MOTOR.back_emf_per_speed * speed) / MOTOR.resistance
    np.testing.assert_allclose(power.current, current, rtol=1e-14)
    np.testing.assert_allclose(power.electrical, voltage * current, rtol=1e-14)
    np.testing.assert_allclose(power.copper_loss, current**2 * MOTOR.resistance, rtol=1e-14)
    np.testing.assert_allclose(power.electrical, power.copper_loss + power.back_emf, rtol=1e-12, atol=1e-15)
    scalar = dd.wheel_power(MOTOR, 3.0, 20.0)
    assert isinstance(scalar.current, float) and scalar.current == pytest.approx(current[1, 1])
    assert repr(scalar).startswith("WheelPower(current=")
    with pytest.raises(dd.ParameterError, match="speed"):
        dd.wheel_power(MOTOR, 3.0, math.nan)


def test_pulsed_pwm_current_heats_the_winding_more() -> None:
    pwm = dd.PwmMotor(motor=MOTOR, supply_voltage=6.0)
    duty, speed = 40.0, 10.0
    pulsed = dd.pwm_wheel_power(pwm, duty, speed)
    on = (6.0 - MOTOR.back_emf_per_speed * speed) / MOTOR.resistance
    assert pulsed.current == pytest.approx(0.4 * on, rel=1e-14)
    assert pulsed.copper_loss == pytest.approx(0.4 * on**2 * MOTOR.resistance, rel=1e-14)
    mean_current_loss = pulsed.current**2 * MOTOR.resistance
    assert pulsed.copper_loss == pytest.approx(mean_current_loss * 100.0 / duty, rel=1e-12)
    with pytest.raises(dd.ParameterError, match="duty"):
        dd.pwm_wheel_power(pwm, 150.0, speed)


def test_wheel_energy_and_trajectory_energy_shapes() -> None:
    t = np.linspace(0.0, 1.0, 11)
    w = np.linspace(0.0, 10.0, 11)
    e = np.full(10, 3.0)
    one = dd.wheel_energy(MOTOR, t, w, e)
    # Trapezoid of e i with i affine in w: exact for linear w, written out here.
    p = 3.0 * (3.0 - MOTOR.back_emf_per_speed * w) / MOTOR.resistance
    assert one.electrical == pytest.approx(float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t))), rel=1e-12)
    with pytest.raises(ValueError, match="voltages"):
        dd.wheel_energy(MOTOR, t, w, np.full(11, 3.0))
    states = np.zeros((11, 5))
    with pytest.raises(ValueError, match=r"\(n, 5\)"):
        dd.trajectory_energy(
            right_motor=MOTOR, left_motor=MOTOR, wheel_radius=RADIUS, loss=LOSS,
            times=t, states=states[:, :4], inputs=np.zeros((10, 2)),
        )
    with pytest.raises(dd.ParameterError, match="wheel_radius"):
        dd.trajectory_energy(
            right_motor=MOTOR, left_motor=MOTOR, wheel_radius=-1.0, loss=LOSS,
            times=t, states=states, inputs=np.zeros((10, 2)),
        )
    # Fortran-ordered states are converted.
    states[:, 3] = states[:, 4] = w
    a = dd.trajectory_energy(
        right_motor=MOTOR, left_motor=MOTOR, wheel_radius=RADIUS, loss=LOSS,
        times=t, states=np.asfortranarray(states), inputs=np.full((10, 2), 3.0),
    )
    assert a.right == one and a.left == one
    with pytest.raises(dd.ParameterError, match="mission_energy"):
        dd.trajectory_energy(
            right_motor=MOTOR, left_motor=MOTOR, wheel_radius=RADIUS, loss=LOSS,
            times=t, states=np.zeros((11, 5)), inputs=np.zeros((10, 2)),
        ).compare(BATTERY)


# ---------------------------------------------------------------- PWM check


def pwm_case() -> tuple[dd.PwmMotor, float, Array]:
    friction = dd.DcMotor(
        resistance=MOTOR.resistance, torque_constant=MOTOR.torque_constant,
        speed_constant=MOTOR.speed_constant, gear_ratio=MOTOR.gear_ratio,
        rotor_inertia=MOTOR.rotor_inertia, load_inertia=MOTOR.load_inertia, viscous_friction=2e-3,
    )
    return dd.PwmMotor(motor=friction, supply_voltage=6.0), 0.02, np.array([60.0] * 12 + [-20.0] * 8)


def test_largest_switching_period_meets_the_bound_and_twice_it_does_not() -> None:
    drive_, period, duties = pwm_case()
    bound = 0.05
    best = dd.largest_switching_period(drive_, period, 0.0, duties, error_bound=bound)
    assert best.max_error <= bound
    pulses = round(period / best.switching_period)
    assert pulses >= 2 and best.switching_period == pytest.approx(period / pulses, rel=1e-12)
    # The same check, run independently, at T2 and at (at least) 2 T2.
    again = dd.check_pwm(drive_, dd.SwitchedPwm(command_period=period, switching_period=period / pulses), 0.0, duties)
    assert again == best
    doubled = dd.SwitchedPwm(command_period=period, switching_period=period / (pulses // 2))
    assert doubled.switching_period >= 2 * best.switching_period * (1 - 1e-12)
    assert dd.check_pwm(drive_, doubled, 0.0, duties).max_error > bound
    previous = dd.SwitchedPwm(command_period=period, switching_period=period / (pulses - 1))
    assert dd.check_pwm(drive_, previous, 0.0, duties).max_error > bound
    print(f"T2 = {1e3 * best.switching_period:.4f} ms ({pulses} pulses), error {best.max_error:.4f}")


def test_compare_pwm_samples_both_responses() -> None:
    drive_, period, duties = pwm_case()
    waveform = dd.SwitchedPwm(command_period=period, switching_period=period / 8)
    comparison = dd.compare_pwm(drive_, waveform, 0.0, duties)
    n = 1 + 2 * 8 * len(duties)
    assert comparison.times.shape == comparison.switched.shape == comparison.averaged.shape == (n,)
    # At each command boundary the averaged model equals the core's averaged response.
    boundaries = waveform.averaged_response(drive_, 0.0, duties)
    np.testing.assert_allclose(comparison.averaged[:: 2 * 8], boundaries, rtol=1e-12, atol=1e-12)
    check = dd.check_pwm(drive_, waveform, 0.0, duties)
    error = np.abs(comparison.switched - comparison.averaged)
    assert check.max_error == pytest.approx(error.max(), rel=1e-15)
    assert check.max_error_time == comparison.times[int(np.argmax(error))]
    last = comparison.switched[-(2 * 8 + 1):] - comparison.averaged[-(2 * 8 + 1):]
    assert check.steady_ripple == pytest.approx(last.max() - last.min(), rel=1e-12)
    assert "max_error=" in repr(check)
    with pytest.raises(ValueError, match="duties"):
        dd.check_pwm(drive_, waveform, 0.0, [])
    with pytest.raises(dd.ParameterError, match="error_bound"):
        dd.largest_switching_period(drive_, period, 0.0, duties, error_bound=0.0)


def test_result_classes_live_in_the_analysis_module_and_are_read_only() -> None:
    times, voltages, speeds, _ = simulate_log(4, samples=60)
    fit = dd.identify_motor(times, voltages, speeds)
    assert isinstance(fit, dd.analysis.MotorFit) and isinstance(fit.k1, dd.analysis.Estimate)
    assert dd.analysis.identify_motor is dd.identify_motor
    with pytest.raises(AttributeError):
        fit.k1 = fit.k2  # type: ignore[misc]
    with pytest.raises(TypeError):
        dd.analysis.MotorFit()
