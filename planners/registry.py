"""Planners by name, so that a config file can select them and users can add their own.

``make("rrtstar", range=40)`` builds a registered planner; ``make("asia+shortcut")`` runs a
registered post-processor on its path. Unknown names and parameters fail with the list of
valid ones.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from functools import lru_cache

from planners.base import Planner

_PLANNERS: dict[str, Callable[..., Planner]] = {}
_POSTPROCESSORS: dict[str, Callable[..., Planner]] = {}


def register(name: str, factory: Callable[..., Planner], overwrite: bool = False) -> None:
    """Make ``factory(**params)`` available as ``make(name, **params)``."""
    if not isinstance(name, str) or not name or "+" in name:
        raise ValueError(f"planner name must be a non-empty string without '+', got {name!r}")
    if name in _PLANNERS and not overwrite:
        raise ValueError(f"planner {name!r} is already registered (pass overwrite=True)")
    if not callable(factory):
        raise TypeError(f"factory for {name!r} must be callable")
    _PLANNERS[name] = factory


def register_postprocessor(
    name: str, factory: Callable[..., Planner], overwrite: bool = False
) -> None:
    """Make ``make("<planner>+name")`` wrap any planner: ``factory(inner, **params)``."""
    if name in _POSTPROCESSORS and not overwrite:
        raise ValueError(f"post-processor {name!r} is already registered")
    _POSTPROCESSORS[name] = factory


def available() -> list[str]:
    """Registered planner names (any of them may take a ``+<post-processor>`` suffix)."""
    return sorted(_PLANNERS)


def postprocessors() -> list[str]:
    """Registered post-processor suffixes, e.g. ``shortcut`` for ``asia+shortcut``."""
    return sorted(_POSTPROCESSORS)


def parameters(name: str) -> dict[str, object]:
    """The parameters ``make(name)`` accepts, with their defaults."""
    base, *posts = name.split("+")
    out = dict(_params(_lookup(base, _PLANNERS, "planner")))
    for post in posts:
        out.update(
            {
                k: v
                for k, v in _params(_lookup(post, _POSTPROCESSORS, "post-processor")).items()
                if k != "inner"
            }
        )
    return out


def make(name: str, **params) -> Planner:
    """Build the planner registered as ``name`` with ``params``."""
    if not isinstance(name, str):
        raise TypeError(f"planner name must be a string, got {type(name).__name__}")
    base, *posts = name.split("+")
    factories = [_lookup(base, _PLANNERS, "planner")]
    factories += [_lookup(p, _POSTPROCESSORS, "post-processor") for p in posts]
    # each parameter goes to the outermost stage that declares it
    remaining = dict(params)
    stage_params: list[dict] = []
    for factory in reversed(factories):
        accepted = set(_params(factory)) - {"inner"}
        stage_params.insert(0, {k: remaining.pop(k) for k in list(remaining) if k in accepted})
    if remaining:
        raise ValueError(
            f"unknown parameters {sorted(remaining)} for planner {name!r}; "
            f"valid: {sorted(parameters(name))}"
        )
    planner = factories[0](**stage_params[0])
    for factory, kwargs in zip(factories[1:], stage_params[1:], strict=True):
        planner = factory(planner, **kwargs)
    planner.name = name
    return planner


def _lookup(name: str, table: dict, kind: str) -> Callable[..., Planner]:
    try:
        return table[name]
    except KeyError:
        raise ValueError(f"unknown {kind} {name!r}; available: {sorted(table)}") from None


def _params(factory: Callable) -> dict[str, object]:
    return dict(_signature(factory))


@lru_cache(maxsize=256)
def _signature(factory: Callable) -> tuple[tuple[str, object], ...]:
    """A factory's keyword parameters and defaults, read once (``inspect`` is slow, and
    every team and trial validates its planner's)."""
    sig = inspect.signature(factory)
    return tuple(
        (k, None if p.default is inspect.Parameter.empty else p.default)
        for k, p in sig.parameters.items()
        if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    )
