"""Numba's on-disk kernel cache, kept in step with every source it was compiled from.

Numba keys a cached kernel on its own file's time stamp and size only. A kernel that calls
a kernel in another file is compiled with that callee's body inlined, so when only the
callee's file changes (an upgrade, an edit in a checkout), the caller goes on loading its
old machine code: the old callee, silently. :func:`refresh` stores a digest of all of a
package's sources beside its kernels' cache and, when the sources no longer match it,
deletes those cached kernels, so that they compile afresh on first use.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path
from types import ModuleType

#: the file beside a cache that records which sources it was compiled from
STAMP = "kernel-sources.sha256"


def refresh(package: ModuleType) -> int:
    """Delete the cached kernels of ``package`` (an imported package) unless they were
    compiled from the present sources of all its modules; return how many cache files
    were deleted. Cheap when nothing changed: the sources are read and hashed."""
    root = Path(package.__file__).parent
    sources = sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts)
    digest = hashlib.sha256()
    for path in sources:
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    stamp_text = digest.hexdigest()
    stems = {p.stem for p in sources}
    folders = {p.parent / "__pycache__" for p in sources} | _cache_dirs(package.__name__)
    removed = 0
    for folder in sorted(folders):
        stamp = folder / STAMP
        try:
            if stamp.read_text() == stamp_text:
                continue
        except OSError:
            pass
        if not folder.is_dir():
            continue
        for f in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
            if f.name.split(".", 1)[0] in stems:
                try:
                    f.unlink()
                    removed += 1
                except OSError:
                    pass  # (another process got there first, or the folder is read-only)
        try:
            stamp.write_text(stamp_text)
        except OSError:
            pass
    return removed


def _cache_dirs(prefix: str) -> set[Path]:
    """The folders numba caches the loaded kernels of package ``prefix`` in (beside the
    sources, or numba's user-wide cache when they are read-only, or ``NUMBA_CACHE_DIR``)."""
    out = set()
    for name, m in list(sys.modules.items()):
        if name != prefix and not name.startswith(prefix + "."):
            continue
        for obj in list(vars(m).values()):
            path = getattr(getattr(obj, "_cache", None), "_cache_path", None)
            if isinstance(path, str) and getattr(obj, "__module__", None) == name:
                out.add(Path(path))
    return out
