"""Faults on the Monte-Carlo engine: a worker killed mid-batch, Ctrl-C and SIGTERM mid-run.

- A Dask worker killed (SIGKILL) while the batch runs: Dask reruns its chunks on the other
  worker and the answer is the in-process one, value for value (each chunk's result is
  fixed by its seed).
- Ctrl-C during a run (in-process or on an embedded local cluster): the workers are
  stopped, the draws that finished are kept as a result labelled partial, and that partial
  result is exactly a full run of as many draws (the first chunks of a seed are the same
  whatever the run's length). From the command line: exit 130 (143 for SIGTERM), the
  partial result on stdout with ``"partial": true``, one interrupt line, no output file,
  and no worker process left behind.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import numpy as np
import pytest
from dask_cluster import dask_cluster
from test_engine import KW, _params

from hid import engine
from hid.design.monte_carlo import design_monte_carlo
from hid.io.paramfile import write_params

#: a honoured interrupt ends the command at once; closing a local cluster takes seconds
STOP_WITHIN_S = 60.0


def _seeded_sum(context, chunk):
    """A chunk's result, fixed by its seed; slow enough that a kill lands mid-batch."""
    time.sleep(0.3)
    return float(chunk.rng().standard_normal(chunk.size).sum())


def test_a_worker_killed_mid_batch_changes_nothing(tmp_path):
    chunks = engine.plan(1600, 3, 100)
    here: dict[int, float] = {}
    engine.run(_seeded_sum, None, chunks, here.__setitem__, "synchronous")
    with dask_cluster(tmp_path) as (address, workers):
        there: dict[int, float] = {}

        def reduce(i, r):
            there[i] = r
            if len(there) == 2:                      # mid-batch: kill one worker outright
                workers[0].send_signal(signal.SIGKILL)

        engine.run(_seeded_sum, None, chunks, reduce, address)
        assert workers[0].wait(30) == -signal.SIGKILL
    assert there == here


class _Stop:
    """A progress callback that presses Ctrl-C once ``after`` draws have finished."""

    def __init__(self, after: int) -> None:
        self.after = after

    def __call__(self, done: int, total: int) -> None:
        if done >= self.after:
            raise KeyboardInterrupt


@pytest.mark.parametrize("scheduler", ["synchronous", "local"])
def test_ctrl_c_keeps_the_finished_draws_as_a_partial_result(scheduler):
    ps = _params()
    with pytest.raises(engine.Interrupted) as stop:
        design_monte_carlo(ps, 2000, seed=5, scheduler=scheduler, chunk=50,
                           progress=_Stop(100), **KW)
    part = stop.value.partial
    assert stop.value.total == 2000 and part is not None and part.partial
    assert part.n == stop.value.done >= 100 and part.notes[0].startswith("PARTIAL")
    assert part.monte_carlo_summary()["partial"] is True
    full = design_monte_carlo(ps, part.n, seed=5, scheduler="synchronous", chunk=50, **KW)
    assert not full.partial
    assert (part.p_unstable, part.n_valid) == (full.p_unstable, full.n_valid)
    np.testing.assert_array_equal(part.unstable_draws, full.unstable_draws)


def _marked(mark: str) -> list[int]:
    """Processes whose environment holds ``mark`` (the command and its workers)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if mark.encode() in (d / "environ").read_bytes():
                    out.append(int(d.name))
            except OSError:
                continue
    return out


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="reads /proc (Linux)")
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["int", "term"])
def test_a_signal_during_a_local_cluster_run_stops_the_workers(tmp_path, signum):
    p = tmp_path / "p.toml"
    write_params(_params(), p)
    mark = f"HID_TEST_MARK={uuid.uuid4().hex}"
    key, value = mark.split("=")
    out = tmp_path / "design.toml"
    proc = subprocess.Popen(
        [sys.executable, "-m", "hid", "design", str(p), "--stiffness", "1e4", "--scheme",
         "none", "--kp", "1500", "--monte-carlo", "4000", "--scheduler", "local", "--json",
         "-o", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, key: value, "PYTHONPATH": os.pathsep.join(sys.path)})
    line = ""
    while not line.startswith("progress:"):        # the first chunk has finished
        line = proc.stderr.readline()
        assert line or proc.poll() is None, "the run ended before its first progress line"
    t0 = time.monotonic()
    proc.send_signal(signum)
    stdout, rest = proc.communicate(timeout=STOP_WITHIN_S)
    assert time.monotonic() - t0 < STOP_WITHIN_S
    code, head = (130, "interrupted") if signum == signal.SIGINT else (143, "terminated")
    assert proc.returncode == code, rest
    assert "Traceback" not in rest and rest.strip().splitlines()[-1].startswith(head), rest
    mc = json.loads(stdout)["monte_carlo"]
    assert mc["partial"] is True and 0 < mc["n"] < 4000
    assert mc["notes"][0].startswith("PARTIAL")
    assert not out.exists()
    deadline = time.monotonic() + 30
    while _marked(mark) and time.monotonic() < deadline:   # workers wind down
        time.sleep(0.2)
    assert _marked(mark) == []


def test_distributeds_interrupted_sync_traceback_is_dropped_and_nothing_else():
    """A signal at the start of a blocking client call makes distributed.utils.sync's
    cancel callback raise NameError (its future not yet assigned), which tornado logs as a
    traceback; hid's filter drops exactly that record (a signal test under load saw it)."""
    import logging

    import distributed.utils

    from hid.engine import INTERRUPTED_SYNC

    def record(fn):
        try:
            fn()
        except NameError:
            return logging.LogRecord("tornado.application", logging.ERROR, __file__, 1,
                                     "Exception in callback", None, sys.exc_info())
        raise AssertionError("no NameError")

    ns: dict = {}
    exec(compile("def cancel():\n    future\n", distributed.utils.__file__, "exec"), ns)
    assert not INTERRUPTED_SYNC.filter(record(ns["cancel"]))   # distributed's: dropped
    other: dict = {}
    exec(compile("def cancel():\n    future\n", __file__, "exec"), other)
    assert INTERRUPTED_SYNC.filter(record(other["cancel"]))    # the same error elsewhere
    assert INTERRUPTED_SYNC.filter(logging.LogRecord("tornado.application", logging.ERROR,
                                                     __file__, 1, "other", None, None))
