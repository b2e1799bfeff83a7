"""The OMPL adapter: seeding, budgets, statuses, SE(2) with the real footprint."""

import math
import time

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.planners import CollisionChecker, Problem

OBS = [(320.0, 240.0, 35.5), (200.0, 150.0, 30.0), (450.0, 330.0, 30.0)]
PROBLEM = Problem((60, 240), (580, 240), OBS, robot_radius=40, time_limit=5.0, seed=7)


@pytest.mark.parametrize(
    ("name", "budget"),
    [
        ("rrtstar", 1500),
        ("informedrrtstar", 1500),
        ("rrtconnect", 1500),
        ("bitstar", 1500),
        ("fmt", 8000),
    ],  # FMT connects its whole batch of samples: it needs more  # fmt: skip
)
def test_same_seed_same_path_for_budgeted_runs(name, budget):
    a = planners.make(name, max_checks=budget).plan(PROBLEM)
    b = planners.make(name, max_checks=budget).plan(PROBLEM)
    c = planners.make(name, max_checks=budget).plan(PROBLEM.replace(seed=8))
    assert a.solved and np.array_equal(a.path, b.path)
    assert not np.array_equal(a.path, c.path)


@pytest.mark.parametrize("name", ["prm", "prmstar"])
def test_a_budgeted_roadmap_is_the_same_for_the_same_seed(name):
    a = planners.make(name, max_checks=3000).plan(PROBLEM)
    b = planners.make(name, max_checks=3000).plan(PROBLEM)
    c = planners.make(name, max_checks=3000).plan(PROBLEM.replace(seed=8))
    assert a.solved and np.array_equal(a.path, b.path)
    assert not np.array_equal(a.path, c.path)
    # the roadmap grows to the budget (and its last edge); joining the start and goal and
    # simplifying add a few hundred more
    assert 3000 <= a.stats["state_checks"] + a.stats["motion_checks"] < 3000 + 1500
    assert a.stats["clock_bound"] is False
    optimum = planners.make("tangent").plan(PROBLEM).length
    assert a.length >= optimum - 1e-6
    assert CollisionChecker(OBS, PROBLEM.bounds, 40).path_free(a.path)


def test_the_roadmap_query_is_the_shortest_path_over_the_roadmap():
    # a start, two ways round (one short, one long) and a goal
    from ompl import base as ob

    from arena_planners.planners.ompl_planners import _roadmap_query

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.low, bounds.high = [0.0, 0.0], [10.0, 10.0]
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: True)
    si.setup()

    class Fake:  # what the query asks of a roadmap planner: its PlannerData
        def __init__(self, corners, edges):
            self.corners, self.edges = corners, edges

        def getPlannerData(self, data):
            states = []
            for i, (x, y) in enumerate(self.corners):
                s = space.allocState()
                s[0], s[1] = x, y
                states.append(s)
                (data.addStartVertex if i == 0 else data.addGoalVertex if i == 3 else
                 data.addVertex)(ob.PlannerDataVertex(s))  # fmt: skip
            for i, j in self.edges:
                data.addEdge(i, j)
                data.addEdge(j, i)
            self.keep = states

    corners = [(0.0, 0.0), (1.0, 3.0), (4.0, 0.5), (5.0, 0.0)]
    both = _roadmap_query(Fake(corners, [(0, 1), (1, 3), (0, 2), (2, 3)]), si)
    assert [(s[0], s[1]) for s in both] == [(0, 0), (4, 0.5), (5, 0)]  # 5.15 against 8.16
    long_way = _roadmap_query(Fake(corners, [(0, 1), (1, 3), (0, 2)]), si)
    assert [(s[0], s[1]) for s in long_way] == [(0, 0), (1, 3), (5, 0)]
    assert _roadmap_query(Fake(corners, [(0, 1), (2, 3)]), si) is None


def test_clock_bound_says_whether_the_clock_ended_the_plan():
    anytime = planners.make("rrtstar").plan(PROBLEM.replace(time_limit=0.2))
    assert anytime.solved and anytime.stats["clock_bound"] is True  # RRT* runs to the end
    budgeted = planners.make("rrtstar", max_checks=1500).plan(PROBLEM)
    assert budgeted.stats["clock_bound"] is False
    first = planners.make("rrtconnect").plan(PROBLEM)  # stops at its first solution
    assert first.stats["clock_bound"] is False


def test_fmt_is_bounded_by_its_samples():
    a = planners.make("fmt", num_samples=400).plan(PROBLEM)
    b = planners.make("fmt", num_samples=400).plan(PROBLEM)
    assert a.solved and np.array_equal(a.path, b.path) and a.stats["nodes"] <= 402


def test_infeasible_problem_is_not_solved():
    wall = [(320.0, y, 30.0) for y in range(0, 481, 40)]
    problem = Problem((60, 240), (580, 240), wall, robot_radius=10, time_limit=0.2)
    for name in ("rrtconnect", "rrtstar", "prm"):
        plan = planners.make(name).plan(problem)
        assert not plan.solved and plan.status in {"approximate", "timeout", "failed"}
        assert plan.length == math.inf and plan.reason


def test_rrtstar_converges_towards_the_optimum():
    best = planners.make("tangent").plan(PROBLEM).length
    # budgeted by collision checks, not seconds: the same answer on any machine
    plan = planners.make("rrtstar", max_checks=20000).plan(PROBLEM.replace(time_limit=30.0))
    again = planners.make("rrtstar", max_checks=20000).plan(PROBLEM.replace(time_limit=30.0))
    assert np.array_equal(plan.path, again.path)
    assert plan.solved and best <= plan.length <= 1.05 * best
    assert plan.stats["iterations"] > 100 and plan.stats["motion_checks"] > 0


def test_simplify_never_lengthens_and_stays_free():
    raw = planners.make("rrtconnect", max_checks=3000).plan(PROBLEM)
    simple = planners.make("rrtconnect", max_checks=3000, simplify=True).plan(PROBLEM)
    assert simple.solved and simple.length <= raw.length + 1e-9
    checker = CollisionChecker(OBS, PROBLEM.bounds, 40, backend="analytic")
    assert checker.path_free(simple.path)


def test_in_process_mode_plans_too():
    plan = planners.make("rrtconnect", isolate=False).plan(PROBLEM)
    assert plan.solved and plan.overhead_s == 0.0 and plan.collision_checks > 0


@pytest.mark.parametrize("name", ["rrtconnect", "rrtstar", "bitstar", "rrtconnect-reedsshepp"])
def test_a_seed_takes_in_any_process_whatever_was_planned_before(name):
    # in one process, seeds 3, 4, 3: OMPL is seeded per plan, so the third plan repeats the
    # first, and both equal the plans of a fresh process (a child forked for each plan)
    budget = {"max_checks": 4000}
    here = planners.make(name, isolate="none", **budget)
    fresh = planners.make(name, isolate="fork", **budget)
    warm = planners.make(name, isolate="worker", **budget)
    a, b, c = (here.plan(PROBLEM.replace(seed=s)) for s in (3, 4, 3))
    assert a.solved and np.array_equal(a.path, c.path) and not np.array_equal(a.path, b.path)
    for other in (fresh, warm):
        for s, want in ((3, a), (4, b)):
            got = other.plan(PROBLEM.replace(seed=s))
            assert np.array_equal(got.path, want.path), (other.isolate, s)
            assert got.overhead_s > 0.0  # the trip to the helper, left out of ``time``


def test_planning_leaves_the_callers_ompl_log_level_alone():
    from ompl import util as ou

    before = ou.getLogLevel()
    try:
        ou.setLogLevel(ou.LOG_WARN)
        planners.make("rrtconnect").plan(PROBLEM)
        assert ou.getLogLevel() == ou.LOG_WARN
    finally:
        ou.setLogLevel(before)


def test_isolate_names_its_values():
    with pytest.raises(ValueError, match=r"isolate must be one of \('none', 'worker', 'fork'\)"):
        planners.make("rrtconnect", isolate="thread")
    assert planners.make("rrtconnect", isolate=True).isolate == "worker"
    assert planners.make("rrtconnect").isolate == "none"


@pytest.mark.parametrize("isolate", ["worker", "fork"])
def test_a_crash_inside_ompl_is_a_failed_plan_and_the_next_plan_works(isolate):
    # OMPL 2.0.1's AORRTC segfaults inside solve (so the registry does not offer it): set
    # behind the adapter's back, it is a real crash of OMPL's own code
    crashing = planners.make("rrtconnect", isolate=isolate)
    crashing.planner = "AORRTC"
    plan = crashing.plan(PROBLEM)
    assert not plan.solved and plan.status == "failed"
    assert "crashed (signal 11)" in plan.reason
    assert planners.make("rrtconnect", isolate=isolate).plan(PROBLEM).solved


def hangs(planner, problem):  # run in the helper, found there by its module's name
    time.sleep(3600)


@pytest.mark.parametrize("isolate", ["worker", "fork"])
def test_a_hang_inside_ompl_is_a_timeout_and_the_next_plan_works(isolate, monkeypatch):
    # as PRM's solve did on a stop condition written in Python (a budgeted PRM now grows its
    # roadmap outside it): the helper never answers
    from arena_planners.planners import ompl_planners

    monkeypatch.setattr(ompl_planners, "HANG_GRACE", 1.0)
    monkeypatch.setattr(ompl_planners, "_solve_safely", hangs)
    plan = planners.make("prm", isolate=isolate).plan(PROBLEM.replace(time_limit=0.2))
    assert not plan.solved and plan.status == "timeout"
    assert "no result within 1.4 s" in plan.reason
    monkeypatch.undo()
    assert planners.make("rrtconnect", isolate=isolate).plan(PROBLEM).solved


def test_se2_with_the_rectangle_passes_where_the_disc_cannot():
    # a 100 px gap between two rows: the 82 px wide box fits lengthwise, an 80 px disc not
    rows = [(x, y, 20.0) for x in range(200, 441, 30) for y in (240 - 70, 240 + 70)]
    disc = Problem((90, 240, 0.0), (550, 240, 0.0), rows, robot_radius=80.3, time_limit=0.5)
    assert not planners.make("tangent").plan(disc).solved
    box = disc.replace(robot_radius=41.0, footprint=(138.0, 82.0), time_limit=2.0)
    plan = planners.make("rrtconnect-reedsshepp", turning_radius=30.0).plan(box)
    assert plan.solved
    checker = CollisionChecker(rows, box.bounds, 41.0, backend="analytic", footprint=(138.0, 82.0))
    assert all(checker.pose_free(q) for q in plan.path)


def test_the_tight_smoothing_shortens_rrtstar_paths_round_obstacles(monkeypatch):
    # the B-spline rounds after OMPL's simplification pull corners onto the arcs; budgeted
    # runs are deterministic, so the same plan with and without them can be compared
    from arena_planners.arena.compare.problems import planning_problem
    from arena_planners.arena.game.scenarios import generate
    from arena_planners.planners import ompl_planners

    problems = [
        planning_problem(generate("contested", s), robot_radius=40, seed=s, time_limit=30.0)
        for s in range(4)
    ]
    smoothed = [planners.make("rrtstar", max_checks=6000).plan(p) for p in problems]
    monkeypatch.setattr(ompl_planners, "SMOOTH_ROUNDS", 0)
    plain = [planners.make("rrtstar", max_checks=6000).plan(p) for p in problems]
    shorter = 0
    for p, a, b in zip(problems, smoothed, plain, strict=True):
        assert a.solved and b.solved
        assert np.array_equal(a.raw_path, b.raw_path)  # the same tree: only the smoothing differs
        assert a.length <= b.length + 1e-9
        shorter += a.length < b.length - 1e-6
        checker = CollisionChecker(p.obstacles, p.bounds, 40, backend="fcl")
        assert checker.path_free(a.path)
    assert shorter >= 3


def test_a_child_forked_while_another_thread_plans_can_plan():
    # the in-process planning lock, held by one thread at the fork, is a fresh one in the
    # child (else its first plan would wait for ever)
    from arena_planners.planners import ompl_planners
    from tests.forking import child_runs_while_lock_held

    def plans() -> bool:
        return planners.make("rrtconnect", max_checks=2000).plan(PROBLEM).solved

    assert child_runs_while_lock_held(ompl_planners._in_process, plans, 20.0)


def test_an_se2_goal_the_footprint_cannot_take_fails_at_once():
    # OMPL would wait for a valid goal until the clock stops it, making no checks: the
    # adapter refuses the pose first, and says which one
    obstacles = np.array([[400.0, 300.0, 40.0]])
    footprint = (148.0, 92.0, -42.0)
    problem = planners.Problem(
        start=np.array([200.0, 300.0, 0.0]),
        goal=np.array([470.0, 300.0, 0.0]),  # its tail over the obstacle
        obstacles=obstacles,
        time_limit=5.0,
        seed=1,
        footprint=footprint,
    )
    plan = planners.make("rrtconnect-reedsshepp", max_checks=1000).plan(problem)
    assert plan.status == "failed" and "goal pose" in plan.reason
    assert plan.collision_checks <= 2  # the start and the goal: it never began to search
    # facing back, the tail of a robot at x = 300 reaches over the disc (from x = 360)
    start_bad = problem.replace(
        start=np.array([300.0, 300.0, math.pi]), goal=np.array([150.0, 300.0, 0.0])
    )
    plan = planners.make("rrtconnect-reedsshepp", max_checks=1000).plan(start_bad)
    assert plan.status == "failed" and "start pose" in plan.reason
    # a little further on, facing back, it fits, and is planned to
    ok = problem.replace(goal=np.array([480.0, 300.0, math.pi]))  # its front 8 px clear
    assert planners.make("rrtconnect-reedsshepp", max_checks=20000).plan(ok).solved


@pytest.mark.parametrize("heading", [math.pi, -math.pi, 3 * math.pi, -2.5])
def test_any_se2_heading_is_a_goal(heading):
    # OMPL's SO(2) bounds hold [-pi, pi): a yaw of exactly pi was an "invalid goal", found
    # only when the clock ran out
    problem = planners.Problem(
        start=np.array([200.0, 300.0, 0.0]),
        goal=np.array([480.0, 300.0, heading]),
        obstacles=np.array([[400.0, 300.0, 40.0]]) if abs(heading) > 3 else np.zeros((0, 3)),
        time_limit=5.0,
        seed=1,
        footprint=(148.0, 92.0, -42.0),
    )
    plan = planners.make("rrtconnect-reedsshepp", max_checks=20000).plan(problem)
    assert plan.solved, plan.reason
    assert math.cos(plan.path[-1, 2] - heading) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("bounds", [1e8, 1e12])
def test_se2_planners_end_in_a_huge_world_with_an_answer(bounds):
    # one motion across such a world is checked pose by pose in one uninterruptible call:
    # the default range is capped, and past the limit every state reads as invalid
    from arena_planners.planners.ompl_planners import SE2_MAX_RANGE

    huge = Problem((60, 240, 0.0), (bounds - 60, bounds / 2, 0.0), [(320, 240, 35.5)],
                   bounds=(0, 0, bounds, bounds), robot_radius=40, time_limit=0.05)  # fmt: skip
    for name in ("rrtconnect-dubins", "rrtstar-reedsshepp"):
        plan = planners.make(name).plan(huge)
        assert not plan.solved and plan.status == "timeout", (name, plan.reason)
        assert plan.stats["clock_bound"] is True  # it ended because the time was up
    arena = Problem((60, 240, 0.0), (580, 240, 0.0), [(320, 240, 35.5)], robot_radius=40)
    from arena_planners.planners.ompl_planners import _ompl_planner, _setup

    for problem, expected in ((huge, SE2_MAX_RANGE), (arena, None)):
        planner = planners.make("rrtconnect-dubins")
        checker = CollisionChecker(problem.obstacles, problem.bounds, 40)
        _, si, space, _ = _setup("dubins", planner, problem, checker, deadline=math.inf)
        p = _ompl_planner(planner, si)
        extent = space.getMaximumExtent()
        assert p.getRange() == (expected or 0.2 * extent)  # OMPL's own default in the arena
