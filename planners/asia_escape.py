"""``asia-escape``: ASIA that leaves local minima instead of oscillating in them.

Two changes to the course report's ASIA (planners/asia.py), both aimed at its failures:

- it samples the whole circle (``total_radian = 2 pi``), still in order of increasing
  angle from the goal direction, and checks each step's segment for the disc robot;
- it remembers where it has been: a sample closer than ``revisit_radius`` to any point it
  has visited is taboo. Blocked ahead and barred from going back, the walk slides along the
  obstacle's boundary (as a Bug algorithm does) until the goal direction opens again; at a
  dead end (every sample blocked or taboo) it steps back along its path and tries from
  there, a depth-first search over the arc samples that leaves any local minimum a route
  out of which exists at the sampling resolution.

A final greedy shortcut (``smooth=True``) removes the detours that the boundary walk leaves.
"""

from __future__ import annotations

import math

from arena_planners.planners.asia import ASIA
from arena_planners.planners.base import solved_plan
from arena_planners.planners.collision import CollisionChecker
from arena_planners.planners.problem import Plan, Problem
from arena_planners.planners.shortcut import greedy_shortcut


class ASIAEscape(ASIA):
    """ASIA with whole-circle sampling, segment checks and a taboo memory.

    Parameters are ASIA's (``check`` is always ``"segment"``), plus ``smooth``: shortcut
    the finished path greedily with exact segment checks.
    """

    name = "asia-escape"

    def __init__(
        self,
        sampling_distance: float = 20.0,
        sampling_interval: float = math.pi / 16,
        max_iterations: int = 2000,
        revisit_radius: float | None = None,
        smooth: bool = True,
        backend: str = "analytic",
    ):
        super().__init__(
            sampling_distance=sampling_distance,
            sampling_interval=sampling_interval,
            total_radian=2 * math.pi,
            max_iterations=max_iterations,
            check="segment",
            revisit_radius=revisit_radius,
            backend=backend,
        )
        self.smooth = smooth

    def _accept(
        self,
        checker: CollisionChecker,
        current: tuple[float, float],
        p: tuple[float, float],
        visited,
    ) -> bool:
        if visited.near(p):
            return False  # taboo: been there
        return checker.segment_free(current, p)

    def _on_oscillation(self) -> bool:
        return True  # the taboo test already keeps the walk off its own track

    def _backtrack(self, path: list[tuple[float, float]]) -> bool:
        if len(path) < 2:
            return False
        path.pop()
        return True

    def _plan(self, problem: Problem) -> Plan:
        checker = self.checker(problem)
        plan = self.path_track(problem, checker)
        if not (plan.solved and self.smooth):
            return plan
        path = greedy_shortcut(plan.path, checker)
        stats = dict(plan.stats, nodes=len(path), segments_in_collision=0)
        return solved_plan(path, stats, plan.status, plan.reason, collision_checks=checker.checks)
