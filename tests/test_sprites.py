"""Frames composed as the course simulator composes them, from sprite files we write."""

import math

import numpy as np
import pytest

from arena_planners.arena import Camera, Command, RobotSpec, World, course_frame, render
from arena_planners.arena.game import sprites as sp
from arena_planners.arena.game.course_style import course_sprites
from arena_planners.arena.game.scenarios import generate

RNG = np.random.default_rng(5)


def plain_sprites(size=(640, 480)):
    """Synthetic course files: a flat background, a robot sprite that is one block of
    colour with a red square at its picture-top, an obstacle that is a blue square."""
    w, h = size
    background = np.full((h, w, 3), (200, 210, 210), np.uint8)
    robot = np.zeros((40, 20, 3), np.uint8)  # rows bottom-up: row 39 is the picture-top
    robot[2:38, 2:18] = (100, 100, 100)
    robot[30:36, 7:13] = (250, 0, 0)
    obstacle = np.zeros((21, 21, 3), np.uint8)
    obstacle[3:18, 3:18] = (0, 0, 255)
    return sp.Sprites(background, {"A": robot, "B": robot.copy()}, {"blue": obstacle})


class Stub:
    """What composing reads of a world, with any poses (even overlapping ones)."""

    def __init__(self, a, b, obstacles=(), colours=(), beams=()):
        from types import SimpleNamespace

        self.size = (640, 480)
        self.obstacles = np.array(obstacles, float).reshape(-1, 3)
        self.scenario = SimpleNamespace(colours=tuple(colours))
        self._poses = {"A": np.array(a, float), "B": np.array(b, float)}
        self.specs = {"A": RobotSpec(), "B": RobotSpec()}
        self._beams = set(beams)

    def pose(self, team):
        return self._poses[team]

    def beam(self, team):
        return (0, 0) if team in self._beams else None

    def servo_angle(self, team):
        return 0.0


def world_at(a, b, obstacles=(), colours=()):
    return Stub(a, b, obstacles, colours)


def test_an_unturned_sprite_is_copied_exactly_and_black_is_transparent():
    sprites = plain_sprites()
    world = world_at((200.5, 240.5, 0.0), (490.5, 240.5, math.pi), [(320.5, 100.5, 7.0)], ["blue"])
    frame = sp.compose(world, sprites)
    # the obstacle's square, its centre (10.5, 10.5) at the obstacle: sim pixel centres are
    # whole numbers, so sprite pixel k lands on frame pixel k - 10 + 320 (blended at its rim)
    inner = frame[100 - 5 : 100 + 6, 320 - 5 : 320 + 6]
    assert np.all(inner == (0, 0, 255))
    # far from everything: the background image, untouched
    assert np.all(frame[400:470, 300:400] == (200, 210, 210))
    # transparent corners of the obstacle sprite show the background, not black
    assert np.all(frame[100 - 10, 320 - 10] == (200, 210, 210))


def test_a_robot_sprite_is_placed_behind_its_axle_and_faces_its_heading():
    sprites = plain_sprites()
    sprites.robots["B"][30:36, 7:13] = (100, 100, 100)  # only A's red square
    for theta in (0.0, math.pi / 2, -2.0, 2.7):
        world = world_at((320.0, 240.0, theta), (140.0, 400.0, 0.0))
        frame = sp.compose(world, sprites).astype(int)
        red = (frame[..., 0] > 200) & (frame[..., 1] < 60) & (frame[..., 2] < 60)
        ys, xs = np.nonzero(red)
        centre = np.array([xs.mean() + 0.5, ys.mean() + 0.5])
        # the red square sits 12.5 rows above the sprite's centre (picture-top: forward),
        # and the sprite's centre 37 px behind the axle: 24.5 px behind it, on the heading
        expect = np.array([320.0, 240.0]) - 24.5 * np.array([math.cos(theta), math.sin(theta)])
        assert np.hypot(*(centre - expect)) < 1.0, (theta, centre, expect)


def test_the_outline_is_smoothed_with_the_kernel():
    # an obstacle at (320, 100): sim (319.5, 379.5), and its sprite's centre (10.5, 10.5):
    # sprite pixel (ki, kj) samples exactly onto sim pixel (ki + 309, kj + 369)
    sprites = plain_sprites()
    img = sprites.obstacles["blue"]
    stub = Stub((150.0, 240.0, 0.0), (490.0, 240.0, math.pi), [(320.0, 100.0, 7.0)], ["blue"])
    sim = sp.static_layer(stub, sprites).astype(int)
    bg = sprites.background.astype(int)
    before, drawn = bg.copy(), np.zeros(bg.shape[:2], bool)
    for kj in range(img.shape[0] - 1):
        for ki in range(img.shape[1] - 1):
            if img[kj : kj + 2, ki : ki + 2].any():  # a neighbour not pure black: drawn
                drawn[kj + 369, ki + 309] = True
                if img[kj, ki].any():
                    before[kj + 369, ki + 309] = img[kj, ki]
    k = np.array([[1, 2, 1], [2, 4, 2], [1, 2, 1]])
    want = before.copy()
    for j in range(360, 395):
        for i in range(300, 335):
            plus = [(j, i), (j, i + 1), (j + 1, i), (j, i - 1), (j - 1, i)]
            outline = [drawn[q] and not drawn[q[0] - 1 : q[0] + 2, q[1] - 1 : q[1] + 2].all()
                       for q in plus]  # fmt: skip
            if any(outline):
                block = before[j - 1 : j + 2, i - 1 : i + 2]
                want[j, i] = (block * k[..., None]).sum(axis=(0, 1)) // 16
    assert np.array_equal(sim[360:395, 300:335], want[360:395, 300:335])
    assert (sim[360:395, 300:335] != before[360:395, 300:335]).any()  # smoothing happened


def test_draw_order_and_the_laser():
    sprites = plain_sprites()
    sprites.robots["B"][2:38, 2:18] = (90, 90, 90)
    sprites.robots["B"][30:36, 7:13] = (90, 90, 90)
    # overlapping robots: the player's (A, by default) is drawn last, over the opponent
    stub = Stub((300.0, 240.0, 0.0), (306.0, 240.0, 0.0))
    frame = sp.compose(stub, sprites)
    assert frame[240, 266, 0] == 100  # both sprites cover it: A's grey
    assert sp.compose(stub, sprites, player="B")[240, 266, 0] == 90
    # the beam: 3 x 3 squares of pure green at each pixel along it, over everything,
    # until 3 px from the border (the simulator's beam ignores obstacles and robots)
    stub = Stub((300.0, 240.0, 0.4), (500.0, 100.0, 0.0), beams=["A"])
    frame = sp.compose(stub, sprites)
    green = set(zip(*np.nonzero(np.all(frame == (0, 255, 0), axis=2)), strict=True))
    x0, y0 = course_frame.to_course(RobotSpec().laser_point(stub.pose("A")))
    want = set()
    for r in range(5000):
        i, j = int(x0 + r * math.cos(-0.4)), int(y0 + r * math.sin(-0.4))
        if not (3 <= i <= 637 and 3 <= j <= 477):
            break
        want |= {(479 - (j + dj), i + di) for dj in (-1, 0, 1) for di in (-1, 0, 1)}
    assert green == want and len(want) > 300


def test_files_written_and_read_back_compose_the_same_frames(tmp_path):
    sprites = course_sprites()
    world = World(generate("course", 2))
    written = sp.Sprites(
        sprites.background,
        sprites.robots,
        {
            c: sprites.obstacle_image(c, r)
            for (_, _, r), c in zip(world.obstacles, world.scenario.colours, strict=True)
        },
    )
    written.save(tmp_path)
    loaded = sp.Sprites.load(tmp_path)
    assert np.array_equal(loaded.background, sprites.background)
    assert np.array_equal(render(world, sprites=tmp_path), render(world, style="course"))


def test_camera_frames_equal_composed_frames():
    world = World(generate("cluttered", 4))
    camera = Camera(world, style="course")
    for tick in range(45):
        assert np.array_equal(camera.frame(), render(world, style="course")), tick
        world.step({"A": Command(60, 90), "B": Command(30, -30)}, 1 / 30)
        if world.outcome is not None:
            break


def test_the_compiled_compositing_equals_its_twin():
    # (turns a quarter exactly too: the kernel's row spans take another branch there)
    sprites = course_sprites()
    exact = (0.0, math.pi / 2, -math.pi / 2, math.pi, 3.14159 / 2)
    # and a sprite lit to its very edges (the course's have a black margin that would hide
    # an edge pixel skipped)
    solid = RNG.integers(1, 256, (31, 47, 3)).astype(np.uint8)
    for k in range(40):
        img = sprites.robots["AB"[k % 2]] if k % 3 else sprites.obstacle_image("green", 35.5)
        if k % 4 == 3:
            img = solid
        a, b = sprites.background.copy(), sprites.background.copy()
        theta, ib, jb = RNG.uniform(-4, 4), RNG.uniform(-60, 700), RNG.uniform(-60, 540)
        if k >= 30:
            theta, ib, jb = exact[k % 5], float(round(ib)), float(round(jb))
        args = (img, theta, img.shape[1] / 2, img.shape[0] / 2, sprites.background, ib, jb)
        sp._draw(*args, a)
        sp.draw_reference(*args, b)
        assert np.array_equal(a, b), k


def test_bad_sprite_folders_name_the_problem(tmp_path):
    with pytest.raises(ValueError, match="no such folder"):
        sp.Sprites.load(tmp_path / "nothing")
    with pytest.raises(ValueError, match="background.bmp: missing"):
        sp.Sprites.load(tmp_path)
    course_sprites().save(tmp_path)
    world = World(generate("course", 0))
    with pytest.raises(ValueError, match="unknown style"):
        render(world, style="oil")


def test_a_sprite_cut_to_what_it_draws_draws_the_same_frames():
    """Robots are drawn from their sprites cut down to what they draw: the same pixels as
    the whole sprite, wide transparent margins and all."""
    sprites = plain_sprites()
    padded = {t: np.pad(img, ((30, 24), (17, 40), (0, 0))) for t, img in sprites.robots.items()}
    cut = sp.Sprites(sprites.background, padded, sprites.obstacles)
    whole = sp.Sprites(sprites.background, padded, sprites.obstacles)
    for team, img in padded.items():  # the whole sprite, its centre where it is
        whole.__dict__.setdefault("_crops", {})[team] = (img, img.shape[1] / 2, img.shape[0] / 2)
    assert cut.robot_crop("A")[0].shape < padded["A"].shape
    for _ in range(20):
        a = (*RNG.uniform((60, 60), (580, 420)), RNG.uniform(-4, 4))
        b = (*RNG.uniform((60, 60), (580, 420)), RNG.uniform(-4, 4))
        world = world_at(a, b, [(320.5, 100.5, 7.0)], ["blue"])
        assert np.array_equal(sp.compose(world, cut), sp.compose(world, whole))
