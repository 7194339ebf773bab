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

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._diffdrive import (
    Model,
    WheelSpeedCascade,
    __version__,
    Battery,
    Chassis,
    CircleReference,
    ConstrainedUnicycle,
    CoupledDrive,
    CurrentDrivenMotor,
    DcMotor,
    DormandPrince,
    energy_of_power_profile,
    calibrate_speed_map,
    FigureEightReference,
    fit_step_response,
    FirstOrderMotor,
    GuidedUav,
    HandPoint,
    HandPointUnicycle,
    HandTracker,
    identify_motor,
    IntegrationError,
    is_controllable,
    MasterSlave,
    MasterSlaveDrive,
    MotorFit,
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
    SaturationReport,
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

# The inductive motor and the battery under load.
from ._diffdrive import (
    BatteryDrain,
    BatteryPwmDrive,
    InductiveMotor,
    LifeComparison,
    LoadedBattery,
    OcvCurve,
    PwmRipple,
    Supply,
)

if TYPE_CHECKING:
    import control

__all__ = [
    "__version__",
    "Battery",
    "calibrate_speed_map",
    "Chassis",
    "CircleReference",
    "ConstrainedUnicycle",
    "CoupledDrive",
    "CurrentDrivenMotor",
    "DcMotor",
    "DormandPrince",
    "energy_of_power_profile",
    "FigureEightReference",
    "FirstOrderMotor",
    "fit_step_response",
    "GuidedUav",
    "HandPoint",
    "HandPointUnicycle",
    "HandTracker",
    "identify_motor",
    "IntegrationError",
    "is_controllable",
    "MasterSlave",
    "MasterSlaveDrive",
    "Model",
    "MotorFit",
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
    "SaturationReport",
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
    "WheelSpeedCascade",
]

__all__ += [
    "BatteryDrain",
    "BatteryPwmDrive",
    "InductiveMotor",
    "LifeComparison",
    "LoadedBattery",
    "OcvCurve",
    "PwmRipple",
    "Supply",
]


def _matrix(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """``value`` as a 2-D float64 matrix, errors naming the argument."""
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "biuf":
            raise TypeError(f"dtype {raw.dtype} is not real numbers (bool, integer or float)")
        matrix = raw.astype(np.float64)
    except (TypeError, ValueError, OverflowError) as bad:
        raise type(bad)(f"`{name}`: {bad}") from bad
    if matrix.ndim != 2:
        raise ValueError(f"`{name}` has shape {matrix.shape}, expected a 2-D matrix")
    return matrix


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
    a_matrix = _matrix(a, "a")
    b_matrix = _matrix(b, "b")
    if a_matrix.shape[0] != a_matrix.shape[1]:
        raise ValueError(f"`a` has shape {a_matrix.shape}, expected a square (n, n) matrix")
    n = a_matrix.shape[0]
    if b_matrix.shape[0] != n:
        raise ValueError(f"`b` has shape {b_matrix.shape}, expected ({n}, m)")
    c_matrix = np.eye(n) if c is None else _matrix(c, "c")
    d_matrix = (
        np.zeros((c_matrix.shape[0], b_matrix.shape[1])) if d is None else _matrix(d, "d")
    )
    return control.ss(a_matrix, b_matrix, c_matrix, d_matrix)


# Analysis tools (identification, speed-map calibration, energy, PWM check): the
# functions and their (read-only) result classes at the top level, as MotorFit
# (identify_motor, fit_step_response and calibrate_speed_map are imported above);
# `diffdrive.analysis` gathers the whole toolset in one namespace.
from ._diffdrive import (  # noqa: E402
    BatteryLife,
    DeadBand,
    EnergyComparison,
    Estimate,
    PwmCheck,
    PwmComparison,
    SpeedCalibration,
    SpeedSaturation,
    TrajectoryEnergy,
    WheelEnergy,
    WheelPower,
    battery_life,
    check_pwm,
    compare_pwm,
    largest_switching_period,
    pwm_wheel_power,
    trajectory_energy,
    wheel_energy,
    wheel_power,
)
from . import analysis  # noqa: E402

__all__ += [
    "BatteryLife",
    "DeadBand",
    "EnergyComparison",
    "Estimate",
    "PwmCheck",
    "PwmComparison",
    "SpeedCalibration",
    "SpeedSaturation",
    "TrajectoryEnergy",
    "WheelEnergy",
    "WheelPower",
    "battery_life",
    "check_pwm",
    "compare_pwm",
    "largest_switching_period",
    "pwm_wheel_power",
    "trajectory_energy",
    "wheel_energy",
    "wheel_power",
]

# Odometry, command limits and wheel calibration: the frozen classes and the
# functions at the top level; the stateful `Odometry` and `CommandLimiter` in
# `diffdrive.odometry` and `diffdrive.limits` (objects that change, unlike models).
from ._diffdrive import (  # noqa: E402
    AxisLimits,
    WheelCalibration,
    WheelFit,
    WheelKinematics,
    calibrate_wheels,
    desaturate,
    odometry_path,
    se2_exp,
    se2_log,
)
from . import limits, odometry  # noqa: E402

__all__ += [
    "AxisLimits",
    "calibrate_wheels",
    "desaturate",
    "odometry_path",
    "se2_exp",
    "se2_log",
    "WheelCalibration",
    "WheelFit",
    "WheelKinematics",
]
