"""Comparison configs: TOML files naming experiments, validated with clear errors.

A config has an optional ``[run]`` table and any number of ``[[experiment]]`` tables of
kind ``planning`` (planners x families x seeds) or ``match`` (attackers x hiders x families x
seeds). Planners, controllers and tactics are registry names, so a user's own registered
planner is just another name. Errors name the file, the key and the allowed values.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import math
import re
import sys
import tomllib
import types
import typing
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

from arena_planners import control, planners
from arena_planners.arena.agents import perception as perceptions
from arena_planners.arena.agents import tactics
from arena_planners.arena.game import families as family_kinds
from arena_planners.arena.match_spec import MAX_NOISE, Team
from arena_planners.core.defaults import ROBOT_RADIUS

KINDS = ("planning", "match")
PLANNING, MATCH = KINDS


def _in(*kinds: str) -> dict:
    """A field's metadata: the experiment kinds whose tables may set it."""
    return {"kinds": kinds}


class ConfigError(ValueError):
    """A config that cannot be run: the message names the file, the key and what is allowed."""


@dataclass(frozen=True)
class PlannerEntry:
    name: str
    params: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        if not self.params:
            return self.name
        return self.name + "(" + ", ".join(f"{k}={v}" for k, v in sorted(self.params.items())) + ")"


@dataclass(frozen=True)
class Experiment:
    """One ``[[experiment]]`` table. Its fields are the table's keys: a field's metadata
    names the kinds whose tables may set it, and :func:`experiment_keys` reads them."""

    #: names the experiment's report sections and files
    name: str = field(metadata=_in(PLANNING, MATCH))
    #: ``planning`` (planners x families x seeds) or ``match`` (attackers x hiders x ...)
    kind: str = field(metadata=_in(PLANNING, MATCH))
    #: scenario families: built-in names (``arena scenarios`` lists them), scenario files,
    #: camera frames or folders of them (:mod:`arena.game.families`), paths made absolute
    families: tuple[str, ...] = field(metadata=_in(PLANNING, MATCH))
    #: a count (seeds 0..n-1) or a list of seeds
    seeds: tuple[int, ...] = field(metadata=_in(PLANNING, MATCH))
    #: s: a plan's limit (planning, default 0.5) or a match's simulated length (30)
    time_limit: float = field(metadata=_in(PLANNING, MATCH))
    #: px: the disc the planners inflate the obstacles by
    robot_radius: float = field(default=ROBOT_RADIUS, metadata=_in(PLANNING))
    #: planner names, each optionally ``{ name = ..., params = {...} }``
    planners: tuple[PlannerEntry, ...] = field(default=(), metadata=_in(PLANNING))
    #: ``[[experiment.attackers]]`` teams (see :class:`Team`)
    attackers: tuple[tuple[str, Team], ...] = field(default=(), metadata=_in(MATCH))
    #: ``[[experiment.hiders]]`` teams (see :class:`Team`)
    hiders: tuple[tuple[str, Team], ...] = field(default=(), metadata=_in(MATCH))
    #: s between two control ticks
    control_period: float = field(default=1 / 30, metadata=_in(MATCH))
    #: grey levels of camera noise, fresh in every frame
    noise: float = field(default=0.0, metadata=_in(MATCH))
    #: the strength of the uneven lighting, the same all match
    lighting: float = field(default=0.0, metadata=_in(MATCH))
    #: planning by a deterministic budget instead of seconds: ``{"checks": n}`` gives
    #: every planner that can count its collision checks ``max_checks = n``
    budget: dict = field(default_factory=dict, metadata=_in(PLANNING))


def experiment_keys(kind: str) -> set[str]:
    """The keys an ``[[experiment]]`` table of ``kind`` may hold, from :class:`Experiment`."""
    return {f.name for f in fields(Experiment) if kind in f.metadata["kinds"]}


def team_keys() -> set[str]:
    """The keys a team table may hold: every field of :class:`Team`, and its ``name``."""
    return {"name"} | {f.name for f in fields(Team)}


def run_keys() -> set[str]:
    """The keys of the ``[run]`` table: the fields of :class:`Config` marked ``run``."""
    return {f.name for f in fields(Config) if f.metadata.get("run")}


_RUN = {"run": True}


@dataclass(frozen=True)
class Config:
    """A whole config: its experiments and the ``[run]`` table's settings."""

    experiments: tuple[Experiment, ...]
    #: s: a trial still running after this is stopped and stored as failed
    trial_timeout: float = field(default=60.0, metadata=_RUN)
    #: local worker processes (default: one per core)
    workers: int | None = field(default=None, metadata=_RUN)
    #: the results folder, relative to the config's own folder
    out: str | None = field(default=None, metadata=_RUN)
    source: str = "<default>"
    text: str = ""
    #: modules imported before the run, to register a user's own planners, tactics...
    imports: tuple[str, ...] = field(default=(), metadata=_RUN)
    #: the config file's folder: ``[run] out`` is relative to it, and its modules import
    folder: str | None = None

    @property
    def out_folder(self) -> Path | None:
        """Where ``[run] out`` puts the results (``None`` when the config has no ``out``)."""
        if self.out is None:
            return None
        return Path(self.folder or ".") / self.out

    @property
    def hash(self) -> str:
        """A short hash of the config's content (stored with every result)."""
        return hashlib.sha1(self.text.encode()).hexdigest()[:12]


def default_text() -> str:
    """The embedded default config's TOML text."""
    return resources.files("arena_planners.arena").joinpath("data/default.toml").read_text()


def load(path: str | Path | None = None) -> Config:
    """Read and validate a config file (``None``: the embedded default)."""
    if path is None:
        return parse(default_text(), "<default config>")
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such config file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    return parse(text, str(path), folder=path.parent)


def parse(text: str, source: str = "<config>", folder: str | Path | None = None) -> Config:
    """Validate a config's TOML text. ``folder`` (the config file's, when it is one) is
    where ``[run] out`` is relative to and where ``[run] imports`` are found first."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{source}: not valid TOML: {e}") from None
    unknown = set(data) - {"run", "experiment"}
    if unknown:
        raise ConfigError(
            f"{source}: unknown top-level keys {sorted(unknown)}; allowed: ['experiment', 'run']"
        )
    run = data.get("run", {})
    _keys(run, run_keys(), f"{source}: [run]")
    timeout = _number(run.get("trial_timeout", 60.0), f"{source}: run.trial_timeout", lo=0.0)
    imports = run.get("imports", [])
    if not (isinstance(imports, list) and all(isinstance(m, str) for m in imports)):
        raise ConfigError(f"{source}: run.imports must be a list of module names")
    folder = None if folder is None else str(Path(folder).resolve())
    if imports and folder is not None:
        add_import_path(folder)
    for module in imports:  # modules that register the user's own planners, tactics...
        try:
            importlib.import_module(module)
        except Exception as e:  # noqa: BLE001 - any import failure is a config error
            raise ConfigError(f"{source}: run.imports: cannot import {module!r}: {e}") from None
    workers = run.get("workers")
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"{source}: run.workers must be an integer >= 1, got {workers!r}")
    experiments = data.get("experiment", [])
    if not isinstance(experiments, list) or not experiments:
        raise ConfigError(f"{source}: needs at least one [[experiment]] table")
    out, names = [], set()
    for i, table in enumerate(experiments):
        exp = _experiment(table, f"{source}: experiment[{i}]", folder)
        if exp.name in names:
            raise ConfigError(f"{source}: experiment[{i}].name {exp.name!r} is used twice")
        names.add(exp.name)
        out.append(exp)
    out_dir = _out(run.get("out"), f"{source}: run.out")
    return Config(tuple(out), timeout, workers, out_dir, source, text, tuple(imports), folder)


def add_import_path(folder: str) -> None:
    """Put ``folder`` first on ``sys.path`` (once), so a config's modules beside it import."""
    if folder not in sys.path:
        sys.path.insert(0, folder)


def _out(out, where: str) -> str | None:
    """``[run] out``: a folder inside the config's own folder (``--out`` goes anywhere)."""
    if out is None:
        return None
    path = Path(out) if isinstance(out, str) else None
    if path is None or not out.strip() or path.is_absolute() or ".." in path.parts:
        raise ConfigError(
            f"{where} must be a relative folder inside the config's folder (no '..'; "
            f"use --out to write elsewhere), got {out!r}"
        )
    return out


def _experiment(t: dict, where: str, folder: str | None = None) -> Experiment:
    if not isinstance(t, dict):
        raise ConfigError(f"{where} must be a table")
    kind = t.get("kind")
    if kind not in KINDS:
        raise ConfigError(f"{where}.kind must be one of {list(KINDS)}, got {kind!r}")
    _keys(t, experiment_keys(kind), where)
    name = _name(t.get("name"), f"{where}.name")
    families = t.get("families", ["course"])
    if not isinstance(families, list) or not families:
        raise ConfigError(f"{where}.families must be a list of families: {family_kinds.allowed()}")
    try:
        families = [family_kinds.resolve(f, folder) for f in families]
    except family_kinds.FamilyError as e:
        raise ConfigError(f"{where}.families: {e}") from None
    seeds = t.get("seeds", 5)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds > MAX_SEEDS:
        raise ConfigError(f"{where}.seeds: at most {MAX_SEEDS} seeds, got {seeds}")
    if isinstance(seeds, list) and len(seeds) > MAX_SEEDS:
        raise ConfigError(f"{where}.seeds: at most {MAX_SEEDS} seeds, got {len(seeds)}")
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds >= 1:
        seeds = list(range(seeds))
    if not (
        isinstance(seeds, list) and seeds and all(isinstance(s, int) and s >= 0 for s in seeds)
    ):
        raise ConfigError(
            f"{where}.seeds must be a count >= 1 or a list of integers >= 0, got {t.get('seeds')!r}"
        )
    if kind == "planning":
        time_limit = _number(t.get("time_limit", 0.5), f"{where}.time_limit", lo=0.0)
        radius = _number(
            t.get("robot_radius", ROBOT_RADIUS), f"{where}.robot_radius", lo=0.0, strict=False,
            hi=MAX_ROBOT_RADIUS,
        )  # fmt: skip
        entries = t.get("planners")
        if not isinstance(entries, list) or not entries:
            raise ConfigError(f"{where}.planners must be a non-empty list of planner names")
        plist = tuple(_planner(e, f"{where}.planners[{j}]") for j, e in enumerate(entries))
        budget = _budget(t.get("budget"), f"{where}.budget")
        return Experiment(
            name, kind, tuple(families), tuple(seeds), time_limit, radius, planners=plist,
            budget=budget,
        )  # fmt: skip
    time_limit = _number(t.get("time_limit", 30.0), f"{where}.time_limit", lo=0.0)
    attackers = _teams(t.get("attackers"), f"{where}.attackers", "attack")
    hiders = _teams(t.get("hiders"), f"{where}.hiders", "hide")
    return Experiment(
        name,
        kind,
        tuple(families),
        tuple(seeds),
        time_limit,
        attackers=attackers,
        hiders=hiders,
        control_period=_number(t.get("control_period", 1 / 30), f"{where}.control_period", lo=0.0),
        noise=_noise(t.get("noise", 0.0), f"{where}.noise"),
        lighting=_number(t.get("lighting", 0.0), f"{where}.lighting", lo=0.0, strict=False),
    )


def _budget(v, where: str) -> dict:
    """``budget = { checks = N }``: plan by collision checks, not by the clock."""
    if v is None:
        return {}
    if not isinstance(v, dict) or set(v) != {"checks"}:
        raise ConfigError(f"{where} must be a table {{ checks = N }}, got {v!r}")
    n = v["checks"]
    if not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= MAX_CHECKS):
        raise ConfigError(f"{where}.checks must be an integer from 1 to {MAX_CHECKS}, got {n!r}")
    return {"checks": n}


def budgeted(name: str, params: dict, budget: dict) -> dict:
    """``params`` with ``budget`` applied where the planner takes it (``max_checks``: the
    OMPL planners); other planners keep their parameters."""
    if not budget or "max_checks" in params:
        return params
    try:
        planners.make(name, **params, max_checks=budget["checks"])
    except (TypeError, ValueError):
        return params  # deterministic already (ASIA, the tangent graph), or cannot count
    return {**params, "max_checks": budget["checks"]}


#: the largest check budget a config may ask for
MAX_CHECKS = 10_000_000


def _noise(v, where: str) -> float:
    """Camera noise: vision holds up to :data:`arena.match.MAX_NOISE` grey levels."""
    noise = _number(v, where, lo=0.0, strict=False)
    if noise > MAX_NOISE:
        raise ConfigError(
            f"{where} must be at most {MAX_NOISE:g} grey levels: beyond it vision sees "
            f"phantom objects in more than 1 frame in 100 (got {noise:g})"
        )
    return noise


def _planner(entry, where: str) -> PlannerEntry:
    if isinstance(entry, str):
        entry = {"name": entry}
    if not isinstance(entry, dict) or "name" not in entry:
        raise ConfigError(f"{where} must be a planner name or {{ name = ..., params = {{...}} }}")
    _keys(entry, {"name", "params"}, where)
    name, params = entry["name"], entry.get("params", {})
    if not isinstance(params, dict):
        raise ConfigError(f"{where}.params must be a table")
    try:
        planners.make(name, **params)
    except (ValueError, TypeError) as e:
        raise ConfigError(f"{where}: {e}") from None
    return PlannerEntry(name, dict(params))


def _teams(entries, where: str, default_tactic: str) -> tuple[tuple[str, Team], ...]:
    if not isinstance(entries, list) or not entries:
        raise ConfigError(f"{where} must be a non-empty array of tables [[...]]")
    out, names = [], set()
    for j, e in enumerate(entries):
        w = f"{where}[{j}]"
        if not isinstance(e, dict):
            raise ConfigError(f"{w} must be a table")
        _keys(e, team_keys(), w)
        for key, value in e.items():
            if key != "name":
                _typed(value, _TEAM_TYPES[key], f"{w}.{key}")
        tactic = e.get("tactic", default_tactic)
        if tactic not in tactics.available():
            raise ConfigError(f"{w}.tactic: unknown {tactic!r}; allowed: {tactics.available()}")
        if e.get("perception", "vision") not in perceptions.available():
            raise ConfigError(f"{w}.perception must be one of {perceptions.available()}")
        if e.get("controller", "pi") not in control.available():
            raise ConfigError(
                f"{w}.controller: unknown {e.get('controller')!r}; allowed: {control.available()}"
            )
        fields = {k: v for k, v in e.items() if k != "name"}
        fields.setdefault("tactic", tactic)
        if fields.get("planning_checks") in (0, False):  # TOML has no None: 0 is off
            fields["planning_checks"] = None
        try:
            team = Team(**fields)
            planners.make(team.planner, **team.planner_kwargs())
            control.make(team.controller, **team.controller_params)
            tactics.make(team.tactic, **team.tactic_params)
        except (ValueError, TypeError) as err:
            raise ConfigError(f"{w}: {err}") from None
        name = _name(e.get("name") or f"{team.tactic}:{team.planner}", f"{w}.name")
        if name in names:
            raise ConfigError(f"{w}.name {name!r} is used twice")
        names.add(name)
        out.append((name, team))
    return tuple(out)


def _keys(t: dict, allowed: set[str], where: str) -> None:
    if not isinstance(t, dict):
        raise ConfigError(f"{where} must be a table")
    unknown = set(t) - allowed
    if unknown:
        raise ConfigError(f"{where}: unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")


#: each team field's type, from the dataclass's annotations
_TEAM_TYPES = typing.get_type_hints(Team)


def _typed(v, hint, where: str) -> None:
    """Refuse a team value whose TOML type does not fit the field's annotation (an int
    is a float; ``int | None`` takes an integer, 0 standing for None)."""
    options = typing.get_args(hint) if isinstance(hint, types.UnionType) else (hint,)
    for option in options:
        if option is type(None) and v in (0, False) and not isinstance(v, float):
            return
        if option is float and isinstance(v, int | float) and not isinstance(v, bool):
            return
        if option in (int, str, dict) and isinstance(v, option) and not isinstance(v, bool):
            return
        if option is bool and isinstance(v, bool):
            return
    words = {float: "a number", int: "an integer", str: "a string", dict: "a table",
             bool: "true or false", type(None): "0 (none)"}  # fmt: skip
    allowed = " or ".join(words.get(o, getattr(o, "__name__", str(o))) for o in options)
    raise ConfigError(f"{where} must be {allowed}, got {v!r}")


def _number(v, where: str, lo: float, strict: bool = True, hi: float = math.inf) -> float:
    ok = (
        isinstance(v, int | float)
        and not isinstance(v, bool)
        and math.isfinite(v)
        and (v > lo if strict else v >= lo)
        and v <= hi
    )
    if not ok:
        bound = f"{'>' if strict else '>='} {lo:g}" + (f" and <= {hi:g}" if hi < math.inf else "")
        raise ConfigError(f"{where} must be a finite number {bound}, got {v!r}")
    return float(v)


#: the most seeds one experiment may ask for (a count is expanded into its list)
MAX_SEEDS = 100_000
#: px: a planner's disc wider than this leaves no room in the course's 640 x 480 image
MAX_ROBOT_RADIUS = 200.0
#: what an experiment's or a team's name may hold: it names files and report sections
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9 _.+=(),:-]*")  # whole: no newline after it


def _name(name, where: str) -> str:
    if not isinstance(name, str) or not _NAME.fullmatch(name) or ".." in name or len(name) > 100:
        raise ConfigError(
            f"{where} must be a name of letters, digits, spaces and _ . + = ( ) , : - "
            f"(starting with a letter or digit, no '..', no path separators; it names "
            f"files), got {name!r}"
        )
    return name


def canonical(obj) -> str:
    """Stable JSON, for trial keys."""
    return json.dumps(obj, sort_keys=True, default=str)
