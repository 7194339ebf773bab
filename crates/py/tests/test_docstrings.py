"""Every public Python item has a docstring, and the stubs carry the runtime text.

The extension's docstrings are the ``///`` doc comments of crates/py/src (what
``help()`` shows); the stubs (what IDEs show) must say the same:
``crates/py/tools/stub_docstrings.py --write`` copies them over.
"""

from __future__ import annotations

import importlib.util
import inspect
import pydoc
import sys
from pathlib import Path
from types import ModuleType

import pytest

import diffdrive as dd
import diffdrive._diffdrive as extension

TOOL = Path(__file__).resolve().parents[1] / "tools" / "stub_docstrings.py"


def _tool() -> ModuleType:
    spec = importlib.util.spec_from_file_location("stub_docstrings", TOOL)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


stub_docstrings = _tool()
MEMBERS = stub_docstrings.members(extension)


def test_every_public_member_of_the_extension_has_a_docstring() -> None:
    missing = [m.qualname for m in MEMBERS if not m.documented]
    kinds = {kind: sum(m.kind == kind for m in MEMBERS) for kind in ("class", "function", "method", "property", "constant")}
    print(f"{len(MEMBERS)} public extension members documented: {kinds}")
    assert not missing, f"{len(missing)} of {len(MEMBERS)} public members have no docstring: {missing}"
    # The stub parser found the whole API (a broken parser would find nothing).
    assert kinds["class"] >= 40 and kinds["method"] >= 100 and kinds["property"] >= 100


def test_the_stubs_carry_the_runtime_docstrings() -> None:
    differ = [m.qualname for m in MEMBERS if m.runtime_doc is not None and m.stub_doc != m.runtime_doc]
    assert not differ, (
        f"stub docstrings differ from the runtime ones for {differ}; run "
        "`.venv/bin/python crates/py/tools/stub_docstrings.py --write` after building"
    )


def test_every_runtime_member_is_in_the_stubs() -> None:
    listed = {m.qualname for m in MEMBERS}
    runtime = set()
    for name in extension.__all__:
        if name.startswith("_"):
            continue
        runtime.add(name)
        obj = getattr(extension, name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            runtime |= {f"{name}.{attr}" for attr in vars(obj) if not attr.startswith("_")}
    assert runtime - listed == set()


def _python_items(module: ModuleType) -> list[tuple[str, object]]:
    """Public functions and classes a pure-Python module defines, with the public
    methods and properties of those classes."""
    items: list[tuple[str, object]] = []
    for name in getattr(module, "__all__", []):
        obj = getattr(module, name)
        if getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj):
            items.append((name, obj))
        elif inspect.isclass(obj):
            items.append((name, obj))
            for attr, value in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if inspect.isfunction(value) or isinstance(value, (property, staticmethod, classmethod)):
                    items.append((f"{name}.{attr}", value))
    return items


@pytest.mark.parametrize("name", ["diffdrive", "diffdrive.plot", "diffdrive.analysis", "diffdrive.demo"])
def test_every_public_python_item_has_a_docstring(name: str) -> None:
    pytest.importorskip("matplotlib")
    module = importlib.import_module(name)
    assert inspect.getdoc(module)
    items = _python_items(module)
    missing = [qualname for qualname, obj in items if not inspect.getdoc(obj)]
    assert not missing, f"{name}: no docstring on {missing}"


def test_help_shows_the_rollout_contract() -> None:
    text = pydoc.render_doc(dd.rollout, renderer=pydoc.plaintext)
    for needed in ("(N, T + 1, nx)", "final_only", "broadcast", '"exact"', "Raises", "ValueError", "ParameterError"):
        assert needed in text, needed
    assert "stubs" not in text
    closed = pydoc.render_doc(dd.rollout_closed_loop, renderer=pydoc.plaintext)
    for needed in ("HandTracker", "GuidedUav", "WheelSpeedCascade", "callable", "(N, T + 1, nx)", "robots", "Raises"):
        assert needed in closed, needed
