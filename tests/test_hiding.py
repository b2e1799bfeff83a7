"""Hiding the whole robot (arena.hiding, arena.game.shadow) and the course report's rule."""

import math

import numpy as np
import pytest

from arena_planners.arena.agents import tactics
from arena_planners.arena.agents.hiding import hide_pose, perpendicular_foot, report_hide_point
from arena_planners.arena.agents.tactic import Observation
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.arena.game.scenarios import generate
from arena_planners.arena.game.shadow import (
    footprint_hidden,
    segment_blocked,
    shadow_halfplanes,
    viewpoints,
)
from arena_planners.core.defaults import IMAGE_RECT
from arena_planners.core.geometry import rectangle_point_distance

from .conftest import clear_cases, random_discs, within

SPEC = RobotSpec()
IMAGE = IMAGE_RECT


def outline(corners, per_edge=40):
    """Points along the footprint's four edges, corners included."""
    return [
        corners[k] + (corners[(k + 1) % 4] - corners[k]) * t
        for k in range(4)
        for t in np.linspace(0.0, 1.0, per_edge)
    ]


def fully_hidden(pose, views, obstacles) -> bool:
    """The exact test: every ray from every view to every point of the outline is blocked."""
    return all(segment_blocked(v, p, obstacles) for v in views for p in outline(SPEC.corners(pose)))


def clear(pose, obstacles, clearance) -> bool:
    cx, cy = SPEC.footprint_centre(pose)
    hl, hw = SPEC.length / 2, SPEC.width / 2
    return all(
        rectangle_point_distance(cx, cy, pose[2], hl, hw, x, y) >= r + clearance - 1e-6
        for x, y, r in obstacles
    )


def inside(pose) -> bool:
    c = SPEC.corners(pose)
    return bool(
        np.all(c >= -1e-6) and np.all(c[:, 0] <= 640 + 1e-6) and np.all(c[:, 1] <= 480 + 1e-6)
    )


def test_the_shadow_is_three_half_planes():
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(3000):
        view = rng.uniform(0, 640, 2)
        disc = np.array([*rng.uniform(100, 500, 2), rng.uniform(10, 50)])
        p = rng.uniform(0, 640, 2)
        if math.dist(view, disc[:2]) <= disc[2] or math.dist(p, disc[:2]) <= disc[2]:
            continue
        planes = shadow_halfplanes(view, disc)
        assert bool(np.all(planes[:, :2] @ p >= planes[:, 2])) == segment_blocked(view, p, disc)
        checked += 1
    assert checked > 2000
    assert len(shadow_halfplanes((300, 240), (300, 240, 35))) == 0  # a view inside the disc


def test_viewpoints_hold_the_disc_of_reach():
    v = viewpoints((100.0, 200.0), 30.0)
    assert v.shape == (9, 2) and np.allclose(v[0], [100, 200])
    # the octagon's edges lie 30 px from the centre: the disc of reach is inside it
    mids = (v[1:] + np.roll(v[1:], -1, axis=0)) / 2
    assert np.allclose(np.hypot(*(mids - v[0]).T), 30.0)
    assert viewpoints((1.0, 2.0), 0.0).shape == (1, 2)


def random_case(rng):
    obstacles = random_discs(rng, (200, 150, 440, 330))
    own = np.array([rng.uniform(130, 510), rng.uniform(100, 380), rng.uniform(-math.pi, math.pi)])
    laser = np.array([rng.uniform(40, 600), rng.uniform(40, 440)])
    return own, laser, obstacles


def test_the_hiding_pose_hides_the_whole_footprint():
    found = 0
    for own, laser, obstacles in clear_cases(random_case, seed=1, n=80):
        for reach in (0.0, 10.0):
            views = viewpoints(laser, reach)
            pose, i = hide_pose(own, views, obstacles, SPEC.footprint_dims, IMAGE)
            if pose is None:
                continue
            found += 1
            # hidden from every view, by every point of its outline; clear; in the image
            assert fully_hidden(pose, views, obstacles)
            assert footprint_hidden(SPEC.corners(pose), views, obstacles[i], 4.0 - 1e-6)
            assert clear(pose, obstacles, 6.0) and inside(pose)
    assert found > 40


def brute_force(own, views, obstacles, headings=32, turn_weight=30.0, step=2.0):
    """The least cost of a hidden, clear pose in the image over a grid of axle positions
    and the same headings as the search (vectorized over the grid)."""
    xs, ys = np.meshgrid(np.arange(0, 640, step), np.arange(0, 480, step))
    grid = np.column_stack([xs.ravel(), ys.ravel()])
    hl, hw = SPEC.length / 2, SPEC.width / 2
    best = math.inf
    for j in range(headings):
        turn = math.remainder(2 * math.pi * j / headings, 2 * math.pi)
        th = own[2] + turn
        offs = SPEC.corners(np.array([0.0, 0.0, th]))  # (4, 2) corner offsets from the axle
        corners = grid[:, None, :] + offs[None, :, :]  # (P, 4, 2)
        ok = np.all((corners >= 0) & (corners <= [640, 480]), axis=(1, 2))
        c, s_ = math.cos(th), math.sin(th)
        centre = grid + SPEC.axle_offset * np.array([c, s_])
        hidden = np.zeros(len(grid), bool)
        for x, y, r in obstacles:
            u = (x - centre[:, 0]) * c + (y - centre[:, 1]) * s_
            v = -(x - centre[:, 0]) * s_ + (y - centre[:, 1]) * c
            du, dv = np.abs(u) - hl, np.abs(v) - hw
            gap = np.hypot(np.maximum(du, 0), np.maximum(dv, 0)) + np.minimum(np.maximum(du, dv), 0)
            ok &= gap >= r + 6.0
            inside_all = np.ones(len(grid), bool)
            for view in views:
                planes = shadow_halfplanes(view, (x, y, r))
                if len(planes) == 0:
                    inside_all[:] = False
                    break
                inside_all &= np.all(corners @ planes[:, :2].T >= planes[:, 2] + 4.0, axis=(1, 2))
            hidden |= inside_all
        valid = ok & hidden
        if valid.any():
            cost = np.hypot(*(grid[valid] - own[:2]).T).min() + turn_weight * abs(turn)
            best = min(best, float(cost))
    return best


def near_cover_case(rng):
    """A robot beside an obstacle, partly in its shadow: the nearest hidden pose is then
    often on the obstacle's keep-out (its sides or its corner arcs)."""
    obstacles = np.array(
        [[320.0, 240.0, 35.5], [rng.uniform(150, 250), rng.uniform(80, 160), 35.5]]
    )
    a = rng.uniform(-math.pi, math.pi)
    laser = obstacles[0, :2] + rng.uniform(150, 250) * np.array([math.cos(a), math.sin(a)])
    behind = obstacles[0, :2] - rng.uniform(60, 130) * np.array([math.cos(a), math.sin(a)])
    side = rng.uniform(-60, 60) * np.array([-math.sin(a), math.cos(a)])
    own = np.array([*(behind + side), a + rng.uniform(-1.0, 1.0)])
    return own, laser, obstacles


def test_the_hiding_pose_is_the_nearest():
    rng = np.random.default_rng(2)
    compared = hidden_already = 0
    for k in range(40):
        own, laser, obstacles = (near_cover_case if k % 2 else random_case)(rng)
        if within(laser, obstacles, 5.0):
            continue
        views = viewpoints(laser, 0.0)
        pose, _ = hide_pose(own, views, obstacles, SPEC.footprint_dims, IMAGE, headings=4)
        best = brute_force(own, views, obstacles, headings=4)
        if pose is None:
            assert best == math.inf
            continue
        cost = math.dist(pose[:2], own[:2]) + 30.0 * abs(
            math.remainder(pose[2] - own[2], 2 * math.pi)
        )
        # no pose of the grid is cheaper, and the one found is valid (a grid can miss the
        # nearest part of a thin hidden region, so the exact one may be cheaper still)
        assert cost <= best + 1e-6
        assert fully_hidden(pose, views, obstacles) and clear(pose, obstacles, 6.0)
        hidden_already += cost == 0.0  # hidden where it stands: it stays
        compared += 1
    assert compared >= 20 and hidden_already >= 1


def test_an_exposed_robot_is_told_how_much_sticks_out():
    # an obstacle far narrower than the robot, far from the laser: nothing hides it all
    obstacles = np.array([[320.0, 240.0, 20.0]])
    obs = Observation(
        own=np.array([420.0, 240.0, 0.0]),
        enemy=np.array([60.0, 240.0, 0.0]),
        enemy_markers=(),
        obstacles=obstacles,
        free_mask=np.ones((480, 640), bool),
        bounds=IMAGE,
        time=0.0,
    )
    decision = tactics.make("hide").decide(obs)
    assert decision.goal is not None and "px out" in decision.note


def test_report_hide_point_reproduces_eq_5_3_and_figure_5_2():
    # figure 5.2: the opponent O, three obstacles D, E, F, my robot P; the feet A, B, C of
    # the perpendiculars from P on OD, OE, OF; C, the nearest, is the hiding point
    enemy = np.array([100.0, 240.0])
    obstacles = np.array([[300.0, 140.0, 35.5], [320.0, 240.0, 35.5], [300.0, 340.0, 35.5]])
    own = np.array([470.0, 260.0])
    point, i = report_hide_point(own, enemy, obstacles, 45.0)
    feet = [perpendicular_foot(enemy, o[:2], own)[0] for o in obstacles]
    assert i == 1 and np.allclose(point[:2], feet[1]) and np.allclose(feet[1], [470.0, 240.0])
    assert point[2] == pytest.approx(0.0)  # facing away from the enemy (figure 5.5 b)
    # a foot that falls short of its obstacle is moved behind it, on the same line
    point, _ = report_hide_point([200.0, 300.0], enemy, obstacles[1:2], 45.0)
    assert np.allclose(point[:2], [320.0 + 35.5 + 45.0, 240.0])


def test_the_contested_family_starts_with_no_line_of_fire():
    for seed in range(10):
        sc = generate("contested", seed)
        a, b = sc.starts["A"], sc.starts["B"]
        assert math.dist(a[:2], b[:2]) >= 250.0
        assert fully_hidden(b, SPEC.laser_point(a)[None, :], sc.obstacles)
        # near cover: within 60 px of an obstacle
        cx, cy = SPEC.footprint_centre(b)
        gaps = [
            rectangle_point_distance(cx, cy, b[2], 70, 42, x, y) - r for x, y, r in sc.obstacles
        ]
        assert min(gaps) < 60.0


def test_straight_on_or_backing_up_keeps_the_heading():
    rng = np.random.default_rng(4)
    found = 0
    for _ in range(30):
        own, laser, obstacles = near_cover_case(rng)
        views = viewpoints(laser, 0.0)
        pose, _ = hide_pose(own, views, obstacles, SPEC.footprint_dims, IMAGE, axis_only=True)
        u = np.array([math.cos(own[2]), math.sin(own[2])])
        # the nearest hidden, clear pose on the robot's axis, sampled every 0.25 px
        ts = np.arange(-640, 640, 0.25)
        ok = [
            t
            for t in ts
            if inside(p := np.array([*(own[:2] + t * u), own[2]]))
            and clear(p, obstacles, 6.0)
            and any(footprint_hidden(SPEC.corners(p), views, o, 4.0) for o in obstacles)
        ]
        if pose is None:
            assert not ok
            continue
        found += 1
        t = float(np.dot(pose[:2] - own[:2], u))
        assert np.allclose(pose[:2], own[:2] + t * u) and pose[2] == own[2]
        assert fully_hidden(pose, views, obstacles)
        assert abs(t) <= min(abs(np.array(ok))) + 1e-6
    assert found >= 5
