"""Trials: what a config asks to be run, one frozen value per trial, and each trial's identity.

A trial is a small frozen dataclass (picklable), so the same trial can run on a local worker
or a cluster worker; its id is the hash of everything that decides its result (not its
label, nor where the config sat), so a re-run finds the trials already stored.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, field
from typing import ClassVar

from arena_planners.arena.compare.config import Config, canonical

#: a trial's fields that do not change its result: its id and label, and where the config
#: sat (the same config run from another folder finds its stored trials)
_NOT_IDENTITY = ("trial_id", "label", "import_path")


@dataclass(frozen=True)
class Trial:
    """What every trial holds: which experiment, family and seed, and the modules a worker
    imports first (from beside the config, where it sat)."""

    kind: ClassVar[str]

    experiment: str
    family: str
    seed: int
    #: what a person calls the trial: the planner's label, or ``attacker v hider``
    label: str = ""
    imports: tuple[str, ...] = ()
    import_path: str | None = None
    trial_id: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "imports", tuple(self.imports))
        if not self.trial_id:
            object.__setattr__(self, "trial_id", trial_id(self))

    def identity(self) -> dict:
        """Everything that decides the trial's result, by name (what its id hashes)."""
        out = {"kind": self.kind, **asdict(self)}
        out["imports"] = list(self.imports)
        return {k: v for k, v in out.items() if k not in _NOT_IDENTITY}


@dataclass(frozen=True)
class PlanningTrial(Trial):
    """One planner on one problem."""

    kind: ClassVar[str] = "planning"

    planner: str = ""
    params: dict = field(default_factory=dict)
    robot_radius: float = 0.0
    time_limit: float = 0.0
    #: the experiment's check budget; empty when it plans by the clock (and then not part
    #: of the identity, so that unbudgeted trials keep their ids)
    budget: dict = field(default_factory=dict)

    def identity(self) -> dict:
        out = super().identity()
        if not self.budget:
            del out["budget"]
        return out


@dataclass(frozen=True)
class MatchTrial(Trial):
    """One match: an attacking team against a hiding team."""

    kind: ClassVar[str] = "match"

    attacker: str = ""
    hider: str = ""
    attacker_spec: dict = field(default_factory=dict)
    hider_spec: dict = field(default_factory=dict)
    time_limit: float = 0.0
    control_period: float = 0.0
    noise: float = 0.0
    lighting: float = 0.0

    def __post_init__(self) -> None:
        if not self.label:
            object.__setattr__(self, "label", f"{self.attacker} v {self.hider}")
        super().__post_init__()


def trials(config: Config) -> list[Trial]:
    """Every trial of ``config``, ordered seed-first so that every planner (and pairing)
    has results early in a long sweep."""
    out: list[Trial] = []
    where = {"imports": tuple(config.imports), "import_path": config.folder}
    for exp in config.experiments:
        for seed in exp.seeds:
            for family in exp.families:
                common = {"experiment": exp.name, "family": family, "seed": seed, **where}
                if exp.kind == "planning":
                    out += [
                        PlanningTrial(
                            **common,
                            planner=p.name,
                            label=p.label,
                            params=p.params,
                            robot_radius=exp.robot_radius,
                            time_limit=exp.time_limit,
                            budget=exp.budget,
                        )  # fmt: skip
                        for p in exp.planners
                    ]
                else:
                    out += [
                        MatchTrial(
                            **common,
                            attacker=a_name,
                            hider=h_name,
                            attacker_spec=asdict(a),
                            hider_spec=asdict(h),
                            time_limit=exp.time_limit,
                            control_period=exp.control_period,
                            noise=exp.noise,
                            lighting=exp.lighting,
                        )  # fmt: skip
                        for a_name, a in exp.attackers
                        for h_name, h in exp.hiders
                    ]
    return sorted(out, key=lambda t: (t.seed, t.experiment))


def trial_id(trial: Trial) -> str:
    """A trial's identity: the hash of everything that decides its result."""
    return hashlib.sha1(canonical(trial.identity()).encode()).hexdigest()[:16]


__all__ = ["MatchTrial", "PlanningTrial", "Trial", "trial_id", "trials"]
