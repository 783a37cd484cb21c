"""A batch of Monte-Carlo draws of the general (nonlinear) hybrid loop as ONE compiled call.

The per-draw path (:func:`hid.simulation.compiled.run_compiled`) runs one draw's loop
with :func:`hid.simulation.compiled_kernel.kernel`, records its histories and reduces them
in numpy. Here the draws of a chunk step in lockstep: at every time step each draw takes
the same step as the kernel's, line for line and with the kernel's own helpers
(:func:`~hid.simulation.compiled_kernel._coil`, :func:`~hid.simulation.compiled_kernel._force`),
and the actuator's RK4 (the costly part with a nonlinear specimen) runs with the draws
innermost, so the processor overlaps independent draws instead of waiting on one draw's
chain of dependent operations. Nothing is recorded: the peaks, the rms and peak tracking
error are reduced as the steps go. A draw stops at its step of divergence (the step is
counted, as the per-draw path's ``Z[:k + 1]``).

Each draw's numbers are the per-draw path's to rounding (the same operations in the same
order; only the rms sums sequentially instead of pairwise):
tests/simulation/test_monte_carlo_batch.py checks 1e-9 relative.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hid.simulation.compiled_kernel import (
    _AG,
    _EINT,
    _EPREV,
    _Q,
    _REG,
    _RH,
    _RINT,
    _SH,
    _U,
    _coil,
    _force,
)

#: arguments of :func:`hid.simulation.compiled.arguments` that are the same for every draw
#: of a batch (integers, flags and the layout); the others are stacked along a draw axis
SHARED = {7: "p", 8: "ideal", 9: "linear", 18: "code", 20: "h", 21: "lay", 22: "n"}


@njit(cache=True)
def _rk4_batch(Ac, Sc, x, v, i, f, h, substeps, s_old, s_new, code, sp):
    """compiled_kernel._rk4 for every draw, the draws innermost and branch-free (in
    place; a draw that has stopped is stepped too and ignored). ``Ac``: A's nine entries
    then BF's three, each a row over the draws; ``Sc``: Bs's three; ``f`` is the same for
    every draw of a batch."""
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
                x1, v1, i1 = x[d], v[d], i[d]
                F = _force1(code, p0[d], p1[d], p2[d], x1, v1)
                k10 = a00[d] * x1 + a01[d] * v1 + a02[d] * i1 + c0[d] + b0[d] * F
                k11 = a10[d] * x1 + a11[d] * v1 + a12[d] * i1 + c1[d] + b1[d] * F
                k12 = a20[d] * x1 + a21[d] * v1 + a22[d] * i1 + c2[d] + b2[d] * F
                x2, v2, i2 = x1 + 0.5 * dt * k10, v1 + 0.5 * dt * k11, i1 + 0.5 * dt * k12
                F = _force1(code, p0[d], p1[d], p2[d], x2, v2)
                k20 = a00[d] * x2 + a01[d] * v2 + a02[d] * i2 + c0[d] + b0[d] * F
                k21 = a10[d] * x2 + a11[d] * v2 + a12[d] * i2 + c1[d] + b1[d] * F
                k22 = a20[d] * x2 + a21[d] * v2 + a22[d] * i2 + c2[d] + b2[d] * F
                x3, v3, i3 = x1 + 0.5 * dt * k20, v1 + 0.5 * dt * k21, i1 + 0.5 * dt * k22
                F = _force1(code, p0[d], p1[d], p2[d], x3, v3)
                k30 = a00[d] * x3 + a01[d] * v3 + a02[d] * i3 + c0[d] + b0[d] * F
                k31 = a10[d] * x3 + a11[d] * v3 + a12[d] * i3 + c1[d] + b1[d] * F
                k32 = a20[d] * x3 + a21[d] * v3 + a22[d] * i3 + c2[d] + b2[d] * F
                x4, v4, i4 = x1 + dt * k30, v1 + dt * k31, i1 + dt * k32
                F = _force1(code, p0[d], p1[d], p2[d], x4, v4)
                k40 = a00[d] * x4 + a01[d] * v4 + a02[d] * i4 + c0[d] + b0[d] * F
                k41 = a10[d] * x4 + a11[d] * v4 + a12[d] * i4 + c1[d] + b1[d] * F
                k42 = a20[d] * x4 + a21[d] * v4 + a22[d] * i4 + c2[d] + b2[d] * F
                x[d] = x1 + dt / 6.0 * (k10 + 2 * k20 + 2 * k30 + k40)
                v[d] = v1 + dt / 6.0 * (k11 + 2 * k21 + 2 * k31 + k41)
                i[d] = i1 + dt / 6.0 * (k12 + 2 * k22 + 2 * k32 + k42)


@njit(cache=True, inline="always")
def _force1(code, s0, s1, s2, x, v):
    """compiled_kernel._force at a = 0, its parameters as scalars."""
    if code == 0:
        return s0 * x + s1 * v + s2 * 0.0
    if code == 1:
        return s0 * x * (1.0 + abs(x) / s1)
    if code == 2:
        d = x - s1
        return s0 * d if d > 0.0 else 0.0
    return s0 * math.tanh(v / s1) + s2 * v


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


@njit(cache=True, inline="always")
def _front(z, z1, d, m, W, kp, P, b, wts, p, ctrl, dpar, h, lay, n, s, ut, full, out):
    """Draw d's step up to the actuator: predictor, sent command, coil voltage, delay
    line. ``out`` gets (r1, r_s, u_c, e_int, e)."""
    ns = 3 * n + 2
    for j in range(3 * n):
        s[d, j] = z[d, lay[_U] + j]
    s[d, 3 * n] = z[d, lay[_RINT]]
    s[d, 3 * n + 1] = z[d, lay[_AG]]
    r1 = 0.0
    for j in range(n):
        acc = 0.0
        for k in range(ns):
            acc += P[d, j, k] * s[d, k]
        ut[d, j] = acc
        r1 += b[d, j] * acc
    r_s = wts[d, 0] * r1
    for j in range(p):
        r_s += wts[d, j + 1] * z[d, lay[_RH] + j]
    xm, Fm = z[d, lay[_REG] + 4], z[d, lay[_REG] + 6]
    z1[d, :] = 0.0
    u_c, e_int, e = _coil(ctrl[d], kp[d], r_s, xm, Fm, z[d, lay[_EINT]], z[d, lay[_EPREV]], h)
    dl = int(dpar[d, 0])
    full[d, 0] = u_c / dpar[d, 2]
    for j in range(dl + 1):
        full[d, j + 1] = z[d, lay[_SH] + j]
    out[d, 0], out[d, 1], out[d, 2], out[d, 3], out[d, 4] = r1, r_s, u_c, e_int, e


@njit(cache=True, inline="always")
def _linear_plant(z, d, Phi, G0, G1, A, BF, dl, code, sp, lay, full, q):
    """The exact (linear-specimen) actuator step of draw d into q[d] (x, v, i); F."""
    q0 = lay[_Q]
    for j in range(3):
        q[d, j] = (Phi[d, j, 0] * z[d, q0] + Phi[d, j, 1] * z[d, q0 + 1]
                   + Phi[d, j, 2] * z[d, q0 + 2] + G1[d, j] * full[d, dl + 1]
                   + G0[d, j] * full[d, dl])
    x1, v1, i1 = q[d, 0], q[d, 1], q[d, 2]
    acc1 = A[d, 1, 0] * x1 + A[d, 1, 1] * v1 + A[d, 1, 2] * i1 + BF[d, 1] * 0.0
    return _force(code, sp[d], x1, v1, acc1)


@njit(cache=True, inline="always")
def _back(z, z1, d, w, Cs, Cu, cF, cg, ctrl, dl, p, lay, n, s, ut, full, q, F1, out):
    """Draw d's step after the actuator: measurement, feedback force, corrector,
    registers; the new state is written to z[d]."""
    ns = 3 * n + 2
    r1, r_s, u_c, e_int, e = out[d, 0], out[d, 1], out[d, 2], out[d, 3], out[d, 4]
    x1, v1, i1 = q[d, 0], q[d, 1], q[d, 2]
    q0 = lay[_Q]
    z1[d, q0], z1[d, q0 + 1], z1[d, q0 + 2] = x1, v1, i1
    for j in range(dl + 1):
        z1[d, lay[_SH] + j] = full[d, j]
    xm1, Fm1 = x1 + w[1], F1 + w[2]
    Ffb = Fm1 + ctrl[d, 3] * (r1 - xm1)
    for j in range(3 * n + 1):
        acc = cF[d, j] * Ffb + cg[d, j] * w[0]
        for k in range(ns):
            acc += Cs[d, j, k] * s[d, k]
        for k in range(n):
            acc += Cu[d, j, k] * ut[d, k]
        if j < 3 * n:
            z1[d, lay[_U] + j] = acc
        else:
            z1[d, lay[_RINT]] = acc
    z1[d, lay[_AG]] = w[0]
    if p:
        z1[d, lay[_RH]] = r1
        for j in range(1, p):
            z1[d, lay[_RH] + j] = z[d, lay[_RH] + j - 1]
    z1[d, lay[_EINT]], z1[d, lay[_EPREV]] = e_int, e
    reg = lay[_REG]
    z1[d, reg], z1[d, reg + 1], z1[d, reg + 2], z1[d, reg + 3] = r1, r_s, x1, v1
    z1[d, reg + 4], z1[d, reg + 5], z1[d, reg + 6], z1[d, reg + 7] = xm1, F1, Fm1, Ffb
    z1[d, reg + 8], z1[d, reg + 9] = i1, u_c
    z[d, :] = z1[d, :]


@njit(cache=True)
def batch_kernel(z, W, kp, limit, check, peaks, sse, stop, P, Cs, Cu, cF, cg, b, wts, p,
                 linear, ctrl, Phi, G0, G1, A, Bs, BF, dpar, code, sp, h, lay, n):
    """Every draw of the batch from its state ``z[d]`` over the steps of ``W``.

    ``peaks[d]``: max |u_j| (j < n), max |F|, max |r - x|; ``sse[d]``: sum of (r - x)^2;
    both over rows 0..stop (the initial state included). ``stop[d]``: the step of
    divergence, or -1. Arrays of the kernel's arguments carry a leading draw axis.
    """
    D, N = z.shape[0], W.shape[0] + 1
    dl, substeps = int(dpar[0, 0]), int(dpar[0, 3])
    s, ut = np.empty((D, 3 * n + 2)), np.empty((D, n))
    z1, full = np.zeros_like(z), np.empty((D, dl + 2))
    q, out, F1 = np.empty((D, 3)), np.empty((D, 5)), np.empty(D)
    alive = np.ones(D, np.bool_)
    Ac, Sc, spT = np.empty((12, D)), np.empty((3, D)), np.empty((3, D))
    xq, vq, iq = np.empty(D), np.empty(D), np.empty(D)
    s_old, s_new = np.empty(D), np.empty(D)
    for d in range(D):
        for j in range(9):
            Ac[j, d] = A[d, j // 3, j % 3]
        for j in range(3):
            Ac[9 + j, d], Sc[j, d], spT[j, d] = BF[d, j], Bs[d, j], sp[d, j]
    for d in range(D):
        _reduce(z, d, lay, n, peaks, sse)
    live = D
    for m in range(1, N):
        if live == 0:
            break
        w = W[m - 1]
        for d in range(D):
            if alive[d]:
                _front(z, z1, d, m, W, kp, P, b, wts, p, ctrl, dpar, h, lay, n, s, ut, full,
                       out)
                if linear:
                    F1[d] = _linear_plant(z, d, Phi, G0, G1, A, BF, dl, code, sp, lay, full, q)
        if not linear:
            for d in range(D):
                q0 = lay[_Q]
                xq[d], vq[d], iq[d] = z[d, q0], z[d, q0 + 1], z[d, q0 + 2]
                s_old[d], s_new[d] = full[d, dl + 1], full[d, dl]
            _rk4_batch(Ac, Sc, xq, vq, iq, dpar[0, 1], h, substeps, s_old, s_new, code, spT)
        for d in range(D):
            if not alive[d]:
                continue
            if not linear:
                q[d, 0], q[d, 1], q[d, 2] = xq[d], vq[d], iq[d]
                F1[d] = _force(code, sp[d], q[d, 0], q[d, 1], 0.0)
            _back(z, z1, d, w, Cs, Cu, cF, cg, ctrl, dl, p, lay, n, s, ut, full, q, F1[d],
                  out)
            _reduce(z, d, lay, n, peaks, sse)
            for j in range(check.shape[0]):
                val = z[d, check[j]]
                if not np.isfinite(val) or abs(val) > limit:
                    alive[d] = False
                    stop[d] = m
                    live -= 1
                    break
