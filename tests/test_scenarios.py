"""Scenario files and generators: validation, TOML round trips, determinism, validity."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arena_planners.arena import RobotSpec, Scenario, ScenarioError, World
from arena_planners.arena.game.footprint import FootprintCollider, footprint_inside
from arena_planners.arena.game.scenarios import (
    COURSE_BLACK_RADIUS,
    COURSE_RADIUS,
    families,
    generate,
)

SPEC = RobotSpec()


def test_families_listed():
    assert families() == ["course", "cluttered", "trap", "corridor", "contested"]
    with pytest.raises(ValueError, match="known: .*course"):
        generate("maze", 0)
    with pytest.raises(ValueError, match="seed"):
        generate("course", -1)


@pytest.mark.parametrize("family", families())
def test_same_family_and_seed_same_scenario(family):
    a, b = generate(family, 11), generate(family, 11)
    assert np.array_equal(a.obstacles, b.obstacles) and a.colours == b.colours
    assert all(np.array_equal(a.starts[t], b.starts[t]) for t in "AB")
    c = generate(family, 12)
    assert not np.array_equal(a.starts["A"], c.starts["A"])


@settings(max_examples=25, deadline=None)
@given(family=st.sampled_from(families()), seed=st.integers(0, 10**6))
def test_every_generated_scenario_is_valid(family, seed):
    sc = generate(family, seed)
    # checked independently of Scenario.validate: discs inside, footprints inside, apart
    x, y, r = sc.obstacles.T
    assert np.all(x - r >= 0) and np.all(x + r <= 640) and np.all(y - r >= 0)
    assert np.all(y + r <= 480)
    collider = FootprintCollider(sc.obstacles, {t: SPEC.footprint_dims for t in ("A", "B")})
    for team in "AB":
        assert footprint_inside(
            sc.starts[team], *SPEC.footprint_dims[:2], (640, 480), SPEC.axle_offset
        )
        assert np.all(
            (SPEC.corners(sc.starts[team]) >= 0) & (SPEC.corners(sc.starts[team]) <= (640, 480))
        )
        assert collider.obstacle_distance(team, sc.starts[team])[0] > 0
    assert collider.robots_distance(sc.starts) > 0
    World(sc)  # the world accepts it


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_course_family_matches_the_course(seed):
    sc = generate("course", seed)
    assert 1 <= len(sc.obstacles) <= 3
    black = np.array([c == "black" for c in sc.colours])
    assert np.all(sc.obstacles[~black, 2] == COURSE_RADIUS)
    assert np.all(sc.obstacles[black, 2] == COURSE_BLACK_RADIUS)
    assert np.all((sc.obstacles[:, 0] >= 160) & (sc.obstacles[:, 0] <= 480))
    assert np.all((sc.obstacles[:, 1] >= 120) & (sc.obstacles[:, 1] <= 360))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_cluttered_trap_and_corridor_shapes(seed):
    assert 8 <= len(generate("cluttered", seed).obstacles) <= 15
    trap = generate("trap", seed)
    d = trap.obstacles[:, :2] - trap.starts["A"][:2]
    # the U surrounds A: seen from A, no gap between discs spans half a turn
    angles = np.sort(np.arctan2(d[:, 1], d[:, 0]))
    assert np.diff(np.r_[angles, angles[0] + 2 * math.pi]).max() < math.pi
    corridor = generate("corridor", seed)
    ys = corridor.obstacles[:, 1]
    top, bottom = ys < np.median(ys), ys >= np.median(ys)
    r = corridor.obstacles[0, 2]
    gap = ys[bottom].min() - ys[top].max() - 2 * r
    assert SPEC.width < gap < 1.5 * SPEC.width


def test_toml_round_trip(tmp_path):
    sc = generate("course", 4)
    path = tmp_path / "s.toml"
    sc.save(path)
    back = Scenario.load(path)
    assert np.array_equal(back.obstacles, sc.obstacles) and back.colours == sc.colours
    assert all(np.array_equal(back.starts[t], sc.starts[t]) for t in "AB")
    assert back.name == sc.name and back.meta == sc.meta


BASE = """
[robots.A]
pose = [150.0, 240.0, 0.0]
[robots.B]
pose = [490.0, 240.0, 3.14]
"""


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("this is = not toml [", "not valid TOML"),
        ("[robots.A]\npose = [1, 2, 3]\n", r"robots: missing \[robots.B\]"),
        (BASE + "[[obstacles]]\nx = 320\ny = 240\n", r"obstacles\[0\] is missing \['r'\]"),
        (BASE + "[[obstacles]]\nx = 630\ny = 240\nr = 30\n", r"obstacles\[0\].*not inside"),
        (BASE + "[[obstacles]]\nx = 120\ny = 240\nr = 20\n", r"starts.A: footprint overlaps"),
        (BASE + "[[obstacles]]\nx = 320\ny = 240\nr = 20\ncolour = 'pink'\n", "colour: unknown"),
        (BASE.replace("490.0", "200.0"), "footprints overlap"),
        (BASE.replace("150.0", "100.0"), "starts.A: footprint leaves"),  # the tail, 112 px
        (BASE.replace("[490.0, 240.0, 3.14]", "[490.0, 240.0]"), "robots.B.pose: expected 3"),
        ("speed = 3\n" + BASE, "unknown keys"),
        (BASE + "speed = 3\n", "robots.B: unknown keys"),
        ("size = [100000, 100000]\n" + BASE, r"size must be .* from 1 to 4096"),
        ("size = [0, 0]\n" + BASE, r"size must be .* got \[0.0, 0.0\]"),
        ("size = [640.5, 480]\n" + BASE, "size must be two whole numbers"),
        ("meta = 5\n" + BASE, "meta must be a table"),
    ],
)
def test_malformed_files_name_the_problem(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=message) as info:
        Scenario.load(path)
    assert "bad.toml" in str(info.value)


def test_a_file_that_is_not_utf8_is_named(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(b"name = '\xe9t\xe9'\n")
    with pytest.raises(ScenarioError, match="latin.toml: not a UTF-8 text file"):
        Scenario.load(path)


def test_validate_with_another_spec():
    sc = Scenario(np.zeros((0, 3)), (), {"A": [200, 240, 0], "B": [440, 240, 0]})
    with pytest.raises(ScenarioError, match="overlap"):
        sc.validate(RobotSpec(length=300))
