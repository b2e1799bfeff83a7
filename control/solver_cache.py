"""NLP solvers compiled to machine code, kept on disk for every later process.

CasADi's JIT compiles an NLP's functions with the system's C compiler: each solve is faster,
but the compiling takes seconds, and a sweep's every worker process would pay it again.
:func:`compiled_nlpsol` saves the built solver with its machine code embedded under a key
of everything it was built from (the NLP's own expressions, the solver and its options, the
compiler, CasADi's version), and any later process loads it in milliseconds.

The cache lives in ``$ARENA_PLANNERS_SOLVER_CACHE`` if set, else beside this module (in
``__pycache__/solvers``, where numba keeps the package's kernels), else, where that cannot
be written, in the user's cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``, then
``arena-planners/solvers``). A file that does not load is built afresh.
A compiled solver is two things in the cache: the saved solver (``<name>-<solver>-<key>
.casadi``) and the folder holding the library it links to. CasADi writes its generated
files into the working directory: a build happens in the library's folder (its source and
object files deleted afterwards), a load in a temporary folder of the process's own,
removed when it ends, so the user's directory is never touched (the process's working
directory changes for the moment of a build or a load: a thread that relies on it then
would see the other folder).
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import os
import shutil
import tempfile
from pathlib import Path

import casadi as ca

#: the flags the NLP's C code is compiled with: no fused multiply-adds, so that compiled
#: and interpreted evaluations round alike on every machine
FLAGS = ("-O2", "-ffp-contract=off")


def c_compiler() -> str | None:
    """The C compiler to use: ``$CC``, else the first of ``cc``, ``gcc``, ``clang`` on the
    PATH; ``None`` without one."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    return None


def cache_dir() -> Path:
    """Where compiled solvers are kept (see the module's description)."""
    chosen = os.environ.get("ARENA_PLANNERS_SOLVER_CACHE")
    if chosen:
        return Path(chosen)
    beside = Path(__file__).resolve().parent / "__pycache__" / "solvers"
    try:
        beside.mkdir(parents=True, exist_ok=True)
        if os.access(beside, os.W_OK):
            return beside
    except OSError:
        pass
    # the user's own cache (not a shared temporary folder: the files are machine code)
    home = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(home) / "arena-planners" / "solvers"


def solver_key(name: str, solver: str, nlp: dict, opts: dict) -> str:
    """A digest of everything a compiled solver depends on: two builds with the same key
    are the same solver."""
    expressions = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    digest = hashlib.sha256()
    for part in (ca.__version__, name, solver, repr(sorted(opts.items())), c_compiler(), FLAGS):
        digest.update(repr(part).encode() + b"\0")
    digest.update(expressions.serialize().encode())
    return digest.hexdigest()


def compiled_nlpsol(name: str, solver: str, nlp: dict, opts: dict) -> ca.Function:
    """``ca.nlpsol(name, solver, nlp, opts)`` with the NLP's functions compiled to machine
    code: loaded from the cache when it holds this solver, else built and stored there
    (a cache that cannot be written only costs the next process the build)."""
    folder = cache_dir()
    stem = f"{name}-{solver}-{solver_key(name, solver, nlp, opts)[:24]}"
    saved = folder / f"{stem}.casadi"
    if saved.exists():
        try:
            return _in_scratch(lambda: ca.Function.load(str(saved)))
        except RuntimeError:
            pass  # damaged, or its library gone: build it again
    jit = {
        "jit": True,
        "jit_cleanup": False,
        "jit_serialize": "link",  # the saved solver names its library, which stays here
        "compiler": "shell",
        "jit_name": name,
        "jit_options": {
            "compiler": c_compiler(),
            "flags": list(FLAGS),
            "verbose": False,
            "cleanup": False,
        },
    }
    try:
        folder.mkdir(parents=True, exist_ok=True)
        home = tempfile.mkdtemp(prefix=f"{stem}-", dir=folder)  # the library's, for good
    except OSError:
        return _in_scratch(lambda: ca.nlpsol(name, solver, nlp, {**opts, **jit}))
    with contextlib.chdir(home):
        built = ca.nlpsol(name, solver, nlp, {**opts, **jit})
    for leftover in Path(home).iterdir():
        if leftover.suffix != ".so":  # the source and the object file are not needed
            leftover.unlink(missing_ok=True)
    partial = None
    try:
        fd, partial = tempfile.mkstemp(dir=folder, suffix=".partial")
        os.close(fd)
        built.save(partial)
        os.replace(partial, saved)  # whole or not at all, whatever runs beside it
    except (OSError, RuntimeError):
        if partial is not None:
            Path(partial).unlink(missing_ok=True)
    return built


_SCRATCH: list[str] = []  # this process's folder for CasADi's files, made on first use


def _in_scratch(make):
    """``make()`` with this process's scratch folder as the working directory (CasADi
    writes temporary files there), the folder removed when the process ends."""
    if not _SCRATCH:
        folder = tempfile.mkdtemp(prefix="arena-planners-jit-")
        atexit.register(shutil.rmtree, folder, ignore_errors=True)
        _SCRATCH.append(folder)
    with contextlib.chdir(_SCRATCH[0]):
        return make()
