"""Exact differential-drive motion against closed forms (arcs, lines, pure rotation)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from arena_planners.arena import Command, World
from arena_planners.control.kinematics import integrate, integrate_twist, wrap_angle

D = 121.0


def test_straight_line():
    pose = integrate(np.array([100.0, 200.0, math.pi / 6]), 50.0, 50.0, D, 2.0)
    assert pose == pytest.approx(
        [100 + 100 * math.cos(math.pi / 6), 200 + 100 * math.sin(math.pi / 6), math.pi / 6]
    )


def test_pure_rotation_stays_in_place():
    # vr = -vl = 30 px/s: w = 60/121 rad/s, the axle does not move
    pose = integrate(np.array([10.0, 20.0, 0.0]), -30.0, 30.0, D, 1.5)
    assert pose[:2] == pytest.approx([10.0, 20.0], abs=1e-12)
    assert pose[2] == pytest.approx(wrap_angle(1.5 * 60.0 / D))


def test_arc_matches_circle():
    # left 40, right 80: v = 60, w = 40/121, radius v/w; centre to the left of the heading
    vl, vr, t = 40.0, 80.0, 3.0
    v, w = (vl + vr) / 2, (vr - vl) / D
    radius = v / w
    start = np.array([300.0, 240.0, 0.0])
    pose = integrate(start, vl, vr, D, t)
    centre = np.array([300.0, 240.0 + radius])  # y down: +theta turns towards +y
    assert np.hypot(*(pose[:2] - centre)) == pytest.approx(radius, rel=1e-12)
    assert pose[2] == pytest.approx(w * t)
    # the chord subtends the turned angle
    expected = centre + radius * np.array([math.sin(w * t), -math.cos(w * t)])
    assert pose[:2] == pytest.approx(expected, rel=1e-12)


@given(st.floats(-100, 100), st.floats(-100, 100), st.floats(0.001, 2.0))
def test_one_long_step_equals_many_short_ones(vl, vr, t):
    start = (200.0, 100.0, 0.7)
    long = integrate_twist(*start, (vl + vr) / 2, (vr - vl) / D, t)
    p = start
    for _ in range(16):
        p = integrate_twist(*p, (vl + vr) / 2, (vr - vl) / D, t / 16)
    assert np.allclose(long[:2], p[:2], atol=1e-7)
    assert abs(wrap_angle(long[2] - p[2])) < 1e-9


def test_tiny_turn_rate_is_continuous():
    a = integrate_twist(0, 0, 0.3, 50.0, 1e-9, 2.0)
    b = integrate_twist(0, 0, 0.3, 50.0, 0.0, 2.0)
    assert np.allclose(a, b, atol=1e-6)


@given(st.floats(-50, 50))
def test_wrap_angle_range(a):
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_world_step_uses_exact_arc(scenario_factory):
    world = World(scenario_factory(a=(200.0, 240.0, 0.0), b=(560.0, 80.0, 0.0)))
    world.step({"A": Command(40.0, 80.0)}, 0.5)
    expected = integrate(np.array([200.0, 240.0, 0.0]), 40.0, 80.0, D, 0.5)
    assert world.pose("A") == pytest.approx(expected)
    assert world.time == pytest.approx(0.5)


def test_theta_kept_in_range(scenario_factory):
    world = World(scenario_factory(a=(200.0, 240.0, 3.0), b=(540.0, 240.0, 0.0)))
    for _ in range(40):
        world.step({"A": Command(-100.0, 100.0)}, 0.05)
        assert -math.pi < world.pose("A")[2] <= math.pi
