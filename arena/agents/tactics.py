"""The tactics by name: ``attack``, ``hide``, ``hide-report``, ``idle``, ``wander``, ``flee``,
and your own (``register(name, factory)``), so a config can choose them."""

from __future__ import annotations

from arena_planners.arena.agents.attack import Attack
from arena_planners.arena.agents.baselines import Flee, Idle, Wander
from arena_planners.arena.agents.hide import Hide, HideReport
from arena_planners.arena.agents.hide_point import hide_point, hide_points, in_shadow
from arena_planners.arena.agents.hiding import perpendicular_foot
from arena_planners.arena.agents.sight import line_free
from arena_planners.arena.agents.tactic import Decision, Observation, Tactic
from arena_planners.core.registry import Registry

TACTICS: Registry[Tactic] = Registry("tactic")
for _name, _factory in (
    ("hide", Hide),
    ("hide-report", HideReport),
    ("attack", Attack),
    ("idle", Idle),
    ("wander", Wander),
    ("flee", Flee),
):
    TACTICS.register(_name, _factory)


#: the registry's verbs: ``register(name, factory)``, ``available()``, ``parameters(name)``
#: and ``make(name, **params)``
register, available = TACTICS.register, TACTICS.available
parameters, make = TACTICS.parameters, TACTICS.make


__all__ = [
    "Attack",
    "Decision",
    "Flee",
    "Hide",
    "HideReport",
    "Idle",
    "Observation",
    "Tactic",
    "Wander",
    "available",
    "hide_point",
    "hide_points",
    "in_shadow",
    "line_free",
    "make",
    "parameters",
    "perpendicular_foot",
    "register",
]
