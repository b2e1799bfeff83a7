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


def test_reachable_answers_as_one_plan_per_point_would():
    """One graph for many points says of each what its own exact plan says: solved or
    not (points in obstacles or out of bounds are not reachable)."""
    rng = np.random.default_rng(8)
    tangent = planners.make("tangent")
    both = set()
    for _ in range(25):
        n = int(rng.integers(3, 9))
        obs = np.column_stack([rng.uniform((60, 60), (580, 420), (n, 2)), rng.uniform(30, 70, n)])
        start = rng.uniform((45, 45), (595, 435))
        if np.any(np.hypot(*(obs[:, :2] - start).T) < obs[:, 2] + 45):
            continue
        problem = Problem(start=start, goal=start, obstacles=obs, robot_radius=45.0)
        points = rng.uniform((0, 0), (640, 480), (20, 2))
        got = tangent.reachable(problem, points)
        for p, ok in zip(points, got, strict=True):
            try:
                one = tangent.plan(problem.replace(goal=p)).solved
            except ValueError:  # in an obstacle or out of bounds
                one = False
            assert ok == one
            both.add(ok)
    assert both == {True, False}


def test_the_navigation_fallback_goes_to_the_nearest_reachable_ring_point():
    """Against its plain twin (an exact plan to each ring point in turn): the same plan."""
    from arena_planners.arena.agents.navigation import fallback_plan

    def twin(problem):
        exact = planners.make("tangent")
        gx, gy = problem.goal[:2]
        for r in np.arange(20.0, 400.0, 20.0):
            ring = [(gx + r * math.cos(a), gy + r * math.sin(a))
                    for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)]  # fmt: skip
            for c in sorted(ring, key=lambda c: math.dist(c, problem.start[:2])):
                try:
                    plan = exact.plan(problem.replace(goal=np.array(c)))
                except ValueError:
                    continue
                if plan.solved:
                    return plan
        return None

    # the goal walled in by discs round it: not reachable, the ring points outside are
    ring = [(320 + 130 * math.cos(a), 240 + 130 * math.sin(a)) for a in np.arange(0, 6.28, 0.5)]
    obs = np.array([(x, y, 40.0) for x, y in ring])
    for start in ([60.0, 60.0], [580.0, 420.0], [60.0, 400.0]):
        problem = Problem(start=np.array(start), goal=np.array([320.0, 240.0]), obstacles=obs,
                          robot_radius=20.0)  # fmt: skip
        assert not planners.make("tangent").plan(problem).solved
        got, expected = fallback_plan(problem), twin(problem)
        assert got is not None and np.array_equal(got.path, expected.path)
