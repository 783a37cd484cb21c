"""Spectral estimators behind FRF estimation: Welch cross spectra and period-synchronous
averaging of periodic (multisine) records, streamed block by block.

Spectra use ``X = rfft(window * x_segment)`` and ``S_xy = E[conj(X) Y]``. Welch gives
``H1 = S_xy / S_xx`` (or ``H2 = S_yy / S_yx``) and the coherence; the periodic estimator
keeps the mean spectrum of each period and its spread, so every line carries its own
noise (co)variance. :mod:`hid.identification.frf_estimation` turns these into FRFs.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.fft
from scipy import signal

from hid.errors import DataFormatError

WINDOWS = ("hann", "hamming", "blackman", "flattop", "boxcar")
#: lines whose stimulus power is within this factor of the strongest are "excited"
EXCITED_REL_POWER = 1e-4
#: a period whose deviation from the mean exceeds this many times the noise is a transient
TRANSIENT_RATIO = 3.0
#: the stimulus repeats if successive periods differ by less than this (relative rms; a
#: wrong period gives differences of order one, read-back noise a few per mille)
PERIODIC_TOL = 0.05
#: per-line noise (co)variances of a periodic estimate are averaged over this many
#: neighbouring excited lines (1 = no smoothing)
VAR_SMOOTH_LINES = 9
#: the most periods whose spectra are kept for the start-transient test
KEEP_PERIODS = 8


def window_of(name: str, n: int) -> np.ndarray:
    """The periodic (FFT) window ``name`` of length ``n``; an unknown name is an error."""
    if name not in WINDOWS:
        raise DataFormatError(f"window '{name}' is not one of {', '.join(WINDOWS)}")
    return signal.get_window(name, n, fftbins=True)


# -- Welch ----------------------------------------------------------------------------
@dataclass
class WelchSpectra:
    """Running Welch sums: auto and cross spectra of one input and its outputs."""

    sxx: np.ndarray
    syy: np.ndarray          # (n_out, nf)
    sxy: np.ndarray          # (n_out, nf) complex
    n: int
    seg_power: list[float]   # power of the first output per segment (transient test)
    psd: np.ndarray          # (n_ch, nf): all channels, for the Nyquist test


def welch_spectra(blocks: Iterable[dict], inp: str, outs: list[str], nperseg: int,
                  window: str = "hann", overlap: float = 0.5) -> WelchSpectra:
    """Accumulate auto and cross spectra over overlapping windowed segments, block by block."""
    win = window_of(window, nperseg)
    step = max(int(round(nperseg * (1 - overlap))), 1)
    nf = nperseg // 2 + 1
    acc = WelchSpectra(np.zeros(nf), np.zeros((len(outs), nf)), np.zeros((len(outs), nf), complex),
                 0, [], np.zeros((len(outs) + 1, nf)))
    carry = np.empty((len(outs) + 1, 0))
    for blk in blocks:
        buf = np.concatenate([carry, np.vstack([blk[inp]] + [blk[o] for o in outs])], axis=1)
        nseg = (buf.shape[1] - nperseg) // step + 1 if buf.shape[1] >= nperseg else 0
        if nseg > 0:
            _welch_add(acc, buf, nseg, nperseg, step, win)
        carry = buf[:, nseg * step:]
    return acc


def _welch_add(acc: WelchSpectra, buf: np.ndarray, nseg: int, nperseg: int, step: int,
               win: np.ndarray) -> None:
    view = np.lib.stride_tricks.sliding_window_view(buf, nperseg, axis=1)[:, ::step][:, :nseg]
    segs = view - view.mean(axis=-1, keepdims=True)
    spec = scipy.fft.rfft(segs * win, axis=-1)          # (n_ch, nseg, nf)
    x = spec[0]
    p = spec.real ** 2 + spec.imag ** 2
    acc.psd += p.sum(axis=1)
    acc.sxx += p[0].sum(axis=0)
    acc.syy += p[1:].sum(axis=1)
    acc.sxy += np.einsum("sf,osf->of", np.conj(x), spec[1:])
    acc.seg_power.extend(p[1].sum(axis=-1).tolist() if len(p) > 1 else [])
    acc.n += nseg


def welch_frf(acc: WelchSpectra, estimator: str = "H1") -> tuple[np.ndarray, ...]:
    """(H, coherence, variance) per output from accumulated spectra."""
    sxy, sxx, syy = acc.sxy, acc.sxx[None, :], acc.syy
    with np.errstate(divide="ignore", invalid="ignore"):
        coh = np.clip(np.abs(sxy) ** 2 / (sxx * syy), 0.0, 1.0)
        h = sxy / sxx if estimator == "H1" else syy / np.conj(sxy)
        var = np.abs(h) ** 2 * (1 - coh) / (np.maximum(coh, 1e-12) * max(acc.n, 1))
    return h, np.nan_to_num(coh), np.nan_to_num(var, nan=np.inf, posinf=np.inf)


# -- periodic ---------------------------------------------------------------------------
@dataclass
class PeriodicSpectra:
    """Running mean and co-moments of the spectra of whole periods (channel 0 = input)."""

    n: int
    mean: np.ndarray          # (n_ch, nf) complex mean spectrum over periods
    com: np.ndarray           # (n_ch, n_ch, nf) complex co-moment sum (F_i - m_i) conj(F_j - m_j)
    first: np.ndarray         # (k, n_ch, nf) spectra of the first periods
    first_used: int           # how many of `first` are merged into mean/com


def _merge(acc: PeriodicSpectra | None, spec: np.ndarray) -> PeriodicSpectra:
    """Chan's parallel update of mean and co-moments with a batch of period spectra."""
    nb = spec.shape[0]
    mb = spec.mean(axis=0)
    d = spec - mb
    cb = np.einsum("pif,pjf->ijf", d, np.conj(d))
    if acc is None or acc.n == 0:
        first = acc.first if acc is not None else np.empty((0,) + spec.shape[1:], complex)
        return PeriodicSpectra(nb, mb, cb, first, acc.first_used if acc else 0)
    n = acc.n + nb
    delta = mb - acc.mean
    com = acc.com + cb + np.einsum("if,jf->ijf", delta, np.conj(delta)) * (acc.n * nb / n)
    return PeriodicSpectra(n, acc.mean + delta * (nb / n), com, acc.first, acc.first_used)


def periodic_spectra(blocks: Iterable[dict], roles: list[str], period: int) -> PeriodicSpectra:
    """Per-period spectra averaged synchronously (no window, no leakage), block by block.

    The first :data:`KEEP_PERIODS` periods are held back for the transient test and merged
    by :func:`drop_transients`.
    """
    acc: PeriodicSpectra | None = None
    first: list[np.ndarray] = []
    carry = np.empty((len(roles), 0))
    for blk in blocks:
        buf = np.concatenate([carry, np.vstack([blk[r] for r in roles])], axis=1)
        k = buf.shape[1] // period
        if k:
            spec = scipy.fft.rfft(buf[:, :k * period].reshape(len(roles), k, period), axis=-1)
            spec = spec.transpose(1, 0, 2)                  # (k, n_ch, nf)
            take = min(KEEP_PERIODS - len(first), k) if len(first) < KEEP_PERIODS else 0
            first.extend(spec[:take])
            if k > take:
                acc = _merge(acc, spec[take:])
        carry = buf[:, k * period:]
    nf = period // 2 + 1
    kept = np.array(first) if first else np.empty((0, len(roles), nf), complex)
    if acc is None:
        acc = PeriodicSpectra(0, np.zeros((len(roles), nf), complex),
                        np.zeros((len(roles), len(roles), nf), complex), kept, 0)
    acc.first = kept
    return acc


def noise_variance(com: np.ndarray, n: int) -> np.ndarray:
    """Per-channel, per-line variance of one period's spectrum, (n_ch, nf)."""
    return np.real(np.einsum("iif->if", com)) / max(n - 1, 1)


def drop_transients(acc: PeriodicSpectra, excited: np.ndarray) -> tuple[PeriodicSpectra, int]:
    """Leading held-back periods that deviate from the steady state are dropped.

    Each held-back period is compared with the mean and variance of all the *other*
    periods (leave-one-out, so a transient does not hide itself by inflating the
    variance). Returns the accumulator with the steady held-back periods merged and the
    number of transient periods dropped.
    """
    kept = acc.first
    if len(kept) == 0:
        return acc, 0
    full = _merge(acc, kept) if acc.n else _merge(None, kept)
    n = full.n
    if n < 4:
        out = full
        out.first, out.first_used = kept, len(kept)
        return out, 0
    mean = full.mean[:, excited]
    m2 = np.real(np.einsum("iif->if", full.com))[:, excited]
    score = []
    for x in kept[:, :, excited]:
        mean_o = (n * mean - x) / (n - 1)
        m2_o = m2 - np.real((x - mean_o) * np.conj(x - mean))
        # a noise-free channel (the command read back digitally) has round-off variance
        var_o = np.maximum(m2_o / (n - 2), 1e-12 * np.abs(mean_o) ** 2 + 1e-300)
        score.append(float(np.mean(np.abs(x - mean_o) ** 2 / var_o)))
    n_drop = 0
    while n_drop < len(kept) - 1 and score[n_drop] > TRANSIENT_RATIO:
        n_drop += 1
    steady = kept[n_drop:]
    out = _merge(acc, steady) if acc.n else _merge(None, steady)
    out.first, out.first_used = kept, len(steady)
    return out, n_drop


def excited_lines(mean_x: np.ndarray) -> np.ndarray:
    """Indices of lines (excluding DC) the stimulus excites."""
    p = np.abs(mean_x) ** 2
    p[0] = 0.0
    return np.flatnonzero(p > EXCITED_REL_POWER * p.max())


def periodic_frf(acc: PeriodicSpectra, excited: np.ndarray) -> tuple[np.ndarray, ...]:
    """(H, coherence, variance) per output at the excited lines; channel 0 is the input.

    ``var(H) = (C_yy + |H|^2 C_xx - 2 Re(conj(H) C_yx)) / (n |X|^2)`` with the per-period
    (co)variances C (errors-in-variables to first order).
    """
    n = acc.n
    m = acc.mean[:, excited]
    c = _smooth_lines(acc.com[:, :, excited] / max(n - 1, 1))
    x = m[0]
    h = m[1:] / x
    cyy = np.real(np.einsum("iif->if", c[1:, 1:]))
    cyx = c[1:, 0]
    var = (cyy + np.abs(h) ** 2 * np.real(c[0, 0]) - 2 * np.real(np.conj(h) * cyx)) / (
        max(n, 1) * np.abs(x) ** 2)
    sxx = np.abs(x) ** 2 + np.real(c[0, 0])
    syy = np.abs(m[1:]) ** 2 + cyy
    sxy = np.conj(x) * m[1:] + np.conj(c[1:, 0])
    coh = np.clip(np.abs(sxy) ** 2 / (sxx * syy), 0, 1)
    if n < 2:
        var = np.full_like(var, np.nan)
    return h, coh, var


def _smooth_lines(c: np.ndarray, width: int | None = None) -> np.ndarray:
    """Moving average of (co)variances over neighbouring excited lines.

    Sensor noise spectra are smooth, while a sample variance from a few periods scatters
    (chi-square with 2(n-1) dof); weights from scattered variances cost efficiency (about
    (n-2)/(n-3) in variance) and bias the normalised residuals. Averaging over
    :data:`VAR_SMOOTH_LINES` lines removes most of that scatter.
    """
    width = VAR_SMOOTH_LINES if width is None else width
    if width <= 1 or c.shape[-1] < 2 * width:
        return c
    from scipy.ndimage import uniform_filter1d

    return uniform_filter1d(c.real, width, axis=-1, mode="nearest") + 1j * uniform_filter1d(
        c.imag, width, axis=-1, mode="nearest")


def distortion(acc: PeriodicSpectra, excited: np.ndarray) -> dict[str, Any] | None:
    """Output energy at non-excited lines inside the excited band, over the noise level."""
    if acc.n < 2 or len(excited) < 2:
        return None
    lines = np.arange(excited[0], excited[-1] + 1)
    free = np.setdiff1d(lines, excited)
    if len(free) == 0:
        return None
    var_mean = noise_variance(acc.com, acc.n)[1:, free] / acc.n
    ratio = np.abs(acc.mean[1:, free]) ** 2 / np.maximum(var_mean, 1e-300)
    out: dict[str, Any] = {"ratio": ratio.mean(axis=1).tolist(), "n_lines": int(len(free))}
    exc_level = np.mean(np.abs(acc.mean[1:, excited]) ** 2, axis=1)
    out["level_db"] = (10 * np.log10(np.mean(np.abs(acc.mean[1:, free]) ** 2, axis=1)
                                     / exc_level)).tolist()
    return out


def detect_period(x: np.ndarray, max_lag: int | None = None) -> int | None:
    """Smallest lag (samples) at which ``x`` repeats (normalised autocorrelation > 0.99)."""
    x = np.asarray(x, float) - np.mean(x)
    n = len(x)
    if n < 64 or not np.any(x):
        return None
    f = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(np.abs(f) ** 2)[:n]
    ac /= ac[0] * (n - np.arange(n)) / n
    max_lag = max_lag or n // 2
    cand = np.flatnonzero(ac[16:max_lag] > 0.99)
    if len(cand) == 0:
        return None
    i = cand[0] + 16
    j = i
    while j + 1 < max_lag and ac[j + 1] > ac[j]:
        j += 1
    return int(j)


def repeats(x: np.ndarray, period: int) -> bool:
    """True if the first two periods of ``x`` agree to :data:`PERIODIC_TOL` (relative rms)."""
    if len(x) < 2 * period:
        return False
    a, b = x[:period], x[period:2 * period]
    scale = np.sqrt(np.mean((x - x.mean()) ** 2)) or 1.0
    return bool(np.sqrt(np.mean((a - b) ** 2)) / scale < PERIODIC_TOL)
