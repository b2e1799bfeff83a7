"""Getting unstuck and staying in: a robot that drives yet does not move backs off, then
plans afresh; one near the image edge makes room to turn; no command takes it out.

A path planned for a disc of the team's ``robot_radius`` can lead the rectangular
footprint into an obstacle (turning beside one, its corners sweep wider than the disc).
The world stops a robot at contact, and without a way out it would push there until the
match ends. As navigation stacks do (ROS ``move_base``'s recovery behaviours), a robot that
has commanded motion for ``stuck_time`` s without moving ``min_move`` px or turning
``min_turn`` rad (in its own perception) drives for ``duration`` s along the short move,
forwards or backwards, straight, curving or turning in place, that does not leave the
image (which loses the match), does not push further into an obstacle, and leaves the
most room to turn in place; then its planner starts again from there.
"""

from __future__ import annotations

import math

import numpy as np

from arena_planners.arena.game.robot import RobotSpec
from arena_planners.control import body_twist, integrate, integrate_twist
from arena_planners.core.geometry import wrap_angle

EDGE_SAFE = 1.0  # px a robot's own commands keep its footprint inside the image


class Recovery:
    """Watches one robot's progress and overrides its wheel speeds while it backs off.

    ``recoveries`` counts the manoeuvres. ``stuck_time = 0`` turns recovery off.
    """

    def __init__(
        self,
        spec: RobotSpec,
        stuck_time: float = 1.0,
        duration: float = 0.6,
        min_move: float = 2.0,
        min_turn: float = 0.05,
    ):
        if not (stuck_time >= 0 and duration > 0 and min_move >= 0 and min_turn >= 0):
            raise ValueError(
                "stuck_time must be >= 0, duration > 0, min_move and min_turn >= 0; got "
                f"{stuck_time!r}, {duration!r}, {min_move!r}, {min_turn!r}"
            )
        self.spec, self.stuck_time, self.duration = spec, stuck_time, duration
        self.min_move, self.min_turn = min_move, min_turn
        self.recoveries = 0
        self._anchor: tuple[tuple[float, float, float], float] | None = None
        self._move: tuple[float, float] | None = None
        self._until = -math.inf

    def step(
        self,
        now: float,
        pose: np.ndarray,
        obstacles: np.ndarray,
        image: tuple[float, float, float, float],
        left: float,
        right: float,
    ) -> tuple[float, float, bool]:
        """The wheel speeds to apply instead of ``left, right`` (the same unless backing
        off), and whether a manoeuvre has just ended (the path is to be planned afresh)."""
        if now < self._until:
            return *self._move, False
        if self._move is not None:
            self._move, self._anchor = None, None
            return left, right, True
        x, y, theta = pose.tolist()
        if self.stuck_time <= 0 or abs(left) + abs(right) < 1e-6:
            self._anchor = None  # standing still on purpose
            return left, right, False
        if self._anchor is not None:
            (ax, ay, at), since = self._anchor
            moved = math.hypot(x - ax, y - ay) > self.min_move
            turned = abs(wrap_angle(theta - at)) > self.min_turn
            if not (moved or turned):
                if now - since < self.stuck_time:
                    return left, right, False
                move = best_move(self.spec, pose, obstacles, image, self.duration)
                if move is not None:  # else: no safe way out; keep trying as it is
                    self._move, self._until = move, now + self.duration
                    self.recoveries += 1
                    return *move, False
        self._anchor = ((x, y, theta), now)
        return left, right, False


def best_move(
    spec: RobotSpec,
    pose: np.ndarray,
    obstacles: np.ndarray,
    image: tuple[float, float, float, float],
    duration: float,
) -> tuple[float, float] | None:
    """Of short moves at 60 % of top speed (backwards, forwards, straight or on a 300 px
    radius either way, or turning in place) that keep the footprint ``_EDGE_MARGIN`` px
    inside the image all along (leaving it loses the match), the wheel speeds that do not
    push the footprint into an obstacle (sampled from a sixteenth of ``duration`` on),
    preferring, when touching an obstacle, those that open the gap at once (the world
    stops any other), then those that leave more room to turn in place at the end (the way
    on may start with a turn, and turning beside an obstacle is what pinned it), then the
    clearest; ``None`` when none keeps inside the image."""
    moves = short_moves(spec, (math.inf, 300.0, -300.0), in_place=True)
    room = min(turning_room(spec, pose, obstacles, image), 0.0)
    now = clearance(spec, pose, obstacles)
    best, best_key = None, None
    for left, right in moves:
        poses = [
            integrate(pose, left, right, spec.wheel_base, duration * k)
            for k in (1 / 16, 1 / 4, 1 / 2, 3 / 4, 1)
        ]
        if min(edge_clearance(spec, p, image) for p in poses) < _EDGE_MARGIN:
            continue
        gap = min(clearance(spec, p, obstacles) for p in poses)
        # in contact, the world lets a robot move only where the gap opens at once
        first = integrate(pose, left, right, spec.wheel_base, _FIRST_INSTANT)
        opens = now > _TOUCHING or clearance(spec, first, obstacles) > now
        roomier = min(turning_room(spec, poses[-1], obstacles, image), 0.0) > room + 1.0
        key = (opens, gap >= -0.5, roomier, gap)
        if best_key is None or key > best_key:
            best, best_key = (left, right), key
    return best


def short_moves(
    spec: RobotSpec, radii: tuple[float, ...], in_place: bool = False, share: float = 0.6
) -> list[tuple[float, float]]:
    """Wheel speeds ``(left, right)`` at ``share`` of top speed: turning in place either
    way (if ``in_place``), then backwards and forwards along each turning radius of
    ``radii`` (px; ``inf``: straight)."""
    speed = share * spec.max_wheel_speed
    moves = [(-speed, speed), (speed, -speed)] if in_place else []
    for v in (-speed, speed):
        for radius in radii:
            w = 0.0 if math.isinf(radius) else v / radius
            moves.append((v - spec.wheel_base / 2 * w, v + spec.wheel_base / 2 * w))
    return moves


def edge_room(
    spec: RobotSpec, x: float, y: float, image: tuple[float, float, float, float]
) -> float:
    """How far the disc a turn in place sweeps (the circumscribed one) about an axle at
    ``(x, y)`` keeps inside the ``image``, px (negative: a turn could take a corner out)."""
    return min(x - image[0], image[2] - x, y - image[1], image[3] - y) - spec.circumscribed_radius


def turning_room(
    spec: RobotSpec,
    pose: np.ndarray,
    obstacles: np.ndarray,
    image: tuple[float, float, float, float],
) -> float:
    """How far the disc the footprint sweeps turning in place at ``pose`` (the
    circumscribed disc) keeps from the obstacles and the image edge, px (negative: a turn
    all the way round would touch)."""
    x, y = float(pose[0]), float(pose[1])
    reach = spec.circumscribed_radius
    room = edge_room(spec, x, y, image)
    for ox, oy, r in np.asarray(obstacles, dtype=float).reshape(-1, 3).tolist():
        room = min(room, math.hypot(ox - x, oy - y) - r - reach)
    return room


#: px the footprint's corners keep from the image edge while backing off
_EDGE_MARGIN = 3.0
#: a footprint this near an obstacle is touching it (px), and how soon a move must open
#: the gap to be allowed then (s): the world's contact rule
_TOUCHING, _FIRST_INSTANT = 0.5, 0.005


def edge_clearance(spec: RobotSpec, pose, image: tuple[float, float, float, float]) -> float:
    """How far the footprint at ``pose`` lies inside the ``image`` ``(xmin, ymin, xmax,
    ymax)``, px (negative: partly outside)."""
    theta = float(pose[2])
    c, s = math.cos(theta), math.sin(theta)
    x, y = float(pose[0]) + spec.axle_offset * c, float(pose[1]) + spec.axle_offset * s
    hl, hw = spec.length / 2, spec.width / 2
    ex, ey = hl * abs(c) + hw * abs(s), hl * abs(s) + hw * abs(c)  # rectangle_extents
    return min(x - ex - image[0], image[2] - x - ex, y - ey - image[1], image[3] - y - ey)


def clearance(spec: RobotSpec, pose, obstacles) -> float:
    """The footprint's smallest gap at ``pose`` to a disc of ``obstacles`` (``(N, 3)``, or
    a list of ``(x, y, r)`` rows), px
    (negative: overlapping; ``inf`` with no obstacles). The safety layers and the tactics
    ask it thousands of times a match: the heading's sine and cosine are taken once, and
    each disc's distance is :func:`~core.geometry.rectangle_point_distance` inlined."""
    theta = float(pose[2])
    c, s = math.cos(theta), math.sin(theta)
    x, y = float(pose[0]) + spec.axle_offset * c, float(pose[1]) + spec.axle_offset * s
    hl, hw = spec.length / 2, spec.width / 2
    if isinstance(obstacles, np.ndarray):
        rows = obstacles.reshape(-1, 3).tolist()
    elif isinstance(obstacles, list) and all(len(row) == 3 for row in obstacles):
        rows = obstacles  # rows x, y, r already
    else:
        rows = np.asarray(obstacles, dtype=float).reshape(-1, 3).tolist()
    gap = math.inf
    for ox, oy, r in rows:
        dx, dy = ox - x, oy - y
        du, dv = abs(dx * c + dy * s) - hl, abs(dy * c - dx * s) - hw
        if du > 0.0 and dv > 0.0:
            d = math.hypot(du, dv)
        else:
            d = du if du > dv else dv  # inside, or beside a side: the nearer side's gap
        if d - r < gap:
            gap = d - r
    return gap


def edge_escape(
    spec: RobotSpec, pose: np.ndarray, image: tuple, obstacles: np.ndarray
) -> tuple[float, float] | None:
    """Too near the image edge to turn in place (the disc a turn sweeps, the circumscribed
    one, crosses the edge, and a corner out of the image loses the match): of a few short
    straight and curving moves, forwards and backwards, take the one that gains the most
    room to turn (the axle's distance from the edges), keeping the corners inside and the
    footprint off the obstacles. Room only grows, so alternating arcs make a many-point
    turn rather than a dither. ``None`` when it has room already, or no move gains any."""
    x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
    now = edge_room(spec, x, y, image)
    if now >= 0:
        return None
    margin = min(edge_clearance(spec, (x, y, theta), image), EDGE_SAFE)
    gap = min(clearance(spec, (x, y, theta), obstacles), 1.0)
    best, best_room = None, now + 0.25
    for left, right in short_moves(spec, (math.inf, 400.0, -400.0, 150.0, -150.0)):
        v, w = body_twist(left, right, spec.wheel_base)
        end = integrate_twist(x, y, theta, v, w, 0.2)
        gained = edge_room(spec, end[0], end[1], image)
        if gained <= best_room:
            continue  # cannot win: the dearer tests below are not needed
        half = integrate_twist(x, y, theta, v, w, 0.1)
        if min(edge_clearance(spec, half, image), edge_clearance(spec, end, image)) < margin:
            continue
        if clearance(spec, end, obstacles) < gap:
            continue
        first = integrate_twist(x, y, theta, v, w, 0.02)
        if edge_room(spec, first[0], first[1], image) < now:
            continue  # room grows from the start: no dip between the ticks
        best, best_room = (left, right), gained
    return best


def keep_inside(
    spec: RobotSpec, pose: np.ndarray, left: float, right: float, dt: float, image: tuple
) -> tuple[float, float]:
    """``left, right``, unless in the next tick they would bring the footprint nearer than
    ``EDGE_SAFE`` px to the image edge (nearer than it is, if it is nearer already):
    leaving the image loses the match, and no tactic or controller should do it by
    accident. Then, of turning in place either way and a few short straight and curving
    moves, the one that leaves the most room after 0.2 s among those that are safe; else
    standing still (always safe: nothing pushes a robot)."""
    x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
    vmax, base = spec.max_wheel_speed, spec.wheel_base
    if edge_room(spec, x, y, image) > vmax * dt + EDGE_SAFE:
        return left, right  # no point of the footprint can reach the edge this tick
    floor = min(edge_clearance(spec, (x, y, theta), image), EDGE_SAFE) - 1e-9

    def after(le: float, ri: float, t: float) -> float:
        le, ri = min(max(le, -vmax), vmax), min(max(ri, -vmax), vmax)  # as the world does
        v, w = body_twist(le, ri, base)
        return edge_clearance(spec, integrate_twist(x, y, theta, v, w, t), image)

    if after(left, right, dt / 2) >= floor and after(left, right, dt) >= floor:
        return left, right
    best, room = (0.0, 0.0), floor
    for le, ri in short_moves(spec, (math.inf, 400.0, -400.0), in_place=True):
        gain = after(le, ri, 0.2)
        if gain > room and after(le, ri, dt / 2) >= floor and after(le, ri, dt) >= floor:
            best, room = (le, ri), gain
    return best


#: s ahead that :class:`Clearance` looks, px of gap it keeps to the obstacles, and s a
#: robot holds the way round it picks (so that it does not dither between two)
CLEAR_HORIZON, CLEAR_GAP, CLEAR_HOLD = 0.2, 1.0, 0.3


class Clearance:
    """Keeps one robot's commands off the obstacles, a little ahead of time: a path
    planned for a disc smaller than the footprint, or a turn in place, can swing a corner
    or the tail into an obstacle. A command that would bring the footprint nearer than
    :data:`CLEAR_GAP` px to one within :data:`CLEAR_HORIZON` s (nearer than it is, if it
    is nearer already) is replaced, for :data:`CLEAR_HOLD` s, by the safe one of turning
    the other way and short straight and curving moves that leaves the most room to turn in
    place (so that the turn goes on from there: a many-point turn); else by standing still.
    Turning the other way goes on for half a turn (as long as it stays safe): the way round
    that is clear.
    ``manoeuvres`` counts the replacements."""

    def __init__(self, spec: RobotSpec):
        self.spec = spec
        self.manoeuvres = 0
        self._move: tuple[float, float] | None = None
        self._until = -math.inf

    def step(self, now, pose, left, right, obstacles, image) -> tuple[float, float]:
        holding = now < self._until and self._move is not None
        if not holding and (abs(left) + abs(right) < 1e-9 or len(obstacles) == 0):
            self._move = None
            return left, right
        near, floor = _near(self.spec, pose, obstacles)
        if holding and _safe(self.spec, pose, *self._move, near, floor):
            return self._move
        self._move = None
        if len(near) == 0 or _safe(self.spec, pose, left, right, near, floor):
            return left, right
        best, room = (0.0, 0.0), -math.inf
        moves = short_moves(self.spec, (math.inf, 300.0, -300.0, 150.0, -150.0), in_place=True)
        for le, ri in moves:
            # the room a move leaves first: a move that cannot win needs no safety check
            end = integrate(pose, le, ri, self.spec.wheel_base, CLEAR_HORIZON)
            gain = turning_room(self.spec, end, near, image)
            if gain > room and _safe(self.spec, pose, le, ri, near, floor):
                best, room = (le, ri), gain
        hold = CLEAR_HOLD
        if best[0] == -best[1] and best[0] != 0.0:
            # turning the other way: go on for half a turn, past which the way the robot
            # wanted to turn is the long way round, and it goes on by itself
            hold = math.pi * self.spec.wheel_base / abs(best[1] - best[0])
        self._move, self._until = best, now + hold
        self.manoeuvres += 1
        return best


def _near(spec: RobotSpec, pose, obstacles: np.ndarray) -> tuple[np.ndarray, float]:
    """The obstacles the footprint can reach within :data:`CLEAR_HORIZON` s, and the gap a
    move must keep to them (:data:`CLEAR_GAP`, or the present one if smaller)."""
    x, y = float(pose[0]), float(pose[1])
    reach = spec.circumscribed_radius + spec.max_wheel_speed * CLEAR_HORIZON + CLEAR_GAP
    obstacles = np.asarray(obstacles, float).reshape(-1, 3)
    d = np.hypot(obstacles[:, 0] - x, obstacles[:, 1] - y)
    near = obstacles[d < obstacles[:, 2] + reach]
    floor = min(clearance(spec, pose, near), CLEAR_GAP) - 1e-9 if len(near) else 0.0
    return near, floor


def _safe(spec: RobotSpec, pose, left: float, right: float, near, floor: float) -> bool:
    """Whether the footprint keeps ``floor`` px from ``near`` over the next
    :data:`CLEAR_HORIZON` s of ``left, right``."""
    if len(near) == 0:
        return True
    return all(
        clearance(spec, integrate(pose, left, right, spec.wheel_base, CLEAR_HORIZON * k), near)
        >= floor
        for k in (0.25, 0.5, 1.0)
    )
