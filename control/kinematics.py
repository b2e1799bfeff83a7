"""Differential-drive kinematics (course report section 1, eq. 4.1-4.2).

``v = (vr + vl) / 2``, ``w = (vr - vl) / D``; ``x' = v cos th``, ``y' = v sin th``,
``th' = w``. Wheel speeds here are the wheels' ground speeds in px/s.
"""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def body_twist(left: float, right: float, wheel_base: float) -> tuple[float, float]:
    """Linear and angular speed ``(v, w)`` of the axle centre from wheel speeds."""
    return 0.5 * (right + left), (right - left) / wheel_base


def integrate_twist(
    x: float, y: float, theta: float, v: float, w: float, t: float
) -> tuple[float, float, float]:
    """Pose after moving ``t`` seconds at constant ``(v, w)``: exact, an arc or a line.

    The arc form ``x + v/w (sin(th + w t) - sin th)`` loses precision for tiny ``w``; there
    the series of ``sin(wt)/w`` and ``(1 - cos wt)/w`` is used instead.
    """
    dth = w * t
    if abs(dth) < 1e-6:
        # sin(dth)/w ~ t (1 - dth^2/6), (1 - cos dth)/w ~ t dth / 2
        s = t * (1.0 - dth * dth / 6.0)
        c = t * dth * 0.5
    else:
        s = math.sin(dth) / w
        c = (1.0 - math.cos(dth)) / w
    ct, st = math.cos(theta), math.sin(theta)
    nx = x + v * (s * ct - c * st)
    ny = y + v * (s * st + c * ct)
    return nx, ny, wrap_angle(theta + dth)


def integrate(
    pose: np.ndarray, left: float, right: float, wheel_base: float, dt: float
) -> np.ndarray:
    """Exact pose after ``dt`` seconds at constant wheel speeds ``left``, ``right`` (px/s)."""
    v, w = body_twist(left, right, wheel_base)
    return np.array(integrate_twist(float(pose[0]), float(pose[1]), float(pose[2]), v, w, dt))
