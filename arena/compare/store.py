"""Results in SQLite: one row per trial, committed as it arrives, so a crash or Ctrl-C loses
nothing and a re-run skips what is stored."""

from __future__ import annotations

import json
import sqlite3
import time
from importlib import metadata
from pathlib import Path

PLANNING_COLUMNS = {
    "trial_id": "TEXT PRIMARY KEY",
    "experiment": "TEXT",
    "config_hash": "TEXT",
    "family": "TEXT",
    "seed": "INTEGER",
    "planner": "TEXT",
    "planner_name": "TEXT",
    "params": "TEXT",
    "robot_radius": "REAL",
    "time_limit": "REAL",
    "ok": "INTEGER",
    "error": "TEXT",
    "solved": "INTEGER",
    "status": "TEXT",
    "reason": "TEXT",
    "time": "REAL",
    "length": "REAL",
    "optimum": "REAL",
    "feasible": "INTEGER",
    "length_ratio": "REAL",
    "min_clearance": "REAL",
    "turning": "REAL",
    "collision_checks": "INTEGER",
    "cuts_obstacle": "INTEGER",
    "leaves_bounds": "INTEGER",
    "path": "TEXT",
    "obstacles": "TEXT",
    "start_goal": "TEXT",
    "versions": "TEXT",
    "created": "REAL",
    "wall": "REAL",
}
MATCH_COLUMNS = {
    "trial_id": "TEXT PRIMARY KEY",
    "experiment": "TEXT",
    "config_hash": "TEXT",
    "family": "TEXT",
    "seed": "INTEGER",
    "attacker": "TEXT",
    "hider": "TEXT",
    "attacker_spec": "TEXT",
    "hider_spec": "TEXT",
    "noise": "REAL",
    "lighting": "REAL",
    "ok": "INTEGER",
    "error": "TEXT",
    "outcome": "TEXT",
    "winner": "TEXT",
    "time": "REAL",
    "hit": "INTEGER",
    "time_to_hit": "REAL",
    "collisions": "INTEGER",
    "out_of_bounds": "INTEGER",
    "replans": "INTEGER",
    "planner_failures": "INTEGER",
    "fallbacks": "INTEGER",
    "recoveries": "INTEGER",
    "mpc_failures": "INTEGER",
    "ticks": "INTEGER",
    "ms_render": "REAL",
    "ms_vision": "REAL",
    "ms_tactic": "REAL",
    "ms_plan": "REAL",
    "ms_control": "REAL",
    "ms_physics": "REAL",
    "mpc_solves": "INTEGER",
    "mpc_median_ms": "REAL",
    "mpc_p95_ms": "REAL",
    "versions": "TEXT",
    "created": "REAL",
    "wall": "REAL",
}
TABLES = {"planning": PLANNING_COLUMNS, "match": MATCH_COLUMNS}


def versions() -> str:
    """The versions of the packages a result depends on, as JSON."""
    out = {}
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


class Store:
    """The results database of one output folder."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(self.path)
        self.db.execute("PRAGMA journal_mode=WAL")
        for table, columns in TABLES.items():
            cols = ", ".join(f"{k} {v}" for k, v in columns.items())
            self.db.execute(f"CREATE TABLE IF NOT EXISTS {table} ({cols})")
            # a database from an older version lacks the columns added since: add them
            have = {r[1] for r in self.db.execute(f"PRAGMA table_info({table})")}
            for k, v in columns.items():
                if k not in have:
                    self.db.execute(f"ALTER TABLE {table} ADD COLUMN {k} {v}")
        self.db.commit()

    def done(self) -> set[str]:
        """Trial ids already stored."""
        ids: set[str] = set()
        for table in TABLES:
            ids |= {r[0] for r in self.db.execute(f"SELECT trial_id FROM {table}")}
        return ids

    def add(self, kind: str, row: dict) -> None:
        """Store one trial's row and commit it (a duplicate id is ignored)."""
        columns = TABLES[kind]
        row = dict(row)
        row.setdefault("created", time.time())
        keys = [k for k in columns if k in row]
        values = [
            json.dumps(row[k]) if isinstance(row[k], dict | list | tuple) else row[k] for k in keys
        ]
        self.db.execute(
            f"INSERT OR IGNORE INTO {kind} ({', '.join(keys)}) VALUES "
            f"({', '.join('?' * len(keys))})",
            values,
        )
        self.db.commit()

    def rows(self, kind: str) -> list[dict]:
        cur = self.db.execute(f"SELECT * FROM {kind}")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur.fetchall()]

    def close(self) -> None:
        self.db.close()
