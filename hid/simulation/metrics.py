"""Metrics of a hybrid run: tracking, delay, energy error, FRFs.

* tracking error ``e = r - x`` (target minus measured applied displacement): RMS, peak.
* delay of x behind r: the lag of the cross-correlation maximum, refined to a fraction
  of a sample by a parabola through the peak and its neighbours.
* energy error (eq 7.2): the energy the tracking error puts into the hybrid system,
  ``E = int F_fb (dx - dr) = int F_fb (x' - r') dt`` with F_fb the force fed back to the
  numerical substructure. The specimen absorbs ``int F dx`` while the numerical model
  is given ``-int F_fb dr``; for a spring and an actuator lagging by delta this is
  ``pi k A^2 omega delta`` per cycle, positive (energy added, destabilising), and zero
  for perfect tracking. Trapezoidal rule on the samples.
* FRF from ground acceleration to a displacement: ratio of spectra at the lines of a
  periodic multisine (whole periods after the first), else Welch H1.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from hid.datasets.recording import FRF


def delay_estimate(r: np.ndarray, x: np.ndarray, h: float, max_lag_s: float = 0.1) -> float:
    """Delay (s) of x behind r from the cross-correlation peak with sub-sample refinement."""
    r = np.asarray(r, float) - np.mean(r)
    x = np.asarray(x, float) - np.mean(x)
    if not np.any(r) or not np.any(x):
        return 0.0
    n = len(r)
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    cc = np.fft.irfft(np.fft.rfft(x, nfft) * np.conj(np.fft.rfft(r, nfft)), nfft)
    m = max(2, min(n - 1, int(round(max_lag_s / h))))
    lags = np.r_[np.arange(0, m + 1), np.arange(-m, 0)]
    vals = np.r_[cc[:m + 1], cc[-m:]]
    k = int(np.argmax(vals))
    lag = lags[k]
    y0, y1, y2 = cc[(lag - 1) % nfft], cc[lag % nfft], cc[(lag + 1) % nfft]
    den = y0 - 2 * y1 + y2
    frac = 0.5 * (y0 - y2) / den if den != 0 else 0.0
    return float((lag + np.clip(frac, -0.5, 0.5)) * h)


def tracking(r: np.ndarray, x: np.ndarray, h: float) -> dict[str, float]:
    """RMS and peak of r - x (m) and the delay of x behind r (s)."""
    e = np.asarray(r) - np.asarray(x)
    if e.size == 0:
        return {"rms_error": 0.0, "peak_error": 0.0, "delay": 0.0}
    return {"rms_error": float(np.sqrt(np.mean(e * e))), "peak_error": float(np.max(np.abs(e))),
            "delay": delay_estimate(r, x, h)}


def energy_error(F_fb: np.ndarray, r: np.ndarray, x: np.ndarray) -> float:
    """int F_fb (dx - dr), trapezoidal (J); positive = energy added by tracking error."""
    F = np.asarray(F_fb, float)
    if F.size < 2:
        return 0.0
    d = np.diff(np.asarray(x, float) - np.asarray(r, float))
    return float(np.sum(0.5 * (F[1:] + F[:-1]) * d))


def structure_frf(M, C, K, r_g, freq_hz, dof: int) -> np.ndarray:
    """Exact X_dof / a_g of M u'' + C u' + K u = -M r a_g (relative displacement)."""
    M, C, K = (np.asarray(a, float) for a in (M, C, K))
    out = np.empty(len(freq_hz), complex)
    load = -M @ np.asarray(r_g, float)
    for j, f in enumerate(np.asarray(freq_hz, float)):
        w = 2 * np.pi * f
        out[j] = np.linalg.solve(K - w * w * M + 1j * w * C, load)[dof]
    return out


def frf_estimate(ag: np.ndarray, y: np.ndarray, h: float, lines_hz=None,
                 period: float | None = None,
                 name: str = "") -> FRF:
    """FRF y/ag: at multisine lines over whole periods after the first, else Welch H1."""
    ag, y = np.asarray(ag, float), np.asarray(y, float)
    if lines_hz is not None and period:
        P = int(round(period / h))
        nper = len(ag) // P
        if nper >= 2:
            seg = slice(P, nper * P)  # drop the first period (transient)
            A = np.fft.rfft(ag[seg].reshape(nper - 1, P), axis=1).mean(axis=0)
            Y = np.fft.rfft(y[seg].reshape(nper - 1, P), axis=1).mean(axis=0)
            k = np.rint(np.asarray(lines_hz) * period).astype(int)
            return FRF(np.asarray(lines_hz, float), Y[k] / A[k], "ground_acceleration",
                       "displacement", name=name)
    nper = min(len(ag), max(256, int(round(10.0 / h))))
    f, Pxy = signal.csd(ag, y, fs=1 / h, nperseg=nper)
    _, Pxx = signal.welch(ag, fs=1 / h, nperseg=nper)
    keep = Pxx > 1e-12 * np.max(Pxx)
    return FRF(f[keep], Pxy[keep] / Pxx[keep], "ground_acceleration", "displacement",
               name=name)
