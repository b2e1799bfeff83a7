"""The results database: damaged and foreign files refused with a clear message and left as
they are, readable rows recovered, failed trials retried on resume."""

import random
import re
import sqlite3

import pytest

from arena_planners.arena.cli import main
from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import runner
from arena_planners.arena.compare.store import NothingRecovered, Store, StoreError, recover

from .conftest import planning_toml

CONFIG = planning_toml(families=["course", "cluttered"], seeds=12, planners=["asia", "tangent"])


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A results database of 48 planning rows, checkpointed into the one file."""
    path = tmp_path_factory.mktemp("stored") / "results.sqlite"
    store = Store(path)
    runner.run(cfg.parse(CONFIG), store, workers=2, quiet=True)
    store.db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    store.close()
    return path.read_bytes()


def _middle_row(data: bytes) -> int:
    """The offset of the middle one of the stored rows' planner names."""
    found = [m.start() for m in re.finditer(rb"tangent|asia", data)]
    return found[len(found) // 2]


def _scribble(data: bytes, start: int, n: int, seed: int = 0) -> bytes:
    rng = random.Random(seed)
    out = bytearray(data)
    for i in range(start, start + n):
        out[i] = rng.randrange(256)
    return bytes(out)


DAMAGE = {
    "random bytes": lambda d: random.Random(1).randbytes(len(d)),
    "truncated": lambda d: d[: len(d) // 2],
    # over the last stored row (the file's layout varies with the rows' timings, so a fixed
    # offset near the end can land in a free page; that row may also end the file)
    "bytes scribbled near the end": lambda d: _scribble(
        d, max(min(d.rindex(b"tangent") - 500, len(d) - 1000), 0), 1000
    ),
    # over the middle stored row (likewise: a fixed offset can land in a free page)
    "bytes scribbled in the middle": lambda d: _scribble(d, _middle_row(d) - 500, 1000),
    "header's magic overwritten": lambda d: b"x" * 16 + d[16:],
}


@pytest.mark.parametrize("kind", DAMAGE)
def test_a_damaged_database_is_refused_by_compare_and_report_and_left_alone(
    tmp_path, stored, kind, capsys
):
    db = tmp_path / "out" / "results.sqlite"
    db.parent.mkdir()
    damaged = DAMAGE[kind](stored)
    db.write_bytes(damaged)
    (tmp_path / "c.toml").write_text(CONFIG)
    with pytest.raises(StoreError, match=str(db)):
        Store(db)
    for argv in (
        ["compare", "--config", str(tmp_path / "c.toml"), "--out", str(db.parent), "--quiet"],
        ["report", str(db)],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert str(db) in err and "arena recover" in err and "Traceback" not in err
    assert db.read_bytes() == damaged  # nothing written to it
    assert not (db.parent / "report.md").exists()


def test_a_foreign_database_is_refused(tmp_path):
    db = tmp_path / "results.sqlite"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE users (id INTEGER, name TEXT)")
    con.execute("CREATE TABLE planning (id INTEGER)")  # our table's name, not its columns
    con.commit()
    con.close()
    with pytest.raises(StoreError, match=r"not an arena-planners results database.*'users'"):
        Store(db)
    assert sqlite3.connect(db).execute("SELECT name FROM sqlite_master").fetchall() == [
        ("users",),
        ("planning",),
    ]


def test_a_folder_is_not_a_database(tmp_path):
    with pytest.raises(StoreError, match="is a folder"):
        Store(tmp_path)


@pytest.mark.parametrize(
    ("kind", "least"),
    [
        ("bytes scribbled near the end", 40),
        ("bytes scribbled in the middle", 36),
        ("header's magic overwritten", 48),
        ("random bytes", 0),
    ],
)
def test_recover_keeps_every_readable_row(tmp_path, stored, kind, least):
    src = tmp_path / "results.sqlite"
    src.write_bytes(DAMAGE[kind](stored))
    before = src.read_bytes()
    if least == 0:  # nothing readable: an error, and no new file
        with pytest.raises(NothingRecovered, match="could be read"):
            recover(src, tmp_path / "new.sqlite")
        assert src.read_bytes() == before and not (tmp_path / "new.sqlite").exists()
        return
    kept = recover(src, tmp_path / "new.sqlite")
    assert src.read_bytes() == before
    good = {r["trial_id"]: r for r in _rows(stored, tmp_path)}
    rows = Store(tmp_path / "new.sqlite").rows("planning")
    assert kept["planning"] == len(rows) >= least
    # the rows read back are the stored rows, not pieces of damage
    assert all(r["trial_id"] in good and r["length"] == good[r["trial_id"]]["length"] for r in rows)


def _rows(data: bytes, folder):
    path = folder / "intact.sqlite"
    path.write_bytes(data)
    return Store(path).rows("planning")


def test_recover_then_resume_reruns_only_what_was_lost(tmp_path, stored, capsys):
    src = tmp_path / "damaged.sqlite"
    src.write_bytes(DAMAGE["bytes scribbled near the end"](stored))
    out = tmp_path / "out"
    assert main(["recover", str(src), "--out", str(out / "results.sqlite")]) == 0
    kept = int(capsys.readouterr().out.split(": ")[1].split()[0])
    (tmp_path / "c.toml").write_text(CONFIG)
    argv = ["compare", "--config", str(tmp_path / "c.toml"), "--out", str(out), "--quiet"]
    assert main([*argv, "--no-report"]) == 0
    assert (
        f"({kept} already stored; {48 - kept} attempted: {48 - kept} succeeded, 0 failed)"
        in capsys.readouterr().out
    )
    assert main(["recover", str(src), "--out", str(out / "results.sqlite")]) == 2  # no clobber


def test_recover_of_nothing_readable_says_so_and_leaves_nothing(tmp_path, capsys):
    src = tmp_path / "junk.sqlite"
    src.write_bytes(random.Random(0).randbytes(5000))
    assert main(["recover", str(src)]) == 1
    assert "nothing in" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.sqlite"]
    # nor the folders it would have made for the new database
    assert main(["recover", str(src), "--out", str(tmp_path / "a" / "b" / "r.sqlite")]) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.sqlite"]


def slow(timeout: float) -> str:
    """Two seeds of rrtstar (0.4 s a plan) and asia, each trial under ``timeout`` s."""
    return planning_toml(
        time_limit=0.4, planners=["rrtstar", "asia"], run={"trial_timeout": timeout}
    )


def test_failed_trials_are_retried_on_resume_with_a_larger_budget(tmp_path, capsys):
    out = tmp_path / "out"
    conf = tmp_path / "c.toml"
    argv = ["compare", "--config", str(conf), "--out", str(out), "--quiet", "--no-report"]
    conf.write_text(slow(0.2))  # rrtstar plans for 0.4 s: it overruns
    assert main(argv) == 0
    assert "(0 already stored; 4 attempted: 2 succeeded, 2 failed)" in capsys.readouterr().out
    store = Store(out / "results.sqlite")
    failed = store.failed()
    assert len(failed) == 2 and {r["planner"] for r in store.rows("planning") if not r["ok"]} == {
        "rrtstar"
    }
    store.close()
    conf.write_text(slow(0.2))
    assert main([*argv, "--keep-failed"]) == 0  # asked to keep them: nothing runs
    assert "(4 already stored; 0 attempted: 0 succeeded, 0 failed)" in capsys.readouterr().out
    conf.write_text(slow(30))  # the budget is not the trial: same ids
    assert main(argv) == 0
    line = "(2 already stored; 2 attempted: 2 succeeded, 0 failed; 2 of those attempted had"
    assert line + " failed before)" in capsys.readouterr().out
    store = Store(out / "results.sqlite")
    rows = store.rows("planning")
    assert len(rows) == 4 and all(r["ok"] for r in rows)
    assert {r["trial_id"] for r in rows if r["planner"] == "rrtstar"} == failed
    assert store.failed() == set()


def test_a_stored_finished_row_is_never_replaced(tmp_path):
    from arena_planners.arena.compare.rows import MatchRow

    store = Store(tmp_path / "r.sqlite")
    store.add(MatchRow("t", "m", "course", outcome="hit"))
    store.add(MatchRow("t", "m", "course", ok=0, error="late duplicate"))
    store.add(MatchRow("u", "m", "course", ok=0, error="first try"))
    store.add(MatchRow("u", "m", "course", outcome="timeout"))
    rows = {r["trial_id"]: (r["ok"], r["outcome"]) for r in store.rows("match")}
    assert rows == {"t": (1, "hit"), "u": (1, "timeout")}
    assert store.done() == {"t", "u"} and store.failed() == set()


def test_every_row_records_when_it_was_stored_in_utc(tmp_path, stored):
    from datetime import UTC, datetime, timedelta

    rows = _rows(stored, tmp_path)
    assert len(rows) == 48
    for row in rows:
        created = datetime.fromisoformat(row["created"])
        assert created.utcoffset() == timedelta(0)
        assert abs(datetime.now(UTC) - created) < timedelta(days=1)  # stored by this test run


def test_rows_come_back_as_frozen_row_objects_with_their_tables_decoded(tmp_path, stored):
    import dataclasses

    from arena_planners.arena.compare.rows import PlanningRow

    rows = _rows(stored, tmp_path)
    row = next(r for r in rows if r.planner == "tangent" and r.solved)
    assert isinstance(row, PlanningRow) and row["planner"] == row.planner  # by name too
    assert isinstance(row.path, list) and isinstance(row.params, dict)  # not JSON text
    assert len(row.start_goal) == 2 and all(len(o) == 3 for o in row.obstacles)
    with pytest.raises(dataclasses.FrozenInstanceError):
        row.length = 0.0
    with pytest.raises(KeyError):
        row["no_such_column"]


def test_an_older_or_newer_databases_columns_read_into_the_rows_fields(tmp_path):
    from arena_planners.arena.compare.rows import MatchRow

    db = tmp_path / "results.sqlite"
    store = Store(db)
    store.add(MatchRow("t", "m", "course", outcome="hit", attacker_spec={"tactic": "attack"}))
    store.db.execute("ALTER TABLE match ADD COLUMN from_the_future TEXT")
    store.db.commit()
    (row,) = store.rows("match")
    assert row.attacker_spec == {"tactic": "attack"} and row.outcome == "hit"
    assert not hasattr(row, "from_the_future")  # a column this version does not know
    assert row.recoveries is None  # (a field stored empty keeps None)
