"""One call run in a forked process, its result read back through a pipe.

A report's sections and figures are built and drawn in forked processes
(:mod:`hid.reports.section_worker`): a fork inherits the results and the figures as they
are, nothing pickled on the way in, and sends back only what it made. A
:class:`multiprocessing.pool.Pool` of one process did that before; this is the same with
less around it: no pool threads, and a process that may fork in turn (a pool's workers
are daemonic and may not), so that a section with many figures shares them out to a
second process (:func:`hid.reports.section_worker.draw_all`).

The child ignores SIGINT (the parent decides, and stops it) and dies of SIGTERM. It
starts with the parent's objects frozen (:func:`gc.freeze`): its collections skip every
object it inherited, so they copy none of their memory pages, while the parent collects
as before. The child leaves with :func:`os._exit`: nothing of the parent's (buffered
output, atexit handlers, open files) is flushed or run twice.
"""

from __future__ import annotations

import gc
import os
import pickle
import signal
from collections.abc import Callable
from typing import Any


def can_fork() -> bool:
    """Whether this platform forks (not Windows)."""
    return hasattr(os, "fork")


class ForkedError(RuntimeError):
    """The forked call failed (its exception could not come back) or the process died."""


class Forked:
    """``fn(*args)`` started now in a forked process; :meth:`result` waits for it."""

    def __init__(self, fn: Callable[..., Any], *args: Any) -> None:
        read, write = os.pipe()
        gc.freeze()
        try:
            pid = os.fork()
        except BaseException:
            gc.unfreeze()
            os.close(read)
            os.close(write)
            raise
        if pid == 0:            # the child: it never returns from here
            os.close(read)
            _child(write, fn, args)
        gc.unfreeze()           # the parent collects its objects as before
        os.close(write)
        self.pid: int | None = pid
        self.fd: int | None = read

    def result(self) -> Any:
        """The call's return value (waiting for it); its exception is raised here, and
        :class:`ForkedError` if the process died without an answer."""
        if self.fd is None:
            raise ForkedError("the forked process was stopped")
        chunks = []
        try:
            while chunk := os.read(self.fd, 1 << 20):
                chunks.append(chunk)
        finally:
            self._reap(kill=False)
        try:
            ok, value = pickle.loads(b"".join(chunks))
        except Exception as exc:   # noqa: BLE001 - killed, crashed: nothing sent
            raise ForkedError("the forked process ended without an answer") from exc
        if not ok:
            raise value
        return value

    def close(self) -> None:
        """Stop the process if it still runs (and reap it)."""
        self._reap(kill=True)

    def _reap(self, kill: bool) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        if self.pid is not None:
            if kill:
                try:
                    os.kill(self.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
            try:
                os.waitpid(self.pid, 0)
            except ChildProcessError:
                pass
            self.pid = None


def _child(fd: int, fn: Callable[..., Any], args: tuple) -> None:
    """Run ``fn(*args)`` and write (ok, value) pickled to ``fd``; then leave at once."""
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)     # the parent decides; it stops us
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        try:
            out = (True, fn(*args))
        except BaseException as exc:   # noqa: BLE001 - sent back to be raised there
            out = (False, exc)
        try:
            data = pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:   # noqa: BLE001 - an answer that does not pickle
            data = pickle.dumps((False, ForkedError(f"the answer does not pickle: {exc}")))
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
    except BaseException:   # noqa: BLE001 - the parent reads no answer: ForkedError there
        code = 1
    finally:
        os._exit(code)


__all__ = ["Forked", "ForkedError", "can_fork"]
