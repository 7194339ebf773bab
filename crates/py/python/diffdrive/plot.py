"""Plots of diffdrive results (optional extra: ``pip install diffdrive[plot]``).

Each function takes NumPy arrays (any array-like) and follows matplotlib's
conventions:

- ``ax=`` draws into your own axes (one :class:`~matplotlib.axes.Axes`, or a sequence
  of them for the functions that draw several panels; these also take a figure or
  subfigure, e.g. ``plt.figure()``, and add their panels to it); without it a new
  :class:`~matplotlib.figure.Figure` of ``figsize`` (inches) and ``dpi`` is made;
- the return value is that figure (``ax.figure`` when you passed ``ax``), so
  ``fig.savefig(...)`` and ``fig.axes`` work either way;
- ``path=`` saves the figure through ``Figure.savefig``, which picks the file format
  from the extension (``.png``, ``.pdf``, ``.svg``, ...); ``dpi`` applies to raster
  formats;
- axis labels carry units, taken from the state and input names of the model
  (:data:`SIGNALS`, :func:`state_signals`, :func:`input_signals`), and quantities
  of different units never share an axis.

New figures are built with matplotlib's object-oriented API and never touch
``pyplot``'s global state, so they work headless (Agg) and in notebooks alike; to see
them in a ``pyplot`` window, pass ``ax=`` from ``plt.subplots()``.

- :func:`plot_path` — the x-y path with heading markers and the hand point (notes §6, §8)
- :func:`plot_time_series` — states and inputs against time, one panel per unit
- :func:`plot_step_response` — a motor step response and its fitted curve (notes §2)
- :func:`plot_duty_cycles` — duty cycles against their ±100 % limits (notes §3, §9)
- :func:`plot_energy` — electrical power, energy drawn and the battery's state of
  charge along a trajectory (notes §4)
- :func:`plot_pwm` — the switched PWM response against the averaged one, with the
  difference (the ripple) in its own panel (notes §3)

Units are SI (m, rad, rad/s, V, s); duty cycles are in percent.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

__all__ = [
    "DUTY_LIMIT",
    "SIGNALS",
    "Signal",
    "input_signals",
    "plot_duty_cycles",
    "plot_energy",
    "plot_path",
    "plot_pwm",
    "plot_step_response",
    "plot_time_series",
    "state_signals",
]

#: Largest duty-cycle magnitude, percent (notes §3: ``-100 <= d <= 100``).
DUTY_LIMIT = 100.0

_INSTALL_HINT = (
    "diffdrive.plot needs matplotlib, which is an optional extra: "
    "pip install 'diffdrive[plot]' (or pip install matplotlib)"
)

Array = NDArray[np.float64]


class Signal(NamedTuple):
    """One state or input of a model: its name (as in the docstrings), the symbol
    drawn in labels (matplotlib mathtext) and its SI unit."""

    name: str
    symbol: str
    unit: str

    @property
    def label(self) -> str:
        """``"symbol [unit]"``, the axis and legend label."""
        return f"{self.symbol} [{self.unit}]"


_X, _Y, _PSI = Signal("x", "$x$", "m"), Signal("y", "$y$", "m"), Signal("psi", r"$\psi$", "rad")
_POSE = (_X, _Y, _PSI)
_WHEELS = (Signal("omega_r", r"$\omega_r$", "rad/s"), Signal("omega_l", r"$\omega_l$", "rad/s"))
_OMEGA = (Signal("omega", r"$\omega$", "rad/s"),)
_BODY = (Signal("v", "$v$", "m/s"), Signal("omega", r"$\omega$", "rad/s"))

#: State and input signals of every model class with dynamics, by class name: the
#: one place the plots take names and units from. ``(states, inputs)``.
SIGNALS: dict[str, tuple[tuple[Signal, ...], tuple[Signal, ...]]] = {
    "Unicycle": (_POSE, _BODY),
    "ConstrainedUnicycle": (_POSE, _BODY),
    "HandPointUnicycle": (_POSE, (Signal("u_1", "$u_1$", "m/s"), Signal("u_2", "$u_2$", "m/s"))),
    "UavEmulator": (_POSE, (Signal("omega", r"$\omega$", "rad/s"),)),
    "CoupledDrive": (_POSE + _WHEELS, (Signal("e_r", "$e_r$", "V"), Signal("e_l", "$e_l$", "V"))),
    "PwmCoupledDrive": (_POSE + _WHEELS, (Signal("d_r", "$d_r$", "%"), Signal("d_l", "$d_l$", "%"))),
    "DcMotor": (_OMEGA, (Signal("e", "$e$", "V"),)),
    "FirstOrderMotor": (_OMEGA, (Signal("e", "$e$", "V"),)),
    "CurrentDrivenMotor": (_OMEGA, (Signal("i", "$i$", "A"),)),
    "PwmMotor": (_OMEGA, (Signal("d", "$d$", "%"),)),
    "MasterSlaveDrive": (
        (Signal("s", "$s$", "m"), Signal("omega_r", r"$\omega_r$", "rad/s")),
        (Signal("e_r", "$e_r$", "V"),),
    ),
    "WheelKinematics": (_POSE, _WHEELS),
    "InductiveMotor": ((Signal("i", "$i$", "A"),) + _OMEGA, (Signal("e", "$e$", "V"),)),
    "BatteryPwmDrive": (
        _POSE + _WHEELS + (Signal("soc", "$s$", "1"),),
        (Signal("d_r", "$d_r$", "%"), Signal("d_l", "$d_l$", "%")),
    ),
}

# Without a model, the state columns are read by count: 3 a pose, 5 a coupled drive.
_DEFAULT_STATES = {3: "Unicycle", 5: "CoupledDrive", 1: "DcMotor"}


def _model_name(model: object | str) -> str:
    name = model if isinstance(model, str) else type(model).__name__
    if name not in SIGNALS:
        raise ValueError(f"`model` {name!r} has no state and input names; known: {', '.join(SIGNALS)}")
    return name


def _described(names: Sequence[str], units: Sequence[str]) -> tuple[Signal, ...]:
    """Signals from a model's own ``state_names``/``state_units`` (a user ``Model``)."""
    return tuple(Signal(n, f"${n}$" if n.replace("_", "").isalnum() else n, u or "1") for n, u in zip(names, units))


def _metadata(model: object | str | None, kind: str) -> tuple[Signal, ...] | None:
    """The signals of a model instance not in :data:`SIGNALS` that names its own
    states and inputs (``diffdrive.Model``), else ``None``."""
    if model is None or isinstance(model, str) or type(model).__name__ in SIGNALS:
        return None
    names, units = getattr(model, f"{kind}_names", None), getattr(model, f"{kind}_units", None)
    if names is None or units is None:
        return None
    return _described(names, units)


def state_signals(model: object | str) -> tuple[Signal, ...]:
    """The state signals (name, symbol, unit) of a model instance or class name; a
    user ``Model``'s from its ``state_names`` and ``state_units``."""
    own = _metadata(model, "state")
    return own if own is not None else SIGNALS[_model_name(model)][0]


def input_signals(model: object | str) -> tuple[Signal, ...]:
    """The input signals (name, symbol, unit) of a model instance or class name; a
    user ``Model``'s from its ``input_names`` and ``input_units``."""
    own = _metadata(model, "input")
    return own if own is not None else SIGNALS[_model_name(model)][1]


def _figure_class() -> type[Figure]:
    try:
        from matplotlib.figure import Figure
    except ImportError as error:
        raise ImportError(_INSTALL_HINT) from error
    return Figure


def _axes(
    ax: Axes | Sequence[Axes] | Figure | SubFigure | None,
    rows: int,
    figsize: tuple[float, float] | None,
    dpi: float | None,
    *,
    sharex: bool = True,
    height_ratios: Sequence[float] | None = None,
) -> tuple[Figure, list[Axes], bool]:
    """The figure and ``rows`` axes to draw into: the caller's, or new stacked ones.
    The flag says whether the figure is new (then this module lays it out)."""
    figure_class = _figure_class()
    if ax is not None and hasattr(ax, "add_subplot"):  # a figure or subfigure to fill
        container: Any = ax
        grid = container.subplots(
            rows, 1, sharex=sharex and rows > 1, squeeze=False, height_ratios=height_ratios
        )
        return container.figure, list(grid[:, 0]), False
    if ax is not None:
        axes = [ax] if not isinstance(ax, Sequence) else list(ax)
        if len(axes) != rows:
            raise ValueError(f"`ax` must be {rows} axes for this plot, got {len(axes)}")
        owner = axes[0].get_figure()
        if owner is None:  # pragma: no cover - axes always belong to a figure
            raise ValueError("`ax` is not part of a figure")
        # A subfigure's root figure is the one to save.
        root: Figure = owner.figure
        return root, axes, False
    figure = figure_class(figsize=figsize, dpi=dpi)
    grid = figure.subplots(
        rows, 1, sharex=sharex and rows > 1, squeeze=False, height_ratios=height_ratios
    )
    return figure, list(grid[:, 0]), True


def _finish(
    figure: Figure,
    new: bool,
    title: str | None,
    path: str | os.PathLike[str] | None,
    dpi: float | None,
) -> Figure:
    if new:
        if title:
            figure.suptitle(title)
        figure.set_layout_engine("constrained")
    if path is not None:
        # The format comes from the extension, as in matplotlib.
        figure.savefig(os.fspath(path), dpi="figure" if dpi is None else dpi)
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


def _same_length(name: str, values: Array, other: str, expected: int) -> None:
    if len(values) != expected:
        raise ValueError(f"`{name}` has {len(values)} samples, `{other}` has {expected}")


def _signals(
    kind: str,
    given: Sequence[str | Signal] | None,
    model_signals: Sequence[Signal] | None,
    count: int,
) -> list[Signal]:
    """One signal per column: the caller's labels, else the model's, else generic."""
    if given is not None:
        if len(given) != count:
            raise ValueError(f"`{kind}_labels` has {len(given)} labels for {count} columns")
        out = []
        for label in given:
            if isinstance(label, Signal):
                out.append(label)
            else:
                # "name [unit]" keeps its unit; a bare name gets none.
                text = str(label)
                unit = text[text.rfind("[") + 1 : -1] if text.endswith("]") and "[" in text else ""
                symbol = text[: text.rfind("[")].strip() if unit else text
                out.append(Signal(symbol, symbol, unit))
        return out
    if model_signals is not None:
        if len(model_signals) != count:
            raise ValueError(f"the model has {len(model_signals)} {kind}s, the array has {count} columns")
        return list(model_signals)
    return [Signal(f"{kind} {i}", f"{kind} {i}", "") for i in range(count)]


def _group_by_unit(signals: Sequence[Signal]) -> list[tuple[str, list[int]]]:
    groups: dict[str, list[int]] = {}
    for index, signal in enumerate(signals):
        groups.setdefault(signal.unit, []).append(index)
    return list(groups.items())


def _legend_label(signal: Signal) -> str:
    return signal.symbol


def plot_path(
    states: ArrayLike,
    hand_offset: float | None = None,
    *,
    reference: ArrayLike | None = None,
    heading_markers: int = 12,
    title: str | None = "Path",
    ax: Axes | None = None,
    figsize: tuple[float, float] | None = (6.0, 5.0),
    dpi: float | None = 120,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """The robot's x-y path (notes §6) with arrows showing the heading ψ.

    Args:
        states: shape (n, >= 3), columns ``(x, y, psi, ...)`` in m, m, rad (a
            rollout's state trajectory for one robot).
        hand_offset: the hand point's offset ``L`` (m, notes §8); when given, the
            hand point ``(x, y) + L (cos psi, sin psi)`` is drawn too.
        reference: optional reference path, shape (m, 2) in m, e.g. the hand point's
            desired trajectory.
        heading_markers: number of heading arrows along the path (0 for none).
        title: figure title (``None`` for none); only for a new figure.
        ax: axes to draw into; a new figure when omitted.
        figsize: size of a new figure, inches (width, height).
        dpi: resolution of a new figure and of a saved raster file, dots per inch.
        path: where to save the figure; the format follows the extension.

    Returns:
        The figure. Its axes has equal aspect, x and y in m, and lines labelled
        ``"path"``, ``"hand point"`` and ``"reference"`` as drawn.
    """
    x = _matrix("states", states, min_columns=3)
    figure, (axes,), new = _axes(ax, 1, figsize, dpi)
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
    return _finish(figure, new, title, path, dpi)


def plot_time_series(
    times: ArrayLike,
    states: ArrayLike,
    inputs: ArrayLike | None = None,
    *,
    model: object | str | None = None,
    state_labels: Sequence[str | Signal] | None = None,
    input_labels: Sequence[str | Signal] | None = None,
    title: str | None = "Time series",
    ax: Sequence[Axes] | Figure | SubFigure | None = None,
    figsize: tuple[float, float] | None = None,
    dpi: float | None = 120,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """States and inputs against time, one panel per unit (states first).

    Args:
        times: shape (n,), s.
        states: shape (n, k) (or (n,)), one line per column.
        inputs: shape (n - 1, j) held over each step (zero-order hold, as a rollout
            returns them; drawn as steps) or (n, j); omitted for states only.
        model: the model (instance or class name) whose state and input names and
            units label the lines and axes (:data:`SIGNALS`); without it, 3 state
            columns are read as a unicycle's ``(x, y, psi)`` and 5 as a coupled
            drive's ``(x, y, psi, omega_r, omega_l)``.
        state_labels: one label per state column, overriding the model's; a label
            ``"name [unit]"`` (or a :class:`Signal`) gives its unit.
        input_labels: one label per input column, likewise.
        title: figure title (only for a new figure).
        ax: a sequence of axes to draw into, one per panel (one per distinct state
            unit, then one per distinct input unit), or a figure or subfigure to add
            them to; new ones when omitted.
        figsize: size of a new figure, inches; default 7 wide, 1.8 per panel.
        dpi: resolution of a new figure and of a saved raster file.
        path: where to save the figure; the format follows the extension.

    Returns:
        The figure. Each panel's y label is its unit and each line is labelled with
        its signal's symbol.
    """
    t = _vector("times", times)
    x = _matrix("states", states)
    _same_length("states", x, "times", len(t))
    own = _metadata(model, "state")
    name = None if own is not None else (_model_name(model) if model is not None else _DEFAULT_STATES.get(x.shape[1]))
    model_states = own if own is not None else (SIGNALS[name][0] if name else None)
    state_sig = _signals("state", state_labels, model_states, x.shape[1])
    panels: list[tuple[str, list[int], str]] = [(unit, cols, "state") for unit, cols in _group_by_unit(state_sig)]
    u: Array | None = None
    input_sig: list[Signal] = []
    if inputs is not None:
        u = _matrix("inputs", inputs)
        if len(u) not in (len(t), len(t) - 1):
            raise ValueError(
                f"`inputs` has {len(u)} samples, expected {len(t) - 1} (one per step) "
                f"or {len(t)}"
            )
        own_inputs = _metadata(model, "input")
        model_inputs = own_inputs if own_inputs is not None else (SIGNALS[name][1] if (name and model is not None) else None)
        input_sig = _signals("input", input_labels, model_inputs, u.shape[1])
        panels += [(unit, cols, "input") for unit, cols in _group_by_unit(input_sig)]
    size = figsize if figsize is not None else (7.0, 1.2 + 1.8 * len(panels))
    figure, axes, new = _axes(ax, len(panels), size, dpi)
    for panel, (unit, columns, kind) in zip(axes, panels):
        for column in columns:
            if kind == "state":
                panel.plot(t, x[:, column], label=_legend_label(state_sig[column]))
            else:
                assert u is not None
                panel.plot(t[: len(u)], u[:, column], label=_legend_label(input_sig[column]), drawstyle="steps-post")
        panel.set_ylabel(f"{kind} [{unit}]" if unit else kind)
        panel.legend(loc="best")
        panel.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return _finish(figure, new, title, path, dpi)


def plot_step_response(
    times: ArrayLike,
    speeds: ArrayLike,
    fitted_times: ArrayLike,
    fitted_speeds: ArrayLike,
    *,
    title: str | None = "Motor step response",
    ax: Axes | None = None,
    figsize: tuple[float, float] | None = (6.5, 4.0),
    dpi: float | None = 120,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """A measured motor step response (markers) with the fitted first-order curve
    ``omega(t)`` of notes §2, eq. (8).

    Args:
        times, speeds: the measurement, s and rad/s, equal lengths.
        fitted_times, fitted_speeds: the fitted model's response, s and rad/s.
        title: figure title (only for a new figure).
        ax: axes to draw into; a new figure when omitted.
        figsize: size of a new figure, inches.
        dpi: resolution of a new figure and of a saved raster file.
        path: where to save the figure; the format follows the extension.

    Returns:
        The figure, with lines labelled ``"measured"`` and ``"fitted"``.
    """
    t = _vector("times", times)
    w = _vector("speeds", speeds)
    _same_length("speeds", w, "times", len(t))
    tf = _vector("fitted_times", fitted_times)
    wf = _vector("fitted_speeds", fitted_speeds)
    _same_length("fitted_speeds", wf, "fitted_times", len(tf))
    figure, (axes,), new = _axes(ax, 1, figsize, dpi)
    axes.plot(t, w, label="measured", linestyle="none", marker=".", markersize=3, color="C0")
    axes.plot(tf, wf, label="fitted", color="C3")
    axes.set_xlabel("time [s]")
    axes.set_ylabel("speed [rad/s]")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best")
    return _finish(figure, new, title, path, dpi)


def plot_duty_cycles(
    times: ArrayLike,
    duties: ArrayLike,
    *,
    labels: Sequence[str] | None = None,
    title: str | None = "Duty cycles",
    ax: Axes | None = None,
    figsize: tuple[float, float] | None = (6.5, 4.0),
    dpi: float | None = 120,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """Duty cycles (percent) against time, with the ±100 % limits of notes §3.

    The legend sits outside the data area, to the right, so that it never covers
    the limit lines.

    Args:
        times: shape (n,), s.
        duties: shape (n,) or (n, k) (or one row fewer than ``times``, held over each
            step); drawn as steps.
        labels: one per column; default ``"right"``, ``"left"`` for two columns.
        title: figure title (only for a new figure).
        ax: axes to draw into; a new figure when omitted.
        figsize: size of a new figure, inches.
        dpi: resolution of a new figure and of a saved raster file.
        path: where to save the figure; the format follows the extension.

    Returns:
        The figure, with one line per duty column, then the two limit lines at ±100
        (the first labelled ``"±100 % limit"``).
    """
    t = _vector("times", times)
    d = _matrix("duties", duties)
    if len(d) not in (len(t), len(t) - 1):
        raise ValueError(f"`duties` has {len(d)} samples, `times` has {len(t)}")
    default = ["right", "left"] if d.shape[1] == 2 else ["duty"] if d.shape[1] == 1 else None
    names = [s.name for s in _signals("duty", labels, None, d.shape[1])] if labels is not None or default is None else default
    figure, (axes,), new = _axes(ax, 1, figsize, dpi)
    for column, label in enumerate(names):
        axes.plot(t[: len(d)], d[:, column], label=label, drawstyle="steps-post")
    axes.axhline(DUTY_LIMIT, color="k", linestyle="--", linewidth=1.0, label="±100 % limit")
    axes.axhline(-DUTY_LIMIT, color="k", linestyle="--", linewidth=1.0)
    axes.set_ylim(-1.1 * DUTY_LIMIT, 1.1 * DUTY_LIMIT)
    axes.set_xlabel("time [s]")
    axes.set_ylabel("duty cycle [%]")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return _finish(figure, new, title, path, dpi)


def plot_pwm(
    times_switched: ArrayLike,
    speed_switched: ArrayLike,
    times_avg: ArrayLike,
    speed_avg: ArrayLike,
    *,
    title: str | None = "PWM: switched vs averaged",
    ax: Sequence[Axes] | Figure | SubFigure | None = None,
    figsize: tuple[float, float] | None = (7.0, 5.5),
    dpi: float | None = 120,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """The motor speed under the switched PWM waveform against the averaged model
    (notes §3, Fig. 4, 6, 7), and their difference.

    The two speeds lie within a fraction of a rad/s of each other, so on the scale of
    the response they overlap; the lower panel draws the difference ``switched −
    averaged`` (the averaged response interpolated at the switched samples), where
    the ripple is visible.

    Args:
        times_switched, speed_switched: the switched response, s and rad/s (e.g.
            sampled at every switching instant).
        times_avg, speed_avg: the averaged response, s and rad/s; ``times_avg``
            increasing.
        title: figure title (only for a new figure).
        ax: two axes to draw into (speeds, difference), or a figure or subfigure
            to add them to; new ones when omitted.
        figsize: size of a new figure, inches.
        dpi: resolution of a new figure and of a saved raster file.
        path: where to save the figure; the format follows the extension.

    Returns:
        The figure, the upper axes with lines labelled ``"switched"`` and
        ``"averaged"``, the lower one with ``"switched − averaged"``.
    """
    ts = _vector("times_switched", times_switched)
    ws = _vector("speed_switched", speed_switched)
    _same_length("speed_switched", ws, "times_switched", len(ts))
    ta = _vector("times_avg", times_avg)
    wa = _vector("speed_avg", speed_avg)
    _same_length("speed_avg", wa, "times_avg", len(ta))
    figure, (top, bottom), new = _axes(ax, 2, figsize, dpi, height_ratios=(2.0, 1.0))
    top.plot(ts, ws, label="switched", color="C0", linewidth=0.8)
    top.plot(ta, wa, label="averaged", color="C3", linewidth=1.6, linestyle="--")
    top.set_ylabel("speed [rad/s]")
    top.grid(True, alpha=0.3)
    top.legend(loc="best")
    difference = ws - np.interp(ts, ta, wa)
    bottom.plot(ts, difference, label="switched − averaged", color="C0", linewidth=0.8)
    bottom.axhline(0.0, color="0.4", linewidth=0.8)
    bottom.set_ylabel("difference [rad/s]")
    bottom.set_xlabel("time [s]")
    bottom.grid(True, alpha=0.3)
    bottom.legend(loc="best")
    return _finish(figure, new, title, path, dpi)


def plot_energy(
    times: ArrayLike,
    power: ArrayLike,
    *,
    labels: Sequence[str] | None = None,
    battery_energy: float | None = None,
    reference_power: float | None = None,
    reference_label: str = "reference",
    title: str | None = "Energy",
    ax: Sequence[Axes] | Figure | SubFigure | None = None,
    figsize: tuple[float, float] | None = (7.0, 6.5),
    dpi: float | None = 120,
    path: str | os.PathLike[str] | None = None,
) -> Figure:
    """Electrical power, the energy drawn and the battery's state of charge along a
    trajectory (notes §4, with the motor model of §2).

    Args:
        times: shape (n,), s, increasing.
        power: shape (n,) or (n, k), W: one column per consumer (e.g. the right and
            left motors, from :func:`diffdrive.wheel_power`); their sum is drawn too
            when k > 1. Negative power (regeneration) is drawn as it is, but only
            the positive part is *drawn* from the battery.
        labels: one per power column; default ``"right"``, ``"left"`` for two.
        battery_energy: the battery's energy, J (``Battery.energy_joules``); when
            given, a third panel shows the state of charge ``1 − E_drawn / E``, %.
        reference_power: a constant power (W) to compare with, e.g. the notes'
            ``μ m g v``; drawn dashed in the power panel, its energy in the second.
        reference_label: the legend label of the reference.
        title: figure title (only for a new figure).
        ax: axes to draw into, two (power, energy) or three (with the state of
            charge), or a figure or subfigure to add them to; new ones when omitted.
        figsize: size of a new figure, inches.
        dpi: resolution of a new figure and of a saved raster file.
        path: where to save the figure; the format follows the extension.

    Returns:
        The figure, with power [W], energy [J] and, with ``battery_energy``, state of
        charge [%] panels sharing the time axis.
    """
    t = _vector("times", times)
    p = _matrix("power", power)
    _same_length("power", p, "times", len(t))
    if battery_energy is not None and not battery_energy > 0:
        raise ValueError(f"`battery_energy` must be > 0 J, got {battery_energy}")
    default = ["right", "left"] if p.shape[1] == 2 else [f"consumer {i}" for i in range(p.shape[1])]
    if labels is not None and len(labels) != p.shape[1]:
        raise ValueError(f"`labels` has {len(labels)} labels for {p.shape[1]} columns")
    names = list(labels) if labels is not None else (["power"] if p.shape[1] == 1 else default)
    total = p.sum(axis=1)
    drawn = np.maximum(total, 0.0)
    dt = np.diff(t)
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (drawn[1:] + drawn[:-1]) * dt)])
    rows = 3 if battery_energy is not None else 2
    figure, axes, new = _axes(ax, rows, figsize, dpi)
    # Distinct dashes, so that equal columns (two identical motors) stay visible.
    dashes = ["-", (0, (5, 3)), ":", "-."]
    for column, label in enumerate(names):
        axes[0].plot(t, p[:, column], label=label, linewidth=1.2, linestyle=dashes[column % len(dashes)])
    if p.shape[1] > 1:
        axes[0].plot(t, total, label="total", color="k", linewidth=1.4)
    if reference_power is not None:
        axes[0].axhline(reference_power, color="C3", linestyle="--", linewidth=1.0, label=reference_label)
    axes[0].set_ylabel("power [W]")
    axes[1].plot(t, energy, label="drawn", color="k")
    if reference_power is not None:
        axes[1].plot(t, reference_power * (t - t[0]), label=reference_label, color="C3", linestyle="--")
    axes[1].set_ylabel("energy [J]")
    if battery_energy is not None:
        axes[2].plot(t, 100.0 * (1.0 - energy / battery_energy), label="state of charge", color="C2")
        axes[2].set_ylabel("state of charge [%]")
        axes[2].ticklabel_format(axis="y", useOffset=False)
    for panel in axes:
        panel.grid(True, alpha=0.3)
        panel.legend(loc="best")
    axes[-1].set_xlabel("time [s]")
    return _finish(figure, new, title, path, dpi)
