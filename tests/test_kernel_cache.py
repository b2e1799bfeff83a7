"""core.kernel_cache: a kernel whose callee in another file changed compiles afresh."""

import os
import subprocess
import sys
from pathlib import Path

import pytest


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


WARMED = """
import sys

from numba.core import event
from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher

from arena_planners.arena.compare import runner
from arena_planners.arena.match import MatchSpec, Team, play



def kernels(prefix):  # (module name, kernel) for each compiled kernel under prefix
    for name, module in list(sys.modules.items()):
        if name.startswith(prefix):
            for value in vars(module).values():
                if isinstance(value, CPUDispatcher):
                    yield name, value


perception = sys.argv[1]
runner._warm_kernels(vision=perception == "vision")
print(sorted({name for name, k in kernels("arena_planners.vision") if k.signatures}))
# from here on a kernel not in memory compiles (and says so) instead of loading from the
# cache: as in a fresh environment, where the warm-up compiled what it touched
for _, kernel in kernels("arena_planners"):
    kernel._cache = NullCache()
compiled = []


class Compiles(event.Listener):
    def on_start(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__qualname__)

    def on_end(self, ev):
        pass


event.register("numba:compile", Compiles())
for family, seed in (("trap", 2), ("corridor", 3), ("course", 1), ("contested", 5)):
    for hider in ("hide", "hide-report"):
        for refresh in (1.0, 0.0):
            a = Team("attack", "asia", "pi", perception)
            b = Team(hider, "rrtconnect", "pi", perception)
            play(MatchSpec(family, seed, a, b, time_limit=1.0, seed=seed, vision_refresh=refresh))
print(sorted(set(compiled)))
"""


@pytest.mark.slow
@pytest.mark.parametrize("perception", ["vision", "truth"])
def test_the_sweeps_warm_up_leaves_no_kernel_for_a_trial_to_compile(perception):
    """The parent of a sweep's trials has every kernel a match uses in memory before it
    forks them: in a fresh environment a trial that compiled vision's general path itself
    (half a minute) paid for it inside its timeout. After the warm-up numba's cache is
    switched off, so a kernel the warm-up left out compiles, and is counted; a sweep seen by
    the truth alone loads none of vision's. (In a fresh environment the warm-up itself
    compiles for a minute and more: slow.)"""
    out = subprocess.run(
        [sys.executable, "-c", WARMED, perception], capture_output=True, text=True, check=True
    ).stdout.split("\n")
    loaded_vision, compiled = out[0], out[1]
    assert compiled == "[]", f"compiled by the matches, not by the warm-up: {compiled}"
    if perception == "truth":
        assert loaded_vision == "[]", f"vision's kernels, loaded for the truth: {loaded_vision}"
