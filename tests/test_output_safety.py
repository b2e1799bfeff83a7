"""What the harness writes: never through a symbolic link inside the output folder, each
file whole or not at all, and a full disk said in words with the database left valid."""

import errno
import os
import sqlite3

import pytest

from arena_planners.arena.cli import main
from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import paths, runner
from arena_planners.arena.compare.store import Store, StoreError

from .conftest import planning_toml

CONFIG = planning_toml(families=["course"], seeds=2, planners=["asia", "tangent"])


@pytest.fixture
def results(tmp_path):
    """An output folder with a results database of 4 rows."""
    out = tmp_path / "out"
    store = Store(out / "results.sqlite")
    runner.run(cfg.parse(CONFIG), store, workers=1, quiet=True)
    store.close()
    return out


@pytest.mark.parametrize("name", ["report.md", "report.html", "figures"])
def test_a_link_inside_the_output_folder_is_not_written_through(results, tmp_path, name, capsys):
    target = tmp_path / "elsewhere"
    target.mkdir()
    (target / "precious").write_text("keep me")
    link = results / name
    link.symlink_to(target / "precious" if name != "figures" else target)
    assert main(["report", str(results / "results.sqlite")]) == 2
    err = capsys.readouterr().err
    assert f"{link} is a symbolic link" in err and "refusing to write" in err
    assert (target / "precious").read_text() == "keep me"
    assert sorted(p.name for p in target.iterdir()) == ["precious"]


def test_compare_refuses_a_linked_results_database(results, tmp_path, capsys):
    (tmp_path / "c.toml").write_text(CONFIG)
    elsewhere = tmp_path / "theirs.sqlite"
    sqlite3.connect(elsewhere).close()
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    (fresh / "results.sqlite").symlink_to(elsewhere)
    args = ["compare", "--config", str(tmp_path / "c.toml"), "--out", str(fresh), "--quiet"]
    assert main(args) == 2
    assert "is a symbolic link" in capsys.readouterr().err
    assert elsewhere.stat().st_size == 0


def test_a_write_that_fails_leaves_the_old_file_whole(tmp_path, monkeypatch):
    path = tmp_path / "report.md"
    path.write_text("the old report")

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(paths.OutputError, match=r"report\.md: cannot write it \(No space left"):
        paths.write_atomic(path, "the new report, half written")
    assert path.read_text() == "the old report"
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]  # no temporary left
    monkeypatch.undo()
    paths.write_atomic(path, "the new report")
    assert path.read_text() == "the new report"


def test_a_full_database_says_so_and_keeps_what_it_stored(results):
    store = Store(results / "results.sqlite")
    rows = store.rows("planning")
    pages = store.db.execute("PRAGMA page_count").fetchone()[0]
    store.db.execute(f"PRAGMA max_page_count = {pages}")  # as if the disk were full
    big = rows[0].replace(trial_id="new", path=[[float(i), 0.0] for i in range(20000)])
    with pytest.raises(StoreError, match="no room to write the results .* left valid"):
        store.add(big)
    store.close()
    again = Store(results / "results.sqlite")  # not "damaged": it opens, every row there
    assert len(again.rows("planning")) == len(rows)
    again.close()


def test_no_room_to_open_is_not_called_damage(results, monkeypatch):
    def full(self):
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(Store, "_create", full)
    with pytest.raises(StoreError) as e:
        Store(results / "results.sqlite")
    assert "no room to write the results" in str(e.value) and "damaged" not in str(e.value)
