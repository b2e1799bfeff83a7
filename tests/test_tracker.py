"""vision.Tracker against vision.perceive on the same video frames."""

import math

import numpy as np
import pytest

from arena_planners import vision
from arena_planners.arena import Camera, Command, RobotSpec, World
from arena_planners.arena.game.scenarios import generate


def video(world, commands, ticks, fire_at=()):
    camera = Camera(world)
    for tick in range(ticks):
        yield tick, camera.frame()
        cmd = dict(commands)
        if tick in fire_at:
            cmd["A"] = Command(cmd["A"].left, cmd["A"].right, fire=True)
        world.step(cmd, 1 / 30)
        if world.outcome is not None:
            return


def same_scene(a, b, tol=0.03, radius_tol=0.4):
    """Marker centres within ``tol`` px (the two fits start from different seeds: a full
    look's from the detection grid, the tracker's from the last frame), their radii within
    ``radius_tol`` (a full look may fit a marker on the general path's coverage map where
    the tracker refits it whole, and on the course's shaded background the two read its
    edge differently); obstacles (kept from the last full look, while a robot moving beside
    one nudges its fit) within 0.2 px."""
    assert [o.kind for o in a.objects] == [o.kind for o in b.objects]
    for p, q in zip(a.objects, b.objects, strict=True):
        t = 0.2 if p.kind == "obstacle" else tol
        assert math.dist(p.centroid, q.centroid) < t
        assert abs(p.radius - q.radius) < (0.2 if p.kind == "obstacle" else radius_tol)
    for pa, pb in ((a.self_pose, b.self_pose), (a.enemy_pose, b.enemy_pose)):
        assert (pa is None) == (pb is None)
        if pa is not None:
            assert np.hypot(*(pa[:2] - pb[:2])) < tol
            assert abs(math.remainder(pa[2] - pb[2], 2 * math.pi)) < 1e-3


@pytest.mark.parametrize("family, seed", [("course", 1), ("course", 4), ("cluttered", 2)])
def test_tracked_scenes_are_the_perceived_ones(family, seed):
    world = World(generate(family, seed), spec=RobotSpec(shots=2))
    tracker = vision.Tracker("A", refresh=30)
    commands = {"A": Command(40.0, 55.0), "B": Command(-35.0, -20.0)}
    n = 0
    for _, frame in video(world, commands, 90, fire_at=(20,)):
        # while A's green beam (2 px wide) crosses its own green front marker, a few
        # percent of the disc's support is beam, and its fit depends on where it is
        # seeded: the two agree to 0.3 px then
        beam = world.beam("A") is not None
        same_scene(tracker.track(frame), vision.perceive(frame, "A"), 0.3 if beam else 0.03)
        n += 1
    assert n > 30
    assert tracker.full_looks < tracker.frames / 3  # it did follow, not look every time


def test_up_to_the_image_edge(scenario_factory):
    sc = scenario_factory(
        a=(150.0, 240.0, 0.0), b=(540.0, 252.0, 0.0), obstacles=[(320.0, 240.0, 35.5)]
    )
    world = World(sc)
    tracker = vision.Tracker("A", refresh=1000)
    commands = {"A": Command(), "B": Command(100.0, 100.0)}  # B drives out on the right
    for _, frame in video(world, commands, 60):
        same_scene(tracker.track(frame), vision.perceive(frame, "A"))
    assert world.outcome is not None and world.outcome.kind == "out_of_bounds"
    assert tracker.full_looks == 1


def test_refresh_is_validated():
    with pytest.raises(ValueError, match="refresh"):
        vision.Tracker(refresh=0)


def test_markers_overtaking_in_the_object_order(scenario_factory):
    # spinning in place, A's front and rear markers swap places in the objects' (y, x)
    # order twice a turn, and pass the obstacle's row: the tracker renumbers them as a
    # full look would, without looking at the whole frame again
    # (the front marker is at the axle: only the rear one circles; the tail's 120 px
    # swing clears the obstacle)
    sc = scenario_factory(
        a=(200.0, 250.0, 0.0), b=(480.0, 150.0, 0.0), obstacles=[(360.0, 290.0, 30.0)]
    )
    world = World(sc)
    tracker = vision.Tracker("A", refresh=1000)
    commands = {"A": Command(-60.0, 60.0), "B": Command()}
    orders = set()
    for _, frame in video(world, commands, 150):
        tracked, perceived = tracker.track(frame), vision.perceive(frame, "A")
        same_scene(tracked, perceived)
        assert [o.label for o in tracked.objects] == list(range(len(tracked.objects)))
        orders.add(tuple(o.kind for o in tracked.objects))
    assert len(orders) >= 3  # the order did change
    assert tracker.full_looks == 1


@pytest.mark.parametrize("seed", [2, 4])
def test_it_follows_under_a_match_s_noise_and_light(seed):
    # a match's frames: fresh noise each frame, the same light all match (the light drawn
    # anew each frame made the tracker look at the whole frame nearly every time; on seed 4
    # the markers, too bright in the light fitted to the shaded background, failed the
    # whole-disc test under noise, and it looked in full every frame)
    world = World(generate("course", seed))
    camera = Camera(world)
    tracker = vision.Tracker("A", refresh=30)
    commands = {"A": Command(8.0, 9.0), "B": Command(-6.0, -5.0)}
    for tick in range(60):
        frame = camera.frame(noise=8.0, lighting=0.3, seed=tick, lighting_seed=seed)
        scene = tracker.track(frame)
        assert scene.self_pose is not None and scene.enemy_pose is not None
        world.step(commands, 1 / 30)
    assert tracker.full_looks <= 4
