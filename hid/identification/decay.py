"""Free-decay (CURRENT OFF) analysis: log decrement (thesis eq 5.1) and a damped-sinusoid fit.

In current-off mode the coil is open, so the moving part obeys ``m x'' + c_m x' + k x = 0``:
``x(t) = e^{-a t} (B cos w_d t + C sin w_d t) + x_0 + x_1 t`` with the decay rate
``a = c_m / (2 m) = zeta w_n`` and ``w_d = w_n sqrt(1 - zeta^2)``. The offset ``x_0`` and
drift ``x_1`` absorb the LVDT rest position, which moves between tests (thesis 5.2.3.6).

Eq 5.1 prints the small-damping form ``zeta = ln(u_i/u_{i+n}) / (2 pi n)``; the exact
relation for peaks one damped period apart is ``delta = 2 pi zeta / sqrt(1 - zeta^2)``, so
``zeta = delta / sqrt(4 pi^2 + delta^2)`` with ``delta = ln(u_i/u_{i+n}) / n``. Both are
reported. A Coulomb (dry friction) decay has a linear envelope instead of an exponential
one; :func:`analyse_decay` says which fits the peak amplitudes better.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize, signal

from hid.datasets.recording import Recording
from hid.errors import ConvergenceError, DataFormatError
from hid.models.electromagnetic import mechanics_from_poles

#: a peak counts for the log decrement only if it stands this many noise sigmas clear
PEAK_SNR = 10.0
#: the log decrement uses peaks this far above the noise (a peak in noise is biased up by
#: about one sigma, so a 50-sigma peak biases zeta by < 1 % over a few cycles)
LOGDEC_SNR = 50.0
#: at least this many peaks (of one polarity) are needed to measure a decay
MIN_PEAKS = 3
#: one envelope model wins only if its residual sum of squares is below this fraction of
#: the other's; otherwise the envelope is 'undetermined'
ENVELOPE_MARGIN = 0.5
#: activity threshold in noise sigmas of the smoothed velocity
ACTIVITY_SNR = 6.0


@dataclass
class DecayFit:
    """One analysed free decay: data, fitted curve, envelope and the estimates."""

    t: np.ndarray                 # s, time of each sample (from the segment start)
    data: np.ndarray              # m, measured displacement
    fit: np.ndarray               # m, fitted damped sinusoid with offset and drift
    envelope: np.ndarray          # m, fitted exponential envelope amplitude (about the baseline)
    baseline: np.ndarray          # m, fitted offset + drift
    t_start: float                # s, start of the segment in the recording's time
    omega_d: float                # rad/s
    decay_rate: float             # 1/s, a = zeta * omega_n
    std: dict[str, float]         # standard errors of omega_d, decay_rate, zeta, omega_n
    offset: float                 # m
    drift: float                  # m/s
    zeta_logdec: float            # exact log-decrement damping ratio
    zeta_eq51: float              # eq 5.1's small-damping form
    n_cycles: int                 # cycles spanned by the log decrement
    peaks_t: np.ndarray           # s, times of the envelope points used
    peaks_u: np.ndarray           # m, their amplitudes about the baseline
    envelope_kind: str            # 'viscous' or 'coulomb'
    envelope_rss: dict[str, float]
    residual_rms: float           # m
    noise_rms: float              # m, estimated sensor noise
    recording: str = ""
    added_mass: float = 0.0       # kg on the moving part during this decay

    @property
    def omega_n(self) -> float:
        return float(np.hypot(self.omega_d, self.decay_rate))

    @property
    def zeta(self) -> float:
        return self.decay_rate / self.omega_n

    @property
    def f_d(self) -> float:
        return self.omega_d / (2 * np.pi)

    def summary(self) -> dict[str, Any]:
        return {"recording": self.recording, "t_start": self.t_start,
                "duration": float(self.t[-1] - self.t[0]),
                "f_d_hz": self.f_d, "f_n_hz": self.omega_n / (2 * np.pi), "zeta": self.zeta,
                "decay_rate": self.decay_rate, "std": dict(self.std),
                "zeta_logdec": self.zeta_logdec, "zeta_eq5_1": self.zeta_eq51,
                "n_cycles": self.n_cycles, "offset_m": self.offset, "drift_m_per_s": self.drift,
                "envelope": self.envelope_kind, "envelope_rss": dict(self.envelope_rss),
                "residual_rms_m": self.residual_rms, "noise_rms_m": self.noise_rms,
                "added_mass_kg": self.added_mass}


@dataclass
class DecayAnalysis:
    """Several decays: each fit, their mean and spread, and c_m, k for a given mass."""

    decays: list[DecayFit] = field(default_factory=list)

    def _stat(self, name: str) -> tuple[float, float]:
        v = np.array([getattr(d, name) for d in self.decays])
        return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else float("nan")

    def mechanical(self, m: float) -> dict[str, float]:
        """c_m = 2 m a and k = m w_n^2 from the mean decay, for a known moving mass m."""
        a, _ = self._stat("decay_rate")
        wn, _ = self._stat("omega_n")
        c_m, k = mechanics_from_poles(m, a, wn)
        return {"c_m": c_m, "k": k}

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"n": len(self.decays), "decays": [d.summary() for d in
                                                                self.decays]}
        for name in ("omega_n", "zeta", "decay_rate", "zeta_logdec"):
            mean, spread = self._stat(name)
            out[name] = {"mean": mean, "spread": spread}
        return out


def noise_sigma(x: np.ndarray) -> float:
    """Sensor noise std from the second difference (a slow signal hardly contributes)."""
    d2 = x[2:] - 2 * x[1:-1] + x[:-2]
    return float(np.median(np.abs(d2 - np.median(d2))) / 0.6745 / np.sqrt(6.0))


def dominant_frequency(x: np.ndarray, fs: float) -> float:
    """Frequency (Hz) of the largest spectral line above the lowest bins."""
    n = len(x)
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(n)))
    f = np.fft.rfftfreq(n, 1 / fs)
    lo = max(2, int(np.ceil(0.05 * n / fs)))
    return float(f[lo + np.argmax(spec[lo:])])


def _moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    n = max(int(n), 1)
    return np.convolve(x, np.ones(n) / n, mode="same")


def find_segments(x: np.ndarray, fs: float) -> list[tuple[int, int]]:
    """Sample ranges [start, stop) of free decays: oscillation bursts of >= 1.5 cycles.

    A segment starts at the release (the largest excursion at the burst onset) and runs
    until the next burst or the end of the recording.
    """
    f0 = dominant_frequency(np.diff(x), fs)  # the velocity spectrum ignores holds and drift
    period = fs / f0
    v = _moving_mean(np.gradient(x) * fs, period / 8)
    r = np.sqrt(_moving_mean(v ** 2, period))
    quiet = np.sort(r)[: max(len(r) // 5, 1)]
    thr = max(ACTIVITY_SNR * float(np.median(quiet)), 0.05 * float(r.max()))
    active = np.r_[False, r > thr, False]
    edges = np.flatnonzero(np.diff(active.astype(int)))
    bursts = [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True)
              if b - a >= 1.5 * period]
    segs = []
    for i, (a, _b) in enumerate(bursts):
        lo = max(a - int(period), 0)
        base = np.median(x[min(_b, len(x) - 1):]) if _b < len(x) else np.median(x)
        hi = _first_swing(x[:_b] - base, a)
        if hi >= _b:  # motion that never swings through the rest position: a push
            continue
        peak = lo + int(np.argmax(np.abs(x[lo:hi] - base)))
        # a hold before the release is not part of the free response: start where the
        # motion departs from the held value (any start after the release fits exactly)
        sig = noise_sigma(x)
        held = x[max(peak - 20, 0):peak + 1]
        level = float(np.median(held))
        moved = np.flatnonzero(np.abs(x[peak:hi] - level) > 2 * ACTIVITY_SNR * sig)
        is_hold = len(held) > 5 and np.std(held) < 2 * sig
        start = peak + (int(moved[0]) if len(moved) and is_hold else 0)
        stop = bursts[i + 1][0] - int(period) if i + 1 < len(bursts) else len(x)
        segs.append((start, max(stop, start + 1)))
    return segs


def _first_swing(dev: np.ndarray, a: int) -> int:
    """Index where the first swing after the release crosses the rest position.

    The release is the largest excursion before that crossing, even when the actuator
    was pushed there slowly (a ramp) and held: the burst of motion then starts with the
    push, more than a period before the release. The crossing is taken once |dev| has
    reached half its burst maximum, so noise around the rest position does not count.
    """
    seg = dev[a:]
    if len(seg) < 2:
        return len(dev)
    big = np.flatnonzero(np.abs(seg) >= 0.5 * np.max(np.abs(seg)))
    j = int(big[0])
    flips = np.flatnonzero(np.sign(seg[j:]) != np.sign(seg[j]))
    return a + j + int(flips[0]) if len(flips) else len(dev)


def _peaks(t: np.ndarray, u: np.ndarray, period_n: float, floor: float):
    """Both-polarity peaks of u (baseline removed) above ``floor``, parabolically refined."""
    out_t, out_u = [], []
    for sign in (1.0, -1.0):
        idx, _ = signal.find_peaks(sign * u, distance=max(int(0.7 * period_n), 1))
        for i in idx:
            if i <= 0 or i >= len(u) - 1:
                continue
            y0, y1, y2 = sign * u[i - 1], sign * u[i], sign * u[i + 1]
            den = y0 - 2 * y1 + y2
            dx = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            amp = y1 - 0.25 * (y0 - y2) * dx
            if amp > floor:
                out_t.append(t[i] + dx * (t[1] - t[0]))
                out_u.append(sign * amp)
    order = np.argsort(out_t)
    return np.asarray(out_t)[order], np.asarray(out_u)[order]


def _initial(t: np.ndarray, u: np.ndarray, fs: float, sigma: float) -> tuple[float, float]:
    """(a, w_d) from the peak spacing and the log decrement of the positive peaks."""
    f0 = dominant_frequency(u, fs)
    pt, pu = _peaks(t, u, fs / f0, PEAK_SNR * sigma)
    pos = pu > 0
    if pos.sum() < 2:
        return 0.05 * 2 * np.pi * f0, 2 * np.pi * f0
    tp, up = pt[pos], pu[pos]
    wd = 2 * np.pi * (len(tp) - 1) / (tp[-1] - tp[0])
    a = np.log(up[0] / up[-1]) / (tp[-1] - tp[0])
    return max(a, 1e-6), wd


def _model(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    a, wd, b, c, x0, x1 = p
    e = np.exp(-a * t)
    return e * (b * np.cos(wd * t) + c * np.sin(wd * t)) + x0 + x1 * t


def _fit_sinusoid(t: np.ndarray, x: np.ndarray, a0: float, wd0: float):
    """Nonlinear least squares of the damped sinusoid with offset and drift."""
    e = np.exp(-a0 * t)
    basis = np.c_[e * np.cos(wd0 * t), e * np.sin(wd0 * t), np.ones_like(t), t]
    lin = np.linalg.lstsq(basis, x, rcond=None)[0]
    p0 = np.r_[a0, wd0, lin]

    def res(p):
        return _model(p, t) - x

    sol = optimize.least_squares(res, p0, x_scale="jac", method="lm", max_nfev=2000)
    if not sol.success:
        raise ConvergenceError(f"decay fit did not converge ({sol.message}); check that the "
                               "segment is a free decay")
    dof = max(len(t) - len(p0), 1)
    s2 = float(sol.fun @ sol.fun) / dof
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * s2
    except np.linalg.LinAlgError:
        cov = np.full((6, 6), np.nan)
    return sol.x, cov, float(np.sqrt(s2))


def _envelope_test(pt: np.ndarray, pu: np.ndarray) -> tuple[str, dict[str, float]]:
    """Exponential (viscous) versus linear (Coulomb) envelope of the peak amplitudes."""
    amp = np.abs(pu)
    if len(amp) < 3:
        return "undetermined", {}
    g = np.polyfit(pt, np.log(amp), 1)
    rss_v = float(np.sum((amp - np.exp(np.polyval(g, pt))) ** 2))
    h = np.polyfit(pt, amp, 1)
    rss_c = float(np.sum((amp - np.polyval(h, pt)) ** 2))
    kind = "viscous" if rss_v < ENVELOPE_MARGIN * rss_c else (
        "coulomb" if rss_c < ENVELOPE_MARGIN * rss_v else "undetermined")
    return kind, {"viscous": rss_v, "coulomb": rss_c}


def _logdec(pt: np.ndarray, pu: np.ndarray, wd: float) -> tuple[float, float, int]:
    """(exact zeta, eq 5.1 zeta, n cycles) from the first and last positive peak.

    n counts whole damped periods between the two peaks (a peak lost in noise does not
    shift the count).
    """
    pos = pu > 0
    tp, up = pt[pos], pu[pos]
    n = max(int(round((tp[-1] - tp[0]) * wd / (2 * np.pi))), 1)
    delta = np.log(up[0] / up[-1]) / n
    return float(delta / np.hypot(2 * np.pi, delta)), float(delta / (2 * np.pi)), n


def _too_short(where: str, n_peaks: int) -> DataFormatError:
    return DataFormatError(
        f"{where}: decay segment too short to measure ({n_peaks} peak(s) stand "
        f"{PEAK_SNR:g} noise sigmas clear; need {MIN_PEAKS}); release from a larger "
        "offset or record longer after the release")


def analyse_segment(t: np.ndarray, x: np.ndarray, fs: float, where: str = "decay",
                    t_start: float = 0.0) -> DecayFit:
    """Analyse one free decay (displacement ``x`` in m at times ``t`` from the release)."""
    sigma = noise_sigma(x)
    base0 = np.median(x[-max(len(x) // 10, 1):])
    if len(x) < 16:
        raise _too_short(where, 0)
    f0 = dominant_frequency(x, fs)
    pt, pu = _peaks(t, x - base0, fs / f0, PEAK_SNR * max(sigma, 1e-300))
    if (pu > 0).sum() < MIN_PEAKS - 1 or len(pu) < MIN_PEAKS:
        raise _too_short(where, len(pu))
    a0, wd0 = _initial(t, x - base0, fs, sigma)
    p, cov, rms = _fit_sinusoid(t, x, a0, wd0)
    a, wd, b, c, x0, x1 = p
    if not (a > 0 and wd > 0):
        raise ConvergenceError(f"{where}: the decay fit gave a={a:.3g} 1/s, w_d={wd:.3g} "
                               "rad/s; this is not a damped oscillation")
    baseline = x0 + x1 * t
    pt, pu = _peaks(t, x - baseline, fs / (wd / 2 / np.pi), PEAK_SNR * sigma)
    if len(pu) < MIN_PEAKS or (pu > 0).sum() < 2:
        raise _too_short(where, len(pu))
    kind, rss = _envelope_test(pt, pu)
    strong = np.abs(pu) > LOGDEC_SNR * sigma
    use = strong if (pu[strong] > 0).sum() >= 2 else np.ones_like(strong)
    z_exact, z_51, n_cyc = _logdec(pt[use], pu[use], wd)
    wn = float(np.hypot(wd, a))
    grad_z = np.array([wd ** 2, -a * wd]) / wn ** 3       # d zeta / d(a, w_d)
    grad_wn = np.array([a, wd]) / wn
    c2 = cov[:2, :2]
    std = {"decay_rate": float(np.sqrt(c2[0, 0])), "omega_d": float(np.sqrt(c2[1, 1])),
           "zeta": float(np.sqrt(grad_z @ c2 @ grad_z)),
           "omega_n": float(np.sqrt(grad_wn @ c2 @ grad_wn))}
    return DecayFit(t, x, _model(p, t), np.hypot(b, c) * np.exp(-a * t), baseline, t_start,
                    float(wd), float(a), std, float(x0), float(x1), z_exact, z_51, n_cyc,
                    pt, pu, kind, rss, rms, sigma)


def analyse_recording(rec: Recording, added_mass: float | None = None) -> DecayAnalysis:
    """Find and analyse every free decay in a (current-off) recording's displacement."""
    x = rec["displacement"]
    where = f"{rec.source + ': ' if rec.source else ''}recording '{rec.name}'"
    segs = find_segments(x, rec.fs)
    if not segs:
        raise DataFormatError(f"{where}: no free decay found in the displacement; release "
                              "the actuator from an offset of several mm in CURRENT OFF mode")
    mass = float(rec.metadata.get("added_mass", 0.0) or 0.0) if added_mass is None \
        else added_mass
    out = DecayAnalysis()
    for a, b in segs:
        t = np.arange(b - a) / rec.fs
        d = analyse_segment(t, x[a:b], rec.fs, f"{where} at t={rec.t0 + a / rec.fs:.2f} s",
                            rec.t0 + a / rec.fs)
        d.recording, d.added_mass = rec.name, mass
        out.decays.append(d)
    return out
