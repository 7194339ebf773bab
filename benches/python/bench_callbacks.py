"""The cost of a user's Python code inside a rollout, per step, for N = 4096 robots.

A closed loop through a Python controller ``controller(t, states) -> inputs`` pays,
per controller call, the callable itself plus the library's hand-over: the GIL, the
read-only (N, nx) states array (written in place by the integration threads, copied
only when the controller kept the previous one), the check of the (N, nu) result
(read in place when it is a fresh float64 array, as a NumPy expression returns;
copied when it is shared, a view or of another dtype), and the segment of
integration between calls. This script measures

- **callback**: ``rollout_closed_loop(Unicycle(), law, ...)`` with a NumPy PD law
  called every step, the time inside the law (timed from within), and the rest:
  the overhead per step beyond the law's own time, minus the integration itself
  (the open-loop rollout of the same size, measured alongside);
- **hand-over alone**: the same loop through a controller that returns a prepared
  array (no NumPy work, so no cache traffic of its own; an array the caller keeps,
  so it is copied), minus the open loop: the library's own cost per call;
- **built-in**: the same loop with the library's ``HandTracker`` run in Rust (no
  Python per step), for comparison;
- **user model**: ``rollout`` of a ``diffdrive.Model`` (the unicycle written in
  NumPy, 4 calls per RK4 step) against the built-in ``Unicycle``.

Throughput is in robot-steps/s. The overheads are differences of two timings, so
on a shared machine they are given as the median and the best of ``--repeat``
paired calls (each call of the closed loop with one call of the open loop right
after it). Usage:
``python benches/python/bench_callbacks.py [--robots N] [--steps T] [--repeat K]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

import diffdrive as dd


def timed(run: Callable[[], object], repeat: int) -> float:
    """Median wall time of ``repeat`` calls, s."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    n, t, dt = args.robots, args.steps, 0.01
    model = dd.Unicycle()
    x0 = np.zeros((n, 3))
    x0[:, 0] = np.linspace(-1, 1, n)
    phase = 2 * np.pi * np.arange(n) / n
    inside = [0.0]

    def law(time_s: float, states: np.ndarray) -> np.ndarray:
        start = time.perf_counter()
        target = np.stack([np.cos(0.5 * time_s + phase), np.sin(0.5 * time_s + phase)], axis=1)
        error = target - states[:, :2]
        heading = np.arctan2(error[:, 1], error[:, 0]) - states[:, 2]
        out = np.stack([np.hypot(error[:, 0], error[:, 1]), 2.0 * np.sin(heading)], axis=1)
        inside[0] += time.perf_counter() - start
        return out

    def closed() -> object:
        return dd.rollout_closed_loop(model, law, x0, t, dt, final_only=True)

    held = np.broadcast_to(np.array([1.0, 0.3]), (n, t, 2))

    def open_loop() -> object:
        return dd.rollout(model, x0, held, dt, final_only=True)

    prepared = np.tile([1.0, 0.3], (n, 1))

    def constant() -> object:
        return dd.rollout_closed_loop(model, lambda _t, _x: prepared, x0, t, dt, final_only=True)

    def paired(run: Callable[[], object], timed_inside: bool) -> tuple[list[float], list[float]]:
        """Per-step times (s) of `run` beyond the law's own time, and of the open
        loop called right after each."""
        beyond, opened = [], []
        for _ in range(args.repeat):
            inside[0] = 0.0
            start = time.perf_counter()
            run()
            beyond.append((time.perf_counter() - start - (inside[0] if timed_inside else 0.0)) / t)
            start = time.perf_counter()
            open_loop()
            opened.append((time.perf_counter() - start) / t)
        return beyond, opened

    closed()  # warm-up
    constant()
    open_loop()
    inside[0] = 0.0
    total = timed(closed, args.repeat)
    in_law = inside[0] / args.repeat
    integration = timed(open_loop, args.repeat)
    overhead = (total - in_law - integration) / t
    law_beyond, law_open = paired(closed, True)
    bare_beyond, bare_open = paired(constant, False)

    def spread(beyond: list[float], opened: list[float]) -> str:
        diffs = [b - o for b, o in zip(beyond, opened, strict=True)]
        best = min(beyond) - min(opened)
        return f"median {1e6 * statistics.median(diffs):6.1f}, best {1e6 * best:6.1f}"

    tracker = dd.HandTracker(
        hand=dd.HandPoint(offset=0.1),
        gain=(2.0, 2.0),
        reference=dd.CircleReference(center=(0.0, 0.0), radius=1.0, angular_rate=0.5, robots=n),
    )
    builtin = timed(lambda: dd.rollout_closed_loop(model, tracker, x0, t, dt, final_only=True), args.repeat)

    def user_f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.stack([u[:, 0] * np.cos(x[:, 2]), u[:, 0] * np.sin(x[:, 2]), u[:, 1]], axis=1)

    user = dd.Model(user_f, 3, 2)
    controls = np.random.default_rng(0).normal(size=(n, t, 2))
    user_time = timed(lambda: dd.rollout(user, x0, controls, dt, final_only=True), args.repeat)
    compiled = timed(lambda: dd.rollout(model, x0, controls, dt, final_only=True), args.repeat)

    rate = lambda seconds: n * t / seconds / 1e6  # noqa: E731 - M robot-steps/s
    print(f"N = {n} robots, T = {t} steps, medians of {args.repeat} calls")
    print(f"{'closed loop':34s} {'M robot-steps/s':>16s} {'us/step':>9s}")
    print(f"{'Python controller, every step':34s} {rate(total):16.2f} {1e6 * total / t:9.1f}")
    print(f"{'  of which inside the controller':34s} {'':16s} {1e6 * in_law / t:9.1f}")
    print(f"{'  integration (open loop, same N)':34s} {rate(integration):16.2f} {1e6 * integration / t:9.1f}")
    print(f"{'  library hand-over per call':34s} {'':16s} {1e6 * overhead:9.1f}   (goal < 20)")
    print(f"{'  the same, paired calls, us/step':34s} {spread(law_beyond, law_open)}")
    print(f"{'hand-over alone (prepared array)':34s} {spread(bare_beyond, bare_open)}")
    print(f"{'built-in HandTracker (Rust)':34s} {rate(builtin):16.2f} {1e6 * builtin / t:9.1f}")
    print(f"{'open loop':34s}")
    print(f"{'user Model (NumPy, RK4)':34s} {rate(user_time):16.2f} {1e6 * user_time / t:9.1f}")
    print(f"{'built-in Unicycle (RK4)':34s} {rate(compiled):16.2f} {1e6 * compiled / t:9.1f}")


if __name__ == "__main__":
    main()
