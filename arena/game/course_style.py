"""The course's look, drawn from its measured geometry: our own sprite images, no course files.

:func:`course_sprites` paints the images the course simulator composes its frames from, to
the figures measured on the course's own sprites and frames, and :mod:`arena.game.sprites`
composes them exactly as the simulator does; ``render(world)`` draws this style by default.

- the background: the course arena's grey-green (about RGB 201, 213, 211), shaded a little
  darker towards the right and the bottom-right corner, with pixel noise of std 2.8;
- a robot: a light plate (RGB about 186, 196, 197) from 26.5 px ahead of the axle to 100.5 px
  behind it and 66 px wide, lightly shaded; each marker a disc of its colour inside a dark
  ring (RGB about 46, 46, 48) on the plate; black wheels (8 x 22 px) either side of the axle;
- obstacles: discs of the palette's colours, of the scenario's radii (the course's own: black
  39.6, the others about 35.5).

Pixel ``k`` of a sprite is sampled at its index ``k``: a shape centred ``(l, f)`` from the
sprite's centre (``l`` to the robot's right, ``f`` forward) is painted at index
``(w / 2 + l, h / 2 + f)``, rows bottom-up as the simulator keeps them.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from arena_planners.arena.game.robot import RobotSpec, course_robots
from arena_planners.arena.game.sprites import SPRITE_BEHIND, Sprites
from arena_planners.core.defaults import IMAGE_SIZE
from arena_planners.vision.palette import Palette

#: the course's figures, px and RGB (measured on its sprites)
PLATE_RGB, RING_RGB, WHEEL_RGB = (186, 196, 197), (46, 46, 48), (24, 22, 21)
PLATE_AHEAD, PLATE_BEHIND, PLATE_WIDTH = 26.5, 100.5, 66.0
WHEEL_SIZE, WHEEL_SIDE = (8.0, 22.0), 37.0
BACKGROUND_NOISE = 2.8


def course_sprites(
    specs: dict[str, RobotSpec] | None = None,
    palette: Palette | None = None,
    obstacle_radii: dict[str, float] | None = None,
    size: tuple[int, int] = IMAGE_SIZE,
) -> Sprites:
    """The course-style images for robots of ``specs`` (default: the course's two) in
    ``palette``'s colours, an obstacle image per colour (of ``obstacle_radii``, default
    black 39.6 and 35.5 the others), and the background of an image of ``size``."""
    specs = specs or course_robots()
    palette = palette or Palette()
    radii = obstacle_radii or {c: (39.6 if c == "black" else 35.5) for c in palette.obstacles}
    key = (
        tuple(sorted(specs.items())),
        palette.background,
        tuple(sorted((t, tuple(map(tuple, m))) for t, m in palette.markers.items())),
        tuple(sorted(palette.obstacles.items())),
        tuple(sorted(radii.items())),
        tuple(size),
    )
    if key not in _CACHE:
        robots = {
            t: robot_sprite(specs[t], palette.markers[t], palette.plate, palette.ring)
            for t in ("A", "B")
        }
        obstacles = {
            c: _obstacle(palette.obstacle(c), r, palette.background) for c, r in radii.items()
        }
        background = palette.background

        def make(colour: str, r: float) -> np.ndarray:
            return _obstacle(palette.obstacle(colour), round(float(r), 6), background)

        _CACHE[key] = Sprites(background_image(size, background), robots, obstacles, make)
    return _CACHE[key]


_CACHE: dict[tuple, Sprites] = {}


@lru_cache(maxsize=256)
def _obstacle(rgb, r: float, background) -> np.ndarray:
    img = obstacle_sprite(rgb, r, background)
    img.setflags(write=False)
    return img


def background_image(size: tuple[int, int], rgb: tuple[int, int, int]) -> np.ndarray:
    """The arena's background (rows bottom-up): ``rgb`` shaded to about 0.975 of it on the
    right and 0.94 in the bottom-right corner, with fixed pixel noise."""
    w, h = size
    ys, xs = np.mgrid[0:h, 0:w]
    u, v = xs / max(w - 1, 1), 1.0 - ys / max(h - 1, 1)  # v: 0 at the top row, 1 at the bottom
    shade = 1.0 - 0.025 * u - 0.035 * (u * v) ** 2
    rng = np.random.default_rng(472)  # the same background every time
    noise = rng.normal(0.0, BACKGROUND_NOISE, (h, w, 1))
    img = np.asarray(rgb, dtype=float) * shade[..., None] + noise
    return np.clip(np.rint(img), 1, 255).astype(np.uint8)


def _coverage(d: np.ndarray, r: float) -> np.ndarray:
    return np.clip(r + 0.5 - d, 0.0, 1.0)[..., None]


def robot_sprite(
    spec: RobotSpec,
    markers: tuple[tuple[int, ...], tuple[int, ...]],
    plate_rgb: tuple[int, int, int] = PLATE_RGB,
    ring_rgb: tuple[int, int, int] = RING_RGB,
) -> np.ndarray:
    """One robot's sprite (rows bottom-up, pure black where transparent): its plate, its
    markers in their rings, its wheels, placed for a sprite centre ``SPRITE_BEHIND`` px
    behind the axle."""
    # as small as holds the robot (the compositing's cost grows with the sprite's size),
    # its centre at (w / 2, h / 2) as the simulator places it
    ring = max(spec.ring_radius, spec.marker_radius)
    lateral = max(PLATE_WIDTH / 2, WHEEL_SIDE + WHEEL_SIZE[0] / 2, ring)
    sideways = max(abs(spec.marker_front_lateral), abs(spec.marker_rear_lateral))
    lateral = max(lateral, ring + sideways)
    ahead = max(PLATE_AHEAD, spec.marker_front + ring, WHEEL_SIZE[1] / 2) + SPRITE_BEHIND
    behind = max(PLATE_BEHIND, spec.marker_rear + ring) - SPRITE_BEHIND
    w = 2 * int(math.ceil(lateral + 3))
    h = 2 * int(math.ceil(max(ahead, behind) + 3))
    jj, ii = np.mgrid[0:h, 0:w].astype(float)
    lat, fwd = ii - w / 2, jj - h / 2 - SPRITE_BEHIND  # from the axle
    img = np.zeros((h, w, 3))
    plate = (np.abs(lat) <= PLATE_WIDTH / 2) & (fwd <= PLATE_AHEAD) & (fwd >= -PLATE_BEHIND)
    shade = 1.0 + 0.04 * (lat / PLATE_WIDTH) - 0.03 * (fwd / (PLATE_AHEAD + PLATE_BEHIND))
    img[plate] = (np.asarray(plate_rgb, float) * shade[..., None])[plate]
    inside = plate.copy()
    wl, wf = WHEEL_SIZE[0] / 2, WHEEL_SIZE[1] / 2
    for side in (-1, 1):
        wheel = (np.abs(lat - side * WHEEL_SIDE) <= wl) & (np.abs(fwd) <= wf)
        img[wheel] = WHEEL_RGB
        inside |= wheel
    places = (
        (spec.marker_front, spec.marker_front_lateral, markers[0]),
        (-spec.marker_rear, spec.marker_rear_lateral, markers[1]),
    )
    for f_off, l_off, colour in places:
        d = np.hypot(lat - l_off, fwd - f_off)
        if spec.ring_radius > 0:
            ring = _coverage(d, spec.ring_radius)
            img = img * (1 - ring) + np.asarray(ring_rgb, float) * ring
            inside |= d <= spec.ring_radius + 0.5
        disc = _coverage(d, spec.marker_radius)
        img = img * (1 - disc) + np.asarray(colour, float) * disc
        inside |= d <= spec.marker_radius + 0.5
    out = np.clip(np.rint(img), 1, 255).astype(np.uint8)
    out[~inside] = 0  # transparent
    return out


def obstacle_sprite(rgb, r: float, background=None) -> np.ndarray:
    """An obstacle's sprite: a disc of ``rgb`` and radius ``r`` (pixels more than half
    covered), pure black (transparent) beyond. Its edge is left hard: the compositing's
    outline smoothing blends it with whatever lies under it, so that discs drawn over one
    another meet without a halo."""
    n = int(math.ceil(2 * r)) + 4
    jj, ii = np.mgrid[0:n, 0:n].astype(float)
    d = np.hypot(ii - n / 2, jj - n / 2)
    out = np.zeros((n, n, 3), np.uint8)
    out[d <= r] = np.clip(np.asarray(rgb), 1, 255)
    return out
