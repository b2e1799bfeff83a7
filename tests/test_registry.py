"""core.Registry, and a user's own components treated as the built-in ones are."""

import numpy as np
import pytest

from arena_planners import control
from arena_planners.arena import Scenario
from arena_planners.arena.agents import tactics
from arena_planners.arena.match import MatchSpec, Team, play
from arena_planners.core import Registry


class Thing:
    def __init__(self, size: int = 1, colour: str = "red"):
        self.size, self.colour = size, colour


def test_make_checks_names_and_parameters_and_injects_only_what_is_asked_for():
    reg = Registry("thing", reserved="+")
    reg.register("box", Thing)
    assert reg.available() == ["box"] and "box" in reg
    assert reg.parameters("box") == {"size": 1, "colour": "red"}
    made = reg.make("box", {"size": 3}, offered={"colour": "blue", "weight": 9})
    assert (made.size, made.colour, made.name) == (3, "blue", "box")
    chosen = reg.make("box", {"colour": "green"}, offered={"colour": "blue"})
    assert chosen.colour == "green"  # what the user set wins over what is offered
    assert reg.make("box", size=5).size == 5
    with pytest.raises(ValueError, match=r"unknown thing 'bag'; available: \['box'\]"):
        reg.make("bag")
    with pytest.raises(ValueError, match=r"unknown parameters \['weight'\].*valid"):
        reg.make("box", weight=2)
    with pytest.raises(ValueError, match="already registered"):
        reg.register("box", Thing)
    with pytest.raises(ValueError, match="without '\\+'"):
        reg.register("a+b", Thing)
    with pytest.raises(TypeError, match="must be callable"):
        reg.register("c", 5)
    reg.unregister("box")
    assert reg.available() == []


class Steady(control.Controller):
    """A user's controller: drives straight at a fixed speed; asks for the wheel base and
    the team's robot radius, and wants to be told the obstacles."""

    accepts_obstacles = True
    seen: list = []

    def __init__(self, wheel_base: float = 0.0, robot_radius: float = 0.0, speed: float = 30.0):
        self.wheel_base, self.robot_radius, self.speed = wheel_base, robot_radius, speed
        Steady.seen.append(("built", wheel_base, robot_radius))

    def reset(self) -> None:
        pass

    def set_obstacles(self, obstacles: np.ndarray) -> None:
        Steady.seen.append(("obstacles", len(obstacles)))

    def command(self, pose, target, dt):
        return self.speed, self.speed


class Patrol(tactics.Tactic):
    """A user's tactic: asks for the laser's offset, goes to a fixed point."""

    def __init__(self, laser_offset: float = 0.0):
        self.laser_offset = laser_offset

    def decide(self, obs):
        return tactics.Decision(np.array([300.0, 240.0, 0.0]), note=f"laser {self.laser_offset}")


@pytest.fixture
def users_parts():
    control.register("steady", Steady, overwrite=True)
    tactics.register("patrol", Patrol, overwrite=True)
    Steady.seen = []
    yield
    control.CONTROLLERS.unregister("steady")
    tactics.TACTICS.unregister("patrol")


def test_a_users_controller_and_tactic_get_what_they_ask_for(users_parts):
    field = Scenario(
        np.array([[420.0, 120.0, 30.0]]), ("red",), {"A": [150, 240, 0.0], "B": [540, 400, 0]}
    )
    spec = MatchSpec(
        field,
        attacker=Team("patrol", "asia", "steady", "truth", robot_radius=42.0),
        hider=Team("idle", perception="truth"),
        time_limit=0.5,
    )
    result = play(spec)
    assert ("built", 121.0, 42.0) in Steady.seen  # the robot's wheel base, the team's radius
    assert ("obstacles", 1) in Steady.seen  # told what the team sees, as the MPC is
    assert result.notes[0][1:] == ("attacker", "laser 31.0")  # the robot's laser offset
    assert result.trajectories["A"][-1, 0] > 150.0  # and it drove


class _Base:
    def __init__(self, size: int = 1, speed: float = 2.0):
        self.size, self.speed = size, speed


class _Wrap:
    def __init__(self, inner, size: int = 10, gain: float = 0.5):
        self.inner, self.size, self.gain = inner, size, gain


def _chained():
    from arena_planners.core.registry import Registry

    wrappers = Registry("wrapper")
    wrappers.register("wrap", _Wrap)
    things = Registry("thing", wrappers=wrappers)
    things.register("base", _Base)
    return things


def test_a_chain_wraps_its_base_and_each_parameter_goes_to_the_outermost_stage():
    things = _chained()
    params = {"size": 7, "speed": 3.0, "gain": 0.1}
    built = things.make("base+wrap+wrap", params)
    assert params == {"size": 7, "speed": 3.0, "gain": 0.1}  # the caller's mapping unchanged
    assert isinstance(built, _Wrap) and isinstance(built.inner, _Wrap)
    assert (built.size, built.gain) == (7, 0.1)  # the outermost stage that declares them
    assert (built.inner.size, built.inner.gain) == (10, 0.5)  # the inner wrapper's defaults
    assert (built.inner.inner.size, built.inner.inner.speed) == (1, 3.0)  # speed: only base's
    assert built.name == "base+wrap+wrap" and built.inner.inner.name == "base"
    assert things.parameters("base+wrap") == {"size": 10, "speed": 2.0, "gain": 0.5}


def test_a_chain_names_what_is_unknown():
    things = _chained()
    with pytest.raises(ValueError, match=r"unknown wrapper 'warp'; available: \['wrap'\]"):
        things.make("base+warp")
    with pytest.raises(ValueError, match=r"unknown parameters \['colour'\] for thing 'base\+wrap'"):
        things.make("base+wrap", colour=1)
    with pytest.raises(ValueError, match=r"without '\+'"):
        things.register("a+b", _Base)


def test_a_users_own_perception_plays_by_name():
    import dataclasses

    from arena_planners.arena.agents import perception

    class Blind(perception.Truth):
        """The truth, less the enemy: nothing to aim at."""

        def observe(self, robot, world, scene, bounds):
            seen = super().observe(robot, world, scene, bounds)
            return dataclasses.replace(seen, enemy=None, enemy_markers=())

    perception.register("blind", Blind, overwrite=True)
    try:

        def match(seeing):
            attacker = Team(tactic="attack", planner="asia", perception=seeing)
            hider = Team(tactic="idle", perception="truth")
            return play(MatchSpec("course", 1, attacker, hider, time_limit=3.0))

        assert match("truth").outcome == "hit"
        assert match("blind").outcome == "timeout"  # it never saw whom to shoot
        with pytest.raises(ValueError, match=r"perception must be one of \['blind', 'truth'"):
            Team(perception="sonar")
    finally:
        perception.PERCEPTIONS.unregister("blind")
