"""Planned manoeuvres for tight spots: forward and backward arcs for the whole body.

A robot whose way on needs a turn it has no room for (the course robot's tail swings 120
px about its axle), between an obstacle and the image edge or between two obstacles, gets
out by no single short move: it needs a many-point turn, planned. As a driver parks, it
plans a path of forward and backward arcs (OMPL's Reeds-Shepp state space, RRT-Connect)
for its whole footprint, checked exactly against the obstacles and the image edge (FCL),
from where it stands to a pose on its path further on, and drives it
(:class:`control.TwoWayFollower`). Plans are budgeted by collision checks, so a match
replays exactly.

:class:`Stall` says when: the robot has followed its path for ``stall_time`` s without
getting on along it (the safety layers turning each other's commands back, a turn that
the image edge forbids).
"""

from __future__ import annotations

import math

import numpy as np

from arena_planners import control, planners
from arena_planners.arena.agents.recovery import clearance, turning_room
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.control import integrate
from arena_planners.core.geometry import wrap_angle

#: px of room the planned footprint keeps round the real one (the follower's tolerance)
MARGIN = 4.0
#: px a manoeuvre goes at least before room to turn in place ends it
ROOM_AFTER = 20.0
#: s a manoeuvre may be held where it is (within _STILL_MOVE px and _STILL_TURN rad)
HELD = 1.0
_STILL_MOVE, _STILL_TURN = 1.0, 0.02


class Manoeuvre:
    """One robot's planned way out of a tight spot, and its driving.

    ``turning_radius`` (px) is the tightest arc planned, ``max_checks`` the budget of
    collision checks of one call to :meth:`plan` or :meth:`turn`, split evenly between
    the (at most three) goals it tries: a search that fails grows ever slower (OMPL's
    nearest neighbours under the Reeds-Shepp distance), and a way to another goal is
    often quick to find, so a manoeuvre that cannot be found fails fast. ``reach`` is how
    far along its path (px) the manoeuvre aims, ``timeout`` (s) how long driving one may
    take before it is given up. A manoeuvre not found is not sought again from the same
    pose, to the same place, among the same obstacles. ``planned`` counts the manoeuvres
    planned and driven, ``failed`` the calls that found none.
    """

    def __init__(
        self,
        spec: RobotSpec,
        turning_radius: float = 45.0,
        max_checks: int = 18_000,
        reach: tuple[float, ...] = (150.0, 110.0, 190.0, 230.0, 80.0),
        timeout: float = 12.0,
    ):
        self.spec = spec
        self.max_checks = max_checks
        #: the planner of one goal: a third of the call's budget
        self.planner = planners.make(
            "rrtconnect-reedsshepp",
            turning_radius=turning_radius,
            max_checks=max_checks // _ATTEMPTS,
            backend="fcl",
        )
        self.reach, self.timeout = reach, timeout
        self.drive = control.DiffDrive(spec.wheel_base, spec.max_wheel_speed)
        self.follower: control.TwoWayFollower | None = None
        self.planned = self.failed = 0
        self._until = -math.inf
        self._scene: tuple = ()
        self._still: tuple[float, float, float, float] | None = None  # pose, and since
        self._not_found: tuple | None = None  # pose, aim, obstacles of a manoeuvre not found

    def plan(
        self,
        now: float,
        pose: np.ndarray,
        path: np.ndarray,
        obstacles: np.ndarray,
        image: tuple[float, float, float, float],
        end_heading: float | None = None,
    ) -> bool:
        """Plan a manoeuvre from ``pose`` onto ``path`` (``(K, 2+)``, from the robot on,
        ending facing ``end_heading`` if given): to the first pose along it, 80-230 px on
        or at its end, where the footprint fits (:func:`_goals`), trying at most three;
        whether one was found (then :meth:`command` drives it)."""
        end = np.asarray(path, dtype=float)[-1, :2]
        aim = (float(end[0]), float(end[1]), math.nan if end_heading is None else end_heading)
        return self._sought(
            now, pose, aim, obstacles, image, lambda: _goals(path, self.reach, end_heading)
        )

    def turn(
        self,
        now: float,
        pose: np.ndarray,
        heading: float,
        obstacles: np.ndarray,
        image: tuple[float, float, float, float],
    ) -> bool:
        """Plan a many-point turn from ``pose`` to face ``heading``, where the robot stands
        or as near as the footprint fits (:func:`_turn_goals`): for a turn in place that
        the obstacles or the image's edge forbid. Whether one was found."""
        x, y = float(pose[0]), float(pose[1])
        return self._sought(
            now, pose, (x, y, heading), obstacles, image, lambda: _turn_goals(x, y, heading)
        )

    def _sought(self, now, pose, aim: tuple, obstacles, image, goals) -> bool:
        """Plan to ``goals()`` unless the last manoeuvre not found was this one: from the
        same pose (within 1 px and 0.02 rad) to the same ``aim`` ``(x, y, heading)``
        among the same obstacles (the plans would spend their budget for nothing)."""
        x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
        around = np.asarray(obstacles, dtype=float).reshape(-1, 3)
        last = self._not_found
        if (
            last is not None
            and math.hypot(x - last[0], y - last[1]) < _STILL_MOVE
            and abs(wrap_angle(theta - last[2])) < _STILL_TURN
            and math.hypot(aim[0] - last[3][0], aim[1] - last[3][1]) < _STILL_MOVE
            and _same_heading(aim[2], last[3][2])
            and last[4].shape == around.shape
            and np.allclose(last[4], around, atol=_STILL_MOVE)
        ):
            return False
        found = self._plan(now, pose, goals(), around, image)
        self._not_found = None if found else (x, y, theta, aim, around.copy())
        self.failed += not found
        return found

    def _plan(self, now: float, pose: np.ndarray, goals, obstacles: np.ndarray, image) -> bool:
        """Plan to the first of ``goals`` the footprint fits at, trying at most
        :data:`_ATTEMPTS` of them."""
        footprint = (
            self.spec.length + 2 * MARGIN,
            self.spec.width + 2 * MARGIN,
            self.spec.axle_offset,
        )
        checker = planners.CollisionChecker(obstacles, image, 0.0, footprint=footprint)
        start = np.asarray(pose, dtype=float)[:3]
        if not checker.pose_free(start):
            # already nearer than the margin: plan for the footprint as it is
            footprint = (self.spec.length + 1.0, self.spec.width + 1.0, self.spec.axle_offset)
            checker = planners.CollisionChecker(obstacles, image, 0.0, footprint=footprint)
            if not checker.pose_free(start):
                return False
        attempts = 0
        for goal in goals:
            if attempts >= _ATTEMPTS:
                break
            if not checker.pose_free(goal):
                continue
            attempts += 1
            problem = planners.Problem(
                start=start,
                goal=goal,
                obstacles=obstacles,
                bounds=image,
                time_limit=10.0,  # a backstop only: the check budget ends it first
                seed=int(round(now * 1000)) % 2**31,
                footprint=footprint,
            )
            result = self.planner.plan(problem)
            if result.solved and len(result.path) >= 2:
                self.follower = control.TwoWayFollower(result.path[:, :3], self.drive)
                self._until = now + self.timeout
                self._scene = (np.asarray(obstacles, float).reshape(-1, 3), image, start)
                self._still = None
                self.planned += 1
                return True
        return False

    def command(
        self, now: float, pose: np.ndarray, dt: float, moving: np.ndarray | None = None
    ) -> tuple[float, float] | None:
        """The wheel speeds that drive the manoeuvre; ``None`` once it is over: done, off
        its path by more than twice the margin, out of time, somewhere it has room to turn
        in place, away from where it began (the path on is the planner's again), held
        where it is for :data:`HELD` s (the world refusing each move: a contact the plan's
        margin did not foresee), or about to come nearer than 1 px to one of the
        ``moving`` discs (the other robot, which was elsewhere when the manoeuvre was
        planned)."""
        if self.follower is None:
            return None
        obstacles, image, start = self._scene
        moved = math.hypot(pose[0] - start[0], pose[1] - start[1]) > ROOM_AFTER
        x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
        if self._still is None or (
            math.hypot(x - self._still[0], y - self._still[1]) > _STILL_MOVE
            or abs(wrap_angle(theta - self._still[2])) > _STILL_TURN
        ):
            self._still = (x, y, theta, now)
        if (
            self.follower.done
            or now > self._until
            or now - self._still[3] >= HELD
            or self.follower.error(pose) > 2 * MARGIN + self.follower.tolerance
            or (moved and turning_room(self.spec, pose, obstacles, image) > MARGIN)
        ):
            self.follower = None
            return None
        left, right = self.follower.command(pose, dt)
        if moving is not None and len(moving):
            gap = clearance(self.spec, pose, moving)
            after = clearance(
                self.spec, integrate(pose, left, right, self.spec.wheel_base, 3 * dt), moving
            )
            if after < min(gap, 1.0):
                self.follower = None
                return None
        return left, right


def _goals(path: np.ndarray, reach: tuple[float, ...], end_heading: float | None = None):
    """Poses on ``path`` at the arc lengths ``reach`` from its start (its end, if shorter),
    then its end (facing ``end_heading``, if given), then points round the end: each facing
    along the path there and then turned by ever more, either way, up to facing back along
    it (where the pose along the path does not fit, one turned may)."""
    pts = np.asarray(path, dtype=float)[:, :2]
    if len(pts) < 2:
        return
    steps = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    seen: list[tuple[float, float]] = []
    points = []
    for d in (*reach, s[-1]):
        d = min(d, s[-1])
        k = min(max(int(np.searchsorted(s, d)), 1), len(pts) - 1)
        t = (d - s[k - 1]) / steps[k - 1] if steps[k - 1] > 0 else 1.0
        x, y = pts[k - 1] + t * (pts[k] - pts[k - 1])
        heading = math.atan2(*(pts[k] - pts[k - 1])[::-1])
        points.append((x, y, heading))
    x, y, heading = points[-1]
    if end_heading is not None:
        points[-1] = (x, y, end_heading)
    # then round the end: a goal need not be reached exactly (a vantage point, a hiding
    # place), and where the footprint does not fit there it may a little way off
    for radius in _AROUND:
        for k in range(8):
            a = 2 * math.pi * k / 8
            points.append((x + radius * math.cos(a), y + radius * math.sin(a), points[-1][2]))
    for x, y, heading in points:
        if any(math.hypot(x - a, y - b) < 1.0 for a, b in seen):
            continue
        seen.append((x, y))
        for turn in _TURNS:
            yield np.array([x, y, heading + turn])


def _turn_goals(x: float, y: float, heading: float):
    """Poses facing ``heading`` (or within :data:`_TURN_SLACK` of it, nearest first): at
    ``x, y``, then round it (:data:`_TURN_AROUND` px, eight ways each), the nearest
    first: a turn's goals are its heading, wherever it fits."""
    for turn in _TURN_SLACK:
        yield np.array([x, y, heading + turn])
    for radius in _TURN_AROUND:
        for k in range(8):
            a = 2 * math.pi * k / 8
            for turn in _TURN_SLACK:
                yield np.array([x + radius * math.cos(a), y + radius * math.sin(a), heading + turn])


#: rad a turn's goal may be off its heading (the tactic turns on from there)
_TURN_SLACK = (0.0, math.pi / 8, -math.pi / 8)
#: px from where the robot stands that :func:`_turn_goals` tries round it
_TURN_AROUND = (30.0, 60.0, 90.0)


#: the turns from facing along the path that :func:`_goals` tries, in order
_TURNS = (0.0, *[sign * k * math.pi / 8 for k in range(1, 8) for sign in (1, -1)], math.pi)
#: plans a manoeuvre tries before giving up (each spends up to its check budget)
_ATTEMPTS = 3


def _same_heading(a: float, b: float) -> bool:
    """Whether two aimed headings are the same (``nan``: none), within 0.02 rad."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(wrap_angle(a - b)) < _STILL_TURN


#: px from the path's end that :func:`_goals` tries round it
_AROUND = (30.0, 60.0)


class Stall:
    """Watches whether a robot following a path gets on along it.

    ``update`` answers ``True`` when the path left to go (:func:`path_remaining`) has not
    shrunk by ``min_progress`` px for ``stall_time`` s (then it starts watching afresh).
    """

    def __init__(self, stall_time: float = 2.0, min_progress: float = 15.0):
        self.stall_time, self.min_progress = stall_time, min_progress
        self._best: tuple[float, float] | None = None  # (left to go, since)

    def reset(self) -> None:
        self._best = None

    def update(self, now: float, left: float | None) -> bool:
        """``left``: the path left to go now, px (``None``: no path to follow)."""
        if left is None:
            self._best = None
            return False
        if self._best is None or left < self._best[0] - self.min_progress:
            self._best = (left, now)
            return False
        if now - self._best[1] >= self.stall_time:
            self._best = None
            return True
        return False


def path_remaining(path: np.ndarray, pose) -> tuple[float, int]:
    """The length of ``path`` (``(K, 2+)``) from its point nearest ``pose`` to its end, px,
    and that point's index."""
    pts = np.asarray(path, dtype=float)[:, :2]
    k = int(np.argmin(np.hypot(pts[:, 0] - pose[0], pts[:, 1] - pose[1])))
    rest = pts[k:]
    return float(np.hypot(*np.diff(rest, axis=0).T).sum()) if len(rest) > 1 else 0.0, k
