"""``arena.env``: the game as a PettingZoo ``ParallelEnv`` (install the ``[env]`` extra).

Agents ``attacker`` (robot A) and ``hider`` (robot B) act at once each step. An action is
``[left, right, laser, fire]``: wheel speeds and the laser servo's target as fractions of
their limits in [-1, 1], and ``fire`` (a press when > 0.5; the laser fires on the press's
rising edge). Observations are a state vector (both poses, then the obstacles, normalized
to the image) or the RGB camera frame (``observation="rgb"``). Rewards are zero-sum: +1 to
the attacker and -1 to the hider on a hit, nothing otherwise. A hit, a missed last shot or
out-of-bounds terminates the episode; the time limit truncates it.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from arena_planners.arena.game.render import render
from arena_planners.arena.game.robot import Command, RobotSpec
from arena_planners.arena.game.scenario import Scenario
from arena_planners.arena.game.scenarios import generate
from arena_planners.arena.game.world import World

AGENTS = ("attacker", "hider")
_ROBOT = {"attacker": "A", "hider": "B"}


class ArenaEnv(ParallelEnv):
    """Parameters
    ----------
    family: the scenario family each episode is drawn from (seeded by ``reset(seed)``).
    scenario: a fixed :class:`~arena.Scenario` for every episode instead.
    observation: ``"state"`` or ``"rgb"``.
    control_period: simulated seconds per step. time_limit: seconds per episode.
    max_obstacles: obstacle slots in the state vector.
    render_mode: ``"rgb_array"`` or ``None``.
    """

    metadata = {"name": "arena_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(
        self,
        family: str = "course",
        scenario: Scenario | None = None,
        observation: str = "state",
        control_period: float = 1 / 30,
        time_limit: float = 60.0,
        max_obstacles: int = 3,
        render_mode: str | None = None,
    ):
        if observation not in ("state", "rgb"):
            raise ValueError(f"observation must be 'state' or 'rgb', got {observation!r}")
        self.family, self.scenario, self.observation = family, scenario, observation
        self.control_period, self.time_limit = control_period, time_limit
        self.max_obstacles, self.render_mode = max_obstacles, render_mode
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.spec_robot = RobotSpec()
        self.world: World | None = None
        if observation == "rgb":
            self._observation_space = spaces.Box(0, 255, (480, 640, 3), dtype=np.uint8)
        else:
            n = 8 + 3 * max_obstacles
            self._observation_space = spaces.Box(-1.0, 1.0, (n,), dtype=np.float32)
        self._action_space = spaces.Box(
            np.array([-1, -1, -1, 0], np.float32),
            np.array([1, 1, 1, 1], np.float32),
            dtype=np.float32,
        )

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        seed = 0 if seed is None else int(seed)
        scenario = self.scenario or generate(self.family, seed)
        self.world = World(scenario, time_limit=self.time_limit)  # the course's two robots
        self.agents = list(AGENTS)
        obs = {a: self._observe(a) for a in self.agents}
        return obs, {a: {} for a in self.agents}

    def step(self, actions: dict):
        spec = self.spec_robot
        commands = {}
        for agent in self.agents:
            a = np.clip(np.asarray(actions.get(agent, np.zeros(4)), dtype=float), -1, 1)
            commands[_ROBOT[agent]] = Command(
                a[0] * spec.max_wheel_speed,
                a[1] * spec.max_wheel_speed,
                a[2] * spec.servo_limit,
                bool(a[3] > 0.5),
            )
        self.world.step(commands, self.control_period)
        outcome = self.world.outcome
        hit = outcome is not None and outcome.kind == "hit"
        rewards = {a: 0.0 for a in self.agents}
        if hit:
            sign = 1.0 if outcome.team == "A" else -1.0
            rewards = {"attacker": sign, "hider": -sign}
        ended = outcome is not None and outcome.kind != "timeout"
        timed_out = outcome is not None and outcome.kind == "timeout"
        terminations = {a: ended for a in self.agents}
        truncations = {a: timed_out for a in self.agents}
        obs = {a: self._observe(a) for a in self.agents}
        infos = {a: {"outcome": outcome.kind if outcome else None} for a in self.agents}
        if outcome is not None:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def render(self):
        return None if self.world is None else render(self.world, seed=0)

    def _observe(self, agent: str) -> np.ndarray:
        if self.observation == "rgb":
            return render(self.world, seed=0)
        w, h = self.world.size
        own, other = _ROBOT[agent], "B" if _ROBOT[agent] == "A" else "A"
        out = []
        for r in (own, other):
            x, y, th = self.world.pose(r)
            out += [2 * x / w - 1, 2 * y / h - 1, math.cos(th), math.sin(th)]
        obs = np.zeros(3 * self.max_obstacles)
        for i, (x, y, r) in enumerate(self.world.obstacles[: self.max_obstacles]):
            obs[3 * i : 3 * i + 3] = [2 * x / w - 1, 2 * y / h - 1, r / w]
        return np.clip(np.array(out + list(obs), dtype=np.float32), -1, 1)


def parallel_env(**kwargs) -> ArenaEnv:
    """The environment, PettingZoo-style."""
    return ArenaEnv(**kwargs)
