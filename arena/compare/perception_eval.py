"""Perception against the renderer's ground truth: which objects were identified, and how
far off the poses and circles are. Shared by the tests, the benchmark and the harness."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arena_planners.arena.game.world import World
from arena_planners.core.geometry import wrap_angle
from arena_planners.vision.scene import Scene


@dataclass(frozen=True)
class TrueObject:
    kind: str  # as seen by ``team``: own_front, own_rear, enemy_front, enemy_rear, obstacle
    x: float
    y: float
    r: float


def visible_fraction(obstacles: np.ndarray, i: int, samples: int = 400) -> float:
    """How much of obstacle ``i`` is not covered by the discs drawn after it."""
    x, y, r = obstacles[i]
    k = np.arange(samples) + 0.5
    rad, ang = r * np.sqrt(k / samples), k * math.pi * (3 - math.sqrt(5))  # sunflower
    px, py = x + rad * np.cos(ang), y + rad * np.sin(ang)
    hidden = np.zeros(samples, dtype=bool)
    for ox, oy, orad in obstacles[i + 1 :]:
        hidden |= (px - ox) ** 2 + (py - oy) ** 2 < orad**2
    return 1.0 - hidden.mean()


def ground_truth(world: World, team: str = "A", min_visible: float = 0.25) -> list[TrueObject]:
    """Every object the camera sees in ``world``, labelled from ``team``'s point of view;
    obstacles mostly hidden under discs drawn after them (less than ``min_visible`` of
    their area in view) are left out: no camera sees them."""
    out = []
    for t in ("A", "B"):
        side = "own" if t == team else "enemy"
        spec = world.specs[t]
        front, rear = spec.marker_points(world.pose(t))
        out.append(TrueObject(f"{side}_front", *front, spec.marker_radius))
        out.append(TrueObject(f"{side}_rear", *rear, spec.marker_radius))
    obs = world.obstacles
    out += [
        TrueObject("obstacle", float(x), float(y), float(r))
        for i, (x, y, r) in enumerate(obs)
        if visible_fraction(obs, i) >= min_visible
    ]
    return out


@dataclass(frozen=True)
class PerceptionError:
    """How one frame's perception compares with the truth."""

    objects: int  # true objects in the frame
    identified: int  # found at the right place (within the object's radius) with its kind
    spurious: int  # objects reported beyond the true ones (duplicates, wrong kinds too)
    self_position: float  # px, nan when not seen
    self_heading: float  # rad
    enemy_position: float
    enemy_heading: float
    centre_errors: tuple[float, ...]  # per matched obstacle, px
    radius_errors: tuple[float, ...]
    phantoms: int = 0  # objects whose centre lies on no true object: where there is none


def evaluate(scene: Scene, world: World, team: str = "A") -> PerceptionError:
    """Match the scene's objects to the truth (nearest, one to one, within the radius)."""
    truth = ground_truth(world, team)
    found = list(scene.objects)
    used: set[int] = set()
    identified, centres, radii = 0, [], []
    for t in truth:
        best, best_d = -1, math.inf
        for i, o in enumerate(found):
            d = math.dist((t.x, t.y), o.centroid)
            if i not in used and d < best_d:
                best, best_d = i, d
        if best >= 0 and best_d < t.r and found[best].kind == t.kind:
            used.add(best)
            identified += 1
            if t.kind == "obstacle":
                centres.append(best_d)
                radii.append(abs(found[best].radius - t.r))

    def pose_error(pose: np.ndarray | None, truth_team: str) -> tuple[float, float]:
        if pose is None:
            return math.nan, math.nan
        p = world.pose(truth_team)
        dth = wrap_angle(float(pose[2] - p[2]))
        return float(np.hypot(*(pose[:2] - p[:2]))), abs(dth)

    other = "B" if team == "A" else "A"
    sp, sh = pose_error(scene.self_pose, team)
    ep, eh = pose_error(scene.enemy_pose, other)
    return PerceptionError(
        len(truth),
        identified,
        len(found) - len(used),
        sp,
        sh,
        ep,
        eh,
        tuple(centres),
        tuple(radii),
        sum(_phantom(o.centroid, world) for o in found),
    )


def _phantom(centre: tuple[float, float], world: World) -> bool:
    """Whether ``centre`` lies on no obstacle (hidden ones too) and on no marker."""
    x, y = centre
    discs = [tuple(o) for o in world.obstacles]
    for t in ("A", "B"):
        spec = world.specs[t]
        discs += [(*m, spec.marker_radius + 2.0) for m in spec.marker_points(world.pose(t))]
    return all(math.hypot(x - ox, y - oy) >= r for ox, oy, r in discs)
