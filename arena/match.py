"""Closed-loop matches: the control tick of ``docs/course.md``, played out in simulated time.

Each tick: render the frame (only when a team sees through vision); each robot perceives it
(through ``vision``, or the ground truth for ablation); its tactic decides a goal, a laser
angle and whether to fire; its navigation (re)plans; its controller and safety layers turn
the path into wheel speeds (:class:`~arena.agents.agent.Agent`); the world steps. The same
:class:`MatchSpec` always gives the same :class:`MatchResult` (up to wall-clock timings).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from arena_planners import vision
from arena_planners.arena.agents.agent import Agent
from arena_planners.arena.agents.team import Team
from arena_planners.arena.game.render import Camera, render
from arena_planners.arena.game.robot import course_robots
from arena_planners.arena.game.world import Event, World
from arena_planners.arena.match_spec import MAX_NOISE, STAGES, MatchSpec

__all__ = [
    "MAX_NOISE",
    "STAGES",
    "MatchCounts",
    "MatchResult",
    "MatchSpec",
    "Team",
    "play",
]


@dataclass
class MatchCounts:
    """What happened in a match, counted over both teams: replans, plans that failed,
    fallbacks to the reachable point nearest the goal, collisions, recoveries from being
    stuck, manoeuvres round an obstacle a command was about to hit
    (:class:`arena.agents.recovery.Clearance`), failed MPC solves, and the many-point turns
    planned out of tight spots (:class:`arena.agents.manoeuvre.Manoeuvre`).
    ``counts["replans"]`` reads a count by name too."""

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
    #: per role, the ticks on which each safety layer changed the team's command, by reason
    #: (``manoeuvre`` for the ticks a planned manoeuvre drove)
    overrides: dict[str, dict[str, int]] = field(default_factory=dict)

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


@dataclass
class _Log:
    """What a match keeps as it runs, tick by tick."""

    timings: dict[str, float] = field(default_factory=lambda: dict.fromkeys(STAGES, 0.0))
    counts: MatchCounts = field(default_factory=MatchCounts)
    events: list[Event] = field(default_factory=list)
    times: list[float] = field(default_factory=lambda: [0.0])
    trajectories: dict[str, list] = field(default_factory=lambda: {"A": [], "B": []})
    paths: list[tuple[float, str, np.ndarray]] = field(default_factory=list)
    hides: list[tuple[float, np.ndarray]] = field(default_factory=list)
    notes: list[tuple[float, str, str]] = field(default_factory=list)
    last_note: dict[str, str | None] = field(default_factory=dict)
    frames: list[np.ndarray] = field(default_factory=list)

    def poses(self, world: World) -> None:
        for robot in ("A", "B"):
            self.trajectories[robot].append(world.pose_tuple(robot))


#: the most obstacles a match plays on: the hide tactic's search and the navigation's
#: exact fallbacks grow with the square of the count (at 100, about 0.4 s for a tick)
MAX_MATCH_OBSTACLES = 100


def play(spec: MatchSpec, record: bool = False, frame_every: int = 3) -> MatchResult:
    """Play one match; ``record`` keeps every ``frame_every``-th rendered frame. A scenario
    of more than :data:`MAX_MATCH_OBSTACLES` obstacles is refused: the tactics' searches
    and the exact planner's fallbacks grow with the square of the count."""
    if frame_every < 1:
        raise ValueError(f"frame_every must be a whole number >= 1, got {frame_every!r}")
    scenario = spec.build_scenario()
    if len(scenario.obstacles) > MAX_MATCH_OBSTACLES:
        raise ValueError(
            f"scenario {scenario.name}: {len(scenario.obstacles)} obstacles, more than a match "
            f"plays ({MAX_MATCH_OBSTACLES}; the course has 1-3, the families at most 40). "
            "Plan on it instead (arena plan, a planning experiment): planning has no such limit"
        )
    robots = course_robots()  # one body, each team's markers where its sprite has them
    world = World(scenario, robots, time_limit=spec.time_limit)
    image = (0.0, 0.0, float(scenario.size[0]), float(scenario.size[1]))
    period = spec.control_period
    sides = [
        Agent("attacker", spec.attacker, "A", robots["A"], spec.seed, period, image),
        Agent("hider", spec.hider, "B", robots["B"], spec.seed + 1, period, image),
    ]
    log = _Log()
    log.poses(world)
    sees = any(s.perception.sees_frame for s in sides)
    # no camera where nobody looks: its sprites cost more than a short match's ticks
    camera = Camera(world) if sees or record else None
    tracker = None
    if sees:
        # one perception from A's point of view serves both (B's view swaps own and
        # enemy); markers followed between full looks every vision_refresh s
        refresh = max(int(round(spec.vision_refresh / spec.control_period)), 1)
        tracker = vision.Tracker("A", specs=robots, refresh=refresh)
    tick = 0
    while world.outcome is None:
        keep = record and tick % frame_every == 0
        scene = _look(camera, tracker, spec, tick, keep, log)
        commands = {side.robot: _turn(side, world, scene, spec.control_period, log)
                    for side in sides}  # fmt: skip
        t0 = time.perf_counter()
        step_events = world.step(commands, spec.control_period)
        log.timings["physics"] += time.perf_counter() - t0
        log.events += step_events
        log.counts.collisions += sum(e.kind == "collision" for e in step_events)
        tick += 1
        log.times.append(world.time)
        log.poses(world)
    if record:
        log.frames.append(render(world, seed=spec.seed))
    return _result(world, sides, log, tick)


def _look(camera: Camera | None, tracker, spec: MatchSpec, tick: int, keep: bool, log: _Log):
    r"""This tick's camera frame, drawn only where someone looks at it (a team that sees
    through vision, or the recording when it ``keep``\ s one), and vision's scene of it."""
    t0 = time.perf_counter()
    frame = None
    if tracker is not None or keep:
        # fresh noise every frame; the room's light the same all match
        frame = camera.frame(
            spec.noise, spec.lighting, seed=spec.seed * 1_000_003 + tick, lighting_seed=spec.seed
        )
    t1 = time.perf_counter()
    log.timings["render"] += t1 - t0
    if keep:
        log.frames.append(frame.copy())
    scene = tracker.track(frame) if tracker is not None else None
    log.timings["vision"] += time.perf_counter() - t1
    return scene


def _turn(side: Agent, world: World, scene, dt: float, log: _Log):
    """One team's turn in a tick: it observes, its tactic decides, its navigation plans,
    and it acts; the command it sends, each stage timed and its notes and paths logged."""
    obs = side.observe(world, scene)
    t0 = time.perf_counter()
    decision = side.tactic.decide(obs)
    t1 = time.perf_counter()
    log.timings["tactic"] += t1 - t0
    if decision.note != log.last_note.get(side.role):
        log.last_note[side.role] = decision.note
        log.notes.append((world.time, side.role, decision.note))
    if (
        side.role == "hider"
        and decision.goal is not None
        and (not log.hides or log.hides[-1][1].tolist() != decision.goal.tolist())
    ):
        log.hides.append((world.time, decision.goal.copy()))
    new_path = side.nav.update(obs, decision, world.time, log.counts)
    if new_path is not None:
        log.paths.append((world.time, side.role, new_path))
    t2 = time.perf_counter()
    log.timings["plan"] += t2 - t1
    command = side.act(obs, decision, dt)
    log.timings["control"] += time.perf_counter() - t2
    return command


def _result(world: World, sides: list[Agent], log: _Log, ticks: int) -> MatchResult:
    """The match's result: its outcome and winner, and what both teams' parts counted."""
    counts, solve_times = log.counts, []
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
    return MatchResult(
        outcome=outcome.kind,
        winner=winner,
        time=outcome.time,
        events=log.events,
        times=np.array(log.times),
        trajectories={r: np.array(v) for r, v in log.trajectories.items()},
        paths=log.paths,
        timings=log.timings,
        counts=counts,
        ticks=ticks,
        hide_points=log.hides,
        frames=log.frames,
        mpc=mpc,
        notes=log.notes,
        overrides={side.role: dict(side.overrides) for side in sides},
    )
