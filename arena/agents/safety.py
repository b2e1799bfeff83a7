"""The safety pipeline: the layers between a team's controller and its wheels.

A path planned for a disc smaller than the footprint, or a turn in place, can bring a corner
or the tail against an obstacle or the other robot; a turn by the image's edge can swing a
corner out of the image (which loses the match); a robot can get stuck, or boxed in where
its planner's disc finds no way. Each of those is one layer. A layer follows one protocol,
:class:`SafetyLayer`: it takes the proposed wheel speeds and what the robot sees
(:class:`Seen`) and returns the wheel speeds to pass on with the reason it changed them
(``""`` when it did not). :func:`layers` builds a team's list, in order, from its spec; the
agent runs the list (:func:`run`); adding a layer is adding an item, not editing a loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from arena_planners.arena.agents.manoeuvre import Manoeuvre, Stall, path_remaining
from arena_planners.arena.agents.navigation import Navigator
from arena_planners.arena.agents.recovery import Clearance, Recovery, edge_escape, keep_inside
from arena_planners.arena.agents.tactic import Decision, Observation
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.core.geometry import wrap_angle

Wheels = tuple[float, float]

#: px: a goal this far that the robot has no path to is one to manoeuvre towards
FAR_GOAL = 40.0
#: rad: a turn in place this near its heading is done
TURN_DONE = 0.02


@dataclass(frozen=True)
class Seen:
    """What the layers see this tick: the robot's observation and its tactic's decision,
    what its footprint must keep off (the obstacles and the other robot's covering discs,
    ``around``; the other robot's alone, ``enemy``), the image's rectangle and the tick."""

    obs: Observation
    decision: Decision
    around: np.ndarray
    enemy: np.ndarray
    image: tuple[float, float, float, float]
    dt: float


class SafetyLayer(Protocol):
    """One step of the pipeline."""

    name: str

    def apply(self, wheels: Wheels, seen: Seen) -> tuple[Wheels, str]:
        """The wheel speeds to pass on, and why they differ from ``wheels`` (``""``: they
        do not)."""
        ...


def run(pipeline: list[SafetyLayer], wheels: Wheels, seen: Seen) -> tuple[Wheels, list[str]]:
    """``wheels`` through every layer in order; the final speeds and each change's reason."""
    reasons = []
    for layer in pipeline:
        wheels, why = layer.apply(wheels, seen)
        if why:
            reasons.append(why)
    return wheels, reasons


class EdgeRoom:
    """A turn by the image's edge would swing a corner out: first move to where there is
    room (driving straight on or back needs none; :class:`KeepInside` sees to that)."""

    name = "edge room"

    def __init__(self, spec: RobotSpec, nav: Navigator):
        self.spec, self.nav = spec, nav

    def apply(self, wheels: Wheels, seen: Seen) -> tuple[Wheels, str]:
        left, right = wheels
        turning = abs(right - left) > 0.1 * max(abs(left), abs(right), 1.0)
        if not turning or (seen.decision.goal is None and self.nav.path is None):
            return wheels, ""
        escape = edge_escape(self.spec, seen.obs.own, seen.image, seen.around)
        return (escape, "moving off the edge to turn") if escape is not None else (wheels, "")


class BackOff:
    """A robot that drives for ``stuck_time`` s without getting anywhere backs off along the
    clearest short move, then plans afresh round a wider disc for a while
    (:class:`~arena.agents.recovery.Recovery`)."""

    name = "back off"

    def __init__(self, recovery: Recovery, nav: Navigator):
        self.recovery, self.nav = recovery, nav

    def apply(self, wheels: Wheels, seen: Seen) -> tuple[Wheels, str]:
        obs = seen.obs
        left, right, fresh = self.recovery.step(obs.time, obs.own, seen.around, seen.image, *wheels)
        if fresh:  # backed off: plan afresh from here, wider for a while
            self.nav.backed_off(obs.time)
        return (left, right), ("backing off" if (left, right) != wheels else "")


class KeepClear:
    """A command that would bring the footprint against an obstacle or the other robot
    within a moment is replaced by the safe short move that leaves the most room to turn
    (:class:`~arena.agents.recovery.Clearance`)."""

    name = "keep clear"

    def __init__(self, clearance: Clearance):
        self.clearance = clearance

    def apply(self, wheels: Wheels, seen: Seen) -> tuple[Wheels, str]:
        obs = seen.obs
        out = self.clearance.step(obs.time, obs.own, *wheels, seen.around, seen.image)
        return out, ("round an obstacle" if out != wheels else "")


class StallWatch:
    """A robot that follows its path without getting on along it (boxed in), whose planner
    finds no way for its disc to a far goal (hemmed in), or whose turn in place gets no
    nearer its heading (wedged) plans a many-point turn for its whole footprint
    (:class:`~arena.agents.manoeuvre.Manoeuvre`), which then drives itself; ``took_over``
    says whether it did this tick."""

    name = "stall watch"

    def __init__(self, spec: RobotSpec, nav: Navigator, stall: Stall, manoeuvre: Manoeuvre):
        self.spec, self.nav, self.stall, self.manoeuvre = spec, nav, stall, manoeuvre
        self.took_over = False

    def apply(self, wheels: Wheels, seen: Seen) -> tuple[Wheels, str]:
        self.took_over = False
        obs, decision = seen.obs, seen.decision
        ahead = way_on(self.nav, obs, decision)
        turn = None
        if ahead is None or ahead[1] < 1.0:
            # nothing left to drive: a turn in place the robot does not get on with (its
            # tail against an obstacle or the image's edge) is a stall too
            turn = turn_to_make(self.spec, obs, decision)
        to_go = turn[1] if turn is not None else (ahead[1] if ahead is not None else None)
        if not self.stall.update(obs.time, to_go):
            return wheels, ""
        if turn is not None:
            planned = self.manoeuvre.turn(obs.time, obs.own, turn[0], seen.around, seen.image)
        else:
            goal = decision.goal
            heading = float(goal[2]) if goal is not None and len(goal) == 3 else None
            planned = self.manoeuvre.plan(
                obs.time, obs.own, ahead[0], seen.around, seen.image, heading
            )
        # (a manoeuvre may be over at once: its first move would near the other robot)
        way_out = (
            self.manoeuvre.command(obs.time, obs.own, seen.dt, seen.enemy) if planned else None
        )
        if way_out is None:
            return wheels, ""
        self.took_over = True
        return way_out, "manoeuvre planned"


class KeepInside:
    """No command takes the footprint out of the image within a tick (leaving it loses the
    match): the last layer, always (:func:`~arena.agents.recovery.keep_inside`)."""

    name = "keep inside"

    def __init__(self, spec: RobotSpec):
        self.spec = spec

    def apply(self, wheels: Wheels, seen: Seen) -> tuple[Wheels, str]:
        out = keep_inside(self.spec, seen.obs.own, *wheels, seen.dt, seen.image)
        return out, ("kept inside the image" if out != wheels else "")


def way_on(nav: Navigator, obs: Observation, decision: Decision):
    """Where the robot is to go on from here, and how far that is (px): the rest of the
    path it follows to its goal; else (no path, or one that ends short of the goal: the
    planner's disc found no way there) straight to a goal farther than :data:`FAR_GOAL`;
    ``None`` with neither (standing, aiming, turning in place)."""
    goal = None if decision.goal is None else np.asarray(decision.goal[:2], float)
    if nav.path is not None and nav.follower is not None and not nav.follower.done:
        short = goal is not None and float(np.hypot(*(nav.path[-1, :2] - goal))) > FAR_GOAL
        if not short:
            rest, k = path_remaining(nav.path, obs.own)
            return np.vstack([obs.own[None, :2], nav.path[k + 1 :, :2]]), rest
    if goal is not None:
        far = float(np.hypot(*(goal - obs.own[:2])))
        if far > FAR_GOAL:
            return np.vstack([obs.own[:2], goal]), far
    return None


def turn_to_make(spec: RobotSpec, obs: Observation, decision: Decision):
    """A turn in place still to make (the goal where the robot stands, with a heading):
    the heading, and how far the footprint's far corners have yet to swing, px (what
    :class:`~arena.agents.manoeuvre.Stall` watches); ``None`` with no such turn."""
    goal = decision.goal
    if goal is None or len(goal) < 3:
        return None
    x, y, theta = (float(v) for v in obs.own[:3])
    if math.hypot(float(goal[0]) - x, float(goal[1]) - y) > 1.0:
        return None
    heading = float(goal[2])
    turn = abs(wrap_angle(heading - theta))
    return (heading, turn * spec.circumscribed_radius) if turn >= TURN_DONE else None
