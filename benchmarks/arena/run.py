"""World steps per second and frames rendered per second, per scenario family.

Run: ``python benchmarks/arena/run.py [--steps 2000] [--frames 500]``. One core (OpenCV
threads off). Robots drive seeded random wheel speeds, so some steps are free motion and
some touch obstacles; the FCL narrow-phase calls per step are the machine-independent cost.
"""

from __future__ import annotations

import argparse
import time

import cv2
import numpy as np

from arena_planners.arena import Command, World, render
from arena_planners.arena.game.scenarios import families, generate


def _steps(family: str, n: int, seed: int = 0) -> tuple[np.ndarray, int, int]:
    rng = np.random.default_rng(seed)
    times, queries, done = [], 0, 0
    k = 0
    while done < n:
        world = World(generate(family, k))
        k += 1
        q0 = world.collision_queries
        while world.outcome is None and done < n:
            wheels = rng.uniform(-100, 100, 4)
            cmds = {"A": Command(*wheels[:2]), "B": Command(*wheels[2:])}
            t = time.perf_counter()
            world.step(cmds, 1 / 30)
            times.append(time.perf_counter() - t)
            done += 1
        queries += world.collision_queries - q0
    return np.array(times), queries, k


def _frames(family: str, n: int, noise: float, lighting: float) -> np.ndarray:
    world, k = World(generate(family, 0)), 0
    times = []
    for i in range(n):
        if world.outcome is not None:  # a tail swung out of the image: the next scene
            k += 1
            world = World(generate(family, k))
        world.step({"A": Command(-20, 20), "B": Command(15, -15)}, 1 / 30)
        if world.outcome is not None:
            continue
        t = time.perf_counter()
        render(world, noise=noise, lighting=lighting, seed=i)
        times.append(time.perf_counter() - t)
    return np.array(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--frames", type=int, default=500)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    print(
        "| family | step median (us) | steps/s | FCL calls/step | frame median (us) "
        "| frames/s | noisy frame median (us) |"
    )
    print("|---|---|---|---|---|---|---|")
    for family in families():
        st, queries, _ = _steps(family, args.steps)
        fr = _frames(family, args.frames, 0.0, 0.0)
        noisy = _frames(family, max(args.frames // 5, 20), 8.0, 0.3)
        print(
            f"| {family} | {np.median(st) * 1e6:.1f} | {1 / np.median(st):,.0f} | "
            f"{queries / len(st):.2f} | {np.median(fr) * 1e6:.0f} | {1 / np.median(fr):,.0f} "
            f"| {np.median(noisy) * 1e6:.0f} |"
        )


if __name__ == "__main__":
    main()
