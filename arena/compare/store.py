"""Results in SQLite: one row per trial, committed as it arrives, so a crash or Ctrl-C loses
nothing and a re-run skips what is stored."""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

from arena.compare.rows import ROWS, Row

TABLES = {kind: row.columns() for kind, row in ROWS.items()}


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

    def add(self, row: Row) -> None:
        """Store one trial's row and commit it (a duplicate id is ignored)."""
        kind = row.kind
        columns = TABLES[kind]
        row = row.as_dict()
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
        """Every stored row of ``kind`` (``planning`` or ``match``), as plain dicts."""
        cur = self.db.execute(f"SELECT * FROM {kind}")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur.fetchall()]

    def close(self) -> None:
        self.db.close()
