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
from pathlib import Path

import cv2
import numpy as np
from numba import njit

from arena_planners.arena.game.course_style import course_sprites
from arena_planners.arena.game.images import (  # image files, read and written there
    IMAGE_SUFFIXES,
    MAX_PIXELS,
    load_png,
    png_bytes,
    save_png,
)
from arena_planners.arena.game.sprites import Sprites, compose, draw_robots, static_layer
from arena_planners.arena.game.world import World
from arena_planners.core.geometry import rectangle_corners
from arena_planners.core.markers import MarkerLayout
from arena_planners.vision.palette import Palette

_SHIFT = 4
_SCALE = 1 << _SHIFT
_BEAM_WIDTH = 2


def _fixed(x: float, y: float) -> tuple[int, int]:
    """World point -> OpenCV fixed-point pixel coordinates."""
    return int(round((x - 0.5) * _SCALE)), int(round((y - 0.5) * _SCALE))


def _disc(
    img: np.ndarray, x: float, y: float, r: float, rgb: tuple[int, int, int], exact: bool = False
) -> None:
    """Blend a disc into ``img``, each pixel by its covered fraction ``clip(r + 1/2 - d, 0,
    1)`` (``d``: the pixel centre's distance from the disc's centre).

    Moving discs (markers) snap to 1/16 px, as OpenCV's ``shift=4`` does; ``exact`` discs
    (obstacles, drawn once per scenario) do not snap.
    """
    if not exact:
        x, y = round(x * _SCALE) / _SCALE, round(y * _SCALE) / _SCALE
    _blend_disc(img, x, y, r, rgb[0], rgb[1], rgb[2])


@njit(cache=True, nogil=True)
def _blend_disc(img, cx, cy, r, red, green, blue):  # pragma: no cover - compiled
    h, w = img.shape[0], img.shape[1]
    colour = (np.float32(red), np.float32(green), np.float32(blue))
    solid = (np.uint8(red), np.uint8(green), np.uint8(blue))
    outer, inner = r + 0.5, r - 0.5  # alpha is 0 beyond ``outer``, 1 within ``inner``
    for y in range(max(int(math.floor(cy - outer)), 0), min(int(math.ceil(cy + outer)) + 1, h)):
        dy = y + 0.5 - cy
        if dy * dy >= outer * outer:
            continue
        half = math.sqrt(outer * outer - dy * dy)
        core = math.sqrt(inner * inner - dy * dy) if dy * dy < inner * inner else -1.0
        for x in range(
            max(int(math.floor(cx - half - 0.5)), 0), min(int(math.ceil(cx + half - 0.5)) + 1, w)
        ):
            dx = x + 0.5 - cx
            if abs(dx) < core - 1e-6:
                img[y, x, 0], img[y, x, 1], img[y, x, 2] = solid
                continue
            a = np.float32(min(max(outer - math.sqrt(dx * dx + dy * dy), 0.0), 1.0))
            if a > 0:
                for k in range(3):
                    p = np.float32(img[y, x, k])
                    img[y, x, k] = np.uint8(p - (p - colour[k]) * a + np.float32(0.5))


def blend_disc_reference(img, cx, cy, r, red, green, blue) -> None:
    """:func:`_blend_disc`'s plain twin: every pixel within ``r + 1/2`` of the centre
    blended towards the colour by its coverage ``clip(r + 1/2 - d, 0, 1)``, and those
    wholly inside (every point of the pixel's row segment within ``r - 1/2``) set to it."""
    h, w = img.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    d = np.hypot(xs - cx, ys - cy)
    a = np.clip(r + 0.5 - d, 0.0, 1.0).astype(np.float32)
    inner = r - 0.5
    dy2 = (ys - cy) ** 2
    core = np.where(dy2 < inner * inner, np.sqrt(np.maximum(inner * inner - dy2, 0.0)), -1.0)
    solid = np.abs(xs - cx) < core - 1e-6
    colour = np.array([red, green, blue], dtype=np.float32)
    p = img.astype(np.float32)
    blended = (p - (p - colour) * a[..., None] + np.float32(0.5)).astype(np.uint8)
    touched = (a > 0) & ((ys - cy) ** 2 < (r + 0.5) ** 2)
    img[touched] = blended[touched]
    img[solid] = np.array([red, green, blue], dtype=np.uint8)


def robot_geometry_reference(
    x, y, th, hl, hw, ahead, front, rear, front_lat, rear_lat, r, w, h, margin
):
    """:func:`_robot_geometry`'s plain twin, from the shared geometry, the marker layout
    and :func:`_fixed`, :func:`_disc` and :func:`_box`'s rules."""
    corners = rectangle_corners(x, y, th, hl, hw, ahead)
    fixed = np.array([_fixed(px, py) for px, py in corners], dtype=np.int32)
    layout = MarkerLayout(front, rear, front_lat, rear_lat)
    centres = [tuple(p.tolist()) for p in layout.points((x, y, th))]
    discs = tuple((round(px * _SCALE) / _SCALE, round(py * _SCALE) / _SCALE) for px, py in centres)
    xs = [px for px, _ in corners] + [px + d for px, _ in centres for d in (-r, r)]
    ys = [py for _, py in corners] + [py + d for _, py in centres for d in (-r, r)]
    return fixed, discs, _box(xs, ys, w, h, margin)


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
        layer.flags.writeable = False
        _static_cache[key] = layer
        while len(_static_cache) > 16:
            _static_cache.popitem(last=False)
    _static_cache.move_to_end(key)
    return layer


def _gradient(size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """A smooth brightness field in [-0.5, 0.5] along a random direction across the image."""
    w, h = size
    a = rng.uniform(-math.pi, math.pi)
    xs = (np.arange(w) + 0.5) / w - 0.5
    ys = (np.arange(h) + 0.5) / h - 0.5
    g = math.cos(a) * xs[None, :] + math.sin(a) * ys[:, None]
    return (g / (abs(math.cos(a)) * 0.5 + abs(math.sin(a)) * 0.5) * 0.5).astype(np.float32)


STYLES = ("flat", "course")


def render(
    world: World,
    noise: float = 0.0,
    lighting: float = 0.0,
    seed: int | None = None,
    palette: Palette | None = None,
    style: str = "course",
    sprites: str | Path | Sprites | None = None,
    player: str = "A",
    lighting_seed: int | None = None,
) -> np.ndarray:
    """The camera frame of ``world``: ``(H, W, 3)`` ``uint8`` RGB.

    ``style``: ``"course"`` draws the course simulator's look (markers in dark rings on a
    light plate, wheels, its background; :mod:`arena.game.course_style`), ``"flat"`` flat
    discs on a grey box. ``sprites``, a folder of the course's own image files (or loaded
    :class:`~arena.game.sprites.Sprites`), composes the frame from them exactly as the
    simulator does, ``player``'s robot drawn last. ``noise`` is the standard deviation of
    Gaussian pixel noise (grey levels); ``lighting`` the relative amplitude of a smooth
    brightness gradient (0.3: +-15% across the image). Both are drawn from ``seed``;
    ``None`` derives it from the world's time, so successive frames of one match differ but
    the match stays reproducible. ``lighting_seed``, if given, draws the gradient instead:
    the room's light, the same in every frame of a match, where the noise is new each frame.
    """
    _check_effects(noise, lighting)
    palette = palette or Palette()
    chosen = _sprites(world, palette, style, sprites)
    if chosen is not None:
        img = compose(world, chosen, player)
    else:
        img = _static_layer(world, palette).copy()
        _draw_moving(img, world, palette)
    return _camera_effects(img, world, noise, lighting, seed, lighting_seed)


def _sprites(world: World, palette: Palette, style: str, sprites) -> Sprites | None:
    """The images a frame is composed from: the user's course files, the course style's
    own, or ``None`` for the flat style."""
    if style not in STYLES:
        raise ValueError(f"unknown style {style!r}; choose from {STYLES}")
    if sprites is not None:
        return sprites if isinstance(sprites, Sprites) else Sprites.load(sprites)
    if style == "course":
        return course_sprites(dict(world.specs), palette, size=tuple(world.size))
    return None


def _draw_moving(img: np.ndarray, world: World, palette: Palette) -> list[tuple]:
    """Draw both robots and any laser beam; returns the boxes ``(x0, y0, x1, y1)`` (pixels,
    exclusive ends) that hold every pixel drawn. (Plain floats: numpy's per-call cost
    would dominate at this size.)"""
    boxes = []
    h, w = img.shape[:2]
    for team in ("A", "B"):
        spec = world.specs[team]
        x, y, th = world.pose_tuple(team)
        fixed, discs, box = _robot_geometry(
            x, y, th, spec.length / 2, spec.width / 2, spec.axle_offset, spec.marker_front,
            spec.marker_rear, spec.marker_front_lateral, spec.marker_rear_lateral,
            spec.marker_radius, w, h, 3,
        )  # fmt: skip
        cv2.fillConvexPoly(img, fixed, palette.body, cv2.LINE_AA, _SHIFT)
        for (cx, cy), rgb in zip(discs, palette.markers[team], strict=True):
            _blend_disc(img, cx, cy, spec.marker_radius, rgb[0], rgb[1], rgb[2])
        boxes.append(box)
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
            xs, ys = (beam[0][0], beam[1][0]), (beam[0][1], beam[1][1])
            boxes.append(_box(xs, ys, w, h, _BEAM_WIDTH + 3))
    return boxes


_rectangle_corners = njit(cache=True, nogil=True)(rectangle_corners)


@njit(cache=True, nogil=True)
def _robot_geometry(x, y, th, hl, hw, ahead, front, rear, front_lat, rear_lat, r, w, h, margin):  # noqa: E501  # pragma: no cover
    """A robot's body corners in OpenCV's fixed point (``(4, 2)`` int32, as :func:`_fixed`),
    its markers' centres snapped to 1/16 px (as :func:`_disc`), and the pixel box that
    holds them all (as :func:`_box`)."""
    c, s = math.cos(th), math.sin(th)
    fixed = np.empty((4, 2), np.int32)
    lo_x = lo_y = math.inf
    hi_x = hi_y = -math.inf
    for k, (px, py) in enumerate(_rectangle_corners(x, y, th, hl, hw, ahead)):
        fixed[k, 0] = np.int32(np.rint((px - 0.5) * _SCALE))
        fixed[k, 1] = np.int32(np.rint((py - 0.5) * _SCALE))
        lo_x, hi_x, lo_y, hi_y = min(lo_x, px), max(hi_x, px), min(lo_y, py), max(hi_y, py)
    # each marker its distance ahead (behind) and to the right of the axle
    fx, fy = x + front * c - front_lat * s, y + front * s + front_lat * c
    bx, by = x - rear * c - rear_lat * s, y - rear * s + rear_lat * c
    lo_x, hi_x = min(lo_x, fx - r, bx - r), max(hi_x, fx + r, bx + r)
    lo_y, hi_y = min(lo_y, fy - r, by - r), max(hi_y, fy + r, by + r)
    discs = (
        (np.rint(fx * _SCALE) / _SCALE, np.rint(fy * _SCALE) / _SCALE),
        (np.rint(bx * _SCALE) / _SCALE, np.rint(by * _SCALE) / _SCALE),
    )
    box = (
        min(max(math.floor(lo_x) - margin, 0), w),
        min(max(math.floor(lo_y) - margin, 0), h),
        min(max(math.ceil(hi_x) + margin + 1, 0), w),
        min(max(math.ceil(hi_y) + margin + 1, 0), h),
    )
    return fixed, discs, box


def _box(xs, ys, w: int, h: int, margin: int) -> tuple[int, int, int, int]:
    """The pixel box around points ``xs, ys`` grown by ``margin`` px, inside the image."""
    return (
        min(max(math.floor(min(xs)) - margin, 0), w),
        min(max(math.floor(min(ys)) - margin, 0), h),
        min(max(math.ceil(max(xs)) + margin + 1, 0), w),
        min(max(math.ceil(max(ys)) + margin + 1, 0), h),
    )


def _camera_effects(
    img: np.ndarray,
    world: World,
    noise: float,
    lighting: float,
    seed: int | None,
    lighting_seed: int | None = None,
) -> np.ndarray:
    """Lighting gradient and pixel noise, drawn from ``seed`` (the gradient from
    ``lighting_seed`` where given)."""
    if noise > 0 or lighting > 0:
        seed = int(round(world.time * 1000)) if seed is None else int(seed)
        out = img.astype(np.float32)
        if lighting > 0:
            rng = np.random.default_rng(seed if lighting_seed is None else int(lighting_seed))
            out *= cv2.merge([1.0 + lighting * _gradient(world.size, rng)] * 3)
        if noise > 0:
            # OpenCV's generator, seeded per frame: 4x faster than numpy's normal here
            cv2.setRNGSeed(seed)
            grain = np.empty_like(out)
            cv2.randn(grain, (0.0, 0.0, 0.0), (float(noise),) * 3)
            out += grain
        img = np.clip(out + 0.5, 0, 255).astype(np.uint8)
    return img


def _check_effects(noise: float, lighting: float) -> None:
    if noise < 0 or lighting < 0 or not (math.isfinite(noise) and math.isfinite(lighting)):
        raise ValueError(f"noise and lighting must be finite and >= 0, got {noise}, {lighting}")


class Camera:
    """Successive frames of one world, each equal to :func:`render`'s, drawn faster: the
    static layer (background, obstacles) is restored only where the previous frame drew
    robots or a beam, and those are drawn anew.

    ``frame()`` returns the camera's own buffer, overwritten by the next call (copy it to
    keep it); ``changed`` lists the boxes ``(x0, y0, x1, y1)`` where it may differ from the
    previous frame. Noise and lighting touch every pixel: such frames are drawn whole.
    """

    def __init__(
        self,
        world: World,
        palette: Palette | None = None,
        style: str = "course",
        sprites: str | Path | Sprites | None = None,
        player: str = "A",
    ):
        self.world = world
        self.palette = palette or Palette()
        self.sprites = _sprites(world, self.palette, style, sprites)
        self.player = player
        self._buffer: np.ndarray | None = None
        self._static: np.ndarray | None = None
        self._sim: np.ndarray | None = None  # composed frames: the simulator's row order
        self._drawn: list[tuple] = []
        self.changed: list[tuple] = []

    def frame(
        self,
        noise: float = 0.0,
        lighting: float = 0.0,
        seed: int | None = None,
        lighting_seed: int | None = None,
    ) -> np.ndarray:
        """The current frame (see :func:`render` for ``noise``, ``lighting``, ``seed``,
        ``lighting_seed``)."""
        _check_effects(noise, lighting)
        if self.sprites is not None:
            return self._composed(noise, lighting, seed, lighting_seed)
        if self._static is None:  # a world's obstacles never move: looked up once
            self._static = _static_layer(self.world, self.palette)
        static = self._static
        if self._buffer is None or self._buffer.shape != static.shape:
            self._buffer = static.copy()
            self._drawn = []
            previous = [(0, 0, static.shape[1], static.shape[0])]
        else:
            previous = self._drawn
            for x0, y0, x1, y1 in previous:
                self._buffer[y0:y1, x0:x1] = static[y0:y1, x0:x1]
        self._drawn = _draw_moving(self._buffer, self.world, self.palette)
        self.changed = previous + self._drawn
        if noise > 0 or lighting > 0:
            h, w = static.shape[:2]
            self.changed = [(0, 0, w, h)]
            effects = (noise, lighting, seed, lighting_seed)
            return _camera_effects(self._buffer.copy(), self.world, *effects)
        return self._buffer

    def _composed(
        self, noise: float, lighting: float, seed: int | None, lighting_seed: int | None
    ) -> np.ndarray:
        """A frame composed from sprites: the robots' windows restored from the static
        layer, the robots drawn again, and only those windows copied into the top-down
        buffer."""
        if self._sim is None:
            self._static = static_layer(self.world, self.sprites)
            self._sim = self._static.copy()
            self._buffer = np.ascontiguousarray(np.flipud(self._static))
            self._drawn = []
            previous = [(0, 0, self._sim.shape[1], self._sim.shape[0])]
        else:
            previous = self._drawn
            h = self._sim.shape[0]
            for x0, y0, x1, y1 in previous:
                self._sim[h - y1 : h - y0, x0:x1] = self._static[h - y1 : h - y0, x0:x1]
        self._drawn = draw_robots(self._sim, self.world, self.sprites, self.player)
        self.changed = previous + self._drawn
        h = self._sim.shape[0]
        for x0, y0, x1, y1 in self.changed:
            self._buffer[y0:y1, x0:x1] = self._sim[h - y1 : h - y0, x0:x1][::-1]
        if noise > 0 or lighting > 0:
            self.changed = [(0, 0, self._sim.shape[1], h)]
            effects = (noise, lighting, seed, lighting_seed)
            return _camera_effects(self._buffer.copy(), self.world, *effects)
        return self._buffer


__all__ = ["IMAGE_SUFFIXES", "MAX_PIXELS", "Camera", "load_png", "png_bytes", "render", "save_png"]
