"""The flat-state step in tracking mode (numba): the command from the reference input
instead of the substructure's predictor, the amplifier's clamps as a block of the step
(:mod:`hid.simulation.tracking_engine`'s module doc gives the step and its registers).

:func:`track` is what :func:`hid.simulation.loop_kernel.kernel` takes at every sample when
its amplifier block ``trk`` is not empty; it is built of :mod:`hid.simulation.em_step`'s
pieces (the coil voltage and delay line, the exact and RK4 actuator steps, the specimen
laws) with the same arithmetic as :class:`~hid.simulation.tracking_engine.TrackingStep`.
The delay line holds the demanded volts (the layout's G_v slot is 1 there, so
:func:`~hid.simulation.em_step._command` stores them unscaled) and the amplifier divides
by G_v (``trk[3]``) after its clamps, as the Python step does.
"""

from __future__ import annotations

import math

from numba import njit

from hid.simulation.em_step import (
    _EINT,
    _EPREV,
    _Q,
    _REG,
    _U,
    _command,
    _exact,
    _force,
    _rk4,
    _store_plant,
)


@njit(cache=True, inline="always")
def _amp(u, v, trk):
    """Amplifier.apply: the current limit as Bl v +- R I, then the voltage limit."""
    iR = trk[1]
    if iR < math.inf:
        emf = trk[2] * v
        u = min(max(u, emf - iR), emf + iR)
    umax = trk[0]
    return min(max(u, -umax), umax)


@njit(cache=True)
def track(z, z1, w, kp, trk, ctrl, Phi, G0, G1, A, Bs, BF, dpar, code, sp, h, lay, linear,
          full, sent, q):
    """One tracking step of the state z (1, size) into z1, then z = z1 (module doc)."""
    r = w[0]
    u_c, e_int, e = _command(z, 0, r, kp, ctrl, dpar, h, lay, full)
    dl, q0 = int(dpar[0, 0]), lay[_Q]
    v = z[0, q0 + 1]
    u_new, u_old = _amp(full[0, dl], v, trk), _amp(full[0, dl + 1], v, trk)
    sent[0, dl], sent[0, dl + 1] = u_new / trk[3], u_old / trk[3]
    if linear:
        F1 = _exact(z, 0, Phi, G0, G1, A, BF, dl, code, sp, lay, sent, q)
        a1 = A[0, 1, 0] * q[0, 0] + A[0, 1, 1] * q[0, 1] + A[0, 1, 2] * q[0, 2] + BF[0, 1] * 0.0
    else:
        q[0, 0], q[0, 1], q[0, 2] = _rk4(0, A, Bs, BF, z[0, q0], z[0, q0 + 1], z[0, q0 + 2],
                                         dpar[0, 1], h, int(dpar[0, 3]), sent[0, dl + 1],
                                         sent[0, dl], code, sp)
        a1 = 0.0
        F1 = _force(code, sp[0], q[0, 0], q[0, 1], 0.0)
    _store_plant(z1, 0, q, full, dl, lay)
    x1, v1, i1 = q[0, 0], q[0, 1], q[0, 2]
    xm1, Fm1 = x1 + w[1], F1 + w[2]
    z1[0, lay[_EINT]], z1[0, lay[_EPREV]] = e_int, e
    u0, reg = lay[_U], lay[_REG]
    z1[0, u0], z1[0, u0 + 1], z1[0, u0 + 2] = x1, v1, a1
    z1[0, reg], z1[0, reg + 1], z1[0, reg + 2], z1[0, reg + 3] = r, full[0, dl], x1, v1
    z1[0, reg + 4], z1[0, reg + 5], z1[0, reg + 6], z1[0, reg + 7] = xm1, F1, Fm1, Fm1
    z1[0, reg + 8], z1[0, reg + 9] = i1, u_new
    z[0, :] = z1[0, :]
