"""Laser tracking (course report section 5.4): point the servo at a target."""

from __future__ import annotations

import math

import numpy as np

from arena_planners.control.kinematics import wrap_angle


def aim_laser(
    pose: np.ndarray, laser_offset: float, target_xy, servo_limit: float = math.pi / 2
) -> tuple[float, float]:
    """The servo angle (relative to the body axis, within ``+-servo_limit``) that points the
    laser, ``laser_offset`` px ahead of the pose point, at ``target_xy``; and the error
    angle that remains when the target lies beyond the servo's reach (0 when reachable)."""
    x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
    lx, ly = x + laser_offset * math.cos(theta), y + laser_offset * math.sin(theta)
    wanted = wrap_angle(math.atan2(float(target_xy[1]) - ly, float(target_xy[0]) - lx) - theta)
    angle = min(max(wanted, -servo_limit), servo_limit)
    return angle, wrap_angle(wanted - angle)
