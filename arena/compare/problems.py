"""Point-to-point planning problems made from scenarios, for tests, the CLI and the harness."""

from __future__ import annotations

import numpy as np

from arena_planners.arena.game.scenario import Scenario
from arena_planners.core.defaults import ROBOT_RADIUS
from arena_planners.planners import Problem

#: the disc the planners inflate obstacles by when nothing else is said: half the robot's
#: width plus a little (the circumscribed disc, ~80 px, leaves little room in 640 x 480)
DEFAULT_RADIUS = ROBOT_RADIUS


def planning_problem(
    scenario: Scenario,
    robot_radius: float = DEFAULT_RADIUS,
    seed: int = 0,
    time_limit: float = 1.0,
    min_distance: float = 150.0,
) -> Problem:
    """From robot A's position to robot B's, where each is valid for a disc robot of
    ``robot_radius``; a position that is not (too near an obstacle or the edge for that
    disc) is replaced by a seeded random free point at least ``min_distance`` from the
    other end."""
    rng = np.random.default_rng([seed, 0xB0B])
    xmin, ymin, xmax, ymax = 0.0, 0.0, float(scenario.size[0]), float(scenario.size[1])
    obstacles = scenario.obstacles

    def free(p: np.ndarray) -> bool:
        r = robot_radius
        if not (xmin + r <= p[0] <= xmax - r and ymin + r <= p[1] <= ymax - r):
            return False
        d = np.hypot(obstacles[:, 0] - p[0], obstacles[:, 1] - p[1]) - obstacles[:, 2]
        return bool(len(d) == 0 or d.min() >= r)

    def pick(preferred: np.ndarray, away_from: np.ndarray | None) -> np.ndarray:
        def far(p: np.ndarray) -> bool:
            return away_from is None or np.hypot(*(p - away_from)) >= min_distance

        if free(preferred) and far(preferred):
            return preferred
        for _ in range(100_000):
            p = np.array([rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)])
            if free(p) and far(p):
                return p
        raise ValueError(f"scenario {scenario.name}: no free point for robot radius {robot_radius}")

    start = pick(scenario.starts["A"][:2].copy(), None)
    goal = pick(scenario.starts["B"][:2].copy(), start)
    return Problem(
        start,
        goal,
        obstacles,
        bounds=(xmin, ymin, xmax, ymax),
        robot_radius=robot_radius,
        time_limit=time_limit,
        seed=seed,
    )
