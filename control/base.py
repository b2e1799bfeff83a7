"""What every controller is, and the registry that builds controllers by name.

A controller turns the robot's pose and a target into wheel speeds, one tick at a time:
``reset()`` forgets its state; ``command(pose, target, dt) -> (left, right)`` in px/s.
``target`` is ``(x, y)`` or ``(x, y, theta)``; controllers whose ``accepts_path`` is true
also take a ``(K, 2+)`` array of the path still to follow.
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from functools import lru_cache

import numpy as np


class Controller(ABC):
    """Base class: the constructor stores parameters, ``command`` does the work."""

    name = "controller"
    accepts_path = False

    @abstractmethod
    def reset(self) -> None: ...

    @abstractmethod
    def command(self, pose: np.ndarray, target: np.ndarray, dt: float) -> tuple[float, float]: ...


_CONTROLLERS: dict[str, Callable[..., Controller]] = {}


def register(name: str, factory: Callable[..., Controller], overwrite: bool = False) -> None:
    """Make ``factory(**params)`` available as ``make(name, **params)``."""
    if name in _CONTROLLERS and not overwrite:
        raise ValueError(f"controller {name!r} is already registered (pass overwrite=True)")
    _CONTROLLERS[name] = factory


def available() -> list[str]:
    """Registered controller names."""
    return sorted(_CONTROLLERS)


def parameters(name: str) -> dict[str, object]:
    """The parameters ``make(name)`` accepts, with their defaults."""
    return dict(_signature(_lookup(name)))


@lru_cache(maxsize=64)
def _signature(factory) -> tuple[tuple[str, object], ...]:
    """A factory's parameters and defaults, read once (``inspect`` is slow, and every team
    validates its controller's)."""
    return tuple(
        (k, None if p.default is inspect.Parameter.empty else p.default)
        for k, p in inspect.signature(factory).parameters.items()
    )


def make(name: str, **params) -> Controller:
    """Build the controller registered as ``name`` with ``params``."""
    valid = parameters(name)
    unknown = sorted(set(params) - set(valid))
    if unknown:
        raise ValueError(
            f"unknown parameters {unknown} for controller {name!r}; valid: {sorted(valid)}"
        )
    controller = _lookup(name)(**params)
    controller.name = name
    return controller


def _lookup(name: str) -> Callable[..., Controller]:
    try:
        return _CONTROLLERS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown controller {name!r}; available: {available()}") from None


def as_target(target) -> np.ndarray:
    """A target as a float array ``(2,)``, ``(3,)`` or a path ``(K, 2+)``; clear errors."""
    t = np.asarray(target, dtype=float)
    if t.ndim == 1 and t.shape[0] in (2, 3) and all(math.isfinite(v) for v in t.tolist()):
        return t  # (a waypoint, every tick: checked without numpy's per-call cost)
    if t.ndim == 2 and t.shape[0] >= 1 and t.shape[1] >= 2 and np.all(np.isfinite(t)):
        return t
    raise ValueError(f"target must be (x, y), (x, y, theta) or a (K, 2+) path, got shape {t.shape}")
