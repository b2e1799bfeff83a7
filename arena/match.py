"""Closed-loop matches: the control tick of ``docs/course.md``, played out in simulated time.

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

from arena_planners import control, planners, vision
from arena_planners.arena import tactics as tactic_registry
from arena_planners.arena.game.render import Camera, render
from arena_planners.arena.game.robot import Command, RobotSpec
from arena_planners.arena.game.scenario import Scenario
from arena_planners.arena.game.scenarios import generate
from arena_planners.arena.game.world import Event, World
from arena_planners.arena.manoeuvre import Manoeuvre, Stall, left_to_go
from arena_planners.arena.navigation import Navigator
from arena_planners.arena.recovery import Clearance, Recovery, edge_escape, keep_inside
from arena_planners.arena.tactics import Decision, Observation
from arena_planners.core.geometry import disc_free_mask, wrap_angle

PERCEPTIONS = ("vision", "truth")
#: px the safety layers and the manoeuvres keep round the other robot's footprint (it
#: moves while they look ahead)
ENEMY_MARGIN = 4.0
#: px: a goal this far that the robot has no path to is one to manoeuvre towards
FAR_GOAL = 40.0
STAGES = ("render", "vision", "tactic", "plan", "control", "physics")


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
    and plans afresh (:mod:`arena.recovery`; 0: never).

    Plans are budgeted by collision checks, ``planning_checks`` (given to every planner
    that takes ``max_checks``: OMPL's), so that a match never depends on the wall clock or
    on how busy the machine is; ``planning_time`` s is a safety net that the check budget
    should meet first (RRT* spends 5,000 checks in about 80 ms here). ``None`` lets OMPL's
    planners run on ``planning_time`` alone, as PRM, PRM* and FMT must (their budget
    cannot be counted): such a match is not reproducible."""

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
    planning_time: float = 0.5
    planning_checks: int | None = 5_000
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
        if self.planning_checks is not None and not (
            isinstance(self.planning_checks, int) and self.planning_checks > 0
        ):
            raise ValueError(
                f"planning_checks must be a positive integer or None, got {self.planning_checks!r}"
            )
        try:
            planners.make(self.planner, **self.planner_kwargs())
        except ValueError as e:
            if "max_checks" in str(e):
                raise ValueError(
                    f"planner {self.planner!r} cannot plan on a collision-check budget inside "
                    "matches; give the team planning_checks=None to run it on planning_time "
                    f"(seconds: the match is then not reproducible). {e}"
                ) from None
            raise

    def planner_kwargs(self) -> dict:
        """The planner's parameters: the team's, with the check budget where it applies."""
        kwargs = dict(self.planner_params)
        if self.planning_checks is not None and "max_checks" in planners.parameters(self.planner):
            kwargs.setdefault("max_checks", self.planning_checks)
        return kwargs


#: grey levels: the camera noise vision is measured to hold up to (at most 1.5 % of
#: frames with a phantom object on any scenario family; at 20, 12 % on the trap family)
MAX_NOISE = 16.0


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
        seeing = [t for t in (self.attacker, self.hider) if t.perception == "vision"]
        if seeing and not 0 <= self.noise <= MAX_NOISE:
            raise ValueError(
                f"noise must be in [0, {MAX_NOISE:g}] grey levels when a team perceives with "
                f"vision (beyond it phantom objects multiply), got {self.noise!r}"
            )

    def build_scenario(self) -> Scenario:
        if isinstance(self.scenario, Scenario):
            return self.scenario
        if str(self.scenario).endswith(".toml") or Path(str(self.scenario)).is_file():
            return Scenario.load(self.scenario)
        return generate(self.scenario, self.scenario_seed)


@dataclass
class MatchCounts:
    """What happened in a match, counted over both teams: replans, plans that failed,
    fallbacks to the reachable point nearest the goal, collisions, recoveries from being
    stuck, manoeuvres round an obstacle a command was about to hit
    (:class:`arena.recovery.Clearance`), failed MPC solves, and the many-point turns
    planned out of tight spots (:class:`arena.manoeuvre.Manoeuvre`). ``counts["replans"]`` reads
    a count by name too."""

    replans: int = 0
    planner_failures: int = 0
    fallbacks: int = 0
    collisions: int = 0
    recoveries: int = 0
    manoeuvres: int = 0
    mpc_failures: int = 0
    planned_manoeuvres: int = 0

    def __getitem__(self, name: str) -> int:
        if name not in self.__dataclass_fields__:
            raise KeyError(name)
        return getattr(self, name)


@dataclass
class MatchResult:
    """How a match went: ``outcome`` (``hit``, ``miss``, ``timeout``, ``out_of_bounds``),
    ``winner`` (``attacker`` or ``hider``), simulated ``time``, every event, both robots'
    trajectories (``times`` and ``(T, 3)`` poses), the planned paths over time, wall-clock
    seconds per stage, and counts (replans, planner failures, fallbacks, collisions,
    recoveries from being stuck, MPC failures), and ``notes``: ``(time, role, note)`` each
    time a tactic's word on what it is doing (:attr:`Decision.note`) changes."""

    outcome: str
    winner: str
    time: float
    events: list[Event]
    times: np.ndarray
    trajectories: dict[str, np.ndarray]
    paths: list[tuple[float, str, np.ndarray]]
    timings: dict[str, float]
    counts: MatchCounts
    ticks: int
    hide_points: list[tuple[float, np.ndarray]] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    notes: list[tuple[float, str, str]] = field(default_factory=list)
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
            f"replans {c.replans}, planner failures {c.planner_failures}, "
            f"fallbacks {c.fallbacks}, collisions {c.collisions}, "
            f"recoveries {c.recoveries}, manoeuvres round obstacles {c.manoeuvres}, "
            f"mpc failures {c.mpc_failures}; ms per tick: {stages}"
        )


class _Side:
    """The running state of one team in a match: its tactic, its navigation, its recovery
    and its trigger."""

    def __init__(
        self, role: str, team: Team, robot: str, spec: RobotSpec, seed: int, period: float
    ):
        self.role, self.team, self.robot, self.spec = role, team, robot, spec
        # what a tactic or a controller may ask for by name in its signature
        offered = {
            "laser_offset": spec.laser_offset,
            "servo_limit": spec.servo_limit,
            "slew_rate": spec.servo_slew_rate,
            "control_period": period,
            "robot_radius": team.robot_radius,
            "robot_spec": spec,
            "max_wheel_speed": spec.max_wheel_speed,
            "wheel_base": spec.wheel_base,
        }
        self.tactic = tactic_registry.TACTICS.make(team.tactic, team.tactic_params, offered)
        self.tactic.reset(seed)
        controller = control.CONTROLLERS.make(team.controller, team.controller_params, offered)
        self.nav = Navigator(team, spec, controller)
        self.fire_held = False
        self.recovery = Recovery(spec, team.stuck_time)
        self.clearance = Clearance(spec)
        self.manoeuvre = Manoeuvre(spec)
        self.stall = Stall()
        self.manoeuvring = False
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
    counts = MatchCounts()
    events: list[Event] = []
    times, traj = [0.0], {"A": [world.pose_tuple("A")], "B": [world.pose_tuple("B")]}
    paths: list[tuple[float, str, np.ndarray]] = []
    hides: list[tuple[float, np.ndarray]] = []
    notes: list[tuple[float, str, str]] = []
    last_note = {s.role: None for s in sides}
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
        # fresh noise every frame; the room's light the same all match
        frame = camera.frame(
            spec.noise, spec.lighting, seed=spec.seed * 1_000_003 + tick, lighting_seed=spec.seed
        )
        t1 = time.perf_counter()
        timings["render"] += t1 - t0
        if record and tick % frame_every == 0:
            frames.append(frame.copy())
        scene = None
        if tracker is not None:
            scene = tracker.track(frame)
        if truth_free is None and any(s.team.perception == "truth" for s in sides):
            truth_free = disc_free_mask(*world.size, world.obstacles)
        timings["vision"] += time.perf_counter() - t1
        commands = {}
        for side in sides:
            obs = _observe(side, world, scene, truth_free, bounds)
            t2 = time.perf_counter()
            decision = side.tactic.decide(obs)
            t3 = time.perf_counter()
            timings["tactic"] += t3 - t2
            if decision.note != last_note[side.role]:
                last_note[side.role] = decision.note
                notes.append((world.time, side.role, decision.note))
            if (
                side.role == "hider"
                and decision.goal is not None
                and (not hides or hides[-1][1].tolist() != decision.goal.tolist())
            ):
                hides.append((world.time, decision.goal.copy()))
            new_path = side.nav.update(obs, decision, world.time, counts)
            if new_path is not None:
                paths.append((world.time, side.role, new_path))
            t4 = time.perf_counter()
            timings["plan"] += t4 - t3
            commands[side.robot] = _command(side, obs, decision, spec.control_period)
            timings["control"] += time.perf_counter() - t4
        t5 = time.perf_counter()
        step_events = world.step(commands, spec.control_period)
        timings["physics"] += time.perf_counter() - t5
        events += step_events
        if step_events:
            counts.collisions += sum(e.kind == "collision" for e in step_events)
        tick += 1
        times.append(world.time)
        for r in ("A", "B"):
            traj[r].append(world.pose_tuple(r))
    solve_times: list[float] = []
    for side in sides:
        counts.recoveries += side.recovery.recoveries
        counts.manoeuvres += side.clearance.manoeuvres
        counts.planned_manoeuvres += side.manoeuvre.planned
        stats = getattr(side.nav.controller, "stats", None)
        if isinstance(stats, dict) and "solve_times" in stats:  # an optimizing controller
            counts.mpc_failures += stats.get("failures", 0)
            solve_times += stats["solve_times"]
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
        outcome=outcome.kind,
        winner=winner,
        time=outcome.time,
        events=events,
        times=np.array(times),
        trajectories={r: np.array(v) for r, v in traj.items()},
        paths=paths,
        timings=timings,
        counts=counts,
        ticks=tick,
        hide_points=hides,
        frames=frames,
        mpc=mpc,
        notes=notes,
    )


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


def _way_on(nav: Navigator, obs: Observation, decision: Decision):
    """Where the robot is to go on from here, and how far that is (px): the rest of the
    path it follows to its goal; else (no path, or one that ends short of the goal: the
    planner's disc found no way there) straight to a goal farther than :data:`FAR_GOAL`;
    ``None`` with neither (standing, aiming, turning in place)."""
    goal = None if decision.goal is None else np.asarray(decision.goal[:2], float)
    if nav.path is not None and nav.follower is not None and not nav.follower.done:
        short = goal is not None and float(np.hypot(*(nav.path[-1, :2] - goal))) > FAR_GOAL
        if not short:
            rest, k = left_to_go(nav.path, obs.own)
            return np.vstack([obs.own[None, :2], nav.path[k + 1 :, :2]]), rest
    if goal is not None:
        far = float(np.hypot(*(goal - obs.own[:2])))
        if far > FAR_GOAL:
            return np.vstack([obs.own[:2], goal]), far
    return None


def _turn_left(spec: RobotSpec, obs: Observation, decision: Decision):
    """A turn in place still to make (the goal where the robot stands, with a heading):
    the heading, and how far the footprint's far corners have yet to swing, px (what
    :class:`arena.manoeuvre.Stall` watches); ``None`` with no such turn."""
    goal = decision.goal
    if goal is None or len(goal) < 3:
        return None
    x, y, theta = (float(v) for v in obs.own[:3])
    if math.hypot(float(goal[0]) - x, float(goal[1]) - y) > 1.0:
        return None
    heading = float(goal[2])
    turn = abs(wrap_angle(heading - theta))
    return (heading, turn * spec.circumscribed_radius) if turn >= TURN_DONE else None


#: rad: a turn in place this near its heading is done
TURN_DONE = 0.02


def _command(side: _Side, obs: Observation, decision: Decision, dt: float) -> Command:
    fire = decision.fire and not side.fire_held
    side.fire_held = decision.fire
    left = right = 0.0
    nav = side.nav
    if obs.own is not None:
        # what the safety layers keep the footprint off: the obstacles and the other robot
        # (as discs holding its footprint, where it is seen)
        enemy = (
            side.spec.covering_discs(obs.enemy, margin=ENEMY_MARGIN)
            if obs.enemy is not None
            else np.zeros((0, 3))
        )
        around = np.vstack([np.asarray(obs.obstacles, float).reshape(-1, 3), enemy])
        way_out = side.manoeuvre.command(obs.time, obs.own, dt, enemy)
        if way_out is not None:  # driving a planned manoeuvre: the safety layers are in it
            left, right = way_out
            left, right = keep_inside(side.spec, obs.own, left, right, dt, side.image)
            return Command(left, right, decision.laser_angle, fire)
        if side.manoeuvring:  # it has just ended: plan on from here
            side.manoeuvring = False
            nav.forget()
            side.stall.reset()
        left, right = nav.steer(obs, decision, dt)
        # a turn by the edge would swing a corner out: first move to where there is room
        # (driving straight on or back needs none; keep_inside below sees to that)
        turning = abs(right - left) > 0.1 * max(abs(left), abs(right), 1.0)
        if turning and (decision.goal is not None or nav.path is not None):
            escape = edge_escape(side.spec, obs.own, side.image, around)
            left, right = escape if escape is not None else (left, right)
        left, right, fresh = side.recovery.step(obs.time, obs.own, around, side.image, left, right)
        if fresh:  # backed off: plan afresh from here, wider for a while
            nav.backed_off(obs.time)
        left, right = side.clearance.step(obs.time, obs.own, left, right, around, side.image)
        ahead = _way_on(nav, obs, decision)
        turn = None
        if ahead is None or ahead[1] < 1.0:
            # nothing left to drive: a turn in place the robot does not get on with (its
            # tail against an obstacle or the image's edge) is a stall too
            turn = _turn_left(side.spec, obs, decision)
        left_on = turn[1] if turn is not None else (ahead[1] if ahead is not None else None)
        if side.stall.update(obs.time, left_on):
            # wedged, boxed in, or no way the planner's disc fits: plan the footprint's way
            if turn is not None:
                planned = side.manoeuvre.turn(obs.time, obs.own, turn[0], around, side.image)
            else:
                goal = decision.goal
                heading = float(goal[2]) if goal is not None and len(goal) == 3 else None
                planned = side.manoeuvre.plan(
                    obs.time, obs.own, ahead[0], around, side.image, heading
                )
            # (a manoeuvre may be over at once: its first move would near the other robot)
            way_out = side.manoeuvre.command(obs.time, obs.own, dt, enemy) if planned else None
            if way_out is not None:
                side.manoeuvring = True
                left, right = way_out
        left, right = keep_inside(side.spec, obs.own, left, right, dt, side.image)
    return Command(left, right, decision.laser_angle, fire)
