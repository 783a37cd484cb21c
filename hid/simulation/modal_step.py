"""The modal step of the one compiled engine :mod:`hid.simulation.loop_kernel`: one sample
of the transfer-system loop on its modal state (numba).

The arithmetic is that of the generated modal loop it replaced (issue 20), term by term
and in the same order. The order is part of the result: a designed controller's
feedforward carries internal terms ~1e6 times its output, so its loop turns a change of
rounding into 5e-6 of the peak (a real-state form of the same loop was measured so).

Every function here is inlined into the engine's loop by numba (``inline="always"``) and
the step takes its loop constants as scalars read once before the loop
(:func:`constants`). Measured on the vRTHS case 1 loop inside the one kernel: the block
sums left as a call per sample, 30-39 ms against 19.5-20 ms; the constants read from their
arrays in every sample, 21-22 ms (the measurements in :mod:`hid.simulation.loop_kernel`).
"""

from __future__ import annotations

import math

from numba import njit

# block ids of the slots (hid.simulation.transfer_engine.BLOCKS)
_PLANT, _NUM, _PRE, _FB, _FF = range(5)


@njit(cache=True, inline="always")
def _convert(x, into, back, hi, qi, q, saturate, quantise):
    """SI -> volts -> saturate at +-hi -> quantise to q -> SI."""
    v = x * into
    if saturate:
        v = hi if v > hi else (-hi if v < -hi else v)
    if quantise:
        v = math.floor(v * qi + 0.5) * q
    return v * back


@njit(cache=True, inline="always")
def _term(s, row, zr, zi, cx, W):
    """Slot s's share of output ``row`` of its block: c w (real) or Re(2 c w)."""
    if cx[s]:
        return W[s, row, 0] * zr[s] - W[s, row, 1] * zi[s]
    return W[s, row, 0] * zr[s]


@njit(cache=True, inline="always")
def _out(acc, lo, hi, row, zr, zi, cx, W):
    for s in range(lo, hi):
        acc = acc + _term(s, row, zr, zi, cx, W)
    return acc


@njit(cache=True, inline="always")
def _advance(lo, hi, u, zr, zi, lr, li, cx):
    """w <- lam w + u for the slots lo..hi-1 (complex: the product, then + u)."""
    for s in range(lo, hi):
        if cx[s]:
            re = lr[s] * zr[s] - li[s] * zi[s]
            zi[s] = lr[s] * zi[s] + li[s] * zr[s]
            zr[s] = re + u
        else:
            zr[s] = lr[s] * zr[s] + u


@njit(cache=True, inline="always")
def constants(offs, fpar, cpar):
    """The step's loop constants: the blocks' slot offsets (plant, numerical, pre,
    feedback, feedforward, end) and (A/D, D/A scales, range, 1/lsb, lsb, saturate?,
    quantise?, the late force's weights a0, a1, late?)."""
    o = (offs[0], offs[1], offs[2], offs[3], offs[4], offs[5])
    cv = (cpar[0], cpar[1], cpar[2], cpar[3], cpar[4], cpar[5], cpar[6], cpar[7] != 0.0,
          cpar[8] != 0.0, fpar[0], fpar[1], fpar[2] != 0.0)
    return o, cv


@njit(cache=True, inline="always")
def sample(k, zr, zi, hist, lr, li, cx, W, o, dgain, ff, xag, nx, nf, m, cv, conv, Z):
    """Sample k from the modal state (zr, zi) and the force history ``hist`` (fe~ of the
    last m + 1 samples, newest first), all updated in place; ``Z[:, k]`` gets (xm~, fe~,
    fe_in, d, u~). ``o``, ``cv``: :func:`constants`. Returns the plant's unconverted xm
    (the divergence check's)."""
    isx, sx, isf, sf, hi, qi, q, sat, qua, a0, a1, late = cv
    nh = hist.shape[0]
    xm = _out(0.0, o[_PLANT], o[_PLANT + 1], 0, zr, zi, cx, W)
    xmm = xm + nx[k]
    fem = _out(0.0, o[_PLANT], o[_PLANT + 1], 1, zr, zi, cx, W) + nf[k]
    if conv:
        xmm = _convert(xmm, isx, sx, hi, qi, q, sat, qua)
        fem = _convert(fem, isf, sf, hi, qi, q, sat, qua)
    d = _out(xag[k], o[_NUM], o[_NUM + 1], 0, zr, zi, cx, W)
    r = _out(dgain[0] * d, o[_PRE], o[_PRE + 1], 0, zr, zi, cx, W)
    e = r - xmm
    u = _out(dgain[1] * e, o[_FB], o[_FB + 1], 0, zr, zi, cx, W)
    if ff:
        u = _out(u + dgain[2] * r, o[_FF], o[_FF + 1], 0, zr, zi, cx, W)
    if conv:
        u = _convert(u, isx, sx, hi, qi, q, sat, qua)
    _advance(o[_PRE], o[_PRE + 1], d, zr, zi, lr, li, cx)
    _advance(o[_FB], o[_FB + 1], e, zr, zi, lr, li, cx)
    _advance(o[_FF], o[_FF + 1], r, zr, zi, lr, li, cx)
    _advance(o[_PLANT], o[_PLANT + 1], u, zr, zi, lr, li, cx)
    for j in range(nh - 1, 0, -1):
        hist[j] = hist[j - 1]
    hist[0] = fem                              # fe~_k, fe~_(k-1), ...
    fin = a0 * hist[m]
    if late:
        fin = fin + a1 * hist[m + 1]
    _advance(o[_NUM], o[_NUM + 1], fin, zr, zi, lr, li, cx)
    Z[0, k], Z[1, k], Z[2, k], Z[3, k] = xmm, fem, a0 * hist[m] + a1 * hist[m + 1], d
    Z[4, k] = u
    return xm
