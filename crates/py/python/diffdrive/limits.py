"""Command limiting with the semantics of ROS 2's ``diff_drive_controller``.

- :class:`~diffdrive.AxisLimits`: velocity, acceleration (asymmetric: forward and
  reverse, speeding up and slowing down) and jerk limits on one axis of the command.
- :class:`CommandLimiter`: limits on ``(v, omega)`` of N robots, each with its own
  history of the last two commands, optionally followed by wheel-speed
  desaturation; a stateful object meant to sit between a controller and a model
  (call ``limit`` once per step, hold its result over the step).
- :func:`desaturate`: scale ``(v, omega)`` so that no wheel exceeds its speed limit,
  keeping the curvature.
"""

from __future__ import annotations

from ._diffdrive import _CommandLimiter as CommandLimiter
from ._diffdrive import AxisLimits, desaturate

__all__ = ["AxisLimits", "CommandLimiter", "desaturate"]
