"""Motor and speed-map identification (notes §2: k1, k2 from logged samples)."""

from __future__ import annotations

import numpy as np
import pytest

import diffdrive


def test_identify_motor_recovers_k1_k2_from_noise_free_logs() -> None:
    truth = diffdrive.FirstOrderMotor(k1=120.0, k2=20.0)
    times = np.arange(200) * 0.005
    voltages = np.where((times // 0.2) % 2 == 0, 6.0, -2.0)
    speeds = diffdrive.rollout(truth, [1.5], voltages[None, :-1, None], 0.005, method="exact")[0, :, 0]
    fit = diffdrive.identify_motor(times, voltages, speeds)
    assert fit.k1[0] == pytest.approx(120.0, rel=1e-8)
    assert fit.k2[0] == pytest.approx(20.0, rel=1e-8)
    assert fit.initial_speed[0] == pytest.approx(1.5, abs=1e-8)
    assert fit.bias is None and fit.samples == 200 and fit.covariance.shape == (3, 3)
    assert fit.motor == diffdrive.FirstOrderMotor(k1=fit.k1[0], k2=fit.k2[0])
    np.testing.assert_allclose(fit.predict(times, voltages), speeds, atol=1e-8)
    assert fit.friction_rate(20.0 / 120.0)[0] == pytest.approx(0.0, abs=1e-7)


def test_fit_step_response_gives_time_constant_and_dc_gain() -> None:
    motor = diffdrive.DcMotor.illustrative_soccer()
    times = np.linspace(0.0, 0.3, 61)
    speeds = motor.step_response(voltage=5.0, time=times)
    fit = diffdrive.fit_step_response(times, speeds, 5.0)
    assert fit.time_constant[0] == pytest.approx(motor.time_constant, rel=1e-8)
    assert fit.dc_gain[0] == pytest.approx(motor.dc_gain, rel=1e-8)
    with pytest.raises(diffdrive.ParameterError, match="`step_voltage`"):
        diffdrive.fit_step_response(times, speeds, 0.0)
    with pytest.raises(ValueError, match="`speeds`"):
        diffdrive.fit_step_response(times, speeds[:-1], 5.0)


def test_calibrate_speed_map_finds_the_dead_band() -> None:
    duties = np.linspace(-100, 100, 41)
    speeds = np.where(np.abs(duties) <= 10, 0.0, np.sign(duties) * (np.abs(duties) - 10) * 0.3)
    result = diffdrive.calibrate_speed_map(duties, speeds, speed_tolerance=1e-6)
    assert result.dead_band is not None
    lower, upper = result.dead_band.lower_duty, result.dead_band.upper_duty
    assert lower <= 0 <= upper
    assert isinstance(result.speed_map, diffdrive.SpeedMap)
