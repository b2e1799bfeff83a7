"""A robot's marker layout, measured from its sprite image.

A course-style robot sprite is drawn picture-top forward, and the course simulator places
its centre (half its width and height) :data:`~arena.game.sprites.SPRITE_BEHIND` px behind
the robot's axle. So a shape centred ``(i, j)`` in the sprite (columns from the left, rows
from the bottom, pixel ``k`` at ``k``) sits ``j - h / 2 - SPRITE_BEHIND`` px ahead of the
axle and ``i - w / 2`` px to the robot's right. :func:`sprite_figures` finds the two
coloured marker discs (the two largest strongly coloured regions; the front one nearer the
picture-top), their centres as coverage-weighted centroids (each edge pixel weighted by how
much of the marker's colour it holds against the dark ring round it, as vision measures
them in a frame), their radii from the covered area, and each dark ring's outer radius (the
median over 360 rays of where the ring gives way to the plate).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from arena_planners.arena.game.images import read_rgb
from arena_planners.arena.game.sprites import SPRITE_BEHIND

#: a pixel is strongly coloured (a marker's) if its channels span more than this
_CHROMA = 60
#: rays from a marker's centre along which the edge of its ring is sought
_RAYS = 360


def sprite_figures(sprite: str | Path | np.ndarray) -> dict[str, float]:
    """The marker figures of a robot sprite (a file, or an RGB ``uint8`` array with rows
    top-down), as :class:`~arena.game.robot.RobotSpec` fields: ``marker_front``,
    ``marker_front_lateral``, ``marker_rear``, ``marker_rear_lateral``, ``marker_radius``
    (the mean of the two) and ``ring_radius`` (the mean of the two rings; 0 if none)."""
    if isinstance(sprite, np.ndarray):
        img = sprite
    elif not Path(sprite).is_file():
        raise ValueError(f"{sprite}: no such sprite image")
    else:
        img = read_rgb(sprite)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"a sprite must be RGB uint8 (H, W, 3), got {img.dtype} {img.shape}")
    h, w = img.shape[:2]
    rgb = img.astype(float)
    chroma = rgb.max(axis=2) - rgb.min(axis=2)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(
        (chroma > _CHROMA).astype(np.uint8), connectivity=8
    )
    if n < 3:
        raise ValueError(
            f"the sprite shows {n - 1} strongly coloured region(s); a robot sprite has two "
            "marker discs"
        )
    two = 1 + np.argsort(stats[1:, cv2.CC_STAT_AREA])[::-1][:2]
    discs = [_disc(rgb, chroma, labels == k) for k in two]
    front, rear = sorted(discs, key=lambda d: d[1])  # the front one nearer the picture-top
    brightness = rgb.mean(axis=2)
    rings = [_ring_radius(brightness, img.any(axis=2), d) for d in (front, rear)]

    def ahead(d) -> float:  # rows counted from the bottom, as the simulator keeps them
        return (h - 1 - d[1]) - h / 2 - SPRITE_BEHIND

    def right(d) -> float:
        return d[0] - w / 2

    ring = 0.0 if min(rings) <= max(front[2], rear[2]) else float(np.mean(rings))
    return {
        "marker_front": ahead(front),
        "marker_front_lateral": right(front),
        "marker_rear": -ahead(rear),
        "marker_rear_lateral": right(rear),
        "marker_radius": (front[2] + rear[2]) / 2,
        "ring_radius": ring,
    }


def _disc(rgb: np.ndarray, chroma: np.ndarray, mask: np.ndarray) -> tuple[float, float, float]:
    """Centre ``(x, y)`` (top-down rows) and radius of the marker disc under ``mask``:
    coverage-weighted against the colour round it."""
    ys, xs = np.nonzero(mask)
    core = mask & (chroma > 0.8 * chroma[mask].max())
    colour = np.median(rgb[core], axis=0)
    y0, y1 = max(ys.min() - 4, 0), min(ys.max() + 5, rgb.shape[0])
    x0, x1 = max(xs.min() - 4, 0), min(xs.max() + 5, rgb.shape[1])
    window = rgb[y0:y1, x0:x1]
    grown = cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8))[y0:y1, x0:x1] > 0
    edge = grown & ~mask[y0:y1, x0:x1]
    under = np.median(window[edge], axis=0) if edge.any() else np.zeros(3)
    span = colour - under
    cover = np.clip((window - under) @ span / max(span @ span, 1e-9), 0.0, 1.0)
    cover[~grown] = 0.0
    jj, ii = np.mgrid[y0:y1, x0:x1]
    total = cover.sum()
    return (
        float((cover * ii).sum() / total),
        float((cover * jj).sum() / total),
        math.sqrt(total / math.pi),
    )


def _ring_radius(brightness: np.ndarray, drawn: np.ndarray, disc) -> float:
    """Outer radius of the dark ring round ``disc``: along each of :data:`_RAYS` rays from
    its centre, where the brightness first rises above halfway between the ring's and the
    plate's (or the sprite ends); the median over the rays. 0 if the disc has no ring."""
    x, y, r = disc
    h, w = brightness.shape
    steps = np.arange(r + 1.0, 3.0 * r, 0.25)
    angles = np.linspace(0.0, 2 * math.pi, _RAYS, endpoint=False)
    px = (x + np.cos(angles)[:, None] * steps[None, :]).astype(np.float32)
    py = (y + np.sin(angles)[:, None] * steps[None, :]).astype(np.float32)
    # bilinear samples; transparent pixels and the world beyond the sprite count as bright
    shown = np.where(drawn, brightness, 1e4).astype(np.float32)
    b = cv2.remap(shown, px, py, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=1e4)
    ring = float(np.median(b[:, :4]))  # just outside the disc
    light = brightness[drawn & (brightness > ring + 60)]
    if light.size == 0:  # no dark ring: the disc lies on the plate itself
        return 0.0
    half = (ring + float(np.median(light))) / 2
    above = b > half
    found = above.any(axis=1)
    k = np.where(found, above.argmax(axis=1), len(steps) - 1)
    k0 = np.maximum(k - 1, 0)
    rows = np.arange(len(k))
    lo, hi = b[rows, k0], b[rows, k]
    t = np.where(hi > lo, (half - lo) / np.maximum(hi - lo, 1e-9), 0.0).clip(0.0, 1.0)
    crossing = steps[k0] + t * (steps[k] - steps[k0])  # where it crosses halfway
    return float(np.median(crossing[found]))
