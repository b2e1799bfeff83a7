"""Every registered planner on seeded problems of every scenario family.

A path that a planner calls solved starts at the start, ends at the goal, stays inside the
bounds and is collision-free under exact segment checks (ASIA's point-only paths are the
exception the course report's method implies, and they must say so); no valid path is
shorter than ``tangent``'s exact optimum.
"""

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.game.scenarios import families, generate
from arena_planners.planners import CollisionChecker

R2_PLANNERS = [
    "asia",
    "asia-segment",
    "asia-escape",
    "asia+shortcut",
    "rrtconnect+shortcut",
    *planners.PLANNERS_R2,  # every OMPL planner in the plane (the registry test names them)
]
SE2_PLANNERS = [
    "rrtstar-dubins",
    "rrtstar-reedsshepp",
    "rrtconnect-dubins",
    "rrtconnect-reedsshepp",
]
CASES = [(f, s) for f in families() for s in range(3)]


def problems():
    for family, seed in CASES:
        yield (
            family,
            seed,
            planning_problem(generate(family, seed), robot_radius=30.0, seed=seed, time_limit=0.25),
        )


@pytest.fixture(scope="module")
def optimum():
    # the exact reference, untimed in effect: a loaded machine must not stop it short
    return {
        (f, s): planners.make("tangent").plan(p.replace(time_limit=60.0)) for f, s, p in problems()
    }


def make(name, best):
    params = {}
    if name.split("+")[0] in {"rrtstar", "informedrrtstar", "bitstar", "prmstar"} and best.solved:
        params["cost_threshold"] = best.length * 1.05  # stop once near the optimum
    return planners.make(name, **params)


@pytest.mark.parametrize("name", R2_PLANNERS)
def test_r2_planner_paths_are_valid_and_never_beat_the_optimum(name, optimum):
    solved = 0
    for family, seed, problem in problems():
        best = optimum[family, seed]
        planner = make(name, best)
        planner.prepare(problem)  # as the harness does: an NLP's build is not planning
        plan = planner.plan(problem)
        assert plan.status in planners.STATUSES and plan.time >= 0
        assert plan.planner == name
        if not plan.solved:
            assert plan.length == np.inf and plan.reason
            continue
        solved += 1
        assert best.solved, f"{name} solved {family}-{seed}, which tangent calls infeasible"
        path = plan.path
        assert path.shape[1] == 2
        assert np.array_equal(path[0], problem.start[:2])
        assert np.array_equal(path[-1], problem.goal[:2])
        xmin, ymin, xmax, ymax = problem.cspace_bounds
        assert np.all((path[:, 0] >= xmin - 1e-6) & (path[:, 0] <= xmax + 1e-6))
        assert np.all((path[:, 1] >= ymin - 1e-6) & (path[:, 1] <= ymax + 1e-6))
        checker = CollisionChecker(
            problem.obstacles, problem.bounds, problem.robot_radius, backend="fcl"
        )
        free = checker.segments_free(path[:-1], path[1:])
        if "segments_in_collision" in plan.stats:
            # point-checked (asia, and a shortcut that cannot mend the cut it was given):
            # every point free, the cuts counted exactly
            assert checker.states_free(path).all()
            assert plan.stats["segments_in_collision"] == int(np.sum(~free))
        else:
            assert free.all(), f"{name} cut an obstacle on {family}-{seed}"
            assert plan.length >= best.length - 1e-6
        assert plan.collision_checks > 0
    assert solved > 0


@pytest.mark.parametrize("name", SE2_PLANNERS)
def test_se2_planner_paths_have_headings_and_are_free(name, optimum):
    solved = feasible = 0
    for family, seed, problem in list(problems())[::3]:
        planner = planners.make(name)
        planner.prepare(problem)
        plan = planner.plan(problem)
        feasible += optimum[family, seed].solved
        if not plan.solved:
            assert plan.length == np.inf and plan.reason
            continue
        solved += 1
        assert plan.path.shape[1] == 3
        assert np.allclose(plan.path[0, :2], problem.start[:2], atol=1e-6)
        assert np.allclose(plan.path[-1, :2], problem.goal[:2], atol=1e-6)
        checker = CollisionChecker(
            problem.obstacles, problem.bounds, problem.robot_radius, backend="analytic"
        )
        assert checker.states_free(plan.path).all()
        # consecutive poses are close: the curve is followed, not jumped
        steps = np.hypot(*np.diff(plan.path[:, :2], axis=0).T)
        assert steps.max() < 5.0
    # a car that turns is no point robot, but it reaches most goals a point robot can
    assert feasible > 0 and solved >= feasible / 2, (solved, feasible)
