"""Anytime curves: an anytime planner's best cost over time, in the plan, the results, the
Planner Arena export (read by OMPL's own ompl_benchmark_statistics) and the report."""

import sqlite3

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.arena.cli import main
from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import runner
from arena_planners.arena.compare.plots import best_so_far
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.compare.store import Store
from arena_planners.arena.game.scenarios import generate

from .conftest import planning_toml


@pytest.mark.parametrize("name", ["rrtstar", "informedrrtstar", "bitstar"])
def test_the_progress_series_is_monotone_and_ends_at_the_final_cost(name):
    problem = planning_problem(generate("course", 1), robot_radius=40.0, seed=1, time_limit=0.1)
    plan = planners.make(name).plan(problem)
    series = plan.stats["progress"]
    times = [t for t, _ in series]
    costs = [c for _, c in series if c is not None]
    assert len(series) >= 2 and times == sorted(times) and times[0] >= 0
    assert costs == sorted(costs, reverse=True)  # the best so far never rises
    assert costs[-1] == pytest.approx(plan.raw_length)  # the cost of the path it returned
    assert plan.length <= costs[-1] + 1e-9  # then simplified


def test_a_planner_that_is_not_anytime_has_no_series():
    problem = planning_problem(generate("course", 1), robot_radius=40.0, seed=1, time_limit=0.1)
    for name in ("rrtconnect", "prm", "asia"):
        assert "progress" not in planners.make(name).plan(problem).stats


def test_best_so_far_on_a_grid():
    series = [[0.0, None], [0.02, 10.0], [0.05, 8.0], [0.07, 8.0]]
    grid = np.array([0.0, 0.01, 0.02, 0.04, 0.06, 0.1])
    got = best_so_far(series, grid)
    assert np.isnan(got[:2]).all() and got[2:].tolist() == [10.0, 10.0, 8.0, 8.0]


def anytime(families=("course",)) -> str:
    """rrtstar and rrtconnect at 0.05 s on two seeds of each family."""
    return planning_toml("any", families, 2, 0.05, ["rrtstar", "rrtconnect"])


def test_progress_is_stored_exported_and_plotted(tmp_path):
    store = Store(tmp_path / "results.sqlite")
    runner.run(cfg.parse(anytime()), store, workers=2, quiet=True)
    rows = {(r["planner"], r["seed"]): r for r in store.rows("planning")}
    store.close()
    assert rows[("rrtconnect", 0)]["progress"] is None
    stored = rows[("rrtstar", 0)]["progress"]
    assert len(stored) >= 2
    out = tmp_path / "export"
    assert main(["export-ompl", str(tmp_path / "results.sqlite"), "--out", str(out)]) == 0
    db = sqlite3.connect(out / "benchmark.db")
    columns = [r[1] for r in db.execute("PRAGMA table_info(progress)")]
    assert {"runid", "time", "best_cost"} <= set(columns)
    per_run = db.execute(
        "SELECT runs.id, COUNT(progress.time), MIN(progress.best_cost) FROM runs "
        "JOIN plannerConfigs ON runs.plannerid = plannerConfigs.id "
        "JOIN progress ON progress.runid = runs.id "
        "WHERE plannerConfigs.name = 'rrtstar' GROUP BY runs.id"
    ).fetchall()
    assert len(per_run) == 2 and all(n >= 2 for _, n, _ in per_run)
    assert sorted(c for *_, c in per_run) == pytest.approx(
        sorted(min(c for _, c in rows[("rrtstar", s)]["progress"] if c) for s in (0, 1))
    )
    assert main(["report", str(tmp_path / "results.sqlite")]) == 0
    md = (tmp_path / "report.md").read_text()
    assert "figures/any-anytime.png" in md and "figures/any-quality.png" in md


def test_the_path_map_has_a_labelled_problem_per_family_with_the_optimum(tmp_path):
    from arena_planners.arena.compare.figures import path_map

    text = anytime(["course", "cluttered"])
    store = Store(tmp_path / "results.sqlite")
    runner.run(cfg.parse(text), store, workers=2, quiet=True)
    img = path_map(store.rows("planning"), "any")
    assert img.shape == (2 * 480 + 6, 640 + 300, 3)  # two families, stacked; legends beside
    for top in (0, 486):
        frame, legend = img[top : top + 480, :640], img[top : top + 480, 640:]
        assert (legend[:40] < 200).any() and (legend[-100:] == 255).all()  # text, then blank
        # the optimum, drawn in white (the goal's white cross alone is about 50 px)
        assert (frame == 255).all(axis=2).sum() > 100
    assert path_map(store.rows("planning"), "no-such-experiment") is None


def test_trajopt_records_its_best_valid_path_over_the_iterations():
    problem = planning_problem(generate("cluttered", 1), robot_radius=40.0, seed=1, time_limit=1)
    planner = planners.make("trajopt")
    planner.prepare(problem)
    plan = planner.plan(problem)
    costs = [c for _, c in plan.stats["progress"] if c is not None]
    assert plan.solved and len(costs) >= plan.stats["solves"]
    assert costs == sorted(costs, reverse=True) and costs[-1] == pytest.approx(plan.length)
