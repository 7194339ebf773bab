#!/usr/bin/env python3
"""Throughput of ``diffdrive.distributed`` on a ``dask.distributed`` LocalCluster.

Three measurements, each result first checked bit for bit against the local
``diffdrive.rollout`` of the same robots:

1. Throughput (million robot-steps per second, N*T / time) of one workload: the
   local rollout, then the distributed one on 1 and on 2 worker processes (one
   Dask thread each; the rollout inside a task still uses every core through
   rayon unless ``--rayon-threads`` limits it). The workload is W1's unicycle under
   RK4, final states only (mode B, so the result sent back is small), per-robot
   initial states and one control sequence shared by all robots.
2. The per-task overhead: the time per task of a graph of tiny tasks (one robot,
   one step each), on 2 workers.
3. Throughput against chunk size on 2 workers: where the overhead stops mattering.

Timings are the whole ``compute()`` a user makes (graph build, scheduling,
transfer of the result to the client), best of ``--repeat`` after a warm-up.

Usage: python benches/python/bench_distributed.py [--quick] [--robots N] [--steps T]
       [--repeat K] [--rayon-threads K]
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from typing import Any

import dask
import dask.array
import numpy as np
from dask.distributed import Client, LocalCluster

import diffdrive as dd
from diffdrive import distributed as ddd


def best_time(run: Callable[[], Any], repeat: int) -> float:
    run()  # warm-up: imports, pools, first-touch of memory
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def inputs(robots: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
    n = np.arange(robots, dtype=np.float64)
    x0 = np.stack([0.001 * n, -0.002 * n, 0.0005 * n], axis=1)
    t = np.arange(steps, dtype=np.float64)
    u = np.stack([0.5 + 0.1 * np.sin(0.01 * t), 0.8 * np.cos(0.013 * t)], axis=1)[None]
    return x0, np.ascontiguousarray(u)


def cluster(workers: int, rayon_threads: int | None) -> tuple[LocalCluster, Client]:
    env = {"RAYON_NUM_THREADS": str(rayon_threads)} if rayon_threads else {}
    c = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        env=env,
    )
    return c, Client(c)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes: a smoke test")
    parser.add_argument("--robots", type=int, default=1 << 20)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--rayon-threads", type=int, default=None)
    parser.add_argument("--tiny-tasks", type=int, default=2000)
    args = parser.parse_args()
    if args.quick:
        args.robots, args.steps, args.repeat, args.tiny_tasks = 1 << 14, 100, 1, 200

    n, t, dt = args.robots, args.steps, 0.01
    x0, u = inputs(n, t)
    model = dd.Unicycle()
    want = dd.rollout(model, x0, u, dt, final_only=True)
    local = best_time(lambda: dd.rollout(model, x0, u, dt, final_only=True), args.repeat)
    default_chunk = ddd.robots_per_chunk(t, 3, final_only=True, input_bytes_per_robot=24)
    chunk = max(1, n // 16)  # 16 tasks: enough to keep 2 workers busy, few enough to amortise

    print(f"workload: Unicycle RK4, N = {n} robots, T = {t} steps, final states only")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f} at the start; dask {dask.__version__}; "
          f"rayon threads per process: {args.rayon_threads or 'all cores'}")
    print()
    print(f"| run | chunks (robots) | time (s) | M robot-steps/s | vs local |")
    print(f"|-----|-----------------|----------|-----------------|----------|")
    print(f"| local diffdrive.rollout | - | {local:.3f} | {n * t / local / 1e6:.1f} | 1.00x |")

    tiny_per_task = plain_per_task = float("nan")
    sweep_rows: list[tuple[int, int, float]] = []
    for workers in (1, 2):
        c, client = cluster(workers, args.rayon_threads)
        try:
            lazy = ddd.rollout(model, x0, u, dt, final_only=True, chunks=chunk)
            got = lazy.compute()
            assert got.tobytes() == want.tobytes(), "distributed result differs from local"
            elapsed = best_time(lambda: lazy.compute(), args.repeat)
            print(f"| dask, {workers} worker process{'es' if workers > 1 else ''} | {chunk} | "
                  f"{elapsed:.3f} | {n * t / elapsed / 1e6:.1f} | {local / elapsed:.2f}x |")
            if workers == 2:
                sweep_rows = []
                for per_chunk in sorted({max(1, n // k) for k in (4, 16, 64, 256, 1024)} | {default_chunk}):
                    if per_chunk > n:
                        continue
                    lazy = ddd.rollout(model, x0, u, dt, final_only=True, chunks=per_chunk)
                    tasks = lazy.numblocks[0]
                    e = best_time(lambda: lazy.compute(), args.repeat)
                    sweep_rows.append((per_chunk, tasks, e))
                # Tiny tasks: one robot, one step each.
                tiny = ddd.rollout(model, x0[: args.tiny_tasks], u[:, :1], dt, final_only=True, chunks=1)
                assert tiny.compute().tobytes() == dd.rollout(
                    model, x0[: args.tiny_tasks], u[:, :1], dt, final_only=True
                ).tobytes()
                tiny_time = best_time(lambda: tiny.compute(), args.repeat)
                tiny_per_task = tiny_time / args.tiny_tasks
                # Dask's own cost for as many trivial tasks (x + 1 on one element each).
                plain = dask.array.ones(args.tiny_tasks, chunks=1) + 1
                plain_per_task = best_time(lambda: plain.compute(), args.repeat) / args.tiny_tasks
        finally:
            client.close()
            c.close()

    print()
    print(f"per-task overhead (2 workers, {args.tiny_tasks} tasks of 1 robot x 1 step): "
          f"{tiny_per_task * 1e3:.3f} ms per task; Dask's own for trivial tasks "
          f"(x + 1 on one element): {plain_per_task * 1e3:.3f} ms per task")
    print()
    print("| robots per chunk | tasks | time (s) | M robot-steps/s | per-task overhead share |")
    print("|------------------|-------|----------|-----------------|-------------------------|")
    for per_chunk, tasks, e in sweep_rows:
        share = min(1.0, tasks * tiny_per_task / 2 / e)  # 2 workers share the tasks
        mark = " (default)" if per_chunk == default_chunk else ""
        print(f"| {per_chunk}{mark} | {tasks} | {e:.3f} | {n * t / e / 1e6:.1f} | {share:.0%} |")
    # The rule: a chunk's compute should be >= 20x the per-task overhead (<= 5 %).
    rate = n * t / local  # robot-steps/s of one machine's rollout
    min_robots = 20 * tiny_per_task * rate / t
    print()
    print(f"rule: robots per chunk >= 20 * overhead * throughput / T = "
          f"20 * {tiny_per_task * 1e3:.2f} ms * {rate / 1e6:.0f} M/s / {t} = {min_robots:.0f} robots")
    print("all distributed results equal the local rollout bit for bit")


if __name__ == "__main__":
    main()
