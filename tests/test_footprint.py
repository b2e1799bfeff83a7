"""Footprint distances against closed forms."""

import math

import numpy as np
import pytest

from arena_planners.arena.game.footprint import FootprintCollider, footprint_inside

L, W = 138.0, 82.0


def rect_disc_distance(pose, disc):
    """Closed form: the disc centre in the rectangle's frame, clamped to the rectangle."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    dx, dy = disc[0] - pose[0], disc[1] - pose[1]
    lx, ly = dx * c + dy * s, -dx * s + dy * c
    return math.hypot(max(abs(lx) - L / 2, 0.0), max(abs(ly) - W / 2, 0.0)) - disc[2]


def test_box_cylinder_distance_matches_closed_form():
    rng = np.random.default_rng(0)
    discs = np.column_stack(
        [rng.uniform(0, 640, 400), rng.uniform(0, 480, 400), rng.uniform(5, 40, 400)]
    )
    collider = FootprintCollider(discs, {"A": (L, W)})
    for _ in range(200):
        pose = np.array([rng.uniform(0, 640), rng.uniform(0, 480), rng.uniform(-3, 3)])
        i = int(rng.integers(len(discs)))
        d, _ = collider.obstacle_distance("A", pose, [i])
        expected = rect_disc_distance(pose, discs[i])
        if expected > 0:
            assert d == pytest.approx(expected, abs=0.03)
        else:
            assert d == 0.0


def test_box_box_distance_matches_separating_gap():
    collider = FootprintCollider(np.zeros((0, 3)), {"A": (L, W), "B": (L, W)})
    # face to face along x: gap = dx - L whatever the half-turn (python-fcl's own
    # box-box distance answers 181.6 for the first case)
    for th_b, dx in [(math.pi, 300.0), (0.0, 300.0), (math.pi, 200.0)]:
        d = collider.robots_distance({"A": (150.0, 240.0, 0.0), "B": (150 + dx, 240.0, th_b)})
        assert d == pytest.approx(dx - L)
    # B turned a quarter: its short side faces A
    d = collider.robots_distance({"A": (150.0, 240.0, 0.0), "B": (450.0, 240.0, math.pi / 2)})
    assert d == pytest.approx(300 - L / 2 - W / 2)
    # corner to corner on the diagonal
    d = collider.robots_distance({"A": (0.0, 0.0, 0.0), "B": (L + 30.0, W + 40.0, 0.0)})
    assert d == pytest.approx(50.0)
    assert collider.robots_distance({"A": (0.0, 0.0, 0.0), "B": (100.0, 10.0, 1.0)}) == 0.0


@pytest.mark.parametrize(
    ("pose", "inside"),
    [
        ((69.0, 41.0, 0.0), True),
        ((68.9, 100.0, 0.0), False),
        ((41.01, 69.01, math.pi / 2), True),
        ((320.0, 440.0, math.pi / 2), False),
        ((571.0, 439.0, math.pi), True),
    ],
)
def test_footprint_inside(pose, inside):
    assert footprint_inside(np.array(pose), L, W, (640, 480)) is inside
