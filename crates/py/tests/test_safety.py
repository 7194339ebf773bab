"""Numerical safety and resources from Python (issue 6, items 3 and 4).

- NaN or inf in a rollout is reported with the robot and the step (``check_finite``).
- A step past RK4's stability limit is refused, naming the limit.
- An output that cannot fit in memory fails up front, with its size, and quickly.
- A long rollout stops on Ctrl-C within a fraction of a second and does not leave a
  caller's ``out=`` looking like a finished result.

The memory tests run in a child process with an address-space limit, so that a
binding which did try to allocate (and then write) terabytes cannot harm the machine.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Callable

import numpy as np
import pytest
from conftest import W2, w1_inputs, w2_inputs, w2_model
from hypothesis import given
from hypothesis import strategies as st

import diffdrive

# --------------------------------------------------------------------------------
# NaN and inf
# --------------------------------------------------------------------------------


@given(
    robots=st.integers(1, 6),
    steps=st.integers(1, 20),
    bad=st.lists(st.tuples(st.integers(0, 5), st.integers(0, 19), st.integers(0, 1)),
                 min_size=1, max_size=4),
    value=st.sampled_from([math.nan, math.inf, -math.inf]),
    coupled=st.booleans(),
    final_only=st.booleans(),
)
def test_non_finite_control_is_reported_with_robot_and_step(
    robots: int, steps: int, bad: list[tuple[int, int, int]], value: float, coupled: bool,
    final_only: bool,
) -> None:
    """The lowest robot with a bad input, at the first step whose end state is bad."""
    bad = [(r, k, j) for r, k, j in bad if r < robots and k < steps]
    if coupled:
        model: diffdrive.Unicycle | diffdrive.CoupledDrive = w2_model()
        x0, controls = w2_inputs(robots, steps)
    else:
        model = diffdrive.Unicycle()
        x0, controls = w1_inputs(robots, steps)
    for r, k, j in bad:
        controls[r, k, j] = value
    if not bad:
        result = diffdrive.rollout(model, x0, controls, 0.001, check_finite=True, steps=steps)
        assert np.all(np.isfinite(result))
        return
    robot = min(r for r, _, _ in bad)
    step = min(k for r, k, _ in bad if r == robot)
    with pytest.raises(diffdrive.NonFiniteStateError) as caught:
        diffdrive.rollout(model, x0, controls, 0.001, check_finite=True, final_only=final_only, steps=steps)
    assert re.search(rf"\brobot {robot}\b.*\bstep {step}\b", str(caught.value)), (
        str(caught.value), robot, step)


def test_non_finite_initial_state_is_step_zero() -> None:
    x0 = np.zeros((3, 3))
    x0[2, 1] = math.nan
    with pytest.raises(diffdrive.NonFiniteStateError, match=r"robot 2 at step 0"):
        diffdrive.rollout(diffdrive.Unicycle(), x0, np.ones((1, 4, 2)), 0.01, check_finite=True)


def test_without_the_check_nan_stays_in_its_robot() -> None:
    """With the check off (it is on by default): the NaN robot's rows turn NaN from its
    step on, and the other robots are exactly what they would be without it."""
    x0, controls = w1_inputs(4, 10)
    clean = diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 0.01, check_finite=False)
    controls[1, 6, 0] = math.nan
    dirty = diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 0.01, check_finite=False)
    np.testing.assert_array_equal(np.delete(dirty, 1, axis=0), np.delete(clean, 1, axis=0))
    np.testing.assert_array_equal(dirty[1, :7], clean[1, :7])
    assert np.all(np.isnan(dirty[1, 7:, :2]))


def test_overflow_to_inf_is_reported() -> None:
    """Finite inputs whose state overflows are caught too (not only NaN)."""
    with pytest.raises(diffdrive.NonFiniteStateError, match=r"robot 0 at step 0"):
        diffdrive.rollout(
            diffdrive.Unicycle(), np.zeros(3), np.full((1, 3, 2), 1e308), 10.0, check_finite=True
        )


def test_closed_loop_non_finite_state_is_reported() -> None:
    law = diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=1.0,
        reference=diffdrive.CircleReference(center=(0, 0), radius=1, angular_rate=1, robots=3),
    )
    x0 = np.zeros((3, 3))
    x0[1, 2] = math.inf
    with pytest.raises(diffdrive.NonFiniteStateError, match=r"robot 1 at step 0"):
        diffdrive.rollout_closed_loop(diffdrive.Unicycle(), law, x0, 5, 0.01, check_finite=True)


# --------------------------------------------------------------------------------
# RK4's stability limit
# --------------------------------------------------------------------------------

# Where RK4's amplification factor 1 + z + z²/2 + z³/6 + z⁴/24 returns to 1 on the
# negative real axis, computed here rather than taken from the library.
RK4_BOUND = float(
    max(
        -r.real
        for r in np.roots([1 / 24, 1 / 6, 1 / 2, 1])
        if abs(r.imag) < 1e-9 and r.real < 0
    )
)


def coupled_fastest_rate() -> float:
    """Largest decay rate of W2's wheel modes: eigenvalues of M⁻¹ C (notes §5)."""
    p = W2
    big_a = p["r"] ** 2 * (p["M"] / 4 + p["J"] / (4 * p["b"] ** 2))
    big_b = p["r"] ** 2 * (p["M"] / 4 - p["J"] / (4 * p["b"] ** 2))
    mass = np.array([[p["Je"] + big_a, big_b], [big_b, p["Je"] + big_a]])
    return float(max(np.linalg.eigvals(np.linalg.solve(mass, p["c"] * np.eye(2))).real))


def test_rk4_bound_is_the_known_constant() -> None:
    assert abs(RK4_BOUND - 2.785293563405282) < 1e-12


def test_step_past_rk4_stability_is_refused_naming_the_limit() -> None:
    limit = RK4_BOUND / coupled_fastest_rate()
    x0, controls = w2_inputs(2, 5)
    with pytest.raises(diffdrive.ParameterError) as caught:
        diffdrive.rollout(w2_model(), x0, controls, 1.01 * limit)
    message = str(caught.value)
    assert "`dt`" in message
    numbers = [float(x) for x in re.findall(r"[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?", message)]
    assert any(abs(x - limit) <= 1e-6 * limit for x in numbers), (message, limit)
    # Just inside the limit is accepted.
    result = diffdrive.rollout(w2_model(), x0, controls, 0.99 * limit)
    assert np.all(np.isfinite(result))


# --------------------------------------------------------------------------------
# Output that cannot fit in memory
# --------------------------------------------------------------------------------

CHILD = textwrap.dedent(
    """
    import json, resource, sys, time
    limit = 2 << 30
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    import numpy as np, diffdrive
    call = sys.argv[1]
    law = diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1), gain=1.0,
        reference=diffdrive.CircleReference(center=(0, 0), radius=1, angular_rate=1, robots=1))
    calls = {
        "open": lambda steps: diffdrive.rollout(
            diffdrive.Unicycle(), np.zeros(3), np.zeros((1, 1, 2)), 0.01, steps=steps),
        "closed": lambda steps: diffdrive.rollout_closed_loop(
            diffdrive.Unicycle(), law, np.zeros(3), steps, 0.01),
    }
    start = time.perf_counter()
    try:
        calls[call](int(sys.argv[2]))
        outcome = {"type": None, "message": ""}
    except BaseException as error:
        outcome = {"type": type(error).__name__, "message": str(error),
                   "memory_error": isinstance(error, MemoryError)}
    outcome["seconds"] = time.perf_counter() - start
    print(json.dumps(outcome))
    """
)


def in_child(call: str, steps: int) -> dict[str, object]:
    done = subprocess.run(
        [sys.executable, "-c", CHILD, call, str(steps)],
        capture_output=True, text=True, timeout=120,
        env={**os.environ, "RUST_BACKTRACE": "0"},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    outcome: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return outcome


def physical_memory() -> int:
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def check_refused_up_front(outcome: dict[str, object], nbytes: int) -> None:
    assert outcome["type"] != "PanicException", outcome
    assert outcome.get("memory_error"), outcome
    # The size in the message: as bytes, or in binary units to three figures.
    message = str(outcome["message"])
    assert str(nbytes) in message or re.search(r"\d+(\.\d+)? ?[KMGTPE]i?B", message), message
    assert float(outcome["seconds"]) < 1.0, outcome  # no allocation, no work


@pytest.mark.parametrize("call", ["open", "closed"])
def test_output_past_the_address_space_is_refused(call: str) -> None:
    """More than isize::MAX bytes: the core's own limit."""
    steps = 2**62
    outcome = in_child(call, steps)
    check_refused_up_front(outcome, (steps + 1) * 3 * 8)


@pytest.mark.parametrize("call", ["open", "closed"])
def test_output_larger_than_memory_is_refused_up_front(call: str) -> None:
    """Addressable but far more than the machine has (4x physical memory)."""
    steps = 4 * physical_memory() // (3 * 8)
    outcome = in_child(call, steps)
    check_refused_up_front(outcome, (steps + 1) * 3 * 8)


# --------------------------------------------------------------------------------
# Ctrl-C
# --------------------------------------------------------------------------------


def calibrated_steps(seconds: float) -> int:
    """Steps of a one-robot final-only W1 rollout taking about `seconds` here."""
    x0, controls = w1_inputs(1, 1)
    steps = 200_000
    start = time.perf_counter()
    diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 1e-3, steps=steps, final_only=True)
    elapsed = max(time.perf_counter() - start, 1e-4)
    return int(steps * seconds / elapsed)


def send_sigint() -> None:
    os.kill(os.getpid(), signal.SIGINT)


def interrupt_main() -> None:
    import _thread

    _thread.interrupt_main()


INTERRUPTERS: dict[str, Callable[[], None]] = {
    "SIGINT": send_sigint,
    "interrupt_main": interrupt_main,
}
INTERRUPT_AFTER = 0.2  # s
PROMPT = 0.3  # s: "within a fraction of a second"


def interrupted_rollout(how: str, out: np.ndarray | None) -> float:
    """Run a ~3 s rollout, interrupt it after INTERRUPT_AFTER; return the seconds from
    the interrupt to the KeyboardInterrupt."""
    steps = calibrated_steps(3.0)
    x0, controls = w1_inputs(1, 1)
    timer = threading.Timer(INTERRUPT_AFTER, INTERRUPTERS[how])
    raised_at = None
    start = time.perf_counter()
    try:
        timer.start()
        diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 1e-3, steps=steps,
                          final_only=True, out=out)
        # Not interrupted inside the call: let the pending interrupt land here, inside
        # the try, rather than somewhere later in the test run.
        timer.join()
        time.sleep(0.05)
    except KeyboardInterrupt:
        raised_at = time.perf_counter()
    finally:
        timer.cancel()
    assert raised_at is not None, "the interrupt never arrived"
    return raised_at - (start + INTERRUPT_AFTER)


@pytest.mark.parametrize("how", list(INTERRUPTERS))
def test_ctrl_c_stops_a_long_rollout_promptly(how: str) -> None:
    latency = interrupted_rollout(how, None)
    assert latency < PROMPT, f"KeyboardInterrupt {latency:.3f} s after the interrupt"


def test_interrupted_out_is_not_left_looking_complete() -> None:
    out = np.zeros((1, 3))
    latency = interrupted_rollout("SIGINT", out)
    assert latency < PROMPT
    assert np.all(np.isnan(out)), f"out after an interrupt: {out}"


def test_after_an_interrupt_the_next_rollout_is_normal() -> None:
    """Whatever an interrupt left behind, the next call on the same model is exact."""
    x0, controls = w1_inputs(8, 50)
    expected = diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 0.01)
    timer = threading.Timer(0.05, send_sigint)
    try:
        timer.start()
        diffdrive.rollout(diffdrive.Unicycle(), *w1_inputs(1, 1), 1e-3,
                          steps=calibrated_steps(0.5), final_only=True)
        timer.join()
        time.sleep(0.05)
    except KeyboardInterrupt:
        pass
    finally:
        timer.cancel()
    np.testing.assert_array_equal(
        diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 0.01), expected
    )
