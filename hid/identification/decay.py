"""Free-decay (CURRENT OFF) analysis: a damped-sinusoid fit, log decrement (thesis eq 5.1).

In current-off mode the coil is open, so the moving part obeys ``m x'' + c_m x' + k x = 0``:
``x(t) = e^{-a t} (B cos w_d t + C sin w_d t)`` with the decay rate ``a = c_m / (2 m) =
zeta w_n`` and ``w_d = w_n sqrt(1 - zeta^2)``. A displacement, velocity or acceleration
sensor measures x or one of its derivatives, plus its own offset and drift (the LVDT rest
position moves between tests, thesis 5.2.3.6); :mod:`hid.identification.damped_sine` fits
that model in the measured quantity, :mod:`hid.identification.release` finds where each
free response starts and stops. A decay alone fixes ``k/m = w_n^2`` and ``c_m/m = 2 a``.

Eq 5.1 prints the small-damping form ``zeta = ln(u_i/u_{i+n}) / (2 pi n)``; the exact
relation for peaks one damped period apart is ``delta = 2 pi zeta / sqrt(1 - zeta^2)``, so
``zeta = delta / sqrt(4 pi^2 + delta^2)`` with ``delta = ln(u_i/u_{i+n}) / n``. Both are
reported as a cross-check of the fit. A Coulomb (dry friction) decay has a linear envelope
instead of an exponential one; :func:`analyse_decay` says which fits the peaks better.

A decay whose residual stands far above the sensor noise is not a confident number: it
carries a warning naming the likely cause (another mode, nonlinearity, clipping, a wrong
segment) and is left out of the mechanics (:mod:`hid.identification.decay_checks`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import signal

from hid.datasets.recording import Recording
from hid.errors import DataFormatError
from hid.identification import damped_sine as ds
from hid.identification import release
from hid.identification.decay_checks import (
    BAND,
    check_clipping,
    check_motion,
    misfit,
    no_decay,
    too_short,
)
from hid.identification.release import noise_sigma
from hid.models.electromagnetic import mechanics_from_poles

#: the log decrement uses peaks this far above the noise (a peak in noise is biased up by
#: about one sigma, so a 50-sigma peak biases zeta by < 1 % over a few cycles)
LOGDEC_SNR = 50.0
#: peaks this many noise sigmas clear enter the envelope test
PEAK_SNR = 10.0
#: one envelope model wins only if its residual sum of squares is below this fraction of
#: the other's; otherwise the envelope is 'undetermined'
ENVELOPE_MARGIN = 0.5
#: a segment's fitted frequency must lie within this factor of the record's oscillation
FREQ_RATIO = 4.0
#: Butterworth order of --band (x2 run forward and backward: a mode at twice the edge
#: frequency is attenuated ~1e5)
BAND_ORDER = 8
#: relative level at which the band-pass's ringing counts as settled
SETTLE = 1e-4
#: a decay segment must span this many cycles (its tail may be in the noise)
MIN_CYCLES = 2.0
#: a misfitting segment shorter than this many cycles is a push fragment and is dropped
FRAGMENT_CYCLES = 3.0
#: (a, w_d) parameters must be this many standard errors away from zero
MIN_SIGNIFICANCE = 5.0
#: roles a decay can be measured in, in order of preference
MOTION = ("displacement", "velocity", "acceleration")
UNIT = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}

__all__ = ["DecayFit", "DecayAnalysis", "analyse_segment", "analyse_recording", "noise_sigma"]


@dataclass
class DecayFit:
    """One analysed free decay: data, fitted curve, envelope and the estimates.

    ``data``, ``fit``, ``envelope`` and ``baseline`` are in the measured quantity
    (``quantity``, SI unit ``UNIT[quantity]``).
    """

    t: np.ndarray                 # s, time of each sample (from the segment start)
    data: np.ndarray              # measured quantity
    fit: np.ndarray               # fitted damped sinusoid with offset and drift
    envelope: np.ndarray          # fitted exponential envelope amplitude (about the baseline)
    baseline: np.ndarray          # fitted offset + drift
    t_start: float                # s, start of the segment in the recording's time
    omega_d: float                # rad/s
    decay_rate: float             # 1/s, a = zeta * omega_n
    std: dict[str, float]         # standard errors of omega_d, decay_rate, zeta, omega_n, ...
    offset: float                 # sensor offset (measured quantity)
    drift: float                  # its drift per second
    zeta_logdec: float            # exact log-decrement damping ratio (nan: too few peaks)
    zeta_eq51: float              # eq 5.1's small-damping form
    n_cycles: int                 # cycles spanned by the log decrement
    peaks_t: np.ndarray           # s, times of the envelope points used
    peaks_u: np.ndarray           # their amplitudes about the baseline
    envelope_kind: str            # 'viscous', 'coulomb' or 'undetermined'
    envelope_rss: dict[str, float]
    residual_rms: float
    noise_rms: float              # estimated sensor noise
    recording: str = ""
    added_mass: float = 0.0       # kg on the moving part during this decay
    quantity: str = "displacement"
    cov: np.ndarray = field(default_factory=lambda: np.full((2, 2), np.nan))  # (a, w_d)
    amplitude_m: float = 0.0      # m, displacement amplitude at the segment start
    warnings: list[str] = field(default_factory=list)

    @property
    def omega_n(self) -> float:
        return float(np.hypot(self.omega_d, self.decay_rate))

    @property
    def zeta(self) -> float:
        return self.decay_rate / self.omega_n

    @property
    def f_d(self) -> float:
        return self.omega_d / (2 * np.pi)

    @property
    def reliable(self) -> bool:
        """False if the model does not explain the data (see ``warnings``)."""
        return not self.warnings

    @property
    def unit(self) -> str:
        return UNIT[self.quantity]

    def ratios(self) -> dict[str, tuple[float, float]]:
        """k/m = w_n^2 and c_m/m = 2a with standard errors (from the (a, w_d) covariance)."""
        a, wd = self.decay_rate, self.omega_d
        g_k = np.array([2 * a, 2 * wd])
        return {"k_over_m": (a * a + wd * wd, float(np.sqrt(g_k @ self.cov @ g_k))),
                "c_over_m": (2 * a, 2 * self.std["decay_rate"])}

    def summary(self) -> dict[str, Any]:
        r = self.ratios()
        return {"recording": self.recording, "t_start": self.t_start,
                "duration": float(self.t[-1] - self.t[0]), "quantity": self.quantity,
                "f_d_hz": self.f_d, "f_n_hz": self.omega_n / (2 * np.pi), "zeta": self.zeta,
                "decay_rate": self.decay_rate, "std": dict(self.std),
                "k_over_m": r["k_over_m"][0], "c_over_m": r["c_over_m"][0],
                "zeta_logdec": self.zeta_logdec, "zeta_eq5_1": self.zeta_eq51,
                "n_cycles": self.n_cycles, "offset": self.offset, "drift_per_s": self.drift,
                "unit": self.unit, "amplitude_m": self.amplitude_m,
                "envelope": self.envelope_kind, "envelope_rss": dict(self.envelope_rss),
                "residual_rms": self.residual_rms, "noise_rms": self.noise_rms,
                "added_mass_kg": self.added_mass, "reliable": self.reliable,
                "warnings": list(self.warnings)}


#: what a decay determines (name -> (DecayFit attribute or ratio, unit, std key))
DETERMINED = {"f_d": "Hz", "f_n": "Hz", "zeta": "-", "k_over_m": "1/s^2", "c_over_m": "1/s"}


@dataclass
class DecayAnalysis:
    """Several decays: each fit, their mean and spread, and c_m, k for a given mass."""

    decays: list[DecayFit] = field(default_factory=list)

    def _stat(self, name: str, decays: list[DecayFit] | None = None) -> tuple[float, float]:
        ds_ = self.decays if decays is None else decays
        v = np.array([getattr(d, name) for d in ds_])
        return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else float("nan")

    def mechanical(self, m: float) -> dict[str, float]:
        """c_m = 2 m a and k = m w_n^2 from the mean decay, for a known moving mass m."""
        a, _ = self._stat("decay_rate")
        wn, _ = self._stat("omega_n")
        c_m, k = mechanics_from_poles(m, a, wn)
        return {"c_m": c_m, "k": k}

    def determined(self, added_mass: float = 0.0) -> dict[str, dict[str, float]]:
        """What the reliable decays at one added mass fix without knowing m: f_d, f_n,
        zeta, k/m, c_m/m -- the inverse-variance mean, its standard error (inflated by
        the scatter between decays when that is larger) and the spread."""
        grp = [d for d in self.decays if d.reliable and d.added_mass == added_mass]
        out: dict[str, dict[str, float]] = {}
        if not grp:
            return out
        for name, unit in DETERMINED.items():
            vals, errs = zip(*(_quantity(d, name) for d in grp), strict=True)
            v, s = np.array(vals), np.array(errs)
            w = 1 / np.maximum(s, 1e-300) ** 2
            mean = float(np.sum(w * v) / np.sum(w))
            se = float(np.sqrt(1 / np.sum(w)))
            spread = float(v.std(ddof=1)) if len(v) > 1 else float("nan")
            if len(v) > 1:
                chi = float(np.sum(w * (v - mean) ** 2) / (len(v) - 1))
                se *= max(np.sqrt(chi), 1.0)
            out[name] = {"value": mean, "std": se, "spread": spread, "n": len(v),
                         "unit": unit}
        return out

    def summary(self) -> dict[str, Any]:
        out: dict[str, Any] = {"n": len(self.decays), "decays": [d.summary() for d in
                                                                self.decays]}
        if self.decays:
            for name in ("omega_n", "zeta", "decay_rate", "zeta_logdec"):
                mean, spread = self._stat(name)
                out[name] = {"mean": mean, "spread": spread}
        masses = sorted({d.added_mass for d in self.decays})
        out["determined"] = {f"{m:g}": self.determined(m) for m in masses}
        return out


def _quantity(d: DecayFit, name: str) -> tuple[float, float]:
    two_pi = 2 * np.pi
    if name == "f_d":
        return d.f_d, d.std["omega_d"] / two_pi
    if name == "f_n":
        return d.omega_n / two_pi, d.std["omega_n"] / two_pi
    if name == "zeta":
        return d.zeta, d.std["zeta"]
    return d.ratios()[name]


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


def _model(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Displacement model (kept for the benchmarks): see :func:`damped_sine.model`."""
    return ds.model(p, t, 0)


def _noise(q: np.ndarray) -> float:
    """Sensor noise std, at least the quantisation step / sqrt(12) of a quantised record."""
    sigma = noise_sigma(q)
    d = np.abs(np.diff(q))
    d = d[d > 1e-12 * max(float(np.ptp(q)), 1e-300)]
    if len(d):
        step = float(d.min())
        ratio = d[:5000] / step
        if np.all(np.abs(ratio - np.round(ratio)) < 1e-3):
            sigma = max(sigma, step / np.sqrt(12))
    return sigma


def _where(where: str, t_start: float) -> str:
    return f"{where} at t={t_start:.2f} s"


def analyse_segment(t: np.ndarray, x: np.ndarray, fs: float, where: str = "decay",
                    t_start: float = 0.0, quantity: str = "displacement",
                    band: tuple[float, float] | None = None,
                    noise: float | None = None) -> DecayFit:
    """Analyse one free decay: samples ``x`` of ``quantity`` (SI) from the release on."""
    x = np.asarray(x, float)
    order = ds.ORDER[quantity]
    sigma = _noise(x) if noise is None else noise
    f0 = release.dominant_frequency(x, fs, order, sigma, band)
    if f0 is None or len(x) < 16:
        raise DataFormatError(f"{where}: no oscillation above the noise in the {quantity}; "
                              "release the moving part from an offset of several mm in "
                              "CURRENT OFF mode and record it")
    p0 = ds.start(t - t[0], x, order, f0, band)
    if p0 is None:
        raise too_short(where, float(t[-1] - t[0]), 1 / f0)
    sf = ds.fit(t - t[0], x, p0, order)
    return build(t - t[0], x, sf, sigma, where, t_start, quantity)


def build(t: np.ndarray, x: np.ndarray, sf: ds.SineFit, sigma: float, where: str,
          t_start: float, quantity: str) -> DecayFit:
    """A DecayFit from a converged fit: checks, uncertainties, log decrement, warnings."""
    a, wd, b, c, q0, q1 = sf.p
    duration = float(t[-1] - t[0])
    if not (wd > 0 and a > -MIN_SIGNIFICANCE * np.sqrt(sf.cov[0, 0])) or \
            wd * duration < 2 * np.pi * MIN_CYCLES:
        raise too_short(where, duration, 2 * np.pi / wd if wd > 0 else np.inf)
    if not wd > MIN_SIGNIFICANCE * np.sqrt(sf.cov[1, 1]):
        raise DataFormatError(f"{where}: the fitted oscillation is not above the noise; "
                              "release from a larger offset or use a less noisy sensor")
    a = max(a, 1e-12)
    wn = float(np.hypot(wd, a))
    if np.hypot(b, c) * wn ** sf.order < PEAK_SNR * sigma:
        raise DataFormatError(f"{where}: the oscillation ({np.hypot(b, c) * wn ** sf.order:.3g} "
                              f"{UNIT[quantity]}) does not stand {PEAK_SNR:g} noise sigmas "
                              "clear; release from a larger offset or use a less noisy sensor")
    baseline = q0 + q1 * t
    fitted = ds.model(sf.p, t, sf.order)
    env = np.hypot(b, c) * wn ** sf.order * np.exp(-a * t)
    u = x - baseline
    pt, pu = _peaks(t, u, 2 * np.pi / wd * fs_of(t), PEAK_SNR * sigma)
    kind, rss = _envelope_test(*_half_p2p(pt, pu, 2 * np.pi / wd))
    strong = np.abs(pu) > LOGDEC_SNR * sigma
    use = strong if (pu[strong] > 0).sum() >= 2 else np.abs(pu) > PEAK_SNR * sigma
    if (pu[use] > 0).sum() >= 2:
        z_exact, z_51, n_cyc = _logdec(pt[use], pu[use], wd)
    else:
        z_exact, z_51, n_cyc = float("nan"), float("nan"), 0
    c2 = sf.cov[:2, :2]
    grad_z = np.array([wd ** 2, -a * wd]) / wn ** 3       # d zeta / d(a, w_d)
    grad_wn = np.array([a, wd]) / wn
    std = {"decay_rate": float(np.sqrt(c2[0, 0])), "omega_d": float(np.sqrt(c2[1, 1])),
           "zeta": float(np.sqrt(grad_z @ c2 @ grad_z)),
           "omega_n": float(np.sqrt(grad_wn @ c2 @ grad_wn))}
    d = DecayFit(t, x, fitted, env, baseline, t_start, float(wd), float(a), std, float(q0),
                 float(q1), z_exact, z_51, n_cyc, pt, pu, kind, rss, sf.rms, sigma,
                 quantity=quantity, cov=np.array(c2), amplitude_m=float(np.hypot(b, c)))
    d.warnings = misfit(d, where)
    return d


def _half_p2p(pt: np.ndarray, pu: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Half peak-to-peak amplitudes of consecutive opposite peaks (half a period apart),
    at their mid times: independent of the baseline (a dry-friction decay sticks off its
    rest position)."""
    alt = np.flatnonzero((np.sign(pu[1:]) != np.sign(pu[:-1])) &
                         (np.diff(pt) < 0.75 * period))
    return 0.5 * (pt[alt] + pt[alt + 1]), 0.5 * np.abs(pu[alt] - pu[alt + 1])


def fs_of(t: np.ndarray) -> float:
    return 1.0 / float(t[1] - t[0])


def motion_role(rec: Recording) -> str:
    """The channel a decay is measured in: displacement, else velocity, else acceleration."""
    for role in MOTION:
        if rec.has(role):
            return role
    where = f"{rec.source + ': ' if rec.source else ''}recording '{rec.name}'"
    raise DataFormatError(f"{where} has no displacement, velocity or acceleration channel "
                          f"(it has: {', '.join(rec.roles) or 'none'}); record the motion "
                          "of the moving part, e.g. a 'displacement [mm]' column")


def band_pass(q: np.ndarray, fs: float, band: tuple[float, float]) -> np.ndarray:
    """Zero-phase Butterworth band-pass (order BAND_ORDER, run forward and backward)."""
    lo, hi = band
    hi = min(hi, 0.45 * fs)
    if not 0 < lo < hi:
        raise DataFormatError(f"band {band[0]:g}:{band[1]:g} Hz: need 0 < LO < HI < fs/2 "
                              f"= {fs / 2:g} Hz")
    sos = signal.butter(BAND_ORDER, [lo, hi], "bandpass", fs=fs, output="sos")
    return signal.sosfiltfilt(sos, q - np.median(q))


def settling(fs: float, band: tuple[float, float]) -> int:
    """Samples after which the band-pass's (zero-phase) impulse response has fallen below
    SETTLE of its peak: the filter's own ringing after a release is not the decay."""
    n = int(min(20 * fs / band[0], 2 ** 18))
    imp = np.zeros(2 * n + 1)
    imp[n] = 1.0
    h = np.abs(band_pass(imp, fs, band) + np.median(imp))
    big = np.flatnonzero(h[n:] > SETTLE * h.max())
    return int(big[-1]) + 1 if len(big) else 0


def analyse_recording(rec: Recording, added_mass: float | None = None,
                      band: tuple[float, float] | None = None) -> DecayAnalysis:
    """Find and analyse every free decay in a (current-off) recording's motion channel.

    ``band`` (Hz) picks one mode: the decay model is fitted to the mode in the band; if
    another mode then shows in the residual, the channel is band-passed (zero phase)
    and analysed again after the filter's ringing.
    """
    role = motion_role(rec)
    q = np.asarray(rec[role], float)
    where = f"{rec.source + ': ' if rec.source else ''}recording '{rec.name}'"
    sigma = _noise(q)
    check_motion(q, rec.fs, where, role, sigma)
    mass = float(rec.metadata.get("added_mass", 0.0) or 0.0) if added_mass is None \
        else added_mass
    ctx = (rec, role, where, mass)
    if band is not None and not 0 < band[0] < band[1] < 0.45 * rec.fs:
        raise DataFormatError(
            f"{where}: band {band[0]:g}:{band[1]:g} Hz does not fit below the Nyquist "
            f"frequency ({rec.fs / 2:g} Hz at {rec.fs:g} Hz sampling); choose a band around "
            f"the mode of interest below {0.45 * rec.fs:g} Hz")
    f0 = release.dominant_frequency(q, rec.fs, ds.ORDER[role], sigma)
    if f0 is not None:
        check_clipping(q, rec.fs / f0, where, role)
    try:
        out = _analyse(q, sigma, band, 0, ctx)
    except DataFormatError:
        if band is None:
            raise
        out = None
    if band is None or (out is not None and any(d.reliable for d in out.decays)):
        return out
    gain = release.activity(q, rec.fs, np.sqrt(band[0] * band[1]))[1]
    qf = band_pass(q, rec.fs, band)
    try:
        return _analyse(qf, max(noise_sigma(qf), sigma * gain * 0.5), band,
                        settling(rec.fs, band), ctx)
    except DataFormatError:
        if out is None:
            raise
        return out


def _analyse(q: np.ndarray, sigma: float, band, settle: int, ctx) -> DecayAnalysis:
    """Every free decay of ``q``; ``settle`` samples of filter ringing skipped after each
    release."""
    rec, role, where, mass = ctx
    order = ds.ORDER[role]
    f0 = release.dominant_frequency(q, rec.fs, order, sigma, band)
    if f0 is None:
        raise no_decay(where, role, band)
    peaks = release.candidates(q, rec.fs, f0, sigma)
    out = DecayAnalysis()
    lower, first_error = 0, None
    for i, pk in enumerate(peaks):
        upper = max(peaks[i + 1] - int(rec.fs / f0) if i + 1 < len(peaks) else len(q), pk + 1)
        got = release.refine(q, rec.fs, order, pk, lower, upper, f0, band, sigma=sigma)
        if got is not None and settle:  # skip the filter's ringing after the release
            got = release.refine(q, rec.fs, order, got[0] + settle, got[0] + settle, upper,
                                 f0, band, sigma=sigma)
        if got is None:
            continue
        s, e, sf = got
        t0 = rec.t0 + s / rec.fs
        if not 1 / FREQ_RATIO < sf.p[1] / (2 * np.pi * f0) < FREQ_RATIO:
            continue  # a push or ramp explained by a slow fragment of a sinusoid
        try:
            d = build(np.arange(e - s) / rec.fs, q[s:e], sf, sigma, _where(where, t0), t0,
                      role)
        except DataFormatError as exc:
            first_error = first_error or exc
            continue
        d.recording, d.added_mass = rec.name, mass
        if d.warnings and d.omega_d * (d.t[-1] - d.t[0]) < 2 * np.pi * FRAGMENT_CYCLES:
            continue  # a piece of the push between two releases, not a free decay
        out.decays.append(d)
        lower = e
    if not out.decays:
        several = release.modes(q, rec.fs, order, sigma) if band is None else []
        if len(several) > 1:
            raise DataFormatError(
                f"{where}: no single free decay: the {role} rings in several modes "
                f"({', '.join(f'{f:.4g} Hz' for f in several[:4])}); give ", BAND,
                " around the mode of interest")
        raise first_error or no_decay(where, role, band)
    return out


