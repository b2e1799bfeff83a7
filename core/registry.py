"""Components by name: what lets a config file select a planner, controller or tactic, and a
user add their own beside the built-in ones.

A :class:`Registry` maps names to factories (a class or any callable). ``make(name,
**params)`` builds one with the parameters a user chose, and refuses unknown names and
parameters with the list of valid ones. ``make(name, params, offered=...)`` also passes the
values a caller can offer (the robot's wheel base, the control period) to every factory whose
signature asks for them by name, and to no other: a user's own component gets what it
declares, and a built-in one is not special.

A registry given ``wrappers`` (another registry) also builds chains: ``"base+w1+w2"`` is the
component ``base`` wrapped by ``w1`` and then ``w2`` (each wrapper's factory takes the inner
component first, as ``inner``), each parameter going to the outermost stage that declares it.
The planners' post-processors (``rrtconnect+trajopt``) are such a chain.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Generic, TypeVar

T = TypeVar("T")

#: what separates the stages of a chain
CHAIN = "+"


class Registry(Generic[T]):
    """Factories of one kind of component (``kind`` names it in errors), by name; with
    ``wrappers``, chains of a base component and wrappers by ``+``."""

    def __init__(self, kind: str, reserved: str = "", wrappers: Registry | None = None):
        self.kind = kind
        self.wrappers = wrappers
        # characters a name may not contain (a chain's separator, where there are chains)
        self.reserved = reserved + (CHAIN if wrappers is not None and CHAIN not in reserved else "")
        self._factories: dict[str, Callable[..., T]] = {}

    def register(self, name: str, factory: Callable[..., T], overwrite: bool = False) -> None:
        """Make ``factory(**params)`` available as ``make(name, **params)``."""
        if not isinstance(name, str) or not name or any(c in name for c in self.reserved):
            extra = f" without {self.reserved!r}" if self.reserved else ""
            raise ValueError(f"{self.kind} name must be a non-empty string{extra}, got {name!r}")
        if name in self._factories and not overwrite:
            raise ValueError(f"{self.kind} {name!r} is already registered (pass overwrite=True)")
        if not callable(factory):
            raise TypeError(f"factory for {self.kind} {name!r} must be callable")
        self._factories[name] = factory

    def unregister(self, name: str) -> None:
        """Forget ``name`` (a no-op if it is not registered)."""
        self._factories.pop(name, None)

    def available(self) -> list[str]:
        """The registered names, sorted."""
        return sorted(self._factories)

    def __contains__(self, name: object) -> bool:
        return name in self._factories

    def factory(self, name: str) -> Callable[..., T]:
        """The factory registered as ``name``; an unknown name lists the known ones."""
        try:
            return self._factories[name]
        except (KeyError, TypeError):
            raise ValueError(
                f"unknown {self.kind} {name!r}; available: {self.available()}"
            ) from None

    def stages(self, name: str) -> list[str]:
        """``name``'s stages: the base component's name, then each wrapper's."""
        if not isinstance(name, str):
            raise TypeError(f"{self.kind} name must be a string, got {type(name).__name__}")
        return name.split(CHAIN) if self.wrappers is not None else [name]

    def parameters(self, name: str) -> dict[str, object]:
        """The keyword parameters ``make(name)`` accepts, with their defaults (``None``
        where there is none); a chain's are its stages' together."""
        base, *wraps = self.stages(name)
        out = dict(signature(self.factory(base)))
        for wrap in wraps:
            out.update({k: v for k, v in signature(self.wrappers.factory(wrap)) if k != "inner"})
        return out

    def make(
        self,
        name: str,
        params: Mapping[str, object] | None = None,
        offered: Mapping[str, object] | None = None,
        **kwargs: object,
    ) -> T:
        """Build ``name`` with ``params`` (and ``kwargs``), each of which it must accept,
        plus every ``offered`` value its base component's signature names and ``params``
        does not set. Neither mapping is changed. The component built is given its name
        (``.name``), where it takes one: the chain's whole name, and its base the base's."""
        base, *wraps = self.stages(name)
        chosen = {**(params or {}), **kwargs}
        # each parameter goes to the outermost stage that declares it
        per_stage: list[dict[str, object]] = []
        for stage in reversed(wraps):
            accepted = {k for k, _ in signature(self.wrappers.factory(stage))} - {"inner"}
            per_stage.insert(0, {k: chosen.pop(k) for k in list(chosen) if k in accepted})
        valid = dict(signature(self.factory(base)))
        unknown = sorted(set(chosen) - set(valid))
        if unknown:
            raise ValueError(
                f"unknown parameters {unknown} for {self.kind} {name!r}; "
                f"valid: {sorted(self.parameters(name))}"
            )
        for key, value in (offered or {}).items():
            if key in valid and key not in chosen:
                chosen[key] = value
        built = _named(self.factory(base)(**chosen), base)
        for stage, stage_params in zip(wraps, per_stage, strict=True):
            built = self.wrappers.factory(stage)(built, **stage_params)
        return _named(built, name) if wraps else built


def _named(component, name: str):
    try:
        component.name = name
    except AttributeError:  # a frozen or slotted component keeps its own name
        pass
    return component


@lru_cache(maxsize=256)
def signature(factory: Callable) -> tuple[tuple[str, object], ...]:
    """A factory's keyword parameters and defaults, read once (``inspect`` is slow, and
    every team and trial validates its components')."""
    return tuple(
        (k, None if p.default is inspect.Parameter.empty else p.default)
        for k, p in inspect.signature(factory).parameters.items()
        if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    )
