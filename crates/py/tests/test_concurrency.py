"""One model shared by several Python threads (issue 6, item 5).

Rollouts release the GIL, so four threads really run them at once on one frozen model
object. The results must be bit-identical to the same calls made one after another
(the core's arithmetic per robot does not depend on scheduling), the calls must overlap
in time (the GIL is really released), and a Python thread must keep running while a
rollout works.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest
from conftest import w1_inputs, w2_inputs, w2_model

import diffdrive

THREADS = 4


def tracker() -> diffdrive.HandTracker:
    return diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=2.0,
        reference=diffdrive.CircleReference(
            center=(0.5, -0.5), radius=1.0, angular_rate=0.7, robots=64
        ),
    )


def perturbed(x0: np.ndarray, controls: np.ndarray, task: int) -> tuple[np.ndarray, np.ndarray]:
    """Different inputs per task, so that a mix-up between threads would show."""
    return x0 + 1e-3 * task, np.ascontiguousarray(controls * (1.0 + 0.01 * task))


def open_loop_task(model: Any, inputs: tuple[np.ndarray, np.ndarray]) -> Callable[[int], np.ndarray]:
    def run(task: int) -> np.ndarray:
        x0, controls = perturbed(*inputs, task)
        return diffdrive.rollout(model, x0, controls, 0.01)

    return run


def closed_loop_task(model: Any, law: diffdrive.HandTracker) -> Callable[[int], np.ndarray]:
    def run(task: int) -> np.ndarray:
        x0 = np.zeros((64, 3))
        x0[:, 0] = np.linspace(-1, 1, 64) + 1e-3 * task
        return diffdrive.rollout_closed_loop(model, law, x0, 300, 0.01)

    return run


def cases() -> dict[str, Callable[[int], np.ndarray]]:
    unicycle = diffdrive.Unicycle()
    coupled = w2_model()
    return {
        "unicycle W1": open_loop_task(unicycle, w1_inputs(256, 400)),
        "coupled W2": open_loop_task(coupled, w2_inputs(128, 400)),
        "per-robot models": open_loop_task([coupled] * 128, w2_inputs(128, 400)),
        "hand tracker W3": closed_loop_task(unicycle, tracker()),
    }


@pytest.mark.parametrize("name", list(cases()))
def test_threads_give_the_sequential_results_bit_for_bit(name: str) -> None:
    task = cases()[name]
    tasks = list(range(3 * THREADS))
    sequential = [task(k) for k in tasks]
    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        threaded = list(pool.map(task, tasks))
    for k, (a, b) in zip(tasks, zip(sequential, threaded)):
        assert a.shape == b.shape
        np.testing.assert_array_equal(b, a, err_msg=f"{name}, task {k}")
    # The tasks differ, so equal results are not an accident of equal inputs.
    assert not np.array_equal(sequential[0], sequential[1])


def test_raw_threads_share_one_model_object() -> None:
    """threading.Thread without an executor, started together by a barrier."""
    model = w2_model()
    x0, controls = w2_inputs(64, 300)
    expected = diffdrive.rollout(model, x0, controls, 0.01)
    barrier = threading.Barrier(THREADS)
    results: list[np.ndarray | BaseException] = [np.empty(0)] * THREADS

    def work(slot: int) -> None:
        barrier.wait()
        try:
            for _ in range(5):
                results[slot] = diffdrive.rollout(model, x0, controls, 0.01)
        except BaseException as error:  # noqa: BLE001 - reported below
            results[slot] = error

    threads = [threading.Thread(target=work, args=(k,)) for k in range(THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
        assert not t.is_alive(), "a rollout thread hung"
    for result in results:
        assert isinstance(result, np.ndarray), result
        np.testing.assert_array_equal(result, expected)


def long_rollout_inputs() -> tuple[np.ndarray, np.ndarray, int]:
    """A rollout of ~0.3 s on this machine (calibrated, so slow CI still overlaps)."""
    x0, controls = w1_inputs(4096, 1)
    steps = 50
    start = time.perf_counter()
    diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 0.01, steps=steps, final_only=True)
    elapsed = max(time.perf_counter() - start, 1e-4)
    return x0, controls, max(steps, int(steps * 0.3 / elapsed))


def test_rollouts_overlap_in_time() -> None:
    """With the GIL released, rollouts started together are running at the same time:
    the latest start comes before the earliest end."""
    x0, controls, steps = long_rollout_inputs()
    model = diffdrive.Unicycle()
    barrier = threading.Barrier(THREADS)

    def timed(_: int) -> tuple[float, float]:
        barrier.wait()
        start = time.perf_counter()
        diffdrive.rollout(model, x0, controls, 0.01, steps=steps, final_only=True)
        return start, time.perf_counter()

    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        spans = list(pool.map(timed, range(THREADS)))
    latest_start = max(s for s, _ in spans)
    earliest_end = min(e for _, e in spans)
    assert latest_start < earliest_end, f"rollouts ran one after another: {spans}"


def test_python_keeps_running_during_a_rollout() -> None:
    """The main thread is never blocked for long while another thread rolls out."""
    x0, controls, steps = long_rollout_inputs()
    model = diffdrive.Unicycle()
    done = threading.Event()

    def work() -> None:
        diffdrive.rollout(model, x0, controls, 0.01, steps=steps, final_only=True)
        diffdrive.rollout(model, x0, controls, 0.01, steps=steps, final_only=True)
        done.set()

    worker = threading.Thread(target=work)
    start = last = time.perf_counter()
    worker.start()
    longest_gap = 0.0
    while not done.is_set():
        now = time.perf_counter()
        longest_gap = max(longest_gap, now - last)
        last = now
        time.sleep(0.001)
    worker.join()
    total = time.perf_counter() - start
    # Holding the GIL would block this loop for the whole of each rollout (≥ 0.3 s).
    assert longest_gap < 0.1 + 0.25 * total / 2, (longest_gap, total)


def test_elementwise_calls_from_threads() -> None:
    """Large element-wise calls release the GIL too; their results are unchanged."""
    hand = diffdrive.HandPoint(offset=0.25)
    rng = np.random.default_rng(3)
    inputs = [rng.normal(size=(3, 200_000)) * (1 + k) for k in range(2 * THREADS)]
    sequential = [hand.unicycle_input(*x) for x in inputs]
    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        threaded = list(pool.map(lambda x: hand.unicycle_input(*x), inputs))
    for a, b in zip(sequential, threaded):
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])


def test_one_out_array_shared_by_two_threads_is_never_raced() -> None:
    """Two threads handing the same `out=` to concurrent rollouts: each call either
    writes it completely (the result is exact) or refuses it with a ValueError naming
    `out`; never a torn mix of two rollouts."""
    model = diffdrive.Unicycle()
    x0, controls, steps = long_rollout_inputs()
    out = np.empty((x0.shape[0], 3))
    variants = [controls, np.ascontiguousarray(controls * 0.5)]
    expected = [
        diffdrive.rollout(model, x0, c, 0.01, steps=steps, final_only=True) for c in variants
    ]
    barrier = threading.Barrier(2)

    def work(k: int) -> str:
        barrier.wait()
        try:
            diffdrive.rollout(model, x0, variants[k], 0.01, steps=steps, final_only=True, out=out)
        except ValueError as error:
            assert "`out`" in str(error)
            return "refused"
        return "written"

    with ThreadPoolExecutor(max_workers=2) as pool:
        outcomes = list(pool.map(work, range(2)))
    assert "written" in outcomes
    assert any(np.array_equal(out, e) for e in expected), "out holds a mix of two rollouts"
