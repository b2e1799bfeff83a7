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
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

#: the course's sprite centre behind the axle, px, and its turn constant
SPRITE_BEHIND, HALF_TURN = 37.0, 3.14159 / 2
LASER_RGB = (0, 255, 0)

_FILES = ("background", "robot_A", "robot_B")


@dataclass(frozen=True)
class Sprites:
    """The course's images, RGB ``uint8``, rows as the simulator keeps them (bottom-up)."""

    background: np.ndarray
    robots: dict[str, np.ndarray]
    obstacles: dict[str, np.ndarray]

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
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError(f"{path}: not a readable image")
    return np.ascontiguousarray(np.flipud(img[:, :, ::-1]))  # RGB, rows bottom-up


def compose(world, sprites: Sprites, player: str = "A") -> np.ndarray:
    """The frame the course simulator would show of ``world``: ``(H, W, 3)`` ``uint8`` RGB,
    top-down rows like every frame of the arena. ``player`` is the robot drawn last."""
    h, w = sprites.background.shape[:2]
    if (w, h) != tuple(world.size):
        raise ValueError(
            f"the sprites' background is {w}x{h}, the world {world.size[0]}x{world.size[1]}"
        )
    out = sprites.background.copy()
    for (x, y, _), colour in zip(world.obstacles, world.scenario.colours, strict=True):
        if colour not in sprites.obstacles:
            raise ValueError(
                f"no obstacle_{colour}.bmp among the sprites (have {sorted(sprites.obstacles)})"
            )
        img = sprites.obstacles[colour]
        _draw(img, 0.0, 0.5 * img.shape[1], 0.5 * img.shape[0], sprites.background,
              x - 0.5, h - 0.5 - y, out)  # fmt: skip
    other = "B" if player == "A" else "A"
    for team in (other, player):
        xs, ys, ths = _sim_pose(world.pose(team), h)
        img = sprites.robots[team]
        _draw(
            img,
            ths - HALF_TURN,
            0.5 * img.shape[1],
            0.5 * img.shape[0],
            sprites.background,
            xs - SPRITE_BEHIND * math.cos(ths),
            ys - SPRITE_BEHIND * math.sin(ths),
            out,
        )
    for team in (player, other):
        beam = world.beam(team)
        if beam is not None:
            laser = world.specs[team].laser_point(world.pose(team))
            xs, ys, _ = _sim_pose((*laser, 0.0), h)
            _, _, heading = _sim_pose(world.pose(team), h)
            stamp_laser(out, xs, ys, heading - world.servo_angle(team))
    return np.ascontiguousarray(np.flipud(out))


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


def _draw(a, theta, ia, ja, background, ib, jb, out) -> None:
    """Sprite ``a`` (rows bottom-up), its point ``(ia, ja)`` placed at ``(ib, jb)`` and
    turned by ``theta``, into ``out``; see the module's description for each step."""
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
        kernel[dj + 1][di + 1]
        * src[1 + dj : src.shape[0] - 1 + dj, 1 + di : src.shape[1] - 1 + di]
        for dj in (-1, 0, 1)
        for di in (-1, 0, 1)
    )
    smoothed = region[inner]
    smoothed[grown[inner]] = (blur[grown[inner]] // 16).astype(np.uint8)
