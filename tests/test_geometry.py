"""core.geometry against closed forms and brute force."""

import math

import numpy as np
import pytest

from arena_planners.core import geometry as g

RNG = np.random.default_rng(0)


def test_wrap_angle_lands_in_the_half_open_interval_and_keeps_the_direction():
    for a in RNG.uniform(-50, 50, 2000):
        w = g.wrap_angle(float(a))
        assert -math.pi < w <= math.pi
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12)
        assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-12)
    assert g.wrap_angle(-math.pi) == math.pi
    assert g.wrap_angle(3 * math.pi) == math.pi
    assert g.wrap_angle(0.3) == 0.3  # exact inside the interval (no round trip through pi)


def test_wrap_angles_agrees_with_the_scalar():
    a = np.concatenate([RNG.uniform(-50, 50, 500), [-math.pi, math.pi, 0.0]])
    w = g.wrap_angles(a)
    assert np.all((w > -math.pi) & (w <= math.pi))
    assert np.allclose(w, [g.wrap_angle(float(x)) for x in a], atol=1e-12)


def test_segment_closest_is_the_perpendicular_foot_or_an_end():
    assert g.segment_closest(5.0, 3.0, 0.0, 0.0, 10.0, 0.0) == (0.5, 5.0, 0.0)
    assert g.segment_closest(-4.0, 3.0, 0.0, 0.0, 10.0, 0.0) == (0.0, 0.0, 0.0)
    assert g.segment_closest(14.0, -3.0, 0.0, 0.0, 10.0, 0.0) == (1.0, 10.0, 0.0)
    assert g.segment_closest(1.0, 1.0, 2.0, 2.0, 2.0, 2.0) == (0.0, 2.0, 2.0)  # no length
    assert g.point_segment_distance(14.0, -3.0, 0.0, 0.0, 10.0, 0.0) == 5.0


def test_segment_distance_is_the_minimum_over_the_segment():
    ts = np.linspace(0, 1, 4001)
    for _ in range(200):
        p, a, b = RNG.uniform(-100, 100, (3, 2))
        pts = a + ts[:, None] * (b - a)
        brute = float(np.min(np.hypot(*(pts - p).T)))
        d = g.point_segment_distance(*p, *a, *b)
        assert d <= brute + 1e-9
        assert brute - d <= np.hypot(*(b - a)) / 4000  # the sampling's resolution


def test_the_vectorized_segments_agree_with_the_scalar():
    p = RNG.uniform(-100, 100, 2)
    a, b = RNG.uniform(-100, 100, (2, 300, 2))
    b[:5] = a[:5]  # some of no length
    t = g.segments_param(p, a, b)
    d = g.segments_distance(p, a, b)
    for k in range(len(a)):
        tk, _, _ = g.segment_closest(*p, *a[k], *b[k])
        assert t[k] == pytest.approx(tk, abs=1e-12)
        assert d[k] == pytest.approx(g.point_segment_distance(*p, *a[k], *b[k]), abs=1e-9)


def test_rectangle_corners_closed_form():
    c = g.rectangle_corners(10.0, 20.0, 0.0, 3.0, 2.0)
    assert c == ((13.0, 22.0), (7.0, 22.0), (7.0, 18.0), (13.0, 18.0))
    c = np.array(g.rectangle_corners(0.0, 0.0, math.pi / 2, 3.0, 2.0, ahead=1.0))
    assert np.allclose(c.mean(axis=0), [0.0, 1.0])  # the centre 1 ahead, along +y
    assert np.allclose(c[0], [-2.0, 4.0])  # front-left: ahead + hl along y, +hw along -x
    for theta in RNG.uniform(-math.pi, math.pi, 50):
        c = np.array(g.rectangle_corners(5.0, -5.0, theta, 30.0, 12.0, ahead=-7.0))
        sides = np.hypot(*(np.roll(c, -1, axis=0) - c).T)
        assert np.allclose(sides, [60.0, 24.0, 60.0, 24.0])
        assert np.allclose(c.mean(axis=0), [5 - 7 * math.cos(theta), -5 - 7 * math.sin(theta)])
        # the same turning sense at every corner (a convex quadrilateral, in order)
        e = np.roll(c, -1, axis=0) - c
        cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        assert np.all(cross < 0) or np.all(cross > 0)


def test_rectangle_extents_hold_the_corners():
    for theta in RNG.uniform(-math.pi, math.pi, 50):
        c = np.array(g.rectangle_corners(0.0, 0.0, theta, 30.0, 12.0))
        ex, ey = g.rectangle_extents(theta, 30.0, 12.0)
        assert ex == pytest.approx(np.abs(c[:, 0]).max())
        assert ey == pytest.approx(np.abs(c[:, 1]).max())


def test_rectangle_point_distance_against_its_edges():
    for _ in range(300):
        x, y = RNG.uniform(-20, 20, 2)
        theta = RNG.uniform(-math.pi, math.pi)
        p = RNG.uniform(-80, 80, 2)
        c = g.rectangle_corners(x, y, theta, 30.0, 12.0)
        to_edges = min(g.point_segment_distance(*p, *c[k], *c[(k + 1) % 4]) for k in range(4))
        u = (p[0] - x) * math.cos(theta) + (p[1] - y) * math.sin(theta)
        v = -(p[0] - x) * math.sin(theta) + (p[1] - y) * math.cos(theta)
        inside = abs(u) < 30 and abs(v) < 12
        d = g.rectangle_point_distance(x, y, theta, 30.0, 12.0, *p)
        assert d == pytest.approx(-to_edges if inside else to_edges, abs=1e-9)


def test_tangent_rays_touch_the_circle_at_right_angles():
    for _ in range(200):
        p = RNG.uniform(-100, 100, 2)
        cx, cy, r = *RNG.uniform(-100, 100, 2), RNG.uniform(1, 40)
        if math.hypot(cx - p[0], cy - p[1]) <= r:
            continue
        base, half, reach = g.tangent_rays(*p, cx, cy, r)
        for s in (1, -1):
            q = p + reach * np.array([math.cos(base + s * half), math.sin(base + s * half)])
            assert math.hypot(q[0] - cx, q[1] - cy) == pytest.approx(r, abs=1e-9)
            assert np.dot(q - (cx, cy), q - p) == pytest.approx(0.0, abs=1e-7)
        phi, h = g.tangent_angles(*p, cx, cy, r)
        for s in (1, -1):
            q = np.array([cx + r * math.cos(phi + s * h), cy + r * math.sin(phi + s * h)])
            assert np.dot(q - (cx, cy), q - p) == pytest.approx(0.0, abs=1e-7)
    assert g.tangent_rays(0.0, 0.0, 1.0, 0.0, 5.0) == (0.0, math.pi / 2, 0.0)
    assert g.tangent_angles(1.0, 0.0, 0.0, 0.0, 5.0) == (0.0, 0.0)


def test_disc_free_mask_against_every_pixel_centre():
    discs = np.array([[100.3, 50.7, 20.2], [0.0, 0.0, 11.0], [199.5, 119.5, 30.0], [50, 60, 0]])
    mask = g.disc_free_mask(200, 120, discs)
    ys, xs = np.mgrid[0:120, 0:200] + 0.5
    brute = np.ones((120, 200), dtype=bool)
    for x, y, r in discs:
        brute &= (xs - x) ** 2 + (ys - y) ** 2 >= r * r
    assert mask.shape == (120, 200)
    assert np.array_equal(mask, brute)
    assert not mask.all()
    assert g.disc_free_mask(10, 10, np.zeros((0, 3))).all()


def test_convex_hull_of_a_square_with_points_inside_is_its_corners():
    inside = RNG.uniform(1, 9, (50, 2))
    edge = np.array([[5.0, 0.0], [10.0, 5.0]])  # collinear with the sides: not vertices
    corners = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    hull = g.convex_hull(np.vstack([inside, edge, corners, corners]))
    assert sorted(map(tuple, hull)) == sorted(map(tuple, corners))
    # counter-clockwise (y up): positive signed area, the square's 100
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(100.0)


def test_convex_hull_holds_every_point_and_is_convex():
    pts = RNG.normal(0, 50, (200, 2))
    hull = g.convex_hull(pts)
    a, b = hull, np.roll(hull, -1, axis=0)
    for p in pts:  # every point on the inner side of (or on) every edge
        cross = (b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[0] - a[:, 0])
        assert np.all(cross >= -1e-9)
    assert all(any(np.array_equal(v, p) for p in pts) for v in hull)  # vertices are inputs
    assert len(g.convex_hull(pts[:1])) == 1 and len(g.convex_hull(pts[:2])) == 2


def test_disc_meets_polygon_against_the_distance_to_a_square():
    square = g.convex_hull(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]))
    for cx, cy in RNG.uniform(-20, 30, (300, 2)):
        # the distance from a point to the filled square, closed form
        dx, dy = max(0.0 - cx, 0.0, cx - 10.0), max(0.0 - cy, 0.0, cy - 10.0)
        gap = math.hypot(dx, dy)
        for r in (0.5, 3.0, 8.0):
            if abs(gap - r) > 1e-6:
                assert g.disc_meets_polygon(cx, cy, r, square) == (gap < r)
    segment = np.array([[0.0, 0.0], [10.0, 0.0]])  # a two-point hull: a segment
    assert g.disc_meets_polygon(5.0, 2.0, 2.5, segment)
    assert not g.disc_meets_polygon(5.0, 2.0, 1.5, segment)
