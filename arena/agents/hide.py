"""The hiding tactics: ``hide`` (the whole footprint in an obstacle's laser shadow) and
``hide-report`` (the course report's rule as printed, section 5.3)."""

from __future__ import annotations

import math

import numpy as np

from arena_planners.arena.agents import hiding
from arena_planners.arena.agents.hiding import report_hide_point
from arena_planners.arena.agents.tactic import Decision, Observation, Tactic
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.arena.game.shadow import viewpoints
from arena_planners.core.defaults import ROBOT_RADIUS


class Hide(Tactic):
    """Hide the whole robot: go to the nearest pose whose footprint lies in an obstacle's
    laser shadow as the enemy's laser sees it (:func:`arena.agents.hiding.hide_pose`: from
    anywhere within ``reach`` px of its laser point where there is such a pose, else from
    the laser point now), ``margin`` px inside the shadow and ``clearance`` px clear of the
    obstacles, reached straight on or backing up where it can be (a turn swings the tail
    out); and again as the enemy moves round (it is a pursuit round an obstacle, and the
    hider has the inside line).

    Where no pose hides all of the robot (an obstacle narrower than the robot, seen from
    afar), the pose that leaves the least of it out: the shadow is widened by each of
    ``exposures`` px in turn (a sliver thinner than the attacker's firing corridor cannot
    be shot at). ``hysteresis``: another obstacle's pose must cost this much less (share
    of the current one's) before the robot switches to it; ``recompute``: px the enemy or
    the robot must move before the geometry is recomputed.
    """

    name = "hide"

    def __init__(
        self,
        robot_spec: RobotSpec | None = None,
        margin: float = 4.0,
        clearance: float = 6.0,
        reach: float = 30.0,
        exposures: tuple[float, ...] = (0.0, 3.0, 6.0, 10.0, 15.0, 25.0, 40.0),
        headings: int = 32,
        turn_weight: float = 30.0,
        hysteresis: float = 0.25,
        recompute: float = 3.0,
    ):
        self.spec = robot_spec or RobotSpec()
        self.margin, self.clearance, self.reach = margin, clearance, reach
        self.exposures, self.headings, self.turn_weight = tuple(exposures), headings, turn_weight
        self.hysteresis, self.recompute = hysteresis, recompute
        self.reset()

    def reset(self, seed: int = 0) -> None:
        super().reset(seed)
        self._goal: np.ndarray | None = None
        self._obstacle: int | None = None
        self._seen: tuple[list[float], list[float]] | None = None
        self._note = ""

    def decide(self, obs: Observation) -> Decision:
        if obs.own is None:
            return Decision(None, note="own robot not seen")
        if obs.enemy is None:
            return Decision(self._goal, note="enemy not seen: keep the last hiding pose")
        if (
            self._seen is not None
            and self._goal is not None
            and math.dist(obs.enemy[:2].tolist(), self._seen[1]) < self.recompute
            and math.dist(obs.own[:2].tolist(), self._seen[0]) < self.recompute
        ):
            return Decision(self._goal, note=self._note)
        self._seen = (obs.own[:2].tolist(), obs.enemy[:2].tolist())
        laser = self.spec.laser_point(obs.enemy)
        h, w = obs.free_mask.shape
        options, exposure = {}, 0.0
        for exposure, axis_only, reach in self._levels():
            options = hiding.hide_poses(
                obs.own, viewpoints(laser, reach), obs.obstacles, self.spec.footprint_dims,
                (0.0, 0.0, w, h), self.clearance, -exposure, self.headings, self.turn_weight,
                axis_only,
            )  # fmt: skip
            if options:
                break
        if not options:
            self._goal, self._obstacle = None, None
            return Decision(None, note="no obstacle can hide the robot")
        i = min(options, key=lambda k: options[k][1])
        if self._obstacle in options:
            if options[self._obstacle][1] <= options[i][1] * (1 + self.hysteresis) + 5.0:
                i = self._obstacle  # keep hiding behind the same obstacle
        self._goal, self._obstacle = options[i][0], i
        out = f", {max(exposure, 0.0):g} px out" if exposure > 0 else ""
        self._note = f"hiding behind obstacle {i}{out}"
        return Decision(self._goal, note=self._note)

    def _levels(self):
        """What the search settles for, best first: hidden from wherever the enemy's laser
        can be within ``reach`` px, then from where it is, each straight on or backing up
        before turning (a turn swings the tail); then ever more of the robot out of the
        shadow."""
        if self.reach > 0:
            yield (-self.margin, True, self.reach)
            yield (-self.margin, False, self.reach)
        yield (-self.margin, True, 0.0)
        yield (-self.margin, False, 0.0)
        for e in self.exposures:
            yield (e, True, 0.0)
            yield (e, False, 0.0)


class HideReport(Tactic):
    """The course report's hiding rule as printed (section 5.2-5.3): the nearest of the feet
    of the perpendiculars from the robot onto the lines from the enemy through each
    obstacle, behind the obstacle, facing away from the enemy
    (:func:`arena.agents.hiding.report_hide_point`), followed as the enemy moves. It hides the
    robot's centre, not its body: the report's own measure of what hiding is worth."""

    name = "hide-report"

    def __init__(self, robot_radius: float = ROBOT_RADIUS):
        self.robot_radius = robot_radius
        self.reset()

    def decide(self, obs: Observation) -> Decision:
        if obs.own is None or obs.enemy is None:
            return Decision(None, note="robot or enemy not seen")
        point, i = report_hide_point(obs.own, obs.enemy, obs.obstacles, self.robot_radius)
        if point is None:
            return Decision(None, note="no obstacle")
        return Decision(point, note=f"behind obstacle {i} (the report's rule)")
