"""The comparison harness: configs, resumable sweeps, failure recording, reports."""

import math
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.arena.cli import main
from arena_planners.arena.compare import config as cfg
from arena_planners.arena.compare import report, runner
from arena_planners.arena.compare.rows import MatchRow
from arena_planners.arena.compare.store import Store
from arena_planners.planners import Plan, Planner

from .conftest import planning_toml


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ('"asia", "asia-escape"', '"asia", "astar"'),
            r"experiment\[0\]\.planners\[1\]: unknown planner 'astar'; available",
        ),
        (
            ("max_checks = 400", "max_chekcs = 400"),
            r"planners\[2\]: unknown parameters \['max_chekcs'\]",
        ),
        (
            ('["course", "trap"]', '["course", "maze"]'),
            r"experiment\[0\]\.families: unknown family 'maze'; allowed",
        ),
        (
            ("time_limit = 0.2", 'time_limit = "fast"'),
            r"experiment\[0\]\.time_limit must be a finite number",
        ),
        (("time_limit = 0.2", "time_limit = inf"), r"time_limit must be a finite number > 0"),
        (("robot_radius = 40.0", "robot_radius = 1000.0"), r"robot_radius .* <= 200"),
        (("seeds = 2", "seeds = 1000000000"), r"seeds: at most 100000 seeds"),
        (('name = "plan-small"', 'name = "../../elsewhere/x"'), r"experiment\[0\]\.name must be"),
        (('name = "plan-small"', 'name = "a/b"'), r"no path separators"),
        (('name = "duel"', 'name = "duel"\nnoise = inf'), r"noise must be a finite number"),
        (('name = "duel"', 'name = "duel"\nnoise = 17'), r"noise must be at most 16 grey levels"),
        (("seeds = 2", "seeds = -2"), r"experiment\[0\]\.seeds must be"),
        (('kind = "planning"', 'kind = "race"'), r"kind must be one of \['planning', 'match'\]"),
        (('tactic = "idle"', 'tactic = "dance"'), r"hiders\[0\]\.tactic: unknown 'dance'"),
        (("robot_radius = 40.0", "robot_radius = 40.0\ncolour = 1"), r"unknown keys \['colour'\]"),
    ],
)
def test_config_errors_name_the_file_and_key(tmp_path, edit, message, small_config):
    path = tmp_path / "bad.toml"
    path.write_text(small_config.replace(*edit))
    with pytest.raises(cfg.ConfigError, match=message) as info:
        cfg.load(path)
    assert str(path) in str(info.value)


def test_default_config_is_valid_and_printable(capsys):
    assert main(["compare", "--print-default-config"]) == 0
    printed = capsys.readouterr().out
    config = cfg.parse(printed, "printed")
    assert {e.kind for e in config.experiments} == {"planning", "match"}


def test_same_config_same_rows(tmp_path, small_config, key_rows):
    config = cfg.parse(small_config, "small")
    for name in ("a", "b"):
        store = Store(tmp_path / name / "results.sqlite")
        counts = runner.run(config, store, workers=2, quiet=True)
        assert counts["ok"] == len(runner.trials(config)) == 13
        store.close()
    assert key_rows(tmp_path / "a" / "results.sqlite") == key_rows(
        tmp_path / "b" / "results.sqlite"
    )


KILLER = """
import os
import signal

from arena_planners import planners
from arena_planners.planners.asia import ASIA

ARMED = {armed!r}


class Killer(ASIA):
    # the first plan of seed 1 kills the sweep (this trial runs in its forked child), once
    def _plan(self, problem):
        if problem.seed == 1 and os.path.exists(ARMED):
            os.remove(ARMED)
            os.kill(os.getppid(), signal.SIGKILL)
        return super()._plan(problem)


planners.register("killer", Killer, overwrite=True)
"""


def test_a_killed_sweep_resumes_to_the_same_rows(tmp_path, small_config, key_rows):
    # SIGKILL at a known trial: the one-worker sweep dies in the first trial of seed 1
    armed = tmp_path / "armed"
    (tmp_path / "killer_planners.py").write_text(KILLER.format(armed=str(armed)))
    text = small_config.replace("[run]", '[run]\nimports = ["killer_planners"]').replace(
        '"asia", "asia-escape"', '"killer", "asia-escape"'
    )
    conf = tmp_path / "small.toml"
    conf.write_text(text)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), *sys.path]))
    args = [sys.executable, "-m", "arena_planners.arena", "compare", "--config", str(conf),
            "--quiet", "--no-report", "--workers", "1"]  # fmt: skip
    full = subprocess.run([*args, "--out", str(tmp_path / "full")], env=env, capture_output=True)
    assert full.returncode == 0, full.stderr.decode()[-2000:]
    armed.write_text("")
    part = tmp_path / "part"
    killed = subprocess.run([*args, "--out", str(part)], env=env, capture_output=True)
    assert killed.returncode == -signal.SIGKILL and not armed.exists()
    db = part / "results.sqlite"
    seeds = [r[0] for r in sqlite3.connect(db).execute("SELECT seed FROM planning")]
    # trials run seed-first, experiments by name: seed 0's 6 plans, then seed 1's match
    # (its row stored unless the kill, from the next trial's child, came first: the worker
    # thread moves on while this process stores it; then it runs again on resuming)
    assert sorted(seeds) == [0] * 6
    matches = sqlite3.connect(db).execute("SELECT COUNT(*) FROM match").fetchone()[0]
    assert matches in (0, 1)
    resumed = subprocess.run([*args, "--out", str(part)], env=env, capture_output=True, text=True)
    stored = 6 + matches
    assert resumed.returncode == 0
    assert (
        f"({stored} already stored; {13 - stored} attempted: {13 - stored} succeeded, 0 failed)"
        in resumed.stdout
    )
    assert key_rows(db) == key_rows(tmp_path / "full" / "results.sqlite")
    ids = [r[0] for r in sqlite3.connect(db).execute("SELECT trial_id FROM planning")]
    assert len(ids) == len(set(ids)) == 12


class Raises(Planner):
    def _plan(self, problem):
        raise RuntimeError("this planner is broken")


class Hangs(Planner):
    def _plan(self, problem):
        while True:
            time.sleep(0.1)


class Straight(Planner):
    def _plan(self, problem):
        path = np.array([problem.start[:2], problem.goal[:2]])
        length = float(np.hypot(*(path[1] - path[0])))
        return Plan(solved=True, path=path, length=length, time=0.0, status="exact")


@pytest.fixture
def user_planners():
    for name, cls in (("test-raises", Raises), ("test-hangs", Hangs), ("test-straight", Straight)):
        planners.register(name, cls, overwrite=True)
    yield
    for name in ("test-raises", "test-hangs", "test-straight"):
        planners.registry.PLANNERS.unregister(name)


def test_a_sweep_whose_every_trial_failed_exits_non_zero(
    tmp_path, user_planners, small_config, capsys
):
    text = small_config.replace(
        '"asia", "asia-escape", { name = "rrtconnect", params = { max_checks = 400 } }',
        '"test-raises"',
    ).replace("seeds = 2", "seeds = 1")
    text = text[: text.index('[[experiment]]\nname = "duel"')]
    conf = tmp_path / "broken.toml"
    conf.write_text(text)
    code = main(["compare", "--config", str(conf), "--out", str(tmp_path / "o"), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 1, err
    assert "2 attempted: 0 succeeded, 2 failed" in out and "every trial attempted failed (2)" in err
    assert (tmp_path / "o" / "report.md").is_file()  # the report still says what failed


def test_raising_and_hanging_planners_are_recorded_as_failed(tmp_path, user_planners, small_config):
    text = (
        small_config.replace("trial_timeout = 60.0", "trial_timeout = 8.0")
        .replace(
            '"asia", "asia-escape", { name = "rrtconnect", params = { max_checks = 400 } }',
            '"test-raises", "test-hangs", "test-straight"',
        )
        .replace("seeds = 2", "seeds = 1")
    )
    text = text[: text.index('[[experiment]]\nname = "duel"')]  # planning only: fast trials
    config = cfg.parse(text, "user")
    store = Store(tmp_path / "results.sqlite")
    counts = runner.run(config, store, workers=2, quiet=True)
    rows = {(r["planner"], r["family"]): r for r in store.rows("planning")}
    assert counts["failed"] == 4 and counts["ok"] == 2  # 2 families x (raises, hangs)
    for fam in ("course", "trap"):
        assert rows["test-raises", fam]["ok"] == 0
        assert "this planner is broken" in rows["test-raises", fam]["error"]
        assert rows["test-hangs", fam]["ok"] == 0
        assert rows["test-hangs", fam]["error"].startswith("timeout")
        # and where it was stuck: the hanging planner's own loop
        assert "stuck at" in rows["test-hangs", fam]["error"]
        assert "test_compare.py" in rows["test-hangs", fam]["error"]
        assert rows["test-straight", fam]["ok"] == 1
    # a straight line through obstacles: solved by its own account, and the harness sees
    # that it cuts an obstacle between its points
    assert rows["test-straight", "trap"]["cuts_obstacle"] == 1
    md, page = report.build(store, tmp_path, text)
    assert "this planner is broken" in md.read_text()


def test_the_report_names_every_planner_and_experiment(tmp_path, small_config):
    conf = tmp_path / "small.toml"
    conf.write_text(small_config)
    out = tmp_path / "out"
    assert main(["compare", "--config", str(conf), "--out", str(out), "--quiet"]) == 0
    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    for name in ("plan-small", "duel", "asia", "asia-escape", "rrtconnect(max_checks=400)", "idle"):
        assert name in md and name in page
    assert "data:image/png;base64," in page and (out / "figures").is_dir()
    assert "Wilson" in md and "| rank | planner |" in md
    assert "## Matches: the hider's side" in md and (out / "figures" / "matches.png").is_file()
    assert main(["report", str(out / "results.sqlite")]) == 0
    fresh = tmp_path / "new" / "folder"  # a report into a folder that does not exist yet
    assert main(["report", str(out / "results.sqlite"), "--out", str(fresh)]) == 0
    assert (fresh / "report.md").is_file()


def test_the_hiders_scores():
    from arena_planners.arena.compare import metrics
    from arena_planners.arena.compare.summaries import match_summary
    from arena_planners.arena.match import STAGES

    def row(winner, time, hit, ok=True):
        r = dict(experiment="m", attacker="a", hider="h", ok=ok, winner=winner, time=time)
        r.update(hit=hit, time_to_hit=time if hit else None, collisions=1, out_of_bounds=0)
        r.update(recoveries=2, planned_manoeuvres=1, mpc_median_ms=None)
        r.update({f"ms_{s}": 0.1 for s in STAGES})
        return r

    rows = [row("attacker", 3.0, 1), row("hider", 30.0, 0), row("hider", 30.0, 0)]
    rows += [row("attacker", 12.0, 0), row(None, None, None, ok=False)]  # out of bounds; failed
    (m,) = match_summary(rows)
    assert (m["survived"], m["matches"], m["failed_trials"]) == (2, 5, 1)
    assert m["survival"] == 0.5 and (m["survival_lo"], m["survival_hi"]) == metrics.wilson(2, 4)
    assert m["time_survived"] == 21.0  # the median of 3, 30, 30, 12
    assert m["recoveries"] == 8 and m["planned_manoeuvres"] == 4 and m["hits"] == 1


def test_rows_carry_the_config_hash_versions_and_mpc_statistics(tmp_path, small_config):
    # (a contested start: no line of fire at first, so the MPC drives to one; from the
    # course's it turns where it stands and fires without a solve)
    text = small_config.replace(
        'planner = "asia"\nperception = "truth"',
        'planner = "asia"\nperception = "truth"\ncontroller = "mpc"',
    ).replace('families = ["course"]\nseeds = [1]', 'families = ["contested"]\nseeds = [1]')
    config = cfg.parse(text, "mpc")
    store = Store(tmp_path / "results.sqlite")
    runner.run(config, store, workers=2, quiet=True)
    for r in store.rows("planning") + store.rows("match"):
        assert r["config_hash"] == config.hash and "ompl" in r["versions"]
    (duel,) = store.rows("match")
    assert duel["mpc_solves"] > 0 and duel["mpc_median_ms"] > 0


def test_run_imports_register_a_users_planner(tmp_path, monkeypatch, small_config):
    (tmp_path / "my_planners.py").write_text(
        "import numpy as np\n"
        "from arena_planners import planners\n"
        "from arena_planners.planners import Plan, Planner\n\n"
        "class Line(Planner):\n"
        "    def _plan(self, problem):\n"
        "        path = np.array([problem.start[:2], problem.goal[:2]])\n"
        "        length = float(np.hypot(*(path[1] - path[0])))\n"
        "        return Plan(solved=True, path=path, length=length, time=0.0, status='exact')\n\n"
        "planners.register('my-line', Line, overwrite=True)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    text = small_config.replace("[run]", '[run]\nimports = ["my_planners"]').replace(
        '"asia", "asia-escape"', '"my-line", "asia"'
    )
    config = cfg.parse(text, "mine")
    try:
        store = Store(tmp_path / "results.sqlite")
        runner.run(config, store, workers=2, quiet=True)
        assert {r["planner"] for r in store.rows("planning")} >= {"my-line"}
        bad = text.replace("my_planners", "no_such_module")
        with pytest.raises(cfg.ConfigError, match="run.imports: cannot import 'no_such_module'"):
            cfg.parse(bad, "bad")
    finally:
        planners.registry.PLANNERS.unregister("my-line")


def test_an_older_database_gains_the_columns_added_since(tmp_path):
    path = tmp_path / "results.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE match (trial_id TEXT PRIMARY KEY, outcome TEXT)")  # no recoveries
    db.execute("INSERT INTO match VALUES ('old', 'hit')")
    db.commit()
    db.close()
    store = Store(path)
    store.add(MatchRow("new", "matches", "course", outcome="timeout", recoveries=3))
    rows = dict(store.db.execute("SELECT trial_id, recoveries FROM match").fetchall())
    assert rows == {"old": None, "new": 3}
    assert store.done() == {"old", "new"}


TINY = """
[run]
{run}

[[experiment]]
name = "plan"
kind = "planning"
families = ["course"]
seeds = 1
time_limit = 0.1
planners = [{planners}]
"""


@pytest.mark.parametrize("out", ["../elsewhere", "/tmp/anywhere", "a/../../b", ""])
def test_run_out_must_stay_inside_the_configs_folder(out):
    with pytest.raises(cfg.ConfigError, match=r"run\.out must be a relative folder inside"):
        cfg.parse(TINY.format(run=f"out = {out!r}", planners='"asia"'), "c.toml", folder=".")


def test_run_out_is_relative_to_the_config_and_imports_load_from_beside_it(tmp_path):
    # the installed `arena` script, run from another folder, with no PYTHONPATH
    script = os.path.join(os.path.dirname(sys.executable), "arena")
    assert os.path.exists(script), "the install puts the arena script beside its Python"
    project = tmp_path / "project"
    project.mkdir()
    (project / "beside_planners.py").write_text(
        "from arena_planners import planners\n"
        "from arena_planners.planners.tangent_graph import TangentGraph\n"
        "class Mine(TangentGraph):\n    pass\n"
        "planners.register('beside', Mine)\n"
    )
    (project / "c.toml").write_text(
        TINY.format(run='out = "results"\nimports = ["beside_planners"]', planners='"beside"')
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run(
        [script, "compare", "--config", str(project / "c.toml"), "--quiet"],
        cwd=elsewhere, env=env, capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert "(0 already stored; 1 attempted: 1 succeeded, 0 failed)" in done.stdout
    rows = Store(project / "results" / "results.sqlite").rows("planning")
    assert [(r["planner"], r["ok"], r["solved"]) for r in rows] == [("beside", 1, 1)]
    assert (project / "results" / "report.html").is_file() and not list(elsewhere.iterdir())


def test_a_report_from_an_old_database_writes_only_inside_its_folder(tmp_path):
    # a database written before names were checked: its experiment name climbs out
    store = Store(tmp_path / "db" / "results.sqlite")
    store.add(MatchRow("m1", "../../escaped/x", "course", outcome="hit", hit=1, attacker="a",
                       hider="h", time=1.0))  # fmt: skip
    runner.run(cfg.parse(TINY.format(run="", planners='"asia"')), store, quiet=True)
    con = store.db
    con.execute("UPDATE planning SET experiment = '../../escaped/y'")
    con.commit()
    out = tmp_path / "db" / "report"
    report.build(store, out)
    written = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert written and all(p.resolve().is_relative_to((tmp_path / "db").resolve()) for p in written)
    assert not (tmp_path / "escaped").exists()
    assert any("escaped" in p.name for p in (out / "figures").iterdir())


def test_ompl_logs_from_an_old_database_stay_inside_their_folder(tmp_path):
    from arena_planners.arena.compare.ompl_export import write_logs

    store = Store(tmp_path / "db" / "results.sqlite")
    runner.run(cfg.parse(TINY.format(run="", planners='"asia"')), store, quiet=True)
    store.db.execute("UPDATE planning SET experiment = '../../../escaped'")
    store.db.commit()
    out = tmp_path / "db" / "logs"
    (path,) = write_logs(store.rows("planning"), out, "OMPL 2.0.1")
    assert path.parent == out and path.is_file() and not (tmp_path / "escaped-course.log").exists()


def budgeted(budget="{ checks = 3000 }") -> str:
    """Nine planners on a check budget (written as given) with a time limit that never
    bites (trajopt: its restarts and iterations bound it)."""
    return planning_toml(
        "by-checks", ["course", "cluttered"], 2, 5.0,
        ["rrtconnect", "rrtstar", "informedrrtstar", "bitstar", "asia", "fmt", "prm",
         "prmstar", "trajopt"], budget,
    )  # fmt: skip


def test_a_check_budgeted_sweep_repeats_exactly(tmp_path, key_rows):
    config = cfg.parse(budgeted(), "budgeted")
    for run in ("a", "b"):
        store = Store(tmp_path / run / "results.sqlite")
        runner.run(config, store, workers=2, quiet=True)
        store.close()
    a, b = key_rows(tmp_path / "a" / "results.sqlite"), key_rows(tmp_path / "b" / "results.sqlite")
    assert len(a["planning"]) == 36 and all(r["ok"] for r in a["planning"])
    assert not any(r["clock_bound"] for r in a["planning"])  # the budget, never the clock
    assert sum(r["solved"] for r in a["planning"]) >= 30  # ASIA fails some, the same each time
    assert a["planning"] == b["planning"]
    rows = Store(tmp_path / "a" / "results.sqlite").rows("planning")
    for r in rows:
        assert r["budget"] == {"checks": 3000}  # read back as a table, not JSON text
        if r["planner"] in ("rrtstar", "informedrrtstar"):  # anytime: they spend it all
            # the budget, then the simplifier's own (at most as many again)
            assert 3000 <= r["collision_checks"] <= 2 * 3000


@pytest.mark.parametrize(
    "budget", ["{ checks = 0 }", "{ seconds = 1 }", "3000", '{ checks = "many" }']
)
def test_a_bad_budget_is_named(budget):
    assert cfg.budgeted("asia", {}, {"checks": 10}) == {}  # counted in iterations, not checks
    assert cfg.budgeted("prm", {}, {"checks": 10}) == {"max_checks": 10}
    assert cfg.budgeted("rrtstar", {}, {"checks": 10}) == {"max_checks": 10}
    assert cfg.budgeted("rrtstar", {"max_checks": 5}, {"checks": 10}) == {"max_checks": 5}
    with pytest.raises(cfg.ConfigError, match=r"experiment\[0\]\.budget"):
        cfg.parse(budgeted(budget), "c.toml")


def test_the_median_interval_is_the_textbooks_and_covers():
    from arena_planners.arena.compare.metrics import median_interval

    # n = 100: the 40th and 61st values (the binomial table's 95 % ranks)
    assert median_interval(range(1, 101)) == (40.0, 61.0)
    assert all(math.isnan(v) for v in median_interval([]))
    assert math.isnan(median_interval([1.0, 2.0])[0])  # too few for a bound
    # exact coverage: the chance that the median lies outside is at most about 5 %
    for n in (10, 25, 50, 99, 200):
        lo, hi = median_interval(range(1, n + 1))
        lo, hi = int(lo), int(hi)
        below = sum(math.comb(n, j) for j in range(lo)) / 2**n  # fewer than lo under it
        above = sum(math.comb(n, j) for j in range(hi, n + 1)) / 2**n
        assert below + above <= 0.06, (n, lo, hi)


def test_teams_are_ranked_with_intervals():
    from arena_planners.arena.compare.summaries import match_ranking

    def row(attacker, hider, seed, hit, time):
        return dict(experiment="m", attacker=attacker, hider=hider, family="f", seed=seed,
                    ok=True, hit=hit, time=time, time_to_hit=time if hit else None,
                    winner="attacker" if hit else "hider")  # fmt: skip

    rows = [row("sure", "idle", i, 1, 1.0 + 0.01 * i) for i in range(40)]
    rows += [row("slow", "idle", i, 1, 5.0 + 0.01 * i) for i in range(40)]
    rows += [row("also-slow", "idle", i, 1, 5.0 + 0.01 * (39 - i)) for i in range(40)]
    rows += [row("poor", "idle", i, i % 4 == 0, 30.0) for i in range(40)]
    ranked = match_ranking(rows, "attacker")
    assert [t["team"] for t in ranked[:1] + ranked[3:]] == ["sure", "poor"]
    assert {ranked[1]["team"], ranked[2]["team"]} == {"slow", "also-slow"}
    # the Kaplan-Meier median of 40 hits at 1.00 .. 1.39 s; "poor" hits 1 in 4: never half
    assert ranked[0]["time"] == pytest.approx(1.19) and ranked[3]["time"] == math.inf
    assert ranked[0]["rate"] == 1.0 and ranked[3]["rate"] == 0.25
    # sooner on all 40 seeds: apart; the two slow ones trade wins: not apart, one rank
    assert ranked[0]["apart"] and ranked[0]["against_next"]["wins"] == 40
    assert not ranked[1]["apart"] and ranked[1]["rank"] == ranked[2]["rank"] == 2
    assert ranked[2]["apart"] and ranked[3]["rank"] == 4
    assert ranked[0]["time_lo"] <= ranked[0]["time"] <= ranked[0]["time_hi"]
    (hider,) = match_ranking(rows, "hider")
    assert hider["wins"] == 30 and hider["matches"] == 160


@pytest.mark.parametrize(
    "perceptions, vision",
    [(("truth", "truth"), False), (("truth", "vision"), True), ((None, "truth"), True)],
)
def test_a_sweep_seen_by_the_truth_alone_warms_no_vision_kernel(monkeypatch, perceptions, vision):
    # the parent loads (in a fresh environment: compiles, a minute) vision's kernels only
    # when a team of the match perceives through vision (a team that names no perception
    # does: vision is the default)
    from arena_planners.arena.compare.trials import MatchTrial

    asked = []
    monkeypatch.setattr(runner, "_warm_kernels", lambda vision: asked.append(vision))
    a, b = ({"planner": "tangent"} | ({"perception": p} if p else {}) for p in perceptions)
    trial = MatchTrial("m", "course", 0, attacker="a", hider="h", attacker_spec=a, hider_spec=b)
    runner.prepare(trial)
    assert asked == [vision]
