"""What a config's ``families`` entry may name: a built-in generator
(:mod:`arena.game.scenarios`), a scenario file (``.toml``), a course-style camera frame
(``.png``, perceived by the library's vision into a scenario), or a folder of such files.

A family maps a seed to a scenario. A file is one scenario whatever the seed (the seed
still draws the planners' and the match's randomness); a folder of ``k`` files gives its
``seed mod k``-th (sorted by name), so that ``seeds = k`` visits each once.
"""

from __future__ import annotations

import functools
from pathlib import Path

from arena_planners.arena.game import scenarios
from arena_planners.arena.game.scenario import Scenario, ScenarioError

#: the file kinds a family may be made of
SUFFIXES = (".toml", ".png")


class FamilyError(ValueError):
    """A families entry that names nothing a family can be made of."""


def allowed() -> str:
    """What an entry may be, in words (for error messages)."""
    return (
        f"a built-in family ({', '.join(scenarios.families())}), a scenario file (.toml), "
        "a camera frame (.png) or a folder of them"
    )


def resolve(entry: str, folder: str | Path | None = None) -> str:
    """The family ``entry`` names, as a config stores it: a built-in name as it is, a path
    made absolute (relative paths are from ``folder``, the config's own, else the current
    one). Raises :class:`FamilyError` naming the entry and what is allowed."""
    if not isinstance(entry, str) or not entry:
        raise FamilyError(f"family {entry!r} is not a name; allowed: {allowed()}")
    if entry in scenarios.families():
        return entry
    try:
        path = Path(entry).expanduser()
        if not path.is_absolute():
            path = Path(folder or ".") / path
        path = path.resolve()
        is_file, is_dir = path.is_file(), path.is_dir()
    except (ValueError, OSError, RuntimeError) as e:  # a null byte, too long, ~nobody
        raise FamilyError(
            f"family {entry!r} is not a usable path ({e}); allowed: {allowed()}"
        ) from None
    if is_file:
        if path.suffix.lower() not in SUFFIXES:
            raise FamilyError(
                f"family {entry!r}: {path.name} is neither a scenario file (.toml) nor a "
                f"camera frame (.png); allowed: {allowed()}"
            )
        return str(path)
    if is_dir:
        if not members(str(path)):
            raise FamilyError(
                f"family {entry!r}: the folder {path} holds no scenario file (.toml) or "
                "camera frame (.png)"
            )
        return str(path)
    raise FamilyError(
        f"unknown family {entry!r}; allowed: {allowed()} (there is no file or folder {path})"
    )


def label(family: str) -> str:
    """A family as a report names it: a built-in name, or the file or folder's name."""
    return family if family in scenarios.families() else Path(family).name


def members(folder: str) -> list[Path]:
    """The scenario files and frames of a folder family, sorted by name."""
    return sorted(p for p in Path(folder).iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES)


def scenario(family: str, seed: int) -> Scenario:
    """The scenario of a (resolved) family for ``seed``."""
    if family in scenarios.families():
        return scenarios.generate(family, seed)
    path = Path(family)
    if path.is_dir():
        files = members(family)
        if not files:
            raise FamilyError(f"family {family!r}: the folder holds no scenario or frame")
        path = files[int(seed) % len(files)]
    return _load(str(path), path.stat().st_mtime_ns)


@functools.lru_cache(maxsize=256)
def _load(path: str, mtime: int) -> Scenario:
    """A scenario file or a frame, read once per process while it is unchanged."""
    if path.lower().endswith(".png"):
        return from_frame(path)
    if path.lower().endswith(".toml"):
        return Scenario.load(path)
    raise FamilyError(f"{path}: neither a scenario file (.toml) nor a camera frame (.png)")


def from_frame(path: str | Path) -> Scenario:
    """The scenario a course-style camera frame shows, as the library's vision perceives
    it from robot A's side: its obstacle circles and colours, and both robots' poses."""
    from arena_planners import vision
    from arena_planners.arena.game.render import load_png

    path = Path(path)
    frame = load_png(str(path))
    scene = vision.perceive(frame, team="A")
    missing = [
        f"robot {team} ({why or 'not seen'})"
        for team, pose, why in (
            ("A", scene.self_pose, scene.self_reason),
            ("B", scene.enemy_pose, scene.enemy_reason),
        )
        if pose is None
    ]
    if missing:
        raise FamilyError(f"{path}: vision cannot see {' and '.join(missing)} in the frame")
    colours = [o.colour for o in scene.objects if o.kind == "obstacle"]
    if len(colours) != len(scene.obstacles):
        colours = ["black"] * len(scene.obstacles)
    h, w = frame.shape[:2]
    try:
        return Scenario(
            scene.obstacles,
            tuple(colours),
            {"A": scene.self_pose, "B": scene.enemy_pose},
            size=(w, h),
            name=path.stem,
            meta={"family": str(path), "frame": str(path)},
        )
    except ScenarioError as e:
        raise FamilyError(f"{path}: the perceived scene is not a valid scenario: {e}") from None
