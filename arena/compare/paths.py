"""Files the harness writes: named from results (experiment and family names, which a
database from an older version or another hand may hold unchecked), kept inside the output
folder whatever those names say, never written through a symbolic link, and written whole
or not at all (a temporary file in the same folder, renamed into place)."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

_UNSAFE = re.compile(r"[^A-Za-z0-9 _.+=(),:-]")


class OutputError(OSError):
    """A file the harness cannot, or will not, write: it names the file and why."""


def output_path(folder: Path, name: str, suffix: str) -> Path:
    """``folder/<name><suffix>``, with ``name`` reduced to safe characters (no path
    separators, no ``..``, no leading dot), and checked to resolve inside ``folder``."""
    safe = _UNSAFE.sub("_", name).replace("..", "_").lstrip(". ") or "_"
    path = folder / f"{safe}{suffix}"
    if not path.resolve().is_relative_to(folder.resolve()):  # cannot happen: a last guard
        raise ValueError(f"{name!r} would be written outside {folder}")
    return path


def refuse_links(root: Path, path: Path) -> None:
    """Refuse (:class:`OutputError`) when ``path``, or a folder between ``root`` (the
    output folder the user named, itself allowed to be a link) and it, is a symbolic link:
    writing through it would write outside the output folder."""
    root, path = Path(root), Path(path)
    try:
        parts = path.relative_to(root).parts
    except ValueError:
        parts = (path.name,)
        root = path.parent
    here = root
    for part in parts:
        here = here / part
        if here.is_symlink():
            raise OutputError(
                f"{here} is a symbolic link (to {os.readlink(here)}): refusing to write "
                f"through it, out of {root}; remove it or choose another output folder"
            )


def write_atomic(path: Path, data: bytes | str, root: Path | None = None) -> Path:
    """Write ``data`` to ``path`` whole: into a temporary file beside it, flushed to disk,
    then renamed over it, so a reader sees the old file or the new one, never a part. A
    write that fails (a full disk) leaves the old file as it was and says how much room
    there is."""
    path = Path(path)
    refuse_links(Path(root) if root is not None else path.parent, path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    raw = data.encode("utf-8") if isinstance(data, str) else data
    try:
        with open(tmp, "wb") as f:
            f.write(raw)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise OutputError(
            f"{path}: cannot write it ({e.strerror or e}; {free_space(path)} on its disk)"
        ) from None
    return path


def free_space(path: Path) -> str:
    """``"N MB free"`` on the disk that holds ``path``, or ``"free space unknown"``."""
    try:
        return f"{shutil.disk_usage(Path(path).parent).free / 1e6:.1f} MB free"
    except OSError:
        return "free space unknown"
