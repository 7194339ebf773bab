"""Rollouts and parameter sweeps past one machine, on Dask.

The batched rollouts of :func:`diffdrive.rollout` and
:func:`diffdrive.rollout_closed_loop`, split along the robot axis into chunks that
``dask.distributed`` runs as tasks on its workers: a ``LocalCluster`` on a laptop, or
any cluster a scheduler address points to (SLURM or PBS through dask-jobqueue,
Kubernetes). Needs the optional extra: ``pip install 'diffdrive[dask]'``.

- :func:`rollout` and :func:`rollout_closed_loop` take the arguments of their local
  counterparts, NumPy or Dask arrays for the initial states and controls, and
  per-robot models as a list or as :class:`PerRobot` parameter arrays; they return a
  lazy ``dask.array.Array`` of the local result's shape, chunked along the robots as
  the inputs are (or by ``chunks=``).
- :func:`sweep` rolls out every parameter set of a :func:`grid` or a :func:`sample`
  from every initial condition; the :class:`Sweep` it returns labels the results by
  parameter.
- :func:`percentile` gives exact percentiles over the robots of a (lazy) result
  without bringing it to the client; means and the like are Dask's own reductions
  (``states.mean(axis=0)``).

Every task is a pure function of its chunk's inputs, so the results are bit-identical
to the local rollout of the same robots whatever the chunking and the number of
workers, and a task lost with its worker is simply run again by Dask. Input errors
that can be known without running the rollout (shapes, dtypes, counts, ``dt``,
``method``, ``steps``, model and controller classes, each model's step stability,
model parameters given as NumPy arrays) are raised on the client, with the local
exception and message, before any task is sent. Errors found in the data as the
rollout reads it (an inadmissible control value, a non-finite state under
``check_finite``, a bad value in a Dask parameter array) surface from ``compute()``
with the local exception class and message, robot indices counted over the whole
batch; with several such faults, the one reported may be another than locally.
"""

from __future__ import annotations

import itertools
import math
import operator
import re
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeAlias, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _diffdrive as _dd

try:
    import dask
    import dask.array as da
    from dask.highlevelgraph import HighLevelGraph
except ImportError as missing:  # pragma: no cover - exercised without the extra
    raise ImportError(
        "diffdrive.distributed needs Dask; install it with `pip install 'diffdrive[dask]'` "
        "(or `pip install 'dask[array]' distributed`)"
    ) from missing

__all__ = [
    "PerRobot",
    "ParameterSet",
    "Sweep",
    "grid",
    "percentile",
    "rollout",
    "rollout_closed_loop",
    "robots_per_chunk",
    "sample",
    "sweep",
]

_Method: TypeAlias = Literal["rk4", "euler", "exact"]
_Chunks: TypeAlias = "int | Sequence[int] | None"
_FloatArray: TypeAlias = NDArray[np.float64]


class PerRobot:
    """Per-robot models described by parameter arrays, built inside each task.

    ``PerRobot(factory, **parameters)``: robot ``n`` is rolled out with the model
    ``factory(**{name: values[n]})``. ``factory`` is a model class (e.g.
    ``diffdrive.FirstOrderMotor``) or any picklable callable returning a model (a
    lambda or closure is fine: Dask sends it with cloudpickle); each parameter is an
    array of N values, or of N rows for a vector parameter (a row becomes a tuple),
    in the parameter's SI unit, NumPy or Dask (chunked along its first axis). The
    local equivalent is ``diffdrive.rollout(per_robot.models(), ...)``.

    NumPy parameters are checked on the client (every model is built once there, so
    a bad value raises the constructor's error before any task is sent); Dask
    parameters are checked in the tasks.
    """

    __slots__ = ("factory", "parameters", "robots")

    factory: Callable[..., Any]
    """Builds one model from one robot's parameters (keyword arguments)."""
    parameters: dict[str, NDArray[Any] | da.Array]
    """Parameter name to its N values (NumPy or Dask), robots along the first axis."""
    robots: int
    """The number of robots N."""

    def __init__(self, factory: Callable[..., Any], /, **parameters: ArrayLike | da.Array) -> None:
        if not callable(factory):
            raise TypeError(
                f"`factory` must be a model class or a callable returning a model, "
                f"got {type(factory).__name__}"
            )
        if not parameters:
            raise ValueError("PerRobot needs at least one parameter array (name=values)")
        arrays: dict[str, NDArray[Any] | da.Array] = {}
        for name, values in parameters.items():
            array = values if isinstance(values, da.Array) else np.asarray(values)
            if array.ndim == 0:
                raise ValueError(
                    f"parameter `{name}` has shape (), expected one value per robot (N,) "
                    f"or one row per robot (N, k)"
                )
            arrays[name] = array
        lengths = {name: _known_length(a, f"parameter `{name}`") for name, a in arrays.items()}
        if len(set(lengths.values())) != 1:
            listed = ", ".join(f"{name}: {n}" for name, n in lengths.items())
            raise ValueError(f"the parameter arrays disagree on the number of robots ({listed})")
        robots = next(iter(lengths.values()))
        if robots == 0:
            raise ValueError("a rollout needs at least one robot, got empty parameter arrays")
        self.factory = factory
        self.parameters = arrays
        self.robots = robots

    def models(self, start: int = 0, stop: int | None = None) -> list[Any]:
        """The models of robots ``start`` to ``stop`` (all by default), built here.

        Only for NumPy parameters (Dask ones are computed first, which sends tasks).
        """
        values = {
            name: np.asarray(a.compute() if isinstance(a, da.Array) else a)[start:stop]
            for name, a in self.parameters.items()
        }
        return _build_models(self.factory, values)

    def _client_models(self) -> list[Any] | None:
        """The models of the distinct parameter rows, in robot order, built here to
        check the parameters (None for Dask parameters, which are checked in the
        tasks). Building a repeated row once raises, for a bad value, the error of the
        first robot that has it: what the local rollout's list would raise."""
        if any(isinstance(a, da.Array) for a in self.parameters.values()):
            return None
        columns = [np.asarray(a).reshape(self.robots, -1) for a in self.parameters.values()]
        try:
            table = np.concatenate([c.astype(np.float64) for c in columns], axis=1)
        except (TypeError, ValueError):
            return self.models()
        _, first = np.unique(table, axis=0, return_index=True)
        rows = np.sort(first)
        return _build_models(
            self.factory, {name: np.asarray(a)[rows] for name, a in self.parameters.items()}
        )

    def __repr__(self) -> str:
        names = ", ".join(self.parameters)
        factory = getattr(self.factory, "__qualname__", repr(self.factory))
        return f"PerRobot({factory}, robots={self.robots}, parameters=({names}))"


def _build_models(factory: Callable[..., Any], values: Mapping[str, NDArray[Any]]) -> list[Any]:
    """``factory(**row)`` for each row of the parameter columns, as Python scalars."""
    columns = {name: column.tolist() for name, column in values.items()}
    rows = len(next(iter(columns.values())))
    return [
        factory(**{name: _scalar(column[i]) for name, column in columns.items()})
        for i in range(rows)
    ]


def _scalar(value: Any) -> Any:
    """A list row (vector parameter) as a tuple; scalars as they are."""
    return tuple(value) if isinstance(value, list) else value


# ---------------------------------------------------------------------------------
# Client-side checks: the local binding's own checks where a one-robot (or zero-step)
# probe reproduces them, and a mirror of the shape and count checks (whose messages
# print the whole batch's shapes) where it cannot.


def _shape_str(shape: Sequence[int]) -> str:
    return f"({shape[0]},)" if len(shape) == 1 else "(" + ", ".join(map(str, shape)) + ")"


def _known_length(array: NDArray[Any] | da.Array, name: str) -> int:
    length = array.shape[0]
    if isinstance(length, float) and math.isnan(length):
        raise ValueError(
            f"{name} has an unknown number of rows (a Dask array with unknown chunk "
            f"sizes); call `.compute_chunk_sizes()` on it first"
        )
    return int(length)


def _array(value: Any, name: str) -> NDArray[Any] | da.Array:
    """``value`` as a NumPy or Dask array; conversion errors named as locally."""
    if isinstance(value, da.Array):
        return value
    try:
        return np.asarray(value)
    except ValueError as bad:
        raise ValueError(f"`{name}`: {bad}") from bad


def _dtype_probe(array: NDArray[Any] | da.Array, shape: tuple[int, ...]) -> NDArray[Any]:
    """Zeros of ``array``'s dtype: what the local conversion checks, without the data."""
    return np.zeros(shape, dtype=array.dtype)


def _robots_of(named: Sequence[tuple[str, int]]) -> int:
    """The binding's robot-count rule (N or 1 each), with its messages."""
    listed = ", ".join(f"{name}: {rows}" for name, rows in named)
    n = 1
    for _, rows in named:
        if rows != 1:
            if n != 1 and rows != n:
                raise ValueError(
                    f"the numbers of robots disagree ({listed}); each must be N or 1"
                )
            n = rows
    if any(rows == 0 for _, rows in named):
        raise ValueError(f"a rollout needs at least one robot, got an empty batch ({listed})")
    return n


def _initial_rows(x0: NDArray[Any] | da.Array, nx: int) -> int:
    shape = tuple(x0.shape)
    if len(shape) == 1 and shape[0] == nx:
        return 1
    if len(shape) == 2 and shape[1] == nx:
        return _known_length(x0, "`initial_state`")
    raise ValueError(
        f"`initial_state` has shape {_shape_str(shape)}, expected (N, {nx}), (1, {nx}) "
        f"or ({nx},)"
    )


def _count(value: Any, name: str) -> int:
    """The binding's check of a count argument (``robots``), with its messages."""
    if not isinstance(value, int) and not hasattr(type(value), "__index__"):
        raise TypeError(f"`{name}` must be an integer, got {type(value).__name__}")
    index = operator.index(value)
    if not 0 <= index < 2**64:
        raise _dd.ParameterError(
            f"parameter `{name}` = {value!r} must be a non-negative integer below 2**64"
        )
    return index


def _sizes(model: Any) -> tuple[int, int] | None:
    """``(STATE_SIZE, INPUT_SIZE)`` of a model or model class, None for anything else."""
    cls = model if isinstance(model, type) else type(model)
    nx, nu = getattr(cls, "STATE_SIZE", None), getattr(cls, "INPUT_SIZE", None)
    return (nx, nu) if isinstance(nx, int) and isinstance(nu, int) else None


# ---------------------------------------------------------------------------------
# Chunking


def robots_per_chunk(
    steps: int,
    state_size: int,
    *,
    final_only: bool = False,
    input_bytes_per_robot: int = 0,
    chunk_bytes: int | str | None = None,
) -> int:
    """The default number of robots per chunk (task): as many as fit in ``chunk_bytes``.

    A robot's share of a task's memory is its output row, ``(steps + 1)·state_size``
    float64 (``state_size`` with ``final_only``), plus ``input_bytes_per_robot`` (its
    per-robot control and initial state). ``chunk_bytes`` defaults to Dask's
    ``array.chunk-size`` setting (128 MiB unless configured).

    This is the memory bound only. A chunk should also hold at least 20·τ·R
    robot-steps (τ Dask's per-task overhead, R a worker's rollout rate), about
    10⁷–2·10⁷, so that scheduling costs at most 5 %. With ``final_only`` the memory
    bound is far above that; for long trajectories it can be below, and ``chunks=``
    should then be given (``docs/distributed.md`` has the measurements).
    """
    if chunk_bytes is None:
        chunk_bytes = dask.config.get("array.chunk-size")
    limit = dask.utils.parse_bytes(chunk_bytes) if isinstance(chunk_bytes, str) else chunk_bytes
    rows = 1 if final_only else steps + 1
    per_robot = rows * state_size * 8 + input_bytes_per_robot
    return max(1, int(limit) // max(1, per_robot))


def _robot_chunks(
    robots: int,
    chunks: _Chunks,
    dask_inputs: Sequence[da.Array],
    default: int,
) -> tuple[int, ...]:
    """Chunk sizes along the robot axis: ``chunks``, else the first Dask input's, else
    ``default`` robots per chunk."""
    if chunks is None:
        if dask_inputs:
            return tuple(int(c) for c in dask_inputs[0].chunks[0])
        chunks = default
    if isinstance(chunks, int) and not isinstance(chunks, bool):
        if chunks < 1:
            raise ValueError(f"`chunks` = {chunks} must be a positive number of robots per chunk")
        return tuple(da.core.normalize_chunks((chunks,), (robots,))[0])
    if isinstance(chunks, bool):
        raise TypeError("`chunks` must be robots per chunk (an int) or a sequence of chunk sizes")
    sizes = tuple(operator.index(c) for c in chunks)
    if any(c < 1 for c in sizes) or sum(sizes) != robots:
        raise ValueError(
            f"`chunks` = {sizes} must be positive robot counts adding up to N = {robots}"
        )
    return sizes


# ---------------------------------------------------------------------------------
# The graph: one task per chunk of robots, holding the chunk's slice of every NumPy
# input (Dask inputs are referenced by their blocks' keys, shared arrays by one key).


@dataclass(frozen=True)
class _Static:
    """What every task of one rollout shares: the rollout's arguments but the data
    (an object, so that Dask does not look inside it for keys)."""

    closed_loop: bool
    per_robot_control: bool
    controller: Any
    factory: Callable[..., Any] | None
    names: tuple[str, ...]
    dt: Any
    method: str
    final_only: bool
    steps: int
    check_finite: bool


@dataclass(frozen=True)
class _Models:
    """A chunk's models (one shared model, or its slice of a per-robot list)."""

    models: Any


class _Graph:
    """Builds the task graph of one rollout, chunk by chunk."""

    def __init__(self, prefix: str, robot_chunks: tuple[int, ...]) -> None:
        self.name = f"{prefix}-{uuid.uuid4().hex}"
        self.chunks = robot_chunks
        self.bounds = list(itertools.pairwise(itertools.accumulate(robot_chunks, initial=0)))
        self.layer: dict[Any, Any] = {}
        self.dependencies: list[Any] = []
        self.inputs: list[Callable[[int], Any]] = []

    def data(self, array: NDArray[Any] | da.Array, per_robot: bool) -> None:
        """An initial-state, control or parameter array: per-robot (sliced by chunk)
        or shared (one block every task reads)."""
        if isinstance(array, da.Array):
            if per_robot:
                spec = (self.chunks,) + (-1,) * (array.ndim - 1)
                rechunked = array.rechunk(spec)
                tail = (0,) * (array.ndim - 1)
                self.inputs.append(lambda i: (rechunked.name, i) + tail)
            else:
                rechunked = array.rechunk(-1)
                key = (rechunked.name,) + (0,) * array.ndim
                self.inputs.append(lambda i: key)
            self.dependencies.append(rechunked)
        elif per_robot:
            self.inputs.append(
                lambda i: np.ascontiguousarray(array[self.bounds[i][0] : self.bounds[i][1]])
            )
        else:
            key = f"{self.name}-shared-{len(self.layer)}"
            self.layer[key] = np.ascontiguousarray(array)
            self.inputs.append(lambda i: key)

    def models(self, model: Any) -> None:
        """The model argument: a per-robot list sliced by chunk, or one model."""
        if isinstance(model, (list, tuple)) and len(model) > 1:
            listed = list(model)
            self.inputs.append(lambda i: _Models(listed[self.bounds[i][0] : self.bounds[i][1]]))
        else:
            shared = _Models(model[0] if isinstance(model, (list, tuple)) else model)
            self.inputs.append(lambda i: shared)

    def array(self, static: _Static, state_size: int) -> da.Array:
        """The lazy result: tasks ``(_run_chunk, static, first robot, *inputs)``."""
        tail: tuple[int, ...] = (0,) if static.final_only else (0, 0)
        for i, (first, stop) in enumerate(self.bounds):
            self.layer[(self.name, i) + tail] = (
                _run_chunk,
                static,
                first,
                stop - first,
                *(make(i) for make in self.inputs),
            )
        graph = HighLevelGraph.from_collections(self.name, self.layer, dependencies=self.dependencies)
        shape_tail: tuple[tuple[int, ...], ...] = (
            ((state_size,),) if static.final_only else ((static.steps + 1,), (state_size,))
        )
        return da.Array(
            graph,
            self.name,
            chunks=(self.chunks,) + shape_tail,
            dtype=np.float64,
            meta=np.empty((0,) * (1 + len(shape_tail)), dtype=np.float64),
        )


# ---------------------------------------------------------------------------------
# The task (module level, so it pickles by reference)

_ROW = re.compile(r"row \[(\d+), ")
_NON_FINITE = re.compile(r"for robot (\d+) at step")


def _global_indices(error: Exception, first: int, per_robot_control: bool) -> Exception:
    """``error`` with the chunk's robot indices turned into the whole batch's (a
    control row's index only when the controls are per robot: a shared row is row 0
    in every chunk, as in the whole batch)."""
    message = str(error)
    for pattern in (_ROW, _NON_FINITE) if per_robot_control else (_NON_FINITE,):
        message = pattern.sub(
            lambda m: m.group(0).replace(m.group(1), str(int(m.group(1)) + first), 1), message
        )
    return error if message == str(error) else type(error)(message)


def _run_chunk(static: _Static, first: int, count: int, x0: Any, *rest: Any) -> _FloatArray:
    """One chunk: the local rollout of its ``count`` robots, ``first`` being the batch
    index of its robot 0. Pure: the same inputs give the same bits on any worker, at
    any time, so a task lost with its worker is simply run again."""
    try:
        if static.closed_loop:
            (models,) = rest
            return _dd.rollout_closed_loop(
                models.models,
                _from_robot(static.controller, first),
                x0,
                static.steps,
                static.dt,
                method=cast(Any, static.method),
                final_only=static.final_only,
                check_finite=static.check_finite,
                robots=count,
            )
        control, models, *params = rest
        chosen = (
            _build_models(static.factory, dict(zip(static.names, params)))
            if static.factory is not None
            else models.models
        )
        return _dd.rollout(
            chosen,
            x0,
            control,
            static.dt,
            method=cast(Any, static.method),
            final_only=static.final_only,
            steps=static.steps,
            check_finite=static.check_finite,
        )
    except (ValueError, ArithmeticError) as error:
        raise _global_indices(error, first, static.per_robot_control) from None


def _from_robot(controller: Any, first: int) -> Any:
    """``controller`` for a batch whose robot 0 is robot ``first``: the same object
    when it does not depend on the robot index, else a copy whose reference starts at
    ``first`` (rebuilt from its own fields, so bit for bit the same law)."""
    if first == 0 or not isinstance(controller, _dd.HandTracker):
        return controller
    reference = controller.reference
    _, fields = reference.__getnewargs_ex__()
    fields["first_robot"] = reference.first_robot + first
    _, tracker_fields = controller.__getnewargs_ex__()
    tracker_fields["reference"] = type(reference)(**fields)
    return _dd.HandTracker(**tracker_fields)


# ---------------------------------------------------------------------------------
# Public rollouts


def _float64(array: NDArray[Any] | da.Array) -> NDArray[Any] | da.Array:
    """Real data as float64, converted as the binding converts it (a lossless cast
    for bool, integers up to 2**53 and floats)."""
    return array if array.dtype == np.float64 else array.astype(np.float64)


def _checked_models(model: Any) -> tuple[Any, list[Any] | None, int]:
    """The model to probe with (None when only Dask parameters describe it), the
    models to check on the client, and the number of models."""
    if isinstance(model, PerRobot):
        checked = model._client_models()
        probe = checked[0] if checked else None
        return probe, checked, model.robots
    if isinstance(model, (list, tuple)):
        listed = list(model)
        return (listed[0] if listed else listed), listed, len(listed)
    return model, None, 1


def rollout(
    model: Any,
    initial_state: ArrayLike | da.Array,
    control: ArrayLike | da.Array,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = False,
    steps: int | None = None,
    check_finite: bool = False,
    chunks: _Chunks = None,
) -> da.Array:
    """:func:`diffdrive.rollout` as a lazy Dask array, one task per chunk of robots.

    Arguments as locally: ``model`` one model, a sequence of N models, or a
    :class:`PerRobot`; ``initial_state`` (N | 1, nx) or (nx,) and ``control``
    (N | 1, T | 1, nu), NumPy or Dask; ``dt`` in s. Returns a ``dask.array.Array`` of
    shape (N, T + 1, nx), or (N, nx) with ``final_only``, float64, whose values are
    bit for bit those of the local rollout.

    ``chunks``: robots per chunk (an int) or the chunk sizes (a sequence adding up to
    N). By default the robot chunks of the first Dask input among ``initial_state``,
    ``control`` and the :class:`PerRobot` parameters (the others are rechunked to
    match), else :func:`robots_per_chunk`.
    """
    x0 = _array(initial_state, "initial_state")
    u = _array(control, "control")
    probe, checked, n_models = _checked_models(model)
    sizes = _sizes(probe if probe is not None else getattr(model, "factory", None))
    nx, nu = sizes if sizes is not None else (1, 1)

    # 1. The binding's own checks of the arguments, the model class, the method and
    #    the dtypes, on one robot (and, for a model list, its emptiness).
    if probe is not None:
        _dd.rollout(
            probe,
            _dtype_probe(x0, (nx,)),
            _dtype_probe(u, (1, 1, nu)),
            dt,
            method=method,
            final_only=True,
            steps=steps if steps is not None else (int(u.shape[1]) if u.ndim == 3 else 0),
            check_finite=check_finite,
        )
    # 2. Shapes and counts, whose local messages print the whole batch's shapes.
    x0_rows = _initial_rows(x0, nx)
    if u.ndim != 3 or u.shape[2] != nu:
        raise ValueError(
            f"`control` has shape {_shape_str(tuple(u.shape))}, expected (N, T, {nu}), "
            f"with N or T possibly 1"
        )
    c_rows, c_steps = _known_length(u, "`control`"), int(u.shape[1])
    if steps is not None and c_steps not in (steps, 1):
        raise ValueError(
            f"`control` has shape {_shape_str(tuple(u.shape))}, which does not match "
            f"steps={steps}: its second axis must be {steps} or 1"
        )
    horizon = c_steps if steps is None else int(steps)
    robots = _robots_of([("model", n_models), ("initial_state", x0_rows), ("control", c_rows)])
    # 3. Every per-robot model: one class, each stable at `dt` (zero steps).
    if checked is not None and len(checked) > 1:
        _dd.rollout(
            checked, np.zeros(nx), np.zeros((1, 1, nu)), dt, method=method, final_only=True, steps=0
        )

    dask_inputs = [
        a for a, rows in ((x0, x0_rows), (u, c_rows)) if isinstance(a, da.Array) and rows == robots > 1
    ]
    if isinstance(model, PerRobot):
        dask_inputs += [a for a in model.parameters.values() if isinstance(a, da.Array)]
    input_bytes = (nx * 8 if x0_rows > 1 else 0) + (c_steps * nu * 8 if c_rows > 1 else 0)
    robot_chunks = _robot_chunks(
        robots,
        chunks,
        dask_inputs,
        robots_per_chunk(horizon, nx, final_only=final_only, input_bytes_per_robot=input_bytes),
    )
    graph = _Graph("diffdrive-rollout", robot_chunks)
    graph.data(_float64(x0), x0_rows == robots > 1)
    graph.data(_float64(u), c_rows == robots > 1)
    factory: Callable[..., Any] | None = None
    if isinstance(model, PerRobot):
        factory = model.factory
        graph.models(None)
        for values in model.parameters.values():
            graph.data(values, True)
    else:
        graph.models(model)
    static = _Static(
        closed_loop=False,
        per_robot_control=c_rows == robots > 1,
        controller=None,
        factory=factory,
        names=tuple(model.parameters) if isinstance(model, PerRobot) else (),
        dt=dt,
        method=method,
        final_only=final_only,
        steps=horizon,
        check_finite=check_finite,
    )
    return graph.array(static, nx)


def rollout_closed_loop(
    model: Any,
    controller: Any,
    initial_state: ArrayLike | da.Array,
    steps: int,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = False,
    check_finite: bool = False,
    robots: int | None = None,
    chunks: _Chunks = None,
) -> da.Array:
    """:func:`diffdrive.rollout_closed_loop` as a lazy Dask array, one task per chunk.

    Arguments as locally (``model`` one model or a sequence of N; ``initial_state``
    (N | 1, nx) or (nx,), NumPy or Dask; ``robots`` N when nothing else gives it),
    plus ``chunks`` as in :func:`rollout`. A ``HandTracker``'s reference spreads its
    phases over the whole batch: each chunk's copy starts at the chunk's first robot
    (``first_robot``), so every robot tracks what it tracks locally, bit for bit.
    """
    x0 = _array(initial_state, "initial_state")
    probe, checked, n_models = _checked_models(model)
    if isinstance(model, PerRobot):
        raise TypeError(
            "rollout_closed_loop takes models, not PerRobot parameters: its models (the "
            "Unicycle) have no parameters"
        )
    sizes = _sizes(probe)
    nx = sizes[0] if sizes is not None else 3
    # 1. The binding's own checks on one robot.
    _dd.rollout_closed_loop(
        probe,
        controller,
        _dtype_probe(x0, (nx,)),
        steps,
        dt,
        method=method,
        final_only=True,
        check_finite=check_finite,
    )
    # 2. Shapes and counts.
    x0_rows = _initial_rows(x0, nx)
    named = [("model", n_models), ("initial_state", x0_rows)]
    if robots is not None:
        named.append(("robots", _count(robots, "robots")))
    n = _robots_of(named)
    # 3. Every per-robot model, zero steps.
    if checked is not None and len(checked) > 1:
        _dd.rollout_closed_loop(checked, controller, np.zeros(nx), 0, dt, method=method, final_only=True)

    dask_inputs = [x0] if isinstance(x0, da.Array) and x0_rows == n > 1 else []
    horizon = int(steps)
    robot_chunks = _robot_chunks(
        n,
        chunks,
        dask_inputs,
        robots_per_chunk(horizon, nx, final_only=final_only, input_bytes_per_robot=8 * nx),
    )
    graph = _Graph("diffdrive-rollout-closed-loop", robot_chunks)
    graph.data(_float64(x0), x0_rows == n > 1)
    graph.models(model)
    static = _Static(
        closed_loop=True,
        per_robot_control=False,
        controller=controller,
        factory=None,
        names=(),
        dt=dt,
        method=method,
        final_only=final_only,
        steps=horizon,
        check_finite=check_finite,
    )
    return graph.array(static, nx)


# ---------------------------------------------------------------------------------
# Parameter sweeps


@dataclass(frozen=True)
class ParameterSet:
    """P parameter sets: a :func:`grid` or a :func:`sample`.

    ``values`` maps each parameter name to its P values (P rows for a vector
    parameter), set ``p`` being ``{name: values[name][p]}``; ``shape`` is ``(P,)`` for a
    sample and the grid's shape (one axis per parameter, in order) for a grid, whose
    axis values are in ``axes``.
    """

    values: dict[str, NDArray[Any]]
    """Parameter name to its P values (SI units), set ``p`` at index ``p``."""
    shape: tuple[int, ...]
    """``(P,)`` for a sample; one axis per parameter for a grid (C order)."""
    axes: dict[str, NDArray[Any]] | None
    """The grid's values along each axis; None for a sample."""

    @property
    def size(self) -> int:
        """The number of parameter sets P."""
        return math.prod(self.shape)


def grid(**axes: ArrayLike) -> ParameterSet:
    """Every combination of the given values (Cartesian product, the last name varying
    fastest): ``grid(k1=[...], k2=[...])`` has shape ``(len(k1), len(k2))``."""
    if not axes:
        raise ValueError("grid needs at least one parameter axis (name=values)")
    values: dict[str, NDArray[Any]] = {}
    for name, axis in axes.items():
        array = np.asarray(axis)
        if array.ndim != 1 or array.size == 0:
            raise ValueError(
                f"grid axis `{name}` has shape {_shape_str(array.shape)}, expected a "
                f"non-empty 1-D array of values"
            )
        values[name] = array
    shape = tuple(len(a) for a in values.values())
    mesh = np.meshgrid(*values.values(), indexing="ij")
    return ParameterSet(
        values={name: m.reshape(-1) for name, m in zip(values, mesh)},
        shape=shape,
        axes=values,
    )


def sample(**columns: ArrayLike) -> ParameterSet:
    """P parameter sets given column-wise (e.g. a Latin hypercube from
    ``scipy.stats.qmc``, scaled): ``sample(k1=array_P, k2=array_P)``."""
    if not columns:
        raise ValueError("sample needs at least one parameter column (name=values)")
    values = {name: np.asarray(column) for name, column in columns.items()}
    lengths = {name: (a.shape[0] if a.ndim else 0) for name, a in values.items()}
    if len(set(lengths.values())) != 1 or 0 in lengths.values():
        listed = ", ".join(f"{name}: {n}" for name, n in lengths.items())
        raise ValueError(
            f"sample columns must have one and the same non-zero length P ({listed})"
        )
    return ParameterSet(values=values, shape=(next(iter(lengths.values())),), axes=None)


@dataclass(frozen=True)
class Sweep:
    """The result of :func:`sweep`: ``states[p..., m]`` is parameter set ``p`` (an index
    into ``parameters.shape``) rolled out from initial condition ``m``."""

    states: da.Array
    """Lazy float64 array of shape ``parameters.shape + (M, nx)`` (final states) or
    ``parameters.shape + (M, T + 1, nx)`` (trajectories)."""
    parameters: ParameterSet
    """The parameter sets, labelling the leading axes."""
    dims: tuple[str, ...]
    """A name for each axis of ``states``: the grid's parameter names (or
    ``"sample"``), then ``"initial_condition"``, (``"step"``,) ``"state"``."""


def sweep(
    factory: Callable[..., Any],
    parameters: ParameterSet,
    initial_states: ArrayLike,
    control: ArrayLike,
    dt: float,
    *,
    method: _Method = "rk4",
    final_only: bool = True,
    steps: int | None = None,
    check_finite: bool = False,
    chunks: _Chunks = None,
) -> Sweep:
    """Roll out every parameter set from every initial condition, on Dask.

    ``factory(**set)`` builds the model of a parameter set (a model class, or a
    picklable callable); ``initial_states`` (M, nx) (or (nx,) for one); ``control``
    (1 | M, T | 1, nu), shared by the parameter sets. The P·M robots (set-major:
    robot ``p·M + m``) run through :func:`rollout` with a :class:`PerRobot`, so the
    values are bit for bit those of the local ``diffdrive.rollout`` of the same
    models, and the parameters are checked on the client (each distinct set built
    once) before any task is sent. ``chunks`` counts robots as in :func:`rollout`;
    by default a chunk holds whole parameter sets where they fit.
    """
    x0 = np.asarray(initial_states)
    x0 = x0.reshape(1, -1) if x0.ndim == 1 else x0
    if x0.ndim != 2 or x0.shape[0] == 0:
        raise ValueError(
            f"`initial_states` has shape {_shape_str(x0.shape)}, expected (M, nx) or (nx,)"
        )
    m = x0.shape[0]
    p = parameters.size
    u = np.asarray(control)
    if u.ndim == 3 and u.shape[0] == m and m > 1:
        u = np.tile(u, (p, 1, 1))
    per_robot = PerRobot(
        factory, **{name: np.repeat(v, m, axis=0) for name, v in parameters.values.items()}
    )
    if chunks is None:
        sizes = _sizes(factory)
        nx = sizes[0] if sizes is not None else x0.shape[1]
        horizon = steps if steps is not None else (u.shape[1] if u.ndim == 3 else 1)
        per_chunk = robots_per_chunk(horizon, nx, final_only=final_only, input_bytes_per_robot=8 * nx)
        chunks = max(1, per_chunk // m) * m if per_chunk >= m else per_chunk
    states = rollout(
        per_robot,
        np.tile(x0, (p, 1)),
        u,
        dt,
        method=method,
        final_only=final_only,
        steps=steps,
        check_finite=check_finite,
        chunks=chunks,
    )
    labelled = states.reshape(parameters.shape + (m,) + states.shape[1:])
    names = tuple(parameters.values) if parameters.axes is not None else ("sample",)
    dims = names + ("initial_condition",) + (("state",) if final_only else ("step", "state"))
    return Sweep(states=labelled, parameters=parameters, dims=dims)


# ---------------------------------------------------------------------------------
# Reductions


def percentile(states: da.Array, q: ArrayLike, *, axis: int = 0) -> da.Array:
    """Exact percentiles ``q`` (0–100) over ``axis`` (the robots, by default) of a
    lazy result, computed on the workers: ``numpy.percentile`` (linear
    interpolation) of the whole axis, so the values equal those of the gathered
    array. Shape ``(len(q),) + states.shape`` without ``axis``.

    The robot axis is brought together in one chunk per block of the other axes
    (Dask's rechunk, worker to worker); for final states ``(N, nx)`` that is one
    task holding N·nx values. Means, variances and extrema need no such step: use
    Dask's reductions (``states.mean(axis=0)``), which add chunk by chunk (so they
    match NumPy's to rounding, not bit for bit).
    """
    qs = np.atleast_1d(np.asarray(q, dtype=np.float64))
    if qs.ndim != 1 or np.any(~np.isfinite(qs)) or np.any((qs < 0) | (qs > 100)):
        raise ValueError(f"`q` = {q!r} must be percentiles in [0, 100]")
    axis = axis % states.ndim
    whole = states.rechunk({axis: -1})
    moved = da.moveaxis(whole, axis, 0)
    return moved.map_blocks(
        lambda block: np.percentile(block, qs, axis=0),
        chunks=((len(qs),),) + moved.chunks[1:],
        dtype=np.float64,
        meta=np.empty((0,) * moved.ndim, dtype=np.float64),
    )
