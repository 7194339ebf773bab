"""Odometry and SE(2) exp/log from Python, against references computed here: the
arc in 50-digit arithmetic (mpmath), the closed-form circle, and the unicycle's
exact step."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

import diffdrive as dd
from diffdrive.odometry import Odometry

WHEELS = dd.WheelCalibration(right_radius=0.031, left_radius=0.0297, half_track=0.112)


def arc_in_50_digits(pose: list[float], v: float, w: float, dt: float) -> list[float]:
    """``(x, y)`` after holding ``(v, w)`` for ``dt``: the literal arc formula, which
    cancels in floating point at small turns but not with 50 significant digits."""
    with mpmath.workdps(50):
        x, y, psi = (mpmath.mpf(p) for p in pose)
        v_, w_, dt_ = mpmath.mpf(v), mpmath.mpf(w), mpmath.mpf(dt)
        turn = w_ * dt_
        if turn == 0:
            return [float(x + v_ * dt_ * mpmath.cos(psi)), float(y + v_ * dt_ * mpmath.sin(psi))]
        radius = v_ / w_
        return [
            float(x + radius * (mpmath.sin(psi + turn) - mpmath.sin(psi))),
            float(y - radius * (mpmath.cos(psi + turn) - mpmath.cos(psi))),
        ]


@pytest.mark.parametrize("turn", [1e-12, 1e-9, 1e-7, 1e-6, 3e-6, 1e-5, 9.99e-5, 1.001e-4, 1e-3, 0.1, 1.0, math.pi])
@pytest.mark.parametrize("psi", [0.0, 0.7, -2.9])
def test_exact_arc_is_accurate_at_every_turn_size(turn: float, psi: float) -> None:
    pose = [0.5, -0.25, psi]
    for sign in (1.0, -1.0):
        v, w, dt = 1.3, sign * turn / 0.5, 0.5
        end = dd.se2_exp(pose, [v, 0.0, w], dt)
        x, y = arc_in_50_digits(pose, v, w, dt)
        assert abs(end[0] - x) < 1e-15 and abs(end[1] - y) < 1e-15
        assert end[2] == psi + w * dt


def test_literal_arc_formula_loses_what_the_exact_arc_keeps() -> None:
    # Near |dpsi| = 1e-6 the literal formula in float64 is off by up to ~1e-10 m.
    psi = np.linspace(-3.0, 3.0, 301)
    ds, turn = 1.0, 1e-6
    literal = ds / turn * (np.sin(psi + turn) - np.sin(psi))
    poses = np.column_stack([np.zeros_like(psi), np.zeros_like(psi), psi])
    chord = dd.se2_exp(poses, [ds, 0.0, turn], 1.0)[:, 0]
    reference = np.array([arc_in_50_digits([0.0, 0.0, p], ds, turn, 1.0)[0] for p in psi])
    assert np.max(np.abs(literal - reference)) > 1e-11
    assert np.max(np.abs(chord - reference)) < 1e-15


def wheel_angles(v: float, w: float, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative angles for constant ``(v, w)``: ``(v ± b w)/r`` per wheel, times t."""
    b = WHEELS.half_track
    return (v + b * w) / WHEELS.right_radius * times, (v - b * w) / WHEELS.left_radius * times


def irregular_times(end: float, seed: int) -> np.ndarray:
    steps = np.random.default_rng(seed).uniform(0.002, 0.018, size=400)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    return t[t < end]


@pytest.mark.parametrize(("v", "w"), [(0.8, 0.0), (0.0, -2.1), (0.6, 0.75)], ids=["straight", "rotation", "arc"])
def test_straight_rotation_and_arc_equal_the_exact_step(v: float, w: float) -> None:
    start = [0.4, -1.1, 0.9]
    times = irregular_times(2.0, 3)
    right, left = wheel_angles(v, w, times)
    end = dd.odometry_path(WHEELS, start, right, left)[-1]
    t = times[-1]
    exact = dd.Unicycle().step(start, (v, w), t, method="exact")
    np.testing.assert_allclose(end, exact, rtol=0, atol=1e-12)
    # The circle, written here (its centre and radius).
    if w == 0.0:
        closed = [start[0] + v * t * math.cos(start[2]), start[1] + v * t * math.sin(start[2]), start[2]]
    else:
        psi = start[2] + w * t
        closed = [start[0] + v / w * (math.sin(psi) - math.sin(start[2])),
                  start[1] - v / w * (math.cos(psi) - math.cos(start[2])), psi]
    np.testing.assert_allclose(end, closed, rtol=0, atol=1e-12)


def test_batched_odometry_at_irregular_times_per_robot_calibrations() -> None:
    calibrations = [
        WHEELS,
        dd.WheelCalibration(right_radius=0.05, left_radius=0.049, half_track=0.2),
        dd.WheelCalibration(right_radius=0.02, left_radius=0.021, half_track=0.08),
    ]
    motions = [(0.5, 0.0), (0.0, 1.5), (0.3, -0.4)]
    starts = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, -0.5], [-3.0, 0.5, 2.0]])
    grids = [irregular_times(1.0, s) for s in (1, 2, 3)]
    n = min(len(g) for g in grids)
    odo = Odometry(calibrations, starts)
    logs = []
    for c, (v, w), g in zip(calibrations, motions, grids):
        b = c.half_track
        logs.append(((v + b * w) / c.right_radius * g, (v - b * w) / c.left_radius * g))
    for k in range(n):
        odo.update([g[k] for g in grids], [lg[0][k] for lg in logs], [lg[1][k] for lg in logs])
    for i, ((v, w), g) in enumerate(zip(motions, grids)):
        exact = dd.Unicycle().step(starts[i], (v, w), g[n - 1], method="exact")
        np.testing.assert_allclose(odo.poses[i], exact, rtol=0, atol=1e-12)
        np.testing.assert_allclose(odo.velocities[i], (v, w), rtol=0, atol=1e-12)
    assert odo.robots == 3


def test_gyro_heading_replaces_the_encoder_heading() -> None:
    right = np.array([0.0, 10.0, 20.0, 30.0])
    left = np.array([0.0, 9.0, 18.0, 27.0])  # the left wheel slips
    gyro = np.full(4, 0.2)
    path = dd.odometry_path(WHEELS, [0.0, 0.0, 0.2], right, left, gyro)
    distance = 0.5 * (WHEELS.right_radius * 30.0 + WHEELS.left_radius * 27.0)
    np.testing.assert_allclose(path[-1], [distance * math.cos(0.2), distance * math.sin(0.2), 0.2], atol=1e-15)
    odo = Odometry(WHEELS, [[0.0, 0.0, 0.2]])
    for k in range(1, 4):
        odo.update_increments([0.1], [right[k] - right[k - 1]], [left[k] - left[k - 1]], [0.0])
    np.testing.assert_allclose(odo.poses[0], path[-1], atol=1e-15)
    assert odo.velocities[0, 1] == 0.0


def test_log_and_exp_round_trip_for_turns_from_1e_minus_9_to_pi() -> None:
    turns = np.concatenate([np.geomspace(1e-9, math.pi, 200), -np.geomspace(1e-9, math.pi, 200)])
    dt = 0.25
    twists = np.column_stack([np.full_like(turns, 0.8), np.full_like(turns, 0.1), turns / dt])
    start = np.array([1.0, -2.0, 0.3])
    ends = dd.se2_exp(start, twists, dt)
    back = dd.se2_log(start, ends, dt)
    np.testing.assert_allclose(back, twists, rtol=1e-12, atol=1e-12)
    again = dd.se2_exp(start, back, dt)
    np.testing.assert_allclose(again, ends, rtol=0, atol=1e-12)
    # Without lateral speed, the log of a unicycle's exact step has none.
    unicycle = np.array([dd.Unicycle().step(start, (0.5, w), dt, method="exact") for w in turns[:50] / dt])
    assert np.max(np.abs(dd.se2_log(start, unicycle, dt)[:, 1])) < 1e-13


def test_bad_arguments_are_named_and_change_nothing() -> None:
    odo = Odometry(WHEELS, np.zeros((2, 3)))
    odo.update([0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="times"):
        odo.update([0.1, 0.0], [1.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="right_angles"):
        odo.update([0.1, 0.1], [1.0, math.nan], [1.0, 1.0])
    with pytest.raises(dd.ParameterError, match="dts"):
        odo.update_increments([0.1, -0.1], [1.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="gyro_headings"):
        odo.update([0.1, 0.1], [1.0, 1.0], [1.0, 1.0], [0.0])
    np.testing.assert_array_equal(odo.poses, np.zeros((2, 3)))
    with pytest.raises(dd.ParameterError, match="dt"):
        dd.se2_exp([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="pose"):
        dd.se2_exp([0.0, 0.0], [1.0, 0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="left_angles"):
        dd.odometry_path(WHEELS, [0.0, 0.0, 0.0], [0.0, 1.0], [0.0])
    with pytest.raises(TypeError, match="calibration"):
        Odometry(3.0, np.zeros((1, 3)))  # type: ignore[arg-type]
