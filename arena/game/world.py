"""The arena's physics and rules: exact kinematics, collisions, bounds, the laser, outcomes.

Simulated time only: a match runs as fast as the CPU allows and is a pure function of the
scenario and the commands.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from arena_planners.arena.game.footprint import FootprintCollider, footprint_inside
from arena_planners.arena.game.laser import BeamStop, cast
from arena_planners.arena.game.robot import TEAMS, Command, RobotSpec, course_robots
from arena_planners.arena.game.scenario import Scenario
from arena_planners.control.kinematics import body_twist, integrate_twist

CONTACT_TOL = 0.05  # px: motion stops this close to a collision
_MAX_ADVANCE = 200  # conservative-advancement iterations per motion (grazing contact)
_GRID_CELL = 32.0  # px: broad-phase grid cell
_GRID_STEP = 20.0  # px: the longest step the grid answers for (longer ones scan all discs)

_STOP = Command()

EVENT_KINDS = ("collision", "out_of_bounds", "hit", "miss", "timeout")
OUTCOMES = ("hit", "miss", "timeout", "out_of_bounds")


@dataclass(frozen=True)
class Event:
    """Something that happened to ``team`` at simulated ``time``.

    ``kind`` is one of :data:`EVENT_KINDS`. ``point`` is where a beam stopped or where a
    robot stood when cut; ``cause`` says what a beam or a motion ran into (``robot``,
    ``obstacle``, ``edge``) and ``obstacle`` which obstacle (index) or -1.
    """

    kind: str
    team: str | None
    time: float
    point: tuple[float, float] | None = None
    cause: str | None = None
    obstacle: int = -1


@dataclass(frozen=True)
class Outcome:
    """How a match ended: ``kind`` in :data:`OUTCOMES`, the robot concerned, and when."""

    kind: str
    team: str | None
    time: float


@dataclass
class _Robot:
    pose: tuple[float, float, float]
    servo: float = 0.0
    shots_left: int = 1
    fire_was: bool = False
    beam: tuple[np.ndarray, np.ndarray] | None = None
    beam_until: float = -math.inf
    in_contact: bool = False
    collisions: int = 0


@dataclass
class _Motion:
    team: str
    start: tuple[float, float, float]
    v: float
    w: float
    bound: float  # max speed of any footprint point, px/s
    t_free: float = 0.0
    cause: str | None = None
    obstacle: int = -1

    def at(self, t: float) -> tuple[float, float, float]:
        x0, y0, th0 = self.start
        return integrate_twist(x0, y0, th0, self.v, self.w, min(t, self.t_free))


class World:
    """Two robots in a scenario; :meth:`step` advances both under their commands.

    ``spec`` is one :class:`RobotSpec` for both robots or a dict ``{"A": ..., "B": ...}``;
    by default the course's two robots (:func:`~arena.game.robot.course_robots`: one body,
    each team's markers where its sprite has them).
    The match ends on a hit, on a missed last shot, on out-of-bounds, or at ``time_limit``
    seconds of simulated time; :attr:`outcome` says which.
    """

    def __init__(
        self,
        scenario: Scenario,
        spec: RobotSpec | dict[str, RobotSpec] | None = None,
        time_limit: float = 60.0,
    ):
        spec = course_robots() if spec is None else spec
        self.specs = dict(spec) if isinstance(spec, dict) else {t: spec for t in TEAMS}
        if set(self.specs) != set(TEAMS):
            raise ValueError(f"spec: need one RobotSpec for each of {list(TEAMS)}")
        if not (math.isfinite(time_limit) and time_limit > 0):
            raise ValueError(f"time_limit must be a positive number of seconds, got {time_limit}")
        scenario.validate(self.specs)
        self.scenario = scenario
        self.time_limit = float(time_limit)
        self.time = 0.0
        self.outcome: Outcome | None = None
        self._collider = FootprintCollider(
            scenario.obstacles, {t: s.footprint_dims for t, s in self.specs.items()}
        )
        self._discs = [tuple(map(float, row)) for row in scenario.obstacles]
        self._radius = {t: s.circumscribed_radius for t, s in self.specs.items()}
        # the broad phase's cells, filled in as the robots visit them
        self._grid: dict[str, dict[tuple[int, int], tuple[int, ...]]] = {t: {} for t in TEAMS}
        self._robots = {
            t: _Robot(pose=tuple(map(float, scenario.starts[t])), shots_left=self.specs[t].shots)
            for t in TEAMS
        }

    # --- read-only views --------------------------------------------------------------

    @property
    def obstacles(self) -> np.ndarray:
        return self.scenario.obstacles

    @property
    def size(self) -> tuple[int, int]:
        return self.scenario.size

    def pose(self, team: str) -> np.ndarray:
        """``[x, y, theta]`` of ``team``'s axle centre (a copy)."""
        return np.array(self._robot(team).pose)

    def pose_tuple(self, team: str) -> tuple[float, float, float]:
        """``(x, y, theta)`` of ``team``'s axle centre as plain floats (cheaper than
        :meth:`pose` where it is read every tick)."""
        return self._robot(team).pose

    def servo_angle(self, team: str) -> float:
        """The laser servo's current angle relative to the body axis."""
        return self._robot(team).servo

    def shots_left(self, team: str) -> int:
        return self._robot(team).shots_left

    def collisions(self, team: str) -> int:
        """How many times ``team``'s motion was stopped by a collision so far."""
        return self._robot(team).collisions

    def beam(self, team: str) -> tuple[np.ndarray, np.ndarray] | None:
        """The ``(start, end)`` of ``team``'s beam while it is shown, else ``None``."""
        r = self._robot(team)
        return r.beam if self.time < r.beam_until else None

    @property
    def collision_queries(self) -> int:
        """Narrow-phase FCL calls so far (machine-independent cost)."""
        return self._collider.queries

    def _robot(self, team: str) -> _Robot:
        try:
            return self._robots[team]
        except KeyError:
            raise ValueError(f"unknown team {team!r}; teams are {list(TEAMS)}") from None

    # --- the step ---------------------------------------------------------------------

    def step(self, commands: dict[str, Command], dt: float) -> list[Event]:
        """Apply ``commands`` (a robot without one stands still) for ``dt`` seconds."""
        if self.outcome is not None:
            raise RuntimeError(
                f"the match has ended ({self.outcome.kind} at "
                f"{self.outcome.time:.3f} s); make a new World to play again"
            )
        if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        unknown = set(commands) - set(TEAMS)
        if unknown:
            raise ValueError(
                f"commands for unknown teams {sorted(unknown)}; teams are {list(TEAMS)}"
            )
        cmds = {t: commands.get(t, _STOP) for t in TEAMS}
        events: list[Event] = []
        for team in TEAMS:
            events += self._laser(team, cmds[team], dt)
        if self.outcome is None:
            events += self._move(cmds, dt)
            self.time += dt
            if self.outcome is None and self.time >= self.time_limit - 1e-9:
                self.outcome = Outcome("timeout", None, self.time)
                events.append(Event("timeout", None, self.time))
        return events

    def _laser(self, team: str, cmd: Command, dt: float) -> list[Event]:
        robot, spec = self._robots[team], self.specs[team]
        events: list[Event] = []
        rising = cmd.fire and not robot.fire_was
        robot.fire_was = bool(cmd.fire)
        if rising and robot.shots_left > 0 and self.outcome is None:
            robot.shots_left -= 1
            other = "B" if team == "A" else "A"
            origin = spec.laser_point(robot.pose)
            stop = cast(
                origin,
                robot.pose[2] + robot.servo,
                self.obstacles,
                np.array(self._robots[other].pose),
                self.specs[other].length,
                self.specs[other].width,
                self.size,
                self.specs[other].axle_offset,
            )
            robot.beam = (origin, np.array(stop.point))
            robot.beam_until = self.time + spec.beam_duration
            events.append(self._beam_event(team, stop))
        if self.time >= robot.beam_until:  # the servo is locked while the beam is shown
            target = min(max(cmd.laser_angle, -spec.servo_limit), spec.servo_limit)
            reach = spec.servo_slew_rate * dt
            robot.servo += min(max(target - robot.servo, -reach), reach)
        return events

    def _beam_event(self, team: str, stop: BeamStop) -> Event:
        if stop.cause == "robot":
            self.outcome = Outcome("hit", team, self.time)
            return Event("hit", team, self.time, stop.point, "robot")
        if self._robots[team].shots_left == 0:
            self.outcome = Outcome("miss", team, self.time)
        return Event("miss", team, self.time, stop.point, stop.cause, stop.obstacle)

    def _move(self, cmds: dict[str, Command], dt: float) -> list[Event]:
        motions = {}
        for team in TEAMS:
            spec, robot = self.specs[team], self._robots[team]
            vmax = spec.max_wheel_speed
            left = min(max(cmds[team].left, -vmax), vmax)
            right = min(max(cmds[team].right, -vmax), vmax)
            v, w = body_twist(left, right, spec.wheel_base)
            bound = abs(v) + abs(w) * self._radius[team]
            motion = _Motion(team, robot.pose, v, w, bound, t_free=dt)
            self._cut_at_obstacles(motion, dt)
            motions[team] = motion
        self._cut_at_robots(motions, dt)

        events: list[Event] = []
        for team, motion in motions.items():
            robot = self._robots[team]
            robot.pose = motion.at(motion.t_free)
            cut = motion.cause is not None
            if cut and not robot.in_contact:
                robot.collisions += 1
                events.append(
                    Event(
                        "collision",
                        team,
                        self.time + motion.t_free,
                        robot.pose[:2],
                        motion.cause,
                        motion.obstacle,
                    )
                )
            robot.in_contact = cut
        for team in TEAMS:
            spec = self.specs[team]
            if not footprint_inside(
                self._robots[team].pose, spec.length, spec.width, self.size, spec.axle_offset
            ):
                if self.outcome is None:
                    self.outcome = Outcome("out_of_bounds", team, self.time + dt)
                events.append(Event("out_of_bounds", team, self.time + dt))
        return events

    def _cut_at_obstacles(self, m: _Motion, dt: float) -> None:
        if m.bound == 0.0:
            return
        # Broad phase: only discs within the footprint's reach over this step can be touched;
        # a grid of cells lists, for each, the discs any step of up to _GRID_STEP px from it
        # could reach, so a step looks at a handful of discs, not all of them.
        reach = self._radius[m.team] + abs(m.v) * dt + CONTACT_TOL
        x, y = m.start[0], m.start[1]
        candidates = None
        if abs(m.v) * dt <= _GRID_STEP:
            cell = (int(x // _GRID_CELL), int(y // _GRID_CELL))
            candidates = self._cell_discs(m.team, cell)
        if candidates is None:  # a long step, or an axle off the grid: scan them all
            candidates = range(len(self._discs))
        near = []
        for i in candidates:
            ox, oy, r = self._discs[i]
            if (ox - x) ** 2 + (oy - y) ** 2 < (r + reach) ** 2:
                near.append(i)
        if not near:
            return
        hit = {}

        def distance(t: float) -> float:
            d, i = self._collider.obstacle_distance(m.team, m.at(t), near)
            hit["i"] = i
            return d

        t, contact = _advance(distance, m.bound, dt)
        m.t_free = t
        if contact:
            m.cause, m.obstacle = "obstacle", hit["i"]

    def _cell_discs(self, team: str, cell: tuple[int, int]) -> tuple[int, ...] | None:
        """The discs a short step from ``cell`` could touch (:func:`_cell_discs`),
        computed on the first visit; ``None`` off the grid (the caller scans them all)."""
        found = self._grid[team].get(cell)
        if found is None:
            w, h = self.size
            if not (-1 <= cell[0] <= w // _GRID_CELL + 1 and -1 <= cell[1] <= h // _GRID_CELL + 1):
                return None
            found = self._grid[team][cell] = _cell_discs(self._discs, self._radius[team], cell)
        return found

    def _cut_at_robots(self, motions: dict[str, _Motion], dt: float) -> None:
        a, b = motions["A"], motions["B"]
        bound = a.bound + b.bound
        reach = (
            self._radius["A"]
            + self._radius["B"]
            + (abs(a.v) * a.t_free + abs(b.v) * b.t_free)
            + CONTACT_TOL
        )
        if bound == 0.0 or math.dist(a.start[:2], b.start[:2]) > reach:
            return

        def distance(t: float) -> float:
            return self._collider.robots_distance({"A": a.at(t), "B": b.at(t)})

        t, contact = _advance(distance, bound, dt)
        if contact:
            for m in (a, b):
                if t < m.t_free:
                    m.t_free = t
                    m.cause, m.obstacle = "robot", -1


def _cell_discs(
    discs: list[tuple[float, float, float]], radius: float, cell: tuple[int, int]
) -> tuple[int, ...]:
    """The discs a step of up to ``_GRID_STEP`` px from anywhere in grid ``cell`` could
    bring the footprint (within ``radius`` of the axle) to touch."""
    half_diag = _GRID_CELL * math.sqrt(0.5)
    mx, my = (cell[0] + 0.5) * _GRID_CELL, (cell[1] + 0.5) * _GRID_CELL
    return tuple(
        i
        for i, (ox, oy, r) in enumerate(discs)
        if math.hypot(ox - mx, oy - my) < r + radius + _GRID_STEP + CONTACT_TOL + half_diag
    )


def _advance(distance: Callable[[float], float], bound: float, dt: float) -> tuple[float, bool]:
    """Conservative advancement: the last instant in ``[0, dt]`` before contact.

    No point of a body moves faster than ``bound``, so a gap ``d`` cannot close in less than
    ``d / bound`` seconds: stepping by that never passes through an obstacle, however long
    the step. Motion stops within ``CONTACT_TOL`` of contact. Returns ``(t, contact)``.
    """
    t, d = 0.0, distance(0.0)
    probe = CONTACT_TOL / bound
    for _ in range(_MAX_ADVANCE):
        if d <= CONTACT_TOL:
            # Touching already: go on only if the motion opens the gap.
            t_next = min(t + probe, dt)
            d_next = distance(t_next)
            if d_next <= d:
                return t, True
            t, d = t_next, d_next
            if t >= dt:
                return dt, False
            continue
        t_next = t + (d - 0.5 * CONTACT_TOL) / bound  # stop just short of touching
        if t_next >= dt:
            return dt, False
        t, d = t_next, distance(t_next)
    return t, False  # grazing: stop at the last instant known free
