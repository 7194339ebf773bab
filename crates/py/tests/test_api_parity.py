"""The Python API takes its arguments in the order and under the names of the Rust
API it wraps, so what a user learns in one language holds in the other and a call
translated between them cannot swap two numbers silently.

The Rust signatures are read from the core crate's sources (present in a checkout
and in the sdist; the test skips for an installed wheel alone). Every method that
exists under the same name on the same type in both languages, and every function
of the same name, is compared by its parameter names in order; the few deliberate
differences are listed in ``DIFFERENCES`` with their reason, and checked too, so
the list cannot rot."""

from __future__ import annotations

import inspect
import math
import re
from pathlib import Path

import pytest

import diffdrive
from diffdrive import _diffdrive as extension

CORE_SRC = Path(__file__).resolve().parents[2] / "core" / "src"

#: (type or None for a function, name) -> (Rust parameters, Python parameters, why).
DIFFERENCES: dict[tuple[str | None, str], tuple[list[str], list[str], str]] = {
    ("HandPoint", "position"): (
        ["state"],
        ["x", "y", "heading"],
        "Python broadcasts each state component separately",
    ),
    ("HandPoint", "hand_velocity"): (
        ["state", "input"],
        ["heading", "v", "omega"],
        "Python broadcasts each component; only the heading of the state matters",
    ),
    ("HandPoint", "unicycle_input"): (
        ["heading", "hand_velocity"],
        ["heading", "u1", "u2"],
        "Python broadcasts the two hand-velocity components separately",
    ),
    ("HandPoint", "heading_rate"): (
        ["heading", "hand_velocity"],
        ["heading", "u1", "u2"],
        "Python broadcasts the two hand-velocity components separately",
    ),
    ("PwmDriver", "duty_cycles"): (
        ["voltages", "speeds", "duties"],
        ["voltage", "speed"],
        "Rust fills a caller's slice; Python broadcasts like duty_cycle and returns arrays",
    ),
    (None, "desaturate"): (
        ["calibration", "max_wheel_speed", "command"],
        ["calibration", "max_wheel_speed", "linear_speed", "angular_speed"],
        "Python broadcasts the two command components separately",
    ),
    (None, "rollout"): (
        ["method", "models", "initial", "controls", "batch", "output"],
        ["model", "initial_state", "control", "dt", "method", "final_only", "out", "steps", "check_finite", "threads", "return_controls"],
        "Rust takes a prepared Batch and output buffer; Python builds them from arrays",
    ),
    (None, "rollout_closed_loop"): (
        ["method", "models", "controller", "initial", "batch", "output"],
        ["model", "controller", "initial_state", "steps", "dt", "method", "final_only", "out", "check_finite", "robots", "threads", "control_period", "return_controls"],
        "Rust takes a prepared Batch and output buffer; Python builds them from arrays",
    ),
}

_ITEM = re.compile(
    r"^(?P<impl>impl(?:<[^{]*?>)?\s+(?P<trait>[\w:<>, ]+\s+for\s+)?(?P<type>\w+)[^{;]*\{)"
    r"|^(?P<indent>\s*)(?P<pub>pub )?(?:const )?fn (?P<name>\w+)\s*(?:<[^(]*>)?\s*\(",
    re.M,
)


def _split_top_level(text: str) -> list[str]:
    parts, depth, current = [], 0, ""
    for c in text:
        if c in "<([":
            depth += 1
        elif c in ">)]":
            depth -= 1
        if c == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += c
    parts.append(current)
    return [p.strip() for p in parts if p.strip()]


def rust_signatures() -> dict[tuple[str | None, str], list[str]]:
    """(type or None, name) -> parameter names of every `pub fn` of the core crate
    and of every method of its trait impls (`derivative`, `control`, ...), outside
    test modules, `self` left out."""
    found: dict[tuple[str | None, str], list[str]] = {}
    for path in sorted(CORE_SRC.rglob("*.rs")):
        text = re.split(r"^#\[cfg\(test\)\]\s*\nmod ", path.read_text(encoding="utf-8"), flags=re.M)[0]
        owner, trait_impl = None, False
        for match in _ITEM.finditer(text):
            if match["impl"]:
                owner, trait_impl = match["type"], match["trait"] is not None
                continue
            if not match["pub"] and not (trait_impl and match["indent"]):
                continue
            start = end = match.end()
            depth = 1
            while depth:
                depth += {"(": 1, ")": -1}.get(text[end], 0)
                end += 1
            names = []
            for parameter in _split_top_level(text[start : end - 1]):
                # `_robot`: a parameter the implementation ignores keeps its name.
                name = parameter.split(":")[0].strip().removeprefix("mut ").lstrip("&_")
                if name not in ("self", "mut self"):
                    names.append(name)
            found[(owner if match["indent"] else None, match["name"])] = names
    return found


def python_parameters(function: object) -> list[str] | None:
    try:
        signature = inspect.signature(function)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return [p for p in signature.parameters if p not in ("self", "cls")]


def python_signatures() -> dict[tuple[str | None, str], list[str]]:
    found: dict[tuple[str | None, str], list[str]] = {}
    for name in dir(extension):
        item = getattr(extension, name)
        if inspect.isclass(item):
            for attribute, value in vars(item).items():
                if attribute.startswith("_") or not callable(value) or isinstance(value, property):
                    continue
                parameters = python_parameters(getattr(item, attribute))
                if parameters is not None:
                    found[(name, attribute)] = parameters
        elif callable(item) and not name.startswith("_"):
            parameters = python_parameters(item)
            if parameters is not None:
                found[(None, name)] = parameters
    return found


@pytest.fixture(scope="module")
def both() -> tuple[dict[tuple[str | None, str], list[str]], dict[tuple[str | None, str], list[str]]]:
    if not CORE_SRC.is_dir():
        pytest.skip(f"{CORE_SRC} is not in this installation (wheel only)")
    return rust_signatures(), python_signatures()


def test_shared_functions_take_the_same_parameters_in_the_same_order(
    both: tuple[dict[tuple[str | None, str], list[str]], dict[tuple[str | None, str], list[str]]],
) -> None:
    rust, python = both
    shared = sorted(set(rust) & set(python), key=str)
    # The parser must see the API: a regex that matched nothing would pass vacuously.
    assert len(shared) > 90, shared
    assert (("DcMotor", "step_response")) in shared and ((None, "wheel_power")) in shared
    mismatched = []
    for key in shared:
        if key in DIFFERENCES:
            continue
        if rust[key] != python[key]:
            owner = f"{key[0]}." if key[0] else ""
            mismatched.append(f"{owner}{key[1]}: Rust ({', '.join(rust[key])}) vs Python ({', '.join(python[key])})")
    assert not mismatched, "\n".join(mismatched)


def test_the_listed_differences_are_still_what_the_code_does(
    both: tuple[dict[tuple[str | None, str], list[str]], dict[tuple[str | None, str], list[str]]],
) -> None:
    rust, python = both
    for key, (rust_names, python_names, reason) in DIFFERENCES.items():
        assert rust.get(key) == rust_names, (key, reason)
        assert python.get(key) == python_names, (key, reason)


def test_step_response_takes_keywords_only_so_a_swap_cannot_pass_silently() -> None:
    # Rust: `step_response(voltage, time, initial_speed)`. Positionally in Python,
    # `m.step_response(5.0, 0.045)` was once read as t = 5 s at 0.045 V (0.237 rad/s)
    # instead of 45 ms after a 5 V step; now it is refused.
    motor = diffdrive.DcMotor.illustrative_soccer()
    for model in (motor, motor.first_order(), motor.current_driven()):
        with pytest.raises(TypeError):
            model.step_response(5.0, 0.045)  # type: ignore[call-overload]
    # By keyword, any order: the closed form omega(t) = (k1/k2)(1 - exp(-k2 t)) e.
    expected = motor.dc_gain * 5.0 * -math.expm1(-0.045 / motor.time_constant)
    assert motor.step_response(voltage=5.0, time=0.045) == pytest.approx(expected, rel=1e-14)
    assert motor.step_response(time=0.045, voltage=5.0) == motor.step_response(voltage=5.0, time=0.045)
    assert motor.step_response(voltage=5.0, time=0.045) == pytest.approx(16.5, abs=0.05)
    current = motor.current_driven()
    ramp = current.current_gain * 0.5 * 0.045  # no friction: a ramp
    assert current.step_response(current=0.5, time=0.045) == pytest.approx(ramp, rel=1e-14)
