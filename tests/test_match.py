"""Closed-loop matches: determinism, both perceptions, fallbacks, the CLI and the env."""

import math

import numpy as np
import pytest

from arena_planners.arena import Scenario
from arena_planners.arena.cli import main
from arena_planners.arena.game.world import OUTCOMES
from arena_planners.arena.match import MatchSpec, Team, play


def test_attacker_hits_an_idle_opponent_in_the_open():
    open_field = Scenario(np.zeros((0, 3)), (), {"A": [150, 240, 0.5], "B": [480, 200, 2.0]})
    spec = MatchSpec(
        open_field,
        attacker=Team("attack", "asia", perception="truth"),
        hider=Team("idle", perception="truth"),
        time_limit=20,
    )
    result = play(spec)
    assert result.outcome == "hit" and result.winner == "attacker"
    assert sum(e.kind == "miss" for e in result.events) == 0
    # the attacker's own account: it chased or aimed first, and its last word was to fire
    attacker = [note for _, role, note in result.notes if role == "attacker"]
    assert attacker[-1] == "fire" and len(attacker) >= 2
    assert [note for _, role, note in result.notes if role == "hider"] == ["idle"]


def test_matches_are_deterministic():
    spec = MatchSpec(
        "course", 4, Team("attack", "rrtconnect"), Team("hide", "asia-escape"), time_limit=8, seed=3
    )
    a, b = play(spec), play(spec)
    assert (a.outcome, a.time, a.ticks) == (b.outcome, b.time, b.ticks)
    for r in ("A", "B"):
        assert np.array_equal(a.trajectories[r], b.trajectories[r])
    assert len(a.paths) == len(b.paths)


@pytest.mark.parametrize("perception", ["vision", "truth"])
@pytest.mark.parametrize("controller", ["pi", "mpc"])
def test_whole_matches_with_each_perception_and_controller(perception, controller):
    spec = MatchSpec(
        "course",
        1,
        Team("attack", "rrtconnect", controller, perception),
        Team("hide", "rrtconnect", controller, perception),
        time_limit=6,
        seed=1,
    )
    result = play(spec)
    assert result.outcome in OUTCOMES and result.ticks > 10
    assert result.trajectories["A"].shape == (result.ticks + 1, 3)
    moved = np.hypot(*(result.trajectories["B"][-1, :2] - result.trajectories["B"][0, :2]))
    assert moved > 1.0 or result.outcome == "hit"
    assert set(result.timings) == {"render", "vision", "tactic", "plan", "control", "physics"}
    assert result.counts.replans >= 1
    assert "outcome" in result.summary()


def test_the_hider_hides():
    # a hider that reaches its hiding point is out of the attacker's line of sight there
    spec = MatchSpec(
        "course",
        2,
        Team("idle", perception="truth"),
        Team("hide", "rrtconnect", perception="truth"),
        time_limit=10,
    )
    result = play(spec)
    assert result.outcome == "timeout" and result.hide_points
    final = result.trajectories["B"][-1]
    goal = result.hide_points[-1][1]
    assert math.dist(final[:2], goal[:2]) < 5.0


def test_planner_failures_fall_back_and_are_counted():
    # ASIA cannot leave a trap: the team falls back to the reachable point nearest its goal
    spec = MatchSpec(
        "trap",
        0,
        Team("attack", "asia", perception="truth", robot_radius=20),
        Team("idle", perception="truth"),
        time_limit=4,
    )
    result = play(spec)
    assert result.counts.planner_failures >= 1 and result.counts.fallbacks >= 1
    moved = np.hypot(*(result.trajectories["A"][-1, :2] - result.trajectories["A"][0, :2]))
    assert moved > 5.0  # it did not stall


def test_team_validation():
    with pytest.raises(ValueError, match="unknown planner 'rrt-sharp'"):
        Team(planner="rrt-sharp")
    with pytest.raises(ValueError, match="unknown tactic"):
        Team(tactic="dance")
    with pytest.raises(ValueError, match="perception"):
        Team(perception="radar")
    with pytest.raises(ValueError, match="unknown controller"):
        Team(controller="lqr")


def test_plans_in_matches_run_on_a_check_budget():
    assert Team(planner="rrtconnect").planner_kwargs() == {"max_checks": 5_000}
    assert Team(planner="rrtconnect", planning_checks=500).planner_kwargs()["max_checks"] == 500
    assert Team(planner="asia").planner_kwargs() == {}  # no clock in it: nothing to budget
    assert Team(planner="rrtconnect", planning_checks=None).planner_kwargs() == {}
    assert Team(planner="prm").planner_kwargs() == {"max_checks": 5_000}  # its roadmap's
    with pytest.raises(ValueError, match="planning_checks must be"):
        Team(planning_checks=-3)


def test_a_planner_that_cannot_count_its_checks_needs_the_clock():
    from arena_planners import planners
    from arena_planners.planners import registry

    def refusing(max_checks: int | None = None):
        if max_checks is not None:
            raise ValueError("max_checks is not available for this planner")
        return planners.make("rrtconnect")

    planners.register("refuses-budget", refusing)
    try:
        with pytest.raises(ValueError, match="planning_checks=None"):
            Team(planner="refuses-budget")
        assert Team(planner="refuses-budget", planning_checks=None).planner_kwargs() == {}
    finally:
        registry.PLANNERS.unregister("refuses-budget")


def test_cli_play_writes_an_animation(tmp_path, capsys):
    gif = tmp_path / "match.gif"
    code = main(
        [
            "play",
            "--attacker-planner",
            "asia",
            "--hider-planner",
            "rrtconnect",
            "--scenario",
            "course",
            "--seed",
            "3",
            "--time-limit",
            "3",
            "--gif",
            str(gif),
        ]
    )
    assert code == 0 and gif.stat().st_size > 0
    out = capsys.readouterr().out
    assert "outcome" in out and "replans" in out
    from PIL import Image

    assert Image.open(gif).n_frames > 2


def test_pettingzoo_parallel_api():
    from pettingzoo.test import parallel_api_test

    from arena_planners.arena.env import parallel_env

    parallel_api_test(parallel_env(), num_cycles=200)


def test_env_rewards_are_zero_sum_on_a_hit():
    from arena_planners.arena.env import parallel_env

    field = Scenario(np.zeros((0, 3)), (), {"A": [150, 240, 0.0], "B": [480, 300, 2.0]})
    env = parallel_env(scenario=field)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"attacker", "hider"} and obs["attacker"].shape == (17,)
    laser = (150 + 31, 240)
    aim = math.atan2(300 - laser[1], 480 - laser[0]) / (math.pi / 2)  # servo fraction
    for _ in range(10):
        _, rewards, term, _, _ = env.step(
            {"attacker": np.array([0, 0, aim, 0]), "hider": np.zeros(4)}
        )
        assert rewards == {"attacker": 0.0, "hider": 0.0} and not any(term.values())
    _, rewards, term, trunc, info = env.step(
        {"attacker": np.array([0, 0, aim, 1]), "hider": np.zeros(4)}
    )
    assert rewards == {"attacker": 1.0, "hider": -1.0}
    assert term == {"attacker": True, "hider": True} and not any(trunc.values())
    assert info["attacker"]["outcome"] == "hit" and env.agents == []


def test_nearest_free_point_leaves_overlapping_discs():
    from arena_planners.arena.agents.navigation import nearest_free

    discs = np.array([[300.0, 240.0, 35.5], [360.0, 240.0, 35.5]])  # inflated, they overlap
    q = nearest_free(np.array([330.0, 240.0]), discs, 45.0, (0, 0, 640, 480))
    assert np.all(np.hypot(*(q - discs[:, :2]).T) >= discs[:, 2] + 45.0 - 1e-9)
    assert nearest_free(np.array([10.0, 10.0]), discs, 300.0, (0, 0, 640, 480)) is None


def test_a_near_goal_in_plain_view_is_driven_to_straight():
    # by the image's edge, outside the bounds the planners keep for turning anywhere
    from arena_planners import control
    from arena_planners.arena.agents.navigation import Navigator
    from arena_planners.arena.agents.tactic import Decision, Observation
    from arena_planners.arena.game.robot import RobotSpec
    from arena_planners.arena.match import MatchCounts

    team = Team("hide", "asia", perception="truth")
    nav = Navigator(team, RobotSpec(), control.make("pi"))
    obstacles = np.array([[300.0, 240.0, 35.5]])
    obs = Observation(
        np.array([150.0, 420.0, 0.0]), None, (), obstacles, np.ones((480, 640), bool),
        (75.0, 75.0, 565.0, 405.0), 0.0,
    )  # fmt: skip
    calls = []
    plan = nav.planner.plan
    nav.planner.plan = lambda problem: calls.append(problem) or plan(problem)
    counts = MatchCounts()
    path = nav.update(obs, Decision(np.array([210.0, 430.0, 0.0])), 0.0, counts)
    assert np.allclose(path, [[150.0, 420.0], [210.0, 430.0]]) and counts.replans == 1
    assert not calls  # no planner asked
    # far away (or with an obstacle in the way) it plans
    nav.forget()
    path = nav.update(obs, Decision(np.array([450.0, 240.0, 0.0])), 1.0, counts)
    assert len(calls) == 1 and counts.replans == 2 and len(path) >= 2


def test_a_goal_no_path_reaches_is_not_planned_for_and_falls_back():
    """A goal walled in by obstacles: the team's planner is not run (it would spend its
    whole budget to find nothing), the failure and the fallback are counted as before, and
    the fallback's path leads to the reachable point nearest the goal."""
    from arena_planners import control
    from arena_planners.arena.agents.navigation import Navigator
    from arena_planners.arena.agents.tactic import Decision, Observation
    from arena_planners.arena.game.robot import RobotSpec
    from arena_planners.arena.match import MatchCounts

    team = Team("attack", "rrtconnect", perception="truth")
    nav = Navigator(team, RobotSpec(), control.make("pi"))
    ring = [(420 + 120 * math.cos(a), 240 + 120 * math.sin(a)) for a in np.arange(0, 6.28, 0.4)]
    obstacles = np.array([(x, y, 35.0) for x, y in ring])
    bounds = (75.0, 75.0, 565.0, 405.0)
    obs = Observation(
        np.array([120.0, 240.0, 0.0]), None, (), obstacles, np.ones((480, 640), bool),
        bounds, 0.0,
    )  # fmt: skip
    calls = []
    plan = nav.planner.plan
    nav.planner.plan = lambda problem: calls.append(problem) or plan(problem)
    counts = MatchCounts()
    path = nav.update(obs, Decision(np.array([420.0, 240.0])), 0.0, counts)
    assert not calls and counts.planner_failures == 1 and counts.fallbacks == 1
    assert path is not None and math.dist(path[-1], (420.0, 240.0)) > 120.0  # outside
    # a goal it can reach: planned for
    nav.forget()
    nav.update(obs, Decision(np.array([150.0, 120.0])), 2.0, counts)
    assert len(calls) == 1 and counts.planner_failures == 1


def test_camera_noise_beyond_what_vision_holds_is_refused_with_the_limit():
    from arena_planners.arena.match import MAX_NOISE

    with pytest.raises(ValueError, match=r"noise must be in \[0, 16\] grey levels"):
        MatchSpec("course", 0, noise=MAX_NOISE + 1)
    truth = Team(perception="truth")
    spec = MatchSpec("course", 0, truth, Team(tactic="idle", perception="truth"), noise=40.0)
    assert spec.noise == 40.0  # no camera is looked at: nothing to refuse


def test_a_match_seen_by_the_truth_draws_no_frame_and_plays_the_same_drawn(monkeypatch):
    from arena_planners.arena.game import render as render_module

    drawn = []
    real = render_module.Camera.frame

    def counted(self, *args, **kwargs):
        drawn.append(1)
        return real(self, *args, **kwargs)

    cameras = []
    real_init = render_module.Camera.__init__

    def built(self, *args, **kwargs):
        cameras.append(1)
        real_init(self, *args, **kwargs)

    monkeypatch.setattr(render_module.Camera, "frame", counted)
    monkeypatch.setattr(render_module.Camera, "__init__", built)
    spec = MatchSpec(
        "contested", scenario_seed=2, time_limit=4.0,
        attacker=Team(tactic="attack", planner="asia", perception="truth"),
        hider=Team(tactic="hide", planner="rrtconnect", perception="truth"),
    )  # fmt: skip
    quiet = play(spec)
    assert drawn == [] and cameras == []  # nobody looked: no camera, no frame drawn
    recorded = play(spec, record=True, frame_every=1)
    assert cameras == [1]
    assert len(drawn) == recorded.ticks and len(recorded.frames) == recorded.ticks + 1
    assert [(e.kind, e.team, e.time) for e in quiet.events] == [
        (e.kind, e.team, e.time) for e in recorded.events
    ]
    for robot in ("A", "B"):
        assert np.array_equal(quiet.trajectories[robot], recorded.trajectories[robot])


def test_a_match_says_which_safety_layer_changed_each_teams_commands():
    spec = MatchSpec(
        "contested", scenario_seed=0, time_limit=6.0, seed=0,
        attacker=Team(tactic="attack", planner="rrtconnect", controller="mpc", perception="truth"),
        hider=Team(tactic="hide-report", planner="rrtconnect", perception="truth"),
    )  # fmt: skip
    result = play(spec)
    reasons = {"moving off the edge to turn", "backing off", "round an obstacle",
               "manoeuvre planned", "kept inside the image", "manoeuvre"}  # fmt: skip
    assert set(result.overrides) == {"attacker", "hider"}
    for per_role in result.overrides.values():
        assert set(per_role) <= reasons and all(n > 0 for n in per_role.values())
    taken = sum(o.get("manoeuvre planned", 0) for o in result.overrides.values())
    assert taken >= 1  # this scene plans a manoeuvre that drives
    assert taken <= result.counts.planned_manoeuvres  # a plan over at once drives nothing
    # a manoeuvre drives for a while once it takes over
    assert sum(o.get("manoeuvre", 0) for o in result.overrides.values()) > taken


def test_a_match_refuses_more_obstacles_than_it_plays_on():
    from arena_planners.arena.game.scenario import Scenario
    from arena_planners.arena.match import MAX_MATCH_OBSTACLES, MatchSpec, play

    xs, ys = np.meshgrid(np.linspace(250, 390, 12), np.linspace(20, 460, 12))
    obs = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 2.0)])
    assert len(obs) > MAX_MATCH_OBSTACLES
    starts = {"A": np.array([120.0, 240.0, 0.0]), "B": np.array([520.0, 240.0, np.pi])}
    many = Scenario(obs, ("blue",) * len(obs), starts)
    spec = MatchSpec(many, 0, Team(perception="truth"), Team(tactic="idle", perception="truth"))
    with pytest.raises(ValueError, match=r"144 obstacles, more than a match plays \(100;"):
        play(spec)
    with pytest.raises(ValueError, match="frame_every must be a whole number >= 1, got 0"):
        play(spec, frame_every=0)
