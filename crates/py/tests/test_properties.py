"""Property tests (hypothesis) over every public name of the ``diffdrive`` package.

The contract under test (issue 6, item 2): whatever the arguments — NaN, ±inf,
subnormals, huge values, -0.0, wrong shapes (zero-size, 0-d, 3-d), any dtype, any
memory order — a call either returns a result or raises a documented exception
(``ParameterError``/``ValueError``/``TypeError``, plus the few a function states, e.g.
``NonFiniteStateError`` under ``check_finite``) whose message names the offending
argument. It never raises pyo3's ``PanicException`` (a ``BaseException``), never
crashes the interpreter and never hangs. With every argument valid the call succeeds,
and with physically moderate arguments every number it returns is finite.

Element-wise methods are also checked against their own scalar calls element by
element, with NumPy's broadcasting (``np.broadcast``) as the reference for shapes.

Profiles: ``HYPOTHESIS_PROFILE=ci`` (the default, sized for ``make test``) or
``dev`` (more examples).
"""

from __future__ import annotations

import copy
import faulthandler
import inspect
import math
import os
import pickle
import re
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import diffdrive

# CI is reproducible (derandomize) and has no per-example deadline on a shared
# machine (the faulthandler watchdog below still catches hangs); `dev` explores.
settings.register_profile(
    "ci",
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    print_blob=True,
)
settings.register_profile(
    "dev",
    max_examples=400,
    deadline=2000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# A call that does not return within this many seconds is a hang: the watchdog dumps
# every thread's stack and ends the process, which pytest reports as a crash (a hang
# that holds the GIL could not be reported any other way).
HANG_SECONDS = 60.0

# --------------------------------------------------------------------------------
# Values
# --------------------------------------------------------------------------------

SPECIAL_FLOATS = [
    math.nan,
    math.inf,
    -math.inf,
    -0.0,
    0.0,
    5e-324,  # smallest subnormal
    2.2250738585072014e-308,  # smallest normal
    1.7976931348623157e308,  # largest finite
    -1.7976931348623157e308,
    1e154,  # squares to ~1e308
    -1e-300,
]
any_float = st.floats() | st.sampled_from(SPECIAL_FLOATS)
# Python ints beyond int64 and beyond float range.
any_int = st.integers() | st.sampled_from([2**63, 2**64, -(2**63) - 1, 10**400, -(10**400)])

REAL_DTYPES = [
    np.dtype(t)
    for t in (
        "int8",
        "int16",
        "int32",
        "int64",
        "uint8",
        "uint16",
        "uint32",
        "uint64",
        "float16",
        "float32",
        "float64",
        ">f8",  # byte-swapped: must be converted, never read as native
        ">i4",
        "bool",
    )
]
OTHER_DTYPES = [np.dtype(t) for t in ("complex64", "complex128", "U3", "S3", "M8[s]", "m8[s]")]
LAYOUTS = ["c", "fortran", "reversed", "strided", "unaligned", "readonly"]


def with_layout(array: np.ndarray, layout: str) -> np.ndarray:
    """The same values in another memory layout."""
    if layout == "fortran":
        return np.asfortranarray(array)
    if layout == "reversed" and array.ndim > 0:
        # Negative strides on every axis, same values.
        return np.flip(np.flip(array).copy())
    if layout == "strided" and array.ndim > 0:
        wide = np.zeros(array.shape[:-1] + (2 * array.shape[-1],), dtype=array.dtype)
        wide[..., ::2] = array
        return wide[..., ::2]
    if layout == "unaligned" and array.dtype.itemsize > 1 and array.dtype.kind in "biuf":
        raw = np.zeros(array.nbytes + 1, dtype=np.uint8)[1:]
        moved = raw.view(array.dtype).reshape(array.shape)
        moved[...] = array
        return moved
    if layout == "readonly":
        frozen = array.copy()
        frozen.flags.writeable = False
        return frozen
    return array


small_shapes = hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)


@st.composite
def real_arrays(
    draw: st.DrawFn,
    shape: Any = small_shapes,
    elements: st.SearchStrategy[float] | None = None,
    dtypes: list[np.dtype] = REAL_DTYPES,
) -> np.ndarray:
    """A real array of any real dtype and layout; `elements` are float64 values, cast."""
    dtype = draw(st.sampled_from(dtypes))
    shape = draw(shape) if isinstance(shape, st.SearchStrategy) else shape
    if elements is None:
        array = draw(hnp.arrays(dtype, shape))
    else:
        values = draw(hnp.arrays(np.float64, shape, elements=elements))
        with np.errstate(all="ignore"):
            array = values.astype(dtype)
    return with_layout(array, draw(st.sampled_from(LAYOUTS)))


object_arrays = hnp.arrays(
    np.dtype(object),
    small_shapes,
    elements=st.one_of(st.floats(), st.none(), st.text(max_size=2), st.integers()),
)
other_arrays = st.sampled_from(OTHER_DTYPES).flatmap(lambda d: hnp.arrays(d, small_shapes))
numpy_scalars = st.sampled_from(REAL_DTYPES + OTHER_DTYPES[:2]).flatmap(
    lambda d: hnp.from_dtype(d).map(lambda v: np.asarray(v, dtype=d)[()])
)
oddities = st.sampled_from(
    [
        None,
        "1.0",
        "",
        b"1",
        1 + 2j,
        True,
        False,
        object(),
        {},
        [],
        (),
        [[1.0], [2.0, 3.0]],  # ragged
        [1.0, "x"],
        range(3),
        slice(None),
        Ellipsis,
        diffdrive.Unicycle(),
    ]
)
anything: st.SearchStrategy[Any] = st.one_of(
    any_float,
    any_int,
    numpy_scalars,
    real_arrays(),
    object_arrays,
    other_arrays,
    oddities,
    st.lists(any_float, max_size=6),
    st.lists(any_float, max_size=6).map(tuple),
)


def moderate(low: float = 1e-3, high: float = 1e3) -> st.SearchStrategy[float]:
    """Physically plausible positive magnitudes."""
    return st.floats(low, high)


positive = st.floats(min_value=0.0, exclude_min=True, allow_infinity=False)
non_negative = st.floats(min_value=0.0, allow_infinity=False)
finite = st.floats(allow_nan=False, allow_infinity=False)
# Lengths and rates a constructor accepts (issue 11, item 5): within 2^-100 .. 2^100 in
# magnitude their squares, reciprocals and products stay finite; beyond, a constructor
# may refuse them (naming the parameter), so they are not "valid" here.
bounded = st.floats(2.0**-100, 2.0**100)
bounded_signed = bounded | bounded.map(lambda v: -v)
moderate_signed = st.floats(-1e3, 1e3)


def vectors(n: int, elements: st.SearchStrategy[float]) -> st.SearchStrategy[Any]:
    """An n-vector as a tuple, a list, or a 1-D array of any real dtype and layout."""
    as_float64 = hnp.arrays(np.float64, (n,), elements=elements).flatmap(
        lambda a: st.sampled_from(LAYOUTS).map(lambda lay: with_layout(a, lay))
    )
    return st.one_of(
        st.tuples(*[elements] * n),
        st.lists(elements, min_size=n, max_size=n),
        as_float64,
        # Integer arrays are converted; small positive integers survive every integer
        # dtype and every rule (e.g. a gain > 0).
        hnp.arrays(
            st.sampled_from([np.dtype("int16"), np.dtype("uint8"), np.dtype(">i4")]),
            (n,),
            elements=st.integers(1, 100),
        ),
    )


# --------------------------------------------------------------------------------
# Outcomes
# --------------------------------------------------------------------------------



@dataclass
class Call:
    """One drawn call and what its arguments were drawn from."""

    function: Callable[..., Any]
    args: tuple[Any, ...] = ()
    kwargs: dict[str, Any] = field(default_factory=dict)
    # Names of arguments drawn from `anything` (possibly invalid).
    wild: set[str] = field(default_factory=set)
    # Every argument physically moderate: results must be finite.
    moderate: bool = True
    # Exceptions this call may raise besides ValueError and TypeError.
    extra: tuple[type[BaseException], ...] = ()


def message_of(error: BaseException) -> str:
    """The message a user sees: text plus pyo3's `while processing 'name'` notes."""
    return " ".join([str(error), *getattr(error, "__notes__", [])])


def run(call: Call) -> tuple[bool, Any]:
    """(True, result) or (False, documented exception); fails on anything else."""
    faulthandler.dump_traceback_later(HANG_SECONDS, exit=True)
    try:
        return True, call.function(*call.args, **call.kwargs)
    except BaseException as error:  # noqa: BLE001 - the point is to catch everything
        if type(error).__name__ == "PanicException":
            pytest.fail(f"PanicException from {describe(call)}: {error}")
        documented = (ValueError, TypeError, *call.extra)
        text = message_of(error)
        if not isinstance(error, documented):
            pytest.fail(f"undocumented {type(error).__name__} from {describe(call)}: {text}")
        return False, error
    finally:
        faulthandler.cancel_dump_traceback_later()


def describe(call: Call) -> str:
    name = getattr(call.function, "__qualname__", repr(call.function))
    return f"{name}(*{call.args!r}, **{call.kwargs!r})"


def names_an_argument(error: BaseException, names: set[str]) -> bool:
    text = message_of(error)
    return any(re.search(rf"\b{re.escape(n)}\b", text) for n in names)


def all_finite(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, int):
        return True
    if isinstance(value, np.ndarray):
        return bool(np.all(np.isfinite(value)))
    if isinstance(value, tuple):
        return all(all_finite(v) for v in value)
    if is_result(value):
        # A result object's every field (nested results, arrays) must be finite too.
        return all(all_finite(v) for v in result_fields(value).values())
    return True  # a model object: checked by `check_model`


def is_result(value: Any) -> bool:
    """An instance of a public class without a constructor (MotorFit, WheelEnergy...)."""
    cls = type(value)
    return getattr(cls, "__module__", "") == "diffdrive" and not constructible(cls)


def result_fields(value: Any) -> dict[str, Any]:
    """The values of a result object's read-only properties (None where optional)."""
    cls = type(value)
    return {
        name: getattr(value, name)
        for name in public_attributes(cls)
        if inspect.isdatadescriptor(getattr(cls, name))
        and getattr(value, name) is not None
    }


def check_model(model: Any) -> None:
    """A constructed model round-trips through pickle and repr and hashes stably."""
    if type(model).__name__ not in diffdrive.__all__:
        return  # not importable from `diffdrive`: test_every_extension_name_is_exported
    if not constructible(type(model)):
        return  # a result object (e.g. MotorFit): no constructor to round-trip through
    assert pickle.loads(pickle.dumps(model)) == model
    namespace = {name: getattr(diffdrive, name) for name in diffdrive.__all__}
    namespace.update(nan=math.nan, inf=math.inf)
    assert eval(repr(model), namespace) == model, repr(model)
    assert hash(model) == hash(pickle.loads(pickle.dumps(model)))


def check_outcome(call: Call) -> None:
    ok, value = run(call)
    if not ok:
        assert call.wild or isinstance(value, call.extra), (
            f"valid arguments refused: {describe(call)}: {type(value).__name__}: "
            f"{message_of(value)}"
        )
        assert names_an_argument(value, call.wild | extra_names(value, call)), (
            f"{type(value).__name__} does not name any of {sorted(call.wild)}: "
            f"{message_of(value)!r} from {describe(call)}"
        )
        return
    if call.moderate and not call.wild:
        assert all_finite(value), f"non-finite result {value!r} from {describe(call)}"
    if isinstance(value, tuple(CLASSES.values())):
        check_model(value)


def extra_names(error: BaseException, call: Call) -> set[str]:
    """Exceptions raised for a reason other than one argument, e.g. the state of a
    whole simulation, may name that instead."""
    if isinstance(error, diffdrive.NonFiniteStateError):
        return {"robot"}
    name = getattr(call.function, "__name__", "")
    if name == "largest_switching_period" and call.wild:
        # A wild duty, period or initial speed can make any bound unreachable within
        # the search's pulse budget: the refusal names `error_bound` (or a sample
        # name, see SAMPLE_NAMES).
        return {"error_bound"} | {s for s, arg in SAMPLE_NAMES.items() if arg in call.wild}
    if name == "identify_motor" and "fit_bias" in call.wild:
        # Data with a bias fitted without one (or the reverse) may simply not fit: the
        # refusal is then about the data, and names them.
        return {"speeds", "voltages", "times"}
    if call.wild & {"duties", "speeds"} and isinstance(error, ValueError):
        # A bad sample may be named by its column, see SAMPLE_NAMES.
        return {sample for sample, arg in SAMPLE_NAMES.items() if arg in call.wild}
    return set()


# --------------------------------------------------------------------------------
# Valid (and moderate) arguments for every public name
# --------------------------------------------------------------------------------


@dataclass
class Param:
    """One argument: the values that must be accepted, and the moderate ones among
    them (for which results must be finite)."""

    name: str
    valid: st.SearchStrategy[Any]
    moderate: st.SearchStrategy[Any]
    keyword: bool = True
    # Values drawn from `anything` for this argument (all of them unless a pinned
    # deviation makes some too slow to draw repeatedly).
    wild: st.SearchStrategy[Any] | None = None


def chassis_params() -> list[Param]:
    return [
        Param(n, bounded, moderate())
        for n in ("mass", "yaw_inertia", "wheel_radius", "half_track")
    ]


def wheel_drive_params() -> list[Param]:
    return [
        Param("effective_inertia", non_negative, moderate(1e-6, 1.0)),
        Param("voltage_gain", positive, moderate(1e-3, 10.0)),
        Param("damping", non_negative, moderate(1e-4, 1.0)),
    ]


def build(cls: type, params: list[Param]) -> st.SearchStrategy[Any]:
    return st.fixed_dictionaries({p.name: p.moderate for p in params}).map(lambda kw: cls(**kw))


chassis_models = build(diffdrive.Chassis, chassis_params())
wheel_drives = build(diffdrive.WheelDrive, wheel_drive_params())
coupled_models = st.builds(
    lambda c, r, lft: diffdrive.CoupledDrive(chassis=c, right=r, left=lft),
    chassis_models,
    wheel_drives,
    st.none() | wheel_drives,
)
hand_points = st.builds(
    lambda o: diffdrive.HandPoint(offset=o), moderate(1e-2, 10.0) | moderate(-10.0, -1e-2)
)
circle_references = st.builds(
    lambda c, r, w, n: diffdrive.CircleReference(center=c, radius=r, angular_rate=w, robots=n),
    st.tuples(moderate_signed, moderate_signed),
    moderate(1e-2, 1e2),
    st.floats(-10, 10),
    st.integers(1, 64),
)
hand_trackers = st.builds(
    lambda h, k, r: diffdrive.HandTracker(hand=h, gain=k, reference=r),
    hand_points,
    moderate(1e-2, 1e2) | st.tuples(moderate(1e-2, 1e2), moderate(1e-2, 1e2)),
    circle_references,
)
unicycles = st.just(diffdrive.Unicycle())

CLASSES: dict[str, type] = {
    name: getattr(diffdrive, name)
    for name in diffdrive.__all__
    if isinstance(getattr(diffdrive, name), type)
    and not issubclass(getattr(diffdrive, name), BaseException)
}

# Moderate instances of each class, for its methods and properties.
INSTANCES: dict[str, st.SearchStrategy[Any]] = {
    "Unicycle": unicycles,
    "Chassis": chassis_models,
    "WheelDrive": wheel_drives,
    "CoupledDrive": coupled_models,
    "HandPoint": hand_points,
    "CircleReference": circle_references,
    "HandTracker": hand_trackers,
}

METHODS = st.sampled_from(["rk4", "euler", "exact"])
dt_param = Param("dt", positive, moderate(1e-4, 0.05), keyword=False)
robot_index = Param("robot", st.integers(0, 2**64 - 1), st.integers(0, 1000), keyword=False)
time_param = Param("t", finite, moderate_signed, keyword=False)


def positional(name: str, valid: Any, mod: Any) -> Param:
    return Param(name, valid, mod, keyword=False)


# Mutually broadcastable, so that independently drawn arguments are valid together
# (arbitrary shapes are the business of the element-wise tests below).
ELEMENTWISE_SHAPES = st.sampled_from([(), (1,), (3,), (2, 1), (0,) * 0])


def elementwise_param(name: str) -> Param:
    mod = moderate_signed | real_arrays(
        shape=ELEMENTWISE_SHAPES, elements=moderate_signed, dtypes=[np.dtype("float64")]
    )
    return positional(name, finite | real_arrays(shape=ELEMENTWISE_SHAPES), mod)


@dataclass
class Entry:
    """How to call one public name: on an instance drawn from `instance` (methods and
    properties) or directly, with `params`; `extra` exceptions are documented for it."""

    params: list[Param]
    instance: str | None = None
    attribute: str | None = None
    extra: tuple[type[BaseException], ...] = ()
    # Only the signature and the exception contract are checked (no finiteness).
    any_result: bool = False


def method(cls: str, attribute: str, *params: Param, **kw: Any) -> tuple[str, Entry]:
    return f"{cls}.{attribute}", Entry(list(params), instance=cls, attribute=attribute, **kw)


def prop(cls: str, attribute: str) -> tuple[str, Entry]:
    return f"{cls}.{attribute}", Entry([], instance=cls, attribute=attribute)


state3 = positional("state", vectors(3, finite), vectors(3, moderate_signed))
input2 = positional("input", vectors(2, finite), vectors(2, moderate_signed))
state5 = positional("state", vectors(5, finite), vectors(5, moderate_signed))

ENTRIES: dict[str, Entry] = dict(
    [
        ("Unicycle", Entry([])),
        method("Unicycle", "derivative", state3, input2),
        method(
            "Unicycle",
            "step",
            state3,
            input2,
            dt_param,
            positional("method", METHODS, METHODS),
        ),
        ("Chassis", Entry(chassis_params())),
        *[prop("Chassis", p.name) for p in chassis_params()],
        ("WheelDrive", Entry(wheel_drive_params())),
        *[prop("WheelDrive", p.name) for p in wheel_drive_params()],
        (
            "CoupledDrive",
            Entry(
                [
                    Param("chassis", chassis_models, chassis_models),
                    Param("right", wheel_drives, wheel_drives),
                    Param("left", st.none() | wheel_drives, st.none() | wheel_drives),
                ]
            ),
        ),
        *[
            prop("CoupledDrive", p)
            for p in ("chassis", "right", "left", "mass_matrix", "mass_matrix_inverse")
        ],
        method("CoupledDrive", "derivative", state5, input2),
        method(
            "CoupledDrive",
            "step",
            state5,
            input2,
            dt_param,
            positional("method", st.sampled_from(["rk4", "euler"]), st.just("rk4")),
        ),
        (
            "HandPoint",
            Entry([Param("offset", bounded_signed, moderate(1e-2, 10.0))]),
        ),
        prop("HandPoint", "offset"),
        method("HandPoint", "position", *map(elementwise_param, ("x", "y", "heading"))),
        method("HandPoint", "hand_velocity", *map(elementwise_param, ("heading", "v", "omega"))),
        method("HandPoint", "unicycle_input", *map(elementwise_param, ("heading", "u1", "u2"))),
        method("HandPoint", "input_matrix", positional("heading", finite, moderate_signed)),
        (
            "CircleReference",
            Entry(
                [
                    Param("center", vectors(2, finite), vectors(2, moderate_signed)),
                    Param("radius", bounded, moderate(1e-2, 1e2)),
                    Param("angular_rate", bounded_signed | st.just(0.0), st.floats(-10, 10)),
                    Param("robots", st.integers(1, 2**64 - 1), st.integers(1, 1000)),
                ]
            ),
        ),
        *[
            prop("CircleReference", p)
            for p in ("center", "radius", "angular_rate", "robots")
        ],
        method("CircleReference", "phase", robot_index),
        method("CircleReference", "reference", robot_index, time_param),
        (
            "HandTracker",
            Entry(
                [
                    Param("hand", hand_points, hand_points),
                    Param(
                        "gain",
                        positive | vectors(2, positive),
                        moderate(1e-2, 1e2) | vectors(2, moderate(1e-2, 1e2)),
                    ),
                    Param("reference", circle_references, circle_references),
                ]
            ),
        ),
        *[prop("HandTracker", p) for p in ("hand", "gain", "reference")],
        method("HandTracker", "control", robot_index, time_param, state3),
    ]
)

# Names whose calls need arguments consistent with each other (shapes of a batch):
# drawn by their own strategies below.
JOINT = {"rollout", "rollout_closed_loop", "to_statespace"}
EXCEPTIONS = {
    "ParameterError": ValueError,
    "SaturationError": ValueError,
    "NonFiniteStateError": ArithmeticError,
    "IntegrationError": RuntimeError,
}


def public_attributes(cls: type) -> list[str]:
    """Methods and properties a user can reach (constants like STATE_SIZE excluded)."""
    return sorted(
        name
        for name in dir(cls)
        if not name.startswith("_") and not isinstance(getattr(cls, name), int)
    )


# --------------------------------------------------------------------------------
# Analysis tools (identification, energy, PWM check) and their result classes
# --------------------------------------------------------------------------------
#
# The element-wise and scalar functions draw each argument on its own (ENTRIES); the
# ones over logged series need lengths that agree, so ANALYSIS_CALLS draws the whole
# argument set at once, from a simulated exact first-order response or a monotone
# speed map, and then replaces up to two arguments by anything.

ANALYSIS = diffdrive._diffdrive
# The result classes (no constructor; made by the analysis functions).
PUBLIC_RESULT_NAMES = {
    n for n in diffdrive.analysis.__all__ if isinstance(getattr(ANALYSIS, n), type)
}

dc_motors = st.just(ANALYSIS.DcMotor.illustrative_soccer()) | st.builds(
    lambda r, k, g, j: ANALYSIS.DcMotor(
        resistance=r, torque_constant=k, speed_constant=k, gear_ratio=g, rotor_inertia=j,
        load_inertia=0.0,
    ),
    st.floats(0.1, 10.0), st.floats(1e-3, 0.1), st.floats(1.0, 100.0), st.floats(1e-7, 1e-4),
)
pwm_motors = st.builds(
    lambda m, v: ANALYSIS.PwmMotor(motor=m, supply_voltage=v), dc_motors, st.floats(1.0, 48.0)
)
# Whole pulses per command, at most 50 (the check samples every switching instant).
switched_pwms = st.builds(
    lambda t1, n: ANALYSIS.SwitchedPwm(command_period=t1, switching_period=t1 / n),
    st.floats(1e-3, 0.1), st.integers(1, 50),
)
batteries = st.builds(
    lambda v, c: ANALYSIS.Battery(voltage=v, capacity_amp_hours=c),
    st.floats(1.0, 48.0), st.floats(0.1, 20.0),
)
rolling_losses = st.builds(
    lambda mu, m: ANALYSIS.RollingResistance(rolling_resistance=mu, mass=m),
    st.floats(1e-3, 0.5), st.floats(0.1, 100.0),
)


def bounded_elementwise(name: str, low: float, high: float, valid: Any = None) -> Param:
    """An element-wise argument whose values the function validates (finite, a range):
    floats or arrays of broadcastable shapes, all elements inside the rule."""
    inside = st.floats(low, high)
    arrays = real_arrays(
        shape=ELEMENTWISE_SHAPES, elements=inside,
        dtypes=[np.dtype("float64"), np.dtype("float32"), np.dtype(">f8")],
    )
    wide = valid if valid is not None else inside
    wide_arrays = real_arrays(
        shape=ELEMENTWISE_SHAPES, elements=wide, dtypes=[np.dtype("float64"), np.dtype(">f8")]
    )
    return positional(name, wide | wide_arrays, inside | arrays)


def as_sequence(draw: st.DrawFn, values: np.ndarray) -> Any:
    """The same float64 values as a list, a tuple or an array in any layout."""
    kind = draw(st.sampled_from(["list", "tuple", "array"]))
    if kind == "list":
        return values.tolist()
    if kind == "tuple":
        return tuple(values.tolist())
    return with_layout(values, draw(st.sampled_from(LAYOUTS)))


def sample_times(draw: st.DrawFn, n: int, step: float, moderate_: bool) -> np.ndarray:
    """Strictly increasing times, spacing within a factor 3 of `step`, any origin."""
    origin = draw(st.floats(-10.0, 10.0) if moderate_ else st.floats(-1e4, 1e4))
    steps = step * draw(hnp.arrays(np.float64, n - 1, elements=st.floats(0.5, 1.5)))
    return origin + np.concatenate([[0.0], np.cumsum(steps)])


def first_order_log(
    draw: st.DrawFn, moderate_: bool, *, constant_voltage: float | None = None,
    bias: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, voltages, speeds) of the exact zero-order-hold response of
    omega' = -k2 omega + k1 e - bias (notes §2, eq. (8)): an identifiable record (the
    record spans 0.3 to 18 time constants, the samples 0.025 to 0.45 of one)."""
    k1, k2 = draw(st.floats(1.0, 1e3)), draw(st.floats(1.0, 100.0))
    n = draw(st.integers(12, 40))
    times = sample_times(draw, n, draw(st.floats(0.05, 0.3)) / k2, moderate_)
    if constant_voltage is None:
        voltages = draw(hnp.arrays(np.float64, n, elements=st.floats(-12.0, 12.0)))
        # Never all zero (k1) and never constant (a bias would trade off against k1).
        voltages[0] = draw(st.floats(1.0, 12.0))
        voltages[1] = voltages[0] - draw(st.floats(1.0, 12.0))
    else:
        voltages = np.full(n, constant_voltage)
    steady = k1 * voltages[0] / k2
    speeds = np.empty(n)
    speeds[0] = steady * draw(st.floats(-1.0, 0.5))  # away from the first steady state
    decay = np.exp(-k2 * np.diff(times))
    for k in range(n - 1):
        target = (k1 * voltages[k] - bias) / k2
        speeds[k + 1] = target + (speeds[k] - target) * decay[k]
    return times, voltages, speeds


def monotone_speed_map(
    draw: st.DrawFn, *, dead_band: bool = False, saturation: bool = False
) -> tuple[np.ndarray, np.ndarray, float]:
    """(duties, speeds, speed_tolerance) of a speed map increasing in steps larger than
    twice the tolerance, optionally with a dead band and a positive plateau; duties
    shuffled and partly repeated (same speed)."""
    m = draw(st.integers(4 if dead_band or saturation else 2, 12))
    duties = np.sort(draw(hnp.arrays(np.float64, m, elements=st.floats(-100.0, 100.0),
                                     unique=True)))
    speeds = np.cumsum(draw(hnp.arrays(np.float64, m, elements=st.floats(0.5, 20.0))))
    speeds -= speeds[m // 2]
    tolerance = draw(st.floats(1e-4, 0.2))
    if dead_band:
        i = draw(st.integers(1, m - 3))
        speeds -= speeds[i]
        speeds[i + 1] = 0.0
    if saturation and speeds[-2] > tolerance:
        speeds[-1] = speeds[-2]
    repeats = draw(st.lists(st.integers(0, m - 1), max_size=4))
    duties = np.concatenate([duties, duties[repeats]])
    speeds = np.concatenate([speeds, speeds[repeats]])
    order = np.asarray(draw(st.permutations(range(len(duties)))), dtype=int)
    return duties[order], speeds[order], tolerance


def energy_series(
    draw: st.DrawFn, moderate_: bool, columns: int, *, moving: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, states (n, columns) or speeds (n,), inputs (n - 1, 2) or voltages)."""
    n = draw(st.integers(2, 30))
    times = sample_times(draw, n, draw(st.floats(1e-3, 0.1)), moderate_)
    scale = 500.0 if moderate_ else 1e100
    shape = (n,) if columns == 1 else (n, columns)
    states = draw(hnp.arrays(np.float64, shape, elements=st.floats(-scale, scale)))
    if moving:  # both wheels turning forward: the robot rolls a positive distance
        states[:, 3:] = draw(hnp.arrays(np.float64, (n, 2), elements=st.floats(1.0, 100.0)))
    in_shape = (n - 1,) if columns == 1 else (n - 1, 2)
    inputs = draw(hnp.arrays(np.float64, in_shape, elements=st.floats(-24.0, 24.0)))
    return times, states, inputs


Args = list[tuple[str, Any, bool]]  # (name, value, keyword)


def _identify(draw: st.DrawFn, moderate_: bool) -> tuple[Callable[..., Any], Args]:
    fit_bias = draw(st.booleans())
    bias = draw(st.floats(-50.0, 50.0)) if fit_bias else 0.0
    t, e, w = first_order_log(draw, moderate_, bias=bias)
    args = [("times", as_sequence(draw, t), False), ("voltages", as_sequence(draw, e), False),
            ("speeds", as_sequence(draw, w), False)]
    if fit_bias or draw(st.booleans()):
        args.append(("fit_bias", fit_bias, True))
    return ANALYSIS.identify_motor, args


def _step_response(draw: st.DrawFn, moderate_: bool) -> tuple[Callable[..., Any], Args]:
    step = draw(st.floats(0.5, 12.0)) * draw(st.sampled_from([1.0, -1.0]))
    t, _, w = first_order_log(draw, moderate_, constant_voltage=step)
    return ANALYSIS.fit_step_response, [
        ("times", as_sequence(draw, t), False), ("speeds", as_sequence(draw, w), False),
        ("step_voltage", step, False),
    ]


def _calibrate(draw: st.DrawFn, moderate_: bool) -> tuple[Callable[..., Any], Args]:
    d, w, tolerance = monotone_speed_map(draw, dead_band=draw(st.booleans()),
                                         saturation=draw(st.booleans()))
    return ANALYSIS.calibrate_speed_map, [
        ("duties", as_sequence(draw, d), False), ("speeds", as_sequence(draw, w), False),
        ("speed_tolerance", tolerance, True),
    ]


def _wheel_energy(draw: st.DrawFn, moderate_: bool) -> tuple[Callable[..., Any], Args]:
    t, w, e = energy_series(draw, moderate_, 1)
    return ANALYSIS.wheel_energy, [
        ("motor", draw(dc_motors), False), ("times", as_sequence(draw, t), False),
        ("speeds", as_sequence(draw, w), False), ("voltages", as_sequence(draw, e), False),
    ]


def _table(draw: st.DrawFn, values: np.ndarray) -> Any:
    """A 2-D float table as nested lists or an array of any real float dtype/layout."""
    if draw(st.booleans()):
        return values.tolist()
    dtype = draw(st.sampled_from(["float64", ">f8"]))
    return with_layout(values.astype(dtype), draw(st.sampled_from(LAYOUTS)))


def _trajectory_energy(
    draw: st.DrawFn, moderate_: bool, *, moving: bool = False
) -> tuple[Callable[..., Any], Args]:
    t, x, u = energy_series(draw, moderate_, 5, moving=moving)
    radius = draw(st.floats(1e-3, 0.5) if moderate_ else positive)
    return ANALYSIS.trajectory_energy, [
        ("right_motor", draw(dc_motors), True), ("left_motor", draw(dc_motors), True),
        ("wheel_radius", radius, True), ("loss", draw(rolling_losses), True),
        ("times", as_sequence(draw, t), True), ("states", _table(draw, x), True),
        ("inputs", _table(draw, u), True),
    ]


def _predict(draw: st.DrawFn, moderate_: bool) -> tuple[Callable[..., Any], Args]:
    fit = draw(motor_fits)
    n = draw(st.integers(1, 30))
    t = sample_times(draw, n, draw(st.floats(1e-3, 0.1)), moderate_)
    e = draw(hnp.arrays(np.float64, n, elements=st.floats(-24.0, 24.0)))
    return fit.predict, [("times", as_sequence(draw, t), False),
                         ("voltages", as_sequence(draw, e), False)]


ANALYSIS_CALLS: dict[str, Callable[[st.DrawFn, bool], tuple[Callable[..., Any], Args]]] = {
    "identify_motor": _identify,
    "fit_step_response": _step_response,
    "calibrate_speed_map": _calibrate,
    "wheel_energy": _wheel_energy,
    "trajectory_energy": _trajectory_energy,
    "MotorFit.predict": _predict,
}


def drawn_result(builder: Callable[..., tuple[Callable[..., Any], Args]], **kw: Any) -> Any:
    """A strategy for the result of a moderate call of `builder`'s function."""

    @st.composite
    def results(draw: st.DrawFn) -> Any:
        function, args = builder(draw, True, **kw)
        return function(*[v for _, v, k in args if not k], **{n: v for n, v, k in args if k})

    return results()


def _calibrated(draw: st.DrawFn, moderate_: bool, **kw: Any) -> tuple[Callable[..., Any], Args]:
    d, w, tolerance = monotone_speed_map(draw, **kw)
    return ANALYSIS.calibrate_speed_map, [("duties", d, False), ("speeds", w, False),
                                          ("speed_tolerance", tolerance, True)]


motor_fits = drawn_result(_identify)
calibrations = drawn_result(_calibrated, dead_band=True, saturation=True)
# Moving, with some energy drawn and some rolling resistance: `compare` has three
# non-zero figures to divide by.
trajectory_energies = drawn_result(_trajectory_energy, moving=True).filter(
    lambda e: e.mean_drawn_power > 1e-3 and e.notes_estimate > 0
)
pwm_duties = st.lists(st.floats(-100.0, 100.0), min_size=1, max_size=5)

INSTANCES.update(
    {
        "MotorFit": motor_fits,
        # Defined with the examples below; drawn lazily.
        "WheelFit": st.deferred(lambda: st.builds(_wheel_fit)),
        "Estimate": motor_fits.map(lambda f: f.k1) | motor_fits.map(lambda f: f.time_constant),
        "SpeedCalibration": calibrations,
        "DeadBand": calibrations.filter(lambda c: c.dead_band is not None).map(
            lambda c: c.dead_band),
        "SpeedSaturation": calibrations.filter(
            lambda c: c.positive_saturation is not None).map(lambda c: c.positive_saturation),
        "WheelPower": st.builds(
            ANALYSIS.wheel_power, dc_motors, st.floats(-24.0, 24.0), st.floats(-500.0, 500.0)
        ) | st.builds(
            ANALYSIS.pwm_wheel_power, pwm_motors, st.floats(-100.0, 100.0),
            hnp.arrays(np.float64, 3, elements=st.floats(-500.0, 500.0)),
        ),
        "WheelEnergy": drawn_result(_wheel_energy),
        "TrajectoryEnergy": trajectory_energies,
        "EnergyComparison": st.builds(lambda e, b: e.compare(b), trajectory_energies, batteries),
        "BatteryLife": st.builds(ANALYSIS.battery_life, batteries, st.floats(1.0, 1e6),
                                 st.floats(1.0, 1e5)),
        "PwmComparison": st.builds(ANALYSIS.compare_pwm, pwm_motors, switched_pwms,
                                   st.floats(-500.0, 500.0), pwm_duties),
        "PwmCheck": st.builds(ANALYSIS.check_pwm, pwm_motors, switched_pwms,
                              st.floats(-500.0, 500.0), pwm_duties),
    }
)

duties_param = positional(
    "duties",
    pwm_duties | hnp.arrays(np.float64, st.integers(1, 5), elements=st.floats(-100.0, 100.0)),
    pwm_duties,
)
pwm_check_params = [
    positional("drive", pwm_motors, pwm_motors),
    positional("waveform", switched_pwms, switched_pwms),
    positional("initial_speed", finite, st.floats(-500.0, 500.0)),
    duties_param,
]
mission = st.floats(1e-300, 1e300)

ENTRIES.update(
    [
        ("wheel_power", Entry([
            positional("motor", dc_motors, dc_motors),
            bounded_elementwise("voltage", -1e3, 1e3, finite),
            bounded_elementwise("speed", -1e3, 1e3, finite),
        ])),
        ("pwm_wheel_power", Entry([
            positional("drive", pwm_motors, pwm_motors),
            bounded_elementwise("duty", -100.0, 100.0),
            bounded_elementwise("speed", -1e3, 1e3, finite),
        ])),
        ("battery_life", Entry([
            positional("battery", batteries, batteries),
            positional("mission_energy", mission, moderate(1.0, 1e6)),
            positional("mission_duration", mission, moderate(1.0, 1e5)),
        ])),
        ("compare_pwm", Entry(pwm_check_params)),
        ("check_pwm", Entry(pwm_check_params)),
        ("largest_switching_period", Entry([
            positional("drive", pwm_motors, pwm_motors),
            positional("command_period", st.floats(1e-3, 0.1), st.floats(1e-3, 0.1)),
            positional("initial_speed", st.floats(-500.0, 500.0), st.floats(-500.0, 500.0)),
            Param("duties", duties_param.valid, duties_param.moderate, False),
            # Bounds the search can meet within its pulse budget.
            Param("error_bound", st.floats(1e-2, 1e3), st.floats(1e-2, 1e3)),
        ], extra=(MemoryError,))),
        method("MotorFit", "friction_rate",
               positional("back_emf_per_speed", positive, moderate(1e-4, 1.0))),
        method("TrajectoryEnergy", "compare", positional("battery", batteries, batteries)),
        *[
            prop(name, attribute)
            for name in INSTANCES
            if name in PUBLIC_RESULT_NAMES
            for attribute in public_attributes(getattr(ANALYSIS, name))
            if inspect.isdatadescriptor(getattr(getattr(ANALYSIS, name), attribute))
        ],
    ]
)
JOINT |= {k for k in ANALYSIS_CALLS if "." not in k}

# Models built from (duty, speed) samples (`SpeedMap`, the speed-map checks of the
# drives) name a bad sample by its column, `duty`/`speed`, as the Rust `SpeedMap::new`
# of sample pairs does; the functions of `duties`/`speeds` arrays name the argument
# (test_calibration_error_names_the_argument, test_pwm_check_error_names_duties).
SAMPLE_NAMES = {"duty": "duties", "speed": "speeds"}


@st.composite
def analysis_calls(draw: st.DrawFn, key: str) -> Call:
    mode = draw(st.sampled_from(["moderate", "valid"]))
    function, args = ANALYSIS_CALLS[key](draw, mode == "moderate")
    names = [n for n, _, _ in args]
    broken = draw(st.lists(st.sampled_from(names), max_size=2, unique=True))
    values = {n: (draw(anything) if n in broken else v) for n, v, _ in args}
    positional_ = tuple(values[n] for n, _, k in args if not k)
    keywords = {n: values[n] for n, _, k in args if k}
    return Call(function, positional_, keywords, wild=set(broken),
                moderate=mode == "moderate", extra=(MemoryError,) if broken else ())


@pytest.mark.parametrize("key", sorted(ANALYSIS_CALLS))
@given(data=st.data())
def test_analysis_series_give_a_result_or_a_documented_error(
    key: str, data: st.DataObject
) -> None:
    call = data.draw(analysis_calls(key))
    ok, value = run(call)
    if not ok:
        assert call.wild, (
            f"valid arguments refused: {describe(call)}: {type(value).__name__}: "
            f"{message_of(value)}"
        )
        text = message_of(value)
        named = call.wild | extra_names(value, call)
        assert names_an_argument(value, named), (
            f"{type(value).__name__} does not name any of {sorted(call.wild)}: "
            f"{text!r} from {describe(call)}"
        )
        return
    if call.moderate and not call.wild:
        assert all_finite(value), f"non-finite result {value!r} from {describe(call)}"


# --------------------------------------------------------------------------------
# Result classes: what they promise (frozen, a repr, eq where declared)
# --------------------------------------------------------------------------------


def declares_eq(cls: type) -> bool:
    return cls.__eq__ is not object.__eq__


@pytest.mark.parametrize("name", sorted(PUBLIC_RESULT_NAMES))
@settings(max_examples=max(5, settings.default.max_examples // 4))
@given(data=st.data())
def test_result_objects_are_frozen_with_an_informative_repr(
    name: str, data: st.DataObject
) -> None:
    value = data.draw(INSTANCES[name])
    cls = type(value)
    assert cls.__name__ == name and not constructible(cls)
    text = repr(value)
    assert text.startswith(f"{name}(") and text.endswith(")") and text == repr(value)
    fields = result_fields(value)
    assert fields, f"{name} has no readable fields"
    for field_name in fields:
        with pytest.raises(AttributeError):
            setattr(value, field_name, 0.0)
    # Scalar fields are shown at full precision, so the repr tells two results apart
    # (EnergyComparison shows hours to 4 decimals; PwmComparison/SpeedCalibration
    # summarise their arrays).
    summarised = {"EnergyComparison", "PwmComparison", "SpeedCalibration", "WheelPower"}
    if name not in summarised:
        for field_name, field_value in fields.items():
            shown = re.search(rf"\b{field_name}=([^,()]+)[,)]", text)
            if isinstance(field_value, float) and shown:
                assert float(shown.group(1)) == field_value or (
                    math.isnan(field_value) and shown.group(1) == "NaN"), (field_name, text)
    if declares_eq(cls):
        # NaN fields compare unequal, as floats do.
        assert (value == value and not (value != value)) or not all_finite(value)
        assert cls.__hash__ is None  # eq without hash: unhashable, like a mutable value
    # Every result class pickles and copies (issue 11, item 9), and compares equal
    # to its copies.
    for restored in (pickle.loads(pickle.dumps(value)), copy.copy(value), copy.deepcopy(value)):
        assert type(restored) is cls
        assert repr(restored) == text
        assert declares_eq(cls)
        assert restored == value or not all_finite(value)


@given(fit=motor_fits)
def test_estimate_unpacks_as_value_and_standard_error(fit: Any) -> None:
    for estimate in (fit.k1, fit.k2, fit.initial_speed, fit.time_constant, fit.dc_gain):
        value, standard_error = estimate
        assert (value, standard_error) == (estimate.value, estimate.standard_error)
        assert float(estimate) == estimate.value and len(estimate) == 2
        assert estimate[0] == estimate[-2] == value and estimate[1] == estimate[-1]
        with pytest.raises(IndexError, match="Estimate index"):
            estimate[2]
    assert fit.k1 == fit.k1 and fit.k1 != fit.k2  # a fresh Estimate per access


@given(data=st.data(), key=st.sampled_from(["identify_motor", "calibrate_speed_map",
                                             "wheel_energy", "trajectory_energy"]))
def test_equal_inputs_give_equal_results(data: st.DataObject, key: str) -> None:
    """Deterministic: the same call twice gives equal results (eq where declared, the
    repr and every field otherwise)."""
    function, args = ANALYSIS_CALLS[key](data.draw, True)
    pos = [v for _, v, k in args if not k]
    kw = {n: v for n, v, k in args if k}
    first, second = function(*pos, **kw), function(*pos, **kw)
    assert repr(first) == repr(second)
    if declares_eq(type(first)):
        assert first == second
    for (n, a), b in zip(result_fields(first).items(), result_fields(second).values()):
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=n)
        elif isinstance(a, float):
            assert a == b, n


def test_every_public_name_has_a_strategy() -> None:
    """A public name, or a public method of a public class, that no strategy reaches
    fails this test: functions need a hand-written entry or a published signature,
    classes an instance strategy or an example."""
    missing = []
    for name in PUBLIC_NAMES:
        obj = public_object(name)
        if name == "__version__":
            assert isinstance(obj, str) and re.fullmatch(r"\d+\.\d+\.\d+.*", obj)
        elif name in CONSTANTS:
            assert isinstance(obj, CONSTANTS[name])
        elif isinstance(obj, type) and issubclass(obj, BaseException):
            assert name in EXCEPTIONS, f"exception {name} not in the documented set"
            assert issubclass(obj, EXCEPTIONS[name])
        elif name in PUBLIC_CLASSES:
            if name not in INSTANCES and name not in EXAMPLES:
                missing.append(f"{name} (no instance strategy or example)")
            for a in public_attributes(obj):
                raw = getattr(obj, a)
                if f"{name}.{a}" not in ENTRIES and not inspect.isdatadescriptor(raw):
                    if signature_of(raw) is None:
                        missing.append(f"{name}.{a} (no signature)")
        elif name not in ENTRIES and name not in JOINT and signature_of(obj) is None:
            missing.append(name)
    assert not missing, f"public names without a property test: {missing}"
    stale = [key for key in ENTRIES if key.split(".")[0] not in PUBLIC_NAMES]
    assert not stale, f"strategies for names that are no longer public: {stale}"
    for name, build_example in EXAMPLES.items():
        assert isinstance(build_example(), PUBLIC_CLASSES[name])


@st.composite
def entry_calls(draw: st.DrawFn, key: str) -> Call:
    entry = ENTRIES[key]
    if entry.instance is None:
        function = public_object(key)
    else:
        instance = draw(INSTANCES[entry.instance])
        function = getattr(type(instance), entry.attribute)
        if inspect.isdatadescriptor(function):  # pyo3 getters are getset descriptors
            return Call(lambda inst=instance, a=entry.attribute: getattr(inst, a))
        function = getattr(instance, entry.attribute)
    args: list[Any] = []
    kwargs: dict[str, Any] = {}
    wild: set[str] = set()
    is_moderate = True
    for param in entry.params:
        mode = draw(st.sampled_from(["moderate", "valid", "wild"]))
        if mode == "wild":
            value = draw(anything if param.wild is None else param.wild)
            wild.add(param.name)
        else:
            value = draw(param.moderate if mode == "moderate" else param.valid)
            is_moderate &= mode == "moderate"
        if param.keyword:
            kwargs[param.name] = value
        else:
            args.append(value)
    return Call(function, tuple(args), kwargs, wild, is_moderate and not entry.any_result,
                entry.extra)


@pytest.mark.parametrize("key", sorted(ENTRIES))
@given(data=st.data())
def test_any_arguments_give_a_result_or_a_documented_error(key: str, data: st.DataObject) -> None:
    check_outcome(data.draw(entry_calls(key)))


# --------------------------------------------------------------------------------
# Every other public name: strategies derived from the signatures
# --------------------------------------------------------------------------------
#
# Names without a hand-written entry above get their calls drawn from their
# signatures (pyo3 publishes them), each argument from a pool of plausible values
# (numbers, vectors, arrays, every example model, names of methods) or from
# `anything`. Without knowledge of each rule, the property checked is the contract's
# core: a result, or a documented exception that names one of the call's arguments;
# never a panic, a crash or a hang. A class needs an example instance (EXAMPLES) for
# its methods to be reached; the coverage test fails without one.

EXTENSION = diffdrive._diffdrive


def public_object(name: str) -> Any:
    return getattr(diffdrive, name) if hasattr(diffdrive, name) else getattr(EXTENSION, name)


PUBLIC_NAMES = sorted(
    set(diffdrive.__all__) | {n for n in dir(EXTENSION) if not n.startswith("_")}
)
PUBLIC_CLASSES: dict[str, type] = {
    name: obj
    for name in PUBLIC_NAMES
    if isinstance(obj := public_object(name), type) and not issubclass(obj, BaseException)
}
CONSTANTS = {"STANDARD_GRAVITY": float}


def _geometry() -> Any:
    return EXTENSION.WheelGeometry(wheel_radius=0.03, half_track=0.06)


def _motor() -> Any:
    return EXTENSION.DcMotor.illustrative_soccer()


def _speed_map() -> Any:
    return EXTENSION.SpeedMap.from_gains(
        input_gain=50.0, decay_rate=20.0, friction_rate=1.0, supply_voltage=12.0, samples=21
    )


def _emulator() -> Any:
    drive = EXTENSION.UavDrive(speed_map=_speed_map(), geometry=_geometry())
    return EXTENSION.UavEmulator(drive=drive, speed_fraction=0.5)


def _orbit() -> Any:
    return EXTENSION.OrbitGuidance(
        center=(0.0, 0.0), radius=1.0, speed=0.2, convergence_gain=1.0, heading_gain=2.0
    )


# One valid instance per class (beyond the hand-written INSTANCES strategies).
EXAMPLES: dict[str, Callable[[], Any]] = {
    "WheelGeometry": _geometry,
    "DcMotor": _motor,
    "FirstOrderMotor": lambda: EXTENSION.FirstOrderMotor(k1=50.0, k2=20.0),
    "CurrentDrivenMotor": lambda: EXTENSION.CurrentDrivenMotor(current_gain=400.0,
                                                               friction_rate=2.0),
    "WheelAssembly": lambda: EXTENSION.WheelAssembly.illustrative_soccer(),
    "PwmDriver": lambda: EXTENSION.PwmDriver.for_motor(_motor(), supply_voltage=12.0),
    "PwmMotor": lambda: EXTENSION.PwmMotor(motor=_motor(), supply_voltage=12.0),
    "SaturationReport": lambda: EXTENSION.PwmDriver.for_motor(
        _motor(), supply_voltage=12.0).duty_cycles([1.0, 20.0], 0.0)[2],
    "SwitchedPwm": lambda: EXTENSION.SwitchedPwm(command_period=0.01, switching_period=0.001),
    "PwmCoupledDrive": lambda: EXTENSION.PwmCoupledDrive.from_motors(
        chassis=diffdrive.Chassis(mass=1.5, yaw_inertia=0.004, wheel_radius=0.03,
                                  half_track=0.06),
        right_motor=_motor(), hub_and_wheel_inertia=1e-5, supply_voltage=12.0,
    ),
    "RollingResistance": lambda: EXTENSION.RollingResistance(rolling_resistance=0.02, mass=1.5),
    "Battery": lambda: EXTENSION.Battery(voltage=12.0, capacity_amp_hours=2.0),
    "MasterSlave": lambda: EXTENSION.MasterSlave(ratio=0.5, geometry=_geometry()),
    "MasterSlaveDrive": lambda: EXTENSION.MasterSlaveDrive.from_motor(
        EXTENSION.MasterSlave(ratio=0.5, geometry=_geometry()), _motor()
    ),
    "HandPointUnicycle": lambda: EXTENSION.HandPointUnicycle(hand=diffdrive.HandPoint(offset=0.1)),
    "FigureEightReference": lambda: EXTENSION.FigureEightReference(
        center=(0.0, 0.0), half_width=1.0, half_height=0.5, angular_rate=0.5, robots=4
    ),
    "SpeedMap": _speed_map,
    "UavDrive": lambda: EXTENSION.UavDrive(speed_map=_speed_map(), geometry=_geometry()),
    "ConstrainedUnicycle": lambda: EXTENSION.ConstrainedUnicycle(
        min_speed=0.1, max_speed=1.0, max_turn_rate=2.0
    ),
    "UavEmulator": _emulator,
    "OrbitGuidance": _orbit,
    "GuidedUav": lambda: EXTENSION.GuidedUav(emulator=_emulator(), law=_orbit()),
    "DormandPrince": lambda: EXTENSION.DormandPrince(rtol=1e-6, atol=1e-9),
    "MotorFit": lambda: _motor_fit(),
    "Model": lambda: EXTENSION.Model(_user_unicycle, 3, 2),
    "WheelSpeedCascade": lambda: EXTENSION.WheelSpeedCascade(
        controller=EXTENSION.HandTracker(
            hand=diffdrive.HandPoint(offset=0.1),
            gain=(2.0, 2.0),
            reference=diffdrive.CircleReference(center=(0.0, 0.0), radius=1.0, angular_rate=0.5, robots=4),
        ),
        drive=diffdrive.CoupledDrive(
            chassis=diffdrive.Chassis(mass=1.5, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06),
            right=diffdrive.WheelDrive(effective_inertia=2e-5, voltage_gain=0.3, damping=0.02),
        ),
        gain=0.02,
        limit=6.0,
    ),
    "WheelCalibration": lambda: EXTENSION.WheelCalibration(right_radius=0.031, left_radius=0.029, half_track=0.1),
    "WheelKinematics": lambda: EXTENSION.WheelKinematics(
        calibration=EXTENSION.WheelCalibration(right_radius=0.031, left_radius=0.029, half_track=0.1)),
    "AxisLimits": lambda: EXTENSION.AxisLimits(max_velocity=1.0, max_acceleration=2.0, max_jerk=30.0),
    "InductiveMotor": lambda: EXTENSION.InductiveMotor(motor=_motor(), inductance=1e-4),
    "PwmRipple": lambda: EXTENSION.InductiveMotor(motor=_motor(), inductance=1e-4).pwm_ripple(
        supply_voltage=7.2, duty=50.0, speed=3.0, switching_period=5e-5),
    "OcvCurve": lambda: EXTENSION.OcvCurve.lithium_ion_cell(),
    "LoadedBattery": lambda: EXTENSION.LoadedBattery.illustrative_two_cell(),
    "Supply": lambda: EXTENSION.LoadedBattery.illustrative_two_cell().pwm_supply(
        0.5, [(_motor(), 60.0, 10.0)]),
    "BatteryDrain": lambda: EXTENSION.LoadedBattery.illustrative_two_cell().drain(
        _motor(), _motor(), [0.0, 0.1], [[0.0, 0.0], [1.0, 1.0]], [[50.0, 40.0]]),
    "LifeComparison": lambda: EXTENSION.LoadedBattery.illustrative_two_cell().drain(
        _motor(), _motor(), [0.0, 0.1], [[0.0, 0.0], [1.0, 1.0]], [[50.0, 40.0]]
    ).life(EXTENSION.Battery(voltage=7.4, capacity_amp_hours=1.5)),
    "BatteryPwmDrive": lambda: EXTENSION.BatteryPwmDrive(
        chassis=diffdrive.Chassis(mass=1.5, yaw_inertia=0.004, wheel_radius=0.03,
                                  half_track=0.06),
        right_motor=_motor(), hub_and_wheel_inertia=1e-5,
        battery=EXTENSION.LoadedBattery.illustrative_two_cell(),
    ),
}


def _user_unicycle(x: Any, u: Any) -> Any:
    """The unicycle as a user writes it, vectorised over robots."""
    return np.stack([u[:, 0] * np.cos(x[:, 2]), u[:, 0] * np.sin(x[:, 2]), u[:, 1]], axis=1)


def _wheel_fit() -> Any:
    """A fit of noiseless runs (WheelFit has no constructor): a straight run, a spin."""
    nominal = EXTENSION.WheelCalibration(right_radius=0.03, left_radius=0.03, half_track=0.1)
    angles = np.linspace(0.0, 60.0, 31)
    straight = (angles, angles, (0.0, 0.0, 0.0), (1.8, 0.0, 0.0))
    spin = (angles, -angles, (0.0, 0.0, 0.0), (0.0, 0.0, 18.0 - 2 * math.pi * 3))
    return EXTENSION.calibrate_wheels([straight, spin], nominal, 1e-3, 1e-3)


def _motor_fit() -> Any:
    """A fit of a noiseless first-order step response (MotorFit has no constructor)."""
    motor = EXTENSION.FirstOrderMotor(k1=50.0, k2=20.0)
    times = np.linspace(0.0, 0.5, 51)
    return EXTENSION.identify_motor(times, np.full_like(times, 6.0), motor.step_response(voltage=6.0, time=times))


def constructible(cls: type) -> bool:
    """Result classes (e.g. MotorFit) have no public constructor."""
    try:
        cls()
    except TypeError as error:
        return "cannot create" not in str(error)
    except Exception:  # noqa: BLE001 - a constructor that refused no arguments exists
        return True
    return True


def example_instances() -> st.SearchStrategy[Any]:
    built = [st.builds(f) for f in EXAMPLES.values()]
    return st.one_of(*built, *INSTANCES.values())


plausible: st.SearchStrategy[Any] = st.one_of(
    st.floats(0.01, 10.0),
    st.floats(-10.0, 10.0),
    st.integers(0, 10),
    st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=5).map(tuple),
    hnp.arrays(np.float64, hnp.array_shapes(min_dims=1, max_dims=2, max_side=5),
               elements=st.floats(-10.0, 10.0)),
    # Strictly increasing samples (times, duties).
    st.lists(st.floats(0.01, 1.0), min_size=2, max_size=6).map(lambda d: np.cumsum(d)),
    st.sampled_from(["rk4", "euler", "exact", "counterclockwise", "clockwise"]),
    st.none(),
    st.deferred(example_instances),
)


def signature_of(function: Any) -> inspect.Signature | None:
    try:
        return inspect.signature(function)
    except (TypeError, ValueError):
        return None


@st.composite
def signature_calls(draw: st.DrawFn, key: str) -> Call:
    cls_name, _, attribute = key.partition(".")
    obj = public_object(cls_name)
    if attribute:
        raw = getattr(obj, attribute)
        instance = draw(INSTANCES[cls_name]) if cls_name in INSTANCES else EXAMPLES[cls_name]()
        if inspect.isdatadescriptor(raw):
            return Call(lambda: getattr(instance, attribute), moderate=False)
        function = getattr(instance, attribute)
    else:
        function = obj
    signature = signature_of(function)
    assert signature is not None, f"{key} publishes no signature"
    args: list[Any] = []
    kwargs: dict[str, Any] = {}
    for parameter in signature.parameters.values():
        if parameter.name == "self":
            continue
        optional = parameter.default is not inspect.Parameter.empty
        if optional and draw(st.booleans()):
            continue
        mode = draw(st.sampled_from(["plausible", "plausible", "wild"]))
        value = draw(anything if mode == "wild" else plausible)
        if parameter.kind is inspect.Parameter.KEYWORD_ONLY:
            kwargs[parameter.name] = value
        else:
            args.append(value)
    names = {p for p in signature.parameters if p != "self"}
    # Plausible values can break a rule too: naming any argument of the call is fine.
    return Call(function, tuple(args), kwargs, wild=names, moderate=False,
                extra=(diffdrive.NonFiniteStateError, diffdrive.IntegrationError, MemoryError))


def signature_keys() -> list[str]:
    keys = []
    for name in PUBLIC_NAMES:
        obj = public_object(name)
        if name in CONSTANTS or name in JOINT or name in EXCEPTIONS or name == "__version__":
            continue
        if name not in ENTRIES and (name not in PUBLIC_CLASSES or constructible(obj)):
            keys.append(name)
        if name in PUBLIC_CLASSES:
            keys += [f"{name}.{a}" for a in public_attributes(obj)
                     if f"{name}.{a}" not in ENTRIES]
    return keys


@pytest.mark.parametrize("key", signature_keys())
@settings(max_examples=max(10, settings.default.max_examples // 4))
@given(data=st.data())
def test_signature_drawn_calls_give_a_result_or_a_documented_error(
    key: str, data: st.DataObject
) -> None:
    call = data.draw(signature_calls(key))
    ok, value = run(call)
    if ok:
        if isinstance(value, tuple(PUBLIC_CLASSES.values())):
            check_model(value)
        return
    if isinstance(value, diffdrive.ParameterError) and re.search(r"`\w+`", str(value)):
        # A rule on a quantity derived from a model argument names that quantity
        # (e.g. SpeedMap.from_motor_model: `friction_rate` of the motor).
        return
    assert names_an_argument(value, call.wild | extra_names(value, call)), (
        f"{type(value).__name__} does not name any of {sorted(call.wild)}: "
        f"{message_of(value)!r} from {describe(call)}"
    )


def test_every_extension_name_is_exported() -> None:
    """What the extension defines is reachable as `diffdrive.<name>` and listed."""
    missing = [n for n in dir(EXTENSION) if not n.startswith("_") and n not in diffdrive.__all__]
    assert not missing, f"defined in diffdrive._diffdrive but not in diffdrive.__all__: {missing}"


# --------------------------------------------------------------------------------
# Element-wise methods: array calls equal the scalar calls, NumPy broadcasting
# --------------------------------------------------------------------------------

ELEMENTWISE = ["position", "hand_velocity", "unicycle_input"]


@st.composite
def broadcast_arguments(draw: st.DrawFn) -> tuple[list[Any], list[np.ndarray]]:
    """Three arguments (Python floats, NumPy scalars or arrays of any real dtype and
    layout, shapes that may or may not broadcast) and their float64 values."""
    if draw(st.booleans()):
        shapes = list(
            draw(hnp.mutually_broadcastable_shapes(num_shapes=3, max_dims=3, max_side=3)).input_shapes
        )
    else:
        shapes = draw(st.lists(small_shapes, min_size=3, max_size=3))
    arguments: list[Any] = []
    values: list[np.ndarray] = []
    for shape in shapes:
        kind = draw(st.sampled_from(["array", "array", "float", "numpy scalar"]))
        if kind == "float":
            x = draw(any_float)
            arguments.append(x)
            values.append(np.float64(x))
        elif kind == "numpy scalar":
            x = draw(st.sampled_from(REAL_DTYPES).flatmap(hnp.from_dtype))
            scalar = np.asarray(x)[()]
            arguments.append(scalar)
            values.append(np.asarray(scalar).astype(np.float64))
        else:
            array = draw(real_arrays(shape=shape))
            arguments.append(array)
            values.append(np.asarray(array).astype(np.float64))
    return arguments, values


@pytest.mark.parametrize("name", ELEMENTWISE)
@given(hand=hand_points, drawn=broadcast_arguments())
def test_elementwise_equals_scalar_calls_under_numpy_broadcasting(
    name: str, hand: diffdrive.HandPoint, drawn: tuple[list[Any], list[np.ndarray]]
) -> None:
    arguments, values = drawn
    function = getattr(hand, name)
    ok, result = run(Call(function, tuple(arguments)))
    try:
        expected_shape = np.broadcast(*values).shape
    except ValueError:
        assert not ok and isinstance(result, ValueError), f"{name} broadcast {values}"
        assert "broadcast" in str(result)
        return
    assert ok, f"{name} refused broadcastable inputs: {message_of(result)}"
    assert isinstance(result, tuple) and len(result) == 2
    flat = [np.broadcast_to(v, expected_shape) for v in values]
    for k, component in enumerate(result):
        if expected_shape == ():
            assert isinstance(component, float), type(component)
        else:
            assert isinstance(component, np.ndarray) and component.dtype == np.float64
            assert component.shape == expected_shape
        got = np.asarray(component)
        for index in np.ndindex(expected_shape):
            scalar = function(*(float(v[index]) for v in flat))[k]
            assert got[index] == scalar or (math.isnan(got[index]) and math.isnan(scalar)), (
                f"{name}{tuple(float(v[index]) for v in flat)}[{k}]: "
                f"array {got[index]!r} != scalar {scalar!r}"
            )


@pytest.mark.parametrize("name", ELEMENTWISE)
@given(
    hand=hand_points,
    bad=st.one_of(other_arrays, object_arrays.filter(lambda a: a.dtype == object)),
    position=st.integers(0, 2),
)
def test_elementwise_refuses_non_real_dtypes_naming_the_argument(
    name: str, hand: diffdrive.HandPoint, bad: np.ndarray, position: int
) -> None:
    arguments: list[Any] = [0.5, 0.5, 0.5]
    arguments[position] = bad
    ok, error = run(Call(getattr(hand, name), tuple(arguments)))
    assert not ok and isinstance(error, TypeError), (name, bad.dtype)
    parameter = {"position": ("x", "y", "heading"), "hand_velocity": ("heading", "v", "omega"),
                 "unicycle_input": ("heading", "u1", "u2")}[name][position]
    assert f"`{parameter}`" in str(error) and "dtype" in str(error)


# --------------------------------------------------------------------------------
# Rollouts: consistent batches, then broken ones
# --------------------------------------------------------------------------------



def near(value: float) -> st.SearchStrategy[float]:
    return st.floats(0.5 * value, 2.0 * value)


# Within a factor 2 of benchmark W2, whose fastest wheel mode (~2.5e2 1/s at most
# here) keeps RK4 stable for the steps drawn below (dt <= 2 ms): the finiteness
# checks are then about the code, not about an unstable step.
stable_coupled = st.builds(
    lambda m, j, r, b, je, a, c: diffdrive.CoupledDrive(
        chassis=diffdrive.Chassis(mass=m, yaw_inertia=j, wheel_radius=r, half_track=b),
        right=diffdrive.WheelDrive(effective_inertia=je, voltage_gain=a, damping=c),
    ),
    near(1.5), near(0.004), near(0.03), near(0.06), near(2e-5), near(0.3), near(0.02),
)
ROLLOUT_MODELS = {"Unicycle": (3, unicycles), "CoupledDrive": (5, stable_coupled)}


@dataclass
class Batch:
    model: Any
    nx: int
    robots: int
    steps: int
    x0: np.ndarray  # (N | 1, nx) or (nx,), float64, C order
    controls: np.ndarray  # (N | 1, T | 1, 2)
    dt: float
    method: str
    final_only: bool


@st.composite
def batches(draw: st.DrawFn) -> Batch:
    name = draw(st.sampled_from(sorted(ROLLOUT_MODELS)))
    nx, models = ROLLOUT_MODELS[name]
    robots = draw(st.integers(1, 5))
    steps = draw(st.integers(0, 12))
    per_robot = draw(st.booleans())
    model = [draw(models) for _ in range(robots)] if per_robot else draw(models)
    x0_rows = draw(st.sampled_from([robots, 1, None]))
    x0_shape = (nx,) if x0_rows is None else (x0_rows, nx)
    x0 = draw(hnp.arrays(np.float64, x0_shape, elements=moderate_signed))
    c_rows = draw(st.sampled_from([robots, 1]))
    c_steps = draw(st.sampled_from([steps, 1] if steps else [0]))
    scale = 10.0 if name == "CoupledDrive" else 1.0  # volts vs m/s
    controls = draw(
        hnp.arrays(np.float64, (c_rows, c_steps, 2), elements=st.floats(-scale, scale))
    )
    methods = ["rk4", "euler", "exact"] if name == "Unicycle" else ["rk4", "euler"]
    return Batch(
        model=model,
        nx=nx,
        robots=robots if (per_robot or x0_rows == robots or c_rows == robots) else 1,
        steps=steps,
        x0=x0,
        controls=controls,
        dt=draw(moderate(1e-4, 2e-3)),
        method=draw(st.sampled_from(methods)),
        final_only=draw(st.booleans()),
    )


def rollout_of(b: Batch, **overrides: Any) -> Call:
    kwargs: dict[str, Any] = dict(method=b.method, final_only=b.final_only)
    # A step axis of length 1 is broadcast over `steps=`, which a (1, 1, nu) control
    # must give (it would otherwise be a silent single step).
    steps_needed = b.controls.shape[1] == 1
    if steps_needed:
        kwargs["steps"] = b.steps
    args = {"model": b.model, "initial_state": b.x0, "control": b.controls, "dt": b.dt}
    args.update({k: v for k, v in overrides.items() if k in args})
    kwargs.update({k: v for k, v in overrides.items() if k not in args})
    return Call(
        diffdrive.rollout,
        (args["model"], args["initial_state"], args["control"], args["dt"]),
        kwargs,
        extra=(diffdrive.NonFiniteStateError, MemoryError),
    )


def expected_shape(b: Batch) -> tuple[int, ...]:
    return (b.robots, b.nx) if b.final_only else (b.robots, b.steps + 1, b.nx)


@given(b=batches(), layout=st.sampled_from(LAYOUTS), dtype=st.sampled_from(["float64", "float32", ">f8"]))
def test_rollout_is_independent_of_dtype_and_memory_layout(
    b: Batch, layout: str, dtype: str
) -> None:
    """Converted inputs give bit-for-bit the result of the C-contiguous float64 ones."""
    x0 = b.x0.astype(dtype)
    controls = b.controls.astype(dtype)
    ok, reference = run(
        rollout_of(b, initial_state=x0.astype(np.float64), control=controls.astype(np.float64))
    )
    assert ok, message_of(reference)
    assert reference.shape == expected_shape(b) and reference.dtype == np.float64
    assert reference.flags.c_contiguous and reference.flags.writeable
    assert np.all(np.isfinite(reference))
    ok, result = run(
        rollout_of(b, initial_state=with_layout(x0, layout), control=with_layout(controls, layout))
    )
    assert ok, message_of(result)
    np.testing.assert_array_equal(result, reference)


@given(b=batches())
def test_rollout_broadcasting_equals_explicit_copies(b: Batch) -> None:
    """A singleton robot or step axis gives the result of the array broadcast in NumPy."""
    ok, broadcast = run(rollout_of(b))
    assert ok, message_of(broadcast)
    n, t = b.robots, b.steps
    x0 = np.broadcast_to(b.x0.reshape(-1, b.nx), (n, b.nx)).copy()
    controls = np.ascontiguousarray(np.broadcast_to(b.controls, (n, t, 2)))
    models = b.model if isinstance(b.model, list) else [b.model] * n
    ok, explicit = run(rollout_of(b, model=models, initial_state=x0, control=controls, steps=t))
    assert ok, message_of(explicit)
    np.testing.assert_array_equal(broadcast, explicit)


@given(b=batches())
def test_rollout_out_is_written_in_place_and_returned(b: Batch) -> None:
    out = np.full(expected_shape(b), np.nan)
    ok, result = run(rollout_of(b, out=out))
    assert ok, message_of(result)
    assert result is out or np.shares_memory(result, out)
    ok, fresh = run(rollout_of(b))
    np.testing.assert_array_equal(out, fresh)


ROLLOUT_ARGUMENTS = ["model", "initial_state", "control", "dt", "method", "final_only",
                     "out", "steps", "check_finite"]


@given(b=batches(), broken=st.lists(st.sampled_from(ROLLOUT_ARGUMENTS), min_size=1,
                                    max_size=2, unique=True), data=st.data())
def test_rollout_with_broken_arguments(b: Batch, broken: list[str], data: st.DataObject) -> None:
    """Any argument replaced by anything: a result or a documented error naming one of
    the replaced arguments (or the robot and step, for non-finite states)."""
    overrides = {name: data.draw(anything, label=name) for name in broken}
    if "steps" in overrides and isinstance(overrides["steps"], int):
        # Far past memory is the up-front check's business (test_huge_output_*).
        overrides["steps"] = overrides["steps"] % 10**4
    call = rollout_of(b, **overrides)
    call.wild = set(broken)
    check_outcome(call)


@given(
    tracker=hand_trackers,
    robots=st.integers(1, 4),
    steps=st.integers(0, 10),
    x0=vectors(3, moderate_signed).map(lambda v: np.asarray(v, dtype=np.float64)),
    method=METHODS,
    final_only=st.booleans(),
    broken=st.lists(
        st.sampled_from(["model", "controller", "initial_state", "steps", "dt", "method",
                         "final_only", "out", "check_finite", "robots"]),
        max_size=2, unique=True,
    ),
    data=st.data(),
)
def test_rollout_closed_loop_any_arguments(
    tracker: diffdrive.HandTracker, robots: int, steps: int, x0: np.ndarray, method: str,
    final_only: bool, broken: list[str], data: st.DataObject,
) -> None:
    args: dict[str, Any] = dict(model=diffdrive.Unicycle(), controller=tracker,
                                initial_state=x0, steps=steps, dt=0.01)
    kwargs: dict[str, Any] = dict(method=method, final_only=final_only, robots=robots)
    for name in broken:
        value = data.draw(anything, label=name)
        if name in ("steps", "robots") and isinstance(value, int):
            value %= 10**4
        (args if name in args else kwargs)[name] = value
    call = Call(diffdrive.rollout_closed_loop, tuple(args.values()), kwargs,
                wild=set(broken), extra=(diffdrive.NonFiniteStateError, MemoryError))
    if broken:
        check_outcome(call)
        return
    ok, result = run(call)
    assert ok, message_of(result)
    assert result.shape == ((robots, 3) if final_only else (robots, steps + 1, 3))
    assert np.all(np.isfinite(result))


HAS_CONTROL = True
try:
    import control  # noqa: F401
except ImportError:
    HAS_CONTROL = False


@given(
    a=st.one_of(anything, real_arrays(shape=(3, 3), elements=moderate_signed)),
    b=st.one_of(anything, real_arrays(shape=(3, 2), elements=moderate_signed)),
)
def test_to_statespace_any_arguments(a: Any, b: Any) -> None:
    call = Call(diffdrive.to_statespace, (a, b), wild={"a", "b"}, extra=(ImportError,))
    ok, result = run(call)
    if not HAS_CONTROL:
        # Documented: ImportError naming the optional dependency, whatever the input.
        assert not ok and isinstance(result, ImportError) and "control" in str(result)
        return
    check_outcome(call)


@pytest.mark.skipif(not HAS_CONTROL, reason="python-control not installed")
def test_to_statespace_names_an_unconvertible_argument() -> None:
    with pytest.raises(TypeError, match="`b`"):
        diffdrive.to_statespace(np.eye(3), np.array([["x", "y"]] * 3))


# --------------------------------------------------------------------------------
# Deviations the properties above found, each pinned by its smallest input. The
# strict xfails are still open (they fail as XPASS once fixed, and the tolerance they
# name should then go); the others were fixed and stay as regression tests.
# --------------------------------------------------------------------------------


def test_negative_robot_index_is_a_value_error() -> None:
    reference = diffdrive.CircleReference(center=(0, 0), radius=1.0, angular_rate=1.0, robots=2)
    with pytest.raises(ValueError, match="robot"):
        reference.phase(-1)


def test_huge_int_parameter_is_a_parameter_error() -> None:
    with pytest.raises(ValueError, match="mass"):
        diffdrive.Chassis(mass=10**400, yaw_inertia=1.0, wheel_radius=1.0, half_track=1.0)


def test_negative_robot_count_is_a_parameter_error() -> None:
    with pytest.raises(ValueError, match="robots"):
        diffdrive.CircleReference(center=(0, 0), radius=1.0, angular_rate=1.0, robots=-1)


def test_ragged_sequence_error_names_the_argument() -> None:
    with pytest.raises(ValueError, match="`x`"):
        diffdrive.HandPoint(offset=0.1).position([1.0, [2.0, 3.0]], 0.0, 0.0)


def test_closed_loop_wrong_model_message_names_model() -> None:
    tracker = diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=1.0,
        reference=diffdrive.CircleReference(center=(0, 0), radius=1, angular_rate=1, robots=1),
    )
    with pytest.raises(TypeError, match="`model`"):
        diffdrive.rollout_closed_loop(0.0, tracker, np.zeros(3), 1, 0.01)


def test_rollout_converts_misaligned_arrays() -> None:
    x0 = with_layout(np.zeros((1, 3)), "unaligned")
    assert x0.flags.c_contiguous and not x0.flags.aligned
    controls = np.ones((1, 2, 2))
    result = diffdrive.rollout(diffdrive.Unicycle(), x0, controls, 0.5)
    aligned = diffdrive.rollout(diffdrive.Unicycle(), np.zeros((1, 3)), controls, 0.5)
    np.testing.assert_array_equal(result, aligned)


def test_huge_sample_count_does_not_abort() -> None:
    code = (
        "import resource; resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))\n"
        "import diffdrive._diffdrive as d\n"
        "try:\n"
        "    d.SpeedMap.from_gains(input_gain=1.0, decay_rate=1.0, friction_rate=1.0,\n"
        "                          supply_voltage=12.0, samples=10**12)\n"
        "except d.ParameterError as error:\n"
        "    print('refused:', error)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0 and "refused" in done.stdout, done.stderr[-500:]
    # The core's bound (uav::MAX_MODEL_SAMPLES), named, before anything is allocated.
    assert "`samples` = 1000000000000 must lie in [2, 1000000]" in done.stdout


def test_saturation_message_names_the_argument() -> None:
    speed_map = EXTENSION.SpeedMap.from_gains(
        input_gain=50.0, decay_rate=20.0, friction_rate=1.0, supply_voltage=12.0, samples=21
    )
    with pytest.raises(diffdrive.SaturationError, match=r"`speed`"):
        speed_map.duty_strict(1e6)


def test_numpy_complex_scalar_parameter_is_refused() -> None:
    with pytest.raises(TypeError, match="offset"):
        diffdrive.HandPoint(offset=np.complex128(1 + 2j))


def test_calibration_error_names_the_argument() -> None:
    with pytest.raises(ValueError, match="`duties`"):
        ANALYSIS.calibrate_speed_map([0.0, 10.0, 200.0], [0.0, 1.0, 2.0], speed_tolerance=0.1)
    with pytest.raises(ValueError, match="`speeds`"):
        ANALYSIS.calibrate_speed_map([0.0, 10.0, 20.0], [0.0, math.nan, 2.0], speed_tolerance=0.1)


def test_pwm_check_error_names_duties() -> None:
    drive = ANALYSIS.PwmMotor(motor=ANALYSIS.DcMotor.illustrative_soccer(), supply_voltage=12.0)
    waveform = ANALYSIS.SwitchedPwm(command_period=0.01, switching_period=0.001)
    with pytest.raises(ValueError, match="`duties`"):
        ANALYSIS.compare_pwm(drive, waveform, 0.0, [101.0])


def test_step_response_error_names_step_voltage() -> None:
    times = np.linspace(0.0, 2.75, 12)
    speeds = -(1.0 - np.exp(-times))  # a response to a negative step
    with pytest.raises(ValueError, match="`step_voltage`"):
        ANALYSIS.fit_step_response(times, speeds, 1.0)


@pytest.mark.parametrize("energy, duration", [(1e308, 1e-10), (1e-300, 1e300)])
def test_battery_life_of_extreme_mission(energy: float, duration: float) -> None:
    battery = ANALYSIS.Battery(voltage=12.0, capacity_amp_hours=2.0)
    try:
        life = ANALYSIS.battery_life(battery, energy, duration)
    except ValueError as error:
        assert re.search(r"`mission_(energy|duration)`", str(error)), str(error)
    else:
        # (1e-300, 1e300): the mean power underflows to 0 and the life overflows to inf,
        # the honest limits; never NaN, never a refusal of valid arguments.
        assert life.mean_power >= 0 and life.hours > 0 and not math.isnan(life.hours)


def test_unreachable_error_bound_is_a_parameter_error() -> None:
    drive = ANALYSIS.PwmMotor(motor=ANALYSIS.DcMotor.illustrative_soccer(), supply_voltage=12.0)
    with pytest.raises(ValueError, match="`error_bound`"):
        ANALYSIS.largest_switching_period(drive, 0.01, 0.0, [50.0] * 5, error_bound=1e-96)


@pytest.mark.parametrize("call", ["fit_step_response", "battery_life", "calibrate_speed_map"])
def test_huge_int_analysis_argument_is_a_parameter_error(call: str) -> None:
    times = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    with pytest.raises(ValueError):
        if call == "fit_step_response":
            ANALYSIS.fit_step_response(times, times, 10**400)
        elif call == "battery_life":
            battery = ANALYSIS.Battery(voltage=12.0, capacity_amp_hours=2.0)
            ANALYSIS.battery_life(battery, 10**400, 1.0)
        else:
            ANALYSIS.calibrate_speed_map(times, times, speed_tolerance=10**400)


def iter_layouts() -> Iterator[str]:
    yield from LAYOUTS


def test_layout_helper_keeps_values_and_changes_layout() -> None:
    """The strategies are only as good as their helpers."""
    base = np.arange(12, dtype=np.float64).reshape(3, 4)
    for layout in iter_layouts():
        moved = with_layout(base, layout)
        np.testing.assert_array_equal(moved, base)
    assert with_layout(base, "fortran").flags.f_contiguous
    assert with_layout(base, "reversed").strides[0] < 0
    assert not with_layout(base, "strided").flags.c_contiguous
    assert not with_layout(base, "unaligned").flags.aligned
    assert not with_layout(base, "readonly").flags.writeable
