"""Calls through the planning helper (core.isolation): fresh children and the warm
worker."""

import operator
import os
import signal
import time

import pytest

from arena_planners.core import isolation


def crash():
    os.kill(os.getpid(), signal.SIGKILL)


def sleep(seconds):
    time.sleep(seconds)
    return seconds


def fails():
    raise KeyError("no such thing")


def whoami():
    return os.getpid()


def helper():
    return os.getppid()  # the zygote that forked this call's child


def test_a_call_returns_its_value_from_another_process():
    assert isolation.call(operator.add, (2, 3), 10.0) == 5
    assert isolation.call(whoami, (), 10.0) != os.getpid()
    # every call is a fresh child
    assert isolation.call(whoami, (), 10.0) != isolation.call(whoami, (), 10.0)


def test_an_exception_comes_back_as_itself():
    with pytest.raises(KeyError, match="no such thing"):
        isolation.call(fails, (), 10.0)


def test_a_crash_is_an_error_and_the_helper_survives_it():
    with pytest.raises(isolation.IsolationError, match="crashed"):
        isolation.call(crash, (), 10.0)
    assert isolation.call(operator.mul, (6, 7), 10.0) == 42


def test_an_overrun_is_a_timeout_and_the_next_call_works():
    with pytest.raises(isolation.IsolationError, match="timeout"):
        isolation.call(sleep, (5.0,), 0.3)
    assert isolation.call(sleep, (0.0,), 10.0) == 0.0


def test_a_forked_child_adopts_its_threads_helper():
    zygote = isolation.call(helper, (), 10.0)
    assert isolation.call(helper, (), 10.0) == zygote  # one helper, reused
    pid = os.fork()
    if pid == 0:  # pragma: no cover - runs in the child
        isolation.adopt()
        ok = isolation.call(helper, (), 10.0) == zygote  # the same one, not a new one
        os._exit(0 if ok else 1)
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
    assert isolation.call(helper, (), 10.0) == zygote  # and the parent's still works


def count_calls():
    global CALLS
    CALLS = globals().get("CALLS", 0) + 1
    return os.getpid(), CALLS


def test_warm_calls_run_in_one_helper_that_keeps_its_state():
    pid, n = isolation.call(count_calls, (), 10.0, fresh=False)
    assert pid != os.getpid()
    assert isolation.call(count_calls, (), 10.0, fresh=False) == (pid, n + 1)
    # a fresh call forks from the helper: it sees the helper's state, and leaves it as it was
    child, m = isolation.call(count_calls, (), 10.0, fresh=True)
    assert child != pid and m == n + 2
    assert isolation.call(count_calls, (), 10.0, fresh=False) == (pid, n + 2)


def test_a_warm_crash_or_overrun_is_an_error_and_a_new_helper_answers_next():
    pid, _ = isolation.call(count_calls, (), 10.0, fresh=False)
    with pytest.raises(isolation.IsolationError, match=r"crashed \(signal 9\)"):
        isolation.call(crash, (), 10.0, fresh=False)
    after_crash, n = isolation.call(count_calls, (), 10.0, fresh=False)
    assert after_crash != pid and n == 1  # a new helper, with nothing left from the old one
    with pytest.raises(isolation.IsolationError, match="timeout"):
        isolation.call(sleep, (5.0,), 0.3, fresh=False)
    assert isolation.call(count_calls, (), 10.0, fresh=False)[0] not in (pid, after_crash)
    with pytest.raises(KeyError, match="no such thing"):
        isolation.call(fails, (), 10.0, fresh=False)


def test_the_fallback_fork_gives_the_same_answers(monkeypatch):
    monkeypatch.setattr(isolation, "_helper", lambda preload: None)
    assert isolation.call(operator.add, (2, 3), 10.0) == 5
    with pytest.raises(KeyError):
        isolation.call(fails, (), 10.0)
    with pytest.raises(isolation.IsolationError, match="crashed"):
        isolation.call(crash, (), 10.0)
    with pytest.raises(isolation.IsolationError, match="timeout"):
        isolation.call(sleep, (5.0,), 0.3)


def test_a_child_forked_while_another_thread_holds_the_lock_can_adopt():
    # a trial's child forked by one worker thread while another held the zygotes' lock
    # (discarding after a timeout) used to wait for that lock for ever
    from tests.forking import child_runs_while_lock_held

    def adopts() -> bool:
        isolation.adopt()
        return True

    assert child_runs_while_lock_held(isolation._helpers_guard, adopts, 10.0)


def test_stopping_kills_the_running_children_and_forks_no_more():
    """After a first Ctrl-C a sweep stops its trials: one forked just after the signal
    never got it, and its thread would hold the process's exit up to the trial's timeout.
    ``stop_children`` kills the running children; ``fork_call`` then forks none, until
    ``allow_children``."""
    import threading

    lock = threading.Lock()
    answers = []
    runner = threading.Thread(
        target=lambda: answers.append(isolation.fork_call(sleep, (60,), 120, lock=lock))
    )
    runner.start()
    deadline = time.monotonic() + 10
    while not isolation._LIVE and time.monotonic() < deadline:
        time.sleep(0.01)
    child = next(iter(isolation._LIVE))
    try:
        assert isolation.stop_children(lock) == 1
        runner.join(10)
        assert not runner.is_alive()  # not the 60 s its child would have slept
        assert answers[0][0] == "error" and "crashed" in answers[0][1]
        assert isolation.fork_call(whoami, (), 10, lock=lock) == (
            "error",
            "interrupted before it started",
        )
        assert not isolation._LIVE
    finally:
        isolation.allow_children()
        try:
            os.kill(child, signal.SIGKILL)
        except ProcessLookupError:
            pass
    tag, pid = isolation.fork_call(whoami, (), 10, lock=lock)
    assert tag == "ok" and pid != os.getpid()  # forking again
