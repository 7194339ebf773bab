"""The mypy usage file must also run: its calls are real."""

from __future__ import annotations

import typing_usage


def test_usage_file_runs() -> None:
    assert typing_usage.single_steps() == typing_usage.single_steps()
    assert typing_usage.elementwise().shape == (4,)
    assert typing_usage.batched().shape == (8,)
    assert typing_usage.families() > 0
    assert "`mass` = NaN" in typing_usage.errors()
