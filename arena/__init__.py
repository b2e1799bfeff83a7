"""The game: world, rules, camera rendering, scenarios; the agents that play it; the
comparison harness and the command line.

``arena`` is the root package: it wires ``vision``, ``planners`` and ``control`` together;
none of them imports it. Its names load on first use, so that importing one light module
of it (the results store, a value type) does not load the game's compiled kernels.
"""

import importlib
import sys

from arena_planners.core import kernel_cache as _kernel_cache

# numba's cache does not see a change in a kernel's callees in other files: drop this
# package's cached kernels whenever any of its sources changed
_kernel_cache.refresh(sys.modules[__name__])

#: each re-exported name and the module it lives in
_HOMES = {
    "TEAMS": "arena_planners.arena.game.robot",
    "Command": "arena_planners.arena.game.robot",
    "RobotSpec": "arena_planners.arena.game.robot",
    "Event": "arena_planners.arena.game.world",
    "Outcome": "arena_planners.arena.game.world",
    "World": "arena_planners.arena.game.world",
    "Scenario": "arena_planners.arena.game.scenario",
    "ScenarioError": "arena_planners.arena.game.scenario",
    "render": "arena_planners.arena.game.render",
    "Camera": "arena_planners.arena.game.render",
    "course_frame": None,
    "scenarios": None,
}

__all__ = list(_HOMES)


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    home = _HOMES[name]
    if home is None:  # a module of the game
        value = importlib.import_module(f"arena_planners.arena.game.{name}")
    else:
        value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
