"""Differential-drive kinematics (course report section 1, eq. 4.1-4.2).

``v = (vr + vl) / 2``, ``w = (vr - vl) / D``; ``x' = v cos th``, ``y' = v sin th``,
``th' = w``. Wheel speeds here are the wheels' ground speeds in px/s.
"""

from __future__ import annotations

import math

import numpy as np

from arena_planners.core.geometry import wrap_angle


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


class DiffDrive:
    """A differential drive's wheel geometry and limits (course report eq. 4.1-4.2).

    Wheel speeds are ground speeds in px/s; divide by ``wheel_radius`` for the wheels'
    angular rates (rad/s when the radius is in px).
    """

    def __init__(
        self, wheel_base: float = 121.0, max_wheel_speed: float = 100.0, wheel_radius: float = 1.0
    ):
        for name, value in (
            ("wheel_base", wheel_base),
            ("max_wheel_speed", max_wheel_speed),
            ("wheel_radius", wheel_radius),
        ):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"DiffDrive.{name} must be a positive number, got {value!r}")
        self.wheel_base = float(wheel_base)
        self.max_wheel_speed = float(max_wheel_speed)
        self.wheel_radius = float(wheel_radius)

    @property
    def max_turn_rate(self) -> float:
        """Turning in place with both wheels at full speed, rad/s."""
        return 2.0 * self.max_wheel_speed / self.wheel_base

    def inverse(self, v: float, w: float, saturate: bool = True) -> tuple[float, float]:
        """Wheel speeds ``(left, right)`` for body speeds ``v`` (px/s) and ``w`` (rad/s).

        ``right = v + D/2 w`` and ``left = v - D/2 w`` (eq. 4.1, 4.2, times the radius).
        When a wheel would exceed the limit both are scaled by the same factor, so the
        ratio of the two, hence the path's curvature ``w / v``, is kept.
        """
        half = 0.5 * self.wheel_base * w
        left, right = v - half, v + half
        if saturate:
            peak = max(abs(left), abs(right))
            if peak > self.max_wheel_speed:
                scale = self.max_wheel_speed / peak
                left, right = left * scale, right * scale
        return left, right

    def forward(self, left: float, right: float) -> tuple[float, float]:
        """Body speeds ``(v, w)`` from wheel speeds (px/s)."""
        return body_twist(left, right, self.wheel_base)

    def wheel_rates(self, v: float, w: float, saturate: bool = True) -> tuple[float, float]:
        """Wheel angular rates ``(w_l, w_r)`` = wheel speeds / R (eq. 4.1, 4.2)."""
        left, right = self.inverse(v, w, saturate)
        return left / self.wheel_radius, right / self.wheel_radius
