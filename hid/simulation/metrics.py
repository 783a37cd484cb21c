"""Metrics of a hybrid run: tracking, delay, energy error, FRFs.

* tracking error ``e = r - x`` (target minus measured applied displacement): RMS, peak.
* delay of x behind r: the integer lag of the cross-correlation maximum, refined by a
  least-squares fit of ``x ~ g r(t - tau)``.
* energy error (eq 7.2): the work the tracking error adds to the numerical substructure,
  ``E = -int (F_fb - F_ideal) dr``, with F_fb the force fed back (measured force plus
  I-modification) and ``F_ideal`` the force the specimen would give at the target r
  (perfect tracking). The numerical model receives the work ``-int F_fb dr`` from the
  physical part; subtracting the perfectly tracked share leaves the error. For a spring
  and an actuator lagging by delta it is ``pi k A^2 sin(omega delta)`` per cycle
  (eq 7.2: ``pi k A^2 omega delta`` for small delta): positive = energy added
  (destabilising, the negative damping ``c_eq = -k delta``); an over-compensating
  I-modification makes it negative. Trapezoidal rule on the samples.
* FRF from ground acceleration to a displacement: ratio of spectra at the lines of a
  periodic multisine (whole periods after the first), else Welch H1.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from hid.data.recording import FRF

#: integer lags either side of the correlation peak that the least-squares fit checks
LS_SEARCH = 12


def _integer_lag(r: np.ndarray, x: np.ndarray, max_lag: int) -> int:
    """Lag (samples) of the unbiased cross-correlation maximum of x against r."""
    n = len(r)
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    cc = np.fft.irfft(np.fft.rfft(x, nfft) * np.conj(np.fft.rfft(r, nfft)), nfft)
    lags = np.r_[np.arange(0, max_lag + 1), np.arange(-max_lag, 0)]
    vals = np.r_[cc[:max_lag + 1], cc[-max_lag:]] / (n - np.abs(lags))
    return int(lags[int(np.argmax(vals))])


def delay_estimate(r: np.ndarray, x: np.ndarray, h: float, max_lag_s: float = 0.1) -> float:
    """Delay (s) of x behind r: cross-correlation peak, then sub-sample least squares.

    The integer lag comes from the cross-correlation; the fraction maximises the fit of
    ``x ~ g r(t - tau)`` (linear interpolation of r, any gain g) within a sample of it.
    The fit is used because low-frequency records have a flat correlation peak that
    spectral leakage shifts by a good fraction of a sample.
    """
    from scipy.optimize import minimize_scalar

    r = np.asarray(r, float) - np.mean(r)
    x = np.asarray(x, float) - np.mean(x)
    n = len(r)
    if n < 4 or not np.any(r) or not np.any(x):
        return 0.0
    m = max(2, min(n // 2, int(round(max_lag_s / h))))
    k = _integer_lag(r, x, m)
    t = np.arange(n, dtype=float)
    span = LS_SEARCH + 1
    keep = slice(abs(k) + span + 1, n - abs(k) - span - 1)
    if keep.stop - keep.start < 4:
        return float(k * h)

    def cost(lag):
        rs = np.interp(t - lag, t, r)[keep]
        xs = x[keep]
        return -(xs @ rs) ** 2 / max(rs @ rs, 1e-300)

    # a flat correlation peak may put the integer lag a few samples off: scan, then refine
    cands = np.arange(k - LS_SEARCH, k + LS_SEARCH + 1)
    k = int(cands[int(np.argmin([cost(c) for c in cands]))])
    best = minimize_scalar(cost, bounds=(k - 1.0, k + 1.0), method="bounded",
                           options={"xatol": 1e-4})
    return float(best.x * h)


def tracking(r: np.ndarray, x: np.ndarray, h: float) -> dict[str, float]:
    """RMS and peak of r - x (m) and the delay of x behind r (s)."""
    e = np.asarray(r) - np.asarray(x)
    if e.size == 0:
        return {"rms_error": 0.0, "peak_error": 0.0, "delay": 0.0}
    return {"rms_error": float(np.sqrt(np.mean(e * e))), "peak_error": float(np.max(np.abs(e))),
            "delay": delay_estimate(r, x, h)}


def energy_history(F_fb: np.ndarray, r: np.ndarray, F_ideal: np.ndarray) -> np.ndarray:
    """Cumulative ``-int (F_fb - F_ideal) dr`` (J) at every sample, trapezoidal."""
    d = np.asarray(F_fb, float) - np.asarray(F_ideal, float)
    if d.size < 2:
        return np.zeros(d.size)
    inc = -0.5 * (d[1:] + d[:-1]) * np.diff(np.asarray(r, float))
    return np.r_[0.0, np.cumsum(inc)]


def energy_error(F_fb: np.ndarray, r: np.ndarray, F_ideal: np.ndarray) -> float:
    """``-int (F_fb - F_ideal) dr`` (J); positive = energy added by the tracking error."""
    E = energy_history(F_fb, r, F_ideal)
    return float(E[-1]) if E.size else 0.0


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
