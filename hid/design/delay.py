"""Pure time delay in the loop: exact limits, delay margin, and the thesis's robust test.

The delay tau sits on the coil-voltage command (amplifier and sensor delays lumped), so
the characteristic equation is ``P(s) + e^{-s tau} N(s; Kp) = 0`` with
``N = fb0 + Kp fb1`` (:class:`hid.models.loop.LoopPolys`), ``L = N / P``.

* **Delay margin** at Kp (Nyquist): at every crossover |L(jw)| = 1 (roots of the real
  polynomial |N(jw)|^2 - |P(jw)|^2) the delay that puts the locus through -1 is
  ``((arg L(jw) - pi) mod 2 pi) / w``; the margin is the smallest. The plant is strictly
  proper in N/P (retarded), so a loop stable at tau = 0 stays stable for tau < margin.
* **Kp_max(tau)** (phase condition): ``Kp Bl + fb0(jw) = -P(jw) e^{j w tau}`` needs
  ``Im(P(jw) e^{jw tau} + fb0(jw)) = 0``; each root w gives a candidate Kp, and the limit
  is the smallest candidate above the lower bound at which the margin drops to tau.
* **Thesis test** (eq 3.25-3.27): ``|H_cl(jw) W(jw)| < 1`` with ``W = tau s / (1 + tau s)``
  and H_cl the scheme's delay-free x/r. W is the relative error of a first-order lag, not
  of e^{-s tau} (``|e^{-jw tau} - 1|`` reaches 2, |W| < 1), so the test is not a proof of
  robustness to the delay. The sufficient small-gain test for the delay is
  ``|T(jw)| |e^{-jw tau} - 1| < 1`` with T = N/(P + N) the complementary sensitivity of
  the loop the delay is in. All three are reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from hid.design.routh import _jw, is_hurwitz
from hid.models.loop import LoopPolys
from hid.models.polynomial import padd

#: frequency grid for the phase condition and the robust tests, rad/s (log spaced)
N_GRID = 4000
#: relative step either side of a limit used to confirm it
CONFIRM = 1e-6


def loop_gain(lp: LoopPolys, kp: float, w: np.ndarray) -> np.ndarray:
    """L(jw) = N(jw)/P(jw) at ``kp``."""
    s = 1j * np.asarray(w, dtype=float)
    return np.polyval(padd(lp.fb0, kp * lp.fb1), s) / np.polyval(lp.plant, s)


def crossover_frequencies(lp: LoopPolys, kp: float) -> np.ndarray:
    """Positive w with |L(jw)| = 1."""
    n = len(lp.plant) - 1
    qn, qp = _jw(padd(lp.fb0, kp * lp.fb1), n), _jw(lp.plant, n)
    mag2 = lambda q: np.polyadd(np.polymul(q.real, q.real), np.polymul(q.imag, q.imag))  # noqa: E731
    poly = np.trim_zeros(np.polysub(mag2(qn), mag2(qp)), "f")
    if len(poly) < 2:
        return np.array([])
    r = np.roots(poly)
    scale = max(1.0, float(np.max(np.abs(r))))
    r = r[np.abs(r.imag) <= 1e-7 * scale].real
    return np.unique(r[r > 0])


def delay_margin(lp: LoopPolys, kp: float) -> float:
    """Largest delay (s) the loop at ``kp`` tolerates; 0 if unstable without delay."""
    if not bool(is_hurwitz(lp.char_poly(kp))):
        return 0.0
    wc = crossover_frequencies(lp, kp)
    if len(wc) == 0:
        return float("inf")
    phase = np.angle(loop_gain(lp, kp, wc))
    return float(np.min(np.mod(phase - np.pi, 2 * np.pi) / wc))


def stable_with_delay(lp: LoopPolys, kp: float, tau: float) -> bool:
    return delay_margin(lp, kp) > tau


def _omega_grid(lp: LoopPolys, tau: float) -> np.ndarray:
    wn = np.abs(np.roots(lp.plant))
    top = max(float(np.max(wn)) if len(wn) else 1.0, 1.0) * 100 + 40 * np.pi / tau
    return np.logspace(-2, np.log10(top), N_GRID)


def phase_condition_gains(lp: LoopPolys, tau: float) -> np.ndarray:
    """Candidate Kp where a root of ``P + e^{-s tau} N`` sits on the imaginary axis."""
    if len(np.trim_zeros(lp.fb1, "f")) > 1:
        return _phase_condition_gains_dynamic(lp, tau)
    w = _omega_grid(lp, tau)

    def f(wi):
        s = 1j * wi
        return np.imag(np.polyval(lp.plant, s) * np.exp(s * tau) + np.polyval(lp.fb0, s))

    vals = f(w)
    out = []
    for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
        wi = brentq(f, w[i], w[i + 1], xtol=1e-12, rtol=1e-13)
        s = 1j * wi
        z = np.polyval(lp.plant, s) * np.exp(s * tau) + np.polyval(lp.fb0, s)
        out.append(-z.real / float(lp.fb1[-1]))
    return np.sort(np.asarray(out))


def _phase_condition_gains_dynamic(lp: LoopPolys, tau: float) -> np.ndarray:
    """:func:`phase_condition_gains` when the Kp term is a polynomial (a lossy coil's
    Z_e denominator): Kp = -(P e^{s tau} + fb0) / fb1 real at s = jw."""
    w = _omega_grid(lp, tau)

    def z(wi):
        s = 1j * wi
        return (np.polyval(lp.plant, s) * np.exp(s * tau) + np.polyval(lp.fb0, s)) \
            * np.conj(np.polyval(lp.fb1, s))

    def f(wi):
        return np.imag(z(wi))

    vals = f(w)
    out = []
    for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
        wi = brentq(f, w[i], w[i + 1], xtol=1e-12, rtol=1e-13)
        out.append(-z(wi).real / abs(np.polyval(lp.fb1, 1j * wi)) ** 2)
    return np.sort(np.asarray(out))


def kp_max_delay(lp: LoopPolys, tau: float, kp_lo: float = 0.0) -> float:
    """Largest Kp keeping the loop stable with delay ``tau`` (phase condition, confirmed
    by the delay margin); NaN when no Kp above ``kp_lo`` is stable."""
    cands = phase_condition_gains(lp, tau)
    for kp in cands[cands > kp_lo]:
        below, above = kp * (1 - CONFIRM), kp * (1 + CONFIRM)
        if stable_with_delay(lp, below, tau) and not stable_with_delay(lp, above, tau):
            return float(kp)
    return float("nan")


@dataclass(frozen=True)
class RobustStability:
    """Thesis test, small-gain test and exact delay margin at one Kp and delay."""

    omega: np.ndarray
    thesis_curve: np.ndarray        # |H_cl W|, W = tau s / (1 + tau s)
    small_gain_curve: np.ndarray    # |T| |e^{-jw tau} - 1|
    tau: float
    kp: float
    delay_margin: float

    @property
    def thesis_peak(self) -> float:
        return float(np.max(self.thesis_curve))

    @property
    def small_gain_peak(self) -> float:
        return float(np.max(self.small_gain_curve))

    def verdicts(self) -> dict[str, bool]:
        return {"thesis": self.thesis_peak < 1, "small_gain": self.small_gain_peak < 1,
                "exact": self.tau < self.delay_margin}

    def disagreement(self) -> str:
        v = self.verdicts()
        if len(set(v.values())) == 1:
            return "the thesis test, the small-gain test and the exact margin agree"
        parts = [f"{k}: {'stable' if ok else 'not robust'}" for k, ok in v.items()]
        why = ("the thesis weight tau s/(1 + tau s) models a first-order lag, not the "
               "delay; the small-gain test is only sufficient; the margin is exact")
        return "; ".join(parts) + f" ({why})"


def robust_stability(lp: LoopPolys, num_r: np.ndarray, den: np.ndarray, kp: float,
                     tau: float, omega: np.ndarray | None = None) -> RobustStability:
    """Evaluate eq 3.27 with the scheme's x/r, the small-gain test and the margin."""
    w = np.logspace(-1, np.log10(40 * np.pi / tau), N_GRID) if omega is None else omega
    s = 1j * w
    h_cl = np.polyval(num_r, s) / np.polyval(den, s)
    weight = tau * s / (1 + tau * s)
    lg = loop_gain(lp, kp, w)
    t = lg / (1 + lg)
    return RobustStability(w, np.abs(h_cl * weight), np.abs(t) * np.abs(np.exp(-s * tau) - 1),
                           tau, kp, delay_margin(lp, kp))
