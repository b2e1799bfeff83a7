"""Vision against the renderer's ground truth (course report section 2)."""

import math

import numpy as np
import pytest

from arena_planners import arena, vision
from arena_planners.arena import Command, RobotSpec, Scenario, World, render
from arena_planners.arena.compare.perception_eval import evaluate
from arena_planners.arena.game.scenarios import families, generate
from arena_planners.vision import perception
from arena_planners.vision.noise import noise_level

STYLES = ("course", "flat")


def frames(family, seeds, noise=0.0, lighting=0.0, style="course"):
    for seed in seeds:
        world = World(generate(family, seed))
        yield world, render(world, noise=noise, lighting=lighting, seed=seed, style=style)


def summary(family, seeds, noise=0.0, lighting=0.0, style="course"):
    ident = total = spurious = 0
    pos, head, centre, radius = [], [], [], []
    for world, frame in frames(family, seeds, noise, lighting, style):
        e = evaluate(vision.perceive(frame, "A"), world, "A")
        ident, total, spurious = ident + e.identified, total + e.objects, spurious + e.spurious
        pos += [e.self_position, e.enemy_position]
        head += [e.self_heading, e.enemy_heading]
        centre += e.centre_errors
        radius += e.radius_errors
    return ident / total, spurious, np.array(pos), np.array(head), centre, radius


@pytest.mark.parametrize("style", STYLES)
@pytest.mark.parametrize("family", families())
def test_noise_free_frames_meet_the_goals(family, style):
    ident, spurious, pos, head, centre, radius = summary(family, range(12), style=style)
    assert ident == 1.0
    assert spurious == 0  # trap seed 3 (course look): a wall corner seen in two lobes
    assert not np.isnan(pos).any()
    assert np.median(pos) <= 0.3 and np.median(head) <= 0.005
    assert np.median(radius) <= 0.5 and np.median(centre) <= 0.3


@pytest.mark.parametrize("seed", [35, 40])
def test_half_hidden_discs_in_a_corridor_wall_keep_their_size(seed):
    # the corridor's walls are chains of discs each half under the next; the edge fit,
    # seeded deep in a disc's visible crescent, settled on its near arcs (these seeds: 7-8
    # discs a frame 1.1-4.6 px small and 2-8 px off) before it ran its bands again
    ident, spurious, _, _, centre, radius = summary("corridor", [seed])
    assert ident == 1.0 and spurious == 0
    assert max(radius) < 0.5 and max(centre) < 1.0


@pytest.mark.parametrize("style", STYLES)
@pytest.mark.parametrize("family", families())
def test_noise_and_lighting_meet_the_goals(family, style):
    ident, _, pos, _, _, _ = summary(family, range(12), noise=8.0, lighting=0.3, style=style)
    assert ident >= 0.99  # the goal is 99.5 % over 500 frames (benchmarks/vision)
    assert np.nanmedian(pos) <= 1.0


def course_printout_scene():
    sc = Scenario(
        np.array([[300.0, 200.0, 35.5], [400.0, 300.0, 35.5], [118.2, 118.2, 20.0]]),
        ("blue", "black", "red"),
        {"A": [148.4, 347.4, 0.996], "B": [449.3, 147.6, -1.717]},
    )
    return World(sc)


@pytest.mark.parametrize("style", STYLES)
def test_the_course_report_printout(style):
    world = course_printout_scene()
    scene = vision.perceive(render(world, style=style), "A")
    text = scene.report([(100, 100), (300, 200)])
    assert text.startswith("found 7 objects")
    lines = text.splitlines()
    own = next(ln for ln in lines if ln.startswith("self_position: "))
    enemy = next(ln for ln in lines if ln.startswith("enemy_position: "))
    assert [float(v) for v in own.split(":")[1].split(",")[:3]] == pytest.approx(
        [148.4, 347.4, 0.996], abs=0.05
    )
    assert [float(v) for v in enemy.split(":")[1].split(",")[:3]] == pytest.approx(
        [449.3, 147.6, -1.717], abs=0.05
    )
    assert "is 100, 100 free? 1" in lines and "is 300, 200 free? 0" in lines


@pytest.mark.parametrize("style", STYLES)
def test_same_colour_marker_and_obstacle_side_by_side(style):
    # A's red rear marker 25 px from a red obstacle of the same radius as a marker
    sc = Scenario(
        np.array([[200.0 - 40.0, 240.0 - 41.0 - 20.0, 15.0]]),
        ("red",),
        {"A": [200.0, 240.0, 0.0], "B": [520.0, 240.0, math.pi]},
    )
    world = World(sc)
    scene = vision.perceive(render(world, style=style), "A")
    kinds = sorted(o.kind for o in scene.objects if o.colour == "red")
    assert kinds == ["obstacle", "own_rear"]
    assert scene.obstacles[:, :2] == pytest.approx(np.array([[160.0, 179.0]]), abs=0.05)
    assert scene.self_pose == pytest.approx([200.0, 240.0, 0.0], abs=0.05)


@pytest.mark.parametrize("style", STYLES)
def test_every_palette_colour_as_an_obstacle(style):
    names = list(vision.Palette().obstacles)
    obstacles = np.array([[120.0 + 100 * i, 90.0, 30.0] for i in range(len(names))])
    world = World(Scenario(obstacles, tuple(names), {"A": [150, 330, 0.3], "B": [480, 330, 2]}))
    scene = vision.perceive(render(world, noise=6, lighting=0.2, seed=1, style=style), "A")
    obs = sorted((o for o in scene.objects if o.kind == "obstacle"), key=lambda o: o.centroid[0])
    assert [o.colour for o in obs] == names
    assert np.array([o.radius for o in obs]) == pytest.approx(30.0, abs=0.6)


@pytest.mark.parametrize("style", STYLES)
def test_robot_partly_out_of_the_frame(style):
    # B's rear marker is half outside the right edge after backing there
    sc = Scenario(np.zeros((0, 3)), (), {"A": [150, 240, 0], "B": [520, 240, math.pi]})
    world = World(sc)
    world.step({"B": Command(-100, -100)}, 0.36)  # the rear marker's centre at 636: out
    assert world.outcome.kind == "out_of_bounds"
    frame = render(world, style=style)
    pose = world.pose("B")
    scene = vision.perceive(frame, "A")
    assert scene.enemy_pose is not None
    assert scene.enemy_pose[:2] == pytest.approx(pose[:2], abs=0.5)
    assert scene.self_pose == pytest.approx(world.pose("A"), abs=0.1)


@pytest.mark.parametrize("style", STYLES)
def test_robot_wholly_gone_gives_none_with_a_reason(style):
    sc = Scenario(
        np.array([[320.0, 240.0, 35.5]]), ("green",), {"A": [150, 240, 0], "B": [500, 240, 0]}
    )
    frame = render(World(sc), style=style)
    frame[:, 400:] = vision.Palette().background  # B cut out of the picture
    scene = vision.perceive(frame, "A")
    assert scene.enemy_pose is None and "no marker" in scene.enemy_reason
    assert scene.self_pose is not None
    empty = np.full((480, 640, 3), vision.Palette().background, dtype=np.uint8)
    blank = vision.perceive(empty)
    assert blank.self_pose is None and blank.enemy_pose is None and blank.objects == ()


@pytest.mark.parametrize("style", STYLES)
def test_the_laser_beam_is_not_an_object(style):
    sc = Scenario(
        np.array([[320.0, 120.0, 35.5]]), ("orange",), {"A": [120, 300, -0.2], "B": [520, 380, 2.5]}
    )
    world = World(sc, spec=RobotSpec(shots=2))
    world.step({"A": Command(fire=True)}, 0.05)  # beam across the frame, past B
    frame = render(world, style=style)
    assert world.beam("A") is not None
    scene = vision.perceive(frame, "A", specs=world.specs)
    e = evaluate(scene, world)
    assert e.identified == e.objects == 5 and e.spurious == 0
    assert e.self_position < 0.3


@pytest.mark.parametrize("style", STYLES)
def test_team_b_point_of_view(style):
    world = World(generate("course", 4))
    scene = vision.perceive(render(world, style=style), "B")
    assert scene.self_pose == pytest.approx(world.pose("B"), abs=0.1)
    assert scene.enemy_pose == pytest.approx(world.pose("A"), abs=0.1)
    assert evaluate(scene, world, "B").identified == evaluate(scene, world, "B").objects


@pytest.mark.parametrize("style", STYLES)
def test_a_users_palette(style):
    palette = vision.Palette(
        background=(230, 230, 230),
        body=(120, 120, 130),
        markers={"A": ((200, 40, 200), (40, 200, 40)), "B": ((250, 200, 0), (0, 90, 255))},
        obstacles={"brown": (140, 70, 20), "black": (20, 20, 20)},
    )
    sc = Scenario(
        np.array([[320.0, 240.0, 30.0]]), ("black",), {"A": [150, 300, 0.5], "B": [480, 150, -2.0]}
    )
    world = World(sc)
    frame = render(world, palette=palette, style=style)
    scene = vision.perceive(frame, "A", palette=palette)
    assert scene.self_pose == pytest.approx(world.pose("A"), abs=0.1)
    assert scene.enemy_pose == pytest.approx(world.pose("B"), abs=0.1)
    # (the course look's obstacles have hard edges, smoothed as the simulator does: 0.2 px)
    tol = 0.2 if style == "course" else 0.1
    assert scene.obstacles == pytest.approx(np.array([[320.0, 240.0, 30.0]]), abs=tol)
    # the default palette does not see this robot's markers as ours
    assert vision.perceive(frame, "A").self_pose is None


@pytest.mark.parametrize("style", STYLES)
def test_marker_offsets_move_the_pose_point(style):
    world = World(generate("course", 2), RobotSpec())  # markers 0 and 80 px from the axle
    scene = vision.perceive(render(world, style=style), "A", marker_offsets=(60.0, 20.0))
    front = RobotSpec().marker_points(world.pose("A"))[0]
    heading = world.pose("A")[2]
    expected = front - 60.0 * np.array([math.cos(heading), math.sin(heading)])
    assert scene.self_pose[:2] == pytest.approx(expected, abs=0.1)


@pytest.mark.parametrize("style", STYLES)
def test_free_space_query_matches_the_obstacle_circles(style):
    world = World(generate("cluttered", 3))
    scene = vision.perceive(render(world, style=style), "A")
    ys, xs = np.mgrid[0:480, 0:640] + 0.5
    inside = np.zeros((480, 640), bool)
    for x, y, r in world.obstacles:
        inside |= np.hypot(xs - x, ys - y) < r
    disagree = (scene.free_mask == inside).mean()  # free == inside is the error
    assert disagree < 0.001
    assert scene.is_free(-1, 10) is False


@pytest.mark.parametrize(
    ("frame", "message"),
    [
        (np.zeros((480, 640, 3), np.float32), "dtype uint8"),
        (np.zeros((480, 640), np.uint8), r"shape \(H, W, 3\)"),
        (np.zeros((480, 640, 4), np.uint8), r"shape \(H, W, 3\)"),
        (np.zeros((0, 0, 3), np.uint8), "empty"),
        ([[1, 2, 3]], "numpy array"),
    ],
)
def test_wrong_input_is_a_clear_error(frame, message):
    with pytest.raises(ValueError, match=message):
        vision.perceive(frame)


def test_unknown_team():
    with pytest.raises(ValueError, match="unknown team 'C'"):
        vision.perceive(np.zeros((48, 64, 3), np.uint8), team="C")


def test_perceive_is_pure():
    world = World(arena.game.scenarios.generate("trap", 1))
    frame = render(world, noise=8, lighting=0.3, seed=2)
    before = frame.copy()
    a, b = vision.perceive(frame), vision.perceive(frame)
    assert np.array_equal(frame, before)
    assert np.array_equal(a.obstacles, b.obstacles) and a.objects == b.objects


@pytest.mark.parametrize("seed", [56, 88])
def test_a_marker_near_its_robots_front_stays_a_marker_under_heavy_noise(seed):
    # flat look, noise 16: the front marker fails the whole-disc test and takes the general
    # path, whose ring round it reaches pixels outside the region's cells; those are not
    # looked at, and must not count as background (they had made it an obstacle)
    world = World(generate("course", seed))
    frame = render(world, noise=16, lighting=0.3, seed=seed, style="flat")
    e = evaluate(vision.perceive(frame, "A"), world, "A")
    assert e.identified == e.objects and e.spurious == 0 and e.phantoms == 0


@pytest.mark.parametrize("sigma", [4.0, 8.0, 16.0])
def test_the_noise_estimate_is_the_cameras(sigma):
    """Gaussian noise of a known deviation over a flat-style frame (noise-free without it),
    with objects, lighting and edges in it: the estimate is within 5 %."""
    world = World(generate("cluttered", 2))
    assert noise_level(render(world, style="flat")) < 0.1
    got = noise_level(render(world, noise=sigma, lighting=0.3, seed=1, style="flat"))
    assert got == pytest.approx(sigma, rel=0.05)


def test_a_noisy_camera_keeps_whole_discs_on_the_fast_path():
    """At noise 16 a sixth of a disc's pixels stray more than 30 grey levels from its mix:
    the mix test widens with the measured noise, so lone discs stay whole discs (at the
    fixed 30 every disc of these frames takes the general path; widened, a few do)."""
    world = World(generate("course", 0))
    assert vision.perceive(render(world), "A").stats["general_path"] == 0
    scenes = [
        vision.perceive(render(world, noise=16, lighting=0.3, seed=seed), "A") for seed in range(6)
    ]
    scene = scenes[0]
    assert scene.stats["noise"] == pytest.approx(16.0, rel=0.1)
    discs = sum(len(s.objects) for s in scenes)
    assert discs == 30
    assert sum(s.stats["general_path"] for s in scenes) <= discs // 4
    assert perception.mix_residual(scene.stats["noise"]) > 50
    assert perception.mix_residual(2.0) == 30.0
