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

import dataclasses
import math

import numpy as np
from numba import njit

from arena_planners.vision.discs import (
    FIT_AREA,
    FIT_BLUE,
    FIT_CUT,
    FIT_GREEN,
    FIT_HIDDEN,
    FIT_MARKER,
    FIT_RED,
    FIT_ROUND,
    FIT_SUPPORT,
    FIT_X,
    FIT_Y,
    is_whole_disc,
    refit_discs,
)
from arena_planners.vision.palette import Palette
from arena_planners.vision.perception import (
    _DEFAULT_PALETTE,
    _RING_BODY,
    _axle_pose,
    _check_frame,
    _classes,
    marker_layouts,
    mix_residual,
    perceive,
)
from arena_planners.vision.scene import KINDS, Scene, SceneObject

#: px a marker may move between frames and still be followed
_REACH = 8.0


class Tracker:
    """Perceive successive frames of one camera from ``team``'s point of view.

    ``track(frame)`` returns the :class:`~vision.Scene` that :func:`~vision.perceive` would
    (up to the illumination fit, refreshed on full looks only), faster; ``full_looks`` and
    ``frames`` count how often it looked at the whole frame. ``marker_offsets`` and
    ``specs`` (each team's robot, whose marker layout gives its pose) as :func:`perceive`
    takes them.
    """

    def __init__(
        self,
        team: str = "A",
        palette: Palette | None = None,
        marker_offsets: tuple[float, float] | None = None,
        refresh: int = 30,
        specs=None,
    ):
        if not (isinstance(refresh, int) and refresh >= 1):
            raise ValueError(f"refresh must be an integer >= 1 (frames), got {refresh!r}")
        self.team, self.palette = team, palette or _DEFAULT_PALETTE
        self.marker_offsets, self.refresh = marker_offsets, refresh
        self._layouts = marker_layouts(team, self.palette, marker_offsets, specs)
        enemy = next(t for t in self.palette.markers if t != team)
        #: each team's layout, as a full look takes them
        self._specs = {team: self._layouts["own"], enemy: self._layouts["enemy"]}
        self._classes = _classes(self.palette, team)
        self.frames = self.full_looks = 0
        self._last: Scene | None = None
        self._since = 0
        self._markers: list[int] | None = None  # where the last scene's markers are in it
        self._seeds = np.zeros((4, 4))  # and their x, y, r, class
        self._coef, self._resid = np.array([1.0, 0.0, 0.0]), mix_residual(0.0)
        self._pairs: dict[str, tuple[int, int]] = {}
        self._keys: list[tuple[float, float]] = []  # per side, its front and rear marker
        self._coef = np.zeros(3)

    def track(self, frame: np.ndarray) -> Scene:
        """The scene in ``frame``, the next frame of the video."""
        _check_frame(frame)
        self.frames += 1
        last = self._last
        scene = None
        if (
            self._markers is not None
            and self._since < self.refresh - 1
            and frame.shape[:2] == (last.size[1], last.size[0])
        ):
            scene = self._follow(frame, last)
        if scene is None:
            scene = perceive(frame, self.team, self.palette, specs=self._specs)
            self.full_looks += 1
            self._since = 0
            self._prepare(scene)
        else:
            self._since += 1
        self._last = scene
        return scene

    def _prepare(self, scene: Scene) -> None:
        """Note where a full look's markers are; following needs all four, one of each
        kind (else every frame is a full look until they are seen so)."""
        self._markers = [i for i, o in enumerate(scene.objects) if o.kind != "obstacle"]
        self._keys = [_key(o) for o in scene.objects]
        kinds = [scene.objects[i].kind for i in self._markers]
        if sorted(kinds) != sorted(KINDS[:4]):
            self._markers = None
            return
        names = self._classes.names
        for j, i in enumerate(self._markers):
            o = scene.objects[i]
            self._seeds[j] = (*o.centroid, o.radius, names.index(o.colour))
        self._pairs = _pairs(kinds)
        self._coef = np.asarray(scene.gain, dtype=float)
        self._resid = mix_residual(scene.stats.get("noise", 0.0))

    def _follow(self, frame: np.ndarray, last: Scene) -> Scene | None:
        """``last`` with its markers fitted again where they were; ``None`` when a full
        look is needed."""
        rgb = self._classes.rgb64
        # markers: on their robot's body (class 1), as the full look found them
        # markers: on their robot's body or in their dark rings: the ring of points tells
        rows = refit_discs(
            frame, self._coef, rgb, self._seeds, self._resid, _RING_BODY,
            self._classes.surfaces, -1,
        )  # fmt: skip
        if not _markers_whole_again(rows, self._seeds, _REACH):
            return None
        objects = list(last.objects)
        found = []
        for i, row in zip(self._markers, rows.tolist(), strict=True):
            o, area = objects[i], row[FIT_AREA]
            mean = (row[FIT_RED], row[FIT_GREEN], row[FIT_BLUE])
            centre, r = (row[FIT_X], row[FIT_Y]), math.sqrt(area / math.pi)
            objects[i] = SceneObject(o.label, centre, area, r, mean, o.colour, o.kind)
            found.append(objects[i])
        keys = list(self._keys)  # the objects' order, (y, x) rounded as perceive's
        for i, f in zip(self._markers, found, strict=True):
            keys[i] = _key(f)
        if keys != sorted(keys):  # a marker overtook
            ordered = sorted(zip(keys, objects, strict=True), key=lambda ko: ko[0])
            keys = [k for k, _ in ordered]
            objects = [
                SceneObject(i, o.centroid, o.area, o.radius, o.mean_colour, o.colour, o.kind)
                for i, (_, o) in enumerate(ordered)
            ]
            old = [f.kind for f in found]
            self._markers = [i for i, o in enumerate(objects) if o.kind != "obstacle"]
            found = [objects[i] for i in self._markers]
            self._seeds[:] = self._seeds[[old.index(f.kind) for f in found]]  # same order
            self._pairs = _pairs([f.kind for f in found])
        self._keys = keys
        poses = {
            side: _axle_pose(
                found[f].centroid,
                found[r].centroid,
                self._layouts[side],
                "own robot" if side == "own" else "enemy robot",
            )
            for side, (f, r) in self._pairs.items()
        }
        scene = dataclasses.replace(
            last,
            objects=tuple(objects),
            self_pose=poses["own"][0],
            enemy_pose=poses["enemy"][0],
            self_reason=poses["own"][1],
            enemy_reason=poses["enemy"][1],
            tracked=True,
        )
        if "free_mask" in last.__dict__:  # the obstacles are the same: so is free space
            scene.__dict__["free_mask"] = last.__dict__["free_mask"]
        return scene


def _key(o: SceneObject) -> tuple[float, float]:
    """Where ``o`` goes in a scene's objects, as :func:`~vision.perceive` orders them."""
    return round(o.centroid[1], 3), round(o.centroid[0], 3)


def _pairs(kinds: list[str]) -> dict[str, tuple[int, int]]:
    """Per side, where its front and rear markers are in ``kinds``."""
    return {
        side: (kinds.index(f"{side}_front"), kinds.index(f"{side}_rear"))
        for side in ("own", "enemy")
    }


@njit(cache=True, nogil=True)
def _markers_whole_again(rows, seeds, reach):  # pragma: no cover - compiled
    """Whether every refitted disc is its marker again, whole (not cut by the image edge,
    not partly hidden, round), of the same size and no farther than ``reach`` px; if so the
    seeds move to where the discs are now."""
    for i in range(len(rows)):
        x, y, area = rows[i, FIT_X], rows[i, FIT_Y], rows[i, FIT_AREA]
        r = math.sqrt(area / math.pi) if area > 0 else 0.0
        whole = is_whole_disc(
            rows[i, FIT_CUT], rows[i, FIT_HIDDEN], rows[i, FIT_SUPPORT], rows[i, FIT_ROUND]
        )
        if not (
            rows[i, FIT_MARKER]
            and whole
            and abs(r - seeds[i, 2]) < 1.0
            and math.hypot(x - seeds[i, 0], y - seeds[i, 1]) < reach
        ):
            return False
    for i in range(len(rows)):
        seeds[i, 0], seeds[i, 1] = rows[i, FIT_X], rows[i, FIT_Y]
        seeds[i, 2] = math.sqrt(rows[i, FIT_AREA] / math.pi)
    return True
