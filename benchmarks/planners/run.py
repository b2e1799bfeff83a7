"""Planner comparison: per planner and scenario family, median planning time, success rate,
median length / exact optimum (``tangent``) and collision checks; and the batch checker's
throughput.

Run: ``python benchmarks/planners/run.py [--seeds 10] [--time-limit 0.5] [--radius 45]
[--planners asia,tangent,...]``. Problems are ``arena.compare.problems.planning_problem`` on each
family x seed (robot A's position to robot B's). Success counts valid exact solutions;
the ratio is over solved problems that ``tangent`` finds feasible.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from arena_planners import planners
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.game.scenarios import families, generate

DEFAULT = [
    "asia",
    "asia-segment",
    "asia-escape",
    "asia+shortcut",
    "tangent",
    "rrtconnect",
    "rrtconnect+shortcut",
    "rrtstar",
    "informedrrtstar",
    "bitstar",
    "prm",
    "prmstar",
    "fmt",
    "rrtstar-dubins",
    "trajopt",
    "rrtconnect+trajopt",
    "asia+trajopt",
    "trajopt-unicycle",
]


def checker_throughput(n: int = 1_000_000) -> tuple[float, float]:
    """States/s of the analytic batch check and of the FCL one (one call each)."""
    rng = np.random.default_rng(0)
    obs = np.column_stack([rng.uniform(100, 540, 3), rng.uniform(100, 380, 3), np.full(3, 35.5)])
    pts = np.column_stack([rng.uniform(0, 640, n), rng.uniform(0, 480, n)])
    out = []
    for backend, m in (("analytic", n), ("fcl", 20_000)):
        checker = planners.CollisionChecker(obs, (0, 0, 640, 480), 45.0, backend=backend)
        runs = []
        for _ in range(5):
            t = time.perf_counter()
            checker.states_free(pts[:m])
            runs.append(time.perf_counter() - t)
        out.append(m / float(np.median(runs)))
    return out[0], out[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--time-limit", type=float, default=0.5)
    parser.add_argument("--radius", type=float, default=45.0)
    parser.add_argument("--planners", default=",".join(DEFAULT))
    parser.add_argument("--families", default=",".join(families()))
    args = parser.parse_args()
    names = args.planners.split(",")
    print(
        f"robot radius {args.radius:g} px, time limit {args.time_limit:g} s, "
        f"{args.seeds} seeds per family\n"
    )
    print(
        "| planner | family | median time (ms) | success | median length / optimum "
        "| max length / optimum | median collision checks |"
    )
    print("|---|---|---|---|---|---|---|")
    for family in args.families.split(","):
        problems = [
            planning_problem(
                generate(family, s), robot_radius=args.radius, seed=s, time_limit=args.time_limit
            )
            for s in range(args.seeds)
        ]
        optimum = [planners.make("tangent").plan(p) for p in problems]
        for name in names:
            times, ratios, checks, ok = [], [], [], 0
            for problem, best in zip(problems, optimum, strict=True):
                plan = planners.make(name).plan(problem)
                times.append(plan.time)
                checks.append(plan.collision_checks)
                if plan.solved and plan.stats.get("segments_in_collision", 0) == 0:
                    ok += 1
                    if best.solved:
                        ratios.append(plan.length / best.length)
            ratio = f"{np.median(ratios):.4f}" if ratios else "-"
            worst = f"{np.max(ratios):.4f}" if ratios else "-"
            feasible = sum(b.solved for b in optimum)
            print(
                f"| {name} | {family} | {np.median(times) * 1e3:.2f} | {ok}/{len(problems)} "
                f"(feasible {feasible}) | {ratio} | {worst} | {np.median(checks):.0f} |",
                flush=True,
            )
    analytic, fcl_rate = checker_throughput()
    print(
        f"\nbatch state checks: analytic {analytic / 1e6:.1f} M states/s, "
        f"fcl {fcl_rate / 1e6:.3f} M states/s (ratio {analytic / fcl_rate:.0f}x)"
    )


if __name__ == "__main__":
    main()
