"""Where a laser beam stops: the first of the opponent's footprint, an obstacle, the edge."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BeamStop:
    """What stopped a beam (``robot``, ``obstacle`` or ``edge``), where, and how far away."""

    cause: str
    point: tuple[float, float]
    distance: float
    obstacle: int = -1


def ray_disc(origin: np.ndarray, direction: np.ndarray, discs: np.ndarray) -> tuple[float, int]:
    """Smallest ``t >= 0`` with ``origin + t * direction`` on a disc (unit ``direction``)."""
    if len(discs) == 0:
        return math.inf, -1
    oc = origin - discs[:, :2]
    b = oc @ direction
    c = np.einsum("ij,ij->i", oc, oc) - discs[:, 2] ** 2
    disc = b * b - c
    t = np.where(disc >= 0, -b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
    t = np.where(c <= 0, 0.0, t)  # origin inside a disc: blocked at once
    t = np.where(t >= 0, t, np.inf)
    i = int(np.argmin(t))
    return float(t[i]), (i if math.isfinite(t[i]) else -1)


def ray_box(
    origin: np.ndarray,
    direction: np.ndarray,
    pose: np.ndarray,
    length: float,
    width: float,
    ahead: float = 0.0,
) -> float:
    """Smallest ``t >= 0`` where the ray enters the oriented rectangle (slabs) whose centre
    lies ``ahead`` of ``pose`` along its heading."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rel = origin - pose[:2] - ahead * np.array([c, s])
    o = (rel[0] * c + rel[1] * s, -rel[0] * s + rel[1] * c)
    d = (direction[0] * c + direction[1] * s, -direction[0] * s + direction[1] * c)
    lo, hi = 0.0, math.inf
    for oi, di, half in ((o[0], d[0], length / 2), (o[1], d[1], width / 2)):
        if abs(di) < 1e-15:
            if abs(oi) > half:
                return math.inf
            continue
        t1, t2 = (-half - oi) / di, (half - oi) / di
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
        if lo > hi:
            return math.inf
    return lo


def ray_edge(origin: np.ndarray, direction: np.ndarray, size: tuple[float, float]) -> float:
    """Distance along the ray from a point inside the image to the image's edge."""
    t = math.inf
    for o, d, hi in ((origin[0], direction[0], size[0]), (origin[1], direction[1], size[1])):
        # (a component within 1e-15 of 0 never ends a unit ray first: the other one, near
        # 1, meets its edge within the image's size; dividing by it could overflow)
        if d > 1e-15:
            t = min(t, (hi - o) / d)
        elif d < -1e-15:
            t = min(t, -o / d)
    return max(t, 0.0)


def cast(
    origin: np.ndarray,
    angle: float,
    obstacles: np.ndarray,
    target_pose: np.ndarray,
    length: float,
    width: float,
    size: tuple[float, float],
    ahead: float = 0.0,
) -> BeamStop:
    """Trace the beam from ``origin`` at ``angle``; the target is the opponent's footprint
    (its centre ``ahead`` of ``target_pose``)."""
    direction = np.array([math.cos(angle), math.sin(angle)])
    t_robot = ray_box(origin, direction, target_pose, length, width, ahead)
    t_obstacle, index = ray_disc(origin, direction, obstacles)
    t_edge = ray_edge(origin, direction, size)
    t = min(t_robot, t_obstacle, t_edge)
    point = (float(origin[0] + t * direction[0]), float(origin[1] + t * direction[1]))
    if t == t_robot and t_robot <= t_obstacle:
        return BeamStop("robot", point, t)
    if t == t_obstacle:
        return BeamStop("obstacle", point, t, index)
    return BeamStop("edge", point, t)
