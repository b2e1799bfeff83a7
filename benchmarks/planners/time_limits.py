"""Whether every planner keeps to its time limit: the wall time of ``plan()`` against
``Problem.time_limit``, on the scenario families, on a map of many small obstacles and in
a huge world (bounds 1e8 px: an SE(2) motion there is checked pose by pose, in one call).

Run: ``python benchmarks/planners/time_limits.py [--limit 0.2] [--seeds 3] [--bounds 1e8]``.
Each planner is prepared first (as the harness does: NLP builds and helper processes are not
planning), then timed around ``plan()``. The goal: never over the limit by more than
10 % + 2 ms. One core.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from arena_planners import planners
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.game.scenarios import families, generate

EXTRA = ["rrtconnect+trajopt", "asia+trajopt", "asia+simplify", "rrtconnect+shortcut"]


def many_small_obstacles(n: int, seed: int, limit: float) -> planners.Problem:
    """``n`` discs of radius 6 scattered over the image, start and goal kept clear."""
    rng = np.random.default_rng(seed)
    obs: list[tuple[float, float, float]] = []
    while len(obs) < n:
        x, y = rng.uniform(40, 600), rng.uniform(40, 440)
        if min(np.hypot(x - 60, y - 240), np.hypot(x - 580, y - 240)) > 40:
            obs.append((x, y, 6.0))
    return planners.Problem(
        start=(60, 240), goal=(580, 240), obstacles=obs, robot_radius=10.0,
        time_limit=limit, seed=seed,
    )  # fmt: skip


def huge_world(bounds: float, seed: int, limit: float) -> planners.Problem:
    """One course disc in a square world ``bounds`` px wide, start and goal far apart."""
    return planners.Problem(
        start=(60, 240), goal=(bounds - 60, bounds / 2), obstacles=[(320, 240, 35.5)],
        bounds=(0, 0, bounds, bounds), robot_radius=40.0, time_limit=limit, seed=seed,
    )  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=float, default=0.2)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--obstacles", type=int, default=198)
    parser.add_argument("--bounds", type=float, default=1e8)
    parser.add_argument(
        "--unprepared",
        action="store_true",
        help="no prepare() first: the first call builds what it needs within its limit",
    )
    args = parser.parse_args()
    maps = {
        "families": [
            planning_problem(generate(f, s), robot_radius=45.0, seed=s, time_limit=args.limit)
            for f in families()
            for s in range(args.seeds)
        ],
        f"{args.obstacles} small discs": [
            many_small_obstacles(args.obstacles, s, args.limit) for s in range(args.seeds)
        ],
        f"a {args.bounds:g} px world": [
            huge_world(args.bounds, s, args.limit) for s in range(args.seeds)
        ],
    }
    allowed = 1.1 * args.limit + 0.002
    print(
        f"time limit {args.limit:g} s (allowed: {1e3 * allowed:.0f} ms)\n\n"
        "| planner | maps | plan() wall median (ms) | max (ms) | over the allowance |\n"
        "|---|---|---|---|---|"
    )
    for name in [*planners.available(), *EXTRA]:
        for label, problems in maps.items():
            walls = []
            for problem in problems:
                planner = planners.make(name)
                if not args.unprepared:
                    planner.prepare(problem)
                t0 = time.perf_counter()
                planner.plan(problem)
                walls.append(time.perf_counter() - t0)
            over = sum(w > allowed for w in walls)
            print(
                f"| {name} | {label} | {1e3 * np.median(walls):.1f} | {1e3 * max(walls):.1f} "
                f"| {over}/{len(walls)} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
