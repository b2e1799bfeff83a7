"""CollisionChecker: closed forms, and the two backends agreeing on 100 000 queries."""

import math

import numpy as np
import pytest

from arena_planners.core.defaults import IMAGE_RECT
from arena_planners.planners import CollisionChecker

OBS = np.array([[320.0, 240.0, 35.5], [150.0, 120.0, 20.0], [500.0, 380.0, 30.0]])
BOUNDS = IMAGE_RECT


@pytest.fixture(params=["fcl", "analytic"])
def checker(request):
    return CollisionChecker(OBS, BOUNDS, 40.0, backend=request.param)


def test_state_free_closed_form(checker):
    assert checker.state_free((320.0 + 75.6, 240.0))  # 0.1 px beyond r + R = 75.5
    assert not checker.state_free((320.0 + 75.4, 240.0))
    assert checker.state_free((320.0, 240.0 - 75.5))  # touching counts as free
    assert not checker.state_free((39.9, 300.0)) and checker.state_free((40.0, 300.0))
    assert not checker.state_free((600.1, 300.0))


def test_segment_free_is_exact_not_sampled(checker):
    # a segment passing 75.4 px from the centre cuts the inflated disc though both ends
    # and its sampled points every 10 px may be far from it
    y = 240.0 - 75.4
    assert not checker.segment_free((200.0, y), (440.0, y))
    assert checker.segment_free((200.0, y - 0.2), (440.0, y - 0.2))
    assert checker.segment_free((200.0, 240 - 75.5), (440.0, 240 - 75.5))  # tangent: free
    # a short hop between two free points that clips the disc's rim
    assert not checker.segment_free((395.0, 250.0), (395.0, 230.0))
    assert not checker.segment_free((100.0, 300.0), (700.0, 300.0))  # leaves the bounds


def test_clearance_closed_form(checker):
    assert checker.clearance((320.0, 340.0)) == pytest.approx(100.0 - 75.5, abs=1e-3)
    assert checker.clearance((60.0, 300.0)) == pytest.approx(20.0)  # nearest: the left bound
    assert checker.clearance((320.0, 250.0)) == pytest.approx(10.0 - 75.5, abs=1e-6)


def test_unknown_backend():
    with pytest.raises(ValueError, match="choose from"):
        CollisionChecker(OBS, BOUNDS, 40.0, backend="gjk")


def test_backends_agree_on_100000_random_queries():
    rng = np.random.default_rng(42)
    for trial in range(5):
        n_obs = int(rng.integers(1, 12))
        obs = np.column_stack(
            [rng.uniform(0, 640, n_obs), rng.uniform(0, 480, n_obs), rng.uniform(5, 60, n_obs)]
        )
        radius = float(rng.uniform(0, 80))
        fcl_ = CollisionChecker(obs, BOUNDS, radius, backend="fcl")
        ana = CollisionChecker(obs, BOUNDS, radius, backend="analytic")
        n = 10_000
        p = np.column_stack([rng.uniform(-20, 660, n), rng.uniform(-20, 500, n)])
        q = p + rng.normal(0, 100, (n, 2))
        states_f = fcl_.states_free(p)
        assert np.array_equal(states_f, ana.states_free(p))
        assert np.array_equal(states_f, [ana.state_free(x) for x in p])
        segs_f = fcl_.segments_free(p, q)
        assert np.array_equal(segs_f, ana.segments_free(p, q)), f"trial {trial}"
        assert np.array_equal(segs_f, [ana.segment_free(a, b) for a, b in zip(p, q, strict=True)])
        assert segs_f.any() and not segs_f.all()  # both answers occur: agreement means much
        sub = p[:1000]
        cf = np.array([fcl_.clearance(x) for x in sub])
        ca = np.array([ana.clearance(x) for x in sub])
        assert np.allclose(cf, ca, atol=5e-3)


def test_batch_counts_checks():
    c = CollisionChecker(OBS, BOUNDS, 10.0, backend="analytic")
    c.states_free(np.zeros((50, 2)))
    c.segment_free((100, 100), (200, 200))
    assert c.checks == 51


def test_pose_free_uses_the_rectangle():
    c = CollisionChecker(OBS, BOUNDS, 80.0, backend="analytic", footprint=(138.0, 82.0))
    # 50 px beside the disc's rim sideways: the disc robot (r=80) collides, the box doesn't
    pose = (320.0, 240.0 - 35.5 - 41.0 - 5.0, 0.0)
    assert not c.state_free(pose) and c.pose_free(pose)
    assert not c.pose_free((pose[0], pose[1], math.pi / 2))  # turned: its long side hits
    with pytest.raises(ValueError, match="footprint"):
        CollisionChecker(OBS, BOUNDS, 80.0).pose_free((0, 0, 0))


def test_pose_free_with_the_rectangle_offset_behind_the_pose_point():
    """A course robot's rectangle lies 42 px behind its axle: facing +x with the axle
    just left of the disc, the plain rectangle about the axle would reach into it, the
    offset one (behind) does not; facing -x it does. Closed forms: the rectangle's front
    edge is 138/2 - 42 = 27 px ahead of the axle."""
    fp = (138.0, 82.0, -42.0)
    c = CollisionChecker(OBS, BOUNDS, 0.0, backend="analytic", footprint=fp)
    plain = CollisionChecker(OBS, BOUNDS, 0.0, backend="analytic", footprint=fp[:2])
    x = 320.0 - 35.5 - 27.0 - 1.0  # the front edge 1 px short of the disc
    assert c.pose_free((x, 240.0, 0.0))
    assert not plain.pose_free((x, 240.0, 0.0))
    assert not c.pose_free((x + 2.0, 240.0, 0.0))  # 1 px into the disc
    # facing away, the tail (111 px behind the axle) reaches into it
    assert not c.pose_free((320.0 - 35.5 - 100.0, 240.0, math.pi))
    assert c.pose_free((320.0 - 35.5 - 112.0, 240.0, math.pi))
    # the image edge: the tail 111 px behind an axle at x = 120 facing +x stays inside
    assert c.pose_free((112.0, 300.0, 0.0)) and not c.pose_free((110.0, 300.0, 0.0))


@pytest.mark.parametrize("n", [1, 3, 40])
def test_pose_free_is_the_rectangles_closed_form_on_random_poses(n):
    # the two discs that decide most obstacles without FCL must not change an answer: the
    # rectangle's distance to each disc, in closed form, away from the touching cases
    from arena_planners.core.geometry import rectangle_point_distance

    rng = np.random.default_rng(n)
    obs = np.column_stack([rng.uniform(0, 640, n), rng.uniform(0, 480, n), rng.uniform(5, 40, n)])
    c = CollisionChecker(obs, (0.0, 0.0, 640.0, 480.0), 0.0, footprint=(140.0, 84.0, -42.0))
    poses = np.column_stack(
        [rng.uniform(120, 520, 3000), rng.uniform(120, 360, 3000), rng.uniform(-3.1, 3.1, 3000)]
    )
    decided = 0
    for x, y, th in poses:
        cx, cy = x - 42.0 * math.cos(th), y - 42.0 * math.sin(th)
        gaps = [rectangle_point_distance(cx, cy, th, 70.0, 42.0, ox, oy) - r for ox, oy, r in obs]
        if min(abs(g) for g in gaps) < 1e-6:
            continue  # touching: either answer is right
        decided += 1
        assert c.pose_free((x, y, th)) == (min(gaps) > 0)
    assert decided > 2900


def test_pose_free_agrees_with_the_closed_form_on_random_poses():
    """The footprint check (its broad-phase cells, cheap rejections and FCL at the corners)
    against the rectangle-disc distance in closed form, on poses drawn near the obstacles'
    edges as well as anywhere; ambiguous within 1e-6 px of touching are left out."""
    from arena_planners.core.geometry import rectangle_point_distance

    rng = np.random.default_rng(7)
    length, width, ahead = 140.0, 84.0, -42.0
    for n in (1, 8, 40):
        obs = np.column_stack([rng.uniform((0, 0), (640, 480), (n, 2)), rng.uniform(5, 40, n)])
        c = CollisionChecker(obs, BOUNDS, 0.0, footprint=(length, width, ahead))
        wide = rng.uniform((-20, -20, -4), (660, 500, 4), (3000, 3))
        # ... and poses whose footprint edge passes close to an obstacle's rim
        k = rng.integers(0, n, 3000)
        th = rng.uniform(-4, 4, 3000)
        rim = obs[k, :2] + (obs[k, 2:] + rng.uniform(0, 60, (3000, 1))) * np.column_stack(
            [np.cos(th * 1.7), np.sin(th * 1.7)]
        )
        close = np.column_stack([rim, th])
        decided = both = 0
        for x, y, t in np.vstack([wide, close]):
            cx, cy = x + ahead * math.cos(t), y + ahead * math.sin(t)
            gaps = [
                rectangle_point_distance(cx, cy, t, 70.0, 42.0, ox, oy) - r for ox, oy, r in obs
            ]
            ex = 70.0 * abs(math.cos(t)) + 42.0 * abs(math.sin(t))
            ey = 70.0 * abs(math.sin(t)) + 42.0 * abs(math.cos(t))
            margins = [cx - ex, 640 - ex - cx, cy - ey, 480 - ey - cy]
            if min(abs(g) for g in gaps + margins) < 1e-6:
                continue
            expected = min(gaps) > 0 and min(margins) > 0
            assert c.pose_free((x, y, t)) == expected, (n, x, y, t)
            decided += 1
            both += expected
        assert decided > 5000 and 0 < both < decided  # free and blocked poses both tested


def test_the_cheap_tests_leave_fcl_only_the_corners(monkeypatch):
    """Machine-independent cost: FCL's exact test runs only where an obstacle lies off a
    corner of the footprint, a small share of random poses."""
    import fcl

    from arena_planners.planners import collision

    calls, collide = [], fcl.collide

    def counted(*args):
        calls.append(1)
        return collide(*args)

    monkeypatch.setattr(collision.fcl, "collide", counted, raising=True)
    rng = np.random.default_rng(3)
    obs = np.column_stack([rng.uniform((0, 0), (640, 480), (10, 2)), rng.uniform(5, 40, 10)])
    c = CollisionChecker(obs, BOUNDS, 0.0, footprint=(140.0, 84.0, -42.0))
    poses = rng.uniform((100, 100, -4), (540, 380, 4), (5000, 3))
    free = sum(c.pose_free(p) for p in poses)
    assert 0 < free < len(poses) and 0 < len(calls) < 0.1 * len(poses)
