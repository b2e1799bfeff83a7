"""The game: world, rules, camera rendering, scenarios and the command line.

``arena`` is the root package: it wires ``vision``, ``planners`` and ``control`` together;
none of them imports it.
"""

import sys

from arena_planners.arena.game import course_frame, scenarios
from arena_planners.arena.game.render import Camera, render
from arena_planners.arena.game.robot import TEAMS, Command, RobotSpec
from arena_planners.arena.game.scenario import Scenario, ScenarioError
from arena_planners.arena.game.world import Event, Outcome, World
from arena_planners.core import kernel_cache as _kernel_cache

# numba's cache does not see a change in a kernel's callees in other files: drop this
# package's cached kernels whenever any of its sources changed
_kernel_cache.refresh(sys.modules[__name__])

__all__ = [
    "TEAMS",
    "Command",
    "Event",
    "Outcome",
    "RobotSpec",
    "Scenario",
    "ScenarioError",
    "World",
    "render",
    "Camera",
    "course_frame",
    "scenarios",
]
