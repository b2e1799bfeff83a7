"""A planning problem and a planner's answer: the two values every planner shares."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from arena_planners.core.defaults import IMAGE_RECT

STATUSES = ("exact", "approximate", "failed", "timeout")
#: the largest seed: OMPL's generator is seeded with ``seed + 1`` as a 32-bit integer
MAX_SEED = 2**32 - 2


@dataclass(frozen=True, eq=False)
class Problem:
    """Go from ``start`` to ``goal`` among disc ``obstacles`` without leaving ``bounds``.

    ``start``/``goal`` are ``(x, y)``, or ``(x, y, theta)`` for planners in SE(2) (the
    others ignore theta); ``obstacles`` an ``(N, 3)`` array of ``x, y, r`` as vision
    extracts them; ``bounds`` ``(xmin, ymin, xmax, ymax)``. The robot is a disc of
    ``robot_radius`` (obstacles and bounds are inflated by it); ``footprint`` optionally
    gives the real rectangle ``(length, width)`` about the pose point, or ``(length, width,
    offset)`` with its centre ``offset`` px ahead of it (negative: behind; a robot turning
    about an axle at its front), which SE(2) planners check instead. ``time_limit`` is in
    seconds, ``seed`` drives every random choice.
    """

    start: np.ndarray
    goal: np.ndarray
    obstacles: np.ndarray
    bounds: tuple[float, float, float, float] = IMAGE_RECT
    robot_radius: float = 0.0
    time_limit: float = 1.0
    seed: int = 0
    footprint: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        obstacles = _floats("obstacles", self.obstacles, "an (N, 3) array of x, y, r")
        if obstacles.size == 0:
            obstacles = obstacles.reshape(0, 3)
        if obstacles.ndim != 2 or obstacles.shape[1] != 3 or not np.all(np.isfinite(obstacles)):
            raise ValueError(
                f"obstacles: expected a finite (N, 3) array of x, y, r, got shape {obstacles.shape}"
            )
        if np.any(obstacles[:, 2] < 0):
            raise ValueError(f"obstacles: radii must be >= 0, got {obstacles[:, 2].tolist()}")
        object.__setattr__(self, "obstacles", obstacles)
        bounds = _floats("bounds", self.bounds, "(xmin, ymin, xmax, ymax)")
        if bounds.shape != (4,) or not np.all(np.isfinite(bounds)):
            raise ValueError(
                f"bounds: expected finite (xmin, ymin, xmax, ymax), got {bounds.tolist()}"
            )
        bounds = tuple(float(b) for b in bounds)
        if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
            raise ValueError(f"bounds: need xmin < xmax and ymin < ymax, got {bounds}")
        object.__setattr__(self, "bounds", bounds)
        r = _number("robot_radius", self.robot_radius, "a finite number >= 0", lo=0.0)
        object.__setattr__(self, "robot_radius", r)
        t = _number("time_limit", self.time_limit, "a finite number of seconds > 0", lo=0.0)
        if t <= 0:
            raise ValueError(f"time_limit must be a finite number of seconds > 0, got {t!r}")
        object.__setattr__(self, "time_limit", t)
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise ValueError(f"seed must be an integer in [0, {MAX_SEED}], got {seed!r}")
        if not 0 <= seed <= MAX_SEED:  # OMPL's generator takes a 32-bit seed (seed + 1)
            raise ValueError(f"seed must be an integer in [0, {MAX_SEED}], got {seed!r}")
        object.__setattr__(self, "seed", int(seed))
        if self.footprint is not None:
            fp = _floats("footprint", self.footprint, "(length, width[, offset])")
            if fp.shape not in ((2,), (3,)) or not np.all(np.isfinite(fp)) or fp[:2].min() <= 0:
                raise ValueError(
                    "footprint: expected finite (length, width) > 0, optionally with the "
                    f"rectangle's centre offset ahead of the pose point, got {fp.tolist()}"
                )
            object.__setattr__(self, "footprint", tuple(float(v) for v in fp))
        xmin, ymin, xmax, ymax = self.cspace_bounds
        if xmin > xmax or ymin > ymax:
            raise ValueError(f"robot_radius {r:g} does not fit inside bounds {bounds}")
        for name in ("start", "goal"):
            p = _floats(name, getattr(self, name), "(x, y) or (x, y, theta)")
            if p.shape not in ((2,), (3,)) or not np.all(np.isfinite(p)):
                raise ValueError(
                    f"{name}: expected finite (x, y) or (x, y, theta), got {p.tolist()}"
                )
            object.__setattr__(self, name, p)
            if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
                raise ValueError(
                    f"{name} ({p[0]:g}, {p[1]:g}) is out of bounds: a disc robot of "
                    f"robot_radius {r:g} needs x in [{xmin:g}, {xmax:g}] and y in "
                    f"[{ymin:g}, {ymax:g}]"
                )
            d = np.hypot(obstacles[:, 0] - p[0], obstacles[:, 1] - p[1]) - obstacles[:, 2] - r
            if len(d) and d.min() < -1e-9:
                i = int(np.argmin(d))
                raise ValueError(
                    f"{name} ({p[0]:g}, {p[1]:g}) is in collision with obstacle "
                    f"{i} {obstacles[i].tolist()} for robot_radius {r:g}"
                )

    @property
    def cspace_bounds(self) -> tuple[float, float, float, float]:
        """Where the disc robot's centre may go: ``bounds`` shrunk by ``robot_radius``."""
        r = self.robot_radius
        xmin, ymin, xmax, ymax = self.bounds
        return xmin + r, ymin + r, xmax - r, ymax - r

    def replace(self, **changes) -> Problem:
        """A copy with some fields changed (validated again)."""
        fields = {
            k: getattr(self, k)
            for k in (
                "start",
                "goal",
                "obstacles",
                "bounds",
                "robot_radius",
                "time_limit",
                "seed",
                "footprint",
            )
        }
        fields.update(changes)
        return Problem(**fields)


@dataclass(frozen=True, eq=False)
class Plan:
    """A planner's answer.

    ``path`` is ``(K, 2)`` (``(K, 3)`` with heading for SE(2) planners) from start to goal,
    empty when nothing was found; ``length`` its length (``inf`` when unsolved); ``time`` the
    wall-clock seconds of the ``plan`` call; ``status`` one of :data:`STATUSES` with a
    ``reason``; ``collision_checks`` the state and motion checks it made (machine-independent);
    ``overhead_s`` the seconds of the call that were process overhead, not planning (left out
    of ``time``); ``stats`` the planner's own extra counts (``iterations``, ``nodes``, ...);
    ``trajectory``, for planners that time the path (``trajopt-unicycle``), ``(K, 4)`` rows of
    ``x, y, theta, t``. ``raw_path``/``raw_length``: for a simplified path, the planner's own
    before simplification (``None`` otherwise), as OMPL's Benchmark records both.
    """

    solved: bool
    path: np.ndarray
    length: float
    time: float
    status: str
    reason: str = ""
    stats: dict = field(default_factory=dict)
    planner: str = ""
    trajectory: np.ndarray | None = None
    collision_checks: int = 0
    overhead_s: float = 0.0
    raw_path: np.ndarray | None = None
    raw_length: float | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")


def _floats(name: str, value, expected: str) -> np.ndarray:
    """``value`` as a float array, or an error naming the field."""
    if isinstance(value, str | bytes | dict):
        raise ValueError(f"{name}: expected {expected}, got {value!r}")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected {expected}, got {value!r}") from None


def _number(name: str, value, expected: str, lo: float) -> float:
    """A finite real number >= ``lo`` (not a bool), or an error naming the field."""
    ok = (
        isinstance(value, int | float | np.integer | np.floating)
        and not isinstance(value, bool | np.bool_)
        and math.isfinite(value)
        and value >= lo
    )
    if not ok:
        raise ValueError(f"{name} must be {expected}, got {value!r}")
    return float(value)


def path_length(path: np.ndarray) -> float:
    """Sum of the straight segments' lengths of a ``(K, 2+)`` path."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0 if len(path) == 1 else math.inf
    return float(np.sum(np.hypot(*np.diff(path[:, :2], axis=0).T)))
