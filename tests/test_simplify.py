"""OMPL's path simplifier: on by default in the OMPL adapter, and ``+simplify`` for any
planner. A simplified path passes the exact check, is never longer than the raw one, and
the raw one is kept beside it."""

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.game.scenarios import families, generate
from arena_planners.planners import CollisionChecker, path_length


def _problems(n=3, time_limit=0.1):
    for family in families():
        for seed in range(n):
            yield planning_problem(
                generate(family, seed), robot_radius=45.0, seed=seed, time_limit=time_limit
            )


def _valid(path, problem) -> bool:
    checker = CollisionChecker(problem.obstacles, problem.bounds, problem.robot_radius)
    return all(checker.state_free(p) for p in path) and all(
        checker.segment_free(a, b) for a, b in zip(path[:-1], path[1:], strict=True)
    )


@pytest.mark.parametrize("name", ["rrtconnect", "rrtstar", "asia-escape+simplify"])
def test_a_simplified_path_is_valid_never_longer_and_keeps_the_raw_one(name):
    shorter = 0
    for problem in _problems():
        plan = planners.make(name).plan(problem)
        if not plan.solved or (plan.raw_path is None and len(plan.path) == 2):
            continue  # a straight segment has nothing to simplify
        assert plan.raw_path is not None and plan.raw_length is not None
        assert plan.raw_length == pytest.approx(path_length(plan.raw_path))
        assert plan.length == pytest.approx(path_length(plan.path))
        assert _valid(plan.path, problem) and _valid(plan.raw_path, problem)
        assert plan.length <= plan.raw_length + 1e-9
        assert np.allclose(plan.path[0], problem.start[:2])
        assert np.allclose(plan.path[-1], problem.goal[:2])
        shorter += plan.length < plan.raw_length - 1e-6
    assert shorter >= 1  # it does shorten something


def test_rrtconnect_simplified_stands_near_the_optimum():
    # raw RRT-Connect paths wander (1.2-1.5 of the optimum); OMPL's users simplify them
    ratios, raw = [], []
    for problem in _problems(n=4):
        best = planners.make("tangent").plan(problem)
        plan = planners.make("rrtconnect").plan(problem)
        if plan.solved and best.solved:
            ratios.append(plan.length / best.length)
            raw.append(plan.raw_length / best.length)
    assert np.median(ratios) < 1.08 < np.median(raw)


def test_without_simplify_the_path_is_the_planners_own():
    problem = next(_problems())
    plan = planners.make("rrtconnect", simplify=False).plan(problem)
    assert plan.solved and plan.raw_path is None and plan.raw_length is None
    assert "simplify_time" not in plan.stats


def test_simplified_plans_repeat_by_seed():
    problem = next(_problems())
    for name in ("rrtconnect", "asia+simplify"):
        a, b = (planners.make(name).plan(problem) for _ in range(2))
        assert np.array_equal(a.path, b.path) and a.length == b.length


def test_simplify_leaves_a_two_point_path_alone():
    problem = planners.Problem(start=(60.0, 240.0), goal=(580.0, 240.0), obstacles=[])
    plan = planners.make("tangent+simplify").plan(problem)
    assert plan.solved and len(plan.path) == 2 and plan.raw_path is None
