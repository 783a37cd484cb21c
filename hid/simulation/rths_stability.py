"""Stability of the discrete hybrid loop: closed-loop matrix, loop gain, critical delay.

The loop of :mod:`hid.simulation.rths_loop` without noise and converters is linear. Its
state-transition matrix (:func:`closed_loop_matrix`, built by stepping the loop's
equations on unit vectors) gives the spectral radius; its loop gain on the unit circle
(:func:`loop_gain`, characteristic equation ``1 + L = 0`` with the break at the
measured force) gives the loop's delay margin: the extra pure delay on fe at which the controlled
loop becomes marginal, phase margin / crossover frequency (the smallest over all
crossovers), :func:`loop_delay_margin`.

That margin belongs to the controlled loop (transfer system and controller included).
The benchmark's PSI is a property of the partition alone:
:mod:`hid.simulation.partition_psi`.
"""

from __future__ import annotations

import numpy as np
from scipy import optimize

from hid.simulation.loop_linear import linear_map, spectral_radius
from hid.simulation.rths_loop import DiscreteSS, LoopSetup

#: frequency grid (Hz) on which the loop gain is searched for crossovers
LOOP_FREQS = np.geomspace(0.05, 2000.0, 4000)


def loop_setup_radius(setup: LoopSetup) -> float:
    """Largest |eigenvalue| of the linear closed loop (as hid.simulation.loop.loop_radius)."""
    return spectral_radius(closed_loop_matrix(setup))


def closed_loop_matrix(s: LoopSetup, delay_samples: float | None = None) -> np.ndarray:
    """The loop's state-transition matrix without noise and converters.

    The force fed back is ``delay_samples`` (default the setup's) late: ``m`` whole samples
    and a fraction ``alpha`` by linear interpolation, as :func:`run_loop` feeds it
    (``fin_k = (1 - alpha) fe_(k-m) + alpha fe_(k-m-1)``). Read off the loop's step by
    :func:`hid.simulation.loop.linear_map`.
    """
    step, n, _ = loop_step(s, delay_samples)
    return linear_map(lambda z, w: step(z, w)[:n], n, 3)[0][:n, :n]


#: the recorded values of one sample, after the loop's states in :func:`loop_step`
REGISTERS = ("xm_meas", "fe_meas", "fe_in", "target", "command")


def loop_step(s: LoopSetup, delay_samples: float | None = None):
    """``(step, n, sizes)``: the loop's sample without converters as a map of its flat state
    (n states: the blocks, then the force history) and the inputs ``w = [xag1, nx, nf]``
    (the target's ground-motion share, the sensor noises), returning the next state
    followed by the sample's :data:`REGISTERS`."""
    delay = s.delay_samples if delay_samples is None else float(delay_samples)
    m = int(np.floor(delay + 1e-12))
    alpha = delay - m
    if alpha <= 1e-12:
        alpha = 0.0
    blocks = [s.plant, s.numerical, s.pre, s.feedback] + (
        [s.feedforward] if s.feedforward is not None else [])
    sizes = [b.order for b in blocks] + [m + (1 if alpha else 0)]
    offs = np.r_[0, np.cumsum(sizes)]

    def step(x: np.ndarray, w) -> np.ndarray:
        z = [x[offs[i]:offs[i + 1]] for i in range(len(sizes))]
        zp, zn, zP, zB = z[:4]
        xm, fe = s.plant.C @ zp
        xmm, fem = xm + w[1], fe + w[2]
        d = w[0] + (s.numerical.C @ zn)[0]
        r = (s.pre.C @ zP).sum() + s.pre.D[0, 0] * d
        e = r - xmm
        u = (s.feedback.C @ zB).sum() + s.feedback.D[0, 0] * e
        new = [None] * len(sizes)
        if s.feedforward is not None:
            zF = z[4]
            u += (s.feedforward.C @ zF).sum() + s.feedforward.D[0, 0] * r
            new[4] = s.feedforward.A @ zF + s.feedforward.B[:, 0] * r
        hist = np.r_[fem, z[-1]]                    # fe_k, fe_(k-1), ...
        fin = (1 - alpha) * hist[m] + (alpha * hist[m + 1] if alpha else 0.0)
        new[0] = s.plant.A @ zp + s.plant.B[:, 0] * u
        new[1] = s.numerical.A @ zn + s.numerical.B[:, 0] * fin
        new[2] = s.pre.A @ zP + s.pre.B[:, 0] * d
        new[3] = s.feedback.A @ zB + s.feedback.B[:, 0] * e
        new[-1] = hist[:sizes[-1]]
        return np.concatenate(new + [np.array([xmm, fem, fin, d, u])])

    return step, int(offs[-1]), sizes


def loop_gain(s: LoopSetup, freq_hz: np.ndarray, delay_samples: float | None = None
              ) -> np.ndarray:
    """L(e^{jwh}) with the closed loop's characteristic equation 1 + L = 0."""
    z = np.exp(1j * 2 * np.pi * np.asarray(freq_hz, float) * s.h)
    Px = _fr(s.plant, z, 0)
    Pf = _fr(s.plant, z, 1)
    Gn = _fr(s.numerical, z, 0)
    pre, fb = _fr(s.pre, z, 0), _fr(s.feedback, z, 0)
    ff = _fr(s.feedforward, z, 0) if s.feedforward is not None else 0.0
    m = s.delay_samples if delay_samples is None else delay_samples
    T = Pf * pre * (fb + ff) / (1 + fb * Px)
    return -Gn * T * z ** (-float(m))


def _fr(b: DiscreteSS, z: np.ndarray, row: int) -> np.ndarray:
    if b.order == 0:
        return np.full(len(z), b.D[row, 0], complex)
    # solve (zI - A) x = B per frequency via the eigen-decomposition
    lam, V = np.linalg.eig(b.A)
    cv = (b.C[row] @ V)
    bv = np.linalg.solve(V, b.B[:, 0])
    return (cv * bv / (z[:, None] - lam[None, :])).sum(axis=1) + b.D[row, 0]


def loop_delay_margin(s: LoopSetup, freq_hz: np.ndarray = LOOP_FREQS) -> float:
    """The loop's delay margin (s): the extra pure delay on fe, beyond the loop's own,
    at which the controlled discrete loop is marginal (0 for an unstable loop)."""
    if loop_setup_radius(s) >= 1.0:
        return 0.0
    L = loop_gain(s, freq_hz)
    mag = np.abs(L)
    idx = np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0)
    if not len(idx):
        return float("inf")
    taus = []
    for i in idx:
        # the crossing frequency exactly (brentq on log|L|), then the phase there
        f = optimize.brentq(lambda x: np.log(np.abs(loop_gain(s, np.array([x]))[0])),
                            freq_hz[i], freq_hz[i + 1], xtol=1e-12, rtol=1e-12)
        Lc = loop_gain(s, np.array([f]))[0]
        pm = np.mod(np.angle(Lc) + np.pi, 2 * np.pi)
        taus.append(pm / (2 * np.pi * f))
    return float(min(taus))
