"""Pulse-width mapping, wheel saturation and the laser servo's slew."""

import math

import numpy as np
import pytest

from arena_planners.arena import Command, RobotSpec, World


@pytest.mark.parametrize(
    ("pw_l", "pw_r", "left", "right"),
    [
        (1000, 2000, 100.0, 100.0),  # full ahead: the left servo is mirrored
        (1500, 1500, 0.0, 0.0),  # neutral
        (2000, 1000, -100.0, -100.0),  # full astern
        (1000, 1000, 100.0, -100.0),  # spin in place: left ahead, right astern
        (1250, 1750, 50.0, 50.0),
    ],
)
def test_pulse_width_mapping(pw_l, pw_r, left, right):
    cmd = Command.from_pulse_widths(pw_l, pw_r, 1500, 0, v_max=100.0)
    assert (cmd.left, cmd.right) == pytest.approx((left, right))
    assert cmd.laser_angle == 0.0 and cmd.fire is False


def test_laser_pulse_width_and_fire_flag():
    assert Command.from_pulse_widths(1500, 1500, 1000, 1).laser_angle == pytest.approx(-math.pi / 2)
    assert Command.from_pulse_widths(1500, 1500, 2000, 1).laser_angle == pytest.approx(math.pi / 2)
    assert Command.from_pulse_widths(1500, 1500, 2000, 1).fire is True


def test_pulse_widths_saturate_like_a_servo():
    cmd = Command.from_pulse_widths(500, 2600, 2500, 0, v_max=80.0)
    assert (cmd.left, cmd.right) == pytest.approx((80.0, 80.0))
    assert cmd.laser_angle == pytest.approx(math.pi / 2)


def test_bad_command_values_are_rejected():
    with pytest.raises(ValueError, match="left"):
        Command(float("nan"), 0.0)
    with pytest.raises(ValueError, match="pw_r"):
        Command.from_pulse_widths(1500, float("inf"), 1500, 0)


def test_wheel_speeds_saturate_to_max(scenario_factory):
    world = World(
        scenario_factory(a=(150.0, 240.0, 0.0), b=(540.0, 80.0, 0.0)),
        spec=RobotSpec(max_wheel_speed=60.0),
    )
    world.step({"A": Command(500.0, 500.0)}, 1.0)
    assert world.pose("A")[0] == pytest.approx(210.0)


def test_per_robot_max_speed(scenario_factory):
    specs = {"A": RobotSpec(max_wheel_speed=30.0), "B": RobotSpec()}
    world = World(scenario_factory(a=(150.0, 240.0, 0.0), b=(400.0, 80.0, 0.0)), spec=specs)
    world.step({"A": Command(100, 100), "B": Command(100, 100)}, 1.0)
    assert world.pose("A")[0] == pytest.approx(180.0)
    assert world.pose("B")[0] == pytest.approx(500.0)


def test_servo_slews_at_its_rate_and_saturates(scenario_factory):
    world = World(scenario_factory())
    world.step({"A": Command(laser_angle=3.0)}, 0.1)
    assert world.servo_angle("A") == pytest.approx(0.35)  # 3.5 rad/s * 0.1 s
    for _ in range(10):
        world.step({"A": Command(laser_angle=3.0)}, 0.1)
    assert world.servo_angle("A") == pytest.approx(math.pi / 2)  # saturated target
    world.step({"A": Command(laser_angle=-math.pi / 2)}, 0.2)
    assert world.servo_angle("A") == pytest.approx(math.pi / 2 - 0.7)


def test_spec_validation_names_the_field():
    with pytest.raises(ValueError, match="wheel_base"):
        RobotSpec(wheel_base=-1)
    with pytest.raises(ValueError, match="shots"):
        RobotSpec(shots=-1)


def test_spec_geometry_is_the_course_robot():
    spec = RobotSpec()
    # the footprint reaches 28 px ahead of the axle and 112 px behind it, 84 px wide
    corners = spec.corners((0.0, 0.0, 0.0))
    assert np.allclose(corners, [[28, 42], [-112, 42], [-112, -42], [28, -42]])
    assert spec.circumscribed_radius == pytest.approx(math.hypot(112, 42))  # the tail's swing
    assert spec.footprint_centre((0.0, 0.0, math.pi / 2)) == pytest.approx((0.0, -42.0))
    # the axle is at the front marker, the rear one 80 px behind it
    front, rear = spec.marker_points((10.0, 20.0, math.pi / 2))
    assert front == pytest.approx([10.0, 20.0]) and rear == pytest.approx([10.0, -60.0])
    assert spec.laser_point((0.0, 0.0, 0.0)) == pytest.approx([31.0, 0.0])


def test_a_robot_centred_on_its_axle_stays_available():
    centred = RobotSpec(axle_offset=0.0)
    assert np.allclose(
        centred.corners((0.0, 0.0, 0.0)), [[70, 42], [-70, 42], [-70, -42], [70, -42]]
    )
    assert centred.circumscribed_radius == pytest.approx(math.hypot(70, 42))
    old = RobotSpec.centred()
    assert (old.length, old.width, old.axle_offset, old.ring_radius) == (138, 82, 0, 0)
    assert old.marker_points((0.0, 0.0, 0.0))[0] == pytest.approx([40.0, 0.0])
    with pytest.raises(ValueError, match="ring_radius"):
        RobotSpec(ring_radius=10.0)


def test_covering_discs_hold_the_footprint_and_little_more():
    spec = RobotSpec()
    rng = np.random.default_rng(4)
    for _ in range(20):
        pose = np.array([*rng.uniform(100, 400, 2), rng.uniform(-math.pi, math.pi)])
        discs = spec.covering_discs(pose)
        # every point of the footprint (its corners, edges and inside) is in some disc
        u, v = np.meshgrid(np.linspace(0, 1, 15), np.linspace(0, 1, 9))
        c = spec.corners(pose)
        pts = c[0] + u.reshape(-1, 1) * (c[1] - c[0]) + v.reshape(-1, 1) * (c[3] - c[0])
        d = np.hypot(pts[:, None, 0] - discs[:, 0], pts[:, None, 1] - discs[:, 1])
        assert np.all((d <= discs[:, 2] + 1e-9).any(axis=1))
        # and reach at most r - w/2 (the slice's bulge) beyond its long sides
        assert discs[0, 2] == pytest.approx(math.hypot(spec.length / 6, spec.width / 2))
        grown = spec.covering_discs(pose, margin=5.0)
        assert np.allclose(grown[:, 2], discs[:, 2] + 5.0) and np.allclose(
            grown[:, :2], discs[:, :2]
        )
