"""The baseline tactics: ``idle`` (the target dummy), ``wander`` and ``flee``."""

from __future__ import annotations

import math

import numpy as np

from arena_planners.arena.agents.tactic import Decision, Observation, Tactic
from arena_planners.core.defaults import ROBOT_RADIUS
from arena_planners.core.geometry import disc_free


class Idle(Tactic):
    """Stand still, laser idle: the target dummy."""

    name = "idle"

    def decide(self, obs: Observation) -> Decision:
        return Decision(None, note="idle")


class _Roaming(Tactic):
    """A tactic that picks a goal now and then: the goal and when it was picked."""

    def reset(self, seed: int = 0) -> None:
        super().reset(seed)
        self._goal: np.ndarray | None = None
        self._since = -math.inf


class Wander(_Roaming):
    """Drive to seeded random free points, a new one on arrival or every ``period`` s."""

    name = "wander"

    def __init__(self, robot_radius: float = ROBOT_RADIUS, period: float = 8.0):
        self.robot_radius, self.period = robot_radius, period
        self.reset()

    def decide(self, obs: Observation) -> Decision:
        if obs.own is None:
            return Decision(None, note="own robot not seen")
        arrived = self._goal is not None and math.dist(obs.own[:2], self._goal[:2]) < 10
        if self._goal is None or arrived or obs.time - self._since > self.period:
            self._goal = _random_free(self._rng, obs, self.robot_radius)
            self._since = obs.time
        return Decision(self._goal, note="wandering")


class Flee(_Roaming):
    """Go to the free point farthest from the enemy (of ``samples`` seeded candidates)."""

    name = "flee"

    def __init__(self, robot_radius: float = ROBOT_RADIUS, samples: int = 64, period: float = 2.0):
        self.robot_radius, self.samples, self.period = robot_radius, samples, period
        self.reset()

    def decide(self, obs: Observation) -> Decision:
        if obs.own is None or obs.enemy is None:
            return Decision(self._goal, note="not seen")
        if self._goal is None or obs.time - self._since > self.period:
            points = [_random_free(self._rng, obs, self.robot_radius) for _ in range(self.samples)]
            self._goal = max(points, key=lambda p: math.dist(p[:2], obs.enemy[:2]))
            self._since = obs.time
        return Decision(self._goal, note="fleeing")


def _random_free(rng: np.random.Generator, obs: Observation, radius: float) -> np.ndarray:
    xmin, ymin, xmax, ymax = obs.bounds
    for _ in range(1000):
        p = np.array(
            [
                rng.uniform(xmin + radius, xmax - radius),
                rng.uniform(ymin + radius, ymax - radius),
                rng.uniform(-math.pi, math.pi),
            ]
        )
        if disc_free(p, obs.obstacles, radius):
            return p
    return np.array([(xmin + xmax) / 2, (ymin + ymax) / 2, 0.0])
