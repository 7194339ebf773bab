"""`python -m diffdrive demo`: runs into a folder, writes valid PNGs, and its numbers
agree with closed forms (the identified motor with the truth, the master-slave
radius with b(1 + α)/(1 − α), the battery life with the notes' 2.55 h)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from diffdrive import demo

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> demo.DemoResult:
    pytest.importorskip("matplotlib")
    return demo.run_demo(tmp_path_factory.mktemp("demo"))


def test_the_demo_writes_every_png(result: demo.DemoResult) -> None:
    assert result.out_dir is not None
    assert [p.name for p in result.pngs] == list(demo.PNG_NAMES)
    for png in result.pngs:
        data = png.read_bytes()
        assert data.startswith(PNG_MAGIC), png
        # IHDR: a real image of sensible size.
        width = int.from_bytes(data[16:20], "big")
        height = int.from_bytes(data[20:24], "big")
        assert 200 < width < 4000 and 200 < height < 4000, (png, width, height)


def test_identified_motor_is_within_5_percent(result: demo.DemoResult) -> None:
    v = result.values
    for name in ("k1", "k2", "time_constant", "dc_gain"):
        assert v[name] == pytest.approx(v[f"{name}_true"], rel=0.05), name
    assert abs(v["k1"] - v["k1_true"]) < 4 * v["k1_se"]


def test_tracking_error_is_small_at_the_end(result: demo.DemoResult) -> None:
    v = result.values
    assert v["tracking_initial_error"] > 0.1
    assert v["tracking_final_error"] < 2e-3


def test_master_slave_radius_is_the_closed_form(result: demo.DemoResult) -> None:
    v = result.values
    half_track, ratio = demo.HALF_TRACK, 1.0 / 3.0
    closed_form = half_track * (1 + ratio) / (1 - ratio)
    assert v["master_slave_closed_form"] == pytest.approx(closed_form, rel=1e-15)
    assert abs(v["master_slave_radius"] - closed_form) < 1e-6
    assert abs(v["master_slave_fitted_radius"] - closed_form) < 1e-6
    assert v["master_slave_model_radius"] == pytest.approx(closed_form, rel=1e-12)


def test_pwm_uav_and_energy_figures(result: demo.DemoResult) -> None:
    v = result.values
    # T2 = T1/8 misses the bound; the searched T2 is shorter and meets it.
    assert v["pwm_best_error"] <= v["pwm_bound"] < v["pwm_max_error"]
    assert v["pwm_best_period"] < 0.02 / 8
    assert 0.0 < v["pwm_ripple"] < v["pwm_max_error"]
    assert v["uav_speed"] / v["uav_radius"] < v["uav_max_turn_rate"]
    assert v["uav_final_distance_error"] < 1e-3 * v["uav_radius"]
    assert v["uav_max_duty"] <= 100.0
    assert round(v["energy_notes_hours"], 2) == 2.55
    assert v["energy_rolling_hours"] == pytest.approx(v["energy_notes_hours"], rel=1e-9)
    assert v["energy_electrical_hours"] < v["energy_notes_hours"]
    assert v["energy_varying_electrical_hours"] != pytest.approx(v["energy_electrical_hours"], rel=0.01)


def test_summary_table_lists_every_part(result: demo.DemoResult) -> None:
    text = demo.format_summary(result)
    for part in ("motor", "pwm", "hand point", "master-slave", "uav", "energy"):
        assert f"\n{part} " in text
    assert "illustrative" in text


def test_without_matplotlib_the_pngs_are_skipped_with_a_message(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(demo, "matplotlib_available", lambda: False)
    out = demo.run_demo(tmp_path / "none")
    assert out.pngs == () and not (tmp_path / "none").exists()
    assert "matplotlib" in out.plot_message and "diffdrive[plot]" in out.plot_message
    assert out.values["master_slave_radius"] > 0


def test_command_line(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    help_text = subprocess.run(
        [sys.executable, "-m", "diffdrive", "--help"], capture_output=True, text=True, check=True
    ).stdout
    assert "demo" in help_text and "version" in help_text
    version = subprocess.run(
        [sys.executable, "-m", "diffdrive", "version"], capture_output=True, text=True, check=True
    ).stdout
    assert version.startswith("diffdrive ")
    out_dir = tmp_path / "cli"
    run = subprocess.run(
        [sys.executable, "-m", "diffdrive", "demo", "--out", str(out_dir)],
        capture_output=True, text=True, timeout=120,
    )
    assert run.returncode == 0, run.stderr
    assert "[1/6] motor step response" in run.stderr
    assert f"wrote {len(demo.PNG_NAMES)} PNGs to {out_dir}" in run.stdout
    for name in demo.PNG_NAMES:
        assert name in run.stdout and (out_dir / name).read_bytes().startswith(PNG_MAGIC)
