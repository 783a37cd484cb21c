"""The linear fast path of the transfer-system loop: the blocked LTI kernel of the hybrid loop.

Without converters (no saturation, no quantisation) the loop of :mod:`hid.simulation.rths_loop`
is linear: its sample is the map of :func:`hid.simulation.rths_stability.loop_step`, read off by
:func:`hid.simulation.loop.linear_map` and run by :func:`hid.simulation.hybrid.run_lti` (the same
fast path as the electromagnetic loop's). :func:`run_transfer` takes it when the loop is linear and
stable and its response stays below :data:`~hid.simulation.rths_loop.DIVERGED`; otherwise (and
always with converters) the compiled per-sample engine :mod:`hid.simulation.transfer_engine`
runs, which also finds where a run diverged.
"""

from __future__ import annotations

import numpy as np

from hid.simulation.hybrid import run_lti
from hid.simulation.loop_linear import linear_map, spectral_radius
from hid.simulation.rths_loop import DIVERGED, LoopResult, LoopSetup
from hid.simulation.rths_stability import REGISTERS, loop_step
from hid.simulation.transfer_engine import run_loop


def run_linear(s: LoopSetup, xag1: np.ndarray, noise_x: np.ndarray | None = None,
               noise_f: np.ndarray | None = None) -> LoopResult | None:
    """The run by the LTI kernel; None when the loop has converters, is not stable, or its
    measured displacement passes DIVERGED (then the per-sample loop must run it)."""
    if s.converters is not None:
        return None
    step, n, _ = loop_step(s)
    size = n + len(REGISTERS)
    A, B = linear_map(step, size, 3)
    if spectral_radius(A[:n, :n]) >= 1.0:
        return None
    N = len(xag1)
    W = np.zeros((N, 3))
    W[:, 0] = xag1
    for j, noise in ((1, noise_x), (2, noise_f)):
        if noise is not None:
            W[:, j] = noise
    keep = np.arange(n, size)
    with np.errstate(all="ignore"):
        Z, k = run_lti(A, B, np.zeros(size), W, DIVERGED, np.array([n]), keep)
    if k is not None:
        return None
    R = Z[1:]           # the registers of sample k sit in the state after it
    return LoopResult(*(R[:, j].copy() for j in range(len(REGISTERS))), N)


def run_transfer(s: LoopSetup, xag1: np.ndarray, noise_x: np.ndarray | None = None,
                 noise_f: np.ndarray | None = None) -> LoopResult:
    """The loop's run: the linear fast path where it applies (module doc), else run_loop."""
    fast = run_linear(s, xag1, noise_x, noise_f)
    return fast if fast is not None else run_loop(s, xag1, noise_x, noise_f)
