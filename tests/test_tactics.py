"""Tactics (course report section 5): the hiding geometry and the attacker's firing rule."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from arena_planners.arena.agents import tactics
from arena_planners.arena.agents.recovery import clearance, edge_clearance
from arena_planners.arena.agents.tactics import (
    Observation,
    hide_point,
    in_shadow,
    line_free,
    perpendicular_foot,
)
from arena_planners.arena.game.laser import cast, ray_edge
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.core.defaults import IMAGE_RECT
from arena_planners.core.geometry import rectangle_point_distance

from .conftest import clear_cases, random_discs

BOUNDS = IMAGE_RECT
SPEC = RobotSpec()


def test_foot_of_the_perpendicular_eq_5_1_to_5_3():
    foot, k = perpendicular_foot(np.array([0.0, 0.0]), np.array([10.0, 0.0]), np.array([5.0, 7.0]))
    assert foot == pytest.approx([5.0, 0.0]) and k == pytest.approx(0.5)
    # eq. 5.3 as printed, (x_b - x_a)^2 twice, would give k = 15 / 18 here
    foot, k = perpendicular_foot(np.array([0.0, 0.0]), np.array([3.0, 4.0]), np.array([5.0, 0.0]))
    assert k == pytest.approx(0.6) and foot == pytest.approx([1.8, 2.4])
    assert np.dot(foot - np.array([5.0, 0.0]), [3.0, 4.0]) == pytest.approx(0.0)  # eq. 5.1


def brute_force(own, enemy, obstacles, radius, step=1.0):
    xs, ys = np.meshgrid(
        np.arange(radius, 640 - radius + 1e-9, step), np.arange(radius, 480 - radius + 1e-9, step)
    )
    p = np.column_stack([xs.ravel(), ys.ravel()])
    ok = np.ones(len(p), bool)
    shadow = np.zeros(len(p), bool)
    for o in obstacles:
        ok &= np.hypot(*(p - o[:2]).T) >= o[2] + radius
        d = p - enemy
        t = np.clip(((o[:2] - enemy) @ d.T) / np.einsum("ij,ij->i", d, d), 0, 1)
        shadow |= np.hypot(*(enemy + t[:, None] * d - o[:2]).T) <= o[2]
    valid = p[ok & shadow]
    return valid[np.argmin(np.hypot(*(valid - own).T))] if len(valid) else None


def random_case(rng):
    obstacles = random_discs(rng, (160, 120, 480, 360))
    own = np.array([rng.uniform(50, 590), rng.uniform(50, 430)])
    enemy = np.array([rng.uniform(50, 590), rng.uniform(50, 430)])
    return own, enemy, obstacles


def test_hiding_points_are_hidden_clear_and_the_nearest():
    checked = 0
    for own, enemy, obstacles in clear_cases(random_case, seed=5, n=60):
        point = hide_point(own, enemy, obstacles, 40.0, BOUNDS)
        best = brute_force(own, enemy, obstacles, 40.0, step=2.0)
        if best is None:
            assert point is None
            continue
        checked += 1
        assert point is not None
        assert any(in_shadow(point[:2], enemy, o, tol=1e-6) for o in obstacles)
        assert np.all(np.hypot(*(obstacles[:, :2] - point[:2]).T) >= obstacles[:, 2] + 40 - 1e-6)
        assert 40 - 1e-6 <= point[0] <= 600 + 1e-6 and 40 - 1e-6 <= point[1] <= 440 + 1e-6
        # the nearest: no valid point of a 2 px grid over the whole arena is nearer
        assert math.dist(point[:2], own) <= math.dist(best, own) + 1e-6
        # facing away from the enemy
        away = math.atan2(point[1] - enemy[1], point[0] - enemy[0])
        assert abs(math.remainder(point[2] - away, 2 * math.pi)) < 1e-9
    assert checked > 30


def test_the_course_reports_figure_5_2():
    # enemy O on the left, three obstacles, own robot P beyond them: P hides at the nearest
    # foot of the perpendicular behind an obstacle, here behind the middle one (point C)
    enemy = np.array([100.0, 240.0])
    obstacles = np.array([[300.0, 140.0, 35.5], [320.0, 240.0, 35.5], [300.0, 340.0, 35.5]])
    own = np.array([470.0, 235.0])
    point = hide_point(own, enemy, obstacles, 40.0, BOUNDS)
    feet = []
    for o in obstacles:
        foot, k = perpendicular_foot(enemy, o[:2], own)
        if k > 1 and math.dist(foot, o[:2]) >= o[2] + 40:
            feet.append(foot)
    nearest_foot = min(feet, key=lambda f: math.dist(f, own))
    assert math.dist(nearest_foot, [470.0, 240.0]) < 1e-9  # the foot behind obstacle E
    assert math.dist(point[:2], own) <= math.dist(nearest_foot, own) + 1e-9
    assert in_shadow(point[:2], enemy, obstacles[1])


def test_a_foot_between_enemy_and_obstacle_is_not_hidden():
    enemy, obstacle = np.array([100.0, 240.0]), np.array([[320.0, 240.0, 35.5]])
    own = np.array([200.0, 300.0])  # its foot (200, 240) lies in front of the obstacle
    point = hide_point(own, enemy, obstacle, 40.0, BOUNDS)
    assert point[0] > 320.0  # it goes round to the far side
    assert in_shadow(point[:2], enemy, obstacle[0], tol=1e-6)


def test_no_obstacle_no_hiding_place():
    assert hide_point((100, 100), (500, 300), np.zeros((0, 3)), 40.0, BOUNDS) is None


def observation(own, enemy, obstacles):
    ys, xs = np.mgrid[0:480, 0:640] + 0.5
    free = np.ones((480, 640), bool)
    for x, y, r in obstacles:
        free &= (xs - x) ** 2 + (ys - y) ** 2 >= r * r
    markers = tuple(tuple(m) for m in SPEC.marker_points(np.array(enemy, float)))
    return Observation(
        np.array(own), np.array(enemy), markers, np.array(obstacles), free, BOUNDS, 0.0
    )


@settings(max_examples=40, deadline=None)
@given(
    st.floats(80, 560),
    st.floats(80, 400),
    st.floats(-3, 3),
    st.floats(80, 560),
    st.floats(80, 400),
    st.floats(-3, 3),
    st.floats(150, 490),
    st.floats(100, 380),
)
def test_the_attacker_never_fires_through_an_obstacle(ax, ay, ath, bx, by, bth, ox, oy):
    # a world that can be: the robots apart (no turn brings them together) and the
    # obstacle clear of both footprints
    assume(math.dist((ax, ay), (bx, by)) > 2 * SPEC.circumscribed_radius)
    for x, y, th in ((ax, ay, ath), (bx, by, bth)):
        cx, cy = SPEC.footprint_centre((x, y, th))
        assume(rectangle_point_distance(cx, cy, th, 70.0, 42.0, ox, oy) > 35.5)
    obstacles = [(ox, oy, 35.5)]
    attack = tactics.make("attack")
    attack.reset(0)
    obs = observation((ax, ay, ath), (bx, by, bth), obstacles)
    laser = np.array([ax + 31 * math.cos(ath), ay + 31 * math.sin(ath)])
    target = min(obs.enemy_markers, key=lambda m: math.dist(m, laser))
    # the ground truth, independently: how far the segment from the laser to the marker
    # passes from the obstacle's centre, and where the servo must point
    rel, to = np.array([ox, oy]) - laser, np.array(target) - laser
    t = min(max(float(rel @ to) / float(to @ to), 0.0), 1.0)
    gap = math.dist(laser + t * to, (ox, oy)) - 35.5
    wanted = math.atan2(to[1], to[0]) - ath
    wanted = math.atan2(math.sin(wanted), math.cos(wanted))
    fired = False
    for _ in range(60):  # long enough for the servo to settle on its aim
        decision = attack.decide(obs)
        if decision.fire:
            fired = True
            # at whatever part it aimed: the beam, traced exactly, stops on the enemy's
            # footprint, not on the obstacle or the image's edge
            stop = cast(
                laser, ath + attack._servo_fired, np.array(obstacles), np.array([bx, by, bth]),
                SPEC.length, SPEC.width, (640.0, 480.0), SPEC.axle_offset,
            )  # fmt: skip
            assert stop.cause == "robot"
            break
    apart = math.dist(laser, target) > 20.0
    if gap > 10.0 and abs(wanted) < math.pi / 2 - 0.05 and apart:
        assert fired, "a clear line within the servo's reach: the attacker must fire"


def test_line_free_walks_the_mask():
    obs = observation((100, 240, 0), (500, 240, 0), [(300, 240, 30)])
    assert not line_free(obs.free_mask, np.array([100.0, 240.0]), np.array([500.0, 240.0]))
    assert line_free(obs.free_mask, np.array([100.0, 300.0]), np.array([500.0, 300.0]))
    assert not line_free(
        obs.free_mask, np.array([100.0, 273.0]), np.array([500.0, 273.0]), margin=5.0
    )  # 3 px from the rim: inside the safety corridor


def test_tactic_registry():
    assert tactics.available() == ["attack", "flee", "hide", "hide-report", "idle", "wander"]
    with pytest.raises(ValueError, match="unknown tactic 'dance'; available"):
        tactics.make("dance")
    with pytest.raises(ValueError, match=r"unknown parameters \['speed'\]"):
        tactics.make("hide", speed=2)


def test_the_attacker_turns_its_body_to_a_target_beyond_the_servo():
    # the enemy 120 px straight behind, in the open: the servo reaches +-pi/2 only
    attack = tactics.make("attack")
    attack.reset(0)
    decision = attack.decide(observation((300.0, 240.0, 0.0), (180.0, 240.0, 0.0), []))
    assert not decision.fire and decision.goal is not None
    assert decision.goal[:2] == pytest.approx([300.0, 240.0])  # turn where it stands
    assert abs(math.remainder(decision.goal[2] - math.pi, 2 * math.pi)) < 1e-9
    # within the servo's reach: stand and aim with the servo alone
    attack.reset(0)
    decision = attack.decide(observation((300.0, 240.0, 0.0), (380.0, 120.0, 0.0), []))
    assert decision.goal is None


def sweep_room(own, heading, obstacles):
    """The least room (px) the footprint keeps from the obstacles and the image's edge as
    it turns in place the shorter way from ``own`` to ``heading``, sampled every 0.01 rad."""
    x, y, theta = own
    turn = math.remainder(heading - theta, 2 * math.pi)
    room = math.inf
    for t in np.linspace(0.0, 1.0, max(int(abs(turn) / 0.01), 1) + 1):
        pose = (x, y, theta + turn * t)
        room = min(room, edge_clearance(SPEC, pose, BOUNDS))
        if len(obstacles):
            room = min(room, clearance(SPEC, pose, np.array(obstacles, float)))
    return room


def within_servo(own, heading, target):
    """How far inside the servo's reach (rad) the target lies from the laser, once the body
    faces ``heading`` where it stands (negative: beyond it)."""
    lx = own[0] + SPEC.laser_offset * math.cos(heading)
    ly = own[1] + SPEC.laser_offset * math.sin(heading)
    bearing = math.atan2(target[1] - ly, target[0] - lx)
    return SPEC.servo_limit - abs(math.remainder(bearing - heading, 2 * math.pi))


def test_a_far_target_beyond_the_servo_is_turned_for_where_the_attacker_stands():
    # the enemy 350 px straight behind, in the open: far beyond the 150 px stand-off, the
    # body turns where it stands (driving to a stand-off point first pinned an attacker
    # beside an obstacle) to face it, and the laser is not fired while out of reach
    attack = tactics.make("attack")
    attack.reset(0)
    decision = attack.decide(observation((450.0, 240.0, 0.0), (100.0, 240.0, 0.0), []))
    assert not decision.fire and decision.goal is not None
    assert decision.goal[:2] == pytest.approx([450.0, 240.0])
    assert abs(math.remainder(decision.goal[2] - math.pi, 2 * math.pi)) < 1e-9


@pytest.mark.parametrize(
    "own, enemy, obstacles",
    [
        # an obstacle 90 px beside the axle: the tail (120 px round it) would sweep into it
        # turning to face the enemy, not turning the other way a quarter turn
        ((450.0, 240.0, 0.0), (100.0, 240.0, 0.0), [(450.0, 130.0, 20.0)]),
        # by the image's edge: a half turn swings the tail out, a quarter turn does not
        ((560.0, 240.0, 0.0), (160.0, 240.0, 0.0), []),
    ],
)
def test_a_blocked_turn_to_face_the_target_turns_only_as_far_as_the_servo_needs(
    own, enemy, obstacles
):
    # where standing and aiming needs no half turn: the body turns where it stands the
    # way that sweeps clear, until the target is within the servo's reach (it drove to a
    # stand-off point 200 px away instead)
    assert sweep_room(own, math.pi, obstacles) < 0  # facing the enemy is blocked
    attack = tactics.make("attack")
    attack.reset(0)
    decision = attack.decide(observation(own, enemy, obstacles))
    assert not decision.fire and decision.goal is not None
    assert decision.goal[:2] == pytest.approx(own[:2])
    assert sweep_room(own, decision.goal[2], obstacles) >= 3.0  # the turn sweeps clear
    # only as far as brings one of its targets within the servo's reach (a quarter turn
    # and a little, not the half turn to face the enemy)
    obs = observation(own, enemy, obstacles)
    inside = max(within_servo(own, decision.goal[2], t) for t in attack.targets(obs))
    assert 0.0 < inside < 0.3
    assert abs(math.remainder(decision.goal[2] - own[2], 2 * math.pi)) < math.pi / 2 + 0.3


def test_a_boxed_in_attacker_aims_at_a_target_the_servo_reaches():
    # contested seed 78, asia with the MPC against an idle robot, at 8 s: the attacker by
    # the image's bottom edge, the enemy 154 px up and to the right. Its cheapest target
    # lay just beyond the servo's reach, and the turn for it swings the tail out of the
    # image one way and into an obstacle the other; it asked for that turn until the 30 s
    # limit. Other targets on the enemy's footprint are within the servo's reach
    own, enemy = (544.82, 395.85, -0.36), (592.86, 248.77, -0.47)
    obstacles = [(296.7, 260.0, 35.5), (410.5, 309.1, 39.6), (349.8, 168.5, 39.6)]
    facing = math.atan2(enemy[1] - own[1], enemy[0] - own[0])
    assert sweep_room(own, facing, obstacles) < 0
    assert sweep_room(own, own[2] - 0.1, obstacles) < 0  # towards it: the edge
    assert sweep_room(own, own[2] + 1.0, obstacles) < 3.0  # the other way: an obstacle
    attack = tactics.make("attack")
    attack.reset(0)
    attack._servo, attack._target = -math.pi / 2, 4  # as the match left them: that target
    obs = observation(own, enemy, obstacles)
    decisions = [attack.decide(obs) for _ in range(40)]
    assert all(d.goal is None for d in decisions)  # it stands and aims
    assert any(d.fire for d in decisions)


def test_a_far_attacker_with_a_clear_line_stands_and_aims_instead_of_driving_on():
    # 400 px away (beyond the standoff), in the open, within the servo's reach: driving on
    # would turn the body and swing the laser (ahead of the axle) off a line that may be
    # open only from here, so it stands and fires from where it is
    attack = tactics.make("attack")
    attack.reset(0)
    obs = observation((100.0, 240.0, 0.3), (500.0, 240.0, 0.0), [])
    decisions = [attack.decide(obs) for _ in range(40)]
    assert all(d.goal is None for d in decisions)
    assert any(d.fire for d in decisions)


def test_the_attacker_aims_at_an_exposed_part_of_the_footprint():
    # both markers behind the obstacle, the tail's far side in view: the footprint attacker
    # fires there (and its beam lands on the robot); the report's marker rule does not
    obstacles = [(300.0, 240.0, 35.5)]
    own, enemy = (100.0, 240.0, 0.0), (420.0, 262.0, 0.0)
    laser = np.array([131.0, 240.0])
    obs = observation(own, enemy, obstacles)
    for m in obs.enemy_markers:
        assert not line_free(obs.free_mask, laser, np.array(m), 4.0)
    for aim_at, should_fire in (("footprint", True), ("markers", False)):
        attack = tactics.make("attack", aim_at=aim_at)
        fired = any(attack.decide(obs).fire for _ in range(60))
        assert fired == should_fire
        if fired:
            stop = cast(
                laser, attack._servo_fired, np.array(obstacles), np.array(enemy),
                SPEC.length, SPEC.width, (640.0, 480.0), SPEC.axle_offset,
            )  # fmt: skip
            assert stop.cause == "robot"
    with pytest.raises(ValueError, match="aim_at"):
        tactics.make("attack", aim_at="wheels")


def test_a_turn_in_place_is_judged_as_every_sampled_pose_would_judge_it():
    """The attacker's turn check skips the sampled headings a pose's room vouches for; it
    gives the answer of looking at every one (its plain twin)."""
    from arena_planners.arena.agents import attack as attack_module

    rng = np.random.default_rng(21)
    tactic = tactics.make("attack")
    image = (0.0, 0.0, 640.0, 480.0)
    answers = set()
    for _ in range(400):
        n = int(rng.integers(1, 4))
        obstacles = np.column_stack(
            [rng.uniform((60, 60), (580, 420), (n, 2)), rng.uniform(20, 40, n)]
        )
        own = np.array([*rng.uniform((120, 120), (520, 360)), rng.uniform(-3, 3)])
        obs = observation(own, [600.0, 60.0, 0.0], obstacles)
        heading = float(rng.uniform(-3, 3))
        turn = attack_module.wrap_angle(heading - own[2])
        steps = max(int(math.ceil(abs(turn) / attack_module._TURN_STEP)), 1)
        twin = all(
            min(
                clearance(SPEC, (own[0], own[1], own[2] + turn * k / steps), obstacles),
                edge_clearance(SPEC, (own[0], own[1], own[2] + turn * k / steps), image),
            )
            >= attack_module._TURN_MARGIN
            for k in range(steps + 1)
        )
        assert tactic._turn_free(obs, heading) == twin
        answers.add(twin)
    assert answers == {True, False}


def test_the_attacker_picks_the_cheapest_target_with_a_clear_line():
    """The attacker checks lines only in order of cost until one is clear; it picks what
    checking every target's line would pick (its plain twin): the least servo travel plus
    three times the body's turn, the first such target on a tie."""
    from arena_planners.arena.agents import attack as attack_module

    rng = np.random.default_rng(8)
    checked = beyond = 0
    for _ in range(150):
        n = int(rng.integers(1, 4))
        obstacles = np.column_stack(
            [rng.uniform((150, 100), (490, 380), (n, 2)), rng.uniform(20, 40, n)]
        )
        own = np.array([*rng.uniform((60, 60), (580, 420)), rng.uniform(-3, 3)])
        enemy = np.array([*rng.uniform((60, 60), (580, 420)), rng.uniform(-3, 3)])
        obs = observation(own, enemy, obstacles)
        tactic = tactics.make("attack")
        laser = own[:2] + tactic.laser_offset * np.array([math.cos(own[2]), math.sin(own[2])])
        best, twin = math.inf, None
        for k, point in enumerate(tactic.targets(obs)):
            if math.dist(point, laser) < attack_module._NEAREST_AIM:
                continue
            angle, error = attack_module.aim_laser(own, tactic.laser_offset, point)
            corridor = tactic.margin + tactic.aim_tolerance * math.dist(point, laser)
            if not line_free(obs.free_mask, laser, np.array(point), corridor):
                continue
            cost = abs(angle) + 3.0 * abs(error)
            if cost < best:
                best, twin = cost, (k, error)
        # (a target beyond the servo is kept only if the body's turn is free: here it is)
        tactic._free_turn = lambda obs, heading, error: heading
        tactic.decide(obs)
        assert tactic._target == (None if twin is None else twin[0])
        checked += twin is not None
        beyond += twin is not None and abs(twin[1]) >= 1e-9
    assert checked >= 60 and beyond >= 10


@pytest.mark.parametrize(
    "origin, angle, want",
    [
        ((100.0, 100.0), 0.0, 540.0),  # straight to the right edge
        ((100.0, 100.0), math.pi, 100.0),  # to the left one
        ((100.0, 100.0), -math.pi / 2, 100.0),  # up, to the top
        ((100.0, 100.0), math.pi / 4, 380.0 * math.sqrt(2)),  # the bottom first (y 480)
        ((600.0, 50.0), math.atan2(-1.0, 1.0), 40.0 * math.sqrt(2)),  # the right edge
    ],
)
def test_the_beam_meets_the_image_edge_where_the_closed_form_says(origin, angle, want):
    direction = np.array([math.cos(angle), math.sin(angle)])
    assert ray_edge(np.array(origin), direction, (640.0, 480.0)) == pytest.approx(want)


def test_a_beam_along_an_axis_with_a_subnormal_crosswise_part_does_not_overflow():
    # (hypothesis found one: dividing by the tiny component overflowed, with a warning)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for d in (1e-320, -1e-320, 1e-16, -1e-16):
            origin = np.array([np.float64(100.0), np.float64(200.0)])
            assert ray_edge(origin, np.array([1.0, d]), (640.0, 480.0)) == 540.0
            assert ray_edge(origin, np.array([d, -1.0]), (640.0, 480.0)) == 200.0
