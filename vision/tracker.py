"""``Tracker``: perception over a video, following the markers between full looks.

Obstacles do not move, and a robot's markers move a few pixels a frame (at most ~5.5 px at
the course's top speeds and 30 Hz). So after one full :func:`~vision.perceive`, a frame
needs only its four markers looked at again: the whole-disc fit runs seeded where each was
(its coarse pass reaches 6 px beyond the disc), the obstacles and the illumination are
kept. A full look comes back every ``refresh`` frames (to see what changed elsewhere, a
robot coming into view) and at once whenever a marker is not found again as the same
whole disc (cut by the image edge, partly hidden, merged with a neighbour, moved too far).
What the fit finds is what the full look would: the same kernel on the same pixels.
"""

from __future__ import annotations

import math

import numpy as np

from vision.discs import refit_discs
from vision.palette import Palette
from vision.perception import (
    _DEFAULT_PALETTE,
    _MIX_RESIDUAL,
    _RING_BODY,
    _check,
    _classes,
    _pose,
    perceive,
)
from vision.scene import Scene, SceneObject

#: px a marker may move between frames and still be followed
_REACH = 8.0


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
        _check(np.zeros((8, 8, 3), np.uint8), team, self.palette, marker_offsets)
        self._classes = _classes(self.palette, team)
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
        """``last`` with its markers fitted again where they were; ``None`` when a full
        look is needed."""
        _check(frame, self.team, self.palette, self.marker_offsets)
        classes = self._classes
        markers = [o for o in last.objects if o.kind != "obstacle"]
        if len(markers) != 4:
            return None  # a robot not fully seen last time: look at everything
        seeds = np.array([(*o.centroid, o.radius, classes.names.index(o.colour)) for o in markers])
        coef = np.asarray(last.stats["gain"], dtype=float)
        rows = refit_discs(frame, coef, classes.rgb64, seeds, _MIX_RESIDUAL, _RING_BODY)
        found = []
        for o, row in zip(markers, rows.tolist(), strict=True):
            x, y, area, roundness, hidden, support, marker, cut = row[:8]
            r = math.sqrt(area / math.pi) if area > 0 else 0.0
            whole = (
                marker
                and not cut
                and hidden <= 0.01 * support
                and roundness < 1.03
                and abs(r - o.radius) < 1.0
                and math.hypot(x - o.centroid[0], y - o.centroid[1]) < _REACH
            )
            if not whole:
                return None
            found.append(SceneObject(0, (x, y), area, r, tuple(row[8:11]), o.colour, o.kind))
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
