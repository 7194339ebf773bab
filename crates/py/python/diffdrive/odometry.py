"""Wheel odometry and the SE(2) exponential and logarithm.

- :class:`Odometry`: pose ``(x, y, psi)`` and body velocity ``(v, omega)`` of N
  robots from cumulative wheel angles (or their increments) at irregular sample
  times, with an optional gyro heading replacing the encoders' heading change. It
  is a stateful object (``update`` moves it on), unlike the library's models.
- :func:`odometry_path`: the poses along one robot's logged wheel angles.
- :func:`se2_exp` / :func:`se2_log`: the pose reached by holding a body twist
  ``(v, v_lateral, omega)`` for ``dt`` (with ``v_lateral = 0`` the unicycle's exact
  step), and the twist joining two poses in ``dt``.

Between two samples the axle midpoint moves along the arc
``ds = (r_r dphi_r + r_l dphi_l)/2``, ``dpsi = (r_r dphi_r - r_l dphi_l)/(2b)`` by its
chord, ``ds sinc(dpsi/2)`` along ``psi + dpsi/2``; ``sinc`` is evaluated by its series
for small turns, so the update is accurate to rounding even where the literal arc
formula ``(ds/dpsi)(sin(psi + dpsi) - sin psi)`` cancels. Wheel radii and track come
from a :class:`~diffdrive.WheelCalibration`.
"""

from __future__ import annotations

from ._diffdrive import _Odometry as Odometry
from ._diffdrive import odometry_path, se2_exp, se2_log

__all__ = ["Odometry", "odometry_path", "se2_exp", "se2_log"]
