"""Robot poses on the course's own frames: each team's marker layout against one for both.

    python benchmarks/vision/course_files.py --sprites DIR [--seeds 30] [--frames F.bmp ...]

``DIR`` is a folder of the course simulator's image files (``background.bmp``,
``robot_A.bmp``, ``robot_B.bmp``, ``obstacle_<colour>.bmp``; the course's users have them,
and the project does not ship them). Two measurements:

1. Frames composed from those files as the simulator composes them (``render(world,
   sprites=DIR)``), the ``course`` family's seeds, known poses: both robots' position and
   heading errors when vision uses the course's two layouts (its default), layouts measured
   from the files by ``RobotSpec.from_sprite``, and one layout on the centre line for both
   robots (``marker_offsets=(0, 80)``, what vision assumed before each team had its own).
2. The simulator's own frames (``--frames``, e.g. its ``output.bmp``), whose poses nobody
   wrote down: each robot's true pose is found by composing the files at a pose and
   minimizing the squared difference from the frame round the robot (Nelder-Mead from
   vision's answer; at the optimum the composed robot matches the frame to the last grey
   level, so it is the simulator's pose), then compared with vision's.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
from scipy.optimize import minimize

from arena_planners import vision
from arena_planners.arena import RobotSpec, World, render
from arena_planners.arena.game.scenarios import generate
from arena_planners.arena.game.sprites import Sprites, compose


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def composed(sprites: Sprites, seeds: int, layouts: dict) -> None:
    errors = {name: {"A": ([], []), "B": ([], [])} for name in layouts}
    for seed in range(seeds):
        world = World(generate("course", seed))
        frame = render(world, sprites=sprites)
        for name, kwargs in layouts.items():
            scene = vision.perceive(frame, "A", **kwargs)
            for team, pose in (("A", scene.self_pose), ("B", scene.enemy_pose)):
                truth = world.pose(team)
                d = math.inf if pose is None else math.dist(pose[:2], truth[:2])
                h = math.inf if pose is None else abs(wrap(pose[2] - truth[2]))
                errors[name][team][0].append(d)
                errors[name][team][1].append(h)
    print(f"Frames composed from the course's files, course seeds 0-{seeds - 1}:")
    print()
    print("| layouts | robot | median px | max px | within 1 px | max heading error (rad) |")
    print("|---|---|---|---|---|---|")
    for name, by_team in errors.items():
        for team, (d, h) in by_team.items():
            d = np.array(d)
            print(
                f"| {name} | {team} | {np.median(d):.2f} | {d.max():.2f} | "
                f"{int((d <= 1).sum())} of {len(d)} | {max(h):.4f} |"
            )


class _Still:
    """What composing reads of a world: the frame's obstacles and two robots at poses."""

    def __init__(self, size, obstacles, colours, poses, specs):
        self.size, self.obstacles = size, obstacles
        self.scenario = SimpleNamespace(colours=colours)
        self.poses, self.specs = poses, specs

    def pose(self, team):
        return self.poses[team]

    def beam(self, team):
        return None

    def servo_angle(self, team):
        return 0.0


def fitted(frame: np.ndarray, sprites: Sprites, scene, team: str, start: np.ndarray):
    """The pose at which the course's files, composed, match ``frame`` round ``team``'s
    robot: ``(pose, mean absolute difference there in grey levels)``."""
    h, w = frame.shape[:2]
    obstacles = np.asarray(scene.obstacles, float)
    colours = tuple(o.colour for o in scene.objects if o.kind == "obstacle")
    other = "B" if team == "A" else "A"
    own = scene.self_pose if team == "A" else scene.enemy_pose
    them = scene.enemy_pose if team == "A" else scene.self_pose
    x, y = float(own[0]), float(own[1])
    window = (slice(max(int(y) - 130, 0), int(y) + 130), slice(max(int(x) - 130, 0), int(x) + 130))
    target = frame[window].astype(float)

    def cost(p):
        poses = {team: np.array(p, float), other: np.array(them, float)}
        world = _Still((w, h), obstacles, colours, poses, None)
        return float(np.mean((compose(world, sprites, player=team)[window] - target) ** 2))

    start = np.asarray(start, float)
    simplex = np.vstack([start, start + [1.0, 0, 0], start + [0, 1.0, 0], start + [0, 0, 0.02]])
    best = minimize(
        cost, start, method="Nelder-Mead",
        options={"xatol": 1e-3, "fatol": 1e-4, "initial_simplex": simplex},
    )  # fmt: skip
    poses = {team: best.x, other: np.array(them, float)}
    world = _Still((w, h), obstacles, colours, poses, None)
    residual = np.abs(compose(world, sprites, player=team)[window].astype(float) - target)
    return best.x, float(residual.mean())


def own_frames(sprites: Sprites, frames: list[Path]) -> None:
    print()
    print("The simulator's own frames (true poses found by fitting the composed files):")
    print()
    print("| frame | robot | vision (x, y, theta) | fitted | error px | heading error (rad) "
          "| fit residual (grey levels) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    seen = {}
    for path in frames:
        img = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if img is None:
            raise SystemExit(f"{path}: not a readable image")
        frame = np.ascontiguousarray(img[:, :, ::-1])
        key = frame.tobytes()
        if key in seen:
            print(f"| {path.name} | | the same frame as {seen[key]} | | | | |")
            continue
        seen[key] = path.name
        scene = vision.perceive(frame, "A")
        for team, pose in (("A", scene.self_pose), ("B", scene.enemy_pose)):
            if pose is None:
                print(f"| {path.name} | {team} | not seen | | | | |")
                continue
            truth, residual = fitted(frame, sprites, scene, team, pose)
            d, h = math.dist(pose[:2], truth[:2]), abs(wrap(pose[2] - truth[2]))
            print(
                f"| {path.name} | {team} | {pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.4f} | "
                f"{truth[0]:.2f}, {truth[1]:.2f}, {truth[2]:.4f} | {d:.2f} | {h:.4f} | "
                f"{residual:.2f} |",
                flush=True,
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sprites", type=Path, required=True, help="the course's image files")
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--frames", type=Path, nargs="*", default=[])
    args = ap.parse_args()
    sprites = Sprites.load(args.sprites)
    measured = {t: RobotSpec.from_sprite(args.sprites / f"robot_{t}.bmp") for t in "AB"}
    layouts = {
        "the course's two (default)": {},
        "measured from the files": {"specs": measured},
        "one, on the centre line (0, 80)": {"marker_offsets": (0.0, 80.0)},
    }
    composed(sprites, args.seeds, layouts)
    if args.frames:
        own_frames(sprites, args.frames)


if __name__ == "__main__":
    main()
