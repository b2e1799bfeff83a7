"""Optimization-based planners: validity on every family, near-optimal lengths, never
worse than the path they start from, honest failure."""

import math

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.game.scenarios import families, generate
from arena_planners.planners import CollisionChecker, Problem

OPT = ["trajopt", "rrtconnect+trajopt", "asia+trajopt", "trajopt-unicycle"]


def _plan(name: str, problem: Problem, **params):
    """``name``'s plan with its NLP built ahead, as the harness does: a build is not
    planning, yet counts against the time limit when it happens inside ``plan``."""
    planner = planners.make(name, **params)
    planner.prepare(problem)
    return planner.plan(problem)


@pytest.mark.parametrize("name", OPT)
def test_valid_on_every_family(name):
    solved = feasible = 0
    for family in families():
        for seed in range(2):
            problem = planning_problem(
                generate(family, seed), robot_radius=30.0, seed=seed, time_limit=0.25
            )
            feasible += planners.make("tangent").plan(problem.replace(time_limit=60.0)).solved
            planner = planners.make(name)
            planner.prepare(problem)  # the NLP's build is not planning (the time limit counts)
            plan = planner.plan(problem)
            if not plan.solved:
                assert plan.length == math.inf and plan.reason
                continue
            solved += 1
            checker = CollisionChecker(problem.obstacles, problem.bounds, 30.0, backend="fcl")
            assert checker.path_free(plan.path), f"{name} on {family}-{seed}"
            assert np.allclose(plan.path[0, :2], problem.start[:2])
            assert np.allclose(plan.path[-1, :2], problem.goal[:2], atol=1e-6)
    assert feasible > 0 and solved >= feasible / 2, (solved, feasible)


def test_within_one_percent_of_the_optimum_on_course_maps():
    ratios = {"trajopt": [], "rrtconnect+trajopt": []}
    for seed in range(10):
        problem = planning_problem(
            generate("course", seed), robot_radius=45.0, seed=seed, time_limit=0.5
        )
        best = planners.make("tangent").plan(problem.replace(time_limit=60.0))
        for name in ratios:
            plan = _plan(name, problem)
            if plan.solved:
                ratios[name].append(plan.length / best.length)
    for name, r in ratios.items():
        assert len(r) >= 8, name
        assert np.median(r) < 1.01 and min(r) >= 1.0 - 1e-9, (name, r)


def test_hybrid_is_never_longer_than_its_input():
    for seed in range(6):
        problem = planning_problem(
            generate("cluttered", seed), robot_radius=30.0, seed=seed, time_limit=0.25
        )
        inner = planners.make("rrtconnect", max_checks=2000).plan(problem)
        hybrid = _plan("rrtconnect+trajopt", problem, max_checks=2000)
        assert hybrid.solved == inner.solved
        if inner.solved:
            assert hybrid.length <= inner.length + 1e-9
            assert hybrid.stats["inner_length"] == pytest.approx(inner.length)


def test_one_disc_closed_form():
    problem = Problem((60, 240), (580, 240), [(320, 240, 35.5)], robot_radius=40)
    plan = _plan("trajopt", problem)
    R, d = 75.5, 260.0
    exact = 2 * math.sqrt(d * d - R * R) + R * (math.pi - 2 * math.acos(R / d))
    assert exact <= plan.length <= 1.01 * exact


def test_infeasible_start_reports_failed_never_a_colliding_path():
    ring = [
        (320 + 60 * math.cos(a), 240 + 60 * math.sin(a), 20.0)
        for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)
    ]
    # time enough for every restart: then it is "failed" (none valid), not "timeout"
    problem = Problem((320, 240), (580, 240), ring, robot_radius=5, time_limit=60.0)
    for name in ("trajopt", "trajopt-unicycle"):
        planner = planners.make(name)
        planner.prepare(problem)
        plan = planner.plan(problem)
        assert not plan.solved and plan.status == "failed"


def test_unicycle_trajectory_respects_the_kinematics():
    problem = Problem((80, 240, 0.0), (560, 240), [(320, 240, 35.5)], robot_radius=45)
    plan = _plan("trajopt-unicycle", problem)
    assert plan.solved and plan.trajectory.shape[1] == 4
    x, y, th, t = plan.trajectory.T
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    dt = np.diff(t)
    speed = np.hypot(np.diff(x), np.diff(y)) / dt
    assert speed.max() <= 100.0 * 1.02  # wheel-speed limit (both wheels at most v_max)
    turn = np.abs(np.diff(np.unwrap(th))) / dt
    assert turn.max() <= 2 * 100.0 / 121.0 * 1.02
    assert abs(th[0]) < 1e-6  # starts with the given heading
    # at least as long as the shortest path; the robot drives close to full speed
    best = planners.make("tangent").plan(problem.replace(start=(80, 240), goal=(560, 240)))
    assert plan.length >= best.length - 1e-6
    assert t[-1] <= 1.3 * best.length / 100.0


def _many_small_obstacles(n=120, time_limit=0.03):
    rng = np.random.default_rng(5)
    obs = []
    while len(obs) < n:
        x, y = rng.uniform(40, 600), rng.uniform(40, 440)
        if min(np.hypot(x - 60, y - 240), np.hypot(x - 580, y - 240)) > 40:
            obs.append((x, y, 6.0))
    return Problem(start=(60, 240), goal=(580, 240), obstacles=obs, robot_radius=10,
                   time_limit=time_limit, seed=0)  # fmt: skip


@pytest.mark.parametrize("name", ["trajopt", "trajopt-unicycle", "rrtconnect+trajopt"])
def test_the_casadi_planners_stop_at_the_time_limit_and_say_so(name):
    # many small obstacles and a short limit: the solves are cut (no timing is asserted:
    # the iteration counts and the reasons show it)
    problem = _many_small_obstacles()
    planner = planners.make(name)
    planner.prepare(problem)
    plan = planner.plan(problem)
    if name == "rrtconnect+trajopt":
        assert plan.solved  # the first planner's path stands when the optimizer is cut
        assert "time" in plan.reason or "kept" in plan.reason or plan.reason == ""
        return
    assert plan.stats["cut_short"] is True
    assert plan.stats["iterations"] < planner.max_iter
    assert ("cut short by the time limit" in plan.reason) and (
        plan.status == "timeout" or plan.solved
    )


def test_without_a_pressing_limit_nothing_is_cut():
    problem = _many_small_obstacles(n=10, time_limit=30.0)
    plan = _plan("trajopt", problem)
    assert plan.solved and plan.stats["cut_short"] is False and plan.reason == ""


def test_the_sag_margin_covers_a_chord_between_constrained_points():
    problem = Problem((60, 240), (580, 240), [(320, 240, 35.5), (200, 100, 20.0)], robot_radius=40)
    from arena_planners.planners.trajopt import sag_margin

    length, n = 700.0, 30
    margin = sag_margin(problem, length, n)
    # a chord half the waypoint spacing long, both ends on the tightest inflated disc
    c, R = length / (n - 1) / 2, 20.0 + 40.0
    sagitta = R - math.sqrt(R * R - c * c / 4)  # the exact dip of the chord's middle
    assert sagitta <= margin <= 1.2 * sagitta
    assert sag_margin(problem.replace(obstacles=np.zeros((0, 3))), length, n) == 0.0
    # degenerate: point obstacles, a point robot (no ZeroDivisionError), and a chord longer
    # than the disc's diameter (it can dip the disc's radius at most, with a tenth more)
    points = problem.replace(obstacles=[(320, 240, 0.0)], robot_radius=0.0)
    assert sag_margin(points, length, n) == 0.0
    small = problem.replace(obstacles=[(320, 240, 1.0)], robot_radius=0.0)
    assert sag_margin(small, length, n) == pytest.approx(1.1)


def test_trajopt_chains_plan_around_point_obstacles():
    problem = Problem((60, 240), (580, 240), [(320, 250, 0.0), (200, 230, 0.0)], robot_radius=0.0)
    for name in ("rrtconnect+trajopt", "trajopt"):
        plan = planners.make(name).plan(problem.replace(time_limit=2.0))
        assert plan.solved, (name, plan.reason)
        assert plan.length == pytest.approx(520.0, rel=1e-3)  # the straight line misses both


def test_refining_with_the_nearby_obstacles_finds_the_same_path():
    # the obstacles off the first path's convex hull cannot touch its homotopy's optimum
    for seed in range(4):
        problem = planning_problem(
            generate("cluttered", seed), robot_radius=40.0, seed=seed, time_limit=2.0
        )
        near = _plan("rrtconnect+trajopt", problem, max_checks=3000)
        every = _plan("rrtconnect+trajopt", problem, max_checks=3000, nearby_only=False)
        assert near.solved and every.solved
        assert near.stats["trajopt_obstacles"] < len(problem.obstacles)
        assert every.stats["trajopt_obstacles"] == len(problem.obstacles)
        assert near.length == pytest.approx(every.length, rel=1e-4)
        checker = CollisionChecker(problem.obstacles, problem.bounds, 40.0, backend="fcl")
        assert checker.path_free(near.path)


def test_an_nlp_that_cannot_be_built_in_time_is_not_begun():
    # 150 obstacles, never seen before in this process: the build alone would take about
    # a second (prepare() does it outside the time limit, as the harness does)
    from arena_planners.planners import trajopt

    rng = np.random.default_rng(5)
    xs, ys = rng.uniform(120, 520, 151), rng.uniform(40, 440, 151)
    obs = [(float(x), float(y), 5.0) for x, y in zip(xs, ys, strict=True)]
    problem = Problem((60, 240), (580, 240), obs, robot_radius=8, time_limit=0.05)
    assert trajopt.build_estimate(30, 151) > 0.05
    for planner in (planners.make("trajopt", nearby_only=False), planners.make("trajopt-unicycle")):
        plan = planner.plan(problem)
        assert plan.status == "timeout" and not plan.solved, (planner.name, plan.reason)
    solver_sizes = {k[2] for k in trajopt._CACHE if k[0] == "path"}
    assert 151 not in solver_sizes  # nothing was built behind the limit's back
