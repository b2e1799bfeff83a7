"""A planning problem and a planner's answer: the two values every planner shares."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

STATUSES = ("exact", "approximate", "failed", "timeout")


@dataclass(frozen=True, eq=False)
class Problem:
    """Go from ``start`` to ``goal`` among disc ``obstacles`` without leaving ``bounds``.

    ``start``/``goal`` are ``(x, y)``, or ``(x, y, theta)`` for planners in SE(2) (the
    others ignore theta); ``obstacles`` an ``(N, 3)`` array of ``x, y, r`` as vision
    extracts them; ``bounds`` ``(xmin, ymin, xmax, ymax)``. The robot is a disc of
    ``robot_radius`` (obstacles and bounds are inflated by it); ``footprint`` optionally
    gives the real rectangle ``(length, width)`` about the pose point, which SE(2) planners
    check instead. ``time_limit`` is in seconds, ``seed`` drives every random choice.
    """

    start: np.ndarray
    goal: np.ndarray
    obstacles: np.ndarray
    bounds: tuple[float, float, float, float] = (0.0, 0.0, 640.0, 480.0)
    robot_radius: float = 0.0
    time_limit: float = 1.0
    seed: int = 0
    footprint: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        obstacles = np.asarray(self.obstacles, dtype=float)
        if obstacles.size == 0:
            obstacles = obstacles.reshape(0, 3)
        if obstacles.ndim != 2 or obstacles.shape[1] != 3 or not np.all(np.isfinite(obstacles)):
            raise ValueError(
                f"obstacles: expected a finite (N, 3) array of x, y, r, got shape {obstacles.shape}"
            )
        if np.any(obstacles[:, 2] < 0):
            raise ValueError(f"obstacles: radii must be >= 0, got {obstacles[:, 2].tolist()}")
        object.__setattr__(self, "obstacles", obstacles)
        if len(self.bounds) != 4:
            raise ValueError(f"bounds: expected (xmin, ymin, xmax, ymax), got {self.bounds!r}")
        bounds = tuple(float(b) for b in self.bounds)
        if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
            raise ValueError(f"bounds: need xmin < xmax and ymin < ymax, got {bounds}")
        object.__setattr__(self, "bounds", bounds)
        r = self.robot_radius
        if not (isinstance(r, int | float) and math.isfinite(r) and r >= 0):
            raise ValueError(f"robot_radius must be a number >= 0, got {r!r}")
        object.__setattr__(self, "robot_radius", float(r))
        if not (math.isfinite(self.time_limit) and self.time_limit > 0):
            raise ValueError(f"time_limit must be > 0 seconds, got {self.time_limit!r}")
        if not isinstance(self.seed, int | np.integer) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.footprint is not None:
            fp = tuple(float(v) for v in self.footprint)
            if len(fp) != 2 or min(fp) <= 0:
                raise ValueError(f"footprint: expected (length, width) > 0, got {self.footprint}")
            object.__setattr__(self, "footprint", fp)
        xmin, ymin, xmax, ymax = self.cspace_bounds
        if xmin > xmax or ymin > ymax:
            raise ValueError(f"robot_radius {r} does not fit inside bounds {bounds}")
        for name in ("start", "goal"):
            p = np.asarray(getattr(self, name), dtype=float)
            if p.shape not in ((2,), (3,)) or not np.all(np.isfinite(p)):
                raise ValueError(
                    f"{name}: expected finite (x, y) or (x, y, theta), got "
                    f"{np.asarray(getattr(self, name)).tolist()}"
                )
            object.__setattr__(self, name, p)
            if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
                raise ValueError(
                    f"{name} ({p[0]:g}, {p[1]:g}) is out of bounds: a disc robot of radius {r:g} "
                    f"needs x in [{xmin:g}, {xmax:g}] and y in [{ymin:g}, {ymax:g}]"
                )
            d = np.hypot(obstacles[:, 0] - p[0], obstacles[:, 1] - p[1]) - obstacles[:, 2] - r
            if len(d) and d.min() < -1e-9:
                i = int(np.argmin(d))
                raise ValueError(
                    f"{name} ({p[0]:g}, {p[1]:g}) is in collision with obstacle "
                    f"{i} {obstacles[i].tolist()} for robot radius {r:g}"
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
    ``x, y, theta, t``.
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

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")


def path_length(path: np.ndarray) -> float:
    """Sum of the straight segments' lengths of a ``(K, 2+)`` path."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0 if len(path) == 1 else math.inf
    return float(np.sum(np.hypot(*np.diff(path[:, :2], axis=0).T)))
