"""Follow a path with any controller: feed it the next waypoint and move on."""

from __future__ import annotations

import math

import numpy as np

from arena_planners.control.base import Controller
from arena_planners.core.geometry import point_segment_distance, segment_closest, wrap_angle


class PathFollower:
    """Drive ``controller`` along ``path`` (``(K, 2)``, or ``(K, 3)`` with a final heading).

    Each ``command`` gives the controller the first waypoint not yet within
    ``switch_radius`` (the last one is always kept until reached); a controller that
    ``accepts_path`` (MPC) gets the rest of the path from there, to plan over. ``done`` once
    the last waypoint is within ``goal_tolerance`` (and its heading reached, if given).
    """

    def __init__(
        self,
        controller: Controller,
        path: np.ndarray,
        switch_radius: float = 20.0,
        goal_tolerance: float = 3.0,
    ):
        path = np.asarray(path, dtype=float)
        if path.ndim != 2 or path.shape[0] < 1 or path.shape[1] not in (2, 3):
            raise ValueError(f"path must be (K, 2) or (K, 3), got shape {path.shape}")
        if not switch_radius > 0 or not goal_tolerance > 0:
            raise ValueError("switch_radius and goal_tolerance must be > 0")
        self.controller = controller
        self.path = path
        self._xy = [tuple(p) for p in path[:, :2].tolist()]
        self.switch_radius = float(switch_radius)
        self.goal_tolerance = float(goal_tolerance)
        self.index = min(1, len(path) - 1)
        self.done = False
        controller.reset()

    def _segment_gap(self, px: float, py: float, i: int) -> float:
        """Distance from the robot at ``(px, py)`` to the segment ending at waypoint ``i``
        (plain floats: numpy's per-call cost dominates at this size)."""
        (ax, ay), (bx, by) = self._xy[i - 1], self._xy[i]
        return point_segment_distance(px, py, ax, ay, bx, by)

    def command(self, pose: np.ndarray, dt: float) -> tuple[float, float]:
        """Wheel speeds ``(left, right)`` for this tick."""
        last = len(self.path) - 1
        px, py, theta = float(pose[0]), float(pose[1]), float(pose[2])
        while self.index < last and (
            math.dist((px, py), self._xy[self.index]) < self.switch_radius
            or self._segment_gap(px, py, self.index + 1) < self._segment_gap(px, py, self.index)
        ):
            self.index += 1  # within reach of the waypoint, or nearer the next segment
        goal = self.path[last]
        near = math.dist((px, py), self._xy[last]) < self.goal_tolerance
        heading_ok = len(goal) < 3 or abs(wrap_angle(goal[2] - theta)) < 0.05
        if self.index == last and near and heading_ok:
            self.done = True
            return 0.0, 0.0
        if not getattr(self.controller, "accepts_path", False):
            target = self.path[self.index] if self.index < last or len(goal) == 3 else goal[:2]
        elif self.index == last and near:
            target = goal  # there: the final heading to turn to, if it has one
        else:
            # the rest of the path from the robot's projection onto the current segment:
            # never back to a corner it has already cut
            (ax, ay), (bx, by) = self._xy[self.index - 1], self._xy[self.index]
            _, qx, qy = segment_closest(px, py, ax, ay, bx, by)
            target = np.vstack([(qx, qy), self.path[self.index :, :2]])
            if len(target) == 2 and np.allclose(target[0], target[1]):
                target = target[1:]
        return self.controller.command(pose, target, dt)
