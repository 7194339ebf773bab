"""Batched rollouts against independent references (benchmark workloads W1-W3,
crates/core/doc/benchmarks.md)."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest
from conftest import (
    Array,
    coupled_f,
    numpy_rk4,
    unicycle_f,
    w1_inputs,
    w2_inputs,
    w2_model,
)
from scipy.integrate import solve_ivp

import diffdrive

N, T = 64, 1000


def test_w1_matches_numpy_rk4() -> None:
    x0, u = w1_inputs(N, T)
    got = diffdrive.rollout(diffdrive.Unicycle(), x0, u, 0.01)
    want = numpy_rk4(unicycle_f, x0, u, 0.01)
    assert got.shape == (N, T + 1, 3) and got.dtype == np.float64
    assert np.max(np.abs(got - want)) <= 1e-12


def test_w2_matches_numpy_rk4(coupled: diffdrive.CoupledDrive) -> None:
    x0, u = w2_inputs(N, T)
    got = diffdrive.rollout(coupled, x0, u, 0.001)
    want = numpy_rk4(coupled_f, x0, u, 0.001)
    assert got.shape == (N, T + 1, 5)
    # Wheel speeds reach ~180 rad/s: compare relative to the state's scale.
    scale = np.maximum(1.0, np.abs(want))
    assert np.max(np.abs(got - want) / scale) <= 1e-12


def test_final_only_is_the_last_row() -> None:
    x0, u = w1_inputs(N, 200)
    full = diffdrive.rollout(diffdrive.Unicycle(), x0, u, 0.01)
    last = diffdrive.rollout(diffdrive.Unicycle(), x0, u, 0.01, final_only=True)
    assert last.shape == (N, 3)
    np.testing.assert_array_equal(last, full[:, -1])


def _solve_ivp_unicycle(x0: Array, u: Array, dt: float) -> Array:
    """Reference with the inputs held per interval: one solve_ivp per interval."""
    x = x0.copy()
    for v, w in u:
        sol = solve_ivp(
            lambda _t, s: [v * np.cos(s[2]), v * np.sin(s[2]), w],
            (0.0, dt),
            x,
            method="DOP853",
            rtol=1e-10,
            atol=1e-12,
        )
        x = sol.y[:, -1]
    return x


def _inputs(t: int, dt: float) -> Array:
    times = np.arange(t) * dt
    return np.stack([0.8 + 0.3 * np.sin(1.3 * times), 1.5 * np.cos(0.7 * times)], axis=1)


def test_unicycle_rk4_error_against_solve_ivp_is_fourth_order() -> None:
    x0 = np.array([0.1, -0.2, 0.3])
    errors = []
    for dt in (0.2, 0.1):
        t = int(round(4.0 / dt))
        u = _inputs(t, dt)
        reference = _solve_ivp_unicycle(x0, u, dt)
        got = diffdrive.rollout(diffdrive.Unicycle(), x0, u[None], dt, final_only=True)[0]
        errors.append(np.max(np.abs(got - reference)))
        # The closed-form arc agrees with solve_ivp to its tolerance.
        exact = diffdrive.rollout(
            diffdrive.Unicycle(), x0, u[None], dt, final_only=True, method="exact"
        )[0]
        assert np.max(np.abs(exact - reference)) < 1e-8
    # RK4's local error is O(dt^5) per step, so the global error drops ~16x per halving
    # and is far above solve_ivp's tolerance at these steps.
    ratio = errors[0] / errors[1]
    assert 12.0 < ratio < 20.0, (errors, ratio)
    assert 1e-7 < errors[0] < 1e-3


def test_euler_is_first_order() -> None:
    x0 = np.zeros(3)
    errors = []
    for dt in (0.02, 0.01):
        t = int(round(2.0 / dt))
        u = _inputs(t, dt)
        exact = diffdrive.rollout(diffdrive.Unicycle(), x0, u[None], dt, final_only=True, method="exact")
        euler = diffdrive.rollout(diffdrive.Unicycle(), x0, u[None], dt, final_only=True, method="euler")
        errors.append(np.max(np.abs(euler - exact)))
    assert 1.8 < errors[0] / errors[1] < 2.2


def test_singleton_dimensions_broadcast() -> None:
    x0, u = w1_inputs(8, 50)
    model = diffdrive.Unicycle()
    tiled = diffdrive.rollout(model, np.repeat(x0[:1], 8, axis=0), u, 0.01)
    np.testing.assert_array_equal(diffdrive.rollout(model, x0[:1], u, 0.01), tiled)
    np.testing.assert_array_equal(diffdrive.rollout(model, x0[0], u, 0.01), tiled)
    shared_u = np.repeat(u[:1], 8, axis=0)
    np.testing.assert_array_equal(
        diffdrive.rollout(model, x0, u[:1], 0.01), diffdrive.rollout(model, x0, shared_u, 0.01)
    )
    held = np.repeat(u[:, :1], 50, axis=1)
    np.testing.assert_array_equal(
        diffdrive.rollout(model, x0, u[:, :1], 0.01, steps=50),
        diffdrive.rollout(model, x0, held, 0.01),
    )
    # Everything singleton but the model list.
    models = [model] * 5
    out = diffdrive.rollout(models, x0[0], u[:1, :1], 0.01, steps=3)
    assert out.shape == (5, 4, 3)


def test_zero_steps_returns_the_initial_states() -> None:
    x0, _ = w1_inputs(4, 1)
    out = diffdrive.rollout(diffdrive.Unicycle(), x0, np.zeros((4, 0, 2)), 0.01)
    assert out.shape == (4, 1, 3)
    np.testing.assert_array_equal(out[:, 0], x0)


def test_out_is_written_in_place() -> None:
    x0, u = w1_inputs(N, 100)
    out = np.full((N, 101, 3), np.nan)
    result = diffdrive.rollout(diffdrive.Unicycle(), x0, u, 0.01, out=out)
    assert result is out
    np.testing.assert_array_equal(out, diffdrive.rollout(diffdrive.Unicycle(), x0, u, 0.01))
    final = np.empty((N, 3))
    assert diffdrive.rollout(diffdrive.Unicycle(), x0, u, 0.01, out=final, final_only=True) is final
    np.testing.assert_array_equal(final, out[:, -1])


def test_per_robot_models() -> None:
    x0, u = w2_inputs(6, 300)
    base = w2_model()
    models = [
        diffdrive.CoupledDrive(
            chassis=diffdrive.Chassis(
                mass=1.0 + 0.2 * i, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06
            ),
            right=base.right,
        )
        for i in range(6)
    ]
    batch = diffdrive.rollout(models, x0, u, 0.001)
    for i, m in enumerate(models):
        alone = diffdrive.rollout(m, x0[i], u[i : i + 1], 0.001)
        np.testing.assert_array_equal(batch[i], alone[0])
    assert not np.array_equal(batch[0], batch[5])


def test_non_contiguous_and_integer_inputs_are_converted() -> None:
    x0, u = w1_inputs(8, 40)
    model = diffdrive.Unicycle()
    want = diffdrive.rollout(model, x0, u, 0.01)
    wide = np.zeros((8, 80, 2))
    wide[:, ::2] = u
    np.testing.assert_array_equal(diffdrive.rollout(model, x0, wide[:, ::2], 0.01), want)
    np.testing.assert_array_equal(diffdrive.rollout(model, np.asfortranarray(x0), np.asfortranarray(u), 0.01), want)
    ints = diffdrive.rollout(model, np.zeros((2, 3), dtype=np.int32), np.ones((1, 5, 2), dtype=np.int64), 0.1)
    floats = diffdrive.rollout(model, np.zeros((2, 3)), np.ones((1, 5, 2)), 0.1)
    np.testing.assert_array_equal(ints, floats)
    nested = diffdrive.rollout(model, [0.0, 0.0, 0.0], [[[1, 0], [1, 0]]], 0.1)
    assert nested.shape == (1, 3, 3)
    big_endian = diffdrive.rollout(model, x0.astype(">f8"), u.astype(">f8"), 0.01)
    np.testing.assert_array_equal(big_endian, want)


def _w3_reference(n: int, t: int, dt: float) -> Array:
    """W3 written out in NumPy: the tracker of notes §8 around the RK4 above."""
    length, gain = 0.1, 2.0
    phase = 2 * np.pi * np.arange(n) / n
    x = np.zeros((n, 3))
    out = np.empty((n, t + 1, 3))
    out[:, 0] = x
    for k in range(t):
        time = k * dt
        zd = np.stack([np.cos(0.5 * time + phase), np.sin(0.5 * time + phase)], axis=1)
        zd_dot = 0.5 * np.stack([-np.sin(0.5 * time + phase), np.cos(0.5 * time + phase)], axis=1)
        c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
        z = x[:, :2] + length * np.stack([c, s], axis=1)
        u = zd_dot + gain * (zd - z)
        inputs = np.stack([c * u[:, 0] + s * u[:, 1], (-s * u[:, 0] + c * u[:, 1]) / length], axis=1)
        x = numpy_rk4(unicycle_f, x, inputs[:, None, :], dt)[:, -1]
        out[:, k + 1] = x
    return out


def _w3_tracker(n: int) -> diffdrive.HandTracker:
    return diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=2.0,
        reference=diffdrive.CircleReference(center=(0.0, 0.0), radius=1.0, angular_rate=0.5, robots=n),
    )


def test_w3_closed_loop_matches_numpy() -> None:
    n, t = 64, 400
    got = diffdrive.rollout_closed_loop(diffdrive.Unicycle(), _w3_tracker(n), np.zeros((n, 3)), t, 0.01)
    want = _w3_reference(n, t, 0.01)
    assert np.max(np.abs(got - want)) <= 1e-12
    shared = diffdrive.rollout_closed_loop(
        diffdrive.Unicycle(), _w3_tracker(n), np.zeros(3), t, 0.01, robots=n, final_only=True
    )
    np.testing.assert_array_equal(shared, got[:, -1])
    # The hand error decays like exp(-K t) towards the circle.
    hand = diffdrive.HandPoint(offset=0.1)
    z1, z2 = hand.position(got[:, -1, 0], got[:, -1, 1], got[:, -1, 2])
    assert np.max(np.abs(np.hypot(z1, z2) - 1.0)) < 1e-3


def test_gil_is_released_and_threads_agree() -> None:
    x0, u = w1_inputs(256, 400)
    model = diffdrive.Unicycle()
    want = diffdrive.rollout(model, x0, u, 0.01)
    results: list[Array] = []

    def work() -> None:
        results.append(diffdrive.rollout(model, x0, u, 0.01))

    threads = [threading.Thread(target=work) for _ in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(results) == 4
    for r in results:
        np.testing.assert_array_equal(r, want)


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_step_agrees_with_a_one_step_rollout(method: str, coupled: diffdrive.CoupledDrive) -> None:
    state, inputs = (0.1, 0.2, 0.3, 4.0, 5.0), (6.0, 3.0)
    one = diffdrive.rollout(coupled, state, [[inputs]], 0.001, steps=1, method=method, final_only=True)[0]
    np.testing.assert_allclose(coupled.step(state, inputs, 0.001, method=method), one, rtol=0, atol=1e-13)


def _rollable_models() -> list[tuple[object, int, int]]:
    motor = diffdrive.DcMotor(
        resistance=2, torque_constant=0.01, speed_constant=0.01, gear_ratio=19, rotor_inertia=1e-6,
        load_inertia=4.6e-4, viscous_friction=2e-4,
    )
    geometry = diffdrive.WheelGeometry(wheel_radius=0.03, half_track=0.06)
    speed_map = diffdrive.SpeedMap.from_motor_model(motor, supply_voltage=6.0)
    base = w2_model()
    return [
        (diffdrive.Unicycle(), 3, 2),
        (base, 5, 2),
        (diffdrive.CoupledDrive(chassis=base.chassis, right=base.right, rolling_resistance=0.3), 5, 2),
        (diffdrive.PwmCoupledDrive.from_motors(
            chassis=base.chassis, right_motor=motor, hub_and_wheel_inertia=1e-5, supply_voltage=6.0), 5, 2),
        (motor, 1, 1),
        (motor.first_order(), 1, 1),
        (motor.current_driven(), 1, 1),
        (diffdrive.PwmMotor(motor=motor, supply_voltage=6.0), 1, 1),
        (diffdrive.MasterSlaveDrive.from_motor(diffdrive.MasterSlave(ratio=0.3, geometry=geometry), motor), 2, 1),
        (diffdrive.HandPointUnicycle(hand=diffdrive.HandPoint(offset=0.1)), 3, 2),
        (diffdrive.ConstrainedUnicycle(min_speed=0.1, max_speed=0.5, max_turn_rate=1.0), 3, 2),
        (diffdrive.UavEmulator(drive=diffdrive.UavDrive(speed_map=speed_map, geometry=geometry), speed_fraction=0.5), 3, 1),
        (diffdrive.WheelKinematics(
            calibration=diffdrive.WheelCalibration(right_radius=0.031, left_radius=0.029, half_track=0.1)), 3, 2),
    ]


@pytest.mark.parametrize(("model", "nx", "nu"), _rollable_models(), ids=lambda m: type(m).__name__)
def test_rollout_equals_repeated_single_steps(model: Any, nx: int, nu: int) -> None:
    """Every model's batched rollout (fast kernel or generic path) equals its own
    single-step calls, robot by robot."""
    rng = np.random.default_rng(7)
    n, t, dt = 5, 60, 0.002
    x0 = rng.uniform(-1, 1, (n, nx))
    u = rng.uniform(-1, 1, (n, t, nu)) * (50.0 if nu == 2 and nx == 5 else 1.0)
    assert model.STATE_SIZE == nx and model.INPUT_SIZE == nu
    for method in ("rk4", "euler"):
        out = diffdrive.rollout(model, x0, u, dt, method=method)
        for i in range(n):
            x = tuple(x0[i])
            for k in range(t):
                x = model.step(x, u[i, k], dt, method=method)
            scale = max(1.0, float(np.max(np.abs(x))))
            assert np.max(np.abs(np.array(x) - out[i, -1])) <= 1e-12 * scale


def _writes_everything(run: Any, shape: tuple[int, ...]) -> None:
    """`run(out=...)` into a NaN-filled `out=` leaves no NaN and equals `run()`
    into a fresh output."""
    out = np.full(shape, np.nan)
    run(out=out)
    assert not np.isnan(out).any(), "values of out= left unwritten"
    np.testing.assert_array_equal(run(), out)


@pytest.mark.parametrize("final_only", [False, True], ids=["A", "B"])
@pytest.mark.parametrize(("model", "nx", "nu"), _rollable_models(), ids=lambda m: type(m).__name__)
def test_every_rollout_writes_every_value_of_its_output(
    model: Any, nx: int, nu: int, final_only: bool
) -> None:
    """A fresh output is allocated uninitialised (`numpy.empty`), so a rollout must
    write each of its values: a NaN-filled `out=` comes back with none left and
    equal to the fresh result, for a batch that pads its last lane block (13
    robots) and ends mid-tile (37 steps), on one thread and two."""
    rng = np.random.default_rng(3)
    n, t, dt = 13, 37, 0.002
    x0 = rng.uniform(-1, 1, (n, nx))
    u = rng.uniform(-1, 1, (n, t, nu)) * (50.0 if nu == 2 and nx == 5 else 1.0)
    shape = (n, nx) if final_only else (n, t + 1, nx)
    for threads in (1, 2):
        _writes_everything(
            lambda **kw: diffdrive.rollout(model, x0, u, dt, final_only=final_only, threads=threads, **kw),
            shape,
        )


@pytest.mark.parametrize("final_only", [False, True], ids=["A", "B"])
def test_closed_loops_and_user_models_write_every_value_of_their_output(final_only: bool) -> None:
    """As above for a built-in controller, a Python controller (every step and
    every 3 steps), a user `Model` open and closed loop."""
    n, t, dt = 13, 37, 0.01
    x0 = np.random.default_rng(4).uniform(-1, 1, (n, 3))
    u = np.random.default_rng(5).uniform(-1, 1, (n, t, 2))
    shape = (n, 3) if final_only else (n, t + 1, 3)

    def law(time: float, x: np.ndarray) -> np.ndarray:
        return np.stack([0.5 - 0.1 * x[:, 0], -x[:, 2] + 0.1 * time], axis=1)

    user = diffdrive.Model(unicycle_f, 3, 2)
    runs = [
        lambda **kw: diffdrive.rollout_closed_loop(
            diffdrive.Unicycle(), _w3_tracker(n), x0, t, dt, final_only=final_only, **kw
        ),
        lambda **kw: diffdrive.rollout_closed_loop(
            diffdrive.Unicycle(), law, x0, t, dt, final_only=final_only, **kw
        ),
        lambda **kw: diffdrive.rollout_closed_loop(
            diffdrive.Unicycle(), law, x0, t, dt, final_only=final_only, control_period=3, **kw
        ),
        lambda **kw: diffdrive.rollout(user, x0, u, dt, final_only=final_only, **kw),
        lambda **kw: diffdrive.rollout_closed_loop(user, law, x0, t, dt, final_only=final_only, **kw),
    ]
    for run in runs:
        _writes_everything(run, shape)
