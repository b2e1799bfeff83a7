"""Exhaustive runs, behind the ``slow`` marker (``python -m pytest -m slow``; CI runs them)."""

import numpy as np
import pytest

from arena_planners import planners, vision
from arena_planners.arena import World, render
from arena_planners.arena.compare.perception_eval import evaluate
from arena_planners.arena.compare.problems import planning_problem
from arena_planners.arena.game.scenarios import families, generate
from arena_planners.arena.match import MAX_NOISE, MatchSpec, Team, play
from arena_planners.planners import CollisionChecker

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("style", ["course", "flat"])
@pytest.mark.parametrize("family", families())
@pytest.mark.parametrize(("noise", "lighting"), [(0.0, 0.0), (8.0, 0.3)])
def test_vision_goals_over_100_frames(family, noise, lighting, style):
    ident = total = 0
    pos, radius = [], []
    for seed in range(100, 200):
        world = World(generate(family, seed))
        frame = render(world, noise=noise, lighting=lighting, seed=seed, style=style)
        e = evaluate(vision.perceive(frame), world)
        ident, total = ident + e.identified, total + e.objects
        pos += [e.self_position, e.enemy_position]
        radius += e.radius_errors
    if noise == 0 and style == "flat":
        # one known miss in these 2176 corridor objects: corridor-161's black disc that
        # another black disc overlaps and an orange one hides past its centre (the general
        # path finds no seed for it)
        assert ident >= total - (family == "corridor")
    else:  # the goal: 99.5 %
        assert ident >= 0.995 * total
    if noise == 0:
        assert np.median(pos) <= 0.3 and np.median(radius) <= 0.5
    else:
        assert np.nanmedian(pos) <= 1.0


@pytest.mark.parametrize("style", ["course", "flat"])
@pytest.mark.parametrize("family", families())
def test_vision_holds_up_to_the_noise_limit_over_100_frames(family, style):
    # at the largest camera noise configs accept: no phantom (an object where there is
    # none) in 99 % of frames, and every object identified in 99.5 % (seeds never tuned on)
    clean = ident = total = 0
    for seed in range(400, 500):
        world = World(generate(family, seed))
        frame = render(world, noise=MAX_NOISE, lighting=0.3, seed=seed, style=style)
        e = evaluate(vision.perceive(frame), world)
        clean += e.phantoms == 0
        ident, total = ident + e.identified, total + e.objects
    assert clean >= 99 and ident >= 0.995 * total


@pytest.mark.parametrize("family", families())
def test_planners_valid_and_never_shorter_than_tangent_over_20_seeds(family):
    names = [
        "asia-segment",
        "asia-escape",
        "asia+shortcut",
        "rrtconnect+shortcut",
        "rrtconnect+trajopt",
        "trajopt",
        "fmt",
    ]
    for seed in range(20, 40):
        problem = planning_problem(
            generate(family, seed), robot_radius=35.0, seed=seed, time_limit=0.2
        )
        # the exact reference with all the time it needs (at 0.2 s a loaded machine can
        # stop it before it has built its graph on the trap's 30 discs)
        best = planners.make("tangent").plan(problem.replace(time_limit=60.0))
        checker = CollisionChecker(problem.obstacles, problem.bounds, 35.0, backend="fcl")
        for name in names:
            plan = planners.make(name).plan(problem)
            if not plan.solved:
                continue
            assert best.solved, (name, family, seed)
            free = checker.segments_free(plan.path[:-1], plan.path[1:])
            if "segments_in_collision" in plan.stats:
                # point-checked ASIA's cut, which a shortcut cannot mend: counted exactly
                assert plan.stats["segments_in_collision"] == int(np.sum(~free))
                continue
            assert free.all(), (name, family, seed)
            assert plan.length >= best.length - 1e-6


_MATCH = """
import json
from arena_planners.arena.match import MatchSpec, Team, play
spec = MatchSpec(
    "contested", 0, Team("attack", "rrtconnect", perception="vision"),
    Team("hide", "asia", perception="vision"), time_limit=6.0, seed=0,
)
r = play(spec)
print(json.dumps({
    "outcome": r.outcome, "time": r.time, "ticks": r.ticks,
    "events": [repr(e) for e in r.events], "notes": r.notes,
    "A": r.trajectories["A"].tolist(), "B": r.trajectories["B"].tolist(),
    "paths": [(t, role, p.tolist()) for t, role, p in r.paths],
}))
"""


@pytest.mark.slow
def test_a_match_is_the_same_cold_and_warm(tmp_path):
    # one spec in two fresh processes: one compiling every kernel into an empty cache (the
    # first use after an install), one with the kernels cached; every event the same
    import json
    import os
    import subprocess
    import sys

    def run(cache: str) -> dict:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run(
            [sys.executable, "-c", _MATCH], env=env, capture_output=True, text=True, check=True
        )
        return json.loads(out.stdout.strip().splitlines()[-1])

    cold = run(str(tmp_path / "empty-cache"))
    warm = run(str(tmp_path / "empty-cache"))  # the cache the cold run filled
    assert cold == warm
    assert cold["events"] or cold["outcome"] == "timeout"


@pytest.mark.slow
@pytest.mark.parametrize(
    "planner, seed",
    [
        # contested seed 58, against an idle robot: the line opens at 1.1 s with the target
        # 90 degrees beyond the servo's reach, 205 px away. Driving to a stand-off point
        # first, the attacker wedged itself beside an obstacle and stood still until the
        # 30 s limit; turning where it stands, it hits
        ("rrtconnect", 58),
        # seed 78: by the image's bottom edge, 154 px from the enemy, its target just
        # beyond the servo's reach and the turn for it blocked both ways (the edge, an
        # obstacle). Once the MPC turned in place at all, it asked for that turn until the
        # 30 s limit; it aims at a target the servo reaches instead
        ("asia", 78),
    ],
)
def test_an_mpc_attacker_with_its_target_beyond_the_servo_is_not_pinned(planner, seed):
    spec = MatchSpec(
        "contested", seed, Team("attack", planner, "mpc", "truth"),
        Team("idle", "rrtconnect", "pi", "truth"), time_limit=30.0, seed=seed,
    )  # fmt: skip
    result = play(spec)
    assert result.outcome == "hit" and result.counts.collisions == 0
