"""Problem validation and the planner registry."""

import numpy as np
import pytest

from arena_planners import planners
from arena_planners.planners import Plan, Planner, Problem

OBS = [(320.0, 240.0, 35.5)]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"start": (320, 240)}, "start .* in collision with obstacle 0"),
        ({"goal": (330, 250)}, "goal .* in collision"),
        ({"start": (20, 240)}, "start .* out of bounds"),
        ({"goal": (600, 700)}, "goal .* out of bounds"),
        ({"start": (1, 2, 3, 4)}, "start: expected finite"),
        ({"obstacles": [(1, 2)]}, r"obstacles: expected a finite \(N, 3\)"),
        ({"obstacles": [(300, 200, -5)]}, "radii must be >= 0"),
        ({"robot_radius": -1}, "robot_radius"),
        ({"robot_radius": 300}, "does not fit"),
        ({"bounds": (0, 0, -5, 10)}, "bounds"),
        ({"time_limit": 0}, "time_limit"),
        ({"seed": -3}, "seed"),
    ],
)
def test_invalid_problems_are_clear_errors(kwargs, message):
    args = {"start": (60, 240), "goal": (580, 240), "obstacles": OBS, "robot_radius": 40}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        Problem(**args)


def test_problem_defaults_and_replace():
    p = Problem((60, 240), (580, 240), OBS, robot_radius=40)
    assert p.bounds == (0.0, 0.0, 640.0, 480.0) and p.time_limit == 1.0 and p.seed == 0
    assert p.cspace_bounds == (40.0, 40.0, 600.0, 440.0)
    assert p.replace(seed=4).seed == 4
    assert Problem((60, 240), (580, 240), np.zeros((0, 3))).obstacles.shape == (0, 3)


def test_registry_lists_every_required_planner():
    names = set(planners.available())
    required = {
        "asia",
        "asia-segment",
        "asia-escape",
        "tangent",
        "rrtstar",
        "prm",
        "prmstar",
        "rrtconnect",
        "informedrrtstar",
        "bitstar",
        "fmt",
        "rrtstar-dubins",
        "rrtstar-reedsshepp",
    }
    assert required <= names
    assert "shortcut" in planners.postprocessors()


def test_unknown_names_and_parameters_list_the_valid_ones():
    with pytest.raises(ValueError, match="unknown planner 'rrt-sharp'; available: .*asia"):
        planners.make("rrt-sharp")
    with pytest.raises(ValueError, match=r"unknown parameters \['speed'\].*sampling_distance"):
        planners.make("asia", speed=3)
    with pytest.raises(ValueError, match="unknown post-processor 'smooth'"):
        planners.make("asia+smooth")
    with pytest.raises(ValueError, match="max_checks must be a positive integer, got 0"):
        planners.make("prm", max_checks=0)


def test_every_parameter_has_a_default():
    for name in planners.available():
        planners.make(name)  # builds with defaults alone
        assert isinstance(planners.parameters(name), dict)


def test_parameters_route_to_the_stage_that_takes_them():
    p = planners.make("asia+shortcut", sampling_distance=10.0, shortcut_iterations=5)
    assert p.inner.sampling_distance == 10.0 and p.shortcut_iterations == 5
    assert p.name == "asia+shortcut"


def test_a_users_planner_is_just_another_name():
    class Straight(Planner):
        """Goes straight, whatever is in the way."""

        def __init__(self, speed: float = 1.0):
            super().__init__()
            self.speed = speed

        def _plan(self, problem):
            path = np.array([problem.start[:2], problem.goal[:2]])
            length = float(np.hypot(*(path[1] - path[0])))
            return Plan(solved=True, path=path, length=length, time=0.0, status="exact")

    planners.register("straight-test", Straight)
    try:
        with pytest.raises(ValueError, match="already registered"):
            planners.register("straight-test", Straight)
        plan = planners.make("straight-test+shortcut").plan(
            Problem((60, 240), (580, 240), OBS, robot_radius=40)
        )
        assert plan.solved and plan.planner == "straight-test+shortcut" and plan.time >= 0
    finally:
        planners.registry.PLANNERS.unregister("straight-test")


def test_plan_rejects_non_problems():
    with pytest.raises(TypeError, match="planners.Problem"):
        planners.make("asia").plan({"start": (0, 0)})
