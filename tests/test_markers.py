"""Each team's own robot: marker layouts, their measurement from sprites, and vision's
poses with each team's layout."""

import math

import cv2
import numpy as np
import pytest

from arena_planners import vision
from arena_planners.arena import RobotSpec, World, render
from arena_planners.arena.game.course_style import robot_sprite
from arena_planners.arena.game.scenarios import generate
from arena_planners.core.markers import MarkerLayout

RNG = np.random.default_rng(32)
COLOURS = ((70, 180, 132), (226, 89, 75))


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def test_a_layout_turns_seen_markers_back_into_the_pose():
    for _ in range(200):
        layout = MarkerLayout(*RNG.uniform([-5, 60, -4, -4], [5, 90, 4, 4]))
        pose = np.array([*RNG.uniform((0, 0), (640, 480)), RNG.uniform(-math.pi, math.pi)])
        front, rear = layout.points(pose)
        got = layout.pose(front, rear)
        assert got[:2] == pytest.approx(pose[:2], abs=1e-9)
        assert wrap(got[2] - pose[2]) == pytest.approx(0.0, abs=1e-12)
        # closed forms: the markers' distance, and the marker line's turn from the heading
        assert math.dist(front, rear) == pytest.approx(layout.span)
        line = math.atan2(front[1] - rear[1], front[0] - rear[0])
        assert wrap(line - pose[2]) == pytest.approx(layout.heading_offset)


def test_right_is_a_quarter_turn_clockwise_on_screen():
    # heading +x in image coordinates (y down): the robot's right is +y
    front, rear = MarkerLayout(10.0, 70.0, 2.0, -3.0).points((100.0, 100.0, 0.0))
    assert front.tolist() == [110.0, 102.0] and rear.tolist() == [30.0, 97.0]


def test_bad_layouts_name_the_problem():
    with pytest.raises(ValueError, match="ahead of its rear"):
        MarkerLayout(-50.0, 40.0)
    with pytest.raises(ValueError, match="finite"):
        MarkerLayout(0.0, math.nan)
    with pytest.raises(ValueError, match="RobotSpec"):
        MarkerLayout.of("left")
    with pytest.raises(ValueError, match="marker_front \\+ marker_rear"):
        RobotSpec(marker_front=-90.0)
    with pytest.raises(ValueError, match="course has robots"):
        RobotSpec.course("C")
    with pytest.raises(ValueError, match="missing \\['B'\\]"):
        vision.perceive(np.zeros((480, 640, 3), np.uint8), "A", specs={"A": RobotSpec()})
    with pytest.raises(ValueError, match="either marker_offsets"):
        vision.perceive(
            np.zeros((480, 640, 3), np.uint8), "A", marker_offsets=(0, 80), specs=RobotSpec()
        )


def test_the_course_robots_differ_as_their_sprites_do():
    a, b = RobotSpec.course("A"), RobotSpec.course("B")
    assert a.footprint_dims == b.footprint_dims == RobotSpec().footprint_dims
    assert b.marker_front - a.marker_front > 2.5  # B's front marker ~3 px farther ahead
    assert 0.0 < b.marker_heading_offset < a.marker_heading_offset < 0.03
    assert World(generate("course", 0)).specs == {"A": a, "B": b}


def drawn_sprite(front, front_lat, rear, rear_lat, radius, ring, size=(80, 170)):
    """A sprite drawn with OpenCV's anti-aliased circles (no code shared with the course
    style's painter), rows top-down as a file holds them: markers at the given offsets from
    an axle 37 px ahead of the image centre."""
    w, h = size
    img = np.zeros((h, w, 3), np.uint8)
    cv2.rectangle(img, (6, 6), (w - 7, h - 7), (190, 196, 197), -1)
    shift = 8

    def at(ahead, right):  # picture-top forward: row = centre - ahead; column = centre + right
        return (round((w / 2 + right) * 2**shift), round((h - 1 - h / 2 - 37.0 - ahead) * 2**shift))

    for ahead, right, colour in ((front, front_lat, COLOURS[0]), (-rear, rear_lat, COLOURS[1])):
        centre = at(ahead, right)
        cv2.circle(img, centre, round(ring * 2**shift), (46, 46, 48), -1, cv2.LINE_AA, shift)
        cv2.circle(img, centre, round(radius * 2**shift), colour, -1, cv2.LINE_AA, shift)
    return img


@pytest.mark.parametrize("painter", ["opencv", "course-style"])
def test_from_sprite_recovers_known_offsets(tmp_path, painter):
    for k in range(4):
        front, front_lat, rear, rear_lat = RNG.uniform([-3, -2, 74, -2], [3, 2, 84, 2])
        radius, ring = RNG.uniform(14, 17), RNG.uniform(25, 29)
        if painter == "opencv":
            img = drawn_sprite(front, front_lat, rear, rear_lat, radius, ring)
        else:
            spec = RobotSpec(
                marker_front=front, marker_front_lateral=front_lat, marker_rear=rear,
                marker_rear_lateral=rear_lat, marker_radius=radius, ring_radius=ring,
            )  # fmt: skip
            img = np.flipud(robot_sprite(spec, COLOURS))  # the painter keeps rows bottom-up
        path = tmp_path / f"robot_{k}.bmp"
        cv2.imwrite(str(path), np.ascontiguousarray(img[:, :, ::-1]))
        got = RobotSpec.from_sprite(path, laser_offset=30.0)
        assert got.marker_front == pytest.approx(front, abs=0.1)
        assert got.marker_front_lateral == pytest.approx(front_lat, abs=0.1)
        assert got.marker_rear == pytest.approx(rear, abs=0.1)
        assert got.marker_rear_lateral == pytest.approx(rear_lat, abs=0.1)
        # (OpenCV's anti-aliased discs reach about half a pixel beyond their radius)
        slack = 0.8 if painter == "opencv" else 0.3
        assert got.marker_radius == pytest.approx(radius, abs=slack)
        assert got.ring_radius == pytest.approx(ring, abs=slack)
        assert got.laser_offset == 30.0


def test_from_sprite_refuses_what_is_not_a_robot_sprite(tmp_path):
    with pytest.raises(ValueError, match="no such sprite"):
        RobotSpec.from_sprite(tmp_path / "none.bmp")
    (tmp_path / "junk.bmp").write_bytes(b"not an image")
    with pytest.raises(ValueError, match="not a readable image"):
        RobotSpec.from_sprite(tmp_path / "junk.bmp")
    plain = tmp_path / "plain.png"
    cv2.imwrite(str(plain), np.full((100, 60, 3), 128, np.uint8))
    with pytest.raises(ValueError, match="two marker discs"):
        RobotSpec.from_sprite(plain)


def pose_errors(frames_of, seeds, specs=None):
    """Both robots' position (px) and heading (rad) errors over ``seeds``."""
    out = {"A": ([], []), "B": ([], [])}
    for seed in seeds:
        world, frame = frames_of(seed)
        scene = vision.perceive(frame, "A", specs=specs)
        for team, pose in (("A", scene.self_pose), ("B", scene.enemy_pose)):
            truth = world.pose(team)
            out[team][0].append(math.dist(pose[:2], truth[:2]))
            out[team][1].append(abs(wrap(pose[2] - truth[2])))
    return out


@pytest.mark.parametrize("style", ["course", "flat"])
def test_each_course_robot_is_seen_where_it_is(style):
    """Frames drawn with each team's own marker layout (the course's two robots): every
    pose within 1 px and 0.01 rad, the median within 0.5 px."""

    def frames(seed):
        world = World(generate("course" if seed % 2 else "contested", seed))
        return world, render(world, style=style)

    for team, (position, heading) in pose_errors(frames, range(12)).items():
        assert max(position) <= 1.0 and max(heading) <= 0.01, team
        assert np.median(position) <= 0.5, team


def test_vision_uses_each_teams_own_layout():
    """Seen with one layout for both robots, the course's robot B is off by the difference
    of the two sprites (about 2.5 px); with its own, it is not."""

    def frames(seed):
        world = World(generate("course", seed))
        return world, render(world)

    own = pose_errors(frames, range(4))
    shared = pose_errors(frames, range(4), specs=RobotSpec.course("A"))
    assert max(own["B"][0]) < 0.1 and min(shared["B"][0]) > 2.0
    assert shared["A"][0] == pytest.approx(own["A"][0], abs=1e-9)  # A's layout is A's
