"""The hybrid-test loop of thesis eq 7.1-7.3 and 7.15 as one linear state-space system.

Numerical substructure (continuous), physical spring removed (``Structure.numerical``)::

    M q'' + C_n q' + K_n q = -M iota a_g - b (F + K_I (r - x))

with ``r = b @ q`` the actuator command (deformation of the physical spring), ``x`` the
applied displacement, ``F = k_phys x + c_phys x'`` the force of the physical spring and
``K_I (r - x)`` the I-modification of eq 7.15.

When the marked spring holds the actuator's own suspension (``Structure.
suspension_in_spring``, the thesis experiments), the actuator carries k_phys in all:
its centring stiffness k is part of k_phys, not added to it, and F is the whole
spring's force (load cell plus k x). :func:`hybrid_actuator` expresses this as the
actuator with k = 0 and the whole spring as the specimen (same equations of motion).

The actuator + physical specimen run in displacement control under the law of
:mod:`hid.models.control` (via :func:`hid.models.loop.feedback_row`)::

    u = (Kp + g_r) r - (Kp - g_x) x + g_F F

State ``[q (n), q' (n), x, x', i]``; input the ground acceleration a_g.

With a loop ``delay`` tau the coil voltage reaches the coil tau later: the delay is a
cascade of second-order Pade sections (each ``e^{-s tau/N}`` as ``(1 - a s + b s^2) /
(1 + a s + b s^2)``, a = tau/2N, b = (tau/N)^2/12) appended to the state, N chosen so
that omega tau/N <= :data:`PADE_STEP` at the loop's highest natural frequency (phase
error below 1 %, see :func:`delay_sections`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hid.errors import DesignError
from hid.models.electromagnetic import EMActuator
from hid.models.loop import (
    FeedforwardGains,
    PlantSS,
    feedback_row,
    feedforward_gains,
    plant_state_space,
)
from hid.models.specimens import Specimen
from hid.models.structure import Structure

#: largest omega tau/N of one Pade [2/2] section at the loop's highest natural frequency
#: (phase -2 atan(x/2 / (1 - x^2/12)) vs -x: 0.7 % error at x = 1.5, 0.06 % at 1)
PADE_STEP = 1.5
#: at most this many sections (a delay longer than that is covered only approximately)
MAX_SECTIONS = 40


def delay_sections(tau: float, omega_max: float) -> int:
    """Number N of Pade [2/2] sections for a delay ``tau``: omega_max tau/N <= PADE_STEP."""
    if tau <= 0:
        return 0
    return int(min(MAX_SECTIONS, max(1, np.ceil(omega_max * tau / PADE_STEP))))


def pade_chain(tau: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of ``n`` cascaded [2/2] Pade sections approximating ``e^{-s tau}``."""
    h = tau / n
    a, b = h / 2.0, h * h / 12.0
    # one section y = (1 - a s + b s^2)/(1 + a s + b s^2) u = u - 2 a s/(b s^2 + a s + 1) u
    As = np.array([[0.0, 1.0], [-1.0 / b, -a / b]])
    Bs = np.array([[0.0], [1.0]])
    Cs = np.array([[0.0, -2.0 * a / b]])
    A = np.zeros((2 * n, 2 * n))
    B = np.zeros((2 * n, 1))
    C = np.zeros((1, 2 * n))
    D = np.ones((1, 1))
    for k in range(n):   # section k is driven by the output of section k-1: C_prev z + D u
        sl = slice(2 * k, 2 * k + 2)
        A[sl, sl] = As
        if k == 0:
            B[sl] = Bs
        else:
            A[sl, :2 * k] = Bs @ C[:, :2 * k]
            B[sl] = Bs @ D
        C[:, sl] = Cs
    return A, B, C, D


@dataclass(frozen=True)
class HybridSystem:
    """``z' = A z + B a_g``; ``C`` gives outputs [r, x, F] (command, applied, force)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    n_dof: int

    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def max_real(self) -> float:
        return float(np.max(self.eigenvalues().real))


def hybrid_actuator(act: EMActuator, structure: Structure,
                    stiffness: float | None = None) -> EMActuator:
    """The actuator as the hybrid loop sees it: with k = 0 when the marked spring holds
    its suspension (then the spring, ``stiffness`` or the structure's, must be >= k)."""
    if not structure.suspension_in_spring:
        return act
    k = structure.physical_stiffness if stiffness is None else float(stiffness)
    if k < act.k * (1 - 1e-9):
        raise DesignError(f"the physical spring ({k:.6g} N/m) is softer than the actuator's "
                          f"own suspension ({act.k:.6g} N/m) it is said to hold; set "
                          "suspension_in_spring = false in the structure file if the "
                          "suspension comes on top of it")
    return replace(act, k=0.0)


def physical_specimen(structure: Structure, stiffness: float | None = None) -> Specimen:
    """The physical spring (and its physical damping) as a specimen on the actuator.

    ``stiffness`` overrides the spring's true stiffness (the structure's value is the
    estimate the numerical model was built with; it is removed from K either way).
    """
    if structure.physical is None or not structure.physical_dofs:
        raise DesignError("the structure has no physical spring; mark one with "
                          "physical_spring = i (chain) or physical_dofs (matrices)")
    k = structure.physical_stiffness if stiffness is None else float(stiffness)
    return Specimen(K=k, C=structure.physical_damping)


def hybrid_system(act: EMActuator, structure: Structure, kp: float, scheme: str = "ff_if",
                  k_i: float = 0.0, error_factor: float = 1.0,
                  true_stiffness: float | None = None, delay: float = 0.0) -> HybridSystem:
    """Assemble the hybrid loop (numerical substructure + actuator loop + I-modification).

    ``true_stiffness`` is the lab spring's actual stiffness when it differs from the
    structure's estimate (default: equal); ``delay`` (s) the loop delay on the coil
    voltage (Pade sections, see the module doc). A scan over Kp or K_I builds the
    :class:`HybridLoop` once and calls :meth:`HybridLoop.system` per gain (same numbers).
    """
    return HybridLoop.prepare(act, structure, scheme, error_factor,
                              true_stiffness).system(kp, k_i, delay)


@dataclass(frozen=True)
class HybridLoop:
    """The parts of the hybrid loop that do not depend on Kp, K_I or the delay.

    Built once by :meth:`prepare` (the actuator as the loop sees it, its plant with the
    specimen, the feedforward gains, the numerical substructure), so a scan over the
    gains does only the gain-dependent arithmetic and the eigenvalues.
    """

    n: int
    b: np.ndarray
    r: np.ndarray
    Kn: np.ndarray
    Minv: np.ndarray
    damp: np.ndarray
    ss: PlantSS
    g: FeedforwardGains

    @classmethod
    def prepare(cls, act: EMActuator, structure: Structure, scheme: str = "ff_if",
                error_factor: float = 1.0,
                true_stiffness: float | None = None) -> HybridLoop:
        """The gain-free parts for ``act`` on ``structure`` (a DesignError as
        :func:`hybrid_system` would raise it: no physical spring, unknown scheme, a
        spring softer than the suspension it holds)."""
        spec = physical_specimen(structure, true_stiffness)
        act = hybrid_actuator(act, structure, spec.K)
        M, Cn, Kn = structure.numerical()
        ss = plant_state_space(act, spec)
        est = physical_specimen(structure)   # what ff_r / ff_x assume: the estimate
        g = feedforward_gains(act, scheme, est, error_factor)
        feedback_row(act, 0.0, scheme, est, error_factor)   # checks the scheme
        Minv = np.linalg.inv(M)
        return cls(structure.n, structure.physical_vector(), structure.r, Kn, Minv,
                   -Minv @ Cn, ss, g)

    def system(self, kp: float, k_i: float = 0.0, delay: float = 0.0) -> HybridSystem:
        """The loop at gains ``kp``, ``k_i`` with the loop ``delay`` (s)."""
        base = self._undelayed(kp, k_i)
        if not delay > 0:
            return base
        return self._with_delay(base, kp, delay)

    def max_real_many(self, kp, k_i=0.0, delay: float = 0.0) -> np.ndarray:
        """``system(kp[j], k_i[j], delay).max_real()`` for every j (``kp`` and ``k_i``
        broadcast against each other): a gain scan's matrices built as one stack, the
        same arithmetic as :meth:`system`, and their eigenvalues found in one call per
        matrix size (the delay's Pade sections depend on the gain)."""
        kp, k_i = (np.atleast_1d(v).astype(float) for v in
                   np.broadcast_arrays(np.asarray(kp, float), np.asarray(k_i, float)))
        A = self._undelayed_stack(kp, k_i)
        if not delay > 0:
            return np.linalg.eigvals(A).real.max(axis=1) if len(kp) else np.zeros(0)
        sections = np.array([delay_sections(delay, w) for w in _omega_max_stack(A)])
        out = np.empty(len(kp))
        for m in np.unique(sections):
            idx = np.flatnonzero(sections == m)
            out[idx] = np.linalg.eigvals(self._delayed_stack(A[idx], kp[idx], delay,
                                                             int(m))).real.max(axis=1)
        return out

    def _undelayed_stack(self, kp: np.ndarray, k_i: np.ndarray) -> np.ndarray:
        """The state matrices of :meth:`_undelayed` for each (kp[j], k_i[j])."""
        n, b, ss, Minv = self.n, self.b, self.ss, self.Minv
        ky = self._feedback_stack(kp)
        na = ss.A.shape[0]
        A = np.zeros((len(kp), 2 * n + na, 2 * n + na))
        A[:, :n, n:2 * n] = np.eye(n)
        f_act = ss.C[1][None, :] - k_i[:, None] * ss.C[0][None, :]
        f_num = k_i[:, None] * b[None, :]
        A[:, n:2 * n, :n] = -Minv @ (self.Kn[None] + b[None, :, None] * f_num[:, None, :])
        A[:, n:2 * n, n:2 * n] = self.damp
        A[:, n:2 * n, 2 * n:] = -Minv @ (b[None, :, None] * f_act[:, None, :])
        A[:, 2 * n:, 2 * n:] = ss.A[None] + ss.B[None] @ (ky @ ss.C)[:, None, :]
        A[:, 2 * n:, :n] = ((kp + self.g.g_r)[:, None, None] * ss.B[None]) @ b[None, None, :]
        return A

    def _delayed_stack(self, base: np.ndarray, kp: np.ndarray, delay: float,
                       sections: int) -> np.ndarray:
        """The state matrices of :meth:`_with_delay` for undelayed ``base`` (a stack at
        gains ``kp``), all with the same number of Pade ``sections``."""
        n, ss = self.n, self.ss
        ky = self._feedback_stack(kp)
        k, N = base.shape[0], base.shape[1]
        U = np.zeros((k, N))
        U[:, :n] = (kp + self.g.g_r)[:, None] * self.b[None, :]
        U[:, 2 * n:] = ky @ ss.C
        Bu = np.zeros(N)
        Bu[2 * n:] = ss.B[:, 0]
        BuU = Bu[None, :, None] * U[:, None, :]
        A0 = base - BuU
        Ap, Bp, Cp, Dp = pade_chain(delay, sections)
        m = Ap.shape[0]
        A = np.zeros((k, N + m, N + m))
        A[:, :N, :N] = A0 + Dp[0, 0] * BuU
        A[:, :N, N:] = np.outer(Bu, Cp[0])
        A[:, N:, :N] = Bp[None, :, :1] @ U[:, None, :]
        A[:, N:, N:] = Ap
        return A

    def _feedback_stack(self, kp: np.ndarray) -> np.ndarray:
        """:meth:`_feedback` for each kp: (len(kp), 2)."""
        return np.stack([-kp + self.g.g_x, np.full_like(kp, self.g.g_F)], axis=1)

    def _feedback(self, kp: float) -> np.ndarray:
        """K_y of :func:`hid.models.loop.feedback_row` with the prepared gains."""
        return np.array([-kp + self.g.g_x, self.g.g_F])

    def _undelayed(self, kp: float, k_i: float) -> HybridSystem:
        n, b, ss, Minv = self.n, self.b, self.ss, self.Minv
        ky = self._feedback(kp)
        na = ss.A.shape[0]           # 3, or more with a lossy coil's branch states
        A = np.zeros((2 * n + na, 2 * n + na))
        A[:n, n:2 * n] = np.eye(n)
        # force fed back to the numerical model: F + K_I (b q - x)
        f_act = ss.C[1] - k_i * ss.C[0]          # on actuator states
        f_num = k_i * b                          # on q
        A[n:2 * n, :n] = -Minv @ (self.Kn + np.outer(b, f_num))
        A[n:2 * n, n:2 * n] = self.damp
        A[n:2 * n, 2 * n:] = -Minv @ np.outer(b, f_act)
        # actuator: z' = A_a z + B_a u, u = (Kp + g_r) b q + ky C_a z
        A[2 * n:, 2 * n:] = ss.A + ss.B @ (ky @ ss.C)[None, :]
        A[2 * n:, :n] = (kp + self.g.g_r) * ss.B @ b[None, :]
        B = np.zeros((2 * n + na, 1))
        B[n:2 * n, 0] = -self.r
        C = np.zeros((3, 2 * n + na))
        C[0, :n] = b
        C[1:, 2 * n:] = ss.C
        return HybridSystem(A, B, C, n)

    def _with_delay(self, base: HybridSystem, kp: float, delay: float) -> HybridSystem:
        """Cut the loop at the coil voltage u and put the Pade chain in between."""
        n, ss = self.n, self.ss
        ky = self._feedback(kp)
        N = base.A.shape[0]
        # u = U z (the control law on the undelayed states); base.A holds ss.B u in the rows
        U = np.zeros(N)
        U[:n] = (kp + self.g.g_r) * self.b
        U[2 * n:] = ky @ ss.C
        Bu = np.zeros(N)
        Bu[2 * n:] = ss.B[:, 0]
        A0 = base.A - np.outer(Bu, U)            # the plant without its voltage input
        w_max = _omega_max(base.A)
        Ap, Bp, Cp, Dp = pade_chain(delay, delay_sections(delay, w_max))
        m = Ap.shape[0]
        A = np.zeros((N + m, N + m))
        A[:N, :N] = A0 + Dp[0, 0] * np.outer(Bu, U)
        A[:N, N:] = np.outer(Bu, Cp[0])
        A[N:, :N] = Bp @ U[None, :]
        A[N:, N:] = Ap
        B = np.vstack([base.B, np.zeros((m, base.B.shape[1]))])
        C = np.hstack([base.C, np.zeros((base.C.shape[0], m))])
        return HybridSystem(A, B, C, n)


def _omega_max_stack(A: np.ndarray) -> np.ndarray:
    """:func:`_omega_max` of each matrix of a stack."""
    return np.abs(np.linalg.eigvals(A)).max(axis=1) if A.shape[1] else np.zeros(len(A))


def _omega_max(A: np.ndarray) -> float:
    """The highest natural frequency |lambda| of the loop without its control input."""
    return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
