"""What perception returns: the objects found, both robots' poses, obstacle circles and
free space. Plain frozen dataclasses and numpy arrays, so any package can consume them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numba import njit

KINDS = ("own_front", "own_rear", "enemy_front", "enemy_rear", "obstacle")


@dataclass(frozen=True)
class SceneObject:
    """One object in the frame: ``label`` (its id), ``centroid`` ``(x, y)`` px, ``area`` and
    ``radius`` of its fitted circle (px^2, px), ``mean_colour`` RGB of its core pixels under
    even light, ``colour`` (the palette name it matched) and ``kind`` (one of :data:`KINDS`).
    """

    label: int
    centroid: tuple[float, float]
    area: float
    radius: float
    mean_colour: tuple[float, float, float]
    colour: str
    kind: str


@dataclass(frozen=True, eq=False)
class Scene:
    """The result of :func:`vision.perceive` for one frame, from ``team``'s point of view.

    ``self_pose``/``enemy_pose`` are ``np.array([x, y, theta])`` or ``None``, and then
    ``self_reason``/``enemy_reason`` say why. ``obstacles`` is ``(N, 3)``: ``x, y, r``.
    ``gain`` is the fitted illumination (the per-channel gain field's coefficients that
    :class:`vision.Tracker` reuses between full looks); ``tracked`` whether the scene came
    from following the markers rather than a full look; ``stats`` extra counts
    (``regions``, ``general_path``).
    """

    team: str
    size: tuple[int, int]
    objects: tuple[SceneObject, ...]
    obstacles: np.ndarray
    self_pose: np.ndarray | None
    enemy_pose: np.ndarray | None
    self_reason: str = ""
    enemy_reason: str = ""
    stats: dict = field(default_factory=dict)
    gain: tuple[float, ...] = ()
    tracked: bool = False
    #: what makes the frame unlike the camera's, in words (``perception.frame_warnings``)
    warnings: tuple[str, ...] = ()

    @cached_property
    def free_mask(self) -> np.ndarray:
        """``(H, W)`` bool: True where a pixel's centre lies outside every obstacle circle."""
        w, h = self.size
        return free_mask(w, h, np.ascontiguousarray(self.obstacles, dtype=float))

    def is_free(self, x: float, y: float) -> bool:
        """Whether the pixel holding point ``(x, y)`` is free of obstacles (False outside)."""
        w, h = self.size
        if not (0 <= x < w and 0 <= y < h):
            return False
        return bool(self.free_mask[int(math.floor(y)), int(math.floor(x))])

    def report(self, queries: list[tuple[float, float]] = ()) -> str:
        """The course report's printout: objects, positions, free-space queries."""
        lines = [f"found {len(self.objects)} objects"]
        code = {k: i + 1 for i, k in enumerate(KINDS)}
        for o in self.objects:
            lines.append(
                f"id: x,y,label: {code[o.kind]}: {o.centroid[0]:.3f} "
                f"{o.centroid[1]:.3f} {o.label}  ({o.kind}, {o.colour}, "
                f"r={o.radius:.2f})"
            )
        for name, pose, why in (
            ("self", self.self_pose, self.self_reason),
            ("enemy", self.enemy_pose, self.enemy_reason),
        ):
            if pose is None:
                lines.append(f"{name}_position: not seen ({why})")
            else:
                lines.append(f"{name}_position: {pose[0]:.3f}, {pose[1]:.3f}, {pose[2]:.6f},")
        for x, y in queries:
            lines.append(f"is {x:g}, {y:g} free? {int(self.is_free(x, y))}")
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)


@njit(cache=True, nogil=True)
def free_mask(w, h, obstacles):  # pragma: no cover - compiled
    """``(h, w)`` bool: True where a pixel's centre lies outside every disc ``x, y, r``
    (pixel ``(i, j)`` has its centre at ``(i + 1/2, j + 1/2)``)."""
    free = np.ones((h, w), np.bool_)
    for k in range(obstacles.shape[0]):
        x, y, r = obstacles[k, 0], obstacles[k, 1], obstacles[k, 2]
        for j in range(max(int(y - r) - 1, 0), min(int(y + r) + 2, h)):
            dy = j + 0.5 - y
            for i in range(max(int(x - r) - 1, 0), min(int(x + r) + 2, w)):
                dx = i + 0.5 - x
                if dx * dx + dy * dy < r * r:
                    free[j, i] = False
    return free
