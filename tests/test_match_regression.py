"""Matches played the same before and after a change of the code's layout.

``data/match_regression.json`` was recorded by the commit that added this file, before the
agents moved into ``arena/agents/``, with ``python -m tests.test_match_regression``. The
record is the code's own output, kept on purpose: moving and splitting modules must change
no match. A change that means to alter how robots play re-records it, and says so: it
was re-recorded when each team got its own robot (the course's two marker layouts), which
moved the poses vision sees by up to 2.5 px; every outcome stayed as it was.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from arena_planners.arena.match import MatchSpec, Team, play

RECORD = Path(__file__).parent / "data" / "match_regression.json"

PAIRINGS = {
    "asia-pi-truth v hide": (
        Team(tactic="attack", planner="asia", perception="truth"),
        Team(tactic="hide", planner="rrtconnect", perception="truth"),
    ),
    "rrtconnect-mpc-truth v hide-report-vision": (
        Team(tactic="attack", planner="rrtconnect", controller="mpc", perception="truth"),
        Team(tactic="hide-report", planner="rrtconnect", perception="vision"),
    ),
    "wander-vision v flee": (
        Team(tactic="wander", planner="asia", perception="vision"),
        Team(tactic="flee", planner="rrtconnect", perception="truth"),
    ),
}
CASES = [
    (family, seed, pairing)
    for family in ("course", "contested")
    for seed in (0, 1, 2)
    for pairing in PAIRINGS
]


def fingerprint(family: str, seed: int, pairing: str) -> dict:
    """What a match did, to the micro-pixel: outcome, counts, events, every pose."""
    attacker, hider = PAIRINGS[pairing]
    spec = MatchSpec(
        family, scenario_seed=seed, attacker=attacker, hider=hider, time_limit=6.0, seed=seed
    )
    result = play(spec)
    poses = np.concatenate([result.trajectories["A"], result.trajectories["B"]])
    return {
        "outcome": result.outcome,
        "winner": result.winner,
        "time": round(result.time, 9),
        "ticks": result.ticks,
        "counts": {k: int(v) for k, v in vars(result.counts).items()},
        "events": [[e.kind, e.team, round(e.time, 9), e.cause] for e in result.events],
        "notes": [[round(t, 9), role, note] for t, role, note in result.notes],
        "poses": hashlib.sha256(np.round(poses, 6).tobytes()).hexdigest(),
    }


def _key(family: str, seed: int, pairing: str) -> str:
    return f"{family} {seed} {pairing}"


@pytest.mark.parametrize(("family", "seed", "pairing"), CASES)
def test_a_match_plays_as_it_was_recorded(family, seed, pairing):
    recorded = json.loads(RECORD.read_text())[_key(family, seed, pairing)]
    assert fingerprint(family, seed, pairing) == recorded


if __name__ == "__main__":  # re-record: python -m tests.test_match_regression
    RECORD.write_text(
        json.dumps({_key(*c): fingerprint(*c) for c in CASES}, indent=1, sort_keys=True) + "\n"
    )
    print(f"recorded {len(CASES)} matches in {RECORD}", file=sys.stderr)
