"""The arena's rules: collisions without tunnelling, bounds, the laser, outcomes."""

import math

import numpy as np
import pytest

from arena_planners.arena import Command, RobotSpec, World

SPEC = RobotSpec()
HALF_L, HALF_W = SPEC.length / 2, SPEC.width / 2
FRONT = SPEC.axle_offset + HALF_L  # the footprint's front face, ahead of the axle (28 px)
REAR = HALF_L - SPEC.axle_offset  # its rear face, behind the axle (112 px)


def test_long_step_towards_obstacle_is_cut_at_contact(scenario_factory):
    # A drives +x at 100 px/s for 10 s (1000 px) at a disc 200 px ahead: no tunnelling.
    sc = scenario_factory(
        a=(150.0, 240.0, 0.0), b=(560.0, 80.0, 0.0), obstacles=[(400.0, 240.0, 20.0)]
    )
    world = World(sc)
    events = world.step({"A": Command(100.0, 100.0)}, 10.0)
    x = world.pose("A")[0]
    contact_x = 400.0 - 20.0 - FRONT  # front face touches the disc
    assert contact_x - 0.1 <= x <= contact_x
    kinds = [e.kind for e in events]
    assert kinds == ["collision"]
    assert events[0].cause == "obstacle" and events[0].obstacle == 0
    assert events[0].time == pytest.approx((contact_x - 150.0) / 100.0, abs=2e-3)


def test_thin_obstacle_is_not_tunnelled_through(scenario_factory):
    # A small disc well inside the path of a 2 s step.
    sc = scenario_factory(
        a=(150.0, 100.0, 0.0), b=(490.0, 400.0, 0.0), obstacles=[(310.0, 100.0, 3.0)]
    )
    world = World(sc)
    world.step({"A": Command(100.0, 100.0)}, 2.0)
    assert world.pose("A")[0] < 310.0 - 3.0 - FRONT + 1e-9
    assert world.collisions("A") == 1


def test_turning_corner_collides(scenario_factory):
    # Spinning in place about the axle swings the tail through the circumscribed disc
    # (119.6 px): a small disc 115 px from the axle, clear of the footprint at the start,
    # beside the tail, stops the turn
    phi = math.radians(-150.0)
    sc = scenario_factory(
        a=(200.0, 240.0, 0.0),
        b=(540.0, 80.0, 0.0),
        obstacles=[(200.0 + 115 * math.cos(phi), 240.0 + 115 * math.sin(phi), 3.0)],
    )
    world = World(sc)
    world.step({"A": Command(-100.0, 100.0)}, 1.0)
    assert world.collisions("A") == 1
    assert 0.0 < world.pose("A")[2] < 1.0


def test_pushing_against_an_obstacle_counts_once_and_can_back_away(scenario_factory):
    sc = scenario_factory(
        a=(150.0, 240.0, 0.0), b=(560.0, 80.0, 0.0), obstacles=[(350.0, 240.0, 20.0)]
    )
    world = World(sc)
    for _ in range(5):
        world.step({"A": Command(100.0, 100.0)}, 1.0)
    assert world.collisions("A") == 1
    x = world.pose("A")[0]
    world.step({"A": Command(-50.0, -50.0)}, 1.0)
    assert world.pose("A")[0] == pytest.approx(x - 50.0)


def test_robots_collide_with_each_other(scenario_factory):
    sc = scenario_factory(a=(150.0, 240.0, 0.0), b=(490.0, 240.0, math.pi))
    world = World(sc)
    events = world.step({"A": Command(100.0, 100.0), "B": Command(100.0, 100.0)}, 5.0)
    xa, xb = world.pose("A")[0], world.pose("B")[0]
    assert xb - xa == pytest.approx(2 * FRONT, abs=0.2)  # front faces touching
    assert xa == pytest.approx(320.0 - FRONT, abs=0.2)  # they met halfway
    assert sorted(e.team for e in events if e.kind == "collision") == ["A", "B"]
    assert all(e.cause == "robot" for e in events)


def test_out_of_bounds_ends_the_match(scenario_factory):
    sc = scenario_factory(a=(150.0, 240.0, 0.0), b=(490.0, 240.0, math.pi))
    world = World(sc)
    events = world.step({"A": Command(-100.0, -100.0)}, 0.5)  # the tail: 38 - 50 < 0
    assert [e.kind for e in events] == ["out_of_bounds"]
    assert world.outcome.kind == "out_of_bounds" and world.outcome.team == "A"
    with pytest.raises(RuntimeError, match="ended"):
        world.step({}, 0.1)


def test_timeout(scenario_factory):
    world = World(scenario_factory(), time_limit=1.0)
    for _ in range(9):
        world.step({}, 0.1)
        assert world.outcome is None
    events = world.step({}, 0.1)
    assert world.outcome.kind == "timeout" and events[-1].kind == "timeout"


def test_laser_hit(scenario_factory):
    world = World(scenario_factory())
    events = world.step({"A": Command(fire=True)}, 0.05)
    hit = [e for e in events if e.kind == "hit"]
    assert len(hit) == 1 and hit[0].team == "A"
    assert hit[0].point == pytest.approx((490.0 - FRONT, 240.0))  # B's near face
    assert world.outcome.kind == "hit" and world.outcome.team == "A"


def test_laser_blocked_by_obstacle_between(scenario_factory):
    world = World(scenario_factory(obstacles=[(320.0, 240.0, 30.0)]))
    events = world.step({"A": Command(fire=True)}, 0.05)
    assert [e.kind for e in events] == ["miss"]
    assert events[0].cause == "obstacle" and events[0].obstacle == 0
    assert events[0].point == pytest.approx((290.0, 240.0))
    assert world.outcome.kind == "miss"  # the attacker's one shot is spent


def test_laser_missing_past_the_opponent_reaches_the_edge(scenario_factory):
    world = World(scenario_factory())
    # aim 0.5 rad down: the beam from (181, 240) passes far below B's body
    for _ in range(10):
        world.step({"A": Command(laser_angle=0.5)}, 0.05)
    events = world.step({"A": Command(laser_angle=0.5, fire=True)}, 0.05)
    assert [e.kind for e in events] == ["miss"] and events[0].cause == "edge"
    x, y = events[0].point
    assert y == pytest.approx(480.0)
    assert x == pytest.approx(181.0 + 240.0 / math.tan(0.5))


def test_laser_servo_angle_is_used_and_locked_while_firing(scenario_factory):
    # B is above A: aim up (-pi/2 in image coordinates, y down) and hit.
    sc = scenario_factory(a=(320.0, 380.0, 0.0), b=(331.0, 90.0, 0.0))
    world = World(sc, spec=RobotSpec(shots=2))
    world.step({"A": Command(laser_angle=0.3)}, 0.1)
    events = world.step({"A": Command(laser_angle=-math.pi / 2, fire=True)}, 0.1)
    assert events[0].kind == "miss"  # the servo was still at 0.35 when it fired
    locked = world.servo_angle("A")
    world.step({"A": Command(laser_angle=-math.pi / 2)}, 0.5)
    assert world.servo_angle("A") == locked  # beam shown for 1 s: servo locked
    assert world.beam("A") is not None


def test_one_shot_only(scenario_factory):
    world = World(scenario_factory(), spec=RobotSpec(shots=1))
    # B fires into the edge behind it... no: B faces A; aim B away so it misses, keep A idle.
    world2 = World(
        scenario_factory(a=(150.0, 400.0, 0.0), b=(490.0, 80.0, math.pi)),
        spec={"A": RobotSpec(shots=1), "B": RobotSpec(shots=1)},
    )
    world2.step({"B": Command(fire=True)}, 0.05)
    assert world2.outcome.kind == "miss" and world2.shots_left("B") == 0
    # holding fire, or pressing again, fires nothing more (rising edge, no shots left)
    world.step({"A": Command(fire=False)}, 0.05)
    assert world.shots_left("A") == 1


def test_rising_edge_and_shot_budget(scenario_factory):
    sc = scenario_factory(a=(150.0, 400.0, 0.0), b=(490.0, 80.0, math.pi))
    world = World(sc, spec=RobotSpec(shots=2))
    world.step({"A": Command(fire=True)}, 0.05)
    assert world.shots_left("A") == 1 and world.outcome is None  # a shot left: goes on
    world.step({"A": Command(fire=True)}, 0.05)  # held: no new rising edge
    assert world.shots_left("A") == 1
    world.step({"A": Command(fire=False)}, 0.05)
    events = world.step({"A": Command(fire=True)}, 0.05)
    assert world.shots_left("A") == 0 and events[0].kind == "miss"
    assert world.outcome.kind == "miss"


def test_invalid_step_arguments(scenario_factory):
    world = World(scenario_factory())
    with pytest.raises(ValueError, match="dt"):
        world.step({}, 0.0)
    with pytest.raises(ValueError, match="unknown teams"):
        world.step({"C": Command()}, 0.1)
    with pytest.raises(ValueError, match="unknown team"):
        world.pose("C")


def test_same_commands_same_match(scenario_factory):
    from arena_planners.arena.game.scenarios import generate

    def run():
        world = World(generate("cluttered", 5))
        rng = np.random.default_rng(1)
        poses = []
        for _ in range(100):
            if world.outcome:
                break
            l_a, r_a, l_b, r_b = rng.uniform(-100, 100, 4)
            world.step({"A": Command(l_a, r_a), "B": Command(l_b, r_b)}, 0.05)
            poses.append(np.concatenate([world.pose("A"), world.pose("B")]))
        return np.array(poses)

    assert np.array_equal(run(), run())


def test_broad_phase_grid_agrees_with_a_full_scan():
    # the same random drive with the grid and with every step scanning all discs
    from arena_planners.arena.game import world as world_mod
    from arena_planners.arena.game.scenarios import generate

    def drive(world):
        rng = np.random.default_rng(7)
        poses = []
        for _ in range(300):
            if world.outcome:
                break
            # A mostly forward, into its U's closed end; B anywhere
            l_a, r_a, l_b, r_b = rng.uniform([20, 20, -100, -100], [100, 100, 100, 100])
            world.step({"A": Command(l_a, r_a), "B": Command(l_b, r_b)}, 1 / 30)
            poses.append(np.concatenate([world.pose("A"), world.pose("B")]))
        return np.array(poses), world.collisions("A") + world.collisions("B")

    collided = False
    for seed in range(3):
        with_grid = drive(World(generate("trap", seed)))
        full = World(generate("trap", seed))
        full._cell_discs = lambda team, cell: None  # every lookup misses: scan all discs
        without = drive(full)
        assert np.array_equal(with_grid[0], without[0]) and with_grid[1] == without[1]
        collided = collided or with_grid[1] > 0
    assert collided  # the drives did touch obstacles: the grid's answers were tested
    assert world_mod._GRID_STEP > 100 / 30  # a full-speed tick is answered by the grid


@pytest.mark.parametrize(("behind", "hit"), [(REAR - 1.0, True), (REAR + 1.0, False)])
def test_the_laser_hits_the_footprint_where_the_course_draws_it(scenario_factory, behind, hit):
    # B faces up the image (theta = -pi/2): its tail reaches 112 px below its axle, where
    # the course draws the rear marker's ring. A, below and to the left, fires along y.
    b = (400.0, 150.0, -math.pi / 2)
    a = (150.0, 150.0 + behind, 0.0)  # A's laser (31 px ahead of its axle) on that line
    world = World(scenario_factory(a=a, b=b))
    events = world.step({"A": Command(fire=True)}, 0.05)
    assert (events[0].kind == "hit") == hit
    if hit:  # B's left face, 42 px left of its axle
        assert events[0].point == pytest.approx((400.0 - HALF_W, 150.0 + behind))
