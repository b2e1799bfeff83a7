"""What a tactic is: it sees an :class:`Observation` (its robot's view of the arena, from the
camera through vision or from the ground truth) and returns a :class:`Decision` (where to
go, where to aim, whether to fire). Course report section 5."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Observation:
    """What one robot knows this tick: its pose and the enemy's (``None`` when unseen),
    the enemy's marker centroids, obstacle discs ``(N, 3)``, a free-space mask ``(H, W)``
    (True where no obstacle is), the arena bounds and the simulated time."""

    own: np.ndarray | None
    enemy: np.ndarray | None
    enemy_markers: tuple[tuple[float, float], ...]
    obstacles: np.ndarray
    free_mask: np.ndarray
    bounds: tuple[float, float, float, float]
    time: float


@dataclass(frozen=True)
class Decision:
    """A tactic's answer: a goal pose ``(x, y, theta)`` (``None``: stay), the laser servo's
    target angle, whether to fire, and a short word on why (kept in
    :attr:`arena.match.MatchResult.notes` whenever it changes)."""

    goal: np.ndarray | None
    laser_angle: float = 0.0
    fire: bool = False
    note: str = ""


class Tactic(ABC):
    """Base class: ``reset(seed)`` at the start of a match, ``decide(obs)`` every tick."""

    name = "tactic"

    def reset(self, seed: int = 0) -> None:
        self._rng = np.random.default_rng(seed)

    @abstractmethod
    def decide(self, obs: Observation) -> Decision: ...
