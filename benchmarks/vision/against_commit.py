"""``perceive`` here against ``perceive`` at another commit, in the same run.

Run: ``python benchmarks/vision/against_commit.py BASE [--frames 100]`` from a git checkout.
The ``vision`` package as it was at commit ``BASE`` is exported to a temporary directory
under another name and imported beside the working tree's. Both then perceive the same
freshly rendered course-style frames of every family, each frame once, the order
alternating from frame to frame, so that the machine's speed, which varies by up to 2x from
hour to hour here, falls on both alike. Prints the median ms of each and their ratio per
family and noise level, and the largest difference between the two scenes' objects (px),
for a change meant to keep the results.
"""

from __future__ import annotations

import argparse
import importlib
import io
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

from arena_planners import vision
from arena_planners.arena import World, render
from arena_planners.arena.game.scenarios import families, generate

ROOT = Path(__file__).resolve().parents[2]
NAME = "vision_base"


def load_base(commit: str, into: Path):
    """The ``vision`` package at ``commit``, importable as :data:`NAME`."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "vision"], check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    package = into / NAME
    (into / "vision").rename(package)
    for path in package.glob("*.py"):
        text = re.sub(
            r"\b(from|import) (?:arena_planners\.)?vision\b", rf"\1 {NAME}", path.read_text()
        )
        path.write_text(text)
    sys.path.insert(0, str(into))
    return importlib.import_module(NAME)


def worst_difference(a, b) -> float:
    """The largest difference of centre or radius between two scenes' objects (inf when
    they do not list the same kinds of object)."""
    if [o.kind for o in a.objects] != [o.kind for o in b.objects]:
        return float("inf")
    gaps = [0.0]
    for p, q in zip(a.objects, b.objects, strict=True):
        gaps += [abs(p.centroid[0] - q.centroid[0]), abs(p.centroid[1] - q.centroid[1])]
        gaps.append(abs(p.radius - q.radius))
    return max(gaps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", help="the commit to compare with (e.g. HEAD~3, a hash)")
    parser.add_argument("--frames", type=int, default=100, help="frames a family and noise")
    parser.add_argument(
        "--family", action="append", choices=families(), help="only these (repeatable)"
    )
    parser.add_argument(
        "--noise", action="append", type=float, help="only these noise levels (repeatable)"
    )
    args = parser.parse_args()
    chosen = args.family or families()
    levels = args.noise or [0.0, 8.0, 16.0]
    with tempfile.TemporaryDirectory() as tmp:
        base = load_base(args.base, Path(tmp))
        for family in chosen:  # compile both first (the base's kernels are not cached)
            frame = render(World(generate(family, 0)), noise=8.0, lighting=0.3, seed=0)
            base.perceive(frame, "A"), vision.perceive(frame, "A")
        print(f"perceive at {args.base} against the working tree, {args.frames} frames a cell")
        print()
        print("| family | noise, lighting | base (ms) | now (ms) | ratio | largest gap (px) |")
        print("|---|---|---|---|---|---|")
        for family in chosen:
            for noise in levels:
                lighting = 0.3 if noise else 0.0
                times: dict[str, list[float]] = {"base": [], "now": []}
                worst = 0.0
                for seed in range(args.frames):
                    world = World(generate(family, seed))
                    frame = render(world, noise=noise, lighting=lighting, seed=seed)
                    calls = [("base", base.perceive), ("now", vision.perceive)]
                    scenes = {}
                    for name, perceive in calls if seed % 2 == 0 else calls[::-1]:
                        t = time.perf_counter()
                        scenes[name] = perceive(frame, "A")
                        times[name].append(time.perf_counter() - t)
                    worst = max(worst, worst_difference(scenes["base"], scenes["now"]))
                before, after = np.median(times["base"]) * 1e3, np.median(times["now"]) * 1e3
                print(
                    f"| {family} | {noise:g}, {lighting:g} | {before:.2f} | {after:.2f} "
                    f"| {before / after:.2f} | {worst:.1e} |"
                )


if __name__ == "__main__":
    main()
