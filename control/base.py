"""What every controller is, and the registry that builds controllers by name.

A controller turns the robot's pose and a target into wheel speeds, one tick at a time:
``reset()`` forgets its state; ``command(pose, target, dt) -> (left, right)`` in px/s.
``target`` is ``(x, y)`` or ``(x, y, theta)``; controllers whose ``accepts_path`` is true
also take a ``(K, 2+)`` array of the path still to follow.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from arena_planners.core.registry import Registry


class Controller(ABC):
    """Base class: the constructor stores parameters, ``command`` does the work."""

    name = "controller"
    #: ``command`` takes the rest of the path as its target (see :class:`PathFollower`)
    accepts_path = False
    #: it has ``set_obstacles(obstacles)``, and a caller should tell it what it sees
    accepts_obstacles = False

    @abstractmethod
    def reset(self) -> None: ...

    @abstractmethod
    def command(self, pose: np.ndarray, target: np.ndarray, dt: float) -> tuple[float, float]: ...


CONTROLLERS: Registry[Controller] = Registry("controller")


#: the registry's verbs: ``register(name, factory)``, ``available()``, ``parameters(name)``
#: and ``make(name, **params)``
register, available = CONTROLLERS.register, CONTROLLERS.available
parameters, make = CONTROLLERS.parameters, CONTROLLERS.make


def as_target(target) -> np.ndarray:
    """A target as a float array ``(2,)``, ``(3,)`` or a path ``(K, 2+)``; clear errors."""
    t = np.asarray(target, dtype=float)
    if t.ndim == 1 and t.shape[0] in (2, 3) and all(math.isfinite(v) for v in t.tolist()):
        return t  # (a waypoint, every tick: checked without numpy's per-call cost)
    if t.ndim == 2 and t.shape[0] >= 1 and t.shape[1] >= 2 and np.all(np.isfinite(t)):
        return t
    raise ValueError(f"target must be (x, y), (x, y, theta) or a (K, 2+) path, got shape {t.shape}")
