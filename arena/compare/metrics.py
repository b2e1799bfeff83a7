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


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a proportion ``k / n`` (95 % by default)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # at k = 0 and k = n the bound is exactly 0 or 1 (floating point lands a hair inside)
    lo = 0.0 if k == 0 else max(mid - half, 0.0)
    hi = 1.0 if k == n else min(mid + half, 1.0)
    return lo, hi


def median_interval(values, z: float = 1.96) -> tuple[float, float]:
    """A distribution-free interval for the median of ``values`` (95 % by default): the
    order statistics of ranks ``floor((n - z sqrt n) / 2)`` and ``ceil(1 + (n + z sqrt n)
    / 2)`` (1-based), which hold the median with at least that probability, by the
    binomial count of values below it (the normal approximation of its quantiles). With
    too few values for a bound, that end is nan."""
    v = np.sort(np.asarray([x for x in values if x is not None and math.isfinite(x)], float))
    n = len(v)
    if n == 0:
        return math.nan, math.nan
    half = z * math.sqrt(n)
    lo, hi = math.floor((n - half) / 2), math.ceil(1 + (n + half) / 2)
    return (float(v[lo - 1]) if lo >= 1 else math.nan, float(v[hi - 1]) if hi <= n else math.nan)
