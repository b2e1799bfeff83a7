"""The exact planner against closed forms, and as a lower bound on every other planner."""

import math

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.planners import CollisionChecker, Problem, path_length

TANGENT = planners.make("tangent")


def one_disc_length(d: float, R: float) -> float:
    """Start and goal each ``d`` from the centre of one disc of radius ``R``, on a line
    through it: two tangents and the arc between their touching points."""
    return 2 * math.sqrt(d * d - R * R) + R * (math.pi - 2 * math.acos(R / d))


def test_no_obstacle_is_the_straight_line():
    plan = TANGENT.plan(Problem((50, 60), (590, 410), np.zeros((0, 3)), robot_radius=30))
    assert plan.solved and plan.length == pytest.approx(math.hypot(540, 350))
    assert len(plan.path) == 2


def test_one_disc_between_start_and_goal():
    plan = TANGENT.plan(Problem((60, 240), (580, 240), [(320, 240, 35.5)], robot_radius=40))
    assert plan.status == "exact"
    assert plan.length == pytest.approx(one_disc_length(260, 75.5), rel=1e-12)
    # the waypoints are the arc's circumscribed polygon: free, and barely longer
    checker = CollisionChecker([(320, 240, 35.5)], (0, 0, 640, 480), 40, backend="analytic")
    assert checker.path_free(plan.path)
    assert plan.length <= path_length(plan.path) <= plan.length * 1.001


def test_disc_out_of_the_way_leaves_the_line_straight():
    plan = TANGENT.plan(Problem((60, 100), (580, 100), [(320, 300, 35.5)], robot_radius=40))
    assert plan.length == pytest.approx(520.0)


def test_bounds_close_the_short_side():
    # start and goal a little below the disc's centre line: going below is shorter, but the
    # inflated disc reaches past the bottom bound (400 + 90 > 480 - 40), so go above
    obs = [(320.0, 400.0, 50.0)]
    plan = TANGENT.plan(Problem((100, 420), (540, 420), obs, robot_radius=40))
    assert plan.solved
    assert plan.path[:, 1].min() < 400 - 90 + 1
    assert plan.path[:, 1].max() <= 440 + 1e-6
    # closed form for the upper way round: two tangents + the arc between them
    R, c = 90.0, np.array([320.0, 400.0])
    s = np.array([100.0, 420.0])
    d = float(np.hypot(*(s - c)))
    phi = math.atan2(s[1] - c[1], s[0] - c[0])  # angle of the start seen from the centre
    t_start = phi + math.acos(R / d)  # upper tangent point (y down: towards -pi/2)
    t_goal = math.pi - t_start  # mirror image for the goal
    arc = (t_goal - t_start) % (2 * math.pi)  # ccw (y down) through -pi/2
    expected = 2 * math.sqrt(d * d - R * R) + R * arc
    assert plan.length == pytest.approx(expected, rel=1e-9)


def test_enclosed_goal_is_reported_infeasible():
    ring = [
        (320 + 60 * math.cos(a), 240 + 60 * math.sin(a), 20.0)
        for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)
    ]
    plan = TANGENT.plan(Problem((60, 240), (320, 240), ring, robot_radius=5))
    assert not plan.solved and plan.status == "failed" and "infeasible" in plan.reason
    assert plan.length == math.inf and plan.path.shape == (0, 2)


def test_start_touching_an_inflated_disc():
    # the robot stopped against an obstacle: its centre is exactly on the inflated rim
    plan = TANGENT.plan(Problem((320 - 75.5, 240), (580, 240), [(320, 240, 35.5)], robot_radius=40))
    d, R = 260.0, 75.5
    assert plan.solved
    assert plan.length == pytest.approx(
        R * (math.pi / 2 - math.acos(R / d)) + math.sqrt(d * d - R * R) + R * math.pi / 2, rel=1e-9
    )


def test_never_longer_than_a_random_feasible_path():
    # random visibility paths through free random waypoints are valid paths: never shorter
    rng = np.random.default_rng(3)
    for _ in range(20):
        obs = np.column_stack(
            [rng.uniform(100, 540, 4), rng.uniform(80, 400, 4), rng.uniform(10, 40, 4)]
        )
        checker = CollisionChecker(obs, (0, 0, 640, 480), 20.0, backend="analytic")
        start, goal = np.array([30.0, 30.0]), np.array([610.0, 450.0])
        if not (checker.state_free(start) and checker.state_free(goal)):
            continue
        plan = TANGENT.plan(Problem(start, goal, obs, robot_radius=20.0))
        for _ in range(200):
            mids = np.column_stack([rng.uniform(20, 620, 2), rng.uniform(20, 460, 2)])
            path = np.vstack([start, mids, goal])
            if checker.path_free(path):
                assert plan.solved and plan.length <= path_length(path) + 1e-9


def test_the_tangent_graph_keeps_to_its_time_limit():
    # 120 small discs: about 29,000 segments to check, far more than 1 ms allows
    rng = np.random.default_rng(2)
    obs = np.column_stack([rng.uniform(30, 610, 120), rng.uniform(30, 450, 120), np.full(120, 3.0)])
    obs = obs[np.hypot(obs[:, 0] - 15, obs[:, 1] - 240) > 20]
    obs = obs[np.hypot(obs[:, 0] - 625, obs[:, 1] - 240) > 20]
    quick = Problem(start=(15, 240), goal=(625, 240), obstacles=obs, time_limit=1e-3)
    plan = planners.make("tangent").plan(quick)
    assert plan.status == "timeout" and "within the time limit" in plan.reason
    full = planners.make("tangent").plan(quick.replace(time_limit=120.0))
    assert full.solved
