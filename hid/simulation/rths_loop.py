"""The discrete real-time hybrid loop: numerical substructure, controller, transfer system.

One sample k of the loop (h = 1 / rate)::

    xm, fe  = plant outputs (state at k; strictly proper)
    xm~, fe~ = A/D (noise, +-range saturation, quantisation) of xm, fe
    d       = x1 of the numerical substructure (state at k) : the target
    r       = PRE(d);  u = FB(r - xm~) + FF(r);  u~ = D/A(u)   (displacement units)
    plant   <- ZOH step with u~
    numerical substructure <- RK4 step with fe_in = fe~ delayed by m + alpha samples

This module holds the loop as data: its blocks (:class:`DiscreteSS`, their modal form
:func:`modal`), the converters, the :class:`LoopSetup` that
:func:`hid.simulation.loop.assemble` builds from a loop description, and the
:class:`LoopResult` of a run. The compiled engine :mod:`hid.simulation.transfer_engine`
runs it (one run or a batch), :mod:`hid.simulation.rths_stability` analyses it and
:mod:`hid.simulation.rths_linear` is its linear fast path.

The ground-acceleration share of the target is linear and open-loop, so it is computed
beforehand (:func:`numerical_ag_response`) and added inside the loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.simulation.lti_fast import modes

#: an |xm| beyond this (m) stops the loop: the run diverged
DIVERGED = 1.0
#: samples between divergence checks
CHECK_EVERY = 1024


@dataclass(frozen=True)
class DiscreteSS:
    """``z+ = A z + B u``, ``y = C z + D u`` with one input and one or more outputs."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @classmethod
    def make(cls, A, B, C, D) -> DiscreteSS:
        A = np.atleast_2d(np.asarray(A, float))
        n = A.shape[0]
        B = np.asarray(B, float).reshape(n, 1)
        C = np.asarray(C, float).reshape(-1, n)
        D = np.asarray(D, float).reshape(C.shape[0], 1)
        return cls(A, B, C, D)

    @classmethod
    def gain(cls, k: float) -> DiscreteSS:
        return cls(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[k]]))

    @property
    def order(self) -> int:
        return self.A.shape[0]

    def freqresp(self, z: np.ndarray) -> np.ndarray:
        """Output 0 at the points ``z`` of the unit circle."""
        out = np.full(len(z), self.D[0, 0], complex)
        if self.order:
            lam, c = modal(self)
            out += (c[0][None, :] / (z[:, None] - lam[None, :])).sum(axis=1)
        return out


def modal(b: DiscreteSS) -> tuple[np.ndarray, np.ndarray]:
    """``lam`` and output weights ``c`` with ``w <- lam w + u``, ``y = c @ w + D u``."""
    if b.order == 0:
        return np.zeros(0, complex), np.zeros((b.C.shape[0], 0), complex)
    lam, V, Vinv = modes(b.A)
    beta = (Vinv @ b.B).ravel()
    keep = np.abs(beta) > 1e-14 * max(np.max(np.abs(beta)), 1e-300)
    c = (b.C @ V) * beta[None, :]
    return lam[keep], c[:, keep]


@dataclass(frozen=True)
class Converters:
    """A/D and D/A: saturation at +-range (V) and quantisation to ``bits``."""

    bits: int = 18
    range_v: float = 3.8
    saturate: bool = True
    quantise: bool = True

    @property
    def lsb(self) -> float:
        return 2 * self.range_v / 2 ** self.bits


@dataclass(frozen=True)
class LoopSetup:
    """Everything the per-sample loop needs (discrete, at step h)."""

    h: float
    plant: DiscreteSS          # u -> [xm, fe]
    numerical: DiscreteSS      # fe_in -> [x1, x2, ..., xn] (negative sign included)
    pre: DiscreteSS
    feedback: DiscreteSS
    feedforward: DiscreteSS | None = None
    converters: Converters | None = None
    disp_v: float = 7.89e-3    # m per V (displacement channel and command)
    force_v: float = 1096.0    # N per V
    delay_samples: float = 1.0  # fe_in = fe~ delayed by this (integer + fraction)


@dataclass
class LoopResult:
    """Time histories of one loop run (SI); ``stopped_at`` < n means it diverged."""

    xm_meas: np.ndarray
    fe_meas: np.ndarray
    fe_in: np.ndarray
    target: np.ndarray
    command: np.ndarray
    stopped_at: int

    @property
    def diverged(self) -> bool:
        return self.stopped_at < len(self.xm_meas)


def numerical_ag_response(Phi: np.ndarray, G0: np.ndarray, Gm: np.ndarray, G1: np.ndarray,
                          C: np.ndarray, ag: np.ndarray) -> np.ndarray:
    """Outputs ``C z`` of the RK4 recursion driven by the ground acceleration alone.

    ``ag`` is sampled at the loop rate; the half-step value is the mean of neighbours.
    """
    from hid.simulation.lti_fast import dlsim_modal

    ag = np.asarray(ag, float)
    nxt = np.r_[ag[1:], ag[-1]]
    drive = np.column_stack([ag, 0.5 * (ag + nxt), nxt])
    B = np.column_stack([G0[:, 0], Gm[:, 0], G1[:, 0]])
    return dlsim_modal(Phi, B, C, np.zeros((C.shape[0], 3)), drive)


def numerical_fe_response(num: DiscreteSS, fe_in: np.ndarray) -> np.ndarray:
    """All outputs of the numerical substructure driven by the delayed force alone."""
    from hid.simulation.lti_fast import dlsim_modal

    return dlsim_modal(num.A, num.B, num.C, np.zeros((num.C.shape[0], 1)), fe_in)


def zoh(A, B, C, D, h: float) -> DiscreteSS:
    """Exact zero-order-hold discretisation (:func:`hid.models.sampling.zoh`) of the
    diagonally balanced system (:func:`hid.models.sampling.balance`)."""
    from hid.models.sampling import balance, discretise

    return DiscreteSS.make(*discretise(*balance(A, B, C), D, h, "zoh"))
