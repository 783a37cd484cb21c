"""The linear fast path of a batch of Monte-Carlo draws with the draws innermost (SIMD
across draws), for :func:`hid.simulation.lti_peaks.run_peaks`.

The draws of a batch share their loop's structure, so the nonzero pattern of the step
map ``[z; y]' = M [z; w]`` (the core map and the reported output rows) is one pattern;
only its values differ. The map is stored by rows (CSR) over the union of the draws'
nonzeros, with the draws along the last axis: ``val[q, d]``, the state ``x[i, d]``. Each
multiply-add ``y[r, d] += val[q, d] * x[col[q], d]`` then runs over a block of draws
in one loop that LLVM vectorises (AVX2: 4 doubles per instruction); the terms of a row
are summed in the column order of the dense per-draw loop, so the sums are the same
(its zero terms are skipped). An output row equal in every draw to a core row is that
state, read, not recomputed.

A draw that diverges stops at its own step exactly as on the per-draw path (its row of
that step counted, ``stop[d] = k + 1``); its values and state are then set to zero, so
its lane computes zeros that change neither its peaks nor its sum, and the block ends
when every draw has stopped. No ``fastmath``: NaN and inf are detected as divergence.

Measured and left out (Experiment 3 loop, 25 draws): the real Schur form of the core
map (orthogonal Q, quasi-triangular T) has more nonzeros than the map itself (262 with
the output rows C Q, against 119: the map is already sparse), runs slower, and is less
accurate (peaks and rms off an extended-precision run by up to 6e-9 relative over El
Centro, against 4e-15 for the map as it is); straight-line code generated per pattern
compiles in 8-16 s and is not faster; a lane count fixed at compile time is unrolled to
scalar code (numba leaves LLVM's SLP vectoriser off), so the lane count is a run-time
bound.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: draws per compiled block (the vectorised loops gain little beyond)
BLOCK = 64
#: a block's lanes are padded with zero draws to a multiple of this
PAD = 8


def pack(Ac, Bc, Cy, Dy) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(ptr, col, val (draws, nnz), out_at) of the draws' step maps (untransposed:
    ``Ac[d]`` is (nc, nc), ``Bc[d]`` (nc, m), ``Cy[d]`` (ny, nc), ``Dy[d]`` (ny, m)).

    Rows: the nc core states, then the output rows that are not a core row;
    ``out_at[j]``: the row holding output j. Columns: the core states, then the inputs.
    """
    core = np.concatenate([Ac, Bc], axis=2)
    outs = np.concatenate([Cy, Dy], axis=2)
    nc = core.shape[1]
    out_at, extra = [], []
    for j in range(outs.shape[1]):
        same = np.nonzero(np.all(core == outs[:, j:j + 1, :], axis=(0, 2)))[0]
        out_at.append(int(same[0]) if same.size else nc + len(extra))
        if not same.size:
            extra.append(j)
    M = np.concatenate([core, outs[:, extra, :]], axis=1)
    pattern = np.any(M != 0, axis=0)
    rows, cols = np.nonzero(pattern)                     # row-major: CSR order
    ptr = np.r_[0, np.cumsum(pattern.sum(axis=1))].astype(np.int64)
    return ptr, cols.astype(np.int64), M[:, rows, cols], np.array(out_at, np.int64)


@njit(cache=True, inline="always")
def _rows(ptr, col, val, x, x1, nl):
    """x1 = M x, lane by lane, each row's terms in column order."""
    for r in range(len(ptr) - 1):
        y = x1[r]
        q, q1 = ptr[r], ptr[r + 1]
        if q == q1:
            y[:nl] = 0.0
            continue
        va, xa = val[q], x[col[q]]
        for d in range(nl):
            y[d] = va[d] * xa[d]
        q += 1
        while q + 3 < q1:            # four terms per pass: fewer loop entries
            va, xa, vb, xb = val[q], x[col[q]], val[q + 1], x[col[q + 1]]
            vc, xc, vd, xd = val[q + 2], x[col[q + 2]], val[q + 3], x[col[q + 3]]
            for d in range(nl):
                y[d] = y[d] + va[d] * xa[d] + vb[d] * xb[d] + vc[d] * xc[d] + vd[d] * xd[d]
            q += 4
        while q < q1:
            va, xa = val[q], x[col[q]]
            for d in range(nl):
                y[d] += va[d] * xa[d]
            q += 1


@njit(cache=True, inline="always")
def _peak(pj, yj, nl):
    """pj = max(pj, |yj|), lane by lane; NaN sticks."""
    for d in range(nl):
        a = abs(yj[d])
        p = pj[d]
        pj[d] = a if (a > p) | (a != a) else p


@njit(cache=True)
def lanes(ptr, col, val, nc, out_at, x0, W, limit, nu, peaks, sse, stop):
    """One block of draws (lanes ``d``, the last axis of ``val``, ``x0``, ``peaks``...)
    of :func:`hid.simulation.lti_peaks.lti_peaks` over the rows of ``W`` (shared input).

    ``out_at``: rows of outputs u_0..u_(nu-1) (checked), F, x (checked), r. ``peaks``
    (nu + 2, lanes) and ``sse`` start from step 0's row; ``stop[d]`` < 0 for a draw to
    run (a padding lane: zero values and state, ``stop`` >= 0).
    """
    nl, m = x0.shape[1], W.shape[1]
    x = np.zeros((nc + m, nl))
    x1 = np.empty((len(ptr) - 1, nl))
    x[:nc] = x0
    live = np.sum(stop < 0)
    iF, ix, ir = out_at[nu], out_at[nu + 1], out_at[nu + 2]
    for k in range(W.shape[0] if live else 0):
        for j in range(m):
            x[nc + j, :] = W[k, j]
        _rows(ptr, col, val, x, x1, nl)
        x[:nc] = x1[:nc]
        nbad = 0
        for j in range(nu):
            yj = x1[out_at[j]]
            _peak(peaks[j], yj, nl)
            for d in range(nl):
                nbad += 0 if abs(yj[d]) <= limit else 1
        _peak(peaks[nu], x1[iF], nl)
        yx, yr, pe = x1[ix], x1[ir], peaks[nu + 1]
        for d in range(nl):
            e = yr[d] - yx[d]
            a = abs(e)
            p = pe[d]
            pe[d] = a if (a > p) | (a != a) else p
            sse[d] += e * e
            nbad += 0 if abs(yx[d]) <= limit else 1
        if nbad:
            live = _stop(x, x1, val, out_at, nu, k, limit, stop, live)
            if live == 0:
                break


@njit(cache=True)
def _stop(x, x1, val, out_at, nu, k, limit, stop, live):
    """Stop the lanes that diverged at step k (their row counted); zero them."""
    for d in range(x.shape[1]):
        bad = not (abs(x1[out_at[nu + 1], d]) <= limit)
        for j in range(nu):
            bad = bad or not (abs(x1[out_at[j], d]) <= limit)
        if bad and stop[d] < 0:
            stop[d] = k + 1
            live -= 1
            val[:, d] = 0.0
            x[:, d] = 0.0
    return live


def run_lanes(Ac, Bc, Cy, Dy, zc0, y0, W, limit: float, nu: int, peaks, sse, stop) -> None:
    """:func:`hid.simulation.lti_peaks.lti_peaks` (untransposed maps; ``W`` the used
    inputs) in blocks of :data:`BLOCK` draws with the draws innermost; fills ``peaks``
    (draws, nu + 2), ``sse``, ``stop`` (-1: ran to the end)."""
    ptr, col, val, out_at = pack(Ac, Bc, Cy, Dy)
    e0 = y0[:, nu + 2] - y0[:, nu + 1]                     # output columns: u..., F, x, r
    peaks[:, :nu + 1] = np.abs(y0[:, :nu + 1])
    peaks[:, nu + 1] = np.abs(e0)
    sse[:] = e0 * e0
    nc, W = Ac.shape[1], np.ascontiguousarray(W, float)
    for s in range(0, len(val), BLOCK):
        n = min(BLOCK, len(val) - s)
        nl = -(-n // PAD) * PAD
        v, x0 = np.zeros((val.shape[1], nl)), np.zeros((nc, nl))
        pk, ss = np.zeros((nu + 2, nl)), np.zeros(nl)
        st = np.zeros(nl, np.int64)                       # padding lanes: stopped
        v[:, :n], x0[:, :n], pk[:, :n], ss[:n] = val[s:s + n].T, zc0[s:s + n].T, \
            peaks[s:s + n].T, sse[s:s + n]
        st[:n] = -1
        lanes(ptr, col, v, nc, out_at, x0, W, float(limit), nu, pk, ss, st)
        peaks[s:s + n], sse[s:s + n], stop[s:s + n] = pk[:, :n].T, ss[:n], st[:n]
