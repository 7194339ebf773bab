"""A user's own controller and model: closed loops around every built-in model
through a Python callable, ``control_period``, ``return_controls``, ``Model``, the
cascade onto the coupled models, ``linearize`` and ``is_controllable`` for every
model and shape, and the one-robot and broadcast shapes. References are written here
in NumPy, step by step with each model's own single-step method."""

from __future__ import annotations

import signal
import time
import tracemalloc
import weakref
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

import diffdrive
from test_rollout import _rollable_models

Array = NDArray[np.float64]


def _gains(nx: int, nu: int) -> Array:
    """A fixed PD-like gain matrix (nu, nx): each input feeds back on a few states."""
    rng = np.random.default_rng(nx * 10 + nu)
    return rng.uniform(-0.5, 0.5, (nu, nx))


def _scale(model: Any) -> float:
    """Inputs of the order of the model's actuator range."""
    name = type(model).__name__
    return {"PwmMotor": 40.0, "PwmCoupledDrive": 40.0, "CoupledDrive": 4.0, "UavEmulator": 2.0}.get(name, 1.0)


def _controller(model: Any) -> Any:
    nx, nu = model.STATE_SIZE, model.INPUT_SIZE
    gains, scale = _gains(nx, nu), _scale(model)

    def law(t: float, states: Array) -> Array:
        assert states.shape[1] == nx and not states.flags.writeable
        return np.clip(scale * np.tanh(-(states @ gains.T) + np.sin(t)), -scale, scale)

    return law


def _reference(model: Any, law: Any, x0: Array, steps: int, dt: float, period: int, method: str) -> tuple[Array, Array]:
    n, nx, nu = x0.shape[0], model.STATE_SIZE, model.INPUT_SIZE
    states = np.empty((n, steps + 1, nx))
    controls = np.empty((n, steps, nu))
    states[:, 0] = x0
    u = np.zeros((n, nu))
    for k in range(steps):
        if k % period == 0:
            seen = states[:, k].copy()
            seen.flags.writeable = False
            u = np.asarray(law(k * dt, seen), dtype=float)
        controls[:, k] = u
        for i in range(n):
            states[i, k + 1] = model.step(states[i, k], u[i], dt, method=method)
    return states, controls


@pytest.mark.parametrize(("model", "nx", "nu"), _rollable_models(), ids=lambda m: type(m).__name__)
@pytest.mark.parametrize("period", [1, 3])
def test_a_python_controller_closes_the_loop_around_every_model(model: Any, nx: int, nu: int, period: int) -> None:
    rng = np.random.default_rng(3)
    n, steps, dt = 4, 24, 0.002
    x0 = rng.uniform(-1, 1, (n, nx))
    law = _controller(model)
    states, controls = diffdrive.rollout_closed_loop(
        model, law, x0, steps, dt, control_period=period, return_controls=True
    )
    want, want_u = _reference(model, law, x0, steps, dt, period, "rk4")
    scale = max(1.0, float(np.abs(want).max()))
    assert np.abs(states - want).max() <= 1e-12 * scale
    assert np.abs(controls - want_u).max() <= 1e-12 * max(1.0, float(np.abs(want_u).max()))
    # Inputs are held between controller calls.
    for k in range(steps):
        if k % period:
            np.testing.assert_array_equal(controls[:, k], controls[:, k - 1])
    final, last = diffdrive.rollout_closed_loop(
        model, law, x0, steps, dt, control_period=period, return_controls=True, final_only=True
    )
    assert np.abs(final - want[:, -1]).max() <= 1e-12 * scale
    np.testing.assert_allclose(last, want_u[:, -1], rtol=0, atol=1e-12 * scale)


def test_control_period_calls_the_controller_every_k_steps() -> None:
    times: list[float] = []

    def law(t: float, x: Array) -> Array:
        times.append(t)
        return np.tile([1.0, 0.5], (len(x), 1))

    diffdrive.rollout_closed_loop(diffdrive.Unicycle(), law, np.zeros((3, 3)), 10, 0.1, control_period=4)
    np.testing.assert_allclose(times, [0.0, 0.4, 0.8])


def _user_unicycle() -> diffdrive.Model:
    def f(x: Array, u: Array) -> Array:
        return np.stack([u[:, 0] * np.cos(x[:, 2]), u[:, 0] * np.sin(x[:, 2]), u[:, 1]], axis=1)

    return diffdrive.Model(f, 3, 2, state_names=["x", "y", "psi"], state_units=["m", "m", "rad"])


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_a_user_model_reproduces_the_unicycle(method: str) -> None:
    rng = np.random.default_rng(1)
    x0, u = rng.normal(size=(6, 3)), rng.normal(size=(6, 50, 2))
    model = _user_unicycle()
    got = diffdrive.rollout(model, x0, u, 0.01, method=method)
    want = diffdrive.rollout(diffdrive.Unicycle(), x0, u, 0.01, method=method)
    assert np.abs(got - want).max() <= 1e-12
    fin = diffdrive.rollout(model, x0, u, 0.01, method=method, final_only=True)
    assert np.abs(fin - want[:, -1]).max() <= 1e-12
    one = model.step(x0[0], u[0, 0], 0.01, method=method)
    np.testing.assert_allclose(one, diffdrive.Unicycle().step(x0[0], u[0, 0], 0.01, method=method), rtol=0, atol=1e-14)
    # Closed loop through a callable, against the built-in model under the same law.
    law = _controller(diffdrive.Unicycle())
    a, ua = diffdrive.rollout_closed_loop(model, law, x0, 30, 0.01, method=method, control_period=2, return_controls=True)
    b, ub = diffdrive.rollout_closed_loop(diffdrive.Unicycle(), law, x0, 30, 0.01, method=method, control_period=2, return_controls=True)
    assert np.abs(a - b).max() <= 1e-12 and np.abs(ua - ub).max() <= 1e-12
    assert model.state_names == ("x", "y", "psi") and model.input_names == ("u0", "u1")
    with pytest.raises(ValueError, match="exact"):
        diffdrive.rollout(model, x0, u, 0.01, method="exact")


def test_a_user_models_linearisation_matches_the_analytic_one() -> None:
    rng = np.random.default_rng(2)
    states, inputs = rng.normal(size=(7, 3)), rng.normal(size=(7, 2))
    a, b = _user_unicycle().linearize(states, inputs)
    assert a.shape == (7, 3, 3) and b.shape == (7, 3, 2)
    for i in range(7):
        psi, v = states[i, 2], inputs[i, 0]
        want_a = np.array([[0, 0, -v * np.sin(psi)], [0, 0, v * np.cos(psi)], [0, 0, 0]])
        want_b = np.array([[np.cos(psi), 0], [np.sin(psi), 0], [0, 1]])
        assert np.abs(a[i] - want_a).max() <= 1e-7 and np.abs(b[i] - want_b).max() <= 1e-7
    a1, b1 = _user_unicycle().linearize(states[0], inputs[0])
    assert a1.shape == (3, 3) and b1.shape == (3, 2)


@pytest.mark.parametrize(("model", "nx", "nu"), _rollable_models(), ids=lambda m: type(m).__name__)
def test_every_model_linearises_and_names_its_states(model: Any, nx: int, nu: int) -> None:
    rng = np.random.default_rng(5)
    x, u = rng.uniform(-1, 1, nx) * 2, rng.uniform(-1, 1, nu) * _scale(model) * 0.5
    a, b = model.linearize(x, u)
    assert a.shape == (nx, nx) and b.shape == (nx, nu)
    # Central differences of the model's own derivative, written here.
    h = 1e-6
    for j in range(nx + nu):
        xp, xm, up, um = x.copy(), x.copy(), u.copy(), u.copy()
        if j < nx:
            xp[j] += h
            xm[j] -= h
        else:
            up[j - nx] += h
            um[j - nx] -= h
        col = (np.array(model.derivative(xp, up)) - np.array(model.derivative(xm, um))) / (2 * h)
        got = a[:, j] if j < nx else b[:, j - nx]
        assert np.abs(got - col).max() <= 1e-6 * max(1.0, float(np.abs(col).max())), j
    batched_a, batched_b = model.linearize(np.tile(x, (3, 1)), u)
    assert batched_a.shape == (3, nx, nx) and batched_b.shape == (3, nx, nu)
    np.testing.assert_array_equal(batched_a[2], a)
    assert len(model.state_names) == nx and len(model.state_units) == nx
    assert len(model.input_names) == nu and len(model.input_units) == nu
    assert all(isinstance(s, str) and s for s in model.state_names + model.input_names)


def test_controller_errors_propagate_with_their_traceback() -> None:
    def failing(t: float, x: Array) -> Array:
        if t > 0.05:
            raise ZeroDivisionError("the user's bug")
        return np.zeros((len(x), 2))

    with pytest.raises(ZeroDivisionError, match="the user's bug") as info:
        diffdrive.rollout_closed_loop(diffdrive.Unicycle(), failing, np.zeros((2, 3)), 20, 0.01)
    assert any(entry.name == "failing" for entry in info.traceback)
    with pytest.raises(ValueError, match=r"step 0 .* has shape \(3,\), expected \(2, 2\)"):
        diffdrive.rollout_closed_loop(diffdrive.Unicycle(), lambda t, x: np.zeros(3), np.zeros((2, 3)), 5, 0.01)
    with pytest.raises(TypeError, match="float64"):
        diffdrive.rollout_closed_loop(diffdrive.Unicycle(), lambda t, x: "fast", np.zeros((2, 3)), 5, 0.01)
    with pytest.raises(ValueError, match="not finite"):
        diffdrive.rollout_closed_loop(diffdrive.Unicycle(), lambda t, x: np.full((2, 2), np.nan), np.zeros((2, 3)), 5, 0.01)
    with pytest.raises(diffdrive.ParameterError, match="control_period"):
        diffdrive.rollout_closed_loop(diffdrive.Unicycle(), lambda t, x: np.zeros((2, 2)), np.zeros((2, 3)), 5, 0.01, control_period=0)
    motor = _rollable_models()[7][0]
    with pytest.raises(diffdrive.ParameterError, match="not admissible"):
        diffdrive.rollout_closed_loop(motor, lambda t, x: np.full((1, 1), 150.0), np.zeros(1), 5, 1e-4)

    def bad_model(x: Array, u: Array) -> Array:
        raise KeyError("inside the model")

    with pytest.raises(KeyError, match="inside the model"):
        diffdrive.rollout(diffdrive.Model(bad_model, 3, 2), np.zeros(3), np.zeros((4, 2)), 0.1)
    with pytest.raises(ValueError, match=r"shape \(2, 2\), expected \(2, 3\)"):
        diffdrive.rollout(diffdrive.Model(lambda x, u: u, 3, 2), np.zeros((2, 3)), np.zeros((2, 4, 2)), 0.1)
    with pytest.raises(TypeError, match="callable"):
        diffdrive.Model("not a function", 3, 2)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="state_size"):
        diffdrive.Model(lambda x, u: x, 0, 2)


@pytest.mark.parametrize("robots", [4, 4096])
def test_ctrl_c_inside_a_controller_stops_the_rollout(robots: int) -> None:
    # Each call takes at least 0.1 ms. At 4096 robots the loop runs on a worker
    # thread and Python handles signals on the main one, which the controller's
    # calls wake at most every 2 ms: the rollout stops some 20 calls after the
    # signal, where the main thread's own 25 ms poll alone would take some 200.
    calls = [0]

    def law(t: float, x: Array) -> Array:
        calls[0] += 1
        if calls[0] == 3:
            signal.raise_signal(signal.SIGINT)
        time.sleep(1e-4)
        return np.zeros((len(x), 2))

    with pytest.raises(KeyboardInterrupt):
        diffdrive.rollout_closed_loop(diffdrive.Unicycle(), law, np.zeros((robots, 3)), 4000, 0.01, final_only=True)
    assert calls[0] < 60


@pytest.mark.parametrize("robots", [5, 1100])
def test_states_a_controller_keeps_stay_as_it_saw_them(robots: int) -> None:
    """The states array is lent again at the next call only when nothing else refers
    to it: an array the controller keeps, a view of it or a weak reference to it
    still shows the states of its own call after the rollout has moved on."""
    rng = np.random.default_rng(5)
    x0 = rng.uniform(-1, 1, (robots, 3))
    seen: list[Array] = []
    kept: list[tuple[int, Array]] = []
    weak: list[tuple[int, Any]] = []

    def law(t: float, states: Array) -> Array:
        i = len(seen)
        for j, ref in weak:
            alive = ref()
            assert alive is None or np.array_equal(alive, seen[j]), (i, j)
        seen.append(states.copy())
        if i % 4 == 0:
            kept.append((i, states))
        elif i % 4 == 1:
            kept.append((i, states[:, 1:]))
        elif i % 4 == 2:
            weak.append((i, weakref.ref(states)))
        return np.stack([1.0 + 0.1 * np.sin(states[:, 2] + t), -states[:, 0]], axis=1)

    states = diffdrive.rollout_closed_loop(diffdrive.Unicycle(), law, x0, 30, 0.01, control_period=3)
    assert len(seen) == 10
    for i, snapshot in enumerate(seen):
        np.testing.assert_array_equal(snapshot, states[:, 3 * i])
    for i, array in kept:
        np.testing.assert_array_equal(array, seen[i] if array.shape[1] == 3 else seen[i][:, 1:])


@pytest.mark.parametrize("robots", [5, 1100])
def test_every_kind_of_controller_result_is_applied_as_returned(robots: int) -> None:
    """A fresh result (read in place), an array the controller reuses and keeps, a
    view into a larger array, float32 and Fortran order (copied or converted) are
    each the inputs applied, and the states are the open loop's of those inputs."""
    rng = np.random.default_rng(6)
    x0 = rng.uniform(-1, 1, (robots, 3))
    reused = np.empty((robots, 2))
    wanted: list[Array] = []

    def law(t: float, states: Array) -> Array:
        i = len(wanted)
        u = np.stack([0.5 + 0.2 * np.cos(states[:, 2] - t), 0.3 * states[:, 1]], axis=1)
        kind = i % 5
        if kind == 0:
            out: Array = u
        elif kind == 1:
            reused[:] = u
            out = reused
        elif kind == 2:
            big = np.zeros((robots, 4))
            big[:, 1:3] = u
            out = big[:, 1:3]
        elif kind == 3:
            out = u.astype(np.float32)  # type: ignore[assignment]
        else:
            out = np.asfortranarray(u)
        wanted.append(np.asarray(out, dtype=np.float64).copy())
        return out

    states, controls = diffdrive.rollout_closed_loop(
        diffdrive.Unicycle(), law, x0, 20, 0.01, return_controls=True, control_period=2
    )
    assert len(wanted) == 10
    for k in range(20):
        np.testing.assert_array_equal(controls[:, k], wanted[k // 2])
    np.testing.assert_array_equal(states, diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 0.01))


def test_returned_controls_match_the_laws_at_the_returned_states() -> None:
    tracker = diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=(2.0, 2.0),
        reference=diffdrive.CircleReference(center=(0.0, 0.0), radius=1.0, angular_rate=0.5, robots=3),
    )
    states, controls = diffdrive.rollout_closed_loop(
        diffdrive.Unicycle(), tracker, np.zeros((3, 3)), 40, 0.01, return_controls=True, control_period=4
    )
    for n in range(3):
        for k in range(40):
            held = k - k % 4
            want = tracker.control(n, held * 0.01, states[n, held])
            np.testing.assert_allclose(controls[n, k], want, rtol=0, atol=1e-12)
    # Open loop: the applied inputs are the controls as broadcast.
    u = np.arange(10.0).reshape(1, 5, 2)
    _, applied = diffdrive.rollout(diffdrive.Unicycle(), np.zeros((3, 3)), u, 0.01, return_controls=True)
    np.testing.assert_array_equal(applied, np.broadcast_to(u, (3, 5, 2)))
    _, last = diffdrive.rollout(diffdrive.Unicycle(), np.zeros((3, 3)), u, 0.01, return_controls=True, final_only=True)
    np.testing.assert_array_equal(last, np.broadcast_to(u[:, -1], (3, 2)))


def _circle_error(states: Array, dt: float, settle: float, robots: int) -> float:
    worst = 0.0
    for n in range(robots):
        phase = 2 * np.pi * n / robots
        k = np.arange(int(settle / dt), states.shape[1])
        hand = states[n, k, :2] + 0.1 * np.stack([np.cos(states[n, k, 2]), np.sin(states[n, k, 2])], axis=1)
        want = np.stack([np.cos(0.5 * k * dt + phase), np.sin(0.5 * k * dt + phase)], axis=1)
        worst = max(worst, float(np.abs(np.linalg.norm(hand - want, axis=1)).max()))
    return worst


def test_the_tracker_drives_the_coupled_model_through_the_cascade() -> None:
    from conftest import w2_model

    drive = w2_model()
    tracker = diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=(2.0, 2.0),
        reference=diffdrive.CircleReference(center=(0.0, 0.0), radius=1.0, angular_rate=0.5, robots=4),
    )
    cascade = diffdrive.WheelSpeedCascade(controller=tracker, drive=drive, gain=0.02, limit=6.0)
    dt = 0.002
    states, volts = diffdrive.rollout_closed_loop(
        drive, cascade, np.array([0.3, -0.2, 0.0, 0.0, 0.0]), 10000, dt, robots=4, return_controls=True
    )
    early, late = _circle_error(states, dt, 5.0, 4), _circle_error(states, dt, 15.0, 4)
    assert late < 0.05 and late <= early, (early, late)
    assert np.abs(volts).max() <= 6.0
    np.testing.assert_allclose(cascade.control(0, 0.0, states[0, 0]), volts[0, 0], rtol=0, atol=1e-12)
    with pytest.raises(TypeError, match="CoupledDrive"):
        diffdrive.rollout_closed_loop(diffdrive.Unicycle(), cascade, np.zeros(3), 10, dt, robots=4)


def test_is_controllable_agrees_with_python_controls_ctrb_rank() -> None:
    control = pytest.importorskip("control")
    rng = np.random.default_rng(11)
    agree = 0
    for n in range(1, 13):
        for m in (1, 2, 3):
            a, b = rng.normal(size=(n, n)), rng.normal(size=(n, m))
            if n > 2 and rng.random() < 0.5:
                # A hidden uncontrollable mode: block-triangular in random coordinates.
                a[-1, :-1] = 0.0
                b[-1, :] = 0.0
                t = np.linalg.qr(rng.normal(size=(n, n)))[0]
                a, b = t @ a @ t.T, t @ b
            want = np.linalg.matrix_rank(control.ctrb(a, b)) == n
            assert diffdrive.is_controllable(a, b) == want, (n, m)
            agree += 1
    assert agree == 36
    assert not diffdrive.is_controllable(np.eye(4), np.ones((4, 1)))
    with pytest.raises(ValueError, match="`b`"):
        diffdrive.is_controllable(np.eye(3), np.ones((4, 1)))


def test_one_robot_shapes_and_broadcast_controls() -> None:
    model = diffdrive.Unicycle()
    u = np.random.default_rng(0).normal(size=(20, 2))
    one = diffdrive.rollout(model, np.zeros(3), u, 0.01)
    assert one.shape == (21, 3)
    np.testing.assert_array_equal(one, diffdrive.rollout(model, np.zeros((1, 3)), u[None], 0.01)[0])
    states, applied = diffdrive.rollout(model, np.zeros(3), u, 0.01, return_controls=True)
    assert states.shape == (21, 3) and applied.shape == (20, 2)
    out = np.empty((21, 3))
    assert diffdrive.rollout(model, np.zeros(3), u, 0.01, out=out) is out
    np.testing.assert_array_equal(out, one)
    with pytest.raises(ValueError, match="steps="):
        diffdrive.rollout(model, np.zeros(3), np.ones((1, 1, 2)), 0.01)
    held = diffdrive.rollout(model, np.zeros(3), np.ones((1, 1, 2)), 0.01, steps=5)
    assert held.shape == (1, 6, 3)
    # A stride-0 control of 4096 x 20000 steps (1.3 GB if materialised) is read in
    # place: the rollout allocates only its (4096, 3) output.
    big = np.broadcast_to(np.array([1.0, 0.2]), (4096, 20000, 2))
    tracemalloc.start()
    final = diffdrive.rollout(model, np.zeros(3), big, 1e-3, final_only=True)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 10 * 2**20, peak
    np.testing.assert_allclose(final[0], final[4095])
    np.testing.assert_allclose(final[0], model.step((0, 0, 0), (1.0, 0.2), 20.0, method="exact"), atol=1e-9)
