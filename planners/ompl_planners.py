"""OMPL's own planners (``ompl`` 2.0 wheels) behind the common interface.

One adapter, :class:`OMPLPlanner`, sets up what OMPL separates: a state space (R^2 for a
disc robot, Dubins or Reeds-Shepp SE(2) for paths a car-like or differential drive can
follow with heading), a state validity checker and a motion validator that ask this
package's :class:`~planners.collision.CollisionChecker` (exact segment checks in R^2), the
path-length objective, and a termination condition.

Facts about OMPL 2.0.1's Python bindings that shape it:

- ``ompl.util.RNG.setSeed`` restarts the generator that seeds every OMPL object drawing
  random numbers (it also logs "random number generation already started", silenced here).
  Each plan calls it with the problem's seed, then makes every such object afresh (space,
  samplers, planner, simplifier): the same seed gives the same path for runs bounded by
  iterations (``max_checks``) in any process, whatever it planned before.
- So plans need no fresh process, and by default (``isolate="none"``) they run in the
  caller, at next to no cost above the planning itself. A crash inside OMPL would then
  take the caller down, which is why isolation is there to be asked for: ``"worker"``
  plans in a warm helper process that outlives one plan (:mod:`core.isolation`: two
  wake-ups across processes a plan; a crash or a hang is then a failed plan and a new
  helper answers the next), ``"fork"`` in a fresh child of that helper for every plan
  (the docs' planner benchmarks measure all three). The comparison
  harness needs neither: each of its trials runs in a process of its own, so a crash there
  is a failed trial, never a dead sweep. Isolated plans report the planning inside the
  helper as ``time`` (the rest is in ``Plan.overhead_s``). ``solve`` holds the GIL: plans
  in one process run one at a time.
- A termination condition written in Python hangs PRM and PRM* inside ``solve`` (they grow
  the roadmap in a thread of their own, which waits for the GIL that ``solve`` holds).
  So a budgeted PRM or PRM* grows its roadmap with OMPL's ``growRoadmapPtc`` on the
  calling thread until the budget is spent, lets ``solve`` join the start and goal to it
  (with a condition that is already true, so it grows no more), and the query is the
  shortest path over OMPL's roadmap (:func:`_roadmap_query`): what PRM's query does, on the
  same graph, without a thread racing it. FMT plans on one thread and takes the budget
  as the RRTs do (without it, FMT goes on adding samples until the clock stops it).
- OMPL does not count calls to a Python motion validator: the adapter counts them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from arena_planners.core import isolation
from arena_planners.planners.base import Planner, failed_plan
from arena_planners.planners.collision import CollisionChecker
from arena_planners.planners.problem import Plan, Problem, path_length

#: registry name -> OMPL geometric planner class name
PLANNERS_R2 = {
    "rrtstar": "RRTstar",
    "prm": "PRM",
    "prmstar": "PRMstar",
    "rrtconnect": "RRTConnect",
    "informedrrtstar": "InformedRRTstar",
    "bitstar": "BITstar",
    "fmt": "FMT",
}
#: registry name -> (OMPL planner, state space)
PLANNERS_SE2 = {
    "rrtstar-dubins": ("RRTstar", "dubins"),
    "rrtstar-reedsshepp": ("RRTstar", "reedsshepp"),
    "rrtconnect-dubins": ("RRTConnect", "dubins"),
    "rrtconnect-reedsshepp": ("RRTConnect", "reedsshepp"),
}
#: the planners whose best cost is not polled (a roadmap's solve deadlocks on a Python
#: condition; FMT answers once, nothing to poll)
_NO_PYTHON_PTC = {"PRM", "PRMstar", "FMT"}
#: the roadmap planners a check budget grows outside ``solve`` (:func:`_roadmap_solve`)
_ROADMAP = {"PRM", "PRMstar"}
_OPTIMIZING = {"RRTstar", "PRMstar", "InformedRRTstar", "BITstar", "FMT"}
_STATUS = {"Exact solution": "exact", "Approximate solution": "approximate", "Timeout": "timeout"}


class OMPLPlanner(Planner):
    """An OMPL geometric planner on this package's collision checker.

    Parameters
    ----------
    planner: OMPL class name (``"RRTstar"``, ``"PRM"``, ...); set by the registry names.
    space: ``"r2"``, ``"dubins"`` or ``"reedsshepp"``.
    range: maximum edge length, px (``None``: OMPL's default, a fraction of the space).
    goal_bias: probability of sampling the goal (RRT family; ``None``: OMPL's 0.05).
    simplify: run OMPL's ``PathSimplifier`` on the solution (vertex reduction, shortcuts,
        B-spline smoothing where it stays valid), as OMPL's users do; its time is planning
        time, and the path before it is kept as ``Plan.raw_path`` / ``raw_length``.
    cost_threshold: stop an optimizing planner once its path is this short, px.
    max_checks: stop after this many collision checks (a deterministic budget; every
        OMPL planner). With it, the same seed gives the
        same path; PRM and PRM* grow their roadmap to it, then answer the query.
    num_samples: FMT's sample count.
    turning_radius: minimum turning radius for Dubins / Reeds-Shepp spaces, px.
    resolution: SE(2) motions are checked every ``resolution`` px along the curve.
    isolate: where plans run: ``"none"`` (this process, the fastest), ``"worker"`` (a warm
        helper process: a crash or hang in OMPL is a failed plan, not a dead caller), or
        ``"fork"`` (a fresh child of that helper for every plan). ``True`` means
        ``"worker"``, ``False`` ``"none"``.
    backend: collision backend, ``"analytic"`` or ``"fcl"``.
    """

    name = "ompl"

    def __init__(
        self,
        planner: str = "RRTstar",
        space: str = "r2",
        range: float | None = None,
        goal_bias: float | None = None,
        simplify: bool = True,
        cost_threshold: float | None = None,
        max_checks: int | None = None,
        num_samples: int | None = None,
        turning_radius: float = 40.0,
        resolution: float = 2.0,
        isolate: bool | str = "none",
        backend: str = "analytic",
    ):
        super().__init__(backend)
        known = set(PLANNERS_R2.values())
        if planner not in known:
            raise ValueError(f"unknown OMPL planner {planner!r}; supported: {sorted(known)}")
        if space not in ("r2", "dubins", "reedsshepp"):
            raise ValueError(f"space must be 'r2', 'dubins' or 'reedsshepp', got {space!r}")
        if max_checks is not None and not (isinstance(max_checks, int) and max_checks > 0):
            raise ValueError(f"max_checks must be a positive integer, got {max_checks!r}")
        if num_samples is not None and planner != "FMT":
            raise ValueError("num_samples applies to FMT only")
        for pname, value in (("range", range), ("cost_threshold", cost_threshold)):
            if value is not None and not value > 0:
                raise ValueError(f"{pname} must be > 0, got {value!r}")
        if goal_bias is not None and not 0 <= goal_bias <= 1:
            raise ValueError(f"goal_bias must be in [0, 1], got {goal_bias!r}")
        if not turning_radius > 0 or not resolution > 0:
            raise ValueError("turning_radius and resolution must be > 0")
        self.planner = planner
        self.space = space
        self.range = range
        self.goal_bias = goal_bias
        self.simplify = simplify
        self.cost_threshold = cost_threshold
        self.max_checks = max_checks
        self.num_samples = num_samples
        self.turning_radius = float(turning_radius)
        self.resolution = float(resolution)
        self.isolate = _isolation_mode(isolate)

    def prepare(self, problem: Problem | None) -> None:
        """Start the helper process plans run in (once per thread)."""
        warm(self.isolate)

    def _plan(self, problem: Problem) -> Plan:
        t0 = time.perf_counter()
        try:
            result = run(_solve_safely, (self, problem), problem, self.isolate)
        except isolation.IsolationError as e:  # a crash or hang in the helper
            status = "timeout" if str(e).startswith("timeout") else "failed"
            result = Solved(status, error=f"OMPL {e}")
        stats = result.stats
        counts = {"collision_checks": result.collision_checks}
        if self.isolate != "none" and "time_inside" in stats:
            # the trip to the helper is an artefact of isolation: Planner.plan leaves it out
            # of ``time``
            counts["overhead_s"] = max(time.perf_counter() - t0 - stats["time_inside"], 0.0)
        dims = 2 if self.space == "r2" else 3
        if result.error is not None:  # OMPL raised, crashed or hung
            return failed_plan(result.status, result.error, stats, dims=dims, **counts)
        path = np.asarray(result.path, dtype=float).reshape(-1, dims)
        status = result.status
        if status == "exact" and len(path) < 2:
            reason = f"OMPL reported an exact solution of {len(path)} states"
            return failed_plan("failed", reason, stats, path=path, dims=dims, **counts)
        if status == "exact" and not result.valid:
            reason = "OMPL returned a path that fails the exact check"
            return failed_plan("failed", reason, stats, path=path, dims=dims, **counts)
        if status != "exact":
            reason = result.reason or f"OMPL: {status}"
            return failed_plan(status, reason, stats, path=path, dims=dims, **counts)
        raw = result.raw_path
        return Plan(
            solved=True,
            path=path,
            length=result.length,
            time=0.0,
            status=status,
            stats=stats,
            raw_path=None if raw is None else np.asarray(raw, dtype=float).reshape(-1, dims),
            raw_length=result.raw_length,
            **counts,
        )


#: s an isolated plan may overrun its time limit before it counts as hung (twice the limit
#: and this): a plan stopped by collision checks alone has no limit of its own to keep
HANG_GRACE = 10.0


def helper_timeout(problem: Problem) -> float:
    """The wall time after which an isolated plan is taken as hung and its helper killed."""
    return 2 * problem.time_limit + HANG_GRACE


#: the values ``OMPLPlanner(isolate=...)`` takes
ISOLATION = ("none", "worker", "fork")
#: in-process plans, one at a time (seeding, then making OMPL's objects)
_in_process = isolation.ForkSafeLock()


def _isolation_mode(isolate: bool | str) -> str:
    if isolate is True:
        return "worker"
    if isolate is False:
        return "none"
    if isolate not in ISOLATION:
        raise ValueError(f"isolate must be one of {ISOLATION} (or True / False), got {isolate!r}")
    return isolate


def run(fn, args: tuple, problem: Problem, isolate: str):
    """``fn(*args)``, OMPL work for ``problem``, where ``isolate`` says: in this process
    (one at a time, OMPL's log level left as it was) or in the helper process
    (:func:`core.isolation.call`, which raises ``IsolationError`` for a crash or hang)."""
    if isolate != "none":
        return isolation.call(fn, args, helper_timeout(problem), _PRELOAD, isolate == "fork")
    level = ou.getLogLevel()
    try:
        with _in_process.lock:
            return fn(*args)
    finally:
        ou.setLogLevel(level)


def warm(isolate: str) -> None:
    """Start this thread's helper process now if ``isolate`` plans there."""
    if isolate != "none":
        isolation.warm(_PRELOAD)


_PRELOAD = ("arena_planners.planners.ompl_planners",)


def _setup(space_name: str, planner, problem: Problem, checker: CollisionChecker, deadline: float):
    """OMPL's state space (R2, Dubins or Reeds-Shepp) with this package's exact checks:
    ``(SimpleSetup, SpaceInformation, space, counts)``, ``counts`` the checks made. Past
    ``deadline`` (a ``time.perf_counter()`` instant) every state and motion reads as
    invalid: OMPL's inner loops (RRT-Connect's connect, a long motion's check) look at no
    stop condition, but they stop at an invalid state, so the plan ends in time."""
    se2 = space_name != "r2"
    xmin, ymin, xmax, ymax = (
        problem.cspace_bounds if not (se2 and problem.footprint) else problem.bounds
    )
    bounds = ob.RealVectorBounds(2)
    bounds.low = [xmin, ymin]
    bounds.high = [xmax, ymax]
    if se2:
        space = (
            ob.DubinsStateSpace(planner.turning_radius)
            if space_name == "dubins"
            else ob.ReedsSheppStateSpace(planner.turning_radius)
        )
    else:
        space = ob.RealVectorStateSpace(2)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    counts = {"states": 0, "motions": 0}

    if se2:
        free = checker.pose_free if problem.footprint is not None else checker.state_free

        def valid(s) -> bool:
            counts["states"] += 1
            return time.perf_counter() < deadline and free((s.getX(), s.getY(), s.getYaw()))

        ss.setStateValidityChecker(valid)
        si.setStateValidityCheckingResolution(planner.resolution / space.getMaximumExtent())
    else:
        point, segment = checker.state_free, checker.segment_free_xy

        def valid(s) -> bool:
            counts["states"] += 1
            return time.perf_counter() < deadline and point((s[0], s[1]))

        ss.setStateValidityChecker(valid)

        class ExactSegments(ob.MotionValidator):
            def checkMotion(self, s1, s2, *rest) -> bool:
                counts["motions"] += 1
                return time.perf_counter() < deadline and segment(s1[0], s1[1], s2[0], s2[1])

        si.setMotionValidator(ExactSegments(si))
    return ss, si, space, counts


def simplify_path(path: np.ndarray, problem: Problem, backend: str, max_time: float) -> dict:
    """OMPL's ``PathSimplifier`` on any planner's ``(K, 2)`` path, seeded by the problem
    (run it through :func:`run`): ``{"path", "length", "valid", "collision_checks",
    "time"}``."""
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(problem.seed) + 1)
    checker = CollisionChecker(
        problem.obstacles, problem.bounds, problem.robot_radius, backend=backend
    )
    # (the simplifier stops at its own time; the deadline is a net past it)
    deadline = time.perf_counter() + 2 * max(max_time, _MIN_SIMPLIFY) + 1.0
    ss, si, space, counts = _setup("r2", None, problem, checker, deadline)
    geometric = og.PathGeometric(si)
    state = space.allocState()
    for x, y in np.asarray(path, dtype=float)[:, :2]:
        state[0], state[1] = float(x), float(y)
        geometric.append(state)
    t0 = time.perf_counter()
    og.PathSimplifier(si).simplify(geometric, max(max_time, _MIN_SIMPLIFY))
    _smooth_tight(si, geometric)
    elapsed = time.perf_counter() - t0
    states, length = _states(geometric, False, 1.0)
    return {
        "path": states,
        "length": length,
        "valid": _valid(states, checker, problem, False),
        "collision_checks": counts["states"] + counts["motions"],
        "time": elapsed,
    }


@dataclass
class Solved:
    """One OMPL run's answer, as plain data (picklable: it crosses from the helper)."""

    status: str
    time: float = 0.0
    reason: str | None = None
    path: list = field(default_factory=list)
    length: float = math.inf
    #: whether ``path`` passes the exact check of the problem
    valid: bool = False
    collision_checks: int = 0
    #: the path before simplification (when the planner simplifies)
    raw_path: list | None = None
    raw_length: float | None = None
    stats: dict = field(default_factory=dict)
    #: what OMPL (or the helper) raised, crashed or hung with: the run then failed
    error: str | None = None


def _solve_safely(planner: OMPLPlanner, problem: Problem) -> Solved:
    """:func:`_solve`, with anything OMPL (or its bindings) raises as a failed result."""
    try:
        return _solve(planner, problem)
    except Exception as e:  # noqa: BLE001 - a planner answers with a Plan, never raises
        return Solved("failed", error=f"OMPL raised {type(e).__name__}: {e}")


def _solve(planner: OMPLPlanner, problem: Problem) -> Solved:
    """Set up and run OMPL, then simplify and check its path. ``stats["time_inside"]`` is
    all of it: setting up, solving, simplifying, checking."""
    started = time.perf_counter()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(problem.seed) + 1)  # OMPL takes 0 as "pick one at random"
    checker = CollisionChecker(
        problem.obstacles,
        problem.bounds,
        problem.robot_radius,
        backend=planner.backend,
        footprint=problem.footprint,
    )
    limit = problem.time_limit if planner.max_checks is None else 2 * problem.time_limit
    ss, si, space, counts = _setup(
        planner.space, planner, problem, checker, started + limit * _CHECK_SHARE
    )

    def checks() -> int:
        return counts["states"] + counts["motions"]

    se2 = planner.space != "r2"
    start, goal = _endpoints(space, problem, se2)
    refused = _unfree_endpoint(si, start, goal) if se2 else None
    if refused is not None:
        inside = time.perf_counter() - started
        return Solved("failed", inside, refused, collision_checks=checks(),
                      stats={"time_inside": inside})  # fmt: skip
    ss.setStartAndGoalStates(start, goal)
    objective = ob.PathLengthOptimizationObjective(si)
    if planner.cost_threshold is not None:
        objective.setCostThreshold(ob.Cost(planner.cost_threshold))
    ss.setOptimizationObjective(objective)
    p = _ompl_planner(planner, si)
    ss.setPlanner(p)

    clock = [time.perf_counter()]  # when solving began (the progress series counts from it)
    ptc, progress, timed = _termination(planner, problem, checks, p, clock)
    clock[0] = t0 = time.perf_counter()
    if planner.max_checks is not None and planner.planner in _ROADMAP:
        status = _roadmap_solve(ss, si, p, ptc)
    else:
        status = str(ss.solve(ptc))
    clock_bound = bool(timed())  # the clock, not the budget or a solution, ended solving
    if progress is not None:
        progress.append([time.perf_counter() - t0, _cost(p.bestCost())])
    raw: tuple[list, float] | None = None
    simplify_time = 0.0
    if se2 and ss.haveSolutionPath():  # (simplifying checks whole motions of it too)
        states = ss.getSolutionPath().length() / planner.resolution
        if (
            time.perf_counter() + states * _SE2_STATE_COST
            > started + problem.time_limit * _CHECK_SHARE
        ):
            inside = time.perf_counter() - started
            why = (f"no time left to check the {ss.getSolutionPath().length():.0f} px path at "
                   f"every {planner.resolution:g} px")  # fmt: skip
            return Solved("timeout", inside, why, collision_checks=checks(),
                          stats={"time_inside": inside, "clock_bound": True})  # fmt: skip
    if planner.simplify and ss.haveExactSolutionPath():  # an approximate one is a failure
        raw = _states(og.PathGeometric(ss.getSolutionPath()), se2, planner.resolution)
        t1 = time.perf_counter()
        stop, timed = _simplifier_stop(planner, problem, checks, t1 - t0)
        _simplify(ss, si, se2, stop)
        clock_bound = clock_bound or bool(timed())
        simplify_time = time.perf_counter() - t1
    result = Solved(_STATUS.get(status, "failed"), time.perf_counter() - t0)
    result.reason = _reason(result.status, status)
    if ss.haveSolutionPath():
        result.path, result.length = _states(
            og.PathGeometric(ss.getSolutionPath()), se2, planner.resolution
        )
    result.valid = _valid(result.path, checker, problem, se2)
    if raw is not None:
        result.raw_path, result.raw_length = raw
        if not result.valid or result.length > raw[1]:  # the simplifier made it worse
            result.path, result.length = raw
            result.valid = _valid(result.path, checker, problem, se2)
    nodes, data = _nodes(planner, p, si)
    result.collision_checks = checks()
    result.stats = {
        "state_checks": counts["states"],
        "motion_checks": counts["motions"],
        "time_inside": time.perf_counter() - started,
        "clock_bound": clock_bound,
    }
    if nodes is not None:
        result.stats["nodes"] = nodes
    if raw is not None:
        result.stats["simplify_time"] = simplify_time
    if progress is not None:
        result.stats["progress"] = progress
    if hasattr(p, "numIterations"):
        result.stats["iterations"] = int(p.numIterations())
    isolation.keep_until_answered(ss, si, p, space, data, checker)  # a big tree is slow to free
    return result


def _roadmap_solve(ss, si, p, ptc) -> str:
    """A budgeted PRM or PRM*: OMPL grows the roadmap on this thread until ``ptc`` (the
    check budget, or the time limit), joins the start and goal to it in ``solve`` (its
    condition already true: no more growth), and the shortest path over the roadmap is the
    solution. Returns OMPL's status words."""
    ss.setup()
    p.growRoadmapPtc(ptc)
    ss.solve(ob.plannerAlwaysTerminatingCondition())
    pdef = ss.getProblemDefinition()
    pdef.clearSolutionPaths()
    states = _roadmap_query(p, si)
    if states is None:
        return "Timeout"
    pdef.addSolutionPath(og.PathGeometric(si, states), False, 0.0, p.getName())
    return "Exact solution"


def _roadmap_query(p, si) -> list | None:
    """The shortest path over a roadmap planner's graph from its start to its goal vertex
    (edge weights: the space's distance, the path-length objective's cost), or ``None``
    when they are not connected. The states are the planner's own."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    data = ob.PlannerData(si)
    p.getPlannerData(data)
    if data.numStartVertices() == 0 or data.numGoalVertices() == 0:
        return None
    n = data.numVertices()
    states = [data.getVertex(i).getState() for i in range(n)]
    rows, cols, weights = [], [], []
    for i in range(n):
        for j in data.getEdges(i):
            rows.append(i)
            cols.append(j)
            # a zero weight would read as no edge: coincident states are a hair apart
            weights.append(max(si.distance(states[i], states[j]), 1e-12))
    graph = coo_matrix((weights, (rows, cols)), shape=(n, n)).tocsr()
    start = data.getStartIndex(0)
    goals = [data.getGoalIndex(k) for k in range(data.numGoalVertices())]
    dist, previous = dijkstra(graph, directed=False, indices=start, return_predecessors=True)
    goal = min(goals, key=lambda g: dist[g])
    if not np.isfinite(dist[goal]):
        return None
    order = [goal]
    while order[-1] != start:
        order.append(int(previous[order[-1]]))
    return [states[i] for i in reversed(order)]  # PathGeometric copies them


def _endpoints(space, problem: Problem, se2: bool):
    """The start and goal as OMPL states (in SE(2), a missing heading is the direction of
    travel, and yaw is kept in OMPL's ``[-pi, pi)``)."""
    start, goal = space.allocState(), space.allocState()
    travel = math.atan2(problem.goal[1] - problem.start[1], problem.goal[0] - problem.start[0])
    for state, p in ((start, problem.start), (goal, problem.goal)):
        if se2:
            heading = p[2] if len(p) > 2 else travel
            state.setX(float(p[0]))
            state.setY(float(p[1]))
            # OMPL's SO(2) bounds hold [-pi, pi), and a goal at yaw pi is out of them
            state.setYaw((float(heading) + math.pi) % (2 * math.pi) - math.pi)
        else:
            state[0], state[1] = float(p[0]), float(p[1])
    return start, goal


def _unfree_endpoint(si, start, goal) -> str | None:
    """Why the start or the goal pose cannot be planned from (``None``: both are free).
    OMPL would wait for a valid goal until the clock stops it, making no checks; the
    disc's are refused earlier, by :class:`Problem`."""
    for which, state in (("start", start), ("goal", goal)):
        if not (si.satisfiesBounds(state) and si.isValid(state)):
            x, y, yaw = state.getX(), state.getY(), state.getYaw()
            return (
                f"the {which} pose ({x:.1f}, {y:.1f}, {yaw:.2f}) is not free for the "
                "robot's footprint"
            )
    return None


#: an SE(2) path is interpolated and checked pose by pose only when that fits before this
#: share of the time limit (measured cost per pose: :data:`_SE2_STATE_COST`); otherwise the
#: plan is a timeout, not a late answer
_CHECK_SHARE = 1.05
#: s per interpolated pose of an SE(2) path (interpolating, copying and the footprint
#: check), a generous measure
_SE2_STATE_COST = 1e-5

#: px: the longest motion an SE(2) planner tries by default. OMPL's default is a fifth of
#: the space's extent (about 160 px in the arena, unchanged by this cap), and each motion
#: is checked every ``resolution`` px in one call that no stop condition can interrupt: in
#: a world 1e8 px wide one motion took a minute
SE2_MAX_RANGE = 400.0


def _ompl_planner(planner: OMPLPlanner, si):
    """OMPL's planner object, with the parameters the adapter was given."""
    p = getattr(og, planner.planner)(si)
    if planner.range is not None and hasattr(p, "setRange"):
        p.setRange(planner.range)
    elif planner.space != "r2" and hasattr(p, "setRange"):
        extent = si.getStateSpace().getMaximumExtent()
        p.setRange(min(0.2 * extent, SE2_MAX_RANGE))
    if planner.goal_bias is not None and hasattr(p, "setGoalBias"):
        p.setGoalBias(planner.goal_bias)
    if planner.num_samples is not None:
        p.setNumSamples(planner.num_samples)
    return p


def _termination(planner: OMPLPlanner, problem: Problem, checks, p, clock: list[float]):
    """When solving stops: its share of the time limit (the simplifier and the exact check
    run within the limit too), or the check budget; and, for an anytime planner, the list
    its best cost over time is polled into (from the stop condition: a Python thread cannot,
    ``solve`` holds the GIL), as OMPL's Benchmark records it. ``clock[0]`` is when solving
    began. The timed condition comes back too: whether it fired says if the clock stopped
    the run."""
    solve_time = problem.time_limit * (1.0 - _SIMPLIFY_SHARE if planner.simplify else 1.0)
    kept = _AFTER_SOLVE + _AFTER_SHARE * problem.time_limit
    ptc = timed = ob.timedPlannerTerminationCondition(max(solve_time - kept, 1e-4))
    if planner.max_checks is not None:
        budget = planner.max_checks
        ptc = ob.plannerOrTerminationCondition(
            ptc, ob.PlannerTerminationCondition(lambda: checks() >= budget)
        )
    if not hasattr(p, "bestCost") or planner.planner in _NO_PYTHON_PTC:
        return ptc, None, timed
    progress: list[list[float | None]] = []
    due = [0.0]

    def poll() -> bool:
        now = time.perf_counter()
        if now >= due[0]:
            progress.append([now - clock[0], _cost(p.bestCost())])
            due[0] = now + PROGRESS_PERIOD
        return False

    polled = ob.plannerOrTerminationCondition(ptc, ob.PlannerTerminationCondition(poll))
    return polled, progress, timed


def _simplifier_stop(planner: OMPLPlanner, problem: Problem, checks, spent: float):
    """When the simplifier stops: at the time left (at least :data:`_MIN_SIMPLIFY`), and in
    a budgeted run also after as many checks again as the budget, not by the clock alone;
    and its timed part."""
    left = max(
        problem.time_limit - spent - _AFTER_SOLVE - _AFTER_SHARE * problem.time_limit,
        _MIN_SIMPLIFY,
    )
    if planner.max_checks is None:
        timed = ob.timedPlannerTerminationCondition(left)
        return timed, timed
    most = checks() + planner.max_checks
    timed = ob.timedPlannerTerminationCondition(left + problem.time_limit)
    stop = ob.plannerOrTerminationCondition(
        timed, ob.PlannerTerminationCondition(lambda: checks() >= most)
    )
    return stop, timed


def _reason(status: str, ompl_status: str) -> str | None:
    """Why a run that is not exact ended as it did, in words."""
    return {
        "failed": f"OMPL: {ompl_status}",
        "timeout": "no solution within the time limit",
        "approximate": "OMPL found only an approximate solution (the goal was not reached)",
    }.get(status)


def _nodes(planner: OMPLPlanner, p, si) -> tuple[int | None, object]:
    """How many nodes the planner built, and the PlannerData read for it (kept alive until
    the answer has gone back)."""
    if hasattr(p, "milestoneCount"):  # a roadmap's PlannerData costs up to 50 ms to copy
        return int(p.milestoneCount()), None
    if planner.planner == "BITstar":  # BIT*'s PlannerData leaks its whole graph (0.7 MB)
        return None, None
    data = ob.PlannerData(si)
    p.getPlannerData(data)
    return int(data.numVertices()), data


#: s between two samples of an anytime planner's best cost (``stats["progress"]``)
PROGRESS_PERIOD = 0.01


def _cost(cost) -> float | None:
    """An OMPL cost's value, ``None`` while there is no solution (infinite cost)."""
    value = float(cost.value())
    return value if math.isfinite(value) else None


#: B-spline smoothing after OMPL's own simplification (which smooths 3 rounds, stopping once
#: a round changes the length by less than 1 %): this many rounds, down to changes of this
#: many px. It pulls the path's corners onto the arcs of the obstacles it hugs, which
#: shortcuts between vertices cannot: RRT*'s 0.1 s paths go from 1.007 to 1.003 of the
#: optimum on the trap family, for about 2 ms (``benchmarks/planners/against_ompl.py``).
SMOOTH_ROUNDS = 4
SMOOTH_MIN_CHANGE = 1e-3


def _simplify(ss, si, se2: bool, stop) -> None:
    """OMPL's ``PathSimplifier`` on the solution, in place, until ``stop`` (a termination
    condition: the one SimpleSetup made, which knows the goal); in R^2 then
    :func:`_smooth_tight`."""
    ss.simplifySolution(stop)
    if not se2 and not stop():
        _smooth_tight(si, ss.getSolutionPath())


def _smooth_tight(si, path) -> None:
    """OMPL's B-spline smoothing of ``path`` in place (:data:`SMOOTH_ROUNDS`); every new
    segment is checked, so the path stays valid."""
    og.PathSimplifier(si).smoothBSpline(path, SMOOTH_ROUNDS, SMOOTH_MIN_CHANGE)


#: the share of the time limit an anytime planner leaves its path's simplification
_SIMPLIFY_SHARE = 0.1
#: s, and a share of the limit: kept back for what follows the solve and the simplifier
#: (a roadmap's last query, copying, the exact check; on 200 discs at 0.05 s, 5-7 ms)
_AFTER_SOLVE = 0.002
_AFTER_SHARE = 0.05
#: s: the least time OMPL's simplifier is given
_MIN_SIMPLIFY = 0.001


def _states(path, se2: bool, resolution: float) -> tuple[list, float]:
    """A copy of an OMPL path as plain tuples, and its length (SE(2): the curve's length,
    then interpolated every ``resolution`` px for the exact check and for drawing)."""
    if se2:
        length = path.length()
        path.interpolate(max(int(length / resolution), 2))
        states = [
            (path.getState(i).getX(), path.getState(i).getY(), path.getState(i).getYaw())
            for i in range(path.getStateCount())
        ]
        return states, length
    states = [(path.getState(i)[0], path.getState(i)[1]) for i in range(path.getStateCount())]
    return states, path_length(np.array(states))


def _valid(path: list, checker: CollisionChecker, problem: Problem, se2: bool) -> bool:
    """The exact check every returned path passes (SE(2): every interpolated pose)."""
    if len(path) < 2:
        return False
    pts = np.asarray(path)
    if se2:
        free = checker.pose_free if problem.footprint is not None else checker.state_free
        return all(free(q) for q in pts)
    return checker.path_free(pts)
