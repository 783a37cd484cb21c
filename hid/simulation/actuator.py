"""The identified actuator between controller steps: exact discretisation with its delay.

The continuous voltage-mode model of :meth:`EMActuator.state_space` (states x, x', i;
inputs stimulus and interface force) is driven by the controller output held constant
over each step (zero-order hold) and delayed by ``tau = (d + f) h`` (d whole samples,
0 <= f < 1). Over ``[t_n, t_n+1)`` the coil then sees ``s_{n-d-1}`` for the first
``f h`` and ``s_{n-d}`` for the rest, so (modified z-transform, split interval)::

    q_{n+1} = Phi q_n + G1 s_{n-d-1} + G0 s_{n-d}
    Phi = e^{A h},  G0 = int_0^{(1-f)h} e^{A t} dt B,  G1 = e^{A (1-f) h} int_0^{f h} e^{A t} dt B

which is exact for a linear specimen (it is folded into the model with
:meth:`EMActuator.with_specimen`). A nonlinear specimen's force ``F(x, v)`` is an input:
it is integrated with classical RK4 on ``substeps`` sub-intervals of each segment.

The whole stimulus-to-displacement delay ``tau_xs_v`` is placed at the amplifier input:
the loop sees the same delay, and the recorded applied displacement is the true one.

The coil is the fitted one (:func:`hid.models.coil_state.voltage_state_space`): a lossy
coil's loss branch adds its states after i (``q = [x, x', i, z]``), discretised exactly
with the rest. Its branch poles can be fast (Oustaloup's reach 2 pi 1e5 rad/s), too stiff
for RK4, so with a nonlinear specimen a lossy coil is stepped by the exponential
integrator ETDRK4 of Cox and Matthews (the linear part exact, the held stimulus exact, the
specimen force fourth order); the plain coil keeps its RK4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg

from hid.models.coil_state import voltage_state_space
from hid.models.electromagnetic import EMActuator
from hid.models.sampling import zoh


@dataclass
class DiscreteActuator:
    """The actuator (+ linear specimen) over one step h with delay d + f samples; states
    ``[x, x', i]`` and, for a lossy coil, its branch states after them."""

    A: np.ndarray          # continuous state matrix (with the linear specimen folded in)
    B_s: np.ndarray        # stimulus column (n,)
    B_F: np.ndarray        # interface-force column (n,)
    Phi: np.ndarray
    G0: np.ndarray
    G1: np.ndarray
    d: int
    f: float
    h: float
    G_v: float
    substeps: int = 10
    _etd: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def n(self) -> int:
        """Number of actuator states (3 for the plain coil)."""
        return self.A.shape[0]

    def step_linear(self, q: np.ndarray, s_old: float, s_new: float) -> np.ndarray:
        return self.Phi @ q + self.G1 * s_old + self.G0 * s_new

    def step_nonlinear(self, q, s_old: float, s_new: float, force) -> np.ndarray:
        """RK4 with the specimen force ``force(x, v)`` as an input (scalar arithmetic);
        ETDRK4 (:func:`etd_step`) for a lossy coil's stiff branch states."""
        if self.n != 3:
            return self._step_etd(q, s_old, s_new, force)
        (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = self.A.tolist()
        b0, b1, b2 = self.B_s.tolist()
        f0, f1, f2 = self.B_F.tolist()
        x, v, i = (float(c) for c in q)
        for T, s in ((self.f * self.h, s_old), ((1 - self.f) * self.h, s_new)):
            if T <= 0:
                continue
            dt = T / self.substeps
            c0, c1, c2 = b0 * s, b1 * s, b2 * s

            def rhs(x, v, i, c0=c0, c1=c1, c2=c2):
                F = force(x, v)
                return (a00 * x + a01 * v + a02 * i + c0 + f0 * F,
                        a10 * x + a11 * v + a12 * i + c1 + f1 * F,
                        a20 * x + a21 * v + a22 * i + c2 + f2 * F)

            x, v, i = rk4_substeps(rhs, x, v, i, dt, self.substeps)
        return np.array([x, v, i])

    def _step_etd(self, q, s_old: float, s_new: float, force) -> np.ndarray:
        q = np.array(q, dtype=float)
        for T, s in ((self.f * self.h, s_old), ((1 - self.f) * self.h, s_new)):
            if T <= 0:
                continue
            dt = T / self.substeps
            phis = self._etd.get(dt)
            if phis is None:
                phis = self._etd[dt] = _phis(self.A, dt)
            for _ in range(self.substeps):
                q = etd_step(q, phis, dt, self.B_s * s, self.B_F, force)
        return q

    def accel(self, q: np.ndarray, F: float = 0.0) -> float:
        """x'' from the state (voltage has no direct path to the acceleration)."""
        return float(self.A[1] @ q + self.B_F[1] * F)


def rk4_substeps(rhs, x: float, v: float, i: float, dt: float, n: int,
                 limit: float = math.inf) -> tuple[float, float, float]:
    """``n`` classical RK4 steps of ``dt`` of ``(x, v, i)' = rhs(x, v, i)`` in scalar
    arithmetic; the current held within +-``limit`` after each step (inf: not held)."""
    for _ in range(n):
        k1 = rhs(x, v, i)
        k2 = rhs(x + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1], i + 0.5 * dt * k1[2])
        k3 = rhs(x + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1], i + 0.5 * dt * k2[2])
        k4 = rhs(x + dt * k3[0], v + dt * k3[1], i + dt * k3[2])
        x += dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        i += dt / 6.0 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        if limit != math.inf:
            i = min(max(i, -limit), limit)
    return x, v, i


def discretize(act: EMActuator, h: float, delay: float | None = None, K: float = 0.0,
               C: float = 0.0, M: float = 0.0, substeps: int = 10) -> DiscreteActuator:
    """Discretise ``act`` with a linear specimen (K, C, M) attached, delay tau_xs_v default."""
    tau = act.delay("xs_v") if delay is None else float(delay)
    if tau < 0:
        raise ValueError("delay must be >= 0")
    d = int(np.floor(tau / h + 1e-9))
    f = max(tau / h - d, 0.0)
    if f < 1e-9:
        f = 0.0
    A, B, _, _ = voltage_state_space(act.with_specimen(K, C, M))
    bs, bF = B[:, 0], B[:, 1]
    Phi, _ = zoh(A, B[:, :1], h)
    E0, G0 = zoh(A, B[:, :1], (1 - f) * h)
    _, g1 = zoh(A, B[:, :1], f * h)
    G1 = E0 @ g1
    return DiscreteActuator(A, bs, bF, Phi, G0[:, 0], G1[:, 0], d, f, h, act.G_v, substeps)


def _phis(A: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """(e^{A dt/2}, dt/2 phi1(A dt/2), e^{A dt}, phi1, phi2, phi3 of A dt) for ETDRK4: the
    phi functions are the top blocks of one matrix exponential (Van Loan)."""
    n = A.shape[0]

    def blocks(T):
        M = np.zeros((4 * n, 4 * n))
        M[:n, :n] = A * T
        for j in range(3):
            M[j * n:(j + 1) * n, (j + 1) * n:(j + 2) * n] = np.eye(n)
        E = linalg.expm(M)
        return [E[:n, j * n:(j + 1) * n] for j in range(4)]

    e2, p1h, _, _ = blocks(dt / 2)
    e, p1, p2, p3 = blocks(dt)
    return e2, 0.5 * dt * p1h, e, p1, p2, p3


def etd_step(q: np.ndarray, phis, dt: float, c: np.ndarray, b_F: np.ndarray,
             force) -> np.ndarray:
    """One ETDRK4 step (Cox and Matthews 2002) of ``q' = A q + c + b_F force(x, v)``.

    Exact for a constant forcing (``e^{A dt} q + dt phi1 (c + b_F F)``), fourth order in a
    smooth force; ``phis`` is :func:`_phis` of A and dt.
    """
    e2, q2, e, p1, p2, p3 = phis

    def N(y):
        return c + b_F * force(float(y[0]), float(y[1]))

    nu = N(q)
    a = e2 @ q + q2 @ nu
    na = N(a)
    b = e2 @ q + q2 @ na
    nb = N(b)
    cc = e2 @ a + q2 @ (2 * nb - nu)
    nc = N(cc)
    return e @ q + dt * ((p1 - 3 * p2 + 4 * p3) @ nu + 2 * (p2 - 2 * p3) @ (na + nb)
                         + (4 * p3 - p2) @ nc)
