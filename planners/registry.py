"""Planners by name, so that a config file can select them and users can add their own.

``make("rrtstar", range=40)`` builds a registered planner; ``make("asia+shortcut")`` runs a
registered post-processor on its path. Unknown names and parameters fail with the list of
valid ones.
"""

from __future__ import annotations

from collections.abc import Callable

from arena_planners.core.registry import Registry
from arena_planners.planners.base import Planner

POSTPROCESSORS: Registry[Planner] = Registry("post-processor", reserved="+")
#: the planners, and their chains with post-processors (``asia+shortcut``)
PLANNERS: Registry[Planner] = Registry("planner", wrappers=POSTPROCESSORS)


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
    """The parameters ``make(name)`` accepts, with their defaults (a chain's together)."""
    return PLANNERS.parameters(name)


def make(name: str, **params) -> Planner:
    """Build the planner registered as ``name`` with ``params`` (a chain: each parameter
    goes to the outermost stage that declares it)."""
    return PLANNERS.make(name, params)
