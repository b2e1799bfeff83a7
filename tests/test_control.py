"""Control (course report section 4): kinematics, the PI/P controller, MPC, path following."""

import math
import os
from pathlib import Path

import numpy as np
import pytest

from arena_planners import control
from arena_planners.control import DiffDrive, PathFollower, aim_laser
from arena_planners.core.geometry import wrap_angle

D, VMAX = 121.0, 100.0


def simulate(step_fn, start, seconds=12.0, dt=0.05, substeps=1, stop=None):
    """Closed loop on the exact unicycle model; returns the poses at every (sub)step."""
    pose = np.array(start, dtype=float)
    poses = [pose.copy()]
    for _ in range(int(seconds / dt)):
        left, right = step_fn(pose, dt)
        assert abs(left) <= VMAX + 1e-9 and abs(right) <= VMAX + 1e-9
        for _ in range(substeps):
            pose = control.integrate(pose, left, right, D, dt / substeps)
            poses.append(pose.copy())
        if stop is not None and stop():
            break
    return np.array(poses)


# --- kinematics -------------------------------------------------------------------------


def test_inverse_kinematics_eq_4_1_and_4_2():
    drive = DiffDrive(wheel_base=121.0, max_wheel_speed=100.0, wheel_radius=2.0)
    w_l, w_r = drive.wheel_rates(50.0, 0.5)
    assert w_r == pytest.approx((50.0 + 121.0 / 2 * 0.5) / 2.0)  # eq. 4.1
    assert w_l == pytest.approx((50.0 - 121.0 / 2 * 0.5) / 2.0)  # eq. 4.2


@pytest.mark.parametrize(("v", "w"), [(50.0, 0.3), (-20.0, 1.0), (0.0, -0.8), (99.0, 0.0)])
def test_inverse_forward_round_trip(v, w):
    drive = DiffDrive()
    assert drive.forward(*drive.inverse(v, w)) == pytest.approx((v, w))


def test_saturation_keeps_the_curvature():
    drive = DiffDrive()
    left, right = drive.inverse(200.0, 1.0)
    v, w = drive.forward(left, right)
    assert max(abs(left), abs(right)) == pytest.approx(100.0)
    assert w / v == pytest.approx(1.0 / 200.0)  # same curvature, slower
    left, right = drive.inverse(0.0, 5.0)  # spin too fast: both wheels at the limit
    assert (left, right) == pytest.approx((-100.0, 100.0))
    assert drive.max_turn_rate == pytest.approx(200.0 / 121.0)
    with pytest.raises(ValueError, match="wheel_base"):
        DiffDrive(wheel_base=0)


# --- registry ---------------------------------------------------------------------------


def test_registry():
    assert {"pi", "mpc"} <= set(control.available())
    with pytest.raises(ValueError, match="unknown controller 'lqr'; available"):
        control.make("lqr")
    with pytest.raises(ValueError, match=r"unknown parameters \['gain'\].*kp"):
        control.make("pi", gain=2)
    with pytest.raises(ValueError, match="target must be"):
        control.make("pi").command((0, 0, 0), (1, 2, 3, 4), 0.1)


# --- the PI controller ------------------------------------------------------------------

DIRECTIONS = [k * math.pi / 4 for k in range(8)]


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_pi_step_response_is_fast_and_does_not_oscillate(direction):
    """From standstill, heading 0, to a target 200 px away.

    Bound: turning to face it at the spin rate 2 v_max / D, driving the distance at v_max,
    then the exponential approach of ``v = kp e_p`` from where the wheels stop saturating
    (``v_max / kp`` away) to 3 px, ``ln(v_max / (3 kp)) / kp``; plus 25 % for the coupling of
    turning and driving the controller allows, and one tick.
    """
    pi = control.make("pi")
    start = np.array([320.0, 240.0, 0.0])
    target = start[:2] + 200.0 * np.array([math.cos(direction), math.sin(direction)])
    poses = simulate(lambda p, dt: pi.command(p, target, dt), start, seconds=10.0)
    dist = np.hypot(*(poses[:, :2] - target).T)
    reached = np.flatnonzero(dist < 3.0)
    assert len(reached), "never reached the target"
    t_reach = reached[0] * 0.05
    turn = abs(math.remainder(direction, 2 * math.pi))
    bound = (
        1.25 * (200.0 / VMAX + turn / (2 * VMAX / D)) + math.log(VMAX / (3 * pi.kp)) / pi.kp + 0.05
    )
    assert t_reach <= bound
    # no oscillation: the distance never grows by more than a hair, and it stays reached
    assert np.all(np.diff(dist) < 0.5)
    assert np.all(dist[reached[0] :] < 3.0)


def test_pi_turns_to_a_final_heading_and_resets_on_new_targets():
    pi = control.make("pi")
    target = (400.0, 240.0, math.pi / 2)
    poses = simulate(lambda p, dt: pi.command(p, target, dt), (300.0, 240.0, 0.0), seconds=6)
    assert np.hypot(*(poses[-1, :2] - target[:2])) < 3.0
    assert abs(math.remainder(poses[-1, 2] - target[2], 2 * math.pi)) < 0.03
    pi.command((0, 0, 0), (10, 0), 0.1)  # near: the wheels are not saturated
    assert pi._integral == pytest.approx(10.0 * 0.1)
    pi.command((0, 0, 0), (12, 0), 0.1)  # new target: the integral starts afresh
    assert pi._integral == pytest.approx(12.0 * 0.1)


def test_pi_backs_up_to_a_near_target_behind_it():
    # 40 px straight behind: reached backwards, the heading kept (no turn to swing the tail)
    pi = control.make("pi", reverse_within=60.0)
    poses = simulate(lambda p, dt: pi.command(p, (260.0, 240.0), dt), (300.0, 240.0, 0.0), 4)
    assert np.hypot(*(poses[-1, :2] - [260.0, 240.0])) < 3.0
    assert np.abs(poses[:, 2]).max() < 0.05
    # beyond reverse_within, or with it off (the default, as the report drives), the robot
    # turns round first
    for target, pi in (
        ((100.0, 240.0), control.make("pi", reverse_within=60.0)),
        ((260.0, 240.0), control.make("pi")),
    ):
        poses = simulate(
            lambda p, dt, pi=pi, t=target: pi.command(p, t, dt), (300.0, 240.0, 0.0), 8
        )
        assert np.abs(poses[:, 2]).max() > 2.5
    with pytest.raises(ValueError, match="reverse_within"):
        control.make("pi", reverse_within=-1)


def test_pi_anti_windup_when_saturated():
    pi = control.make("pi", ki=1.0)
    for _ in range(100):
        pi.command((0, 0, 0), (500, 0), 0.1)  # far: wheels saturated the whole time
    assert pi._integral == 0.0


# --- MPC --------------------------------------------------------------------------------

OBSTACLE = np.array([[320.0, 240.0, 35.5]])
RADIUS = 45.0


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_mpc_goes_round_an_obstacle_in_the_way_without_touching_it(direction):
    mpc = control.make("mpc", obstacles=OBSTACLE, robot_radius=RADIUS)
    u = np.array([math.cos(direction), math.sin(direction)])
    start = np.r_[OBSTACLE[0, :2] - 160.0 * u, direction]
    target = OBSTACLE[0, :2] + 160.0 * u
    poses = simulate(lambda p, dt: mpc.command(p, target, dt), start, seconds=10.0, substeps=10)
    clearance = np.hypot(*(poses[:, :2] - OBSTACLE[0, :2]).T) - OBSTACLE[0, 2] - RADIUS
    assert clearance.min() >= 0.0  # checked along the continuous motion, not only per tick
    assert np.hypot(*(poses[-1, :2] - target)) < 3.0
    assert mpc.stats["failures"] == 0 and mpc.stats["solves"] > 20


def test_mpc_obstacles_follow_what_vision_sees():
    mpc = control.make("mpc", robot_radius=RADIUS)
    target = np.array([480.0, 240.0])
    mpc.set_obstacles(OBSTACLE)
    poses = simulate(lambda p, dt: mpc.command(p, target, dt), (160.0, 240.0, 0.0), seconds=8.0)
    assert (np.hypot(*(poses[:, :2] - OBSTACLE[0, :2]).T) >= 35.5 + RADIUS - 1e-6).all()
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        mpc.set_obstacles([[1.0, 2.0]])


def test_controllers_of_the_same_nlp_share_its_solver_and_steer_alike():
    from arena_planners.control import mpc as mpc_module

    first = control.make("mpc", obstacles=OBSTACLE, horizon=13)
    second = control.make("mpc", obstacles=OBSTACLE, horizon=13)
    other = control.make("mpc", obstacles=OBSTACLE, horizon=14)
    mpc_module._BUILT.clear()
    pose, target = (100.0, 240.0, 0.0), (540.0, 240.0)
    a = first.command(pose, target, 0.05)
    b = second.command(pose, target, 0.05)
    c = other.command(pose, target, 0.05)
    assert first.stats["builds"] == 1 and second.stats["builds"] == 0  # built once
    assert other.stats["builds"] == 1  # another NLP: its own
    assert a == b  # sharing the solver changes nothing (no state is kept in it)
    shared = {id(f) for f, _ in first._solvers.values()}
    assert shared == {id(f) for f, _ in second._solvers.values()}
    assert c != a


def test_mpc_failed_solve_falls_back_and_is_counted():
    mpc = control.make("mpc", obstacles=OBSTACLE, solver="ipopt", max_iter=1)
    left, right = mpc.command((100.0, 240.0, 0.0), (540.0, 240.0), 0.05)
    assert (left, right) == (0.0, 0.0)  # no previous plan: stop
    assert mpc.stats["failures"] == 1 and mpc.stats["fallbacks"] == 1

    good = control.make("mpc", obstacles=OBSTACLE, solver="ipopt")
    first = good.command((100.0, 240.0, 0.0), (540.0, 240.0), 0.05)
    assert first != (0.0, 0.0)

    class Broken:
        def __call__(self, **kwargs):
            raise RuntimeError("solver crashed")

        def stats(self):
            return {}

    good._get = lambda solver, m: (Broken(), {})
    left, right = good.command((101.0, 240.0, 0.0), (540.0, 240.0), 0.05)
    assert (left, right) != (0.0, 0.0)  # the previous plan's next input
    assert good.stats["failures"] == 1


def test_fatrop_failures_are_rescued_by_ipopt():
    mpc = control.make("mpc", solver="fatrop")
    mpc.command((100.0, 240.0, 0.0), (540.0, 240.0), 0.05)  # builds the fatrop solver
    assert mpc.stats["solver"] == "fatrop"

    class Failing:
        def __call__(self, **kwargs):
            raise RuntimeError("fatrop: restoration failed")

        def stats(self):
            return {}

    real = mpc._get
    mpc._get = lambda solver, m: (
        (Failing(), real(solver, m)[1]) if solver == "fatrop" else real(solver, m)
    )
    left, right = mpc.command((105.0, 240.0, 0.0), (540.0, 240.0), 0.05)
    assert (left, right) != (0.0, 0.0)  # ipopt solved the tick
    assert mpc.stats["rescued"] == 1 and mpc.stats["failures"] == 0


# --- path following ---------------------------------------------------------------------

L_PATH = np.array([[100.0, 100.0], [400.0, 100.0], [400.0, 350.0]])


@pytest.mark.parametrize("name", ["pi", "mpc"])
def test_path_follower_follows_an_l_shaped_path(name):
    follower = PathFollower(control.make(name), L_PATH, switch_radius=20.0)
    poses = simulate(
        follower.command, (100.0, 100.0, 0.0), seconds=15.0, stop=lambda: follower.done
    )
    assert follower.done
    assert np.hypot(*(poses[-1, :2] - L_PATH[-1])) < 3.0
    # never far from the polyline: the corner is cut by about the switch radius (PI) or the
    # reference's lookahead (MPC), both 20 px
    seg_a, seg_b = L_PATH[:-1], L_PATH[1:]
    d = []
    for p in poses[:, :2]:
        t = np.clip(
            np.einsum("ij,ij->i", p - seg_a, seg_b - seg_a)
            / np.einsum("ij,ij->i", seg_b - seg_a, seg_b - seg_a),
            0,
            1,
        )
        d.append(np.min(np.hypot(*(seg_a + t[:, None] * (seg_b - seg_a) - p).T)))
    assert max(d) < 25.0


@pytest.mark.parametrize("name", ["pi", "mpc"])
def test_path_follower_turns_in_place_to_a_final_heading(name):
    # the attacker's turn towards a target beyond its servo: a path to where the robot
    # stands, with a heading. The MPC, handed the path's points without the heading, stood
    # still (the recovery layer then shoved it about: a hit 5-9 s late in a match)
    here = np.array([300.0, 240.0])
    path = np.array([[*here, 2.0], [*here, 2.0]])
    follower = PathFollower(control.make(name), path)
    poses = simulate(follower.command, (*here, 0.0), seconds=5.0, stop=lambda: follower.done)
    assert follower.done
    assert abs(wrap_angle(poses[-1, 2] - 2.0)) < 0.05
    assert np.hypot(*(poses[:, :2] - here).T).max() < 1e-6  # in place: its axle never moved


def test_path_follower_rejects_bad_paths():
    with pytest.raises(ValueError, match="path"):
        PathFollower(control.make("pi"), np.zeros((3, 4)))


# --- laser ------------------------------------------------------------------------------


def test_aim_laser_closed_form():
    angle, error = aim_laser((0.0, 0.0, 0.0), 31.0, (31.0, 100.0))
    assert angle == pytest.approx(math.pi / 2) and error == pytest.approx(0.0)
    angle, error = aim_laser((10.0, 10.0, math.pi / 2), 31.0, (10.0 - 50.0, 41.0))
    assert angle == pytest.approx(math.pi / 2) and error == pytest.approx(0.0, abs=1e-12)
    angle, error = aim_laser((0.0, 0.0, 0.0), 31.0, (-100.0, -1e-9))  # behind: out of reach
    assert abs(angle) == pytest.approx(math.pi / 2) and abs(error) == pytest.approx(math.pi / 2)
    angle, error = aim_laser((0, 0, 0), 31.0, (131.0, 100.0), servo_limit=0.5)
    assert angle == 0.5 and error == pytest.approx(math.pi / 4 - 0.5)


def _drive(jit: bool) -> tuple[np.ndarray, list]:
    obstacle = np.array([[320.0, 240.0, 35.5]])
    mpc = control.make("mpc", obstacles=obstacle, jit=jit)
    pose, out = np.array([160.0, 240.0, 0.0]), []
    for _ in range(40):
        left, right = mpc.command(pose, (480.0, 240.0), 1 / 30)
        out.append((left, right))
        pose = control.integrate(pose, left, right, 121.0, 1 / 30)
    return np.array(out), mpc.stats["iterations"]


@pytest.mark.slow
def test_mpc_compiled_to_machine_code_drives_as_the_interpreted_one(tmp_path, monkeypatch):
    """``jit=True`` compiles the NLP's functions with the C compiler; it solves the same
    problems, so it gives the same commands round an obstacle; it leaves no file in the
    working directory or the temporary one, and a second process loads the compiled
    solver from the cache instead of compiling it again."""
    import subprocess
    import sys
    import tempfile

    from arena_planners.control import mpc as mpc_module

    if mpc_module.c_compiler() is None:
        pytest.skip("no C compiler on this machine")
    work, temp, cache = tmp_path / "work", tmp_path / "temp", tmp_path / "cache"
    for folder in (work, temp):
        folder.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    monkeypatch.setenv("ARENA_PLANNERS_SOLVER_CACHE", str(cache))
    monkeypatch.setattr(mpc_module, "_BUILT", {})  # this test's own solvers
    plain, compiled = _drive(False), _drive(True)
    assert np.array_equal(compiled[0], plain[0])  # the same numbers, not only close
    assert compiled[1] == plain[1]  # the same iterations, solve by solve
    assert list(work.iterdir()) == []
    saved = sorted(p.name for p in cache.iterdir())
    assert len(saved) == 2 and saved[1].endswith(".casadi")  # its library, the solver
    code = (
        "import numpy as np, sys; sys.path.insert(0, sys.argv[1]); "
        "from test_control import _drive; print(repr(_drive(True)[0].tolist()))"
    )
    again = subprocess.run(
        [sys.executable, "-c", code, str(Path(__file__).parent)],
        env={**os.environ, "ARENA_PLANNERS_SOLVER_CACHE": str(cache), "TMPDIR": str(temp)},
        capture_output=True, text=True, check=True, cwd=work,
    )  # fmt: skip
    assert np.array_equal(np.array(eval(again.stdout)), plain[0])
    assert sorted(p.name for p in cache.iterdir()) == saved  # loaded: nothing compiled
    assert list(work.iterdir()) == [] and list(temp.iterdir()) == []


@pytest.mark.slow
def test_a_damaged_compiled_solver_is_built_again(tmp_path, monkeypatch):
    from arena_planners.control import mpc as mpc_module

    if mpc_module.c_compiler() is None:
        pytest.skip("no C compiler on this machine")
    monkeypatch.setenv("ARENA_PLANNERS_SOLVER_CACHE", str(tmp_path))
    monkeypatch.setattr(mpc_module, "_BUILT", {})
    first = _drive(True)[0]
    (saved,) = tmp_path.glob("*.casadi")
    saved.write_text("not a solver")
    monkeypatch.setattr(mpc_module, "_BUILT", {})
    assert np.array_equal(_drive(True)[0], first)
    assert saved.stat().st_size > 1000  # stored again, whole


def test_a_solvers_key_is_its_nlp_and_options():
    import casadi as ca

    from arena_planners.control.solver_cache import solver_key

    def nlp(weight):
        x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
        return {"x": x, "p": p, "f": weight * (x[0] - p) ** 2 + x[1] ** 2, "g": x[0] + x[1]}

    key = solver_key("mpc", "ipopt", nlp(1.0), {"print_time": 0})
    assert key == solver_key("mpc", "ipopt", nlp(1.0), {"print_time": 0})  # built again
    assert key != solver_key("mpc", "ipopt", nlp(2.0), {"print_time": 0})  # another NLP
    assert key != solver_key("mpc", "ipopt", nlp(1.0), {"print_time": 1})  # other options
    assert key != solver_key("mpc", "fatrop", nlp(1.0), {"print_time": 0})  # another solver


def test_the_solver_cache_is_where_the_user_says(monkeypatch, tmp_path):
    from arena_planners.control import solver_cache

    monkeypatch.setenv("ARENA_PLANNERS_SOLVER_CACHE", str(tmp_path / "mine"))
    assert solver_cache.cache_dir() == tmp_path / "mine"
    monkeypatch.delenv("ARENA_PLANNERS_SOLVER_CACHE")
    monkeypatch.setattr(solver_cache.os, "access", lambda path, mode: False)  # read-only
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "home-cache"))
    assert solver_cache.cache_dir() == tmp_path / "home-cache" / "arena-planners" / "solvers"


def test_mpc_jit_is_a_yes_or_no_and_needs_a_compiler(monkeypatch):
    from arena_planners.control import mpc as mpc_module

    with pytest.raises(ValueError, match="jit must be True or False, got 'yes'"):
        mpc_module.MPC(jit="yes")
    monkeypatch.setattr(mpc_module, "c_compiler", lambda: None)
    with pytest.raises(ValueError, match="needs a C compiler: none of"):
        mpc_module.MPC(jit=True)
    assert mpc_module.MPC(jit=False).jit is False  # no compiler needed without it


def test_the_c_compiler_is_the_users_cc_first(monkeypatch, tmp_path):
    from arena_planners.control.solver_cache import c_compiler

    fake = tmp_path / "my-cc"
    fake.write_text("#!/bin/sh\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    assert c_compiler() == str(fake)
    monkeypatch.setenv("CC", str(tmp_path / "missing"))
    monkeypatch.setenv("PATH", str(tmp_path))
    assert c_compiler() is None
