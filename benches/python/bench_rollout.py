#!/usr/bin/env python3
"""Batched rollouts through ``diffdrive`` side by side with NumPy, JAX and Numba.

Runs the benchmark workloads of crates/core/doc/benchmarks.md
(W1 unicycle, W2 coupled motor + chassis, W3
closed-loop hand-point tracking; float64, classic RK4, zero-order hold, N = 4096
robots, T = 1000 steps) in output modes A (full trajectory, (N, T+1, nx)) and B
(final states, (N, nx)):

- ``diffdrive``: ``diffdrive.rollout`` (W1, W2) and ``diffdrive.rollout_closed_loop``
  (W3, the tracker running in Rust);
- ``numpy``: vectorised over N, a Python loop over T (the way a Python user would
  otherwise write it), one generic RK4 over a derivative function;
- ``jax`` (when installed): ``jit`` + ``lax.scan`` over T, float64 enabled;
- ``numba`` (when installed): ``njit(parallel=True)``, ``prange`` over robots.

Before anything is timed, every implementation's result is compared with
``diffdrive``'s (max abs difference, must be <= 1e-12). Each timing is the whole
call a user makes (output allocation included, input generation excluded), the best
of ``--repeat`` calls (more, up to 100, until ``--min-time`` seconds are spent)
after a warm-up call. Figures are million robot-steps per second
(N*T / time). ``--quick`` (N = 256, T = 100) is a smoke test of the script itself.

Usage: python benches/python/bench_rollout.py [--quick] [--repeat K] [--only NAMES]
       python benches/python/bench_rollout.py --memory   (peak memory beyond the output)
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

import diffdrive as dd

TOLERANCE = 1e-12

# W2 parameters (workload W2): r, b, M, J, J_e, a, c.
W2_RADIUS, W2_HALF_TRACK, W2_MASS, W2_YAW_INERTIA = 0.03, 0.06, 1.5, 0.004
W2_WHEEL_INERTIA, W2_GAIN, W2_DAMPING = 2e-5, 0.3, 0.02
# W3 parameters: hand offset L, gain K, circle radius and rate.
W3_OFFSET, W3_GAIN, W3_RADIUS, W3_RATE = 0.1, 2.0, 1.0, 0.5


# ---------------------------------------------------------------------------------
# Workload inputs (not timed)


@dataclass
class Workload:
    """One workload's inputs; ``controls`` is None for the closed loop."""

    name: str
    nx: int
    dt: float
    x0: np.ndarray
    controls: np.ndarray | None
    robots: int
    steps: int


def w1_inputs(robots: int, steps: int) -> Workload:
    n = np.arange(robots, dtype=np.float64)[:, None]
    t = np.arange(steps, dtype=np.float64)[None, :]
    x0 = np.stack([0.001 * n[:, 0], -0.002 * n[:, 0], 0.0005 * n[:, 0]], axis=1)
    u = np.empty((robots, steps, 2))
    u[:, :, 0] = 0.5 + 0.1 * np.sin(0.01 * t + 0.001 * n)
    u[:, :, 1] = 0.8 * np.cos(0.013 * t + 0.0005 * n)
    return Workload("W1", 3, 0.01, x0, u, robots, steps)


def w2_inputs(robots: int, steps: int) -> Workload:
    n = np.arange(robots, dtype=np.float64)[:, None]
    t = np.arange(steps, dtype=np.float64)[None, :]
    x0 = np.zeros((robots, 5))
    x0[:, 0] = 0.001 * n[:, 0]
    u = np.empty((robots, steps, 2))
    u[:, :, 0] = 6.0 + 2.0 * np.sin(0.002 * t + 0.001 * n)
    u[:, :, 1] = 6.0 + 2.0 * np.cos(0.003 * t + 0.0007 * n)
    return Workload("W2", 5, 0.001, x0, u, robots, steps)


def w3_inputs(robots: int, steps: int) -> Workload:
    return Workload("W3", 3, 0.01, np.zeros(3), None, robots, steps)


def w2_inverse_mass_matrix() -> np.ndarray:
    """notes §5: [[J_e + A, B], [B, J_e + A]]^-1, computed here independently."""
    r, b, m, j = W2_RADIUS, W2_HALF_TRACK, W2_MASS, W2_YAW_INERTIA
    a = r * r * (m / 4 + j / (4 * b * b))
    c = r * r * (m / 4 - j / (4 * b * b))
    return np.linalg.inv(np.array([[W2_WHEEL_INERTIA + a, c], [c, W2_WHEEL_INERTIA + a]]))


# ---------------------------------------------------------------------------------
# diffdrive


def diffdrive_runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray]:
    if w.name == "W1":
        model = dd.Unicycle()
        return lambda: dd.rollout(model, w.x0, w.controls, w.dt, final_only=final_only)
    if w.name == "W2":
        chassis = dd.Chassis(
            mass=W2_MASS,
            yaw_inertia=W2_YAW_INERTIA,
            wheel_radius=W2_RADIUS,
            half_track=W2_HALF_TRACK,
        )
        wheel = dd.WheelDrive(
            effective_inertia=W2_WHEEL_INERTIA, voltage_gain=W2_GAIN, damping=W2_DAMPING
        )
        model = dd.CoupledDrive(chassis=chassis, right=wheel)
        return lambda: dd.rollout(model, w.x0, w.controls, w.dt, final_only=final_only)
    tracker = dd.HandTracker(
        hand=dd.HandPoint(offset=W3_OFFSET),
        gain=W3_GAIN,
        reference=dd.CircleReference(
            center=(0.0, 0.0), radius=W3_RADIUS, angular_rate=W3_RATE, robots=w.robots
        ),
    )
    model = dd.Unicycle()
    return lambda: dd.rollout_closed_loop(
        model, tracker, w.x0, w.steps, w.dt, final_only=final_only, robots=w.robots
    )


# ---------------------------------------------------------------------------------
# NumPy: vectorised over N, a Python loop over T


def np_rk4(f, x, u, dt):
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def np_unicycle(x, u):
    psi = x[:, 2]
    v = u[:, 0]
    return np.stack([v * np.cos(psi), v * np.sin(psi), u[:, 1]], axis=1)


def np_coupled_factory():
    minv = w2_inverse_mass_matrix()
    half_r, yaw = 0.5 * W2_RADIUS, 0.5 * W2_RADIUS / W2_HALF_TRACK

    def f(x, u):
        psi, wr, wl = x[:, 2], x[:, 3], x[:, 4]
        v = half_r * (wr + wl)
        tr = W2_GAIN * u[:, 0] - W2_DAMPING * wr
        tl = W2_GAIN * u[:, 1] - W2_DAMPING * wl
        return np.stack(
            [
                v * np.cos(psi),
                v * np.sin(psi),
                yaw * (wr - wl),
                minv[0, 0] * tr + minv[0, 1] * tl,
                minv[1, 0] * tr + minv[1, 1] * tl,
            ],
            axis=1,
        )

    return f


def np_tracker_input(x, t, phase):
    """u = dz_d/dt + K (z_d - z), (v, omega) = T(psi)^-1 u (notes §8)."""
    psi = x[:, 2]
    c, s = np.cos(psi), np.sin(psi)
    theta = W3_RATE * t + phase
    ct, st = np.cos(theta), np.sin(theta)
    u1 = -W3_RADIUS * W3_RATE * st + W3_GAIN * (W3_RADIUS * ct - (x[:, 0] + W3_OFFSET * c))
    u2 = W3_RADIUS * W3_RATE * ct + W3_GAIN * (W3_RADIUS * st - (x[:, 1] + W3_OFFSET * s))
    return np.stack([c * u1 + s * u2, (-s * u1 + c * u2) / W3_OFFSET], axis=1)


def numpy_runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray]:
    f = np_unicycle if w.name != "W2" else np_coupled_factory()

    def run() -> np.ndarray:
        x = np.array(np.broadcast_to(w.x0, (w.robots, w.nx)))
        out = None if final_only else np.empty((w.robots, w.steps + 1, w.nx))
        if out is not None:
            out[:, 0] = x
        phase = 2.0 * math.pi * np.arange(w.robots) / w.robots
        for k in range(w.steps):
            if w.controls is None:
                u = np_tracker_input(x, k * w.dt, phase)
            else:
                u = w.controls[:, k]
            x = np_rk4(f, x, u, w.dt)
            if out is not None:
                out[:, k + 1] = x
        return x if out is None else out

    return run


# ---------------------------------------------------------------------------------
# JAX: jit + lax.scan over T


def jax_factory():
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    from jax import lax

    def rk4(f, x, u, dt):
        k1 = f(x, u)
        k2 = f(x + 0.5 * dt * k1, u)
        k3 = f(x + 0.5 * dt * k2, u)
        k4 = f(x + dt * k3, u)
        return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def unicycle(x, u):
        v = u[:, 0]
        return jnp.stack([v * jnp.cos(x[:, 2]), v * jnp.sin(x[:, 2]), u[:, 1]], axis=1)

    minv = w2_inverse_mass_matrix()
    half_r, yaw = 0.5 * W2_RADIUS, 0.5 * W2_RADIUS / W2_HALF_TRACK

    def coupled(x, u):
        wr, wl = x[:, 3], x[:, 4]
        v = half_r * (wr + wl)
        tr = W2_GAIN * u[:, 0] - W2_DAMPING * wr
        tl = W2_GAIN * u[:, 1] - W2_DAMPING * wl
        return jnp.stack(
            [
                v * jnp.cos(x[:, 2]),
                v * jnp.sin(x[:, 2]),
                yaw * (wr - wl),
                minv[0, 0] * tr + minv[0, 1] * tl,
                minv[1, 0] * tr + minv[1, 1] * tl,
            ],
            axis=1,
        )

    def runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray]:
        dt = w.dt
        f = coupled if w.name == "W2" else unicycle

        def finish(x0, xT, xs):
            if final_only:
                return xT
            return jnp.swapaxes(jnp.concatenate([x0[None], xs], axis=0), 0, 1)

        if w.controls is not None:

            def open_step(x, u):
                x = rk4(f, x, u, dt)
                return x, (None if final_only else x)

            @jax.jit
            def run_open(x0, controls):
                xT, xs = lax.scan(open_step, x0, jnp.swapaxes(controls, 0, 1))
                return finish(x0, xT, xs)

            x0 = jnp.asarray(np.broadcast_to(w.x0, (w.robots, w.nx)))
            controls = jnp.asarray(w.controls)
            return lambda: run_open(x0, controls).block_until_ready()

        phase = jnp.asarray(2.0 * math.pi * np.arange(w.robots) / w.robots)

        def closed_step(x, k):
            psi = x[:, 2]
            c, s = jnp.cos(psi), jnp.sin(psi)
            theta = W3_RATE * (k * dt) + phase
            ct, st = jnp.cos(theta), jnp.sin(theta)
            u1 = -W3_RADIUS * W3_RATE * st + W3_GAIN * (W3_RADIUS * ct - (x[:, 0] + W3_OFFSET * c))
            u2 = W3_RADIUS * W3_RATE * ct + W3_GAIN * (W3_RADIUS * st - (x[:, 1] + W3_OFFSET * s))
            u = jnp.stack([c * u1 + s * u2, (-s * u1 + c * u2) / W3_OFFSET], axis=1)
            x = rk4(f, x, u, dt)
            return x, (None if final_only else x)

        @jax.jit
        def run_closed(x0):
            xT, xs = lax.scan(closed_step, x0, jnp.arange(w.steps, dtype=jnp.float64))
            return finish(x0, xT, xs)

        x0 = jnp.asarray(np.broadcast_to(w.x0, (w.robots, w.nx)))
        return lambda: run_closed(x0).block_until_ready()

    return runner, f"jax {jax.__version__}"


# ---------------------------------------------------------------------------------
# Numba: njit(parallel=True), prange over robots


def numba_factory():
    import numba
    from numba import njit, prange

    minv = w2_inverse_mass_matrix()
    m00, m01, m10, m11 = (float(v) for v in minv.ravel())
    half_r, yaw = 0.5 * W2_RADIUS, 0.5 * W2_RADIUS / W2_HALF_TRACK
    gain, damping = W2_GAIN, W2_DAMPING
    offset, k_gain, radius, rate = W3_OFFSET, W3_GAIN, W3_RADIUS, W3_RATE

    @njit(inline="always")
    def unicycle_step(x, y, p, v, w, dt):
        k1x, k1y, k1p = v * math.cos(p), v * math.sin(p), w
        p2 = p + 0.5 * dt * k1p
        k2x, k2y, k2p = v * math.cos(p2), v * math.sin(p2), w
        p3 = p + 0.5 * dt * k2p
        k3x, k3y, k3p = v * math.cos(p3), v * math.sin(p3), w
        p4 = p + dt * k3p
        k4x, k4y, k4p = v * math.cos(p4), v * math.sin(p4), w
        return (
            x + dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
            y + dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y),
            p + dt / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p),
        )

    @njit(inline="always")
    def coupled_derivative(p, wr, wl, er, el):
        v = half_r * (wr + wl)
        tr = gain * er - damping * wr
        tl = gain * el - damping * wl
        return (
            v * math.cos(p),
            v * math.sin(p),
            yaw * (wr - wl),
            m00 * tr + m01 * tl,
            m10 * tr + m11 * tl,
        )

    @njit(inline="always")
    def coupled_step(s, er, el, dt):
        x, y, p, wr, wl = s
        a = coupled_derivative(p, wr, wl, er, el)
        h = 0.5 * dt
        b = coupled_derivative(p + h * a[2], wr + h * a[3], wl + h * a[4], er, el)
        c = coupled_derivative(p + h * b[2], wr + h * b[3], wl + h * b[4], er, el)
        d = coupled_derivative(p + dt * c[2], wr + dt * c[3], wl + dt * c[4], er, el)
        g = dt / 6.0
        return (
            x + g * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0]),
            y + g * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1]),
            p + g * (a[2] + 2.0 * b[2] + 2.0 * c[2] + d[2]),
            wr + g * (a[3] + 2.0 * b[3] + 2.0 * c[3] + d[3]),
            wl + g * (a[4] + 2.0 * b[4] + 2.0 * c[4] + d[4]),
        )

    @njit(parallel=True)
    def w1(x0, u, dt, final_only):
        n_robots, steps = u.shape[0], u.shape[1]
        rows = 1 if final_only else steps + 1
        out = np.empty((n_robots, rows, 3))
        for n in prange(n_robots):
            x, y, p = x0[n, 0], x0[n, 1], x0[n, 2]
            out[n, 0, 0], out[n, 0, 1], out[n, 0, 2] = x, y, p
            for k in range(steps):
                x, y, p = unicycle_step(x, y, p, u[n, k, 0], u[n, k, 1], dt)
                if not final_only:
                    out[n, k + 1, 0], out[n, k + 1, 1], out[n, k + 1, 2] = x, y, p
            if final_only:
                out[n, 0, 0], out[n, 0, 1], out[n, 0, 2] = x, y, p
        return out

    @njit(parallel=True)
    def w2(x0, u, dt, final_only):
        n_robots, steps = u.shape[0], u.shape[1]
        rows = 1 if final_only else steps + 1
        out = np.empty((n_robots, rows, 5))
        for n in prange(n_robots):
            s = (x0[n, 0], x0[n, 1], x0[n, 2], x0[n, 3], x0[n, 4])
            for j in range(5):
                out[n, 0, j] = x0[n, j]
            for k in range(steps):
                s = coupled_step(s, u[n, k, 0], u[n, k, 1], dt)
                if not final_only:
                    out[n, k + 1, 0], out[n, k + 1, 1], out[n, k + 1, 2] = s[0], s[1], s[2]
                    out[n, k + 1, 3], out[n, k + 1, 4] = s[3], s[4]
            if final_only:
                out[n, 0, 0], out[n, 0, 1], out[n, 0, 2] = s[0], s[1], s[2]
                out[n, 0, 3], out[n, 0, 4] = s[3], s[4]
        return out

    @njit(parallel=True)
    def w3(x0, n_robots, steps, dt, final_only):
        rows = 1 if final_only else steps + 1
        out = np.empty((n_robots, rows, 3))
        for n in prange(n_robots):
            phase = 2.0 * math.pi * n / n_robots
            x, y, p = x0[0], x0[1], x0[2]
            out[n, 0, 0], out[n, 0, 1], out[n, 0, 2] = x, y, p
            for k in range(steps):
                c, s = math.cos(p), math.sin(p)
                theta = rate * (k * dt) + phase
                ct, st = math.cos(theta), math.sin(theta)
                u1 = -radius * rate * st + k_gain * (radius * ct - (x + offset * c))
                u2 = radius * rate * ct + k_gain * (radius * st - (y + offset * s))
                v, w = c * u1 + s * u2, (-s * u1 + c * u2) / offset
                x, y, p = unicycle_step(x, y, p, v, w, dt)
                if not final_only:
                    out[n, k + 1, 0], out[n, k + 1, 1], out[n, k + 1, 2] = x, y, p
            if final_only:
                out[n, 0, 0], out[n, 0, 1], out[n, 0, 2] = x, y, p
        return out

    def runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray]:
        def squeeze(a: np.ndarray) -> np.ndarray:
            return a[:, 0] if final_only else a

        if w.name == "W1":
            return lambda: squeeze(w1(w.x0, w.controls, w.dt, final_only))
        if w.name == "W2":
            return lambda: squeeze(w2(w.x0, w.controls, w.dt, final_only))
        return lambda: squeeze(w3(w.x0, w.robots, w.steps, w.dt, final_only))

    return runner, f"numba {numba.__version__} ({numba.get_num_threads()} threads)"


# ---------------------------------------------------------------------------------
# Driver


def best_time(run: Callable[[], object], repeat: int, min_time: float) -> tuple[float, int]:
    """Best of at least `repeat` calls, more while the calls so far took under
    `min_time` seconds (at most 100): on a shared machine the fast entries then also
    get a chance at a quiet moment. Returns (seconds, calls)."""
    best, spent, calls = math.inf, 0.0, 0
    while calls < repeat or (spent < min_time and calls < 100):
        start = time.perf_counter()
        run()
        elapsed = time.perf_counter() - start
        best, spent, calls = min(best, elapsed), spent + elapsed, calls + 1
    return best, calls


def machine() -> list[str]:
    lines = []
    model = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    lines.append(f"cpu: {model}, {os.cpu_count()} logical cores")
    try:
        with open("/proc/meminfo") as f:
            total_kib = int(f.readline().split()[1])
        lines.append(f"memory: {total_kib / 2**20:.1f} GiB")
    except (OSError, ValueError, IndexError):
        pass
    try:
        with open("/sys/kernel/mm/transparent_hugepage/enabled") as f:
            lines.append(f"transparent huge pages: {f.read().strip()}")
    except OSError:
        pass
    if hasattr(os, "getloadavg"):
        lines.append("load average: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    lines.append(
        f"python {platform.python_version()}, numpy {np.__version__}, "
        f"diffdrive {getattr(dd, '__version__', '?')}"
    )
    return lines


def proc_status_kib(field: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise KeyError(field)


def peak_memory(robots: int, steps: int) -> None:
    """Peak resident memory of each diffdrive rollout minus its output (Linux only).

    The peak is reset through /proc/self/clear_refs before each call, so VmHWM after
    it is the call's own high-water mark; the inputs exist before and are not counted.
    """
    print(f"| {'workload':8} | {'mode':4} | {'output (KiB)':>12} | {'peak - before (KiB)':>19} | {'beyond output (KiB)':>19} |")
    print(f"|{'-' * 10}|{'-' * 6}|{'-' * 14}|{'-' * 21}|{'-' * 21}|")
    inputs = {"W1": w1_inputs, "W2": w2_inputs, "W3": w3_inputs}
    for wname, make in inputs.items():
        w = make(robots, steps)
        for mode, final_only in (("A", False), ("B", True)):
            call = diffdrive_runner(w, final_only)
            call()  # warm-up: thread pool, first-call allocations
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")
            before = proc_status_kib("VmRSS")
            out = call()
            peak = proc_status_kib("VmHWM")
            out_kib = out.nbytes / 1024
            print(
                f"| {wname:8} | {mode:4} | {out_kib:12.0f} | {peak - before:19.0f} "
                f"| {peak - before - out_kib:19.0f} |"
            )
            del out
    print(
        "# beyond output <= 0: the small output came from memory the process already held; "
        "the per-thread tiles (~14 KiB each) live on the rayon threads' stacks, touched "
        "by the warm-up call"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="N = 256, T = 100 (smoke test)")
    parser.add_argument("--repeat", type=int, default=5, help="timed calls per entry (best of)")
    parser.add_argument(
        "--min-time",
        type=float,
        default=1.0,
        help="keep timing an entry (up to 100 calls) until its calls took this long (s)",
    )
    parser.add_argument(
        "--only",
        default="diffdrive,numpy,jax,numba",
        help="comma-separated implementations to run (diffdrive is always the reference)",
    )
    parser.add_argument("--workloads", default="W1,W2,W3", help="comma-separated workloads")
    parser.add_argument(
        "--memory",
        action="store_true",
        help="only measure the peak memory of each diffdrive rollout beyond its output",
    )
    args = parser.parse_args()
    robots, steps = (256, 100) if args.quick else (4096, 1000)
    if args.quick:
        args.min_time = 0.0
    if args.memory:
        print(f"# Peak memory of diffdrive rollouts, N = {robots}, T = {steps}")
        for line in machine():
            print(f"# {line}")
        peak_memory(robots, steps)
        return 0
    wanted = {s.strip() for s in args.only.split(",")}

    runners: dict[str, Callable[[Workload, bool], Callable[[], np.ndarray]]] = {
        "diffdrive": diffdrive_runner
    }
    notes = []
    if "numpy" in wanted:
        runners["numpy"] = numpy_runner
    for name, factory in (("jax", jax_factory), ("numba", numba_factory)):
        if name not in wanted:
            continue
        try:
            runners[name], version = factory()
            notes.append(version)
        except ImportError as e:
            notes.append(f"{name}: not installed ({e}), skipped (pip install {name})")

    print(f"# Batched RK4 rollouts, N = {robots} robots, T = {steps} steps, float64")
    for line in machine() + notes:
        print(f"# {line}")
    print(
        f"# best of >= {args.repeat} calls (more, up to 100, until {args.min_time:g} s spent) "
        "after a warm-up; M robot-steps/s = N*T / time / 1e6"
    )
    print()

    inputs = {"W1": w1_inputs, "W2": w2_inputs, "W3": w3_inputs}
    header = f"| {'workload':8} | {'mode':4} | {'implementation':14} | {'time (ms)':>10} | {'M robot-steps/s':>15} | {'vs numpy':>8} |"
    print(header)
    print("|" + "|".join("-" * (len(c)) for c in header.split("|")[1:-1]) + "|")
    rates: dict[tuple[str, str, str], float] = {}
    failed = False
    for wname in [s.strip() for s in args.workloads.split(",")]:
        w = inputs[wname](robots, steps)
        for mode, final_only in (("A", False), ("B", True)):
            calls = {name: make(w, final_only) for name, make in runners.items()}
            reference = np.asarray(calls["diffdrive"]())
            for name, call in calls.items():
                if name == "diffdrive":
                    continue
                got = np.asarray(call())
                diff = (
                    float(np.max(np.abs(got - reference)))
                    if got.shape == reference.shape
                    else math.inf
                )
                if not diff <= TOLERANCE:
                    print(
                        f"# {wname}{mode}: {name} disagrees with diffdrive: max abs diff "
                        f"{diff:.3e} > {TOLERANCE:g} (shapes {got.shape} vs {reference.shape})",
                        file=sys.stderr,
                    )
                    failed = True
            del reference
            for name, call in calls.items():
                seconds, _ = best_time(call, args.repeat, args.min_time)
                rates[(wname, mode, name)] = robots * steps / seconds / 1e6
            for name in calls:
                rate = rates[(wname, mode, name)]
                numpy_rate = rates.get((wname, mode, "numpy"))
                ratio = f"{rate / numpy_rate:7.1f}x" if numpy_rate else f"{'-':>8}"
                print(
                    f"| {wname:8} | {mode:4} | {name:14} | {robots * steps / rate / 1e3:10.2f} "
                    f"| {rate:15.1f} | {ratio} |"
                )
    print()
    for mode in ("A", "B"):
        for name in runners:
            w1_rate, w3_rate = rates.get(("W1", mode, name)), rates.get(("W3", mode, name))
            if w1_rate and w3_rate:
                print(
                    f"# W3/W1 cost per robot-step, mode {mode}, {name}: {w1_rate / w3_rate:.2f}"
                )
    if failed:
        print("# FAILED: implementations disagree (see above)", file=sys.stderr)
        return 1
    print(f"# all implementations agree with diffdrive to {TOLERANCE:g} (max abs difference)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
