"""The linear fast path for Monte-Carlo draws: peaks and tracking error of
``z' = A z + B w`` without recording the histories, compiled (numba), many draws per call.

A linear loop's states split as in :func:`hid.simulation.hybrid.run_lti`: the "core"
states (a nonzero column of A) and the pure output registers (a zero column), which are
one step's map of the core and the input. Only the core is stepped (16 of the 32 states
of the Experiment 3 loop); the quantities a draw reports (peaks of u_j, of the interface
force, of r - x, the sum of (r - x)^2) and the divergence check are each one row
``y_(k+1) = A[i, core] z_k + B[i] w_k`` read from the core state and the input, so per step
the cost is the core's recurrence plus a few dot products, and the memory is the state.

The draws of a batch share the layout (the same loop structure), not the matrices. From
:data:`LANES_MIN` draws they run side by side, the draws innermost so that each
multiply-add is one vector instruction over several draws (:mod:`hid.simulation.lti_lanes`,
about twice the speed on a chunk of 25); fewer run one after another inside one compiled
call (:func:`lti_peaks`). Both sum each row's terms in the same order.

The loop's verdict is the per-step path's: a draw diverges at the first step where a
checked state exceeds the limit (or is not finite); the spectral radius is reported
beside it by the caller, so an unstable loop is UNSTABLE even when it has not yet
diverged.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hid.simulation.lti_lanes import run_lanes

#: from this many draws a batch runs with the draws innermost (lti_lanes); fewer run
#: one after another (a block's lanes are padded to 8: few draws would waste them)
LANES_MIN = 12


def split(A: np.ndarray, out: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(core indices, the core's rows of the output map, ``out``'s rows) of ``A``."""
    core = np.nonzero(np.any(A != 0, axis=0))[0]
    return core, A[np.ix_(core, core)], A[np.ix_(out, core)]


@njit(cache=True)
def _peak(old, val):
    a = abs(val)
    if old != old:
        return old
    return a if (a > old or a != a) else old


@njit(cache=True)
def lti_peaks(Ac, Bc, Cy, Dy, zc0, y0, W, limit, nu, iF, ir, ix, peaks, sse, stop):
    """Draws ``d`` of ``z' = A z + B w`` over the rows of ``W`` (shared input), from their
    core states ``zc0[d]`` (``y0[d]``: the outputs at step 0).

    Every matrix is transposed (``Ac[d][j]`` is column j of the core map). Outputs
    (columns of ``Cy[d]``/``Dy[d]``): 0..nu-1 the displacements u_j (also checked),
    ``iF`` the interface force, ``ir``/``ix`` the command r and the actuator position x
    (x checked). ``peaks[d]``: max |u_j|, max |F|, max |r - x|; ``sse[d]``: sum of
    (r - x)^2, rows 0..stop; ``stop[d]``: the step of divergence or -1.
    """
    D, nc, ny, m = Ac.shape[0], Ac.shape[1], Cy.shape[2], W.shape[1]
    z, z1, y = np.empty(nc), np.empty(nc), np.empty(ny)
    for d in range(D):
        z[:] = zc0[d]
        for j in range(ny):
            y[j] = y0[d, j]
        _row(y, nu, iF, ir, ix, peaks, sse, d)
        a, b, c, e = Ac[d], Bc[d], Cy[d], Dy[d]      # transposed: column j is a[j]
        for k in range(W.shape[0]):
            # axpy order (the same sums, term by term, as a row's dot product): the
            # loops over i are independent and vectorise
            y[:] = 0.0
            z1[:] = 0.0
            for j in range(nc):
                zj = z[j]
                for i in range(ny):
                    y[i] += c[j, i] * zj
                for i in range(nc):
                    z1[i] += a[j, i] * zj
            for j in range(m):
                wj = W[k, j]
                for i in range(ny):
                    y[i] += e[j, i] * wj
                for i in range(nc):
                    z1[i] += b[j, i] * wj
            z[:] = z1
            _row(y, nu, iF, ir, ix, peaks, sse, d)
            bad = not (abs(y[ix]) <= limit)
            for j in range(nu):
                bad = bad or not (abs(y[j]) <= limit)
            if bad:
                stop[d] = k + 1
                break


@njit(cache=True, inline="always")
def _row(y, nu, iF, ir, ix, peaks, sse, d):
    for j in range(nu):
        peaks[d, j] = _peak(peaks[d, j], y[j])
    peaks[d, nu] = _peak(peaks[d, nu], y[iF])
    e = y[ir] - y[ix]
    peaks[d, nu + 1] = _peak(peaks[d, nu + 1], e)
    sse[d] += e * e


def run_peaks(systems: list[tuple[np.ndarray, np.ndarray, np.ndarray]], W: np.ndarray,
              limit: float, u: np.ndarray, iF: int, ir: int, ix: int,
              lanes: bool | None = None):
    """Peaks of every draw's linear loop ``(A, B, z0)`` (the same structure), in one call.

    Parameters
    ----------
    systems : list of (A, B, z0)
        Each draw's :meth:`~hid.simulation.hybrid.HybridLoop.lti` (z0 scaled by ag[0]).
    W : numpy.ndarray
        The step inputs (rows), shared by the draws.
    limit : float
        The divergence limit (m) on u_j and x.
    u : numpy.ndarray
        State indices of the displacements u_j.
    iF, ir, ix : int
        State indices of the interface force, the command r and the actuator position x.
    lanes : bool, optional
        Run with the draws innermost (:mod:`hid.simulation.lti_lanes`) or one draw
        after another (:func:`lti_peaks`); default: innermost from :data:`LANES_MIN`
        draws. The two give the same sums, term by term.

    Returns
    -------
    tuple
        ``peaks`` (draws, n + 2): max |u_j|, max |F|, max |r - x|; ``rms`` of r - x (both
        over the steps run, the initial state included); ``stop``: the step of
        divergence or -1.
    """
    out = np.r_[u, iF, ix, ir].astype(np.int64)        # rows: u..., F, x, r
    nu = len(u)
    parts = [split(A, out) for A, _, _ in systems]
    core = parts[0][0]
    if any(not np.array_equal(p[0], core) for p in parts):
        raise ValueError("the draws of a batch must share the core states")
    Ac = np.array([p[1] for p in parts])
    Bc = np.array([B[core] for _, B, _ in systems])
    Cy = np.array([p[2] for p in parts])
    Dy = np.array([B[out] for _, B, _ in systems])
    zc0 = np.array([z0[core] for _, _, z0 in systems])
    y0 = np.array([z0[out] for _, _, z0 in systems])
    D = len(systems)
    peaks, sse = np.zeros((D, nu + 2)), np.zeros(D)
    stop = np.full(D, -1, np.int64)
    used = np.nonzero(np.any(W != 0, axis=0))[0]     # inputs that are all zero: left out
    used = used if used.size else np.array([0])
    W = np.ascontiguousarray(W[:, used], float)
    if (D >= LANES_MIN) if lanes is None else lanes:     # SIMD across the draws
        run_lanes(Ac, Bc[:, :, used], Cy, Dy[:, :, used], zc0, y0, W, limit, nu, peaks,
                  sse, stop)
    else:
        Ac, Bc, Cy, Dy = (np.ascontiguousarray(np.swapaxes(x, 1, 2), float)
                          for x in (Ac, Bc[:, :, used], Cy, Dy[:, :, used]))
        lti_peaks(Ac, Bc, Cy, Dy, zc0, y0, W, float(limit), nu, nu, nu + 2, nu + 1,
                  peaks, sse, stop)
    rows = np.where(stop >= 0, stop + 1, W.shape[0] + 1)
    return peaks, np.sqrt(sse / rows), stop
