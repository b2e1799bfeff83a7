"""Fuzzing what users type: configs, scenario files and planning problems with one field
made hostile must either be accepted (and then hold valid values) or be refused with the
module's own error naming that field; never a traceback from deep inside."""

import math
import tomllib

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arena_planners import planners
from arena_planners.arena.compare import config as cfg
from arena_planners.arena.game.scenario import Scenario, ScenarioError
from arena_planners.planners import Problem
from arena_planners.planners.ompl_planners import OMPLPlanner

FUZZ = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)

#: what a careless or hostile user puts where a value goes (TOML can hold all of these)
scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
)
values = st.one_of(
    scalars,
    st.lists(scalars, max_size=5),
    st.dictionaries(st.text(max_size=6), scalars, max_size=3),
)

# --- configs ---------------------------------------------------------------------------

CONFIG = {
    "run": {"trial_timeout": 30.0, "workers": 2},
    "experiment": [
        {
            "name": "plan",
            "kind": "planning",
            "families": ["course"],
            "seeds": 2,
            "time_limit": 0.2,
            "robot_radius": 45.0,
            "planners": ["asia", {"name": "rrtconnect", "params": {"max_checks": 400}}],
        },
        {
            "name": "duel",
            "kind": "match",
            "families": ["course"],
            "seeds": [0],
            "time_limit": 5.0,
            "control_period": 0.05,
            "noise": 2.0,
            "lighting": 0.1,
            "attackers": [{"name": "a", "planner": "asia", "replan_period": 1.0}],
            "hiders": [{"name": "h", "tactic": "idle", "planning_time": 0.2}],
        },
    ],
}

#: (path into CONFIG, the key an error must name)
CONFIG_FIELDS = [
    (("run", "trial_timeout"), "trial_timeout"),
    (("run", "workers"), "workers"),
    (("run", "out"), "out"),
    (("experiment", 0, "name"), "name"),
    (("experiment", 0, "kind"), "kind"),
    (("experiment", 0, "families"), "families"),
    (("experiment", 0, "seeds"), "seeds"),
    (("experiment", 0, "time_limit"), "time_limit"),
    (("experiment", 0, "robot_radius"), "robot_radius"),
    (("experiment", 0, "planners"), "planners"),
    (("experiment", 0, "planners", 1, "params"), "planners[1]"),
    (("experiment", 1, "control_period"), "control_period"),
    (("experiment", 1, "noise"), "noise"),
    (("experiment", 1, "lighting"), "lighting"),
    (("experiment", 1, "attackers"), "attackers"),
    (("experiment", 1, "attackers", 0, "planner"), "attackers[0]"),
    (("experiment", 1, "attackers", 0, "replan_period"), "attackers[0]"),
    (("experiment", 1, "attackers", 0, "robot_radius"), "attackers[0]"),
    (("experiment", 1, "hiders", 0, "tactic"), "hiders[0]"),
    (("experiment", 1, "hiders", 0, "planning_time"), "hiders[0]"),
    (("experiment", 1, "hiders", 0, "planning_checks"), "hiders[0]"),
    (("experiment", 1, "hiders", 0, "perception"), "hiders[0]"),
    (("experiment", 1, "hiders", 0, "controller"), "hiders[0]"),
    (("experiment", 1, "hiders", 0, "tactic_params"), "hiders[0]"),
]


def _with(data, path, value):
    data = tomllib.loads(tomli_w.dumps(data))  # a deep copy
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


@pytest.mark.parametrize(("path", "key"), CONFIG_FIELDS, ids=[k for _, k in CONFIG_FIELDS])
@FUZZ
@given(value=values)
def test_a_hostile_config_value_is_a_config_error_naming_its_key(path, key, value):
    text = tomli_w.dumps(_with(CONFIG, path, value))
    try:
        config = cfg.parse(text, "fuzz.toml")
    except cfg.ConfigError as e:
        assert "fuzz.toml" in str(e) and key in str(e), str(e)
        return
    # accepted: then what it holds is usable
    assert config.trial_timeout > 0 and math.isfinite(config.trial_timeout)
    for exp in config.experiments:
        assert exp.seeds and all(isinstance(s, int) and s >= 0 for s in exp.seeds)
        assert math.isfinite(exp.time_limit) and exp.time_limit > 0


def test_the_unfuzzed_config_is_valid():
    config = cfg.parse(tomli_w.dumps(CONFIG), "fuzz.toml")
    assert [e.name for e in config.experiments] == ["plan", "duel"]


# --- scenario files --------------------------------------------------------------------

SCENARIO = {
    "name": "fuzz",
    "size": [640, 480],
    "robots": {"A": {"pose": [150.0, 240.0, 0.0]}, "B": {"pose": [520.0, 240.0, 3.14]}},
    "obstacles": [{"x": 330.0, "y": 240.0, "r": 39.6, "colour": "black"}],
    "meta": {"note": "fuzzed"},
}
SCENARIO_FIELDS = [
    (("name",), "name"),
    (("size",), "size"),
    (("robots",), "robots"),
    (("robots", "A"), "robots.A"),
    (("robots", "A", "pose"), "robots.A.pose"),
    (("robots", "B", "pose"), "robots.B.pose"),
    (("obstacles",), "obstacles"),
    (("obstacles", 0), "obstacles[0]"),
    (("obstacles", 0, "x"), "obstacles[0]"),
    (("obstacles", 0, "r"), "obstacles[0]"),
    (("obstacles", 0, "colour"), "obstacles[0]"),
    (("meta",), "meta"),
]


@pytest.mark.parametrize(("path", "key"), SCENARIO_FIELDS, ids=[k for _, k in SCENARIO_FIELDS])
@FUZZ
@given(value=values)
def test_a_hostile_scenario_file_is_a_scenario_error_naming_the_file_and_field(
    tmp_path, path, key, value
):
    file = tmp_path / "fuzz.toml"
    file.write_text(tomli_w.dumps(_with(SCENARIO, path, value)))
    try:
        scenario = Scenario.load(file)
    except ScenarioError as e:
        message = str(e)
        assert str(file) in message, message
        # a pose that parses but puts the robot somewhere impossible is named by robot; a
        # size that parses but is too small for what is in it names the image's size
        named = (
            key in message
            or key.replace("robots.", "starts.").removesuffix(".pose") in message
            or (key == "size" and " image" in message)
        )
        assert named, message
        return
    assert scenario.obstacles.shape[1] == 3 and np.all(np.isfinite(scenario.obstacles))
    assert all(np.all(np.isfinite(p)) for p in scenario.starts.values())


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"\xff\xfe bad", "not a UTF-8 text file"),
        (b"size = [", "not valid TOML"),
    ],
)
def test_a_scenario_file_that_is_not_toml_is_named(tmp_path, data, message):
    file = tmp_path / "s.toml"
    file.write_bytes(data)
    with pytest.raises(ScenarioError, match=message) as info:
        Scenario.load(file)
    assert str(file) in str(info.value)


def test_a_missing_scenario_file_is_a_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        Scenario.load(tmp_path / "none.toml")


# --- planning problems -----------------------------------------------------------------

PROBLEM = dict(
    start=(60.0, 240.0),
    goal=(580.0, 240.0),
    obstacles=[(320.0, 240.0, 40.0)],
    bounds=(0.0, 0.0, 640.0, 480.0),
    robot_radius=20.0,
    time_limit=0.2,
    seed=3,
    footprint=(60.0, 40.0),
)


@pytest.mark.parametrize("name", [k for k in PROBLEM])
@FUZZ
@given(value=st.one_of(values, st.none(), st.integers(min_value=2**32, max_value=2**70)))
def test_a_hostile_problem_field_is_a_value_error_naming_it(name, value):
    if name == "footprint" and value is None:
        return  # None is its documented "disc robot"
    try:
        problem = Problem(**{**PROBLEM, name: value})
    except ValueError as e:
        assert str(e).startswith(name) or f" {name}" in str(e) or name in str(e), str(e)
        return
    # accepted: then it holds only finite, in-range values
    assert np.all(np.isfinite(problem.start)) and np.all(np.isfinite(problem.goal))
    assert np.all(np.isfinite(problem.bounds)) and math.isfinite(problem.robot_radius)
    assert 0 < problem.time_limit < math.inf and 0 <= problem.seed <= 2**32 - 2
    fp = problem.footprint
    assert fp is None or (all(0 < v < math.inf for v in fp[:2]) and np.all(np.isfinite(fp)))


def test_the_issues_problems_are_refused_with_the_field_named():
    cases = {
        "bounds": (0.0, 0.0, math.inf, 480.0),
        "seed": 2**64,
        "footprint": (math.nan, 40.0),
    }
    for name, value in cases.items():
        with pytest.raises(ValueError, match=f"^{name}"):
            Problem(**{**PROBLEM, name: value})
    with pytest.raises(ValueError, match="^seed"):
        Problem(**{**PROBLEM, "seed": True})


@pytest.mark.parametrize("name", planners.available())
def test_start_equal_to_goal_is_a_zero_length_plan_for_every_planner(name):
    p = Problem(start=(60.0, 240.0), goal=(60.0, 240.0), obstacles=[(320.0, 240.0, 40.0)])
    plan = planners.make(name).plan(p)
    assert plan.solved and plan.status == "exact" and plan.length == 0.0
    assert np.allclose(plan.path[:, :2], [[60.0, 240.0], [60.0, 240.0]])


def test_a_different_heading_is_not_the_goal_for_an_se2_planner():
    p = Problem(start=(100.0, 240.0, 0.0), goal=(100.0, 240.0, math.pi / 2), obstacles=[])
    plan = planners.make("rrtconnect-reedsshepp").plan(p)
    assert plan.solved and plan.length > 10.0  # it has to turn on the spot or manoeuvre


def test_anything_ompl_raises_is_a_failed_plan_with_its_reason(monkeypatch):
    from arena_planners.planners import ompl_planners

    def broken(planner, problem):
        raise RuntimeError("Start and goal are the same state")

    monkeypatch.setattr(ompl_planners, "_solve", broken)
    plan = OMPLPlanner("InformedRRTstar", isolate=False).plan(Problem(**PROBLEM))
    assert not plan.solved and plan.status == "failed"
    assert plan.reason == "OMPL raised RuntimeError: Start and goal are the same state"


def test_a_failed_plan_always_says_why():
    class Silent(planners.Planner):
        name = "silent"

        def _plan(self, problem):
            return planners.base.failed_plan("failed", "", {})

    plan = Silent().plan(Problem(**PROBLEM))
    assert plan.reason == "silent: failed (the planner gave no reason)"


def test_an_experiment_name_ending_in_a_newline_is_refused():
    from arena_planners.arena.compare import config as cfg

    from .conftest import planning_toml

    text = planning_toml("fine", ["course"], 1, 1.0, ["tangent"]).replace(
        'name = "fine"', 'name = "fine\\n"'
    )
    with pytest.raises(cfg.ConfigError, match=r"experiment\[0\]\.name must be a name"):
        cfg.parse(text, "c.toml")
