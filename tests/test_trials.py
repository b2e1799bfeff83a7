"""Trials are frozen values whose id is the hash of what decides their result."""

import dataclasses
import hashlib
import json

import pytest

from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare.trials import MatchTrial, PlanningTrial, trials

from .conftest import SMALL_CONFIG


def _sha(spec: dict) -> str:
    return hashlib.sha1(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:16]


def test_a_trials_id_is_the_hash_of_everything_that_decides_its_result():
    ts = trials(cfg.parse(SMALL_CONFIG))
    p = next(t for t in ts if isinstance(t, PlanningTrial) and t.planner == "rrtconnect")
    # the ids stored databases hold: the same fields, so an older sweep resumes
    spec = {"kind": "planning", "experiment": "plan-small", "family": p.family, "seed": p.seed,
            "planner": "rrtconnect", "params": {"max_checks": 400}, "robot_radius": 40.0,
            "time_limit": 0.2, "imports": []}  # fmt: skip
    assert p.trial_id == _sha(spec)
    (m,) = [t for t in ts if isinstance(t, MatchTrial)]
    assert m.label == "asia v idle" and m.trial_id == _sha(m.identity())
    assert set(m.identity()) == {
        "kind", "experiment", "family", "seed", "imports", "attacker", "hider",
        "attacker_spec", "hider_spec", "time_limit", "control_period", "noise", "lighting",
    }  # fmt: skip


def test_what_does_not_decide_the_result_does_not_change_the_id():
    t = PlanningTrial("e", "course", 3, planner="asia", time_limit=0.2)
    assert PlanningTrial("e", "course", 3, planner="asia", time_limit=0.2, label="x",
                         import_path="/elsewhere").trial_id == t.trial_id  # fmt: skip
    assert PlanningTrial("e", "course", 3, planner="asia", time_limit=0.3).trial_id != t.trial_id
    budgeted = PlanningTrial("e", "course", 3, planner="asia", time_limit=0.2,
                             budget={"checks": 9})  # fmt: skip
    assert budgeted.trial_id != t.trial_id and "budget" not in t.identity()


def test_a_trial_is_frozen():
    t = PlanningTrial("e", "course", 3, planner="asia")
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.seed = 4
