"""The game: world, rules, camera rendering, scenarios and the command line.

``arena`` is the root package: it wires ``vision``, ``planners`` and ``control`` together;
none of them imports it.
"""

from arena import scenarios
from arena.render import Camera, render
from arena.robot import TEAMS, Command, RobotSpec
from arena.scenario import Scenario, ScenarioError
from arena.world import Event, Outcome, World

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
    "scenarios",
]
