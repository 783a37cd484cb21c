"""Batches of Monte-Carlo draws as Dask tasks: the same seed, the same answer anywhere.

A run of ``n`` draws is cut into chunks of ``chunk`` draws (the cut depends on ``n`` and
``chunk`` only). Chunk ``i`` draws from the ``i``-th child of
``numpy.random.SeedSequence(seed)`` (:meth:`~numpy.random.SeedSequence.spawn`), so what a
chunk computes is fixed by the seed and its index, whichever worker runs it and in
whatever order the chunks finish. Results are handed to ``reduce(index, result)`` as they
arrive; a reducer that combines them by index gives the same answer on one core, two
cores or a cluster.

Where the chunks run (``scheduler``):

* ``None`` (auto): chunk 0 runs in this process; when the rest would take longer than
  :data:`AUTO_LOCAL_SECONDS`, an embedded local cluster (one single-threaded worker
  process per core, nothing to set up) runs them, else they run here too;
* ``"synchronous"``: every chunk in this process (no Dask at all);
* ``"local"``: an embedded :class:`distributed.LocalCluster` for every chunk;
* ``"tcp://HOST:PORT"`` (any Dask address): an existing cluster; one that cannot be
  reached is a :class:`~hid.errors.SchedulerError` within :data:`CONNECT_TIMEOUT_S`.

Why Dask: it is the scientific-Python engine that runs the same numpy code on a laptop
and on a cluster, and labs' HPC systems already run it (dask-jobqueue for SLURM/PBS).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hid.errors import Fix, SchedulerError

#: draws per chunk by default
CHUNK = 250
#: auto: start a local cluster when the remaining chunks would take longer than this (s)
AUTO_LOCAL_SECONDS = 8.0
#: seconds to wait for an existing scheduler before giving up
CONNECT_TIMEOUT_S = 5.0
#: seconds to wait for the first worker of an existing scheduler
WORKER_TIMEOUT_S = 30.0
#: chunks in flight per worker (keeps memory flat at any n)
IN_FLIGHT_PER_WORKER = 4
MODES = ("synchronous", "local")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) during a batch. The workers are stopped (the client and any
    embedded cluster are closed) before it propagates; ``done`` of ``total`` draws had
    finished, and the caller may attach the result over them as ``partial`` (labelled
    partial). ``original`` is the interrupt itself (a SIGTERM stays one)."""

    def __init__(self, done: int, total: int, original: BaseException) -> None:
        super().__init__(f"interrupted after {done} of {total} draws")
        self.done, self.total, self.original = done, total, original
        self.partial: Any = None


@dataclass(frozen=True)
class Chunk:
    """One batch of draws: its index, size and seed (a child of the run's SeedSequence)."""

    index: int
    size: int
    seed: np.random.SeedSequence

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(self.seed)


def label_partial(result: Any, stop: Interrupted) -> Any:
    """Mark a Monte-Carlo result over the draws that finished before ``stop`` as partial."""
    result.partial = True
    result.notes.insert(0, f"PARTIAL: interrupted after {stop.done} of {stop.total} draws; "
                        "these numbers are over the draws that finished")
    return result


def plan(n: int, seed: int, chunk: int = CHUNK) -> list[Chunk]:
    """The chunks of a run of ``n`` draws (fixed by ``n``, ``seed`` and ``chunk`` only)."""
    count = -(-n // chunk)
    seeds = np.random.SeedSequence(seed).spawn(count)
    return [Chunk(i, min(chunk, n - i * chunk), s) for i, s in enumerate(seeds)]


def check_run(n: Any, seed: Any, scheduler: str | None, error: type,
              chunk: Any = CHUNK) -> None:
    """``n`` and ``chunk`` positive integers, ``seed`` a non-negative integer,
    ``scheduler`` known."""
    from hid.arguments import named

    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise error(named("monte_carlo"), f" = {n!r} must be a whole number of draws >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise error(named("seed"), f" = {seed!r} must be a whole number >= 0")
    if isinstance(chunk, bool) or not isinstance(chunk, int | np.integer) or chunk < 1:
        raise error(named("chunk"), f" = {chunk!r} must be a whole number of draws >= 1")
    if scheduler is not None and not isinstance(scheduler, str):
        raise error(named("scheduler"), f" = {scheduler!r} is not a Dask address; give "
                    "tcp://HOST:PORT, 'local' or 'synchronous' (or leave it out)")
    if scheduler is not None and scheduler not in MODES and "://" not in scheduler:
        raise error(named("scheduler"), f" = {scheduler!r} is not a Dask address; give "
                    "tcp://HOST:PORT, 'local' or 'synchronous' (or leave it out)")


def run(func: Callable[[Any, Chunk], Any], context: Any, chunks: list[Chunk],
        reduce: Callable[[int, Any], None], scheduler: str | None = None,
        progress: Callable[[int, int], None] | None = None) -> str:
    """Run ``func(context, chunk)`` for every chunk; ``reduce(index, result)`` as they finish.

    Parameters
    ----------
    func : callable
        A module-level function (picklable), ``func(context, chunk) -> result``.
    context : object
        What every chunk needs (picklable; sent to each worker once).
    chunks : list of Chunk
        From :func:`plan`.
    reduce : callable
        Called in this process with ``(chunk.index, result)``, in the chunks' order: a
        chunk that finishes early waits for the ones before it.
    scheduler : str, optional
        Where to run (see the module docstring).
    progress : callable, optional
        ``progress(done_draws, total_draws)`` after each chunk.

    Returns
    -------
    str
        Where the chunks ran: ``"synchronous"``, ``"local cluster (N workers)"`` or the
        scheduler's address.
    """
    total, done = sum(c.size for c in chunks), 0
    order, waiting = [c.index for c in chunks], {}

    def finish(c: Chunk, result: Any) -> None:
        # reduced in the chunks' order, whatever order they finish in: the same floating-
        # point sums on any number of workers, and an interrupted run's draws are always
        # the first ones (a partial result equals a full run of as many draws)
        nonlocal done
        waiting[c.index] = (c, result)
        while order and order[0] in waiting:
            ready, res = waiting.pop(order.pop(0))
            reduce(ready.index, res)
            done += ready.size
            if progress is not None:
                progress(done, total)

    try:
        return _run(func, context, list(chunks), finish, scheduler, total, lambda: done)
    except Interrupted:
        raise
    except KeyboardInterrupt as exc:   # the workers are stopped by now (_client's exit)
        raise Interrupted(done, total, exc) from None


def _run(func, context, rest: list[Chunk], finish, scheduler: str | None, total: int,
         done: Callable[[], int]) -> str:
    if scheduler in (None, "synchronous"):
        from threadpoolctl import threadpool_limits

        t0 = time.perf_counter()
        with threadpool_limits(1):   # small matrices: one BLAS thread (as Dask's workers)
            _in_process(func, context, rest, finish, scheduler is None, t0, total, done)
        if not rest:
            return "synchronous"
    with _client(scheduler) as (client, where):
        _distributed(client, func, context, rest, finish)
    return where


def _in_process(func, context, rest: list[Chunk], finish, auto: bool, t0: float, total: int,
                done) -> None:
    """Run chunks here (popping them from ``rest``); auto: stop when the rest is long."""
    while rest:
        c = rest.pop(0)
        finish(c, func(context, c))
        if auto and rest and _too_slow(t0, done(), total):
            return


def _too_slow(t0: float, done: int, total: int) -> bool:
    per_draw = (time.perf_counter() - t0) / max(done, 1)
    return per_draw * (total - done) > AUTO_LOCAL_SECONDS


def _distributed(client, func, context, chunks: list[Chunk], finish) -> None:
    from distributed import as_completed

    ctx = client.scatter(context, broadcast=True)
    workers = max(1, len(client.scheduler_info().get("workers", {})))
    limit = IN_FLIGHT_PER_WORKER * workers
    todo = list(chunks)
    by_key = {}

    def submit(c: Chunk):
        fut = client.submit(func, ctx, c, pure=False, key=f"hid-chunk-{c.index}-{id(c)}")
        by_key[fut.key] = c
        return fut

    pending = as_completed([submit(todo.pop(0)) for _ in range(min(limit, len(todo)))])
    try:
        for fut in pending:
            c = by_key.pop(fut.key)
            finish(c, fut.result())
            if todo:
                pending.add(submit(todo.pop(0)))
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"the Dask cluster failed while running the draws: {exc}") from None


def _probe(address: str) -> None:
    """A refused TCP port fails at once (distributed would retry until its timeout)."""
    import socket
    from urllib.parse import urlsplit

    if not address.startswith("tcp://"):
        return
    url = urlsplit(address)
    if url.port is None:
        raise ValueError("no port in the address")
    socket.create_connection((url.hostname, url.port), timeout=CONNECT_TIMEOUT_S).close()


class _InterruptedSyncFilter(logging.Filter):
    """Drops the one traceback distributed prints when Ctrl-C or SIGTERM lands at the start
    of a blocking client call: ``distributed.utils.sync``'s ``cancel`` callback reads its
    ``future`` before it is assigned, and tornado logs the NameError (harmless: the call
    is being abandoned). Every other record passes."""

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        if not isinstance(exc, NameError) or exc.__traceback__ is None:
            return True
        tb = exc.__traceback__
        while tb.tb_next is not None:
            tb = tb.tb_next
        code = tb.tb_frame.f_code
        return not (code.co_name == "cancel"
                    and code.co_filename.replace(os.sep, "/").endswith("distributed/utils.py"))


#: the filter, on tornado's callback logger from the first client on (it drops nothing else)
INTERRUPTED_SYNC = _InterruptedSyncFilter()


class _client:
    """A distributed.Client on the scheduler (an embedded LocalCluster for None/'local'),
    closed (and the local cluster shut down) on exit."""

    def __init__(self, scheduler: str | None) -> None:
        self.scheduler = scheduler
        self.cluster = self.client = None

    def __enter__(self):
        from distributed import Client, LocalCluster

        logging.getLogger("tornado.application").addFilter(INTERRUPTED_SYNC)

        if self.scheduler in (None, "local", "synchronous"):
            n = max(1, os.cpu_count() or 1)
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                        dashboard_address=":0", silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
            return self.client, f"local cluster ({n} workers)"
        try:
            _probe(self.scheduler)
            self.client = Client(self.scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SchedulerError(
                f"cannot reach the Dask scheduler at {self.scheduler} "
                f"({type(exc).__name__} within {CONNECT_TIMEOUT_S:g} s); start one with "
                "'dask scheduler' and 'dask worker ADDRESS', check the address",
                fix=Fix("scheduler", text="or leave out")) from None
        try:
            self.client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            self.client.close()
            raise SchedulerError(f"the Dask scheduler at {self.scheduler} has no worker "
                                 f"after {WORKER_TIMEOUT_S:g} s; start one with 'dask worker "
                                 f"{self.scheduler}'") from exc
        return self.client, self.scheduler

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
