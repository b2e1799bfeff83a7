"""ASIA (course report section 3): its steps, its failures, and the variants that fix them."""

import math

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.game.scenarios import generate
from arena_planners.planners import CollisionChecker, Problem
from arena_planners.planners.asia import get_angle_rotation, rotation_array, sampling_array

EMPTY = np.zeros((0, 3))


def test_sampling_order_is_increasing_angle_from_the_goal():
    s = sampling_array(20.0, math.pi / 8, math.pi)
    angles = np.arctan2(s[:, 1], s[:, 0])
    k = math.pi / 8
    assert angles == pytest.approx([0, k, -k, 2 * k, -2 * k, 3 * k, -3 * k, 4 * k, -4 * k])
    assert np.hypot(s[:, 0], s[:, 1]) == pytest.approx([20.0] * 9)
    # a full circle does not sample pi twice
    assert len(sampling_array(10.0, math.pi / 2, 2 * math.pi)) == 4


def test_rotation_array_is_eq_3_1_and_3_2():
    body = np.array([[20.0, 0.0], [0.0, 5.0]])
    out = np.array(rotation_array(body.tolist(), math.pi / 2, (100.0, 50.0)))
    # X = X' cos - Y' sin + X0, Y = X' sin + Y' cos + Y0 with theta = pi/2
    assert out == pytest.approx(np.array([[100.0, 70.0], [95.0, 50.0]]))


def test_the_body_frame_points_at_the_goal():
    assert get_angle_rotation((100.0, 100.0), (100.0, 50.0)) == pytest.approx(-math.pi / 2)
    assert get_angle_rotation((0.0, 0.0), (-3.0, 0.0)) == pytest.approx(math.pi)


def test_asia_steps_are_the_named_steps(monkeypatch):
    # the planner's walk goes through rotation_array: a rotation that returned the samples
    # unrotated (all ahead along +x) would lead it the wrong way when the goal is behind
    import arena_planners.planners.asia as asia

    calls = []
    real = asia.rotation_array

    def spy(samples, theta, origin):
        calls.append(theta)
        return real(samples, theta, origin)

    monkeypatch.setattr(asia, "rotation_array", spy)
    plan = planners.make("asia").plan(Problem((300, 240), (100, 240), EMPTY))
    assert plan.solved and calls and all(t == pytest.approx(math.pi) for t in calls)


def test_free_space_walk_is_a_straight_line_of_steps():
    plan = planners.make("asia").plan(Problem((100, 240), (355, 240), EMPTY))
    assert plan.solved
    xs = plan.path[:, 0]
    assert xs[:-1] == pytest.approx(100 + 20 * np.arange(len(xs) - 1))
    assert np.all(plan.path[:, 1] == 240) and xs[-1] == 355
    assert len(plan.path) == 14  # 12 steps of 20 px, then the goal 15 px away


def test_blocked_step_takes_the_first_free_sample_in_order():
    # a disc at (160, 240) r=10 stops the third step; +pi/8 and -pi/8 are on it too, so the
    # next free sample in the order 0, +d, -d, +2d is +pi/4 (towards +y: y points down)
    plan = planners.make("asia").plan(Problem((100, 240), (540, 240), [(160, 240, 10)]))
    assert plan.path[1] == pytest.approx([120, 240]) and plan.path[2] == pytest.approx([140, 240])
    expected = [140 + 20 * math.cos(math.pi / 4), 240 + 20 * math.sin(math.pi / 4)]
    assert plan.path[3] == pytest.approx(expected)


def test_point_checks_let_a_path_cut_an_obstacle_and_it_is_counted():
    problem = Problem((100, 240), (300, 240), [(130, 240, 3)])
    plan = planners.make("asia").plan(problem)
    assert plan.solved and plan.stats["segments_in_collision"] == 1
    checker = CollisionChecker(problem.obstacles, problem.bounds, 0.0, backend="analytic")
    assert not checker.path_free(plan.path)
    fixed = planners.make("asia-segment").plan(problem)
    assert fixed.solved and fixed.stats["segments_in_collision"] == 0
    assert checker.path_free(fixed.path)


def test_no_free_sample_is_reported():
    ring = [
        (200 + 30 * math.cos(a), 240 + 30 * math.sin(a), 12.0)
        for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)
    ]
    plan = planners.make("asia", sampling_distance=20.0).plan(Problem((200, 240), (500, 240), ring))
    assert not plan.solved and "no free sample" in plan.reason


def test_iteration_limit_is_reported():
    plan = planners.make("asia", max_iterations=5).plan(Problem((100, 240), (500, 240), EMPTY))
    assert not plan.solved and "iteration limit" in plan.reason
    assert len(plan.path) == 6  # the partial path is kept for inspection


@pytest.mark.parametrize("seed", range(6))
def test_asia_fails_in_a_trap_and_says_why(seed):
    problem = planning_problem(generate("trap", seed), robot_radius=20.0)
    plan = planners.make("asia").plan(problem)
    assert not plan.solved
    assert "oscillation" in plan.reason or "no free sample" in plan.reason


@pytest.mark.parametrize("seed", range(6))
def test_asia_escape_leaves_traps(seed):
    problem = planning_problem(generate("trap", seed), robot_radius=20.0)
    feasible = planners.make("tangent").plan(problem).solved
    plan = planners.make("asia-escape").plan(problem)
    assert plan.solved == feasible  # solves every feasible trap, fails the others
    if plan.solved:
        checker = CollisionChecker(problem.obstacles, problem.bounds, 20.0, backend="analytic")
        assert checker.path_free(plan.path)


def test_iteration_bounded_runs_repeat():
    problem = planning_problem(generate("cluttered", 2), robot_radius=30.0)
    for name in ("asia", "asia-segment", "asia-escape", "asia+shortcut"):
        a, b = planners.make(name).plan(problem), planners.make(name).plan(problem)
        assert np.array_equal(a.path, b.path) and a.status == b.status
