"""Sweeps: every trial of a config run in worker processes, each row stored as it comes.

:func:`run_isolated` turns one trial (:mod:`arena.compare.trials`) into one row
(:mod:`arena.compare.rows`) in a forked child: the same function runs on local worker
threads or on a Dask cluster's workers, through a ``concurrent.futures`` executor either
way. A trial that raises, crashes or outlives its time budget is recorded as failed with
the reason, and the sweep goes on. Trials already finished in the results database are
skipped, so an interrupted sweep resumes; failed ones run again.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import math
import os
import sys
import threading
import time
import traceback
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor, as_completed

import numpy as np

from arena_planners.arena.compare import metrics
from arena_planners.arena.compare.config import Config, add_import_path, budgeted
from arena_planners.arena.compare.rows import ROWS, STAGES, MatchRow, PlanningRow, Row, versions
from arena_planners.arena.compare.store import Store
from arena_planners.arena.compare.trials import MatchTrial, PlanningTrial, Trial, trials
from arena_planners.core import isolation
from arena_planners.core.defaults import IMAGE_RECT, ROBOT_RADIUS


def run_trial(trial: Trial) -> Row:
    """Run one trial in this process; returns its row."""
    t0 = time.perf_counter()
    row = _run_planning(trial) if trial.kind == "planning" else _run_match(trial)
    return row.replace(wall=time.perf_counter() - t0, versions=versions())


def _problem(t: PlanningTrial):
    """The trial's planning problem. Made once per family, seed, radius and limit in the
    parent (for :func:`prepare`), so that every child forked after it inherits it rather
    than drawing the scenario again: the same problem either way, as it is seeded."""
    return _problem_of(t.family, t.seed, t.robot_radius, t.time_limit)


@functools.lru_cache(maxsize=1024)
def _problem_of(family: str, seed: int, robot_radius: float, time_limit: float):
    from arena_planners.arena.compare.problems import planning_problem
    from arena_planners.arena.game.families import scenario

    return planning_problem(
        scenario(family, seed), robot_radius=robot_radius, seed=seed, time_limit=time_limit
    )


def prepare(trial: Trial) -> None:
    """One-time setup a planner would time as planning (NLP builds), done in the parent
    process before the trial's child is forked, so every child inherits it."""
    from arena_planners import planners

    global _warm_reference
    if trial.kind == "planning":
        problem = _problem(trial)
        _planner(trial).prepare(problem)
        if not _warm_reference:  # the exact reference every planning trial runs
            planners.make("tangent").plan(_reference(problem))
            _warm_reference = True
    else:  # a match: compiled kernels loaded, planning helpers started, once
        sides = (trial.attacker_spec, trial.hider_spec)
        _warm_kernels(vision=any(s.get("perception", "vision") != "truth" for s in sides))
        for spec in sides:
            planner = planners.make(
                spec.get("planner", "rrtconnect"), **spec.get("planner_params", {})
            )
            if isinstance(planner, planners.OMPLPlanner):
                planner.prepare(None)


_warm: set[str] = set()  # what _warm_kernels has loaded in this process
_warm_reference = False
_FORK_LOCK = threading.Lock()  # held while importing, preparing and forking


def _warm_kernels(vision: bool = True) -> None:
    """Load (in a fresh environment: compile) the tactics' compiled kernels in this
    process, and with ``vision`` the camera's and vision's, so that forked trials inherit
    them instead of each paying for it inside its time budget (half a minute for vision's
    general path alone): a short match seen by the truth, and the kernels Python calls
    beyond it; for vision, two short matches seen through it, on the course's scene and on
    one whose discs touch (vision's general path)."""
    from arena_planners.arena.agents import tactics
    from arena_planners.arena.game.scenarios import generate
    from arena_planners.arena.game.shadow import shadow_halfplanes
    from arena_planners.arena.game.world import World
    from arena_planners.arena.match import MatchSpec, Team, play

    def short_matches(perception: str, scenes: tuple) -> None:
        for family, seed in scenes:
            teams = (
                Team("attack", "asia", "pi", perception),
                Team("hide", "asia", "pi", perception),
            )
            play(MatchSpec(family, seed, *teams, time_limit=0.2, seed=seed))

    if "tactics" not in _warm:
        short_matches("truth", (("course", 0),))
        world = World(generate("course", 0))
        own, enemy = world.pose("A"), world.pose("B")
        tactics.hide_points(own, enemy, world.obstacles, ROBOT_RADIUS, IMAGE_RECT)
        shadow_halfplanes(enemy, world.obstacles[0])  # (from Python too: making scenes)
        _warm.add("tactics")
    if vision and "vision" not in _warm:
        short_matches("vision", (("course", 0), ("trap", 2)))
        _warm.add("vision")


#: s: the exact reference is not the planner under test: it gets this long (a trial's
#: own timeout still bounds it)
REFERENCE_TIME = 600.0


def _reference(problem):
    """The problem as the exact reference (``tangent``) solves it: with time to finish."""
    return problem.replace(time_limit=max(problem.time_limit, REFERENCE_TIME))


def _planner(t: PlanningTrial):
    """The trial's planner, with the experiment's check budget where it takes one."""
    from arena_planners import planners

    return planners.make(t.planner, **budgeted(t.planner, t.params, t.budget))


def _run_planning(t: PlanningTrial) -> PlanningRow:
    from arena_planners import planners

    problem = _problem(t)
    best = planners.make("tangent").plan(_reference(problem))
    plan = _planner(t).plan(problem)
    path = plan.path[:, :2] if len(plan.path) else np.zeros((0, 2))
    r, b = problem.robot_radius, problem.bounds
    solved = plan.solved
    return PlanningRow(
        **{k: getattr(t, k) for k in Row.IDENTITY},
        planner=t.label,
        planner_name=t.planner,
        params=t.params,
        robot_radius=r,
        time_limit=t.time_limit,
        budget=t.budget,
        progress=plan.stats.get("progress"),
        clock_bound=int(bool(plan.stats.get("clock_bound", plan.status == "timeout"))),
        solved=int(solved),
        status=plan.status,
        reason=plan.reason,
        time=plan.time,
        length=plan.length if solved else None,
        optimum=best.length if best.solved else None,
        # proved either way, or None: the reference ran out of time (nothing is known)
        feasible=int(best.solved) if best.solved or best.status == "failed" else None,
        length_ratio=_finite(metrics.length_ratio(plan.length, best.length)) if solved else None,
        raw_length=_finite(plan.raw_length) if solved and plan.raw_length else None,
        raw_length_ratio=_finite(metrics.length_ratio(plan.raw_length, best.length))
        if solved and plan.raw_length
        else None,
        min_clearance=_finite(metrics.min_clearance(path, problem.obstacles, r))
        if solved
        else None,
        turning=metrics.total_turning(path) if solved else None,
        collision_checks=plan.collision_checks,
        cuts_obstacle=int(metrics.cuts_obstacle(path, problem.obstacles, r, b)) if solved else 0,
        leaves_bounds=int(metrics.leaves_bounds(path, r, b)) if solved else 0,
        path=np.round(path, 1).tolist(),
        obstacles=problem.obstacles.tolist(),
        start_goal=[problem.start[:2].tolist(), problem.goal[:2].tolist()],
    )


def _run_match(t: MatchTrial) -> MatchRow:
    from arena_planners.arena.match import MatchSpec, Team, play

    spec = MatchSpec(
        t.family,
        t.seed,
        Team(**t.attacker_spec),
        Team(**t.hider_spec),
        control_period=t.control_period,
        time_limit=t.time_limit,
        seed=t.seed,
        noise=t.noise,
        lighting=t.lighting,
    )
    result = play(spec)
    ticks = max(result.ticks, 1)
    return MatchRow(
        **{k: getattr(t, k) for k in (*Row.IDENTITY, *MatchRow.from_trial)},
        outcome=result.outcome,
        winner=result.winner,
        time=result.time,
        hit=int(result.hit),
        time_to_hit=result.time if result.hit else None,
        out_of_bounds=int(result.outcome == "out_of_bounds"),
        **dataclasses.asdict(result.counts),  # each count a column of the same name
        ticks=result.ticks,
        **{f"ms_{k}": 1e3 * result.timings[k] / ticks for k in STAGES},
        mpc_solves=result.mpc["solves"],
        mpc_median_ms=result.mpc["median_ms"],
        mpc_p95_ms=result.mpc["p95_ms"],
    )


def _finite(x: float) -> float | None:
    return x if x is not None and math.isfinite(x) else None


def failed_row(trial: Trial, error: str) -> Row:
    """The row of a trial that raised, crashed or ran out of time."""
    return ROWS[trial.kind].failed(trial, error)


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
    only: Iterable[Trial] | None = None,
    scheduler: str | None = None,
    retry_failed: bool = True,
) -> dict:
    """Run the trials of ``config`` not yet in ``store``; returns counts of what was done.

    A trial stored as failed (it raised, crashed, overran ``trial_timeout`` or lost its
    worker) is run again and its row replaced, unless ``retry_failed`` is false; the counts
    say how many of the trials run were such retries (``retried``).

    Locally (``scheduler=None``) ``workers`` threads each run one trial at a time in a
    forked child; with ``scheduler`` (``tcp://host:8786``) a Dask cluster's workers do, via
    the cluster's ``concurrent.futures`` executor. Either way every trial goes through
    :func:`run_isolated`, and its row is stored here, in this process, as it arrives.
    """
    todo_all = list(only) if only is not None else trials(config)
    done, failed = store.done(), store.failed()
    if not retry_failed:
        done |= failed
    todo = [t for t in todo_all if t.trial_id not in done]
    counts = {
        "trials": len(todo_all),
        "skipped": len(todo_all) - len(todo),
        "retried": sum(t.trial_id in failed for t in todo),
        "ok": 0,
        "failed": 0,
    }
    if not todo:
        return counts
    progress = _Progress(len(todo), quiet)
    isolation.allow_children()  # (a sweep interrupted before in this process stopped them)
    executor, closer = _executor(scheduler, workers or config.workers or os.cpu_count() or 1)
    futures = {executor.submit(run_isolated, t, config.trial_timeout): t for t in todo}
    try:
        for future in as_completed(futures):
            trial = futures[future]
            try:
                row = future.result()
            except Exception as e:  # noqa: BLE001 - e.g. a cluster worker lost
                row = failed_row(trial, f"{type(e).__name__}: {e}")
            row = row.replace(config_hash=config.hash)
            store.add(row)
            counts["ok" if row.ok else "failed"] += 1
            progress.update(trial.label)
    except BaseException as e:
        if isinstance(e, KeyboardInterrupt):
            isolation.quit_on_next_interrupt()  # the cleanup below must not stop half-way
        # no trial is left running (one forked just after a Ctrl-C never got it, and its
        # thread would keep the process from exiting until the trial's timeout), and the
        # pool's threads end at once, before this returns
        isolation.stop_children(_FORK_LOCK)
        raise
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
        # waits for the threads: by then every trial has ended, or been killed
        return pool, lambda: pool.shutdown(wait=True, cancel_futures=True)
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--scheduler needs Dask: pip install 'arena-planners[dask]'") from None
    client = Client(scheduler, timeout=10)
    return client.get_executor(pure=False), client.close


def run_isolated(trial: Trial, timeout: float) -> Row:
    """Run one trial in a forked child under a wall-clock ``timeout``: its row, or a failed
    row when the trial raises, crashes or overruns (with the frames it was stuck in). Its
    one-time setup, such as building an NLP, happens here first, so that children inherit
    it rather than time it."""
    # one thread at a time imports, compiles and forks: a child forked while another
    # thread holds the import lock or numba's compiler lock would wait for it for ever
    with _FORK_LOCK:
        folder = trial.import_path
        if trial.imports and folder and os.path.isdir(folder):
            add_import_path(folder)
        for module in trial.imports:  # the user's own planners, on any worker
            importlib.import_module(module)
        try:
            prepare(trial)
        except Exception:  # noqa: BLE001 - the trial itself will raise it, and be recorded
            pass
    tag, value = isolation.fork_call(
        _guarded_trial, (trial,), timeout, lock=_FORK_LOCK, where_stuck=True
    )
    if tag == "ok":
        tag, value = value
    if tag == "ok":
        return value
    if tag == "raised":
        value = f"{type(value).__name__}: {value}"
    return failed_row(trial, value)


def _guarded_trial(trial: dict) -> tuple[str, Row | str]:
    """:func:`run_trial`, with any error as its text and the innermost frames."""
    try:
        return "ok", run_trial(trial)
    except BaseException as e:  # noqa: BLE001 - any error is a failed trial
        return "error", f"{type(e).__name__}: {e}\n{traceback.format_exc(limit=3)}"
