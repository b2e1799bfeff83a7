"""The hiding search's compiled kernels against their plain twins
(``arena.agents.hiding_reference``: Shapely's polygon operations, not the kernels' code)."""

import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from arena_planners.arena.agents import hiding
from arena_planners.arena.agents import hiding_reference as ref
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.arena.game.shadow import viewpoints
from arena_planners.core.defaults import IMAGE_RECT

from .conftest import random_discs

SPEC = RobotSpec()


def _convex(rng, n=6):
    """A random convex polygon: the hull of points on a circle, counter-clockwise."""
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    r = rng.uniform(20, 120)
    c = rng.uniform(100, 400, 2)
    return np.column_stack([c[0] + r * np.cos(angles), c[1] + r * np.sin(angles)])


@pytest.mark.parametrize("seed", range(40))
def test_the_half_plane_clip_is_the_polygons_intersection(seed):
    rng = np.random.default_rng(seed)
    poly = _convex(rng)
    a = rng.normal(size=2)
    a /= np.hypot(*a)
    c = float(a @ poly.mean(axis=0) + rng.uniform(-60, 60))
    out, m = hiding._clip(poly.copy(), len(poly), a[0], a[1], c)
    want = ref.clip_reference(poly, a[0], a[1], c)
    if m < 3:
        assert want.area < 1e-6
        return
    got = Polygon(out[:m])
    assert got.area == pytest.approx(want.area, rel=1e-9, abs=1e-9)
    assert got.symmetric_difference(want).area < 1e-6


@pytest.mark.parametrize("seed", range(20))
def test_the_orientation_is_the_signed_areas_sign(seed):
    poly = _convex(np.random.default_rng(seed))
    assert hiding._orientation(poly, len(poly)) == ref.orientation_reference(poly) == 1.0
    flipped = poly[::-1].copy()
    assert hiding._orientation(flipped, len(flipped)) == ref.orientation_reference(flipped)
    assert ref.orientation_reference(flipped) == -1.0


@pytest.mark.parametrize("seed", range(20))
def test_the_crossings_of_a_line_are_the_geometries_intersections(seed):
    rng = np.random.default_rng(seed)
    px, py = rng.uniform(100, 500, 2)
    angle = rng.uniform(-math.pi, math.pi)
    ux, uy = math.cos(angle), math.sin(angle)
    lines = np.column_stack(
        [rng.uniform(0, 640, 5), rng.uniform(0, 480, 5), *_units(rng.uniform(-3, 3, 5))]
    )
    circles = np.column_stack([rng.uniform(100, 500, 4), rng.uniform(100, 400, 4),
                               rng.uniform(10, 80, 4)])  # fmt: skip
    cand = np.zeros((64, 2))
    m = hiding._line_crossings(px, py, ux, uy, lines, 0, len(lines), cand, 0)
    _same_points(cand[:m], ref.line_crossings_reference(px, py, ux, uy, lines), 1e-6)
    m = hiding._circle_crossings(px, py, ux, uy, circles, len(circles), cand, 0)
    _same_points(cand[:m], ref.circle_crossings_reference(px, py, ux, uy, circles), 1e-6)


def _units(angles):
    return np.cos(angles), np.sin(angles)


def _same_points(got, want, tol):
    got, want = np.asarray(got).reshape(-1, 2), np.asarray(want).reshape(-1, 2)
    assert len(got) == len(want)
    for p in got:
        assert np.min(np.hypot(*(want - p).T)) < tol


def _case(rng):
    obstacles = random_discs(rng, (200, 150, 440, 330))
    own = np.array([rng.uniform(130, 510), rng.uniform(100, 380), rng.uniform(-math.pi, math.pi)])
    laser = np.array([rng.uniform(40, 600), rng.uniform(40, 440)])
    return own, laser, obstacles


@pytest.mark.parametrize("axis_only", [False, True])
def test_the_nearest_hidden_pose_is_the_regions_nearest_point(axis_only):
    rng = np.random.default_rng(11)
    compared = 0
    # a pose hidden straight ahead or behind is rarer: more cases for it
    for _ in range(150 if axis_only else 25):
        own, laser, obstacles = _case(rng)
        views = viewpoints(laser, 10.0)
        length, width, ahead = SPEC.footprint_dims
        box = np.asarray(IMAGE_RECT, float)
        for i in range(len(obstacles)):
            got = hiding._nearest_pose(
                *own, views, obstacles, i, length / 2, width / 2, ahead, box, 6.0, 4.0, 16,
                30.0, axis_only,
            )  # fmt: skip
            want = ref.nearest_pose_reference(
                own, views, obstacles, i, SPEC.footprint_dims, IMAGE_RECT, headings=16,
                axis_only=axis_only,
            )  # fmt: skip
            assert math.isfinite(got[0]) == math.isfinite(want[0])
            if math.isfinite(got[0]):
                compared += 1
                # the twin's arcs are polygons: it may find a point a hair nearer
                assert got[0] == pytest.approx(want[0], abs=0.05)
                if abs(got[0] - want[0]) < 1e-3:  # the same pose, not a tie elsewhere
                    assert np.hypot(got[1] - want[1], got[2] - want[2]) < 0.05
    assert compared >= (5 if axis_only else 10)


def test_the_disc_robots_hiding_point_is_the_shadows_nearest_clear_point():
    from arena_planners.arena.agents import hide_point

    rng = np.random.default_rng(3)
    compared = 0
    for _ in range(40):
        obstacles = random_discs(rng, (160, 120, 480, 360))
        own = rng.uniform((50, 50), (590, 430))
        enemy = rng.uniform((50, 50), (590, 430))
        box = (40.0, 40.0, 600.0, 440.0)  # the image shrunk by the robot's radius
        for i in range(len(obstacles)):
            found, x, y = hide_point._nearest_hidden(*own, *enemy, obstacles, i, 40.0, box)
            want = ref.hidden_point_reference(own, enemy, obstacles, i, 40.0, box)
            assert bool(found) == (want is not None)
            if want is not None:
                compared += 1
                # the twin's rims are polygons: a hair nearer at most
                assert math.dist(own, (x, y)) == pytest.approx(math.dist(own, want), abs=0.02)
    assert compared >= 20


def test_the_polygon_distance_bound_is_shapelys_distance():
    # the nearest-pose search skips a heading whose hidden polygon lies farther than its
    # best pose so far: that bound is the point's distance to the polygon (0 inside)
    from shapely.geometry import Point

    rng = np.random.default_rng(5)
    inside = 0
    for _ in range(200):
        poly = _convex(rng)
        if rng.random() < 0.5:
            poly = poly[::-1].copy()  # either orientation
        x, y = (
            rng.uniform(0, 500, 2)
            if rng.random() < 0.7
            else poly.mean(axis=0) + rng.normal(0, 10, 2)
        )
        want = Polygon(poly).distance(Point(x, y))
        got = hiding._polygon_distance(x, y, poly, len(poly))
        assert got == pytest.approx(want, abs=1e-9)
        inside += want == 0.0
    assert 20 < inside < 180
