"""A warm process that forks the workers of a caller still computing.

The demo's report sections are built and drawn by forked processes while the next steps
compute (:mod:`hid.reports.section_worker`). Forked from the demo itself, each worker
needed matplotlib and the section builders imported first, and the demo imported them
just after the fit, on its own critical path, with the second core idle during the
fit. :class:`Zygote` forks once at the start: the zygote imports what the workers need
(``warm``) while the caller reads and fits, then forks one worker per job from its warm
state. A job's arguments are pickled to a file (megabytes of results: written at once,
the caller never waits for the zygote) and its answer comes back through a pipe of its
own, as from :class:`hid.reports.forked.Forked`.

The zygote and its workers form a process group of their own, which :meth:`Zygote.close`
ends. They ignore SIGINT (the caller decides, and stops them); a zygote whose caller died
finds its job pipe closed and leaves.
"""

from __future__ import annotations

import gc
import os
import pickle
import signal
import tempfile
import time
from collections.abc import Callable
from typing import Any

from hid.reports.forked import ForkedError, _child, can_fork


class ZygoteJob:
    """One job of a :class:`Zygote`: :meth:`result` waits for its answer."""

    def __init__(self, fd: int) -> None:
        self.fd: int | None = fd

    def result(self) -> Any:
        """The job's return value; its exception raised here; :class:`ForkedError` if
        the worker died without an answer or the job was stopped."""
        if self.fd is None:
            raise ForkedError("the job was stopped")
        chunks = []
        try:
            while chunk := os.read(self.fd, 1 << 20):
                chunks.append(chunk)
        finally:
            self.close()
        try:
            ok, value = pickle.loads(b"".join(chunks))
        except Exception as exc:   # noqa: BLE001 - killed, crashed: nothing sent
            raise ForkedError("the worker ended without an answer") from exc
        if not ok:
            raise value
        return value

    def close(self) -> None:
        """Stop waiting for the answer (the zygote's :meth:`Zygote.close` ends the
        worker)."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


class Zygote:
    """A process forked now that runs ``warm()`` and then forks a worker per job.

    ``slots``: how many jobs it takes (a pipe each, made now); ``nice``: the workers'
    niceness added to the caller's."""

    def __init__(self, warm: Callable[[], None], slots: int, nice: int = 0) -> None:
        pipes = [os.pipe() for _ in range(slots)]
        jobs_r, jobs_w = os.pipe()
        gc.freeze()
        try:
            pid = os.fork()
        except BaseException:
            gc.unfreeze()
            for fd in (jobs_r, jobs_w, *(fd for p in pipes for fd in p)):
                os.close(fd)
            raise
        if pid == 0:   # the zygote: it never returns from here
            os.close(jobs_w)
            for r, _ in pipes:
                os.close(r)
            _serve(jobs_r, [w for _, w in pipes], warm, nice)
        gc.unfreeze()
        try:
            os.setpgid(pid, pid)       # as the zygote does: no race with close()
        except OSError:
            pass
        os.close(jobs_r)
        for _, w in pipes:
            os.close(w)
        self.pid: int | None = pid
        self.jobs: int | None = jobs_w
        self.free = [r for r, _ in pipes]
        self.paths: list[str] = []     # job files (a worker removes its own once read)

    def submit(self, fn: Callable[..., Any], *args: Any) -> ZygoteJob | None:
        """``fn(*args)`` in a worker of the zygote (``fn`` importable by name, the
        arguments picklable); None when no slot is left or the arguments do not
        pickle (then the caller does it another way)."""
        if not self.free or self.jobs is None:
            return None
        try:
            data = pickle.dumps((fn, args), protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:   # noqa: BLE001 - the caller does it another way
            return None
        slot = len(self.free) - 1
        fd, path = tempfile.mkstemp(prefix="hid-job-", dir=_tmp_dir())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        self.paths.append(path)
        try:
            os.write(self.jobs, f"{slot} {path}\n".encode())
        except OSError:     # the zygote is gone
            os.unlink(path)
            return None
        return ZygoteJob(self.free.pop())

    def close(self) -> None:
        """End the zygote and its workers (and reap the zygote): it leaves by itself
        when its workers are done (:data:`GRACE_S`), else it and they are stopped."""
        if self.jobs is not None:
            os.close(self.jobs)
            self.jobs = None
        for fd in self.free:
            os.close(fd)
        self.free = []
        if self.pid is not None and not _exited(self.pid, GRACE_S):
            for sig in (signal.SIGTERM, signal.SIGCONT):   # a stopped one wakes to die
                try:
                    os.killpg(self.pid, sig)
                except (ProcessLookupError, PermissionError):
                    pass
            try:
                os.waitpid(self.pid, 0)
            except ChildProcessError:
                pass
        self.pid = None
        for path in self.paths:        # the jobs no worker took
            try:
                os.unlink(path)
            except FileNotFoundError:
                pass
        self.paths = []


#: how long :meth:`Zygote.close` lets the zygote leave by itself (its workers done, it reaps
#: them and exits at once on the closed job pipe, their CPU time counted) before ending it
GRACE_S = 0.05


def _exited(pid: int, within: float) -> bool:
    """Whether the child ``pid`` exited (and is reaped) within ``within`` seconds."""
    deadline = time.monotonic() + within
    while True:
        try:
            done, _ = os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            return True
        if done:
            return True
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)


def _tmp_dir() -> str | None:
    """Memory-backed /dev/shm where there is one (the job files are read at once)."""
    return "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None


def _serve(jobs: int, results: list[int], warm: Callable[[], None], nice: int) -> None:
    """The zygote: warm up, then fork a worker per job line ``"slot path"`` until the
    job pipe closes; leave when the workers have."""
    code = 0
    try:
        os.setpgid(0, 0)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        warm()
        gc.freeze()       # the workers' collections skip what they inherit
        buf = b""
        while chunk := os.read(jobs, 4096):
            buf += chunk
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                slot, path = line.decode().split(" ", 1)
                _fork_worker(int(slot), path, jobs, results, nice)
        while True:       # reap the workers
            os.wait()
    except ChildProcessError:
        pass
    except BaseException:   # noqa: BLE001 - the jobs' readers see no answer
        code = 1
    finally:
        os._exit(code)


def _fork_worker(slot: int, path: str, jobs: int, results: list[int], nice: int) -> None:
    if os.fork() == 0:     # the worker
        os.close(jobs)
        for k, fd in enumerate(results):
            if k != slot and fd >= 0:
                os.close(fd)
        with open(path, "rb") as f:
            fn, args = pickle.load(f)
        os.unlink(path)
        _child(results[slot], fn, args, nice)
    os.close(results[slot])
    results[slot] = -1


__all__ = ["Zygote", "ZygoteJob", "can_fork"]
