"""The keys a config may hold come from the dataclasses they fill: none is hand-kept."""

import dataclasses
import re
import tomllib
from pathlib import Path

import pytest
import tomli_w

from arena_planners.arena.compare import config as cfg
from arena_planners.arena.match import Team

from .conftest import SMALL_CONFIG


def _team_value(f: dataclasses.Field):
    """A value for team field ``f`` other than its default, that a team still accepts."""
    other = {
        "tactic": "hide",
        "planner": "asia",
        "controller": "mpc",
        "perception": "truth",
        "robot_radius": 41.5,
        "replan_period": 0.75,
        "replan_shift": 0.3,
        "tactic_params": {"reach": 20.0},
        "planner_params": {"max_iterations": 500},
        "controller_params": {"horizon": 12},
        "planning_time": 0.25,
        "planning_checks": 4000,
        "edge_margin": 130.0,
        "stuck_time": 2.5,
    }
    return other[f.name]


def _with_hider(fields: dict) -> str:
    """The small config with its match's hider replaced by a team of ``fields``."""
    data = tomllib.loads(SMALL_CONFIG)
    data["experiment"][1]["hiders"] = [fields]
    return tomli_w.dumps(data)


def test_every_team_field_can_be_set_from_a_config():
    # _team_value raises KeyError for a field added to Team without a value here
    values = {f.name: _team_value(f) for f in dataclasses.fields(Team)}
    config = cfg.parse(_with_hider({"name": "all", **values}))
    ((_, team),) = config.experiments[1].hiders
    for name, value in values.items():
        assert getattr(team, name) == value, name
    assert team != Team(**{**values, "stuck_time": 1.0})  # each field is really read


def test_the_unknown_key_error_lists_exactly_the_dataclass_fields():
    with pytest.raises(cfg.ConfigError) as info:
        cfg.parse(_with_hider({"name": "x", "tactic": "idle", "colour": "red"}))
    listed = set(re.search(r"allowed: \[(.*)\]", str(info.value))[1].replace("'", "").split(", "))
    assert listed == {"name"} | {f.name for f in dataclasses.fields(Team)}


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("robot_radius", "wide", r"hiders\[0\]\.robot_radius must be a number, got 'wide'"),
        ("planning_checks", 2.5, r"planning_checks must be an integer or 0 \(none\)"),
        ("planner_params", 3, r"planner_params must be a table"),
        ("stuck_time", True, r"stuck_time must be a number, got True"),
    ],
)
def test_a_team_value_of_the_wrong_type_is_named(key, value, message):
    with pytest.raises(cfg.ConfigError, match=message):
        cfg.parse(_with_hider({"name": "x", "tactic": "idle", key: value}))


def test_zero_planning_checks_means_none():
    config = cfg.parse(_with_hider({"name": "x", "planner": "prm", "planning_checks": 0}))
    assert config.experiments[1].hiders[0][1].planning_checks is None


def _experiment_value(name: str, kind: str):
    return {
        "name": "e",
        "kind": kind,
        "families": ["trap"],
        "seeds": [3, 4],
        "time_limit": 0.3 if kind == "planning" else 5.0,
        "robot_radius": 33.0,
        "planners": ["asia"],
        "budget": {"checks": 900},
        "attackers": [{"name": "a", "perception": "truth"}],
        "hiders": [{"name": "h", "tactic": "idle", "perception": "truth"}],
        "control_period": 0.05,
        "noise": 4.0,
        "lighting": 0.2,
    }[name]


@pytest.mark.parametrize("kind", cfg.KINDS)
def test_every_experiment_key_of_a_kind_is_read_into_its_field(kind):
    keys = cfg.experiment_keys(kind)
    table = {k: _experiment_value(k, kind) for k in keys}
    (exp,) = cfg.parse(tomli_w.dumps({"experiment": [table]})).experiments
    defaults = {f.name: f.default for f in dataclasses.fields(cfg.Experiment)}
    for key in keys - {"planners", "attackers", "hiders", "families", "seeds", "budget"}:
        assert getattr(exp, key) == table[key] != defaults[key], key
    assert list(exp.families) == table["families"] and list(exp.seeds) == table["seeds"]
    if kind == "planning":
        assert exp.budget == table["budget"] and [p.name for p in exp.planners] == ["asia"]
    else:
        assert [n for n, _ in exp.attackers] == ["a"] and [n for n, _ in exp.hiders] == ["h"]


def test_a_key_of_the_other_kind_is_refused_with_the_kinds_keys():
    text = SMALL_CONFIG.replace('kind = "planning"', 'kind = "planning"\nnoise = 2.0')
    with pytest.raises(cfg.ConfigError, match=r"unknown keys \['noise'\]") as info:
        cfg.parse(text)
    for key in cfg.experiment_keys("planning"):
        assert repr(key) in str(info.value)


def test_every_run_key_is_read():
    text = SMALL_CONFIG.replace(
        "trial_timeout = 60.0", 'trial_timeout = 12.0\nworkers = 3\nout = "r"\nimports = []'
    )
    config = cfg.parse(text)
    assert cfg.run_keys() == {"trial_timeout", "workers", "out", "imports"}
    assert (config.trial_timeout, config.workers, config.out, config.imports) == (12.0, 3, "r", ())


def _documented(section: str) -> set[str]:
    """The keys in the first column of the config reference's table under ``section``."""
    page = (Path(__file__).resolve().parents[1] / "docs" / "guide" / "config.md").read_text()
    body = page.split(f"## {section}", 1)[1].split("\n## ", 1)[0]
    return set(re.findall(r"^\| `(\w+)` \|", body, re.M))


def test_the_config_reference_names_every_key_and_no_other():
    assert _documented("`[run]`") == cfg.run_keys()
    assert _documented("`[[experiment]]`") == cfg.experiment_keys("planning") | (
        cfg.experiment_keys("match")
    )
    assert _documented("Teams") == cfg.team_keys()
