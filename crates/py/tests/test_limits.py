"""Command limiting from Python: outputs within every limit, the target reached in
the least time the limits allow (derived here), wheel desaturation keeping the
curvature, and the limiter as a stage between a controller and a model."""

from __future__ import annotations

import math

import numpy as np
import pytest

import diffdrive as dd
from diffdrive.limits import CommandLimiter

LINEAR = dd.AxisLimits(
    min_velocity=-0.6, max_velocity=1.2, max_acceleration=1.5, max_deceleration=3.0,
    max_acceleration_reverse=0.8, max_deceleration_reverse=2.5, max_jerk=20.0,
)
ANGULAR = dd.AxisLimits(min_velocity=-2.0, max_velocity=2.0, max_acceleration=4.0, max_deceleration=6.0, max_jerk=60.0)
SLACK = 1e-12


def check_axis(limits: dd.AxisLimits, out: np.ndarray, dt: float) -> None:
    """Every step of one axis' outputs (from rest) against the ROS rules."""
    previous = np.concatenate([[0.0], out[:-1]])
    before = np.concatenate([[0.0, 0.0], out[:-2]])
    assert np.all(out >= limits.min_velocity - SLACK) and np.all(out <= limits.max_velocity + SLACK)
    change = out - previous
    up = np.where(previous > 0, limits.max_acceleration,
                  np.where(previous < 0, limits.max_deceleration_reverse, limits.max_acceleration))
    down = np.where(previous > 0, limits.max_deceleration, limits.max_acceleration_reverse)
    assert np.all(change <= up * dt + SLACK) and np.all(change >= -down * dt - SLACK)
    growth = change - (previous - before)
    growing = growth * change > 0
    assert np.all(np.abs(growth[growing]) <= limits.max_jerk * dt * dt + SLACK)


@pytest.mark.parametrize("dt", [0.001, 0.01, 0.05])
def test_outputs_never_exceed_any_limit(dt: float) -> None:
    robots, steps = 4, 500
    rng = np.random.default_rng(7)
    # Requests that jump every 20 steps, far beyond the limits.
    requests = np.repeat(rng.uniform(-3.0, 3.0, size=(steps // 20, robots, 2)), 20, axis=0)
    limiter = CommandLimiter(LINEAR, ANGULAR, robots=robots)
    out = np.array([limiter.limit(requests[k], dt) for k in range(steps)])
    for r in range(robots):
        check_axis(LINEAR, out[:, r, 0], dt)
        check_axis(ANGULAR, out[:, r, 1], dt)
    assert np.max(np.abs(out - requests)) > 0.5  # the limits acted


@pytest.mark.parametrize(("a", "j", "target", "dt"), [(1.5, 20.0, 1.0, 0.01), (1.5, 20.0, 0.05, 0.01), (2.0, 5.0, 1.2, 0.001)])
def test_target_reached_in_the_minimum_time(a: float, j: float, target: float, dt: float) -> None:
    # Step k's change is at most min(k j dt², a dt) (the acceleration grows by at
    # most j dt per step from zero): no sequence reaches V before the first n with
    # the partial sums of that bound ≥ V.
    bound, minimum = 0.0, 0
    while bound < target - 1e-12:
        minimum += 1
        bound += min(minimum * j * dt * dt, a * dt)
    limits = dd.AxisLimits(max_acceleration=a, max_deceleration=a, max_jerk=j)
    limiter = CommandLimiter(limits, dd.AxisLimits())
    outs = []
    for k in range(1, 100_000):
        outs.append(limiter.limit([[target, 0.0]], dt)[0, 0])
        if abs(outs[-1] - target) < 1e-12:
            break
    assert k == minimum
    check_axis(limits, np.array(outs), dt)
    # Continuous time: ramp the acceleration up at j, hold a, stop at once.
    continuous = target / a + a / (2 * j) if target >= a * a / (2 * j) else math.sqrt(2 * target / j)
    assert abs(k * dt - continuous) <= 2 * dt


def test_axis_limit_broadcasts_like_the_limiter() -> None:
    request = np.linspace(-3.0, 3.0, 13)
    previous = np.full(13, 0.4)
    out = LINEAR.limit(request, previous, 0.4, 0.01)
    limiter = CommandLimiter(LINEAR, dd.AxisLimits(), robots=13)
    limiter.reset(np.column_stack([previous, np.zeros(13)]))
    np.testing.assert_array_equal(out, limiter.limit(np.column_stack([request, np.zeros(13)]), 0.01)[:, 0])


def test_desaturation_keeps_curvature_and_wheel_limits() -> None:
    wheels = dd.WheelCalibration(right_radius=0.05, left_radius=0.048, half_track=0.2)
    v = np.linspace(-2.0, 2.0, 41)[:, None] * np.ones((1, 41))
    w = np.linspace(-8.0, 8.0, 41)[None, :] * np.ones((41, 1))
    sv, sw, s = dd.desaturate(wheels, 20.0, v, w)
    wr, wl = wheels.wheel_speeds(sv, sw)
    assert np.all(np.maximum(np.abs(wr), np.abs(wl)) <= 20.0 * (1 + 1e-15))
    np.testing.assert_allclose(sv, s * v, rtol=1e-15, atol=0)
    np.testing.assert_allclose(sw, s * w, rtol=1e-15, atol=0)
    r0, l0 = wheels.wheel_speeds(v, w)
    saturated = np.maximum(np.abs(r0), np.abs(l0)) > 20.0
    np.testing.assert_allclose(np.maximum(np.abs(wr), np.abs(wl))[saturated], 20.0, rtol=1e-14)
    assert np.all(s[~saturated] == 1.0)


def test_limiter_between_a_controller_and_a_model() -> None:
    # A proportional go-to-goal law would command a jump; limited, the robot's speed
    # ramps within the limits and it still reaches the goal.
    wheels = dd.WheelCalibration(right_radius=0.03, left_radius=0.03, half_track=0.1)
    limiter = CommandLimiter(LINEAR, ANGULAR, calibration=wheels, max_wheel_speed=35.0)
    model = dd.Unicycle()
    state = np.array([0.0, 0.0, 0.0])
    goal = np.array([2.0, 1.0])
    dt = 0.02
    commands = []
    for _ in range(1500):
        dx, dy = goal - state[:2]
        heading_error = math.atan2(dy, dx) - state[2]
        heading_error = math.atan2(math.sin(heading_error), math.cos(heading_error))
        request = [[2.0 * math.hypot(dx, dy) * math.cos(heading_error), 4.0 * heading_error]]
        u = limiter.limit(request, dt)[0]
        commands.append(u)
        state = np.array(model.step(state, u, dt, method="exact"))
    assert math.hypot(*(goal - state[:2])) < 0.02
    out = np.array(commands)
    wr, wl = wheels.wheel_speeds(out[:, 0], out[:, 1])
    assert np.max(np.maximum(np.abs(wr), np.abs(wl))) <= 35.0 * (1 + 1e-15)
    assert np.max(np.diff(out[:, 0], prepend=0.0)) <= LINEAR.max_acceleration * dt + SLACK


def test_bad_limits_and_commands_are_named() -> None:
    with pytest.raises(ValueError, match="min_velocity"):
        dd.AxisLimits(min_velocity=0.5)
    with pytest.raises(dd.ParameterError, match="max_acceleration"):
        dd.AxisLimits(max_acceleration=-1.0)
    with pytest.raises(dd.ParameterError, match="max_jerk"):
        dd.AxisLimits(max_jerk=math.nan)
    limiter = CommandLimiter(LINEAR, ANGULAR, robots=2)
    with pytest.raises(ValueError, match="commands"):
        limiter.limit([[0.0, 0.0]], 0.1)
    with pytest.raises(ValueError, match="commands"):
        limiter.limit([[0.0, 0.0], [1.0, math.nan]], 0.1)
    with pytest.raises(dd.ParameterError, match="dt"):
        limiter.limit([[0.0, 0.0], [0.0, 0.0]], 0.0)
    np.testing.assert_array_equal(limiter.previous, np.zeros((2, 2)))
    wheels = dd.WheelCalibration(right_radius=0.05, left_radius=0.05, half_track=0.2)
    with pytest.raises(ValueError, match="max_wheel_speed"):
        CommandLimiter(LINEAR, ANGULAR, calibration=wheels, max_wheel_speed=0.0)
    with pytest.raises(ValueError, match="max_wheel_speed"):
        CommandLimiter(LINEAR, ANGULAR, calibration=wheels)
    with pytest.raises(ValueError, match="max_wheel_speed"):
        dd.desaturate(wheels, -1.0, 1.0, 1.0)


def test_limiter_as_a_stage_of_a_closed_loop_rollout() -> None:
    # A callable controller (t, states) -> inputs of N robots, its commands passed
    # through the limiter once per control period; the recorded inputs obey every
    # limit at that period and the robots reach the goal.
    robots, dt, period = 3, 0.01, 5
    limiter = CommandLimiter(LINEAR, ANGULAR, robots=robots)

    def controller(t: float, states: np.ndarray) -> np.ndarray:
        dx, dy = 2.0 - states[:, 0], 1.0 - states[:, 1]
        e = np.arctan2(dy, dx) - states[:, 2]
        e = np.arctan2(np.sin(e), np.cos(e))
        return limiter.limit(np.column_stack([2.0 * np.hypot(dx, dy) * np.cos(e), 4.0 * e]), period * dt)

    start = np.array([[0.0, 0.0, 0.0], [0.5, -0.5, 1.0], [-1.0, 0.2, -2.0]])
    states, inputs = dd.rollout_closed_loop(dd.Unicycle(), controller, start, 1500, dt, method="exact",
                                            control_period=period, return_controls=True)
    held = inputs[:, ::period]                         # one command per control period
    for r in range(robots):
        check_axis(LINEAR, held[r, :, 0], period * dt)
        check_axis(ANGULAR, held[r, :, 1], period * dt)
    np.testing.assert_allclose(states[:, -1, :2], np.tile([2.0, 1.0], (robots, 1)), atol=0.02)
