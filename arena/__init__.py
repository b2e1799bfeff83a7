"""The game: world, rules, camera rendering, scenarios and the command line.

``arena`` is the root package: it wires ``vision``, ``planners`` and ``control`` together;
none of them imports it.
"""

from arena.game import course_frame, scenarios
from arena.game.render import Camera, render
from arena.game.robot import TEAMS, Command, RobotSpec
from arena.game.scenario import Scenario, ScenarioError
from arena.game.world import Event, Outcome, World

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
