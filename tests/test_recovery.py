"""Getting unstuck: the footprint's clearances against FCL and closed forms, the stuck
detector, the choice of manoeuvre, and whole matches that would stall without it."""

import math

import numpy as np
import pytest

from arena_planners.arena import RobotSpec
from arena_planners.arena.agents.recovery import (
    Recovery,
    best_move,
    clearance,
    edge_clearance,
    edge_escape,
    keep_inside,
    turning_room,
)
from arena_planners.arena.game.footprint import FootprintCollider
from arena_planners.arena.match import MatchSpec, Team, play
from arena_planners.control import integrate
from arena_planners.core.defaults import IMAGE_RECT

SPEC = RobotSpec()
IMAGE = IMAGE_RECT


def test_clearance_against_sampled_outlines_and_fcl():
    rng = np.random.default_rng(4)
    obstacles = np.array([[320.0, 240.0, 35.5]])
    fcl = FootprintCollider(obstacles, {"A": SPEC.footprint_dims})
    checked = 0
    for _ in range(200):
        pose = np.array([*rng.uniform((150, 80), (490, 400)), rng.uniform(-math.pi, math.pi)])
        gap = clearance(SPEC, pose, obstacles)
        d, _ = fcl.obstacle_distance("A", pose)
        if d > 0:
            # the outline sampled every 0.01 px: within that of the closed form
            c = SPEC.corners(pose)
            outline = np.concatenate([np.linspace(c[i], c[(i + 1) % 4], 14000) for i in range(4)])
            brute = np.hypot(*(outline - obstacles[0, :2]).T).min() - obstacles[0, 2]
            assert gap == pytest.approx(brute, abs=1e-3)
            assert gap == pytest.approx(d, abs=0.05)  # FCL's GJK stops within ~0.01 px
            checked += 1
        else:
            assert gap <= 1e-6  # FCL answers 0 for any overlap; ours goes negative
    assert checked > 50
    assert clearance(SPEC, np.array([100.0, 100.0, 0.0]), np.zeros((0, 3))) == math.inf


def test_clearance_and_edge_clearance_equal_their_plain_twins():
    """The inlined forms against core.geometry's rectangle distance and extents, on many
    discs, overlapping ones included (negative gaps: the depth)."""
    from arena_planners.core.geometry import rectangle_extents, rectangle_point_distance

    rng = np.random.default_rng(11)
    obstacles = np.column_stack([rng.uniform((0, 0), (640, 480), (6, 2)), rng.uniform(5, 40, 6)])
    signs = set()
    for _ in range(2000):
        pose = np.array([*rng.uniform((0, 0), (640, 480)), rng.uniform(-4, 4)])
        cx, cy = SPEC.footprint_centre(pose)
        twin = min(
            rectangle_point_distance(cx, cy, pose[2], 70.0, 42.0, ox, oy) - r
            for ox, oy, r in obstacles
        )
        assert clearance(SPEC, pose, obstacles) == pytest.approx(twin, abs=1e-9)
        assert clearance(SPEC, pose, [tuple(o) for o in obstacles]) == pytest.approx(twin)
        signs.add(twin > 0)
        ex, ey = rectangle_extents(pose[2], 70.0, 42.0)
        edge = min(cx - ex, 640 - cx - ex, cy - ey, 480 - cy - ey)
        assert edge_clearance(SPEC, pose, IMAGE) == pytest.approx(edge, abs=1e-9)
    assert signs == {True, False}


def test_edge_clearance_closed_form():
    # axis-aligned at (150, 100): the footprint reaches x 38..178, y 58..142
    assert edge_clearance(SPEC, np.array([150.0, 100.0, 0.0]), IMAGE) == pytest.approx(38.0)
    # turned by 90 degrees (heading +y) the tail runs up to y 100 - 112: 12 px outside
    assert edge_clearance(SPEC, np.array([150.0, 100.0, math.pi / 2]), IMAGE) == pytest.approx(
        -12.0
    )
    # facing the left edge, the front (28 px ahead) is what comes nearest it
    assert edge_clearance(SPEC, np.array([40.0, 240.0, math.pi]), IMAGE) == pytest.approx(12.0)


def test_stuck_robot_backs_off_then_plans_afresh():
    r = Recovery(SPEC, stuck_time=1.0, duration=0.6)
    pose = np.array([300.0, 240.0, 0.0])
    obstacles = np.array([[300.0 + 69.0 + 35.5, 240.0, 35.5]])  # touching the front
    dt, t = 1 / 30, 0.0
    while t < 0.99:  # driving into it, not moving: not yet
        assert r.step(t, pose, obstacles, IMAGE, 80.0, 80.0) == (80.0, 80.0, False)
        t += dt
    left, right, fresh = r.step(t + dt, pose, obstacles, IMAGE, 80.0, 80.0)
    assert r.recoveries == 1 and not fresh
    # the manoeuvre opens the gap to the obstacle it was pushing against
    after = integrate(pose, left, right, SPEC.wheel_base, 0.6)
    assert clearance(SPEC, after, obstacles) > 10.0
    assert r.step(t + 0.3, pose, obstacles, IMAGE, 80.0, 80.0) == (left, right, False)
    assert r.step(t + 0.7, pose, obstacles, IMAGE, 80.0, 80.0) == (80.0, 80.0, True)


def test_standing_still_or_moving_is_not_stuck():
    r = Recovery(SPEC)
    pose = np.array([300.0, 240.0, 0.0])
    for k in range(100):
        assert r.step(k / 30, pose, np.zeros((0, 3)), IMAGE, 0.0, 0.0)[:2] == (0.0, 0.0)
        moving = pose + np.array([3.0 * k, 0.0, 0.0])
        assert r.step(k / 30, moving, np.zeros((0, 3)), IMAGE, 0.0, 0.0)[:2] == (0.0, 0.0)
    r = Recovery(SPEC)
    for k in range(100):
        moving = pose + np.array([0.0, 0.0, 0.1 * k])  # turning in place
        assert r.step(k / 30, moving, np.zeros((0, 3)), IMAGE, -50.0, 50.0)[:2] == (-50.0, 50.0)
    assert r.recoveries == 0
    off = Recovery(SPEC, stuck_time=0.0)
    for k in range(100):
        off.step(k / 30, pose, np.zeros((0, 3)), IMAGE, 80.0, 80.0)
    assert off.recoveries == 0


def test_the_manoeuvre_never_leaves_the_image():
    rng = np.random.default_rng(7)
    obstacles = np.array([[320.0, 240.0, 35.5]])
    for _ in range(100):
        pose = np.array([*rng.uniform((82, 82), (558, 398)), rng.uniform(-math.pi, math.pi)])
        move = best_move(SPEC, pose, obstacles, IMAGE, 0.6)
        if move is None:
            continue
        for t in np.linspace(0, 0.6, 25):
            assert edge_clearance(SPEC, integrate(pose, *move, SPEC.wheel_base, t), IMAGE) > 0
    # a footprint that fills the image has no way out
    tight = (0.0, 0.0, SPEC.length + 2.0, SPEC.width + 2.0)
    pose = np.array([SPEC.length / 2 + 1, SPEC.width / 2 + 1, 0.0])
    assert best_move(SPEC, pose, np.zeros((0, 3)), tight, 0.6) is None


def test_recovery_validation():
    with pytest.raises(ValueError, match="stuck_time"):
        Recovery(SPEC, stuck_time=-1.0)
    with pytest.raises(ValueError, match="stuck_time"):
        Team(stuck_time=-1.0)


def test_a_robot_that_would_be_pinned_turns_round_clear_of_the_obstacles():
    # contested seed 4: the attacker's turn in place swings its tail into an obstacle; it
    # used to be pinned there until the time limit. Its commands now stay clear of the
    # obstacle (a many-point turn) and it gets its shot, touching nothing, even with the
    # recovery from being stuck off
    teams = [Team(t, "asia", "pi", "truth", stuck_time=0.0) for t in ("attack", "idle")]
    result = play(MatchSpec("contested", 4, *teams, time_limit=30.0, seed=4))
    assert result.outcome == "hit" and result.counts.collisions == 0
    assert result.counts.manoeuvres >= 1 and result.counts.recoveries == 0


def test_clearance_keeps_a_turn_off_an_obstacle():
    from arena_planners.arena.agents.recovery import Clearance, clearance

    # an obstacle below the tail: turning in place (the tail swinging down) would hit it
    pose = np.array([300.0, 240.0, 0.0])
    obstacles = np.array([[230.0, 320.0, 35.5]])
    turn = (60.0, -60.0)
    hit = min(
        clearance(SPEC, integrate(pose, *turn, SPEC.wheel_base, t), obstacles)
        for t in np.linspace(0, 1.0, 50)
    )
    assert hit < 0  # left alone it would touch
    guard = Clearance(SPEC)
    pose_now, t = pose.copy(), 0.0
    for _ in range(30):
        left, right = guard.step(t, pose_now, *turn, obstacles, IMAGE)
        pose_now = integrate(pose_now, left, right, SPEC.wheel_base, 1 / 30)
        t += 1 / 30
        assert clearance(SPEC, pose_now, obstacles) > 0
    assert guard.manoeuvres >= 1
    # far from everything a command passes unchanged
    assert Clearance(SPEC).step(0.0, pose, *turn, np.zeros((0, 3)), IMAGE) == turn


def test_turning_room_closed_form():
    reach = SPEC.circumscribed_radius
    pose = np.array([200.0, 240.0, 1.0])
    assert turning_room(SPEC, pose, np.zeros((0, 3)), IMAGE) == pytest.approx(200.0 - reach)
    disc = np.array([[200.0, 140.0, 10.0]])  # 100 px above
    assert turning_room(SPEC, pose, disc, IMAGE) == pytest.approx(100.0 - 10.0 - reach)


def test_a_pinned_robot_backs_out_to_where_it_can_turn():
    # between two discs: turning in place would sweep its corners into the nearer one,
    # driving back along its axis takes it where it can
    pose = np.array([300.0, 240.0, -math.pi / 2])  # facing up the image
    obstacles = np.array([[380.0, 290.0, 35.5], [190.0, 280.0, 35.5]])
    assert turning_room(SPEC, pose, obstacles, IMAGE) < 0
    move = best_move(SPEC, pose, obstacles, IMAGE, 0.6)
    after = integrate(pose, *move, SPEC.wheel_base, 0.6)
    assert turning_room(SPEC, after, obstacles, IMAGE) > turning_room(SPEC, pose, obstacles, IMAGE)
    assert (
        min(
            clearance(SPEC, integrate(pose, *move, SPEC.wheel_base, t), obstacles)
            for t in np.linspace(0, 0.6, 13)
        )
        > 0
    )


def test_no_command_takes_the_footprint_out_of_the_image(scenario_factory):
    # random poses near the edges and random wheel speeds: one tick in the world with the
    # filtered command never ends out of bounds
    rng = np.random.default_rng(11)
    from arena_planners.arena import Command, World

    tried = 0
    while tried < 150:
        pose = np.array([*rng.uniform((60, 60), (580, 420)), rng.uniform(-math.pi, math.pi)])
        gap = edge_clearance(SPEC, pose, IMAGE)
        if not 0.2 < gap < 12.0:
            continue
        tried += 1
        left, right = rng.uniform(-100, 100, 2)
        safe = keep_inside(SPEC, pose, float(left), float(right), 1 / 30, IMAGE)
        world = World(scenario_factory(a=tuple(pose), b=(320.0, 240.0, 0.0)))
        world.step({"A": Command(*safe)}, 1 / 30)
        assert world.outcome is None, (pose, left, right, safe)
        assert edge_clearance(SPEC, world.pose("A"), IMAGE) >= min(gap, 1.0) - 1e-6


def test_the_edge_escape_gains_room_and_ends():
    # from random poses too near the edge to turn in place, the escape's moves (applied
    # tick by tick, as the match does) only ever gain room to turn, keep every corner
    # inside the image, and end: no dithering back and forth
    rng = np.random.default_rng(3)
    reach = SPEC.circumscribed_radius
    ran = 0
    for _ in range(400):
        pose = np.array([*rng.uniform((45, 45), (595, 435)), rng.uniform(-math.pi, math.pi)])
        if edge_clearance(SPEC, pose, IMAGE) < 2.0:
            continue
        room = min(pose[0], 640 - pose[0], pose[1], 480 - pose[1]) - reach
        moves = 0
        while (move := edge_escape(SPEC, pose, IMAGE, np.zeros((0, 3)))) is not None:
            pose = integrate(pose, *move, SPEC.wheel_base, 1 / 30)
            assert edge_clearance(SPEC, pose, IMAGE) > 0
            now = min(pose[0], 640 - pose[0], pose[1], 480 - pose[1]) - reach
            assert now >= room - 1e-6  # room never shrinks: no dither
            room, moves = now, moves + 1
            assert moves < 300
        ran += moves > 0
    assert ran >= 10


def _random_scene(rng, near_edge: bool):
    n = int(rng.integers(0, 4))
    obstacles = np.column_stack(
        [rng.uniform((60, 60), (580, 420), (n, 2)), rng.uniform(20, 40, n)]
    ).reshape(-1, 3)
    lo, hi = ((45, 45), (595, 435)) if near_edge else ((100, 100), (540, 380))
    return np.array([*rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)]), obstacles


def test_the_recovery_searches_pick_what_looking_at_every_move_would():
    """The edge escape, the guard that keeps the footprint inside and the one that keeps
    it clear skip the moves that cannot beat the best so far before their dearer checks;
    each picks what checking every move in full would pick (their plain twins)."""
    from arena_planners.arena.agents import recovery as rec

    rng = np.random.default_rng(12)
    seen = {"escape": set(), "inside": set(), "clear": set()}
    for _ in range(300):
        pose, obstacles = _random_scene(rng, near_edge=True)
        if edge_clearance(SPEC, pose, IMAGE) < 0 or clearance(SPEC, pose, obstacles) < 0:
            continue
        x, y, th = pose
        # edge_escape's twin
        now = rec.edge_room(SPEC, x, y, IMAGE)
        twin = None
        if now < 0:
            margin = min(edge_clearance(SPEC, pose, IMAGE), rec.EDGE_SAFE)
            gap = min(clearance(SPEC, pose, obstacles), 1.0)
            best_room = now + 0.25
            for left, right in rec.short_moves(SPEC, (math.inf, 400.0, -400.0, 150.0, -150.0)):
                v, w = rec.body_twist(left, right, SPEC.wheel_base)
                half, end, first = (
                    rec.integrate_twist(x, y, th, v, w, t) for t in (0.1, 0.2, 0.02)
                )
                ok = (
                    min(edge_clearance(SPEC, half, IMAGE), edge_clearance(SPEC, end, IMAGE))
                    >= margin
                    and clearance(SPEC, end, obstacles) >= gap
                    and rec.edge_room(SPEC, first[0], first[1], IMAGE) >= now
                )
                gained = rec.edge_room(SPEC, end[0], end[1], IMAGE)
                if ok and gained > best_room:
                    twin, best_room = (left, right), gained
        assert edge_escape(SPEC, pose, IMAGE, obstacles) == twin
        seen["escape"].add(twin is None)
        # keep_inside's twin, for a command straight at the nearest edge
        left, right = rng.uniform(-100, 100, 2)
        dt = 1 / 30
        floor = min(edge_clearance(SPEC, pose, IMAGE), rec.EDGE_SAFE) - 1e-9

        def after(le, ri, t, pose=pose):
            le, ri = min(max(le, -100.0), 100.0), min(max(ri, -100.0), 100.0)
            v, w = rec.body_twist(le, ri, SPEC.wheel_base)
            return edge_clearance(SPEC, rec.integrate_twist(*pose, v, w, t), IMAGE)

        expected = (left, right)
        if rec.edge_room(SPEC, x, y, IMAGE) <= 100.0 * dt + rec.EDGE_SAFE and not (
            after(left, right, dt / 2) >= floor and after(left, right, dt) >= floor
        ):
            expected, room = (0.0, 0.0), floor
            for le, ri in rec.short_moves(SPEC, (math.inf, 400.0, -400.0), in_place=True):
                if after(le, ri, dt / 2) >= floor and after(le, ri, dt) >= floor:
                    if after(le, ri, 0.2) > room:
                        expected, room = (le, ri), after(le, ri, 0.2)
        assert keep_inside(SPEC, pose, left, right, dt, IMAGE) == expected
        seen["inside"].add(expected == (left, right))
    for _ in range(300):
        pose, obstacles = _random_scene(rng, near_edge=False)
        if len(obstacles) == 0 or clearance(SPEC, pose, obstacles) < 0:
            continue
        left, right = rng.uniform(-100, 100, 2)
        near, floor = rec._near(SPEC, pose, obstacles)
        expected = (left, right)
        if len(near) and not rec._safe(SPEC, pose, left, right, near, floor):
            expected, room = (0.0, 0.0), -math.inf
            moves = rec.short_moves(SPEC, (math.inf, 300.0, -300.0, 150.0, -150.0), in_place=True)
            for le, ri in moves:
                if rec._safe(SPEC, pose, le, ri, near, floor):
                    end = integrate(pose, le, ri, SPEC.wheel_base, rec.CLEAR_HORIZON)
                    gain = turning_room(SPEC, end, near, IMAGE)
                    if gain > room:
                        expected, room = (le, ri), gain
        assert rec.Clearance(SPEC).step(0.0, pose, left, right, obstacles, IMAGE) == expected
        seen["clear"].add(expected == (left, right))
    assert seen == {"escape": {True, False}, "inside": {True, False}, "clear": {True, False}}
