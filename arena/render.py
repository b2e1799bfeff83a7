"""The overhead camera: draw the world as a 640x480 RGB frame.

Everything is anti-aliased and sub-pixel, so vision can be judged to a fraction of a pixel
against the world's ground truth. Bodies and the beam are OpenCV polygons and lines (with
``shift``). Discs are drawn from their exact pixel coverage instead: OpenCV's anti-aliased
filled circle is about 0.6 px too large in radius (measured: r = 15 covers the area of a
disc of r = 15.59), which would make the frame disagree with the world by more than vision
is asked to resolve. World coordinates put the origin at the top-left pixel's corner;
OpenCV's at that pixel's centre, hence the half-pixel offset.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from functools import lru_cache

import cv2
import numpy as np

from arena.world import World
from vision.palette import Palette

_SHIFT = 4
_SCALE = 1 << _SHIFT
_BEAM_WIDTH = 2


def _fixed(x: float, y: float) -> tuple[int, int]:
    """World point -> OpenCV fixed-point pixel coordinates."""
    return int(round((x - 0.5) * _SCALE)), int(round((y - 0.5) * _SCALE))


def _coverage(r: float, ox: float, oy: float, n: int) -> np.ndarray:
    """Covered fraction ``clip(r + 1/2 - d, 0, 1)`` of the pixels ``-n..n`` around a disc
    centred ``(ox, oy)`` past a pixel corner, as a 3-channel float32 alpha."""
    dx = np.arange(-n, n + 1, dtype=np.float32) + np.float32(0.5 - ox)
    dy = np.arange(-n, n + 1, dtype=np.float32) + np.float32(0.5 - oy)
    alpha = dx[None, :] ** 2 + dy[:, None] ** 2
    np.sqrt(alpha, out=alpha)
    np.subtract(np.float32(r + 0.5), alpha, out=alpha)
    np.clip(alpha, 0.0, 1.0, out=alpha)
    return cv2.merge([alpha, alpha, alpha])


@lru_cache(maxsize=4096)
def _coverage_cached(r_fixed: int, ox_fixed: int, oy_fixed: int) -> np.ndarray:
    r = r_fixed / _SCALE
    return _coverage(r, ox_fixed / _SCALE, oy_fixed / _SCALE, int(r) + 2)


def _disc(
    img: np.ndarray, x: float, y: float, r: float, rgb: tuple[int, int, int], exact: bool = False
) -> None:
    """Blend a disc into ``img``, each pixel by its covered fraction.

    Moving discs (markers) snap to 1/16 px, as OpenCV's ``shift=4`` does, and reuse cached
    coverage masks; ``exact`` discs (obstacles, drawn once per scenario) do not snap.
    """
    if exact:
        ix, iy, n = math.floor(x), math.floor(y), int(r) + 2
        alpha = _coverage(r, x - ix, y - iy, n)
    else:
        fx, fy = round(x * _SCALE), round(y * _SCALE)
        ix, iy = fx // _SCALE, fy // _SCALE
        alpha = _coverage_cached(round(r * _SCALE), fx - ix * _SCALE, fy - iy * _SCALE)
        n = alpha.shape[0] // 2
    h, w = img.shape[:2]
    x0, y0 = max(ix - n, 0), max(iy - n, 0)
    x1, y1 = min(ix + n + 1, w), min(iy + n + 1, h)
    if x0 >= x1 or y0 >= y1:
        return
    alpha = alpha[y0 - (iy - n) : y1 - (iy - n), x0 - (ix - n) : x1 - (ix - n)]
    patch = img[y0:y1, x0:x1].astype(np.float32)
    # (OpenCV per-channel ops: numpy's broadcast over a last axis of 3 is 4x slower here)
    patch -= cv2.subtract(patch, (*map(float, rgb), 0.0)) * alpha
    img[y0:y1, x0:x1] = patch + 0.5


_static_cache: OrderedDict[tuple, np.ndarray] = OrderedDict()


def _static_layer(world: World, palette: Palette) -> np.ndarray:
    """Background and obstacles: they never move, so each scenario's layer is drawn once."""
    key = (
        world.size,
        palette.background,
        world.obstacles.tobytes(),
        tuple(palette.obstacle(c) for c in world.scenario.colours),
    )
    layer = _static_cache.get(key)
    if layer is None:
        w, h = world.size
        layer = np.full((h, w, 3), palette.background, dtype=np.uint8)
        for (x, y, r), colour in zip(world.obstacles, world.scenario.colours, strict=True):
            _disc(layer, x, y, r, palette.obstacle(colour), exact=True)
        _static_cache[key] = layer
        while len(_static_cache) > 16:
            _static_cache.popitem(last=False)
    _static_cache.move_to_end(key)
    return layer.copy()


def _gradient(size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """A smooth brightness field in [-0.5, 0.5] along a random direction across the image."""
    w, h = size
    a = rng.uniform(-math.pi, math.pi)
    xs = (np.arange(w) + 0.5) / w - 0.5
    ys = (np.arange(h) + 0.5) / h - 0.5
    g = math.cos(a) * xs[None, :] + math.sin(a) * ys[:, None]
    return (g / (abs(math.cos(a)) * 0.5 + abs(math.sin(a)) * 0.5) * 0.5).astype(np.float32)


def render(
    world: World,
    noise: float = 0.0,
    lighting: float = 0.0,
    seed: int | None = None,
    palette: Palette | None = None,
) -> np.ndarray:
    """The camera frame of ``world``: ``(H, W, 3)`` ``uint8`` RGB.

    ``noise`` is the standard deviation of Gaussian pixel noise (grey levels); ``lighting``
    the relative amplitude of a smooth brightness gradient (0.3: +-15% across the image).
    Both are drawn from ``seed``; ``None`` derives it from the world's time, so successive
    frames of one match differ but the match stays reproducible.
    """
    if noise < 0 or lighting < 0 or not (math.isfinite(noise) and math.isfinite(lighting)):
        raise ValueError(f"noise and lighting must be finite and >= 0, got {noise}, {lighting}")
    palette = palette or Palette()
    img = _static_layer(world, palette)
    for team in ("A", "B"):
        spec, pose = world.specs[team], world.pose(team)
        corners = np.array([_fixed(*c) for c in spec.corners(pose)], dtype=np.int32)
        cv2.fillConvexPoly(img, corners, palette.body, cv2.LINE_AA, _SHIFT)
        front, rear = spec.marker_points(pose)
        front_rgb, rear_rgb = palette.markers[team]
        _disc(img, *front, spec.marker_radius, front_rgb)
        _disc(img, *rear, spec.marker_radius, rear_rgb)
    for team in ("A", "B"):
        beam = world.beam(team)
        if beam is not None:
            cv2.line(
                img,
                _fixed(*beam[0]),
                _fixed(*beam[1]),
                palette.laser,
                _BEAM_WIDTH,
                cv2.LINE_AA,
                _SHIFT,
            )
    if noise > 0 or lighting > 0:
        seed = int(round(world.time * 1000)) if seed is None else int(seed)
        out = img.astype(np.float32)
        if lighting > 0:
            rng = np.random.default_rng(seed)
            out *= cv2.merge([1.0 + lighting * _gradient(world.size, rng)] * 3)
        if noise > 0:
            # OpenCV's generator, seeded per frame: 4x faster than numpy's normal here
            cv2.setRNGSeed(seed)
            grain = np.empty_like(out)
            cv2.randn(grain, (0.0, 0.0, 0.0), (float(noise),) * 3)
            out += grain
        img = np.clip(out + 0.5, 0, 255).astype(np.uint8)
    return img


def save_png(frame: np.ndarray, path: str) -> None:
    """Write an RGB frame as PNG."""
    if not cv2.imwrite(str(path), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {path}")


def load_png(path: str) -> np.ndarray:
    """Read an image file as an RGB ``uint8`` frame."""
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError(f"could not read an image from {path}")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
