"""Results in SQLite: one row per trial, committed as it arrives, so a crash or Ctrl-C loses
nothing and a re-run skips what is stored.

A file that is damaged, or is some other program's database, is refused when it is opened
(:class:`StoreError`, naming the file and what to do) and never written to;
:func:`recover` copies every row that can still be read into a fresh database.
"""

from __future__ import annotations

import json
import shutil
import sqlite3
import tempfile
from datetime import UTC, datetime
from pathlib import Path

from arena_planners.arena.compare.rows import ROWS, Row

TABLES = {kind: row.columns() for kind, row in ROWS.items()}
#: a stored row counts as done unless it records a failure (rows from before the ``ok``
#: column have it NULL, and were all finished trials)
_DONE = "coalesce(ok, 1) = 1"


class StoreError(ValueError):
    """A results database that cannot be used: the message names the file and what to do."""


def _full(e: Exception) -> bool:
    """Whether SQLite failed for want of room (a full disk or a size limit), not damage."""
    text = str(e).lower()
    return "full" in text or "disk i/o error" in text


def _full_message(path: Path, e: Exception) -> str:
    from arena_planners.arena.compare.paths import free_space

    free = free_space(path)
    return (
        f"{path}: no room to write the results ({e}; {free} on its disk). The database is "
        "left valid with every row stored so far: free some space and run the same command "
        "again to resume"
    )


class Store:
    """The results database of one output folder."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if self.path.is_dir():
            raise StoreError(f"{self.path}: is a folder, not a results database")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(self.path)
        try:
            self._check()
            self._create()
        except sqlite3.DatabaseError as e:
            self.db.close()
            if _full(e):  # not damage: there is no room to open it
                raise StoreError(_full_message(self.path, e)) from None
            raise StoreError(
                f"{self.path}: not a readable results database ({e}); {_advice(self.path)}"
            ) from None
        except StoreError:
            self.db.close()
            raise

    def _check(self) -> None:
        """Refuse a damaged file, or one that holds some other program's tables."""
        problems = [r[0] for r in self.db.execute("PRAGMA quick_check")]
        if problems != ["ok"]:
            first = " ".join(problems[0].replace("*** in database main ***", "").split())
            raise StoreError(
                f"{self.path}: the database is damaged ({first}); {_advice(self.path)}"
            )
        tables = {
            r[0]
            for r in self.db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
            if not r[0].startswith("sqlite_")
        }
        ours = tables & set(TABLES)
        foreign = tables and not ours
        for table in ours:
            columns = {r[1] for r in self.db.execute(f"PRAGMA table_info({table})")}
            foreign = foreign or "trial_id" not in columns
        if foreign:
            raise StoreError(
                f"{self.path}: not an arena-planners results database (it holds the tables "
                f"{sorted(tables)}); it is left as it is: give another --out"
            )

    def _create(self) -> None:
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
        """Ids of the trials stored as finished (a failed trial is not done: it reruns)."""
        ids: set[str] = set()
        for table in TABLES:
            ids |= {r[0] for r in self.db.execute(f"SELECT trial_id FROM {table} WHERE {_DONE}")}
        return ids

    def failed(self) -> set[str]:
        """Ids of the trials stored as failed (raised, crashed, timed out, worker lost)."""
        ids: set[str] = set()
        for table in TABLES:
            ids |= {r[0] for r in self.db.execute(f"SELECT trial_id FROM {table} WHERE ok = 0")}
        return ids

    def add(self, row: Row) -> None:
        """Store one trial's row and commit it. A stored failure of the same trial is
        replaced; a stored finished row is kept (a duplicate is ignored)."""
        data = row.as_dict()
        if data.get("created") is None:
            data["created"] = datetime.now(UTC).isoformat(timespec="milliseconds")
        self._insert(row.kind, data)

    def _insert(self, kind: str, data: dict) -> None:
        keys = [k for k in TABLES[kind] if k in data]
        values = [
            json.dumps(data[k]) if isinstance(data[k], dict | list | tuple) else data[k]
            for k in keys
        ]
        try:
            with self.db:  # one transaction: the failure goes only if its retry is stored
                self.db.execute(
                    f"DELETE FROM {kind} WHERE trial_id = ? AND ok = 0", [data["trial_id"]]
                )
                self.db.execute(
                    f"INSERT OR IGNORE INTO {kind} ({', '.join(keys)}) VALUES "
                    f"({', '.join('?' * len(keys))})",
                    values,
                )
        except sqlite3.OperationalError as e:
            if _full(e):  # the transaction rolled back: the database stays as it was
                raise StoreError(_full_message(self.path, e)) from None
            raise

    def rows(self, kind: str) -> list[Row]:
        """Every stored row of ``kind`` (``planning`` or ``match``), as row objects
        (:class:`~arena.compare.rows.PlanningRow`, :class:`~arena.compare.rows.MatchRow`)."""
        if kind not in TABLES:
            raise ValueError(f"unknown kind {kind!r}; allowed: {sorted(TABLES)}")
        try:
            cur = self.db.execute(f"SELECT * FROM {kind}")
            names = [d[0] for d in cur.description]
            rows = [dict(zip(names, r, strict=True)) for r in cur.fetchall()]
            return [ROWS[kind].from_stored(r) for r in rows]
        except sqlite3.DatabaseError as e:
            raise StoreError(
                f"{self.path}: cannot read its {kind} rows ({e}); {_advice(self.path)}"
            ) from None

    def close(self) -> None:
        self.db.close()


def _advice(path: Path) -> str:
    return (
        f"it is left as it is: `arena recover {path}` copies every readable row into a new "
        "database; or give another --out"
    )


#: rowids probed past the last one read when a table's largest rowid cannot be read
_PROBE = 1000


class NothingRecovered(StoreError):
    """:func:`recover` found no readable row (and wrote nothing)."""


def recover(src: str | Path, dst: str | Path) -> dict[str, int]:
    """Copy every row of a (damaged) results database ``src`` that can still be read into
    a fresh database ``dst``, row by row so one bad page loses only its own rows; returns
    the rows kept per table. ``src`` is opened read-only and left as it is. When nothing
    can be read, or the copy fails, ``dst`` is not written (nor its folder made)."""
    src, dst = Path(src), Path(dst)
    if not src.is_file():
        raise StoreError(f"{src}: no such file")
    if dst.exists():
        raise StoreError(f"{dst}: already exists; give another --out")
    made = [p for p in reversed(dst.parents) if not p.exists()]  # the folders we create
    partial = dst.with_name(f".{dst.name}.recovering")
    kept = dict.fromkeys(TABLES, 0)
    try:
        out = Store(partial)
        try:
            with tempfile.TemporaryDirectory() as tmp:
                readable = _with_magic(src, Path(tmp) / src.name)
                old = sqlite3.connect(f"file:{readable.resolve()}?mode=ro", uri=True)
                try:
                    for table in TABLES:
                        for data in _readable_rows(old, table):
                            if data.get("trial_id"):
                                out._insert(table, data)
                                kept[table] += 1
                finally:
                    old.close()
        finally:
            out.close()
        if not any(kept.values()):
            raise NothingRecovered(f"nothing in {src} could be read; {dst} was not written")
        partial.replace(dst)
    except BaseException:
        for leftover in (partial, *(partial.with_name(partial.name + x) for x in _SIDECARS)):
            leftover.unlink(missing_ok=True)
        for folder in reversed(made):
            try:
                folder.rmdir()
            except OSError:
                break
        raise
    return kept


#: the files SQLite may keep beside a database
_SIDECARS = ("-journal", "-wal", "-shm")


#: the first 16 bytes of every SQLite database file
_MAGIC = b"SQLite format 3\x00"


def _with_magic(src: Path, spare: Path) -> Path:
    """``src``, or when its first 16 bytes (the format's magic string) are damaged, a copy
    ``spare`` with them restored: the rest of the header and the pages may be intact."""
    with open(src, "rb") as f:
        head = f.read(len(_MAGIC))
    if head == _MAGIC or src.stat().st_size < 100:
        return src
    shutil.copyfile(src, spare)
    with open(spare, "r+b") as f:
        f.write(_MAGIC)
    return spare


def _readable_rows(db: sqlite3.Connection, table: str):
    """Each row of ``table`` that can be read, by rowid."""
    try:
        names = [r[1] for r in db.execute(f"PRAGMA table_info({table})")]
    except sqlite3.DatabaseError:
        return  # its schema is unreadable
    if not names:
        return  # no such table
    try:
        last = db.execute(f"SELECT max(rowid) FROM {table}").fetchone()[0] or 0
    except sqlite3.DatabaseError:
        last = None  # probe until _PROBE rowids in a row are missing (so too past a
        # damaged, huge largest rowid)
    rowid, misses = 0, 0
    while misses < _PROBE and (last is None or rowid < last):
        rowid += 1
        try:
            row = db.execute(f"SELECT * FROM {table} WHERE rowid = ?", [rowid]).fetchone()
        except sqlite3.DatabaseError:
            row = None
        if row is None:
            misses += 1
            continue
        misses = 0
        yield dict(zip(names, row, strict=False))
