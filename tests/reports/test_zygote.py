"""The warm process that forks the demo's section workers: a job's answer, its exception
and a worker's death come back as such; the zygote warms up before its first job, takes
no more jobs than its slots, and close() ends it and its workers."""

import os
import signal
import time

import pytest

from hid.reports.forked import ForkedError
from hid.reports.zygote import Zygote, can_fork

pytestmark = pytest.mark.skipif(not can_fork(), reason="no fork on this platform")


def _warm():
    os.environ["HID_TEST_WARMED"] = str(os.getpid())


def _where(big):
    """(the worker's pid, its parent's pid, what warm() left, the argument back)"""
    return os.getpid(), os.getppid(), os.environ.get("HID_TEST_WARMED"), big


def _fails():
    raise ValueError("bad value 7")


def _sleep():
    time.sleep(60)


def _running(pid: int) -> bool:
    """Whether our child ``pid`` still runs (not exited, not a zombie)."""
    try:
        return os.waitpid(pid, os.WNOHANG) == (0, 0)
    except ChildProcessError:
        return False


def test_a_job_runs_in_a_worker_of_the_warm_zygote_and_its_answer_comes_back():
    z = Zygote(_warm, slots=2)
    try:
        big = bytes(range(256)) * 40_000       # 10 MB each way
        pid, ppid, warmed, back = z.submit(_where, big).result()
        assert ppid == z.pid and warmed == str(z.pid) and back == big
        assert pid not in (os.getpid(), z.pid)
        assert "HID_TEST_WARMED" not in os.environ        # warmed there, not here
    finally:
        z.close()


def test_exceptions_deaths_and_the_slots():
    z = Zygote(_warm, slots=3)
    try:
        with pytest.raises(ValueError, match="bad value 7"):
            z.submit(_fails).result()
        with pytest.raises(ForkedError, match="without an answer"):
            z.submit(os._exit, 3).result()
        assert z.submit(lambda: 1) is None           # does not pickle: the caller's job
        assert z.submit(_where, b"") is not None
        assert z.submit(_where, b"") is None          # no slot left
    finally:
        z.close()


def test_close_ends_the_zygote_and_a_running_worker_and_leaves_no_job_file():
    z = Zygote(_warm, slots=2)
    job = z.submit(_sleep)
    time.sleep(0.5)                                   # the worker is sleeping
    os.kill(z.pid, signal.SIGSTOP)         # the next job stays untaken (close() goes on)
    z.submit(_where, b"")
    files = list(z.paths)
    zpid = z.pid
    t0 = time.perf_counter()
    z.close()
    assert time.perf_counter() - t0 < 5 and not _running(zpid)
    assert len(files) == 2 and not any(os.path.exists(f) for f in files)
    with pytest.raises(ForkedError):
        job.result()


def test_the_zygote_ignores_sigint_in_a_group_of_its_own():
    z = Zygote(_warm, slots=1)
    try:
        pid, _, _, _ = z.submit(_where, b"").result()
        assert os.getpgid(z.pid) == z.pid != os.getpgid(0)
        os.kill(z.pid, signal.SIGINT)
        time.sleep(0.2)
        assert _running(z.pid)
    finally:
        z.close()
