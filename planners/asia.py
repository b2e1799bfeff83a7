"""ASIA, the Arc Sampling and Iterative Algorithm (course report, section 3).

From the current point, ASIA samples points on an arc of radius ``sampling_distance``
around the direction to the goal and moves to the first sample that lies in free space,
then repeats until the goal is closer than the sampling distance. The report's four sub
functions are here under their names, and the planner runs them in the report's order:
:func:`sampling_array` (step 1), :func:`get_angle_rotation` and :func:`rotation_array`
(step 2, eq. 3.1-3.2), and :meth:`ASIA.path_track` (steps 3-4).

Faithful means its failure modes are kept, and reported rather than hidden:

- ``no free sample``: every sample on the arc is blocked;
- ``oscillation``: the walk came back to where it had been (a local minimum, e.g. the
  inside of a U);
- ``iteration limit``;
- the report checks sample *points* only, so a path may cut an obstacle's edge between two
  points; ``stats["segments_in_collision"]`` counts such segments.

The variants that fix these are separate planners: ``asia-segment`` checks each step's
whole segment for the disc robot, ``asia-escape`` (planners/asia_escape.py) also leaves
local minima.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from arena_planners.planners.base import Planner, failed_plan, solved_plan
from arena_planners.planners.collision import CollisionChecker, segments_in_collision
from arena_planners.planners.problem import Plan, Problem

CHECKS = ("point", "segment")


def sampling_array(sampling_distance: float, interval: float, total: float) -> np.ndarray:
    """Step 1: samples in the body frame (x towards the goal), ``(M, 2)``.

    Spaced by ``interval`` over ``total`` radians, in order of increasing angle from the
    goal direction: 0, +d, -d, +2d, -2d, ...
    """
    n = int(math.floor(total / 2 / interval + 1e-9))
    angles = [0.0]
    for k in range(1, n + 1):
        angles += [k * interval, -k * interval]
    if (
        total >= 2 * math.pi - 1e-9
        and len(angles) > 1
        and math.isclose(abs(angles[-1]), math.pi, abs_tol=1e-9)
    ):
        angles.pop()  # +pi and -pi are the same sample on a full circle
    a = np.array(angles)
    return sampling_distance * np.column_stack([np.cos(a), np.sin(a)])


def get_angle_rotation(current: tuple[float, float], goal: tuple[float, float]) -> float:
    """Step 2, the body frame: its x axis points from the current point to the goal."""
    return math.atan2(goal[1] - current[1], goal[0] - current[0])


def rotation_array(samples, theta: float, origin: tuple[float, float]) -> list[tuple[float, float]]:
    """Step 2: the samples ``(x', y')`` from the body frame into the image frame, rotated by
    ``theta`` (eq. 3.1) and moved to ``origin`` (eq. 3.2). Plain floats: a few points a
    step, where numpy's per-call cost would dominate."""
    c, s = math.cos(theta), math.sin(theta)
    x0, y0 = float(origin[0]), float(origin[1])
    return [(bx * c - by * s + x0, bx * s + by * c + y0) for bx, by in samples]  # eq. 3.1-3.2


class ASIA(Planner):
    """The course report's ASIA (``check="point"``) or its segment-checked variant.

    Parameters
    ----------
    sampling_distance: radius of the sampling arc, px (the step length).
    sampling_interval: angle between neighbouring samples, rad.
    total_radian: the arc's total angle, rad (pi: the half circle ahead; 2 pi: all round).
    max_iterations: steps before giving up.
    check: ``"point"`` (the report: each sample point must be free) or ``"segment"`` (the
        whole step, and the last one to the goal, must be free for the disc robot).
    revisit_radius: a step landing closer than this to an earlier path point (other than
        the current one) is an oscillation, px; default half the sampling distance.
    backend: collision backend, ``"analytic"`` or ``"fcl"``.
    """

    name = "asia"

    def __init__(
        self,
        sampling_distance: float = 20.0,
        sampling_interval: float = math.pi / 8,
        total_radian: float = math.pi,
        max_iterations: int = 500,
        check: str = "point",
        revisit_radius: float | None = None,
        backend: str = "analytic",
    ):
        super().__init__(backend)
        if not sampling_distance > 0:
            raise ValueError(f"{self.name}: sampling_distance must be > 0, got {sampling_distance}")
        if not 0 < sampling_interval <= math.pi:
            raise ValueError(
                f"{self.name}: sampling_interval must be in (0, pi], got {sampling_interval}"
            )
        if not 0 <= total_radian <= 2 * math.pi:
            raise ValueError(f"{self.name}: total_radian must be in [0, 2 pi], got {total_radian}")
        if not (isinstance(max_iterations, int) and max_iterations > 0):
            raise ValueError(f"{self.name}: max_iterations must be a positive integer")
        if check not in CHECKS:
            raise ValueError(f"{self.name}: check must be one of {CHECKS}, got {check!r}")
        self.sampling_distance = float(sampling_distance)
        self.sampling_interval = float(sampling_interval)
        self.total_radian = float(total_radian)
        self.max_iterations = max_iterations
        self.check = check
        self.revisit_radius = revisit_radius

    # --- hooks the escape variant overrides -------------------------------------------

    def _accept(
        self,
        checker: CollisionChecker,
        current: tuple[float, float],
        p: tuple[float, float],
        visited: _Visited,
    ) -> bool:
        """Step 3's test: is sample ``p`` in free space (or, checking segments, the step)?"""
        if self.check == "segment":
            return checker.segment_free(current, p)
        return checker.state_free(p)

    def _on_oscillation(self) -> bool:
        """Return True to carry on (the escape variant), False to report failure."""
        return False

    def _backtrack(self, path: list[tuple[float, float]]) -> bool:
        """At a dead end: return True after stepping back along ``path`` (the escape
        variant), False to report failure."""
        return False

    # --- the algorithm ----------------------------------------------------------------

    def _plan(self, problem: Problem) -> Plan:
        return self.path_track(problem, self.checker(problem))

    def path_track(self, problem: Problem, checker: CollisionChecker) -> Plan:
        """Steps 3-4: take the first free sample as the next path point; iterate."""
        goal = (float(problem.goal[0]), float(problem.goal[1]))
        current = (float(problem.start[0]), float(problem.start[1]))
        samples = _samples(self.sampling_distance, self.sampling_interval, self.total_radian)
        revisit = (
            0.5 * self.sampling_distance if self.revisit_radius is None else self.revisit_radius
        )
        visited = _Visited(revisit)
        visited.add(current)
        path = [current]
        stats = {"iterations": 0, "samples": 0}

        def finish(reason: str | None = None) -> Plan:
            pts = np.array(path)
            stats.update(
                nodes=len(pts),
                segments_in_collision=segments_in_collision(
                    problem.obstacles, problem.bounds, problem.robot_radius, pts
                ),
            )
            if reason is None:
                return solved_plan(pts, stats, collision_checks=checker.checks)
            return failed_plan("failed", reason, stats, path=pts, collision_checks=checker.checks)

        for _ in range(self.max_iterations):
            stats["iterations"] += 1
            if math.dist(current, goal) < self.sampling_distance:
                if current == goal:
                    return finish()
                if self.check == "point" or checker.segment_free(current, goal):
                    path.append(goal)
                    return finish()
            theta = get_angle_rotation(current, goal)
            chosen = None
            for p in rotation_array(samples, theta, current):  # step 3: the first free one
                stats["samples"] += 1
                if self._accept(checker, current, p, visited):
                    chosen = p
                    break
            if chosen is None:
                if self._backtrack(path):
                    current = path[-1]
                    continue
                return finish(f"no free sample around ({current[0]:.1f}, {current[1]:.1f})")
            if visited.near(chosen) and not self._on_oscillation():
                path.append(chosen)
                return finish(
                    f"oscillation in a local minimum near ({chosen[0]:.1f}, {chosen[1]:.1f})"
                )
            path.append(chosen)
            visited.add(chosen)
            current = chosen
        return finish(f"iteration limit ({self.max_iterations}) reached")


@lru_cache(maxsize=64)
def _samples(distance: float, interval: float, total: float) -> tuple[tuple[float, float], ...]:
    """:func:`sampling_array` as plain floats, built once per parameter set."""
    return tuple(tuple(p) for p in sampling_array(distance, interval, total).tolist())


class _Visited:
    """The path points so far, hashed on a grid: "was I within ``radius`` of here?"."""

    def __init__(self, radius: float):
        self.radius = radius
        self._cells: dict[tuple[int, int], list[tuple[float, float]]] = {}

    def add(self, p: tuple[float, float]) -> None:
        key = (int(math.floor(p[0] / self.radius)), int(math.floor(p[1] / self.radius)))
        self._cells.setdefault(key, []).append(p)

    def near(self, p: tuple[float, float]) -> bool:
        kx, ky = int(math.floor(p[0] / self.radius)), int(math.floor(p[1] / self.radius))
        r2 = self.radius * self.radius
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for q in self._cells.get((kx + dx, ky + dy), ()):
                    if (q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2 < r2:
                        return True
        return False
