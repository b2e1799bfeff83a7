"""A user's own worlds as families: a scenario file, a folder of them, a camera frame."""

import re

import numpy as np
import pytest

from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import runner
from arena_planners.arena.compare.store import Store
from arena_planners.arena.game import families
from arena_planners.arena.game.render import render, save_png
from arena_planners.arena.game.scenario import Scenario
from arena_planners.arena.game.scenarios import generate
from arena_planners.arena.game.world import World

from .conftest import match_toml, planning_toml


def _map(path, x):
    """A one-disc scenario with the disc at ``x``, written to ``path``."""
    s = Scenario(
        np.array([[x, 240.0, 40.0]]), ("blue",),
        {"A": np.array([150.0, 240.0, 0.0]), "B": np.array([490.0, 240.0, np.pi])},
        name=path.stem,
    )  # fmt: skip
    s.save(path)
    return s


def test_a_scenario_file_is_a_family_relative_to_its_config(tmp_path):
    (tmp_path / "maps").mkdir()
    mine = _map(tmp_path / "maps" / "one.toml", 320.0)
    text = planning_toml("mine", ["maps/one.toml", "course"], 2, 1.0, ["tangent"])
    (tmp_path / "c.toml").write_text(text)
    config = cfg.load(tmp_path / "c.toml")
    where = str((tmp_path / "maps" / "one.toml").resolve())
    assert config.experiments[0].families == (where, "course")
    store = Store(tmp_path / "r.sqlite")
    runner.run(config, store, workers=1, quiet=True)
    rows = [r for r in store.rows("planning") if r["family"] == where]
    assert len(rows) == 2 and all(r["ok"] and r["solved"] for r in rows)
    for r in rows:  # the file's disc, the same for every seed
        assert np.allclose(r["obstacles"], mine.obstacles)
        assert np.allclose(r["start_goal"], [[150.0, 240.0], [490.0, 240.0]])


def test_a_folder_visits_its_files_by_seed(tmp_path):
    for name, x in (("b.toml", 300.0), ("a.toml", 250.0), ("c.toml", 350.0)):
        _map(tmp_path / name, x)
    (tmp_path / "notes.txt").write_text("not a scenario")
    folder = families.resolve(str(tmp_path))
    xs = [families.scenario(folder, seed).obstacles[0, 0] for seed in range(4)]
    assert xs == [250.0, 300.0, 350.0, 250.0]  # sorted by name, then round again
    assert families.label(folder) == tmp_path.name


def test_a_camera_frame_is_perceived_into_a_scenario(tmp_path):
    truth = generate("course", 3)
    for style in ("course", "flat"):
        frame = render(World(truth), seed=0, style=style)
        path = tmp_path / f"frame-{style}.png"
        save_png(frame, str(path))
        seen = families.scenario(families.resolve(str(path)), 0)
        assert len(seen.obstacles) == len(truth.obstacles)
        order = [
            int(np.argmin(np.hypot(*(truth.obstacles[:, :2] - o[:2]).T))) for o in seen.obstacles
        ]
        assert np.abs(seen.obstacles - truth.obstacles[order]).max() < 2.0, style
        assert list(seen.colours) == [truth.colours[i] for i in order]
        for team in ("A", "B"):
            assert np.hypot(*(seen.starts[team][:2] - truth.starts[team][:2])) < 2.0
            assert abs(np.angle(np.exp(1j * (seen.starts[team][2] - truth.starts[team][2])))) < 0.05


def test_a_match_plays_on_a_frame_family(tmp_path):
    save_png(render(World(generate("contested", 2)), seed=0), str(tmp_path / "f.png"))
    text = match_toml(
        "duel", [{"name": "a", "planner": "asia", "perception": "truth"}],
        [{"name": "idle", "tactic": "idle", "perception": "truth"}],
        families=["f.png"], seeds=[0, 1], time_limit=3.0,
    )  # fmt: skip
    (tmp_path / "c.toml").write_text(text)
    store = Store(tmp_path / "r.sqlite")
    runner.run(cfg.load(tmp_path / "c.toml"), store, workers=1, quiet=True)
    rows = store.rows("match")
    assert len(rows) == 2 and all(r["ok"] for r in rows)


@pytest.mark.parametrize(
    ("entry", "says"),
    [
        ("maze", "unknown family 'maze'; allowed: a built-in family (course"),
        ("notes.txt", "notes.txt is neither a scenario file (.toml) nor a camera frame"),
        ("empty", "holds no scenario file (.toml) or camera frame (.png)"),
        ("black.png", "vision cannot see robot A"),
    ],
)
def test_a_bad_entry_is_named_with_what_is_allowed(tmp_path, entry, says):
    (tmp_path / "notes.txt").write_text("hello")
    (tmp_path / "empty").mkdir()
    save_png(np.zeros((480, 640, 3), np.uint8), str(tmp_path / "black.png"))
    text = planning_toml("mine", [entry], 1, 1.0, ["tangent"])
    (tmp_path / "c.toml").write_text(text)
    with pytest.raises((cfg.ConfigError, families.FamilyError), match=re.escape(says)):
        config = cfg.load(tmp_path / "c.toml")
        families.scenario(config.experiments[0].families[0], 0)  # a frame is read when used


@pytest.mark.parametrize("entry", ["\x00", "x" * 5000, "~nosuchuser/maps"])
def test_an_entry_that_is_no_usable_path_is_a_family_error(entry):
    with pytest.raises(families.FamilyError, match="allowed: a built-in family"):
        families.resolve(entry)
