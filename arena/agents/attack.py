"""The attacking tactic: chase, aim at whatever part of the enemy is exposed, fire when the
beam would stop on it (course report section 5)."""

from __future__ import annotations

import math

import numpy as np

from arena_planners.arena.agents.recovery import clearance, edge_clearance
from arena_planners.arena.agents.sight import _line_free
from arena_planners.arena.agents.tactic import Decision, Observation, Tactic
from arena_planners.arena.game.laser import cast
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.arena.game.shadow import segment_blocked
from arena_planners.control import aim_laser
from arena_planners.core.defaults import ROBOT_RADIUS
from arena_planners.core.geometry import disc_free, wrap_angle

_NEAREST_AIM = 10.0  # px: a target nearer the laser than this gives no direction to aim
#: a far attacker turns in place for a target beyond its servo only if the footprint keeps
#: this far (px) from the obstacles and the image's edge at every ``_TURN_STEP`` rad
_TURN_MARGIN, _TURN_STEP = 3.0, 0.05
#: rad the least turn goes past the servo's reach, so that the target lies inside it
_SERVO_SPARE = 0.15


class Attack(Tactic):
    """Chase the enemy, aim the laser at whatever part of it is exposed, fire when it is safe.

    Targets: the enemy's markers (``aim_at="markers"``, the course report's rule, section
    5.4) or, by default, any point of its footprint ``inset`` px inside the edge (the laser
    hits the footprint; ``robot_spec`` gives its shape about the enemy's pose). Of the
    targets with a clear line, the one the servo reaches soonest, kept while it stays
    clear. Fire only when (1) the servo points at it within ``aim_tolerance`` (the servo's
    angle is tracked from the commands sent, at the servo's slew rate) and (2) the line from
    the laser to it is free of obstacles in this robot's own perception: the walk over the
    free-space mask of the report's ``freepath()``/``checkspace()``, widened to a corridor
    ``margin`` px each side plus what the aim tolerance can stray over the distance (a beam
    grazing an obstacle's edge is a wasted shot). One shot: never waste it.

    With no clear line it drives to the nearest vantage point: of points round the enemy
    (``standoff`` px away and nearer and farther), clear of the obstacles by
    ``robot_radius``, the nearest from which a line to its footprint is open (where a line
    of fire opens soonest). With a clear line the servo can reach it stands and aims,
    however far (the laser sits ahead of the axle: driving on would swing it off a line
    that may be open only from there); for a clear line beyond the servo's reach it turns
    the body where it stands within ``standoff`` px, and from farther where the turn
    sweeps clear (else it drives to ``standoff`` px first).
    """

    name = "attack"

    def __init__(
        self,
        laser_offset: float = 31.0,
        servo_limit: float = math.pi / 2,
        slew_rate: float = 3.5,
        aim_tolerance: float = 0.004,
        margin: float = 4.0,
        standoff: float = 150.0,
        control_period: float = 1 / 30,
        robot_spec: RobotSpec | None = None,
        aim_at: str = "footprint",
        inset: float = 6.0,
        robot_radius: float = ROBOT_RADIUS,
    ):
        if aim_at not in ("footprint", "markers"):
            raise ValueError(f"aim_at must be 'footprint' or 'markers', got {aim_at!r}")
        self.laser_offset, self.servo_limit, self.margin = laser_offset, servo_limit, margin
        self.slew_rate, self.aim_tolerance = slew_rate, aim_tolerance
        self.standoff, self.control_period = standoff, control_period
        self.spec, self.aim_at, self.inset = robot_spec or RobotSpec(), aim_at, inset
        self.robot_radius = robot_radius
        self.reset()

    def reset(self, seed: int = 0) -> None:
        super().reset(seed)
        self._servo = 0.0
        self._servo_fired = math.nan
        self.fired = False
        self._target: int | None = None
        self._vantage: tuple[tuple[float, float], np.ndarray | None] | None = None

    def targets(self, obs: Observation) -> list[tuple[float, float]]:
        """The points this attacker may aim at: the enemy's markers, and with
        ``aim_at="footprint"`` points of its footprint ``inset`` px inside the edge."""
        out = [tuple(map(float, m)) for m in obs.enemy_markers]
        if self.aim_at == "footprint" and obs.enemy is not None:
            ex, ey, th = obs.enemy.tolist()
            c, s_ = math.cos(th), math.sin(th)
            hl = self.spec.length / 2 - self.inset
            hw = self.spec.width / 2 - self.inset
            step = (hl - -hl) / 6  # np.linspace(-hl, hl, 7) in plain floats
            for a in [i * step + -hl for i in range(6)] + [hl]:
                for b in (-hw, 0.0, hw):
                    u = self.spec.axle_offset + a
                    out.append((ex + c * u - s_ * b, ey + s_ * u + c * b))
        return out

    def decide(self, obs: Observation) -> Decision:
        if obs.own is None or obs.enemy is None or not obs.enemy_markers:
            return Decision(None, self._servo, note="robot or enemy not seen")
        # plain floats: numpy's per-call cost would dominate at this size
        x, y, theta = obs.own.tolist()
        ex, ey = obs.enemy[:2].tolist()
        lx, ly = x + self.laser_offset * math.cos(theta), y + self.laser_offset * math.sin(theta)
        points = self.targets(obs)

        def line(k: int) -> tuple[bool, float, float]:
            tx, ty = points[k]
            if math.hypot(tx - lx, ty - ly) < _NEAREST_AIM:
                return False, 0.0, math.inf  # too near to aim at
            angle, error = aim_laser(obs.own, self.laser_offset, (tx, ty), self.servo_limit)
            corridor = self.margin + self.aim_tolerance * math.dist((tx, ty), (lx, ly))
            return _line_free(obs.free_mask, lx, ly, tx, ty, corridor), angle, error

        def pick(reachable: bool = False):
            # the cheapest target with a clear line: costs first (the servo's travel, and
            # the body's turn beyond its reach, slower), then the lines in order of cost
            # until one is clear, the first index among equal costs (a line over the mask
            # costs far more than a cost)
            ranked = []
            for k, (tx, ty) in enumerate(points):
                if math.hypot(tx - lx, ty - ly) < _NEAREST_AIM:
                    continue  # too near to aim at
                angle, error = aim_laser(obs.own, self.laser_offset, (tx, ty), self.servo_limit)
                if reachable and abs(error) >= 1e-9:
                    continue
                ranked.append((abs(angle - self._servo) + 3.0 * abs(error), k, angle, error))
            ranked.sort(key=lambda item: (item[0], item[1]))
            for _, k, angle, error in ranked:
                tx, ty = points[k]
                corridor = self.margin + self.aim_tolerance * math.dist((tx, ty), (lx, ly))
                if _line_free(obs.free_mask, lx, ly, tx, ty, corridor):
                    return k, angle, error
            return None

        dx, dy = ex - x, ey - y
        d = math.hypot(dx, dy)
        heading = math.atan2(dy, dx)
        choice = None
        if self._target is not None and self._target < len(points):
            clear, angle, error = line(self._target)
            if clear:
                choice = (self._target, angle, error)
        if choice is None:
            choice = pick()
        turn_to, free = heading, True
        if choice is not None and abs(choice[2]) >= 1e-9:
            found = self._free_turn(obs, heading, choice[2])
            free = found is not None
            if free:
                turn_to = found
            else:
                # its body turn is blocked where the robot stands: a target the servo
                # reaches from here, if there is one, else the turn (a manoeuvre's to make)
                choice = pick(reachable=True) or choice
        clear = choice is not None
        if clear:
            self._target, angle, error = choice
        else:
            self._target = None
            near = min(obs.enemy_markers, key=lambda m: math.dist(m, (lx, ly)))
            angle, error = aim_laser(obs.own, self.laser_offset, near, self.servo_limit)
        aimed = clear and abs(error) < 1e-9 and abs(self._servo - angle) < self.aim_tolerance
        # and the beam as the servo points it, traced through what this robot sees, stops
        # on the enemy's footprint (not on an obstacle, nor past a target too near to aim)
        fire = aimed and not self.fired and self._lands(obs, (lx, ly), theta + self._servo)
        self.fired |= fire
        if fire:
            self._servo_fired = self._servo  # the angle the beam leaves at
        # the servo moves towards the command at its slew rate (locked while firing)
        step = self.slew_rate * self.control_period
        self._servo += min(max(angle - self._servo, -step), step)
        if clear and (abs(error) < 1e-9 or d <= self.standoff + 10 or free):
            # a clear line the servo can reach: stand and aim, however far (driving on
            # would swing the laser, which sits ahead of the axle, off the open line); one
            # beyond its reach: turn the body where it stands (to face the target, or as
            # far as the servo needs), when in range or when the turn sweeps clear of the
            # obstacles and the image's edge (far off, driving to a stand-off point needed
            # a turn as large first, and could wedge the robot beside an obstacle)
            goal = None if abs(error) < 1e-9 else np.array([x, y, turn_to])
        elif clear:
            back = self.standoff / max(d, 1e-9)
            goal = np.array([ex - dx * back, ey - dy * back, heading])
        else:
            goal = self._vantage_point(obs, points)
        return Decision(goal, angle, fire, "fire" if fire else ("aiming" if clear else "chase"))

    def _free_turn(self, obs: Observation, heading: float, error: float) -> float | None:
        """The heading to turn to for a target ``error`` rad beyond the servo's reach: to
        face the enemy (``heading``) if that turn is free (:meth:`_turn_free`), else only
        as far as brings the target within reach (and :data:`_SERVO_SPARE`), towards it or
        the other way round; ``None`` when no such turn is free."""
        theta = float(obs.own[2])
        spare = math.copysign(_SERVO_SPARE, error)
        toward = theta + error + spare
        away = theta - math.copysign(math.pi, error) + error - spare
        return next((h for h in (heading, toward, away) if self._turn_free(obs, h)), None)

    def _turn_free(self, obs: Observation, heading: float) -> bool:
        """Whether the footprint, turned in place (the shorter way) from its heading to
        ``heading``, keeps :data:`_TURN_MARGIN` px from every obstacle and stays inside the
        image all the way."""
        x, y, theta = obs.own.tolist()
        h, w = obs.free_mask.shape
        image = (0.0, 0.0, float(w), float(h))
        turn = wrap_angle(heading - theta)
        steps = max(int(math.ceil(abs(turn) / _TURN_STEP)), 1)
        # turning by d rad moves no point of the footprint more than R d (R its
        # circumscribed radius about the axle), so no gap shrinks faster: the poses sampled
        # next that a pose's room already vouches for are not looked at (the same answer)
        swing = self.spec.circumscribed_radius * abs(turn) / steps
        obstacles = np.asarray(obs.obstacles, dtype=float).reshape(-1, 3).tolist()
        k = 0
        while k <= steps:
            pose = (x, y, theta + turn * k / steps)
            room = min(
                clearance(self.spec, pose, obstacles), edge_clearance(self.spec, pose, image)
            )
            if room < _TURN_MARGIN:
                return False
            k += max(int((room - _TURN_MARGIN) / swing - 1e-9), 1) if swing > 0 else steps + 1
        return True

    def _lands(self, obs: Observation, laser: tuple[float, float], angle: float) -> bool:
        h, w = obs.free_mask.shape
        stop = cast(
            np.array(laser), angle, obs.obstacles, obs.enemy, self.spec.length,
            self.spec.width, (float(w), float(h)), self.spec.axle_offset,
        )  # fmt: skip
        return stop.cause == "robot"

    def _vantage_point(self, obs: Observation, points) -> np.ndarray:
        """The nearest point round the enemy with an open line to its footprint (recomputed
        when the enemy has moved 5 px); the enemy's own position when there is none."""
        ex, ey = obs.enemy[:2].tolist()
        if self._vantage is not None and math.dist(self._vantage[0], (ex, ey)) < 5.0:
            if self._vantage[1] is not None:
                return self._vantage[1]
        x, y = obs.own[:2].tolist()
        x0, y0, x1, y1 = obs.bounds
        r = self.robot_radius
        best, goal = math.inf, None
        for radius in (self.standoff, 0.7 * self.standoff, 1.5 * self.standoff):
            for k in range(24):
                a = 2 * math.pi * k / 24
                px, py = ex + radius * math.cos(a), ey + radius * math.sin(a)
                cost = math.hypot(px - x, py - y)
                if cost >= best or not (x0 + r <= px <= x1 - r and y0 + r <= py <= y1 - r):
                    continue
                if not disc_free((px, py), obs.obstacles, r):
                    continue
                if any(not segment_blocked((px, py), t, obs.obstacles) for t in points):
                    best, goal = cost, np.array([px, py, math.atan2(ey - py, ex - px)])
        self._vantage = ((ex, ey), goal)
        return goal if goal is not None else np.array([ex, ey, math.atan2(ey - y, ex - x)])
