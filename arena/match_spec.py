"""A match's spec and the names its results use, as values that import nothing heavy.

The results layer (rows, the store, the report) reads these without the game's solvers or
compiled kernels; :mod:`arena.match` plays a :class:`MatchSpec`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from arena_planners.arena.agents.team import Team

if TYPE_CHECKING:  # the game's scenario loads vision: only when a match is built
    from arena_planners.arena.game.scenario import Scenario

#: the stages of a control tick, each timed in a match's results (``ms_<stage>``)
STAGES = ("render", "vision", "tactic", "plan", "control", "physics")

#: grey levels: the camera noise vision is measured to hold up to (at most 1.5 % of
#: frames with a phantom object on any scenario family; at 20, 12 % on the trap family)
MAX_NOISE = 16.0

__all__ = ["MAX_NOISE", "STAGES", "MatchSpec", "Team"]


@dataclass(frozen=True)
class MatchSpec:
    """A match: the scenario (a family name with ``scenario_seed``, a TOML path, or a
    :class:`Scenario`), the attacker (robot A) and the hider (robot B), the control period,
    the time limit, camera noise and lighting, and the seed every random choice flows from.
    Vision follows the markers between full looks at the frame every ``vision_refresh`` s
    (:class:`vision.Tracker`; 0: a full :func:`vision.perceive` every frame)."""

    scenario: str | Scenario = "course"
    scenario_seed: int = 0
    attacker: Team = field(default_factory=Team)
    hider: Team = field(default_factory=lambda: Team(tactic="hide"))
    control_period: float = 1 / 30
    time_limit: float = 60.0
    seed: int = 0
    noise: float = 0.0
    lighting: float = 0.0
    vision_refresh: float = 1.0

    def __post_init__(self) -> None:
        if not self.vision_refresh >= 0:
            raise ValueError(f"vision_refresh must be >= 0 s, got {self.vision_refresh!r}")
        from arena_planners.arena.agents.perception import sees_frame

        seeing = [t for t in (self.attacker, self.hider) if sees_frame(t.perception)]
        if seeing and not 0 <= self.noise <= MAX_NOISE:
            raise ValueError(
                f"noise must be in [0, {MAX_NOISE:g}] grey levels when a team perceives with "
                f"vision (beyond it phantom objects multiply), got {self.noise!r}"
            )

    def build_scenario(self) -> Scenario:
        """The scenario this match is played on."""
        from arena_planners.arena.game.scenario import Scenario

        if isinstance(self.scenario, Scenario):
            return self.scenario
        if str(self.scenario).endswith(".toml") and not Path(str(self.scenario)).is_file():
            return Scenario.load(self.scenario)  # the missing file's own error
        from arena_planners.arena.game.families import resolve, scenario

        return scenario(resolve(str(self.scenario)), self.scenario_seed)
