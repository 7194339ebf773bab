"""Wheel calibration from Python: the calibrated kinematics against SciPy's
``solve_ivp``, and ``calibrate_wheels`` recovering known radii from simulated noisy
UMBmark-style runs within its standard errors, over many seeds."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import diffdrive as dd

NOMINAL = dd.WheelCalibration(right_radius=0.03, left_radius=0.03, half_track=0.1)
TRUTH = dd.WheelCalibration(right_radius=0.0306, left_radius=0.0296, half_track=0.1045)


def test_wheel_kinematics_rollout_matches_solve_ivp() -> None:
    model = dd.WheelKinematics(calibration=TRUTH)
    dt, steps = 0.01, 200
    t = np.arange(steps) * dt
    wheel_speeds = np.column_stack([12.0 + 4.0 * np.sin(3.0 * t), 9.0 - 5.0 * np.cos(2.0 * t)])
    rr, rl, b = TRUTH.right_radius, TRUTH.left_radius, TRUTH.half_track

    def rhs(time: float, x: np.ndarray) -> list[float]:
        k = min(int(time / dt), steps - 1)  # zero-order hold
        wr, wl = wheel_speeds[k]
        v, w = 0.5 * (rr * wr + rl * wl), 0.5 * (rr * wr - rl * wl) / b
        return [v * math.cos(x[2]), v * math.sin(x[2]), w]

    reference = np.array([0.0, 0.0, 0.0])
    for k in range(steps):
        sol = solve_ivp(rhs, (k * dt, (k + 1) * dt), reference, method="DOP853", rtol=1e-12, atol=1e-14)
        reference = sol.y[:, -1]
    for method in ("exact", "rk4"):
        final = dd.rollout(model, [0.0, 0.0, 0.0], wheel_speeds[None], dt, method=method, final_only=True)
        np.testing.assert_allclose(final[0], reference, rtol=0, atol=1e-10)


def simulate(position_sd: float, heading_sd: float, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray, list[float], list[float]]]:
    """Two straight runs each way (both wheels at ±20 rad/s for 4 s) and two spins
    each way (±10 rad/s for 3 s) of the robot TRUTH; 4096-count encoders sampled
    every 20 ms; end poses from the circle (written here) plus Gaussian noise."""
    count = 2 * math.pi / 4096
    runs = []
    for wr, wl, t_end in [(20, 20, 4.0)] * 2 + [(-20, -20, 4.0)] * 2 + [(10, -10, 3.0)] * 2 + [(-10, 10, 3.0)] * 2:
        times = np.linspace(0.0, t_end, int(round(t_end / 0.02)) + 1)
        right = np.round(wr * times / count) * count
        left = np.round(wl * times / count) * count
        v = 0.5 * (TRUTH.right_radius * wr + TRUTH.left_radius * wl)
        w = 0.5 * (TRUTH.right_radius * wr - TRUTH.left_radius * wl) / TRUTH.half_track
        psi = w * t_end
        end = [v / w * math.sin(psi), v / w * (1 - math.cos(psi)), psi] if w else [v * t_end, 0.0, 0.0]
        noise = rng.normal(size=3) * [position_sd, position_sd, heading_sd]
        runs.append((right, left, [0.0, 0.0, 0.0], list(np.add(end, noise))))
    return runs


def test_noise_free_runs_give_back_the_radii_and_track() -> None:
    fit = dd.calibrate_wheels(simulate(0.0, 0.0, np.random.default_rng(0)), NOMINAL, 1e-3, 1e-3)
    assert fit.right_radius.value == pytest.approx(TRUTH.right_radius, abs=1e-7)
    assert fit.left_radius.value == pytest.approx(TRUTH.left_radius, abs=1e-7)
    assert fit.half_track.value == pytest.approx(TRUTH.half_track, abs=1e-6)
    assert fit.track_scale.value == pytest.approx(1.045, abs=1e-5)
    assert fit.calibration.right_radius == fit.right_radius.value and fit.runs == 8


def test_estimates_fall_within_their_standard_errors_over_many_seeds() -> None:
    position_sd, heading_sd = 0.003, 0.004
    truth = np.array([TRUTH.right_radius, TRUTH.left_radius, TRUTH.half_track])
    errors, ses = [], []
    for seed in range(120):
        fit = dd.calibrate_wheels(simulate(position_sd, heading_sd, np.random.default_rng(seed)),
                                  NOMINAL, position_sd, heading_sd)
        est = [fit.right_radius, fit.left_radius, fit.half_track]
        errors.append([e.value for e in est] - truth)
        ses.append([e.standard_error for e in est])
        np.testing.assert_allclose(np.sqrt(np.diag(fit.covariance)), ses[-1], rtol=1e-12)
    err, se = np.array(errors), np.array(ses)
    coverage = np.mean(np.abs(err) <= 2 * se, axis=0)
    assert np.all((coverage >= 0.86) & (coverage <= 0.995)), coverage
    ratio = err.std(axis=0, ddof=1) / se.mean(axis=0)
    assert np.all((ratio > 0.75) & (ratio < 1.3)), ratio


def test_fit_result_is_read_only_pickles_and_repr_shows_the_estimates() -> None:
    fit = dd.calibrate_wheels(simulate(0.002, 0.003, np.random.default_rng(1)), NOMINAL, 0.002, 0.003)
    for restored in (pickle.loads(pickle.dumps(fit)), copy.deepcopy(fit)):
        assert restored == fit and repr(restored) == repr(fit)
    assert repr(fit).startswith("WheelFit(right_radius=Estimate(")
    with pytest.raises(AttributeError):
        fit.runs = 3  # type: ignore[misc]


def test_runs_that_cannot_separate_the_parameters_are_refused() -> None:
    runs = simulate(0.002, 0.003, np.random.default_rng(2))
    with pytest.raises(dd.ParameterError, match="spin"):
        dd.calibrate_wheels(runs[:4], NOMINAL, 0.002, 0.003)
    with pytest.raises(ValueError, match="runs"):
        dd.calibrate_wheels(runs[:1], NOMINAL, 0.002, 0.003)
    with pytest.raises(dd.ParameterError, match="position_sd"):
        dd.calibrate_wheels(runs, NOMINAL, 0.0, 0.003)
    with pytest.raises(ValueError, match="runs"):
        dd.calibrate_wheels([(1.0, 2.0)], NOMINAL, 0.002, 0.003)
    with pytest.raises(ValueError, match="left_angles"):
        dd.calibrate_wheels([(runs[0][0], runs[0][1][:-1], runs[0][2], runs[0][3])] * 2, NOMINAL, 0.002, 0.003)


def test_calibration_constructors_and_maps() -> None:
    g = dd.WheelGeometry(wheel_radius=0.03, half_track=0.1)
    c = dd.WheelCalibration.scaled(g, 1.01, 0.98, 1.05)
    assert (c.right_radius, c.left_radius, c.half_track) == pytest.approx((0.0303, 0.0294, 0.105), abs=1e-16)
    assert dd.WheelCalibration.nominal(g) == dd.WheelCalibration(right_radius=0.03, left_radius=0.03, half_track=0.1)
    wr, wl = c.wheel_speeds(0.4, -1.2)
    assert c.body_velocity(wr, wl) == pytest.approx((0.4, -1.2), abs=1e-15)
    ds, dpsi = c.body_increment(np.array([1.0, 2.0]), np.array([1.0, 0.0]))
    np.testing.assert_allclose(ds, [0.5 * (0.0303 + 0.0294), 0.0303], rtol=1e-15)
    with pytest.raises(dd.ParameterError, match="left_radius"):
        dd.WheelCalibration(right_radius=0.03, left_radius=-0.03, half_track=0.1)
