"""Perception accuracy against the renderer's ground truth, and its speed.

Run: ``python benchmarks/vision/run.py [--frames 500] [--noise 16] [--parts stages ...]``.
For every scenario family, noise-free and with ``noise=8`` (or each ``--noise``) and
``lighting=0.3``: identification of every visible object's kind, spurious objects
(duplicates and wrong kinds too) and phantoms (an object where there is none), own and
enemy pose errors, obstacle centre and radius errors, and the median time of ``perceive``
on a 640x480 frame (``accuracy``); the median time of each of its stages (illumination
fit, detection grid, whole-disc fits, then the general path for occluded, cut or merged
discs: classifying its regions' pixels and their circles; the rest is the passes over the
dark cells of course robots' rings and wheels, and building the scene, mostly Python),
with the share of regions that needed the general path (``stages``); the general path's
compiled kernel against its OpenCV twin, as a ratio in one run (``general``); and
``vision.Tracker`` over match-like video (``tracking``). ``--parts`` picks some of these
tables (default: all). One core.
"""

from __future__ import annotations

import argparse
import math
import time

import cv2
import numpy as np

from arena_planners import vision
from arena_planners.arena import Camera, Command, World, render
from arena_planners.arena.compare.perception_eval import evaluate
from arena_planners.arena.game.scenarios import families, generate
from arena_planners.vision import occluded, perception, reference
from arena_planners.vision.discs import whole_discs
from arena_planners.vision.grid import Grid
from arena_planners.vision.illumination import fit_gain


def accuracy(family: str, frames: int, noise: float, lighting: float, style: str) -> dict:
    ident = total = spurious = clean = no_phantom = 0
    pos, head, centre, radius, times = [], [], [], [], []
    for seed in range(frames):
        world = World(generate(family, seed))
        frame = render(world, noise=noise, lighting=lighting, seed=seed, style=style)
        t = time.perf_counter()
        scene = vision.perceive(frame, "A")
        times.append(time.perf_counter() - t)
        e = evaluate(scene, world, "A")
        ident, total, spurious = ident + e.identified, total + e.objects, spurious + e.spurious
        clean += e.spurious == 0
        no_phantom += e.phantoms == 0
        pos += [e.self_position, e.enemy_position]
        head += [e.self_heading, e.enemy_heading]
        centre += e.centre_errors
        radius += e.radius_errors
    pos, head = np.array(pos), np.array(head)
    return {
        "ident": ident / total,
        "objects": total,
        "spurious": spurious / frames,
        "clean": clean / frames,
        "no_phantom": no_phantom / frames,
        "unseen": int(np.isnan(pos).sum()),
        "pos": np.nanmedian(pos),
        "pos95": np.nanpercentile(pos, 95),
        "head": np.nanmedian(head),
        "centre": np.median(centre),
        "radius": np.median(radius),
        "radius95": np.percentile(radius, 95),
        "time": np.median(times),
    }


def stages(family: str, style: str, n: int = 200) -> dict:
    """Median microseconds of each stage of ``perceive`` on one frame of ``family``, and the
    share of regions that took the general path (over ``n`` seeds). The general path's two
    compiled steps (``classify``, ``circles``) are timed inside ``perceive``, by wrappers."""
    palette = vision.Palette()
    classes = perception._Classes(palette, "A")
    times: dict[str, list[float]] = {k: [] for k in ("gain", "grid", "discs", "total")}
    inside = {"classify": 0.0, "circles": 0.0}
    calls = dict.fromkeys(inside, 0)  # how often perceive called each step: a count
    for k in inside:
        times[k] = []
    general = regions = 0
    spies = {"_classify": "classify", "region_circles": "circles"}
    real = {name: getattr(perception, name) for name in spies}

    def timed(name: str):
        def call(*args):
            t = time.perf_counter()
            out = real[name](*args)
            inside[spies[name]] += time.perf_counter() - t
            calls[spies[name]] += 1
            return out

        return call

    for seed in range(n):
        frame = render(World(generate(family, seed)), style=style)
        t0 = time.perf_counter()
        coef = fit_gain(frame, palette.background)
        t1 = time.perf_counter()
        g = Grid(frame, coef, classes.rgb64, classes.chroma_threshold, classes.dark_threshold)
        t2 = time.perf_counter()
        whole_discs(
            frame, coef, classes.rgb64, g.count, g.mean, g.box, 4, 4.0, 0.6, classes.surfaces, 30.0
        )
        t3 = time.perf_counter()
        inside.update(classify=0.0, circles=0.0)
        for name in spies:
            setattr(perception, name, timed(name))
        try:
            scene = vision.perceive(frame, "A")
            t4 = time.perf_counter()
        finally:
            for name, fn in real.items():
                setattr(perception, name, fn)
        parts = (t1 - t0, t2 - t1, t3 - t2, t4 - t3, inside["classify"], inside["circles"])
        for k, v in zip(times, parts, strict=True):
            times[k].append(v * 1e6)
        general += scene.stats["general_path"]
        regions += scene.stats["regions"]
    out = {k: float(np.median(v)) for k, v in times.items()}
    out["general"] = general / max(regions, 1)
    out |= {f"calls_{k}": v for k, v in calls.items()}
    return out


def general_path(family: str, style: str, n: int = 40) -> dict:
    """The general path on ``n`` frames of ``family``: the compiled kernel
    (:func:`vision.occluded.region_circles`) against its twin (OpenCV over each colour's
    whole box, blob by blob), both on the regions ``perceive`` hands the kernel, each the
    best of 3 runs a region, in one run; with the circles per frame (machine-independent)."""
    calls: list[tuple] = []

    def spy(*args):
        calls.append(args)
        return occluded.region_circles(*args)

    perception.region_circles = spy
    try:
        for seed in range(n):
            vision.perceive(render(World(generate(family, seed)), style=style, seed=seed), "A")
    finally:
        perception.region_circles = occluded.region_circles
    if not calls:
        return {"kernel": 0.0, "twin": 0.0, "circles": 0.0}

    def best(fn, args) -> float:
        out = math.inf
        for _ in range(3):
            t = time.perf_counter()
            fn(*args)
            out = min(out, time.perf_counter() - t)
        return out

    kernel = sum(best(occluded.region_circles, a) for a in calls)
    twin = sum(best(reference.region_circles, a) for a in calls)
    circles = sum(len(occluded.region_circles(*a)) for a in calls)
    return {"kernel": kernel / n * 1e3, "twin": twin / n * 1e3, "circles": circles / n}


def tracking(family: str, style: str, seeds: int = 5, ticks: int = 60) -> dict:
    """``vision.Tracker`` over match-like video of ``family`` (both robots driving, camera
    noise 8 fresh each frame, lighting 0.3 the same all along): the median time of a
    tracked frame and of a full look, and how many frames were full looks."""
    tracked, full, frames = [], [], 0
    for seed in range(seeds):
        world = World(generate(family, seed))
        camera = Camera(world, style=style)
        tracker = vision.Tracker("A", refresh=30)
        for tick in range(ticks):
            frame = camera.frame(noise=8.0, lighting=0.3, seed=tick, lighting_seed=seed)
            looks = tracker.full_looks
            t = time.perf_counter()
            tracker.track(frame)
            (full if tracker.full_looks > looks else tracked).append(time.perf_counter() - t)
            frames += 1
            world.step({"A": Command(20.0, 24.0), "B": Command(-15.0, -12.0)}, 1 / 30)
            if world.outcome is not None:
                break
    return {
        "tracked": float(np.median(tracked)) * 1e3 if tracked else math.nan,
        "full": float(np.median(full)) * 1e3 if full else math.nan,
        "looks": len(full),
        "frames": frames,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=500)
    parser.add_argument("--style", default="course", choices=["course", "flat"])
    parser.add_argument(
        "--noise",
        type=float,
        action="append",
        help="camera noise levels besides none (repeatable; default 8, with lighting 0.3)",
    )
    parser.add_argument(
        "--parts",
        nargs="+",
        choices=PARTS,
        default=list(PARTS),
        help="which tables to print (default: all)",
    )
    args = parser.parse_args()
    levels = [(0.0, 0.0)] + [(n, 0.3) for n in (args.noise or [8.0])]
    cv2.setNumThreads(1)
    print(f"style {args.style}")
    if "accuracy" in args.parts:
        _accuracy_table(args.frames, levels, args.style)

    def stage_cells(family: str) -> list[str]:
        s = stages(family, args.style)
        rest = s["total"] - s["gain"] - s["grid"] - s["discs"] - s["classify"] - s["circles"]
        times = (s["total"], s["gain"], s["grid"], s["discs"], s["classify"], s["circles"])
        return [*(f"{t:.0f}" for t in (*times, rest)), f"{100 * s['general']:.1f}%"]

    def general_cells(family: str) -> list[str]:
        g = general_path(family, args.style)
        ratio = g["twin"] / g["kernel"] if g["kernel"] else math.nan
        return [f"{g['kernel']:.2f}", f"{g['twin']:.2f}", f"{ratio:.1f}", f"{g['circles']:.1f}"]

    def tracking_cells(family: str) -> list[str]:
        k = tracking(family, args.style)
        return [f"{k['tracked']:.2f}", f"{k['full']:.2f}", str(k["looks"]), str(k["frames"])]

    if "stages" in args.parts:
        _per_family(
            ("perceive median (us)", "illumination fit", "detection grid", "whole discs",
             "general path: classify", "general path: circles", "rest (dark cells, scene)",
             "regions on the general path"),
            stage_cells,
        )  # fmt: skip
    if "general" in args.parts:
        _per_family(
            ("general path, compiled (ms a frame)", "its OpenCV twin", "ratio",
             "circles a frame on it"),
            general_cells,
        )  # fmt: skip
    if "tracking" in args.parts:
        _per_family(
            ("Tracker, a followed frame (ms)", "a full look (ms)", "full looks", "frames"),
            tracking_cells,
        )


#: the tables ``--parts`` may pick
PARTS = ("accuracy", "stages", "general", "tracking")


def _accuracy_table(frames: int, levels: list[tuple[float, float]], style: str) -> None:
    """The accuracy table: a row per family and noise level."""
    print(
        "\n| family | frames | noise, lighting | identified | spurious/frame | frames with none "
        "| frames with no phantom | pose unseen "
        "| pose error median (px) | p95 | heading median (rad) | obstacle centre median "
        "(px) | radius median (px) | radius p95 | perceive median (ms) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for family in families():
        for noise, lighting in levels:
            a = accuracy(family, frames, noise, lighting, style)
            print(
                f"| {family} | {frames} | {noise:g}, {lighting:g} | "
                f"{100 * a['ident']:.2f}% of {a['objects']} | {a['spurious']:.3f} | "
                f"{100 * a['clean']:.1f}% | {100 * a['no_phantom']:.1f}% | "
                f"{a['unseen']} | {a['pos']:.3f} | {a['pos95']:.3f} | {a['head']:.4f} | "
                f"{a['centre']:.3f} | {a['radius']:.3f} | {a['radius95']:.3f} | "
                f"{a['time'] * 1e3:.2f} |",
                flush=True,
            )


def _per_family(columns: tuple[str, ...], cells) -> None:
    """A markdown table, after a blank line: a row per scenario family, its cells from
    ``cells(family)``."""
    _header("family", *columns)
    for family in families():
        print("| " + " | ".join([family, *cells(family)]) + " |", flush=True)


def _header(*columns: str) -> None:
    """A markdown table's header, after a blank line."""
    print("\n| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))


if __name__ == "__main__":
    main()
