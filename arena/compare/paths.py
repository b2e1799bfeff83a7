"""Files the harness writes: named from results (experiment and family names, which a
database from an older version or another hand may hold unchecked) and kept inside the
output folder whatever those names say."""

from __future__ import annotations

import re
from pathlib import Path

_UNSAFE = re.compile(r"[^A-Za-z0-9 _.+=(),:-]")


def output_path(folder: Path, name: str, suffix: str) -> Path:
    """``folder/<name><suffix>``, with ``name`` reduced to safe characters (no path
    separators, no ``..``, no leading dot), and checked to resolve inside ``folder``."""
    safe = _UNSAFE.sub("_", name).replace("..", "_").lstrip(". ") or "_"
    path = folder / f"{safe}{suffix}"
    if not path.resolve().is_relative_to(folder.resolve()):  # cannot happen: a last guard
        raise ValueError(f"{name!r} would be written outside {folder}")
    return path
