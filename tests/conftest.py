import importlib.abc
import importlib.machinery
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pytest

from arena_planners.arena import Scenario
from arena_planners.arena.match_spec import STAGES

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("core", "planners", "vision", "control", "arena")


class _NamespaceOnly(importlib.abc.MetaPathFinder):
    """Refuse to import the repository's folders by their bare names. pytest puts the
    checkout on ``sys.path``, where ``import arena`` would find the source folder; a user
    has only the installed ``arena_planners``, so a bare name (or a string such as
    ``resources.files("arena")``) must fail here as it fails for them."""

    def find_spec(self, name, path=None, target=None):
        if path is not None or name not in FOLDERS:
            return None
        spec = importlib.machinery.PathFinder.find_spec(name)
        origin = Path(spec.origin) if spec is not None and spec.origin else None
        if origin is not None and origin.is_relative_to(ROOT):
            raise ImportError(
                f"{name!r} is a folder of the repository, not an import name: use "
                f"arena_planners.{name}"
            )
        return None  # another package of that name (python-control's `control`) is fine


sys.meta_path.insert(0, _NamespaceOnly())


def make_scenario(a=(150.0, 240.0, 0.0), b=(490.0, 240.0, np.pi), obstacles=(), colours=None):
    """A hand-built scenario for rule tests (the robots face each other, their tails 38 px
    from the image's side edges)."""
    obstacles = np.array(obstacles, dtype=float).reshape(-1, 3)
    colours = colours or ("black",) * len(obstacles)
    return Scenario(obstacles, colours, {"A": np.array(a), "B": np.array(b)})


@pytest.fixture
def scenario_factory():
    return make_scenario


#: a small config of both kinds: 12 planning trials and 1 match
SMALL_CONFIG = """
[run]
trial_timeout = 60.0

[[experiment]]
name = "plan-small"
kind = "planning"
families = ["course", "trap"]
seeds = 2
robot_radius = 40.0
time_limit = 0.2
planners = ["asia", "asia-escape", { name = "rrtconnect", params = { max_checks = 400 } }]

[[experiment]]
name = "duel"
kind = "match"
families = ["course"]
seeds = [1]
time_limit = 4.0

[[experiment.attackers]]
name = "asia"
planner = "asia"
perception = "truth"

[[experiment.hiders]]
name = "idle"
tactic = "idle"
perception = "truth"
"""


@pytest.fixture
def small_config() -> str:
    return SMALL_CONFIG


def _key_rows(db):
    """Rows without the wall-clock columns, sorted by trial."""
    con = sqlite3.connect(db)
    out = {}
    for table, drop in (
        ("planning", {"time", "wall", "created", "versions", "progress"}),  # progress: timed
        (
            "match",
            {"wall", "created", "versions"} | {f"ms_{s}" for s in STAGES},
        ),
    ):
        cur = con.execute(f"SELECT * FROM {table} ORDER BY trial_id")
        names = [d[0] for d in cur.description]
        out[table] = [
            {k: v for k, v in zip(names, r, strict=True) if k not in drop} for r in cur.fetchall()
        ]
    con.close()
    return out


@pytest.fixture
def key_rows():
    """Compare two results databases on everything but wall-clock columns."""
    return _key_rows
