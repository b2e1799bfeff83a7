"""Match speed and a first hit-rate table.

Run: ``python benchmarks/match/run.py [--speed] [--hits] [--seeds 50] [--workers 2]``.

- ``--speed``: simulated seconds per wall second for perception vision/truth x controller
  PI/MPC (attacker ``rrtconnect`` + attack against hider ``rrtconnect`` + hide, ``course``
  seeds 0-4, 20 s each), with each stage's share of the wall time. One core.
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

from arena.match import MatchSpec, Team, play
from arena.metrics import wilson


def speed() -> None:
    print(
        "| perception | controller | sim s per wall s | render | vision | tactic | plan "
        "| control | physics |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for perception in ("vision", "truth"):
        for controller in ("pi", "mpc"):
            sim = wall = 0.0
            stages: dict[str, float] = {}
            for seed in range(5):
                spec = MatchSpec(
                    "course",
                    seed,
                    Team("attack", "rrtconnect", controller, perception),
                    Team("hide", "rrtconnect", controller, perception),
                    time_limit=20.0,
                    seed=seed,
                )
                t = time.perf_counter()
                result = play(spec)
                wall += time.perf_counter() - t
                sim += result.time
                for k, v in result.timings.items():
                    stages[k] = stages.get(k, 0.0) + v
            total = sum(stages.values())
            shares = " | ".join(
                f"{100 * stages[k] / total:.0f}%"
                for k in ("render", "vision", "tactic", "plan", "control", "physics")
            )
            print(f"| {perception} | {controller} | {sim / wall:.1f} | {shares} |", flush=True)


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
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if not (args.speed or args.hits):
        args.speed = args.hits = True
    if args.speed:
        speed()
    if args.hits:
        hits(args.seeds, args.workers)


if __name__ == "__main__":
    main()
