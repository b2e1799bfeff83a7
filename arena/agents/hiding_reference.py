"""Plain twins of :mod:`arena.agents.hiding`'s compiled kernels, built on Shapely's exact
polygon operations instead of the kernels' own clipping and crossing code.

Each twin answers the question its kernel answers, by another road: a half-plane clip as a
polygon intersection, a crossing as the intersection of geometries, and the nearest hidden
pose as the nearest point of the hidden, clear region (the image's box cut by every shadow
half-plane, less the footprint swept round each obstacle). ``tests/test_hiding_kernels.py``
holds each kernel to its twin. Arcs are polygons here (``_ARC`` segments a quarter circle), so the
nearest pose agrees to a few hundredths of a pixel, not to the last digit.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import nearest_points

from arena_planners.arena.game.shadow import shadow_halfplanes
from arena_planners.core.geometry import rectangle_corners

#: segments per quarter circle when an arc becomes a polygon (error about r / 3,300)
_ARC = 64
#: px: far enough to stand for infinity in this image
_FAR = 1e5


def halfplane(a: float, b: float, c: float) -> Polygon:
    """The half-plane ``a x + b y >= c`` (``(a, b)`` a unit normal), as a huge polygon."""
    px, py = a * c, b * c  # the point of the boundary nearest the origin
    tx, ty = -b, a
    return Polygon(
        [
            (px + _FAR * tx, py + _FAR * ty),
            (px - _FAR * tx, py - _FAR * ty),
            (px - _FAR * tx + _FAR * a, py - _FAR * ty + _FAR * b),
            (px + _FAR * tx + _FAR * a, py + _FAR * ty + _FAR * b),
        ]
    )


def clip_reference(poly: np.ndarray, a: float, b: float, c: float) -> Polygon:
    """:func:`~arena.agents.hiding._clip`: the convex polygon cut to ``a x + b y >= c``."""
    return Polygon(poly).intersection(halfplane(a, b, c))


def orientation_reference(poly: np.ndarray) -> float:
    """:func:`~arena.agents.hiding._orientation`: +1 for counter-clockwise vertices in x
    right, y up terms (positive signed area), -1 for clockwise."""
    return 1.0 if shapely.area(Polygon(poly)) == 0 or Polygon(poly).exterior.is_ccw else -1.0


def line_crossings_reference(px, py, ux, uy, lines: np.ndarray) -> list[tuple[float, float]]:
    """:func:`~arena.agents.hiding._line_crossings`: where the line through ``(px, py)``
    along ``(ux, uy)`` crosses each of ``lines`` (point, unit direction) not parallel to it."""
    out = []
    ray = LineString([(px - _FAR * ux, py - _FAR * uy), (px + _FAR * ux, py + _FAR * uy)])
    for x, y, dx, dy in np.asarray(lines, float).reshape(-1, 4):
        other = LineString([(x - _FAR * dx, y - _FAR * dy), (x + _FAR * dx, y + _FAR * dy)])
        if abs(ux * dy - uy * dx) > 1e-12:
            hit = ray.intersection(other)
            out.append((hit.x, hit.y))
    return out


def circle_crossings_reference(px, py, ux, uy, circles: np.ndarray) -> list[tuple[float, float]]:
    """:func:`~arena.agents.hiding._circle_crossings`: where that line crosses each circle's
    rim, as the real roots ``t`` of ``|p + t u - c|^2 = r^2`` (numpy's polynomial roots; a
    tangent counts twice; a circle it misses gives nothing)."""
    out = []
    for cx, cy, r in np.asarray(circles, float).reshape(-1, 3):
        fx, fy = px - cx, py - cy
        for t in np.roots([1.0, 2.0 * (fx * ux + fy * uy), fx * fx + fy * fy - r * r]):
            if abs(t.imag) < 1e-9:
                out.append((px + t.real * ux, py + t.real * uy))
    return out


def nearest_pose_reference(
    own,
    views,
    obstacles,
    caster: int,
    footprint: tuple[float, float, float],
    image,
    clearance: float = 6.0,
    margin: float = 4.0,
    headings: int = 32,
    turn_weight: float = 30.0,
    axis_only: bool = False,
) -> tuple[float, float, float, float]:
    """:func:`~arena.agents.hiding._nearest_pose`: ``(cost, x, y, theta)`` of the cheapest
    pose hidden behind obstacle ``caster`` (cost ``inf`` for none), heading by heading: the
    axle positions that keep the footprint in the image and ``margin`` px inside every
    shadow half-plane, less those that bring it within ``clearance`` of an obstacle."""
    qx, qy, qth = (float(v) for v in own[:3])
    length, width, ahead = footprint
    planes = [shadow_halfplanes(v, obstacles[caster]) for v in np.asarray(views, float)]
    if any(len(p) == 0 for p in planes):
        return math.inf, 0.0, 0.0, 0.0
    planes = np.vstack(planes)
    best = (math.inf, 0.0, 0.0, 0.0)
    for j in range(1 if axis_only else headings):
        turn = 2.0 * math.pi * j / headings  # from the robot's heading, within (-pi, pi]
        turn = turn if turn <= math.pi else turn - 2.0 * math.pi
        th = qth + turn
        offs = np.array(rectangle_corners(0.0, 0.0, th, length / 2, width / 2, ahead))
        # the axle positions that keep every corner in the image ...
        x0, y0 = image[0] - offs[:, 0].min(), image[1] - offs[:, 1].min()
        x1, y1 = image[2] - offs[:, 0].max(), image[3] - offs[:, 1].max()
        if x0 > x1 or y0 > y1:
            continue
        region = box(x0, y0, x1, y1)
        for a, b, c in planes:  # ... and margin px inside every half-plane
            worst = min(a * x + b * y for x, y in offs)
            region = region.intersection(halfplane(a, b, c + margin - worst))
        for ox, oy, r in obstacles:  # less the footprint swept round each obstacle
            swept = Polygon([(ox - x, oy - y) for x, y in offs]).buffer(
                r + clearance, quad_segs=_ARC
            )
            region = region.difference(swept)
        if region.area == 0:
            continue
        start = Point(qx, qy)
        if axis_only:  # along the heading only
            ux, uy = math.cos(qth), math.sin(qth)
            axis = LineString([(qx - _FAR * ux, qy - _FAR * uy), (qx + _FAR * ux, qy + _FAR * uy)])
            region = region.intersection(axis)
            if region.is_empty:
                continue
        near = nearest_points(region, start)[0]
        cost = start.distance(near) + turn_weight * abs(turn)
        if cost < best[0]:
            best = (cost, near.x, near.y, th)
    return best


def hidden_point_reference(own, enemy, obstacles, i: int, robot_radius: float, box_):
    """:func:`~arena.agents.hide_point._nearest_hidden`: the nearest point to ``own`` in
    obstacle ``i``'s shadow from ``enemy`` (its three half-planes), inside ``box_`` and
    ``robot_radius`` clear of every obstacle; ``None`` where there is none."""
    planes = shadow_halfplanes(enemy, obstacles[i])
    if len(planes) == 0:
        return None
    region = box(*box_)
    for a, b, c in planes:
        region = region.intersection(halfplane(a, b, c))
    for ox, oy, r in obstacles:
        region = region.difference(Point(ox, oy).buffer(r + robot_radius, quad_segs=_ARC))
    if region.area == 0:
        return None
    near = nearest_points(region, Point(float(own[0]), float(own[1])))[0]
    return near.x, near.y
