"""One function per metric, computed from a trial's result, so that the harness, the
report, the notebook and the tests share them."""

from __future__ import annotations

import math

import numpy as np

from arena_planners.core.geometry import segments_distance, wrap_angles


def length_ratio(length: float, optimum: float) -> float:
    """A path's length over the exact shortest (``tangent``); nan when either is missing."""
    if not (math.isfinite(length) and math.isfinite(optimum)) or optimum <= 0:
        return math.nan
    return length / optimum


def min_clearance(path: np.ndarray, obstacles: np.ndarray, robot_radius: float) -> float:
    """Smallest gap between the disc robot, anywhere along the path's segments, and any
    obstacle (negative when it cuts one), px."""
    path = np.asarray(path, dtype=float)[:, :2]
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    if len(path) < 2 or len(obstacles) == 0:
        return math.inf
    best = math.inf
    for x, y, r in obstacles:
        gap = segments_distance(np.array([x, y]), path[:-1], path[1:]) - r - robot_radius
        best = min(best, float(gap.min()))
    return best


def total_turning(path: np.ndarray) -> float:
    """Sum of the absolute heading changes between consecutive segments, rad."""
    path = np.asarray(path, dtype=float)[:, :2]
    d = np.diff(path, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    if len(d) < 2:
        return 0.0
    heading = np.arctan2(d[:, 1], d[:, 0])
    return float(np.sum(np.abs(wrap_angles(np.diff(heading)))))


def cuts_obstacle(
    path: np.ndarray,
    obstacles: np.ndarray,
    robot_radius: float,
    bounds: tuple[float, float, float, float],
) -> bool:
    """Whether a segment cuts an obstacle although its end points are free: what the
    course report's point-only check cannot see."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return False
    from arena_planners.planners import CollisionChecker  # (the planners load with it)

    checker = CollisionChecker(obstacles, bounds, robot_radius, backend="analytic")
    points_ok = checker.states_free(path)
    segments_ok = checker.segments_free(path[:-1], path[1:])
    return bool(np.any(~segments_ok & points_ok[:-1] & points_ok[1:]))


def leaves_bounds(
    path: np.ndarray, robot_radius: float, bounds: tuple[float, float, float, float]
) -> bool:
    """Whether the disc robot leaves the bounds anywhere on the path."""
    path = np.asarray(path, dtype=float)[:, :2]
    if len(path) == 0:
        return False
    xmin, ymin, xmax, ymax = bounds
    r = robot_radius
    return bool(
        np.any(path[:, 0] < xmin + r - 1e-6)
        or np.any(path[:, 0] > xmax - r + 1e-6)
        or np.any(path[:, 1] < ymin + r - 1e-6)
        or np.any(path[:, 1] > ymax - r + 1e-6)
    )


def wilson(k: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of a proportion ``k / n``
    (:func:`arena.compare.stats.rate_interval`)."""
    from arena_planners.arena.compare.stats import rate_interval

    return rate_interval(k, n, "wilson")


def median_interval(values) -> tuple[float, float]:
    """A distribution-free 95 % interval for the median of ``values``: the order
    statistics that hold it whatever the distribution
    (:func:`arena.compare.stats.median_interval`); an end with too few values is nan."""
    from arena_planners.arena.compare.stats import median_interval as interval

    return interval(values)
