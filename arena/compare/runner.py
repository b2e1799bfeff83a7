"""Sweeps: every trial of a config, run in worker processes, each result stored as it comes.

A trial is a plain dict (picklable, hashable as JSON) and :func:`run_isolated` turns one
into one result row in a forked child: the same function runs on local worker threads or on
a Dask cluster's workers, through a ``concurrent.futures`` executor either way. A trial that
raises, crashes or outlives its time budget is recorded as failed with the reason, and the
sweep goes on.
Trials already in the results database are skipped, so an interrupted sweep resumes.
"""

from __future__ import annotations

import faulthandler
import gc
import hashlib
import importlib
import math
import os
import pickle
import select
import signal
import struct
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor, as_completed

import numpy as np

from arena.compare import metrics
from arena.compare.config import Config, canonical
from arena.compare.store import Store, versions
from planners import isolation


def trials(config: Config) -> list[dict]:
    """Every trial of ``config``, ordered seed-first so that every planner (and pairing)
    has results early in a long sweep."""
    out = []
    for exp in config.experiments:
        for seed in exp.seeds:
            for family in exp.families:
                if exp.kind == "planning":
                    for p in exp.planners:
                        out.append(
                            {
                                "kind": "planning",
                                "experiment": exp.name,
                                "family": family,
                                "seed": seed,
                                "planner": p.name,
                                "label": p.label,
                                "params": p.params,
                                "robot_radius": exp.robot_radius,
                                "time_limit": exp.time_limit,
                            }
                        )
                else:
                    for a_name, a in exp.attackers:
                        for h_name, h in exp.hiders:
                            out.append(
                                {
                                    "kind": "match",
                                    "experiment": exp.name,
                                    "family": family,
                                    "seed": seed,
                                    "attacker": a_name,
                                    "hider": h_name,
                                    "attacker_spec": _team_dict(a),
                                    "hider_spec": _team_dict(h),
                                    "time_limit": exp.time_limit,
                                    "control_period": exp.control_period,
                                    "noise": exp.noise,
                                    "lighting": exp.lighting,
                                }
                            )
    for t in out:
        t["imports"] = list(config.imports)  # a cluster worker imports them too
        t["trial_id"] = trial_id(t)
    return sorted(out, key=lambda t: (t["seed"], t["experiment"]))


def _team_dict(team) -> dict:
    from dataclasses import asdict

    return asdict(team)


def trial_id(trial: dict) -> str:
    """A trial's identity: the hash of everything that decides its result."""
    spec = {k: v for k, v in trial.items() if k not in ("trial_id", "label")}
    return hashlib.sha1(canonical(spec).encode()).hexdigest()[:16]


def run_trial(trial: dict) -> dict:
    """Run one trial; returns its result row (the metrics of DESIGN.md's comparison)."""
    t0 = time.perf_counter()
    row = _run_planning(trial) if trial["kind"] == "planning" else _run_match(trial)
    row.update(
        trial_id=trial["trial_id"],
        experiment=trial["experiment"],
        family=trial["family"],
        seed=trial["seed"],
        ok=1,
        error=None,
        versions=versions(),
        wall=time.perf_counter() - t0,
    )
    return row


def _problem(t: dict):
    from arena.compare.problems import planning_problem
    from arena.game.scenarios import generate

    return planning_problem(
        generate(t["family"], t["seed"]),
        robot_radius=t["robot_radius"],
        seed=t["seed"],
        time_limit=t["time_limit"],
    )


def prepare(trial: dict) -> None:
    """One-time setup a planner would time as planning (NLP builds), done in the parent
    process before the trial's child is forked, so every child inherits it."""
    import planners

    global _warm_reference
    if trial["kind"] == "planning":
        problem = _problem(trial)
        planners.make(trial["planner"], **trial["params"]).prepare(problem)
        if not _warm_reference:  # the exact reference every planning trial runs
            planners.make("tangent").plan(problem)
            _warm_reference = True
    else:  # a match: compiled kernels loaded, planning helpers started, once
        _warm_kernels()
        for side in ("attacker_spec", "hider_spec"):
            spec = trial[side]
            planner = planners.make(
                spec.get("planner", "rrtconnect"), **spec.get("planner_params", {})
            )
            if isinstance(planner, planners.OMPLPlanner):
                planner.prepare(None)


_warm = False
_warm_reference = False
_FORK_LOCK = threading.Lock()


def _warm_kernels() -> None:
    """Load (in a fresh environment: compile) the camera's, vision's and the tactics'
    compiled kernels in this process, so that forked trials inherit them instead of each
    paying for it inside its time budget."""
    global _warm
    if _warm:
        return
    import vision
    from arena import tactics
    from arena.game.render import Camera
    from arena.game.scenarios import generate
    from arena.game.world import World

    world = World(generate("course", 0))
    frame = Camera(world).frame()
    tracker = vision.Tracker()
    tracker.track(frame)
    scene = tracker.track(frame)
    own, enemy = world.pose("A"), world.pose("B")
    tactics.hide_points(own, enemy, world.obstacles, 45.0, (0.0, 0.0, 640.0, 480.0))
    tactics.line_free(scene.free_mask, own[:2], enemy[:2], 4.0)
    _warm = True


def _run_planning(t: dict) -> dict:
    import planners

    problem = _problem(t)
    best = planners.make("tangent").plan(problem)
    plan = planners.make(t["planner"], **t["params"]).plan(problem)
    path = plan.path[:, :2] if len(plan.path) else np.zeros((0, 2))
    r, b = problem.robot_radius, problem.bounds
    return {
        "planner": t["label"],
        "planner_name": t["planner"],
        "params": t["params"],
        "robot_radius": r,
        "time_limit": t["time_limit"],
        "solved": int(plan.solved),
        "status": plan.status,
        "reason": plan.reason,
        "time": plan.time,
        "length": plan.length if plan.solved else None,
        "optimum": best.length if best.solved else None,
        "feasible": int(best.solved),
        "length_ratio": _finite(metrics.length_ratio(plan.length, best.length))
        if plan.solved
        else None,
        "min_clearance": _finite(metrics.min_clearance(path, problem.obstacles, r))
        if plan.solved
        else None,
        "turning": metrics.total_turning(path) if plan.solved else None,
        "collision_checks": int(plan.stats.get("collision_checks", 0)),
        "cuts_obstacle": int(metrics.cuts_obstacle(path, problem.obstacles, r, b))
        if plan.solved
        else 0,
        "leaves_bounds": int(metrics.leaves_bounds(path, r, b)) if plan.solved else 0,
        "path": np.round(path, 1).tolist(),
        "obstacles": problem.obstacles.tolist(),
        "start_goal": [problem.start[:2].tolist(), problem.goal[:2].tolist()],
    }


def _run_match(t: dict) -> dict:
    from arena.match import MatchSpec, Team, play

    spec = MatchSpec(
        t["family"],
        t["seed"],
        Team(**t["attacker_spec"]),
        Team(**t["hider_spec"]),
        control_period=t["control_period"],
        time_limit=t["time_limit"],
        seed=t["seed"],
        noise=t["noise"],
        lighting=t["lighting"],
    )
    result = play(spec)
    ticks = max(result.ticks, 1)
    per_tick = {f"ms_{k}": 1e3 * v / ticks for k, v in result.timings.items()}
    return {
        "attacker": t["attacker"],
        "hider": t["hider"],
        "attacker_spec": t["attacker_spec"],
        "hider_spec": t["hider_spec"],
        "noise": t["noise"],
        "lighting": t["lighting"],
        "outcome": result.outcome,
        "winner": result.winner,
        "time": result.time,
        "hit": int(result.hit),
        "time_to_hit": result.time if result.hit else None,
        "collisions": result.counts["collisions"],
        "out_of_bounds": int(result.outcome == "out_of_bounds"),
        "replans": result.counts["replans"],
        "planner_failures": result.counts["planner_failures"],
        "fallbacks": result.counts["fallbacks"],
        "recoveries": result.counts["recoveries"],
        "mpc_failures": result.counts["mpc_failures"],
        "ticks": result.ticks,
        **per_tick,
        "mpc_solves": result.mpc["solves"],
        "mpc_median_ms": result.mpc["median_ms"],
        "mpc_p95_ms": result.mpc["p95_ms"],
    }


def _finite(x: float) -> float | None:
    return x if x is not None and math.isfinite(x) else None


def failed_row(trial: dict, error: str) -> dict:
    """The row of a trial that raised, crashed or ran out of time."""
    row = {
        "trial_id": trial["trial_id"],
        "experiment": trial["experiment"],
        "family": trial["family"],
        "seed": trial["seed"],
        "ok": 0,
        "error": error,
        "versions": versions(),
    }
    if trial["kind"] == "planning":
        row.update(
            planner=trial["label"],
            planner_name=trial["planner"],
            params=trial["params"],
            robot_radius=trial["robot_radius"],
            time_limit=trial["time_limit"],
            solved=0,
            status="failed",
        )
    else:
        row.update(
            attacker=trial["attacker"],
            hider=trial["hider"],
            attacker_spec=trial["attacker_spec"],
            hider_spec=trial["hider_spec"],
        )
    return row


class _Progress:
    """A progress bar with an ETA on stderr (tqdm), quiet when asked."""

    def __init__(self, total: int, quiet: bool):
        self.bar = None
        if not quiet and total:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="trial", file=sys.stderr, dynamic_ncols=True)

    def update(self, note: str = "") -> None:
        if self.bar is not None:
            self.bar.update(1)
            if note:
                self.bar.set_postfix_str(note, refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(
    config: Config,
    store: Store,
    workers: int | None = None,
    quiet: bool = False,
    only: Iterable[dict] | None = None,
    scheduler: str | None = None,
) -> dict:
    """Run the trials of ``config`` not yet in ``store``; returns counts of what was done.

    Locally (``scheduler=None``) ``workers`` threads each run one trial at a time in a
    forked child; with ``scheduler`` (``tcp://host:8786``) a Dask cluster's workers do, via
    the cluster's ``concurrent.futures`` executor. Either way every trial goes through
    :func:`run_isolated`, and its row is stored here, in this process, as it arrives.
    """
    todo_all = list(only) if only is not None else trials(config)
    done = store.done()
    todo = [t for t in todo_all if t["trial_id"] not in done]
    counts = {"trials": len(todo_all), "skipped": len(todo_all) - len(todo), "ok": 0, "failed": 0}
    if not todo:
        return counts
    progress = _Progress(len(todo), quiet)
    executor, closer = _executor(scheduler, workers or config.workers or os.cpu_count() or 1)
    futures = {executor.submit(run_isolated, t, config.trial_timeout): t for t in todo}
    try:
        for future in as_completed(futures):
            trial = futures[future]
            try:
                row = future.result()
            except Exception as e:  # noqa: BLE001 - e.g. a cluster worker lost
                row = failed_row(trial, f"{type(e).__name__}: {e}")
            store.add(trial["kind"], dict(row, config_hash=config.hash))
            counts["ok" if row.get("ok") else "failed"] += 1
            progress.update(trial.get("label") or f"{trial['attacker']} v {trial['hider']}")
    finally:
        for future in futures:
            future.cancel()  # interrupted: what has not run reruns next time
        closer()
        progress.close()
    return counts


def _executor(scheduler: str | None, workers: int):
    """A ``concurrent.futures`` executor: local threads, or a Dask cluster's."""
    if scheduler is None:
        pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="trial")
        return pool, lambda: pool.shutdown(wait=False, cancel_futures=True)
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--scheduler needs Dask: pip install 'arena-planners[dask]'") from None
    client = Client(scheduler, timeout=10)
    return client.get_executor(pure=False), client.close


def run_isolated(trial: dict, timeout: float) -> dict:
    """Run one trial in a forked child under a wall-clock ``timeout``: the row, or a failed
    row when the trial raises, crashes or overruns. (Its one-time setup, such as building an
    NLP, happens here first, so that children inherit it rather than time it.)"""
    # One thread at a time imports, compiles and forks: a child forked while another
    # thread holds the import lock or numba's compiler lock would wait for it forever
    # (seen: a trial that raises at once, timed out while formatting its traceback).
    with _FORK_LOCK:
        for module in trial.get("imports", ()):  # the user's own planners, on any worker
            importlib.import_module(module)
        try:
            prepare(trial)
        except Exception:  # noqa: BLE001 - the trial itself will raise it, and be recorded
            pass
        read_fd, write_fd = os.pipe()
        stacks = tempfile.TemporaryFile()  # where a child that overruns says where it was
        pid = os.fork()
    if pid == 0:
        # What other threads left behind is garbage to collect here too, and its
        # finalizers may take locks those threads held at the fork, which no thread in
        # this process will release: seen, a trial stuck for its whole budget in an
        # allocation (a collection). The child collects only what it makes itself.
        gc.freeze()
        os.close(read_fd)
        faulthandler.dump_traceback_later(max(0.9 * timeout, timeout - 1.0), file=stacks)
        isolation.adopt()  # this thread's planning helper: this thread waits for us
        try:
            payload = pickle.dumps(("ok", run_trial(trial)))
        except BaseException as e:  # noqa: BLE001 - any error is a failed trial
            tb = traceback.format_exc(limit=3)
            payload = pickle.dumps(("error", f"{type(e).__name__}: {e}\n{tb}"))
        try:
            # length first: a sibling forked meanwhile by another thread may hold this
            # pipe's write end too, so the parent cannot wait for end-of-file
            view = memoryview(struct.pack("<Q", len(payload)) + payload)
            while view:
                view = view[os.write(write_fd, view) :]
        finally:
            os._exit(0)
    os.close(write_fd)
    deadline = time.monotonic() + timeout
    data = b""
    need = 8
    try:
        while len(data) < need:
            left = deadline - time.monotonic()
            ready, _, _ = select.select([read_fd], [], [], max(left, 0.0))
            if not ready:
                _kill(pid)
                where = _stuck_at(stacks)
                # the killed child's pipes may hold half an answer: close its zygotes (not
                # while another thread forks: that child would copy their lock held)
                with _FORK_LOCK:
                    isolation.discard()
                return failed_row(trial, f"timeout: over the trial budget of {timeout:g} s{where}")
            chunk = os.read(read_fd, 1 << 20)
            if not chunk:
                break
            data += chunk
            if need == 8 and len(data) >= 8:
                need = 8 + struct.unpack("<Q", data[:8])[0]
    finally:
        os.close(read_fd)
        stacks.close()
    _, status = os.waitpid(pid, 0)
    if len(data) < need or need == 8:
        sig = os.WTERMSIG(status) if os.WIFSIGNALED(status) else None
        return failed_row(trial, f"crashed (signal {sig})" if sig else "no result")
    chunks = [data[8:need]]
    tag, value = pickle.loads(b"".join(chunks))
    return value if tag == "ok" else failed_row(trial, value)


def _stuck_at(stacks) -> str:
    """The innermost frames of the overrunning child's main thread, as ``faulthandler``
    wrote them shortly before the budget ran out ("" if it did not get to)."""
    stacks.seek(0)
    lines = stacks.read().decode(errors="replace").splitlines()
    frames = [ln.strip() for ln in lines if ln.strip().startswith("File ")]
    return "; stuck at: " + " <- ".join(frames[:4]) if frames else ""


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass
