"""Render a document's figures to PNG once, in parallel processes where the cores allow.

Every figure of a report is drawn exactly once (the PNG is cached on its
:class:`~hid.reports.document.FigureBlock` and embedded in both the HTML and the PDF).
Drawing dominates the time of a report, and each figure draws independently, so the
figures are shared out to forked worker processes: a fork inherits the figures as they
are, with nothing pickled, and sends back PNG bytes.

The number of processes is ``jobs`` if given, else the environment variable
:data:`JOBS_ENV` (``HID_JOBS=1`` for one process), else the cores this process may use,
never more than the figures. One job, a platform without ``fork`` (Windows) or a single
figure renders in this process, with the same bytes. Workers ignore SIGINT: Ctrl-C and
SIGTERM reach the parent, which stops the workers and raises (``progress`` callbacks
call :func:`hid.interrupt.check` between figures).
"""

from __future__ import annotations

import gc
import multiprocessing as mp
import os
import signal
from collections.abc import Callable

from hid.errors import HidError
from hid.reports.document import Document, FigureBlock

#: environment variable with the number of processes that draw figures
JOBS_ENV = "HID_JOBS"

#: ``progress(done, total)`` after each figure
FigureProgress = Callable[[int, int], None]

_BLOCKS: list[FigureBlock] = []   # the figures a forked worker draws (set before the fork)


def default_jobs() -> int:
    """Processes for drawing: :data:`JOBS_ENV` if set, else the usable cores."""
    raw = os.environ.get(JOBS_ENV, "").strip()
    if raw:
        try:
            n = int(raw)
        except ValueError:
            n = 0
        if n < 1:
            raise HidError(f"{JOBS_ENV}={raw!r}: the number of drawing processes is a whole "
                           f"number >= 1; set {JOBS_ENV}=1 for one process or unset it")
        return n
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _check_jobs(jobs: object) -> int:
    if jobs is None:
        return default_jobs()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise HidError(f"jobs = {jobs!r}: the number of drawing processes is a whole number "
                       ">= 1 (or None for the usable cores)")
    return jobs


def render_figures(doc: Document, jobs: int | None = None,
                   progress: FigureProgress | None = None) -> int:
    """Draw every figure of ``doc`` not yet drawn to its cached PNG; returns the number
    of processes used."""
    from hid.reports.png import block_png

    todo = [b for b in doc.figures if b.png is None]
    say = progress or (lambda done, total: None)
    n = min(_check_jobs(jobs), len(todo))
    if n <= 1 or "fork" not in mp.get_all_start_methods():
        for i, block in enumerate(todo, 1):
            block_png(block)
            say(i, len(todo))
        return 1
    _draw_forked(todo, n, say)
    return n


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # the parent decides; it stops us
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _draw(index: int) -> tuple[int, bytes]:
    from hid.reports.png import png_bytes

    return index, png_bytes(_BLOCKS[index].figure)


def _fork_pool(n: int):
    """A pool of ``n`` forked drawing workers that leave the parent's objects alone: with
    them frozen across the fork (:func:`gc.freeze`), a worker's garbage collections skip
    every object it inherited (and so copy none of their memory pages)."""
    gc.freeze()
    try:
        return mp.get_context("fork").Pool(n, initializer=_worker_init)
    finally:
        gc.unfreeze()       # this process collects them as before


def _draw_forked(todo: list[FigureBlock], n: int, say: FigureProgress) -> None:
    global _BLOCKS
    _BLOCKS = todo
    pool = _fork_pool(n)
    try:
        # the slowest figures first would balance better; document order is as good here
        for done, (i, png) in enumerate(pool.imap_unordered(_draw, range(len(todo))), 1):
            todo[i].png = png
            say(done, len(todo))
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
        _BLOCKS = []
