"""How well could any hider do? A bound: a holonomic ghost against the real attacker.

Run: ``python benchmarks/match/hiding_bound.py [--seeds 100] [--workers 2]
[--obstacle-scale 1.0]``.

The course robot is wider (84 px) than any obstacle (71-79 px across), so its body fits
in a shadow only where the shadow has widened, and a differential drive cannot slide
sideways to follow a shadow that swings as the attacker moves. This measures what no
tactic for that robot can beat: a hider that moves in any direction at the robot's top
speed (100 px/s) and turns at its top turning rate (1.65 rad/s) at once, every tick
straight for the nearest pose whose whole footprint is hidden from the attacker's laser
(:func:`arena.agents.hiding.hide_pose`, 4 px inside the shadow, any heading; hidden from the
laser where it is, or, the second ghost, from anywhere it can be within 30 px where there
is such a pose), never planning,
never stopping to turn; the attacker is the real one (rrtconnect, PI, ground truth). Each
``contested`` seed is played three ways: against ``idle``, against ``hide`` and against
the ghost. A ghost hit rate close to idle's says the game's geometry, not the tactic,
decides: a body wider than the obstacles cannot stay hidden from an attacker that moves.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from multiprocessing import get_context

import numpy as np

import arena_planners.arena.match as match
from arena_planners.arena.agents import hiding
from arena_planners.arena.compare.metrics import wilson
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.arena.game.scenario import Scenario
from arena_planners.arena.game.scenarios import generate
from arena_planners.arena.game.shadow import viewpoints
from arena_planners.arena.game.world import World
from arena_planners.arena.match import MatchSpec, Team, play

#: px: the ghost hides from anywhere the attacker's laser can be within this much (0.3 s at
#: top speed), where it can, as ``hide`` does; its other variant hides from the laser now
REACH = 30.0


class GhostWorld(World):
    """The world with robot B moved as the holonomic ghost before each step."""

    reach = REACH

    def step(self, commands, dt):
        if self.outcome is None:
            self._ghost(dt)
        return super().step(commands, dt)

    def _ghost(self, dt: float) -> None:
        spec = self.specs["B"]
        own, laser = self.pose("B"), spec.laser_point(self.pose("A"))
        w, h = self.size
        for reach in (self.reach, 0.0):  # hidden from where the laser can be soon, else now
            goal, _ = hiding.hide_pose(
                own, viewpoints(laser, reach), self.obstacles, spec.footprint_dims,
                (0.0, 0.0, w, h),
            )  # fmt: skip
            if goal is not None:
                break
        else:
            return
        step = spec.max_wheel_speed * dt
        turn = 2.0 * spec.max_wheel_speed / spec.wheel_base * dt
        d = goal[:2] - own[:2]
        gap = float(np.hypot(*d))
        xy = own[:2] + (d * min(1.0, step / gap) if gap > 1e-9 else 0.0)
        dth = math.remainder(float(goal[2] - own[2]), 2 * math.pi)
        theta = own[2] + max(-turn, min(turn, dth))
        pose = (float(xy[0]), float(xy[1]), float(theta))
        robot = self._robot("B")
        if self._fits(pose):
            robot.pose = pose

    def _fits(self, pose) -> bool:
        """Whether B's footprint at ``pose`` is inside the image and off the obstacles and
        the attacker."""
        from arena_planners.arena.agents.recovery import clearance, edge_clearance

        spec = self.specs["B"]
        w, h = self.size
        if edge_clearance(spec, pose, (0.0, 0.0, w, h)) < 1.0:
            return False
        if len(self.obstacles) and clearance(spec, pose, self.obstacles) < 1.0:
            return False
        a = self.pose("A")
        return math.hypot(pose[0] - a[0], pose[1] - a[1]) > 2 * spec.circumscribed_radius or (
            clearance(spec, pose, np.array([[a[0], a[1], spec.width / 2]])) > 1.0
        )


def scenario(seed: int, scale: float) -> Scenario | None:
    """Contested seed ``seed`` with every obstacle's radius times ``scale``; ``None`` when
    the wider obstacles reach a robot's start (the seed is left out, and counted)."""
    base = generate("contested", seed)
    if scale == 1.0:
        return base
    wide = base.obstacles.copy()
    wide[:, 2] *= scale
    try:
        out = dataclasses.replace(base, obstacles=wide)
        out.validate(RobotSpec())
    except ValueError:
        return None
    return out


def _one(args: tuple[str, int, float]) -> tuple[str, int, str | None, float]:
    opponent, seed, scale = args
    ghost = opponent.startswith("ghost")
    GhostWorld.reach = REACH if opponent == "ghost, 30 px ahead" else 0.0
    match.World = GhostWorld if ghost else World
    world = scenario(seed, scale)
    if world is None:
        return opponent, seed, None, math.nan
    spec = MatchSpec(
        world,
        seed,
        Team("attack", "rrtconnect", "pi", "truth"),
        Team("idle" if ghost else opponent, "rrtconnect", "pi", "truth"),
        time_limit=30.0,
        seed=seed,
    )
    result = play(spec)
    return opponent, seed, result.outcome, result.time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--obstacle-scale",
        type=float,
        default=1.0,
        help="every obstacle's radius times this (the seeds where they reach a start are "
        "left out): does hiding work once the obstacles are wider than the robot?",
    )
    args = parser.parse_args()
    opponents = ("idle", "hide-report", "hide", "ghost", "ghost, 30 px ahead")
    jobs = [(o, s, args.obstacle_scale) for o in opponents for s in range(args.seeds)]
    with get_context("fork").Pool(args.workers) as pool:
        rows = pool.map(_one, jobs, chunksize=4)
    left_out = sorted({r[1] for r in rows if r[2] is None})
    rows = [r for r in rows if r[2] is not None]
    print(
        f"contested seeds 0-{args.seeds - 1}, obstacles x{args.obstacle_scale:g} "
        f"({len(left_out)} seeds left out: the obstacles reach a start), 30 s, attacker "
        "rrtconnect / PI / ground truth"
    )
    print()
    print("| hider | matches | hits | hit rate | 95% Wilson interval | median time to hit (s) |")
    print("|---|---|---|---|---|---|")
    for opponent in opponents:
        mine = [r for r in rows if r[0] == opponent]
        k = sum(r[2] == "hit" for r in mine)
        lo, hi = wilson(k, len(mine))
        times = [r[3] for r in mine if r[2] == "hit"]
        median = float(np.median(times)) if times else math.nan
        print(
            f"| {opponent} | {len(mine)} | {k} | {k / len(mine):.2f} | [{lo:.2f}, {hi:.2f}] "
            f"| {median:.2f} |"
        )


if __name__ == "__main__":
    main()
