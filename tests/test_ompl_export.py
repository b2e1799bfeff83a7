"""Planner Arena export: OMPL logs converted by OMPL's own script."""

import sqlite3

from arena_planners.arena.cli import main
from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import runner
from arena_planners.arena.compare.ompl_export import STATUS_ENUM
from arena_planners.arena.compare.store import Store


def test_export_builds_the_database_planner_arena_reads(tmp_path, small_config):
    config = cfg.parse(small_config, "small")
    store = Store(tmp_path / "results.sqlite")
    runner.run(config, store, workers=2, quiet=True)
    rows = store.rows("planning")
    store.close()
    out = tmp_path / "export"
    assert (
        main(
            [
                "export-ompl",
                str(tmp_path / "results.sqlite"),
                "--out",
                str(out),
                "--version",
                "OMPL 2.0.1",
            ]
        )
        == 0
    )
    logs = sorted(p.name for p in out.glob("*.log"))
    assert logs == ["plan-small-course.log", "plan-small-trap.log"]  # one per family
    db = sqlite3.connect(out / "benchmark.db")

    def columns(table):
        return [r[1] for r in db.execute(f"PRAGMA table_info({table})")]

    assert columns("experiments")[:12] == [
        "id",
        "name",
        "totaltime",
        "timelimit",
        "memorylimit",
        "runcount",
        "version",
        "hostname",
        "cpuinfo",
        "date",
        "seed",
        "setup",
    ]
    assert columns("plannerConfigs") == ["id", "name", "settings"]
    assert columns("enums") == ["name", "value", "description"]
    assert columns("runs")[:3] == ["id", "experimentid", "plannerid"]
    assert {"time", "solved", "status", "length"} <= set(columns("runs"))
    assert columns("progress")[0] == "runid"
    versions = {v for (v,) in db.execute("SELECT version FROM experiments")}
    assert versions == {"OMPL 2.0.1"}  # grouped with OMPL's own benchmarks of that version
    enum = db.execute("SELECT value, description FROM enums WHERE name = 'status'").fetchall()
    assert len(enum) == len(STATUS_ENUM)
    planners = {n for (n,) in db.execute("SELECT name FROM plannerConfigs")}
    assert planners == {"asia", "asia-escape", "rrtconnect(max_checks=400)"}
    # every stored run is there, with its time and status
    runs = db.execute(
        "SELECT p.name, r.seed, r.time, r.status, e.name FROM runs r JOIN "
        "plannerConfigs p ON r.plannerid = p.id JOIN experiments e ON "
        "r.experimentid = e.id"
    ).fetchall()
    assert len(runs) == len(rows) == 12
    stored = {(r["planner"], r["seed"], "plan-small-" + r["family"]): r for r in rows}
    for name, seed, t, status, exp in runs:
        row = stored[name, seed, exp]
        assert abs(t - row["time"]) < 1e-9
        assert STATUS_ENUM[status] == row["status"]


def test_an_edited_database_is_a_clear_error_and_odd_names_stay_one_word(
    tmp_path, small_config, capsys
):
    config = cfg.parse(small_config, "small")
    db = tmp_path / "results.sqlite"
    store = Store(db)
    runner.run(config, store, workers=2, quiet=True)
    store.close()
    con = sqlite3.connect(db)
    con.execute(
        "UPDATE planning SET planner = '![x](/etc/passwd) two\nlines' WHERE planner = 'asia'"
    )
    con.commit()
    assert main(["export-ompl", str(db), "--out", str(tmp_path / "a")]) == 0
    log = (tmp_path / "a" / "plan-small-course.log").read_text().splitlines()
    assert "![x](/etc/passwd)_two_lines" in log  # one line, one word, as OMPL reads names
    con.execute("UPDATE planning SET params = '{not json' WHERE planner = 'asia-escape'")
    con.commit()
    con.close()
    assert main(["export-ompl", str(db), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "results.sqlite: planning row" in err and "params is not a JSON table" in err
    assert "Traceback" not in err
