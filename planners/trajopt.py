"""Optimization-based planners with CasADi: ``trajopt``, ``<planner>+trajopt`` and
``trajopt-unicycle``.

``trajopt`` moves ``waypoints`` points between the fixed start and goal to minimize the path's
length (through the sum of squared segment lengths, whose minimum is the shortest path
evenly sampled; plus, weighted, its turning: the squared second differences) subject to every
waypoint and every segment's midpoint keeping ``robot_radius + margin`` from each obstacle
and staying inside the bounds. It is a local method: it keeps the homotopy class (the side
of each obstacle) of its initial path. So it starts from a straight line nudged around the
obstacles, and from seeded restarts that nudge them to either side, and keeps the shortest
result that passes the exact segment check; ``failed`` when none does.

``<planner>+trajopt`` starts instead from another planner's path (resampled), which chooses
the homotopy; the optimized path is kept only if it passes the exact check and is shorter,
else the first planner's path stands and ``reason`` says so.

``trajopt-unicycle`` optimizes a trajectory of the differential drive itself: poses and wheel
speeds at ``waypoints`` knots, with the kinematics as constraints, the wheel-speed limits as
bounds and the duration to minimize; it returns ``trajectory`` rows ``x, y, theta, t``.

As in the MPC (control/mpc.py): the NLP is built once per shape (points, obstacle count)
with the start, goal and obstacles as parameters (``prepare`` builds it ahead: with hundreds
of obstacles that takes seconds); positions scaled to hundreds of pixels; ipopt, quiet.

All three honour ``Problem.time_limit``: ipopt's iteration callback stops a solve at the
deadline, restarts that do not fit are skipped, and the best valid path found so far is
returned, with ``reason`` and ``stats["cut_short"]`` saying it was cut short (``timeout``
when none was found). ``<planner>+trajopt`` gives the first planner half the limit.
"""

from __future__ import annotations

import dataclasses
import math
import time

import casadi as ca
import numpy as np

from arena_planners.core.geometry import convex_hull, disc_meets_polygon, wrap_angle, wrap_angles
from arena_planners.planners.base import Planner, failed_plan, solved_plan
from arena_planners.planners.collision import CollisionChecker
from arena_planners.planners.problem import Plan, Problem, path_length

SCALE = 100.0

# built NLPs, shared by every planner instance in the process: one per shape and settings
_CACHE: dict[tuple, tuple[ca.Function, dict]] = {}


class _Deadline(ca.Callback):
    """ipopt's iteration callback: asks it to stop once the plan's time is up (its
    ``deadline``, a ``time.perf_counter()`` instant, set before each solve), so that a
    solve ends within the time limit with its last iterate."""

    def __init__(self, name: str, nx: int, ng: int, np_: int):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_ = nx, ng, np_
        self.deadline = math.inf
        self.stopped = False
        self.last = None  # when the previous iteration ended
        self.started = 0.0  # when this solve began
        self.typical = 0.0  # s: a recent iteration's time, decaying (kept across solves)
        self.observe = None  # called with every OBSERVE_EVERY-th iterate, if set
        self.iteration = 0
        self.construct(name, {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = ca.nlpsol_out(i)
        size = {"f": 1, "x": self.nx, "lam_x": self.nx, "g": self.ng, "lam_g": self.ng}
        size["lam_p"] = self.np_
        return ca.Sparsity.dense(size.get(n, 0), 1 if n in size else 0)

    def eval(self, arg):
        now = time.perf_counter()
        # one iteration's time; before the first, ipopt's set-up (about as long)
        step = now - (self.started if self.last is None else self.last)
        self.last = now
        self.typical = max(step, 0.8 * self.typical)
        self.iteration += 1
        # by iterations, not seconds: what is seen (and may become the answer) must not
        # depend on the machine's speed
        if self.observe is not None and self.iteration % OBSERVE_EVERY == 1:
            self.observe(np.asarray(arg[0]).ravel())
        if now + max(step, self.typical) >= self.deadline:  # the next would end past it
            self.stopped = True
            return [1]  # nonzero: stop
        return [0]


def _with_deadline(name: str, nlp: dict, opts: dict) -> tuple[ca.Function, _Deadline]:
    """``nlpsol`` of ``nlp`` with a :class:`_Deadline` as its iteration callback."""
    sizes = [int(nlp[k].numel()) for k in ("x", "g", "p")]
    deadline = _Deadline(f"{name}_deadline", *sizes)
    return ca.nlpsol(name, "ipopt", nlp, {**opts, "iteration_callback": deadline}), deadline


def _solve(
    solver: ca.Function, info: dict, deadline: float, observe=None, **args
) -> tuple[dict, dict, bool]:
    """One solve that stops at ``deadline`` (and shows ``observe`` its iterates): its
    result, stats and whether it was cut."""
    watch = info["deadline"]
    watch.deadline, watch.stopped, watch.last = deadline, False, None
    watch.started = time.perf_counter()
    watch.observe, watch.iteration = observe, 0
    try:
        res = solver(**args)
    finally:
        watch.deadline, watch.observe = math.inf, None
    return res, solver.stats(), watch.stopped


#: trajopt looks at every this many-th iterate of a solve (its first among them) for a
#: valid path, the best of which it may answer with and its progress series records
OBSERVE_EVERY = 5


#: s per waypoint, and per waypoint and obstacle, that building each kind of NLP takes,
#: from measured starts (path, 30 waypoints: 0.03 s for 1 obstacle, 1.8 s for 200;
#: unicycle, 40 waypoints: 0.13 s for 1, 0.40 s for 40), raised whenever a build in this
#: process takes longer than they said. A plan does not begin a build it cannot finish
#: within its time limit.
_BUILD = {"path": [7e-4, 3e-4], "unicycle": [3.3e-3, 1.7e-4]}


def build_estimate(waypoints: int, obstacles: int, kind: str = "path") -> float:
    """s: how long building an NLP of this kind and size should take."""
    fixed, per = _BUILD[kind]
    return waypoints * (fixed + per * obstacles)


def _record_build(seconds: float, waypoints: int, obstacles: int, kind: str = "path") -> None:
    over = seconds / build_estimate(waypoints, obstacles, kind)
    if over > 1.0:
        _BUILD[kind] = [c * over for c in _BUILD[kind]]


def _time_to_build(waypoints: int, obstacles: int, deadline: float, kind: str = "path") -> bool:
    return time.perf_counter() + build_estimate(waypoints, obstacles, kind) < deadline


def resample(path: np.ndarray, n: int) -> np.ndarray:
    """``n`` points evenly spaced by arc length along a ``(K, 2+)`` path."""
    path = np.asarray(path, dtype=float)[:, :2]
    seg = np.hypot(*np.diff(path, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if cum[-1] <= 0:
        return np.repeat(path[:1], n, axis=0)
    s = np.linspace(0.0, cum[-1], n)
    return np.column_stack([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])])


def nudged_line(
    problem: Problem,
    n: int,
    side: float,
    margin: float,
    rng: np.random.Generator | None = None,
    jitter: float = 0.0,
) -> np.ndarray:
    """A straight line from start to goal whose points inside an inflated obstacle are
    pushed out of it, to the left (``side=+1``) or right (``-1``) of the line, or radially
    (``side=0``); ``jitter`` px of seeded noise on the inner points."""
    a, b = problem.start[:2], problem.goal[:2]
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = a + t * (b - a)
    d = b - a
    normal = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-9)
    if rng is not None and jitter > 0:
        pts[1:-1] += rng.normal(0.0, jitter, (n - 2, 2))
    for x, y, r in problem.obstacles:
        keep = r + problem.robot_radius + 2 * margin
        rel = pts[1:-1] - (x, y)
        dist = np.hypot(rel[:, 0], rel[:, 1])
        inside = dist < keep
        if not inside.any():
            continue
        if side == 0:
            direction = rel[inside] / np.maximum(dist[inside], 1e-9)[:, None]
        else:
            direction = np.tile(side * normal, (int(inside.sum()), 1))
            # from the disc's centre out along the chosen side, through the point
            centre = np.array([x, y])
            proj = (pts[1:-1][inside] - centre) @ (d / max(float(np.hypot(*d)), 1e-9))
            base = centre + np.outer(proj, d / max(float(np.hypot(*d)), 1e-9))
            off = np.sqrt(np.maximum(keep**2 - proj**2, 0.0))
            pts[1:-1][inside] = base + direction * off[:, None]
            continue
        pts[1:-1][inside] = (x, y) + direction * keep
    xmin, ymin, xmax, ymax = problem.cspace_bounds
    pts[1:-1] = np.clip(pts[1:-1], [xmin + margin, ymin + margin], [xmax - margin, ymax - margin])
    return pts


class TrajOpt(Planner):
    """Parameters
    ----------
    waypoints: points on the path, start and goal included.
    margin: extra clearance at the constrained points, px (the segments between them are
        checked exactly afterwards, so the margin must cover their sag).
    smoothness: weight of the turning term (squared second differences, px).
    restarts: initial paths tried (straight-nudged, then either side, then seeded jitter).
    max_iter: ipopt iterations per solve.
    nearby_only: constrain each solve by the obstacles that meet the convex hull of its
        initial path alone (:func:`nearby_obstacles`): shortening a path in its homotopy
        class never takes it out of that hull, so the others cannot touch the optimum, and
        the NLP is a fraction of the size (the exact check of every result still sees every
        obstacle). The NLPs are built for 0, 1, 2, 4, ... obstacles, padded with obstacles
        far away.
    """

    name = "trajopt"

    def __init__(
        self,
        waypoints: int = 30,
        margin: float = 1.0,
        smoothness: float = 0.0,
        restarts: int = 3,
        max_iter: int = 200,
        nearby_only: bool = True,
    ):
        super().__init__("analytic")
        if not (isinstance(waypoints, int) and waypoints >= 3):
            raise ValueError(f"trajopt: waypoints must be an integer >= 3, got {waypoints!r}")
        if margin < 0 or smoothness < 0:
            raise ValueError("trajopt: margin and smoothness must be >= 0")
        if not (isinstance(restarts, int) and restarts >= 1):
            raise ValueError("trajopt: restarts must be an integer >= 1")
        self.waypoints, self.margin, self.smoothness = waypoints, float(margin), smoothness
        self.restarts, self.max_iter = restarts, max_iter
        self.nearby_only = bool(nearby_only)

    # --- the NLP ----------------------------------------------------------------------

    def _key(self, m: int) -> tuple:
        return ("path", self.waypoints, m, self.smoothness, self.max_iter)

    def _solver(self, m: int) -> tuple[ca.Function, dict]:
        key = self._key(m)
        if key in _CACHE:
            return _CACHE[key]
        built = time.perf_counter()
        n = self.waypoints
        inner = ca.SX.sym("p", 2, n - 2)
        start, goal = ca.SX.sym("s", 2), ca.SX.sym("g", 2)
        obs = ca.SX.sym("o", 3, m)  # x, y and the keep-out radius, scaled
        box = ca.SX.sym("b", 4)
        pts = ca.horzcat(start, inner, goal)
        cost = 0
        for k in range(n - 1):
            # the sum of squared segment lengths: by Cauchy-Schwarz it is at least L^2 / (n - 1)
            # for a path of length L, with equality for evenly spaced points, so its minimum
            # is the shortest path, evenly sampled; and unlike the length itself it is a
            # well-conditioned quadratic (sliding points along a straight path changes it)
            d = pts[:, k + 1] - pts[:, k]
            cost += (n - 1) * ca.dot(d, d)
        for k in range(1, n - 1):
            dd = pts[:, k + 1] - 2 * pts[:, k] + pts[:, k - 1]
            cost += self.smoothness / SCALE * ca.dot(dd, dd)
        g = []
        for k in range(n - 1):
            checks = [pts[:, k + 1]] if k < n - 2 else []
            checks.append((pts[:, k] + pts[:, k + 1]) / 2)  # the segment's midpoint
            for q in checks:
                for j in range(m):
                    e = q - obs[:2, j]
                    g.append(ca.dot(e, e) - obs[2, j] ** 2)
        nlp = {
            "x": ca.vec(inner),
            "p": ca.vertcat(start, goal, ca.vec(obs), box),
            "f": cost,
            "g": ca.vertcat(*g) if g else ca.SX.zeros(0),
        }
        opts = {
            "print_time": 0,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": self.max_iter, "tol": 1e-7},
        }
        solver, deadline = _with_deadline("trajopt", nlp, opts)
        info = {"ng": len(g), "deadline": deadline}
        _CACHE[key] = (solver, info)
        _record_build(time.perf_counter() - built, n, m)
        return solver, info

    def optimize(
        self,
        problem: Problem,
        initial: np.ndarray,
        deadline: float = math.inf,
        observe=None,
        margin: float | None = None,
    ) -> tuple[np.ndarray | None, bool, int, int]:
        """Optimize the inner points of ``initial`` (``(waypoints, 2)``, px), stopping at
        ``deadline`` (a ``time.perf_counter()`` instant) with the last iterate; returns the
        path (``None`` when there was no time to begin), whether ipopt converged, its
        iteration count and how many obstacles constrained it. ``observe(path)``, if given,
        sees every :data:`OBSERVE_EVERY`-th iterate's path; ``margin`` (px) replaces the
        planner's own for this solve."""
        margin = self.margin if margin is None else margin
        obstacles = problem.obstacles
        if self.nearby_only:
            obstacles = nearby_obstacles(problem, initial, margin)
        size = len(obstacles)
        if self.nearby_only:  # an NLP of the next size built, padded
            size = _bucket(size, len(problem.obstacles))
        if self._key(size) not in _CACHE and not _time_to_build(self.waypoints, size, deadline):
            return None, False, 0, len(obstacles)  # prepare() builds it outside the limit
        solver, info = self._solver(size)
        keep = obstacles[:, 2] + problem.robot_radius + margin
        obs = np.column_stack([obstacles[:, :2], keep]) / SCALE
        if size > len(obs):  # padding: far away, never in the way
            obs = np.vstack([obs, np.tile(_FAR, (size - len(obs), 1))])
        xmin, ymin, xmax, ymax = problem.cspace_bounds
        box = np.array([xmin, ymin, xmax, ymax]) / SCALE
        p = np.concatenate([problem.start[:2] / SCALE, problem.goal[:2] / SCALE, obs.ravel(), box])
        n = self.waypoints
        lbx = np.tile([box[0], box[1]], n - 2)
        ubx = np.tile([box[2], box[3]], n - 2)
        x0 = np.clip((initial[1:-1] / SCALE).ravel(), lbx, ubx)

        def path_of(x: np.ndarray) -> np.ndarray:
            return np.vstack([problem.start[:2], x.reshape(-1, 2) * SCALE, problem.goal[:2]])

        if deadline - time.perf_counter() < 2 * info["deadline"].typical:
            # ipopt's set-up and first iteration would not end in time: no solve at all
            return None, False, 0, len(obstacles)

        res, stats, _ = _solve(
            solver, info, deadline, None if observe is None else lambda x: observe(path_of(x)),
            x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=np.zeros(info["ng"]), ubg=np.full(info["ng"], np.inf),
        )  # fmt: skip
        path = path_of(np.array(res["x"]).ravel())
        return path, bool(stats["success"]), int(stats.get("iter_count", 0)), len(obstacles)

    def prepare(self, problem: Problem) -> None:
        """Build the NLPs for ``problem``'s obstacle count, and time each one's set-up on a
        dummy problem (stopped at its first look at the clock), so that a plan does not
        begin a solve it cannot finish within its time limit."""
        m = len(problem.obstacles)
        for size in _buckets(m) if self.nearby_only else [m]:
            solver, info = self._solver(size)
            if info["deadline"].typical == 0.0:
                n = self.waypoints
                p = np.concatenate([[0.5, 0.5, 6.0, 4.0], np.tile(_FAR, size), [0, 0, 6.4, 4.8]])
                line = np.linspace([0.5, 0.5], [6.0, 4.0], n)[1:-1].ravel()
                _solve(
                    solver, info, 0.0, x0=line, p=p, lbx=0.0, ubx=10.0,
                    lbg=np.zeros(info["ng"]), ubg=np.full(info["ng"], np.inf),
                )  # fmt: skip

    def initial_paths(self, problem: Problem) -> list[np.ndarray]:
        rng = np.random.default_rng([problem.seed, 0x7A])
        out = []
        for k in range(self.restarts):
            if k < 3:
                out.append(nudged_line(problem, self.waypoints, (0.0, 1.0, -1.0)[k], self.margin))
            else:
                out.append(
                    nudged_line(
                        problem,
                        self.waypoints,
                        float(rng.choice([-1, 1])),
                        self.margin,
                        rng,
                        jitter=10.0,
                    )
                )
        return out

    def _plan(self, problem: Problem, deadline: float | None = None) -> Plan:
        if deadline is None:
            deadline = time.perf_counter() + problem.time_limit
        t0 = time.perf_counter()
        checker = CollisionChecker(
            problem.obstacles, problem.bounds, problem.robot_radius, backend="analytic"
        )
        best, iterations, solves, converged = None, 0, 0, 0
        progress: list[list[float | None]] = []

        def consider(path: np.ndarray) -> None:
            # any valid path seen, an iterate's too, may be the answer: the best so far
            nonlocal best
            if checker.path_free(path):
                length = path_length(path)
                if best is None or length < best[1]:
                    best = (path.copy(), length)
            progress.append([time.perf_counter() - t0, None if best is None else best[1]])

        out_of_time = False
        for initial in self.initial_paths(problem):
            if time.perf_counter() >= deadline:
                break
            path, ok, its, _ = self.optimize(problem, initial, deadline, observe=consider)
            if path is None:  # too little time left to begin a solve
                out_of_time = True
                break
            iterations += its
            solves += 1
            converged += ok
            consider(path)
        cut = out_of_time or time.perf_counter() >= deadline
        stats = {
            "iterations": iterations,
            "solves": solves,
            "converged": converged,  # solves ipopt finished, not cut by max_iter or time
            "nodes": self.waypoints,
            "cut_short": cut,
            "clock_bound": cut,
            "progress": progress,  # the best valid path's length over the iterations
        }
        why = f"cut short by the time limit after {solves} of {self.restarts} solves"
        if best is None:
            return failed_plan(
                "timeout" if cut else "failed",
                why if cut else "no restart gave a collision-free path",
                stats,
                collision_checks=checker.checks,
            )
        return solved_plan(
            best[0], stats, reason=why if cut else "", collision_checks=checker.checks
        )


class Refine(Planner):
    """``<planner>+trajopt``: optimize another planner's path, in its homotopy class.

    Parameters are trajopt's (``waypoints``, ``smoothness``, ``max_iter``), and

    - ``waypoints``: 60 by default, twice trajopt's: a polygon round an arc of radius ``R``
      with chords of length ``h`` is about ``h^2 / (12 R^2)`` longer than the arc, and a
      refined path hugs the obstacles (30 points leave the trap family's paths 1.005 of
      the optimum, 60 points 1.0014, for 1-2 ms more on the other families).

    - ``margin``: px kept from the obstacles at the constrained points (waypoints and
      segment midpoints); ``None`` (the default) takes the least that covers the sag of the
      segments between them: a chord of length ``c`` with both ends on a circle of radius
      ``R`` dips ``c^2 / (8 R)`` inside it, and ``c`` is half the waypoint spacing. A fixed
      1 px costs about 1/75 of every arc the path hugs (robot 40 px, disc 35 px).
    - ``nearby_only``: as trajopt's.
    """

    def __init__(
        self,
        inner: Planner,
        waypoints: int = 60,
        margin: float | None = None,
        smoothness: float = 0.0,
        max_iter: int = 200,
        nearby_only: bool = True,
    ):
        super().__init__(inner.backend)
        if margin is not None and not margin >= 0:
            raise ValueError(f"+trajopt: margin must be >= 0 or None, got {margin!r}")
        self.inner = inner
        self.margin = margin
        self.nearby_only = bool(nearby_only)
        self.opt = TrajOpt(
            waypoints=waypoints,
            margin=1.0 if margin is None else margin,
            smoothness=smoothness,
            restarts=1,
            max_iter=max_iter,
            nearby_only=nearby_only,
        )
        self.name = f"{inner.name}+trajopt"

    def prepare(self, problem: Problem) -> None:
        self.inner.prepare(problem)
        self.opt.prepare(problem)

    def _plan(self, problem: Problem) -> Plan:
        deadline = time.perf_counter() + problem.time_limit  # the inner plan's time counts
        # the inner planner gets half the limit, the optimization the rest
        first = self.inner.plan(problem.replace(time_limit=problem.time_limit / 2))
        if not first.solved or first.path.shape[1] != 2:
            return first
        if time.perf_counter() >= deadline:
            reason = f"no time left to optimize: kept {self.inner.name}'s path"
            stats = dict(first.stats, clock_bound=True)
            return dataclasses.replace(first, time=0.0, reason=reason, stats=stats)
        checker = CollisionChecker(
            problem.obstacles, problem.bounds, problem.robot_radius, backend="analytic"
        )
        initial = resample(first.path, self.opt.waypoints)
        margin = self.margin
        if margin is None:
            margin = sag_margin(problem, first.length, self.opt.waypoints)
        path, ok, its, used = self.opt.optimize(problem, initial, deadline, margin=margin)
        out_of_time = time.perf_counter() >= deadline  # ipopt may have been cut short
        if path is None:
            reason = f"no time left to optimize: kept {self.inner.name}'s path"
            stats = dict(first.stats, clock_bound=True)
            return dataclasses.replace(first, time=0.0, reason=reason, stats=stats)
        stats = dict(
            first.stats,
            trajopt_iterations=its,
            trajopt_converged=ok,
            inner_length=first.length,
            inner_time=first.time,
            trajopt_obstacles=used,
            trajopt_margin=margin,
            clock_bound=bool(first.stats.get("clock_bound")) or out_of_time,
        )
        length = path_length(path)
        kept = None
        if not checker.path_free(path):
            kept = f"trajopt's path failed the exact check: kept {self.inner.name}'s"
        elif length >= first.length:
            kept = f"trajopt did not shorten {self.inner.name}'s path: kept it"
        if kept is not None:
            path, length = first.path, first.length
        return dataclasses.replace(
            first,
            path=path,
            length=length,
            time=0.0,
            reason=kept or "",
            stats=stats,
            trajectory=first.trajectory if kept else None,
            overhead_s=0.0,  # the inner plan's time already leaves its overhead out
        )


#: a padding obstacle (scaled centre x, y and keep-out radius): far outside any image
_FAR = np.array([-100.0, -100.0, 0.0])


def _bucket(k: int, m: int) -> int:
    """The NLP size for ``k`` of ``m`` obstacles: the next power of two, at most ``m``."""
    if k == 0:
        return 0
    size = 1
    while size < k:
        size *= 2
    return min(size, m)


def _buckets(m: int) -> list[int]:
    """Every size :func:`_bucket` gives for ``m`` obstacles."""
    return sorted({_bucket(k, m) for k in range(m + 1)})


def sag_margin(problem: Problem, length: float, waypoints: int) -> float:
    """px: the most a segment between two constrained points (a waypoint and a midpoint,
    half the spacing of ``waypoints`` points along ``length`` px) dips into the tightest
    inflated obstacle when both its ends lie on it (the sagitta ``R - sqrt(R^2 - c^2 / 4)``,
    about ``c^2 / (8 R)``; a chord longer than the disc's diameter can dip at most ``R``),
    with a tenth more. A point obstacle and a point robot (``R = 0``) need none."""
    if len(problem.obstacles) == 0:
        return 0.0
    tightest = float(np.min(problem.obstacles[:, 2])) + problem.robot_radius
    half = min(length / (waypoints - 1) / 4, tightest)  # half the chord, at most R
    return 1.1 * (tightest - math.sqrt(tightest * tightest - half * half))


def nearby_obstacles(problem: Problem, path: np.ndarray, margin: float) -> np.ndarray:
    """The rows of ``problem.obstacles`` whose disc, inflated by the robot's radius and
    ``margin``, meets the convex hull of ``path`` (the only ones the shortest path of its
    homotopy class can touch)."""
    hull = convex_hull(path)
    grow = problem.robot_radius + margin
    keep = [disc_meets_polygon(x, y, r + grow, hull) for x, y, r in problem.obstacles]
    return problem.obstacles[np.array(keep, dtype=bool)].reshape(-1, 3)


class UnicycleTrajOpt(Planner):
    """``trajopt-unicycle``: a time-optimal trajectory of the differential drive.

    Knots ``x, y, theta`` and wheel speeds (normalized to [-1, 1]) over ``waypoints``
    intervals of a free duration, RK4 kinematics as constraints, clearance at every knot,
    bounds; the cost is the duration plus a little wheel effort. Initialized from
    ``trajopt``'s path; the start heading is the problem's (or faces the first segment), the
    goal heading is free unless given.

    Parameters: ``waypoints`` (intervals), ``margin`` px, ``wheel_base`` px,
    ``max_wheel_speed`` px/s, ``max_iter``.
    """

    name = "trajopt-unicycle"

    def __init__(
        self,
        waypoints: int = 40,
        margin: float = 2.0,
        wheel_base: float = 121.0,
        max_wheel_speed: float = 100.0,
        max_iter: int = 300,
    ):
        super().__init__("analytic")
        if not (isinstance(waypoints, int) and waypoints >= 2):
            raise ValueError(
                f"trajopt-unicycle: waypoints must be an integer >= 2, got {waypoints!r}"
            )
        if margin < 0 or not (wheel_base > 0 and max_wheel_speed > 0):
            raise ValueError(
                "trajopt-unicycle: margin must be >= 0, wheel_base and max_wheel_speed > 0"
            )
        self.waypoints, self.margin = waypoints, float(margin)
        self.wheel_base, self.max_wheel_speed, self.max_iter = wheel_base, max_wheel_speed, max_iter
        self.path_planner = TrajOpt(waypoints=waypoints + 1, margin=margin)

    def _built(self, m: int, goal_heading: bool) -> bool:
        return any(k[:4] == ("unicycle", self.waypoints, m, goal_heading) for k in _CACHE)

    def _solver(self, m: int, goal_heading: bool):
        key = (
            "unicycle",
            self.waypoints,
            m,
            goal_heading,
            self.wheel_base,
            self.max_wheel_speed,
            self.max_iter,
        )
        if key in _CACHE:
            return _CACHE[key]
        built = time.perf_counter()
        n, vmax, base = self.waypoints, self.max_wheel_speed, self.wheel_base
        xs = ca.SX.sym("x", 3, n + 1)
        us = ca.SX.sym("u", 2, n)
        total = ca.SX.sym("T")
        start, goal = ca.SX.sym("s", 3), ca.SX.sym("g", 3)
        obs = ca.SX.sym("o", 3, m)
        h = total / n

        def f(x, u):
            v = (u[0] + u[1]) / 2 * vmax / SCALE
            w = (u[1] - u[0]) * vmax / base
            return ca.vertcat(v * ca.cos(x[2]), v * ca.sin(x[2]), w)

        g, cost = [xs[:, 0] - start], total + 1e-3 * ca.sumsqr(us)
        g.append(xs[:2, n] - goal[:2])
        if goal_heading:
            g.append(ca.sin(xs[2, n] - goal[2]))
        for k in range(n):
            x, u = xs[:, k], us[:, k]
            k1 = f(x, u)
            k2 = f(x + h / 2 * k1, u)
            k3 = f(x + h / 2 * k2, u)
            k4 = f(x + h * k3, u)
            g.append(xs[:, k + 1] - (x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
        n_eq = sum(int(e.numel()) for e in g)
        for k in range(1, n):
            for j in range(m):
                e = xs[:2, k] - obs[:2, j]
                g.append(ca.dot(e, e) - obs[2, j] ** 2)
        w = ca.vertcat(ca.vec(xs), ca.vec(us), total)
        nlp = {"x": w, "p": ca.vertcat(start, goal, ca.vec(obs)), "f": cost, "g": ca.vertcat(*g)}
        opts = {
            "print_time": 0,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": self.max_iter},
        }
        solver, deadline = _with_deadline("trajopt_unicycle", nlp, opts)
        info = {"n_eq": n_eq, "ng": int(ca.vertcat(*g).numel()), "deadline": deadline}
        _CACHE[key] = (solver, info)
        _record_build(time.perf_counter() - built, self.waypoints, m, "unicycle")
        return solver, info

    def prepare(self, problem: Problem) -> None:
        self.path_planner.prepare(problem)
        self._solver(len(problem.obstacles), len(problem.goal) > 2)

    def _plan(self, problem: Problem) -> Plan:
        t0 = time.perf_counter()
        deadline = t0 + problem.time_limit
        # the path it starts from gets half the time, the trajectory the rest
        first = self.path_planner._plan(problem, deadline=t0 + problem.time_limit / 2)
        if not first.solved:
            return first
        n = self.waypoints
        route = resample(first.path, n + 1)
        heading = np.arctan2(*np.diff(route, axis=0)[:, ::-1].T)
        heading = np.unwrap(np.concatenate([heading, heading[-1:]]))
        start_heading = float(problem.start[2]) if len(problem.start) > 2 else heading[0]
        goal_heading = len(problem.goal) > 2
        m = len(problem.obstacles)
        if not self._built(m, goal_heading) and not _time_to_build(n, m, deadline, "unicycle"):
            why = (
                f"no time to build its NLP for {m} obstacles (about "
                f"{build_estimate(n, m, 'unicycle'):.2f} s; prepare() builds it outside the "
                "time limit)"
            )
            return failed_plan("timeout", why, {"clock_bound": True}, path=first.path)
        solver, info = self._solver(m, goal_heading)
        keep = problem.obstacles[:, 2] + problem.robot_radius + self.margin
        obs = np.column_stack([problem.obstacles[:, :2], keep]) / SCALE
        goal = np.array(
            [problem.goal[0], problem.goal[1], problem.goal[2] if goal_heading else 0.0]
        )
        start = np.array([problem.start[0], problem.start[1], start_heading])
        p = np.concatenate([start / [SCALE, SCALE, 1], goal / [SCALE, SCALE, 1], obs.ravel()])
        heading[0] = start_heading + wrap_angle(heading[0] - start_heading)
        states = np.column_stack([route / SCALE, heading])
        duration = first.length / (0.7 * self.max_wheel_speed)
        x0 = np.concatenate([states.ravel(), np.full(2 * n, 0.7), [duration]])
        xmin, ymin, xmax, ymax = problem.cspace_bounds
        lo_state = [xmin / SCALE, ymin / SCALE, -ca.inf]
        hi_state = [xmax / SCALE, ymax / SCALE, ca.inf]
        lbx = np.concatenate([np.tile(lo_state, n + 1), -np.ones(2 * n), [0.05]])
        ubx = np.concatenate([np.tile(hi_state, n + 1), np.ones(2 * n), [600.0]])
        lbg = np.zeros(info["ng"])
        ubg = np.concatenate([np.zeros(info["n_eq"]), np.full(info["ng"] - info["n_eq"], np.inf)])
        res, solver_stats, cut = _solve(
            solver, info, deadline, x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg
        )
        ok = bool(solver_stats["success"])
        sol = np.array(res["x"]).ravel()
        poses = sol[: 3 * (n + 1)].reshape(n + 1, 3) * [SCALE, SCALE, 1]
        poses[:, 2] = wrap_angles(poses[:, 2])
        total = float(sol[-1])
        times = np.linspace(0.0, total, n + 1)
        stats = {
            "iterations": int(solver_stats.get("iter_count", 0)),
            "duration": total,
            "nodes": n + 1,
            "cut_short": cut,
            "clock_bound": cut,
        }
        checker = CollisionChecker(
            problem.obstacles, problem.bounds, problem.robot_radius, backend="analytic"
        )
        if not ok or not checker.path_free(poses):
            return failed_plan(
                "timeout" if cut else "failed",
                "cut short by the time limit before the trajectory converged"
                if cut
                else "the unicycle optimization did not converge to a collision-free trajectory",
                stats,
                dims=3,
                collision_checks=checker.checks,
            )
        return solved_plan(
            poses,
            stats,
            collision_checks=checker.checks,
            trajectory=np.column_stack([poses, times]),
        )
