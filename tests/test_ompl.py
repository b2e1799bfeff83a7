"""The OMPL adapter: seeding, budgets, statuses, SE(2) with the real footprint."""

import math

import numpy as np
import pytest

import planners
from planners import CollisionChecker, Problem

OBS = [(320.0, 240.0, 35.5), (200.0, 150.0, 30.0), (450.0, 330.0, 30.0)]
PROBLEM = Problem((60, 240), (580, 240), OBS, robot_radius=40, time_limit=5.0, seed=7)


@pytest.mark.parametrize("name", ["rrtstar", "informedrrtstar", "rrtconnect", "bitstar"])
def test_same_seed_same_path_for_budgeted_runs(name):
    a = planners.make(name, max_checks=1500).plan(PROBLEM)
    b = planners.make(name, max_checks=1500).plan(PROBLEM)
    c = planners.make(name, max_checks=1500).plan(PROBLEM.replace(seed=8))
    assert a.solved and np.array_equal(a.path, b.path)
    assert not np.array_equal(a.path, c.path)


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
