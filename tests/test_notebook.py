"""The analysis notebook runs, every cell, with the README's command, from another working
directory, on each kind of results database the harness writes."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import metrics, runner
from arena_planners.arena.compare.results import find_results, load_results
from arena_planners.arena.compare.store import Store

from .conftest import match_toml, planning_toml

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "analysis.ipynb"

PLANNING = planning_toml(
    families=["course", "cluttered"],
    planners=["asia", "asia-escape", {"name": "rrtconnect", "params": {"max_checks": 400}}],
)
MATCHES = "".join(
    match_toml(
        f"noise-{n}",
        [{"name": "asia", "planner": "asia"}],
        [{"name": "idle", "tactic": "idle"}],
        seeds=[3],
        time_limit=3.0,
        noise=float(n),
    )  # fmt: skip
    for n in (0, 6)
)
KINDS = {"both": PLANNING + MATCHES, "planning only": PLANNING, "matches only": MATCHES}
#: plots each kind draws: the boxplots, length by obstacle count and time-to-solution for
#: planning, hit rate against noise for matches
PLOTS = {"both": 4, "planning only": 3, "matches only": 1}


@pytest.fixture(scope="module")
def databases(tmp_path_factory):
    out = {}
    for kind, text in KINDS.items():
        folder = tmp_path_factory.mktemp(kind.replace(" ", "-")) / "arena-results"
        store = Store(folder / "results.sqlite")
        runner.run(cfg.parse(text, kind), store, workers=2, quiet=True)
        store.close()
        out[kind] = folder / "results.sqlite"
    return out


def _jupyter() -> str:
    path = Path(sys.executable).parent / "jupyter"
    return str(path) if path.exists() else shutil.which("jupyter") or "jupyter"


@pytest.mark.parametrize("kind", KINDS)
def test_the_readme_command_runs_the_notebook_from_another_folder(databases, kind):
    # as a user would: in the folder that holds arena-results/, the notebook elsewhere
    # (its kernel runs in the notebook's folder), no ARENA_RESULTS
    home = databases[kind].parent.parent
    env = {k: v for k, v in os.environ.items() if k != "ARENA_RESULTS"}
    env["PWD"] = str(home)  # what a shell in that folder sets
    done = subprocess.run(
        [_jupyter(), "nbconvert", "--to", "html", "--execute", str(NOTEBOOK),
         "--output-dir", "arena-results"],
        cwd=home, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    page = (home / "arena-results" / "analysis.html").read_text()
    assert f"reading {databases[kind]}" in page  # it read this database, and says so
    assert "Traceback" not in page and "jp-RenderedText" in page  # printed, no error
    assert len(re.findall(r'<img[^>]+src="data:image/png', page)) == PLOTS[kind]


def test_find_results_looks_here_and_in_the_shells_folder_only(tmp_path, monkeypatch):
    db = tmp_path / "arena-results" / "results.sqlite"
    db.parent.mkdir()
    Store(db).close()
    below = tmp_path / "notebooks" / "deeper"
    below.mkdir(parents=True)
    monkeypatch.delenv("ARENA_RESULTS", raising=False)
    monkeypatch.chdir(below)
    monkeypatch.setenv("PWD", "/nonexistent")
    # another folder's database two folders up is not taken for this one's
    with pytest.raises(FileNotFoundError, match=r"no results database .* in .*deeper or /nonexi"):
        find_results()
    monkeypatch.setenv("PWD", str(tmp_path))  # a shell in that folder
    assert find_results() == db
    monkeypatch.setenv("ARENA_RESULTS", "elsewhere.sqlite")
    with pytest.raises(FileNotFoundError, match="no results database 'elsewhere.sqlite'"):
        find_results()
    (tmp_path / "elsewhere.sqlite").write_bytes(db.read_bytes())
    assert find_results() == tmp_path / "elsewhere.sqlite"
    assert find_results(db) == db  # a path given wins


def test_the_notebook_stops_with_a_message_when_its_database_is_missing(tmp_path, databases):
    # the parent folder holds a database; the notebook must not read it for this one's
    home = databases["both"].parent.parent / "empty"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "ARENA_RESULTS"}
    env["PWD"] = str(home)
    done = subprocess.run(
        [_jupyter(), "nbconvert", "--to", "html", "--execute", str(NOTEBOOK),
         "--output-dir", str(tmp_path)],
        cwd=home, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode != 0
    assert "stopped: no results database 'arena-results/results.sqlite'" in done.stderr


def test_the_notebook_names_its_database_in_a_parameters_cell():
    import json

    cells = json.loads(NOTEBOOK.read_text())["cells"]
    tagged = [c for c in cells if "parameters" in c["metadata"].get("tags", [])]
    assert len(tagged) == 1 and "RESULTS = None" in "".join(tagged[0]["source"])
    later = "".join("".join(c["source"]) for c in cells[cells.index(tagged[0]) + 1 :])
    assert "find_results(RESULTS)" in later and 'print(f"reading {DB}' in later


def test_load_results_gives_every_column_for_an_empty_or_older_database(tmp_path):
    import sqlite3

    db = tmp_path / "old.sqlite"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE match (trial_id TEXT PRIMARY KEY, outcome TEXT)")
    con.execute("INSERT INTO match VALUES ('m', 'hit')")
    con.commit()
    con.close()
    planning, matches = load_results(db)
    assert planning.empty and {"planner", "length_ratio", "feasible"} <= set(planning)
    assert list(matches.outcome) == ["hit"] and matches.attacker.isna().all()


@pytest.mark.parametrize(("k", "n"), [(0, 1), (6, 6), (0, 7), (7, 7), (3, 6), (1, 100)])
def test_a_wilson_interval_contains_its_rate(k, n):
    lo, hi = metrics.wilson(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    assert (lo == 0.0) == (k == 0) and (hi == 1.0) == (k == n)
