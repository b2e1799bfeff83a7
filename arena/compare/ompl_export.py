"""Planner Arena export: planning results as OMPL benchmark logs, and OMPL's own database.

``export(results, out)`` writes one OMPL benchmark log per scenario family (an experiment),
with one planner block per planner and one run per seed, in the log grammar that OMPL's
``ompl_benchmark_statistics`` script (shipped in the ompl wheel) reads; then it runs that
script to build ``benchmark.db``, which Planner Arena opens. The run status is an enum (as
Planner Arena wants, a column named ``status``). Planner Arena shows planners side by side
when their experiments share a name and a version string: ``version`` sets ours, e.g. to the
``OMPL 2.0.1`` of a benchmark made with OMPL's own ``ompl.tools.Benchmark``.
"""

from __future__ import annotations

import math
import platform
import subprocess
import sys
import time
from collections import defaultdict
from importlib import metadata
from pathlib import Path

from arena_planners.arena.compare.paths import output_path, write_atomic
from arena_planners.arena.compare.rows import ompl_properties
from arena_planners.arena.compare.store import Store

#: the enum of run statuses, in the order of their values
STATUS_ENUM = ("exact", "approximate", "failed", "timeout", "crash")
_STATUS_TEXT = ("Exact solution", "Approximate solution", "Failed", "Timeout", "Crash")
#: (column, OMPL type, how to get it from a stored row): the run status, then every
#: field of a planning row that declares a Planner Arena type
PROPERTIES = (("status", "ENUM", lambda r: _status(r)),) + tuple(
    (name, kind, lambda r, key=key: r[key]) for name, kind, key in ompl_properties()
)


def _status(row: dict) -> int:
    if not row["ok"]:
        return STATUS_ENUM.index("timeout" if str(row["error"]).startswith("timeout") else "crash")
    return STATUS_ENUM.index(row["status"]) if row["status"] in STATUS_ENUM else 2


def _value(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "nan"
    if isinstance(v, float):
        return repr(v)
    return str(int(v)) if isinstance(v, bool) else str(v)


def write_logs(rows: list[dict], out: Path, version: str | None = None) -> list[Path]:
    """One OMPL benchmark log per (experiment, family); returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    if version is None:
        version = f"arena-planners {metadata.version('arena-planners')}"
    lib, ver = version.split(" ", 1) if " " in version else ("arena-planners", version)
    groups: dict = defaultdict(lambda: defaultdict(list))
    for r in rows:
        groups[(r["experiment"], r["family"])][r["planner"]].append(r)
    paths = []
    for (experiment, family), planners in sorted(groups.items()):
        name = "_".join(f"{experiment}-{Path(str(family)).name}".split())
        limits = {r["time_limit"] for rs in planners.values() for r in rs}
        total = sum((r["time"] or 0.0) for rs in planners.values() for r in rs)
        runs = max(len(rs) for rs in planners.values())
        lines = [
            f"{lib} version {ver}",
            f"Experiment {name}",
            "0 experiment properties",
            f"Running on {platform.node() or 'localhost'}",
            f"Starting at {time.strftime('%Y-%m-%d %H:%M:%S')}",
            "<<<|",
            f"arena-planners planning experiment {experiment!r}, scenario family {family!r}",
            "|>>>",
            "<<<|",
            platform.processor() or platform.machine(),
            "|>>>",
            "0 is the random seed",
            f"{max(limits):g} seconds per run",
            "0 MB per run",
            f"{runs} runs per planner",
            f"{total:g} seconds spent to collect the data",
            "1 enum type",
            "status|" + "|".join(_STATUS_TEXT),
            f"{len(planners)} planners",
        ]
        for planner, rs in sorted(planners.items()):
            params = rs[0]["params"] or {}
            lines.append("_".join(str(planner).split()))  # one word: a log line each
            lines.append(f"{len(params)} common properties")
            lines += [f"{k} = {v}" for k, v in sorted(params.items())]
            lines.append(f"{len(PROPERTIES)} properties for each run")
            lines += [f"{col} {kind}" for col, kind, _ in PROPERTIES]
            lines.append(f"{len(rs)} runs")
            ordered = sorted(rs, key=lambda r: r["seed"])
            for r in ordered:
                lines.append("".join(f"{_value(get(r))}; " for _, _, get in PROPERTIES))
            series = [_progress(r) for r in ordered]
            if any(series):  # an anytime planner: its best cost over time, per run
                lines += ["2 progress properties for each run", "time REAL", "best cost REAL"]
                lines.append(f"{len(ordered)} runs")
                lines += ["".join(f"{t:.6g},{_value(c)},;" for t, c in one) for one in series]
            lines.append(".")
        path = write_atomic(output_path(out, name, ".log"), "\n".join(lines) + "\n", root=out)
        paths.append(path)
    return paths


def _progress(row: dict) -> list:
    """A row's stored progress series, ``[[seconds, cost or None], ...]`` (empty if none)."""
    return row.get("progress") or []


def _checked(rows: list, results) -> list:
    """The rows, each holding what a log needs in the shape this package writes it; an
    edited or damaged one is a :class:`ValueError` naming the file, the row and the field."""
    for r in rows:
        where = f"{results}: planning row {r['trial_id']!r}"
        if not isinstance(r["params"] or {}, dict):
            raise ValueError(f"{where}: params is not a JSON table: {str(r['params'])[:80]!r}")
        series = r.get("progress") or []
        if not (isinstance(series, list) and all(
            isinstance(p, list) and len(p) == 2 and isinstance(p[0], int | float)
            and (p[1] is None or isinstance(p[1], int | float)) for p in series
        )):  # fmt: skip
            raise ValueError(f"{where}: progress is not a list of [seconds, cost] pairs")
        for key in ("seed", "time_limit"):
            if not isinstance(r[key], int | float) or isinstance(r[key], bool):
                raise ValueError(f"{where}: {key} is not a number: {r[key]!r}")
    return rows


def export(results: str | Path, out: str | Path, version: str | None = None) -> Path:
    """Write the logs of ``results`` (a results.sqlite) into ``out`` and build
    ``out/benchmark.db`` with OMPL's ``ompl_benchmark_statistics``; returns the database."""
    store = Store(results)
    rows = _checked(store.rows("planning"), results)
    store.close()
    if not rows:
        raise ValueError(f"{results}: no planning results to export")
    out = Path(out)
    logs = write_logs(rows, out, version)
    db = out / "benchmark.db"
    if db.exists():
        db.unlink()
    cmd = [sys.executable, "-m", "ompl.ompl_benchmark_statistics", *map(str, logs), "-d", str(db)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"ompl_benchmark_statistics failed: {proc.stderr.strip()[-500:]}")
    return db
