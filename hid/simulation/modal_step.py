"""The modal step of the one compiled engine :mod:`hid.simulation.loop_kernel`: samples of
the transfer-system loop on its modal state (numba).

The arithmetic is that of the generated modal loop it replaced (issue 20), term by term
and in the same order. The order is part of the result: a designed controller's
feedforward carries internal terms ~1e6 times its output, so its loop turns a change of
rounding into 5e-6 of the peak (a real-state form of the same loop was measured so).
"""

from __future__ import annotations

import math

from numba import njit

# block ids of the slots (hid.simulation.transfer_engine.BLOCKS)
_PLANT, _NUM, _PRE, _FB, _FF = range(5)


@njit(cache=True)
def _convert(x, into, back, hi, qi, q, saturate, quantise):
    """SI -> volts -> saturate at +-hi -> quantise to q -> SI."""
    v = x * into
    if saturate:
        v = hi if v > hi else (-hi if v < -hi else v)
    if quantise:
        v = math.floor(v * qi + 0.5) * q
    return v * back


@njit(cache=True)
def _term(s, row, zr, zi, cx, W):
    """Slot s's share of output ``row`` of its block: c w (real) or Re(2 c w)."""
    if cx[s]:
        return W[s, row, 0] * zr[s] - W[s, row, 1] * zi[s]
    return W[s, row, 0] * zr[s]


@njit(cache=True)
def _out(acc, lo, hi, row, zr, zi, cx, W):
    for s in range(lo, hi):
        acc = acc + _term(s, row, zr, zi, cx, W)
    return acc


@njit(cache=True)
def _advance(lo, hi, u, zr, zi, lr, li, cx):
    """w <- lam w + u for the slots lo..hi-1 (complex: the product, then + u)."""
    for s in range(lo, hi):
        if cx[s]:
            re = lr[s] * zr[s] - li[s] * zi[s]
            zi[s] = lr[s] * zi[s] + li[s] * zr[s]
            zr[s] = re + u
        else:
            zr[s] = lr[s] * zr[s] + u


@njit(cache=True)
def run_modal(tr, limit, every, Z):
    """The whole record's samples from the modal state (zr, zi) and the force history
    ``hist`` (fe~ of the last m + 1 samples, newest first), all updated in place; ``Z[:,
    k]`` gets (xm~, fe~, fe_in, d, u~). Returns the sample at whose end of an ``every``
    window (or at the last) |xm| reached ``limit`` or was not finite, else -1. (``tr``
    comes first: with it after ``Z`` the compiled loop ran 2.1x slower, measured on the
    vRTHS case 1 loop.)"""
    zr, zi, hist, lr, li, cx, W, offs, dgain, ff, xag, nx, nf, m, fpar, conv, cpar = tr
    XMM, FEM, FIN, DT, UC = Z[0], Z[1], Z[2], Z[3], Z[4]
    nh = hist.shape[0]
    isx, sx, isf, sf = cpar[0], cpar[1], cpar[2], cpar[3]
    hi, qi, q = cpar[4], cpar[5], cpar[6]
    sat, qua = cpar[7] != 0.0, cpar[8] != 0.0
    a0, a1, late = fpar[0], fpar[1], fpar[2] != 0.0
    n = xag.shape[0]
    for k in range(n):
        xm = _out(0.0, offs[_PLANT], offs[_PLANT + 1], 0, zr, zi, cx, W)
        xmm = xm + nx[k]
        fem = _out(0.0, offs[_PLANT], offs[_PLANT + 1], 1, zr, zi, cx, W) + nf[k]
        if conv:
            xmm = _convert(xmm, isx, sx, hi, qi, q, sat, qua)
            fem = _convert(fem, isf, sf, hi, qi, q, sat, qua)
        d = _out(xag[k], offs[_NUM], offs[_NUM + 1], 0, zr, zi, cx, W)
        r = _out(dgain[0] * d, offs[_PRE], offs[_PRE + 1], 0, zr, zi, cx, W)
        e = r - xmm
        u = _out(dgain[1] * e, offs[_FB], offs[_FB + 1], 0, zr, zi, cx, W)
        if ff:
            u = _out(u + dgain[2] * r, offs[_FF], offs[_FF + 1], 0, zr, zi, cx, W)
        if conv:
            u = _convert(u, isx, sx, hi, qi, q, sat, qua)
        _advance(offs[_PRE], offs[_PRE + 1], d, zr, zi, lr, li, cx)
        _advance(offs[_FB], offs[_FB + 1], e, zr, zi, lr, li, cx)
        _advance(offs[_FF], offs[_FF + 1], r, zr, zi, lr, li, cx)
        _advance(offs[_PLANT], offs[_PLANT + 1], u, zr, zi, lr, li, cx)
        for j in range(nh - 1, 0, -1):
            hist[j] = hist[j - 1]
        hist[0] = fem                              # fe~_k, fe~_(k-1), ...
        fin = a0 * hist[m]
        if late:
            fin = fin + a1 * hist[m + 1]
        _advance(offs[_NUM], offs[_NUM + 1], fin, zr, zi, lr, li, cx)
        XMM[k], FEM[k], DT[k], UC[k] = xmm, fem, d, u
        FIN[k] = a0 * hist[m] + a1 * hist[m + 1]
        if (k + 1) % every == 0 or k == n - 1:
            if not (-limit < xm < limit):
                return k
    return -1
