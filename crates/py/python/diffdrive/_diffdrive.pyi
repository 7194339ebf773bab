# Hand-written stubs of the Rust extension module (crates/py/src). Units are SI.
from collections.abc import Callable, Sequence
from typing import Any, Final, Literal, SupportsFloat, SupportsIndex, TypeAlias, final, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "__version__",
    "ParameterError",
    "SaturationError",
    "NonFiniteStateError",
    "IntegrationError",
    "STANDARD_GRAVITY",
    "Unicycle",
    "WheelGeometry",
    "Chassis",
    "WheelDrive",
    "CoupledDrive",
    "PwmCoupledDrive",
    "DcMotor",
    "FirstOrderMotor",
    "CurrentDrivenMotor",
    "WheelAssembly",
    "PwmDriver",
    "SaturationReport",
    "PwmMotor",
    "SwitchedPwm",
    "RollingResistance",
    "Battery",
    "MasterSlave",
    "MasterSlaveDrive",
    "HandPoint",
    "HandPointUnicycle",
    "CircleReference",
    "FigureEightReference",
    "HandTracker",
    "SpeedMap",
    "UavDrive",
    "ConstrainedUnicycle",
    "UavEmulator",
    "OrbitGuidance",
    "GuidedUav",
    "DormandPrince",
    "MotorFit",
    "identify_motor",
    "fit_step_response",
    "calibrate_speed_map",
    "is_controllable",
    "energy_of_power_profile",
    "rollout",
    "rollout_closed_loop",
    "Model",
    "WheelSpeedCascade",
]

__version__: Final[str]
STANDARD_GRAVITY: Final[float]
"""Standard gravity, 9.80665 m/s²."""

_Float: TypeAlias = SupportsFloat | SupportsIndex
"""A real number: float, int, or a NumPy real scalar."""
_Vector: TypeAlias = Sequence[float] | NDArray[Any]
"""A fixed-size state or input: a tuple, list or 1-D array of real numbers."""
_FloatArray: TypeAlias = NDArray[np.float64]
_BoolArray: TypeAlias = NDArray[np.bool_]
_Method: TypeAlias = Literal["rk4", "euler", "exact"]
"""Fixed-step method: classic RK4 (default), forward Euler, or the closed form."""

class ParameterError(ValueError):
    """A model parameter (or the time step `dt`) is NaN, infinite, or breaks its rule.

    The message names the parameter, the value given and the rule, e.g.
    ``parameter `mass` = -1 must be > 0``.
    """

class SaturationError(ValueError):
    """A request the actuator cannot meet, e.g. a PWM voltage beyond the supply
    (raised by the strict variants instead of saturating).
    """

class NonFiniteStateError(ArithmeticError):
    """A simulation produced NaN or infinity; the message gives the robot and step."""

class IntegrationError(RuntimeError):
    """The adaptive integrator could not meet its tolerance."""

@final
class Unicycle:
    """Unicycle kinematics (notes §6, eq. (10)–(12)).

    State ``(x, y, psi)`` in (m, m, rad), input ``(v, omega)`` in (m/s, rad/s)::

        dx/dt = v cos(psi),  dy/dt = v sin(psi),  dpsi/dt = omega

    It has no parameters. ``step`` supports ``method="exact"``: the closed-form
    circular arc (a line when ``omega = 0``) under a constant input.
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls) -> Unicycle: ...
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float, float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class WheelGeometry:
    """Wheel radius and half track (notes §9 A1, eq. (13)–(14)): the map between wheel
    speeds ``(omega_r, omega_l)`` (rad/s) and body velocity ``(v, omega)`` (m/s,
    rad/s), rolling without slip.

    Keyword arguments (finite, > 0): ``wheel_radius`` r (m), ``half_track`` b, the
    distance from the axle midpoint to each wheel (m). The maps broadcast like ufuncs.
    """

    def __new__(cls, *, wheel_radius: float, half_track: float) -> WheelGeometry: ...
    @property
    def wheel_radius(self) -> float:
        """Wheel radius r, m."""
    @property
    def half_track(self) -> float:
        """Half track b, m."""
    @overload
    def body_velocity(self, right_speed: float, left_speed: float) -> tuple[float, float]: ...
    @overload
    def body_velocity(self, right_speed: ArrayLike, left_speed: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Body velocity ``(v, omega)`` (m/s, rad/s) from wheel speeds (rad/s):
        ``v = r (omega_r + omega_l)/2`` (eq. (13)), ``omega = r (omega_r - omega_l)/(2b)``
        (eq. (14)).
        """
    @overload
    def wheel_speeds(self, linear_speed: float, angular_speed: float) -> tuple[float, float]: ...
    @overload
    def wheel_speeds(self, linear_speed: ArrayLike, angular_speed: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Wheel speeds ``(omega_r, omega_l)`` (rad/s) for a body velocity
        ``linear_speed`` (m/s), ``angular_speed`` (rad/s): ``(v ± b omega)/r``.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class Chassis:
    """Rigid-body parameters of the chassis (notes §5, Fig. 8).

    Keyword arguments (all finite and > 0): ``mass`` M (kg), ``yaw_inertia`` J about
    the axle midpoint (kg·m²), ``half_track`` b, the distance from the centre to each
    wheel (m), and either ``wheel_radius`` r (m) for both wheels or ``right_radius``
    r_r and ``left_radius`` r_l (m) for wheels that differ (the names of
    ``WheelCalibration``; ``Chassis.from_calibration`` takes one). With two radii
    the body velocity is ``v = (r_r omega_r + r_l omega_l)/2``,
    ``omega = (r_r omega_r - r_l omega_l)/(2b)``, and every model built on the
    chassis (``CoupledDrive``, ``PwmCoupledDrive``, ``BatteryPwmDrive``,
    ``WheelSpeedCascade``) uses both radii.

    Raises ``ParameterError`` naming the parameter, its value and the rule, and
    ``TypeError`` unless exactly one of ``wheel_radius`` and the pair
    ``right_radius``, ``left_radius`` is given.
    """

    def __new__(cls, *, mass: float, yaw_inertia: float, wheel_radius: float | None = None, half_track: float, right_radius: float | None = None, left_radius: float | None = None) -> Chassis: ...
    @staticmethod
    def from_calibration(*, mass: float, yaw_inertia: float, calibration: WheelCalibration) -> Chassis:
        """A chassis of ``mass`` M (kg, > 0) and ``yaw_inertia`` J (kg·m², > 0) on the
        wheels of ``calibration`` (a ``WheelCalibration``: radii r_r, r_l and half
        track b, m), e.g. ``calibrate_wheels(...).calibration``.
        """
    @property
    def mass(self) -> float:
        """Robot mass M, kg."""
    @property
    def yaw_inertia(self) -> float:
        """Yaw inertia J about the axle midpoint, kg·m²."""
    @property
    def wheel_radius(self) -> float:
        """Wheel radius r, m: the mean (r_r + r_l)/2 of the two radii, each of them
        when they are equal.
        """
    @property
    def right_radius(self) -> float:
        """Right wheel radius r_r, m."""
    @property
    def left_radius(self) -> float:
        """Left wheel radius r_l, m."""
    @property
    def half_track(self) -> float:
        """Half the track b (centre to each wheel), m."""
    @property
    def geometry(self) -> WheelGeometry:
        """The wheel geometry (r, b), with the mean radius when the radii differ."""
    @property
    def calibration(self) -> WheelCalibration:
        """The wheels (r_r, r_l, b) as a ``WheelCalibration``, m."""
    @property
    def force_map(self) -> _FloatArray:
        """The corrected force map ``[[1/M, 1/M], [b/J, -b/J]]`` (2×2) from wheel forces
        ``(f_r, f_l)`` (N) to ``(dv/dt, domega/dt)`` (notes §5 erratum).
        """
    @overload
    def accelerations(self, right_force: float, left_force: float) -> tuple[float, float]: ...
    @overload
    def accelerations(self, right_force: ArrayLike, left_force: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """``(dv/dt, domega/dt)`` (m/s², rad/s²) from wheel forces ``right_force``,
        ``left_force`` (N): ``M dv/dt = f_r + f_l``, ``J domega/dt = b (f_r - f_l)``.
        """
    @overload
    def wheel_forces(self, linear_acceleration: float, angular_acceleration: float) -> tuple[float, float]: ...
    @overload
    def wheel_forces(self, linear_acceleration: ArrayLike, angular_acceleration: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Wheel forces ``(f_r, f_l)`` (N) that give ``linear_acceleration`` (m/s²) and
        ``angular_acceleration`` (rad/s²): the inverse of ``accelerations``.
        """
    @overload
    def rim_force(self, wheel_torque: float) -> float: ...
    @overload
    def rim_force(self, wheel_torque: ArrayLike) -> _FloatArray:
        """Force at the rim ``tau / r`` (N) of a wheel torque (N·m) on a wheel of radius
        ``wheel_radius`` (the notes write ``r tau``: notes §5 erratum).
        """
    @overload
    def rim_forces(self, right_torque: float, left_torque: float) -> tuple[float, float]: ...
    @overload
    def rim_forces(self, right_torque: ArrayLike, left_torque: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Rim forces ``(tau_r / r_r, tau_l / r_l)`` (N) of the torques ``right_torque``
        and ``left_torque`` (N·m), each at its own wheel's radius.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class WheelDrive:
    """One wheel's drive as seen at the output shaft (notes §5).

    Keyword arguments: ``effective_inertia`` J_e = J_hub + J_wheel + k_g² J_m
    (kg·m², ≥ 0), ``voltage_gain`` a = k_g K_i / R (N·m/V, > 0) and ``damping``
    c = k_g² K_i K_s / R (+ viscous friction β) (N·m·s/rad, ≥ 0).

    Raises ``ParameterError`` naming the parameter, its value and the rule.
    """

    def __new__(cls, *, effective_inertia: float, voltage_gain: float, damping: float) -> WheelDrive: ...
    @property
    def effective_inertia(self) -> float:
        """Effective inertia J_e at the output shaft, kg·m²."""
    @property
    def voltage_gain(self) -> float:
        """Voltage gain a = k_g K_i / R, N·m/V."""
    @property
    def damping(self) -> float:
        """Damping c = k_g² K_i K_s / R (+ β), N·m·s/rad."""
    @staticmethod
    def from_motor(motor: DcMotor, *, hub_and_wheel_inertia: float) -> WheelDrive:
        """The drive of ``motor`` turning a wheel of own inertia
        ``hub_and_wheel_inertia`` J_hub + J_wheel (kg·m², ≥ 0): J_e = J_hub + J_wheel +
        k_g² J_m, a = k_g K_i / R, c = k_g² K_i K_s / R + β.
        """
    @overload
    def torque(self, voltage: float, speed: float) -> float: ...
    @overload
    def torque(self, voltage: ArrayLike, speed: ArrayLike) -> _FloatArray:
        """Drive torque ``a e - c omega`` (N·m) at ``voltage`` (V) and output-shaft
        ``speed`` (rad/s).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class CoupledDrive:
    """The coupled motor + chassis model (the consistent form of notes §5
    with §2).

    State ``(x, y, psi, omega_r, omega_l)`` in (m, m, rad, rad/s, rad/s), wheel speeds
    at the output shaft; input ``(e_r, e_l)``, the motor terminal voltages in V::

        [[M_rr, M_rl], [M_rl, M_ll]] d(omega_r, omega_l)/dt
            = (a_r e_r - c_r omega_r, a_l e_l - c_l omega_l)
        M_rr = J_e,r + r_r² (M/4 + J/(4b²)),  M_ll = J_e,l + r_l² (M/4 + J/(4b²)),
        M_rl = r_r r_l (M/4 - J/(4b²))                                   (kg·m²)

    with the unicycle kinematics driven by v = (r_r omega_r + r_l omega_l)/2 (m/s)
    and omega = (r_r omega_r - r_l omega_l)/(2b) (rad/s), the right and left wheel
    radii r_r, r_l (m) of the chassis (one radius r unless the chassis was built with
    ``right_radius`` and ``left_radius``; with one radius the matrix is
    ``[[J_e,r + A, B], [B, J_e,l + A]]``, A = r² (M/4 + J/(4b²)), B = r² (M/4 - J/(4b²))).

    Keyword arguments: ``chassis`` (``Chassis``), ``right`` and ``left``
    (``WheelDrive``; ``left`` defaults to ``right``, identical motors), and optionally
    ``rolling_resistance`` μ (≥ 0, default 0: lossless) under ``gravity`` g (m/s²),
    the force ``-μ M g sgn(v)`` on the chassis (a torque r_w μ M g sgn(v)/2, N·m, on
    each wheel).

    Raises ``ParameterError`` naming the parameter, its value and the rule, also when
    the parameters are so extreme that the mass matrix, its inverse or the gains
    through it overflow or underflow (it names e.g. ``chassis.wheel_radius``).
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, chassis: Chassis, right: WheelDrive, left: WheelDrive | None = None, rolling_resistance: float = 0.0, gravity: float = ...) -> CoupledDrive: ...
    @property
    def chassis(self) -> Chassis:
        """The chassis parameters."""
    @property
    def right(self) -> WheelDrive:
        """The right wheel's drive."""
    @property
    def left(self) -> WheelDrive:
        """The left wheel's drive."""
    @property
    def rolling_resistance(self) -> float:
        """Rolling-resistance coefficient μ (0: lossless)."""
    @property
    def gravity(self) -> float:
        """Gravity g used by the rolling resistance, m/s²."""
    @property
    def calibration(self) -> WheelCalibration:
        """The wheels (r_r, r_l, b) of the chassis as a ``WheelCalibration``, m."""
    @property
    def mass_matrix(self) -> _FloatArray:
        """The wheel mass matrix ``[[M_rr, M_rl], [M_rl, M_ll]]`` (2×2), kg·m²."""
    @property
    def mass_matrix_inverse(self) -> _FloatArray:
        """Its inverse (2×2), 1/(kg·m²)."""
    @property
    def fastest_wheel_rate(self) -> float:
        """The largest decay rate of the wheel dynamics, 1/s (RK4 is stable for
        ``dt < 2.785 / rate``).
        """
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float, float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: Literal["rk4", "euler"] = "rk4") -> tuple[float, float, float, float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    def body_velocity(self, state: _Vector) -> tuple[float, float]:
        """Body velocity ``(v, omega)`` (m/s, rad/s) at ``state``:
        ``v = (r_r omega_r + r_l omega_l)/2``, ``omega = (r_r omega_r - r_l omega_l)/(2b)``.
        """
    def wheel_accelerations(self, state: _Vector, input: _Vector) -> tuple[float, float]:
        """Wheel accelerations ``(domega_r/dt, domega_l/dt)`` (rad/s²) at ``state`` under
        voltages ``input`` (V).
        """
    def body_accelerations(self, state: _Vector, input: _Vector) -> tuple[float, float]:
        """Body accelerations ``(dv/dt, domega/dt)`` (m/s², rad/s²) at ``state`` under
        voltages ``input`` (V).
        """
    def ground_forces(self, state: _Vector, input: _Vector) -> tuple[float, float]:
        """Ground forces ``(f_r, f_l)`` (N) the wheels exert on the chassis at ``state``
        under voltages ``input`` (V).
        """
    def voltages_for(self, state: _Vector, linear_acceleration: float, angular_acceleration: float) -> tuple[float, float]:
        """Inverse dynamics: voltages ``(e_r, e_l)`` (V) that give
        ``linear_acceleration`` (m/s²) and ``angular_acceleration`` (rad/s²) at
        ``state`` (no supply limit applied).
        """
    def steady_wheel_speeds(self, input: _Vector) -> tuple[float, float]:
        """Steady wheel speeds ``(a_r e_r / c_r, a_l e_l / c_l)`` (rad/s) at constant
        voltages ``input`` (V).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class PwmCoupledDrive:
    """The coupled drive behind two averaged PWM drivers (notes §3, §5): same state
    as ``CoupledDrive``, input the duty cycles ``(d_r, d_l)`` in percent (clamped to
    ±100), the terminal voltages being ``f(d, omega)`` of each driver.

    Keyword arguments: ``drive`` (``CoupledDrive``), ``right_driver`` and
    ``left_driver`` (``PwmDriver``; ``left_driver`` defaults to ``right_driver``).
    ``PwmCoupledDrive.from_motors`` builds all of it from two ``DcMotor``.

    Raises ``ParameterError`` naming the parameter (e.g.
    ``right_driver.supply_voltage``) when a wheel's full-duty torque, its back-EMF
    feedback or the full-duty wheel acceleration overflows.
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, drive: CoupledDrive, right_driver: PwmDriver, left_driver: PwmDriver | None = None) -> PwmCoupledDrive: ...
    @property
    def drive(self) -> CoupledDrive:
        """The voltage-driven model underneath."""
    @property
    def right_driver(self) -> PwmDriver:
        """The right wheel's driver."""
    @property
    def left_driver(self) -> PwmDriver:
        """The left wheel's driver."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float, float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: Literal["rk4", "euler"] = "rk4") -> tuple[float, float, float, float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    @staticmethod
    def from_motors(*, chassis: Chassis, right_motor: DcMotor, left_motor: DcMotor | None = None, hub_and_wheel_inertia: float, supply_voltage: float) -> PwmCoupledDrive:
        """Chassis, drives and drivers from two motors (``left_motor`` defaults to
        ``right_motor``), each turning a wheel of own inertia ``hub_and_wheel_inertia``
        (kg·m², ≥ 0), both drivers on ``supply_voltage`` V_s (V, > 0).
        """
    def voltages(self, state: _Vector, input: _Vector) -> tuple[float, float]:
        """The averaged terminal voltages ``(e_r, e_l)`` (V) at ``state`` for duties
        ``input`` (percent).
        """
    def duties_for(self, state: _Vector, linear_acceleration: float, angular_acceleration: float) -> tuple[tuple[float, bool], tuple[float, bool]]:
        """Inverse dynamics in duty cycles: ``((d_r, saturated_r), (d_l, saturated_l))``
        giving ``linear_acceleration`` (m/s²) and ``angular_acceleration`` (rad/s²) at
        ``state``, saturated (and flagged) where the voltage is out of reach.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class DcMotor:
    """A DC motor with gear head (notes §2, eq. (1)–(8)): state omega, the output-shaft
    speed (rad/s); input e, the terminal voltage (V)::

        domega/dt = -k2 omega + k1 e,  k1 = k_g K_i / (R J),  k2 = k_g² K_i K_s / (R J)

    with J = J_L + k_g² J_m. Keyword arguments: ``resistance`` R (Ω, > 0),
    ``torque_constant`` K_i (N·m/A, > 0), ``speed_constant`` K_s (V·s/rad, > 0),
    ``gear_ratio`` k_g (> 0), ``rotor_inertia`` J_m and ``load_inertia`` J_L
    (kg·m², ≥ 0, not both zero), ``viscous_friction`` β at the output shaft
    (N·m·s/rad, ≥ 0; default 0 as in the notes).

    The element-wise methods broadcast like NumPy ufuncs.
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, resistance: float, torque_constant: float, speed_constant: float, gear_ratio: float, rotor_inertia: float, load_inertia: float, viscous_friction: float = 0.0) -> DcMotor: ...
    @property
    def resistance(self) -> float:
        """Armature resistance R, Ω."""
    @property
    def torque_constant(self) -> float:
        """Torque constant K_i, N·m/A."""
    @property
    def speed_constant(self) -> float:
        """Speed (back-EMF) constant K_s, V·s/rad."""
    @property
    def gear_ratio(self) -> float:
        """Gear ratio k_g (dimensionless): motor turns per output-shaft turn."""
    @property
    def rotor_inertia(self) -> float:
        """Rotor inertia J_m, kg·m²."""
    @property
    def load_inertia(self) -> float:
        """Load inertia J_L at the output shaft, kg·m²."""
    @property
    def viscous_friction(self) -> float:
        """Viscous friction β at the output shaft, N·m·s/rad."""
    @property
    def total_inertia(self) -> float:
        """Total inertia J = J_L + k_g² J_m (eq. (6)), kg·m²."""
    @property
    def k1(self) -> float:
        """Voltage gain k1 = k_g K_i / (R J) (eq. (8)), rad/s² per V."""
    @property
    def k2(self) -> float:
        """Back-EMF decay rate k2 = k_g² K_i K_s / (R J) (eq. (8)), 1/s."""
    @property
    def friction_rate(self) -> float:
        """Friction decay rate β/J, 1/s."""
    @property
    def decay_rate(self) -> float:
        """Total decay rate k2 + β/J, 1/s (the pole)."""
    @property
    def time_constant(self) -> float:
        """Time constant 1/(k2 + β/J), s."""
    @property
    def dc_gain(self) -> float:
        """DC gain k1/(k2 + β/J): steady output speed per volt, rad/s per V."""
    @property
    def back_emf_per_speed(self) -> float:
        """K_s k_g, V per rad/s of output-shaft speed (the PWM drive's constant)."""
    @property
    def rk4_stability_limit(self) -> float:
        """The largest stable RK4 step 2.785.../(k2 + β/J), s."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    @staticmethod
    def illustrative_soccer() -> DcMotor:
        """A small robot-soccer motor with a 19:1 gear head. **Illustrative values**, not
        from the kit's spec sheets (the notes do not include them).
        """
    def transfer_function(self) -> tuple[list[float], list[float]]:
        """Transfer function from voltage to output speed ``k1 / (s + k2 + β/J)`` as
        ``(numerator, denominator)`` coefficient lists, highest power first.
        """
    def zoh_coefficients(self, dt: float) -> tuple[float, float]:
        """Exact zero-order-hold coefficients ``(a, b)`` for step ``dt`` (s, > 0):
        ``omega[k+1] = a omega[k] + b e[k]``, ``a = exp(-k2 dt)``.
        """
    def check_rk4_step(self, dt: float) -> float:
        """``dt`` if RK4 is stable at that step, else ``ParameterError`` naming the limit."""
    def first_order(self) -> FirstOrderMotor:
        """The identified-form model (k1, k2 + β/J) of this motor."""
    def current_driven(self) -> CurrentDrivenMotor:
        """The same motor driven by its armature current (notes §2, after eq. (8)):
        ``current_gain`` k_g K_i / J and ``friction_rate`` β/J.
        """
    @overload
    def no_load_speed(self, voltage: float) -> float: ...
    @overload
    def no_load_speed(self, voltage: ArrayLike) -> _FloatArray:
        """Steady output speed at a constant ``voltage`` (V) with no load, rad/s."""
    @overload
    def stall_torque(self, voltage: float) -> float: ...
    @overload
    def stall_torque(self, voltage: ArrayLike) -> _FloatArray:
        """Stall torque at the output shaft ``k_g K_i e / R`` (N·m) at ``voltage`` (V)."""
    @overload
    def stall_current(self, voltage: float) -> float: ...
    @overload
    def stall_current(self, voltage: ArrayLike) -> _FloatArray:
        """Stall current ``e / R`` (A) at ``voltage`` (V)."""
    @overload
    def torque_at_speed(self, voltage: float, speed: float) -> float: ...
    @overload
    def torque_at_speed(self, voltage: ArrayLike, speed: ArrayLike) -> _FloatArray:
        """The torque-speed line: output torque (N·m) at ``voltage`` (V) and output-shaft
        ``speed`` (rad/s), friction subtracted.
        """
    @overload
    def current(self, voltage: float, speed: float) -> float: ...
    @overload
    def current(self, voltage: ArrayLike, speed: ArrayLike) -> _FloatArray:
        """Armature current ``(e - K_s k_g omega) / R`` (A) at ``voltage`` (V) and
        ``speed`` (rad/s).
        """
    @overload
    def back_emf(self, speed: float) -> float: ...
    @overload
    def back_emf(self, speed: ArrayLike) -> _FloatArray:
        """Back-EMF ``K_s k_g omega`` (V) at output-shaft ``speed`` (rad/s)."""
    @overload
    def step_response(self, *, voltage: float, time: float, initial_speed: float | None = None) -> float: ...
    @overload
    def step_response(self, *, voltage: ArrayLike, time: ArrayLike, initial_speed: ArrayLike | None = None) -> _FloatArray:
        """Output speed (rad/s) after a ``voltage`` (V) step, at ``time`` t (s, ≥ 0),
        from ``initial_speed`` (rad/s, default 0): the exact solution
        ``omega(t) = a omega0 + (k1/λ)(1 - a) e``, ``a = exp(-λ t)``, λ = k2 + β/J.
        Keyword arguments only (``step_response(voltage=6.0, time=0.1)``), in the
        order of the Rust method.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class FirstOrderMotor:
    """A motor given by its identified constants (notes §2, eq. (8)):
    ``domega/dt = -k2 omega + k1 e``, state omega (rad/s), input e (V).

    Keyword arguments: ``k1`` (rad/s² per V, > 0), ``k2`` (1/s, > 0).
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, k1: float, k2: float) -> FirstOrderMotor: ...
    @property
    def k1(self) -> float:
        """Voltage gain k1, rad/s² per V."""
    @property
    def k2(self) -> float:
        """Decay rate k2, 1/s."""
    @property
    def time_constant(self) -> float:
        """Time constant 1/k2, s."""
    @property
    def dc_gain(self) -> float:
        """DC gain k1/k2, rad/s per V."""
    @property
    def rk4_stability_limit(self) -> float:
        """The largest stable RK4 step 2.785.../k2, s."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    def transfer_function(self) -> tuple[list[float], list[float]]:
        """Transfer function ``k1 / (s + k2)`` as ``(numerator, denominator)``."""
    def zoh_coefficients(self, dt: float) -> tuple[float, float]:
        """Exact zero-order-hold coefficients ``(a, b)`` for step ``dt`` (s, > 0)."""
    def check_rk4_step(self, dt: float) -> float:
        """``dt`` if RK4 is stable at that step, else ``ParameterError`` naming the limit."""
    @overload
    def step_response(self, *, voltage: float, time: float, initial_speed: float | None = None) -> float: ...
    @overload
    def step_response(self, *, voltage: ArrayLike, time: ArrayLike, initial_speed: ArrayLike | None = None) -> _FloatArray:
        """Speed (rad/s) after a ``voltage`` (V) step, at ``time`` t (s, ≥ 0), from
        ``initial_speed`` (rad/s, default 0), exactly:
        ``omega(t) = a omega0 + (k1/k2)(1 - a) e``, ``a = exp(-k2 t)``.
        Keyword arguments only (``step_response(voltage=6.0, time=0.1)``), in the
        order of the Rust method.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class CurrentDrivenMotor:
    """The motor driven by its armature current (notes §2, after eq. (8)): state omega
    (rad/s, output shaft), input the current i (A)::

        domega/dt = (k_g K_i / J) i - (β/J) omega

    Keyword arguments: ``current_gain`` k_g K_i / J (rad/s² per A, > 0) and
    ``friction_rate`` β/J (1/s, ≥ 0; default 0 as in the notes, when the model is
    a pure integrator). ``DcMotor.current_driven`` builds it from a motor.
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, current_gain: float, friction_rate: float = 0.0) -> CurrentDrivenMotor: ...
    @property
    def current_gain(self) -> float:
        """Current gain k_g K_i / J, rad/s² per A."""
    @property
    def friction_rate(self) -> float:
        """Friction decay rate β/J, 1/s."""
    @property
    def rk4_stability_limit(self) -> float:
        """The largest stable RK4 step 2.785.../(β/J), s (``inf`` without friction)."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    def zoh_coefficients(self, dt: float) -> tuple[float, float]:
        """Exact zero-order-hold coefficients ``(a, b)`` for step ``dt`` (s, > 0):
        ``omega[k+1] = a omega[k] + b i[k]`` (``a = 1``, ``b = current_gain dt``
        without friction).
        """
    def check_rk4_step(self, dt: float) -> float:
        """``dt`` if RK4 is stable at that step, else ``ParameterError`` naming the limit."""
    @overload
    def step_response(self, *, current: float, time: float, initial_speed: float | None = None) -> float: ...
    @overload
    def step_response(self, *, current: ArrayLike, time: ArrayLike, initial_speed: ArrayLike | None = None) -> _FloatArray:
        """Output speed (rad/s) after a ``current`` (A) step, at ``time`` t (s, ≥ 0),
        from ``initial_speed`` (rad/s, default 0), exactly: the ramp
        ``omega0 + current_gain i t`` without friction, else
        ``a omega0 + (current_gain/friction_rate)(1 - a) i``,
        ``a = exp(-friction_rate t)``. Keyword arguments only
        (``step_response(current=0.5, time=0.1)``), in the order of the Rust method.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class WheelAssembly:
    """The load inertia of one wheel assembly (notes §2): hub, wheel and the share of
    the robot's mass felt at the rim.

    Keyword arguments: ``hub_mass``, ``wheel_mass``, ``robot_mass`` (kg, ≥ 0),
    ``inner_radius`` r_in and ``outer_radius`` r_out (m, > 0, r_in ≤ r_out)::

        J_hub = M_hub r_in²/2,  J_wheel = M_wheel (r_in² + r_out²)/2,
        J_robot = M_robot r_out²/2,  J_L = J_hub + J_wheel + J_robot
    """

    def __new__(cls, *, hub_mass: float, wheel_mass: float, robot_mass: float, inner_radius: float, outer_radius: float) -> WheelAssembly: ...
    @property
    def hub_mass(self) -> float:
        """Hub mass, kg."""
    @property
    def wheel_mass(self) -> float:
        """Wheel mass, kg."""
    @property
    def robot_mass(self) -> float:
        """Robot mass, kg."""
    @property
    def inner_radius(self) -> float:
        """Hub radius r_in, m."""
    @property
    def outer_radius(self) -> float:
        """Wheel radius r_out, m."""
    @property
    def hub_inertia(self) -> float:
        """J_hub = M_hub r_in²/2, kg·m²."""
    @property
    def wheel_inertia(self) -> float:
        """J_wheel = M_wheel (r_in² + r_out²)/2, kg·m²."""
    @property
    def robot_inertia(self) -> float:
        """J_robot = M_robot r_out²/2, kg·m²."""
    @property
    def load_inertia(self) -> float:
        """J_L = J_hub + J_wheel + J_robot, kg·m²."""
    @property
    def wheel_inertia_without_robot(self) -> float:
        """J_hub + J_wheel, kg·m² (for the coupled chassis model, which accounts for the
        robot's mass through the chassis).
        """
    @staticmethod
    def illustrative_soccer() -> WheelAssembly:
        """The wheel of ``DcMotor.illustrative_soccer`` (**illustrative values**)."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class PwmDriver:
    """The averaging relation of a PWM driver (notes §3): an H-bridge acting as a
    current source; when off no current flows and the terminal voltage is the
    back-EMF. Average terminal voltage over a command period::

        e = f(d, omega) = V_s d/100 + e_emf (1 - |d|/100),   e_emf = K_s k_g omega

    Keyword arguments: ``supply_voltage`` V_s (V, > 0) and ``back_emf_per_speed``
    K_s k_g (V·s/rad, > 0); ``PwmDriver.for_motor`` takes the latter from a motor.
    Duty cycles d are in percent, -100 ≤ d ≤ 100. Methods broadcast like ufuncs.
    """

    def __new__(cls, *, supply_voltage: float, back_emf_per_speed: float) -> PwmDriver: ...
    @property
    def supply_voltage(self) -> float:
        """Supply voltage V_s, V."""
    @property
    def back_emf_per_speed(self) -> float:
        """Back-EMF constant K_s k_g, V per rad/s of output-shaft speed."""
    @staticmethod
    def for_motor(motor: DcMotor, *, supply_voltage: float) -> PwmDriver:
        """A driver for ``motor`` (its K_s k_g) on ``supply_voltage`` (V, > 0)."""
    @overload
    def average_voltage(self, duty: float, speed: float) -> float: ...
    @overload
    def average_voltage(self, duty: ArrayLike, speed: ArrayLike) -> _FloatArray:
        """Average terminal voltage ``f(d, omega)`` (V) at ``duty`` (percent, within
        ±100; ``ParameterError`` outside) and output-shaft ``speed`` (rad/s).
        """
    @overload
    def achievable_voltage_range(self, speed: float) -> tuple[float, float]: ...
    @overload
    def achievable_voltage_range(self, speed: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The interval ``(low, high)`` (V) of average voltages reachable at ``speed``
        (rad/s).
        """
    @overload
    def duty_cycle(self, voltage: float, speed: float) -> tuple[float, bool]: ...
    @overload
    def duty_cycle(self, voltage: ArrayLike, speed: ArrayLike) -> tuple[_FloatArray, _BoolArray]:
        """The corrected inverse ``d = g(e, omega) = s |d|`` with ``s = sign(e - e_emf)``
        (notes §3 erratum: the notes drop ``s``): returns ``(duty, saturated)``
        for ``voltage`` (V) at ``speed`` (rad/s). A voltage out of reach saturates
        (to ±100 while the back-EMF is below the supply) with ``saturated`` True (a
        bool array for array inputs); ``duty_cycles`` also counts them.
        """
    @overload
    def duty_cycles(self, voltage: float, speed: float) -> tuple[float, bool, SaturationReport]: ...
    @overload
    def duty_cycles(self, voltage: ArrayLike, speed: ArrayLike) -> tuple[_FloatArray, _BoolArray, SaturationReport]:
        """``duty_cycle`` with the saturations counted: ``(duty, saturated, report)``,
        where ``report`` is a ``SaturationReport`` giving how many requests were out
        of reach and the row-major index of the first.
        """
    @overload
    def duty_cycle_strict(self, voltage: float, speed: float) -> float: ...
    @overload
    def duty_cycle_strict(self, voltage: ArrayLike, speed: ArrayLike) -> _FloatArray:
        """As ``duty_cycle`` but raises ``SaturationError`` instead of saturating;
        returns the duty cycle (percent).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class SaturationReport:
    """How many requests of a ``PwmDriver.duty_cycles`` batch were out of reach of the
    supply and saturated: ``saturated`` (the count) and ``first_saturated`` (the
    flat, row-major index of the first into the broadcast shape, or ``None``;
    ``numpy.unravel_index`` turns it into a position). A result object, built only
    by ``duty_cycles``; it is falsy when nothing saturated.
    """

    @property
    def saturated(self) -> int:
        """Number of saturated requests."""
    @property
    def first_saturated(self) -> int | None:
        """Row-major index of the first saturated request, or ``None``."""
    def __bool__(self) -> bool: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...

@final
class PwmMotor:
    """A DC motor behind an averaged PWM driver (notes §3): state omega (rad/s), input
    the duty cycle d (percent, clamped to ±100)::

        domega/dt = -k2 omega + k1 f(d, omega) - (β/J) omega

    Keyword arguments: ``motor`` (``DcMotor``) and ``supply_voltage`` V_s (V, > 0).
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, motor: DcMotor, supply_voltage: float) -> PwmMotor: ...
    @property
    def motor(self) -> DcMotor:
        """The motor."""
    @property
    def driver(self) -> PwmDriver:
        """The driver (V_s and the motor's K_s k_g)."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    @overload
    def steady_speed(self, duty: float) -> float: ...
    @overload
    def steady_speed(self, duty: ArrayLike) -> _FloatArray:
        """Steady output speed (rad/s) at constant ``duty`` (percent)."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class SwitchedPwm:
    """The switched PWM waveform (notes Fig. 4, 6, 7): inside each command period
    ``command_period`` T_1 (s) the driver switches at ``switching_period`` T_2 (s,
    dividing T_1); in each T_2 it is on (±V_s) for the fraction |d|/100 and off (zero
    current) for the rest. Its response converges to the averaged one as T_2 → 0.
    """

    def __new__(cls, *, command_period: float, switching_period: float) -> SwitchedPwm: ...
    @property
    def command_period(self) -> float:
        """Command period T_1, s."""
    @property
    def switching_period(self) -> float:
        """Switching period T_2, s."""
    @property
    def pulses_per_command(self) -> int:
        """Switching periods per command period, T_1/T_2."""
    def switched_response(self, drive: PwmMotor, initial_speed: float, duties: ArrayLike) -> _FloatArray:
        """Speeds (rad/s) at the command boundaries, shape (K + 1,), of ``drive``
        (``PwmMotor``) from ``initial_speed`` under ``duties[k]`` (percent) over period
        k, simulating the switched waveform exactly.
        """
    def switched_edges(self, drive: PwmMotor, initial_speed: float, duties: ArrayLike) -> _FloatArray:
        """Every switching edge ``(t, omega)`` (s, rad/s) of the switched response, shape
        (M, 2): the waveform in full, for plotting against the averaged response.
        """
    def averaged_response(self, drive: PwmMotor, initial_speed: float, duties: ArrayLike) -> _FloatArray:
        """The averaged model's speeds (rad/s) at the command boundaries, shape (K + 1,),
        for the same arguments as ``switched_response``.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class RollingResistance:
    """Rolling-resistance loss of a robot (notes §4): the force ``μ m g`` opposing
    motion, power ``P = μ m g |v|``. Keyword arguments: ``rolling_resistance`` μ
    (≥ 0; the notes' "static friction"), ``mass`` m (kg, ≥ 0), ``gravity`` g (m/s²,
    ≥ 0; default 9.80665).
    """

    def __new__(cls, *, rolling_resistance: float, mass: float, gravity: float = ...) -> RollingResistance: ...
    @property
    def rolling_resistance(self) -> float:
        """Rolling-resistance coefficient μ (dimensionless)."""
    @property
    def mass(self) -> float:
        """Robot mass m, kg."""
    @property
    def gravity(self) -> float:
        """Gravity g, m/s²."""
    @property
    def force(self) -> float:
        """The resisting force ``μ m g``, N."""
    @overload
    def power(self, speed: float) -> float: ...
    @overload
    def power(self, speed: ArrayLike) -> _FloatArray:
        """The power ``μ m g |v|`` (W) at ``speed`` (m/s)."""
    def profile_energy(self, times: ArrayLike, speeds: ArrayLike) -> float:
        """Energy (J) over a speed profile: the trapezoid rule on ``μ m g |v(t)|`` at
        ``times`` (s, strictly increasing) and ``speeds`` (m/s).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class Battery:
    """A battery (notes §4) of rated ``voltage`` (V, > 0) and ``capacity_amp_hours``
    (A·h, > 0): life ``T = V · Ah / P`` hours at a constant draw P (W).
    """

    def __new__(cls, *, voltage: float, capacity_amp_hours: float) -> Battery: ...
    @property
    def voltage(self) -> float:
        """Rated voltage, V."""
    @property
    def capacity_amp_hours(self) -> float:
        """Capacity, A·h."""
    @property
    def energy_watt_hours(self) -> float:
        """Stored energy ``V · Ah``, W·h."""
    @property
    def energy_joules(self) -> float:
        """Stored energy ``V · Ah · 3600``, J."""
    @overload
    def life_hours(self, power_watts: float) -> float: ...
    @overload
    def life_hours(self, power_watts: ArrayLike) -> _FloatArray:
        """Life ``V · Ah / P`` (hours) at a constant draw ``power_watts`` (W, > 0)."""
    def life_hours_for_profile(self, loss: RollingResistance, times: ArrayLike, speeds: ArrayLike) -> float:
        """Life (hours) repeating a mission whose speed profile (``times`` in s,
        ``speeds`` in m/s) costs ``loss.profile_energy`` per repetition.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class MasterSlave:
    """Master-slave wheels (notes §7): the left voltage follows the right,
    ``e_l = ratio · e_r`` with ``ratio`` alpha in [-1, 1], identical motors; in steady
    state the robot runs on a circle of radius ``b (1 + alpha)/(1 - alpha)``.
    Keyword arguments: ``ratio``, ``geometry`` (``WheelGeometry``).
    """

    def __new__(cls, *, ratio: float, geometry: WheelGeometry) -> MasterSlave: ...
    @property
    def ratio(self) -> float:
        """Slave ratio alpha = e_l / e_r (dimensionless, in [-1, 1])."""
    @property
    def geometry(self) -> WheelGeometry:
        """Wheel geometry (r, b)."""
    @property
    def turning_radius(self) -> float:
        """Steady turning radius ``b (1 + alpha)/(1 - alpha)`` (m): ``inf`` at alpha = 1,
        0 at alpha = -1.
        """
    @property
    def arc_gain(self) -> float:
        """Arc length per radian of the right wheel ``r (1 + alpha)/2``, m/rad."""
    @overload
    def left_voltage(self, right_voltage: float) -> float: ...
    @overload
    def left_voltage(self, right_voltage: ArrayLike) -> _FloatArray:
        """Slave voltage ``e_l = alpha e_r`` (V) for master ``right_voltage`` (V)."""
    @overload
    def arc_speed(self, right_speed: float) -> float: ...
    @overload
    def arc_speed(self, right_speed: ArrayLike) -> _FloatArray:
        """Arc speed ``r omega_r (1 + alpha)/2`` (m/s) at right wheel ``right_speed``
        (rad/s).
        """
    @overload
    def angular_rate(self, right_speed: float) -> float: ...
    @overload
    def angular_rate(self, right_speed: ArrayLike) -> _FloatArray:
        """Heading rate ``r omega_r (1 - alpha)/(2b)`` (rad/s) at ``right_speed`` (rad/s)."""
    def pose_after(self, initial: _Vector, right_wheel_angle: float) -> tuple[float, float, float]:
        """The pose ``(x, y, psi)`` reached from ``initial`` after the right wheel turned
        through ``right_wheel_angle`` (rad), whatever its time profile.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class MasterSlaveDrive:
    """The reduced master-slave model (notes §7 exercise): state ``(s, omega_r)``, arc
    length (m) and right wheel speed (rad/s); input ``e_r`` (V)::

        ds/dt = r (1 + alpha)/2 omega_r,   domega_r/dt = -k2 omega_r + k1 e_r

    Keyword arguments: ``configuration`` (``MasterSlave``), ``input_gain`` k1 and
    ``decay_rate`` k2 (> 0); ``MasterSlaveDrive.from_motor`` takes them from a motor.
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, configuration: MasterSlave, input_gain: float, decay_rate: float) -> MasterSlaveDrive: ...
    @property
    def configuration(self) -> MasterSlave:
        """The configuration."""
    @property
    def input_gain(self) -> float:
        """Motor input gain k1, rad/(s²·V)."""
    @property
    def decay_rate(self) -> float:
        """Motor decay rate k2, 1/s."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    @staticmethod
    def from_motor(configuration: MasterSlave, motor: DcMotor) -> MasterSlaveDrive:
        """The reduced model with ``motor``'s k1 and total decay rate. Raises
        ``ParameterError`` naming the motor's gain when the steady gain k1/k2 or the
        arc speed per volt overflows with the configuration's wheel radius.
        """
    def transfer_function(self) -> tuple[list[float], list[float]]:
        """``s(s)/e_r(s) = (r(1+alpha)/2) k1 / (s (s + k2))`` as ``(numerator,
        denominator)`` in descending powers (m/V; the ``scipy.signal`` convention).
        """
    def state_matrices(self) -> tuple[_FloatArray, _FloatArray]:
        """State-space ``(A, B)`` of ``d(s, omega_r)/dt = A (s, omega_r) + B e_r``, arrays
        of shape (2, 2) and (2, 1).
        """
    @overload
    def steady_arc_speed(self, right_voltage: float) -> float: ...
    @overload
    def steady_arc_speed(self, right_voltage: ArrayLike) -> _FloatArray:
        """Steady arc speed ``r (1+alpha)/2 (k1/k2) e_r`` (m/s) at ``right_voltage`` (V)."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class HandPoint:
    """The hand point at ``offset`` L ahead of the axle midpoint (notes §8, Fig. 10):
    ``z = (x, y) + L (cos psi, sin psi)``, ``dz/dt = T(psi) (v, omega)`` with
    ``T = [[cos psi, -L sin psi], [sin psi, L cos psi]]``, ``det T = L``.

    ``offset`` (m) must be finite and non-zero (negative puts the point behind the
    axle). The maps accept scalars or arrays and broadcast like NumPy ufuncs.
    """

    def __new__(cls, *, offset: float) -> HandPoint: ...
    @property
    def offset(self) -> float:
        """The offset L, m."""
    @overload
    def position(self, x: float, y: float, heading: float) -> tuple[float, float]: ...
    @overload
    def position(self, x: ArrayLike, y: ArrayLike, heading: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Hand position ``(z1, z2)`` (m) of a robot at ``x``, ``y`` (m) with
        ``heading`` psi (rad).
        """
    @overload
    def hand_velocity(self, heading: float, v: float, omega: float) -> tuple[float, float]: ...
    @overload
    def hand_velocity(self, heading: ArrayLike, v: ArrayLike, omega: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Hand velocity ``(dz1, dz2) = T(psi) (v, omega)`` (m/s) at ``heading`` psi
        (rad) for body velocity ``v`` (m/s), ``omega`` (rad/s).
        """
    @overload
    def unicycle_input(self, heading: float, u1: float, u2: float) -> tuple[float, float]: ...
    @overload
    def unicycle_input(self, heading: ArrayLike, u1: ArrayLike, u2: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """``(v, omega) = T(psi)⁻¹ u`` (m/s, rad/s) that moves the hand at ``u = (u1,
        u2)`` (m/s) from ``heading`` psi (rad).
        """
    @overload
    def heading_rate(self, heading: float, u1: float, u2: float) -> float: ...
    @overload
    def heading_rate(self, heading: ArrayLike, u1: ArrayLike, u2: ArrayLike) -> _FloatArray:
        """The internal dynamics ``dpsi/dt = (-sin psi u1 + cos psi u2)/L`` (rad/s) at
        ``heading`` psi (rad) under hand velocity ``(u1, u2)`` (m/s).
        """
    def input_matrix(self, heading: float) -> _FloatArray:
        """``T(psi)`` (2×2 array) at ``heading`` psi (rad)."""
    def input_matrix_inverse(self, heading: float) -> _FloatArray:
        """``T(psi)⁻¹ = [[cos psi, sin psi], [-sin psi/L, cos psi/L]]`` (2×2 array) at
        ``heading`` psi (rad).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class HandPointUnicycle:
    """The feedback-linearised unicycle as a plant (notes §8): state ``(x, y, psi)``,
    input the hand velocity ``u`` (m/s), applied through ``(v, omega) = T(psi)⁻¹ u``,
    so that ``dz/dt = u`` exactly. Keyword argument: ``hand`` (``HandPoint``).
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, hand: HandPoint) -> HandPointUnicycle: ...
    @property
    def hand(self) -> HandPoint:
        """The hand point."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: Literal["rk4", "euler"] = "rk4") -> tuple[float, float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class CircleReference:
    """A circle reference for the hand points of a batch of robots (benchmark W3).

    Keyword arguments: ``center`` (x, y) in m (finite), ``radius`` (m, > 0),
    ``angular_rate`` along the circle (rad/s, finite) and ``robots`` (≥ 1), the number
    of robots the start phases ``phi_n = 2 pi n / robots`` are spread over.
    """

    def __new__(cls, *, center: _Vector, radius: float, angular_rate: float, robots: int, first_robot: int = 0) -> CircleReference: ...
    @property
    def center(self) -> tuple[float, float]:
        """Centre (x, y), m."""
    @property
    def radius(self) -> float:
        """Radius, m."""
    @property
    def angular_rate(self) -> float:
        """Angular rate along the circle, rad/s."""
    @property
    def robots(self) -> int:
        """Number of robots the phases are spread over."""
    @property
    def first_robot(self) -> int:
        """Index in the formation of the batch's robot 0: robot ``n`` of a rollout gets
        the phase of robot ``first_robot + n`` (0 for a whole formation; set for one
        slice of it rolled out on its own).
        """
    def phase(self, robot: int) -> float:
        """Start phase ``phi_n = 2 pi n / robots`` of robot ``robot``, rad."""
    def reference(self, robot: int, t: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """Wanted hand position ``z_d`` (m) and velocity ``dz_d/dt`` (m/s) of robot
        ``robot`` at time ``t`` (s): ``((z1, z2), (dz1, dz2))``.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class FigureEightReference:
    """A figure-eight (lemniscate of Gerono) for the hand point:
    ``z_d(t) = c + (a sin theta, h sin 2 theta)``, ``theta = Omega t + phi_n``.

    Keyword arguments: ``center`` (m), ``half_width`` a and ``half_height`` h (m,
    > 0), ``angular_rate`` Omega (rad/s), ``robots`` (≥ 1).
    """

    def __new__(cls, *, center: _Vector, half_width: float, half_height: float, angular_rate: float, robots: int, first_robot: int = 0) -> FigureEightReference: ...
    @property
    def center(self) -> tuple[float, float]:
        """Centre (x, y), m."""
    @property
    def half_width(self) -> float:
        """Half the x extent a, m."""
    @property
    def half_height(self) -> float:
        """Half the y extent h, m."""
    @property
    def angular_rate(self) -> float:
        """Rate Omega of the curve parameter, rad/s."""
    @property
    def robots(self) -> int:
        """Number of robots the phases are spread over."""
    @property
    def first_robot(self) -> int:
        """Index in the formation of the batch's robot 0: robot ``n`` of a rollout gets
        the phase of robot ``first_robot + n`` (0 for a whole formation; set for one
        slice of it rolled out on its own).
        """
    def phase(self, robot: int) -> float:
        """Start phase of robot ``robot``, rad."""
    def reference(self, robot: int, t: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """Wanted hand position (m) and velocity (m/s) of robot ``robot`` at time ``t``."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class HandTracker:
    """Hand-point tracker (notes §8): ``u = dz_d/dt + K (z_d - z)``,
    ``(v, omega) = T(psi)⁻¹ u``, so the hand error decays as ``exp(-K t)`` per axis.

    Keyword arguments: ``hand`` (``HandPoint``), ``gain`` K (1/s, > 0; one number for
    both axes or a pair ``(K1, K2)``) and ``reference`` (``CircleReference`` or
    ``FigureEightReference``). A controller for ``rollout_closed_loop`` over the
    ``Unicycle``.
    """

    def __new__(cls, *, hand: HandPoint, gain: float | _Vector, reference: CircleReference | FigureEightReference) -> HandTracker: ...
    @property
    def hand(self) -> HandPoint:
        """The hand point."""
    @property
    def gain(self) -> tuple[float, float]:
        """Per-axis gain ``(K1, K2)``, 1/s."""
    @property
    def reference(self) -> CircleReference | FigureEightReference:
        """The reference."""
    def control(self, robot: int, t: float, state: _Vector) -> tuple[float, float]:
        """The unicycle input ``(v, omega)`` (m/s, rad/s) for robot ``robot`` at time
        ``t`` (s) in ``state`` ``(x, y, psi)``.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class SpeedMap:
    """The measured steady-state wheel speed ``omega = f(d)`` (rad/s) against duty cycle
    d (percent), notes §9 A2, eq. (15): piecewise linear through the samples, strictly
    increasing, with the exact inverse used by eq. (16)–(18).

    Keyword arguments: ``duties`` (percent, within ±100) and ``speeds`` (rad/s), equal
    lengths ≥ 2, both strictly increasing. ``SpeedMap.from_gains`` and
    ``SpeedMap.from_motor_model`` build the model-based map of a motor with friction.
    """

    def __new__(cls, *, duties: ArrayLike, speeds: ArrayLike) -> SpeedMap: ...
    @property
    def duties(self) -> _FloatArray:
        """Sampled duty cycles, percent."""
    @property
    def speeds(self) -> _FloatArray:
        """Sampled speeds, rad/s."""
    @property
    def speed_range(self) -> tuple[float, float]:
        """``(f(d_first), f(d_last))``, rad/s."""
    @staticmethod
    def from_gains(*, input_gain: float, decay_rate: float, friction_rate: float, supply_voltage: float, samples: int = 201) -> SpeedMap:
        """The model-based map ``f(d) = k1 V_s (d/100) / (k2 |d|/100 + β/J)`` sampled at
        ``samples`` duties, from ``input_gain`` k1, ``decay_rate`` k2,
        ``friction_rate`` β/J (> 0: without friction f does not depend on d) and
        ``supply_voltage`` V_s.
        """
    @staticmethod
    def from_motor_model(motor: DcMotor, *, supply_voltage: float, samples: int = 201) -> SpeedMap:
        """``from_gains`` with the constants of ``motor`` (which needs viscous friction)."""
    @overload
    def speed(self, duty: float) -> float: ...
    @overload
    def speed(self, duty: ArrayLike) -> _FloatArray:
        """``f(duty)`` (rad/s), clamped to the sampled duties."""
    @overload
    def duty(self, speed: float) -> tuple[float, bool]: ...
    @overload
    def duty(self, speed: ArrayLike) -> tuple[_FloatArray, _BoolArray]:
        """``f⁻¹(speed)`` as ``(duty, saturated)``: a speed outside the map's range is
        clamped to its nearest end and flagged.
        """
    @overload
    def duty_strict(self, speed: float) -> float: ...
    @overload
    def duty_strict(self, speed: ArrayLike) -> _FloatArray:
        """``f⁻¹(speed)`` (percent), raising ``SaturationError`` outside the range."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class UavDrive:
    """A robot driven through its speed map (notes §9, A1–A3): both wheels at ``f(d)``,
    body velocity by eq. (13)–(14). Keyword arguments: ``speed_map`` (``SpeedMap``),
    ``geometry`` (``WheelGeometry``).

    Raises ``ParameterError`` naming ``geometry.wheel_radius``, ``geometry.half_track``
    or ``speed_map.speed`` when the body speed or turn rate they give overflows.
    """

    def __new__(cls, *, speed_map: SpeedMap, geometry: WheelGeometry) -> UavDrive: ...
    @property
    def speed_map(self) -> SpeedMap:
        """The speed map."""
    @property
    def geometry(self) -> WheelGeometry:
        """The wheel geometry."""
    @property
    def max_speed(self) -> float:
        """``v_max = r f(100)`` (eq. (19)), m/s."""
    @overload
    def max_turn_rate(self, speed_fraction: float) -> float: ...
    @overload
    def max_turn_rate(self, speed_fraction: ArrayLike) -> _FloatArray:
        """``omega_max = (1 - alpha) v_max / b`` (eq. (20)), rad/s, at ``speed_fraction``
        alpha.
        """
    @overload
    def duty_cycles(self, linear_speed: float, angular_speed: float) -> tuple[float, float, bool]: ...
    @overload
    def duty_cycles(self, linear_speed: ArrayLike, angular_speed: ArrayLike) -> tuple[_FloatArray, _FloatArray, _BoolArray]:
        """Duty cycles ``(d_r, d_l, saturated)`` (percent) for ``linear_speed`` (m/s) and
        ``angular_speed`` (rad/s), eq. (17)–(18).
        """
    @overload
    def body_velocity(self, right_duty: float, left_duty: float) -> tuple[float, float]: ...
    @overload
    def body_velocity(self, right_duty: ArrayLike, left_duty: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Body velocity ``(v, omega)`` (m/s, rad/s) at duty cycles ``right_duty``,
        ``left_duty`` (percent).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class ConstrainedUnicycle:
    """Constant-altitude UAV kinematics (notes §9): the unicycle with ``min_speed ≤ v ≤
    max_speed`` (m/s) and ``|omega| ≤ max_turn_rate`` (rad/s), inputs clipped.
    State ``(x, y, psi)``, input ``(v, omega)``.
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, min_speed: float, max_speed: float, max_turn_rate: float) -> ConstrainedUnicycle: ...
    @property
    def min_speed(self) -> float:
        """Minimum speed, m/s."""
    @property
    def max_speed(self) -> float:
        """Maximum speed, m/s."""
    @property
    def max_turn_rate(self) -> float:
        """Maximum turn rate, rad/s."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float, float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    def clip(self, input: _Vector) -> tuple[float, float]:
        """``input`` ``(v, omega)`` clipped to the limits."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class UavEmulator:
    """The UAV emulator of notes §9: speed fraction alpha (``v = alpha v_max``), heading
    rate as the input, clipped to ``±omega_max(alpha)`` (eq. (20)), wheels driven by
    eq. (17)–(18). State ``(x, y, psi)`` (m, m, rad), input the requested heading rate
    (rad/s). Keyword arguments: ``drive`` (``UavDrive``), ``speed_fraction`` alpha in
    (0, 1].
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, drive: UavDrive, speed_fraction: float) -> UavEmulator: ...
    @property
    def drive(self) -> UavDrive:
        """The drive."""
    @property
    def speed_fraction(self) -> float:
        """Speed fraction alpha = v / v_max (dimensionless, in (0, 1])."""
    @property
    def speed(self) -> float:
        """Flight speed ``alpha v_max``, m/s."""
    @property
    def max_turn_rate(self) -> float:
        """``omega_max(alpha)``, rad/s."""
    @property
    def limits(self) -> ConstrainedUnicycle:
        """The equivalent ``ConstrainedUnicycle`` limits."""
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: Literal["rk4", "euler"] = "rk4") -> tuple[float, float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    def command(self, turn_rate: float) -> dict[str, float | bool]:
        """What the emulator does with a ``turn_rate`` request (rad/s): a dict with
        ``right_duty``, ``left_duty`` (percent), ``saturated``,
        ``commanded_turn_rate`` (rad/s), ``turn_rate_clipped``, ``linear_speed`` (m/s)
        and ``angular_speed`` (rad/s).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class OrbitGuidance:
    """A guidance law that flies an orbit (notes §9 emulation): heading-rate requests
    that turn the course onto a circle of ``radius`` (m) about ``center`` (m),
    travelled in ``direction`` (``"counterclockwise"`` or ``"clockwise"``) at
    ``speed`` (m/s), with ``convergence_gain`` k_o (> 0) and ``heading_gain`` k_psi
    (1/s, > 0).
    """

    def __new__(cls, *, center: _Vector, radius: float, speed: float, convergence_gain: float, heading_gain: float, direction: Literal["counterclockwise", "clockwise"] = "counterclockwise") -> OrbitGuidance: ...
    @property
    def center(self) -> tuple[float, float]:
        """Centre, m."""
    @property
    def radius(self) -> float:
        """Radius, m."""
    @property
    def direction(self) -> Literal["counterclockwise", "clockwise"]:
        """``"counterclockwise"`` or ``"clockwise"``."""
    @property
    def speed(self) -> float:
        """Flight speed assumed by the feedforward, m/s."""
    @property
    def convergence_gain(self) -> float:
        """Convergence gain k_o (dimensionless): how sharply the course turns toward the
        circle.
        """
    @property
    def heading_gain(self) -> float:
        """Heading gain k_psi, 1/s."""
    def distance_error(self, state: _Vector) -> float:
        """Distance of ``state``'s position from the orbit ``|p - c| - R`` (m)."""
    def heading_rate(self, robot: int, t: float, state: _Vector) -> float:
        """The requested heading rate (rad/s) for robot ``robot`` at time ``t`` (s) in
        ``state`` ``(x, y, psi)``.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class GuidedUav:
    """A ``UavEmulator`` steered by an ``OrbitGuidance``: the controller that
    ``rollout_closed_loop`` runs for the ``Unicycle``, returning the ``(v, omega)``
    (m/s, rad/s) the emulated duty cycles produce for the clipped heading-rate
    request. Keyword arguments: ``emulator``, ``law``.
    """

    def __new__(cls, *, emulator: UavEmulator, law: OrbitGuidance) -> GuidedUav: ...
    @property
    def emulator(self) -> UavEmulator:
        """The emulator."""
    @property
    def law(self) -> OrbitGuidance:
        """The guidance law."""
    def control(self, robot: int, t: float, state: _Vector) -> tuple[float, float]:
        """The unicycle input ``(v, omega)`` (m/s, rad/s) for robot ``robot`` at time
        ``t`` (s) in ``state``.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class DormandPrince:
    """Adaptive Dormand–Prince 5(4) with the input held constant (zero-order hold).

    Keyword arguments: ``rtol`` (in [0, 1]) and ``atol`` (state units, ≥ 0), not both
    zero; ``max_steps`` (step attempts per call, default 100000), ``initial_step`` (s,
    default automatic) and ``min_step`` (s, default 0).
    """

    def __new__(cls, *, rtol: float, atol: float, max_steps: int = ..., initial_step: float | None = None, min_step: float = 0.0) -> DormandPrince: ...
    @property
    def rtol(self) -> float:
        """Relative tolerance (dimensionless)."""
    @property
    def atol(self) -> float:
        """Absolute tolerance, state units."""
    @property
    def max_steps(self) -> int:
        """Limit on step attempts per call."""
    @property
    def initial_step(self) -> float | None:
        """First step tried, s (None: automatic)."""
    @property
    def min_step(self) -> float:
        """Smallest step allowed, s."""
    def integrate(self, model: _RolloutModel, state: _Vector, input: _Vector, t0: float, t1: float) -> dict[str, Any]:
        """Integrate ``model`` from ``state`` at ``t0`` to ``t1`` (s) with ``input`` held;
        returns a dict with ``state`` (tuple), ``steps``, ``rejected`` and
        ``evaluations``. ``IntegrationError`` if the tolerance cannot be met.
        """
    def integrate_to_times(self, model: _RolloutModel, state: _Vector, input: _Vector, t0: float, times: ArrayLike) -> _FloatArray:
        """The states at each of ``times`` (s, ≥ t0, non-decreasing) from ``state`` at
        ``t0`` with ``input`` held: an array of shape (len(times), nx).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

_RolloutModel: TypeAlias = (
    Unicycle
    | CoupledDrive
    | PwmCoupledDrive
    | DcMotor
    | FirstOrderMotor
    | CurrentDrivenMotor
    | PwmMotor
    | MasterSlaveDrive
    | HandPointUnicycle
    | ConstrainedUnicycle
    | UavEmulator
    | WheelKinematics
    | InductiveMotor
    | BatteryPwmDrive
)
"""A built-in model ``rollout`` accepts."""
_Controller: TypeAlias = HandTracker | GuidedUav | WheelSpeedCascade
"""A built-in controller ``rollout_closed_loop`` accepts."""
_ControllerFunction: TypeAlias = Callable[[float, _FloatArray], ArrayLike]
"""A user's controller: ``controller(t, states) -> inputs``, states (N, nx), inputs (N, nu)."""

@final
class Model:
    """A model defined by a Python function of every robot's state and input,
    ``derivative(states, inputs) -> derivatives`` with ``states`` (N, nx),
    ``inputs`` (N, nu) and the result (N, nx) (state units per second), vectorised
    over robots with NumPy. It works wherever a built-in model does: ``rollout``,
    ``rollout_closed_loop``, ``step``, ``linearize``, with ``method="rk4"`` or
    ``"euler"`` (no closed form is known for it); the function is called once per
    integrator stage for all robots (4 calls per RK4 step).

    Args:
        derivative: the callable. It receives read-only float64 arrays; a result of
            another shape, a non-numeric result or an exception stops the caller
            (the exception propagates with its traceback).
        state_size: nx (>= 1).
        input_size: nu (>= 0).
        state_names, input_names, state_units, input_units: optional sequences of
            str of lengths nx and nu (labels for plots); by default ``x0, x1, ...``,
            ``u0, ...`` and empty units.
    """

    def __new__(
        cls,
        derivative: Callable[[_FloatArray, _FloatArray], ArrayLike],
        state_size: int,
        input_size: int,
        *,
        state_names: Sequence[str] | None = None,
        input_names: Sequence[str] | None = None,
        state_units: Sequence[str] | None = None,
        input_units: Sequence[str] | None = None,
    ) -> Model: ...
    @property
    def STATE_SIZE(self) -> int:
        """Number of states nx."""
    @property
    def INPUT_SIZE(self) -> int:
        """Number of inputs nu."""
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """Units of the state components (as given; empty strings by default)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """Units of the input components (as given; empty strings by default)."""
    @property
    def function(self) -> Callable[[_FloatArray, _FloatArray], ArrayLike]:
        """The user's derivative function."""
    def derivative(self, state: ArrayLike, input: ArrayLike) -> _FloatArray:
        """``f(state, input)``: float64 array (nx,) for a state (nx,), or (N, nx) for
        states (N, nx) (the input (nu,) shared or (N, nu)).
        """
    def step(self, state: ArrayLike, input: ArrayLike, dt: float, method: Literal["rk4", "euler"] = "rk4") -> _FloatArray:
        """The state after ``dt`` seconds (> 0) with the input held, by ``method``
        (``"rk4"``, default, or ``"euler"``): shapes as ``derivative``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B)`` at ``state`` and ``input`` by central differences
        (relative step about 6e-6 per component, all robots perturbed together:
        2 (nx + nu) calls; good to about 1e-10 relative for a smooth function of unit
        scale), shapes as for the built-in models' ``linearize``.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[Any, ...], dict[str, Any]]: ...

@final
class WheelSpeedCascade:
    """A robot's control stack as one closed loop for ``CoupledDrive`` or
    ``PwmCoupledDrive``: the kinematic ``controller`` (``HandTracker`` or
    ``GuidedUav``) gives ``(v, omega)`` from the pose, the wheel-speed set points are
    ``(v ± b omega)/r_w`` (rad/s, r_w the right or left radius of the drive's
    chassis), and per wheel a proportional loop with feedforward,
    ``clamp(k_ff w* + gain (w* - w), -limit, limit)``, gives the model's input: volts
    for ``CoupledDrive`` (``limit`` in V), duty for ``PwmCoupledDrive`` (``limit`` in
    percent, <= 100; volts turned into duty by the supply). ``gain`` is in V per
    rad/s; the feedforward holds each unloaded wheel at its set point (damping over
    voltage gain). Pass it to ``rollout_closed_loop`` with the drive it was built for.

    Keyword arguments: ``controller``, ``drive``, ``gain`` (> 0), ``limit`` (> 0).
    """

    def __new__(
        cls, *, controller: HandTracker | GuidedUav, drive: CoupledDrive | PwmCoupledDrive, gain: float, limit: float
    ) -> WheelSpeedCascade: ...
    def control(self, robot: int, t: float, state: _Vector) -> tuple[float, float]:
        """The wheel commands ``(u_r, u_l)`` (V or percent) for robot ``robot`` at time
        ``t`` (s) in ``state`` ``(x, y, psi, omega_r, omega_l)``.
        """
    @property
    def gain(self) -> float:
        """Proportional gain as given, V per rad/s (for a ``PwmCoupledDrive`` turned into
        duty by the supply).
        """
    @property
    def limit(self) -> float:
        """Command limit in the model's input units (V or percent)."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

def _restore_result(name: str, state: tuple[Any, ...]) -> Any:
    """Rebuild a result object from its pickled state (what pickle and copy call)."""

@overload
def rollout(
    model: _RolloutModel | Sequence[_RolloutModel] | Model,
    initial_state: ArrayLike,
    control: ArrayLike,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = False,
    out: _FloatArray | None = None,
    steps: int | None = None,
    check_finite: bool = True,
    threads: int | None = None,
    return_controls: Literal[False] = False,
) -> _FloatArray: ...
@overload
def rollout(
    model: _RolloutModel | Sequence[_RolloutModel] | Model,
    initial_state: ArrayLike,
    control: ArrayLike,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = False,
    out: _FloatArray | None = None,
    steps: int | None = None,
    check_finite: bool = True,
    threads: int | None = None,
    return_controls: Literal[True],
) -> tuple[_FloatArray, _FloatArray]:
    """Batched open-loop rollout of N robots over T fixed steps of ``dt`` seconds.

    Each step holds its input constant (zero-order hold) and advances every robot
    inside Rust, on all cores, with the GIL released (a user ``Model`` is called
    once per integrator stage for all robots, with the GIL held).

    Args:
        model: one model with dynamics (``Unicycle``, ``CoupledDrive``,
            ``PwmCoupledDrive``, ``DcMotor``, ``FirstOrderMotor``,
            ``CurrentDrivenMotor``, ``PwmMotor``, ``MasterSlaveDrive``,
            ``HandPointUnicycle``, ``ConstrainedUnicycle``, ``UavEmulator``) shared by
            every robot, a sequence of N models of one class (per-robot
            parameters), or a user ``Model``. Its ``state_names`` and
            ``input_names`` give the state (nx) and input (nu).
        initial_state: shape (N, nx), (1, nx) or (nx,), in the model's state units;
            a single row is shared by every robot.
        control: shape (N, T, nu), with N or T possibly 1 (broadcast: one control
            for every robot, or one input held for every step; a (1, 1, nu) control
            needs ``steps=``), in the model's input units; ``control[n, k]`` is held over step
            k. One robot: ``initial_state`` (nx,) with ``control`` (T, nu) returns
            (T + 1, nx). Axes of stride 0 (``numpy.broadcast_to``) are read in
            place, never copied.
        dt: step, s (finite, > 0).
        method: ``"rk4"`` (classic Runge–Kutta, default), ``"euler"`` (forward
            Euler) or ``"exact"`` (the closed-form step; only for ``Unicycle``,
            the motors, ``PwmMotor``, ``MasterSlaveDrive`` and
            ``ConstrainedUnicycle``).
        final_only: return only the final states, shape (N, nx).
        out: a C-contiguous, writeable float64 array of exactly the result's shape
            to write into (no allocation); it is returned.
        steps: T, the number of steps; by default the length of the control's step
            axis (required for a (1, 1, nu) control). When given, that axis must be
            T or 1 (one input held for all T).
        check_finite: (default on) stop when a state becomes NaN, infinite or larger
            than 1e10 in magnitude and raise ``NonFiniteStateError`` naming the
            robot, the step, the component, its value and the likely cause
            (checked every 32 steps, then replayed to find the step: under 1 %).
        return_controls: also return the inputs applied, (N, T, nu) (the control
            as broadcast), or (N, nu) of the last step with ``final_only``.

    Returns:
        float64 array of shape (N, T + 1, nx), row 0 the initial states (mode A),
        or (N, nx) with ``final_only`` (mode B); ``(states, controls)`` with
        ``return_controls``. N is the common length of the non-singleton axes of
        ``model``, ``initial_state`` and ``control`` (1 if all are single).

    Raises:
        ValueError: shapes that do not match (the message gives the expected and
            the received shape), an empty model list, or an unknown ``method``.
        ParameterError: ``dt`` not finite and > 0, ``steps`` not a non-negative
            integer, or an output too large to allocate.
        TypeError: a ``model`` that is not (a sequence of) one of the model
            classes above, or arrays of a dtype that is not real.
        NonFiniteStateError: with ``check_finite``, a state diverged.
        ParameterError: a control row the model refuses (e.g. a duty beyond
            ±100 %), found when the rollout reads it, naming ``controls[n, k]``.
        KeyboardInterrupt: Ctrl-C during a long rollout (2**21 robot-steps or
            more; a shorter one finishes first, within about 0.1 s).

    Exceptions a user ``Model`` raises propagate with their traceback.

    An error raised before the first step leaves ``out=`` as it was; one raised
    during the run (divergence, an inadmissible control, Ctrl-C) fills it with NaN.
    Every built-in model takes the SIMD path (blocks of 8 robots in lock-step,
    AVX-512, AVX2 or SSE2 chosen at run time; ``DIFFDRIVE_SIMD=avx2|portable``
    lowers it), with results identical for every instruction set and thread count.

    ``out=`` overlapping an input (through any view, memoryview or buffer) acts as
    if the input had been copied (NumPy's rule for ufuncs). ``threads``: None uses
    rayon's global pool (sized by the environment variable ``RAYON_NUM_THREADS``,
    else one thread per core), 1 the calling thread alone (no pool, no hand-over:
    for callers that parallelise above the library), an int 2..=1024 a pool of that
    many threads (kept for later calls with the same count, for the four most recent
    counts); results are bit-identical for every count. A small rollout runs on the
    calling thread: its first robots are advanced and timed there, and if the rest
    would take under 50 µs it stays there, since waking the pool's workers costs
    10–60 µs; a larger one on the global pool starts there too, the pool's workers
    joining as they wake.

    A result of 4 MiB or more lives in memory the library reuses: once it and every
    view of it are gone, its pages are kept (for the two most recent; beyond 384 MiB
    of them, the older lazily freeable by the kernel under memory pressure) for the
    next result that fits, so a loop of rollouts does not wait for the kernel to
    zero fresh pages each call.
    """

@overload
def rollout_closed_loop(
    model: _RolloutModel | Sequence[_RolloutModel] | Model,
    controller: _Controller | _ControllerFunction,
    initial_state: ArrayLike,
    steps: int,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = False,
    out: _FloatArray | None = None,
    check_finite: bool = True,
    robots: int | None = None,
    threads: int | None = None,
    control_period: int = 1,
    return_controls: Literal[False] = False,
) -> _FloatArray: ...
@overload
def rollout_closed_loop(
    model: _RolloutModel | Sequence[_RolloutModel] | Model,
    controller: _Controller | _ControllerFunction,
    initial_state: ArrayLike,
    steps: int,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = False,
    out: _FloatArray | None = None,
    check_finite: bool = True,
    robots: int | None = None,
    threads: int | None = None,
    control_period: int = 1,
    return_controls: Literal[True],
) -> tuple[_FloatArray, _FloatArray]:
    """Batched closed-loop rollout: the controller runs at the start of every
    ``control_period``-th of ``steps`` steps of ``dt`` seconds, and its output is
    held (zero-order hold) until it runs again.

    Args:
        model: any model ``rollout`` accepts (one shared, N of one class, or a user
            ``Model``).
        controller: a callable ``controller(t, states) -> inputs`` (``t`` in s,
            ``states`` a read-only (N, nx) float64 array, the result array-like
            (N, nu) in the model's input units), called with the GIL for the call
            only; or a built-in law run in Rust inside the SIMD loop:
            ``HandTracker`` (hand-point tracking of a ``CircleReference`` or
            ``FigureEightReference``; robot n follows the reference's robot n) or
            ``GuidedUav`` (a ``UavEmulator`` steered by ``OrbitGuidance``), both for
            a ``Unicycle``, or ``WheelSpeedCascade`` (either of them driving a
            ``CoupledDrive`` or ``PwmCoupledDrive`` through wheel-speed loops).
            A built-in law's ``control(robot, t, state)`` gives the same input in
            Python.
        initial_state: shape (N, nx), (1, nx) or (nx,) in the model's state units;
            a single row is shared by every robot.
        steps: T, the number of steps (>= 1).
        dt: step, s (finite, > 0).
        method: ``"rk4"`` (default), ``"euler"`` or ``"exact"`` (the closed-form
            step, where the model has one, with the controller's input held over
            the step).
        final_only: return only the final states, shape (N, nx).
        out: a C-contiguous, writeable float64 array of exactly the result's shape
            to write into; it is returned.
        check_finite: (default on) stop when a state becomes NaN, infinite or larger
            than 1e10 in magnitude and raise ``NonFiniteStateError`` naming the
            robot, the step, the component, its value and the likely cause.
        robots: N, when neither ``model`` nor ``initial_state`` gives it (they
            must agree with it when they do).
        control_period: integrator steps per controller call (>= 1): a digital
            controller slower than the integrator.
        return_controls: also return the inputs applied, (N, T, nu), or (N, nu) of
            the last step with ``final_only``: the values the integrator used.

    Returns:
        float64 array of shape (N, T + 1, nx), row 0 the initial states, or (N, nx)
        with ``final_only``; ``(states, controls)`` with ``return_controls``.

    Raises:
        ValueError: shapes that do not match, an unknown ``method``, or a
            controller result of the wrong shape or not finite (naming the step).
        ParameterError: ``dt`` not finite and > 0, ``steps``, ``robots`` or
            ``control_period`` not a valid integer, or an input the model refuses.
        TypeError: a controller or model the library does not know, a built-in
            controller with a model it does not drive, or a controller result
            that is not numeric.
        NonFiniteStateError: with ``check_finite``, a state diverged.
        ParameterError: also a step the closed loop cannot follow: the controller's
            rate (e.g. a tracker's gain K) times ``dt`` beyond the method's bound.
        KeyboardInterrupt: Ctrl-C during a long rollout (2**21 robot-steps or
            more; a shorter one finishes first, within about 0.1 s) or inside the
            controller.

    Exceptions the controller (or a user ``Model``) raises propagate with their
    traceback.

    ``out=`` and ``threads`` as for ``rollout`` (``RAYON_NUM_THREADS`` sizes the
    default pool; ``DIFFDRIVE_SIMD=avx2|portable`` lowers the instruction set, with
    the same bits).
    """

def is_controllable(a: ArrayLike, b: ArrayLike, tolerance: float = 1e-9) -> bool:
    """Whether ``dx/dt = A x + B u`` is controllable: the controllability matrix
    ``[B, AB, ..., A^(n-1) B]`` has full rank n (notes §6: the unicycle's
    linearisation is controllable iff v0 ≠ 0), for any ``a`` (n, n) and ``b``
    (n, m). The rank counts the singular values above
    ``tolerance · max(sigma_max, 1)`` (relative to the largest, floored at an
    absolute ``tolerance`` so that a matrix of tiny entries is not full rank by
    noise; ``1e-9`` suits O(1) physical quantities). ``ValueError`` for shapes
    that do not fit; ``ParameterError`` for NaN or infinity in ``a`` or ``b``.
    """

def energy_of_power_profile(times: ArrayLike, powers: ArrayLike) -> float:
    """Energy (J) of a power signal: the trapezoid rule on ``powers`` (W) sampled at
    ``times`` (s, strictly increasing), equal lengths ≥ 2.
    """

# --- Analysis tools (crates/py/src/analysis.rs): identification, energy, PWM check ---
from collections.abc import Iterator
from typing import ClassVar

__all__ += [
    "Estimate",
    "DeadBand",
    "SpeedSaturation",
    "SpeedCalibration",
    "WheelPower",
    "WheelEnergy",
    "TrajectoryEnergy",
    "BatteryLife",
    "EnergyComparison",
    "PwmComparison",
    "PwmCheck",
    "wheel_power",
    "pwm_wheel_power",
    "wheel_energy",
    "trajectory_energy",
    "battery_life",
    "compare_pwm",
    "check_pwm",
    "largest_switching_period",
    "_restore_result",
]

@final
class Estimate:
    """A fitted parameter: ``value`` and its ``standard_error`` (same units), from
    ``σ² (JᵀJ)⁻¹`` at the least-squares optimum; unpacks as
    ``value, standard_error = estimate``.
    """

    @property
    def value(self) -> float:
        """The least-squares estimate, in the units of the parameter it estimates."""
    @property
    def standard_error(self) -> float:
        """Its standard error, in the same units."""
    def __float__(self) -> float: ...
    def __iter__(self) -> Iterator[float]: ...
    def __len__(self) -> int: ...
    def __getitem__(self, index: int, /) -> float: ...
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class MotorFit:
    """The result of ``identify_motor`` or ``fit_step_response`` (notes §2, eq. (8)):
    the estimates of ``omega' = -k2 omega + k1 e - bias`` with standard errors, the
    residual and the identified ``FirstOrderMotor``.
    """

    @property
    def k1(self) -> Estimate:
        """Voltage gain k1, rad/s² per V."""
    @property
    def k2(self) -> Estimate:
        """Decay rate k2 (including any viscous friction β/J), 1/s."""
    @property
    def initial_speed(self) -> Estimate:
        """Fitted speed at the first sample time, rad/s."""
    @property
    def bias(self) -> Estimate | None:
        """Constant deceleration b, rad/s² (``None`` unless ``fit_bias=True``)."""
    @property
    def time_constant(self) -> Estimate:
        """Time constant 1/k2, s (standard error by the delta method)."""
    @property
    def dc_gain(self) -> Estimate:
        """DC gain k1/k2, rad/s per V (standard error by the delta method)."""
    @property
    def residual_rms(self) -> float:
        """Root-mean-square residual ``sqrt(RSS/n)``, rad/s."""
    @property
    def samples(self) -> int:
        """Number of samples used."""
    @property
    def parameters(self) -> int:
        """Number of fitted parameters p (3, or 4 with the bias)."""
    @property
    def covariance(self) -> _FloatArray:
        """Parameter covariance, shape (p, p), order ``(k1, k2, initial_speed[, bias])``."""
    @property
    def motor(self) -> FirstOrderMotor:
        """The identified model, ready to simulate."""
    def predict(self, times: ArrayLike, voltages: ArrayLike) -> _FloatArray:
        """The fitted model's speed (rad/s) at ``times`` (s, strictly increasing) under
        ``voltages`` (V, one per time, each held to the next), from the fitted initial
        speed and with the bias: the curve to plot against the measurement.
        """
    def friction_rate(self, back_emf_per_speed: float) -> Estimate:
        """The viscous-friction rate ``β/J = k2 - k1 K_s k_g`` (1/s) for a motor of known
        ``back_emf_per_speed`` K_s k_g (V·s/rad, > 0).
        """
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class DeadBand:
    """A dead band found by ``calibrate_speed_map``: the measured duties (percent)
    between which the wheel did not turn.
    """

    @property
    def lower_duty(self) -> float:
        """Lowest duty of the band, percent."""
    @property
    def upper_duty(self) -> float:
        """Highest duty of the band, percent."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class SpeedSaturation:
    """Saturation found by ``calibrate_speed_map``: from ``duty`` (percent) on, towards
    ±100, the speed stays at ``speed`` (rad/s) within the tolerance.
    """

    @property
    def duty(self) -> float:
        """The first duty on the plateau, percent."""
    @property
    def speed(self) -> float:
        """The speed measured there, rad/s."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class SpeedCalibration:
    """The result of ``calibrate_speed_map`` (notes §9 A2): the invertible ``SpeedMap``,
    the averaged samples, and the dead band and saturations found.
    """

    @property
    def speed_map(self) -> SpeedMap:
        """``f(d)`` on its invertible part, for ``UavDrive``."""
    @property
    def duties(self) -> _FloatArray:
        """The distinct measured duties in increasing order, percent."""
    @property
    def speeds(self) -> _FloatArray:
        """The mean measured speed at each duty, rad/s."""
    @property
    def dead_band(self) -> DeadBand | None:
        """The dead band around d = 0, or ``None``."""
    @property
    def positive_saturation(self) -> SpeedSaturation | None:
        """Saturation towards d = +100, or ``None``."""
    @property
    def negative_saturation(self) -> SpeedSaturation | None:
        """Saturation towards d = -100, or ``None``."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class WheelPower:
    """Instantaneous electrical power of one motor (notes §2): fields are floats for
    scalar inputs, arrays of the broadcast shape otherwise.
    """

    @property
    def current(self) -> Any:
        """Armature current i, A (averaged over the period under PWM)."""
    @property
    def electrical(self) -> Any:
        """Electrical power at the terminals e i, W (negative when energy flows back)."""
    @property
    def copper_loss(self) -> Any:
        """Copper loss i² R, W."""
    @property
    def back_emf(self) -> Any:
        """Power converted at the back-EMF K_s k_g omega i, W."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class WheelEnergy:
    """Energies of one motor over a time series, J."""

    @property
    def electrical(self) -> float:
        """Net electrical energy ∫ e i dt, J (energy returned counts negative)."""
    @property
    def drawn(self) -> float:
        """Energy drawn from the supply ∫ max(e i, 0) dt, J."""
    @property
    def copper_loss(self) -> float:
        """Copper loss ∫ i² R dt, J."""
    @property
    def back_emf(self) -> float:
        """Energy converted at the back-EMF, J."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class BatteryLife:
    """Battery life for a repeated mission (notes §4: ``T = V · Ah / P̄``)."""

    @property
    def hours(self) -> float:
        """Hours until the battery is empty."""
    @property
    def missions(self) -> float:
        """How many times the mission can be run (fractional)."""
    @property
    def mean_power(self) -> float:
        """The mission's mean power, W."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class EnergyComparison:
    """Battery life side by side: the notes' ``μ m g v̄`` figure, the rolling-resistance
    work along the path, and the motors' electrical draw.
    """

    @property
    def notes(self) -> BatteryLife:
        """From the notes' ``μ m g v̄`` at the mission's mean speed."""
    @property
    def rolling_resistance(self) -> BatteryLife:
        """From the rolling-resistance work along the path (both wheels)."""
    @property
    def electrical(self) -> BatteryLife:
        """From the electrical energy drawn by both motors (copper losses included)."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class TrajectoryEnergy:
    """Energies of a differential-drive robot over a trajectory (notes §4 against §2),
    from ``trajectory_energy``.
    """

    @property
    def duration(self) -> float:
        """Duration, s."""
    @property
    def distance(self) -> float:
        """Distance rolled by the centre ∫ |v| dt, m."""
    @property
    def right(self) -> WheelEnergy:
        """The right motor's energies."""
    @property
    def left(self) -> WheelEnergy:
        """The left motor's energies."""
    @property
    def rolling_resistance(self) -> float:
        """Work against rolling resistance along the path (half the weight per wheel), J."""
    @property
    def notes_estimate(self) -> float:
        """The notes' estimate ``μ m g v̄ · duration`` for the same mission, J."""
    @property
    def electrical(self) -> float:
        """Net electrical energy of both motors, J."""
    @property
    def drawn(self) -> float:
        """Electrical energy drawn by both motors with nothing recovered, J."""
    @property
    def copper_loss(self) -> float:
        """Copper loss of both motors, J."""
    @property
    def mean_drawn_power(self) -> float:
        """Mean electrical power drawn, W."""
    def compare(self, battery: Battery) -> EnergyComparison:
        """Battery life of ``battery`` with this trajectory as a repeated mission, three
        ways; ``ParameterError`` when an estimate is zero (the robot did not move).
        """
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class PwmComparison:
    """Both PWM responses at every switching instant (from ``compare_pwm``)."""

    @property
    def times(self) -> _FloatArray:
        """Sample times, s."""
    @property
    def switched(self) -> _FloatArray:
        """Output-shaft speed under the switched waveform, rad/s."""
    @property
    def averaged(self) -> _FloatArray:
        """The averaged model's speed at the same times, rad/s."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

@final
class PwmCheck:
    """Summary of a switched-versus-averaged PWM run (from ``check_pwm``)."""

    @property
    def command_period(self) -> float:
        """Command period T_1, s."""
    @property
    def switching_period(self) -> float:
        """Switching period T_2, s."""
    @property
    def max_error(self) -> float:
        """Largest |omega_switched - omega_averaged| over the sampled instants, rad/s."""
    @property
    def max_error_time(self) -> float:
        """When it occurred, s."""
    @property
    def steady_ripple(self) -> float:
        """Peak-to-peak of the error over the last command period, rad/s."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

def identify_motor(times: ArrayLike, voltages: ArrayLike, speeds: ArrayLike, *, fit_bias: bool = False) -> MotorFit:
    """Fit k1, k2 (and a constant ``bias`` when ``fit_bias``) of
    ``omega' = -k2 omega + k1 e - bias`` (notes §2, eq. (8)) to logged ``times`` (s,
    strictly increasing, uneven spacing allowed), ``voltages`` (V, held from each time
    to the next) and measured output-shaft ``speeds`` (rad/s), by output-error least
    squares on the exact zero-order-hold model.
    """
def fit_step_response(times: ArrayLike, speeds: ArrayLike, step_voltage: float) -> MotorFit:
    """Fit a step response: ``speeds`` (rad/s) at ``times`` (s) after ``step_voltage``
    (V, non-zero) was applied from ``times[0]`` on (initial speed fitted). The result's
    ``time_constant`` and ``dc_gain`` are the step response's two figures.
    """
def calibrate_speed_map(duties: ArrayLike, speeds: ArrayLike, *, speed_tolerance: float) -> SpeedCalibration:
    """Build the UAV emulator's speed map ``f(d)`` (notes §9 A2, eq. (15)) from measured
    ``duties`` (percent, within ±100, any order, repeats averaged) and steady wheel
    ``speeds`` (rad/s); ``speed_tolerance`` (rad/s, > 0) is the speed the measurement
    cannot tell from zero or from a plateau. ``ParameterError`` when the averaged
    speeds are not monotone outside the dead band and the plateaus.
    """
def wheel_power(motor: DcMotor, voltage: ArrayLike, speed: ArrayLike) -> WheelPower:
    """Electrical power of ``motor`` (``DcMotor``) at terminal ``voltage`` (V) and
    output-shaft ``speed`` (rad/s): ``i = (e - K_s k_g omega)/R``,
    ``P = e i = i² R + K_s k_g omega i`` (notes §2, eq. (3)–(5)). Broadcasts.
    """
def pwm_wheel_power(drive: PwmMotor, duty: ArrayLike, speed: ArrayLike) -> WheelPower:
    """Battery power of a PWM-driven motor (``PwmMotor``, notes §3) at ``duty``
    (percent) and output-shaft ``speed`` (rad/s), averaged over a switching period:
    pulsed current makes the copper loss ``100/|d|`` times that of the averaged
    voltage. Broadcasts.
    """
def wheel_energy(motor: DcMotor, times: ArrayLike, speeds: ArrayLike, voltages: ArrayLike) -> WheelEnergy:
    """Energy of ``motor`` (``DcMotor``) over a time series: output-shaft ``speeds``
    (rad/s) at ``times`` (s, strictly increasing, n ≥ 2) and terminal ``voltages``
    (V), n - 1 of them, each held over its step (a rollout's shapes). Trapezoid rule on
    each zero-order-hold step.
    """
def trajectory_energy(
    *,
    right_motor: DcMotor,
    left_motor: DcMotor,
    wheel_radius: float,
    loss: RollingResistance,
    times: ArrayLike,
    states: ArrayLike,
    inputs: ArrayLike,
) -> TrajectoryEnergy:
    """Energies of a robot over a trajectory: ``times`` (s, strictly increasing, n ≥ 2),
    ``states`` shape (n, 5) ``(x, y, psi, omega_r, omega_l)`` (the ``CoupledDrive``
    state) and ``inputs`` shape (n - 1, 2) ``(e_r, e_l)`` (V) held over each step;
    ``right_motor``/``left_motor`` (``DcMotor``) give the electrical side,
    ``wheel_radius`` (m, > 0) and ``loss`` (``RollingResistance``) the mechanical one.
    """
def battery_life(battery: Battery, mission_energy: float, mission_duration: float) -> BatteryLife:
    """Battery life when a mission costing ``mission_energy`` (J, > 0) over
    ``mission_duration`` (s, > 0) is repeated until ``battery`` is empty (notes §4).
    """
def compare_pwm(drive: PwmMotor, waveform: SwitchedPwm, initial_speed: float, duties: ArrayLike) -> PwmComparison:
    """Both responses of ``drive`` (``PwmMotor``) to ``duties`` (percent, one per command
    period) from ``initial_speed`` (rad/s), switched by ``waveform`` (``SwitchedPwm``)
    and averaged, sampled at every switching instant.
    """
def check_pwm(drive: PwmMotor, waveform: SwitchedPwm, initial_speed: float, duties: ArrayLike) -> PwmCheck:
    """The largest error and the steady ripple of the switched waveform against the
    averaged model (arguments as ``compare_pwm``).
    """
def largest_switching_period(
    drive: PwmMotor, command_period: float, initial_speed: float, duties: ArrayLike, *, error_bound: float
) -> PwmCheck:
    """The largest switching period ``T_2 = command_period / n`` (whole n ≥ 1) whose
    ``check_pwm`` error stays within ``error_bound`` (rad/s, > 0), with its check.
    """

# Odometry, command limits and wheel calibration (crates/py/src/odometry.rs,
# limits.rs, calibration.rs).
__all__ += [
    "WheelCalibration",
    "WheelKinematics",
    "WheelFit",
    "AxisLimits",
    "calibrate_wheels",
    "_restore_wheel_fit",
    "desaturate",
    "se2_exp",
    "se2_log",
    "odometry_path",
    "_Odometry",
    "_CommandLimiter",
]

@final
class WheelCalibration:
    """Right and left wheel radii and the half track of a differential-drive robot:
    the calibrated form of ``WheelGeometry``, with one radius per wheel.

    Keyword arguments (m, finite, > 0): ``right_radius`` r_r, ``left_radius`` r_l,
    ``half_track`` b (axle midpoint to each wheel). Wheel speeds (rad/s) map to body
    velocity as ``v = (r_r omega_r + r_l omega_l)/2``,
    ``omega = (r_r omega_r - r_l omega_l)/(2b)``; the maps broadcast like ufuncs.
    """

    def __new__(cls, *, right_radius: float, left_radius: float, half_track: float) -> WheelCalibration: ...
    @staticmethod
    def nominal(geometry: WheelGeometry) -> WheelCalibration:
        """The nominal ``geometry`` (``WheelGeometry``): its radius for both wheels."""
    @staticmethod
    def scaled(geometry: WheelGeometry, right_scale: float, left_scale: float, track_scale: float) -> WheelCalibration:
        """The nominal ``geometry`` with the right radius times ``right_scale``, the left
        times ``left_scale`` and the track times ``track_scale`` (dimensionless,
        > 0), e.g. ``right_scale=0.99`` for a right tyre worn by 1 %.
        """
    @property
    def right_radius(self) -> float:
        """Right wheel radius r_r, m."""
    @property
    def left_radius(self) -> float:
        """Left wheel radius r_l, m."""
    @property
    def half_track(self) -> float:
        """Half track b, m."""
    @overload
    def body_velocity(self, right_speed: float, left_speed: float) -> tuple[float, float]: ...
    @overload
    def body_velocity(self, right_speed: ArrayLike, left_speed: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Body velocity ``(v, omega)`` (m/s, rad/s) from the wheel speeds
        ``right_speed``, ``left_speed`` (rad/s).
        """
    @overload
    def body_increment(self, right_angle: float, left_angle: float) -> tuple[float, float]: ...
    @overload
    def body_increment(self, right_angle: ArrayLike, left_angle: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Arc length ``ds`` (m) and turn ``dpsi`` (rad) of the axle midpoint when the
        wheels turn by ``right_angle``, ``left_angle`` (rad).
        """
    @overload
    def wheel_speeds(self, linear_speed: float, angular_speed: float) -> tuple[float, float]: ...
    @overload
    def wheel_speeds(self, linear_speed: ArrayLike, angular_speed: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """Wheel speeds ``(omega_r, omega_l)`` (rad/s) for ``linear_speed`` (m/s) and
        ``angular_speed`` (rad/s): ``((v + b omega)/r_r, (v - b omega)/r_l)``.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class WheelKinematics:
    """The unicycle driven by its wheel speeds through a ``WheelCalibration``.

    State ``(x, y, psi)`` in (m, m, rad), input ``(omega_r, omega_l)`` in rad/s::

        v = (r_r omega_r + r_l omega_l)/2,  omega = (r_r omega_r - r_l omega_l)/(2b)
        dx/dt = v cos(psi),  dy/dt = v sin(psi),  dpsi/dt = omega

    Keyword argument: ``calibration``. ``step`` and ``rollout`` support
    ``method="exact"`` (the arc of constant wheel speeds).
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, calibration: WheelCalibration) -> WheelKinematics: ...
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float, float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    @property
    def calibration(self) -> WheelCalibration:
        """The wheel radii and half track."""
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class WheelFit:
    """The result of ``calibrate_wheels``: the right and left wheel radii and the half
    track with standard errors (m), the same as multiples of the nominal calibration
    (dimensionless), the residuals and the fitted ``WheelCalibration``.
    """

    @property
    def right_radius(self) -> Estimate:
        """Right wheel radius r_r, m."""
    @property
    def left_radius(self) -> Estimate:
        """Left wheel radius r_l, m."""
    @property
    def half_track(self) -> Estimate:
        """Half track b, m."""
    @property
    def right_scale(self) -> Estimate:
        """r_r over the nominal right radius (dimensionless)."""
    @property
    def left_scale(self) -> Estimate:
        """r_l over the nominal left radius (dimensionless)."""
    @property
    def track_scale(self) -> Estimate:
        """b over the nominal half track: the track-width multiplier (dimensionless)."""
    @property
    def position_rms(self) -> float:
        """Root-mean-square end-position residual, m."""
    @property
    def heading_rms(self) -> float:
        """Root-mean-square end-heading residual, rad."""
    @property
    def runs(self) -> int:
        """Number of runs used."""
    @property
    def iterations(self) -> int:
        """Gauss-Newton iterations taken."""
    @property
    def covariance(self) -> _FloatArray:
        """Covariance of ``(right_radius, left_radius, half_track)``, shape (3, 3), m²."""
    @property
    def calibration(self) -> WheelCalibration:
        """The fitted calibration."""
    def __reduce__(self) -> tuple[Any, tuple[tuple[Any, ...]]]:
        """..."""
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]

def _restore_wheel_fit(state: tuple[Any, ...]) -> WheelFit:
    """..."""

def calibrate_wheels(
    runs: Sequence[tuple[ArrayLike, ArrayLike, _Vector, _Vector]],
    nominal: WheelCalibration,
    position_sd: float,
    heading_sd: float,
) -> WheelFit:
    """Fit the wheel radii and half track to logged runs (UMBmark-style: straight runs
    and in-place spins), starting from ``nominal`` (``WheelCalibration``).

    Args:
        runs: a sequence of ``(right_angles, left_angles, start_pose, end_pose)``:
            cumulative wheel angles (rad, 1-D, equal lengths >= 2) logged along the
            run and the measured poses ``(x, y, psi)`` (m, m, rad) at its first and
            last sample. At least two runs, with a straight run and a spin among
            them.
        nominal: the calibration the iterations start from and the scales refer to.
        position_sd: end-position measurement noise, m (> 0).
        heading_sd: end-heading measurement noise, rad (> 0).

    The residuals are the measured end poses minus those odometry predicts from the
    angle logs, weighted by the two noise levels; the fit is Gauss-Newton least
    squares, standard errors from ``sigma² (JᵀJ)⁻¹``. Returns a ``WheelFit``.
    """

@final
class AxisLimits:
    """Velocity, acceleration and jerk limits of one axis of a command (the forward
    speed v: m/s, m/s², m/s³; or the turn rate omega: rad/s, rad/s², rad/s³), with
    the semantics of ROS 2's ``diff_drive_controller`` speed limiter.

    Keyword arguments (``inf`` for no limit, the default): ``min_velocity`` (<= 0),
    ``max_velocity`` (>= 0); ``max_acceleration`` (speeding up while moving forwards
    or from rest) and ``max_deceleration`` (slowing down while moving forwards),
    both > 0 magnitudes; ``max_acceleration_reverse`` and
    ``max_deceleration_reverse`` (the same while moving backwards; default: the
    forward values); ``max_jerk`` (> 0). ROS gives the deceleration and the reverse
    acceleration as negative numbers: here all limits are magnitudes.

    Per step, from the last two limited commands u0 and u1: the jerk limit clamps
    the change of acceleration when the acceleration grows in the direction of the
    change, then the acceleration limits clamp ``u - u0``, then the velocity limits
    clamp ``u``.
    """

    def __new__(
        cls,
        *,
        min_velocity: float = ...,
        max_velocity: float = ...,
        max_acceleration: float = ...,
        max_deceleration: float = ...,
        max_acceleration_reverse: float | None = None,
        max_deceleration_reverse: float | None = None,
        max_jerk: float = ...,
    ) -> AxisLimits: ...
    @property
    def min_velocity(self) -> float:
        """Lowest velocity, units of the axis."""
    @property
    def max_velocity(self) -> float:
        """Highest velocity, units of the axis."""
    @property
    def max_acceleration(self) -> float:
        """Forward acceleration limit, units per second."""
    @property
    def max_deceleration(self) -> float:
        """Forward deceleration limit, units per second."""
    @property
    def max_acceleration_reverse(self) -> float:
        """Reverse acceleration limit, units per second."""
    @property
    def max_deceleration_reverse(self) -> float:
        """Reverse deceleration limit, units per second."""
    @property
    def max_jerk(self) -> float:
        """Jerk limit, units per second squared."""
    @overload
    def limit(self, request: float, previous: float, before: float, dt: float) -> float: ...
    @overload
    def limit(self, request: ArrayLike, previous: ArrayLike, before: ArrayLike, dt: float) -> _FloatArray:
        """The limited command for ``request`` given the last two limited commands
        ``previous`` (u0) and ``before`` (u1), for a step of ``dt`` seconds (> 0);
        units of the axis; broadcasts like a ufunc.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@overload
def desaturate(
    calibration: WheelCalibration, max_wheel_speed: float, linear_speed: float, angular_speed: float
) -> tuple[float, float, float]: ...
@overload
def desaturate(
    calibration: WheelCalibration, max_wheel_speed: float, linear_speed: ArrayLike, angular_speed: ArrayLike
) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
    """The command ``(linear_speed, angular_speed)`` (m/s, rad/s) scaled by one factor
    ``s <= 1`` so that no wheel of ``calibration`` turns faster than
    ``max_wheel_speed`` (rad/s, > 0): the curvature ``omega/v`` is kept. Returns
    ``(v, omega, s)``; broadcasts like a ufunc.
    """

def se2_exp(pose: ArrayLike, twist: ArrayLike, dt: float) -> _FloatArray:
    """The SE(2) exponential: the poses reached from ``pose`` (``(x, y, psi)``, m, m,
    rad; shape (3,) or (n, 3)) by holding the body twist ``twist``
    (``(v, v_lateral, omega)``: forward and leftward speed m/s, turn rate rad/s;
    shape (3,) or (n, 3)) for ``dt`` seconds (> 0). The displacement is
    ``dt sinc(omega dt/2) R(psi + omega dt/2) (v, v_lateral)``; with
    ``v_lateral = 0`` this is ``Unicycle``'s exact step. Rows broadcast (one row
    against many); returns shape (3,) or (n, 3).
    """
def se2_log(start: ArrayLike, end: ArrayLike, dt: float) -> _FloatArray:
    """The SE(2) logarithm: the constant body twist ``(v, v_lateral, omega)`` (m/s,
    m/s, rad/s) that takes ``start`` to ``end`` (poses ``(x, y, psi)``, shape (3,)
    or (n, 3)) in ``dt`` seconds (> 0), the inverse of ``se2_exp``. The turn
    ``omega dt`` is the heading change reduced into [-pi, pi]; ``v_lateral`` is 0 (to
    rounding) for poses joined by a unicycle arc. Returns shape (3,) or (n, 3).
    """
def odometry_path(
    calibration: WheelCalibration,
    initial_pose: _Vector,
    right_angles: ArrayLike,
    left_angles: ArrayLike,
    gyro_headings: ArrayLike | None = None,
) -> _FloatArray:
    """The poses ``(x, y, psi)`` (m, m, rad) of one robot along a log of cumulative
    wheel angles ``right_angles``, ``left_angles`` (rad, 1-D, equal lengths >= 1),
    from ``initial_pose`` at the first sample, by the exact arc between samples
    (accurate to rounding for every turn, however small). With ``gyro_headings``
    (rad, same length), each interval's heading change is the gyro's. Returns shape
    (n, 3).
    """

@final
class _Odometry:
    """Wheel odometry of N robots, updated sample by sample (a stateful object).

    Args:
        calibration: a ``WheelCalibration`` shared by every robot, or a sequence of
            N of them.
        initial_poses: ``(x, y, psi)`` (m, m, rad) of each robot, shape (N, 3).

    ``update(times, right_angles, left_angles, gyro_headings=None)`` takes one sample
    per robot (arrays of shape (N,)): times (s, increasing per robot; they may differ
    between robots and be irregular), cumulative wheel angles (rad) and optionally a
    gyro heading (rad) that replaces the encoders' heading change. A robot's first
    sample is its reference. ``update_increments(dts, right_increments,
    left_increments, gyro_increments=None)`` takes the increments since the last call
    instead. ``poses`` (N, 3) and ``velocities`` (N, 2: v in m/s, omega in rad/s, the
    mean over the last interval) are copies of the state. Rejected arguments raise
    and change nothing.
    """

    def __new__(cls, calibration: WheelCalibration | Sequence[WheelCalibration], initial_poses: ArrayLike) -> _Odometry: ...
    @property
    def robots(self) -> int:
        """Number of robots N."""
    @property
    def poses(self) -> _FloatArray:
        """Each robot's pose ``(x, y, psi)`` (m, m, rad), shape (N, 3), a copy."""
    @property
    def velocities(self) -> _FloatArray:
        """Each robot's body velocity ``(v, omega)`` (m/s, rad/s) over its last
        interval, shape (N, 2), a copy.
        """
    def update(
        self, times: ArrayLike, right_angles: ArrayLike, left_angles: ArrayLike, gyro_headings: ArrayLike | None = None
    ) -> None:
        """One sample per robot (see the class docstring); arrays of shape (N,)."""
    def update_increments(
        self,
        dts: ArrayLike,
        right_increments: ArrayLike,
        left_increments: ArrayLike,
        gyro_increments: ArrayLike | None = None,
    ) -> None:
        """One interval per robot: durations ``dts`` (s, > 0), wheel angle increments
        (rad) and optionally the gyro's heading change (rad); arrays of shape (N,).
        """
    def reset(self, poses: ArrayLike) -> None:
        """Put every robot at ``poses`` (N, 3) with zero velocity and no reference
        sample.
        """

@final
class _CommandLimiter:
    """Limits on the commands ``(v, omega)`` of N robots, each with its own history of
    the last two limited commands (a stateful object).

    Args:
        linear: ``AxisLimits`` on v (m/s, m/s², m/s³).
        angular: ``AxisLimits`` on omega (rad/s, rad/s², rad/s³).
        robots: N (>= 1); every robot starts at rest.
        calibration, max_wheel_speed: optionally, a ``WheelCalibration`` and a wheel
            speed limit (rad/s, > 0) enforced last by ``desaturate`` (keeping the
            curvature; the wheel limit wins over the deceleration limit).

    ``limit(commands, dt)`` takes the requested commands, shape (N, 2), and returns
    the limited ones (remembered as the new history). Between a controller and a
    model, call it once per step and hold its result over the step.
    """

    def __new__(
        cls,
        linear: AxisLimits,
        angular: AxisLimits,
        robots: int = 1,
        calibration: WheelCalibration | None = None,
        max_wheel_speed: float | None = None,
    ) -> _CommandLimiter: ...
    @property
    def robots(self) -> int:
        """Number of robots N."""
    @property
    def linear(self) -> AxisLimits:
        """The limits on v."""
    @property
    def angular(self) -> AxisLimits:
        """The limits on omega."""
    @property
    def previous(self) -> _FloatArray:
        """Each robot's last limited command ``(v, omega)``, shape (N, 2), a copy."""
    def limit(self, commands: ArrayLike, dt: float) -> _FloatArray:
        """Limit the requested ``commands`` ``(v, omega)`` (m/s, rad/s; shape (N, 2))
        for a step of ``dt`` seconds (> 0); returns the limited commands, shape
        (N, 2). Rejected arguments raise and change nothing.
        """
    def reset(self, commands: ArrayLike) -> None:
        """Set every robot's history as if ``commands`` (shape (N, 2)) had been sent for
        the last two steps (zero: at rest).
        """

# The inductive motor and the battery under load (crates/py/src/power.rs).
__all__ += [
    "InductiveMotor",
    "PwmRipple",
    "OcvCurve",
    "LoadedBattery",
    "Supply",
    "BatteryDrain",
    "LifeComparison",
    "BatteryPwmDrive",
    "_restore_power_result",
]

@final
class InductiveMotor:
    """A DC motor with gear head and armature inductance L: the second-order model the
    notes drop in §2. State ``(i, omega)``: the armature current (A) and the
    output-shaft speed (rad/s); input e, the terminal voltage (V)::

        L di/dt = e - R i - K_e omega,   J domega/dt = K_t i - β omega

    with K_e = K_s k_g (V·s/rad) and K_t = k_g K_i (N·m/A) at the output shaft and
    J, β of ``motor``. Keyword arguments: ``motor`` (``DcMotor``: R, K_i, K_s, k_g,
    inertias, friction) and ``inductance`` L (H, > 0; L = 0 is ``motor`` itself).
    The electrical pole makes it stiff: RK4 needs dt below about 2.785 L/R.
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(cls, *, motor: DcMotor, inductance: float) -> InductiveMotor: ...
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(self, state: _Vector, input: _Vector, dt: float, method: _Method = "rk4") -> tuple[float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    def first_order(self) -> DcMotor:
        """The first-order motor (L = 0, notes eq. (8)) with the same constants."""
    @property
    def inductance(self) -> float:
        """Armature inductance L, H."""
    @property
    def electrical_time_constant(self) -> float:
        """Electrical time constant tau_e = L/R, s."""
    @property
    def mechanical_time_constant(self) -> float:
        """Mechanical time constant tau_m = 1/(k2 + β/J), s (the first-order model's)."""
    @property
    def time_constant_ratio(self) -> float:
        """tau_e / tau_m (dimensionless): the first-order model's step response is off by
        about this fraction of the final speed; the poles are real below 1/4 (no
        friction).
        """
    @property
    def poles(self) -> tuple[complex, complex]:
        """The two poles (1/s) as complex numbers, fastest first."""
    @property
    def has_real_poles(self) -> bool:
        """Whether the poles are real (no overshoot from rest)."""
    @property
    def stiffness_ratio(self) -> float:
        """|fast pole| / |slow pole| (dimensionless): about 1/time_constant_ratio."""
    @property
    def rk4_stability_limit(self) -> float:
        """The largest stable RK4 step, s (set by the electrical pole)."""
    def check_rk4_step(self, dt: float) -> float:
        """``dt`` (s) if RK4 is stable at that step, else ``ParameterError``."""
    def steady_state(self, voltage: float) -> tuple[float, float]:
        """Steady ``(i, omega)`` (A, rad/s) at a constant terminal ``voltage`` (V)."""
    def step_response(
        self, *, voltage: float, time: float, initial_state: _Vector | None = None
    ) -> tuple[float, float]:
        """``(i, omega)`` (A, rad/s) at ``time`` (s, ≥ 0) after a step to ``voltage`` (V)
        from ``initial_state`` ``(i0, omega0)`` (A, rad/s; ``None``, the default: at
        rest): the closed form (2×2 matrix exponential). Keywords only.
        """
    def zoh_matrices(self, dt: float) -> tuple[_FloatArray, _FloatArray]:
        """The exact zero-order-hold step ``x[k+1] = Phi x[k] + Gamma e[k]`` at ``dt`` (s):
        ``(Phi, Gamma)`` as a 2×2 and a length-2 float64 array.
        """
    def pwm_ripple(self, *, supply_voltage: float, duty: float, speed: float, switching_period: float) -> PwmRipple:
        """The armature current of switched PWM in its periodic steady state (the off
        part shorts the winding; the back-EMF is frozen at ``speed``): supply
        ``supply_voltage`` (V, > 0), ``duty`` (percent, in [-100, 100]), output-shaft
        ``speed`` (rad/s) and ``switching_period`` T2 (s, > 0). Keywords only.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class PwmRipple:
    """The armature current of switched PWM in its periodic steady state (from
    ``InductiveMotor.pwm_ripple``), A.
    """

    @property
    def end_of_on(self) -> float:
        """The current at the end of the on part of each period, A."""
    @property
    def end_of_off(self) -> float:
        """The current at the end of the off part, A."""
    @property
    def peak_to_peak(self) -> float:
        """Largest minus smallest current over a period, A."""
    @property
    def mean(self) -> float:
        """The current averaged over a period, (d V_s/100 - K_e omega)/R, A."""
    @property
    def small_period_estimate(self) -> float:
        """The small-period approximation V_s D (1 - D) T2 / L of the peak-to-peak, A."""
    def __eq__(self, value: object, /) -> bool: ...

@final
class OcvCurve:
    """Open-circuit voltage against state of charge: piecewise linear through points
    ``soc`` (strictly increasing from exactly 0, empty, to exactly 1, full) and
    ``voltage`` (V, > 0, non-decreasing: the voltage falls as the battery drains).
    ``OcvCurve.lithium_ion_cell()`` is the published fit of Chen and Rincón-Mora
    (IEEE Trans. Energy Conversion 21(2), 2006) for one lithium-ion cell.
    """

    def __new__(cls, *, soc: ArrayLike, voltage: ArrayLike) -> OcvCurve: ...
    @staticmethod
    def flat(voltage: float) -> OcvCurve:
        """A flat curve at ``voltage`` (V, > 0): the notes' constant-voltage battery."""
    @staticmethod
    def lithium_ion_cell() -> OcvCurve:
        """One lithium-ion cell (Chen and Rincón-Mora, 2006), sampled at 41 points within
        5 mV of the published fit: 2.654 V empty, 4.103 V full.
        """
    def in_series(self, cells: float) -> OcvCurve:
        """The curve of ``cells`` (> 0) identical cells in series."""
    @property
    def soc(self) -> tuple[float, ...]:
        """The points' states of charge (dimensionless), a tuple."""
    @property
    def voltages(self) -> tuple[float, ...]:
        """The points' open-circuit voltages (V), a tuple."""
    @overload
    def voltage(self, soc: float) -> float: ...
    @overload
    def voltage(self, soc: ArrayLike) -> float | _FloatArray:
        """V_oc at state of charge ``soc`` (clamped to [0, 1]), V; element-wise."""
    @property
    def mean_voltage(self) -> float:
        """The mean open-circuit voltage over a full discharge, V (times 3600 Q: the
        stored energy in J).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class LoadedBattery:
    """A battery with internal resistance R_b and an open-circuit voltage V_oc(s) that
    falls with the state of charge s (0 empty, 1 full)::

        V_t = V_oc(s) - R_b I,   ds/dt = -I / (3600 Q)

    Keyword arguments: ``ocv`` (``OcvCurve``), ``capacity_amp_hours`` Q (A·h, > 0),
    ``internal_resistance`` R_b (Ω, ≥ 0; default 0).
    """

    def __new__(cls, *, ocv: OcvCurve, capacity_amp_hours: float, internal_resistance: float = 0.0) -> LoadedBattery: ...
    @staticmethod
    def flat(*, voltage: float, capacity_amp_hours: float, internal_resistance: float = 0.0) -> LoadedBattery:
        """The notes' battery of rated ``voltage`` (V, > 0) and ``capacity_amp_hours``
        (A·h, > 0), flat, with ``internal_resistance`` (Ω, ≥ 0).
        """
    @staticmethod
    def illustrative_two_cell() -> LoadedBattery:
        """Two lithium-ion cells in series (5.3–8.2 V), 1.5 A·h, R_b = 0.15 Ω.
        **Illustrative**: a pack of its kind, not a datasheet.
        """
    @property
    def ocv(self) -> OcvCurve:
        """The open-circuit curve."""
    @property
    def capacity_amp_hours(self) -> float:
        """Capacity Q, A·h."""
    @property
    def internal_resistance(self) -> float:
        """Internal resistance R_b, Ω."""
    @overload
    def open_circuit_voltage(self, soc: float) -> float: ...
    @overload
    def open_circuit_voltage(self, soc: ArrayLike) -> float | _FloatArray:
        """V_oc at state of charge ``soc`` (clamped to [0, 1]), V; element-wise."""
    @overload
    def terminal_voltage(self, soc: float, current: float) -> float: ...
    @overload
    def terminal_voltage(self, soc: ArrayLike, current: ArrayLike) -> float | _FloatArray:
        """Terminal voltage V_oc(soc) - R_b current (V) at state of charge ``soc`` while
        drawing ``current`` (A); element-wise.
        """
    def pwm_supply(self, soc: float, loads: Sequence[tuple[DcMotor, float, float]]) -> Supply:
        """The supply V_s the PWM drivers see and the battery current at state of charge
        ``soc`` (in [0, 1]) with ``loads``, a sequence of ``(motor, duty, speed)``
        (``DcMotor``, percent, rad/s)::

            V_s = (V_oc + R_b Σ d_k e_k / R_k) / (1 + R_b Σ |d_k| / R_k)

        with d_k = duty/100 and e_k = K_s k_g omega_k.
        """
    def current_for_power(self, soc: float, power_watts: float) -> float:
        """The current (A) that delivers ``power_watts`` (W, ≥ 0) at the terminals at
        state of charge ``soc``: the smaller root of R_b I² - V_oc I + P = 0.
        """
    def life_hours_at_power(self, power_watts: float, cutoff_voltage: float = 0.0) -> float:
        """Life (hours) from full charge at a constant terminal power ``power_watts``
        (W, > 0) until the terminal voltage falls below ``cutoff_voltage`` (V, ≥ 0;
        default 0) or the power can no longer be delivered. Flat and without
        resistance: the notes' V · Ah / P.
        """
    def drain(
        self,
        right_motor: DcMotor,
        left_motor: DcMotor,
        times: ArrayLike,
        speeds: ArrayLike,
        duties: ArrayLike,
        initial_soc: float = 1.0,
        brown_out_voltage: float = 0.0,
    ) -> BatteryDrain:
        """The battery along a trajectory of a PWM-driven robot: ``times`` (s, strictly
        increasing, n ≥ 2), output-shaft ``speeds`` (n, 2) ``(omega_r, omega_l)``
        (rad/s), ``duties`` (n - 1, 2) (percent, held over each step), the motors
        ``right_motor`` and ``left_motor``, ``initial_soc`` (in [0, 1]; default 1) and
        ``brown_out_voltage`` (V, ≥ 0; default 0): the supply along the way, the charge
        used and the first sample below the brown-out voltage.
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class Supply:
    """The supply of the PWM drivers at one instant (from ``LoadedBattery.pwm_supply``
    and ``BatteryPwmDrive.supply``).
    """

    @property
    def open_circuit_voltage(self) -> float:
        """Open-circuit voltage V_oc(s), V."""
    @property
    def supply_voltage(self) -> float:
        """The terminal voltage the drivers switch, V_s, V."""
    @property
    def current(self) -> float:
        """Battery current, A (negative when the wheels return energy)."""
    @property
    def sag(self) -> float:
        """The sag V_oc - V_s = R_b I, V."""
    @property
    def power(self) -> float:
        """Power at the terminals V_s I, W."""
    def __eq__(self, value: object, /) -> bool: ...

@final
class BatteryDrain:
    """A battery's state along a trajectory (from ``LoadedBattery.drain``): arrays over
    the n samples (``soc``) or the n - 1 steps (``supply_start``, ``supply_end``,
    ``current_start``, ``current_end``, each with that step's duties held).
    """

    @property
    def times(self) -> _FloatArray:
        """Sample times, s (n)."""
    @property
    def soc(self) -> _FloatArray:
        """State of charge at each sample (n)."""
    @property
    def supply_start(self) -> _FloatArray:
        """Supply voltage V_s at the start of each step, V (n - 1)."""
    @property
    def supply_end(self) -> _FloatArray:
        """Supply voltage V_s at the end of each step, V (n - 1)."""
    @property
    def current_start(self) -> _FloatArray:
        """Battery current at the start of each step, A (n - 1)."""
    @property
    def current_end(self) -> _FloatArray:
        """Battery current at the end of each step, A (n - 1)."""
    @property
    def charge_amp_hours(self) -> float:
        """Charge drawn, A·h."""
    @property
    def energy(self) -> float:
        """Energy delivered at the terminals, J."""
    @property
    def stiff_supply_energy(self) -> float:
        """Energy the same duties would draw from a stiff supply at the starting V_oc, J."""
    @property
    def min_supply_voltage(self) -> float:
        """Lowest supply voltage along the trajectory, V."""
    @property
    def mean_current(self) -> float:
        """Mean battery current, A."""
    @property
    def brown_out_index(self) -> int | None:
        """Index of the first sample whose supply fell below the brown-out voltage, or
        ``None``.
        """
    @property
    def brown_out_time(self) -> float | None:
        """Time of that sample, s, or ``None``."""
    def life(self, rated: Battery) -> LifeComparison:
        """Battery life (hours) of the mission repeated, three ways: the notes'
        V · Ah / P̄ with ``rated`` (``Battery``), the stiff-supply figure, and the
        charge with the supply sagging.
        """
    def __eq__(self, value: object, /) -> bool: ...

@final
class LifeComparison:
    """Battery life of a repeated mission, hours, three ways (from
    ``BatteryDrain.life``).
    """

    @property
    def constant_power(self) -> float:
        """The notes' V · Ah / P̄ with the mission's mean terminal power, h."""
    @property
    def stiff_supply(self) -> float:
        """The same with the power the duties draw from a stiff supply (no sag), h."""
    @property
    def charge(self) -> float:
        """From the charge, with the supply sagging, h."""
    def __eq__(self, value: object, /) -> bool: ...

@final
class BatteryPwmDrive:
    """The coupled PWM drive (as ``PwmCoupledDrive``) fed by a ``LoadedBattery``: state
    ``(x, y, psi, omega_r, omega_l, soc)`` (m, m, rad, rad/s, rad/s, state of charge),
    input the duty cycles ``(d_r, d_l)`` (percent, in [-100, 100]). The drivers
    switch the sagging supply V_s of ``LoadedBattery.pwm_supply`` and
    dsoc/dt = -I / (3600 Q). Keyword arguments: ``chassis``, ``right_motor``,
    ``left_motor`` (default ``right_motor``), ``hub_and_wheel_inertia`` (kg·m², ≥ 0)
    and ``battery``.
    """

    STATE_SIZE: Final[int]
    """Number of states nx: the length of ``state``."""
    INPUT_SIZE: Final[int]
    """Number of inputs nu: the length of ``input``."""
    def __new__(
        cls,
        *,
        chassis: Chassis,
        right_motor: DcMotor,
        left_motor: DcMotor | None = None,
        hub_and_wheel_inertia: float,
        battery: LoadedBattery,
    ) -> BatteryPwmDrive: ...
    def derivative(self, state: _Vector, input: _Vector) -> tuple[float, float, float, float, float, float]:
        """Time derivative ``f(state, input)`` of the state: ``state`` and ``input``
        are sequences of ``STATE_SIZE`` and ``INPUT_SIZE`` reals in the units
        the class docstring gives; returns a tuple of ``STATE_SIZE`` floats,
        state units per second.
        """
    def step(
        self, state: _Vector, input: _Vector, dt: float, method: Literal["rk4", "euler"] = "rk4"
    ) -> tuple[float, float, float, float, float, float]:
        """The state after ``dt`` seconds (> 0) with ``input`` held constant
        (zero-order hold), as a tuple of ``STATE_SIZE`` floats, by ``method``:
        ``"rk4"`` (default), ``"euler"``, or ``"exact"`` (the closed form, where
        the model has one). ``ParameterError`` for a bad ``dt``; ``ValueError``
        for a wrong length or an unknown or unavailable ``method``.
        """
    def linearize(self, state: ArrayLike, input: ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The Jacobians ``(A, B) = (df/dx, df/du)`` at ``state`` and ``input``, exact
        (forward-mode dual numbers through the same definition the rollouts
        integrate; central differences only where the model reads a measured
        table): float64 arrays (nx, nx) and (nx, nu), or (N, nx, nx) and
        (N, nx, nu) for states (N, nx) (the input (nu,) shared or (N, nu)).
        ``to_statespace(A, B)`` makes a ``control.StateSpace`` of them.
        """
    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the state components, in order (e.g. ``("x", "y", "psi")``)."""
    @property
    def state_units(self) -> tuple[str, ...]:
        """SI units of the state components, in order (e.g. ``("m", "m", "rad")``)."""
    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the input components, in order (e.g. ``("v", "omega")``)."""
    @property
    def input_units(self) -> tuple[str, ...]:
        """SI units of the input components, in order (``"%"`` for a duty cycle)."""
    @property
    def drive(self) -> CoupledDrive:
        """The voltage-driven model underneath."""
    @property
    def battery(self) -> LoadedBattery:
        """The battery."""
    @property
    def chassis(self) -> Chassis:
        """The chassis."""
    @property
    def right_motor(self) -> DcMotor:
        """The right wheel's motor."""
    @property
    def left_motor(self) -> DcMotor:
        """The left wheel's motor."""
    @property
    def hub_and_wheel_inertia(self) -> float:
        """Each wheel's own inertia J_hub + J_wheel, kg·m²."""
    def supply(self, state: _Vector, input: _Vector) -> Supply:
        """The supply at ``state`` (6 values; the charge clamped to [0, 1]) for duties
        ``input`` (percent, clamped to ±100).
        """
    def __eq__(self, value: object, /) -> bool: ...
    def __hash__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

def _restore_power_result(name: str, state: tuple[Any, ...]) -> Any:
    """Rebuild a result object of the inductive-motor and battery classes from
    `__reduce__`'s `(class, state)`: what `pickle`, `copy.copy` and `copy.deepcopy`
    call. Not meant to be called directly.
    """
