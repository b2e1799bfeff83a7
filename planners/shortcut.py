"""Shortcut post-processing for any planner's path: ``make("<planner>+shortcut")``.

From each kept point, jump to the farthest later point the robot can reach in a straight,
exactly checked segment (greedy visibility); then, optionally, seeded random shortcuts
between points on the path's segments. Never longer than the input (triangle inequality),
and never introduces a colliding segment.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from arena_planners.planners.base import Planner
from arena_planners.planners.collision import CollisionChecker, segments_in_collision
from arena_planners.planners.problem import Plan, Problem, path_length


def greedy_shortcut(path: np.ndarray, checker: CollisionChecker) -> np.ndarray:
    """Keep only the points needed: from each, go to the farthest visible later point.

    A segment of the input that itself collides (a point-checked planner's) is kept as it
    is: shortcutting cannot mend it, and it stays visible to the harness.
    """
    path = np.asarray(path, dtype=float)
    if len(path) <= 2:
        return path.copy()
    keep = [0]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not checker.segment_free(path[i], path[j]):
            j -= 1
        keep.append(j)
        i = j
    return path[keep]


def random_shortcut(
    path: np.ndarray, checker: CollisionChecker, iterations: int, rng: np.random.Generator
) -> np.ndarray:
    """Try ``iterations`` shortcuts between two random points on the path's segments."""
    path = np.asarray(path, dtype=float).copy()
    for _ in range(iterations):
        if len(path) < 3:
            break
        seg = np.hypot(*np.diff(path[:, :2], axis=0).T)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        s1, s2 = np.sort(rng.uniform(0.0, cum[-1], 2))
        i, j = np.searchsorted(cum, [s1, s2], side="right") - 1
        i, j = min(i, len(seg) - 1), min(j, len(seg) - 1)
        if j <= i:
            continue
        p = path[i] + (s1 - cum[i]) / max(seg[i], 1e-12) * (path[i + 1] - path[i])
        q = path[j] + (s2 - cum[j]) / max(seg[j], 1e-12) * (path[j + 1] - path[j])
        if not (checker.segment_free(path[i], p) and checker.segment_free(q, path[j + 1])):
            continue  # the pieces kept must be free too (they are, on a free path)
        if np.hypot(*(q - p)[:2]) < s2 - s1 - 1e-9 and checker.segment_free(p, q):
            path = np.vstack([path[: i + 1], p, q, path[j + 1 :]])
    return path


class Shortcut(Planner):
    """Run ``inner``, then shortcut its path.

    Parameters
    ----------
    inner: the planner whose path is shortened.
    shortcut_iterations: random shortcuts after the greedy pass (seeded by the problem).
    """

    def __init__(self, inner: Planner, shortcut_iterations: int = 0):
        super().__init__(inner.backend)
        if not (isinstance(shortcut_iterations, int) and shortcut_iterations >= 0):
            raise ValueError("shortcut_iterations must be an integer >= 0")
        self.inner = inner
        self.shortcut_iterations = shortcut_iterations
        self.name = f"{inner.name}+shortcut"

    def prepare(self, problem: Problem) -> None:
        self.inner.prepare(problem)

    def _plan(self, problem: Problem) -> Plan:
        plan = self.inner.plan(problem)
        if len(plan.path) < 3:
            return plan
        checker = self.checker(problem)
        path = greedy_shortcut(plan.path, checker)
        if self.shortcut_iterations:
            rng = np.random.default_rng([problem.seed, 0x5C])
            path = random_shortcut(path, checker, self.shortcut_iterations, rng)
        stats = dict(plan.stats)
        stats["nodes_before_shortcut"] = len(plan.path)
        stats["nodes"] = len(path)
        if "segments_in_collision" in stats:
            stats["segments_in_collision"] = segments_in_collision(
                problem.obstacles, problem.bounds, problem.robot_radius, path
            )
        return dataclasses.replace(
            plan,
            path=path,
            length=path_length(path) if plan.solved else float("inf"),
            time=0.0,
            stats=stats,
            collision_checks=plan.collision_checks + checker.checks,
            trajectory=None,  # the shortcut path is not the inner plan's timing
            overhead_s=0.0,  # the inner plan's time already leaves its overhead out
        )
