"""OMPL's path simplifier for any planner's path: ``make("<planner>+simplify")``.

The same step the OMPL planners take by default (vertex reduction, shortcuts, B-spline
smoothing where the path stays valid), for paths from ASIA, the tangent graph, CasADi or
a user's planner, so that every planner can be compared simplified. Seeded by the problem,
it runs where the inner planner's OMPL plans would (its ``isolate``: this process unless
it asks for the helper process of :mod:`core.isolation`); the result is kept only if
it passes the exact check and is no longer.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from arena_planners.planners.base import Planner
from arena_planners.planners.problem import Plan, Problem


class Simplify(Planner):
    """Run ``inner``, then OMPL's ``PathSimplifier`` on its path (2-D paths; an SE(2)
    planner's path is returned as it is: the OMPL SE(2) planners simplify in their own
    space).

    Parameters
    ----------
    inner: the planner whose path is simplified.
    share: the share of the problem's time limit the simplifier may take (the inner
        planner's own time counts too: the whole call stays within the limit).
    """

    def __init__(self, inner: Planner, share: float = 0.2):
        super().__init__(inner.backend)
        if not 0 < share <= 1:
            raise ValueError(f"share must be in (0, 1], got {share!r}")
        self.inner = inner
        self.share = share
        self.name = f"{inner.name}+simplify"

    def prepare(self, problem: Problem) -> None:
        from arena_planners.planners import ompl_planners

        self.inner.prepare(problem)
        ompl_planners.warm(self._isolate)

    @property
    def _isolate(self) -> str:
        return getattr(self.inner, "isolate", "none")

    def _plan(self, problem: Problem) -> Plan:
        plan = self.inner.plan(problem)
        if not plan.solved or len(plan.path) < 3 or plan.path.shape[1] != 2:
            return plan
        from arena_planners.planners import ompl_planners

        budget = min(self.share * problem.time_limit, problem.time_limit - plan.time)
        args = (plan.path, problem, self.backend, budget)
        t0 = time.perf_counter()
        try:
            out = ompl_planners.run(ompl_planners.simplify_path, args, problem, self._isolate)
        except Exception as e:  # noqa: BLE001 - a failed simplification keeps the plan
            stats = {**plan.stats, "simplify_error": f"{type(e).__name__}: {e}"}
            return dataclasses.replace(plan, stats=stats, time=0.0, overhead_s=0.0)
        # the trip to a helper, left out of ``time`` as the OMPL planners do
        trip = 0.0
        if self._isolate != "none":
            trip = max(time.perf_counter() - t0 - out["time"], 0.0)
        stats = {**plan.stats, "simplify_time": out["time"], "nodes": len(out["path"])}
        better = out["valid"] and out["length"] <= plan.length
        return dataclasses.replace(
            plan,
            path=np.asarray(out["path"], dtype=float) if better else plan.path,
            length=out["length"] if better else plan.length,
            time=0.0,
            stats=stats,
            collision_checks=plan.collision_checks + out["collision_checks"],
            trajectory=None,
            overhead_s=plan.overhead_s + trip,
            raw_path=plan.path,
            raw_length=plan.length,
        )
