"""Perception accuracy against the renderer's ground truth, and its speed.

Run: ``python benchmarks/vision/run.py [--frames 500]``. For every scenario family, noise-
free and with ``noise=8, lighting=0.3``: identification of every visible object's kind,
spurious objects, own and enemy pose errors, obstacle centre and radius errors; then the
median time of ``perceive`` on a 640x480 frame, split into the whole-frame stage (downscale,
illumination fit, candidate regions) and the per-region stage. One core.
"""

from __future__ import annotations

import argparse
import time

import cv2
import numpy as np

import vision
from arena import World, render
from arena.perception_eval import evaluate
from arena.scenarios import families, generate
from vision import perception
from vision.illumination import fit_gain


def accuracy(family: str, frames: int, noise: float, lighting: float) -> dict:
    ident = total = spurious = 0
    pos, head, centre, radius, times = [], [], [], [], []
    for seed in range(frames):
        world = World(generate(family, seed))
        frame = render(world, noise=noise, lighting=lighting, seed=seed)
        t = time.perf_counter()
        scene = vision.perceive(frame, "A")
        times.append(time.perf_counter() - t)
        e = evaluate(scene, world, "A")
        ident, total, spurious = ident + e.identified, total + e.objects, spurious + e.spurious
        pos += [e.self_position, e.enemy_position]
        head += [e.self_heading, e.enemy_heading]
        centre += e.centre_errors
        radius += e.radius_errors
    pos, head = np.array(pos), np.array(head)
    return {
        "ident": ident / total,
        "objects": total,
        "spurious": spurious / frames,
        "unseen": int(np.isnan(pos).sum()),
        "pos": np.nanmedian(pos),
        "pos95": np.nanpercentile(pos, 95),
        "head": np.nanmedian(head),
        "centre": np.median(centre),
        "radius": np.median(radius),
        "radius95": np.percentile(radius, 95),
        "time": np.median(times),
    }


def stages(family: str, n: int = 200) -> tuple[float, float]:
    """Median seconds of the whole-frame stage and of the whole call."""
    world = World(generate(family, 0))
    frame = render(world)
    palette = vision.Palette()
    classes = perception._Classes(palette, "A")
    whole, total = [], []
    for _ in range(n):
        t = time.perf_counter()
        small = perception._downscale(frame)
        coef = fit_gain(small, 4.0, palette.background)
        cand = perception._candidate_regions(small, coef, 4.0, classes)
        cv2.connectedComponentsWithStats(cand, connectivity=8)
        whole.append(time.perf_counter() - t)
        t = time.perf_counter()
        vision.perceive(frame, "A")
        total.append(time.perf_counter() - t)
    return float(np.median(whole)), float(np.median(total))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=500)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    print(
        "| family | frames | noise, lighting | identified | spurious/frame | pose unseen "
        "| pose error median (px) | p95 | heading median (rad) | obstacle centre median "
        "(px) | radius median (px) | radius p95 | perceive median (ms) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for family in families():
        for noise, lighting in ((0.0, 0.0), (8.0, 0.3)):
            a = accuracy(family, args.frames, noise, lighting)
            print(
                f"| {family} | {args.frames} | {noise:g}, {lighting:g} | "
                f"{100 * a['ident']:.2f}% of {a['objects']} | {a['spurious']:.3f} | "
                f"{a['unseen']} | {a['pos']:.3f} | {a['pos95']:.3f} | {a['head']:.4f} | "
                f"{a['centre']:.3f} | {a['radius']:.3f} | {a['radius95']:.3f} | "
                f"{a['time'] * 1e3:.2f} |",
                flush=True,
            )
    print("\n| family | whole-frame stage (ms) | per-region stage (ms) | total (ms) |")
    print("|---|---|---|---|")
    for family in families():
        whole, total = stages(family)
        print(f"| {family} | {whole * 1e3:.2f} | {(total - whole) * 1e3:.2f} | {total * 1e3:.2f} |")


if __name__ == "__main__":
    main()
