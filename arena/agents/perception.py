"""How a team sees the arena each tick, by name: ``vision`` (from the camera frame) or
``truth`` (the world's own state, for ablation), and your own (``register(name, factory)``).

A :class:`Perception` turns what the match offers (the world, and the scene vision found in
this tick's frame) into the team's :class:`~arena.agents.tactic.Observation`. One that
``sees_frame`` makes the match render and read the camera frame; when no team does, no
frame is read.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from arena_planners.arena.agents.tactic import Observation
from arena_planners.core.geometry import disc_free_mask
from arena_planners.core.registry import Registry


class Perception(ABC):
    """Base class: :meth:`observe` every tick."""

    name = "perception"
    #: whether it reads the camera frame (through the match's shared vision scene)
    sees_frame = False

    @abstractmethod
    def observe(self, robot: str, world, scene, bounds) -> Observation:
        """What robot ``robot`` (``A`` or ``B``) knows this tick; ``scene`` is vision's, seen
        from robot A (``None`` when no team sees the frame); ``bounds`` the rectangle the
        team plans in."""


class Truth(Perception):
    """The world's own poses, markers and obstacles, and a free-space mask drawn from them."""

    name = "truth"

    def __init__(self) -> None:
        self._free: np.ndarray | None = None

    def observe(self, robot: str, world, scene, bounds) -> Observation:
        other = "B" if robot == "A" else "A"
        if self._free is None:  # the obstacles stand still: one mask a match
            self._free = disc_free_mask(*world.size, world.obstacles)
        front, rear = world.specs[other].marker_points(world.pose(other))
        return Observation(
            world.pose(robot),
            world.pose(other),
            (tuple(front), tuple(rear)),
            world.obstacles,
            self._free,
            bounds,
            world.time,
        )


class Vision(Perception):
    """What vision found in the camera frame (robot B's view swaps own and enemy)."""

    name = "vision"
    sees_frame = True

    def observe(self, robot: str, world, scene, bounds) -> Observation:
        mine = robot == "A"
        own, enemy = (
            (scene.self_pose, scene.enemy_pose) if mine else (scene.enemy_pose, scene.self_pose)
        )
        side = "enemy" if mine else "own"
        markers = tuple(o.centroid for o in scene.objects if o.kind.startswith(side))
        return Observation(
            own, enemy, markers, scene.obstacles, scene.free_mask, bounds, world.time
        )


PERCEPTIONS: Registry[Perception] = Registry("perception")
PERCEPTIONS.register("vision", Vision)
PERCEPTIONS.register("truth", Truth)

#: the registry's verbs: ``register(name, factory)``, ``available()``, ``parameters(name)``
#: and ``make(name, **params)``
register, available = PERCEPTIONS.register, PERCEPTIONS.available
parameters, make = PERCEPTIONS.parameters, PERCEPTIONS.make


def sees_frame(name: str) -> bool:
    """Whether the perception registered as ``name`` reads the camera frame."""
    return bool(getattr(PERCEPTIONS.factory(name), "sees_frame", False))
