"""Ctrl-C and SIGTERM stop `hid simulate` at every point of a run, on a loaded machine.

Each case starts a real `hid simulate` process with SIGINT *ignored* on entry, as every
process started in the background of a non-interactive shell inherits it (a CI job, a
script's ``cmd &``). Python then keeps SIGINT ignored; that is how a rehearsal once ran on
through Ctrl-C for minutes. A CPU-bound process runs beside every case. The signal is sent
at watched moments, not after guessed sleeps: right after hid's handler is in place (read
from /proc), during set-up, at several times into the loop, and while the output's
temporary file exists. Every case must end with the shell's exit code (130, or 143 for
SIGTERM), exactly one line after the signal, no traceback, and nothing written.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: a lost signal let the run go on for minutes; a honoured one stops it at once. The bound
#: is generous for a loaded 2-core machine (interpreter exit, numpy teardown).
STOP_WITHIN_S = 5.0
#: the longest a run may take to reach a watched moment before the case fails
REACH_S = 120.0

pytestmark = pytest.mark.skipif(not Path("/proc/self/status").exists(),
                                reason="reads signal dispositions from /proc (Linux)")

LONG = ["--set", "specimen.kind=stiffening", "--set", "controller.k_i=4900", "--ground-motion",
        "sine:f=1,a=0.1,T=600"]                    # the per-step loop, minutes long
BIG_WRITE = ["--set", "controller.k_i=4900", "--ground-motion",
             "sine:f=1,a=0.1,T=40"]                # 10 MB + 20 MB CSV


@pytest.fixture(scope="module")
def cpu_load():
    """A CPU-bound process beside every case, as on a shared CI machine."""
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    yield
    busy.kill()
    busy.wait()


def _ignore_sigint() -> None:  # runs in the child before exec
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _start(params: Path, out: Path, extra: list[str]) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "hid", "simulate", str(params), "-o", str(out / "run.mcap"),
           "--csv", str(out / "csv"), *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_ignore_sigint,
                            env={**os.environ, "HID_DEBUG": "", "PYTHONPATH": os.getcwd()})


def _caught(pid: int) -> set[int]:
    """The signals a process has a handler for (SigCgt of /proc/PID/status)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            mask = int(line.split()[1], 16)
            return {s for s in range(1, 65) if mask >> (s - 1) & 1}
    return set()


def _until(proc: subprocess.Popen, ready, what: str) -> None:
    deadline = time.monotonic() + REACH_S
    while not ready():
        assert proc.poll() is None, f"the run ended before {what}: {proc.stderr.read()}"
        assert time.monotonic() < deadline, f"{what} not reached in {REACH_S} s"
        time.sleep(0.002)


def _handler_in_place(proc):
    return lambda: {signal.SIGINT, signal.SIGTERM} <= _caught(proc.pid)


def _temporary_file(out: Path):
    return lambda: any(p.name.endswith(".tmp") for p in out.rglob("*"))


def _interrupt(proc: subprocess.Popen, signum: int) -> tuple[str, float]:
    t0 = time.monotonic()
    proc.send_signal(signum)
    _, rest = proc.communicate(timeout=REACH_S)
    return rest, time.monotonic() - t0


def _check_stopped(proc, rest: str, took: float, signum: int, out: Path) -> None:
    code, head = ((130, "interrupted") if signum == signal.SIGINT
                  else (143, "terminated (SIGTERM)"))
    assert proc.returncode == code, rest
    assert took < STOP_WITHIN_S, f"stopped {took:.1f} s after the signal"
    lines = [ln for ln in rest.splitlines() if not ln.startswith(("warning:", "progress:"))]
    assert lines == [f"{head}; nothing was written"], rest
    assert "Traceback" not in rest
    assert list(out.iterdir()) == [], sorted(p.name for p in out.rglob("*"))


@pytest.fixture()
def out(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    return d


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["int", "term"])
def test_a_signal_right_after_start(params, out, cpu_load, signum):
    proc = _start(params, out, LONG)
    _until(proc, _handler_in_place(proc), "hid's signal handler")
    _check_stopped(proc, *_interrupt(proc, signum), signum, out)


@pytest.mark.parametrize("delay", [0.0, 1.0, 3.0])
def test_ctrl_c_during_set_up_and_the_loop(params, out, cpu_load, delay):
    proc = _start(params, out, LONG)
    first = proc.stderr.readline()                 # the kp warning: set-up has begun
    assert first.startswith("warning:"), first
    time.sleep(delay)                              # further into set-up, then the loop
    _check_stopped(proc, *_interrupt(proc, signal.SIGINT), signal.SIGINT, out)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["int", "term"])
def test_a_signal_during_the_write(params, out, cpu_load, signum):
    proc = _start(params, out, BIG_WRITE)
    _until(proc, _temporary_file(out), "the output's temporary file")
    _check_stopped(proc, *_interrupt(proc, signum), signum, out)


def test_swallowed_interrupt_is_raised_again_by_the_next_check():
    """An interrupt that some code caught and dropped is raised at the next check."""
    from hid import interrupt

    previous = interrupt.install()
    try:
        with pytest.raises(KeyboardInterrupt):
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1.0)                    # delivered here
            except KeyboardInterrupt:
                pass                               # swallowed, as a finaliser would
            interrupt.check()
        assert interrupt.pending() == signal.SIGINT
    finally:
        interrupt.restore(previous)
    assert interrupt.pending() is None
    interrupt.check()                              # nothing pending: no-op
