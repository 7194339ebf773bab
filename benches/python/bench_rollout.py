#!/usr/bin/env python3
"""Batched rollouts through ``diffdrive`` side by side with NumPy, Numba and JAX.

One workload for every model, integration method and controller that
``diffdrive.rollout`` and ``diffdrive.rollout_closed_loop`` accept. The user-facing
description with the formulas is the "Benchmark workloads" page of the API docs
(``crates/core/doc/benchmarks.md``); in short (float64; N = 4096 robots, T = 1000
steps; zero-order hold: input (n, k) is held over step k; RK4 unless the name says
otherwise; ``n`` is the robot index, ``t`` the step index; every input is a function
of both, generated before timing):

W1                 Unicycle (x, y, psi), dt 0.01 s, x0 = (0.001 n, -0.002 n, 0.0005 n);
                   v = 0.5 + 0.1 sin(0.01 t + 0.001 n) m/s,
                   omega = 0.8 cos(0.013 t + 0.0005 n) rad/s
W1-euler           W1 with method="euler"
W1-exact           W1 with method="exact" (the closed-form arc; |omega dt/2| < 1e-4 takes
                   the series for sin(h)/h, which W1's zero crossings of omega reach)
W2                 CoupledDrive (x, y, psi, omega_r, omega_l), dt 0.001 s: r 0.03 m,
                   b 0.06 m, M 1.5 kg, J 0.004 kg m^2, both wheels J_e 2e-5 kg m^2,
                   a 0.3 N m/V, c 0.02 N m s/rad; x0 = (0.001 n, 0, 0, 0, 0);
                   e_r = 6 + 2 sin(0.002 t + 0.001 n) V, e_l = 6 + 2 cos(0.003 t + 0.0007 n) V
W2-rolling         W2 with rolling_resistance 0.01 (g 9.80665 m/s^2): each wheel torque
                   loses (r mu M g / 2) sign(omega_r + omega_l)
W2-pwm             PwmCoupledDrive: W2's drive behind two drivers, V_s 12 V,
                   K_s k_g = c/a V s/rad; duties (percent) clipped to [-100, 100]:
                   d_r = 70 + 50 sin(0.004 t + 0.01 n), d_l = 40 + 80 cos(0.005 t + 0.01 n)
                   (full duty on some steps, d_l also negative); per wheel
                   e = V_s d/100 + K_s k_g omega (1 - |d|/100)
W2-per-robot       W2 with a list of N CoupledDrive models, robot n's with
                   M = 1.5 (1 + 0.5 n/N) kg and J_e = 2e-5 (1 + n/N) kg m^2
W3                 closed loop: Unicycle under HandTracker (L 0.1 m, K 2 1/s) on
                   CircleReference (centre 0, radius 1 m, 0.5 rad/s, phase 2 pi n/N),
                   dt 0.01 s, x0 = 0
W3-eight           W3 on FigureEightReference (centre 0, half width 1 m, half height
                   0.5 m, 0.5 rad/s, phase 2 pi n/N)
W-motor            DcMotor (omega), dt 0.001 s: R 2 ohm, K_i 0.01 N m/A, K_s 0.01 V s/rad,
                   k_g 19, J_m 1e-6 kg m^2, J_L 4.605e-4 kg m^2, beta 1e-5 N m s/rad;
                   x0 = 0.001 n rad/s; e = 6 + 3 sin(0.005 t + 0.001 n) V
W-motor-exact      W-motor with method="exact" (the zero-order-hold solution)
W-first-order      FirstOrderMotor k1 50 rad/(s^2 V), k2 20 1/s; W-motor's dt, x0 and e
W-current          CurrentDrivenMotor, gain 200 rad/(s^2 A), friction rate 0.5 1/s;
                   dt 0.001 s, x0 = 0.001 n, i = 0.2 sin(0.01 t + 0.001 n) A
W-pwm-motor        PwmMotor (W-motor's motor, V_s 12 V); dt 0.001 s, x0 = 0.001 n;
                   d = 120 sin(0.003 t + 0.02 n) % clipped to [-100, 100]
W-pwm-motor-exact  W-pwm-motor with method="exact"
W-master-slave     MasterSlaveDrive (s, omega_r): alpha 0.5, r 0.03 m, b 0.06 m,
                   k1 100 rad/(s^2 V), k2 20 1/s; dt 0.001 s, x0 = (0.001 n, 0);
                   e_r = W-motor's e
W-master-slave-exact  W-master-slave with method="exact"
W-hand-point       HandPointUnicycle (L 0.1 m); W1's dt and x0;
                   u = (0.3 cos(0.01 t + 0.001 n), 0.3 sin(0.013 t + 0.0005 n)) m/s
W-constrained      ConstrainedUnicycle (v in [0.45, 0.55] m/s, |omega| <= 0.6 rad/s) on
                   W1's dt, x0 and inputs: both limits bind on some steps
W-constrained-exact  W-constrained with method="exact"
W-uav-emulator     UavEmulator: SpeedMap of 21 samples d = -100, -90, ..., 100 %,
                   f(d) = 40 x/(0.3 + 0.7 |x|) rad/s with x = d/100; wheels r 0.03 m,
                   b 0.06 m; speed fraction 0.5 (v = 0.6 m/s, |omega| <= 10 rad/s);
                   dt 0.01 s, W1's x0; requested omega = 12 sin(0.01 t + 0.001 n) rad/s
W-uav              closed loop: Unicycle under GuidedUav (W-uav-emulator's emulator,
                   OrbitGuidance centre 0, radius 2 m, speed 0.6 m/s, convergence gain
                   1, heading gain 2 1/s, counterclockwise); dt 0.01 s;
                   x0 = (rho cos phi, rho sin phi, phi + pi/2 + 0.3 sin(0.7 n)),
                   phi = 2 pi n/N, rho = 1 + 2 (n mod 64)/64 m

Each workload runs in output modes A (full trajectory, (N, T+1, nx)) and B (final
states, (N, nx)) through:

- ``diffdrive``: ``diffdrive.rollout`` or ``diffdrive.rollout_closed_loop`` (the
  controller running in Rust);
- ``numpy``: vectorised over N, a Python loop over T (the way a Python user would
  otherwise write it), the same RK4 / Euler / closed-form step as the library;
- ``numba`` (when installed): ``njit(parallel=True)``, ``prange`` over robots, the
  steps in an inner loop, scalar tuple state;
- ``jax`` (when installed; W1, W2, W3 only): ``jit`` + ``lax.scan`` over T.

Every implementation writes the library's arithmetic itself: RK4 as
x + dt/6 (k1 + 2 k2 + 2 k3 + k4) with the input held over the stages, the models'
formulas and the controllers' laws (none of them calls into ``diffdrive``). First,
every result is compared with ``diffdrive``'s (max abs difference <= 1e-12, both
modes); on a disagreement the script stops with exit status 1 before anything is
timed. Then each entry gets a warm-up call and is timed over the whole call a user
makes (output allocation included, input generation excluded): the median (or best,
``--stat best``) of at least ``--repeat`` calls, more (up to 100) while they took
under ``--min-time`` seconds, fewer (marked ``*``; the slow NumPy entries) once they
took over ``--max-time`` seconds. Figures are million robot-steps per second (N*T / time).
``--quick`` (N = 256, T = 100) checks agreement only; it is the smoke test of
``make test``. ``--robots N`` and ``--steps T`` run the same workloads at another
size (few robots over long horizons, many over short ones: the lanes, tasks and
prefetching meet other limits there than at 4096 x 1000). ``--only diffdrive,numba,floor`` adds a column ``floor``: the open-loop
workloads' memory traffic alone (reading the controls; in mode A also writing the
output), no arithmetic, in Numba: what the cheapest steps cannot beat by much.

Usage: python benches/python/bench_rollout.py [--quick] [--repeat K] [--only NAMES]
                                              [--workloads NAMES] [--stat median|best]
                                              [--robots N] [--steps T]
       python benches/python/bench_rollout.py --memory   (peak memory beyond the output)
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

import diffdrive as dd

TOLERANCE = 1e-12

# W2 parameters: r, b, M, J, J_e, a, c.
W2_RADIUS, W2_HALF_TRACK, W2_MASS, W2_YAW_INERTIA = 0.03, 0.06, 1.5, 0.004
W2_WHEEL_INERTIA, W2_GAIN, W2_DAMPING = 2e-5, 0.3, 0.02
# W3 parameters: hand offset L, gain K, circle radius and rate.
W3_OFFSET, W3_GAIN, W3_RADIUS, W3_RATE = 0.1, 2.0, 1.0, 0.5
# W3-eight: figure-eight half width, half height, rate.
EIGHT_HALF_WIDTH, EIGHT_HALF_HEIGHT, EIGHT_RATE = 1.0, 0.5, 0.5
# W2-rolling: coefficient and gravity.
ROLLING_MU = 0.01
GRAVITY = 9.80665
# W2-pwm: supply and the drivers' back-EMF constant (that of a motor with a = k_g K_i/R,
# c = k_g^2 K_i K_s/R: K_s k_g = c/a).
PWM_SUPPLY = 12.0
PWM_BACK_EMF = W2_DAMPING / W2_GAIN
# W-motor: R, K_i, K_s, k_g, J_m, J_L, beta.
MOTOR = dict(
    resistance=2.0,
    torque_constant=0.01,
    speed_constant=0.01,
    gear_ratio=19.0,
    rotor_inertia=1e-6,
    load_inertia=4.605e-4,
    viscous_friction=1e-5,
)
FIRST_ORDER_K1, FIRST_ORDER_K2 = 50.0, 20.0
CURRENT_GAIN, CURRENT_FRICTION = 200.0, 0.5
# W-master-slave: alpha, k1, k2 (wheels r, b as W2).
MS_RATIO, MS_K1, MS_K2 = 0.5, 100.0, 20.0
# W-constrained: speed and turn-rate limits.
CU_MIN_SPEED, CU_MAX_SPEED, CU_MAX_TURN = 0.45, 0.55, 0.6
# W-uav: speed fraction, orbit radius, gains.
UAV_FRACTION, ORBIT_RADIUS, ORBIT_GAIN, ORBIT_HEADING_GAIN = 0.5, 2.0, 1.0, 2.0
UAV_DUTIES = np.linspace(-100.0, 100.0, 21)
UAV_SPEEDS = 40.0 * (UAV_DUTIES / 100.0) / (0.3 + 0.7 * np.abs(UAV_DUTIES / 100.0))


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
    method: str = "rk4"
    # Per-robot parameters (arrays of length N) where the workload has them.
    params: dict[str, np.ndarray] = field(default_factory=dict)


def grid(robots: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Robot index n as a column and step index t as a row, float64."""
    n = np.arange(robots, dtype=np.float64)[:, None]
    t = np.arange(steps, dtype=np.float64)[None, :]
    return n, t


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


def renamed(make: Callable[[int, int], Workload], name: str, **changes: Any):
    """A workload that is `make`'s with some fields changed."""
    return lambda robots, steps: dataclasses.replace(make(robots, steps), name=name, **changes)


def note_unless_saturated(name: str, duty: np.ndarray) -> None:
    """A PWM workload is meant to reach the drivers' limit (100 %) and the negative
    branch: both hold at N = 4096, T = 1000; at a small --robots/--steps say so on
    stderr when they do not, and run it anyway."""
    if not (np.any(duty == 100.0) and np.any(duty < 0.0)):
        robots, steps = duty.shape[:2]
        print(
            f"# note: {name} at N = {robots}, T = {steps} has no saturated or no "
            "negative duty cycle",
            file=sys.stderr,
        )


def w2_pwm_inputs(robots: int, steps: int) -> Workload:
    w = w2_inputs(robots, steps)
    n, t = grid(robots, steps)
    u = np.empty((robots, steps, 2))
    u[:, :, 0] = np.clip(70.0 + 50.0 * np.sin(0.004 * t + 0.01 * n), -100.0, 100.0)
    u[:, :, 1] = np.clip(40.0 + 80.0 * np.cos(0.005 * t + 0.01 * n), -100.0, 100.0)
    note_unless_saturated("W2-pwm", u)
    return dataclasses.replace(w, name="W2-pwm", controls=u)


def w2_per_robot_inputs(robots: int, steps: int) -> Workload:
    w = w2_inputs(robots, steps)
    share = np.arange(robots, dtype=np.float64) / robots
    params = {
        "mass": W2_MASS * (1.0 + 0.5 * share),
        "wheel_inertia": W2_WHEEL_INERTIA * (1.0 + share),
    }
    return dataclasses.replace(w, name="W2-per-robot", params=params)


def w3_eight_inputs(robots: int, steps: int) -> Workload:
    return dataclasses.replace(w3_inputs(robots, steps), name="W3-eight")


def motor_inputs(name: str, method: str = "rk4") -> Callable[[int, int], Workload]:
    def make(robots: int, steps: int) -> Workload:
        n, t = grid(robots, steps)
        u = (6.0 + 3.0 * np.sin(0.005 * t + 0.001 * n))[:, :, None]
        return Workload(name, 1, 0.001, 0.001 * n, u, robots, steps, method)

    return make


def current_inputs(robots: int, steps: int) -> Workload:
    n, t = grid(robots, steps)
    u = (0.2 * np.sin(0.01 * t + 0.001 * n))[:, :, None]
    return Workload("W-current", 1, 0.001, 0.001 * n, u, robots, steps)


def pwm_motor_inputs(name: str, method: str = "rk4") -> Callable[[int, int], Workload]:
    def make(robots: int, steps: int) -> Workload:
        n, t = grid(robots, steps)
        u = np.clip(120.0 * np.sin(0.003 * t + 0.02 * n), -100.0, 100.0)[:, :, None]
        note_unless_saturated(name, u)
        return Workload(name, 1, 0.001, 0.001 * n, u, robots, steps, method)

    return make


def master_slave_inputs(name: str, method: str = "rk4") -> Callable[[int, int], Workload]:
    def make(robots: int, steps: int) -> Workload:
        w = motor_inputs(name, method)(robots, steps)
        x0 = np.zeros((robots, 2))
        x0[:, 0] = 0.001 * np.arange(robots)
        return dataclasses.replace(w, nx=2, x0=x0)

    return make


def hand_point_inputs(robots: int, steps: int) -> Workload:
    w = w1_inputs(robots, steps)
    n, t = grid(robots, steps)
    u = np.empty((robots, steps, 2))
    u[:, :, 0] = 0.3 * np.cos(0.01 * t + 0.001 * n)
    u[:, :, 1] = 0.3 * np.sin(0.013 * t + 0.0005 * n)
    return dataclasses.replace(w, name="W-hand-point", controls=u)


def uav_emulator_inputs(robots: int, steps: int) -> Workload:
    w = w1_inputs(robots, steps)
    n, t = grid(robots, steps)
    u = (12.0 * np.sin(0.01 * t + 0.001 * n))[:, :, None]
    return dataclasses.replace(w, name="W-uav-emulator", controls=u)


def uav_inputs(robots: int, steps: int) -> Workload:
    n = np.arange(robots, dtype=np.float64)
    phi = 2.0 * math.pi * n / robots
    rho = 1.0 + 2.0 * (np.arange(robots) % 64) / 64.0
    x0 = np.stack(
        [rho * np.cos(phi), rho * np.sin(phi), phi + 0.5 * math.pi + 0.3 * np.sin(0.7 * n)],
        axis=1,
    )
    return Workload("W-uav", 3, 0.01, x0, None, robots, steps)


WORKLOADS: dict[str, Callable[[int, int], Workload]] = {
    "W1": w1_inputs,
    "W1-euler": renamed(w1_inputs, "W1-euler", method="euler"),
    "W1-exact": renamed(w1_inputs, "W1-exact", method="exact"),
    "W2": w2_inputs,
    "W2-rolling": renamed(w2_inputs, "W2-rolling"),
    "W2-pwm": w2_pwm_inputs,
    "W2-per-robot": w2_per_robot_inputs,
    "W3": w3_inputs,
    "W3-eight": w3_eight_inputs,
    "W-motor": motor_inputs("W-motor"),
    "W-motor-exact": motor_inputs("W-motor-exact", "exact"),
    "W-first-order": motor_inputs("W-first-order"),
    "W-current": current_inputs,
    "W-pwm-motor": pwm_motor_inputs("W-pwm-motor"),
    "W-pwm-motor-exact": pwm_motor_inputs("W-pwm-motor-exact", "exact"),
    "W-master-slave": master_slave_inputs("W-master-slave"),
    "W-master-slave-exact": master_slave_inputs("W-master-slave-exact", "exact"),
    "W-hand-point": hand_point_inputs,
    "W-constrained": renamed(w1_inputs, "W-constrained"),
    "W-constrained-exact": renamed(w1_inputs, "W-constrained-exact", method="exact"),
    "W-uav-emulator": uav_emulator_inputs,
    "W-uav": uav_inputs,
}


# ---------------------------------------------------------------------------------
# Parameters derived once, by the benchmark's own formulas (shared by NumPy and Numba)


def coupled_inverse_mass_matrix(mass: Any = W2_MASS, wheel_inertia: Any = W2_WHEEL_INERTIA):
    """[[J_e + A, B], [B, J_e + A]]^-1 with A = r^2 (M/4 + J/(4 b^2)),
    B = r^2 (M/4 - J/(4 b^2)), computed here independently; (2, 2), or (N, 2, 2) for
    per-robot arrays."""
    r, b, j = W2_RADIUS, W2_HALF_TRACK, W2_YAW_INERTIA
    m = np.asarray(mass, dtype=np.float64)
    je = np.broadcast_to(np.asarray(wheel_inertia, dtype=np.float64), m.shape)
    a = r * r * (m / 4 + j / (4 * b * b))
    c = r * r * (m / 4 - j / (4 * b * b))
    matrix = np.empty(m.shape + (2, 2))
    matrix[..., 0, 0] = je + a
    matrix[..., 0, 1] = c
    matrix[..., 1, 0] = c
    matrix[..., 1, 1] = je + a
    return np.linalg.inv(matrix)


def w2_inverse_mass_matrix() -> np.ndarray:
    return coupled_inverse_mass_matrix()


def rolling_torque() -> float:
    """r mu M g / 2 (N m): the rolling resistance's torque on each wheel coordinate."""
    return 0.5 * W2_RADIUS * ROLLING_MU * W2_MASS * GRAVITY


def motor_constants() -> tuple[float, float, float]:
    """(k1, k2, beta/J) of W-motor: J = J_L + k_g^2 J_m, k1 = k_g K_i/(R J),
    k2 = k_g^2 K_i K_s/(R J)."""
    p = MOTOR
    j = p["load_inertia"] + p["gear_ratio"] * p["gear_ratio"] * p["rotor_inertia"]
    k1 = p["gear_ratio"] * p["torque_constant"] / (p["resistance"] * j)
    k2 = (
        p["gear_ratio"]
        * p["gear_ratio"]
        * p["torque_constant"]
        * p["speed_constant"]
        / (p["resistance"] * j)
    )
    return k1, k2, p["viscous_friction"] / j


def zoh(decay: float, gain: float, dt: float) -> tuple[float, float]:
    """Exact zero-order hold of x' = -decay x + gain u over dt: (a, b) with
    x <- a x + b u, a = exp(-decay dt), b = gain (1 - a)/decay (via expm1)."""
    z = -decay * dt
    a = math.exp(z)
    if z == 0.0:
        return a, gain * dt
    if abs(z) < 1.0:
        return a, gain * dt * (math.expm1(z) / z)
    return a, gain * (1.0 - a) / decay


def uav_constants() -> tuple[float, float]:
    """(v, omega_max) of the emulator: v = alpha r f(100), omega_max = (1 - alpha) r f(100)/b."""
    max_speed = W2_RADIUS * float(UAV_SPEEDS[-1])
    return UAV_FRACTION * max_speed, (1.0 - UAV_FRACTION) * max_speed / W2_HALF_TRACK


# ---------------------------------------------------------------------------------
# diffdrive


def w2_model(mass: float = W2_MASS, wheel_inertia: float = W2_WHEEL_INERTIA, rolling: float = 0.0):
    chassis = dd.Chassis(
        mass=mass,
        yaw_inertia=W2_YAW_INERTIA,
        wheel_radius=W2_RADIUS,
        half_track=W2_HALF_TRACK,
    )
    wheel = dd.WheelDrive(effective_inertia=wheel_inertia, voltage_gain=W2_GAIN, damping=W2_DAMPING)
    return dd.CoupledDrive(
        chassis=chassis, right=wheel, rolling_resistance=rolling, gravity=GRAVITY
    )


def uav_emulator():
    speed_map = dd.SpeedMap(duties=UAV_DUTIES, speeds=UAV_SPEEDS)
    geometry = dd.WheelGeometry(wheel_radius=W2_RADIUS, half_track=W2_HALF_TRACK)
    return dd.UavEmulator(
        drive=dd.UavDrive(speed_map=speed_map, geometry=geometry), speed_fraction=UAV_FRACTION
    )


def diffdrive_setup(w: Workload) -> tuple[Any, Any]:
    """(model or list of models, controller or None) of a workload."""
    name = w.name
    if name in ("W1", "W1-euler", "W1-exact"):
        return dd.Unicycle(), None
    if name == "W2":
        return w2_model(), None
    if name == "W2-rolling":
        return w2_model(rolling=ROLLING_MU), None
    if name == "W2-pwm":
        driver = dd.PwmDriver(supply_voltage=PWM_SUPPLY, back_emf_per_speed=PWM_BACK_EMF)
        return dd.PwmCoupledDrive(drive=w2_model(), right_driver=driver), None
    if name == "W2-per-robot":
        masses, inertias = w.params["mass"], w.params["wheel_inertia"]
        return [w2_model(float(m), float(j)) for m, j in zip(masses, inertias)], None
    if name in ("W3", "W3-eight"):
        if name == "W3":
            reference = dd.CircleReference(
                center=(0.0, 0.0), radius=W3_RADIUS, angular_rate=W3_RATE, robots=w.robots
            )
        else:
            reference = dd.FigureEightReference(
                center=(0.0, 0.0),
                half_width=EIGHT_HALF_WIDTH,
                half_height=EIGHT_HALF_HEIGHT,
                angular_rate=EIGHT_RATE,
                robots=w.robots,
            )
        tracker = dd.HandTracker(
            hand=dd.HandPoint(offset=W3_OFFSET), gain=W3_GAIN, reference=reference
        )
        return dd.Unicycle(), tracker
    if name in ("W-motor", "W-motor-exact"):
        return dd.DcMotor(**MOTOR), None
    if name == "W-first-order":
        return dd.FirstOrderMotor(k1=FIRST_ORDER_K1, k2=FIRST_ORDER_K2), None
    if name == "W-current":
        return dd.CurrentDrivenMotor(current_gain=CURRENT_GAIN, friction_rate=CURRENT_FRICTION), None
    if name in ("W-pwm-motor", "W-pwm-motor-exact"):
        return dd.PwmMotor(motor=dd.DcMotor(**MOTOR), supply_voltage=PWM_SUPPLY), None
    if name in ("W-master-slave", "W-master-slave-exact"):
        geometry = dd.WheelGeometry(wheel_radius=W2_RADIUS, half_track=W2_HALF_TRACK)
        configuration = dd.MasterSlave(ratio=MS_RATIO, geometry=geometry)
        return dd.MasterSlaveDrive(
            configuration=configuration, input_gain=MS_K1, decay_rate=MS_K2
        ), None
    if name == "W-hand-point":
        return dd.HandPointUnicycle(hand=dd.HandPoint(offset=W3_OFFSET)), None
    if name in ("W-constrained", "W-constrained-exact"):
        return dd.ConstrainedUnicycle(
            min_speed=CU_MIN_SPEED, max_speed=CU_MAX_SPEED, max_turn_rate=CU_MAX_TURN
        ), None
    if name == "W-uav-emulator":
        return uav_emulator(), None
    if name == "W-uav":
        law = dd.OrbitGuidance(
            center=(0.0, 0.0),
            radius=ORBIT_RADIUS,
            speed=uav_constants()[0],
            convergence_gain=ORBIT_GAIN,
            heading_gain=ORBIT_HEADING_GAIN,
            direction="counterclockwise",
        )
        return dd.Unicycle(), dd.GuidedUav(emulator=uav_emulator(), law=law)
    raise KeyError(name)


def diffdrive_runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray]:
    model, controller = diffdrive_setup(w)
    if controller is None:
        return lambda: dd.rollout(
            model, w.x0, w.controls, w.dt, method=w.method, final_only=final_only
        )
    return lambda: dd.rollout_closed_loop(
        model,
        controller,
        w.x0,
        w.steps,
        w.dt,
        method=w.method,
        final_only=final_only,
        robots=w.robots,
    )


# ---------------------------------------------------------------------------------
# NumPy: vectorised over N, a Python loop over T


def np_rk4(f, x, u, dt):
    k1 = f(x, u)
    k2 = f(x + 0.5 * dt * k1, u)
    k3 = f(x + 0.5 * dt * k2, u)
    k4 = f(x + dt * k3, u)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def np_euler(f, x, u, dt):
    return x + dt * f(x, u)


def np_unicycle(x, u):
    psi = x[:, 2]
    v = u[:, 0]
    return np.stack([v * np.cos(psi), v * np.sin(psi), u[:, 1]], axis=1)


def np_unicycle_exact(x, u, dt):
    """The arc: chord v dt sinc(h/2) along psi + h/2, h = omega dt; a series for
    sin(h/2)/(h/2) where |h/2| < 1e-4 (the straight-line limit)."""
    psi, v = x[:, 2], u[:, 0]
    h = u[:, 1] * dt
    half = 0.5 * h
    small = np.abs(half) < 1e-4
    h2 = half * half
    safe = np.where(small, 1.0, half)
    sinc = np.where(small, 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0), np.sin(safe) / safe)
    chord = v * dt * sinc
    heading = psi + half
    return np.stack(
        [x[:, 0] + chord * np.cos(heading), x[:, 1] + chord * np.sin(heading), psi + h], axis=1
    )


def np_coupled_factory(minv=None, loss_torque: float = 0.0, pwm: tuple[float, float] | None = None):
    """CoupledDrive's derivative; `minv` (2, 2) or per robot (N, 2, 2); with
    `loss_torque` the rolling resistance; with `pwm` = (V_s, K_s k_g) duty inputs."""
    minv = w2_inverse_mass_matrix() if minv is None else minv
    m00, m01, m10, m11 = minv[..., 0, 0], minv[..., 0, 1], minv[..., 1, 0], minv[..., 1, 1]
    half_r, yaw = 0.5 * W2_RADIUS, 0.5 * W2_RADIUS / W2_HALF_TRACK

    def f(x, u):
        psi, wr, wl = x[:, 2], x[:, 3], x[:, 4]
        v = half_r * (wr + wl)
        er, el = u[:, 0], u[:, 1]
        if pwm is not None:
            supply, back_emf = pwm
            er = supply * er / 100.0 + back_emf * wr * (1.0 - np.abs(er) / 100.0)
            el = supply * el / 100.0 + back_emf * wl * (1.0 - np.abs(el) / 100.0)
        tr = W2_GAIN * er - W2_DAMPING * wr
        tl = W2_GAIN * el - W2_DAMPING * wl
        if loss_torque:
            loss = loss_torque * np.sign(wr + wl)
            tr, tl = tr - loss, tl - loss
        return np.stack(
            [
                v * np.cos(psi),
                v * np.sin(psi),
                yaw * (wr - wl),
                m00 * tr + m01 * tl,
                m10 * tr + m11 * tl,
            ],
            axis=1,
        )

    return f


def np_tracker_input(x, t, phase):
    """u = dz_d/dt + K (z_d - z), (v, omega) = T(psi)^-1 u on the W3 circle."""
    psi = x[:, 2]
    c, s = np.cos(psi), np.sin(psi)
    theta = W3_RATE * t + phase
    ct, st = np.cos(theta), np.sin(theta)
    u1 = -W3_RADIUS * W3_RATE * st + W3_GAIN * (W3_RADIUS * ct - (x[:, 0] + W3_OFFSET * c))
    u2 = W3_RADIUS * W3_RATE * ct + W3_GAIN * (W3_RADIUS * st - (x[:, 1] + W3_OFFSET * s))
    return np.stack([c * u1 + s * u2, (-s * u1 + c * u2) / W3_OFFSET], axis=1)


def np_eight_input(x, t, phase):
    """The tracker on z_d = (a sin th, h sin 2 th), dz_d/dt = (a W cos th, 2 h W cos 2 th),
    th = W t + phase."""
    psi = x[:, 2]
    c, s = np.cos(psi), np.sin(psi)
    theta = EIGHT_RATE * t + phase
    a, h, rate = EIGHT_HALF_WIDTH, EIGHT_HALF_HEIGHT, EIGHT_RATE
    u1 = a * rate * np.cos(theta) + W3_GAIN * (a * np.sin(theta) - (x[:, 0] + W3_OFFSET * c))
    u2 = 2.0 * h * rate * np.cos(2.0 * theta) + W3_GAIN * (
        h * np.sin(2.0 * theta) - (x[:, 1] + W3_OFFSET * s)
    )
    return np.stack([c * u1 + s * u2, (c * u2 - s * u1) / W3_OFFSET], axis=1)


def np_interp(xs, ys, x):
    """The speed map's piecewise-linear interpolation (ends held), weight form
    y0 + (y1 - y0) t clamped to [y0, y1]."""
    last = len(xs) - 1
    i = np.clip(np.searchsorted(xs, x, side="right"), 1, last)
    x0, x1, y0, y1 = xs[i - 1], xs[i], ys[i - 1], ys[i]
    t = (x - x0) / (x1 - x0)
    y = np.clip(y0 + (y1 - y0) * t, np.minimum(y0, y1), np.maximum(y0, y1))
    return np.where(x <= xs[0], ys[0], np.where(x >= xs[last], ys[last], y))


def np_emulated(turn_rate):
    """UavEmulator's command: clip the turn rate, wheel speeds -> duties through the
    inverse map, duties -> wheel speeds through the map, -> (v, omega)."""
    speed, limit = uav_constants()
    r, b = W2_RADIUS, W2_HALF_TRACK
    w = np.clip(turn_rate, -limit, limit)
    bw = b * w
    right = np_interp(UAV_DUTIES, UAV_SPEEDS, np_interp(UAV_SPEEDS, UAV_DUTIES, (speed + bw) / r))
    left = np_interp(UAV_DUTIES, UAV_SPEEDS, np_interp(UAV_SPEEDS, UAV_DUTIES, (speed - bw) / r))
    return 0.5 * r * (right + left), 0.5 * r * (right - left) / b


def np_orbit_rate(x):
    """OrbitGuidance's heading rate (counterclockwise, centre 0)."""
    speed = uav_constants()[0]
    k, radius, lam = ORBIT_GAIN, ORBIT_RADIUS, 1.0
    dx, dy, psi = x[:, 0], x[:, 1], x[:, 2]
    bearing = np.arctan2(dy, dx)
    distance = np.maximum(np.hypot(dx, dy), 1e-9 * radius)
    q = k * (distance - radius) / radius
    course = bearing + lam * (0.5 * math.pi + np.arctan(q))
    s, c = np.sin(psi - bearing), np.cos(psi - bearing)
    feedforward = speed / distance * s + lam * k * speed / radius * c / (1.0 + q * q)
    error = np.mod(course - psi + math.pi, 2.0 * math.pi) - math.pi
    return feedforward + ORBIT_HEADING_GAIN * error


def np_linear1(gain: float, decay: float):
    """x' = gain u - decay x (the motors)."""
    return lambda x, u: gain * u - decay * x


def numpy_model(w: Workload):
    """(step(x, u, dt), control(x, t) or None) of a workload."""
    name = w.name
    rk4 = lambda f: (lambda x, u, dt: np_rk4(f, x, u, dt))  # noqa: E731
    phase = 2.0 * math.pi * np.arange(w.robots) / w.robots
    if name == "W1":
        return rk4(np_unicycle), None
    if name == "W1-euler":
        return (lambda x, u, dt: np_euler(np_unicycle, x, u, dt)), None
    if name == "W1-exact":
        return np_unicycle_exact, None
    if name == "W2":
        return rk4(np_coupled_factory()), None
    if name == "W2-rolling":
        return rk4(np_coupled_factory(loss_torque=rolling_torque())), None
    if name == "W2-pwm":
        return rk4(np_coupled_factory(pwm=(PWM_SUPPLY, PWM_BACK_EMF))), None
    if name == "W2-per-robot":
        minv = coupled_inverse_mass_matrix(w.params["mass"], w.params["wheel_inertia"])
        return rk4(np_coupled_factory(minv)), None
    if name == "W3":
        return rk4(np_unicycle), lambda x, t: np_tracker_input(x, t, phase)
    if name == "W3-eight":
        return rk4(np_unicycle), lambda x, t: np_eight_input(x, t, phase)
    if name == "W-motor":
        k1, k2, friction = motor_constants()
        return rk4(np_linear1(k1, k2 + friction)), None
    if name == "W-motor-exact":
        k1, k2, friction = motor_constants()
        a, b = zoh(k2 + friction, k1, w.dt)
        return (lambda x, u, dt: a * x + b * u), None
    if name == "W-first-order":
        return rk4(np_linear1(FIRST_ORDER_K1, FIRST_ORDER_K2)), None
    if name == "W-current":
        return rk4(np_linear1(CURRENT_GAIN, CURRENT_FRICTION)), None
    if name in ("W-pwm-motor", "W-pwm-motor-exact"):
        k1, k2, friction = motor_constants()

        def rates(u):
            fraction = np.clip(u, -100.0, 100.0) / 100.0
            return k2 * np.abs(fraction) + friction, k1 * PWM_SUPPLY * fraction

        if name == "W-pwm-motor":

            def f(x, u):
                decay, forcing = rates(u)
                return forcing - decay * x

            return rk4(f), None

        def exact(x, u, dt):
            # Zero-order hold of x' = -decay x + forcing; decay >= beta/J > 0 and
            # decay dt < 1 here, so the expm1 branch of `zoh` applies to every robot.
            decay, forcing = rates(u)
            z = -decay * dt
            return np.exp(z) * x + dt * (np.expm1(z) / z) * forcing

        return exact, None
    if name in ("W-master-slave", "W-master-slave-exact"):
        arc_gain = 0.5 * W2_RADIUS * (1.0 + MS_RATIO)
        if name == "W-master-slave":

            def f(x, u):
                return np.concatenate([arc_gain * x[:, 1:2], MS_K1 * u - MS_K2 * x[:, 1:2]], axis=1)

            return rk4(f), None
        one_minus_a = -math.expm1(-MS_K2 * w.dt)

        def exact(x, u, dt):
            steady = MS_K1 / MS_K2 * u[:, 0]
            transient = x[:, 1] - steady
            return np.stack(
                [
                    x[:, 0] + arc_gain * (steady * dt + transient * one_minus_a / MS_K2),
                    steady + transient * (1.0 - one_minus_a),
                ],
                axis=1,
            )

        return exact, None
    if name == "W-hand-point":

        def f(x, u):
            psi = x[:, 2]
            c, s = np.cos(psi), np.sin(psi)
            v = c * u[:, 0] + s * u[:, 1]
            return np.stack([v * c, v * s, (c * u[:, 1] - s * u[:, 0]) / W3_OFFSET], axis=1)

        return rk4(f), None
    if name in ("W-constrained", "W-constrained-exact"):

        def clip(u):
            return np.stack(
                [
                    np.clip(u[:, 0], CU_MIN_SPEED, CU_MAX_SPEED),
                    np.clip(u[:, 1], -CU_MAX_TURN, CU_MAX_TURN),
                ],
                axis=1,
            )

        if name == "W-constrained":
            return (lambda x, u, dt: np_rk4(np_unicycle, x, clip(u), dt)), None
        return (lambda x, u, dt: np_unicycle_exact(x, clip(u), dt)), None
    if name == "W-uav-emulator":

        def step(x, u, dt):
            return np_rk4(np_unicycle, x, np.stack(np_emulated(u[:, 0]), axis=1), dt)

        return step, None
    if name == "W-uav":
        return rk4(np_unicycle), lambda x, t: np.stack(np_emulated(np_orbit_rate(x)), axis=1)
    raise KeyError(name)


def numpy_runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray]:
    step, control = numpy_model(w)

    def run() -> np.ndarray:
        x = np.array(np.broadcast_to(w.x0, (w.robots, w.nx)))
        out = None if final_only else np.empty((w.robots, w.steps + 1, w.nx))
        if out is not None:
            out[:, 0] = x
        for k in range(w.steps):
            if control is not None:
                u = control(x, k * w.dt)
            else:
                u = w.controls[:, k]
            x = step(x, u, w.dt)
            if out is not None:
                out[:, k + 1] = x
        return x if out is None else out

    return run


# ---------------------------------------------------------------------------------
# JAX: jit + lax.scan over T (W1, W2, W3 only)

JAX_WORKLOADS = ("W1", "W2", "W3")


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

    def runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray] | None:
        if w.name not in JAX_WORKLOADS:
            return None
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
# Numba: njit(parallel=True), prange over robots, scalar tuple state


def floor_factory():
    """A memory floor for the open-loop workloads, in Numba: kernels that move a
    workload's memory and do no model arithmetic, parallel over robots like the
    Numba implementations. Mode B reads every control value (a sum per robot,
    vectorised with fastmath): no rollout can be much faster than that. Mode A
    copies the controls into every slot of a fresh (N, T+1, nx) output, a
    contiguous copy only when nx = nu = 1 (the one-state models), where it is the
    time to read the inputs and write the output; with more components its
    strided copy is slower than a rollout and no floor. Not a model, so not
    checked for agreement; closed loops (no controls to read) get none."""
    import numba
    from numba import njit, prange

    @njit(parallel=True, fastmath=True)
    def read_only(x0, u):
        n_robots = u.shape[0]
        out = np.empty((n_robots, 1, x0.shape[1]))
        for n in prange(n_robots):
            total = 0.0
            for k in range(u.shape[1]):
                for i in range(u.shape[2]):
                    total += u[n, k, i]
            for j in range(x0.shape[1]):
                out[n, 0, j] = x0[n % x0.shape[0], j] + total
        return out

    @njit(parallel=True)
    def read_and_write(x0, u):
        n_robots, steps, nu = u.shape
        nx = x0.shape[1]
        out = np.empty((n_robots, steps + 1, nx))
        for n in prange(n_robots):
            for j in range(nx):
                out[n, 0, j] = x0[n % x0.shape[0], j]
            for j in range(nx):
                i = j % nu
                for k in range(steps):
                    out[n, k + 1, j] = u[n, k, i]
        return out

    def runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray] | None:
        if w.controls is None:
            return None
        x0, u = np.ascontiguousarray(w.x0, dtype=np.float64), np.ascontiguousarray(w.controls)
        if final_only:
            return lambda: read_only(x0, u)
        return lambda: read_and_write(x0, u)

    return runner, f"floor: numba {numba.__version__} memory traffic only ({numba.get_num_threads()} threads)"


def numba_factory():
    import numba
    from numba import njit, prange

    inline = njit(inline="always")

    # --- the W1-W3 kernels, written out per workload ---------------------------

    minv = w2_inverse_mass_matrix()
    m00, m01, m10, m11 = (float(v) for v in minv.ravel())
    half_r, yaw = 0.5 * W2_RADIUS, 0.5 * W2_RADIUS / W2_HALF_TRACK
    gain, damping = W2_GAIN, W2_DAMPING
    offset, k_gain, radius, rate = W3_OFFSET, W3_GAIN, W3_RADIUS, W3_RATE

    @inline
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

    @inline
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

    @inline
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

    # --- building blocks for the other workloads --------------------------------
    # A state is a tuple of nx floats; a model is a derivative f(s, u, p) or a step
    # step(s, u, p, dt) with u the input tuple and p the robot's parameter row.

    @inline
    def load1(a, n):
        return (a[n, 0],)

    @inline
    def load2(a, n):
        return (a[n, 0], a[n, 1])

    @inline
    def load3(a, n):
        return (a[n, 0], a[n, 1], a[n, 2])

    @inline
    def load5(a, n):
        return (a[n, 0], a[n, 1], a[n, 2], a[n, 3], a[n, 4])

    @inline
    def input1(u, n, k):
        return (u[n, k, 0],)

    @inline
    def input2(u, n, k):
        return (u[n, k, 0], u[n, k, 1])

    @inline
    def axpy1(s, h, a):
        return (s[0] + h * a[0],)

    @inline
    def axpy2(s, h, a):
        return (s[0] + h * a[0], s[1] + h * a[1])

    @inline
    def axpy3(s, h, a):
        return (s[0] + h * a[0], s[1] + h * a[1], s[2] + h * a[2])

    @inline
    def axpy5(s, h, a):
        return (
            s[0] + h * a[0],
            s[1] + h * a[1],
            s[2] + h * a[2],
            s[3] + h * a[3],
            s[4] + h * a[4],
        )

    @inline
    def rk4_sum(s, i, g, a, b, c, d):
        return s[i] + g * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i])

    @inline
    def combine1(s, g, a, b, c, d):
        return (rk4_sum(s, 0, g, a, b, c, d),)

    @inline
    def combine2(s, g, a, b, c, d):
        return (rk4_sum(s, 0, g, a, b, c, d), rk4_sum(s, 1, g, a, b, c, d))

    @inline
    def combine3(s, g, a, b, c, d):
        return (
            rk4_sum(s, 0, g, a, b, c, d),
            rk4_sum(s, 1, g, a, b, c, d),
            rk4_sum(s, 2, g, a, b, c, d),
        )

    @inline
    def combine5(s, g, a, b, c, d):
        return (
            rk4_sum(s, 0, g, a, b, c, d),
            rk4_sum(s, 1, g, a, b, c, d),
            rk4_sum(s, 2, g, a, b, c, d),
            rk4_sum(s, 3, g, a, b, c, d),
            rk4_sum(s, 4, g, a, b, c, d),
        )

    loads = {1: load1, 2: load2, 3: load3, 5: load5}
    inputs = {1: input1, 2: input2}
    axpys = {1: axpy1, 2: axpy2, 3: axpy3, 5: axpy5}
    combines = {1: combine1, 2: combine2, 3: combine3, 5: combine5}

    def rk4(f, nx):
        axpy, combine = axpys[nx], combines[nx]

        @inline
        def step(s, u, p, dt):
            h = 0.5 * dt
            a = f(s, u, p)
            b = f(axpy(s, h, a), u, p)
            c = f(axpy(s, h, b), u, p)
            d = f(axpy(s, dt, c), u, p)
            return combine(s, dt / 6.0, a, b, c, d)

        return step

    def euler(f, nx):
        axpy = axpys[nx]

        @inline
        def step(s, u, p, dt):
            return axpy(s, dt, f(s, u, p))

        return step

    def open_loop(step, nx, nu):
        load, read = loads[nx], inputs[nu]

        @njit(parallel=True)
        def kernel(x0, u, params, dt, final_only):
            n_robots, steps = u.shape[0], u.shape[1]
            rows = 1 if final_only else steps + 1
            out = np.empty((n_robots, rows, nx))
            shared = params.shape[0] == 1
            for n in prange(n_robots):
                p = params[0] if shared else params[n]
                s = load(x0, n)
                for j in range(nx):
                    out[n, 0, j] = s[j]
                for k in range(steps):
                    s = step(s, read(u, n, k), p, dt)
                    if not final_only:
                        for j in range(nx):
                            out[n, k + 1, j] = s[j]
                if final_only:
                    for j in range(nx):
                        out[n, 0, j] = s[j]
            return out

        return kernel

    def closed_loop(step, control, nx):
        load = loads[nx]

        @njit(parallel=True)
        def kernel(x0, steps, params, dt, final_only):
            n_robots = x0.shape[0]
            rows = 1 if final_only else steps + 1
            out = np.empty((n_robots, rows, nx))
            p = params[0]
            for n in prange(n_robots):
                s = load(x0, n)
                for j in range(nx):
                    out[n, 0, j] = s[j]
                for k in range(steps):
                    s = step(s, control(s, n, n_robots, k * dt), p, dt)
                    if not final_only:
                        for j in range(nx):
                            out[n, k + 1, j] = s[j]
                if final_only:
                    for j in range(nx):
                        out[n, 0, j] = s[j]
            return out

        return kernel

    # --- the models -----------------------------------------------------------------

    @inline
    def unicycle_f(s, u, p):
        return (u[0] * math.cos(s[2]), u[0] * math.sin(s[2]), u[1])

    @inline
    def unicycle_exact(s, u, p, dt):
        h = u[1] * dt
        half = 0.5 * h
        if abs(half) < 1e-4:
            h2 = half * half
            sinc = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0)
        else:
            sinc = math.sin(half) / half
        chord = u[0] * dt * sinc
        heading = s[2] + half
        return (s[0] + chord * math.cos(heading), s[1] + chord * math.sin(heading), s[2] + h)

    # Coupled drive parameter row: m00, m01, m10, m11, a, c, loss torque, V_s, K_s k_g.
    @inline
    def coupled_body(s, er, el, p):
        wr, wl = s[3], s[4]
        v = half_r * (wr + wl)
        tr = p[4] * er - p[5] * wr
        tl = p[4] * el - p[5] * wl
        return v, tr, tl

    @inline
    def coupled_out(s, v, tr, tl, p):
        return (
            v * math.cos(s[2]),
            v * math.sin(s[2]),
            yaw * (s[3] - s[4]),
            p[0] * tr + p[1] * tl,
            p[2] * tr + p[3] * tl,
        )

    @inline
    def coupled_f(s, u, p):
        v, tr, tl = coupled_body(s, u[0], u[1], p)
        return coupled_out(s, v, tr, tl, p)

    @inline
    def coupled_rolling_f(s, u, p):
        v, tr, tl = coupled_body(s, u[0], u[1], p)
        total = s[3] + s[4]
        sign = 1.0 if total > 0.0 else (-1.0 if total < 0.0 else 0.0)
        loss = p[6] * sign
        return coupled_out(s, v, tr - loss, tl - loss, p)

    @inline
    def coupled_pwm_f(s, u, p):
        supply, back_emf = p[7], p[8]
        er = supply * u[0] / 100.0 + back_emf * s[3] * (1.0 - abs(u[0]) / 100.0)
        el = supply * u[1] / 100.0 + back_emf * s[4] * (1.0 - abs(u[1]) / 100.0)
        v, tr, tl = coupled_body(s, er, el, p)
        return coupled_out(s, v, tr, tl, p)

    # One-state linear models, parameter row: gain, decay.
    @inline
    def linear1_f(s, u, p):
        return (p[0] * u[0] - p[1] * s[0],)

    # Exact zero-order hold with precomputed (a, b).
    @inline
    def zoh_step(s, u, p, dt):
        return (p[0] * s[0] + p[1] * u[0],)

    # PWM motor, parameter row: k1, k2, beta/J, V_s.
    @inline
    def pwm_rates(u, p):
        fraction = min(max(u[0], -100.0), 100.0) / 100.0
        return p[1] * abs(fraction) + p[2], p[0] * p[3] * fraction

    @inline
    def pwm_motor_f(s, u, p):
        decay, forcing = pwm_rates(u, p)
        return (forcing - decay * s[0],)

    @inline
    def pwm_motor_exact(s, u, p, dt):
        decay, forcing = pwm_rates(u, p)
        z = -decay * dt
        return (math.exp(z) * s[0] + dt * (math.expm1(z) / z) * forcing,)

    # Master-slave, parameter row: arc gain, k1, k2, 1 - exp(-k2 dt).
    @inline
    def master_slave_f(s, u, p):
        return (p[0] * s[1], p[1] * u[0] - p[2] * s[1])

    @inline
    def master_slave_exact(s, u, p, dt):
        steady = p[1] / p[2] * u[0]
        transient = s[1] - steady
        return (
            s[0] + p[0] * (steady * dt + transient * p[3] / p[2]),
            steady + transient * (1.0 - p[3]),
        )

    @inline
    def hand_point_f(s, u, p):
        c, sn = math.cos(s[2]), math.sin(s[2])
        v = c * u[0] + sn * u[1]
        return (v * c, v * sn, (c * u[1] - sn * u[0]) / offset)

    @inline
    def clip_speeds(u):
        return (
            min(max(u[0], CU_MIN_SPEED), CU_MAX_SPEED),
            min(max(u[1], -CU_MAX_TURN), CU_MAX_TURN),
        )

    unicycle_rk4 = rk4(unicycle_f, 3)

    @inline
    def constrained_rk4(s, u, p, dt):
        return unicycle_rk4(s, clip_speeds(u), p, dt)

    @inline
    def constrained_exact(s, u, p, dt):
        return unicycle_exact(s, clip_speeds(u), p, dt)

    duties, speeds = UAV_DUTIES.copy(), UAV_SPEEDS.copy()
    uav_speed, uav_limit = uav_constants()
    wheel_r, half_b = W2_RADIUS, W2_HALF_TRACK

    @inline
    def interp(xs, ys, x):
        last = xs.shape[0] - 1
        if x <= xs[0]:
            return ys[0]
        if x >= xs[last]:
            return ys[last]
        lo, hi = 0, last + 1  # first index with xs[i] > x
        while lo < hi:
            mid = (lo + hi) // 2
            if xs[mid] <= x:
                lo = mid + 1
            else:
                hi = mid
        x0, x1, y0, y1 = xs[lo - 1], xs[lo], ys[lo - 1], ys[lo]
        t = (x - x0) / (x1 - x0)
        return min(max(y0 + (y1 - y0) * t, min(y0, y1)), max(y0, y1))

    @inline
    def emulated(turn_rate):
        w = min(max(turn_rate, -uav_limit), uav_limit)
        bw = half_b * w
        right = interp(duties, speeds, interp(speeds, duties, (uav_speed + bw) / wheel_r))
        left = interp(duties, speeds, interp(speeds, duties, (uav_speed - bw) / wheel_r))
        return (0.5 * wheel_r * (right + left), 0.5 * wheel_r * (right - left) / half_b)

    @inline
    def uav_emulator_step(s, u, p, dt):
        return unicycle_rk4(s, emulated(u[0]), p, dt)

    @inline
    def orbit_control(s, n, n_robots, t):
        dx, dy, psi = s[0], s[1], s[2]
        bearing = math.atan2(dy, dx)
        distance = max(math.hypot(dx, dy), 1e-9 * ORBIT_RADIUS)
        q = ORBIT_GAIN * (distance - ORBIT_RADIUS) / ORBIT_RADIUS
        course = bearing + 1.0 * (0.5 * math.pi + math.atan(q))
        sn, c = math.sin(psi - bearing), math.cos(psi - bearing)
        feedforward = (
            uav_speed / distance * sn
            + 1.0 * ORBIT_GAIN * uav_speed / ORBIT_RADIUS * c / (1.0 + q * q)
        )
        error = (course - psi + math.pi) % (2.0 * math.pi) - math.pi
        return emulated(feedforward + ORBIT_HEADING_GAIN * error)

    ea, eh, er8 = EIGHT_HALF_WIDTH, EIGHT_HALF_HEIGHT, EIGHT_RATE

    @inline
    def eight_control(s, n, n_robots, t):
        c, sn = math.cos(s[2]), math.sin(s[2])
        theta = er8 * t + 2.0 * math.pi * n / n_robots
        u1 = ea * er8 * math.cos(theta) + k_gain * (ea * math.sin(theta) - (s[0] + offset * c))
        u2 = 2.0 * eh * er8 * math.cos(2.0 * theta) + k_gain * (
            eh * math.sin(2.0 * theta) - (s[1] + offset * sn)
        )
        return (c * u1 + sn * u2, (c * u2 - sn * u1) / offset)

    # workload -> (kernel, parameter rows)
    k1m, k2m, friction = motor_constants()
    no_params = np.zeros((1, 1))

    def coupled_params(minv, loss=0.0, pwm=(0.0, 0.0)):
        minv = minv.reshape(-1, 2, 2)
        rows = np.empty((minv.shape[0], 9))
        rows[:, 0], rows[:, 1] = minv[:, 0, 0], minv[:, 0, 1]
        rows[:, 2], rows[:, 3] = minv[:, 1, 0], minv[:, 1, 1]
        rows[:, 4], rows[:, 5], rows[:, 6] = W2_GAIN, W2_DAMPING, loss
        rows[:, 7], rows[:, 8] = pwm
        return rows

    coupled_open = open_loop(rk4(coupled_f, 5), 5, 2)
    linear1_open = open_loop(rk4(linear1_f, 1), 1, 1)
    kernels: dict[str, tuple[Callable[..., np.ndarray], Callable[[Workload], np.ndarray]]] = {
        "W1-euler": (open_loop(euler(unicycle_f, 3), 3, 2), lambda w: no_params),
        "W1-exact": (open_loop(unicycle_exact, 3, 2), lambda w: no_params),
        "W2-rolling": (
            open_loop(rk4(coupled_rolling_f, 5), 5, 2),
            lambda w: coupled_params(w2_inverse_mass_matrix(), loss=rolling_torque()),
        ),
        "W2-pwm": (
            open_loop(rk4(coupled_pwm_f, 5), 5, 2),
            lambda w: coupled_params(w2_inverse_mass_matrix(), pwm=(PWM_SUPPLY, PWM_BACK_EMF)),
        ),
        "W2-per-robot": (
            coupled_open,
            lambda w: coupled_params(
                coupled_inverse_mass_matrix(w.params["mass"], w.params["wheel_inertia"])
            ),
        ),
        "W3-eight": (closed_loop(unicycle_rk4, eight_control, 3), lambda w: no_params),
        "W-motor": (linear1_open, lambda w: np.array([[k1m, k2m + friction]])),
        "W-motor-exact": (
            open_loop(zoh_step, 1, 1),
            lambda w: np.array([zoh(k2m + friction, k1m, w.dt)]),
        ),
        "W-first-order": (linear1_open, lambda w: np.array([[FIRST_ORDER_K1, FIRST_ORDER_K2]])),
        "W-current": (linear1_open, lambda w: np.array([[CURRENT_GAIN, CURRENT_FRICTION]])),
        "W-pwm-motor": (
            open_loop(rk4(pwm_motor_f, 1), 1, 1),
            lambda w: np.array([[k1m, k2m, friction, PWM_SUPPLY]]),
        ),
        "W-pwm-motor-exact": (
            open_loop(pwm_motor_exact, 1, 1),
            lambda w: np.array([[k1m, k2m, friction, PWM_SUPPLY]]),
        ),
        "W-master-slave": (
            open_loop(rk4(master_slave_f, 2), 2, 1),
            lambda w: np.array([[0.5 * W2_RADIUS * (1.0 + MS_RATIO), MS_K1, MS_K2, 0.0]]),
        ),
        "W-master-slave-exact": (
            open_loop(master_slave_exact, 2, 1),
            lambda w: np.array(
                [[0.5 * W2_RADIUS * (1.0 + MS_RATIO), MS_K1, MS_K2, -math.expm1(-MS_K2 * w.dt)]]
            ),
        ),
        "W-hand-point": (open_loop(rk4(hand_point_f, 3), 3, 2), lambda w: no_params),
        "W-constrained": (open_loop(constrained_rk4, 3, 2), lambda w: no_params),
        "W-constrained-exact": (open_loop(constrained_exact, 3, 2), lambda w: no_params),
        "W-uav-emulator": (open_loop(uav_emulator_step, 3, 1), lambda w: no_params),
        "W-uav": (closed_loop(unicycle_rk4, orbit_control, 3), lambda w: no_params),
    }

    def runner(w: Workload, final_only: bool) -> Callable[[], np.ndarray]:
        def squeeze(a: np.ndarray) -> np.ndarray:
            return a[:, 0] if final_only else a

        if w.name == "W1":
            return lambda: squeeze(w1(w.x0, w.controls, w.dt, final_only))
        if w.name == "W2":
            return lambda: squeeze(w2(w.x0, w.controls, w.dt, final_only))
        if w.name == "W3":
            return lambda: squeeze(w3(w.x0, w.robots, w.steps, w.dt, final_only))
        kernel, make_params = kernels[w.name]
        params = np.ascontiguousarray(make_params(w), dtype=np.float64)
        x0 = np.ascontiguousarray(np.broadcast_to(w.x0, (w.robots, w.nx)), dtype=np.float64)
        if w.controls is None:
            return lambda: squeeze(kernel(x0, w.steps, params, w.dt, final_only))
        return lambda: squeeze(kernel(x0, w.controls, params, w.dt, final_only))

    return runner, f"numba {numba.__version__} ({numba.get_num_threads()} threads)"


# ---------------------------------------------------------------------------------
# Driver


def time_calls(
    run: Callable[[], object], repeat: int, min_time: float, max_time: float, stat: str
) -> tuple[float, int]:
    """The median (or best) of at least `repeat` calls, more while the calls so far
    took under `min_time` seconds (at most 100), fewer (at least one) once they took
    over `max_time` seconds. Returns (seconds, calls)."""
    times: list[float] = []
    spent = 0.0
    while len(times) < 100:
        if len(times) >= repeat and spent >= min_time:
            break
        if times and spent >= max_time:
            break
        start = time.perf_counter()
        run()
        elapsed = time.perf_counter() - start
        times.append(elapsed)
        spent += elapsed
    return (min(times) if stat == "best" else statistics.median(times)), len(times)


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


def proc_status_kib(field_name: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field_name + ":"):
                return int(line.split()[1])
    raise KeyError(field_name)


def peak_memory(robots: int, steps: int, names: list[str]) -> None:
    """Peak resident memory of each diffdrive rollout minus its output (Linux only).

    The peak is reset through /proc/self/clear_refs before each call, so VmHWM after
    it is the call's own high-water mark; the inputs exist before and are not counted.
    """
    width = max(len(n) for n in names)
    print(f"| {'workload':{width}} | mode | {'output (KiB)':>12} | {'peak - before (KiB)':>19} | {'beyond output (KiB)':>19} |")
    print(f"|{'-' * (width + 2)}|------|{'-' * 14}|{'-' * 21}|{'-' * 21}|")
    for wname in names:
        w = WORKLOADS[wname](robots, steps)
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
                f"| {wname:{width}} | {mode:4} | {out_kib:12.0f} | {peak - before:19.0f} "
                f"| {peak - before - out_kib:19.0f} |"
            )
            del out
    print(
        "# beyond output <= 0: the small output came from memory the process already held; "
        "the per-thread tiles live on the rayon threads' stacks, touched by the warm-up call"
    )


Runner = Callable[[Workload, bool], "Callable[[], np.ndarray] | None"]

MODES = (("A", False), ("B", True))


def check_agreement(
    names: list[str], runners: dict[str, Runner], robots: int, steps: int
) -> bool:
    """Every implementation against diffdrive on every workload and mode; prints the
    max abs differences. True when all agree within TOLERANCE."""
    # The memory floor is not a model: nothing to agree on.
    others = [name for name in runners if name not in ("diffdrive", "floor")]
    width = max(len(n) for n in names)
    print(f"# agreement with diffdrive (max abs difference, tolerance {TOLERANCE:g})")
    header = f"| {'workload':{width}} | mode | " + " | ".join(f"{o:>9}" for o in others) + " |"
    print(header)
    print("|" + "|".join("-" * len(c) for c in header.split("|")[1:-1]) + "|")
    ok = True
    for wname in names:
        w = WORKLOADS[wname](robots, steps)
        for mode, final_only in MODES:
            reference = np.asarray(diffdrive_runner(w, final_only)())
            cells = []
            for name in others:
                call = runners[name](w, final_only)
                if call is None:
                    cells.append(f"{'-':>9}")
                    continue
                got = np.asarray(call())
                diff = (
                    float(np.max(np.abs(got - reference)))
                    if got.shape == reference.shape
                    else math.inf
                )
                cells.append(f"{diff:9.1e}")
                if not diff <= TOLERANCE:
                    ok = False
                    print(
                        f"# {wname} {mode}: {name} disagrees with diffdrive: max abs diff "
                        f"{diff:.3e} > {TOLERANCE:g} (shapes {got.shape} vs {reference.shape})",
                        file=sys.stderr,
                    )
                del got
            del reference
            print(f"| {wname:{width}} | {mode:4} | " + " | ".join(cells) + " |", flush=True)
    return ok


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--quick", action="store_true", help="N = 256, T = 100, agreement only (smoke test)"
    )
    parser.add_argument("--repeat", type=int, default=5, help="timed calls per entry (at least)")
    parser.add_argument(
        "--min-time",
        type=float,
        default=1.0,
        help="keep timing an entry (up to 100 calls) until its calls took this long (s)",
    )
    parser.add_argument(
        "--max-time",
        type=float,
        default=30.0,
        help="stop timing an entry (after at least one call) once its calls took this "
        "long (s); such entries are marked *",
    )
    parser.add_argument(
        "--stat",
        choices=("median", "best"),
        default="median",
        help="which of an entry's timed calls is reported",
    )
    parser.add_argument(
        "--only",
        default="diffdrive,numpy,numba,jax",
        help="comma-separated implementations to run (diffdrive is always the reference; "
        "add floor for each open-loop workload's memory traffic alone, no arithmetic)",
    )
    parser.add_argument(
        "--workloads",
        default=",".join(WORKLOADS),
        help=f"comma-separated workloads (default all: {', '.join(WORKLOADS)})",
    )
    parser.add_argument(
        "--memory",
        action="store_true",
        help="only measure the peak memory of each diffdrive rollout beyond its output",
    )
    parser.add_argument(
        "--robots",
        type=int,
        help="N, instead of the workloads' 4096 (256 with --quick): the same models, "
        "inputs and checks at another batch size",
    )
    parser.add_argument(
        "--steps",
        type=int,
        help="T, instead of the workloads' 1000 (100 with --quick)",
    )
    args = parser.parse_args()
    for flag, value in (("--robots", args.robots), ("--steps", args.steps)):
        if value is not None and value < 1:
            parser.error(f"{flag}: {value} is not a positive integer")
    names = [s.strip() for s in args.workloads.split(",") if s.strip()]
    unknown = [n for n in names if n not in WORKLOADS]
    if unknown or not names:
        parser.error(
            f"--workloads: unknown {', '.join(unknown) or '(none given)'}; "
            f"choose from {', '.join(WORKLOADS)}"
        )
    robots, steps = (256, 100) if args.quick else (4096, 1000)
    robots = args.robots or robots
    steps = args.steps or steps
    if args.memory:
        print(f"# Peak memory of diffdrive rollouts, N = {robots}, T = {steps}")
        for line in machine():
            print(f"# {line}")
        peak_memory(robots, steps, names)
        return 0
    wanted = {s.strip() for s in args.only.split(",")}

    runners: dict[str, Runner] = {"diffdrive": diffdrive_runner}
    notes = []
    if "numpy" in wanted:
        runners["numpy"] = numpy_runner
    for name, factory in (("numba", numba_factory), ("jax", jax_factory), ("floor", floor_factory)):
        if name not in wanted:
            continue
        try:
            runners[name], version = factory()
            notes.append(version)
        except ImportError as e:
            notes.append(f"{name}: not installed ({e}), skipped (pip install {name})")

    print(f"# Batched rollouts, N = {robots} robots, T = {steps} steps, float64")
    for line in machine() + notes:
        print(f"# {line}")
    print()
    if not check_agreement(names, runners, robots, steps):
        print("# FAILED: implementations disagree (see above); nothing timed", file=sys.stderr)
        return 1
    print(f"# all implementations agree with diffdrive to {TOLERANCE:g} (max abs difference)")
    if args.quick:
        return 0

    print()
    print(
        f"# M robot-steps/s = N*T / time / 1e6, time the {args.stat} of >= {args.repeat} calls "
        f"(more, up to 100, until {args.min_time:g} s spent; * fewer, after "
        f"{args.max_time:g} s) after a warm-up call"
    )
    impls = list(runners)
    width = max(len(n) for n in names)
    ratios = [("numba", "dd/numba")] if "numba" in runners else []
    ratios += [("numpy", "dd/numpy")] if "numpy" in runners else []
    header = (
        f"| {'workload':{width}} | mode | "
        + " | ".join(f"{i:>9}" for i in impls)
        + "".join(f" | {label:>8}" for _, label in ratios)
        + " |"
    )
    print(header)
    print("|" + "|".join("-" * len(c) for c in header.split("|")[1:-1]) + "|")
    rates: dict[tuple[str, str, str], float] = {}
    for wname in names:
        w = WORKLOADS[wname](robots, steps)
        for mode, final_only in MODES:
            cells = []
            for name in impls:
                call = runners[name](w, final_only)
                if call is None:
                    cells.append(f"{'-':>9}")
                    continue
                call()  # warm-up
                seconds, calls = time_calls(
                    call, args.repeat, args.min_time, args.max_time, args.stat
                )
                rate = robots * steps / seconds / 1e6
                rates[(wname, mode, name)] = rate
                cells.append(f"{rate:9.1f}" if calls >= args.repeat else f"{rate:8.1f}*")
            dd_rate = rates[(wname, mode, "diffdrive")]
            row = f"| {wname:{width}} | {mode:4} | " + " | ".join(cells)
            for other, _ in ratios:
                other_rate = rates.get((wname, mode, other))
                row += f" | {dd_rate / other_rate:7.2f}x" if other_rate else f" | {'-':>8}"
            print(row + " |", flush=True)
    print()
    if "numba" in runners:
        entries = [(w, m) for w in names for m, _ in MODES]
        met = [
            e for e in entries if rates[(*e, "diffdrive")] >= 3.0 * rates[(*e, "numba")]
        ]
        print(f"# diffdrive >= 3x numba on {len(met)} of {len(entries)} workload-modes")
    for mode, _ in MODES:
        for name in impls:
            w1_rate, w3_rate = rates.get(("W1", mode, name)), rates.get(("W3", mode, name))
            if w1_rate and w3_rate:
                print(f"# W3/W1 cost per robot-step, mode {mode}, {name}: {w1_rate / w3_rate:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
