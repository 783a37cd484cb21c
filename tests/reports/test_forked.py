"""One call in a forked process: its value, its exception, a death and a stop come back
as such, and the process is reaped."""

import gc
import os
import signal
import time

import pytest

from hid.reports.forked import Forked, ForkedError, can_fork

pytestmark = pytest.mark.skipif(not can_fork(), reason="no fork on this platform")


def _gone(pid: int) -> bool:
    """Whether the child ``pid`` was reaped already (a zombie would be reaped here)."""
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


def test_the_value_comes_back_large_or_small_and_the_child_is_reaped():
    big = bytes(range(256)) * 40_000          # 10 MB: many pipe buffers
    job = Forked(lambda n: (os.getpid(), big[:n]), len(big))
    pid = job.pid
    child, data = job.result()
    assert child == pid != os.getpid() and data == big
    assert _gone(pid)


def test_the_exception_is_raised_here():
    def fails():
        raise ValueError("bad value 7")

    with pytest.raises(ValueError, match="bad value 7"):
        Forked(fails).result()


def test_a_death_without_an_answer_is_a_forked_error():
    with pytest.raises(ForkedError, match="without an answer"):
        Forked(os._exit, 3).result()


def test_an_answer_that_does_not_pickle_is_a_forked_error():
    with pytest.raises(ForkedError, match="does not pickle"):
        Forked(lambda: (lambda: 1)).result()


def test_close_stops_a_running_child_and_reaps_it():
    job = Forked(time.sleep, 60)
    pid = job.pid
    t0 = time.perf_counter()
    job.close()
    assert time.perf_counter() - t0 < 5 and _gone(pid)
    with pytest.raises(ForkedError, match="stopped"):
        job.result()


def test_the_child_ignores_sigint_and_starts_with_the_parents_objects_frozen():
    assert gc.get_freeze_count() == 0
    inherited = len(gc.get_objects())
    handler, frozen = Forked(lambda: (signal.getsignal(signal.SIGINT),
                                      gc.get_freeze_count())).result()
    assert handler == signal.SIG_IGN
    assert frozen > 0.5 * inherited and gc.get_freeze_count() == 0
