"""Every Python script in examples/ runs (with this interpreter) and prints its key
result, so the examples cannot rot. The numbers checked are the scripts' own claims
against closed forms: the identified k1 near the truth, the notes' battery figure,
the tracking error, the PWM bound."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import diffdrive as dd

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"


def run(name: str) -> str:
    script = EXAMPLES / name
    if not script.exists():
        pytest.skip(f"{script} is not in this checkout (installed package only)")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


def number(pattern: str, text: str) -> float:
    found = re.search(pattern, text)
    assert found is not None, f"{pattern!r} not in:\n{text}"
    return float(found.group(1))


def test_every_example_is_tested() -> None:
    tested = {"identify_motor.py", "pwm_check.py", "hand_tracking.py", "rollout_monte_carlo.py", "energy_mission.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} <= tested


def test_identify_motor() -> None:
    out = run("identify_motor.py")
    truth = dd.DcMotor.illustrative_soccer().first_order()
    assert number(r"k1 =\s+([\d.]+)", out) == pytest.approx(truth.k1, rel=0.01)
    assert number(r"k2 =\s+([\d.]+)", out) == pytest.approx(truth.k2, rel=0.01)
    assert "dead band DeadBand(lower_duty=-5.0, upper_duty=5.0)" in out
    # f(d) = 0.35 (d - 8) on the invertible part: d = 8 + 10/0.35.
    assert number(r"duty for 10 rad/s: ([\d.]+) %", out) == pytest.approx(8 + 10 / 0.35, abs=0.01)


def test_pwm_check() -> None:
    out = run("pwm_check.py")
    errors = [float(e) for e in re.findall(r"max error ([\d.]+) rad/s", out)]
    assert len(errors) == 3 and errors[0] > errors[1] > errors[2]
    assert number(r"error <= 0.05 rad/s: [\d.]+ ms \(error ([\d.]+)\)", out) <= 0.05


def test_hand_tracking() -> None:
    out = run("hand_tracking.py")
    errors = [float(e) for e in re.findall(r"error after 20 s = ([\d.e+-]+) m", out)]
    assert len(errors) == 4 and max(errors) < 1e-3


def test_rollout_monte_carlo() -> None:
    out = run("rollout_monte_carlo.py")
    assert out.startswith("1000 robots")
    assert 0.0 < number(r"rms ([\d.]+) cm", out) < 100.0


def test_energy_mission() -> None:
    out = run("energy_mission.py")
    notes = number(r"notes: mu m g v\s+[\d.]+ W\s+([\d.]+) h", out)
    electrical = number(r"electrical draw\s+[\d.]+ W\s+([\d.]+) h", out)
    assert electrical < notes
