"""One team in a match: what it sees, what it decides, and the command it sends.

An :class:`Agent` is built from a team's spec (:class:`~arena.agents.team.Team`) and the
robot's (:class:`~arena.game.robot.RobotSpec`): its tactic, its navigation (planner, path
follower, controller), its trigger, and its safety pipeline (:mod:`arena.agents.safety`).
Each tick the match asks it to :meth:`~Agent.observe` the world (through vision or the
ground truth) and then to :meth:`~Agent.act` on its tactic's decision.
"""

from __future__ import annotations

import numpy as np

from arena_planners import control
from arena_planners.arena.agents import perception as perceptions
from arena_planners.arena.agents import safety
from arena_planners.arena.agents import tactics as tactic_registry
from arena_planners.arena.agents.manoeuvre import Manoeuvre, Stall
from arena_planners.arena.agents.navigation import Navigator
from arena_planners.arena.agents.recovery import Clearance, Recovery
from arena_planners.arena.agents.tactic import Decision, Observation
from arena_planners.arena.agents.team import Team
from arena_planners.arena.game.robot import Command, RobotSpec
from arena_planners.arena.game.world import World

#: px the safety layers and the manoeuvres keep round the other robot's footprint (it
#: moves while they look ahead)
ENEMY_MARGIN = 4.0


class Agent:
    """The running state of one team in a match: ``role`` (``attacker`` or ``hider``),
    its ``robot`` (``A`` or ``B``), and the parts it decides and drives with."""

    def __init__(
        self,
        role: str,
        team: Team,
        robot: str,
        spec: RobotSpec,
        seed: int,
        period: float,
        image: tuple[float, float, float, float],
    ):
        self.role, self.team, self.robot, self.spec, self.image = role, team, robot, spec, image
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
        self.perception = perceptions.PERCEPTIONS.make(team.perception, {}, offered)
        self.tactic = tactic_registry.TACTICS.make(team.tactic, team.tactic_params, offered)
        self.tactic.reset(seed)
        controller = control.CONTROLLERS.make(team.controller, team.controller_params, offered)
        self.nav = Navigator(team, spec, controller)
        self.fire_held = False
        self.recovery = Recovery(spec, team.stuck_time)
        self.clearance = Clearance(spec)
        self.manoeuvre = Manoeuvre(spec)
        self.stall = Stall()
        self.stall_watch = safety.StallWatch(spec, self.nav, self.stall, self.manoeuvre)
        #: the safety layers, in order, between the controller and the wheels
        self.pipeline: list[safety.SafetyLayer] = [
            safety.EdgeRoom(spec, self.nav),
            safety.BackOff(self.recovery, self.nav),
            safety.KeepClear(self.clearance),
            self.stall_watch,
            safety.KeepInside(spec),
        ]
        self.manoeuvring = False  # the last command came from a planned manoeuvre
        #: ticks on which each reason changed the command (``manoeuvre`` when one drove)
        self.overrides: dict[str, int] = {}

    def observe(self, world: World, scene) -> Observation:
        """What this team knows this tick, through its perception (``scene``: vision's,
        seen from robot A, where a team sees the camera frame)."""
        # the bounds the team plans in: the image shrunk so that the disc of robot_radius
        # stays edge_margin from the edge
        inset = self.team.edge_margin - self.team.robot_radius
        x0, y0, x1, y1 = self.image
        bounds = (x0 + inset, y0 + inset, x1 - inset, y1 - inset)
        return self.perception.observe(self.robot, world, scene, bounds)

    def act(self, obs: Observation, decision: Decision, dt: float) -> Command:
        """The command for this tick: a planned manoeuvre's while one drives (only
        :class:`~arena.agents.safety.KeepInside` after it: the manoeuvre plans round the
        obstacles itself), else the path follower's through the safety pipeline."""
        fire = decision.fire and not self.fire_held
        self.fire_held = decision.fire
        if obs.own is None:
            return Command(0.0, 0.0, decision.laser_angle, fire)
        # what the layers keep the footprint off: the obstacles and the other robot (as
        # discs holding its footprint, where it is seen)
        enemy = (
            self.spec.covering_discs(obs.enemy, margin=ENEMY_MARGIN)
            if obs.enemy is not None
            else np.zeros((0, 3))
        )
        around = np.vstack([np.asarray(obs.obstacles, float).reshape(-1, 3), enemy])
        seen = safety.Seen(obs, decision, around, enemy, self.image, dt)
        way_out = self.manoeuvre.command(obs.time, obs.own, dt, enemy)
        if way_out is not None:
            wheels, reasons = safety.run(self.pipeline[-1:], way_out, seen)
            self._count(["manoeuvre", *reasons])
            return Command(*wheels, decision.laser_angle, fire)
        if self.manoeuvring:  # it has just ended: plan on from here
            self.manoeuvring = False
            self.nav.forget()
            self.stall.reset()
        wheels, reasons = safety.run(self.pipeline, self.nav.steer(obs, decision, dt), seen)
        self.manoeuvring = self.stall_watch.took_over
        self._count(reasons)
        return Command(*wheels, decision.laser_angle, fire)

    def _count(self, reasons: list[str]) -> None:
        for why in reasons:
            self.overrides[why] = self.overrides.get(why, 0) + 1
