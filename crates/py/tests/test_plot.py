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


def test_time_series_has_one_line_per_column_and_step_inputs(tmp_path: Path) -> None:
    times = np.linspace(0.0, 1.0, 11)
    states = np.column_stack([times, times**2, np.sin(times), 2 * times, 3 * times])
    inputs = np.ones((10, 2))
    figure = plot.plot_time_series(
        times, states, inputs, input_labels=["e_r", "e_l"], path=tmp_path / "ts.png"
    )
    assert len(figure.axes) == 2
    assert labels(figure, 0) == ["x", "y", "psi", "omega_r", "omega_l"]
    assert labels(figure, 1) == ["e_r", "e_l"]
    assert all(line.get_drawstyle() == "steps-post" for line in figure.axes[1].get_lines())
    assert figure.axes[1].get_xlabel() == "time [s]"
    assert figure.get_suptitle() == "Time series"
    only_states = plot.plot_time_series(times, states[:, :2], state_labels=["a", "b"])
    assert len(only_states.axes) == 1 and labels(only_states) == ["a", "b"]
    with pytest.raises(ValueError, match="inputs"):
        plot.plot_time_series(times, states, np.ones((5, 2)))
    with pytest.raises(ValueError, match="state_labels"):
        plot.plot_time_series(times, states, state_labels=["x"])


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


def test_pwm_shows_switched_and_averaged(tmp_path: Path) -> None:
    ts = np.linspace(0.0, 0.1, 201)
    ta = np.linspace(0.0, 0.1, 11)
    out = tmp_path / "pwm.png"
    figure = plot.plot_pwm(ts, np.sin(ts), ta, np.sin(ta), title="T2 = 1 ms", path=out)
    assert labels(figure) == ["switched", "averaged"]
    assert len(np.asarray(figure.axes[0].get_lines()[0].get_xdata())) == 201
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
