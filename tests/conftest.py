import importlib.abc
import importlib.machinery
import json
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


def random_discs(rng: np.random.Generator, box, most: int = 3, radius: float = 35.5):
    """1 to ``most`` discs of ``radius`` with centres uniform in ``box`` (x0, y0, x1, y1)."""
    k = int(rng.integers(1, most + 1))
    x0, y0, x1, y1 = box
    return np.column_stack([rng.uniform(x0, x1, k), rng.uniform(y0, y1, k), np.full(k, radius)])


def within(point, discs, gap: float) -> bool:
    """Whether ``point`` lies within ``gap`` px of any of ``discs``' rims (or inside one)."""
    return bool(np.any(np.hypot(*(discs[:, :2] - point[:2]).T) < discs[:, 2] + gap))


def clear_cases(draw, seed: int, n: int, gap: float = 5.0):
    """Of ``n`` cases ``(own, viewer, obstacles) = draw(rng)``, seeded, those whose viewer
    (the enemy, or its laser) stands more than ``gap`` px clear of every obstacle."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        own, viewer, obstacles = draw(rng)
        if not within(viewer, obstacles, gap):
            yield own, viewer, obstacles


@pytest.fixture
def scenario_factory():
    return make_scenario


def _toml(value) -> str:
    """A value as inline TOML: strings, numbers, lists and (inline) tables."""
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(value)


def planning_toml(
    name: str = "plan",
    families=("course",),
    seeds=2,
    time_limit: float = 0.1,
    planners=("asia",),
    budget=None,
    run: dict | None = None,
) -> str:
    """A config of one planning experiment (and a ``[run]`` table), for the tests that sweep
    a few planning trials. ``budget`` is written as given (a table, or any text for the
    tests of a bad one)."""
    lines = ["[run]", *(f"{k} = {_toml(v)}" for k, v in run.items()), ""] if run else []
    lines += ["[[experiment]]", f"name = {_toml(name)}", 'kind = "planning"']
    lines += [f"families = {_toml(families)}", f"seeds = {_toml(seeds)}"]
    lines += [f"time_limit = {_toml(time_limit)}"]
    if budget is not None:
        lines.append(f"budget = {budget if isinstance(budget, str) else _toml(budget)}")
    lines.append(f"planners = {_toml(planners)}")
    return "\n".join(lines) + "\n"


def match_toml(name: str, attackers, hiders, families=("course",), seeds=(1,), **fields) -> str:
    """A config's match experiment: its teams (tables of team keys) and any other keys."""
    lines = ["", "[[experiment]]", f"name = {_toml(name)}", 'kind = "match"']
    lines += [f"families = {_toml(families)}", f"seeds = {_toml(seeds)}"]
    lines += [f"{k} = {_toml(v)}" for k, v in fields.items()]
    for side, teams in (("attackers", attackers), ("hiders", hiders)):
        for team in teams:
            lines += ["", f"[[experiment.{side}]]", *(f"{k} = {_toml(v)}" for k, v in team.items())]
    return "\n".join(lines) + "\n"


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
