"""Plots of diffdrive results (optional extra: ``pip install diffdrive[plot]``).

Each function takes NumPy arrays (any array-like), draws one matplotlib
:class:`~matplotlib.figure.Figure` and returns it; with ``path=`` it also saves a PNG
there. Figures are built with matplotlib's object-oriented API and never touch
``pyplot``'s global state, so they work headless (Agg) and in notebooks alike.

- :func:`plot_path` — the x-y path with heading markers and the hand point (notes §6, §8)
- :func:`plot_time_series` — states and inputs against time
- :func:`plot_step_response` — a motor step response and its fitted curve (notes §2)
- :func:`plot_duty_cycles` — duty cycles against their ±100 % limits (notes §3, §9)
- :func:`plot_pwm` — the switched PWM response against the averaged one (notes §3)

Units are SI (m, rad, rad/s, V, s); duty cycles are in percent.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "DUTY_LIMIT",
    "plot_duty_cycles",
    "plot_path",
    "plot_pwm",
    "plot_step_response",
    "plot_time_series",
]

#: Largest duty-cycle magnitude, percent (notes §3: ``-100 <= d <= 100``).
DUTY_LIMIT = 100.0

_INSTALL_HINT = (
    "diffdrive.plot needs matplotlib, which is an optional extra: "
    "pip install 'diffdrive[plot]' (or pip install matplotlib)"
)

Array = NDArray[np.float64]


def _new_figure(rows: int = 1, **kwargs: Any) -> tuple[Figure, list[Axes]]:
    """A figure with ``rows`` stacked axes; matplotlib is imported only here."""
    try:
        from matplotlib.figure import Figure
    except ImportError as error:
        raise ImportError(_INSTALL_HINT) from error
    figure = Figure(**kwargs)
    axes = figure.subplots(rows, 1, sharex=rows > 1, squeeze=False)[:, 0]
    return figure, list(axes)


def _finish(figure: Figure, title: str | None, path: str | os.PathLike[str] | None) -> Figure:
    if title:
        figure.suptitle(title)
    figure.set_layout_engine("constrained")
    if path is not None:
        figure.savefig(os.fspath(path), format="png", dpi=120)
    return figure


def _vector(name: str, values: ArrayLike) -> Array:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise ValueError(f"`{name}` must be one-dimensional, got shape {array.shape}")
    return array


def _matrix(name: str, values: ArrayLike, min_columns: int = 1) -> Array:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2 or array.shape[1] < min_columns:
        raise ValueError(
            f"`{name}` must have shape (n, k) with k >= {min_columns}, got {array.shape}"
        )
    return array


def _labels(name: str, given: Sequence[str] | None, count: int, default: Sequence[str]) -> list[str]:
    if given is None:
        return [default[i] if i < len(default) else f"{name} {i}" for i in range(count)]
    if len(given) != count:
        raise ValueError(f"`{name}_labels` has {len(given)} labels for {count} columns")
    return list(given)


def _same_length(name: str, values: Array, other: str, expected: int) -> None:
    if len(values) != expected:
        raise ValueError(f"`{name}` has {len(values)} samples, `{other}` has {expected}")


def plot_path(
    states: ArrayLike,
    hand_offset: float | None = None,
    *,
    reference: ArrayLike | None = None,
    heading_markers: int = 12,
    title: str | None = "Path",
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """The robot's x-y path (notes §6) with arrows showing the heading ψ.

    Args:
        states: shape (n, >= 3), columns ``(x, y, psi, ...)`` in m, m, rad (a
            rollout's state trajectory for one robot).
        hand_offset: the hand point's offset ``L`` (m, notes §8); when given, the
            hand point ``(x, y) + L (cos psi, sin psi)`` is drawn too.
        reference: optional reference path, shape (m, 2), e.g. the hand point's
            desired trajectory.
        heading_markers: number of heading arrows along the path (0 for none).
        title: figure title (``None`` for none).
        path: where to save a PNG, if given.

    Returns:
        The figure; its single axes has equal aspect and lines labelled ``"path"``,
        ``"hand point"`` and ``"reference"`` as drawn.
    """
    x = _matrix("states", states, min_columns=3)
    figure, (axes,) = _new_figure()
    axes.plot(x[:, 0], x[:, 1], label="path", color="C0")
    if heading_markers > 0 and len(x) > 0:
        index = np.unique(np.linspace(0, len(x) - 1, heading_markers).round().astype(int))
        axes.quiver(
            x[index, 0],
            x[index, 1],
            np.cos(x[index, 2]),
            np.sin(x[index, 2]),
            color="C0",
            angles="xy",
            pivot="tail",
            width=0.004,
        )
    if hand_offset is not None:
        hand_x = x[:, 0] + hand_offset * np.cos(x[:, 2])
        hand_y = x[:, 1] + hand_offset * np.sin(x[:, 2])
        axes.plot(hand_x, hand_y, label="hand point", color="C1")
    if reference is not None:
        ref = _matrix("reference", reference, min_columns=2)
        axes.plot(ref[:, 0], ref[:, 1], label="reference", color="0.4", linestyle="--")
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_aspect("equal", adjustable="datalim")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best")
    return _finish(figure, title, path)


def plot_time_series(
    times: ArrayLike,
    states: ArrayLike,
    inputs: ArrayLike | None = None,
    *,
    state_labels: Sequence[str] | None = None,
    input_labels: Sequence[str] | None = None,
    title: str | None = "Time series",
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """States (top) and inputs (bottom) against time.

    Args:
        times: shape (n,), s.
        states: shape (n, k) (or (n,)), one line per column.
        inputs: shape (n - 1, j) held over each step (zero-order hold, as a rollout
            returns them; drawn as steps) or (n, j); omitted for states only.
        state_labels: one label per state column; default ``x, y, psi, omega_r,
            omega_l`` for the first five.
        input_labels: one label per input column; default ``u 0``, ``u 1``, ...
        title: figure title.
        path: where to save a PNG, if given.

    Returns:
        The figure: one axes for the states and, with inputs, a second one.
    """
    t = _vector("times", times)
    x = _matrix("states", states)
    _same_length("states", x, "times", len(t))
    names = _labels("state", state_labels, x.shape[1], ["x", "y", "psi", "omega_r", "omega_l"])
    figure, axes = _new_figure(2 if inputs is not None else 1)
    for column, label in enumerate(names):
        axes[0].plot(t, x[:, column], label=label)
    axes[0].set_ylabel("state")
    axes[0].legend(loc="best")
    axes[0].grid(True, alpha=0.3)
    if inputs is not None:
        u = _matrix("inputs", inputs)
        if len(u) not in (len(t), len(t) - 1):
            raise ValueError(
                f"`inputs` has {len(u)} samples, expected {len(t) - 1} (one per step) "
                f"or {len(t)}"
            )
        input_names = _labels("input", input_labels, u.shape[1], [])
        for column, label in enumerate(input_names):
            axes[1].plot(t[: len(u)], u[:, column], label=label, drawstyle="steps-post")
        axes[1].set_ylabel("input")
        axes[1].legend(loc="best")
        axes[1].grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return _finish(figure, title, path)


def plot_step_response(
    times: ArrayLike,
    speeds: ArrayLike,
    fitted_times: ArrayLike,
    fitted_speeds: ArrayLike,
    *,
    title: str | None = "Motor step response",
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """A measured motor step response (markers) with the fitted first-order curve
    ``omega(t)`` of notes §2, eq. (8).

    Args:
        times, speeds: the measurement, s and rad/s, equal lengths.
        fitted_times, fitted_speeds: the fitted model's response, s and rad/s.
        title: figure title.
        path: where to save a PNG, if given.

    Returns:
        The figure, with lines labelled ``"measured"`` and ``"fitted"``.
    """
    t = _vector("times", times)
    w = _vector("speeds", speeds)
    _same_length("speeds", w, "times", len(t))
    tf = _vector("fitted_times", fitted_times)
    wf = _vector("fitted_speeds", fitted_speeds)
    _same_length("fitted_speeds", wf, "fitted_times", len(tf))
    figure, (axes,) = _new_figure()
    axes.plot(t, w, label="measured", linestyle="none", marker=".", markersize=3, color="C0")
    axes.plot(tf, wf, label="fitted", color="C3")
    axes.set_xlabel("time [s]")
    axes.set_ylabel("speed [rad/s]")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best")
    return _finish(figure, title, path)


def plot_duty_cycles(
    times: ArrayLike,
    duties: ArrayLike,
    *,
    labels: Sequence[str] | None = None,
    title: str | None = "Duty cycles",
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """Duty cycles (percent) against time, with the ±100 % limits of notes §3.

    Args:
        times: shape (n,), s.
        duties: shape (n,) or (n, k) (or one row fewer than ``times``, held over each
            step); drawn as steps.
        labels: one per column; default ``"right"``, ``"left"`` for two columns.
        title: figure title.
        path: where to save a PNG, if given.

    Returns:
        The figure: one line per duty column, then the two limit lines at ±100
        (the first labelled ``"±100 % limit"``).
    """
    t = _vector("times", times)
    d = _matrix("duties", duties)
    if len(d) not in (len(t), len(t) - 1):
        raise ValueError(f"`duties` has {len(d)} samples, `times` has {len(t)}")
    names = _labels("duty", labels, d.shape[1], ["right", "left"] if d.shape[1] == 2 else ["duty"])
    figure, (axes,) = _new_figure()
    for column, label in enumerate(names):
        axes.plot(t[: len(d)], d[:, column], label=label, drawstyle="steps-post")
    axes.axhline(DUTY_LIMIT, color="k", linestyle="--", linewidth=1.0, label="±100 % limit")
    axes.axhline(-DUTY_LIMIT, color="k", linestyle="--", linewidth=1.0)
    axes.set_ylim(-1.1 * DUTY_LIMIT, 1.1 * DUTY_LIMIT)
    axes.set_xlabel("time [s]")
    axes.set_ylabel("duty cycle [%]")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best")
    return _finish(figure, title, path)


def plot_pwm(
    times_switched: ArrayLike,
    speed_switched: ArrayLike,
    times_avg: ArrayLike,
    speed_avg: ArrayLike,
    *,
    title: str | None = "PWM: switched vs averaged",
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """The motor speed under the switched PWM waveform against the averaged model
    (notes §3, Fig. 4, 6, 7).

    Args:
        times_switched, speed_switched: the switched response, s and rad/s (e.g.
            sampled at every switching instant).
        times_avg, speed_avg: the averaged response, s and rad/s.
        title: figure title.
        path: where to save a PNG, if given.

    Returns:
        The figure, with lines labelled ``"switched"`` and ``"averaged"``.
    """
    ts = _vector("times_switched", times_switched)
    ws = _vector("speed_switched", speed_switched)
    _same_length("speed_switched", ws, "times_switched", len(ts))
    ta = _vector("times_avg", times_avg)
    wa = _vector("speed_avg", speed_avg)
    _same_length("speed_avg", wa, "times_avg", len(ta))
    figure, (axes,) = _new_figure()
    axes.plot(ts, ws, label="switched", color="C0", linewidth=0.8)
    axes.plot(ta, wa, label="averaged", color="C3", linewidth=1.6)
    axes.set_xlabel("time [s]")
    axes.set_ylabel("speed [rad/s]")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best")
    return _finish(figure, title, path)
