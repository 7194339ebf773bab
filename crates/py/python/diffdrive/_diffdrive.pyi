# Hand-written stubs of the Rust extension module (crates/py/src). Units are SI.
from collections.abc import Sequence
from typing import Any, Final, Literal, SupportsFloat, SupportsIndex, TypeAlias, final, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "__version__",
    "ParameterError",
    "SaturationError",
    "NonFiniteStateError",
    "IntegrationError",
    "Unicycle",
    "Chassis",
    "WheelDrive",
    "CoupledDrive",
    "HandPoint",
    "CircleReference",
    "HandTracker",
    "rollout",
    "rollout_closed_loop",
]

__version__: Final[str]

_Float: TypeAlias = SupportsFloat | SupportsIndex
"""A real number: float, int, or a NumPy real scalar."""
_Vector: TypeAlias = Sequence[float] | NDArray[Any]
"""A fixed-size state or input: a tuple, list or 1-D array of real numbers."""
_FloatArray: TypeAlias = NDArray[np.float64]
_Method: TypeAlias = Literal["rk4", "euler", "exact"]
"""Fixed-step method: classic RK4 (default), forward Euler, or the closed form."""

class ParameterError(ValueError):
    """A model parameter (or ``dt``) is NaN, infinite or breaks its rule."""

class SaturationError(ValueError):
    """A request the actuator cannot meet (strict variants only)."""

class NonFiniteStateError(ArithmeticError):
    """A simulation produced NaN or infinity (robot and step in the message)."""

class IntegrationError(RuntimeError):
    """The adaptive integrator could not meet its tolerance."""

@final
class Unicycle:
    """Unicycle kinematics: state (x, y, psi) in (m, m, rad), input (v, omega)."""

    STATE_SIZE: Final[int]
    INPUT_SIZE: Final[int]
    def __new__(cls) -> Unicycle: ...
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float]: ...
    def step(
        self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4"
    ) -> tuple[float, float, float]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs__(self) -> tuple[()]: ...

@final
class Chassis:
    """Rigid-body parameters: mass (kg), yaw_inertia (kg m^2), wheel_radius, half_track (m)."""

    def __new__(
        cls, *, mass: float, yaw_inertia: float, wheel_radius: float, half_track: float
    ) -> Chassis: ...
    @property
    def mass(self) -> float: ...
    @property
    def yaw_inertia(self) -> float: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def half_track(self) -> float: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class WheelDrive:
    """One wheel's drive at the output shaft: J_e (kg m^2), a (N m/V), c (N m s/rad)."""

    def __new__(
        cls, *, effective_inertia: float, voltage_gain: float, damping: float
    ) -> WheelDrive: ...
    @property
    def effective_inertia(self) -> float: ...
    @property
    def voltage_gain(self) -> float: ...
    @property
    def damping(self) -> float: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class CoupledDrive:
    """Coupled motor + chassis: state (x, y, psi, omega_r, omega_l), input (e_r, e_l) in V."""

    STATE_SIZE: Final[int]
    INPUT_SIZE: Final[int]
    def __new__(
        cls, *, chassis: Chassis, right: WheelDrive, left: WheelDrive | None = None
    ) -> CoupledDrive: ...
    @property
    def chassis(self) -> Chassis: ...
    @property
    def right(self) -> WheelDrive: ...
    @property
    def left(self) -> WheelDrive: ...
    @property
    def mass_matrix(self) -> _FloatArray: ...
    @property
    def mass_matrix_inverse(self) -> _FloatArray: ...
    def derivative(
        self, state: _Vector, input: _Vector
    ) -> tuple[float, float, float, float, float]: ...
    def step(
        self, state: _Vector, input: _Vector, dt: float, method: Literal["rk4", "euler"] = "rk4"
    ) -> tuple[float, float, float, float, float]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class HandPoint:
    """The hand point at offset L (m, non-zero) ahead of the axle midpoint."""

    def __new__(cls, *, offset: float) -> HandPoint: ...
    @property
    def offset(self) -> float: ...
    @overload
    def position(self, x: float, y: float, psi: float) -> tuple[float, float]: ...
    @overload
    def position(
        self, x: ArrayLike, y: ArrayLike, psi: ArrayLike
    ) -> tuple[_FloatArray, _FloatArray]: ...
    @overload
    def velocity(self, psi: float, v: float, omega: float) -> tuple[float, float]: ...
    @overload
    def velocity(
        self, psi: ArrayLike, v: ArrayLike, omega: ArrayLike
    ) -> tuple[_FloatArray, _FloatArray]: ...
    @overload
    def unicycle_input(self, psi: float, u1: float, u2: float) -> tuple[float, float]: ...
    @overload
    def unicycle_input(
        self, psi: ArrayLike, u1: ArrayLike, u2: ArrayLike
    ) -> tuple[_FloatArray, _FloatArray]: ...
    def input_matrix(self, psi: float) -> _FloatArray: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class CircleReference:
    """Circle of ``radius`` (m) about ``center`` at ``angular_rate`` (rad/s), phases 2 pi n / robots."""

    def __new__(
        cls, *, center: _Vector, radius: float, angular_rate: float, robots: int
    ) -> CircleReference: ...
    @property
    def center(self) -> tuple[float, float]: ...
    @property
    def radius(self) -> float: ...
    @property
    def angular_rate(self) -> float: ...
    @property
    def robots(self) -> int: ...
    def phase(self, robot: int) -> float: ...
    def reference(
        self, robot: int, t: float
    ) -> tuple[tuple[float, float], tuple[float, float]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class HandTracker:
    """Hand-point tracker u = dz_d/dt + K (z_d - z), (v, omega) = T(psi)^-1 u."""

    def __new__(
        cls, *, hand: HandPoint, gain: float | _Vector, reference: CircleReference
    ) -> HandTracker: ...
    @property
    def hand(self) -> HandPoint: ...
    @property
    def gain(self) -> tuple[float, float]: ...
    @property
    def reference(self) -> CircleReference: ...
    def control(self, robot: int, t: float, state: _Vector) -> tuple[float, float]: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

_RolloutModel: TypeAlias = Unicycle | CoupledDrive
"""A model ``rollout`` accepts."""
_Controller: TypeAlias = HandTracker
"""A controller ``rollout_closed_loop`` accepts."""

def rollout(
    model: _RolloutModel | Sequence[_RolloutModel],
    initial_state: ArrayLike,
    control: ArrayLike,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = False,
    out: _FloatArray | None = None,
    steps: int | None = None,
    check_finite: bool = False,
) -> _FloatArray:
    """Batched open-loop rollout of N robots over T steps of ``dt`` seconds.

    ``initial_state``: (N | 1, nx) or (nx,); ``control``: (N | 1, T | 1, nu), each
    input held over its step (``steps=T`` when the control has a singleton T axis);
    ``model``: one model, or a sequence of N (per-robot parameters). Returns
    (N, T + 1, nx), row 0 the initial state, or (N, nx) with ``final_only``; with
    ``out=`` (C-contiguous float64 of exactly that shape) writes into it and returns it.
    """

def rollout_closed_loop(
    model: Unicycle | Sequence[Unicycle],
    controller: _Controller,
    initial_state: ArrayLike,
    steps: int,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = False,
    out: _FloatArray | None = None,
    check_finite: bool = False,
    robots: int | None = None,
) -> _FloatArray:
    """Batched closed-loop rollout: the controller runs in Rust at the start of each step."""
