"""diffdrive.plot: each figure's content (lines, labels, limits, title), the PNG, and
the hint when matplotlib is missing."""

from __future__ import annotations

import builtins
import importlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from diffdrive import plot  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def labels(figure: Any, axes_index: int = 0) -> list[str]:
    return [line.get_label() for line in figure.axes[axes_index].get_lines()]


def circle(n: int = 50) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi, n)
    return np.stack([np.cos(t), np.sin(t), t + np.pi / 2], axis=1)


def test_path_draws_the_path_headings_and_the_hand_point(tmp_path: Path) -> None:
    states = circle()
    out = tmp_path / "path.png"
    figure = plot.plot_path(states, hand_offset=0.1, reference=states[:, :2] * 1.1, path=out)
    assert labels(figure) == ["path", "hand point", "reference"]
    axes = figure.axes[0]
    hand = axes.get_lines()[1].get_xydata()
    expected = states[:, :2] + 0.1 * np.stack([np.cos(states[:, 2]), np.sin(states[:, 2])], axis=1)
    np.testing.assert_allclose(np.asarray(hand), expected)
    (arrows,) = axes.collections  # the heading quiver
    assert len(np.asarray(arrows.get_offsets())) == 12
    assert axes.get_xlabel() == "x [m]" and axes.get_ylabel() == "y [m]"
    assert figure.get_suptitle() == "Path"
    assert out.read_bytes()[:8] == PNG_MAGIC


def test_path_without_hand_point_or_markers() -> None:
    figure = plot.plot_path(circle(), heading_markers=0, title=None)
    assert labels(figure) == ["path"]
    assert not figure.axes[0].collections
    assert figure.get_suptitle() == ""


def test_time_series_puts_each_unit_on_its_own_axes(tmp_path: Path) -> None:
    times = np.linspace(0.0, 1.0, 11)
    states = np.column_stack([times, times**2, np.sin(times), 2 * times, 3 * times])
    inputs = np.ones((10, 2))
    figure = plot.plot_time_series(times, states, inputs, path=tmp_path / "ts.png")
    # 5 columns read as a coupled drive: m (x, y), rad (psi), rad/s (wheels); then V.
    # Without a model the inputs have no names or units (voltages or duty cycles?).
    assert [axes.get_ylabel() for axes in figure.axes] == [
        "state [m]", "state [rad]", "state [rad/s]", "input"
    ]
    assert labels(figure, 3) == ["input 0", "input 1"]
    assert labels(figure, 0) == ["$x$", "$y$"]
    assert labels(figure, 1) == [r"$\psi$"]
    assert labels(figure, 2) == [r"$\omega_r$", r"$\omega_l$"]
    np.testing.assert_allclose(np.asarray(figure.axes[1].get_lines()[0].get_ydata()), np.sin(times))
    assert all(line.get_drawstyle() == "steps-post" for line in figure.axes[-1].get_lines())
    assert figure.axes[-1].get_xlabel() == "time [s]"
    assert figure.get_suptitle() == "Time series"
    only_states = plot.plot_time_series(times, states[:, :2], state_labels=["a [m]", "b [m/s]"])
    assert [axes.get_ylabel() for axes in only_states.axes] == ["state [m]", "state [m/s]"]
    with pytest.raises(ValueError, match="inputs"):
        plot.plot_time_series(times, states, np.ones((5, 2)))
    with pytest.raises(ValueError, match="state_labels"):
        plot.plot_time_series(times, states, state_labels=["x"])


def test_time_series_takes_names_and_units_from_the_model() -> None:
    import diffdrive as dd

    times = np.linspace(0.0, 1.0, 11)
    figure = plot.plot_time_series(times, np.zeros((11, 3)), np.zeros((10, 2)), model=dd.Unicycle())
    assert [axes.get_ylabel() for axes in figure.axes] == [
        "state [m]", "state [rad]", "input [m/s]", "input [rad/s]"
    ]
    motor = plot.plot_time_series(times, np.zeros(11), np.zeros(10), model="DcMotor")
    assert [axes.get_ylabel() for axes in motor.axes] == ["state [rad/s]", "input [V]"]
    with pytest.raises(ValueError, match="3 states"):
        plot.plot_time_series(times, np.zeros((11, 2)), model=dd.Unicycle())
    with pytest.raises(ValueError, match="no state and input names"):
        plot.plot_time_series(times, np.zeros((11, 2)), model="Bicycle")


def test_the_signal_table_covers_every_model_with_dynamics() -> None:
    import diffdrive as dd

    models = [getattr(dd, name) for name in dd.__all__ if isinstance(getattr(getattr(dd, name), "STATE_SIZE", None), int)]
    assert len(models) >= 10
    for model in models:
        states, inputs = plot.SIGNALS[model.__name__]
        assert (len(states), len(inputs)) == (model.STATE_SIZE, model.INPUT_SIZE), model.__name__
        assert all(signal.unit for signal in states + inputs)
    # The table agrees with the names and units every model reports itself.
    from test_rollout import _rollable_models

    for instance, _, _ in _rollable_models():
        states, inputs = plot.SIGNALS[type(instance).__name__]
        assert tuple(s.name for s in states) == instance.state_names
        assert tuple(s.unit for s in states) == instance.state_units
        assert tuple(s.name for s in inputs) == instance.input_names
        assert tuple(s.unit for s in inputs) == instance.input_units
    # A user Model is drawn with the names and units it was given.
    user = dd.Model(lambda x, u: u, 2, 2, state_names=["p", "q"], state_units=["m", "m/s"])
    assert [s.label for s in plot.state_signals(user)] == ["$p$ [m]", "$q$ [m/s]"]
    assert [s.name for s in plot.input_signals(user)] == ["u0", "u1"]
    assert plot.state_signals(dd.Unicycle())[2].label == r"$\psi$ [rad]"
    assert [s.unit for s in plot.input_signals("CoupledDrive")] == ["V", "V"]


def test_ax_draws_into_the_callers_axes_and_returns_its_figure() -> None:
    from matplotlib.figure import Figure

    figure = Figure()
    left, right = figure.subplots(1, 2)
    returned = plot.plot_path(circle(), ax=right, title="ignored for the caller's figure")
    assert returned is figure
    assert labels(figure, 1) == ["path"] and labels(figure, 0) == []
    assert figure.get_suptitle() == ""
    two = Figure().subplots(2, 1)
    ts = np.linspace(0.0, 0.1, 11)
    assert plot.plot_pwm(ts, np.sin(ts), ts, np.sin(ts), ax=list(two)) is two[0].figure
    with pytest.raises(ValueError, match="2 axes"):
        plot.plot_pwm(ts, np.sin(ts), ts, np.sin(ts), ax=[left])
    # A figure (or subfigure) to add the panels to, e.g. plt.figure().
    container = Figure()
    assert plot.plot_energy(ts, np.ones(11), battery_energy=10.0, ax=container) is container
    assert [a.get_ylabel() for a in container.axes] == ["power [W]", "energy [J]", "state of charge [%]"]
    sub = Figure().subfigures(1, 2)[1]
    axes = sub.subplots()
    assert plot.plot_duty_cycles(ts, np.zeros(11), ax=axes) is sub.figure


@pytest.mark.parametrize(
    ("suffix", "magic"), [(".png", PNG_MAGIC), (".pdf", b"%PDF"), (".svg", b"<?xml")]
)
def test_the_file_format_follows_the_extension(tmp_path: Path, suffix: str, magic: bytes) -> None:
    out = tmp_path / f"path{suffix}"
    plot.plot_path(circle(), path=out)
    assert out.read_bytes().startswith(magic)


def test_size_and_dpi_are_arguments(tmp_path: Path) -> None:
    out = tmp_path / "small.png"
    figure = plot.plot_step_response([0, 1], [0, 1], [0, 1], [0, 1], figsize=(4.0, 3.0), dpi=50, path=out)
    assert tuple(figure.get_size_inches()) == (4.0, 3.0) and figure.dpi == 50
    data = out.read_bytes()
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (200, 150)


def test_step_response_shows_measurement_and_fit(tmp_path: Path) -> None:
    t = np.linspace(0.0, 0.3, 31)
    fitted = 5.0 * (1.0 - np.exp(-t / 0.05))
    figure = plot.plot_step_response(t, fitted + 0.01, t, fitted, path=tmp_path / "s.png")
    measured, fit = figure.axes[0].get_lines()
    assert (measured.get_label(), fit.get_label()) == ("measured", "fitted")
    assert measured.get_linestyle() == "None" and measured.get_marker() == "."
    np.testing.assert_allclose(np.asarray(fit.get_ydata()), fitted)
    assert figure.axes[0].get_ylabel() == "speed [rad/s]"
    assert figure.get_suptitle() == "Motor step response"
    with pytest.raises(ValueError, match="speeds"):
        plot.plot_step_response(t, fitted[:-1], t, fitted)


def test_duty_cycles_are_drawn_against_the_limits(tmp_path: Path) -> None:
    times = np.linspace(0.0, 1.0, 21)
    duties = np.column_stack([80 * np.sin(times), -50 * np.ones_like(times)])
    figure = plot.plot_duty_cycles(times, duties[:-1], path=tmp_path / "d.png")
    lines = figure.axes[0].get_lines()
    assert [line.get_label() for line in lines[:2]] == ["right", "left"]
    limits = sorted(float(np.asarray(line.get_ydata())[0]) for line in lines[2:])
    assert limits == [-100.0, 100.0]
    assert all(np.ptp(np.asarray(line.get_ydata())) == 0 for line in lines[2:])
    legend_box = figure.axes[0].get_legend()
    assert legend_box is not None
    legend = [text.get_text() for text in legend_box.get_texts()]
    assert legend == ["right", "left", "±100 % limit"]
    low, high = figure.axes[0].get_ylim()
    assert low < -100 and high > 100
    assert figure.axes[0].get_ylabel() == "duty cycle [%]"
    assert figure.get_suptitle() == "Duty cycles"
    single = plot.plot_duty_cycles(times, duties[:, 0])
    assert labels(single)[0] == "duty"


def test_the_duty_legend_leaves_the_limit_lines_visible() -> None:
    times = np.linspace(0.0, 1.0, 21)
    figure = plot.plot_duty_cycles(times, np.column_stack([100 * np.ones(21), -100 * np.ones(21)]))
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    renderer = FigureCanvasAgg(figure).get_renderer()
    figure.draw(renderer)
    axes = figure.axes[0]
    legend = axes.get_legend()
    assert legend is not None
    box, area = legend.get_window_extent(renderer), axes.get_window_extent(renderer)
    assert box.x0 >= area.x1  # beside the data area, not over it


def test_energy_shows_power_energy_and_state_of_charge(tmp_path: Path) -> None:
    times = np.linspace(0.0, 10.0, 101)
    power = np.column_stack([np.full(101, 2.0), np.where(times < 5, 1.0, -0.5)])
    figure = plot.plot_energy(times, power, battery_energy=1000.0, reference_power=2.5, path=tmp_path / "e.svg")
    assert [a.get_ylabel() for a in figure.axes] == ["power [W]", "energy [J]", "state of charge [%]"]
    assert labels(figure, 0) == ["right", "left", "total", "reference"]
    drawn = np.asarray(figure.axes[1].get_lines()[0].get_ydata())
    # Only positive total power is drawn from the battery: 3 W for 5 s, then 1.5 W.
    total = power.sum(axis=1)
    expected = np.concatenate([[0.0], np.cumsum(0.5 * (total[1:] + total[:-1]) * np.diff(times))])
    np.testing.assert_allclose(drawn, expected)
    # By hand: 3 W up to t = 4.9 s, the trapezoid across the switch, then 1.5 W.
    assert drawn[-1] == pytest.approx(3.0 * 4.9 + 0.5 * (3.0 + 1.5) * 0.1 + 1.5 * 5.0, rel=1e-12)
    charge = np.asarray(figure.axes[2].get_lines()[0].get_ydata())
    np.testing.assert_allclose(charge, 100.0 * (1.0 - expected / 1000.0))
    only_two = plot.plot_energy(times, power[:, 0])
    assert len(only_two.axes) == 2 and labels(only_two, 0) == ["power"]
    with pytest.raises(ValueError, match="battery_energy"):
        plot.plot_energy(times, power, battery_energy=0.0)


def test_pwm_shows_switched_and_averaged_and_their_difference(tmp_path: Path) -> None:
    ts = np.linspace(0.0, 0.1, 201)
    ta = np.linspace(0.0, 0.1, 11)
    switched = np.sin(ts) + 0.01 * np.sign(np.sin(400 * ts))
    out = tmp_path / "pwm.png"
    figure = plot.plot_pwm(ts, switched, ta, np.sin(ta), title="T2 = 1 ms", path=out)
    assert labels(figure) == ["switched", "averaged"]
    assert len(np.asarray(figure.axes[0].get_lines()[0].get_xdata())) == 201
    # The lower panel: switched minus the averaged curve interpolated at ts.
    (difference, _zero) = figure.axes[1].get_lines()
    assert difference.get_label() == "switched − averaged"
    np.testing.assert_allclose(np.asarray(difference.get_ydata()), switched - np.interp(ts, ta, np.sin(ta)))
    assert figure.axes[1].get_ylabel() == "difference [rad/s]"
    assert figure.get_suptitle() == "T2 = 1 ms"
    assert out.stat().st_size > 1000 and out.read_bytes()[:8] == PNG_MAGIC


def test_missing_matplotlib_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def no_matplotlib(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    module = importlib.reload(plot)
    with pytest.raises(ImportError, match=r"diffdrive\[plot\]"):
        module.plot_path(circle())
