"""Frames composed the way the course simulator composes them, from the course's own files.

A course user has the simulator's image files: ``background.bmp`` (the arena), ``robot_A.bmp``
and ``robot_B.bmp`` (the robots, picture-top forward), ``obstacle_<colour>.bmp`` (the
obstacles). :func:`compose` places them as the simulator does, so that the frames are the
simulator's own, pixel for pixel:

- the simulator keeps image rows bottom-up: in its numbers y points up and pixel centres
  sit at whole numbers (:mod:`arena.course_frame`), and so does the composition here;
- a sprite's centre (half its width and height) goes to the obstacle's centre, or 37 px
  behind a robot's axle, and a robot's sprite is turned by ``theta - 3.14159 / 2`` (the
  course's constant, not pi): its picture-top faces the robot's heading;
- every destination pixel samples the turned sprite bilinearly, the four neighbours taken
  at the integer part (C's truncation, towards zero) of the sprite coordinates, the result
  truncated to a byte; a neighbour that is pure black is transparent and takes the
  *background image's* pixel there, and a pixel whose four neighbours are all black is
  left as it was;
- the pixels on the sprite's outline (drawn, with an undrawn 8-neighbour), grown by a plus
  of one pixel, are then smoothed with ``[1 2 1; 2 4 2; 1 2 1] / 16`` (integer division);
- obstacles first, then the opponent, then the player's robot, then each laser beam drawn
  as 3 x 3 squares of pure green, one per pixel along the beam from the laser point until
  it is 3 px from the image's border, over everything.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numba import njit

from arena_planners.arena.game.images import read_rgb

#: the course's sprite centre behind the axle, px, and its turn constant
SPRITE_BEHIND, HALF_TURN = 37.0, 3.14159 / 2
LASER_RGB = (0, 255, 0)

_FILES = ("background", "robot_A", "robot_B")
#: px of transparent black a robot's sprite keeps round what it draws, cut down
_CROP_MARGIN = 4


@dataclass(frozen=True)
class Sprites:
    """The course's images, RGB ``uint8``, rows as the simulator keeps them (bottom-up).

    ``obstacles`` maps a colour to its image; ``make_obstacle(colour, r)``, when given,
    paints one for each radius instead (the course style's own images).
    """

    background: np.ndarray
    robots: dict[str, np.ndarray]
    obstacles: dict[str, np.ndarray]
    make_obstacle: Callable[[str, float], np.ndarray] | None = None

    def obstacle_image(self, colour: str, r: float) -> np.ndarray:
        """The image an obstacle of ``colour`` and radius ``r`` is drawn from."""
        if self.make_obstacle is not None:
            return self.make_obstacle(colour, r)
        if colour not in self.obstacles:
            raise ValueError(
                f"no obstacle_{colour}.bmp among the sprites (have {sorted(self.obstacles)})"
            )
        return self.obstacles[colour]

    @classmethod
    def load(cls, folder: str | Path) -> Sprites:
        """Read a folder holding ``background.bmp``, ``robot_A.bmp``, ``robot_B.bmp`` and
        any ``obstacle_<colour>.bmp``; a missing or unreadable file is an error naming it."""
        folder = Path(folder)
        if not folder.is_dir():
            raise ValueError(f"{folder}: no such folder of course sprite files")
        images = {name: _read(folder / f"{name}.bmp") for name in _FILES}
        obstacles = {
            p.stem.removeprefix("obstacle_"): _read(p)
            for p in sorted(folder.glob("obstacle_*.bmp"))
        }
        if not obstacles:
            raise ValueError(f"{folder}: no obstacle_<colour>.bmp files")
        return cls(
            images["background"],
            {"A": images["robot_A"], "B": images["robot_B"]},
            obstacles,
        )

    def robot_crop(self, team: str) -> tuple[np.ndarray, float, float]:
        """``team``'s sprite cut down to what it draws with :data:`_CROP_MARGIN` px of
        transparent black round it, and where the sprite's centre lies in the cut: drawn
        from it, every frame is the same, pixel for pixel (a pixel whose samples are all
        black is not drawn, and the outline's band lies well inside the cut), at half the
        work (the course's own sprites are mostly transparent margin)."""
        crops = self.__dict__.setdefault("_crops", {})  # (a frozen dataclass's own cache)
        if team not in crops:
            img = self.robots[team]
            h, w = img.shape[:2]
            rows, cols = np.nonzero(img.any(axis=2))
            if len(rows) == 0:
                crops[team] = (img, 0.5 * w, 0.5 * h)
            else:
                j0, i0 = max(rows.min() - _CROP_MARGIN, 0), max(cols.min() - _CROP_MARGIN, 0)
                j1 = min(rows.max() + _CROP_MARGIN + 1, h)
                i1 = min(cols.max() + _CROP_MARGIN + 1, w)
                cut = np.ascontiguousarray(img[j0:j1, i0:i1])
                crops[team] = (cut, 0.5 * w - i0, 0.5 * h - j0)
        return crops[team]

    def robot_prepared(self, team: str) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`robot_crop`'s sprite as the compositing kernel reads it
        (:func:`prepare`), made once."""
        prepared = self.__dict__.setdefault("_prepared", {})
        if team not in prepared:
            prepared[team] = prepare(self.robot_crop(team)[0])
        return prepared[team]

    def save(self, folder: str | Path) -> None:
        """Write the images as the course's BMP files into ``folder``."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        named = {"background": self.background, "robot_A": self.robots["A"]}
        named["robot_B"] = self.robots["B"]
        named |= {f"obstacle_{c}": img for c, img in self.obstacles.items()}
        for name, img in named.items():
            cv2.imwrite(str(folder / f"{name}.bmp"), np.flipud(img)[:, :, ::-1])


def _read(path: Path) -> np.ndarray:
    if not path.is_file():
        raise ValueError(f"{path}: missing (a course sprite folder has {', '.join(_FILES)})")
    return np.ascontiguousarray(np.flipud(read_rgb(path)))  # RGB, rows bottom-up


def compose(world, sprites: Sprites, player: str = "A") -> np.ndarray:
    """The frame the course simulator would show of ``world``: ``(H, W, 3)`` ``uint8`` RGB,
    top-down rows like every frame of the arena. ``player`` is the robot drawn last."""
    h, w = sprites.background.shape[:2]
    if (w, h) != tuple(world.size):
        raise ValueError(
            f"the sprites' background is {w}x{h}, the world {world.size[0]}x{world.size[1]}"
        )
    out = static_layer(world, sprites)
    draw_robots(out, world, sprites, player)
    return np.ascontiguousarray(np.flipud(out))


def static_layer(world, sprites: Sprites) -> np.ndarray:
    """The background with the obstacles on it (rows bottom-up): what never moves."""
    h = sprites.background.shape[0]
    out = sprites.background.copy()
    for (x, y, r), colour in zip(world.obstacles, world.scenario.colours, strict=True):
        img = sprites.obstacle_image(colour, float(r))
        _draw(img, 0.0, 0.5 * img.shape[1], 0.5 * img.shape[0], sprites.background,
              x - 0.5, h - 0.5 - y, out)  # fmt: skip
    return out


def draw_robots(out: np.ndarray, world, sprites: Sprites, player: str = "A") -> list[tuple]:
    """Draw both robots and any beam onto ``out`` (rows bottom-up); returns the boxes
    ``(x0, y0, x1, y1)`` of the *top-down* frame where pixels may have changed."""
    h = out.shape[0]
    boxes = []
    other = "B" if player == "A" else "A"
    for team in (other, player):
        xs, ys, ths = _sim_pose(world.pose(team), h)
        img, ia, ja = sprites.robot_crop(team)
        _draw(
            img,
            ths - HALF_TURN,
            ia,
            ja,
            sprites.background,
            xs - SPRITE_BEHIND * math.cos(ths),
            ys - SPRITE_BEHIND * math.sin(ths),
            out,
            boxes,
            sprites.robot_prepared(team),
        )
    for team in (player, other):
        beam = world.beam(team)
        if beam is not None:
            laser = world.specs[team].laser_point(world.pose(team))
            xs, ys, _ = _sim_pose((*laser, 0.0), h)
            _, _, heading = _sim_pose(world.pose(team), h)
            stamp_laser(out, xs, ys, heading - world.servo_angle(team))
            boxes = [(0, 0, out.shape[1], h)]  # a beam can cross the whole image
    return boxes


def _sim_pose(pose, h: int) -> tuple[float, float, float]:
    """A pose in the simulator's numbers (see :mod:`arena.course_frame`)."""
    return float(pose[0]) - 0.5, h - 0.5 - float(pose[1]), -float(pose[2])


def stamp_laser(img: np.ndarray, x0: float, y0: float, theta: float) -> None:
    """The simulator's beam (its numbers, rows bottom-up): 3 x 3 green squares at each
    pixel along the ray, until it comes within 3 px of the border."""
    h, w = img.shape[:2]
    c, s = math.cos(theta), math.sin(theta)
    for r in range(5000):
        i, j = int(x0 + r * c), int(y0 + r * s)  # C's truncation
        if i < 3 or i > w - 3 or j < 3 or j > h - 3:
            break
        i, j = min(max(i, 1), w - 2), min(max(j, 1), h - 2)
        img[j - 1 : j + 2, i - 1 : i + 2] = LASER_RGB


def _draw(
    a, theta, ia, ja, background, ib, jb, out, boxes: list | None = None, prepared=None
) -> None:
    """Sprite ``a`` (rows bottom-up), its point ``(ia, ja)`` placed at ``(ib, jb)`` and
    turned by ``theta``, into ``out`` (by the compiled :func:`_draw_kernel`). The window
    it may change is appended to ``boxes`` (top-down frame coordinates). ``prepared``:
    :func:`prepare`'s arrays of ``a``, when kept from an earlier frame."""
    h = out.shape[0]
    af, lit = prepare(a) if prepared is None else prepared
    c, s = math.cos(theta), math.sin(theta)
    window = _draw_kernel(af, lit, c, s, ia, ja, background, ib, jb, out)
    if boxes is not None and window[0] >= 0:
        imin, jmin, imax, jmax = window
        boxes.append((imin, h - 1 - jmax, imax + 1, h - jmin))


def prepare(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A sprite as the compositing kernel reads it: its values as floats (the same numbers:
    a byte's conversion, made once instead of at every sample) and which of its pixels are
    not pure black (transparent)."""
    return np.ascontiguousarray(a, dtype=np.float64), a.any(axis=2)


@njit(cache=True, nogil=True)
def _draw_kernel(a, lit, c, s, ia, ja, background, ib, jb, out):  # pragma: no cover - compiled
    """:func:`draw_reference` in loops, on :func:`prepare`'s arrays (``a`` as floats,
    ``lit`` its non-black pixels); returns the window ``(imin, jmin, imax, jmax)``
    (``imin = -1``: nothing in the image)."""
    ha, wa = a.shape[0], a.shape[1]
    h, w = out.shape[0], out.shape[1]
    gi_min = gj_min = 1.0e7
    gi_max = gj_max = -1.0e7
    for li, lj in (
        (-ia, -ja),
        (wa - 1.0 - ia, -ja),
        (-ia, ha - 1.0 - ja),
        (wa - 1.0 - ia, ha - 1.0 - ja),
    ):
        gi, gj = c * li - s * lj + ib, s * li + c * lj + jb
        gi_min, gi_max = min(gi_min, gi), max(gi_max, gi)
        gj_min, gj_max = min(gj_min, gj), max(gj_max, gj)
    imin, jmin = max(int(gi_min), 0), max(int(gj_min), 0)
    imax, jmax = min(int(gi_max + 1 - 1.0e-10), w - 1), min(int(gj_max + 1 - 1.0e-10), h - 1)
    if imax < imin or jmax < jmin:
        return -1, -1, -1, -1
    nj, ni = jmax - jmin + 1, imax - imin + 1
    drawn = np.zeros((nj, ni), np.bool_)
    for j in range(jmin, jmax + 1):
        for i in range(imin, imax + 1):
            ic, jc = i - ib, j - jb
            ip, jp = c * ic + s * jc + ia, -s * ic + c * jc + ja
            i1, j1 = int(ip), int(jp)  # truncation towards zero, as C's
            if not (0 <= i1 < wa - 1 and 0 <= j1 < ha - 1):
                continue
            s1, s2 = lit[j1, i1], lit[j1, i1 + 1]
            s3, s4 = lit[j1 + 1, i1], lit[j1 + 1, i1 + 1]
            if not (s1 or s2 or s3 or s4):
                continue
            fx, fy = ip - i1, jp - j1
            drawn[j - jmin, i - imin] = True
            if s1 and s2 and s3 and s4:  # inside the sprite: no transparent neighbour
                for k in range(3):
                    q1, q2 = a[j1, i1, k], a[j1, i1 + 1, k]
                    q3, q4 = a[j1 + 1, i1, k], a[j1 + 1, i1 + 1, k]
                    lo = q1 + (q2 - q1) * fx
                    hi = q3 + (q4 - q3) * fx
                    out[j, i, k] = np.uint8(int(lo + (hi - lo) * fy))
                continue
            for k in range(3):
                # a pure black neighbour is transparent: the background image's pixel there
                under = float(background[j, i, k])
                q1 = a[j1, i1, k] if s1 else under
                q2 = a[j1, i1 + 1, k] if s2 else under
                q3 = a[j1 + 1, i1, k] if s3 else under
                q4 = a[j1 + 1, i1 + 1, k] if s4 else under
                lo = q1 + (q2 - q1) * fx
                hi = q3 + (q4 - q3) * fx
                out[j, i, k] = np.uint8(int(lo + (hi - lo) * fy))
    if ni < 3 or nj < 3:
        return imin, jmin, imax, jmax
    edge = np.zeros((nj, ni), np.bool_)
    for y in range(1, nj - 1):
        for x in range(1, ni - 1):
            if drawn[y, x]:
                for dy in range(-1, 2):
                    for dx in range(-1, 2):
                        if not drawn[y + dy, x + dx]:
                            edge[y, x] = True
    grown = np.zeros((nj, ni), np.bool_)
    for y in range(1, nj - 1):
        for x in range(1, ni - 1):
            grown[y, x] = (
                edge[y, x] or edge[y, x + 1] or edge[y + 1, x] or edge[y, x - 1] or edge[y - 1, x]
            )
    blurred = np.empty((nj, ni, 3), np.uint8)  # (a weighted mean of bytes: a byte)
    for y in range(1, nj - 1):
        for x in range(1, ni - 1):
            if grown[y, x]:
                j, i = y + jmin, x + imin
                for k in range(3):
                    total = (
                        4 * int(out[j, i, k])
                        + 2
                        * (
                            int(out[j - 1, i, k])
                            + int(out[j + 1, i, k])
                            + int(out[j, i - 1, k])
                            + int(out[j, i + 1, k])
                        )
                        + int(out[j - 1, i - 1, k])
                        + int(out[j - 1, i + 1, k])
                        + int(out[j + 1, i - 1, k])
                        + int(out[j + 1, i + 1, k])
                    )
                    blurred[y, x, k] = np.uint8(total // 16)
    for y in range(1, nj - 1):
        for x in range(1, ni - 1):
            if grown[y, x]:
                for k in range(3):
                    out[y + jmin, x + imin, k] = blurred[y, x, k]
    return imin, jmin, imax, jmax


def draw_reference(a, theta, ia, ja, background, ib, jb, out) -> None:
    """:func:`_draw_kernel`'s plain twin, in array operations; see the module's
    description for each step."""
    ha, wa = a.shape[:2]
    h, w = out.shape[:2]
    c, s = math.cos(theta), math.sin(theta)
    # the window holding the turned sprite
    li = np.array([0.0 - ia, wa - 1.0 - ia, 0.0 - ia, wa - 1.0 - ia])
    lj = np.array([0.0 - ja, 0.0 - ja, ha - 1.0 - ja, ha - 1.0 - ja])
    gi, gj = c * li - s * lj + ib, s * li + c * lj + jb
    imin, jmin = int(gi.min()), int(gj.min())
    imax, jmax = int(gi.max() + 1 - 1.0e-10), int(gj.max() + 1 - 1.0e-10)
    imin, jmin, imax, jmax = max(imin, 0), max(jmin, 0), min(imax, w - 1), min(jmax, h - 1)
    if imax < imin or jmax < jmin:
        return
    jj, ii = np.mgrid[jmin : jmax + 1, imin : imax + 1]
    ic, jc = ii - ib, jj - jb
    i_l, j_l = c * ic + s * jc, -s * ic + c * jc
    ip, jp = i_l + ia, j_l + ja
    i1, j1 = np.trunc(ip).astype(np.int64), np.trunc(jp).astype(np.int64)
    inside = (i1 >= 0) & (i1 < wa - 1) & (j1 >= 0) & (j1 < ha - 1)
    i1c, j1c = np.clip(i1, 0, wa - 2), np.clip(j1, 0, ha - 2)
    p = [a[j1c + dj, i1c + di].astype(np.int64) for dj, di in ((0, 0), (0, 1), (1, 0), (1, 1))]
    drawn = inside & (sum(q.sum(axis=2) for q in p) > 0)
    under = background[jmin : jmax + 1, imin : imax + 1].astype(np.int64)
    p = [np.where((q.sum(axis=2) == 0)[..., None], under, q) for q in p]
    fx, fy = (ip - i1)[..., None], (jp - j1)[..., None]
    lo = p[0] + (p[1] - p[0]) * fx
    hi = p[2] + (p[3] - p[2]) * fx
    value = np.trunc(lo + (hi - lo) * fy).astype(np.uint8)
    region = out[jmin : jmax + 1, imin : imax + 1]
    region[drawn] = value[drawn]
    # the outline (a drawn pixel with an undrawn 8-neighbour), grown by a plus, is smoothed
    if imax - imin < 2 or jmax - jmin < 2:
        return
    inner = np.s_[1:-1, 1:-1]
    neighbours = [drawn[1 + dj : drawn.shape[0] - 1 + dj, 1 + di : drawn.shape[1] - 1 + di]
                  for dj in (-1, 0, 1) for di in (-1, 0, 1) if dj or di]  # fmt: skip
    edge = np.zeros_like(drawn)
    edge[inner] = drawn[inner] & ~np.logical_and.reduce(neighbours)
    grown = np.zeros_like(drawn)
    grown[inner] = (
        edge[1:-1, 1:-1] | edge[1:-1, 2:] | edge[2:, 1:-1] | edge[1:-1, :-2] | edge[:-2, 1:-1]
    )
    src = region.astype(np.int64)
    kernel = ((1, 2, 1), (2, 4, 2), (1, 2, 1))
    blur = sum(
        kernel[dj + 1][di + 1] * src[1 + dj : src.shape[0] - 1 + dj, 1 + di : src.shape[1] - 1 + di]
        for dj in (-1, 0, 1)
        for di in (-1, 0, 1)
    )
    smoothed = region[inner]
    smoothed[grown[inner]] = (blur[grown[inner]] // 16).astype(np.uint8)
