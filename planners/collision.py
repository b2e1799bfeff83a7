"""Collision checking for a disc robot among disc obstacles inside a rectangle.

Two backends answer the same questions and are tested to agree: ``fcl`` (python-fcl: the
obstacles as cylinders in a broad-phase tree, the robot as a cylinder, and a segment's swept
disc as a capsule, which is exact) and ``analytic`` (closed forms: numpy for batches, plain
floats for the one-query calls planners make in their inner loops, where numpy's per-call
overhead dominates).

Touching counts as free (within ``TOL``): an optimal path runs along the inflated
obstacles' boundaries.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right

import fcl
import numpy as np

from arena_planners.core.geometry import segments_param

TOL = 1e-7
BACKENDS = ("fcl", "analytic")
_HEIGHT = 2.0
#: px: the side of the footprint checks' broad-phase cells
_CELL = 32.0


def _xy_transform(x: float, y: float, yaw: float = 0.0, lie_down: bool = False) -> fcl.Transform:
    """A transform placing a z-axis shape at (x, y); ``lie_down`` turns its axis along yaw."""
    cz, sz = math.cos(yaw / 2), math.sin(yaw / 2)
    if lie_down:  # (yaw about z) * (pi/2 about y, turning z onto x)
        h = math.sqrt(0.5)
        q = np.array([cz * h, -sz * h, cz * h, sz * h])
    else:
        q = np.array([cz, 0.0, 0.0, sz])
    return fcl.Transform(q, np.array([x, y, 0.0]))


class CollisionChecker:
    """Answers "is this state / segment free?" and "how much clearance?" for a disc robot.

    ``obstacles`` is ``(N, 3)`` of ``x, y, r``; ``bounds`` ``(xmin, ymin, xmax, ymax)`` that
    the whole robot must stay inside; ``footprint`` ``(length, width)``, if given, is the
    robot's rectangle for :meth:`pose_free` (SE(2) planners), about the pose point or with
    its centre a third value ``offset`` px ahead of it. ``checks`` counts queries
    (states and segments, batch items included), a machine-independent cost.
    """

    def __init__(
        self,
        obstacles: np.ndarray,
        bounds: tuple[float, float, float, float],
        robot_radius: float,
        backend: str = "fcl",
        footprint: tuple[float, ...] | None = None,
    ):
        if backend not in BACKENDS:
            raise ValueError(f"unknown collision backend {backend!r}; choose from {BACKENDS}")
        obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
        self.obstacles = obstacles
        self.bounds = tuple(float(b) for b in bounds)
        self.robot_radius = float(robot_radius)
        self.backend = backend
        self.footprint = footprint
        r = self.robot_radius
        xmin, ymin, xmax, ymax = self.bounds
        self.cspace_bounds = (xmin + r, ymin + r, xmax - r, ymax - r)
        self._discs = [(float(x), float(y), float(rad + r)) for x, y, rad in obstacles]
        # the same discs by centre x, for the one-query checks: only those whose x lies
        # within the largest inflated radius of the query's x range can touch it
        self._by_x = sorted(self._discs)
        self._xs = [d[0] for d in self._by_x]
        self._reach = max((d[2] for d in self._discs), default=0.0)
        self.checks = 0
        if backend == "fcl" or footprint is not None:
            self._objects = [
                fcl.CollisionObject(
                    fcl.Cylinder(float(rad), _HEIGHT), _xy_transform(float(x), float(y))
                )
                for x, y, rad in obstacles
            ]
            self._manager = fcl.DynamicAABBTreeCollisionManager()
            if self._objects:
                self._manager.registerObjects(self._objects)
            self._manager.setup()
            # the robot disc a hair smaller, so that touching counts as free
            self._disc = fcl.CollisionObject(fcl.Cylinder(max(r - TOL, 1e-9), _HEIGHT))
            self._request = fcl.CollisionRequest()
            if footprint is not None:
                self._box = fcl.CollisionObject(
                    fcl.Box(float(footprint[0]), float(footprint[1]), _HEIGHT)
                )
                # the rectangle's circumscribed radius about its centre
                self._outer = 0.5 * math.hypot(float(footprint[0]), float(footprint[1]))
                self._each = [
                    (float(x), float(y), float(rad), obj)
                    for (x, y, rad), obj in zip(obstacles, self._objects, strict=True)
                ]
                self._half = (0.5 * float(footprint[0]), 0.5 * float(footprint[1]))
                self._ahead = float(footprint[2]) if len(footprint) > 2 else 0.0
                # the broad phase: per cell of the rectangle's centre, the obstacles that a
                # rectangle centred in it can reach, filled in as poses visit the cells
                self._cells: dict[tuple[int, int], tuple] = {}
                # what each exact test reuses: the transform's arrays, moved in place, and
                # the result (a fresh one after a hit: python-fcl appends contacts to it)
                self._where, self._quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
                self._result = fcl.CollisionResult()

    # --- bounds -----------------------------------------------------------------------

    def _inside(self, x: float, y: float) -> bool:
        xmin, ymin, xmax, ymax = self.cspace_bounds
        return xmin - TOL <= x <= xmax + TOL and ymin - TOL <= y <= ymax + TOL

    # --- single queries ---------------------------------------------------------------

    def state_free(self, p) -> bool:
        """Whether the robot centred at ``p`` (``(x, y[, theta])``) is inside and clear."""
        self.checks += 1
        x, y = float(p[0]), float(p[1])
        if not self._inside(x, y):
            return False
        if self.backend == "analytic":
            for cx, cy, rad in self._near_x(x, x):
                if (x - cx) ** 2 + (y - cy) ** 2 < (rad - TOL) ** 2:
                    return False
            return True
        return not self._fcl_collides(self._disc, _xy_transform(x, y))

    def segment_free(self, a, b) -> bool:
        """Whether the robot can slide straight from ``a`` to ``b``: exact, not sampled."""
        return self.segment_free_xy(float(a[0]), float(a[1]), float(b[0]), float(b[1]))

    def segment_free_xy(self, ax: float, ay: float, bx: float, by: float) -> bool:
        """:meth:`segment_free` from ``a = (ax, ay)`` to ``b = (bx, by)`` given as floats:
        the call a planner's motion validator makes thousands of times a plan."""
        self.checks += 1
        xmin, ymin, xmax, ymax = self.cspace_bounds
        if not (  # the C-space box is convex: both ends inside is the whole segment inside
            xmin - TOL <= ax <= xmax + TOL
            and ymin - TOL <= ay <= ymax + TOL
            and xmin - TOL <= bx <= xmax + TOL
            and ymin - TOL <= by <= ymax + TOL
        ):
            return False
        if self.backend == "analytic":
            return _segment_clear(ax, ay, bx, by, self._near_x(min(ax, bx), max(ax, bx)))
        length = math.hypot(bx - ax, by - ay)
        if length < 1e-12:
            return not self._fcl_collides(self._disc, _xy_transform(ax, ay))
        capsule = fcl.CollisionObject(fcl.Capsule(max(self.robot_radius - TOL, 1e-9), length))
        capsule.setTransform(
            _xy_transform((ax + bx) / 2, (ay + by) / 2, math.atan2(by - ay, bx - ax), lie_down=True)
        )
        return not self._fcl_collides(capsule, None)

    def _near_x(self, lo: float, hi: float) -> list[tuple[float, float, float]]:
        """The inflated discs whose centre's x lies within reach of ``[lo, hi]``."""
        xs, reach = self._xs, self._reach
        return self._by_x[bisect_left(xs, lo - reach) : bisect_right(xs, hi + reach)]

    def clearance(self, p) -> float:
        """Signed gap from the robot at ``p`` to the nearest obstacle or bound (< 0: inside)."""
        self.checks += 1
        x, y = float(p[0]), float(p[1])
        xmin, ymin, xmax, ymax = self.cspace_bounds
        best = min(x - xmin, xmax - x, y - ymin, ymax - y)
        if self.backend == "analytic":
            for cx, cy, rad in self._discs:
                best = min(best, math.hypot(x - cx, y - cy) - rad)
            return best
        # python-fcl answers -1 for overlapping shapes: fall back to the closed form there
        self._disc.setTransform(_xy_transform(x, y))
        for obj, (cx, cy, rad) in zip(self._objects, self._discs, strict=True):
            d = fcl.distance(self._disc, obj, fcl.DistanceRequest(), fcl.DistanceResult())
            best = min(best, d if d > 0 else math.hypot(x - cx, y - cy) - rad)
        return best

    def pose_free(self, pose) -> bool:
        """Whether the rectangular ``footprint`` at ``(x, y, theta)`` is inside ``bounds`` and
        clear of the obstacles."""
        if self.footprint is None:
            raise ValueError("pose_free needs a footprint=(length, width)")
        self.checks += 1
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        c, s = math.cos(th), math.sin(th)
        if self._ahead:  # the rectangle's centre, ahead of the pose point
            x += self._ahead * c
            y += self._ahead * s
        hl, hw = self._half
        ac, as_ = abs(c), abs(s)
        ex, ey = hl * ac + hw * as_, hl * as_ + hw * ac
        xmin, ymin, xmax, ymax = self.bounds
        if not (xmin + ex <= x <= xmax - ex and ymin + ey <= y <= ymax - ey):
            return False
        key = (int(x // _CELL), int(y // _CELL))
        near = self._cells.get(key)
        if near is None:
            near = self._cells[key] = self._cell(*key)
        # the cheap tests decide most obstacles: beyond the circumscribed disc about the
        # rectangle's centre (grown by the obstacle's radius) it is clear of them; in the
        # rectangle's own frame, beyond its sides grown by the radius it is clear, and
        # over one side (not at a corner) it is not. FCL decides the corners, the
        # rectangle moved once and each such obstacle tested alone
        corners = None
        for ox, oy, far2, rad, obj in near:
            dx, dy = ox - x, oy - y
            if dx * dx + dy * dy > far2:
                continue
            u, v = abs(dx * c + dy * s), abs(dy * c - dx * s)
            if u > hl + rad or v > hw + rad:
                continue
            if u <= hl or v <= hw:
                return False
            if corners is None:
                corners = [obj]
            else:
                corners.append(obj)
        if corners is None:
            return True
        self._place_box(x, y, th)
        for obj in corners:
            if fcl.collide(self._box, obj, self._request, self._result):
                self._result = fcl.CollisionResult()
                return False
        return True

    def _cell(self, i: int, j: int) -> tuple:
        """The obstacles a footprint centred in cell ``(i, j)`` can reach, each as
        ``(x, y, far^2, r, fcl object)``: beyond ``far`` from its centre the footprint is
        clear of it."""
        x0, y0 = i * _CELL, j * _CELL
        near = []
        for ox, oy, rad, obj in self._each:
            dx = max(x0 - ox, 0.0, ox - (x0 + _CELL))
            dy = max(y0 - oy, 0.0, oy - (y0 + _CELL))
            if dx * dx + dy * dy <= (rad + self._outer) ** 2:
                near.append((ox, oy, (rad + self._outer) ** 2, rad, obj))
        return tuple(near)

    def _place_box(self, x: float, y: float, th: float) -> None:
        """Move the footprint's box to ``(x, y, th)`` in place (no new transform)."""
        self._where[0], self._where[1] = x, y
        self._quat[0], self._quat[3] = math.cos(0.5 * th), math.sin(0.5 * th)
        self._box.setTranslation(self._where)
        self._box.setQuatRotation(self._quat)

    def _fcl_collides(self, obj: fcl.CollisionObject, tf: fcl.Transform | None) -> bool:
        if not self._objects:
            return False
        if tf is not None:
            obj.setTransform(tf)
        data = fcl.CollisionData(request=self._request)
        self._manager.collide(obj, data, fcl.defaultCollisionCallback)
        return bool(data.result.is_collision)

    # --- batches ----------------------------------------------------------------------

    def states_free(self, points: np.ndarray) -> np.ndarray:
        """``state_free`` for each row of an ``(M, 2+)`` array, as a bool array."""
        pts = np.asarray(points, dtype=float).reshape(-1, np.shape(points)[-1])
        self.checks += len(pts)
        if self.backend == "fcl":
            self.checks -= len(pts)
            return np.array([self.state_free(p) for p in pts], dtype=bool)
        xmin, ymin, xmax, ymax = self.cspace_bounds
        x, y = pts[:, 0], pts[:, 1]
        free = (x >= xmin - TOL) & (x <= xmax + TOL) & (y >= ymin - TOL) & (y <= ymax + TOL)
        for cx, cy, rad in self._discs:
            free &= (x - cx) ** 2 + (y - cy) ** 2 >= (rad - TOL) ** 2
        return free

    def segments_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``segment_free`` for each pair of rows of two ``(M, 2+)`` arrays."""
        a = np.asarray(a, dtype=float)[:, :2]
        b = np.asarray(b, dtype=float)[:, :2]
        if self.backend == "fcl":
            return np.array(
                [self.segment_free(p, q) for p, q in zip(a, b, strict=True)], dtype=bool
            )
        self.checks += len(a)
        if len(a) <= 64:  # a path's few segments: plain floats beat numpy's per-call cost
            return np.array(
                [
                    self._inside(ax, ay)
                    and self._inside(bx, by)
                    and _segment_clear(ax, ay, bx, by, self._discs)
                    for (ax, ay), (bx, by) in zip(a.tolist(), b.tolist(), strict=True)
                ],
                dtype=bool,
            )
        xmin, ymin, xmax, ymax = self.cspace_bounds
        free = np.ones(len(a), dtype=bool)
        for p in (a, b):
            free &= (
                (p[:, 0] >= xmin - TOL)
                & (p[:, 0] <= xmax + TOL)
                & (p[:, 1] >= ymin - TOL)
                & (p[:, 1] <= ymax + TOL)
            )
        d = b - a
        for cx, cy, rad in self._discs:
            t = segments_param(np.array([cx, cy]), a, b)
            px, py = a[:, 0] + t * d[:, 0] - cx, a[:, 1] + t * d[:, 1] - cy
            free &= px * px + py * py >= (rad - TOL) ** 2
        return free

    def path_free(self, path: np.ndarray) -> bool:
        """Whether every segment of a ``(K, 2+)`` path is free."""
        path = np.asarray(path, dtype=float)
        if len(path) == 0:
            return False
        if len(path) == 1:
            return self.state_free(path[0])
        return bool(np.all(self.segments_free(path[:-1], path[1:])))


def _segment_clear(
    ax: float, ay: float, bx: float, by: float, discs: list[tuple[float, float, float]]
) -> bool:
    """Plain-float closed form: the segment's nearest point to each centre is outside.

    The planners' inner loop, so :func:`~core.geometry.segment_closest` is written out in
    it, after a test that skips a disc lying wholly beside the segment's bounding box (no
    point of the segment is then nearer its centre than its radius)."""
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    inv = 1.0 / dd if dd > 0.0 else 0.0
    lox, hix = (ax, bx) if ax <= bx else (bx, ax)
    loy, hiy = (ay, by) if ay <= by else (by, ay)
    for cx, cy, rad in discs:
        r = rad - TOL
        if cx + r <= lox or cx - r >= hix or cy + r <= loy or cy - r >= hiy:
            continue
        t = ((cx - ax) * dx + (cy - ay) * dy) * inv
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        px, py = ax + t * dx - cx, ay + t * dy - cy
        if px * px + py * py < r * r:
            return False
    return True


def segments_in_collision(
    obstacles: np.ndarray,
    bounds: tuple[float, float, float, float],
    robot_radius: float,
    path: np.ndarray,
) -> int:
    """How many of a path's segments cut an obstacle or leave the bounds (exact; for the
    record of planners whose own checks may miss it, like ASIA's point-only test)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0
    exact = CollisionChecker(obstacles, bounds, robot_radius, backend="analytic")
    return int(np.sum(~exact.segments_free(path[:-1], path[1:])))
