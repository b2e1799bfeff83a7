"""A scenario: the obstacles and the robots' start poses, loaded from and saved to TOML."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomli_w

from arena_planners.arena.game.footprint import FootprintCollider, footprint_inside
from arena_planners.arena.game.robot import TEAMS, RobotSpec
from arena_planners.core.defaults import IMAGE_SIZE
from arena_planners.vision.palette import Palette

#: px: the largest image side a scenario may ask for (a frame is drawn at that size)
MAX_SIZE = 4096


class ScenarioError(ValueError):
    """A scenario file or value that is malformed or physically impossible."""


@dataclass(frozen=True, eq=False)
class Scenario:
    """Obstacles as an ``(N, 3)`` array of ``x, y, r`` (px) with one colour name each, and the
    start pose ``[x, y, theta]`` of robots ``"A"`` and ``"B"``.

    Construction validates against ``RobotSpec()``; call :meth:`validate` for another spec.
    """

    obstacles: np.ndarray
    colours: tuple[str, ...]
    starts: dict[str, np.ndarray]
    size: tuple[int, int] = IMAGE_SIZE
    name: str = "scenario"
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        obstacles = np.asarray(self.obstacles, dtype=float)
        if obstacles.size == 0:
            obstacles = obstacles.reshape(0, 3)
        if obstacles.ndim != 2 or obstacles.shape[1] != 3:
            raise ScenarioError(
                f"obstacles: expected an (N, 3) array of x, y, r, got shape {obstacles.shape}"
            )
        object.__setattr__(self, "obstacles", obstacles)
        object.__setattr__(self, "colours", tuple(self.colours))
        starts = {}
        for team in TEAMS:
            if team not in self.starts:
                raise ScenarioError(f"starts: missing robot {team!r} (need {list(TEAMS)})")
            pose = np.asarray(self.starts[team], dtype=float)
            if pose.shape != (3,) or not np.all(np.isfinite(pose)):
                raise ScenarioError(f"starts.{team}: expected [x, y, theta], got {pose.tolist()}")
            starts[team] = pose
        extra = set(self.starts) - set(TEAMS)
        if extra:
            raise ScenarioError(f"starts: unknown robots {sorted(extra)}; allowed {list(TEAMS)}")
        object.__setattr__(self, "starts", starts)
        object.__setattr__(self, "size", (int(self.size[0]), int(self.size[1])))
        self.validate(RobotSpec())

    def validate(self, spec: RobotSpec | dict[str, RobotSpec]) -> None:
        """Raise :class:`ScenarioError` naming the field if this scenario is impossible."""
        specs = spec if isinstance(spec, dict) else {t: spec for t in TEAMS}
        w, h = self.size
        if len(self.colours) != len(self.obstacles):
            raise ScenarioError(
                f"colours: {len(self.colours)} names for {len(self.obstacles)} obstacles"
            )
        known = Palette().obstacles
        for i, ((x, y, r), colour) in enumerate(zip(self.obstacles, self.colours, strict=True)):
            if not np.all(np.isfinite([x, y, r])) or r <= 0:
                raise ScenarioError(f"obstacles[{i}]: needs finite x, y and r > 0, got {[x, y, r]}")
            if x - r < 0 or y - r < 0 or x + r > w or y + r > h:
                raise ScenarioError(
                    f"obstacles[{i}]: disc ({x:g}, {y:g}, r={r:g}) is not inside the {w}x{h} image"
                )
            if colour not in known:
                raise ScenarioError(
                    f"obstacles[{i}].colour: unknown {colour!r}; allowed {sorted(known)}"
                )
        for team in TEAMS:
            spec = specs[team]
            if not footprint_inside(
                self.starts[team], spec.length, spec.width, self.size, spec.axle_offset
            ):
                raise ScenarioError(f"starts.{team}: footprint leaves the {w}x{h} image")
        collider = FootprintCollider(
            self.obstacles, {t: s.footprint_dims for t, s in specs.items()}
        )
        for team in TEAMS:
            d, i = collider.obstacle_distance(team, self.starts[team])
            if d <= 0.0:
                raise ScenarioError(f"starts.{team}: footprint overlaps obstacles[{i}]")
        if collider.robots_distance(self.starts) <= 0.0:
            a, b = TEAMS
            raise ScenarioError(
                f"starts.{a} and starts.{b}: the robots' footprints overlap "
                f"(poses {_pose_text(self.starts[a])} and {_pose_text(self.starts[b])})"
            )

    # --- TOML -------------------------------------------------------------------------

    def to_dict(self) -> dict:
        """A plain dict in the TOML file's layout."""
        out: dict = {"name": self.name, "size": list(self.size)}
        out["robots"] = {t: {"pose": [float(v) for v in self.starts[t]]} for t in TEAMS}
        out["obstacles"] = [
            {"x": float(x), "y": float(y), "r": float(r), "colour": c}
            for (x, y, r), c in zip(self.obstacles, self.colours, strict=True)
        ]
        if self.meta:
            out["meta"] = self.meta
        return out

    def save(self, path: str | Path) -> None:
        """Write this scenario as TOML."""
        Path(path).write_text(tomli_w.dumps(self.to_dict()))

    @classmethod
    def from_dict(cls, data: dict, source: str = "scenario") -> Scenario:
        """Build a scenario from the TOML layout; errors name ``source`` and the key."""
        allowed = {"name", "size", "robots", "obstacles", "meta"}
        unknown = set(data) - allowed
        if unknown:
            raise ScenarioError(
                f"{source}: unknown keys {sorted(unknown)}; allowed {sorted(allowed)}"
            )
        robots = data.get("robots")
        if not isinstance(robots, dict):
            raise ScenarioError(f"{source}: missing table [robots.A] / [robots.B] with pose")
        missing = [t for t in TEAMS if t not in robots]
        if missing:
            raise ScenarioError(
                f"{source}: robots: missing {', '.join(f'[robots.{t}]' for t in missing)} "
                f"(need {list(TEAMS)}, each with a pose)"
            )
        starts = {}
        for team, table in robots.items():
            if not isinstance(table, dict) or "pose" not in table:
                raise ScenarioError(f"{source}: robots.{team}.pose is missing")
            if set(table) != {"pose"}:
                raise ScenarioError(
                    f"{source}: robots.{team}: unknown keys "
                    f"{sorted(set(table) - {'pose'})}; allowed ['pose']"
                )
            starts[team] = _numbers(table["pose"], 3, f"{source}: robots.{team}.pose")
        rows, colours = [], []
        obstacles = data.get("obstacles", [])
        if not isinstance(obstacles, list):
            raise ScenarioError(f"{source}: obstacles must be an array of tables [[obstacles]]")
        for i, ob in enumerate(obstacles):
            where = f"{source}: obstacles[{i}]"
            if not isinstance(ob, dict):
                raise ScenarioError(f"{where} must be a table with x, y, r, colour")
            missing = {"x", "y", "r"} - set(ob)
            if missing:
                raise ScenarioError(f"{where} is missing {sorted(missing)}")
            rows.append(_numbers([ob["x"], ob["y"], ob["r"]], 3, where))
            colours.append(str(ob.get("colour", "black")))
        size = _numbers(data.get("size", list(IMAGE_SIZE)), 2, f"{source}: size")
        w, h = size
        if not (w == int(w) and h == int(h) and 1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
            raise ScenarioError(
                f"{source}: size must be two whole numbers of pixels from 1 to {MAX_SIZE} "
                f"(the course's camera: {list(IMAGE_SIZE)}), got {[w, h]}"
            )
        meta = data.get("meta", {})
        if not isinstance(meta, dict):
            raise ScenarioError(
                f"{source}: meta must be a table of notes ([meta]), got {type(meta).__name__}"
            )
        try:
            return cls(
                np.array(rows, dtype=float).reshape(-1, 3),
                tuple(colours),
                starts,
                size=(int(size[0]), int(size[1])),
                name=str(data.get("name", source)),
                meta=dict(meta),
            )
        except ScenarioError as e:
            raise ScenarioError(f"{source}: {e}") from None

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read a scenario from a TOML file."""
        path = Path(path)
        if not path.is_file():
            raise ScenarioError(f"{path}: no such scenario file")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as e:
            raise ScenarioError(f"{path}: not valid TOML: {e}") from None
        except UnicodeDecodeError as e:
            raise ScenarioError(f"{path}: not a UTF-8 text file (TOML is UTF-8): {e}") from None
        return cls.from_dict(data, source=str(path))


def _numbers(value: object, n: int, where: str) -> list[float]:
    if (
        not isinstance(value, list)
        or len(value) != n
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
    ):
        raise ScenarioError(f"{where}: expected {n} numbers, got {value!r}")
    return [float(v) for v in value]


def _pose_text(pose) -> str:
    """``(x, y, theta)`` as a message shows it."""
    return "(" + ", ".join(f"{float(v):g}" for v in pose) + ")"
