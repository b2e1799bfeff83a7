"""Following a path that drives forwards and backwards: a many-point turn, a parking move.

An SE(2) path of Reeds-Shepp arcs (forwards and backwards, as a driver parks) splits at
its cusps into stretches, each driven one way. Along a stretch, a reference pose a few px
ahead of the robot's nearest point on it is tracked by Kanayama's law (Kanayama, Kimura,
Miyazaki and Noguchi, "A stable tracking control method for an autonomous mobile robot",
ICRA 1990), written for either direction of travel:

    v = v_r cos e_theta + k_x e_x
    w = w_r + v_r k_y e_y + |v_r| k_theta sin e_theta

where ``(e_x, e_y)`` is the reference point in the robot's frame, ``e_theta`` the heading
error and ``v_r < 0`` drives backwards (the lateral term changes sign with the direction,
the heading term does not). The reference speed falls to a crawl at each cusp, and a
stretch ends when the robot is within ``tolerance`` of its end; then the next begins.
"""

from __future__ import annotations

import math

import numpy as np

from arena_planners.control.kinematics import DiffDrive
from arena_planners.core.geometry import wrap_angle


class TwoWayFollower:
    """Drives a robot along ``path``, ``(K, 3)`` poses ``(x, y, theta)`` with cusps.

    ``speed`` is the cruising speed (px/s), ``lookahead`` how far ahead of the nearest
    point the reference pose is taken (px), ``tolerance`` how near a stretch's end counts
    as reached (px), ``gains`` ``(k_x, k_y, k_theta)`` (1/s, 1/px^2, 1/px).
    """

    def __init__(
        self,
        path: np.ndarray,
        drive: DiffDrive,
        speed: float = 50.0,
        lookahead: float = 6.0,
        tolerance: float = 3.0,
        gains: tuple[float, float, float] = (2.0, 0.002, 0.06),
    ):
        path = np.asarray(path, dtype=float)
        if path.ndim != 2 or path.shape[1] != 3 or len(path) < 2 or not np.isfinite(path).all():
            raise ValueError(f"path must be a finite (K >= 2, 3) array of poses, got {path.shape}")
        if not (speed > 0 and lookahead > 0 and tolerance > 0):
            raise ValueError(
                f"speed, lookahead and tolerance must be > 0, got {speed}, {lookahead}, {tolerance}"
            )
        self.drive, self.speed, self.lookahead, self.tolerance = drive, speed, lookahead, tolerance
        self.gains = gains
        self.stretches = stretches(path)
        self._stretch = 0
        self._index = 0

    @property
    def done(self) -> bool:
        """Whether the last stretch's end has been reached."""
        return self._stretch >= len(self.stretches)

    def error(self, pose) -> float:
        """How far ``pose`` lies from the current stretch, px (0 when done)."""
        if self.done:
            return 0.0
        points, _, _ = self.stretches[self._stretch]
        return float(np.min(np.hypot(points[:, 0] - pose[0], points[:, 1] - pose[1])))

    def command(self, pose, dt: float) -> tuple[float, float]:
        """Wheel speeds ``(left, right)`` for this tick; ``(0, 0)`` once done."""
        x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
        while not self.done:
            points, s, sign = self.stretches[self._stretch]
            end = points[-1]
            if math.hypot(end[0] - x, end[1] - y) < self.tolerance:
                self._stretch, self._index = self._stretch + 1, 0
                continue
            break
        if self.done:
            return 0.0, 0.0
        # the nearest point, never going back along the stretch
        near = self._index + int(
            np.argmin(np.hypot(points[self._index :, 0] - x, points[self._index :, 1] - y))
        )
        self._index = near
        remaining = s[-1] - s[near]
        target = min(s[near] + self.lookahead, s[-1])
        k = min(int(np.searchsorted(s, target)), len(s) - 1)
        rx, ry, rtheta = points[k]
        # slow to a crawl towards the cusp (or the end): stop there, then change direction
        v_r = sign * self.speed * min(1.0, 0.15 + remaining / 40.0)
        kappa = _curvature(points, s, k)
        w_r = abs(v_r) * kappa
        dx, dy = rx - x, ry - y
        ex = math.cos(theta) * dx + math.sin(theta) * dy
        ey = -math.sin(theta) * dx + math.cos(theta) * dy
        et = wrap_angle(rtheta - theta)
        kx, ky, kt = self.gains
        v = v_r * math.cos(et) + kx * ex
        if v * sign < 0:  # never drive the other way than the stretch goes
            v = 0.0
        w = w_r + v_r * ky * ey + abs(v_r) * kt * math.sin(et)
        return self.drive.inverse(v, w)


def stretches(path: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """``path`` split at its cusps: ``(poses, arc length along them, +1 forwards or -1
    backwards)`` for each stretch driven one way (steps of no length join either)."""
    steps = np.diff(path[:, :2], axis=0)
    along = steps[:, 0] * np.cos(path[:-1, 2]) + steps[:, 1] * np.sin(path[:-1, 2])
    lengths = np.hypot(steps[:, 0], steps[:, 1])
    signs = np.where(along >= 0, 1, -1)
    out: list[tuple[np.ndarray, np.ndarray, int]] = []
    start = 0
    sign = None
    for k in range(len(steps)):
        if lengths[k] < 1e-9:
            continue
        if sign is None:
            sign = int(signs[k])
        elif signs[k] != sign:
            out.append(_stretch(path, start, k, sign, lengths))
            start, sign = k, int(signs[k])
    if sign is not None:
        out.append(_stretch(path, start, len(steps), sign, lengths))
    return out


def _stretch(path, i, j, sign, lengths):
    """Poses ``i..j`` of ``path``, their arc length and direction."""
    s = np.concatenate([[0.0], np.cumsum(lengths[i:j])])
    return path[i : j + 1].copy(), s, sign


def _curvature(points: np.ndarray, s: np.ndarray, k: int) -> float:
    """The heading's rate of change per px of travel about pose ``k``."""
    a, b = max(k - 1, 0), min(k + 1, len(points) - 1)
    ds = s[b] - s[a]
    return wrap_angle(points[b, 2] - points[a, 2]) / ds if ds > 1e-9 else 0.0
