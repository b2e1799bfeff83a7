"""``perceive``: the course report's image processing (section 2), made robust.

The report binarizes the frame, labels connected regions, takes each region's centroid and
identifies it by colour as own marker, enemy marker or obstacle. Here, in that order:

1. Find candidate regions on a 4x smaller copy: a pixel belongs to an object if it is
   strongly coloured or dark, relative to the fitted illumination (so the grey bodies, the
   background and the lighting gradient do not), and a 3x3 opening removes the thin laser
   beam. Connected regions are labelled there (fast).
2. At full resolution, inside each region's box, give every pixel its nearest palette
   colour (under even light) and, for each object colour, its coverage: the linear unmixing
   of that colour against what lies under it. Anti-aliasing makes coverage exact at the
   edges, so a whole disc's centroid and area (hence radius) come from its moments; a disc
   that is occluded, cut by the image edge or merged with a same-coloured neighbour is
   split at the distance transform's peaks and fitted on its visible sub-pixel edge.
3. Identify by colour and by context: a marker sits on a robot's grey body, an obstacle on
   the background. (Size alone cannot tell them apart: the ``cluttered`` family's obstacles
   are as small as markers.)
4. Each robot's pose from its two markers and where they sit on it (:mod:`core.markers`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numba import njit

from arena_planners.core.defaults import IMAGE_SIZE
from arena_planners.core.markers import MarkerLayout, layouts
from arena_planners.vision.discs import whole_discs
from arena_planners.vision.grid import Grid, squared_norms
from arena_planners.vision.illumination import fit_gain
from arena_planners.vision.noise import noise_level
from arena_planners.vision.occluded import RING_REACH, region_circles
from arena_planners.vision.palette import Palette
from arena_planners.vision.scene import Scene, SceneObject

SCALE = 4  # px per cell of the detection grid
_MIN_RADIUS = 4.0  # px: smaller regions are noise
_RING_BODY = 0.6  # a region whose surround is mostly body grey is a marker
_MIX_RESIDUAL = 30.0  # grey levels: farther than this from the colour/under mix: occluded
#: ... or farther than this many standard deviations of the camera's noise, if more
_NOISE_SIGMAS = 3.5


def mix_residual(noise: float) -> float:
    """How far (grey levels) a pixel may lie from the mix of a disc's colour and what is
    under it and still be that mix: 30, or 3.5 standard deviations of the camera's
    ``noise`` (the distance is Rayleigh-distributed: 0.2 % of a disc's pixels beyond)."""
    return max(_MIX_RESIDUAL, _NOISE_SIGMAS * noise)


def perceive(
    frame: np.ndarray,
    team: str = "A",
    palette: Palette | None = None,
    marker_offsets: tuple[float, float] | None = None,
    specs=None,
) -> Scene:
    """Find every object in an RGB ``uint8`` frame ``(H, W, 3)`` and both robots' poses.

    ``team`` is the robot whose point of view this is (``own_*`` markers); the other team
    in ``palette.markers`` is the enemy. Each robot's pose comes from its markers with its
    own layout (:class:`~vision.MarkerLayout`): ``specs`` maps each team to its robot (a
    ``MarkerLayout`` or the arena's ``RobotSpec``); by default the course's two robots.
    ``marker_offsets``, ``(front, rear)`` distances from the axle along the body axis,
    gives both robots that one layout instead.
    """
    palette = palette or _DEFAULT_PALETTE
    _check_frame(frame)
    markers = marker_layouts(team, palette, marker_offsets, specs)
    h, w = frame.shape[:2]
    classes = _classes(palette, team)
    coef = fit_gain(frame, palette.background)
    noise = noise_level(frame)
    resid = mix_residual(noise)
    grid = Grid(frame, coef, classes.rgb64, classes.chroma_threshold, classes.dark_threshold, SCALE)
    ring = classes.ring_class
    count = grid.count
    if ring >= 0 and count[:, ring].any():
        count = count.copy()
        count[:, ring] = 0  # dark samples: the rings' and wheels' first (below)
    first, first_fallback = whole_discs(
        frame, coef, classes.rgb64, count, grid.mean, grid.box, SCALE,
        _MIN_RADIUS, _RING_BODY, classes.surfaces, resid,
    )  # fmt: skip
    discs, fallback = first, first_fallback
    if count is not grid.count:
        discs, fallback = _dark_cells_explained(grid, first, first_fallback, ring)
        discs, fallback = _lone_dark_discs(
            frame, coef, classes, grid, (first, first_fallback), discs, fallback, ring, resid
        )  # fmt: skip
    found = [
        classes.disc(x, y, r, c, marker, (red, green, blue))
        for _, c, x, y, r, marker, red, green, blue in discs.tolist()
    ]
    general = np.flatnonzero(fallback).tolist()
    for k in general:  # the general path: occluded, cut, merged discs
        x0, y0, bw, bh, area = grid.stats[k]
        if area < 2:
            continue
        roi = (
            max(int(x0 * SCALE) - 6, 0),
            max(int(y0 * SCALE) - 6, 0),
            min(int((x0 + bw) * SCALE) + 6, w),
            min(int((y0 + bh) * SCALE) + 6, h),
        )
        # (at the fixed residual its edge fit and the joining of split discs were tuned for:
        # wider, noisy edge points split a disc in two in 1.5 % of noisy trap frames)
        found += _analyse(
            frame, roi, coef, classes, grid.labels, k, (SCALE, SCALE), _MIX_RESIDUAL
        )  # fmt: skip
    if general:
        found = _dedupe(found)
    found, dropped = _plausible(found, w, h)
    found = _without_robot_parts(found, classes.ring_class, classes.names, (w, h))
    found.sort(key=lambda d: (round(d.y, 3), round(d.x, 3)))
    objects = [
        SceneObject(i, (d.x, d.y), math.pi * d.r**2, d.r, d.mean, d.colour, d.kind)
        for i, d in enumerate(found)
    ]
    obstacles = [(d.x, d.y, d.r) for d in found if d.kind == "obstacle"]
    self_pose, self_why = _pose(objects, "own", markers["own"])
    enemy_pose, enemy_why = _pose(objects, "enemy", markers["enemy"])
    return Scene(
        team=team,
        size=(w, h),
        objects=tuple(objects),
        obstacles=np.array(obstacles, dtype=float).reshape(-1, 3),
        self_pose=self_pose,
        enemy_pose=enemy_pose,
        self_reason=self_why,
        enemy_reason=enemy_why,
        stats={
            "regions": grid.regions - 1,
            "general_path": len(general),
            "noise": noise,
            "implausible": dropped,
        },  # fmt: skip
        gain=tuple(coef.tolist()),
        warnings=frame_warnings(frame, palette, len(obstacles), dropped),
    )


#: the camera model's frame, (width, height)
CAMERA_SIZE = IMAGE_SIZE
#: the share of a camera frame that is the arena's floor, at least (the course's frames:
#: 0.8 and more; a frame with 1-3 obstacles and two robots cannot drop far below)
MIN_FLOOR_SHARE = 0.4
#: more obstacles than this is not the course's game (its families draw at most 40)
MAX_OBSTACLES = 60


def frame_warnings(
    frame: np.ndarray, palette: Palette, obstacles: int, dropped: int = 0
) -> tuple[str, ...]:
    """What makes ``frame`` unlike the camera's, each said with what was expected: its
    size, how little of it looks like the arena's floor, how many obstacles it seems to
    hold, and circles too odd to be objects (not finite, or larger than the frame)."""
    out = []
    h, w = frame.shape[:2]
    if (w, h) != CAMERA_SIZE:
        out.append(
            f"the frame is {w} x {h}; the camera's is {CAMERA_SIZE[0]} x {CAMERA_SIZE[1]} "
            "(a frame at another scale or cropped gives sizes and positions in its own pixels)"
        )
    sample = frame[::8, ::8].reshape(-1, 3).astype(float)
    floor = float(np.mean(np.abs(sample - np.asarray(palette.background, float)).max(axis=1) < 60))
    if floor < MIN_FLOOR_SHARE:
        out.append(
            f"only {floor:.0%} of the frame looks like the arena's floor (the camera's frames: "
            f"most of it, at least {MIN_FLOOR_SHARE:.0%}): not a frame of the arena, or one "
            "in another palette or light"
        )
    if obstacles > MAX_OBSTACLES:
        out.append(
            f"{obstacles} obstacles found; the game has 1-3 (and no family more than 40): "
            "noise or texture read as discs?"
        )
    if dropped:
        out.append(f"{dropped} circle(s) left out: not finite, or larger than the frame")
    return tuple(out)


def _plausible(found: list, w: int, h: int) -> tuple[list, int]:
    """The circles that can be objects in a ``w`` x ``h`` frame: finite, of a radius above
    0 and at most half the frame's longer side, centred within a radius of it; and how
    many were not (a frame that is not a camera frame: all one colour, noise)."""
    limit = max(w, h) / 2
    keep = [
        d for d in found
        if math.isfinite(d.x) and math.isfinite(d.y) and math.isfinite(d.r)
        and 0 < d.r <= limit and -d.r <= d.x <= w + d.r and -d.r <= d.y <= h + d.r
    ]  # fmt: skip
    return keep, len(found) - len(keep)


@dataclass(frozen=True)
class _Disc:
    """A circle found in the frame, with what it was identified as."""

    x: float
    y: float
    r: float
    kind: str
    colour: str
    mean: tuple[float, float, float]


# --- palette classes ----------------------------------------------------------------------

_DEFAULT_PALETTE = Palette()


def _classes(palette: Palette, team: str) -> _Classes:
    """The palette's classes for ``team``, built once per distinct palette and team."""
    key = (
        tuple(palette.background),
        tuple(palette.body),
        tuple((k, tuple(v)) for k, v in palette.obstacles.items()),
        tuple((t, tuple(f), tuple(r)) for t, (f, r) in palette.markers.items()),
        team,
    )
    classes = _CLASSES.get(key)
    if classes is None:
        if len(_CLASSES) > 64:
            _CLASSES.clear()
        classes = _CLASSES[key] = _Classes(palette, team)
    return classes


_CLASSES: dict[tuple, _Classes] = {}


class _Classes:
    """The palette as colour classes: 0 background, 1 body, then each distinct object
    colour, with its name and what it means as a marker (``own_front``, ...)."""

    def __init__(self, palette: Palette, team: str):
        rgbs = [palette.background, palette.body]
        names = ["background", "body"]
        roles: dict[int, str] = {}
        for name, rgb in palette.obstacles.items():
            if tuple(rgb) not in map(tuple, rgbs):
                rgbs.append(tuple(rgb))
                names.append(name)
        for t, (front, rear) in palette.markers.items():
            side = "own" if t == team else "enemy"
            for part, rgb in (("front", front), ("rear", rear)):
                if tuple(rgb) not in map(tuple, rgbs):
                    rgbs.append(tuple(rgb))
                    names.append(f"{t}-{part}")
                roles[[tuple(c) for c in rgbs].index(tuple(rgb))] = f"{side}_{part}"
        self.rgb = np.array(rgbs, dtype=np.float32)
        self.rgb64 = self.rgb.astype(np.float64)
        self.names = names
        self.roles = roles
        # the class of the dark rings round the course's markers: the object colour nearest
        # the palette's ring colour (the black obstacles', in the course), if near enough
        gap = np.linalg.norm(self.rgb64[2:] - np.asarray(palette.ring, float), axis=1)
        self.ring_class = int(np.argmin(gap)) + 2 if len(gap) and gap.min() < 25 else -1
        # the course's light plate (and the ring, if no obstacle has its colour): surfaces,
        # after the objects, so that the object classes stay 2..
        self.plate_class = len(self.rgb)
        extra = [palette.plate]
        self.names.append("plate")
        if self.ring_class < 0:
            self.ring_class = self.plate_class + 1
            extra.append(palette.ring)
            self.names.append("ring")
        self.rgb = np.vstack([self.rgb, np.array(extra, np.float32)])
        self.rgb64 = self.rgb.astype(np.float64)
        self.surfaces = np.array([self.plate_class, self.ring_class], np.int64)
        self.has_role = np.array([k in roles for k in range(len(self.rgb))], np.bool_)
        chroma = self.rgb.max(axis=1) - self.rgb.min(axis=1)
        achromatic = max(chroma[0], chroma[1])
        objects = self.rgb[2 : self.plate_class]
        ochroma = chroma[2 : self.plate_class]
        coloured = ochroma > achromatic + 40
        self.chroma_threshold = (
            float((achromatic + ochroma[coloured].min()) / 2) if coloured.any() else math.inf
        )
        light = min(self.rgb[0].max(), self.rgb[1].max())
        dark = objects[~coloured].max(axis=1) if (~coloured).any() else np.array([0.0])
        self.dark_threshold = float((dark.max() + light) / 2)

    def disc(self, x: float, y: float, r: float, c: float, marker: float, mean: tuple) -> _Disc:
        """A circle of class ``c`` found at ``x, y, r``, identified: its marker role where
        it lies on a robot (``marker``) and its colour is a marker's, else an obstacle."""
        kind = self.roles.get(int(c), "obstacle") if marker else "obstacle"
        return _Disc(x, y, r, kind, self.names[int(c)], mean)


def _check_frame(frame: np.ndarray) -> None:
    if not isinstance(frame, np.ndarray):
        raise ValueError(f"frame must be a numpy array, got {type(frame).__name__}")
    if frame.dtype != np.uint8:
        raise ValueError(f"frame must have dtype uint8 (RGB 0-255), got {frame.dtype}")
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(f"frame must have shape (H, W, 3) (RGB), got {frame.shape}")
    if frame.shape[0] < SCALE or frame.shape[1] < SCALE:
        raise ValueError(f"frame is empty or too small: shape {frame.shape}")


def marker_layouts(
    team: str, palette: Palette, marker_offsets=None, specs=None
) -> dict[str, MarkerLayout]:
    """The marker layouts of ``team``'s own robot and of the enemy, as :func:`perceive`
    takes them; an unknown team or a bad layout is an error that names it."""
    if team not in palette.markers:
        raise ValueError(f"unknown team {team!r}; the palette has {sorted(palette.markers)}")
    if marker_offsets is not None and specs is not None:
        raise ValueError("give either marker_offsets (one layout for both robots) or specs")
    enemy = next(t for t in palette.markers if t != team)
    if marker_offsets is not None:
        try:
            one = MarkerLayout.of(tuple(marker_offsets))
        except (TypeError, ValueError):
            raise ValueError(
                f"marker_offsets must be (front, rear) with front + rear > 0, got "
                f"{marker_offsets!r}"
            ) from None
        return {"own": one, "enemy": one}
    by_team = layouts(specs, (team, enemy))
    return {"own": by_team[team], "enemy": by_team[enemy]}


# --- stage 2: coverage and circles at full resolution -------------------------------------


def _analyse(
    frame: np.ndarray,
    roi: tuple[int, int, int, int],
    coef: np.ndarray,
    classes: _Classes,
    labels: np.ndarray,
    region: int,
    scale: tuple[float, float],
    resid: float,
) -> list:
    """The general path for detection-grid ``region`` (box ``roi``): its pixels classified
    under even light, then every object colour's circles (:mod:`vision.occluded`)."""
    x0, y0, x1, y1 = roi
    h, w = frame.shape[:2]
    # only pixels of the region's cells and their neighbours (a chain's box is mostly the
    # background inside the chain's bend, and other regions' objects)
    near = cv2.dilate((labels == region).view(np.uint8), _SQUARE5)
    even, cls, counts = _classify(frame, x0, y0, x1, y1, coef, classes.rgb64, near, int(scale[0]))
    counts = counts.tolist()
    ring = classes.ring_class
    # the ring's colour last: a dark blob wholly round a marker found here is its ring
    colours = [
        c
        for c in sorted(range(len(counts)), key=lambda c: c == ring)
        if 2 <= c < classes.plate_class and counts[c] >= math.pi * _MIN_RADIUS**2
    ]
    rows = region_circles(
        even, cls, np.array(colours, np.int64), ring, classes.has_role, labels, region, x0, y0,
        scale[0], classes.rgb64, resid, _RING_BODY, classes.surfaces, (w, h), _MIN_RADIUS,
    )  # fmt: skip
    return [
        classes.disc(x, y, r, c, marker, (red, green, blue))
        for x, y, r, marker, red, green, blue, c in rows.tolist()
    ]


#: the class of a pixel :func:`_classify` did not look at (outside the region's cells)
UNSEEN = 255


@njit(cache=True, nogil=True)
def _classify(frame, x0, y0, x1, y1, coef, rgb, cells, step):  # pragma: no cover - compiled
    """The box ``x0..x1, y0..y1`` as under even light (float32 RGB) and each pixel's
    nearest palette class, for the pixels whose detection-grid cell (``step`` px) is set in
    ``cells``; the others are :data:`UNSEEN` (and the background's colour): no class, so
    that what lies round a disc is told only from pixels looked at. And how many pixels
    have each class.

    A row's run of pixels to classify is worked class by class (the nearest so far kept
    per pixel, ties to the first class as :func:`vision.grid.nearest`), which LLVM
    vectorizes: 1.45x on a trap's chain."""
    norm2 = squared_norms(rgb)
    w = x1 - x0
    even = np.empty((y1 - y0, w, 3), np.float32)
    cls = np.full((y1 - y0, w), UNSEEN, np.uint8)
    gh, gw = cells.shape
    column = np.empty(w, np.int64)  # each column's cell (no division per pixel)
    for x in range(x0, x1):
        column[x - x0] = min(x // step, gw - 1)
    er, eg, eb, best = np.empty(w), np.empty(w), np.empty(w), np.empty(w)
    arg = np.empty(w, np.uint8)
    counts = np.zeros(rgb.shape[0], np.int64)
    for y in range(y0, y1):
        row = cells[min(y // step, gh - 1)]
        gy = coef[0] + coef[2] * (y + 0.5)
        out, got = even[y - y0], cls[y - y0]
        x = 0
        while x < w:
            if not row[column[x]]:
                out[x, 0], out[x, 1], out[x, 2] = rgb[0, 0], rgb[0, 1], rgb[0, 2]
                x += 1
                continue
            start = x
            while x < w and row[column[x]]:
                x += 1
            n = x - start
            for i in range(n):
                inv = 1.0 / max(gy + coef[1] * (start + x0 + i + 0.5), 0.05)
                er[i] = frame[y, start + x0 + i, 0] * inv
                eg[i] = frame[y, start + x0 + i, 1] * inv
                eb[i] = frame[y, start + x0 + i, 2] * inv
                best[i], arg[i] = np.inf, 0
            for k in range(rgb.shape[0]):
                nk, r, g, b = norm2[k], rgb[k, 0], rgb[k, 1], rgb[k, 2]
                for i in range(n):
                    s = nk - 2.0 * (er[i] * r + eg[i] * g + eb[i] * b)
                    nearer = s < best[i]
                    best[i] = s if nearer else best[i]
                    arg[i] = k if nearer else arg[i]
            for i in range(n):
                out[start + i, 0], out[start + i, 1] = er[i], eg[i]
                out[start + i, 2], got[start + i] = eb[i], arg[i]
                counts[arg[i]] += 1
    return even, cls, counts


_SQUARE5 = np.ones((5, 5), np.uint8)


def _dark_cells_explained(grid: Grid, discs: np.ndarray, fallback: np.ndarray, ring: int):
    """The grid pass's discs and fallbacks once the dark samples are accounted for: a
    region's dark cells all within reach of its markers are their rings and wheels (a
    course robot); any other dark cell may be an obstacle, and sends its region to the
    general path (:func:`_dark_fallback`; twin :func:`vision.reference.dark_fallback`)."""
    fallback = _dark_fallback(grid.cell_class, grid.labels, ring, discs, fallback, SCALE)
    keep = ~fallback[discs[:, 0].astype(np.int64)] if len(discs) else np.zeros(0, bool)
    return discs[keep], fallback


@njit(cache=True, nogil=True)
def _dark_fallback(cell_class, labels, ring, discs, fallback, step):  # pragma: no cover
    """``fallback``, and every region that has a dark cell (class ``ring``) farther than
    :data:`_WHEEL_REACH` from each of its markers (``discs`` rows whose marker flag is
    set; cells at their centres, ``step`` px a cell)."""
    out = fallback.copy()
    half = step // 2
    reach2 = _WHEEL_REACH * _WHEEL_REACH
    for i in range(cell_class.shape[0]):
        for j in range(cell_class.shape[1]):
            if cell_class[i, j] != ring:
                continue
            k = labels[i, j]
            if out[k]:
                continue
            x, y = j * step + half + 0.5, i * step + half + 0.5
            near = False
            for m in range(len(discs)):
                if discs[m, 0] == k and discs[m, 5] != 0:
                    dx, dy = x - discs[m, 2], y - discs[m, 3]
                    if dx * dx + dy * dy < reach2:
                        near = True
                        break
            if not near:
                out[k] = True
    return out


def _lone_dark_discs(
    frame, coef, classes, grid: Grid, first, discs, fallback, ring: int, resid: float
):
    """Regions with dark cells and no marker (a black obstacle on its own) fitted whole
    after all, dark samples included, instead of on the general path. ``first``: the
    whole-disc pass without the dark samples (its rows and fallbacks), whose fits of the
    other colours stand: only the dark colour is fitted here."""
    rows0, failed = first
    # (a region sent on for its dark cells has no rows left in ``discs``, markers or not)
    lone = [
        k for k in np.flatnonzero(grid.count[:, ring] > 0).tolist() if fallback[k] and not failed[k]
    ]
    if not lone:
        return discs, fallback
    count = np.zeros_like(grid.count)
    count[lone, ring] = grid.count[lone, ring]
    dark, again = whole_discs(
        frame, coef, classes.rgb64, count, grid.mean, grid.box, SCALE,
        _MIN_RADIUS, _RING_BODY, classes.surfaces, resid,
    )  # fmt: skip
    fallback = fallback.copy()
    fallback[lone] = again[lone]
    keep = [k for k in lone if not again[k]]
    if not keep:
        return discs, fallback
    rows = np.vstack([rows0, dark])
    kept = np.zeros(len(fallback), bool)
    kept[keep] = True  # (a mask, not np.isin: a tenth of a millisecond on a few rows)
    rows = rows[kept[rows[:, 0].astype(np.int64)]]
    rows = rows[np.lexsort((rows[:, 1], rows[:, 0]))]  # by region, then colour
    return np.vstack([discs, rows]), fallback


#: a dark disc centred this near a marker is its ring, px; a small one (radius under
#: _WHEEL_RADIUS) this near, a wheel beside it
_RING_REACH, _WHEEL_REACH, _WHEEL_RADIUS = RING_REACH, 56.0, 9.0


def _without_robot_parts(
    found: list[_Disc], ring_class: int, names: list[str], size: tuple[int, int]
) -> list[_Disc]:
    """Drop the dark circles that are parts of a course robot, not obstacles: the rings
    round its markers (centred on a marker), its wheels (small, beside a marker), and the
    pieces of a ring or wheel cut by the image's edge (a circle fitted to them reaches past
    the edge, or is centred outside the image)."""
    if ring_class < 0:
        return found
    w, h = size
    dark = names[ring_class]
    markers = [d for d in found if d.kind != "obstacle"]
    if not markers:
        return found

    def part(d: _Disc) -> bool:
        if d.kind != "obstacle" or d.colour != dark:
            return False
        near = min(math.hypot(d.x - m.x, d.y - m.y) for m in markers)
        outside = not (0 <= d.x <= w and 0 <= d.y <= h)
        at_edge = min(d.x - d.r, d.y - d.r, w - d.x - d.r, h - d.y - d.r) < 1.0
        return (
            near < _RING_REACH
            or (near < _WHEEL_REACH and (d.r < _WHEEL_RADIUS or at_edge))
            or (outside and near < d.r + _WHEEL_REACH)
        )

    return [d for d in found if not part(d)]


def _dedupe(found: list[_Disc]) -> list[_Disc]:
    """Drop a circle nearly concentric with a larger one of the same kind and colour (the
    same disc seen twice: split by the beam or an occluder, or by two overlapping boxes),
    and one that larger ones of its kind and colour cover almost wholly (a chain of
    overlapping discs fitted with one circle too many, where two of them meet)."""
    groups: dict[tuple[str, str], int] = {}
    circles = np.array(
        [(d.x, d.y, d.r, groups.setdefault((d.kind, d.colour), len(groups))) for d in found],
        dtype=float,
    ).reshape(-1, 4)
    return [found[i] for i in _kept(circles, _PROBE).tolist()]


@njit(cache=True, nogil=True)
def _kept(circles, probe):  # pragma: no cover - compiled
    """The indices of the circles (rows ``x, y, r, group``) :func:`_dedupe` keeps, largest
    first (ties in order): each against the larger ones of its group it overlaps (twin:
    :func:`vision.reference.dedupe`)."""
    order = np.argsort(-circles[:, 2], kind="mergesort")
    kept = np.empty(len(order), np.int64)
    m = 0
    same = np.empty(len(order), np.int64)
    for i in order:
        x, y, r, g = circles[i, 0], circles[i, 1], circles[i, 2], circles[i, 3]
        n = 0
        concentric = False
        for t in range(m):
            k = kept[t]
            if circles[k, 3] != g:
                continue
            gap = math.hypot(x - circles[k, 0], y - circles[k, 1])
            if gap < r + circles[k, 2]:  # only overlapping ones count
                same[n] = k
                n += 1
                concentric |= gap < 0.6 * circles[k, 2]
        if concentric:
            continue
        if n:
            inside = 0
            for p in range(len(probe)):
                px, py = x + probe[p, 0] * r, y + probe[p, 1] * r
                for t in range(n):
                    k = same[t]
                    if math.hypot(px - circles[k, 0], py - circles[k, 1]) < circles[k, 2]:
                        inside += 1
                        break
            if inside / len(probe) > _COVERED:
                continue
        kept[m] = i
        m += 1
    return kept[:m]


_COVERED = 0.9  # the share of a circle that others covering it make it a duplicate
#: where a circle is probed for cover: 16 points on each of 3 circles, and the centre
_PROBE = np.array(
    [
        (f * math.cos(2 * math.pi * i / 16), f * math.sin(2 * math.pi * i / 16))
        for f in (0.3, 0.6, 0.9)
        for i in range(16)
    ]
    + [(0.0, 0.0)]
)


# --- stage 4: poses -----------------------------------------------------------------------


def _pose(
    objects: list[SceneObject], side: str, layout: MarkerLayout
) -> tuple[np.ndarray | None, str]:
    fronts = [o.centroid for o in objects if o.kind == f"{side}_front"]
    rears = [o.centroid for o in objects if o.kind == f"{side}_rear"]
    who = "own robot" if side == "own" else "enemy robot"
    if not fronts and not rears:
        return None, f"{who}: no marker seen"
    if not fronts or not rears:
        return None, f"{who}: {'front' if not fronts else 'rear'} marker not seen"
    span = layout.span
    front, rear = min(
        ((a, b) for a in fronts for b in rears),
        key=lambda ab: abs(math.dist(ab[0], ab[1]) - span),
    )
    return _axle_pose(front, rear, layout, who)


def _axle_pose(
    front: tuple[float, float], rear: tuple[float, float], layout: MarkerLayout, who: str
) -> tuple[np.ndarray | None, str]:
    """The pose of the robot whose markers are ``front`` and ``rear``
    (:meth:`MarkerLayout.pose`); ``None`` when they are not the layout's span apart
    (within 25 %)."""
    span = layout.span
    d = math.dist(front, rear)
    if abs(d - span) > 0.25 * span:
        return None, f"{who}: its markers are {d:.1f} px apart, expected {span:.4g}"
    return layout.pose(front, rear), ""
