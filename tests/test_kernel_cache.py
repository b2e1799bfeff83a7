"""core.kernel_cache: a kernel whose callee in another file changed compiles afresh."""

import os
import subprocess
import sys
from pathlib import Path


def _write(pkg: Path, value: int) -> None:
    pkg.mkdir(exist_ok=True)
    (pkg / "__init__.py").write_text(
        "import sys\n"
        "from arena_planners.core import kernel_cache\n"
        "from kpkg import caller\n"
        "REMOVED = kernel_cache.refresh(sys.modules[__name__])\n"
    )
    (pkg / "callee.py").write_text(
        f"from numba import njit\n\n@njit(cache=True)\ndef g():\n    return {value}\n"
    )
    (pkg / "caller.py").write_text(
        "from numba import njit\nfrom kpkg.callee import g\n\n"
        "@njit(cache=True)\ndef f():\n    return g() + 1\n"
    )


def _run(tmp: Path) -> tuple[int, int]:
    env = {**os.environ, "PYTHONPATH": str(tmp)}
    env.pop("NUMBA_CACHE_DIR", None)
    code = "import kpkg; from kpkg import caller; print(caller.f(), kpkg.REMOVED)"
    out = subprocess.run(
        [sys.executable, "-c", code],
        env=env, capture_output=True, text=True, check=True, cwd=tmp,
    ).stdout.split()  # fmt: skip
    return int(out[0]), int(out[1])


def test_a_changed_callee_in_another_file_is_not_served_from_the_cache(tmp_path):
    pkg = tmp_path / "kpkg"
    _write(pkg, 1)
    assert _run(tmp_path) == (2, 0)  # compiled, cached (nothing to remove yet)
    assert list((pkg / "__pycache__").glob("caller.*.nbi"))  # the cache numba wrote
    assert _run(tmp_path) == (2, 0)  # unchanged sources: the cache stands
    (pkg / "callee.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef g():\n    return 41\n"
    )
    # caller.py is untouched, so numba alone would load f with the old g inlined
    value, removed = _run(tmp_path)
    assert value == 42 and removed >= 2
    assert _run(tmp_path) == (42, 0)
