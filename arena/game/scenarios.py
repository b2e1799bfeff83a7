"""Seeded scenario generators: the course's maps and harder families for planners.

``generate(family, seed)`` is a pure function of its arguments: the same family and seed
give the same scenario on every machine.
"""

from __future__ import annotations

import inspect
import math
import zlib
from collections.abc import Callable

import numpy as np

from arena_planners.arena.game.footprint import FootprintCollider, footprint_inside
from arena_planners.arena.game.robot import TEAMS, RobotSpec
from arena_planners.arena.game.scenario import IMAGE_SIZE, Scenario
from arena_planners.arena.game.shadow import footprint_hidden, viewpoints
from arena_planners.core.geometry import rectangle_point_distance, wrap_angle
from arena_planners.vision.palette import Palette

COURSE_RADIUS = 35.5
COURSE_BLACK_RADIUS = 39.6  # placed 10 px apart at 35.5, still clear of each other and the robots
_SPEC = RobotSpec()
_MAX_TRIES = 10_000


def families() -> list[str]:
    """Names of the scenario families, for :func:`generate`."""
    return list(_FAMILIES)


def describe(family: str) -> str:
    """What ``family`` draws, in whole sentences: its generator's first paragraph."""
    if family not in _FAMILIES:
        raise ValueError(f"unknown scenario family {family!r}; known: {families()}")
    doc = inspect.getdoc(_FAMILIES[family]) or ""
    return " ".join(doc.split("\n\n")[0].split())


def generate(family: str, seed: int) -> Scenario:
    """The scenario of ``family`` drawn with ``seed``."""
    if family not in _FAMILIES:
        raise ValueError(f"unknown scenario family {family!r}; known: {families()}")
    if not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng([int(seed), zlib.crc32(family.encode())])
    obstacles, starts = _FAMILIES[family](rng)
    names = list(Palette().obstacles)
    colours = tuple(names[i] for i in rng.integers(0, len(names), len(obstacles)))
    if family in ("course", "contested"):  # the course's black obstacle is the larger one
        obstacles = obstacles.copy()
        obstacles[[c == "black" for c in colours], 2] = COURSE_BLACK_RADIUS
    return Scenario(
        obstacles,
        colours,
        starts,
        name=f"{family}-{seed}",
        meta={"family": family, "seed": int(seed)},
    )


# --- helpers ----------------------------------------------------------------------------


def _footprint_ok(collider: FootprintCollider, team: str, pose: np.ndarray, margin: float) -> bool:
    if not footprint_inside(pose, _SPEC.length, _SPEC.width, IMAGE_SIZE, _SPEC.axle_offset):
        return False
    return collider.obstacle_distance(team, pose)[0] > margin


def _place_robot(
    rng: np.random.Generator,
    obstacles: np.ndarray,
    team: str,
    others: dict[str, np.ndarray],
    margin: float = 8.0,
) -> np.ndarray:
    """A uniformly drawn pose whose footprint is inside, clear of obstacles and of ``others``."""
    w, h = IMAGE_SIZE
    collider = FootprintCollider(obstacles, {t: _SPEC.footprint_dims for t in TEAMS})
    for _ in range(_MAX_TRIES):
        pose = np.array([rng.uniform(0, w), rng.uniform(0, h), rng.uniform(-math.pi, math.pi)])
        if not _footprint_ok(collider, team, pose, margin):
            continue
        if all(collider.robots_distance({team: pose, t: p}) > margin for t, p in others.items()):
            return pose
    raise RuntimeError("could not place a robot; the generator's map is too full")


def _discs_clear_of(discs: np.ndarray, starts: dict[str, np.ndarray], margin: float) -> bool:
    collider = FootprintCollider(discs, {t: _SPEC.footprint_dims for t in TEAMS})
    return all(collider.obstacle_distance(t, p)[0] > margin for t, p in starts.items())


def _row(p0: np.ndarray, p1: np.ndarray, r: float, spacing: float) -> np.ndarray:
    """Discs of radius ``r`` from ``p0`` to ``p1``, centres at most ``spacing`` apart."""
    n = max(2, math.ceil(np.linalg.norm(p1 - p0) / spacing) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    centres = p0 + t * (p1 - p0)
    return np.column_stack([centres, np.full(n, r)])


def _inside(discs: np.ndarray) -> bool:
    w, h = IMAGE_SIZE
    x, y, r = discs.T
    return bool(
        np.all(x - r >= 0) and np.all(y - r >= 0) and np.all(x + r <= w) and np.all(y + r <= h)
    )


# --- families ---------------------------------------------------------------------------

Starts = dict[str, np.ndarray]


def _course(rng: np.random.Generator) -> tuple[np.ndarray, Starts]:
    """1-3 discs of radius 35.5 (black ones: 39.6) in the central part, apart from each
    other; robots anywhere."""
    w, h = IMAGE_SIZE
    n = int(rng.integers(1, 4))
    discs: list[list[float]] = []
    while len(discs) < n:
        c = [rng.uniform(0.25 * w, 0.75 * w), rng.uniform(0.25 * h, 0.75 * h)]
        if all(math.dist(c, d[:2]) >= 2 * COURSE_RADIUS + 10 for d in discs):
            discs.append([*c, COURSE_RADIUS])
    obstacles = np.array(discs)
    a = _place_robot(rng, obstacles, "A", {})
    b = _place_robot(rng, obstacles, "B", {"A": a})
    return obstacles, {"A": a, "B": b}


def _cluttered(rng: np.random.Generator) -> tuple[np.ndarray, Starts]:
    """Robots first, then 8-15 separate discs of radius 10-22 anywhere that leaves them free."""
    w, h = IMAGE_SIZE
    empty = np.zeros((0, 3))
    a = _place_robot(rng, empty, "A", {})
    starts = {"A": a, "B": _place_robot(rng, empty, "B", {"A": a}, margin=40.0)}
    n = int(rng.integers(8, 16))
    discs: list[np.ndarray] = []
    for _ in range(_MAX_TRIES):
        if len(discs) == n:
            break
        r = rng.uniform(10.0, 22.0)
        d = np.array([[rng.uniform(r, w - r), rng.uniform(r, h - r), r]])
        apart = all(math.dist(d[0, :2], o[:2]) > r + o[2] + 4.0 for o in discs)
        if apart and _discs_clear_of(d, starts, margin=6.0):
            discs.append(d[0])
    return np.array(discs), starts


def _trap(rng: np.random.Generator) -> tuple[np.ndarray, Starts]:
    """A U of overlapping discs around robot A, closed towards robot B.

    The U is wide enough for A to turn in place and to back out (its inside is wider than
    the robot's circumscribed disc), so the problem is feasible but greedy planners stall.
    """
    r = 18.0
    inner = _SPEC.circumscribed_radius + 6.0  # clearance from the axle to each wall
    wall, side = inner + r, inner + r
    back = -0.8 * _SPEC.length / 2
    local = np.vstack(
        [
            _row(np.array([wall, -side]), np.array([wall, side]), r, 1.6 * r),
            _row(np.array([back, side]), np.array([wall, side]), r, 1.6 * r),
            _row(np.array([back, -side]), np.array([wall, -side]), r, 1.6 * r),
        ]
    )
    w, h = IMAGE_SIZE
    for _ in range(_MAX_TRIES):
        phi = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(phi), math.sin(phi)
        centre = np.array([rng.uniform(0, w), rng.uniform(0, h)])
        rot = np.array([[c, s], [-s, c]])
        discs = np.column_stack([local[:, :2] @ rot + centre, local[:, 2]])
        if not _inside(discs):
            continue
        a = np.array([*centre, math.atan2(s, c) + rng.uniform(-0.3, 0.3)])
        d = rng.uniform(wall + r + _SPEC.circumscribed_radius + 20, wall + 260)
        lateral = rng.uniform(-60, 60)
        b_xy = centre + np.array([d, lateral]) @ rot
        b = np.array([*b_xy, rng.uniform(-math.pi, math.pi)])
        starts = {"A": a, "B": b}
        if not _discs_clear_of(discs, starts, margin=4.0):
            continue
        if not all(
            footprint_inside(p, _SPEC.length, _SPEC.width, IMAGE_SIZE, _SPEC.axle_offset)
            for p in (a, b)
        ):
            continue
        collider = FootprintCollider(discs, {t: _SPEC.footprint_dims for t in TEAMS})
        if collider.robots_distance(starts) > 8.0:
            a[2] = wrap_angle(a[2])
            return discs, starts
    raise RuntimeError("could not place the trap")


def _corridor(rng: np.random.Generator) -> tuple[np.ndarray, Starts]:
    """Two rows of overlapping discs leaving a passage a little wider than the robot."""
    w, h = IMAGE_SIZE
    r = rng.uniform(16.0, 22.0)
    gap = _SPEC.width * rng.uniform(1.15, 1.4)
    cy = rng.uniform(0.42 * h, 0.58 * h)
    x0, x1 = rng.uniform(200, 230), rng.uniform(410, 440)
    top = cy - gap / 2 - r
    bottom = cy + gap / 2 + r
    discs = np.vstack(
        [
            _row(np.array([x0, top]), np.array([x1, top]), r, 1.5 * r),
            _row(np.array([x0, bottom]), np.array([x1, bottom]), r, 1.5 * r),
        ]
    )
    # each robot's tail (the footprint reaches far behind the axle) inside the image
    tail = _SPEC.length / 2 - _SPEC.axle_offset
    a = np.array(
        [rng.uniform(tail + 20, tail + 40), cy + rng.uniform(-10, 10), rng.uniform(-0.2, 0.2)]
    )
    b = np.array(
        [
            rng.uniform(w - tail - 40, w - tail - 20),
            cy + rng.uniform(-10, 10),
            wrap_angle(math.pi + rng.uniform(-0.2, 0.2)),
        ]
    )
    return discs, {"A": a, "B": b}


#: px: the contested start hides the hider from anywhere within this of the attacker's laser
_START_COVER = 10.0


def _contested(rng: np.random.Generator) -> tuple[np.ndarray, Starts]:
    """The course's obstacles, the robots placed apart (axles at least 250 px apart) with no
    line of fire at the start: the hider's whole footprint in an obstacle's shadow (4 px
    inside) as the attacker's laser sees it from anywhere within 10 px of where it is (so
    that the first step does not decide the match), within 60 px of that obstacle (near
    cover)."""
    for attempt in range(_MAX_TRIES):
        if attempt % 200 == 0:  # some maps leave no room: draw the obstacles again
            obstacles, _ = _course(rng)
            collider = FootprintCollider(obstacles, {t: _SPEC.footprint_dims for t in TEAMS})
        a = _place_robot(rng, obstacles, "A", {})
        disc = obstacles[rng.integers(len(obstacles))]
        laser = _SPEC.laser_point(a)
        u = (disc[:2] - laser) / np.linalg.norm(disc[:2] - laser)
        # the hider's axle somewhere behind the disc, turned any way
        spot = disc[:2] + u * (disc[2] + rng.uniform(30.0, 160.0))
        spot += np.array([-u[1], u[0]]) * rng.uniform(-25.0, 25.0)
        b = np.array([spot[0], spot[1], rng.uniform(-math.pi, math.pi)])
        if math.dist(a[:2], b[:2]) < 250.0 or not _footprint_ok(collider, "B", b, 8.0):
            continue
        if collider.robots_distance({"A": a, "B": b}) <= 8.0:
            continue
        cx, cy = _SPEC.footprint_centre(b)
        hl, hw = _SPEC.length / 2, _SPEC.width / 2
        gap = rectangle_point_distance(cx, cy, b[2], hl, hw, disc[0], disc[1]) - disc[2]
        if gap < 60.0 and footprint_hidden(
            _SPEC.corners(b), viewpoints(laser, _START_COVER), disc, 4.0
        ):
            return obstacles, {"A": a, "B": b}
    raise RuntimeError("could not place the robots apart with the hider under cover")


_FAMILIES: dict[str, Callable[[np.random.Generator], tuple[np.ndarray, Starts]]] = {
    "course": _course,
    "cluttered": _cluttered,
    "trap": _trap,
    "corridor": _corridor,
    "contested": _contested,
}
