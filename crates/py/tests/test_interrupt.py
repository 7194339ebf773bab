"""Long rollouts can be interrupted with Ctrl-C (issue 6: resources)."""

from __future__ import annotations

import _thread
import threading
import time

import numpy as np
import pytest

import diffdrive


@pytest.mark.parametrize("closed_loop", [False, True])
def test_ctrl_c_stops_a_long_rollout_quickly(closed_loop: bool) -> None:
    n, steps = 4096, 400_000  # several seconds of work at any plausible speed
    timer = threading.Timer(0.2, _thread.interrupt_main)
    timer.start()
    start = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            if closed_loop:
                tracker = diffdrive.HandTracker(
                    hand=diffdrive.HandPoint(offset=0.1),
                    gain=2.0,
                    reference=diffdrive.CircleReference(center=(0, 0), radius=1, angular_rate=0.5, robots=n),
                )
                diffdrive.rollout_closed_loop(
                    diffdrive.Unicycle(), tracker, np.zeros(3), steps, 0.01, robots=n, final_only=True
                )
            else:
                diffdrive.rollout(
                    diffdrive.Unicycle(), np.zeros((n, 3)), [[[1.0, 0.1]]], 0.01, steps=steps, final_only=True
                )
    finally:
        timer.cancel()
    assert time.perf_counter() - start < 1.5
    # The library is usable right after.
    out = diffdrive.rollout(diffdrive.Unicycle(), np.zeros(3), [[[1.0, 0.0]]], 0.5, steps=2, final_only=True)
    np.testing.assert_allclose(out, [[1.0, 0.0, 0.0]])
