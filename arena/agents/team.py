"""A team's spec: what it plays with and how, as a value (validated, frozen).

Importing this module loads no planner, solver or compiled kernel: the results layer reads
teams from stored rows without the game. Validating a team's names loads the registries.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from arena_planners.arena.game.robot import RobotSpec
from arena_planners.core.defaults import ROBOT_RADIUS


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
    and plans afresh (:mod:`arena.agents.recovery`; 0: never).

    Plans are budgeted by collision checks, ``planning_checks`` (given to every planner
    that takes ``max_checks``: OMPL's), so that a match never depends on the wall clock or
    on how busy the machine is; ``planning_time`` s is a safety net that the check budget
    should meet first. ``None`` lets OMPL's
    planners run on ``planning_time`` alone: such a match is not reproducible."""

    tactic: str = "attack"
    planner: str = "rrtconnect"
    controller: str = "pi"
    perception: str = "vision"
    robot_radius: float = ROBOT_RADIUS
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
        from arena_planners.arena.agents import perception

        if self.perception not in perception.available():
            raise ValueError(
                f"perception must be one of {perception.available()}, got {self.perception!r}"
            )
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
        from arena_planners import control, planners
        from arena_planners.arena.agents import tactics

        if self.tactic not in tactics.available():
            raise ValueError(f"unknown tactic {self.tactic!r}; available: {tactics.available()}")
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
        from arena_planners import planners

        kwargs = dict(self.planner_params)
        if self.planning_checks is not None and "max_checks" in planners.parameters(self.planner):
            kwargs.setdefault("max_checks", self.planning_checks)
        return kwargs
