"""The rows the harness stores: one dataclass per trial kind, the one place their fields live.

A planning trial gives a :class:`PlanningRow`, a match a :class:`MatchRow`. Everything else is
derived from these classes: the SQLite columns (:meth:`Row.columns`), the row of a trial that
failed (:meth:`Row.failed`: its identity, every measurement left empty), the stage timings a
report sums (:data:`STAGES`), and the per-run properties of a Planner Arena export (the fields
with an ``ompl`` type in their metadata, :func:`ompl_properties`). Adding a measurement is
adding a field.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
import platform
import types
import typing
from dataclasses import asdict, dataclass, field, fields
from importlib import metadata
from pathlib import Path
from typing import Any, ClassVar

from arena_planners.arena.match_spec import (
    STAGES as STAGES,  # each timed per tick into an ``ms_<stage>`` field
)

_SQL = {str: "TEXT", int: "INTEGER", float: "REAL", dict: "TEXT", list: "TEXT"}


def _ompl(kind: str, name: str | None = None, default: Any = None) -> Any:
    """A field that a Planner Arena export carries as a run property of OMPL type ``kind``
    (``REAL``, ``INTEGER``, ``BOOLEAN``), under ``name`` (default: the field's own)."""
    return field(default=default, metadata={"ompl": kind, "ompl_name": name})


@functools.cache
def _commit() -> str | None:
    """The git commit of the package's source, where it runs from a checkout of this
    repository (not from another repository an environment happens to sit in)."""
    import subprocess

    here = Path(__file__).resolve().parent  # <checkout>/arena/compare
    try:
        done = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--show-toplevel", "--short=12", "HEAD"],
            capture_output=True, text=True, timeout=5, check=False,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    lines = done.stdout.split()
    if done.returncode != 0 or len(lines) != 2 or Path(lines[0]) != here.parents[1]:
        return None
    return lines[1]


def versions() -> str:
    """The versions of the packages a result depends on, as JSON; with Python's, the
    source's commit where known, and the cores of the machine that ran it."""
    out: dict = {"python": platform.python_version(), "commit": _commit(), "cores": os.cpu_count()}
    for name in (
        "arena-planners",
        "ompl",
        "casadi",
        "numpy",
        "opencv-python-headless",
        "python-fcl",
    ):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return json.dumps(out, sort_keys=True)


@dataclass(frozen=True)
class Row:
    """What every trial's row holds: its identity, whether it ran (``ok``, else ``error``),
    and its bookkeeping."""

    kind: ClassVar[str]
    #: the fields that say which trial a row is of
    IDENTITY: ClassVar[tuple[str, ...]] = ("trial_id", "experiment", "family", "seed")
    #: the trial's keys a failed row copies (beside the identity)
    from_trial: ClassVar[tuple[str, ...]] = ()

    trial_id: str
    experiment: str
    family: str
    seed: int = _ompl("INTEGER", default=0)
    ok: int = 1
    error: str | None = None
    config_hash: str | None = None
    versions: str | None = None
    #: when the row was stored: UTC, ISO 8601 (``2026-01-31T12:00:00.000+00:00``)
    created: str | None = None
    wall: float | None = None

    @classmethod
    def columns(cls) -> dict[str, str]:
        """The SQLite columns: each field's name and type (JSON text for dicts and lists)."""
        hints = typing.get_type_hints(cls)
        out = {}
        for f in fields(cls):
            out[f.name] = _sql_type(hints[f.name])
        out["trial_id"] += " PRIMARY KEY"
        return out

    @classmethod
    def failed(cls, trial, error: str) -> Row:
        """The row of ``trial`` when it raised, crashed or ran out of time."""
        names = {f.name for f in fields(cls)}
        known = {k: getattr(trial, k) for k in (*cls.IDENTITY, *cls.from_trial)}
        return cls(
            **{k: v for k, v in known.items() if k in names},
            **cls._failed_extras(trial),
            ok=0,
            error=error,
            versions=versions(),
        )

    @classmethod
    def _failed_extras(cls, trial) -> dict:
        return {}

    def as_dict(self) -> dict:
        """The row's fields by name (dicts and lists as they are, not JSON)."""
        return asdict(self)

    def __getitem__(self, key: str):
        """Read a field by name, as from the mapping a row was before it was typed."""
        if key not in self.__dataclass_fields__:
            raise KeyError(key)
        return getattr(self, key)

    def get(self, key: str, default=None):
        """A field by name, or ``default`` where the row has no such field."""
        return getattr(self, key) if key in self.__dataclass_fields__ else default

    @classmethod
    def from_stored(cls, data: dict) -> Row:
        """The row of ``data`` as the store keeps it: JSON text decoded where a field
        holds a dict or a list, columns this version does not know left out, and fields
        an older database lacks at their defaults."""
        hints = typing.get_type_hints(cls)
        known = {}
        for f in fields(cls):
            if f.name not in data:
                continue
            value = data[f.name]
            if (
                isinstance(value, str)
                and _sql_type(hints[f.name]) == "TEXT"
                and (_is_json(hints[f.name]))
            ):
                try:
                    value = json.loads(value)
                except json.JSONDecodeError:
                    pass  # (an edited or damaged cell: kept as the text it is)
            known[f.name] = value
        return cls(**known)

    def replace(self, **changes) -> Row:
        """A copy with ``changes``."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class PlanningRow(Row):
    """One planner on one problem, measured against the exact optimum."""

    kind: ClassVar[str] = "planning"
    from_trial: ClassVar[tuple[str, ...]] = ("params", "robot_radius", "time_limit")

    planner: str = ""  # the label: the name, or the name with its parameters
    planner_name: str = ""
    params: dict = field(default_factory=dict)
    robot_radius: float | None = None
    time_limit: float | None = None
    solved: int = _ompl("BOOLEAN", default=0)
    status: str = "failed"
    reason: str | None = None
    time: float | None = _ompl("REAL")
    length: float | None = _ompl("REAL")
    optimum: float | None = None
    feasible: int | None = None
    length_ratio: float | None = _ompl("REAL", "length_over_optimum")
    #: before simplification (OMPL planners, ``+simplify``): as OMPL's Benchmark keeps both
    raw_length: float | None = _ompl("REAL")
    raw_length_ratio: float | None = None
    #: the experiment's deterministic budget (``{"checks": n}``), empty when by the clock
    budget: dict = field(default_factory=dict)
    #: an anytime planner's best cost over time: ``[[seconds, cost or None], ...]``
    progress: list | None = None
    #: 1 when the clock stopped the plan (not its budget, nor its own end): its result
    #: depends on the machine and its load
    clock_bound: int | None = None
    min_clearance: float | None = _ompl("REAL")
    turning: float | None = _ompl("REAL")
    collision_checks: int | None = _ompl("INTEGER")
    cuts_obstacle: int | None = _ompl("BOOLEAN")
    leaves_bounds: int | None = None
    path: list | None = None
    obstacles: list | None = None
    start_goal: list | None = None

    @classmethod
    def _failed_extras(cls, trial) -> dict:
        return {"planner": trial.label, "planner_name": trial.planner, "budget": trial.budget}


@dataclass(frozen=True)
class MatchRow(Row):
    """One match: its outcome, its counts, and its wall-clock cost per tick and stage."""

    kind: ClassVar[str] = "match"
    from_trial: ClassVar[tuple[str, ...]] = (
        "attacker",
        "hider",
        "attacker_spec",
        "hider_spec",
        "noise",
        "lighting",
    )

    attacker: str = ""
    hider: str = ""
    attacker_spec: dict = field(default_factory=dict)
    hider_spec: dict = field(default_factory=dict)
    noise: float | None = None
    lighting: float | None = None
    outcome: str | None = None
    winner: str | None = None
    time: float | None = None
    hit: int | None = None
    time_to_hit: float | None = None
    collisions: int | None = None
    out_of_bounds: int | None = None
    replans: int | None = None
    planner_failures: int | None = None
    fallbacks: int | None = None
    recoveries: int | None = None
    manoeuvres: int | None = None
    mpc_failures: int | None = None
    planned_manoeuvres: int | None = None
    ticks: int | None = None
    ms_render: float | None = None  # the ms_<stage> fields: one per STAGES entry
    ms_vision: float | None = None
    ms_tactic: float | None = None
    ms_plan: float | None = None
    ms_control: float | None = None
    ms_physics: float | None = None
    mpc_solves: int | None = None
    mpc_median_ms: float | None = None
    mpc_p95_ms: float | None = None


ROWS: dict[str, type[Row]] = {PlanningRow.kind: PlanningRow, MatchRow.kind: MatchRow}


def ompl_properties() -> list[tuple[str, str, str]]:
    """The per-run properties of a Planner Arena export: ``(name, OMPL type, field)``."""
    return [
        (f.metadata["ompl_name"] or f.name, f.metadata["ompl"], f.name)
        for f in fields(PlanningRow)
        if "ompl" in f.metadata
    ]


def _is_json(hint: Any) -> bool:
    """Whether a field of this type is stored as JSON text (a dict or a list)."""
    if typing.get_origin(hint) in (types.UnionType, typing.Union):
        hint = next(a for a in typing.get_args(hint) if a is not type(None))
    return (typing.get_origin(hint) or hint) in (dict, list)


def _sql_type(hint: Any) -> str:
    if typing.get_origin(hint) in (types.UnionType, typing.Union):  # X | None
        hint = next(a for a in typing.get_args(hint) if a is not type(None))
    hint = typing.get_origin(hint) or hint
    if hint not in _SQL:
        raise TypeError(f"no SQLite type for a row field of type {hint!r}")
    return _SQL[hint]
