"""Path planners behind one interface, with collision checking on disc obstacles.

    >>> from arena_planners import planners
    >>> problem = planners.Problem(start=(60, 240), goal=(580, 240),
    ...                            obstacles=[(320, 240, 35.5)], robot_radius=40)
    >>> plan = planners.make("tangent").plan(problem)
    >>> plan.solved, round(plan.length, 1)
    (True, 542.1)

A leaf package: it imports none of ``vision``, ``control`` or ``arena``.
"""

from functools import partial

from arena_planners.planners.asia import ASIA
from arena_planners.planners.asia_escape import ASIAEscape
from arena_planners.planners.base import Planner
from arena_planners.planners.collision import CollisionChecker
from arena_planners.planners.ompl_planners import PLANNERS_R2, PLANNERS_SE2, OMPLPlanner
from arena_planners.planners.problem import STATUSES, Plan, Problem, path_length
from arena_planners.planners.registry import (
    available,
    make,
    parameters,
    postprocessors,
    register,
    register_postprocessor,
)
from arena_planners.planners.shortcut import Shortcut
from arena_planners.planners.simplify import Simplify
from arena_planners.planners.tangent_graph import TangentGraph
from arena_planners.planners.trajopt import Refine, TrajOpt, UnicycleTrajOpt

register("asia", ASIA)
register("asia-segment", partial(ASIA, check="segment"))
register("asia-escape", ASIAEscape)
register("tangent", TangentGraph)
for _name, _cls in PLANNERS_R2.items():
    register(_name, partial(OMPLPlanner, planner=_cls))
for _name, (_cls, _space) in PLANNERS_SE2.items():
    register(_name, partial(OMPLPlanner, planner=_cls, space=_space))
register("trajopt", TrajOpt)
register("trajopt-unicycle", UnicycleTrajOpt)
register_postprocessor("shortcut", Shortcut)
register_postprocessor("simplify", Simplify)
register_postprocessor("trajopt", Refine)

__all__ = [
    "ASIA",
    "STATUSES",
    "ASIAEscape",
    "CollisionChecker",
    "OMPLPlanner",
    "Plan",
    "Planner",
    "Problem",
    "Shortcut",
    "Simplify",
    "TangentGraph",
    "available",
    "make",
    "parameters",
    "path_length",
    "postprocessors",
    "register",
    "register_postprocessor",
]
