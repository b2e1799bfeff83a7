"""Run a function in another process: crash-proof planning for OMPL.

A crash inside OMPL would take the caller down, so OMPL plans can run in a helper process:
a small interpreter that imported only what planning needs, started once per calling
thread and reused. A call sends the function and its arguments to it over a pipe and waits
for the answer. Two ways to answer:

- ``fresh=False`` (a *warm worker*): the helper runs the function itself, so a call costs
  only pickling and the pipes; a crash or an overrun kills the helper, and the next call
  starts a new one (a new interpreter: slow).
- ``fresh=True`` (a *zygote*): the helper forks a child that runs the function and writes
  the result straight back, so every call starts from the same process state (at the cost
  of a fork, and of the child's first touch of every page it uses).

:func:`call` runs a function through the helper. Where it cannot run (no ``fork``, no
interpreter to start), it falls back to :func:`fork_call`, which forks the caller itself:
the way to isolate work that needs all the caller has loaded (the harness's trials).
"""

from __future__ import annotations

import atexit
import contextlib
import faulthandler
import gc
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import weakref
from collections.abc import Callable
from typing import Any

_HEADER = struct.Struct("<QQ")  # request id, payload length


#: in a helper process: what a warm call asked to keep until its answer has been sent
_kept: list | None = None


def keep_until_answered(*objects: Any) -> None:
    """In a helper, keep ``objects`` alive until this call's answer has gone back: their
    teardown (an OMPL planner's tree, say) then costs the caller no time. Elsewhere, it
    does nothing."""
    if _kept is not None:
        _kept.extend(objects)


class IsolationError(RuntimeError):
    """The child crashed, overran its time, or sent nothing back."""


def call(
    fn: Callable,
    args: tuple,
    timeout: float,
    preload: tuple[str, ...] = (),
    fresh: bool = True,
) -> Any:
    """``fn(*args)`` in another process, within ``timeout`` seconds of wall time.

    ``fn`` and ``args`` must be picklable (``fn`` a module-level function); ``preload``
    names modules the helper imports once, so that calls do not. ``fresh`` runs it in a
    child forked for this call alone; otherwise the warm helper runs it. An exception in
    ``fn`` is raised again here; a crash or an overrun raises :class:`IsolationError`.
    """
    try:
        helper = _helper(preload)
    except OSError:
        helper = None
    if helper is None:
        tag, value = fork_call(fn, args, timeout)
    else:
        tag, value = helper.call(fn, args, timeout, fresh)
    if tag == "ok":
        return value
    if tag == "raised":
        raise value
    raise IsolationError(value)


# --- the helper ---------------------------------------------------------------------------


class _Helper:
    """The caller's side of one helper process (a warm worker, or a zygote that forks a
    child per call)."""

    def __init__(self, preload: tuple[str, ...]):
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-c",
                "import sys; from arena_planners.core.isolation import serve; serve()",
            ]
            + list(preload),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            start_new_session=True,  # its own process group: a timeout kills it whole
        )
        self.pid = os.getpid()
        self.adopted = False
        self.preload = preload
        self.next_id = 0

    def alive(self) -> bool:
        if self.pid != os.getpid():
            return False
        if not self.adopted:
            return self.proc.poll() is None
        try:  # not our child: it can only be asked whether it exists
            os.kill(self.proc.pid, 0)
            return True
        except OSError:
            return False

    def call(self, fn: Callable, args: tuple, timeout: float, fresh: bool) -> tuple[str, Any]:
        payload = pickle.dumps((fn, args, fresh))
        # ids carry the caller's pid: answers meant for an adopting child that died are
        # never taken for this process's own
        self.next_id += 1
        rid = (os.getpid() << 32) | (self.next_id & 0xFFFFFFFF)
        try:
            self.proc.stdin.write(_HEADER.pack(rid, len(payload)) + payload)
            self.proc.stdin.flush()
            return self._answer(rid, time.monotonic() + timeout, timeout)
        except EOFError:  # it died while running the function itself
            code = self.close()
            why = f"crashed (signal {-code})" if code is not None and code < 0 else None
            return "error", why or "the planning process exited without a result"
        except (BrokenPipeError, OSError, pickle.UnpicklingError) as e:
            self.close()
            return "error", f"the planning process failed: {type(e).__name__}: {e}"

    def _answer(self, rid: int, deadline: float, timeout: float) -> tuple[str, Any]:
        fd = self.proc.stdout.fileno()
        while True:
            head = self._read(fd, _HEADER.size, deadline)
            if head is None:
                self.close()
                return "error", f"timeout: no result within {timeout:g} s"
            got, size = _HEADER.unpack(head)
            body = self._read(fd, size, deadline)
            if body is None:
                self.close()
                return "error", f"timeout: no result within {timeout:g} s"
            if got == rid:
                return pickle.loads(body)
            # an answer to an earlier call, abandoned: skip it

    @staticmethod
    def _read(fd: int, n: int, deadline: float) -> bytes | None:
        chunks, left = [], n
        while left:
            wait = deadline - time.monotonic()
            if wait <= 0 or not select.select([fd], [], [], wait)[0]:
                return None
            chunk = os.read(fd, left)
            if not chunk:
                raise EOFError("the helper exited")
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)

    def close(self) -> int | None:
        """Kill the helper and its children; its exit code (negative: the signal that ended
        it first), if this process could learn it."""
        code = None
        if not self.adopted:
            with contextlib.suppress(subprocess.TimeoutExpired, ChildProcessError):
                code = self.proc.wait(timeout=0.05)  # a crash: it is already gone
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired, ChildProcessError):
            self.proc.wait(timeout=5)
        for f in (self.proc.stdin, self.proc.stdout):
            with contextlib.suppress(OSError):
                f.close()
        return code


class ForkSafeLock:
    """A lock, as ``lock``, that a forked child gets afresh: one that another thread of
    the parent held at the fork would stay held in the child for ever (the child has no
    such thread to release it). Use it as ``with guard.lock: ...``."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        if hasattr(os, "register_at_fork"):
            me = weakref.ref(self)
            os.register_at_fork(after_in_child=lambda: _renew(me))


def _renew(ref: weakref.ref) -> None:
    guard = ref()
    if guard is not None:
        guard.lock = threading.Lock()


#: one helper per (process, thread, preload): a thread has its own, used by it alone
_helpers: dict[tuple[int, int, tuple[str, ...]], _Helper] = {}
_helpers_guard = ForkSafeLock()


def _helper(preload: tuple[str, ...]) -> _Helper | None:
    if not hasattr(os, "fork"):
        return None
    key = (os.getpid(), threading.get_ident(), tuple(preload))
    with _helpers_guard.lock:
        z = _helpers.get(key)
    if z is None or not z.alive():
        z = _Helper(tuple(preload))
        with _helpers_guard.lock:
            _helpers[key] = z
    return z


def warm(preload: tuple[str, ...] = ()) -> None:
    """Start this thread's helper now (it takes a few tenths of a second), not on the
    first :func:`call`."""
    try:
        _helper(tuple(preload))
    except OSError:
        pass


def adopt() -> None:
    """In a child just forked (by one thread of a process that waits for it): take over
    that thread's helpers, so that the child's calls need not start their own."""
    me, tid = os.getpid(), threading.get_ident()
    with _helpers_guard.lock:
        mine = {k: z for k, z in _helpers.items() if k[1] == tid and k[0] != me}
        _helpers.clear()
        for (_, _, preload), z in mine.items():
            z.pid, z.adopted = me, True
            _helpers[(me, tid, preload)] = z


def discard() -> None:
    """Close this thread's helpers (after killing a child that had adopted them: its
    pipes may hold half an answer)."""
    me, tid = os.getpid(), threading.get_ident()
    with _helpers_guard.lock:
        gone = [k for k in _helpers if k[0] == me and k[1] == tid]
        zs = [_helpers.pop(k) for k in gone]
    for z in zs:
        z.close()


@atexit.register
def _close_all() -> None:
    for z in list(_helpers.values()):
        if z.pid == os.getpid():
            z.close()
    _helpers.clear()


def serve() -> None:
    """The helper's loop: read a request; answer it itself (a warm call) or fork a child to
    answer it (a fresh one). Children are reaped as they end (not waited for: a big child
    takes a while to tear down), and answered for if they died without answering."""
    import gc
    import importlib

    global _kept
    _kept = []
    for module in sys.argv[1:]:
        importlib.import_module(module)
    gc.freeze()  # children then touch fewer pages
    inp, out = sys.stdin.fileno(), sys.stdout.fileno()
    pending: dict[int, int] = {}  # child pid -> request id
    while True:
        ready = select.select([inp], [], [], 0.01 if pending else None)[0]
        while pending:
            pid, status = os.waitpid(-1, os.WNOHANG)
            if pid == 0:
                break
            rid = pending.pop(pid, None)
            if rid is not None and not (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0):
                sig = os.WTERMSIG(status) if os.WIFSIGNALED(status) else None
                why = f"crashed (signal {sig})" if sig else "exited without a result"
                _write(out, rid, pickle.dumps(("error", why)))
        if not ready:
            continue
        head = _read_exactly(inp, _HEADER.size)
        payload = None if head is None else _read_exactly(inp, _HEADER.unpack(head)[1])
        if payload is None:
            # the caller has gone: leave at once (an interpreter teardown with frozen
            # objects only makes nanobind report OMPL's types as leaked)
            os._exit(0)
        rid = _HEADER.unpack(head)[0]
        try:
            fn, args, fresh = pickle.loads(payload)
        except BaseException as e:  # noqa: BLE001 - any error goes back to the caller
            _write(out, rid, pickle.dumps(("error", f"{type(e).__name__}: {e}")))
            continue
        if not fresh:
            _write(out, rid, _answer(fn, args))
            del fn, args
            _kept.clear()
            continue
        pid = os.fork()
        if pid == 0:
            gc.disable()
            _write(out, rid, _answer(fn, args))
            os._exit(0)
        pending[pid] = rid


def _read_exactly(fd: int, n: int) -> bytes | None:
    chunks = []
    while n:
        chunk = os.read(fd, n)
        if not chunk:
            return None
        chunks.append(chunk)
        n -= len(chunk)
    return b"".join(chunks)


def _answer(fn: Callable, args: tuple) -> bytes:
    """``fn(*args)``'s answer, pickled: what it returned, or what it raised."""
    try:
        return pickle.dumps(("ok", fn(*args)))
    except BaseException as e:  # noqa: BLE001 - any error goes back to the caller
        try:
            return pickle.dumps(("raised", e))
        except Exception:  # noqa: BLE001 - an unpicklable exception: its text
            return pickle.dumps(("error", f"{type(e).__name__}: {e}"))


def _write(fd: int, rid: int, data: bytes) -> None:
    view = memoryview(_HEADER.pack(rid, len(data)) + data)
    while view:
        view = view[os.write(fd, view) :]


# --- forking the caller ------------------------------------------------------------------


def die_with_parent(parent: int) -> None:
    """In a child just forked from ``parent``: have the kernel kill it when the thread that
    forked it ends, whatever ends it (SIGTERM, SIGKILL, a crash), so that no trial outlives
    the sweep that started it (Linux's parent-death signal; elsewhere nothing). A parent
    already gone by now ends the child at once."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: no such call
        return
    if os.getppid() != parent:
        os._exit(1)


def interrupt_once() -> None:
    """From now on, Ctrl-C raises ``KeyboardInterrupt`` once and, in the same instant,
    makes the next one end the process at once (no window in which a second press lands
    in cleanup code and prints a traceback). Main thread only; elsewhere nothing."""
    if threading.current_thread() is not threading.main_thread():
        return

    def first(signum, frame):
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, first)


def quit_on_next_interrupt() -> None:
    """After a first Ctrl-C: a second one ends the process at once, with no traceback (its
    forked children die with it, :func:`die_with_parent`)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_DFL)


#: prctl's option number for the parent-death signal (linux/prctl.h)
_PR_SET_PDEATHSIG = 1

#: set once the process is stopping (a first Ctrl-C): :func:`fork_call` forks no more
_STOPPING = threading.Event()
#: the children :func:`fork_call` has running, by pid
_LIVE: set[int] = set()


def stop_children(lock: threading.Lock | None = None) -> int:
    """After a first Ctrl-C: no :func:`fork_call` forks from now on, and the children
    running are killed (a child forked just after the signal never received it, and the
    thread waiting for it would hold the process's exit up until its timeout). ``lock``:
    the one the callers fork under, held while killing so that no fork is half-way.
    Returns how many were killed."""
    _STOPPING.set()
    with lock if lock is not None else contextlib.nullcontext():
        live = list(_LIVE)
        for pid in live:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    return len(live)


def allow_children() -> None:
    """Let :func:`fork_call` fork again after :func:`stop_children` (a new sweep in the
    same process: a notebook's cell run again after Ctrl-C)."""
    _STOPPING.clear()


def fork_call(
    fn: Callable,
    args: tuple,
    timeout: float,
    *,
    lock: threading.Lock | None = None,
    where_stuck: bool = False,
) -> tuple[str, Any]:
    """``fn(*args)`` in a child forked from this very process (which has loaded everything
    ``fn`` needs), within ``timeout`` s of wall time: ``("ok", value)``, ``("raised",
    exception)`` or ``("error", why)`` for a crash or an overrun.

    ``lock`` is held while forking, so that a caller can keep other threads from holding
    the import or compiler locks at that instant (a child would wait for them for ever).
    With ``where_stuck`` an overrun's reason ends with the innermost frames the child was
    in shortly before its deadline. The child takes over this thread's helpers
    (:func:`adopt`), so its own OMPL plans need not start one; after an overrun they are
    closed, as the killed child may have left half an answer in their pipes.
    """
    guard = lock if lock is not None else contextlib.nullcontext()
    stacks = tempfile.TemporaryFile() if where_stuck else None
    read_fd, write_fd = os.pipe()
    parent = os.getpid()
    with guard:
        if _STOPPING.is_set():  # (checked where stop_children kills: none slips between)
            os.close(read_fd)
            os.close(write_fd)
            return "error", "interrupted before it started"
        pid = os.fork()
        if pid:
            _LIVE.add(pid)
    if pid == 0:
        die_with_parent(parent)
        # garbage inherited from other threads: its finalizers may want locks that no
        # thread in this process holds, so the child collects only what it makes itself
        gc.freeze()
        os.close(read_fd)
        if stacks is not None:
            faulthandler.dump_traceback_later(max(0.9 * timeout, timeout - 1.0), file=stacks)
        adopt()
        try:
            _write(write_fd, 0, _answer(fn, args))
        finally:
            os._exit(0)
    os.close(write_fd)
    deadline = time.monotonic() + timeout
    try:
        # framed, not read to end-of-file: a sibling forked meanwhile by another thread
        # may hold this pipe's write end too
        head = _Helper._read(read_fd, _HEADER.size, deadline)
        body = None if head is None else _Helper._read(read_fd, _HEADER.unpack(head)[1], deadline)
    except EOFError:
        head = body = b""
    finally:
        os.close(read_fd)
    try:
        if body is None:
            _kill(pid)
            with guard:  # not while another thread forks: its child would copy the lock held
                discard()
            return "error", f"timeout: no result within {timeout:g} s{_stuck_at(stacks)}"
        _, status = os.waitpid(pid, 0)
        if not body:
            sig = os.WTERMSIG(status) if os.WIFSIGNALED(status) else None
            return "error", f"crashed (signal {sig})" if sig else "exited without a result"
        return pickle.loads(body)
    finally:
        _LIVE.discard(pid)
        if stacks is not None:
            stacks.close()


def _stuck_at(stacks) -> str:
    """The innermost frames of an overrunning child's main thread, as ``faulthandler``
    wrote them shortly before its deadline ("" if it did not get to)."""
    if stacks is None:
        return ""
    stacks.seek(0)
    lines = stacks.read().decode(errors="replace").splitlines()
    frames = [ln.strip() for ln in lines if ln.strip().startswith("File ")]
    return "; stuck at: " + " <- ".join(frames[:4]) if frames else ""


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass
