"""``Tracker``: perception over a video, following the markers between full looks.

Obstacles do not move, and a robot's markers move a few pixels a frame (at most ~6 px at
the course's speeds and 30 Hz). So after one full :func:`~vision.perceive`, a frame needs
only each robot's neighbourhood looked at again: the detection grid and the whole-disc fit
run in a window around where its markers were, the obstacles and the illumination are
kept. A full look comes back every ``refresh`` frames (to see what changed elsewhere, a
robot coming into view) and at once whenever a window does not show both of a robot's
markers as whole discs (one cut by the image edge, lost, or merged with a neighbour). What
the window finds is what the full look would: the same kernels on the same pixels.
"""

from __future__ import annotations

import math

import numpy as np

from vision.discs import whole_discs
from vision.grid import Grid
from vision.palette import Palette
from vision.perception import (
    _DEFAULT_PALETTE,
    _MIN_RADIUS,
    _MIX_RESIDUAL,
    _RING_BODY,
    SCALE,
    _check,
    _classes,
    _pose,
    perceive,
)
from vision.scene import Scene, SceneObject

#: px around a robot's markers a window reaches beyond their discs: a frame's motion plus
#: the ring that tells a marker from an obstacle
_REACH = 16


class Tracker:
    """Perceive successive frames of one camera from ``team``'s point of view.

    ``track(frame)`` returns the :class:`~vision.Scene` that :func:`~vision.perceive` would
    (up to the illumination fit, refreshed on full looks only), faster; ``full_looks`` and
    ``frames`` count how often it looked at the whole frame.
    """

    def __init__(
        self,
        team: str = "A",
        palette: Palette | None = None,
        marker_offsets: tuple[float, float] = (40.0, 40.0),
        refresh: int = 30,
    ):
        if not (isinstance(refresh, int) and refresh >= 1):
            raise ValueError(f"refresh must be an integer >= 1 (frames), got {refresh!r}")
        self.team, self.palette = team, palette or _DEFAULT_PALETTE
        self.marker_offsets, self.refresh = marker_offsets, refresh
        self.frames = self.full_looks = 0
        self._last: Scene | None = None
        self._since = 0

    def track(self, frame: np.ndarray) -> Scene:
        """The scene in ``frame``, the next frame of the video."""
        self.frames += 1
        last = self._last
        scene = None
        if (
            last is not None
            and self._since < self.refresh - 1
            and frame.shape[:2]
            == (
                last.size[1],
                last.size[0],
            )
        ):
            scene = self._follow(frame, last)
        if scene is None:
            scene = perceive(frame, self.team, self.palette, self.marker_offsets)
            self.full_looks += 1
            self._since = 0
        else:
            self._since += 1
        self._last = scene
        return scene

    def _follow(self, frame: np.ndarray, last: Scene) -> Scene | None:
        """``last`` with the markers found again near where they were; ``None`` when a
        full look is needed."""
        _check(frame, self.team, self.palette, self.marker_offsets)
        classes = _classes(self.palette, self.team)
        coef = np.asarray(last.stats["gain"], dtype=float)
        h, w = frame.shape[:2]
        markers = [o for o in last.objects if o.kind != "obstacle"]
        found: list[SceneObject] = []
        for side in ("own", "enemy"):
            old = [o for o in markers if o.kind.startswith(side)]
            if len(old) != 2:
                return None  # a robot not fully seen last time: look at everything
            xs = [o.centroid[0] for o in old]
            ys = [o.centroid[1] for o in old]
            reach = max(o.radius for o in old) + _REACH
            # the window, aligned to the detection grid's cells
            x0 = max(int(math.floor((min(xs) - reach) / SCALE)) * SCALE, 0)
            y0 = max(int(math.floor((min(ys) - reach) / SCALE)) * SCALE, 0)
            x1 = min(int(math.ceil((max(xs) + reach) / SCALE)) * SCALE, w)
            y1 = min(int(math.ceil((max(ys) + reach) / SCALE)) * SCALE, h)
            window = np.ascontiguousarray(frame[y0:y1, x0:x1])
            local = np.array([coef[0] + coef[1] * x0 + coef[2] * y0, coef[1], coef[2]])
            grid = Grid(
                window, local, classes.rgb64, classes.chroma_threshold, classes.dark_threshold
            )
            discs, _ = whole_discs(
                window, local, classes.rgb64, grid.count, grid.mean, grid.box, SCALE,
                _MIN_RADIUS, _RING_BODY, _MIX_RESIDUAL,
            )  # fmt: skip
            for o in old:
                match = _nearest_marker(discs, classes, o, x0, y0)
                if match is None:
                    return None
                found.append(match)
        obstacles = [o for o in last.objects if o.kind == "obstacle"]
        objects = sorted(
            obstacles + found, key=lambda o: (round(o.centroid[1], 3), round(o.centroid[0], 3))
        )
        objects = [
            SceneObject(i, o.centroid, o.area, o.radius, o.mean_colour, o.colour, o.kind)
            for i, o in enumerate(objects)
        ]
        self_pose, self_why = _pose(objects, "own", self.marker_offsets)
        enemy_pose, enemy_why = _pose(objects, "enemy", self.marker_offsets)
        scene = Scene(
            self.team,
            last.size,
            tuple(objects),
            last.obstacles,
            self_pose,
            enemy_pose,
            self_why,
            enemy_why,
            stats={**last.stats, "tracked": True},
        )
        if "free_mask" in last.__dict__:  # the obstacles are the same: so is free space
            scene.__dict__["free_mask"] = last.__dict__["free_mask"]
        return scene


def _nearest_marker(discs, classes, old: SceneObject, x0: int, y0: int) -> SceneObject | None:
    """Of the window's discs (window coordinates), the marker of ``old``'s colour nearest
    its last position, if it has moved less than a window's reach and kept its size."""
    best, best_d = None, float(_REACH)
    for _, c, x, y, r, marker, red, green, blue in discs.tolist():
        if not marker or classes.names[int(c)] != old.colour:
            continue
        if classes.roles.get(int(c)) != old.kind:
            continue
        d = math.hypot(x + x0 - old.centroid[0], y + y0 - old.centroid[1])
        if d < best_d and abs(r - old.radius) < 1.0:
            best, best_d = (x + x0, y + y0, r, (red, green, blue)), d
    if best is None:
        return None
    x, y, r, mean = best
    return SceneObject(0, (x, y), math.pi * r * r, r, mean, old.colour, old.kind)
