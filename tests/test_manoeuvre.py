"""Planned manoeuvres out of tight spots (arena.manoeuvre) and the two-way path follower
that drives them (control.two_way_follower)."""

import math

import numpy as np
import pytest

from arena_planners.arena import RobotSpec
from arena_planners.arena.agents.manoeuvre import HELD, Manoeuvre, Stall, path_remaining
from arena_planners.arena.agents.recovery import clearance, edge_clearance, turning_room
from arena_planners.arena.agents.safety import turn_to_make
from arena_planners.arena.agents.tactic import Decision, Observation
from arena_planners.arena.match import MatchSpec, Team, play
from arena_planners.control import DiffDrive, TwoWayFollower, integrate
from arena_planners.control.two_way_follower import stretches
from arena_planners.core.defaults import IMAGE_RECT

SPEC = RobotSpec()
IMAGE = IMAGE_RECT
DT = 1 / 30


def arc(x, y, theta, radius, angle, sign, n=40):
    """Poses along a circular arc from ``(x, y, theta)``, driven forwards (sign +1) or
    backwards (-1), turning left (angle > 0, in the image's theta) by ``angle``."""
    out = []
    for k in range(n + 1):
        a = angle * k / n
        # the centre is to the robot's left (theta + pi/2) for a left turn, px
        cx, cy = x - radius * math.sin(theta), y + radius * math.cos(theta)
        th = theta + sign * a
        out.append((cx + radius * math.sin(th), cy - radius * math.cos(th), th))
    return np.array(out)


def test_a_path_splits_at_its_cusps():
    forward = np.column_stack([np.linspace(100, 200, 11), np.full(11, 240.0), np.zeros(11)])
    back = np.column_stack([np.linspace(200, 150, 6), np.full(6, 240.0), np.zeros(6)])
    parts = stretches(np.vstack([forward, back[1:]]))
    assert [sign for _, _, sign in parts] == [1, -1]
    assert parts[0][1][-1] == pytest.approx(100.0) and parts[1][1][-1] == pytest.approx(50.0)
    assert parts[0][0][-1, 0] == pytest.approx(200.0) == parts[1][0][0, 0]


def test_the_follower_drives_each_stretch_its_own_way_to_the_end():
    """Forwards 90 px, then backwards round a 60 px arc by a quarter turn: it ends within
    its tolerance of the end pose, moving forwards on the first stretch and backwards on
    the second."""
    first = np.column_stack([np.linspace(150, 240, 31), np.full(31, 240.0), np.zeros(31)])
    second = arc(240.0, 240.0, 0.0, 60.0, math.pi / 2, -1)
    path = np.vstack([first, second[1:]])
    follower = TwoWayFollower(path, DiffDrive(SPEC.wheel_base, SPEC.max_wheel_speed))
    pose = path[0].copy()
    directions = []
    for _ in range(900):
        if follower.done:
            break
        left, right = follower.command(pose, DT)
        directions.append((follower._stretch, (left + right) / 2))
        pose = integrate(pose, left, right, SPEC.wheel_base, DT)
    assert follower.done
    end = path[-1]
    assert math.hypot(pose[0] - end[0], pose[1] - end[1]) < follower.tolerance + 1.0
    assert abs(math.remainder(pose[2] - end[2], 2 * math.pi)) < 0.15
    assert all(v >= 0 for k, v in directions if k == 0)
    assert all(v <= 0 for k, v in directions if k == 1)
    assert any(v < -10 for k, v in directions if k == 1)


def test_the_follower_rejects_a_bad_path():
    with pytest.raises(ValueError, match="path"):
        TwoWayFollower(np.zeros((1, 3)), DiffDrive())
    with pytest.raises(ValueError, match="speed"):
        TwoWayFollower(np.zeros((3, 3)), DiffDrive(), speed=0.0)


def test_stall_fires_only_without_progress():
    stall = Stall(stall_time=2.0, min_progress=15.0)
    t, fired = 0.0, []
    for left in np.linspace(300, 100, 61):  # 200 px in 2 s: progress
        fired.append(stall.update(t, float(left)))
        t += 1 / 30
    assert not any(fired)
    t0 = t
    while not stall.update(t, 100.0):  # then none
        t += 1 / 30
    assert t - t0 == pytest.approx(2.0, abs=0.05)
    assert not stall.update(t, None)
    rest, k = path_remaining(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 20.0]]), (9.0, 1.0))
    assert (rest, k) == (pytest.approx(20.0), 1)


# contested seed 3: the attacker ends up with an obstacle ahead and the image's left edge
# behind; its way on (to the right) needs a turn its tail has no room for
PINNED = np.array([94.6, 212.7, 1.05])
OBSTACLE = np.array([[160.1, 264.7, 39.6]])
WAY_ON = np.array([PINNED[:2], [200.0, 150.0], [300.0, 150.0]])


def test_a_planned_manoeuvre_gets_a_boxed_in_robot_out_touching_nothing():
    assert turning_room(SPEC, PINNED, OBSTACLE, IMAGE) < 0
    path = WAY_ON
    manoeuvre = Manoeuvre(SPEC)
    assert manoeuvre.plan(3.0, PINNED, path, OBSTACLE, IMAGE)
    pose, t = PINNED.copy(), 3.0
    while True:
        command = manoeuvre.command(t, pose, DT)
        if command is None:
            break
        pose = integrate(pose, *command, SPEC.wheel_base, DT)
        t += DT
        assert clearance(SPEC, pose, OBSTACLE) > 0 and edge_clearance(SPEC, pose, IMAGE) > 0
    assert manoeuvre.planned == 1
    # it got on: room to turn, or nearer its way on and facing along it
    assert turning_room(SPEC, pose, OBSTACLE, IMAGE) > 0 or (
        abs(math.remainder(pose[2], 2 * math.pi)) < 0.5 and pose[0] > 150
    )


def test_a_turn_the_image_edge_forbids_is_made_as_a_many_point_turn():
    # along the bottom edge, facing right, asked to face up: turning in place would swing
    # the tail (112 px behind the axle) out of the image
    pose = np.array([320.0, 420.0, 0.0])
    up = -math.pi / 2
    swept = [edge_clearance(SPEC, (320.0, 420.0, up * k / 40), IMAGE) for k in range(41)]
    assert min(swept) < 0
    manoeuvre = Manoeuvre(SPEC)
    assert manoeuvre.turn(3.0, pose, up, np.zeros((0, 3)), IMAGE)
    t = 3.0
    while (command := manoeuvre.command(t, pose, DT)) is not None:
        pose = integrate(pose, *command, SPEC.wheel_base, DT)
        t += DT
        assert edge_clearance(SPEC, pose, IMAGE) > 0
    # it ends facing up (or within the turn's slack of it), near where it began, or with
    # room to turn in place the rest of the way
    assert (
        abs(math.remainder(pose[2] - up, 2 * math.pi)) <= math.pi / 8 + 0.1
        or turning_room(SPEC, pose, np.zeros((0, 3)), IMAGE) > 0
    )
    assert math.hypot(pose[0] - 320.0, pose[1] - 420.0) < 100.0


def test_a_turn_not_found_is_not_planned_again_from_the_same_spot():
    # each try spends up to three plans' budgets: a wedged robot, asked again 2 s later
    # from where it stands among the same obstacles, would spend them for nothing
    manoeuvre = Manoeuvre(SPEC)
    calls = []

    class Unsolved:
        def plan(self, problem):
            calls.append(problem.goal)
            return type(
                "Plan", (), {"solved": False, "path": np.zeros((0, 3)), "collision_checks": 100}
            )()

    manoeuvre.planner = Unsolved()
    pose, none = np.array([320.0, 240.0, 0.0]), np.zeros((0, 3))
    assert not manoeuvre.turn(3.0, pose, 1.0, none, IMAGE) and len(calls) == 3
    assert not manoeuvre.turn(5.0, pose + [0.2, 0.0, 0.0], 1.0, none, IMAGE)
    assert len(calls) == 3  # the same turn, the same spot: not tried
    assert not manoeuvre.turn(7.0, pose, 1.0, np.array([[320.0, 60.0, 20.0]]), IMAGE)
    assert len(calls) == 6  # an obstacle moved (the other robot): tried again
    assert not manoeuvre.turn(9.0, pose + [5.0, 0.0, 0.0], 1.0, none, IMAGE)
    assert len(calls) == 9  # moved on: tried again


def test_turn_left_is_the_arc_the_far_corners_have_yet_to_swing():
    spec = RobotSpec()
    obs = Observation(np.array([300.0, 240.0, 0.0]), None, (), np.zeros((0, 3)), None, IMAGE, 0)
    turn = turn_to_make(spec, obs, Decision(np.array([300.0, 240.0, 1.0]), 0.0))
    assert turn == (1.0, pytest.approx(spec.circumscribed_radius))
    # the shorter way round: 2 pi - 4 rad
    turn = turn_to_make(spec, obs, Decision(np.array([300.0, 240.0, 4.0]), 0.0))
    assert turn[1] == pytest.approx((2 * math.pi - 4.0) * spec.circumscribed_radius)
    # a goal elsewhere, one without a heading, or a turn that is done: no turn to make
    assert turn_to_make(spec, obs, Decision(np.array([310.0, 240.0, 1.0]), 0.0)) is None
    assert turn_to_make(spec, obs, Decision(np.array([300.0, 240.0]), 0.0)) is None
    assert turn_to_make(spec, obs, Decision(np.array([300.0, 240.0, 0.01]), 0.0)) is None
    assert turn_to_make(spec, obs, Decision(None, 0.0)) is None


def test_a_manoeuvre_held_where_it_is_ends():
    # the world refusing every move (a contact the plan's margin did not foresee): the
    # manoeuvre ends after HELD s instead of pressing on until its 12 s timeout
    manoeuvre = Manoeuvre(SPEC)
    assert manoeuvre.plan(3.0, PINNED, WAY_ON, OBSTACLE, IMAGE)
    t, held = 3.0, []
    while manoeuvre.command(t, PINNED, DT) is not None:
        held.append(t)
        t += DT
    assert held and 3.0 + HELD - 2 * DT <= t <= 3.0 + HELD + 2 * DT
    # while it moves, it goes on
    manoeuvre = Manoeuvre(SPEC)
    assert manoeuvre.plan(3.0, PINNED, WAY_ON, OBSTACLE, IMAGE)
    pose, t = PINNED.copy(), 3.0
    for _ in range(int(2 * HELD / DT)):
        command = manoeuvre.command(t, pose, DT)
        assert command is not None
        pose = integrate(pose, *command, SPEC.wheel_base, DT)
        t += DT


def test_the_same_plan_from_the_same_seed():
    path = WAY_ON
    runs = []
    for _ in range(2):
        m = Manoeuvre(SPEC)
        assert m.plan(3.0, PINNED, path, OBSTACLE, IMAGE)
        runs.append(np.vstack([p for p, _, _ in m.follower.stretches]))
    assert np.array_equal(*runs)


def test_no_manoeuvre_from_a_pose_that_overlaps_an_obstacle():
    inside = np.array([160.0, 264.0, 0.0])
    assert not Manoeuvre(SPEC).plan(
        0.0, inside, np.array([[160, 262], [300, 262]]), OBSTACLE, IMAGE
    )


@pytest.mark.parametrize("seed", [3, 51, 78])
def test_the_attacker_boxed_in_gets_its_shot(seed):
    # contested seeds against a robot that stays put, each a timeout before: 3, turning
    # back and forth by the image edge; 51 and 78, hemmed in by three obstacles where the
    # planner's disc (kept 120 px from the edge, to turn anywhere) finds no way on, while
    # the footprint, driven lengthwise, has one. A planned manoeuvre gets it out
    teams = [Team(t, "rrtconnect", "pi", "truth") for t in ("attack", "idle")]
    result = play(MatchSpec("contested", seed, *teams, time_limit=30.0, seed=seed))
    assert result.outcome == "hit" and result.counts.collisions == 0
    assert result.counts.planned_manoeuvres >= 1


@pytest.mark.parametrize("controller", ["pi", "mpc"])
@pytest.mark.parametrize("hider", ["hide", "idle"])
def test_course_seed_9_pins_no_one(controller, hider):
    # the pinned configuration: the attacker was pinned against an obstacle for
    # 30 s there; now it gets its shot, touching nothing
    teams = Team("attack", "asia", controller, "truth"), Team(hider, "asia", controller, "truth")
    result = play(MatchSpec("course", 9, *teams, time_limit=30.0, seed=9))
    assert result.outcome == "hit" and result.time < 10.0
    assert result.counts.collisions == 0


def test_a_manoeuvre_not_found_fails_fast_and_is_not_sought_again():
    """A call's budget is split between its goals (a failing search slows as it grows);
    the same way on, asked again from the same spot, is not planned again."""
    manoeuvre = Manoeuvre(SPEC, max_checks=9_000)
    budgets, goals = [], []

    class Unsolved:
        max_checks = manoeuvre.planner.max_checks  # each goal's budget

        def plan(self, problem):
            budgets.append(self.max_checks)
            goals.append(problem.goal)
            return type(
                "Plan", (), {"solved": False, "path": np.zeros((0, 3)), "collision_checks": 3_000}
            )()

    manoeuvre.planner = Unsolved()
    pose, none = np.array([320.0, 240.0, 0.0]), np.zeros((0, 3))
    path = np.array([[320.0, 240.0], [600.0, 240.0]])
    assert not manoeuvre.plan(1.0, pose, path, none, IMAGE)
    assert len(goals) == 3 and budgets == [3_000] * 3 and manoeuvre.failed == 1
    assert not manoeuvre.plan(1.5, pose + [0.3, 0.0, 0.0], path, none, IMAGE)
    assert len(goals) == 3  # the same way on from the same spot: not planned
    assert not manoeuvre.plan(2.0, pose, path + [0.0, 40.0], none, IMAGE)
    assert len(goals) == 6  # somewhere else to go: planned
    # and the real planner's budget is a third of the call's
    assert Manoeuvre(SPEC, max_checks=9_000).planner.max_checks == 3_000
