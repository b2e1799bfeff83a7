"""A child forked while another thread of the parent holds a lock (test helper)."""

import os
import threading
import time
from collections.abc import Callable


def child_runs_while_lock_held(guard, in_child: Callable[[], bool], seconds: float) -> bool:
    """Whether a child forked while another thread holds ``guard.lock`` (a
    :class:`core.isolation.ForkSafeLock`) runs ``in_child`` to a true answer within
    ``seconds``; a child still waiting then is killed (and the answer is ``False``)."""
    held, release = threading.Event(), threading.Event()

    def holder():
        with guard.lock:
            held.set()
            release.wait()

    t = threading.Thread(target=holder)
    t.start()
    held.wait()
    try:
        pid = os.fork()
        if pid == 0:  # pragma: no cover - runs in the child
            ok = False
            try:
                ok = bool(in_child())
            finally:
                os._exit(0 if ok else 1)
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
            time.sleep(0.02)
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        return False
    finally:
        release.set()
        t.join()
