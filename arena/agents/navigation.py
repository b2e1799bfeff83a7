"""Navigation: one team's way to its goal, planned, followed and planned again.

A :class:`Navigator` holds a team's planner, controller, path and goal. Each tick it is told
what the team sees and what its tactic wants, and it replans when the goal moves by more than
the team's ``replan_shift`` of its distance, when the obstacles it planned round change and
block the rest of the path, and every ``replan_period`` s; between replans its path follower
drives. When the planner finds no path it falls back to the reachable point nearest the goal
(the exact planner's), and after a recovery it plans round the footprint's circumscribed disc
for a while, where there is room.
"""

from __future__ import annotations

import math

import numpy as np

from arena_planners import control, planners
from arena_planners.arena.agents.tactic import Decision, Observation
from arena_planners.arena.game.robot import RobotSpec
from arena_planners.core.geometry import wrap_angle
from arena_planners.planners.base import failed_plan

WIDE_TIME = 5.0  # s after backing off that plans keep the footprint's circumscribed disc
RETRY_PERIOD = 0.25  # s between attempts while the last plan found no path
DIRECT_HOP = 100.0  # px: a goal this near, in plain view, is driven to straight


class Navigator:
    """The planning and path following of one team (a :class:`arena.match.Team`)."""

    def __init__(self, team, spec: RobotSpec, controller: control.Controller):
        self.team, self.spec = team, spec
        self._exact = planners.make("tangent")  # asks whether a goal can be reached at all
        self.planner = planners.make(team.planner, **team.planner_kwargs())
        self.controller = controller
        self.follower: control.PathFollower | None = None
        self.path: np.ndarray | None = None
        self.goal: np.ndarray | None = None
        self.planned_at = -math.inf
        self.plan_obstacles: np.ndarray | None = None
        self.same_obstacles: np.ndarray | None = None  # seen to be plan_obstacles' discs
        self.wide_until = -math.inf  # plans go round wider until then (after a recovery)

    def forget(self) -> None:
        """Drop the path: the next :meth:`update` plans afresh."""
        self.path, self.follower = None, None

    def backed_off(self, now: float) -> None:
        """The robot has just backed off after getting stuck: plan afresh, wider for a
        while (the way that went was too tight for the footprint)."""
        self.forget()
        self.wide_until = now + WIDE_TIME

    def update(self, obs: Observation, decision: Decision, now: float, counts) -> np.ndarray | None:
        """Replan if due, counting replans, planner failures and fallbacks in ``counts`` (a
        :class:`arena.match.MatchCounts`);
        returns the new path's ``(K, 2)`` points when it planned one."""
        if decision.goal is None or obs.own is None:
            self.goal = None
            self.forget()
            return None
        goal = decision.goal
        gx, gy = float(goal[0]), float(goal[1])
        shift = self.team.replan_shift * math.hypot(gx - obs.own[0], gy - obs.own[1])
        moved = self.goal is None or math.hypot(gx - self.goal[0], gy - self.goal[1]) > max(
            10.0, shift
        )
        due = now - self.planned_at >= self.team.replan_period
        # the path was planned clear of the obstacles then seen: it can be blocked only if
        # they have changed since (a new one seen, one moved)
        changed = False
        if self.path is not None and obs.obstacles is not self.same_obstacles:
            changed = obstacles_moved(self.plan_obstacles, obs.obstacles)
            # the tracker hands the same array on until its next full look: compare it once
            self.same_obstacles = None if changed else obs.obstacles
        blocked = changed and not self._path_clear(obs)
        # no path (the last plan found none): try again, but not every tick
        retry = self.path is None and now - self.planned_at >= RETRY_PERIOD
        if not (moved or due or blocked or retry):
            return None
        self.goal, self.planned_at = goal.copy(), now
        self.plan_obstacles = self.same_obstacles = obs.obstacles
        counts.replans += 1
        if self._direct(obs, goal):
            # near and in plain view: straight there, even where the planning bounds (kept
            # for turning anywhere) would not reach (a hiding pose by the image's edge)
            return self._take(obs, np.array([goal[:2]]), goal)
        plan = None
        if now < self.wide_until:
            # go round wider (the circumscribed disc) if there is room
            wide = min(self.spec.circumscribed_radius, self.team.edge_margin)
            grow = wide - self.team.robot_radius
            if grow > 0:
                x0, y0, x1, y1 = obs.bounds
                bounds = (x0 - grow, y0 - grow, x1 + grow, y1 + grow)  # same edge margin
                answer = self._plan_at(obs, goal, wide, bounds, now)
                plan = answer[0] if answer is not None and answer[0].solved else None
        if plan is None:
            answer = self._plan_at(obs, goal, self.team.robot_radius, obs.bounds, now)
            if answer is None:  # no room at all for this radius: turn in place
                counts.planner_failures += 1
                self.forget()
                return None
            plan, problem = answer
            if not plan.solved:
                counts.planner_failures += 1
                plan = fallback_plan(problem)
                counts.fallbacks += 1
        if plan is None or not plan.solved:
            self.forget()  # turn in place to aim
            return None
        return self._take(obs, plan.path[1:, :2], goal)

    def _take(self, obs: Observation, ahead: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Follow the path from the robot through the points ``ahead`` (to the goal's
        heading, if it has one); returns its ``(K, 2)`` points."""
        path = np.vstack([obs.own[None, :2], ahead])
        if len(goal) == 3:
            path = np.column_stack([path, np.full(len(path), goal[2])])
        self.path = path
        self.follower = control.PathFollower(self.controller, path)
        return path[:, :2].copy()

    def _direct(self, obs: Observation, goal: np.ndarray) -> bool:
        """Whether ``goal`` is within :data:`DIRECT_HOP` and the straight way there is clear
        of the obstacles for the team's disc."""
        if math.hypot(goal[0] - obs.own[0], goal[1] - obs.own[1]) > DIRECT_HOP:
            return False
        far = (-1e6, -1e6, 1e6, 1e6)  # the image's edge is recovery's to keep
        checker = planners.CollisionChecker(
            obs.obstacles, far, self.team.robot_radius, backend="analytic"
        )
        return bool(checker.segment_free(obs.own[:2], np.asarray(goal[:2], float)))

    def steer(self, obs: Observation, decision: Decision, dt: float) -> tuple[float, float]:
        """Wheel speeds that follow the path; with no path, a turn in place towards the
        goal's heading (to aim, to face away); else standing still."""
        if getattr(self.controller, "accepts_obstacles", False):
            self.controller.set_obstacles(obs.obstacles)
        if self.follower is not None and not self.follower.done:
            return self.follower.command(obs.own, dt)
        if decision.goal is not None and len(decision.goal) == 3 and self.path is None:
            err = wrap_angle(decision.goal[2] - obs.own[2])
            if abs(err) > 0.05:
                return self.controller.command(
                    obs.own, (obs.own[0], obs.own[1], decision.goal[2]), dt
                )
        return 0.0, 0.0

    def _plan_at(
        self, obs: Observation, goal: np.ndarray, radius: float, bounds: tuple, now: float
    ) -> tuple[planners.Plan, planners.Problem] | None:
        """The plan from the team's pose to ``goal`` (each moved into free space) for a
        disc of ``radius`` within ``bounds``, and its problem; ``None`` when there is no
        free space for it."""
        start = nearest_free(obs.own[:2], obs.obstacles, radius, bounds)
        target = nearest_free(goal[:2], obs.obstacles, radius, bounds)
        if start is None or target is None:
            return None
        problem = planners.Problem(
            start=start,
            goal=target,
            obstacles=obs.obstacles,
            bounds=bounds,
            robot_radius=radius,
            time_limit=self.team.planning_time,
            seed=int(now * 1000) % 2**31,
        )
        if not self._exact.reachable(problem, [target])[0]:
            # no way there for this disc: the planner would spend its whole budget finding
            # none (each plan is seeded by its own problem, so skipping it changes no other)
            reason = "the goal is not reachable for this disc (the exact tangent graph)"
            return failed_plan("failed", reason, {}), problem
        return self.planner.plan(problem), problem

    def _path_clear(self, obs: Observation) -> bool:
        checker = planners.CollisionChecker(
            obs.obstacles, obs.bounds, self.team.robot_radius * 0.9, backend="analytic"
        )
        rest = self.path[max(self.follower.index - 1, 0) :, :2] if self.follower else self.path
        return len(rest) < 2 or checker.path_free(rest)


def obstacles_moved(before: np.ndarray | None, now: np.ndarray, tolerance: float = 0.5) -> bool:
    """Whether the obstacle discs differ (in number, or by more than ``tolerance`` px)."""
    if before is now:  # the same perception's discs (the tracker keeps the full look's)
        return False
    if before is None or before.shape != now.shape:
        return True
    return bool(len(now)) and float(np.abs(before - now).max()) > tolerance


def nearest_free(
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


def fallback_plan(problem: planners.Problem) -> planners.Plan | None:
    """The reachable point nearest the goal, by the exact planner: the goal itself if it
    is reachable, else the nearest of rings of points around it that is (each ring's
    points asked at once which are reachable, then the first of them planned to)."""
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
        candidates = sorted(candidates, key=lambda c: math.dist(c, problem.start[:2]))
        for c, ok in zip(candidates, exact.reachable(problem, candidates), strict=True):
            if not ok:
                continue
            plan = exact.plan(problem.replace(goal=np.array(c)))
            if plan.solved:
                return plan
    return None
