"""Lines of sight over a free-space mask: the course report's ``freepath()`` and
``checkspace()``, compiled, beside their plain twin."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def line_free(free_mask: np.ndarray, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> bool:
    """The report's ``freepath()``/``checkspace()``: every pixel on the segment from ``a``
    to ``b`` is free (sampled at half-pixel steps over the free-space mask); with a
    ``margin``, the two segments beside it, ``margin`` px to either side, too."""
    return _line_free(free_mask, float(a[0]), float(a[1]), float(b[0]), float(b[1]), margin)


@njit(cache=True, nogil=True)
def _line_free(free_mask, ax, ay, bx, by, margin):  # pragma: no cover - compiled
    h, w = free_mask.shape
    dx, dy = bx - ax, by - ay
    length = math.hypot(dx, dy)
    n = max(int(math.ceil(length * 2)), 1)
    nx, ny = -dy / max(length, 1e-9), dx / max(length, 1e-9)
    for offset in (0.0, margin, -margin):
        if offset != 0.0 and margin <= 0:
            continue
        for k in range(n + 1):
            t = k / n
            x = int(math.floor(ax + offset * nx + t * dx))
            y = int(math.floor(ay + offset * ny + t * dy))
            if not (0 <= x < w and 0 <= y < h) or not free_mask[y, x]:
                return False
    return True


def line_free_reference(free_mask, ax, ay, bx, by, margin) -> bool:
    """:func:`_line_free`'s plain twin: the pixels under ``2 * length + 1`` evenly spaced
    points of the segment (and of its two copies ``margin`` px to either side) all free."""
    h, w = free_mask.shape
    length = math.hypot(bx - ax, by - ay)
    n = max(math.ceil(length * 2), 1)
    t = np.arange(n + 1) / n
    nx, ny = -(by - ay) / max(length, 1e-9), (bx - ax) / max(length, 1e-9)
    for offset in (0.0, margin, -margin) if margin > 0 else (0.0,):
        x = np.floor(ax + offset * nx + t * (bx - ax)).astype(int)
        y = np.floor(ay + offset * ny + t * (by - ay)).astype(int)
        inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
        if not inside.all() or not free_mask[y, x].all():
            return False
    return True
