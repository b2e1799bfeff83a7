"""The hiding point of a disc robot (course report section 5.3): the nearest point in an
obstacle's laser shadow, searched over the whole shadow's boundary."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from arena_planners.core.defaults import IMAGE_RECT
from arena_planners.core.geometry import point_segment_distance, segment_closest, tangent_rays


def in_shadow(p: np.ndarray, enemy: np.ndarray, disc: np.ndarray, tol: float = 0.0) -> bool:
    """Whether the segment from the enemy to ``p`` meets the disc (the laser is blocked)."""
    ex, ey, px, py = float(enemy[0]), float(enemy[1]), float(p[0]), float(p[1])
    gap = point_segment_distance(float(disc[0]), float(disc[1]), ex, ey, px, py)
    return gap <= float(disc[2]) + tol


# the shared geometry, compiled for the kernels below
_segment_closest = njit(cache=True, nogil=True)(segment_closest)
_tangent_rays = njit(cache=True, nogil=True)(tangent_rays)


@njit(cache=True, nogil=True)
def _nearest_hidden(px, py, ex, ey, obstacles, i, clearance, box):  # pragma: no cover
    """Of the candidates behind obstacle ``i``, the nearest to ``(px, py)`` that is hidden
    behind it (the segment from the enemy meets the disc), clear of every obstacle by
    ``clearance`` and inside ``box`` (candidates lie on those boundaries: a hair's slack,
    1e-6 px). Returns ``(found, x, y)``."""
    xmin, ymin, xmax, ymax = box
    bx, by, br = obstacles[i, 0], obstacles[i, 1], obstacles[i, 2]
    best, bx_, by_ = math.inf, 0.0, 0.0
    for x, y in _shadow_candidates(px, py, ex, ey, bx, by, br, clearance, box, obstacles):
        if not (xmin - 1e-6 <= x <= xmax + 1e-6 and ymin - 1e-6 <= y <= ymax + 1e-6):
            continue
        clear = True
        for k in range(len(obstacles)):
            if (
                math.hypot(x - obstacles[k, 0], y - obstacles[k, 1])
                < obstacles[k, 2] + clearance - 1e-6
            ):
                clear = False
                break
        if not clear:
            continue
        _, qx, qy = _segment_closest(bx, by, ex, ey, x, y)
        if math.hypot(qx - bx, qy - by) > br + 1e-6:
            continue  # not in the shadow
        d = math.hypot(x - px, y - py)
        if d < best:
            best, bx_, by_ = d, x, y
    return best < math.inf, bx_, by_


@njit(cache=True, nogil=True)
def _shadow_candidates(px, py, ex, ey, bx, by, r, clearance, box, obstacles):  # pragma: no cover
    """Points ``(x, y)`` where the nearest point to ``(px, py)`` of the region hidden
    behind the disc ``(bx, by, r)`` can lie.

    The region (behind the disc as seen from the enemy at ``(ex, ey)``, clear of every
    obstacle by ``clearance``, inside the box) is bounded by the two tangent rays from the
    enemy, the obstacles' keep-out circles and the box edges; the nearest point is the
    robot's own, a projection of it onto one of those pieces, or a corner where two meet.
    All are generated here; the caller keeps the valid ones.
    """
    out = [(px, py)]
    if math.hypot(bx - ex, by - ey) <= r:
        return out
    base, half, _ = _tangent_rays(ex, ey, bx, by, r)
    xmin, ymin, xmax, ymax = box
    # lines as (origin x, origin y, unit x, unit y): the tangent rays, then the box edges
    lines = [(ex, ey, math.cos(base + s * half), math.sin(base + s * half)) for s in (1, -1)]
    lines += [(xmin, ymin, 1.0, 0.0), (xmin, ymax, 1.0, 0.0)]
    lines += [(xmin, ymin, 0.0, 1.0), (xmax, ymin, 0.0, 1.0)]
    circles = [(o[0], o[1], o[2] + clearance) for o in obstacles]
    for ox, oy, ux, uy in lines:  # projections onto the lines
        t = (px - ox) * ux + (py - oy) * uy
        out.append((ox + t * ux, oy + t * uy))
    for cx, cy, rad in circles:  # projections onto the keep-out circles
        n = math.hypot(px - cx, py - cy)
        ux, uy = ((px - cx) / n, (py - cy) / n) if n > 1e-12 else (1.0, 0.0)
        out.append((cx + ux * rad, cy + uy * rad))
    for ox, oy, ux, uy in lines:  # line / circle corners
        for cx, cy, rad in circles:
            fx, fy = ox - cx, oy - cy
            bq = fx * ux + fy * uy
            disc_ = bq * bq - (fx * fx + fy * fy - rad * rad)
            if disc_ >= 0:
                root = math.sqrt(disc_)
                for t in (-bq - root, -bq + root):
                    out.append((ox + t * ux, oy + t * uy))
    for i in range(len(lines)):  # line / line corners
        o1x, o1y, u1x, u1y = lines[i]
        for j in range(i + 1, len(lines)):
            o2x, o2y, u2x, u2y = lines[j]
            den = u1x * u2y - u1y * u2x
            if abs(den) > 1e-12:
                t = ((o2x - o1x) * u2y - (o2y - o1y) * u2x) / den
                out.append((o1x + t * u1x, o1y + t * u1y))
    for i in range(len(circles)):  # circle / circle corners
        c1x, c1y, r1 = circles[i]
        for j in range(i + 1, len(circles)):
            c2x, c2y, r2 = circles[j]
            d = math.hypot(c2x - c1x, c2y - c1y)
            if abs(r1 - r2) < d < r1 + r2:
                a_ = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
                h = math.sqrt(max(r1 * r1 - a_ * a_, 0.0))
                mx, my = c1x + a_ * (c2x - c1x) / d, c1y + a_ * (c2y - c1y) / d
                qx, qy = -(c2y - c1y) / d, (c2x - c1x) / d
                out += [(mx + h * qx, my + h * qy), (mx - h * qx, my - h * qy)]
    return out


def hide_point(
    own,
    enemy,
    obstacles,
    robot_radius: float,
    bounds: tuple[float, float, float, float] = IMAGE_RECT,
) -> np.ndarray | None:
    """The nearest point hidden from ``enemy`` behind one of ``obstacles``, as
    ``[x, y, theta]`` with theta facing away from the enemy (the report's figure 5.5 b);
    ``None`` when no obstacle can hide the robot.

    Hidden: the segment from the enemy's centre to the point meets the obstacle (it is in
    the laser's shadow, on the far side); reachable: at least ``robot_radius`` clear of
    every obstacle and inside ``bounds`` shrunk by it. The report takes the foot of the
    perpendicular from the robot onto the enemy-obstacle line (point C of its figure 5.2);
    a foot between the enemy and the obstacle is not hidden, and the nearest hidden point
    often lies off that line, so the search runs over the whole shadow's boundary.
    """
    options = hide_points(own, enemy, obstacles, robot_radius, bounds)
    return min(options.values(), key=lambda p: math.dist(p[:2], own[:2])) if options else None


def hide_points(
    own,
    enemy,
    obstacles,
    robot_radius: float,
    bounds: tuple[float, float, float, float] = IMAGE_RECT,
) -> dict[int, np.ndarray]:
    """For each obstacle that can hide the robot, its nearest hidden point (as
    :func:`hide_point` returns it), keyed by the obstacle's index."""
    own = np.asarray(own, dtype=float)[:2]
    enemy = np.asarray(enemy, dtype=float)[:2]
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    xmin, ymin, xmax, ymax = bounds
    box = (xmin + robot_radius, ymin + robot_radius, xmax - robot_radius, ymax - robot_radius)
    out = {}
    px, py, ex, ey = float(own[0]), float(own[1]), float(enemy[0]), float(enemy[1])
    box = tuple(float(b) for b in box)
    for i in range(len(obstacles)):
        found, x, y = _nearest_hidden(px, py, ex, ey, obstacles, i, float(robot_radius), box)
        if found:
            out[i] = np.array([x, y, math.atan2(y - ey, x - ex)])
    return out
