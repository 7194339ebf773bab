"""Shared references for the Python tests: the benchmark workloads of
crates/core/doc/benchmarks.md and a NumPy RK4 written independently of the Rust code."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from numpy.typing import NDArray

import diffdrive

Array = NDArray[np.float64]
Derivative = Callable[[Array, Array], Array]


def numpy_rk4(f: Derivative, x0: Array, controls: Array, dt: float) -> Array:
    """Classic RK4 over a batch, vectorised over robots: x0 (N, nx), controls
    (N, T, nu) held over each step; returns (N, T + 1, nx)."""
    n, t, _ = controls.shape
    out = np.empty((n, t + 1, x0.shape[1]))
    out[:, 0] = x = x0
    for k in range(t):
        u = controls[:, k]
        k1 = f(x, u)
        k2 = f(x + 0.5 * dt * k1, u)
        k3 = f(x + 0.5 * dt * k2, u)
        k4 = f(x + dt * k3, u)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[:, k + 1] = x
    return out


def unicycle_f(x: Array, u: Array) -> Array:
    return np.stack([u[:, 0] * np.cos(x[:, 2]), u[:, 0] * np.sin(x[:, 2]), u[:, 1]], axis=1)


# W2 parameters (benchmark workload W2): r, b, M, J, J_e, a, c.
W2 = dict(r=0.03, b=0.06, M=1.5, J=0.004, Je=2e-5, a=0.3, c=0.02)


def coupled_f(x: Array, u: Array) -> Array:
    """notes §5 written out: the 2x2 wheel mass matrix solved per robot."""
    p = W2
    big_a = p["r"] ** 2 * (p["M"] / 4 + p["J"] / (4 * p["b"] ** 2))
    big_b = p["r"] ** 2 * (p["M"] / 4 - p["J"] / (4 * p["b"] ** 2))
    mass = np.array([[p["Je"] + big_a, big_b], [big_b, p["Je"] + big_a]])
    wr, wl = x[:, 3], x[:, 4]
    torque = np.stack([p["a"] * u[:, 0] - p["c"] * wr, p["a"] * u[:, 1] - p["c"] * wl], axis=1)
    wdot = np.linalg.solve(mass, torque.T).T
    v = p["r"] * (wr + wl) / 2
    w = p["r"] * (wr - wl) / (2 * p["b"])
    return np.stack([v * np.cos(x[:, 2]), v * np.sin(x[:, 2]), w, wdot[:, 0], wdot[:, 1]], axis=1)


def w1_inputs(n: int, t: int) -> tuple[Array, Array]:
    robot = np.arange(n, dtype=np.float64)[:, None]
    step = np.arange(t, dtype=np.float64)[None, :]
    x0 = np.stack([0.001 * robot[:, 0], -0.002 * robot[:, 0], 0.0005 * robot[:, 0]], axis=1)
    v = 0.5 + 0.1 * np.sin(0.01 * step + 0.001 * robot)
    w = 0.8 * np.cos(0.013 * step + 0.0005 * robot)
    return x0, np.ascontiguousarray(np.stack([v, w], axis=2))


def w2_inputs(n: int, t: int) -> tuple[Array, Array]:
    robot = np.arange(n, dtype=np.float64)[:, None]
    step = np.arange(t, dtype=np.float64)[None, :]
    x0 = np.zeros((n, 5))
    x0[:, 0] = 0.001 * robot[:, 0]
    er = 6 + 2 * np.sin(0.002 * step + 0.001 * robot)
    el = 6 + 2 * np.cos(0.003 * step + 0.0007 * robot)
    return x0, np.ascontiguousarray(np.stack([er, el], axis=2))


def w2_model() -> diffdrive.CoupledDrive:
    p = W2
    return diffdrive.CoupledDrive(
        chassis=diffdrive.Chassis(
            mass=p["M"], yaw_inertia=p["J"], wheel_radius=p["r"], half_track=p["b"]
        ),
        right=diffdrive.WheelDrive(effective_inertia=p["Je"], voltage_gain=p["a"], damping=p["c"]),
    )


@pytest.fixture
def coupled() -> diffdrive.CoupledDrive:
    return w2_model()
