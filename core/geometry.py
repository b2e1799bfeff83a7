"""Plane geometry the whole project shares: angles, segments, rectangles, tangents, masks.

Image frame throughout: x right, y down, angles from +x towards +y. The scalar functions
take and return plain floats (numpy's per-call cost would dominate at their size) and use
only ``math``, so a compiled kernel can compile the very same function
(``numba.njit(segment_closest)``) instead of writing it out again.
"""

from __future__ import annotations

import math

import numpy as np

TAU = 2.0 * math.pi


# --- angles ----------------------------------------------------------------------------


def wrap_angle(a: float) -> float:
    """``a`` wrapped to (-pi, pi], exactly (the IEEE remainder, then -pi taken to pi)."""
    r = math.remainder(a, TAU)
    return math.pi if r <= -math.pi else r


def wrap_angles(a: np.ndarray) -> np.ndarray:
    """Every element of ``a`` wrapped to (-pi, pi] (as :func:`wrap_angle`, to rounding)."""
    r = np.remainder(np.asarray(a, dtype=float) + math.pi, TAU) - math.pi
    return np.where(r <= -math.pi, r + TAU, r)


# --- segments --------------------------------------------------------------------------


def segment_closest(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> tuple[float, float, float]:
    """The point of segment ``a b`` nearest ``p``: its parameter ``t`` in [0, 1]
    (``a + t (b - a)``; 0 for a segment of no length) and its coordinates."""
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    t = 0.0
    if dd > 0.0:
        t = ((px - ax) * dx + (py - ay) * dy) / dd
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    return t, ax + t * dx, ay + t * dy


def point_segment_distance(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> float:
    """Distance from ``p`` to the segment ``a b``."""
    _, qx, qy = segment_closest(px, py, ax, ay, bx, by)
    return math.hypot(qx - px, qy - py)


def segments_param(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The parameters ``t`` of :func:`segment_closest` for one point ``p`` ``(2,)`` and many
    segments ``a b`` ``(N, 2)`` each: ``(N,)``."""
    d = b - a
    dd = np.maximum(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1], 1e-300)
    return np.clip(((p[0] - a[:, 0]) * d[:, 0] + (p[1] - a[:, 1]) * d[:, 1]) / dd, 0.0, 1.0)


def segments_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from ``p`` ``(2,)`` to each segment ``a b`` ``(N, 2)``: ``(N,)``."""
    t = segments_param(p, a, b)
    d = b - a
    return np.hypot(a[:, 0] + t * d[:, 0] - p[0], a[:, 1] + t * d[:, 1] - p[1])


# --- convex hulls ------------------------------------------------------------------------


def convex_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of ``(N, 2)`` points, counter-clockwise in a y-up frame (Andrew's
    monotone chain), without repeated or collinear vertices: ``(H, 2)``."""
    pts = np.unique(np.asarray(points, dtype=float)[:, :2], axis=0)  # sorted by x, then y
    if len(pts) <= 2:
        return pts

    def half(seq) -> list:
        out: list = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def disc_meets_polygon(cx: float, cy: float, r: float, polygon: np.ndarray) -> bool:
    """Whether the disc of centre ``(cx, cy)`` and radius ``r`` overlaps the convex
    ``polygon`` (``(H, 2)``, as :func:`convex_hull` gives it; one or two points: a point
    or a segment)."""
    poly = np.asarray(polygon, dtype=float)
    a, b = poly, np.roll(poly, -1, axis=0)
    if len(poly) >= 3:
        cross = (b[:, 0] - a[:, 0]) * (cy - a[:, 1]) - (b[:, 1] - a[:, 1]) * (cx - a[:, 0])
        if np.all(cross >= 0) or np.all(cross <= 0):
            return True  # the centre is inside
    return bool(np.min(segments_distance(np.array([cx, cy]), a, b)) < r)


# --- rectangles --------------------------------------------------------------------------


def rectangle_corners(
    x: float, y: float, theta: float, hl: float, hw: float, ahead: float = 0.0
) -> tuple[tuple[float, float], ...]:
    """The corners of a rectangle of half-length ``hl`` (along ``theta``) and half-width
    ``hw`` whose centre lies ``ahead`` along ``theta`` from ``(x, y)``: front-left,
    rear-left, rear-right, front-right (counter-clockwise in the image)."""
    c, s = math.cos(theta), math.sin(theta)
    front, rear = ahead + hl, ahead - hl
    return (
        (x + c * front - s * hw, y + s * front + c * hw),
        (x + c * rear - s * hw, y + s * rear + c * hw),
        (x + c * rear + s * hw, y + s * rear - c * hw),
        (x + c * front + s * hw, y + s * front - c * hw),
    )


def rectangle_extents(theta: float, hl: float, hw: float) -> tuple[float, float]:
    """Half-extents along x and y of a rectangle turned by ``theta``."""
    c, s = abs(math.cos(theta)), abs(math.sin(theta))
    return hl * c + hw * s, hl * s + hw * c


def rectangle_point_distance(
    x: float, y: float, theta: float, hl: float, hw: float, px: float, py: float
) -> float:
    """Signed distance from ``p`` to the rectangle centred at ``(x, y)`` turned by
    ``theta``: negative inside (the depth), positive outside."""
    c, s = math.cos(theta), math.sin(theta)
    u, v = (px - x) * c + (py - y) * s, -(px - x) * s + (py - y) * c
    du, dv = abs(u) - hl, abs(v) - hw
    inside = min(max(du, dv), 0.0)
    return math.hypot(max(du, 0.0), max(dv, 0.0)) + inside


# --- circles -----------------------------------------------------------------------------


def tangent_rays(
    px: float, py: float, cx: float, cy: float, r: float
) -> tuple[float, float, float]:
    """From a point outside the circle ``(cx, cy, r)``: the direction to its centre, the
    half-angle between that direction and each tangent ray, and the distance along either
    ray to its tangent point. From a point on or in the circle: ``(direction, pi/2, 0)``."""
    dist = math.hypot(cx - px, cy - py)
    base = math.atan2(cy - py, cx - px)
    if dist <= r:
        return base, 0.5 * math.pi, 0.0
    return base, math.asin(r / dist), math.sqrt(dist * dist - r * r)


def tangent_angles(px: float, py: float, cx: float, cy: float, r: float) -> tuple[float, float]:
    """Where the tangents from ``p`` touch the circle ``(cx, cy, r)``: the angle, about the
    centre, of ``p`` and the half-angle either side of it (``acos(r / d)``; 0 for a point
    on or in the circle)."""
    d = math.hypot(px - cx, py - cy)
    phi = math.atan2(py - cy, px - cx)
    return phi, (math.acos(r / d) if d > r else 0.0)


def disc_free(p, discs: np.ndarray, radius: float = 0.0, slack: float = 1e-6) -> bool:
    """Whether a disc of ``radius`` at point ``p`` keeps clear of every disc of ``discs``
    (``(N, 3)``: x, y, r), touching allowed to within ``slack`` px."""
    discs = np.asarray(discs, dtype=float).reshape(-1, 3)
    gaps = np.hypot(discs[:, 0] - float(p[0]), discs[:, 1] - float(p[1]))
    return bool(np.all(gaps >= discs[:, 2] + radius - slack))


def disc_free_mask(width: int, height: int, discs: np.ndarray) -> np.ndarray:
    """``(height, width)`` bool: True where a pixel's centre lies outside every disc
    ``x, y, r`` of ``discs`` ``(N, 3)`` (pixel ``(i, j)`` has its centre at
    ``(i + 1/2, j + 1/2)``)."""
    free = np.ones((height, width), dtype=bool)
    for x, y, r in np.asarray(discs, dtype=float).reshape(-1, 3):
        j0, j1 = max(int(y - r) - 1, 0), min(int(y + r) + 2, height)
        i0, i1 = max(int(x - r) - 1, 0), min(int(x + r) + 2, width)
        if j0 >= j1 or i0 >= i1:
            continue
        dy = np.arange(j0, j1)[:, None] + 0.5 - y
        dx = np.arange(i0, i1)[None, :] + 0.5 - x
        free[j0:j1, i0:i1] &= dx * dx + dy * dy >= r * r
    return free
