"""Closed-loop matches: DESIGN.md's control tick, played out in simulated time.

Each tick: render the frame; each robot perceives it (through ``vision``, or the ground
truth for ablation); its tactic decides a goal, a laser angle and whether to fire; its
planner (re)plans when the goal moves, the path is blocked, or on a period; its path
follower and controller turn the path into wheel speeds; the world steps. The same
:class:`MatchSpec` always gives the same :class:`MatchResult` (up to wall-clock timings).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import control
import planners
import vision
from arena import tactics as tactic_registry
from arena.game.render import Camera, render
from arena.game.robot import Command, RobotSpec
from arena.game.scenario import Scenario
from arena.game.scenarios import generate
from arena.game.world import Event, World
from arena.recovery import Recovery, clearance, edge_clearance, edge_room, short_moves
from arena.tactics import Decision, Observation

PERCEPTIONS = ("vision", "truth")
STAGES = ("render", "vision", "tactic", "plan", "control", "physics")
_EDGE_SAFE = 1.0  # px a robot's own commands keep its footprint inside the image
_WIDE_TIME = 5.0  # s after backing off that plans keep the footprint's circumscribed disc


@dataclass(frozen=True)
class Team:
    """One side: its tactic, planner and controller (registry names with parameters), its
    perception (``vision`` or ``truth``), its replanning policy, and the robot radius its
    planner inflates obstacles by (a trade-off the harness can sweep: the circumscribed
    disc, ~80 px, is safe but leaves little room). It replans every ``replan_period`` s,
    when the path is blocked, and when the goal moves by more than ``replan_shift`` of its
    distance from the robot (at least 10 px): a far goal that drifts a little does not
    change the way there. ``edge_margin`` keeps the robot's centre
    this far from the image edge (default: the circumscribed radius, so that no heading
    takes the footprint out of the image, which loses the match). A robot that drives for
    ``stuck_time`` s without getting anywhere (its footprint against an obstacle) backs off
    and plans afresh (:mod:`arena.recovery`; 0: never)."""

    tactic: str = "attack"
    planner: str = "rrtconnect"
    controller: str = "pi"
    perception: str = "vision"
    robot_radius: float = 45.0
    replan_period: float = 1.0
    replan_shift: float = 0.2
    tactic_params: dict = field(default_factory=dict)
    planner_params: dict = field(default_factory=dict)
    controller_params: dict = field(default_factory=dict)
    planning_time: float = 0.1
    edge_margin: float = RobotSpec().circumscribed_radius
    stuck_time: float = 1.0

    def __post_init__(self) -> None:
        if self.perception not in PERCEPTIONS:
            raise ValueError(f"perception must be one of {PERCEPTIONS}, got {self.perception!r}")
        if not self.robot_radius >= 0:
            raise ValueError(f"robot_radius must be >= 0, got {self.robot_radius!r}")
        if not self.edge_margin >= self.robot_radius:
            raise ValueError(
                f"edge_margin ({self.edge_margin}) must be >= robot_radius ({self.robot_radius})"
            )
        if not self.replan_period > 0:
            raise ValueError(f"replan_period must be > 0, got {self.replan_period!r}")
        if not self.stuck_time >= 0:
            raise ValueError(
                f"stuck_time must be >= 0 s (0: never recover), got {self.stuck_time!r}"
            )
        if not self.replan_shift >= 0:
            raise ValueError(f"replan_shift must be >= 0, got {self.replan_shift!r}")
        if self.tactic not in tactic_registry.available():
            raise ValueError(
                f"unknown tactic {self.tactic!r}; available: {tactic_registry.available()}"
            )
        planners.parameters(self.planner)  # unknown names fail here, with the list
        control.parameters(self.controller)


@dataclass(frozen=True)
class MatchSpec:
    """A match: the scenario (a family name with ``scenario_seed``, a TOML path, or a
    :class:`Scenario`), the attacker (robot A) and the hider (robot B), the control period,
    the time limit, camera noise and lighting, and the seed every random choice flows from.
    Vision follows the markers between full looks at the frame every ``vision_refresh`` s
    (:class:`vision.Tracker`; 0: a full :func:`vision.perceive` every frame)."""

    scenario: str | Scenario = "course"
    scenario_seed: int = 0
    attacker: Team = field(default_factory=Team)
    hider: Team = field(default_factory=lambda: Team(tactic="hide"))
    control_period: float = 1 / 30
    time_limit: float = 60.0
    seed: int = 0
    noise: float = 0.0
    lighting: float = 0.0
    vision_refresh: float = 1.0

    def __post_init__(self) -> None:
        if not self.vision_refresh >= 0:
            raise ValueError(f"vision_refresh must be >= 0 s, got {self.vision_refresh!r}")

    def build_scenario(self) -> Scenario:
        if isinstance(self.scenario, Scenario):
            return self.scenario
        if str(self.scenario).endswith(".toml") or Path(str(self.scenario)).is_file():
            return Scenario.load(self.scenario)
        return generate(self.scenario, self.scenario_seed)


@dataclass
class MatchResult:
    """How a match went: ``outcome`` (``hit``, ``miss``, ``timeout``, ``out_of_bounds``),
    ``winner`` (``attacker`` or ``hider``), simulated ``time``, every event, both robots'
    trajectories (``times`` and ``(T, 3)`` poses), the planned paths over time, wall-clock
    seconds per stage, and counts (replans, planner failures, fallbacks, collisions,
    recoveries from being stuck, MPC failures)."""

    outcome: str
    winner: str
    time: float
    events: list[Event]
    times: np.ndarray
    trajectories: dict[str, np.ndarray]
    paths: list[tuple[float, str, np.ndarray]]
    timings: dict[str, float]
    counts: dict[str, int]
    ticks: int
    hide_points: list[tuple[float, np.ndarray]] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    mpc: dict = field(default_factory=lambda: {"solves": 0, "median_ms": None, "p95_ms": None})

    @property
    def hit(self) -> bool:
        return self.outcome == "hit"

    def summary(self) -> str:
        c = self.counts
        per_tick = {k: 1e3 * v / max(self.ticks, 1) for k, v in self.timings.items()}
        stages = ", ".join(f"{k} {v:.2f}" for k, v in per_tick.items())
        return (
            f"outcome {self.outcome} (winner: {self.winner}) at {self.time:.2f} s; "
            f"replans {c['replans']}, planner failures {c['planner_failures']}, "
            f"fallbacks {c['fallbacks']}, collisions {c['collisions']}, "
            f"recoveries {c['recoveries']}, "
            f"mpc failures {c['mpc_failures']}; ms per tick: {stages}"
        )


class _Side:
    """The running state of one team in a match."""

    def __init__(
        self, role: str, team: Team, robot: str, spec: RobotSpec, seed: int, period: float
    ):
        self.role, self.team, self.robot, self.spec = role, team, robot, spec
        params = dict(team.tactic_params)
        if team.tactic in ("attack",):
            params.setdefault("laser_offset", spec.laser_offset)
            params.setdefault("servo_limit", spec.servo_limit)
            params.setdefault("slew_rate", spec.servo_slew_rate)
            params.setdefault("control_period", period)
        if team.tactic in ("hide", "wander", "flee"):
            params.setdefault("robot_radius", team.robot_radius)
        self.tactic = tactic_registry.make(team.tactic, **params)
        self.tactic.reset(seed)
        self.planner = planners.make(team.planner, **team.planner_params)
        cparams = dict(team.controller_params)
        cparams.setdefault("max_wheel_speed", spec.max_wheel_speed)
        cparams.setdefault("wheel_base", spec.wheel_base)
        if team.controller == "mpc":
            cparams.setdefault("robot_radius", team.robot_radius)
        self.controller = control.make(team.controller, **cparams)
        self.follower: control.PathFollower | None = None
        self.path: np.ndarray | None = None
        self.goal: np.ndarray | None = None
        self.planned_at = -math.inf
        self.plan_obstacles: np.ndarray | None = None
        self.same_obstacles: np.ndarray | None = None  # seen to be plan_obstacles' discs
        self.fire_held = False
        self.recovery = Recovery(spec, team.stuck_time)
        self.wide_until = -math.inf  # plans go round wider until then (after a recovery)
        self.image = (0.0, 0.0, 640.0, 480.0)


def play(spec: MatchSpec, record: bool = False, frame_every: int = 3) -> MatchResult:
    """Play one match; ``record`` keeps every ``frame_every``-th rendered frame."""
    scenario = spec.build_scenario()
    robot = RobotSpec()
    world = World(scenario, robot, time_limit=spec.time_limit)
    sides = [
        _Side("attacker", spec.attacker, "A", robot, spec.seed, spec.control_period),
        _Side("hider", spec.hider, "B", robot, spec.seed + 1, spec.control_period),
    ]
    bounds = (0.0, 0.0, float(scenario.size[0]), float(scenario.size[1]))
    for side in sides:
        side.image = bounds
    timings = dict.fromkeys(STAGES, 0.0)
    counts = {
        "replans": 0,
        "planner_failures": 0,
        "fallbacks": 0,
        "collisions": 0,
        "recoveries": 0,
        "mpc_failures": 0,
    }
    events: list[Event] = []
    times, traj = [0.0], {"A": [world.pose_tuple("A")], "B": [world.pose_tuple("B")]}
    paths: list[tuple[float, str, np.ndarray]] = []
    hides: list[tuple[float, np.ndarray]] = []
    frames: list[np.ndarray] = []
    tick = 0
    truth_free = None
    camera = Camera(world)
    tracker = None
    if any(s.team.perception == "vision" for s in sides):
        # one perception from A's point of view serves both (B's view swaps own and
        # enemy); markers followed between full looks every vision_refresh s
        refresh = max(int(round(spec.vision_refresh / spec.control_period)), 1)
        offsets = (robot.marker_front, robot.marker_rear)
        tracker = vision.Tracker("A", marker_offsets=offsets, refresh=refresh)
    while world.outcome is None:
        t0 = time.perf_counter()
        frame = camera.frame(spec.noise, spec.lighting, seed=spec.seed * 1_000_003 + tick)
        t1 = time.perf_counter()
        timings["render"] += t1 - t0
        if record and tick % frame_every == 0:
            frames.append(frame.copy())
        scene = None
        if tracker is not None:
            scene = tracker.track(frame)
        if truth_free is None and any(s.team.perception == "truth" for s in sides):
            truth_free = _truth_free(world)
        timings["vision"] += time.perf_counter() - t1
        commands = {}
        for side in sides:
            obs = _observe(side, world, scene, truth_free, bounds)
            t2 = time.perf_counter()
            decision = side.tactic.decide(obs)
            t3 = time.perf_counter()
            timings["tactic"] += t3 - t2
            if (
                side.role == "hider"
                and decision.goal is not None
                and (not hides or hides[-1][1].tolist() != decision.goal.tolist())
            ):
                hides.append((world.time, decision.goal.copy()))
            _replan(side, obs, decision, world.time, counts, paths)
            t4 = time.perf_counter()
            timings["plan"] += t4 - t3
            commands[side.robot] = _command(side, obs, decision, spec.control_period)
            timings["control"] += time.perf_counter() - t4
        t5 = time.perf_counter()
        step_events = world.step(commands, spec.control_period)
        timings["physics"] += time.perf_counter() - t5
        events += step_events
        if step_events:
            counts["collisions"] += sum(e.kind == "collision" for e in step_events)
        tick += 1
        times.append(world.time)
        for r in ("A", "B"):
            traj[r].append(world.pose_tuple(r))
    solve_times: list[float] = []
    for side in sides:
        counts["recoveries"] += side.recovery.recoveries
        if side.team.controller == "mpc":
            counts["mpc_failures"] += side.controller.stats["failures"]
            solve_times += side.controller.stats["solve_times"]
    mpc = {
        "solves": len(solve_times),
        "median_ms": float(np.median(solve_times)) * 1e3 if solve_times else None,
        "p95_ms": float(np.percentile(solve_times, 95)) * 1e3 if solve_times else None,
    }
    outcome = world.outcome
    if outcome.kind == "hit":
        winner = "attacker"
    elif outcome.kind == "out_of_bounds":
        winner = "hider" if outcome.team == "A" else "attacker"
    else:
        winner = "hider"
    if record:
        frames.append(render(world, seed=spec.seed))
    return MatchResult(
        outcome.kind,
        winner,
        outcome.time,
        events,
        np.array(times),
        {r: np.array(v) for r, v in traj.items()},
        paths,
        timings,
        counts,
        tick,
        hides,
        frames,
        mpc,
    )


def _truth_free(world: World) -> np.ndarray:
    w, h = world.size
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    free = np.ones((h, w), dtype=bool)
    for x, y, r in world.obstacles:
        free &= (xs - x) ** 2 + (ys - y) ** 2 >= r * r
    return free


def _observe(side: _Side, world: World, scene, truth_free, image) -> Observation:
    other = "B" if side.robot == "A" else "A"
    # the bounds the team plans in: the image shrunk so that the disc of robot_radius stays
    # edge_margin from the edge
    inset = side.team.edge_margin - side.team.robot_radius
    bounds = (image[0] + inset, image[1] + inset, image[2] - inset, image[3] - inset)
    if side.team.perception == "truth":
        spec = world.specs[other]
        front, rear = spec.marker_points(world.pose(other))
        return Observation(
            world.pose(side.robot),
            world.pose(other),
            (tuple(front), tuple(rear)),
            world.obstacles,
            truth_free,
            bounds,
            world.time,
        )
    # one perception from A's point of view serves both: B's view swaps own and enemy
    own_pose, enemy_pose = (
        (scene.self_pose, scene.enemy_pose)
        if side.robot == "A"
        else (scene.enemy_pose, scene.self_pose)
    )
    enemy_side = "enemy" if side.robot == "A" else "own"
    markers = tuple(o.centroid for o in scene.objects if o.kind.startswith(enemy_side))
    return Observation(
        own_pose, enemy_pose, markers, scene.obstacles, scene.free_mask, bounds, world.time
    )


def _replan(
    side: _Side, obs: Observation, decision: Decision, now: float, counts: dict, paths: list
) -> None:
    if decision.goal is None or obs.own is None:
        side.goal, side.path, side.follower = None, None, None
        return
    goal = decision.goal
    gx, gy = float(goal[0]), float(goal[1])
    shift = side.team.replan_shift * math.hypot(gx - obs.own[0], gy - obs.own[1])
    moved = side.goal is None or math.hypot(gx - side.goal[0], gy - side.goal[1]) > max(10.0, shift)
    due = now - side.planned_at >= side.team.replan_period
    # the path was planned clear of the obstacles then seen: it can be blocked only if they
    # have changed since (a new one seen, one moved)
    changed = False
    if side.path is not None and obs.obstacles is not side.same_obstacles:
        changed = _moved(side.plan_obstacles, obs.obstacles)
        # the tracker hands the same array on until its next full look: compare it once
        side.same_obstacles = None if changed else obs.obstacles
    blocked = changed and not _path_clear(side, obs)
    if not (moved or due or blocked or side.path is None):
        return
    side.goal, side.planned_at = goal.copy(), now
    side.plan_obstacles = side.same_obstacles = obs.obstacles
    counts["replans"] += 1
    plan = None
    if now < side.wide_until:
        # backed off after getting stuck: the way that went was too tight for the
        # footprint; go round wider (the circumscribed disc) if there is room
        wide = min(side.spec.circumscribed_radius, side.team.edge_margin)
        grow = wide - side.team.robot_radius
        if grow > 0:
            x0, y0, x1, y1 = obs.bounds
            bounds = (x0 - grow, y0 - grow, x1 + grow, y1 + grow)  # same edge margin
            answer = _plan_at(side, obs, goal, wide, bounds, now)
            plan = answer[0] if answer is not None and answer[0].solved else None
    if plan is None:
        answer = _plan_at(side, obs, goal, side.team.robot_radius, obs.bounds, now)
        if answer is None:  # no room at all for this radius: turn in place
            counts["planner_failures"] += 1
            side.path, side.follower = None, None
            return
        plan, problem = answer
        if not plan.solved:
            counts["planner_failures"] += 1
            plan = _fallback_plan(problem)
            counts["fallbacks"] += 1
    if plan is None or not plan.solved:
        side.path, side.follower = None, None  # turn in place to aim
        return
    path = np.vstack([obs.own[None, :2], plan.path[1:, :2]])
    if len(goal) == 3:
        path = np.column_stack([path, np.full(len(path), goal[2])])
    side.path = path
    side.follower = control.PathFollower(side.controller, path)
    paths.append((now, side.role, path[:, :2].copy()))


def _plan_at(
    side: _Side, obs: Observation, goal: np.ndarray, radius: float, bounds: tuple, now: float
) -> tuple[planners.Plan, planners.Problem] | None:
    """The team's plan from its pose to ``goal`` (each moved into free space) for a disc of
    ``radius`` within ``bounds``, and its problem; ``None`` when there is no free space for
    it."""
    start = _nearest_free(obs.own[:2], obs.obstacles, radius, bounds)
    target = _nearest_free(goal[:2], obs.obstacles, radius, bounds)
    if start is None or target is None:
        return None
    problem = planners.Problem(
        start,
        target,
        obs.obstacles,
        bounds=bounds,
        robot_radius=radius,
        time_limit=side.team.planning_time,
        seed=int(now * 1000) % 2**31,
    )
    return side.planner.plan(problem), problem


def _moved(before: np.ndarray | None, now: np.ndarray, tolerance: float = 0.5) -> bool:
    """Whether the obstacle discs differ (in number, or by more than ``tolerance`` px)."""
    if before is now:  # the same perception's discs (the tracker keeps the full look's)
        return False
    if before is None or before.shape != now.shape:
        return True
    return bool(len(now)) and float(np.abs(before - now).max()) > tolerance


def _path_clear(side: _Side, obs: Observation) -> bool:
    checker = planners.CollisionChecker(
        obs.obstacles, obs.bounds, side.team.robot_radius * 0.9, backend="analytic"
    )
    rest = side.path[max(side.follower.index - 1, 0) :, :2] if side.follower else side.path
    return len(rest) < 2 or checker.path_free(rest)


def _nearest_free(
    p: np.ndarray, obstacles: np.ndarray, radius: float, bounds: tuple[float, float, float, float]
) -> np.ndarray | None:
    """``p`` moved into free space for a disc of ``radius``: into the bounds and out of the
    discs; where pushing out of one disc lands in another, the nearest free point on rings
    round ``p``. ``None`` when there is none within the arena."""
    xmin, ymin, xmax, ymax = bounds
    lo_x, lo_y, hi_x, hi_y = xmin + radius, ymin + radius, xmax - radius, ymax - radius
    if lo_x > hi_x or lo_y > hi_y:
        return None
    discs = obstacles.tolist()  # plain floats: numpy's per-call cost would dominate here

    def clip(qx: float, qy: float) -> tuple[float, float]:
        return min(max(qx, lo_x), hi_x), min(max(qy, lo_y), hi_y)

    def free(qx: float, qy: float) -> bool:
        return all(math.hypot(qx - ox, qy - oy) >= r + radius for ox, oy, r in discs)

    px, py = float(p[0]), float(p[1])
    qx, qy = clip(px, py)
    for _ in range(10):
        if free(qx, qy):
            return np.array([qx, qy])
        # out of the disc it overlaps most, along the line from its centre
        ox, oy, r = min(discs, key=lambda d: math.hypot(qx - d[0], qy - d[1]) - d[2])
        d = max(math.hypot(qx - ox, qy - oy), 1e-9)
        qx, qy = clip(
            ox + (qx - ox) / d * (r + radius + 0.5), oy + (qy - oy) / d * (r + radius + 0.5)
        )
    angles = [2 * math.pi * k / 24 for k in range(24)]
    for ring in range(1, 160):  # rings 5 px apart, out to 800 px
        ok = [clip(qx + 5.0 * ring * math.cos(a), qy + 5.0 * ring * math.sin(a)) for a in angles]
        ok = [c for c in ok if free(*c)]
        if ok:
            return np.array(min(ok, key=lambda c: math.hypot(c[0] - px, c[1] - py)))
    return None


def _fallback_plan(problem: planners.Problem) -> planners.Plan | None:
    """The reachable point nearest the goal, by the exact planner: the goal itself if it
    is reachable, else the nearest of rings of points around it that is."""
    exact = planners.make("tangent")
    plan = exact.plan(problem)
    if plan.solved:
        return plan
    gx, gy = problem.goal[:2]
    for r in np.arange(20.0, 400.0, 20.0):
        candidates = [
            (gx + r * math.cos(a), gy + r * math.sin(a))
            for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)
        ]
        for c in sorted(candidates, key=lambda c: math.dist(c, problem.start[:2])):
            try:
                sub = problem.replace(goal=np.array(c))
            except ValueError:
                continue  # not free
            plan = exact.plan(sub)
            if plan.solved:
                return plan
    return None


def _edge_escape(
    side: _Side, pose: np.ndarray, image: tuple, obstacles: np.ndarray
) -> tuple[float, float] | None:
    """Too near the image edge to turn in place (the disc a turn sweeps, the circumscribed
    one, crosses the edge, and a corner out of the image loses the match): of a few short
    straight and curving moves, forwards and backwards, take the one that gains the most
    room to turn (the axle's distance from the edges), keeping the corners inside and the
    footprint off the obstacles. Room only grows, so alternating arcs make a many-point
    turn rather than a dither. ``None`` when it has room already, or no move gains any."""
    x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
    spec = side.spec
    now = edge_room(spec, x, y, image)
    if now >= 0:
        return None
    margin = min(edge_clearance(spec, (x, y, theta), image), _EDGE_SAFE)
    gap = min(clearance(spec, (x, y, theta), obstacles), 1.0)
    best, best_room = None, now + 0.25
    for left, right in short_moves(spec, (math.inf, 400.0, -400.0, 150.0, -150.0)):
        v, w = control.body_twist(left, right, spec.wheel_base)
        half = control.integrate_twist(x, y, theta, v, w, 0.1)
        end = control.integrate_twist(x, y, theta, v, w, 0.2)
        if min(edge_clearance(spec, half, image), edge_clearance(spec, end, image)) < margin:
            continue
        if clearance(spec, end, obstacles) < gap:
            continue
        gained = edge_room(spec, end[0], end[1], image)
        if gained > best_room:
            best, best_room = (left, right), gained
    return best


def _keep_inside(
    spec: RobotSpec, pose: np.ndarray, left: float, right: float, dt: float, image: tuple
) -> tuple[float, float]:
    """``left, right``, unless in the next tick they would bring the footprint nearer than
    ``_EDGE_SAFE`` px to the image edge (nearer than it is, if it is nearer already):
    leaving the image loses the match, and no tactic or controller should do it by
    accident. Then, of turning in place either way and a few short straight and curving
    moves, the one that leaves the most room after 0.2 s among those that are safe; else
    standing still (always safe: nothing pushes a robot)."""
    x, y, theta = float(pose[0]), float(pose[1]), float(pose[2])
    vmax, base = spec.max_wheel_speed, spec.wheel_base
    if edge_room(spec, x, y, image) > vmax * dt + _EDGE_SAFE:
        return left, right  # no point of the footprint can reach the edge this tick
    floor = min(edge_clearance(spec, (x, y, theta), image), _EDGE_SAFE) - 1e-9

    def after(le: float, ri: float, t: float) -> float:
        le, ri = min(max(le, -vmax), vmax), min(max(ri, -vmax), vmax)  # as the world does
        v, w = control.body_twist(le, ri, base)
        return edge_clearance(spec, control.integrate_twist(x, y, theta, v, w, t), image)

    if after(left, right, dt / 2) >= floor and after(left, right, dt) >= floor:
        return left, right
    best, room = (0.0, 0.0), floor
    for le, ri in short_moves(spec, (math.inf, 400.0, -400.0), in_place=True):
        if after(le, ri, dt / 2) >= floor and after(le, ri, dt) >= floor:
            gain = after(le, ri, 0.2)
            if gain > room:
                best, room = (le, ri), gain
    return best


def _command(side: _Side, obs: Observation, decision: Decision, dt: float) -> Command:
    fire = decision.fire and not side.fire_held
    side.fire_held = decision.fire
    left = right = 0.0
    escape = None
    if obs.own is not None and (decision.goal is not None or side.path is not None):
        escape = _edge_escape(side, obs.own, side.image, obs.obstacles)
    if escape is not None:
        left, right = escape
    elif obs.own is not None:
        if side.team.controller == "mpc":
            side.controller.set_obstacles(obs.obstacles)
        if side.follower is not None and not side.follower.done:
            left, right = side.follower.command(obs.own, dt)
        elif decision.goal is not None and len(decision.goal) == 3 and side.path is None:
            # no path: turn in place towards the goal's heading (to aim, to face away)
            err = math.remainder(decision.goal[2] - obs.own[2], 2 * math.pi)
            if abs(err) > 0.05:
                left, right = side.controller.command(
                    obs.own, (obs.own[0], obs.own[1], decision.goal[2]), dt
                )
    if obs.own is not None:
        left, right, fresh = side.recovery.step(
            obs.time, obs.own, obs.obstacles, side.image, left, right
        )
        if fresh:  # backed off: plan afresh from here, wider for a while
            side.path, side.follower = None, None
            side.wide_until = obs.time + _WIDE_TIME
        left, right = _keep_inside(side.spec, obs.own, left, right, dt, side.image)
    return Command(left, right, decision.laser_angle, fire)
