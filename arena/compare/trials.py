"""Trials: what a config asks to be run, one plain dict per trial, and each trial's identity.

A trial is a plain dict (picklable, hashable as JSON), so the same trial can run on a local
worker thread or a cluster worker; its id is the hash of everything that decides its result,
so a re-run finds the trials already stored.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict

from arena_planners.arena.compare.config import Config, canonical


def trials(config: Config) -> list[dict]:
    """Every trial of ``config``, ordered seed-first so that every planner (and pairing)
    has results early in a long sweep."""
    out = []
    for exp in config.experiments:
        for seed in exp.seeds:
            for family in exp.families:
                common = {"experiment": exp.name, "family": family, "seed": seed}
                if exp.kind == "planning":
                    out += [
                        {
                            "kind": "planning",
                            **common,
                            "planner": p.name,
                            "label": p.label,
                            "params": p.params,
                            "robot_radius": exp.robot_radius,
                            "time_limit": exp.time_limit,
                            # only when set: the ids of unbudgeted trials stay as they were
                            **({"budget": exp.budget} if exp.budget else {}),
                        }
                        for p in exp.planners
                    ]
                else:
                    out += [
                        {
                            "kind": "match",
                            **common,
                            "attacker": a_name,
                            "hider": h_name,
                            "attacker_spec": asdict(a),
                            "hider_spec": asdict(h),
                            "time_limit": exp.time_limit,
                            "control_period": exp.control_period,
                            "noise": exp.noise,
                            "lighting": exp.lighting,
                        }
                        for a_name, a in exp.attackers
                        for h_name, h in exp.hiders
                    ]
    for t in out:
        t["imports"] = list(config.imports)  # a cluster worker imports them too
        t["import_path"] = config.folder  # ... from beside the config, where it exists
        t["trial_id"] = trial_id(t)
    return sorted(out, key=lambda t: (t["seed"], t["experiment"]))


#: a trial's keys that do not change its result: its id and label, and where the config
#: sat (the same config run from another folder finds its stored trials)
_NOT_IDENTITY = ("trial_id", "label", "import_path")


def trial_id(trial: dict) -> str:
    """A trial's identity: the hash of everything that decides its result."""
    spec = {k: v for k, v in trial.items() if k not in _NOT_IDENTITY}
    return hashlib.sha1(canonical(spec).encode()).hexdigest()[:16]


def label(trial: dict) -> str:
    """What a person calls the trial: the planner's label, or ``attacker v hider``."""
    return trial.get("label") or f"{trial['attacker']} v {trial['hider']}"
