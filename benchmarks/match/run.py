"""Match speed and a first hit-rate table.

Run: ``python benchmarks/match/run.py [--speed] [--jit] [--profile] [--manoeuvres] [--hits]
[--speed-seeds 20] [--long-seeds 3] [--profile-team truth|vision|mpc] [--seeds 100]
[--family contested] [--workers 2] [--attackers asia rrtconnect] [--controllers pi mpc]
[--perception vision] [--noise 8]``.

- ``--speed``: simulated seconds per wall second, for planners ``asia`` and ``rrtconnect``
  (attack against hide, both teams alike) x perception (vision through the tracker, a full
  perceive every frame, ground truth) x controller PI/MPC, ``course`` seeds
  0..``speed-seeds``-1, 60 s time limit (most end in a hit earlier; the simulated seconds
  and ticks are printed), with each stage's share of the wall time ("rest": the match loop
  itself). One core.
  ``--speed`` also plays the long matches where nobody is hit early: robot B hiding
  (``hide``, rrtconnect) from an A that wanders (``wander``, asia), 10 s on ``course``
  seeds 0..``long-seeds``-1, so that the hider must keep moving, per perception x
  controller (both teams alike).
- ``--jit``: MPC teams (asia, quick and long matches, the truth and the tracker) with each
  MPC's NLP compiled to machine code (``controller_params={"jit": True}``) against the
  interpreted one, in one process, taking turns three times: each side's speed, the
  ratio, and whether the matches are the same.
- ``--profile``: one such long match under cProfile (truth, PI unless ``--profile-team``
  says ``vision`` or ``mpc``): the 25 functions with the most time of their own.
- ``--manoeuvres``: which goal of each manoeuvre search (a many-point turn planned for the
  whole footprint) succeeds, first, second, third or none, and the time the searches that
  find none cost; ``contested`` seeds 0..N-1 against ``idle`` and ``hide`` and course seeds
  0..N/3-1 against ``hide``, asia and rrtconnect attacking, 30 s, ground truth, PI.
- ``--hits``: attacker planners ``asia``, ``asia-segment``, ``rrtstar``, ``rrtconnect``
  against an ``idle``, a ``hide-report`` and a ``hide`` opponent, seeds 0..N-1 of the
  ``contested`` family (no line of fire at the start), 30 s matches, ground-truth
  perception (or, ``--perception vision``, both teams seeing through ``vision.Tracker`` on
  course-style frames, with ``--noise`` and lighting 0.3 if noisy), PI control (or each of
  ``--controllers``): hit rate and the hider's survival rate with 95 % Wilson intervals,
  collisions and planned manoeuvres per match.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from multiprocessing import get_context

import numpy as np

from arena_planners.arena.compare.metrics import wilson
from arena_planners.arena.match import MatchSpec, Team, play

HEADER = (
    "| planner | perception | controller | simulated s | ticks | sim s per wall s "
    "| ms per tick | render | vision | tactic | plan | control | physics | rest |"
)
SHARES = ("render", "vision", "tactic", "plan", "control", "physics", "rest")
PERCEPTIONS = (("vision", 1.0), ("vision", 0.0), ("truth", 1.0))


def _label(perception: str, refresh: float) -> str:
    if perception == "truth":
        return perception
    return "vision (tracker)" if refresh else "vision (every frame)"


def _row(name: str, label: str, controller: str, specs: list[MatchSpec]) -> str:
    """One table row: ``specs`` played one after another on this core."""
    sim = wall = 0.0
    ticks = 0
    stages: dict[str, float] = {}
    for spec in specs:
        t = time.perf_counter()
        result = play(spec)
        wall += time.perf_counter() - t
        sim += result.time
        ticks += result.ticks
        for k, v in result.timings.items():
            stages[k] = stages.get(k, 0.0) + v
    stages["rest"] = wall - sum(stages.values())
    shares = " | ".join(f"{100 * stages[k] / wall:.0f}%" for k in SHARES)
    return (
        f"| {name} | {label} | {controller} | {sim:.0f} | {ticks} | "
        f"{sim / wall:.1f} | {1e3 * wall / ticks:.2f} | {shares} |"
    )


def speed(seeds: int = 20, long_seeds: int = 3) -> None:
    # compiled kernels load (or compile) on first use, and vision's occluded-disc kernels
    # only on a scene that needs them (in a fresh environment, a minute's compiling): short
    # matches first on every seed, through vision and through the truth
    for seed in range(max(seeds, long_seeds)):
        for perception in ("vision", "truth"):
            teams = (
                Team("attack", "asia", "mpc", perception),
                Team("hide", "asia", "pi", perception),
            )
            play(MatchSpec("course", seed, *teams, time_limit=0.2, seed=seed))
    print("Quick matches (attack v hide, both teams alike, 60 s limit; most end in a hit):")
    print()
    print(HEADER)
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for planner in ("asia", "rrtconnect"):
        for perception, refresh in PERCEPTIONS:
            for controller in ("pi", "mpc"):
                specs = _quick_matches(planner, perception, controller, refresh, seeds)
                label = _label(perception, refresh)
                print(_row(planner, label, controller, specs), flush=True)
    print()
    print("Long matches (B hides from an A that wanders, 10 s: the hider keeps moving):")
    print()
    print(HEADER.replace("| planner |", "| teams |"))
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for perception, refresh in PERCEPTIONS:
        for controller in ("pi", "mpc"):
            specs = [
                _long_match(seed, perception, controller, refresh) for seed in range(long_seeds)
            ]
            label = _label(perception, refresh)
            print(_row("wander v hide", label, controller, specs), flush=True)


def _quick_matches(
    planner: str, perception: str, controller: str, refresh: float, seeds: int, params=None
) -> list[MatchSpec]:
    """Attack against hide, both teams alike, on course seeds ``0..seeds-1``, 60 s."""
    return [
        MatchSpec(
            "course",
            seed,
            Team("attack", planner, controller, perception, controller_params=params or {}),
            Team("hide", planner, controller, perception, controller_params=params or {}),
            time_limit=60.0,
            seed=seed,
            vision_refresh=refresh,
        )
        for seed in range(seeds)
    ]


def _long_match(
    seed: int, perception: str, controller: str, refresh: float = 1.0, params=None
) -> MatchSpec:
    """B hiding from an A that wanders: nobody is hit early, and the hider keeps moving."""
    return MatchSpec(
        "course",
        seed,
        Team("wander", "asia", controller, perception, controller_params=params or {}),
        Team("hide", "rrtconnect", controller, perception, controller_params=params or {}),
        time_limit=10.0,
        seed=seed,
        vision_refresh=refresh,
    )


def jit_speed(seeds: int = 10, long_seeds: int = 3, rounds: int = 3) -> None:
    """MPC teams with their NLP compiled (``jit=True``) against interpreted, in one process
    on one core, taking turns: per row, each side's simulated s per wall s (medians of
    ``rounds``) and the ratio (median, smallest, largest), and whether the matches are
    the same."""
    jit = {"jit": True}
    rows = []
    for perception, refresh in (("truth", 1.0), ("vision", 1.0)):
        label = _label(perception, refresh)
        rows.append(("quick", label, lambda p, r=refresh, q=perception: _quick_matches(
            "asia", q, "mpc", r, seeds, p)))  # fmt: skip
        rows.append(("long", label, lambda p, r=refresh, q=perception: [
            _long_match(s, q, "mpc", r, p) for s in range(long_seeds)]))  # fmt: skip
    for _, _, make in rows:  # vision's kernels, the NLPs and their compiling, untimed
        for params in ({}, jit):
            for spec in make(params):
                play(spec)
    print(
        "| matches | perception | interpreted sim s per wall s | compiled sim s per wall s "
        "| compiled / interpreted | smallest, largest | matches |"
    )
    print("|---|---|---|---|---|---|---|")
    for kind, label, make in rows:
        speed_of: dict[bool, list[float]] = {False: [], True: []}
        seen: dict[bool, list] = {}
        for r in range(rounds):
            for compiled in (False, True) if r % 2 == 0 else (True, False):
                t = time.perf_counter()
                results = [play(spec) for spec in make(jit if compiled else {})]
                wall = time.perf_counter() - t
                speed_of[compiled].append(sum(x.time for x in results) / wall)
                seen[compiled] = [
                    (x.outcome, x.time, *(x.trajectories[t].tobytes() for t in ("A", "B")))
                    for x in results
                ]
        ratios = [c / i for c, i in zip(speed_of[True], speed_of[False], strict=True)]
        same = "same" if seen[True] == seen[False] else "differ"
        print(
            f"| {kind} | {label} | {statistics.median(speed_of[False]):.1f} "
            f"| {statistics.median(speed_of[True]):.1f} | {statistics.median(ratios):.2f} "
            f"| {min(ratios):.2f}, {max(ratios):.2f} | {same} |",
            flush=True,
        )


def profile(team: str = "truth") -> None:
    """One long match under cProfile: where the time of a tick goes, function by function."""
    import cProfile
    import pstats

    perception = "vision" if team == "vision" else "truth"
    controller = "mpc" if team == "mpc" else "pi"
    spec = _long_match(0, perception, controller)
    play(spec)  # compiled kernels first
    profiler = cProfile.Profile()
    profiler.enable()
    result = play(spec)
    profiler.disable()
    print(f"course seed 0, wander v hide, {perception}, {controller}: {result.summary()}")
    pstats.Stats(profiler).sort_stats("tottime").print_stats(25)


def _one(args: tuple) -> tuple[str, str, int, object]:
    family, planner, controller, opponent, seed, perception, noise = args
    spec = MatchSpec(
        family,
        seed,
        Team("attack", planner, controller, perception),
        Team(opponent, "rrtconnect", "pi", perception),
        time_limit=30.0,
        seed=seed,
        noise=noise,
        lighting=0.3 if noise else 0.0,
    )
    result = play(spec)
    attacker = planner if controller == "pi" else f"{planner} / {controller}"
    return attacker, opponent, seed, (result.outcome, result.winner, result.time, result.counts)


def _manoeuvre_job(args: tuple) -> list[tuple[bool, list[tuple[bool, int, float]]]]:
    """One match's manoeuvre searches: per call, whether it found one, and per goal tried
    whether that plan did, its collision checks and its seconds (spies on the class, taken
    off again)."""
    from arena_planners.arena.agents import manoeuvre

    family, seed, attacker, opponent = args
    calls = []
    real = manoeuvre.Manoeuvre._plan

    def spied(self, now, pose, goals, obstacles, image):
        tries = []
        plan = self.planner.plan

        def timed(problem):
            t = time.perf_counter()
            result = plan(problem)
            solved = bool(result.solved and len(result.path) >= 2)
            tries.append((solved, int(result.collision_checks), time.perf_counter() - t))
            return result

        self.planner.plan = timed
        try:
            found = real(self, now, pose, goals, obstacles, image)
        finally:
            del self.planner.plan
        calls.append((found, tries))
        return found

    manoeuvre.Manoeuvre._plan = spied
    try:
        play(
            MatchSpec(
                family, seed, Team("attack", attacker, "pi", "truth"),
                Team(opponent, "rrtconnect", "pi", "truth"), time_limit=30.0, seed=seed,
            )
        )  # fmt: skip
    finally:
        manoeuvre.Manoeuvre._plan = real
    return calls


def manoeuvres(seeds: int, workers: int) -> None:
    """Which goal of a manoeuvre search succeeds, and what the searches that find none
    cost: contested seeds against idle and hide, course seeds against hide, asia and
    rrtconnect attacking, ground truth, PI."""
    attackers = ("asia", "rrtconnect")
    jobs = [
        ("contested", s, a, o) for s in range(seeds) for a in attackers for o in ("idle", "hide")
    ] + [("course", s, a, "hide") for s in range(seeds // 3) for a in attackers]
    with get_context("fork").Pool(workers) as pool:
        calls = [c for match in pool.map(_manoeuvre_job, jobs, chunksize=4) for c in match]
    where: dict[str, int] = {}
    for _, tries in calls:
        k = next((i + 1 for i, t in enumerate(tries) if t[0]), 0)
        key = f"goal {k} of {len(tries)}" if k else f"none of {len(tries)}"
        where[key] = where.get(key, 0) + 1
    spent = sum(t[2] for _, tries in calls for t in tries)
    lost = sum(t[2] for found, tries in calls if not found for t in tries)
    checks = [t[1] for _, tries in calls for t in tries if t[0]]
    print(f"{len(jobs)} matches, {len(calls)} manoeuvre searches")
    print()
    print("| found at | searches |")
    print("|---|---|")
    for key in sorted(where):
        print(f"| {key} | {where[key]} |")
    print()
    print(
        f"planning manoeuvres: {spent:.2f} s, of which {lost:.2f} s in searches that found "
        f"none; checks of a successful plan: median {np.median(checks):.0f}, "
        f"90th percentile {np.percentile(checks, 90):.0f}, most {max(checks)}"
    )


ATTACKERS = ("asia", "asia-segment", "rrtstar", "rrtconnect")
OPPONENTS = ("idle", "hide-report", "hide")


def hits(
    seeds: int,
    workers: int,
    family: str,
    attackers=ATTACKERS,
    controllers=("pi",),
    perception: str = "truth",
    noise: float = 0.0,
) -> None:
    jobs = [
        (family, p, c, o, s, perception, noise)
        for o in OPPONENTS
        for p in attackers
        for c in controllers
        for s in range(seeds)
    ]
    names = [p if c == "pi" else f"{p} / {c}" for p in attackers for c in controllers]
    with get_context("fork").Pool(workers) as pool:
        rows = pool.map(_one, jobs, chunksize=4)
    seen = (
        "ground truth"
        if perception == "truth"
        else f"vision (tracker) on course-style frames, noise {noise:g}"
        + (", lighting 0.3" if noise else "")
    )
    print(f"{family} seeds 0-{seeds - 1}, 30 s matches, {seen}, PI unless named")
    print()
    print(
        "| attacker planner | opponent | matches | hits | hit rate | 95% Wilson interval "
        "| median time to hit (s) | survival rate | 95% Wilson interval | collisions per match "
        "| planned manoeuvres per match | misses | out of bounds | timeouts |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for opponent in OPPONENTS:
        for planner in names:
            mine = [r[3] for r in rows if r[0] == planner and r[1] == opponent]
            n = len(mine)
            k = sum(o == "hit" for o, *_ in mine)
            alive = sum(w == "hider" for _, w, *_ in mine)
            lo, hi = wilson(k, n)
            slo, shi = wilson(alive, n)
            t_hit = [t for o, _, t, _ in mine if o == "hit"]
            collisions = sum(c.collisions for *_, c in mine) / n
            planned = sum(c.planned_manoeuvres for *_, c in mine) / n
            count = {o: sum(r[0] == o for r in mine) for o in ("miss", "out_of_bounds", "timeout")}
            print(
                f"| {planner} | {opponent} | {n} | {k} | {k / n:.2f} | [{lo:.2f}, {hi:.2f}] | "
                f"{np.median(t_hit) if t_hit else math.nan:.2f} | {alive / n:.2f} | "
                f"[{slo:.2f}, {shi:.2f}] | {collisions:.2f} | {planned:.2f} | {count['miss']} | "
                f"{count['out_of_bounds']} | {count['timeout']} |"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", action="store_true")
    parser.add_argument("--hits", action="store_true")
    parser.add_argument("--speed-seeds", type=int, default=20, help="course seeds, --speed")
    parser.add_argument(
        "--long-seeds", type=int, default=3, help="course seeds of the long matches, --speed"
    )
    parser.add_argument(
        "--jit",
        action="store_true",
        help="MPC teams with their NLP compiled against interpreted, taking turns",
    )
    parser.add_argument("--profile", action="store_true")
    parser.add_argument(
        "--manoeuvres",
        action="store_true",
        help="which goal of each manoeuvre search succeeds (--seeds contested seeds)",
    )
    parser.add_argument("--profile-team", choices=("truth", "vision", "mpc"), default="truth")
    parser.add_argument("--seeds", type=int, default=100, help="seeds of the family, --hits")
    parser.add_argument("--family", default="contested", help="scenario family, --hits")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--attackers", nargs="+", default=list(ATTACKERS), help="attacker planners, --hits"
    )
    parser.add_argument(
        "--controllers", nargs="+", default=["pi"], help="attacker controllers, --hits"
    )
    parser.add_argument(
        "--perception",
        choices=("truth", "vision"),
        default="truth",
        help="what both teams see, --hits (vision: the tracker on course-style frames)",
    )
    parser.add_argument(
        "--noise",
        type=float,
        default=0.0,
        help="camera noise, grey levels (with lighting 0.3 when above 0), --perception vision",
    )
    args = parser.parse_args()
    if not (args.speed or args.hits or args.profile or args.manoeuvres or args.jit):
        args.speed = args.hits = True
    if args.manoeuvres:
        manoeuvres(args.seeds, args.workers)
    if args.profile:
        profile(args.profile_team)
    if args.speed:
        speed(args.speed_seeds, args.long_seeds)
    if args.jit:
        jit_speed(args.speed_seeds, args.long_seeds)
    if args.hits:
        hits(
            args.seeds, args.workers, args.family, args.attackers, args.controllers,
            args.perception, args.noise,
        )  # fmt: skip


if __name__ == "__main__":
    main()
