"""Footprint checks per second: ``CollisionChecker.pose_free`` (a broad phase of cells,
cheap rejections, FCL only for obstacles off the footprint's corners) against FCL's broad
phase over every obstacle for every check, on the same random poses in one run.

    python benchmarks/planners/footprint_checks.py [--poses 20000] [--repeats 5]

Prints the median checks per second of each way and their ratio, per obstacle count, and
how many FCL tests ``pose_free`` made (a count that does not depend on the machine).
"""

from __future__ import annotations

import argparse
import math
import time

import fcl
import numpy as np

from arena_planners.planners import CollisionChecker
from arena_planners.planners.collision import _xy_transform

LENGTH, WIDTH, OFFSET = 140.0, 84.0, -42.0  # the course robot's rectangle, 42 px behind


def broad_phase(c: CollisionChecker, pose) -> bool:
    """The footprint check as FCL's users write it first: the broad phase, every time."""
    x, y, th = pose
    x, y = x + OFFSET * math.cos(th), y + OFFSET * math.sin(th)
    cs, sn = abs(math.cos(th)), abs(math.sin(th))
    ex, ey = 0.5 * (LENGTH * cs + WIDTH * sn), 0.5 * (LENGTH * sn + WIDTH * cs)
    if not (ex <= x <= 640 - ex and ey <= y <= 480 - ey):
        return False
    return not c._fcl_collides(c._box, _xy_transform(x, y, th))


def fcl_tests(c: CollisionChecker, poses: list) -> int:
    """How many narrow-phase FCL tests ``pose_free`` makes over ``poses``."""
    calls, collide = [0], fcl.collide

    def counted(*args):
        calls[0] += 1
        return collide(*args)

    fcl.collide = counted
    try:
        for p in poses:
            c.pose_free(p)
    finally:
        fcl.collide = collide
    return calls[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print("| obstacles | pose_free (checks/s) | broad phase (checks/s) | ratio | FCL tests |")
    print("|---|---|---|---|---|")
    for n in (3, 10, 40):
        xy = rng.uniform((0, 0), (640, 480), (n, 2))
        obs = np.column_stack([xy, rng.uniform(5, 40, n)])
        c = CollisionChecker(obs, (0.0, 0.0, 640.0, 480.0), 0.0, footprint=(LENGTH, WIDTH, OFFSET))
        lo, hi = (100, 100, -math.pi), (540, 380, math.pi)
        poses = rng.uniform(lo, hi, (args.poses, 3)).tolist()
        ours, theirs = [], []
        for _ in range(args.repeats):  # interleaved, so that a slow moment hits both
            t = time.perf_counter()
            answers = [c.pose_free(p) for p in poses]
            ours.append(args.poses / (time.perf_counter() - t))
            t = time.perf_counter()
            assert answers == [broad_phase(c, p) for p in poses]  # the same answers
            theirs.append(args.poses / (time.perf_counter() - t))
        a, b = float(np.median(ours)), float(np.median(theirs))
        tests = fcl_tests(c, poses)
        print(f"| {n} | {a:,.0f} | {b:,.0f} | {a / b:.2f} | {tests:,} in {args.poses:,} |")


if __name__ == "__main__":
    main()
