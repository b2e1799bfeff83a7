"""Match speed and a first hit-rate table.

Run: ``python benchmarks/match/run.py [--speed] [--hits] [--speed-seeds 20] [--seeds 50]
[--workers 2]``.

- ``--speed``: simulated seconds per wall second, for planners ``asia`` and ``rrtconnect``
  (attack against hide, both teams alike) x perception (vision through the tracker, a full
  perceive every frame, ground truth) x controller PI/MPC, ``course`` seeds
  0..``speed-seeds``-1, 60 s time limit (most end in a hit earlier; the simulated seconds
  and ticks are printed), with each stage's share of the wall time ("rest": the match loop
  itself). One core.
- ``--hits``: attacker planners ``asia``, ``asia-segment``, ``rrtstar``, ``rrtconnect``
  against an ``idle`` and a ``hide`` opponent, ``course`` seeds 0..N-1, 60 s matches,
  ground-truth perception, PI control; hit rate with a 95 % Wilson interval.
"""

from __future__ import annotations

import argparse
import math
import time
from multiprocessing import get_context

import numpy as np

from arena.compare.metrics import wilson
from arena.match import MatchSpec, Team, play


def speed(seeds: int = 20) -> None:
    print(
        "| planner | perception | controller | simulated s | ticks | sim s per wall s "
        "| ms per tick | render | vision | tactic | plan | control | physics | rest |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    # compiled kernels load (or compile) on first use: one short match first
    play(MatchSpec("course", 0, Team("attack", "asia"), Team("hide", "asia"), time_limit=1.0))
    for planner in ("asia", "rrtconnect"):
        for perception, refresh in (("vision", 1.0), ("vision", 0.0), ("truth", 1.0)):
            for controller in ("pi", "mpc"):
                sim = wall = 0.0
                ticks = 0
                stages: dict[str, float] = {}
                for seed in range(seeds):
                    spec = MatchSpec(
                        "course",
                        seed,
                        Team("attack", planner, controller, perception),
                        Team("hide", planner, controller, perception),
                        time_limit=60.0,
                        seed=seed,
                        vision_refresh=refresh,
                    )
                    t = time.perf_counter()
                    result = play(spec)
                    wall += time.perf_counter() - t
                    sim += result.time
                    ticks += result.ticks
                    for k, v in result.timings.items():
                        stages[k] = stages.get(k, 0.0) + v
                stages["rest"] = wall - sum(stages.values())
                shares = " | ".join(
                    f"{100 * stages[k] / wall:.0f}%"
                    for k in ("render", "vision", "tactic", "plan", "control", "physics", "rest")
                )
                label = (
                    perception
                    if perception == "truth"
                    else ("vision (tracker)" if refresh else "vision (every frame)")
                )
                print(
                    f"| {planner} | {label} | {controller} | {sim:.0f} | {ticks} | "
                    f"{sim / wall:.1f} | {1e3 * wall / ticks:.2f} | {shares} |",
                    flush=True,
                )


def _one(args: tuple[str, str, int]) -> tuple[str, str, int, str, float]:
    planner, opponent, seed = args
    spec = MatchSpec(
        "course",
        seed,
        Team("attack", planner, "pi", "truth", planning_time=0.05),
        Team(opponent, "rrtconnect", "pi", "truth", planning_time=0.05),
        time_limit=60.0,
        seed=seed,
    )
    result = play(spec)
    return planner, opponent, seed, result.outcome, result.time


def hits(seeds: int, workers: int) -> None:
    jobs = [
        (p, o, s)
        for o in ("idle", "hide")
        for p in ("asia", "asia-segment", "rrtstar", "rrtconnect")
        for s in range(seeds)
    ]
    with get_context("fork").Pool(workers) as pool:
        rows = pool.map(_one, jobs, chunksize=4)
    print(
        "| attacker planner | opponent | matches | hits | hit rate | 95% Wilson interval "
        "| median time to hit (s) | misses | out of bounds | timeouts |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for opponent in ("idle", "hide"):
        for planner in ("asia", "asia-segment", "rrtstar", "rrtconnect"):
            mine = [r for r in rows if r[0] == planner and r[1] == opponent]
            k = sum(r[3] == "hit" for r in mine)
            lo, hi = wilson(k, len(mine))
            t_hit = [r[4] for r in mine if r[3] == "hit"]
            count = {o: sum(r[3] == o for r in mine) for o in ("miss", "out_of_bounds", "timeout")}
            print(
                f"| {planner} | {opponent} | {len(mine)} | {k} | {k / len(mine):.2f} | "
                f"[{lo:.2f}, {hi:.2f}] | {np.median(t_hit) if t_hit else math.nan:.2f} | "
                f"{count['miss']} | {count['out_of_bounds']} | {count['timeout']} |"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", action="store_true")
    parser.add_argument("--hits", action="store_true")
    parser.add_argument("--speed-seeds", type=int, default=20, help="course seeds, --speed")
    parser.add_argument("--seeds", type=int, default=50, help="course seeds, --hits")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if not (args.speed or args.hits):
        args.speed = args.hits = True
    if args.speed:
        speed(args.speed_seeds)
    if args.hits:
        hits(args.seeds, args.workers)


if __name__ == "__main__":
    main()
