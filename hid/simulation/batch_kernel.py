"""A batch of Monte-Carlo draws of the general (nonlinear) hybrid loop as ONE compiled call.

The per-draw path (:func:`hid.simulation.compiled.run_compiled`) runs one draw's loop
with the flat-state step of :func:`hid.simulation.loop_kernel.kernel`, records its
histories and reduces them in numpy. Here the draws of a chunk step in lockstep, each
with the same step functions (:mod:`hid.simulation.em_step`) on the same stacked
arguments (:func:`hid.simulation.compiled.stack`); the actuator's RK4 (the costly part with a
nonlinear specimen) runs its substep :func:`~hid.simulation.em_step._rk4_sub` with the
draws innermost, so the processor overlaps independent draws instead of waiting on one
draw's chain of dependent operations. Nothing is recorded: the peaks, the rms and peak
tracking error are reduced as the steps go. A draw stops at its step of divergence (the
step is counted, as the per-draw path's ``Z[:k + 1]``).

Each draw's states are the per-draw path's bit for bit (the same functions); only the rms
sums sequentially instead of pairwise: tests/simulation/test_monte_carlo_batch.py.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hid.simulation.em_step import (
    _Q,
    _REG,
    _U,
    _command,
    _correct,
    _diverged,
    _exact,
    _force,
    _predict,
    _rk4_sub,
    _store_plant,
)


@njit(cache=True)
def _rk4_batch(Ac, Sc, x, v, i, f, h, substeps, s_old, s_new, code, sp):
    """em_step._rk4 for every draw, the draws innermost and branch-free (in place; a draw
    that has stopped is stepped too and ignored). ``Ac``: A's nine entries then BF's
    three, each a row over the draws; ``Sc``: Bs's three; ``sp`` the specimen's
    parameters, a row each; ``f`` is the same for every draw of a batch."""
    D = x.shape[0]
    a00, a01, a02, a10, a11, a12 = Ac[0], Ac[1], Ac[2], Ac[3], Ac[4], Ac[5]
    a20, a21, a22, b0, b1, b2 = Ac[6], Ac[7], Ac[8], Ac[9], Ac[10], Ac[11]
    p0, p1, p2 = sp[0], sp[1], sp[2]
    c0, c1, c2 = np.empty(D), np.empty(D), np.empty(D)
    for seg in range(2):
        T = f * h if seg == 0 else (1 - f) * h
        if T <= 0:
            continue
        dt = T / substeps
        s = s_old if seg == 0 else s_new
        for d in range(D):
            c0[d], c1[d], c2[d] = Sc[0, d] * s[d], Sc[1, d] * s[d], Sc[2, d] * s[d]
        for _ in range(substeps):
            for d in range(D):
                x[d], v[d], i[d] = _rk4_sub(a00[d], a01[d], a02[d], a10[d], a11[d], a12[d],
                                            a20[d], a21[d], a22[d], b0[d], b1[d], b2[d],
                                            c0[d], c1[d], c2[d], code, p0[d], p1[d], p2[d],
                                            x[d], v[d], i[d], dt)


@njit(cache=True, inline="always")
def _peak(old, val):
    """max(|val|, old) as numpy's max (a NaN stays NaN)."""
    a = abs(val)
    if old != old:
        return old
    return a if (a > old or a != a) else old


@njit(cache=True, inline="always")
def _reduce(z, d, lay, n, peaks, sse):
    """Add draw d's state row to its peaks (u_j, |F|, |r - x|) and the sum of e^2."""
    for j in range(n):
        peaks[d, j] = _peak(peaks[d, j], z[d, lay[_U] + j])
    reg = lay[_REG]
    peaks[d, n] = _peak(peaks[d, n], z[d, reg + 5])
    e = z[d, reg] - z[d, reg + 2]
    peaks[d, n + 1] = _peak(peaks[d, n + 1], e)
    sse[d] += e * e


@njit(cache=True)
def _transposed(A, BF, Bs, sp):
    """(Ac, Sc, spT): A's and BF's entries, Bs's and sp's, each a row over the draws."""
    D = A.shape[0]
    Ac, Sc, spT = np.empty((12, D)), np.empty((3, D)), np.empty((3, D))
    for d in range(D):
        for j in range(9):
            Ac[j, d] = A[d, j // 3, j % 3]
        for j in range(3):
            Ac[9 + j, d], Sc[j, d], spT[j, d] = BF[d, j], Bs[d, j], sp[d, j]
    return Ac, Sc, spT


@njit(cache=True)
def batch_kernel(z, W, kp, limit, check, peaks, sse, stop, P, Cs, Cu, cF, cg, b, wts, p,
                 ideal, linear, ctrl, Phi, G0, G1, A, Bs, BF, dpar, code, sp, h, lay, n):
    """Every draw of the batch from its state ``z[d]`` over the steps of ``W``.

    ``peaks[d]``: max |u_j| (j < n), max |F|, max |r - x|; ``sse[d]``: sum of (r - x)^2;
    both over rows 0..stop (the initial state included). ``stop[d]``: the step of
    divergence, or -1. The arguments after ``stop`` are :func:`hid.simulation.compiled.stack`'s
    (a batch has an actuator model: ``ideal`` is False).
    """
    D, N = z.shape[0], W.shape[0] + 1
    dl, f, substeps = int(dpar[0, 0]), dpar[0, 1], int(dpar[0, 3])
    s, ut = np.empty((D, 3 * n + 2)), np.empty((D, n))
    z1, full = np.zeros_like(z), np.empty((D, dl + 2))
    q, out, F1 = np.empty((D, 3)), np.empty((D, 5)), np.empty(D)
    alive = np.ones(D, np.bool_)
    Ac, Sc, spT = _transposed(A, BF, Bs, sp)
    xq, vq, iq = np.empty(D), np.empty(D), np.empty(D)
    s_old, s_new = np.empty(D), np.empty(D)
    q0 = lay[_Q]
    for d in range(D):
        _reduce(z, d, lay, n, peaks, sse)
    live = D
    for m in range(1, N):
        if live == 0:
            break
        w = W[m - 1]
        for d in range(D):
            if alive[d]:
                z1[d, :] = 0.0
                out[d, 0], out[d, 1] = _predict(z, d, P, b, wts, p, lay, n, s, ut)
                out[d, 2], out[d, 3], out[d, 4] = _command(z, d, out[d, 1], kp[d], ctrl,
                                                           dpar, h, lay, full)
                if linear:
                    F1[d] = _exact(z, d, Phi, G0, G1, A, BF, dl, code, sp, lay, full, q)
        if not linear:
            for d in range(D):
                xq[d], vq[d], iq[d] = z[d, q0], z[d, q0 + 1], z[d, q0 + 2]
                s_old[d], s_new[d] = full[d, dl + 1], full[d, dl]
            _rk4_batch(Ac, Sc, xq, vq, iq, f, h, substeps, s_old, s_new, code, spT)
        for d in range(D):
            if not alive[d]:
                continue
            if not linear:
                q[d, 0], q[d, 1], q[d, 2] = xq[d], vq[d], iq[d]
                F1[d] = _force(code, sp[d], q[d, 0], q[d, 1], 0.0)
            _store_plant(z1, d, q, full, dl, lay)
            _correct(z, z1, d, w, out[d, 0], out[d, 1], q[d, 0], q[d, 1], q[d, 2], F1[d],
                     out[d, 2], out[d, 3], out[d, 4], Cs, Cu, cF, cg, ctrl, p, lay, n, s, ut)
            _reduce(z, d, lay, n, peaks, sse)
            if _diverged(z, d, check, limit):
                alive[d] = False
                stop[d] = m
                live -= 1
