"""The OMPL planners here against OMPL called directly, in one run.

Run: ``python benchmarks/planners/against_ompl.py [--seeds 5] [--radius 40] [--repeats 5]``.
For each scenario family and seed, each planner runs through ``planners.make(name).plan()``
(wall time of the call, the planner's own ``time``, their difference: the cost of planning
in the helper process; length over the exact optimum, simplified and raw) and through
OMPL's Python bindings by hand, as an OMPL user would write it: the same exact segment
validator, ``solve``, then ``PathSimplifier`` (time and length, simplified). Each problem is
planned ``--repeats`` times in a row (the same seed, so the same path); the table gives
medians over all calls. A second table runs rrtconnect in each ``isolate`` mode.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from arena_planners import planners
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.game.scenarios import families, generate
from arena_planners.planners import CollisionChecker, path_length

#: (our name, OMPL's class to run by hand beside it or None, time limit s)
PLANNERS = [
    ("rrtconnect", "RRTConnect", 0.5),
    ("rrtstar", "RRTstar", 0.1),
    ("informedrrtstar", "InformedRRTstar", 0.1),
    ("rrtconnect+trajopt", None, 0.2),
]


def raw_ompl(cls: str, problem: planners.Problem) -> tuple[float, float]:
    """OMPL by hand: ``(seconds to solve and simplify, simplified length)``."""
    checker = CollisionChecker(problem.obstacles, problem.bounds, problem.robot_radius)
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    xmin, ymin, xmax, ymax = problem.cspace_bounds
    bounds.low, bounds.high = [xmin, ymin], [xmax, ymax]
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()
    ss.setStateValidityChecker(lambda s: checker.state_free((s[0], s[1])))

    class Segments(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest) -> bool:
            return checker.segment_free((s1[0], s1[1]), (s2[0], s2[1]))

    si.setMotionValidator(Segments(si))
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = problem.start[:2]
    goal[0], goal[1] = problem.goal[:2]
    ss.setStartAndGoalStates(start, goal)
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    ss.setPlanner(getattr(og, cls)(si))
    t0 = time.perf_counter()
    solved = ss.solve(problem.time_limit)
    if not (solved and ss.haveExactSolutionPath()):
        return time.perf_counter() - t0, math.inf
    ss.simplifySolution(problem.time_limit)
    elapsed = time.perf_counter() - t0
    path = ss.getSolutionPath()
    pts = np.array(
        [(path.getState(i)[0], path.getState(i)[1]) for i in range(path.getStateCount())]
    )
    return elapsed, path_length(pts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--radius", type=float, default=40.0)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--planners", nargs="+", choices=[p[0] for p in PLANNERS], help="a subset (default: all)"
    )
    args = parser.parse_args()
    ou.setLogLevel(ou.LOG_NONE)
    print(
        f"robot radius {args.radius:g} px, {args.seeds} seeds per family\n\n"
        "| planner | family | here: plan() wall (ms) | wall, solved only (ms) "
        "| here: own time (ms) | wall - own (ms) "
        "| here: length / optimum (solved) | here, raw | OMPL: time (ms) "
        "| OMPL: length / optimum |\n"
        "|---|---|---|---|---|---|---|---|---|---|"
    )
    for name, cls, limit in PLANNERS:
        if args.planners and name not in args.planners:
            continue
        planner = planners.make(name)
        for family in families():
            rows = []
            for seed in range(args.seeds):
                problem = planning_problem(
                    generate(family, seed), robot_radius=args.radius, seed=seed, time_limit=limit
                )
                best = planners.make("tangent").plan(problem).length
                planner.prepare(problem)
                for _ in range(args.repeats):
                    t0 = time.perf_counter()
                    plan = planner.plan(problem)
                    wall = time.perf_counter() - t0
                    raw_time, raw_length = raw_ompl(cls, problem) if cls else (math.nan,) * 2
                    rows.append(
                        (
                            wall,
                            plan.time,
                            wall - plan.time,
                            plan.length / best,
                            (plan.raw_length or plan.length) / best,
                            raw_time,
                            raw_length / best,
                        )
                    )
            a = np.array(rows)
            a[~np.isfinite(a)] = np.nan  # unsolved (or infeasible): no ratio
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a family none solved
                m = np.nanmedian(a, axis=0)
            solved = f"{int(np.isfinite(a[:: args.repeats, 3]).sum())}/{args.seeds}"
            ok = np.isfinite(a[:, 3])
            wall_solved = 1e3 * np.median(a[ok, 0]) if ok.any() else math.nan
            print(
                f"| {name} ({limit:g} s) | {family} | {1e3 * m[0]:.2f} | {wall_solved:.2f} | "
                f"{1e3 * m[1]:.2f} | "
                f"{1e3 * m[2]:.2f} | {m[3]:.4f} ({solved}) | {m[4]:.3f} | "
                f"{1e3 * m[5]:.2f} | {m[6]:.4f} |",
                flush=True,
            )
    if not args.planners:
        isolation_modes(args)


def isolation_modes(args: argparse.Namespace) -> None:
    """rrtconnect on every family's problems in each ``isolate`` mode: what isolation costs."""
    print("\n| isolate | plan() wall (ms) | own time (ms) | wall - own (ms) |\n|---|---|---|---|")
    problems = [
        planning_problem(generate(family, seed), robot_radius=args.radius, seed=seed)
        for family in families()
        if family != "trap"  # its unsolvable seeds run to the limit: nothing to see
        for seed in range(args.seeds)
    ]
    for mode in ("worker", "fork", "none"):
        planner = planners.make("rrtconnect", isolate=mode)
        planner.prepare(problems[0])
        rows = []
        for problem in problems:
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                plan = planner.plan(problem)
                wall = time.perf_counter() - t0
                rows.append((wall, plan.time, wall - plan.time))
        m = 1e3 * np.median(np.array(rows), axis=0)
        print(f"| {mode} | {m[0]:.2f} | {m[1]:.2f} | {m[2]:.2f} |", flush=True)


if __name__ == "__main__":
    main()
