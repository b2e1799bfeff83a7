"""The camera frame: colours where the world says they are, background elsewhere."""

import math

import numpy as np
import pytest

from arena_planners.arena import Camera, Command, RobotSpec, World, render
from arena_planners.vision import Palette

#: these tests check the flat drawing pixel by pixel (the course look: test_sprites.py)
STYLE = "flat"

PAL = Palette()


def px(frame, x, y):
    """The pixel holding world point (x, y): origin at the top-left pixel's corner."""
    return tuple(int(c) for c in frame[int(math.floor(y)), int(math.floor(x))])


def test_frame_shape_and_dtype(scenario_factory):
    frame = render(World(scenario_factory()), style=STYLE)
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8


def test_markers_body_obstacle_and_background_colours(scenario_factory):
    sc = scenario_factory(
        a=(150.3, 300.7, 0.4),
        b=(480.2, 140.9, -2.0),
        obstacles=[(320.0, 240.0, 35.5), (500.0, 400.0, 20.0)],
        colours=("blue", "black"),
    )
    world = World(sc)
    frame = render(world, style=STYLE)
    spec = RobotSpec()
    for team in ("A", "B"):
        front, rear = spec.marker_points(world.pose(team))
        assert px(frame, *front) == PAL.markers[team][0]
        assert px(frame, *rear) == PAL.markers[team][1]
        # the footprint's centre, on the body axis behind the front marker: body grey
        assert px(frame, *spec.footprint_centre(world.pose(team))) == PAL.body
    assert px(frame, 320.0, 240.0) == PAL.obstacles["blue"]
    assert px(frame, 320.0 + 30.0, 240.0) == PAL.obstacles["blue"]
    assert px(frame, 500.0, 400.0) == PAL.obstacles["black"]
    # background everywhere far from every object
    mask = np.ones((480, 640), bool)
    ys, xs = np.mgrid[0:480, 0:640] + 0.5
    for x, y, r in sc.obstacles:
        mask &= np.hypot(xs - x, ys - y) > r + 1.5
    for team in ("A", "B"):
        cx, cy = spec.footprint_centre(world.pose(team))
        mask &= np.hypot(xs - cx, ys - cy) > math.hypot(spec.length, spec.width) / 2 + 1.5
    assert np.all(frame[mask] == PAL.background)


def test_subpixel_disc_edge(scenario_factory):
    # a disc edge at x = 340.5 exactly: the pixel left of it is inside, right of it outside
    sc = scenario_factory(obstacles=[(300.0, 240.0, 40.5)], colours=("black",))
    frame = render(World(sc), style=STYLE)
    assert px(frame, 339.2, 240.0) == PAL.obstacles["black"]
    assert px(frame, 341.8, 240.0) == PAL.background


def test_laser_beam_is_drawn_while_shown(scenario_factory):
    world = World(
        scenario_factory(a=(150.0, 400.0, 0.0), b=(490.0, 80.0, math.pi)), spec=RobotSpec(shots=2)
    )
    world.step({"A": Command(fire=True)}, 0.05)
    frame = render(world, style=STYLE)
    assert px(frame, 300.0, 400.0) == PAL.laser  # the beam runs along y = 400
    for _ in range(25):
        world.step({}, 0.05)
    assert px(render(world, style=STYLE), 300.0, 400.0) == PAL.background  # gone after 1 s


def test_noise_and_lighting_are_seeded(scenario_factory):
    world = World(scenario_factory())
    a = render(world, noise=8.0, lighting=0.3, seed=1, style=STYLE)
    b = render(world, noise=8.0, lighting=0.3, seed=1, style=STYLE)
    c = render(world, noise=8.0, lighting=0.3, seed=2, style=STYLE)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    clean = render(world, style=STYLE).astype(float)
    noisy = render(world, noise=8.0, seed=3, style=STYLE).astype(float)
    assert np.std(noisy - clean) == pytest.approx(8.0, rel=0.1)
    lit = render(world, lighting=0.3, seed=3, style=STYLE).astype(float)
    ratio = lit[..., 1] / clean[..., 1]
    assert 0.8 < ratio.min() < 0.9 and 1.1 < ratio.max() < 1.2  # +-15 %, smooth
    with pytest.raises(ValueError, match="noise"):
        render(world, noise=-1, style=STYLE)


@pytest.mark.parametrize("r", [15.0, 20.3, 35.5])
def test_disc_area_and_centroid_are_exact(scenario_factory, r):
    # the coverage (how far each pixel moved from background to the obstacle colour) sums
    # to pi r^2 and is centred on the disc's centre
    x, y = 320.37, 236.81
    frame = render(World(scenario_factory(obstacles=[(x, y, r)], colours=("black",))), style=STYLE)
    bg, ob = np.array(PAL.background, float), np.array(PAL.obstacles["black"], float)
    patch = frame[150:330, 230:410].astype(float)
    cover = ((bg - patch) / (bg - ob)).mean(axis=2)
    ys, xs = np.mgrid[150:330, 230:410] + 0.5
    area = cover.sum()
    assert area == pytest.approx(math.pi * r * r, rel=2e-3)
    assert (cover * xs).sum() / area == pytest.approx(x, abs=0.01)
    assert (cover * ys).sum() / area == pytest.approx(y, abs=0.01)


def test_camera_frames_equal_render_and_changes_stay_in_their_boxes(scenario_factory):
    """The incremental camera draws exactly what ``render`` draws, frame after frame
    (robots turning, crossing the image edge, the beam on and off), and every pixel that
    differs from the previous frame lies in a ``changed`` box."""
    world = World(
        scenario_factory(
            a=(120.0, 400.0, 0.0),
            b=(500.0, 90.0, math.pi),
            obstacles=[(320.0, 240.0, 35.5)],
            colours=("green",),
        ),
        spec=RobotSpec(shots=3),
    )
    camera = Camera(world, style=STYLE)
    previous = None
    for tick in range(60):
        frame = camera.frame()
        assert np.array_equal(frame, render(world, style=STYLE)), tick
        if previous is not None:
            differs = np.zeros(frame.shape[:2], bool)
            differs |= (frame != previous).any(axis=2)
            covered = np.zeros_like(differs)
            for x0, y0, x1, y1 in camera.changed:
                covered[y0:y1, x0:x1] = True
            assert not (differs & ~covered).any(), tick
            assert differs.any()
        previous = frame.copy()
        fire = tick in (5, 40)
        world.step({"A": Command(90.0, 60.0, fire=fire), "B": Command(-40.0, 70.0)}, 1 / 30)
        if world.outcome is not None:
            break
    assert tick > 20


def test_camera_with_noise_matches_render(scenario_factory):
    world = World(scenario_factory())
    camera = Camera(world, style=STYLE)
    a = camera.frame(noise=8.0, lighting=0.3, seed=4)
    assert np.array_equal(a, render(world, noise=8.0, lighting=0.3, seed=4, style=STYLE))
    assert camera.changed == [(0, 0, 640, 480)]
    assert np.array_equal(camera.frame(), render(world, style=STYLE))  # the clean buffer survives
    with pytest.raises(ValueError, match="noise"):
        camera.frame(noise=-1)


def test_a_lighting_seed_keeps_the_light_while_the_noise_changes(scenario_factory):
    world = World(scenario_factory())
    camera = Camera(world, style=STYLE)
    lit = [camera.frame(lighting=0.3, seed=s, lighting_seed=7) for s in (1, 2)]
    assert np.array_equal(lit[0], lit[1])  # the same light, whatever the frame's seed
    assert not np.array_equal(lit[0], camera.frame(lighting=0.3, seed=1))  # (drawn from 1)
    noisy = [camera.frame(noise=8.0, lighting=0.3, seed=s, lighting_seed=7) for s in (1, 2)]
    assert not np.array_equal(noisy[0], noisy[1])  # fresh noise each frame
    # render gives the same frame
    assert np.array_equal(
        noisy[1], render(world, noise=8.0, lighting=0.3, seed=2, lighting_seed=7, style=STYLE)
    )
