"""Physics and control models for differential-drive mobile robots.

After R. W. Beard, *Mathematical Models for Mobile Robots* (BYU, 2002), in SI units
with the notes' errata corrected. Every model is an immutable object built from
keyword arguments named as in the Rust crate ``diffdrive``; bad parameters raise
:class:`ParameterError` (a :class:`ValueError`) naming the parameter, the value and
the rule.

Batched simulation: :func:`rollout` (open loop, many robots, NumPy arrays in and
out, computed in Rust with the GIL released).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

from ._diffdrive import (
    __version__,
    Battery,
    Chassis,
    CircleReference,
    ConstrainedUnicycle,
    CoupledDrive,
    DcMotor,
    DormandPrince,
    energy_of_power_profile,
    FigureEightReference,
    FirstOrderMotor,
    GuidedUav,
    HandPoint,
    HandPointUnicycle,
    HandTracker,
    IntegrationError,
    is_controllable,
    MasterSlave,
    MasterSlaveDrive,
    NonFiniteStateError,
    OrbitGuidance,
    ParameterError,
    PwmCoupledDrive,
    PwmDriver,
    PwmMotor,
    RollingResistance,
    rollout,
    rollout_closed_loop,
    SaturationError,
    SpeedMap,
    STANDARD_GRAVITY,
    SwitchedPwm,
    UavDrive,
    UavEmulator,
    Unicycle,
    WheelAssembly,
    WheelDrive,
    WheelGeometry,
)

if TYPE_CHECKING:
    import control

__all__ = [
    "__version__",
    "Battery",
    "Chassis",
    "CircleReference",
    "ConstrainedUnicycle",
    "CoupledDrive",
    "DcMotor",
    "DormandPrince",
    "energy_of_power_profile",
    "FigureEightReference",
    "FirstOrderMotor",
    "GuidedUav",
    "HandPoint",
    "HandPointUnicycle",
    "HandTracker",
    "IntegrationError",
    "is_controllable",
    "MasterSlave",
    "MasterSlaveDrive",
    "NonFiniteStateError",
    "OrbitGuidance",
    "ParameterError",
    "PwmCoupledDrive",
    "PwmDriver",
    "PwmMotor",
    "RollingResistance",
    "rollout",
    "rollout_closed_loop",
    "SaturationError",
    "SpeedMap",
    "STANDARD_GRAVITY",
    "SwitchedPwm",
    "to_statespace",
    "UavDrive",
    "UavEmulator",
    "Unicycle",
    "WheelAssembly",
    "WheelDrive",
    "WheelGeometry",
]


def to_statespace(
    a: ArrayLike,
    b: ArrayLike,
    c: ArrayLike | None = None,
    d: ArrayLike | None = None,
) -> control.StateSpace:
    """A ``control.StateSpace`` from a linearisation ``(A, B)``.

    ``C`` defaults to the identity (every state measured) and ``D`` to zeros, so
    ``to_statespace(*Unicycle().linearize(state, input))`` gives the full-state
    model. Needs python-control (``pip install 'diffdrive[control]'``); raises
    :class:`ImportError` saying so when it is missing.
    """
    try:
        import control
    except ImportError as missing:
        raise ImportError(
            "diffdrive.to_statespace needs python-control; install it with "
            "`pip install 'diffdrive[control]'` (or `pip install control`)"
        ) from missing
    import numpy as np

    a_matrix = np.asarray(a, dtype=np.float64)
    b_matrix = np.asarray(b, dtype=np.float64)
    if a_matrix.ndim != 2 or a_matrix.shape[0] != a_matrix.shape[1]:
        raise ValueError(f"`a` has shape {a_matrix.shape}, expected a square (n, n) matrix")
    n = a_matrix.shape[0]
    if b_matrix.ndim != 2 or b_matrix.shape[0] != n:
        raise ValueError(f"`b` has shape {b_matrix.shape}, expected ({n}, m)")
    c_matrix = np.eye(n) if c is None else np.asarray(c, dtype=np.float64)
    d_matrix: Any = (
        np.zeros((c_matrix.shape[0], b_matrix.shape[1]))
        if d is None
        else np.asarray(d, dtype=np.float64)
    )
    return control.ss(a_matrix, b_matrix, c_matrix, d_matrix)


# Analysis tools (identification, speed-map calibration, energy, PWM check): the
# functions at the top level; their result classes in `diffdrive.analysis`.
from ._diffdrive import (  # noqa: E402
    battery_life,
    calibrate_speed_map,
    check_pwm,
    compare_pwm,
    fit_step_response,
    identify_motor,
    largest_switching_period,
    pwm_wheel_power,
    trajectory_energy,
    wheel_energy,
    wheel_power,
)
from . import analysis  # noqa: E402

__all__ += [
    "battery_life",
    "calibrate_speed_map",
    "check_pwm",
    "compare_pwm",
    "fit_step_response",
    "identify_motor",
    "largest_switching_period",
    "pwm_wheel_power",
    "trajectory_energy",
    "wheel_energy",
    "wheel_power",
]
