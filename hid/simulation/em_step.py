"""The flat-state step of the electromagnetic hybrid loop (numba), in the pieces that the
single run (the flat-state step of :func:`hid.simulation.loop_kernel.kernel`) and the
Monte-Carlo batch (:func:`hid.simulation.batch_kernel.batch_kernel`) both step with.

The step is :meth:`hid.simulation.hybrid.HybridLoop.step`, line for line, on the flat state
of :class:`~hid.simulation.hybrid.Layout`::

    u~ = P s;  r1 = b . u~;  r_s = extrapolation of r1          (_predict)
    u_c = coil voltage (P, PI, PID, feedforward, limit); delay   (_command)
    actuator + specimen over the step: exact (linear specimen),  (_exact, _rk4, _ideal)
        RK4 with the specimen force as an input, or the ideal actuator
    F_fb = F_m + K_I (r1 - x_m);  s' = C_s s + C_u u~ + c_F F_fb + c_g ag'; registers
                                                                 (_correct)

Every function works on draw ``d`` of arrays with a leading draw axis (the arguments of
:func:`hid.simulation.compiled.arguments` stacked by :func:`hid.simulation.compiled.stack`):
a single run is a batch of one. The RK4 substep (:func:`_rk4_sub`) is one function on
scalars, so the batch can step its draws innermost (the processor overlaps independent
draws) with the same arithmetic in the same order as the single run.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# layout slots (see hid.simulation.compiled._layout)
_U, _RINT, _AG, _RH, _Q, _XH, _SH, _EINT, _EPREV, _REG = range(10)


@njit(cache=True, inline="always")
def _law(code, s0, s1, s2, x, v, a):
    """The specimen force by kind (linear, stiffening, contact, friction), parameters s."""
    if code == 0:
        return s0 * x + s1 * v + s2 * a
    if code == 1:
        return s0 * x * (1.0 + abs(x) / s1)
    if code == 2:
        dx = x - s1
        return s0 * dx if dx > 0.0 else 0.0
    return s0 * math.tanh(v / s1) + s2 * v


@njit(cache=True, inline="always")
def _force(code, sp, x, v, a):
    return _law(code, sp[0], sp[1], sp[2], x, v, a)


@njit(cache=True, inline="always")
def _rk4_sub(a00, a01, a02, a10, a11, a12, a20, a21, a22, b0, b1, b2, c0, c1, c2, code,
             p0, p1, p2, x, v, i, dt):
    """One RK4 substep of the actuator (A, B_F = b, B_s s = c) with the specimen force."""
    F = _law(code, p0, p1, p2, x, v, 0.0)
    k10 = a00 * x + a01 * v + a02 * i + c0 + b0 * F
    k11 = a10 * x + a11 * v + a12 * i + c1 + b1 * F
    k12 = a20 * x + a21 * v + a22 * i + c2 + b2 * F
    x2, v2, i2 = x + 0.5 * dt * k10, v + 0.5 * dt * k11, i + 0.5 * dt * k12
    F = _law(code, p0, p1, p2, x2, v2, 0.0)
    k20 = a00 * x2 + a01 * v2 + a02 * i2 + c0 + b0 * F
    k21 = a10 * x2 + a11 * v2 + a12 * i2 + c1 + b1 * F
    k22 = a20 * x2 + a21 * v2 + a22 * i2 + c2 + b2 * F
    x3, v3, i3 = x + 0.5 * dt * k20, v + 0.5 * dt * k21, i + 0.5 * dt * k22
    F = _law(code, p0, p1, p2, x3, v3, 0.0)
    k30 = a00 * x3 + a01 * v3 + a02 * i3 + c0 + b0 * F
    k31 = a10 * x3 + a11 * v3 + a12 * i3 + c1 + b1 * F
    k32 = a20 * x3 + a21 * v3 + a22 * i3 + c2 + b2 * F
    x4, v4, i4 = x + dt * k30, v + dt * k31, i + dt * k32
    F = _law(code, p0, p1, p2, x4, v4, 0.0)
    k40 = a00 * x4 + a01 * v4 + a02 * i4 + c0 + b0 * F
    k41 = a10 * x4 + a11 * v4 + a12 * i4 + c1 + b1 * F
    k42 = a20 * x4 + a21 * v4 + a22 * i4 + c2 + b2 * F
    return (x + dt / 6.0 * (k10 + 2 * k20 + 2 * k30 + k40),
            v + dt / 6.0 * (k11 + 2 * k21 + 2 * k31 + k41),
            i + dt / 6.0 * (k12 + 2 * k22 + 2 * k32 + k42))


@njit(cache=True)
def _rk4(d, A, Bs, BF, x, v, i, f, h, substeps, s_old, s_new, code, sp):
    """DiscreteActuator.step_nonlinear for draw d: RK4 over the two segments of the step
    (the fractional delay f splits it), the specimen force as an input."""
    for seg in range(2):
        T = f * h if seg == 0 else (1 - f) * h
        s = s_old if seg == 0 else s_new
        if T <= 0:
            continue
        dt = T / substeps
        c0, c1, c2 = Bs[d, 0] * s, Bs[d, 1] * s, Bs[d, 2] * s
        for _ in range(substeps):
            x, v, i = _rk4_sub(A[d, 0, 0], A[d, 0, 1], A[d, 0, 2], A[d, 1, 0], A[d, 1, 1],
                               A[d, 1, 2], A[d, 2, 0], A[d, 2, 1], A[d, 2, 2], BF[d, 0],
                               BF[d, 1], BF[d, 2], c0, c1, c2, code, sp[d, 0], sp[d, 1],
                               sp[d, 2], x, v, i, dt)
    return x, v, i


@njit(cache=True)
def _coil(ctrl, kp, r, x, F, e_int, e_prev, h):
    """ControllerSpec.coil with coil_voltage's feedforward term of the scheme."""
    e = r - x
    ki, kd = ctrl[1], ctrl[2]
    e_int = e_int + h * e if ki != 0.0 else 0.0
    u = kp * (r - x)
    scheme = int(ctrl[0])
    if scheme == 1:
        u = u + ctrl[5] * r
    elif scheme == 2:
        u = u + ctrl[6] * x
    elif scheme == 3:
        u = u + ctrl[7] * F
    if ki != 0.0 or kd != 0.0:
        u += ki * e_int + kd * (e - e_prev) / h
    umax = ctrl[4]
    if umax < np.inf:
        u = min(max(u, -umax), umax)
    return u, e_int, e


@njit(cache=True, inline="always")
def _predict(z, d, P, b, wts, p, lay, n, s, ut):
    """Draw d's predictor u~ = P s (into ut[d]; s[d] the integrator's state), the new
    target r1 = b . u~ and the sent command r_s (r1 extrapolated): (r1, r_s)."""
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
    return r1, r_s


@njit(cache=True, inline="always")
def _command(z, d, r_s, kp, ctrl, dpar, h, lay, full):
    """Draw d's coil voltage from the last measurement, and the amplifier's delay line
    (the new sample first) into full[d]: (u_coil, e_int, e)."""
    xm, Fm = z[d, lay[_REG] + 4], z[d, lay[_REG] + 6]
    u_c, e_int, e = _coil(ctrl[d], kp, r_s, xm, Fm, z[d, lay[_EINT]], z[d, lay[_EPREV]], h)
    dl = int(dpar[d, 0])
    full[d, 0] = u_c / dpar[d, 2]
    for j in range(dl + 1):
        full[d, j + 1] = z[d, lay[_SH] + j]
    return u_c, e_int, e


@njit(cache=True, inline="always")
def _exact(z, d, Phi, G0, G1, A, BF, dl, code, sp, lay, full, q):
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
def _ideal(z, z1, d, r_s, h, code, sp, lay):
    """The ideal actuator (x = r_s, v and a differenced): (x, v, i = 0, F); its slots of
    z1[d] are written."""
    x1 = r_s
    xh0, xh1 = z[d, lay[_XH]], z[d, lay[_XH] + 1]
    v1 = (x1 - xh0) / h
    a1 = (x1 - 2 * xh0 + xh1) / (h * h)
    F1 = _force(code, sp[d], x1, v1, a1)
    z1[d, lay[_Q]] = x1
    z1[d, lay[_XH]], z1[d, lay[_XH] + 1] = x1, xh0
    return x1, v1, 0.0, F1


@njit(cache=True, inline="always")
def _store_plant(z1, d, q, full, dl, lay):
    """The actuator's state q[d] and the delay line full[d] into z1[d]."""
    q0 = lay[_Q]
    z1[d, q0], z1[d, q0 + 1], z1[d, q0 + 2] = q[d, 0], q[d, 1], q[d, 2]
    for j in range(dl + 1):
        z1[d, lay[_SH] + j] = full[d, j]


@njit(cache=True, inline="always")
def _correct(z, z1, d, w, r1, r_s, x1, v1, i1, F1, u_c, e_int, e, Cs, Cu, cF, cg, ctrl, p,
             lay, n, s, ut):
    """Draw d's step after the actuator: measurement (w: ag', noise on x and F), the
    force fed back, the corrector, the registers; z1[d] becomes the new z[d]."""
    ns = 3 * n + 2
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


@njit(cache=True, inline="always")
def _diverged(z, d, check, limit):
    """Whether a checked state of draw d is past ``limit`` or not finite."""
    for j in range(check.shape[0]):
        val = z[d, check[j]]
        if not np.isfinite(val) or abs(val) > limit:
            return True
    return False
