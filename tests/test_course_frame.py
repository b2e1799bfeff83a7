"""The course simulator's coordinate frame, both ways."""

import math

import numpy as np
import pytest

from arena_planners.arena import course_frame


def test_known_points():
    # the top-left pixel's centre is the simulator's (0, 479); the image centre maps to itself
    assert np.allclose(course_frame.to_course((0.5, 0.5)), [0.0, 479.0])
    assert np.allclose(course_frame.to_course((320.0, 240.0, 0.0)), [319.5, 239.5, 0.0])
    # heading down the image (+y, theta = pi/2) is heading down in the simulator: -pi/2
    assert np.allclose(
        course_frame.to_course((10.0, 10.0, math.pi / 2)), [9.5, 469.5, -math.pi / 2]
    )
    assert np.allclose(course_frame.from_course((500.0, 240.0, math.pi)), [500.5, 239.5, math.pi])


def test_round_trips():
    rng = np.random.default_rng(0)
    for _ in range(200):
        pose = np.array([rng.uniform(0, 640), rng.uniform(0, 480), rng.uniform(-math.pi, math.pi)])
        back = course_frame.from_course(course_frame.to_course(pose))
        assert np.allclose(back[:2], pose[:2])
        assert math.isclose(math.cos(back[2] - pose[2]), 1.0)
        there = course_frame.to_course(course_frame.from_course(pose))
        assert np.allclose(there[:2], pose[:2])


def test_bad_poses_are_refused():
    with pytest.raises(ValueError, match="a pose is"):
        course_frame.to_course((1.0,))
    with pytest.raises(ValueError, match="a pose is"):
        course_frame.from_course((1.0, math.nan))
