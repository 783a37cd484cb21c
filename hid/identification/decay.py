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

A fit is judged against the signal (the fraction of it explained) and against the noise
apart (:mod:`hid.identification.decay_checks`): a decay explained to 95 % whose residual
sits at the mode's own frequency is a structure that softens as it decays, and keeps its
linear f_n and zeta with a note; one whose residual is another mode, clipping or a wrong
segment carries a warning and is left out of the mechanics. Every decay also carries its
backbone (:mod:`~hid.identification.backbone`), the classic methods' second opinion
(:mod:`~hid.identification.decay_opinion`) and, when its residuals are not noise-like,
robust standard errors (:mod:`~hid.identification.decay_uncertainty`). A record ringing
in several modes without a ``band`` has every mode reported by one joint fit of their
sum (matrix pencil and least squares, :mod:`~hid.identification.decay_modes`), each mode
in its own band when that fails.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from hid.data.recording import Recording
from hid.errors import Advice, DataFormatError
from hid.identification import backbone as bb
from hid.identification import damped_sine as ds
from hid.identification import decay_modes, decay_opinion, release
from hid.identification import decay_uncertainty as du
from hid.identification.decay_checks import (
    BAND,
    RESIDUAL_RATIO,
    check_clipping,
    check_motion,
    explained,
    misfit,
    no_decay,
    too_short,
)
from hid.identification.decay_types import UNIT, DecayAnalysis, DecayFit
from hid.identification.release import noise_sigma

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
#: a spectral peak this fraction of the strongest counts as a mode of a ringing record
MODE_SHARE = 0.01
#: roles a decay can be measured in, in order of preference
MOTION = ("displacement", "velocity", "acceleration")

__all__ = ["DecayFit", "DecayAnalysis", "analyse_segment", "analyse_recording", "noise_sigma"]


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
    return build(t - t[0], x, sf, sigma, where, t_start, quantity, band)


def build(t: np.ndarray, x: np.ndarray, sf: ds.SineFit, sigma: float, where: str,
          t_start: float, quantity: str, band: tuple[float, float] | None = None) -> DecayFit:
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
    d = DecayFit(t, x, fitted, env, baseline, t_start, float(wd), float(a), _std(c2, a, wd),
                 float(q0), float(q1), z_exact, z_51, n_cyc, pt, pu, kind, rss, sf.rms, sigma,
                 quantity=quantity, cov=np.array(c2), amplitude_m=float(np.hypot(b, c)))
    d.explained = explained(x, fitted, baseline)
    d.warnings, d.notes = misfit(d, where, band)
    d.backbone = bb.backbone(x - baseline, fs_of(t), sf.order, d.f_d, d.zeta, sigma, band)
    if d.notes and len(d.backbone):
        d.notes[0] += f" ({d.backbone.span()})"
    _robust(d, sf, where)
    d.opinion = decay_opinion.opinion(d, fs_of(t), sf.order, band)
    d.notes += [f"{where}: {w}" for w in d.opinion.disagreements]
    return d


def _std(c2: np.ndarray, a: float, wd: float) -> dict[str, float]:
    """Standard errors of a, w_d, zeta and w_n from the (a, w_d) covariance."""
    wn = float(np.hypot(wd, a))
    grad_z = np.array([wd ** 2, -a * wd]) / wn ** 3       # d zeta / d(a, w_d)
    grad_wn = np.array([a, wd]) / wn
    return {"decay_rate": float(np.sqrt(c2[0, 0])), "omega_d": float(np.sqrt(c2[1, 1])),
            "zeta": float(np.sqrt(grad_z @ c2 @ grad_z)),
            "omega_n": float(np.sqrt(grad_wn @ c2 @ grad_wn))}


def _robust(d: DecayFit, sf: ds.SineFit, where: str) -> None:
    """Runs test of the residual; when it is not noise-like, the sandwich covariance
    (if larger) and a note that the model, not the noise, limits the precision."""
    res = np.asarray(d.data) - np.asarray(d.fit)
    d.whiteness = du.runs_test(res)
    if d.whiteness["white"]:
        return
    lags = du.correlation_length(res, int(2 * np.pi / d.omega_d * fs_of(d.t)))
    try:
        with np.errstate(all="ignore"):
            cov = du.sandwich(ds.jacobian(sf.p, d.t, sf.order), res, lags)[:2, :2]
    except np.linalg.LinAlgError:
        return
    d.whiteness["lags"] = lags
    if not np.all(np.isfinite(cov)) or np.trace(cov) <= np.trace(d.cov):
        return
    factor = float(np.sqrt(cov[1, 1] / max(d.cov[1, 1], 1e-300)))
    d.cov, d.std, d.std_basis = cov, _std(cov, d.decay_rate, d.omega_d), "robust"
    if factor > 1.5 and d.residual_rms > RESIDUAL_RATIO * d.noise_rms:  # not coloured noise
        d.notes.append(f"{where}: the residuals are not noise-like (runs test z = "
                       f"{d.whiteness['z']:.3g}): the model, not the noise, limits the "
                       f"precision; the std are robust (Newey-West sandwich) values, "
                       f"{factor:.3g} x the noise-only ones")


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
    if band is None:     # several modes ringing: all of them, from one joint fit
        try:
            got = _modes(q, sigma, ctx, None)
        except DataFormatError:
            got = None
        if got is not None:
            return got
    try:
        out = _analyse(q, sigma, band, 0, ctx)
    except DataFormatError as exc:
        if band is None:
            return _modes(q, sigma, ctx, exc)
        out = None
    if out is not None and any(d.reliable for d in out.decays):
        return out
    if band is None:
        return _modes(q, sigma, ctx, None) or out
    try:
        return _banded(q, sigma, band, ctx)
    except DataFormatError:
        if out is None:
            raise
        return out


def _banded(q: np.ndarray, sigma: float, band: tuple[float, float], ctx) -> DecayAnalysis:
    """The decays of the zero-phase band-passed channel, after the filter's ringing."""
    gain = release.activity(q, ctx[0].fs, np.sqrt(band[0] * band[1]))[1]
    qf = band_pass(q, ctx[0].fs, band)
    return _analyse(qf, max(noise_sigma(qf), sigma * gain * 0.5), band,
                    settling(ctx[0].fs, band), ctx)


def _modes(q: np.ndarray, sigma: float, ctx, exc: DataFormatError | None):
    """No single decay explains a record ringing in several modes: every mode by the joint
    multi-mode fit (each in its own band if that fails), all reported; mode 0, the
    lowest, is the one the mechanics use. Re-raises ``exc`` (None: returns None) for a
    record of one mode."""
    rec, role, where, _ = ctx
    found = sorted(release.modes(q, rec.fs, ds.ORDER[role], sigma, MODE_SHARE))
    if len(found) < 2:
        if exc is not None:
            raise exc
        return None
    out = decay_modes.analyse_modes(q, sigma, ctx, found, build)
    if not any(d.reliable for d in out.decays):
        out = _per_band(q, sigma, ctx, found)
    if not any(d.reliable for d in out.decays):
        raise DataFormatError(
            f"{where}: no single free decay: the {role} rings in several modes "
            f"({', '.join(f'{f:.4g} Hz' for f in found[:4])}); give ", BAND,
            " around the mode of interest")
    listed = ", ".join(f"{m['f_n_hz']:.4g} Hz (zeta {m['zeta']:.3g})" for m in out.modes())
    missed = [f for f in found if min(abs(m["f_n_hz"] / f - 1) for m in out.modes()) > 0.05]
    if missed:
        listed += "; spectral peaks no decay fit explains: " + ", ".join(f"{f:.4g} Hz"
                                                                         for f in missed)
    for d in out.decays:
        if d.mode == 0:
            d.notes.append(Advice(f"{where}: the {role} rings in {len(out.modes())} modes "
                                  f"({listed}); each is reported, the lowest gives f_n and "
                                  "zeta; give ", BAND, " to analyse another"))
    return out


def _per_band(q: np.ndarray, sigma: float, ctx, found: list[float]) -> DecayAnalysis:
    """Each mode in its own band (between its neighbours): when the joint fit fails."""
    out = DecayAnalysis()
    for f_lo, f, f_hi in zip([0.0, *found[:-1]], found, [*found[1:], np.inf], strict=True):
        band = (max(np.sqrt(f_lo * f), f / 1.3), min(np.sqrt(f * f_hi), 1.3 * f,
                                                     0.44 * ctx[0].fs))
        try:
            got = _banded(q, sigma, band, ctx).decays
        except DataFormatError:
            continue
        for d in got:
            d.mode = len({x.mode for x in out.decays})
        out.decays += got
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
        upper = max(peaks[i + 1] - int(rec.fs / f0) if i + 1 < len(peaks) else
                    len(q) - settle, pk + 1)     # the filter also rings at the end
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
                      role, band)
        except DataFormatError as exc:
            first_error = first_error or exc
            continue
        d.recording, d.added_mass = rec.name, mass
        if d.warnings and d.omega_d * (d.t[-1] - d.t[0]) < 2 * np.pi * FRAGMENT_CYCLES:
            continue  # a piece of the push between two releases, not a free decay
        out.decays.append(d)
        lower = e
    if not out.decays:
        raise first_error or no_decay(where, role, band)
    return out


