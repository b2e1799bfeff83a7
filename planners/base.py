"""What every planner is: parameters stored at construction, the work done in ``plan``."""

from __future__ import annotations

import dataclasses
import time
from abc import ABC, abstractmethod

import numpy as np

from arena_planners.core.geometry import wrap_angle
from arena_planners.planners.collision import BACKENDS, CollisionChecker
from arena_planners.planners.problem import Plan, Problem, path_length


class Planner(ABC):
    """Base class: subclasses implement :meth:`_plan`; :meth:`plan` times the call.

    Like a scikit-learn estimator, the constructor only stores validated parameters, so a
    planner can be built from a config file by name (see :func:`planners.make`).
    """

    name = "planner"

    def __init__(self, backend: str = "analytic"):
        if backend not in BACKENDS:
            raise ValueError(
                f"{self.name}: unknown collision backend {backend!r}; choose from {BACKENDS}"
            )
        self.backend = backend

    def checker(self, problem: Problem) -> CollisionChecker:
        """The collision checker this planner uses on ``problem``."""
        return CollisionChecker(
            problem.obstacles,
            problem.bounds,
            problem.robot_radius,
            backend=self.backend,
            footprint=problem.footprint,
        )

    def plan(self, problem: Problem) -> Plan:
        """Solve ``problem``; never raises for a problem it cannot solve (see ``status``).

        ``time`` is the call's wall clock, less ``overhead_s`` where a planner reports
        process overhead that is not planning (the OMPL adapter's fork).
        """
        if not isinstance(problem, Problem):
            raise TypeError(
                f"{self.name}.plan expects a planners.Problem, got {type(problem).__name__}"
            )
        t0 = time.perf_counter()
        if _same_state(problem.start, problem.goal):  # already there: nothing to plan
            dims = min(len(problem.start), len(problem.goal))
            path = np.vstack([problem.start[:dims], problem.goal[:dims]])
            plan = solved_plan(path, {}, reason="the start is the goal")
        else:
            plan = self._plan(problem)
        elapsed = max(time.perf_counter() - t0 - plan.overhead_s, 0.0)
        reason = plan.reason
        if not plan.solved and not reason:  # a failure always says why
            reason = f"{self.name}: {plan.status} (the planner gave no reason)"
        return dataclasses.replace(plan, time=elapsed, planner=self.name, reason=reason)

    @abstractmethod
    def _plan(self, problem: Problem) -> Plan: ...

    def prepare(self, problem: Problem) -> None:
        """Do the one-time setup that ``plan`` would otherwise do on first use for problems
        like ``problem`` (e.g. build an NLP), so that it is not timed as planning. A
        harness calls it once before forking its trials."""
        return None  # most planners need none

    def get_params(self) -> dict:
        """The constructor's parameters and their current values."""
        import inspect

        return {
            k: getattr(self, k)
            for k in inspect.signature(type(self).__init__).parameters
            if k != "self" and hasattr(self, k)
        }

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({params})"


def _same_state(a: np.ndarray, b: np.ndarray) -> bool:
    """The same position, and the same heading where both give one."""
    if a[0] != b[0] or a[1] != b[1]:
        return False
    if len(a) == 3 and len(b) == 3:
        return wrap_angle(float(a[2] - b[2])) == 0.0
    return True  # a goal without a heading is reached at any heading


def solved_plan(
    path: np.ndarray,
    stats: dict,
    status: str = "exact",
    reason: str = "",
    collision_checks: int = 0,
    **fields,
) -> Plan:
    """A successful :class:`Plan` of ``path`` (time filled in by :meth:`Planner.plan`)."""
    path = np.asarray(path, dtype=float)
    return Plan(
        solved=True,
        path=path,
        length=path_length(path),
        time=0.0,
        status=status,
        reason=reason,
        stats=stats,
        collision_checks=collision_checks,
        **fields,
    )


def failed_plan(
    status: str,
    reason: str,
    stats: dict,
    path: np.ndarray | None = None,
    dims: int = 2,
    collision_checks: int = 0,
    **fields,
) -> Plan:
    """An unsuccessful :class:`Plan`; ``path`` may hold the partial path for inspection."""
    path = np.zeros((0, dims)) if path is None else np.asarray(path, dtype=float)
    return Plan(
        solved=False,
        path=path,
        length=float("inf"),
        time=0.0,
        status=status,
        reason=reason,
        stats=stats,
        collision_checks=collision_checks,
        **fields,
    )
