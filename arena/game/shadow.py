"""The laser's shadow behind an obstacle disc, and whether a footprint lies in it.

Seen from a point ``L`` outside a disc, the part of the plane the disc shadows (where the
segment from ``L`` meets the disc) is, outside the disc, the cone of ``L``'s two tangent
rays cut by the chord through the tangent points: three half-planes, a convex region. So a
footprint rectangle clear of the disc is hidden exactly when its four corners are. And the
viewpoints from which a given footprint is hidden form a convex set too (an intersection of
such regions, one per point of the footprint): a footprint hidden from every vertex of a
polygon is hidden from all of it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def shadow_halfplanes(view, disc) -> np.ndarray:
    """The disc's shadow seen from ``view`` as three half-planes ``(nx, ny, c)``, a point
    ``p`` inside when ``n . p >= c`` for all three: the two tangent rays' sides and the far
    side of the chord through the tangent points. Empty ``(0, 3)`` when ``view`` is on or
    in the disc."""
    return halfplanes(float(view[0]), float(view[1]), *map(float, disc[:3]))


@njit(cache=True, nogil=True)
def halfplanes(lx, ly, bx, by, r):  # pragma: no cover - compiled
    """:func:`shadow_halfplanes` on plain floats, compiled (for the hiding search)."""
    dx, dy = bx - lx, by - ly
    d = math.hypot(dx, dy)
    if d <= r:
        return np.zeros((0, 3))
    ux, uy = dx / d, dy / d
    half = math.asin(r / d)
    out = np.zeros((3, 3))
    for k in range(2):
        a = math.atan2(uy, ux) + (half if k == 0 else -half)
        nx, ny = math.sin(a), -math.cos(a)  # the tangent ray's normal, towards the centre
        if nx * dx + ny * dy < 0:
            nx, ny = -nx, -ny
        out[k, 0], out[k, 1], out[k, 2] = nx, ny, nx * lx + ny * ly
    out[2, 0], out[2, 1] = ux, uy
    out[2, 2] = ux * lx + uy * ly + (d * d - r * r) / d  # the chord, (d^2 - r^2) / d along
    return out


def viewpoints(laser, reach: float, sides: int = 8) -> np.ndarray:
    """The enemy's laser point and the vertices of a ``sides``-gon holding the disc of radius
    ``reach`` about it (where the laser can be within the horizon): ``(1 + sides, 2)``, or
    just the point when ``reach`` is 0."""
    laser = np.asarray(laser, float)[:2]
    if reach <= 0:
        return laser[None, :].copy()
    rad = reach / math.cos(math.pi / sides)
    a = 2 * math.pi * np.arange(sides) / sides
    ring = laser + rad * np.column_stack([np.cos(a), np.sin(a)])
    return np.vstack([laser, ring])


def segment_blocked(a, b, obstacles) -> bool:
    """Whether the segment from ``a`` to ``b`` meets one of the ``(N, 3)`` discs."""
    obstacles = np.asarray(obstacles, float).reshape(-1, 3)
    a, b = np.asarray(a, float)[:2], np.asarray(b, float)[:2]
    ab = b - a
    t = np.clip(((obstacles[:, :2] - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    closest = a + t[:, None] * ab
    return bool(np.any(np.hypot(*(closest - obstacles[:, :2]).T) <= obstacles[:, 2]))


def footprint_hidden(corners, views, disc, margin: float = 0.0) -> bool:
    """Whether the footprint with ``corners`` ``(4, 2)`` lies in ``disc``'s shadow from every
    one of ``views``, ``margin`` px inside it."""
    for v in np.asarray(views, float).reshape(-1, 2):
        planes = shadow_halfplanes(v, disc)
        if len(planes) == 0:
            return False
        if np.any(np.asarray(corners) @ planes[:, :2].T < planes[:, 2] + margin):
            return False
    return True
