"""Planners by name, so that a config file can select them and users can add their own.

``make("rrtstar", range=40)`` builds a registered planner; ``make("asia+shortcut")`` runs a
registered post-processor on its path. Unknown names and parameters fail with the list of
valid ones.
"""

from __future__ import annotations

from collections.abc import Callable

from arena_planners.core.registry import Registry
from arena_planners.planners.base import Planner

PLANNERS: Registry[Planner] = Registry("planner", reserved="+")
POSTPROCESSORS: Registry[Planner] = Registry("post-processor", reserved="+")


def register(name: str, factory: Callable[..., Planner], overwrite: bool = False) -> None:
    """Make ``factory(**params)`` available as ``make(name, **params)``."""
    PLANNERS.register(name, factory, overwrite)


def register_postprocessor(
    name: str, factory: Callable[..., Planner], overwrite: bool = False
) -> None:
    """Make ``make("<planner>+name")`` wrap any planner: ``factory(inner, **params)``."""
    POSTPROCESSORS.register(name, factory, overwrite)


def available() -> list[str]:
    """Registered planner names (any of them may take a ``+<post-processor>`` suffix)."""
    return PLANNERS.available()


def postprocessors() -> list[str]:
    """Registered post-processor suffixes, e.g. ``shortcut`` for ``asia+shortcut``."""
    return POSTPROCESSORS.available()


def parameters(name: str) -> dict[str, object]:
    """The parameters ``make(name)`` accepts, with their defaults."""
    base, *posts = _split(name)
    out = PLANNERS.parameters(base)
    for post in posts:
        out.update({k: v for k, v in POSTPROCESSORS.parameters(post).items() if k != "inner"})
    return out


def make(name: str, **params) -> Planner:
    """Build the planner registered as ``name`` with ``params``."""
    base, *posts = _split(name)
    stages = [(PLANNERS, base)] + [(POSTPROCESSORS, p) for p in posts]
    # each parameter goes to the outermost stage that declares it
    remaining = dict(params)
    stage_params: list[dict] = []
    for registry, stage in reversed(stages):
        accepted = set(registry.parameters(stage)) - {"inner"}
        stage_params.insert(0, {k: remaining.pop(k) for k in list(remaining) if k in accepted})
    if remaining:
        raise ValueError(
            f"unknown parameters {sorted(remaining)} for planner {name!r}; "
            f"valid: {sorted(parameters(name))}"
        )
    planner = PLANNERS.factory(base)(**stage_params[0])
    planner.name = base  # what a post-processor's messages call it
    for (_, post), kwargs in zip(stages[1:], stage_params[1:], strict=True):
        planner = POSTPROCESSORS.factory(post)(planner, **kwargs)
    planner.name = name
    return planner


def _split(name: str) -> list[str]:
    if not isinstance(name, str):
        raise TypeError(f"planner name must be a string, got {type(name).__name__}")
    return name.split("+")
