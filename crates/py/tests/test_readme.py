"""The README's Python quick start runs as written (so it cannot rot)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[3] / "README.md"


def test_readme_python_quick_start_runs() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 1, "expected one Python block in README.md"
    namespace: dict[str, object] = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    states = namespace["states"]
    final = namespace["final"]
    path = namespace["path"]
    assert isinstance(states, np.ndarray) and states.shape == (4096, 1001, 3)
    assert isinstance(final, np.ndarray) and final.shape == (4096, 3)
    np.testing.assert_array_equal(states[:, -1], final)
    assert isinstance(path, np.ndarray) and path.shape == (4096, 1001, 3)
    duty, saturated = namespace["duty"], namespace["saturated"]
    # ±8 V on a 6 V supply cannot be met: the two ends saturate, the middle does not.
    assert list(np.asarray(saturated)) == [True, False, False, False, True]
    assert np.all(np.abs(np.asarray(duty)) <= 100.0)
