"""Collision of robot footprints (oriented rectangles) with disc obstacles and each other.

python-fcl does the narrow phase: each footprint is an ``fcl.Box`` and each obstacle an
``fcl.Cylinder``, all of the same height and centred on the image plane, so the 3-D
distances FCL returns are the 2-D ones.

One exception: python-fcl 0.7's box-box *distance* is wrong by up to 20 px for boxes far
apart at some angles (two 138x82 boxes 300 px apart, one turned by pi: 181.6 instead of
162), and conservative advancement needs a distance that never overestimates. So the
robot-robot gap is FCL's exact box-box *overlap* test plus a closed-form polygon distance.
"""

from __future__ import annotations

import math

import fcl
import numpy as np

from arena_planners.core.geometry import (
    point_segment_distance,
    rectangle_corners,
    rectangle_extents,
)

_HEIGHT = 1.0


def _transform(x: float, y: float, theta: float) -> fcl.Transform:
    q = np.array([math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)])
    return fcl.Transform(q, np.array([x, y, 0.0]))


def footprint_inside(
    pose: np.ndarray, length: float, width: float, size: tuple[float, float], ahead: float = 0.0
) -> bool:
    """Whether a ``length`` x ``width`` rectangle whose centre lies ``ahead`` of ``pose``
    along its heading lies inside the image."""
    x, y, th = _centre(pose, ahead)
    ex, ey = rectangle_extents(th, length / 2, width / 2)
    return ex <= x <= size[0] - ex and ey <= y <= size[1] - ey


def _centre(pose, ahead: float) -> tuple[float, float, float]:
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    if ahead:
        x, y = x + ahead * math.cos(th), y + ahead * math.sin(th)
    return x, y, th


class FootprintCollider:
    """Distances from rectangular footprints to disc obstacles and to another footprint.

    ``obstacles`` is an ``(N, 3)`` array of ``x, y, r``; ``dims`` maps a team to its
    footprint ``(length, width)`` or ``(length, width, ahead)``, ``ahead`` being how far the
    rectangle's centre lies ahead of the pose point (:attr:`RobotSpec.footprint_dims`). A
    distance ``<= 0`` means the two overlap.
    """

    def __init__(self, obstacles: np.ndarray, dims: dict[str, tuple[float, float]]):
        self.obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
        self._discs = [
            fcl.CollisionObject(fcl.Cylinder(float(r), _HEIGHT), _transform(x, y, 0.0))
            for x, y, r in self.obstacles
        ]
        self._dims = {
            team: (float(d[0]), float(d[1]), float(d[2]) if len(d) > 2 else 0.0)
            for team, d in dims.items()
        }
        self._boxes = {
            team: fcl.CollisionObject(fcl.Box(length, width, _HEIGHT))
            for team, (length, width, _) in self._dims.items()
        }
        self._request = fcl.DistanceRequest()
        self._collide_request = fcl.CollisionRequest()
        self.queries = 0  # narrow-phase calls, a machine-independent cost count
        self._quat, self._where = np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3)

    def _place(self, team: str, pose: np.ndarray) -> fcl.CollisionObject:
        box = self._boxes[team]
        # in place, into arrays kept for it: the pose changes every query
        x, y, th = _centre(pose, self._dims[team][2])
        half = 0.5 * th
        self._quat[0], self._quat[3] = math.cos(half), math.sin(half)
        self._where[0], self._where[1] = x, y
        box.setTranslation(self._where)
        box.setQuatRotation(self._quat)
        return box

    def _distance(self, a: fcl.CollisionObject, b: fcl.CollisionObject) -> float:
        self.queries += 1
        d = fcl.distance(a, b, self._request, fcl.DistanceResult())
        return d if d > 0.0 else 0.0  # FCL answers -1 for overlapping shapes

    def obstacle_distance(
        self, team: str, pose: np.ndarray, indices: np.ndarray | None = None
    ) -> tuple[float, int]:
        """Smallest distance from ``team``'s footprint at ``pose`` to the obstacles (or to
        those in ``indices``), and which obstacle; ``(inf, -1)`` when there are none."""
        box = self._place(team, pose)
        best, which = math.inf, -1
        for i in range(len(self._discs)) if indices is None else indices:
            d = self._distance(box, self._discs[i])
            if d < best:
                best, which = d, int(i)
        return best, which

    def robots_distance(self, poses: dict[str, np.ndarray]) -> float:
        """Distance between the two teams' footprints at ``poses`` (0 when they overlap)."""
        (ta, pa), (tb, pb) = poses.items()
        self.queries += 1
        if fcl.collide(
            self._place(ta, pa), self._place(tb, pb), self._collide_request, fcl.CollisionResult()
        ):
            return 0.0
        return _polygon_gap(_corners(pa, *self._dims[ta]), _corners(pb, *self._dims[tb]))


def _corners(
    pose: np.ndarray, length: float, width: float, ahead: float
) -> tuple[tuple[float, float], ...]:
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    return rectangle_corners(x, y, th, length / 2, width / 2, ahead)


def _polygon_gap(pa: tuple, pb: tuple) -> float:
    """Distance between two disjoint convex polygons: the nearest vertex-edge pair."""
    best = math.inf
    for poly, other in ((pa, pb), (pb, pa)):
        edges = list(zip(other, other[1:] + other[:1], strict=True))
        for p in poly:
            for a, b in edges:
                best = min(best, point_segment_distance(*p, *a, *b))
    return best
