"""Hiding the whole robot: the nearest pose whose footprint lies in an obstacle's shadow.

The shadow seen from one point is three half-planes (:mod:`arena.game.shadow`); seen from
the enemy's laser now and from anywhere it can get to within a short horizon (a disc about
it, held in a polygon), it is the half-planes of the polygon's vertices. For one heading,
the axle positions whose footprint is hidden and inside the image are then a convex
polygon, and those clear of the obstacles are that polygon less a rounded rectangle round
each obstacle. Its nearest point to the robot is the robot's own position, a projection
onto one piece of that boundary (a line or an arc), or where two pieces meet: all are
generated and the nearest valid one kept, for each of a set of headings.

The course report's own rule (section 5.3: the foot of the perpendicular on the line from
the enemy through an obstacle) is :func:`report_hide_point`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from arena_planners.arena.game.shadow import halfplanes
from arena_planners.core.geometry import rectangle_corners, rectangle_point_distance

_corners = njit(cache=True, nogil=True)(rectangle_corners)
_rect_distance = njit(cache=True, nogil=True)(rectangle_point_distance)
_EPS = 1e-6  # px of slack for points that lie on a boundary by construction


def perpendicular_foot(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float]:
    """Foot ``O`` of the perpendicular from ``c`` onto the line ``a b``, and its parameter
    ``k`` (``O = a + k (b - a)``), eq. 5.1-5.3 with eq. 5.3's denominator corrected to
    ``(x_b - x_a)^2 + (y_b - y_a)^2``."""
    a, b, c = (np.asarray(v, float)[:2] for v in (a, b, c))
    ab = b - a
    k = -((a[0] - c[0]) * ab[0] + (a[1] - c[1]) * ab[1]) / (ab[0] ** 2 + ab[1] ** 2)  # eq. 5.3
    return a + k * ab, float(k)  # eq. 5.2


def report_hide_point(own, enemy, obstacles, robot_radius: float) -> tuple[np.ndarray, int]:
    """The course report's hiding point (section 5.2-5.3, figure 5.2): for each obstacle,
    the foot of the perpendicular from the robot onto the line from the enemy through the
    obstacle's centre (:func:`perpendicular_foot`), moved along the line to behind the
    obstacle when it falls short (to its radius plus ``robot_radius`` beyond the centre);
    the nearest of them, as ``[x, y, theta]`` facing away from the enemy (figure 5.5 b),
    and its obstacle's index. ``(None, -1)`` with no obstacles."""
    own, enemy = np.asarray(own, float)[:2], np.asarray(enemy, float)[:2]
    best, index = None, -1
    for i, (x, y, r) in enumerate(np.asarray(obstacles, float).reshape(-1, 3)):
        centre = np.array([x, y])
        span = float(np.hypot(*(centre - enemy)))
        if span <= 1e-9:
            continue
        _, k = perpendicular_foot(enemy, centre, own)
        k = max(k, 1.0 + (r + robot_radius) / span)  # behind the obstacle, not short of it
        point = enemy + k * (centre - enemy)
        if best is None or math.dist(point, own) < math.dist(best[:2], own):
            away = math.atan2(point[1] - enemy[1], point[0] - enemy[0])
            best, index = np.array([point[0], point[1], away]), i
    return best, index


def hide_pose(
    own, views, obstacles, footprint, image, **options
) -> tuple[np.ndarray, int] | tuple[None, int]:
    """The nearest pose ``(x, y, theta)`` of the robot (its axle, as ``own``) whose whole
    footprint is hidden from every one of ``views`` behind one obstacle, and the index of
    the obstacle that hides it; ``(None, -1)`` when no pose is hidden. The arguments and
    ``options`` are :func:`hide_poses`'."""
    found = hide_poses(own, views, obstacles, footprint, image, **options)
    if not found:
        return None, -1
    i = min(found, key=lambda k: found[k][1])
    return found[i][0], i


def hide_poses(
    own,
    views,
    obstacles,
    footprint: tuple[float, float, float],
    image: tuple[float, float, float, float],
    clearance: float = 6.0,
    margin: float = 4.0,
    headings: int = 32,
    turn_weight: float = 30.0,
    axis_only: bool = False,
) -> dict[int, tuple[np.ndarray, float]]:
    """For each obstacle that can hide the robot (its axle at ``own``), its nearest pose
    whose whole footprint is hidden from every one of ``views``, with ``margin`` px to
    spare, at least ``clearance`` px clear of every obstacle and inside ``image``; and that
    pose's cost, keyed by the obstacle's index.

    ``footprint`` is ``(length, width, axle_offset)`` (:attr:`RobotSpec.footprint_dims`).
    Nearest: least ``|position change| + turn_weight * |heading change|`` (px, px/rad), over
    ``headings`` headings evenly spaced from the robot's own. ``axis_only``: only the poses
    the robot reaches driving straight on or backing up, its heading kept (no turn, which
    would swing its tail out of the shadow).
    """
    own = np.asarray(own, float)
    views = np.asarray(views, float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, float).reshape(-1, 3)
    length, width, ahead = (float(v) for v in footprint)
    out = {}
    for i in range(len(obstacles)):
        cost, x, y, th = _nearest_pose(
            float(own[0]), float(own[1]), float(own[2]), views, obstacles, i,
            length / 2, width / 2, ahead, np.asarray(image, float), float(clearance),
            float(margin), int(headings), float(turn_weight), bool(axis_only),
        )  # fmt: skip
        if math.isfinite(cost):
            out[i] = (np.array([x, y, th]), float(cost))
    return out


@njit(cache=True, nogil=True)
def _clip(poly, n, a, b, c):  # pragma: no cover - compiled
    """Sutherland-Hodgman: the first ``n`` vertices of the convex polygon ``poly`` cut to
    ``a x + b y >= c``; returns the new vertices and their count."""
    out = np.empty((n + 1 if n > 0 else 1, 2))
    m = 0
    for k in range(n):
        px, py = poly[k, 0], poly[k, 1]
        qx, qy = poly[(k + 1) % n, 0], poly[(k + 1) % n, 1]
        fp, fq = a * px + b * py - c, a * qx + b * qy - c
        if fp >= 0:
            out[m, 0], out[m, 1] = px, py
            m += 1
        if (fp >= 0) != (fq >= 0):
            t = fp / (fp - fq)
            out[m, 0], out[m, 1] = px + t * (qx - px), py + t * (qy - py)
            m += 1
    return out, m


@njit(cache=True, nogil=True)
def _nearest_pose(
    qx,
    qy,
    qth,
    views,
    obstacles,
    caster,
    hl,
    hw,
    ahead,
    image,
    clearance,
    margin,
    headings,
    turn_weight,
    axis_only,
):  # pragma: no cover - compiled
    """:func:`hide_pose` for one caster: ``(cost, x, y, theta)``, cost ``inf`` for none.
    ``axis_only``: only poses straight ahead of or behind the robot, its heading kept.
    Heading by heading: the hidden polygon, the pieces of the clear region's boundary, the
    candidates they give, and the nearest valid one."""
    best, bx, by, bth = math.inf, 0.0, 0.0, 0.0
    nv = len(views)
    planes = np.zeros((3 * nv, 3))
    for v in range(nv):
        h = halfplanes(views[v, 0], views[v, 1], obstacles[caster, 0], obstacles[caster, 1],
                        obstacles[caster, 2])  # fmt: skip
        if len(h) == 0:
            return best, bx, by, bth
        planes[3 * v : 3 * v + 3] = h
    offs = np.zeros((4, 2))
    for j in range(1 if axis_only else headings):
        turn = 2.0 * math.pi * j / headings
        turn = turn if turn <= math.pi else turn - 2.0 * math.pi
        th = qth + turn
        tcost = turn_weight * abs(turn)
        if tcost >= best:
            continue
        cs = _corners(0.0, 0.0, th, hl, hw, ahead)
        for k in range(4):
            offs[k, 0], offs[k, 1] = cs[k][0], cs[k][1]
        poly, n = _hidden_polygon(offs, image, planes, margin)
        if n < 3:
            continue
        # every pose this heading offers lies in the polygon: none beats the best so far
        # when the polygon's nearest point does not (valid poses may lie _EPS outside it)
        if tcost + _polygon_distance(qx, qy, poly, n) - 2 * _EPS >= best:
            continue
        lines, nl, circles, nc = _pieces(poly, n, offs, th, ahead, obstacles, clearance)
        cand, m = _candidates(qx, qy, qth, poly, n, lines, nl, circles, nc, axis_only)
        cx, cy = ahead * math.cos(th), ahead * math.sin(th)  # the footprint's centre
        sign = _orientation(poly, n)
        for k in range(m):
            x, y = cand[k, 0], cand[k, 1]
            cost = math.hypot(x - qx, y - qy) + tcost
            if cost < best and _valid(x, y, th, poly, n, sign, obstacles, cx, cy, hl, hw,
                                      clearance):  # fmt: skip
                best, bx, by, bth = cost, x, y, th
    return best, bx, by, bth


@njit(cache=True, nogil=True)
def _hidden_polygon(offs, image, planes, margin):  # pragma: no cover - compiled
    """The axle positions that keep every corner (``offs`` from the axle) in the image and
    ``margin`` px inside every shadow half-plane: a convex polygon and its vertex count."""
    poly = np.empty((4, 2))
    ox_lo, ox_hi = offs[:, 0].min(), offs[:, 0].max()  # the footprint's extents
    oy_lo, oy_hi = offs[:, 1].min(), offs[:, 1].max()
    x0, x1 = image[0] - ox_lo, image[2] - ox_hi
    y0, y1 = image[1] - oy_lo, image[3] - oy_hi
    if x0 > x1 or y0 > y1:
        return poly, 0
    poly[0, 0], poly[0, 1], poly[1, 0], poly[1, 1] = x0, y0, x1, y0
    poly[2, 0], poly[2, 1], poly[3, 0], poly[3, 1] = x1, y1, x0, y1
    n = 4
    for p in range(len(planes)):
        a, b = planes[p, 0], planes[p, 1]
        worst = min(a * offs[0, 0] + b * offs[0, 1], a * offs[1, 0] + b * offs[1, 1])
        worst = min(worst, min(a * offs[2, 0] + b * offs[2, 1], a * offs[3, 0] + b * offs[3, 1]))
        poly, n = _clip(poly, n, a, b, planes[p, 2] + margin - worst)
        if n == 0:
            break
    return poly, n


@njit(cache=True, nogil=True)
def _pieces(poly, n, offs, th, ahead, obstacles, clearance):  # pragma: no cover - compiled
    """The pieces of the clear region's boundary: the polygon's edges (lines through its
    vertices), and the rounded rectangle round each obstacle near it (offset sides, corner
    arcs): ``(lines, their count, circles, their count)``, a line as point and unit
    direction, a circle as centre and radius."""
    lo_x, hi_x = poly[:n, 0].min(), poly[:n, 0].max()
    lo_y, hi_y = poly[:n, 1].min(), poly[:n, 1].max()
    ox_lo, ox_hi = offs[:, 0].min(), offs[:, 0].max()
    oy_lo, oy_hi = offs[:, 1].min(), offs[:, 1].max()
    cx, cy = ahead * math.cos(th), ahead * math.sin(th)
    lines = np.empty((n + 4 * len(obstacles), 4))
    circles = np.empty((4 * len(obstacles), 3))
    nl, nc = 0, 0
    for k in range(n):
        px, py = poly[k, 0], poly[k, 1]
        dx, dy = poly[(k + 1) % n, 0] - px, poly[(k + 1) % n, 1] - py
        d = math.hypot(dx, dy)
        if d > 1e-9:
            lines[nl, 0], lines[nl, 1], lines[nl, 2], lines[nl, 3] = px, py, dx / d, dy / d
            nl += 1
    for o in range(len(obstacles)):
        ox, oy, rad = obstacles[o, 0], obstacles[o, 1], obstacles[o, 2] + clearance
        # the axle positions whose footprint comes within rad of the centre: the
        # footprint reflected through the centre, grown by rad
        far_x = ox - ox_hi - rad > hi_x or ox - ox_lo + rad < lo_x
        far_y = oy - oy_hi - rad > hi_y or oy - oy_lo + rad < lo_y
        if far_x or far_y:
            continue
        mx, my = ox - cx, oy - cy  # the reflected rectangle's centre
        for k in range(4):
            ux, uy = ox - offs[k, 0], oy - offs[k, 1]
            wx, wy = ox - offs[(k + 1) % 4, 0], oy - offs[(k + 1) % 4, 1]
            circles[nc, 0], circles[nc, 1], circles[nc, 2] = ux, uy, rad
            nc += 1
            dx, dy = wx - ux, wy - uy
            d = math.hypot(dx, dy)
            nx, ny = -dy / d, dx / d
            if nx * ((ux + wx) / 2 - mx) + ny * ((uy + wy) / 2 - my) < 0:
                nx, ny = -nx, -ny  # outwards
            lines[nl, 0], lines[nl, 1] = ux + rad * nx, uy + rad * ny
            lines[nl, 2], lines[nl, 3] = dx / d, dy / d
            nl += 1
    return lines, nl, circles, nc


@njit(cache=True, nogil=True)
def _candidates(qx, qy, qth, poly, n, lines, nl, circles, nc, axis_only):  # pragma: no cover
    """Where the nearest point can be: the robot's position, the polygon's vertices,
    projections onto every piece, and every two pieces' crossings (along the axis only:
    where it crosses a piece); ``(points, their count)``."""
    cand = np.empty((1 + n + nl + nc + 2 * (nl + nc) * (nl + nc), 2))
    m = 0
    cand[m, 0], cand[m, 1] = qx, qy
    m += 1
    if axis_only:
        ux, uy = math.cos(qth), math.sin(qth)
        m = _line_crossings(qx, qy, ux, uy, lines, 0, nl, cand, m)
        m = _circle_crossings(qx, qy, ux, uy, circles, nc, cand, m)
        return cand, m
    for k in range(n):
        cand[m, 0], cand[m, 1] = poly[k, 0], poly[k, 1]
        m += 1
    for k in range(nl):
        t = (qx - lines[k, 0]) * lines[k, 2] + (qy - lines[k, 1]) * lines[k, 3]
        cand[m, 0], cand[m, 1] = lines[k, 0] + t * lines[k, 2], lines[k, 1] + t * lines[k, 3]
        m += 1
    for k in range(nc):
        d = math.hypot(qx - circles[k, 0], qy - circles[k, 1])
        ux, uy = ((qx - circles[k, 0]) / d, (qy - circles[k, 1]) / d) if d > 1e-12 else (1.0, 0.0)
        cand[m, 0] = circles[k, 0] + circles[k, 2] * ux
        cand[m, 1] = circles[k, 1] + circles[k, 2] * uy
        m += 1
    for k in range(nl):
        ax, ay, aux, auy = lines[k, 0], lines[k, 1], lines[k, 2], lines[k, 3]
        m = _line_crossings(ax, ay, aux, auy, lines, k + 1, nl, cand, m)
        m = _circle_crossings(ax, ay, aux, auy, circles, nc, cand, m)
    for c in range(nc):
        for c2 in range(c + 1, nc):
            x1_, y1_, r1 = circles[c, 0], circles[c, 1], circles[c, 2]
            x2_, y2_, r2 = circles[c2, 0], circles[c2, 1], circles[c2, 2]
            d = math.hypot(x2_ - x1_, y2_ - y1_)
            if abs(r1 - r2) < d < r1 + r2:
                a_ = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
                h_ = math.sqrt(max(r1 * r1 - a_ * a_, 0.0))
                px, py = x1_ + a_ * (x2_ - x1_) / d, y1_ + a_ * (y2_ - y1_) / d
                cand[m, 0], cand[m, 1] = px - h_ * (y2_ - y1_) / d, py + h_ * (x2_ - x1_) / d
                cand[m + 1, 0] = px + h_ * (y2_ - y1_) / d
                cand[m + 1, 1] = py - h_ * (x2_ - x1_) / d
                m += 2
    return cand, m


@njit(cache=True, nogil=True)
def _valid(x, y, th, poly, n, sign, obstacles, cx, cy, hl, hw, clearance):  # pragma: no cover
    """Whether the axle at ``(x, y)`` lies in the (convex) hidden polygon and keeps the
    footprint ``clearance`` px clear of every obstacle."""
    for e in range(n):
        ex, ey = poly[e, 0], poly[e, 1]
        fx, fy = poly[(e + 1) % n, 0], poly[(e + 1) % n, 1]
        cross = (fx - ex) * (y - ey) - (fy - ey) * (x - ex)
        if cross * sign < -_EPS * math.hypot(fx - ex, fy - ey):
            return False
    for o in range(len(obstacles)):
        gap = _rect_distance(x + cx, y + cy, th, hl, hw, obstacles[o, 0], obstacles[o, 1])
        if gap < obstacles[o, 2] + clearance - _EPS:
            return False
    return True


@njit(cache=True, nogil=True)
def _line_crossings(px, py, ux, uy, lines, start, nl, cand, m):  # pragma: no cover
    """Append to ``cand`` (from row ``m``) where the line through ``(px, py)`` along the
    unit ``(ux, uy)`` crosses ``lines[start:nl]`` (point, unit direction); the new ``m``."""
    for k in range(start, nl):
        den = ux * lines[k, 3] - uy * lines[k, 2]
        if abs(den) > 1e-12:
            t = ((lines[k, 0] - px) * lines[k, 3] - (lines[k, 1] - py) * lines[k, 2]) / den
            cand[m, 0], cand[m, 1] = px + t * ux, py + t * uy
            m += 1
    return m


@njit(cache=True, nogil=True)
def _circle_crossings(px, py, ux, uy, circles, nc, cand, m):  # pragma: no cover
    """Append to ``cand`` where that line crosses ``circles[:nc]``; the new ``m``."""
    for c in range(nc):
        fx, fy = px - circles[c, 0], py - circles[c, 1]
        bq = fx * ux + fy * uy
        disc = bq * bq - (fx * fx + fy * fy - circles[c, 2] ** 2)
        if disc >= 0:
            root = math.sqrt(disc)
            for t in (-bq - root, -bq + root):
                cand[m, 0], cand[m, 1] = px + t * ux, py + t * uy
                m += 1
    return m


@njit(cache=True, nogil=True)
def _polygon_distance(x, y, poly, n):  # pragma: no cover - compiled
    """How far ``(x, y)`` lies from the convex polygon (its first ``n`` vertices), px: 0
    inside."""
    sign = _orientation(poly, n)
    inside = True
    best = math.inf
    for e in range(n):
        ex, ey = poly[e, 0], poly[e, 1]
        fx, fy = poly[(e + 1) % n, 0], poly[(e + 1) % n, 1]
        dx, dy = fx - ex, fy - ey
        if ((dx * (y - ey) - dy * (x - ex)) * sign) < 0:
            inside = False
        length2 = dx * dx + dy * dy
        t = 0.0 if length2 <= 0 else min(max(((x - ex) * dx + (y - ey) * dy) / length2, 0.0), 1.0)
        best = min(best, math.hypot(x - ex - t * dx, y - ey - t * dy))
    return 0.0 if inside else best


@njit(cache=True, nogil=True)
def _orientation(poly, n):  # pragma: no cover - compiled
    """+1 for a counter-clockwise polygon (in x right, y up terms), -1 for clockwise."""
    s = 0.0
    for k in range(n):
        s += poly[k, 0] * poly[(k + 1) % n, 1] - poly[(k + 1) % n, 0] * poly[k, 1]
    return 1.0 if s >= 0 else -1.0
