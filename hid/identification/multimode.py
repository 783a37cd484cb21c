"""Several modes ringing at once: the matrix pencil, then one joint fit of their sum.

A free response of a linear structure is a sum of damped sinusoids,
``q(t) = sum_i Re[(b_i - j c_i) s_i^n e^{s_i t}] + q_0 + q_1 t`` with ``s_i = -a_i + j w_di``
in the measured quantity (n = 0, 1, 2: displacement, velocity, acceleration; see
:mod:`hid.identification.damped_sine`). It is found in three steps:

1. *Poles*: the matrix pencil (Y. Hua and T. K. Sarkar, "Matrix pencil method for
   estimating parameters of exponentially damped/undamped sinusoids in noise", IEEE
   Trans. ASSP 38(5), 1990) on a block-averaged copy of the segment's start. The model
   order is the number of singular values of the Hankel matrix above the largest one
   white noise alone would give, ``EDGE sigma (sqrt(rows) + sqrt(cols))``.
2. *Spurious poles rejected*: growing (negative damping) or too slow to complete
   MIN_CYCLES, an amplitude below AMP_SNR noise sigmas, two poles closer than their
   half-power bandwidths (one mode modelled twice: the weaker goes).
3. *Joint fit*: Levenberg-Marquardt least squares of the whole sum (analytic Jacobian,
   windows growing to the whole segment, as the single-mode fit); modes that end up
   growing, insignificant or merged are dropped and the rest refitted.

The covariance is ``s^2 (J^T J)^-1`` inflated for correlated residuals; when the
residuals are not noise-like (runs test) the Newey-West sandwich is used if larger
(:mod:`hid.identification.decay_uncertainty`), and ``std_basis`` says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize

from hid.identification import damped_sine as ds
from hid.identification import decay_uncertainty as du

#: at most this many modes are fitted together
MAX_MODES = 8
#: samples per period of the highest mode kept for the pencil, and at most this many
PER_PERIOD, PENCIL_SAMPLES = 10, 900
#: singular values above EDGE x the largest one of white noise count as signal
EDGE = 2.0
#: a mode's amplitude (measured quantity, at the segment start) must stand this many
#: noise sigmas clear (as a single decay's, hid.identification.decay.PEAK_SNR), and its
#: fitted amplitude this many standard errors
AMP_SNR, AMP_SIGNIFICANCE = 10.0, 5.0
#: a mode must complete this many cycles over the segment
MIN_CYCLES = 2.0
#: a decay rate below -NEGATIVE_SIGMAS standard errors is a growing, not a free, mode
NEGATIVE_SIGMAS = 3.0
#: the joint fit is redone at most this many times after dropping modes
MAX_REFITS = 4

__all__ = ["Mode", "ModeFit", "pencil", "fit_modes", "model", "jacobian"]


@dataclass
class Mode:
    """One mode of a joint fit: ``(a, w_d)`` with their 2x2 covariance, and ``(b, c)`` in m."""

    a: float
    omega_d: float
    b: float
    c: float
    cov: np.ndarray
    amplitude: float          # measured quantity at the segment start: |b - jc| |s|^n
    amplitude_std: float

    @property
    def omega_n(self) -> float:
        return float(np.hypot(self.omega_d, self.a))

    @property
    def f_n(self) -> float:
        return self.omega_n / (2 * np.pi)

    @property
    def zeta(self) -> float:
        return self.a / self.omega_n

    def std(self) -> dict[str, float]:
        """Standard errors of a, w_d, zeta, w_n (first-order propagation)."""
        a, wd, wn = self.a, self.omega_d, self.omega_n
        gz = np.array([wd ** 2, -a * wd]) / wn ** 3
        gw = np.array([a, wd]) / wn
        c = self.cov
        return {"decay_rate": float(np.sqrt(c[0, 0])), "omega_d": float(np.sqrt(c[1, 1])),
                "zeta": float(np.sqrt(gz @ c @ gz)), "omega_n": float(np.sqrt(gw @ c @ gw))}


@dataclass
class ModeFit:
    """A joint fit: the modes (lowest first), baseline ``(q0, q1)``, how it was chosen."""

    modes: list[Mode]
    p: np.ndarray                 # (a, w_d, b, c) per mode, then q0, q1
    cov: np.ndarray
    rms: float
    order: int                    # derivative order of the measured quantity
    singular_values: np.ndarray   # of the pencil's Hankel matrix, largest first
    noise_edge: float             # the largest singular value of noise alone
    pencil_order: int             # singular values above EDGE x noise_edge
    rejected: list[str] = field(default_factory=list)
    std_basis: str = "noise"
    whiteness: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        sv = self.singular_values[:2 * MAX_MODES + 4]
        return {"method": "matrix pencil (Hua & Sarkar 1990) + joint least squares of "
                          f"{len(self.modes)} damped sines", "n_modes": len(self.modes),
                "pencil_order": self.pencil_order,
                "singular_values": [float(v) for v in sv / max(sv[0], 1e-300)],
                "noise_edge": float(self.noise_edge / max(sv[0], 1e-300)),
                "rejected": list(self.rejected), "residual_rms": self.rms,
                "std_basis": self.std_basis}


def model(p: np.ndarray, t: np.ndarray, order: int) -> np.ndarray:
    """Sum of the modes' damped sines in the measured quantity plus offset and drift."""
    out = p[-2] + p[-1] * t
    for i in range((len(p) - 2) // 4):
        out = out + ds.oscillation(np.r_[p[4 * i:4 * i + 4], 0.0, 0.0], t, order)
    return out


def jacobian(p: np.ndarray, t: np.ndarray, order: int) -> np.ndarray:
    """d model / d p, one row per sample."""
    cols = [ds.jacobian(np.r_[p[4 * i:4 * i + 4], 0.0, 0.0], t, order)[:, :4]
            for i in range((len(p) - 2) // 4)]
    return np.column_stack([*cols, np.ones_like(t), t])


def pencil(y: np.ndarray, dt: float, sigma: float, max_order: int = 2 * MAX_MODES + 2):
    """(poles s, singular values, noise edge, order) of ``y`` by the matrix pencil.

    The order counts singular values above EDGE x the noise edge ``sigma (sqrt(rows) +
    sqrt(cols))`` (the largest singular value of a white-noise Hankel matrix)."""
    n = len(y)
    lp = n // 3
    hank = np.lib.stride_tricks.sliding_window_view(y, lp + 1)
    # right singular vectors from the (L+1)^2 Gram matrix: far cheaper than the SVD of
    # the tall Hankel matrix, and exact enough above the noise (sv ratio >> 1e-8)
    w, vec = np.linalg.eigh(hank.T @ hank)
    sv, vh = np.sqrt(np.maximum(w[::-1], 0.0)), vec[:, ::-1].T
    edge = sigma * (np.sqrt(hank.shape[0]) + np.sqrt(hank.shape[1]))
    m = int(min(np.sum(sv > EDGE * edge), max_order, lp))
    if m == 0:
        return np.zeros(0, complex), sv, edge, 0
    v = vh[:m].conj().T
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.linalg.eigvals(np.linalg.pinv(v[:-1]) @ v[1:])
        z = z[np.abs(z) > 1e-12]
        return np.log(z.astype(complex)) / dt, sv, edge, m


def linear_parts(t: np.ndarray, q: np.ndarray, poles: list[tuple[float, float]],
                 order: int) -> np.ndarray:
    """Best (b, c) of each mode and (q0, q1) for fixed poles ``(a, w_d)``: linear LS."""
    cols = []
    for a, wd in poles:
        e = complex(-a, wd) ** order * np.exp(complex(-a, wd) * t)
        cols += [e.real, e.imag]
    basis = np.column_stack([*cols, np.ones_like(t), t])
    lin = np.linalg.lstsq(basis, q, rcond=None)[0]
    p = []
    for i, (a, wd) in enumerate(poles):
        p += [a, wd, lin[2 * i], lin[2 * i + 1]]
    return np.r_[p, lin[-2:]]


def _amplitude(p: np.ndarray, i: int, order: int) -> float:
    a, wd, b, c = p[4 * i:4 * i + 4]
    return float(np.hypot(b, c) * np.hypot(a, wd) ** order)


def start(t: np.ndarray, q: np.ndarray, order: int, sigma: float, f_top: float):
    """Start parameters from the pencil with the spurious poles rejected:
    ``(p or None, singular values, noise edge, pencil order, rejected)``."""
    dt0 = float(t[1] - t[0])
    k = max(int(1.0 / (f_top * dt0 * PER_PERIOD)), 1)
    nb = min(len(q) // k, PENCIL_SAMPLES)
    y = q[: nb * k].reshape(nb, k).mean(axis=1)
    dt, span = k * dt0, float(t[-1] - t[0])
    s, sv, edge, m = pencil(y - y.mean(), dt, sigma / np.sqrt(k))
    rejected: list[str] = []
    keep = []
    for x in s[s.imag > 0]:
        f = x.imag / (2 * np.pi)
        if x.imag * span < 2 * np.pi * MIN_CYCLES or x.imag > 0.8 * np.pi / dt:
            rejected.append(f"{f:.4g} Hz: outside the band the segment resolves")
        elif x.real > 0.5 / (nb * dt):
            rejected.append(f"{f:.4g} Hz: negative damping (zeta {x.real / abs(x):.3g})")
        else:
            keep.append((max(-x.real, 1e-6 * x.imag), x.imag))
    keep = sorted(keep, key=lambda x: x[1])[: MAX_MODES * 2]
    if not keep:
        return None, sv, edge, m, rejected
    p = linear_parts(t, q, keep, order)
    p, more = _reject(p, None, order, sigma)
    n = (len(p) - 2) // 4
    if n > MAX_MODES:                      # the strongest MAX_MODES
        amp = [_amplitude(p, i, order) for i in range(n)]
        top = sorted(np.argsort(amp)[::-1][:MAX_MODES])
        more += [f"{p[4 * i + 1] / (2 * np.pi):.4g} Hz: beyond the {MAX_MODES} strongest"
                 for i in range(n) if i not in top]
        p = linear_parts(t, q, [(p[4 * i], p[4 * i + 1]) for i in top], order)
    return (p if len(p) > 2 else None), sv, edge, m, rejected + more


def _reject(p: np.ndarray, cov: np.ndarray | None, order: int, sigma: float):
    """Drop modes below the noise, growing or modelled twice; (p, reasons).

    With ``cov`` the joint fit's significance is used (amplitude and decay rate in
    standard errors), else the pencil start's amplitude against the noise."""
    n = (len(p) - 2) // 4
    why: dict[int, str] = {}
    for i in range(n):
        a, wd = p[4 * i], p[4 * i + 1]
        f, amp = wd / (2 * np.pi), _amplitude(p, i, order)
        if not wd > 0:
            why[i] = f"{f:.4g} Hz: no oscillation"
        elif amp < AMP_SNR * sigma:
            why[i] = f"{f:.4g} Hz: amplitude {amp:.3g} below {AMP_SNR:g} noise sigmas"
        elif cov is not None and a < -NEGATIVE_SIGMAS * np.sqrt(max(cov[4 * i, 4 * i], 0)):
            why[i] = f"{f:.4g} Hz: negative damping (zeta {a / np.hypot(a, wd):.3g})"
        elif cov is not None and not amp > AMP_SIGNIFICANCE * _amp_std(p, cov, i, order):
            why[i] = f"{f:.4g} Hz: amplitude not significant"
    for i in range(n):
        for j in range(i + 1, n):
            if i in why or j in why:
                continue
            wi, wj = np.hypot(*p[4 * i:4 * i + 2]), np.hypot(*p[4 * j:4 * j + 2])
            if abs(p[4 * i + 1] - p[4 * j + 1]) < abs(p[4 * i]) + abs(p[4 * j]):
                weak = i if _amplitude(p, i, order) / wi ** order < \
                    _amplitude(p, j, order) / wj ** order else j
                why[weak] = (f"{p[4 * weak + 1] / (2 * np.pi):.4g} Hz: within the "
                             "half-power bandwidth of a stronger pole (one mode, not two)")
    keep = [i for i in range(n) if i not in why]
    out = np.r_[[p[4 * i + k] for i in keep for k in range(4)], p[-2:]]
    return out, [why[i] for i in sorted(why)]


def _amp_std(p: np.ndarray, cov: np.ndarray, i: int, order: int) -> float:
    """Standard error of mode i's amplitude |b - jc| w_n^n (first order)."""
    a, wd, b, c = p[4 * i:4 * i + 4]
    wn, r = np.hypot(a, wd), np.hypot(b, c)
    if r == 0:
        return float("inf")
    g = np.array([order * r * wn ** (order - 2) * a, order * r * wn ** (order - 2) * wd,
                  b / r * wn ** order, c / r * wn ** order])
    blk = cov[4 * i:4 * i + 4, 4 * i:4 * i + 4]
    return float(np.sqrt(max(g @ blk @ g, 0.0)))


def _solve(t: np.ndarray, q: np.ndarray, p: np.ndarray, order: int) -> np.ndarray:
    """Least squares over windows growing (x GROWTH) from 8 periods of the lowest mode."""
    wd_min = min(p[1:-2:4])
    n = len(t)
    m = min(n, max(int(8 * 2 * np.pi / wd_min / (t[1] - t[0])), 64))
    while True:
        tt, qq = t[:m], q[:m]
        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                sol = optimize.least_squares(
                    lambda x, tt=tt, qq=qq: model(x, tt, order) - qq, p,
                    jac=lambda x, tt=tt, qq=qq: jacobian(x, tt, order), method="lm",
                    x_scale="jac", max_nfev=100 * len(p))
        except ValueError:          # a step to non-finite residuals: keep the last p
            return p
        if np.all(np.isfinite(sol.x)):
            p = sol.x
        if m >= n:
            return p
        m = min(n, int(m * ds.GROWTH))


def covariance(t: np.ndarray, q: np.ndarray, p: np.ndarray, order: int):
    """(covariance, residual rms, basis, whiteness) of the joint fit's parameters."""
    res = q - model(p, t, order)
    jac = jacobian(p, t, order)
    s2 = float(res @ res) / max(len(t) - len(p), 1)
    try:
        cov = np.linalg.inv(jac.T @ jac) * s2 * ds.colour_factor(res)
    except np.linalg.LinAlgError:
        cov = np.full((len(p), len(p)), np.nan)
    white = du.runs_test(res)
    basis = "noise"
    if not white["white"]:
        period = int(2 * np.pi / min(p[1:-2:4]) / (t[1] - t[0]))
        lags = du.correlation_length(res, period)
        try:
            with np.errstate(all="ignore"):
                rob = du.sandwich(jac, res, lags)
        except np.linalg.LinAlgError:
            rob = None
        white["lags"] = lags
        if rob is not None and np.all(np.isfinite(rob)) and \
                np.all(np.diag(rob) >= 0) and np.trace(rob) > np.trace(cov):
            cov, basis = rob, "robust"
    return cov, float(np.sqrt(s2)), basis, white


def fit_modes(t: np.ndarray, q: np.ndarray, order: int, sigma: float,
              f_top: float) -> ModeFit | None:
    """The joint fit of every mode below ``f_top`` (Hz) ringing in segment ``q``
    (samples at times ``t`` from its start); None if no mode stands above the noise."""
    p, sv, edge, m, rejected = start(t, q, order, sigma, f_top)
    if p is None:
        return None
    for _ in range(MAX_REFITS):
        p = _solve(t, q, p, order)
        cov, rms, basis, white = covariance(t, q, p, order)
        kept, why = _reject(p, cov, order, sigma)
        if not why:
            break
        rejected += why
        if len(kept) <= 2:
            return None
        p = linear_parts(t, q, list(zip(kept[0:-2:4], kept[1:-2:4], strict=True)), order)
    idx = np.argsort(p[1:-2:4])
    modes = [Mode(float(p[4 * i]), float(p[4 * i + 1]), float(p[4 * i + 2]),
                  float(p[4 * i + 3]), np.array(cov[4 * i:4 * i + 2, 4 * i:4 * i + 2]),
                  _amplitude(p, i, order), _amp_std(p, cov, i, order)) for i in idx]
    return ModeFit(modes, p, cov, rms, order, sv, edge, m, rejected, basis, white)


def oscillation(fit: ModeFit, i: int, t: np.ndarray) -> np.ndarray:
    """Mode ``i``'s damped sine alone (measured quantity)."""
    md = fit.modes[i]
    return ds.oscillation(np.array([md.a, md.omega_d, md.b, md.c, 0.0, 0.0]), t, fit.order)
