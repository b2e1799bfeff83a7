"""``mpc``: nonlinear model predictive control of the differential drive with CasADi.

Each tick solves, over ``horizon`` steps of ``step`` seconds (RK4 multiple shooting), for
wheel speeds within their limits that keep the robot's disc ``robot_radius + margin`` clear
of every obstacle disc and follow a reference: a point (``(x, y)``), or the next part of a
path (``(K, 2)``), sampled at the speed the robot can drive.

Measured with ``benchmarks/control/run.py``, what makes it fast and well behaved:

- the NLP is built once, with the state, the reference and the obstacles as parameters
  (``set_obstacles`` changes them without a rebuild; unused obstacle slots sit far away),
  and its solver is shared by every controller of the process that solves the same NLP
  (a sweep's matches build it once, not once per team and match);
- every solve is warm-started from the previous one shifted by a step, duals included;
- positions are scaled to hundreds of pixels and wheel speeds to [-1, 1];
- for fatrop, variables are stage-ordered and each gap ``x[k+1] - F(x[k], u[k])`` comes
  before that stage's path constraints. ``solver="fatrop"`` (the default) falls back to
  ipopt when fatrop cannot be built, and a tick that fatrop fails (a cold start at rest,
  typically) is solved again by ipopt (``stats["rescued"]``).

A point target behind an obstacle is a local minimum for any MPC with a short horizon, so a
point reference is guided: while the straight line is blocked, the reference heads for the
tangent point of the first blocking disc on the side nearer the goal. A failed solve never
raises: the command falls back to the previous solution's next input while it stays clear,
else to a stop, and ``stats["failures"]`` counts it.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from arena_planners.control.base import Controller, as_target
from arena_planners.control.kinematics import DiffDrive, wrap_angle
from arena_planners.control.solver_cache import c_compiler, compiled_nlpsol
from arena_planners.core.defaults import ROBOT_RADIUS
from arena_planners.core.geometry import disc_free, segments_param, tangent_rays

SCALE = 100.0  # px per NLP unit
#: the solvers built in this process, by solver, obstacle slots and every figure of the
#: NLP (:meth:`MPC._nlp_key`); CasADi's solvers keep no state between calls (the warm
#: start is an argument), so controllers share them
_BUILT: dict[tuple, tuple[ca.Function, dict]] = {}
SOLVERS = ("fatrop", "ipopt")
_FAR = -1.0e3  # where unused obstacle slots sit (NLP units)


class MPC(Controller):
    """Parameters
    ----------
    obstacles: ``(N, 3)`` discs ``x, y, r`` (px); change them with :meth:`set_obstacles`.
    robot_radius: the disc kept clear of obstacles, px.
    margin: extra clearance, px.
    horizon: prediction steps; step: their length, s.
    max_obstacles: obstacle slots in the NLP (the nearest are used when there are more).
    solver: ``"fatrop"`` or ``"ipopt"``.
    w_track, w_terminal, w_input, w_heading: cost weights on the reference error, its final
        value, the wheel speeds, and facing along the path.
    lookahead: the reference starts this far ahead of the robot along the path, px.
    tolerance: a point target closer than this is reached (the robot stops), px.
    wheel_base, max_wheel_speed: the drive (px, px/s).
    max_iter: solver iterations per tick.
    fatrop_tol: fatrop's convergence tolerance (NLP units, hundreds of px: 1e-4 is a
        hundredth of a pixel; the default 1e-8 costs twice the iterations for nothing).
    jit: compile the NLP's functions to machine code (CasADi's JIT, through the C compiler
        of ``$CC``, else ``cc``, ``gcc`` or ``clang``): the same commands, each solve
        faster, for some seconds of compiling per NLP (obstacle slot count), once per
        machine (:mod:`control.solver_cache`; docs/benchmarks/matches.md).
    """

    name = "mpc"
    accepts_path = True
    accepts_obstacles = True

    def __init__(
        self,
        obstacles: np.ndarray | None = None,
        robot_radius: float = ROBOT_RADIUS,
        margin: float = 2.0,
        horizon: int = 20,
        step: float = 0.05,
        max_obstacles: int = 4,
        solver: str = "fatrop",
        w_track: float = 1.0,
        w_terminal: float = 10.0,
        w_input: float = 0.01,
        w_heading: float = 0.05,
        lookahead: float = 20.0,
        tolerance: float = 2.0,
        wheel_base: float = 121.0,
        max_wheel_speed: float = 100.0,
        max_iter: int = 50,
        fatrop_tol: float = 1e-4,
        jit: bool = False,
    ):
        if solver not in SOLVERS:
            raise ValueError(f"mpc: unknown solver {solver!r}; choose from {SOLVERS}")
        if not (isinstance(horizon, int) and horizon >= 2):
            raise ValueError(f"mpc: horizon must be an integer >= 2, got {horizon!r}")
        for name, value in (
            ("step", step),
            ("robot_radius", robot_radius + 1e-12),
            ("tolerance", tolerance),
        ):
            if not value > 0:
                raise ValueError(f"mpc: {name} must be > 0, got {value!r}")
        if not (isinstance(max_obstacles, int) and max_obstacles >= 0):
            raise ValueError("mpc: max_obstacles must be an integer >= 0")
        self.robot_radius, self.margin = float(robot_radius), float(margin)
        self.horizon, self.step, self.max_obstacles = horizon, float(step), max_obstacles
        self.solver = solver
        self.w_track, self.w_terminal, self.w_input = w_track, w_terminal, w_input
        self.w_heading = w_heading
        if lookahead < 0:
            raise ValueError(f"mpc: lookahead must be >= 0, got {lookahead!r}")
        self.lookahead = float(lookahead)
        self.tolerance = float(tolerance)
        self.wheel_base, self.max_wheel_speed = float(wheel_base), float(max_wheel_speed)
        self.max_iter = max_iter
        self.fatrop_tol = float(fatrop_tol)
        if not isinstance(jit, bool):
            raise ValueError(f"mpc: jit must be True or False, got {jit!r}")
        if jit and c_compiler() is None:
            raise ValueError(
                "mpc: jit=True needs a C compiler: none of $CC, cc, gcc, clang is on the PATH"
            )
        self.jit = jit
        self.drive = DiffDrive(wheel_base, max_wheel_speed)
        self._solvers: dict[tuple, tuple[ca.Function, dict]] = {}
        self._active_solver = solver
        self.set_obstacles(np.zeros((0, 3)) if obstacles is None else obstacles)
        self.stats = {
            "solves": 0,
            "failures": 0,
            "fallbacks": 0,
            "rescued": 0,
            "solve_times": [],
            "iterations": [],
            "solver": solver,
            "builds": 0,  # NLPs this controller built (none when another had built it)
        }
        self.reset()

    # --- public ---------------------------------------------------------------------

    def set_obstacles(self, obstacles: np.ndarray) -> None:
        """Replace the obstacle discs (``(N, 3)``: x, y, r in px), e.g. as vision sees them."""
        obs = np.asarray(obstacles, dtype=float)
        if obs.size == 0:
            obs = obs.reshape(0, 3)
        if obs.ndim != 2 or obs.shape[1] != 3 or not np.all(np.isfinite(obs)):
            raise ValueError(f"mpc: obstacles must be a finite (N, 3) array, got {obs.shape}")
        self.obstacles = obs

    def reset(self) -> None:
        self._warm: dict | None = None
        self._last_u: np.ndarray | None = None

    def command(self, pose: np.ndarray, target, dt: float) -> tuple[float, float]:
        t = as_target(target)
        pose = np.asarray(pose, dtype=float)
        if t.ndim == 1 and math.dist(pose[:2], t[:2]) < self.tolerance:
            if len(t) == 3 and abs(wrap_angle(t[2] - pose[2])) > 0.02:
                return self.drive.inverse(0.0, 4.0 * wrap_angle(t[2] - pose[2]))
            self.reset()
            return 0.0, 0.0
        reference = self._reference(pose, t)
        u = self._solve(pose, reference)
        if u is None:
            return self._fallback(pose)
        u = np.clip(u, -1.0, 1.0)  # interior-point solutions sit a hair past the bounds
        return float(u[0]) * self.max_wheel_speed, float(u[1]) * self.max_wheel_speed

    # --- the reference ----------------------------------------------------------------

    def _inflated(self) -> np.ndarray:
        """The obstacles grown by the robot's disc and the margin (read-only: made once per
        set of obstacles and padding, not on every tick)."""
        pad = self.robot_radius + self.margin
        cached = self.__dict__.get("_inflated_cache")
        if cached is None or cached[0] is not self.obstacles or cached[1] != pad:
            obs = self.obstacles.copy()
            obs[:, 2] += pad
            obs.flags.writeable = False
            cached = self._inflated_cache = (self.obstacles, pad, obs)
        return cached[2]

    def _reference(self, pose: np.ndarray, target: np.ndarray) -> np.ndarray:
        """``horizon + 1`` reference points (px) along the path or towards the point.

        They start ``lookahead`` px ahead of the robot's nearest point on the path and run
        at full speed: a reference that starts where the robot is gives the plan no reason
        to move now, and one that asks it to step sideways (off the path after a corner) is
        a local minimum for a robot that cannot; looking ahead avoids both.
        """
        ds = self.max_wheel_speed * self.step
        if target.ndim == 1:
            path = np.array([pose[:2], self._guide(pose[:2], target[:2]), target[:2]])
        elif len(target) == 1:
            path = np.vstack([pose[None, :2], target[:, :2]])
        else:
            path = target[:, :2]
        seg = np.hypot(*np.diff(path, axis=0).T)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        a, d = path[:-1], np.diff(path, axis=0)
        t = segments_param(pose[:2], a, path[1:])
        gaps = np.hypot(*(a + t[:, None] * d - pose[:2]).T)
        nearest = int(np.argmin(gaps))
        s0 = cum[nearest] + t[nearest] * seg[nearest]
        s = np.minimum(s0 + self.lookahead + ds * np.arange(self.horizon + 1), cum[-1])
        return np.column_stack([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])])

    def _guide(self, p: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The goal, or the tangent point that leads round the first disc blocking it."""
        obs = self._inflated()
        d = goal - p
        length = float(np.hypot(*d))
        if length < 1e-9 or len(obs) == 0:
            return goal
        u = d / length
        rel = obs[:, :2] - p
        along = rel @ u
        across = np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0])
        blocking = (along > 0) & (along < length + obs[:, 2]) & (across < obs[:, 2])
        if not blocking.any():
            return goal
        i = int(np.argmin(np.where(blocking, along, np.inf)))
        c, r = obs[i, :2], obs[i, 2] * 1.05
        dist = float(np.hypot(*(c - p)))
        if dist <= r:  # inside the inflated disc already: head straight out of it
            return c + (p - c) / max(dist, 1e-9) * r
        base, half, reach = tangent_rays(float(p[0]), float(p[1]), float(c[0]), float(c[1]), r)
        options = [
            p + reach * np.array([math.cos(base + s * half), math.sin(base + s * half)])
            for s in (1.0, -1.0)
        ]
        return min(options, key=lambda q: float(np.hypot(*(goal - q))))

    # --- the NLP ----------------------------------------------------------------------

    def _build(self, solver: str, m: int) -> tuple[ca.Function, dict]:
        """The NLP with ``m`` obstacle slots, for ``solver``; and its bounds."""
        n = self.horizon
        h, vmax, base = self.step, self.max_wheel_speed, self.wheel_base
        x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 2)

        def f(xx, uu):
            v = (uu[0] + uu[1]) / 2 * vmax / SCALE
            w = (uu[1] - uu[0]) * vmax / base
            return ca.vertcat(v * ca.cos(xx[2]), v * ca.sin(xx[2]), w)

        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        step = ca.Function("F", [x, u], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])

        xs = [ca.SX.sym(f"x{k}", 3) for k in range(n + 1)]
        us = [ca.SX.sym(f"u{k}", 2) for k in range(n)]
        p_x0 = ca.SX.sym("x0", 3)
        p_ref = ca.SX.sym("ref", 4, n + 1)  # x, y and the unit direction of the path there
        p_obs = ca.SX.sym("obs", 3, m)
        w, g, cost = [], [], 0
        lbg, ubg, lbx, ubx = [], [], [], []
        for k in range(n + 1):
            w.append(xs[k])
            lbx += [-ca.inf] * 3
            ubx += [ca.inf] * 3
            if k < n:
                w.append(us[k])
                lbx += [-1.0, -1.0]
                ubx += [1.0, 1.0]
                g.append(xs[k + 1] - step(xs[k], us[k]))  # the gap first (fatrop's order)
                lbg += [0.0] * 3
                ubg += [0.0] * 3
            if k == 0:
                g.append(xs[0] - p_x0)
                lbg += [0.0] * 3
                ubg += [0.0] * 3
            else:
                for j in range(m):
                    d2 = (xs[k][0] - p_obs[0, j]) ** 2 + (xs[k][1] - p_obs[1, j]) ** 2
                    g.append(d2 - p_obs[2, j] ** 2)
                    lbg.append(0.0)
                    ubg.append(ca.inf)
            e = xs[k][:2] - p_ref[:2, k]
            cost += (self.w_terminal if k == n else self.w_track) * ca.dot(e, e)
            # facing along the path: without it, a robot at rest has no first-order reason
            # to turn (turning in place does not move it), and a plan of zeros is stationary
            facing = ca.cos(xs[k][2]) * p_ref[2, k] + ca.sin(xs[k][2]) * p_ref[3, k]
            cost += self.w_heading * (1 - facing)
            if k < n:
                cost += self.w_input * ca.dot(us[k], us[k])
        nlp = {
            "x": ca.vertcat(*w),
            "p": ca.vertcat(p_x0, ca.vec(p_ref), ca.vec(p_obs)),
            "f": cost,
            "g": ca.vertcat(*g),
        }
        # as CasADi's own matrices, converted once: lists would be converted on every
        # solve (a sixth of its time)
        bounds = {"lbx": ca.DM(lbx), "ubx": ca.DM(ubx), "lbg": ca.DM(lbg), "ubg": ca.DM(ubg)}
        if solver == "fatrop":
            opts = {
                "expand": True,
                "structure_detection": "auto",
                "print_time": 0,
                "equality": [lo == hi for lo, hi in zip(lbg, ubg, strict=True)],
                "fatrop": {
                    "print_level": 0,
                    "mu_init": 1e-3,
                    "max_iter": self.max_iter,
                    "tol": self.fatrop_tol,
                },
            }
        else:
            opts = {
                "print_time": 0,
                "ipopt": {
                    "print_level": 0,
                    "sb": "yes",
                    "mu_init": 1e-3,
                    "warm_start_init_point": "yes",
                    "max_iter": self.max_iter,
                },
            }
        if not self.jit:
            return ca.nlpsol("mpc", solver, nlp, opts), bounds
        return compiled_nlpsol("mpc", solver, nlp, opts), bounds

    def _get(self, solver: str, m: int) -> tuple[ca.Function, dict]:
        """The solver for ``m`` obstacle slots (fewer slots solve faster when few obstacles
        are near), built on first use and then shared by every controller of this process
        with the same NLP (:data:`_BUILT`): a sweep's matches build each once."""
        key = (solver, m, *self._nlp_key())
        if key not in self._solvers:
            if key not in _BUILT:
                try:
                    _BUILT[key] = self._build(solver, m)
                except RuntimeError:
                    if solver == "ipopt":
                        raise
                    self._active_solver = "ipopt"  # fatrop not usable here: fall back for good
                    self.stats["solver"] = "ipopt"
                    return self._get("ipopt", m)
                self.stats["builds"] += 1
            self._solvers[key] = _BUILT[key]
        return self._solvers[key]

    def _nlp_key(self) -> tuple:
        """Every figure :meth:`_build` reads: two controllers that agree on them solve the
        same NLP, and may share its solver."""
        return (
            self.horizon, self.step, self.wheel_base, self.max_wheel_speed, self.w_track,
            self.w_terminal, self.w_input, self.w_heading, self.max_iter, self.fatrop_tol,
            self.jit,
        )  # fmt: skip

    def _slots(self, pose: np.ndarray) -> int:
        """Obstacle slots for this tick: a power of two >= the obstacles within reach of the
        horizon, at most ``max_obstacles``."""
        if self.max_obstacles == 0:
            return 0
        obs = self._inflated()
        reach = self.max_wheel_speed * self.step * (self.horizon + 1) + self.lookahead
        near = (
            int(np.sum(np.hypot(*(obs[:, :2] - pose[:2]).T) - obs[:, 2] < reach)) if len(obs) else 0
        )
        m = 1
        while m < near:
            m *= 2
        return min(m, self.max_obstacles)

    def _parameters(self, pose: np.ndarray, reference: np.ndarray, m: int) -> np.ndarray:
        obs = self._inflated()
        slots = np.tile([_FAR, _FAR, 0.01], (m, 1))
        if len(obs) and m:
            near = np.argsort(np.hypot(*(obs[:, :2] - pose[:2]).T) - obs[:, 2])[:m]
            chosen = obs[near].copy()
            # never ask for more clearance than the robot has now (vision noise may put it
            # a hair inside an inflated disc): the problem stays feasible
            gap = np.hypot(*(chosen[:, :2] - pose[:2]).T)
            chosen[:, 2] = np.minimum(chosen[:, 2], 0.999 * gap)
            slots[: len(chosen)] = chosen / [SCALE, SCALE, SCALE]
        x0 = np.array([pose[0] / SCALE, pose[1] / SCALE, pose[2]])
        heading = np.diff(np.vstack([pose[None, :2], reference]), axis=0)
        norm = np.hypot(heading[:, 0], heading[:, 1])
        # at the path's end keep the last direction: each step takes the one of the last
        # step up to it that moves (or of the first)
        steps = np.arange(len(norm))
        last = np.maximum.accumulate(np.where((norm >= 1.0) | (steps == 0), steps, 0))
        heading, norm = heading[last], norm[last]
        # no direction where the reference has (all but) stopped: no heading cost there
        heading = heading / np.maximum(norm, 1e-9)[:, None] * (norm >= 1.0)[:, None]
        ref = np.column_stack([reference / SCALE, heading])
        return np.concatenate([x0, ref.ravel(), slots.ravel()])

    def _initial_guess(self, pose: np.ndarray, m: int) -> dict:
        n = self.horizon
        if self._warm is not None:
            sol = self._warm["x"]
            # shift by one stage (5 numbers), repeat the last; the state starts at the pose
            guess = np.concatenate([sol[5:], sol[-5:]])
            guess[:3] = [pose[0] / SCALE, pose[1] / SCALE, pose[2]]
            out = {"x0": guess}
            if self._active_solver == "ipopt" and self._warm["m"] == m:
                out.update(lam_x0=self._warm["lam_x"], lam_g0=self._warm["lam_g"])
            return out
        state = np.array([pose[0] / SCALE, pose[1] / SCALE, pose[2]])
        guess = np.concatenate([np.concatenate([state, [0.0, 0.0]])] * n + [state])
        return {"x0": guess}

    def _solve(self, pose: np.ndarray, reference: np.ndarray) -> np.ndarray | None:
        m = self._slots(pose)
        solver, bounds = self._get(self._active_solver, m)
        if self._warm is not None:
            # keep the heading continuous with the last plan (a jump of 2 pi between
            # pi and -pi would wreck the warm start)
            near = self._warm["x"][5 + 2]
            pose = np.array([pose[0], pose[1], near + wrap_angle(pose[2] - near)])
        args = dict(bounds, p=self._parameters(pose, reference, m), **self._initial_guess(pose, m))
        t0 = time.perf_counter()
        result, ok, iterations = self._call(solver, args)
        if not ok and self._active_solver == "fatrop":
            # an ipopt twin solves the ticks fatrop fails (typically a cold start at rest,
            # where the all-zero guess is a saddle point)
            args.pop("lam_x0", None)
            args.pop("lam_g0", None)
            result, ok, more = self._call(self._get("ipopt", m)[0], args)
            iterations += more
            self.stats["rescued"] += int(ok)
        self.stats["solve_times"].append(time.perf_counter() - t0)
        self.stats["solves"] += 1
        self.stats["iterations"].append(iterations)
        if not ok:
            self.stats["failures"] += 1
            self._warm = None
            return None
        sol = np.array(result["x"].elements())  # (the cheapest way out of a DM)
        self._warm = {
            "x": sol,
            # the multipliers only go back to the solver (ipopt's warm start): as they are
            "lam_x": result["lam_x"],
            "lam_g": result["lam_g"],
            "m": m,
        }
        self._last_u = sol[3 : 5 * self.horizon : 5].copy(), sol[4 : 5 * self.horizon : 5].copy()
        self._last_step = 0
        return sol[3:5]

    @staticmethod
    def _call(solver, args: dict) -> tuple[dict | None, bool, int]:
        """Run a solver; any error is a failed solve, never an exception mid-match."""
        try:
            result = solver(**args)
            stats = solver.stats()
            return result, bool(stats["success"]), int(stats.get("iter_count", 0))
        except RuntimeError:
            return None, False, 0

    def _fallback(self, pose: np.ndarray) -> tuple[float, float]:
        """After a failed solve: the previous plan's next input if it keeps clear, else stop."""
        self.stats["fallbacks"] += 1
        if self._last_u is not None:
            self._last_step += 1
            k = self._last_step
            lefts, rights = self._last_u
            if k < len(lefts):
                left = float(np.clip(lefts[k], -1, 1)) * self.max_wheel_speed
                right = float(np.clip(rights[k], -1, 1)) * self.max_wheel_speed
                v, _ = self.drive.forward(left, right)
                ahead = pose[:2] + v * self.step * np.array([math.cos(pose[2]), math.sin(pose[2])])
                obs = self._inflated()
                if disc_free(ahead, obs, slack=0.0):
                    return float(left), float(right)
        return 0.0, 0.0
