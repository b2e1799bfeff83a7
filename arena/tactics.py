"""Tactics (course report section 5): where to go, where to aim, when to fire.

A tactic sees an :class:`Observation` (its own robot's view: from the camera through
``vision``, or the ground truth) and returns a :class:`Decision`. Registered by name
(``hide``, ``attack``, ``idle``, ``wander``, ``flee``) so a config can choose them.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numba import njit

from arena_planners.arena import hiding
from arena_planners.arena.game.laser import cast
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.arena.game.shadow import segment_blocked, viewpoints
from arena_planners.arena.hiding import perpendicular_foot, report_hide_point
from arena_planners.arena.recovery import clearance, edge_clearance
from arena_planners.control import aim_laser
from arena_planners.core.geometry import (
    point_segment_distance,
    segment_closest,
    tangent_rays,
    wrap_angle,
)
from arena_planners.core.registry import Registry


@dataclass(frozen=True)
class Observation:
    """What one robot knows this tick: its pose and the enemy's (``None`` when unseen),
    the enemy's marker centroids, obstacle discs ``(N, 3)``, a free-space mask ``(H, W)``
    (True where no obstacle is), the arena bounds and the simulated time."""

    own: np.ndarray | None
    enemy: np.ndarray | None
    enemy_markers: tuple[tuple[float, float], ...]
    obstacles: np.ndarray
    free_mask: np.ndarray
    bounds: tuple[float, float, float, float]
    time: float


@dataclass(frozen=True)
class Decision:
    """A tactic's answer: a goal pose ``(x, y, theta)`` (``None``: stay), the laser servo's
    target angle, whether to fire, and a short word on why (kept in
    :attr:`arena.match.MatchResult.notes` whenever it changes)."""

    goal: np.ndarray | None
    laser_angle: float = 0.0
    fire: bool = False
    note: str = ""


# --- the hiding point of a disc robot (section 5.3) ------------------------------------


def in_shadow(p: np.ndarray, enemy: np.ndarray, disc: np.ndarray, tol: float = 0.0) -> bool:
    """Whether the segment from the enemy to ``p`` meets the disc (the laser is blocked)."""
    ex, ey, px, py = float(enemy[0]), float(enemy[1]), float(p[0]), float(p[1])
    gap = point_segment_distance(float(disc[0]), float(disc[1]), ex, ey, px, py)
    return gap <= float(disc[2]) + tol


# the shared geometry, compiled for the kernels below
_segment_closest = njit(cache=True, nogil=True)(segment_closest)
_tangent_rays = njit(cache=True, nogil=True)(tangent_rays)


@njit(cache=True, nogil=True)
def _nearest_hidden(px, py, ex, ey, obstacles, i, clearance, box):  # pragma: no cover
    """Of the candidates behind obstacle ``i``, the nearest to ``(px, py)`` that is hidden
    behind it (the segment from the enemy meets the disc), clear of every obstacle by
    ``clearance`` and inside ``box`` (candidates lie on those boundaries: a hair's slack,
    1e-6 px). Returns ``(found, x, y)``."""
    xmin, ymin, xmax, ymax = box
    bx, by, br = obstacles[i, 0], obstacles[i, 1], obstacles[i, 2]
    best, bx_, by_ = math.inf, 0.0, 0.0
    for x, y in _shadow_candidates(px, py, ex, ey, bx, by, br, clearance, box, obstacles):
        if not (xmin - 1e-6 <= x <= xmax + 1e-6 and ymin - 1e-6 <= y <= ymax + 1e-6):
            continue
        clear = True
        for k in range(len(obstacles)):
            if (
                math.hypot(x - obstacles[k, 0], y - obstacles[k, 1])
                < obstacles[k, 2] + clearance - 1e-6
            ):
                clear = False
                break
        if not clear:
            continue
        _, qx, qy = _segment_closest(bx, by, ex, ey, x, y)
        if math.hypot(qx - bx, qy - by) > br + 1e-6:
            continue  # not in the shadow
        d = math.hypot(x - px, y - py)
        if d < best:
            best, bx_, by_ = d, x, y
    return best < math.inf, bx_, by_


@njit(cache=True, nogil=True)
def _shadow_candidates(px, py, ex, ey, bx, by, r, clearance, box, obstacles):  # pragma: no cover
    """Points ``(x, y)`` where the nearest point to ``(px, py)`` of the region hidden
    behind the disc ``(bx, by, r)`` can lie.

    The region (behind the disc as seen from the enemy at ``(ex, ey)``, clear of every
    obstacle by ``clearance``, inside the box) is bounded by the two tangent rays from the
    enemy, the obstacles' keep-out circles and the box edges; the nearest point is the
    robot's own, a projection of it onto one of those pieces, or a corner where two meet.
    All are generated here; the caller keeps the valid ones.
    """
    out = [(px, py)]
    if math.hypot(bx - ex, by - ey) <= r:
        return out
    base, half, _ = _tangent_rays(ex, ey, bx, by, r)
    xmin, ymin, xmax, ymax = box
    # lines as (origin x, origin y, unit x, unit y): the tangent rays, then the box edges
    lines = [(ex, ey, math.cos(base + s * half), math.sin(base + s * half)) for s in (1, -1)]
    lines += [(xmin, ymin, 1.0, 0.0), (xmin, ymax, 1.0, 0.0)]
    lines += [(xmin, ymin, 0.0, 1.0), (xmax, ymin, 0.0, 1.0)]
    circles = [(o[0], o[1], o[2] + clearance) for o in obstacles]
    for ox, oy, ux, uy in lines:  # projections onto the lines
        t = (px - ox) * ux + (py - oy) * uy
        out.append((ox + t * ux, oy + t * uy))
    for cx, cy, rad in circles:  # projections onto the keep-out circles
        n = math.hypot(px - cx, py - cy)
        ux, uy = ((px - cx) / n, (py - cy) / n) if n > 1e-12 else (1.0, 0.0)
        out.append((cx + ux * rad, cy + uy * rad))
    for ox, oy, ux, uy in lines:  # line / circle corners
        for cx, cy, rad in circles:
            fx, fy = ox - cx, oy - cy
            bq = fx * ux + fy * uy
            disc_ = bq * bq - (fx * fx + fy * fy - rad * rad)
            if disc_ >= 0:
                root = math.sqrt(disc_)
                for t in (-bq - root, -bq + root):
                    out.append((ox + t * ux, oy + t * uy))
    for i in range(len(lines)):  # line / line corners
        o1x, o1y, u1x, u1y = lines[i]
        for j in range(i + 1, len(lines)):
            o2x, o2y, u2x, u2y = lines[j]
            den = u1x * u2y - u1y * u2x
            if abs(den) > 1e-12:
                t = ((o2x - o1x) * u2y - (o2y - o1y) * u2x) / den
                out.append((o1x + t * u1x, o1y + t * u1y))
    for i in range(len(circles)):  # circle / circle corners
        c1x, c1y, r1 = circles[i]
        for j in range(i + 1, len(circles)):
            c2x, c2y, r2 = circles[j]
            d = math.hypot(c2x - c1x, c2y - c1y)
            if abs(r1 - r2) < d < r1 + r2:
                a_ = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
                h = math.sqrt(max(r1 * r1 - a_ * a_, 0.0))
                mx, my = c1x + a_ * (c2x - c1x) / d, c1y + a_ * (c2y - c1y) / d
                qx, qy = -(c2y - c1y) / d, (c2x - c1x) / d
                out += [(mx + h * qx, my + h * qy), (mx - h * qx, my - h * qy)]
    return out


def hide_point(
    own,
    enemy,
    obstacles,
    robot_radius: float,
    bounds: tuple[float, float, float, float] = (0, 0, 640, 480),
) -> np.ndarray | None:
    """The nearest point hidden from ``enemy`` behind one of ``obstacles``, as
    ``[x, y, theta]`` with theta facing away from the enemy (the report's figure 5.5 b);
    ``None`` when no obstacle can hide the robot.

    Hidden: the segment from the enemy's centre to the point meets the obstacle (it is in
    the laser's shadow, on the far side); reachable: at least ``robot_radius`` clear of
    every obstacle and inside ``bounds`` shrunk by it. The report takes the foot of the
    perpendicular from the robot onto the enemy-obstacle line (point C of its figure 5.2);
    a foot between the enemy and the obstacle is not hidden, and the nearest hidden point
    often lies off that line, so the search runs over the whole shadow's boundary.
    """
    options = hide_points(own, enemy, obstacles, robot_radius, bounds)
    return min(options.values(), key=lambda p: math.dist(p[:2], own[:2])) if options else None


def hide_points(
    own,
    enemy,
    obstacles,
    robot_radius: float,
    bounds: tuple[float, float, float, float] = (0, 0, 640, 480),
) -> dict[int, np.ndarray]:
    """For each obstacle that can hide the robot, its nearest hidden point (as
    :func:`hide_point` returns it), keyed by the obstacle's index."""
    own = np.asarray(own, dtype=float)[:2]
    enemy = np.asarray(enemy, dtype=float)[:2]
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    xmin, ymin, xmax, ymax = bounds
    box = (xmin + robot_radius, ymin + robot_radius, xmax - robot_radius, ymax - robot_radius)
    out = {}
    px, py, ex, ey = float(own[0]), float(own[1]), float(enemy[0]), float(enemy[1])
    box = tuple(float(b) for b in box)
    for i in range(len(obstacles)):
        found, x, y = _nearest_hidden(px, py, ex, ey, obstacles, i, float(robot_radius), box)
        if found:
            out[i] = np.array([x, y, math.atan2(y - ey, x - ex)])
    return out


# --- tactics ------------------------------------------------------------------------------


class Tactic(ABC):
    """Base class: ``reset(seed)`` at the start of a match, ``decide(obs)`` every tick."""

    name = "tactic"

    def reset(self, seed: int = 0) -> None:
        self._rng = np.random.default_rng(seed)

    @abstractmethod
    def decide(self, obs: Observation) -> Decision: ...


class Hide(Tactic):
    """Hide the whole robot: go to the nearest pose whose footprint lies in an obstacle's
    laser shadow as the enemy's laser sees it (:func:`arena.hiding.hide_pose`: from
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
    (:func:`arena.hiding.report_hide_point`), followed as the enemy moves. It hides the
    robot's centre, not its body: the report's own measure of what hiding is worth."""

    name = "hide-report"

    def __init__(self, robot_radius: float = 45.0):
        self.robot_radius = robot_radius
        self.reset()

    def decide(self, obs: Observation) -> Decision:
        if obs.own is None or obs.enemy is None:
            return Decision(None, note="robot or enemy not seen")
        point, i = report_hide_point(obs.own, obs.enemy, obs.obstacles, self.robot_radius)
        if point is None:
            return Decision(None, note="no obstacle")
        return Decision(point, note=f"behind obstacle {i} (the report's rule)")


def _clear(p: np.ndarray, obstacles: np.ndarray, radius: float) -> bool:
    return bool(np.all(np.hypot(*(obstacles[:, :2] - p[:2]).T) >= obstacles[:, 2] + radius - 1e-6))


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
        robot_radius: float = 45.0,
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
            for a in np.linspace(-hl, hl, 7):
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
            best, out = math.inf, None
            for k in range(len(points)):
                clear, angle, error = line(k)
                if not clear or (reachable and abs(error) >= 1e-9):
                    continue
                # the servo's travel, and the body's turn beyond its reach (slower)
                cost = abs(angle - self._servo) + 3.0 * abs(error)
                if cost < best:
                    best, out = cost, (k, angle, error)
            return out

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
        for k in range(steps + 1):
            pose = (x, y, theta + turn * k / steps)
            room = clearance(self.spec, pose, obs.obstacles)
            if min(room, edge_clearance(self.spec, pose, image)) < _TURN_MARGIN:
                return False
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
                if not _clear(np.array([px, py]), obs.obstacles, r):
                    continue
                if any(not segment_blocked((px, py), t, obs.obstacles) for t in points):
                    best, goal = cost, np.array([px, py, math.atan2(ey - py, ex - px)])
        self._vantage = ((ex, ey), goal)
        return goal if goal is not None else np.array([ex, ey, math.atan2(ey - y, ex - x)])


_NEAREST_AIM = 10.0  # px: a target nearer the laser than this gives no direction to aim
#: a far attacker turns in place for a target beyond its servo only if the footprint keeps
#: this far (px) from the obstacles and the image's edge at every ``_TURN_STEP`` rad
_TURN_MARGIN, _TURN_STEP = 3.0, 0.05
#: rad the least turn goes past the servo's reach, so that the target lies inside it
_SERVO_SPARE = 0.15


def line_free(free_mask: np.ndarray, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> bool:
    """The report's ``freepath()``/``checkspace()``: every pixel on the segment from ``a``
    to ``b`` is free (sampled at half-pixel steps over the free-space mask); with a
    ``margin``, the two segments beside it, ``margin`` px to either side, too."""
    return _line_free(free_mask, float(a[0]), float(a[1]), float(b[0]), float(b[1]), margin)


@njit(cache=True, nogil=True)
def _line_free(free_mask, ax, ay, bx, by, margin):  # pragma: no cover - compiled
    h, w = free_mask.shape
    dx, dy = bx - ax, by - ay
    length = math.hypot(dx, dy)
    n = max(int(math.ceil(length * 2)), 1)
    nx, ny = -dy / max(length, 1e-9), dx / max(length, 1e-9)
    for offset in (0.0, margin, -margin):
        if offset != 0.0 and margin <= 0:
            continue
        for k in range(n + 1):
            t = k / n
            x = int(math.floor(ax + offset * nx + t * dx))
            y = int(math.floor(ay + offset * ny + t * dy))
            if not (0 <= x < w and 0 <= y < h) or not free_mask[y, x]:
                return False
    return True


def line_free_reference(free_mask, ax, ay, bx, by, margin) -> bool:
    """:func:`_line_free`'s plain twin: the pixels under ``2 * length + 1`` evenly spaced
    points of the segment (and of its two copies ``margin`` px to either side) all free."""
    h, w = free_mask.shape
    length = math.hypot(bx - ax, by - ay)
    n = max(math.ceil(length * 2), 1)
    t = np.arange(n + 1) / n
    nx, ny = -(by - ay) / max(length, 1e-9), (bx - ax) / max(length, 1e-9)
    for offset in (0.0, margin, -margin) if margin > 0 else (0.0,):
        x = np.floor(ax + offset * nx + t * (bx - ax)).astype(int)
        y = np.floor(ay + offset * ny + t * (by - ay)).astype(int)
        inside = (x >= 0) & (x < w) & (y >= 0) & (y < h)
        if not inside.all() or not free_mask[y, x].all():
            return False
    return True


class Idle(Tactic):
    """Stand still, laser idle: the target dummy."""

    name = "idle"

    def decide(self, obs: Observation) -> Decision:
        return Decision(None, note="idle")


class _Roaming(Tactic):
    """A tactic that picks a goal now and then: the goal and when it was picked."""

    def reset(self, seed: int = 0) -> None:
        super().reset(seed)
        self._goal: np.ndarray | None = None
        self._since = -math.inf


class Wander(_Roaming):
    """Drive to seeded random free points, a new one on arrival or every ``period`` s."""

    name = "wander"

    def __init__(self, robot_radius: float = 45.0, period: float = 8.0):
        self.robot_radius, self.period = robot_radius, period
        self.reset()

    def decide(self, obs: Observation) -> Decision:
        if obs.own is None:
            return Decision(None, note="own robot not seen")
        arrived = self._goal is not None and math.dist(obs.own[:2], self._goal[:2]) < 10
        if self._goal is None or arrived or obs.time - self._since > self.period:
            self._goal = _random_free(self._rng, obs, self.robot_radius)
            self._since = obs.time
        return Decision(self._goal, note="wandering")


class Flee(_Roaming):
    """Go to the free point farthest from the enemy (of ``samples`` seeded candidates)."""

    name = "flee"

    def __init__(self, robot_radius: float = 45.0, samples: int = 64, period: float = 2.0):
        self.robot_radius, self.samples, self.period = robot_radius, samples, period
        self.reset()

    def decide(self, obs: Observation) -> Decision:
        if obs.own is None or obs.enemy is None:
            return Decision(self._goal, note="not seen")
        if self._goal is None or obs.time - self._since > self.period:
            points = [_random_free(self._rng, obs, self.robot_radius) for _ in range(self.samples)]
            self._goal = max(points, key=lambda p: math.dist(p[:2], obs.enemy[:2]))
            self._since = obs.time
        return Decision(self._goal, note="fleeing")


def _random_free(rng: np.random.Generator, obs: Observation, radius: float) -> np.ndarray:
    xmin, ymin, xmax, ymax = obs.bounds
    for _ in range(1000):
        p = np.array(
            [
                rng.uniform(xmin + radius, xmax - radius),
                rng.uniform(ymin + radius, ymax - radius),
                rng.uniform(-math.pi, math.pi),
            ]
        )
        if _clear(p, obs.obstacles, radius):
            return p
    return np.array([(xmin + xmax) / 2, (ymin + ymax) / 2, 0.0])


# --- registry -----------------------------------------------------------------------------

TACTICS: Registry[Tactic] = Registry("tactic")
for _name, _factory in (
    ("hide", Hide),
    ("hide-report", HideReport),
    ("attack", Attack),
    ("idle", Idle),
    ("wander", Wander),
    ("flee", Flee),
):
    TACTICS.register(_name, _factory)


#: the registry's verbs: ``register(name, factory)``, ``available()``, ``parameters(name)``
#: and ``make(name, **params)``
register, available = TACTICS.register, TACTICS.available
parameters, make = TACTICS.parameters, TACTICS.make


__all__ = [
    "Attack",
    "Decision",
    "Flee",
    "Hide",
    "HideReport",
    "Idle",
    "Observation",
    "Tactic",
    "Wander",
    "available",
    "hide_point",
    "hide_points",
    "in_shadow",
    "line_free",
    "make",
    "parameters",
    "perpendicular_foot",
    "register",
]
