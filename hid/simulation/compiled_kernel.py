"""The numba kernel of :mod:`hid.simulation.compiled`: one run of the hybrid loop over a
range of steps, recording its histories (compiled once, cached on disk).

Each step is :mod:`hid.simulation.em_step`'s, the same functions the Monte-Carlo batch
(:mod:`hid.simulation.batch_kernel`) steps with: a single run is the batch of one draw
(``d = 0`` of the arrays stacked by :func:`hid.simulation.compiled.stack`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hid.simulation.em_step import (
    _Q,
    _command,
    _correct,
    _diverged,
    _exact,
    _force,
    _ideal,
    _predict,
    _rk4,
    _store_plant,
)


@njit(cache=True)
def kernel(z, W, kps, n0, n1, limit, check, keep, Z, P, Cs, Cu, cF, cg, b, wts, p, ideal,
           linear, ctrl, Phi, G0, G1, A, Bs, BF, dpar, code, sp, h, lay, n):
    """Steps n0..n1-1 (into t_n) from the state ``z[0]`` (updated in place); the recorded
    columns go to ``Z[n]``. Returns the first step whose checked states exceed ``limit``
    (or are not finite), -1 when none. ``kps[n]``: Kp in the step into t_n."""
    dl, f, substeps = int(dpar[0, 0]), dpar[0, 1], int(dpar[0, 3])
    s, ut = np.empty((1, 3 * n + 2)), np.empty((1, n))
    z1, full, q = np.zeros_like(z), np.empty((1, dl + 2)), np.empty((1, 3))
    q0 = lay[_Q]
    for m in range(n0, n1):
        w = W[m - 1]
        z1[0, :] = 0.0
        r1, r_s = _predict(z, 0, P, b, wts, p, lay, n, s, ut)
        u_c = e_int = e = 0.0
        if ideal:
            x1, v1, i1, F1 = _ideal(z, z1, 0, r_s, h, code, sp, lay)
        else:
            u_c, e_int, e = _command(z, 0, r_s, kps[m], ctrl, dpar, h, lay, full)
            if linear:
                F1 = _exact(z, 0, Phi, G0, G1, A, BF, dl, code, sp, lay, full, q)
            else:
                q[0, 0], q[0, 1], q[0, 2] = _rk4(0, A, Bs, BF, z[0, q0], z[0, q0 + 1],
                                                 z[0, q0 + 2], f, h, substeps,
                                                 full[0, dl + 1], full[0, dl], code, sp)
                F1 = _force(code, sp[0], q[0, 0], q[0, 1], 0.0)
            x1, v1, i1 = q[0, 0], q[0, 1], q[0, 2]
            _store_plant(z1, 0, q, full, dl, lay)
        _correct(z, z1, 0, w, r1, r_s, x1, v1, i1, F1, u_c, e_int, e, Cs, Cu, cF, cg, ctrl,
                 p, lay, n, s, ut)
        for j in range(keep.shape[0]):
            Z[m, j] = z[0, keep[j]]
        if _diverged(z, 0, check, limit):
            return m
    return -1
