"""Poses in the course simulator's own frame, for students whose programs speak it.

The arena works in the top-down image frame: x right, y down, the origin at the top-left
pixel's corner, ``theta`` from +x towards +y. The course simulator keeps its images' rows
bottom-up, so in its numbers y points up, pixel centres sit at whole numbers and ``theta``
turns counter-clockwise. In a 640 x 480 image:

``x_sim = x - 0.5``, ``y_sim = 479.5 - y`` (``height - 0.5 - y``), ``theta_sim = -theta``.
"""

from __future__ import annotations

import math

import numpy as np

from arena_planners.core.geometry import wrap_angle

#: the course's image height, px
HEIGHT = 480


def to_course(pose, height: int = HEIGHT) -> np.ndarray:
    """``(x, y[, theta])`` in the arena's frame -> the course simulator's frame."""
    p = _pose(pose)
    out = np.array([p[0] - 0.5, height - 0.5 - p[1]])
    return out if len(p) == 2 else np.append(out, wrap_angle(-p[2]))


def from_course(pose, height: int = HEIGHT) -> np.ndarray:
    """``(x, y[, theta])`` in the course simulator's frame -> the arena's frame."""
    p = _pose(pose)
    out = np.array([p[0] + 0.5, height - 0.5 - p[1]])
    return out if len(p) == 2 else np.append(out, wrap_angle(-p[2]))


def _pose(pose) -> list[float]:
    p = [float(v) for v in np.asarray(pose, dtype=float).ravel()]
    if len(p) not in (2, 3) or not all(math.isfinite(v) for v in p):
        raise ValueError(f"a pose is (x, y) or (x, y, theta) of finite numbers, got {pose!r}")
    return p
