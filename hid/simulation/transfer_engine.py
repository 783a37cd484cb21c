"""The per-sample engine of every transfer-system / vRTHS loop (converters, quantisation,
noise, the force fed back late), compiled by numba; single runs and batches alike.

The loop is :class:`~hid.simulation.rths_loop.LoopSetup` (assembled from a
:class:`~hid.models.loop_blocks.LoopDescription` by :func:`hid.simulation.loop.assemble`).
Every block is linear, so the state is modal: each mode of the plant, the numerical
substructure, the pre-compensator, the feedback and the feedforward is a first-order
recursion ``w <- lam w + input`` (of a conjugate pair only the mode with positive
imaginary part, its weight doubled). One sample k::

    xm, fe   = plant outputs (state at k; strictly proper)
    xm~, fe~ = A/D (noise, +-range saturation, quantisation) of xm, fe
    d        = xag1_k + x1 of the numerical substructure (state at k): the target
    r = PRE(d);  u = FB(r - xm~) + FF(r);  u~ = D/A(u)   (displacement units)
    plant    <- u~;  numerical substructure <- fe_in = fe~ delayed by m + alpha samples

The modal step of the one engine (:mod:`hid.simulation.loop_kernel`,
:mod:`hid.simulation.modal_step`) runs it; the sums run in the order of the modal
loop this engine replaced, so its results are the old ones bit for bit (the golden tests).
A batch (perturbed plants, Monte-Carlo draws) is the kernel once per setup: the runs need
not share their mode counts, delay or converters, and each stops on its own divergence
(|xm| < :data:`~hid.simulation.rths_loop.DIVERGED` at the end of every
:data:`~hid.simulation.rths_loop.CHECK_EVERY` samples; NaN from the sample it failed on).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.errors import SimulationError
from hid.simulation.rths_loop import (
    CHECK_EVERY,
    DIVERGED,
    DiscreteSS,
    LoopResult,
    LoopSetup,
    modal,
)

#: the blocks of the modal state, in order (their ids in hid.simulation.modal_step)
BLOCKS = ("plant", "numerical", "pre", "feedback", "feedforward")


def _slots(b: DiscreteSS | None, rows: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lam, complex?, weights (slots, rows)) of a block's kept modes: a real mode with its
    weight c, of a conjugate pair the mode with positive imaginary part, weight 2c."""
    if b is None or b.order == 0:
        return np.zeros(0, complex), np.zeros(0, bool), np.zeros((0, rows), complex)
    lam, c = modal(b)
    keep = ~(lam.imag < -1e-13 * np.abs(lam))
    cplx = ~(np.abs(lam.imag) <= 1e-13 * np.abs(lam))
    w = (c[:rows] * np.where(cplx, 2.0, 1.0)[None, :]).T
    lam = np.where(cplx, lam, lam.real + 0j)
    w = np.where(cplx[:, None], w, w.real + 0j)
    return lam[keep], cplx[keep], w[keep]


@dataclass(frozen=True)
class ModalLoop:
    """The kernel's arrays of one LoopSetup (module doc)."""

    lr: np.ndarray
    li: np.ndarray
    cx: np.ndarray
    W: np.ndarray          # (slots, 2 rows, re / im)
    offs: np.ndarray
    dgain: np.ndarray
    ff: bool
    m: int
    fpar: np.ndarray
    conv: bool
    cpar: np.ndarray

    @classmethod
    def of(cls, s: LoopSetup) -> ModalLoop:
        num = DiscreteSS(s.numerical.A, s.numerical.B, s.numerical.C[:1], s.numerical.D[:1])
        parts = [_slots(s.plant, 2), _slots(num, 1), _slots(s.pre, 1),
                 _slots(s.feedback, 1), _slots(s.feedforward, 1)]
        lam = np.concatenate([p[0] for p in parts])
        W = np.zeros((len(lam), 2, 2))
        i = 0
        for _, _, w in parts:
            k, r = w.shape
            W[i:i + k, :r, 0], W[i:i + k, :r, 1] = w.real, w.imag
            i += k
        offs = np.r_[0, np.cumsum([len(p[0]) for p in parts])].astype(np.int64)
        ff = s.feedforward is not None
        dgain = np.array([s.pre.D[0, 0], s.feedback.D[0, 0],
                          s.feedforward.D[0, 0] if ff else 0.0], float)
        m = int(np.floor(s.delay_samples + 1e-12))
        alpha = s.delay_samples - m
        c = s.converters
        conv = c is not None      # the volts round trip even without saturation, as before
        cpar = np.array([1.0 / s.disp_v, s.disp_v, 1.0 / s.force_v, s.force_v,
                         c.range_v if c else 0.0, 1.0 / c.lsb if c else 0.0,
                         c.lsb if c else 0.0, float(bool(c and c.saturate)),
                         float(bool(c and c.quantise))])
        return cls(lam.real.copy(), lam.imag.copy(), np.concatenate([p[1] for p in parts]),
                   W, offs, dgain, ff, m, np.array([1.0 - alpha, alpha, alpha > 1e-12], float),
                   conv, cpar)


def _inputs(n: int, a: np.ndarray | None, name: str) -> np.ndarray:
    if a is None:
        return np.zeros(n)
    a = np.ascontiguousarray(a, float)
    if a.shape != (n,):
        raise SimulationError(f"{name}: {a.shape} samples for a record of {n}; give one "
                              f"value per sample")
    return a


def run_loop(s: LoopSetup, xag1: np.ndarray, noise_x: np.ndarray | None = None,
             noise_f: np.ndarray | None = None) -> LoopResult:
    """Run the loop over ``len(xag1)`` samples (xag1: the target's ground-motion share)."""
    from hid.simulation.loop_kernel import kernel, no_flat

    if not s.delay_samples >= 0.0:
        raise SimulationError(f"delay_samples = {s.delay_samples}: the force can only be fed "
                              f"back late (0 or more samples)")
    f = ModalLoop.of(s)
    xag1 = np.ascontiguousarray(xag1, float).ravel()
    n = len(xag1)
    Z = np.empty((5, n))                          # xm~, fe~, fe_in, d, u~
    S = len(f.lr)
    zr, zi, hist = np.zeros(S), np.zeros(S), np.zeros(f.m + 2)
    nx, nf = _inputs(n, noise_x, "noise_x"), _inputs(n, noise_f, "noise_f")
    tr = (zr, zi, hist, f.lr, f.li, f.cx, f.W, f.offs, f.dgain, f.ff, xag1, nx, nf, f.m,
          f.fpar, f.conv, f.cpar)
    with np.errstate(all="ignore"):
        stop = int(kernel(tr, no_flat(), True, 0, n, DIVERGED, CHECK_EVERY, _NO_INDEX,
                          _NO_INDEX, Z))
    stop = n if stop < 0 else stop
    Z[:, stop:] = np.nan
    return LoopResult(*Z, stop)


#: the flat step's state indices (checked, recorded): none in a modal run
_NO_INDEX = np.zeros(0, np.int64)



def run_loop_batch(setups: list[LoopSetup], xag1: np.ndarray,
                   noise_x: np.ndarray | None = None, noise_f: np.ndarray | None = None
                   ) -> list[LoopResult]:
    """Every setup's run (``xag1``, noises of shape (runs, n)), one kernel call each."""
    xag1 = np.asarray(xag1, float)

    def row(a, i):
        return None if a is None else np.asarray(a, float)[i]

    return [run_loop(s, xag1[i], row(noise_x, i), row(noise_f, i))
            for i, s in enumerate(setups)]
