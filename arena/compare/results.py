"""Stored results for analysis: find a results database and read its tables as pandas
DataFrames, read-only, whatever it holds (planning trials, matches, both or neither).

The analysis notebook uses this; so can any script::

    from arena_planners.arena.compare.results import find_results, load_results
    planning, matches = load_results(find_results())
"""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

from arena_planners.arena.compare.store import TABLES, StoreError

#: where ``arena compare`` writes by default, and the variable that overrides it
DEFAULT = Path("arena-results") / "results.sqlite"
ENV = "ARENA_RESULTS"


def find_results(path: str | Path | None = None) -> Path:
    """The results database to analyse: ``path``, else ``$ARENA_RESULTS``, else
    ``arena-results/results.sqlite``. A relative path is looked up in the working directory,
    then in ``$PWD`` (the shell's folder: a notebook's kernel runs in the notebook's folder,
    not where Jupyter was started), and nowhere else: a missing database is an error, not
    another folder's."""
    given = Path(path or os.environ.get(ENV) or DEFAULT).expanduser()
    if given.is_absolute():
        folders = [given.parent]
    else:
        folders = [Path.cwd()]
        if os.environ.get("PWD") and Path(os.environ["PWD"]) != folders[0]:
            folders.append(Path(os.environ["PWD"]))
    for folder in folders:
        candidate = folder / given.name if given.is_absolute() else folder / given
        if candidate.is_file():
            return candidate
    where = " or ".join(str(f) for f in folders)
    raise FileNotFoundError(
        f"no results database {str(given)!r} in {where}; run `arena compare` there first, "
        f"or give the path (the notebook's RESULTS, or ${ENV})"
    )


def load_results(path: str | Path):
    """``(planning, matches)``: the two tables as DataFrames, each with every column the
    harness writes (an empty frame where the database has no such rows)."""
    import pandas as pd

    path = Path(path)
    try:
        con = sqlite3.connect(f"file:{path.resolve()}?mode=ro", uri=True)
    except sqlite3.DatabaseError as e:
        raise StoreError(f"{path}: cannot open it ({e})") from None
    try:
        have = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        frames = []
        for table in ("planning", "match"):
            columns = list(TABLES[table])
            frame = (
                pd.read_sql(f"SELECT * FROM {table}", con)
                if table in have
                else pd.DataFrame(columns=columns)
            )
            for column in columns:  # a database from an older version lacks some
                if column not in frame:
                    frame[column] = None
            frames.append(frame)
    except sqlite3.DatabaseError as e:
        raise StoreError(f"{path}: not a readable results database ({e})") from None
    finally:
        con.close()
    return frames[0], frames[1]
