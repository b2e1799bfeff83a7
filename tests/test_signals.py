"""Signals to a running sweep: its trial processes die with it, and what it stored stays."""

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

SLEEPY = textwrap.dedent(
    """
    import time

    from arena_planners import planners
    from arena_planners.planners.base import Planner
    from arena_planners.planners.problem import Plan


    class Sleepy(Planner):
        name = "sleepy"

        def _plan(self, problem):
            time.sleep(300)  # far past the signal, far short of the trial timeout


    planners.register("sleepy", Sleepy, overwrite=True)
    """
)

CONFIG = """
[run]
trial_timeout = 600.0
imports = ["sleepy"]
workers = 2

[[experiment]]
name = "p"
kind = "planning"
families = ["course"]
seeds = 6
time_limit = 1.0
planners = ["tangent", "sleepy"]
"""


def _descendants(pid: int) -> set[int]:
    """The processes below ``pid``, from /proc."""
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = (task / "children").read_text().split()
            except OSError:
                continue
            for k in map(int, kids):
                if k not in out:
                    out.add(k)
                    todo.append(k)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie has ended; only its parent has not reaped it


def _rows(db: Path) -> int:
    try:
        con = sqlite3.connect(db)
        n = con.execute("SELECT count(*) FROM planning WHERE ok = 1").fetchone()[0]
        con.close()
        return n
    except sqlite3.Error:
        return 0


def _started(tmp_path):
    """``arena compare`` on the sleepy config in a session of its own, once both workers
    are stuck in a sleepy trial with a finished row stored: ``(process, trials, rows)``."""
    (tmp_path / "sleepy.py").write_text(SLEEPY)
    (tmp_path / "c.toml").write_text(CONFIG)
    db = tmp_path / "out" / "results.sqlite"
    cmd = [sys.executable, "-m", "arena_planners.arena", "compare", "--config", "c.toml",
           "--out", "out", "--quiet", "--no-report"]  # fmt: skip
    sweep = subprocess.Popen(
        cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group, as a terminal gives a command
    )  # fmt: skip
    deadline = time.monotonic() + 60
    trials: set[int] = set()
    while time.monotonic() < deadline:
        trials = {p for p in _descendants(sweep.pid) if _alive(p)}
        if len(trials) >= 2 and _rows(db) >= 1:
            break
        time.sleep(0.2)
    stored = _rows(db)
    assert stored >= 1 and len(trials) >= 2, "the sweep did not reach its sleepy trials"
    return sweep, trials, stored


def _cleanup(sweep) -> None:
    if sweep.poll() is None:
        sweep.kill()
    for p in _descendants(sweep.pid):
        try:
            os.kill(p, signal.SIGKILL)
        except OSError:
            pass


def _gone(trials) -> bool:
    end = time.monotonic() + 10
    while time.monotonic() < end and any(_alive(p) for p in trials):
        time.sleep(0.1)
    return not [p for p in trials if _alive(p)]


@pytest.mark.parametrize("presses", [1, 2])
def test_ctrl_c_keeps_what_finished_and_a_second_one_quits_at_once(tmp_path, presses):
    sweep, trials, stored = _started(tmp_path)
    try:
        for _ in range(presses):  # Ctrl-C: SIGINT to the terminal's whole process group
            os.killpg(sweep.pid, signal.SIGINT)
            time.sleep(0.05)
        sweep.wait(timeout=30)
        err = sweep.stderr.read().decode()
        assert "Traceback" not in err, err
        assert sweep.returncode in (130, -signal.SIGINT)
        if presses == 1:
            assert sweep.returncode == 130 and "interrupted" in err
        assert _gone(trials)
        assert _rows(tmp_path / "out" / "results.sqlite") >= stored
    finally:
        _cleanup(sweep)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_a_killed_sweep_leaves_no_trial_running_and_keeps_its_rows(tmp_path, sig):
    sweep, trials, stored = _started(tmp_path)
    db = tmp_path / "out" / "results.sqlite"
    try:
        os.kill(sweep.pid, sig)
        sweep.wait(timeout=30)
        assert _gone(trials)  # no trial outlives the sweep
        assert _rows(db) >= stored  # every finished row kept
    finally:
        _cleanup(sweep)


FIRST_QUICK = textwrap.dedent(
    """
    import os
    import time

    from arena_planners import planners
    from arena_planners.planners.base import Planner


    class FirstQuick(Planner):
        name = "first-quick"

        def _plan(self, problem):
            try:  # exactly one trial, the first to get here, ends at once (a failed row)
                os.close(os.open(os.environ["FIRST_QUICK_FLAG"], os.O_CREAT | os.O_EXCL))
            except FileExistsError:
                time.sleep(300)  # the others sleep far past any test
            raise RuntimeError("the quick one")


    planners.register("first-quick", FirstQuick, overwrite=True)
    """
)


@pytest.mark.parametrize("stop", [KeyboardInterrupt, OSError], ids=["ctrl-c", "store-fails"])
def test_an_interrupted_sweep_leaves_no_trial_running(tmp_path, monkeypatch, stop):
    """Ctrl-C in the middle of a sweep, in process (or a store that fails: a full disk):
    every trial child is gone when ``run`` raises, the one still sleeping too (a thread
    waiting for it would hold the process's exit up to the trial's timeout: a trial forked
    just after the signal never received it), and no worker thread is left."""
    import threading

    from arena_planners.arena.compare import config as config_module
    from arena_planners.arena.compare import runner
    from arena_planners.arena.compare.store import Store
    from arena_planners.core import isolation

    (tmp_path / "first_quick.py").write_text(FIRST_QUICK)
    monkeypatch.setenv("FIRST_QUICK_FLAG", str(tmp_path / "flag"))
    text = CONFIG.replace('imports = ["sleepy"]', 'imports = ["first_quick"]').replace(
        'planners = ["tangent", "sleepy"]', 'planners = ["first-quick"]'
    )
    cfg = config_module.parse(text, folder=tmp_path)

    class Interrupted(Store):
        def add(self, row):
            # the first row (the quick trial's) stored; once the other worker's trial is
            # running, Ctrl-C
            deadline = time.monotonic() + 30
            while len(isolation._LIVE) < 1 and time.monotonic() < deadline:
                time.sleep(0.05)
            running.update(isolation._LIVE)
            super().add(row)
            raise stop

    running: set[int] = set()

    store = Interrupted(tmp_path / "r.sqlite")
    before = signal.getsignal(signal.SIGINT)  # (the runner leaves a second Ctrl-C fatal)
    with pytest.raises(stop):
        runner.run(cfg, store, workers=2, quiet=True)
    try:
        assert running  # a trial was running when Ctrl-C came
        assert _gone(running) and not isolation._LIVE  # every one forked was waited for
        assert not [t for t in threading.enumerate() if t.name.startswith("trial")]
        assert _rows(tmp_path / "r.sqlite") == 0 and store.failed()  # the quick one, kept
    finally:
        signal.signal(signal.SIGINT, before)
        isolation.allow_children()
        store.close()
