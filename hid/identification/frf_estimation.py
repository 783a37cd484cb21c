"""FRF estimation from time series: Welch H1/H2 with coherence, and period-synchronous
averaging of multisine runs with per-line noise variance; streamed in blocks.

Both estimators consume an iterable of *blocks* (dicts role -> 1-D array of consecutive
samples), so a 2-hour 2 kHz recording runs in bounded memory; :func:`blocks_of` cuts an
in-memory :class:`~hid.data.recording.Recording` into such blocks.

Spectra use ``X = rfft(window * x_segment)``; cross spectra are ``S_xy = E[conj(X) Y]``,
so ``H1 = S_xy / S_xx``, ``H2 = S_yy / S_yx`` and ``coherence = |S_xy|^2 / (S_xx S_yy)``
(the accumulators are in :mod:`hid.identification.spectra`). The complex variance of H1
from n averages is approximately ``|H|^2 (1 - coh) / (coh n)`` (Bendat & Piersol, random
error of an FRF estimate). For a periodic excitation the variance of each line comes
from the spread over periods.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.fft

from hid.data.recording import FRF, Recording, path_name
from hid.errors import DataFormatError, MissingChannelError
from hid.identification.spectra import (
    EXCITED_REL_POWER,
    TRANSIENT_RATIO,
    WelchSpectra,
    detect_period,
    distortion,
    drop_transients,
    excited_lines,
    noise_variance,
    periodic_frf,
    periodic_spectra,
    repeats,
    welch_frf,
    welch_spectra,
)
from hid.models.hold import HOLDS, hold_response

#: coherence below this marks a line as poorly measured
LOW_COHERENCE = 0.8
#: mean (|Y|^2 / noise variance of the mean) at non-excited lines above this = distortion
DISTORTION_RATIO = 4.0
#: more than this fraction of a channel's power above 0.8 f_Nyquist = aliasing risk
NYQUIST_FRACTION = 0.01
#: default Welch segments: n / this (with 50 % overlap ~7 averages): long segments keep
#: the leakage bias at sharp (anti-)resonances small; the noise scale is re-estimated
WELCH_MIN_AVERAGES = 4
#: samples per block when cutting an in-memory recording
BLOCK = 1 << 18
#: sweeps up to this length are analysed as one transient record (whole-record DFT)
SWEEP_MAX_SAMPLES = 20_000_000
#: a sweep needs this many unexcited lines to estimate the output noise level
MIN_NOISE_LINES = 20
#: equivalent noise bandwidth of each window in bins: adjacent lines of a windowed
#: estimate are correlated, so each line carries 1/ENBW of an independent line's weight
ENBW = {"hann": 1.5, "hamming": 1.363, "blackman": 1.727, "flattop": 3.77, "boxcar": 1.0}
#: lines this far apart are (nearly) uncorrelated for each window (whiteness test stride)
LINE_STRIDE = {"hann": 3, "hamming": 3, "blackman": 4, "flattop": 6, "boxcar": 1}

OUTPUT_ROLES = ("displacement", "current", "velocity", "acceleration")


@dataclass
class FRFEstimate:
    """FRFs estimated from one recording, with the method and what was detected."""

    recording: str
    method: str                       # 'welch-H1', 'welch-H2' or 'periodic'
    frfs: list[FRF]
    fit_paths: list[str]              # the statistically independent paths for fitting
    n_averages: int
    resolution_hz: float
    problems: list[str] = field(default_factory=list)
    details: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        return {"recording": self.recording, "method": self.method,
                "paths": [f.path for f in self.frfs], "fit_paths": list(self.fit_paths),
                "n_averages": self.n_averages, "resolution_hz": self.resolution_hz,
                "problems": list(self.problems), **self.details}


def blocks_of(rec: Recording, roles: list[str], block: int = BLOCK) -> Iterator[dict]:
    """Cut a recording's channels (by role) into consecutive blocks."""
    data = {r: rec[r] for r in roles}
    for i in range(0, rec.n_samples, block):
        yield {r: d[i:i + block] for r, d in data.items()}



# -- recordings -> FRFs -------------------------------------------------------------------
def plan_paths(roles: list[str], mode: str, where: str) -> tuple[str, list[str]]:
    """(input role, output roles) a recording supports; MissingChannelError if none."""
    if mode == "current-off":
        raise DataFormatError(f"{where}: a current-off recording is a free decay, not an FRF "
                              "measurement; it goes to the decay analysis")
    inp = "stimulus" if "stimulus" in roles else ("current" if "current" in roles else None)
    outs = [r for r in OUTPUT_ROLES if r in roles and r != inp]
    if inp is None or not outs:
        have = ", ".join(roles) or "none"
        raise MissingChannelError(
            f"{where}: cannot form an FRF from channels [{have}]; record the stimulus and at "
            "least one response (displacement, current, velocity or acceleration)")
    return inp, outs


def _period_of(meta: dict, fs: float, first: np.ndarray) -> int | None:
    if "period_samples" in meta:
        return int(meta["period_samples"])
    for key in ("period_s", "period"):
        if key in meta:
            return int(round(float(meta[key]) * fs))
    return detect_period(first)


def estimate_from_blocks(make_blocks, fs: float, mode: str, roles: list[str], *,
                         name: str = "", stimulus: str = "other", metadata: dict | None = None,
                         method: str = "auto", window: str = "hann",
                         nperseg: int | None = None, estimator: str = "H1",
                         n_samples: int | None = None) -> FRFEstimate:
    """Estimate the FRFs of one recording from a block source.

    ``make_blocks(roles)`` returns a fresh iterator of blocks. ``method`` is 'auto'
    (periodic for a repeating multisine, else Welch), 'periodic' or 'welch'.
    """
    meta = metadata or {}
    where = f"recording '{name}'"
    inp, outs = plan_paths(roles, mode, where)
    chans = [inp] + outs
    it = iter(make_blocks(chans))
    try:
        first = next(it)
    except StopIteration:
        raise DataFormatError(f"{where}: no samples") from None
    blocks = _chain(first, it)
    period = None
    problems: list[str] = []
    if method in ("auto", "periodic") and (stimulus == "multisine" or method == "periodic"):
        period = _period_of(meta, fs, first[inp])
        if period is None or not repeats(first[inp], period):
            problems.append(f"leakage: the stimulus of {where} does not repeat "
                            f"{f'every {period} samples' if period else 'periodically'} "
                            "within the first block; analysed with Welch (Hann) instead; "
                            "state the true period in the metadata ('period: <s>')")
            period = None
    if period:
        est = _periodic_estimate(blocks, fs, mode, inp, outs, period, name)
    elif method in ("auto", "sweep") and stimulus == "sweep" and (
            n_samples or len(first[inp])) <= SWEEP_MAX_SAMPLES:
        est = _sweep_estimate(blocks, fs, mode, inp, outs, name)
    else:
        n = n_samples or len(first[inp])
        seg = nperseg or int(max(256, min(n // WELCH_MIN_AVERAGES, 64 * fs)))
        est = _welch_estimate(blocks, fs, mode, inp, outs, seg, window, estimator, name,
                              stimulus)
    est.problems[:0] = problems
    _correct_hold(est, fs, _hold(meta, stimulus, bool(period)))
    _add_derived(est, mode)
    return est


def _hold(meta: dict, stimulus: str, periodic: bool) -> str | None:
    """How the stimulus samples became a continuous signal: 'zoh', 'foh' or None.

    From the metadata key ``stimulus_hold``; hid's own synthetic generator drives its
    time-stepped runs with a first-order hold (its linear multisines are exact steady
    states, flagged ``periodic_steady_state``).
    """
    if "stimulus_hold" in meta:
        return str(meta["stimulus_hold"]).lower()
    if meta.get("generator") == "hid.datasets.synth" and not meta.get(
            "periodic_steady_state"):
        return "foh"  # time-stepped runs interpolate the stimulus linearly
    return None


def _correct_hold(est: FRFEstimate, fs: float, hold: str | None) -> None:
    """Remove the hold's response from stimulus-referenced FRFs.

    The hold's response is :func:`hid.models.hold.hold_response` (FOH: sinc^2(f/fs),
    zero phase; ZOH: sinc(f/fs) e^{-j pi f/fs}).
    """
    if hold not in HOLDS:
        return
    for f in est.frfs:
        if f.input != "stimulus":
            continue
        g = hold_response(f.freq_hz, fs, hold)
        f.response = f.response / g
        if f.variance is not None:
            f.variance = f.variance / np.abs(g) ** 2
        f.metadata["hold_corrected"] = hold


def _chain(first: dict, rest: Iterator[dict]) -> Iterator[dict]:
    yield first
    yield from rest


def estimate_frfs(rec: Recording, method: str = "auto", window: str = "hann",
                  nperseg: int | None = None, estimator: str = "H1") -> FRFEstimate:
    """Estimate every FRF a recording supports (see :func:`estimate_from_blocks`)."""
    where = f"{rec.source + ': ' if rec.source else ''}{rec.name}"
    est = estimate_from_blocks(lambda roles: blocks_of(rec, roles), rec.fs, rec.mode,
                               rec.roles, name=where, stimulus=rec.stimulus,
                               metadata=rec.metadata, method=method, window=window,
                               nperseg=nperseg, estimator=estimator, n_samples=rec.n_samples)
    for f in est.frfs:
        f.source = rec.source
        f.metadata.setdefault("recording", rec.name)
        if "added_mass" in rec.metadata:
            f.metadata["added_mass"] = float(rec.metadata["added_mass"])
    return est


def _make_frf(freq, h, inp, out, mode, coh, var, name, meta) -> FRF:
    f = FRF(freq, h, inp, out, mode, coh, var, name=name, metadata=dict(meta))
    f.name = f"{name} {f.path}".strip()
    return f


def _welch_estimate(blocks, fs, mode, inp, outs, nperseg, window, estimator, name,
                    stimulus="random"):
    acc = welch_spectra(blocks, inp, outs, nperseg, window)
    if acc.n == 0:
        raise DataFormatError(f"recording '{name}': shorter than one Welch segment "
                              f"({nperseg} samples); record longer")
    h, coh, var = welch_frf(acc, estimator)
    freq = np.fft.rfftfreq(nperseg, 1 / fs)
    coh = np.where(acc.sxx[None, :] > EXCITED_REL_POWER * acc.sxx[1:].max(), coh, 0.0)
    # the Bendat-Piersol variance assumes stationary random excitation; a sweep is not,
    # so its lines carry coherence only and the fit estimates their noise scale
    if stimulus == "sweep":
        var = None
    meta = {"method": f"welch-{estimator}", "window": window, "n_averages": acc.n,
            "nperseg": nperseg, "variance_approximate": True, "enbw_bins": ENBW[window],
            "line_stride": LINE_STRIDE[window]}
    frfs = [_make_frf(freq[1:], h[i, 1:], inp, o, mode, coh[i, 1:],
                      None if var is None else var[i, 1:], name, meta)
            for i, o in enumerate(outs)]
    est = FRFEstimate(name, f"welch-{estimator}", frfs, [f.path for f in frfs], acc.n,
                      fs / nperseg)
    est.problems += _welch_checks(acc, frfs, fs, window, name, stimulus)
    est.problems += _nyquist_check(acc.psd, [inp] + outs, name)
    est.problems += _coherence_check(frfs)
    return est


def _periodic_estimate(blocks, fs, mode, inp, outs, period, name):
    acc = periodic_spectra(blocks, [inp] + outs, period)
    if acc.n + len(acc.first) < 2:
        raise DataFormatError(f"recording '{name}': fewer than two periods of {period} "
                              "samples; record more periods for a noise estimate")
    mean_x = acc.mean[0] if acc.n else acc.first.mean(axis=0)[0]
    exc = excited_lines(mean_x)
    acc, n_drop = drop_transients(acc, exc)
    h, coh, var = periodic_frf(acc, exc)
    freq = np.fft.rfftfreq(period, 1 / fs)[exc]
    meta = {"method": "periodic", "n_periods": acc.n, "period_samples": period,
            "transient_periods_dropped": n_drop}
    frfs = [_make_frf(freq, h[i], inp, o, mode, coh[i], var[i], name, meta)
            for i, o in enumerate(outs)]
    est = FRFEstimate(name, "periodic", frfs, [f.path for f in frfs], acc.n, fs / period)
    if n_drop:
        est.problems.append(f"start transient: {n_drop} leading period(s) of '{name}' "
                            "deviate from the steady state and were dropped")
    psd = np.abs(acc.mean) ** 2 + noise_variance(acc.com, acc.n)
    est.problems += _nyquist_check(psd, [inp] + outs, name)
    est.problems += _distortion_problems(acc, exc, outs, name, est)
    est.problems += _coherence_check(frfs)
    return est


def _add_derived(est: FRFEstimate, mode: str) -> None:
    """Motion over coil current as the ratio of two stimulus-referenced FRFs.

    Reported for comparison with the thesis (eq 5.8) but not fitted: its information is
    already in the two FRFs it is made from.
    """
    by = {f.output: f for f in est.frfs if f.input == "stimulus"}
    cur = by.get("current")
    if cur is None:
        return
    for role in ("displacement", "velocity", "acceleration"):
        f = by.get(role)
        if f is None:
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            h = f.response / cur.response
            var = None
            if f.variance is not None and cur.variance is not None:
                var = np.abs(h) ** 2 * (f.variance / np.abs(f.response) ** 2
                                        + cur.variance / np.abs(cur.response) ** 2)
        meta = dict(f.metadata, derived=f"{f.path} / {cur.path}")
        est.frfs.append(_make_frf(f.freq_hz, h, "current", role, mode, None, var,
                                  est.recording, meta))


def _coherence_check(frfs: list[FRF]) -> list[str]:
    out = []
    for f in frfs:
        if f.coherence is None or not len(f.coherence):
            continue
        low = (f.coherence < LOW_COHERENCE) & (f.coherence > 0)
        if low.any():
            fl = f.freq_hz[low]
            out.append(f"low coherence: {f.name} has coherence < {LOW_COHERENCE} at "
                       f"{int(low.sum())} of {len(low)} lines ({fl.min():.3g}-{fl.max():.3g} "
                       "Hz); these lines get little weight; raise the excitation there")
    return out


def _nyquist_check(psd: np.ndarray, roles: list[str], name: str) -> list[str]:
    nf = psd.shape[1]
    hi = np.arange(nf) >= int(0.8 * (nf - 1))
    out = []
    for role, p in zip(roles, psd, strict=True):
        total = p[1:].sum()
        frac = p[hi].sum() / total if total > 0 else 0.0
        if frac > NYQUIST_FRACTION:
            out.append(f"energy near Nyquist: {100 * frac:.1f} % of the {role} power of "
                       f"'{name}' lies above 0.8 x fs/2 (aliasing risk); low-pass the "
                       "signal before sampling or sample faster")
    return out


def _welch_checks(acc: WelchSpectra, frfs: list[FRF], fs: float, window: str, name: str,
                  stimulus: str = "random") -> list[str]:
    out = []
    pw = np.asarray(acc.seg_power)
    if stimulus != "sweep" and len(pw) >= 4 and pw[0] > TRANSIENT_RATIO * np.median(pw[1:]):
        out.append(f"start transient: the first segment of '{name}' has "
                   f"{pw[0] / np.median(pw[1:]):.1f}x the median power; trim the start")
    if window == "boxcar":
        out.append(f"leakage: '{name}' is analysed with a rectangular window but is not "
                   "periodic in the segment; use a Hann window or a periodic stimulus")
    df = frfs[0].freq_hz[0] if frfs else fs
    for f in frfs:
        if f.output != "displacement" or f.coherence is None:
            continue
        mag = np.where(f.coherence >= LOW_COHERENCE, np.abs(f.response), 0.0)
        k = int(np.argmax(mag))
        half = mag > mag[k] / np.sqrt(2)
        if 0 < k < len(mag) - 1 and half.sum() < 4:
            out.append(f"leakage: the resonance of {f.name} near {f.freq_hz[k]:.3g} Hz spans "
                       f"only {int(half.sum())} line(s) of {df:.3g} Hz; the estimate is biased "
                       "there; use longer segments (nperseg) or a periodic stimulus")
    return out


def _distortion_problems(acc, exc, outs, name, est) -> list[str]:
    d = distortion(acc, exc)
    if d is None:
        return []
    est.details["distortion"] = {o: {"ratio": r, "level_db": lv} for o, r, lv in
                                 zip(outs, d["ratio"], d["level_db"], strict=True)}
    out = []
    for o, r, lv in zip(outs, d["ratio"], d["level_db"], strict=True):
        if r > DISTORTION_RATIO:
            out.append(f"nonlinear distortion: the {o} of '{name}' has energy at the "
                       f"{d['n_lines']} non-excited lines {r:.1f}x the noise ({lv:.1f} dB re "
                       "the excited lines); lower the amplitude or check rubber bands/friction")
    return out


def amplitude_dependence(frfs: list[FRF]) -> list[str]:
    """Problems for FRFs of one path that differ between runs more than their noise allows."""
    out = []
    by: dict[str, list[FRF]] = {}
    for f in frfs:
        if f.variance is not None and not f.metadata.get("derived"):
            by.setdefault(f.path, []).append(f)
    for path, group in by.items():
        for a, b in zip(group, group[1:], strict=False):
            fa, ia, ib = np.intersect1d(np.round(a.freq_hz, 9), np.round(b.freq_hz, 9),
                                        return_indices=True)
            if len(fa) < 3:
                continue
            v = a.variance[ia] + b.variance[ib]
            ok = np.isfinite(v) & (v > 0)
            stat = np.mean(np.abs(a.response[ia] - b.response[ib])[ok] ** 2 / v[ok])
            if stat > DISTORTION_RATIO:
                out.append(f"nonlinear distortion: {path} differs between '{a.name}' and "
                           f"'{b.name}' by {stat:.1f}x the noise (FRF changes with amplitude); "
                           "fit each amplitude separately or lower the amplitude")
    return out


def path_of(output: str, input: str, mode: str) -> str:
    """Path name of a measured pair (re-exported for callers)."""
    return path_name(output, input, mode)


def _sweep_estimate(blocks, fs, mode, inp, outs, name):
    """A sweep as one transient record: H = Y/X from whole-record DFTs.

    The sweep starts from rest and its response has died out well before the end (the
    sweep's last frequencies are far above the resonance), so the DFT ratio is the FRF
    without a window. Output noise comes from the lines the sweep does not excite.
    """
    data = [np.concatenate(c) for c in zip(*[[b[r] for r in [inp] + outs] for b in blocks],
                                            strict=True)]
    n = len(data[0])
    spec = scipy.fft.rfft(np.vstack(data) - np.mean(data, axis=1, keepdims=True), axis=-1)
    px = np.abs(spec[0]) ** 2
    exc = excited_lines(spec[0])
    quiet = np.flatnonzero(px < EXCITED_REL_POWER * px.max() * 1e-2)
    quiet = quiet[quiet > exc.max()] if len(exc) else quiet
    if len(quiet) < MIN_NOISE_LINES:
        raise DataFormatError(f"recording '{name}': the sweep excites the whole band, so "
                              "its noise cannot be estimated; end the sweep below fs/2")
    freq = np.fft.rfftfreq(n, 1 / fs)
    noise_x = np.median(px[quiet]) / np.log(2)
    frfs = []
    for i, o in enumerate(outs):
        y = spec[i + 1, exc]
        h = y / spec[0, exc]
        noise_y = np.median(np.abs(spec[i + 1, quiet]) ** 2) / np.log(2)
        var = (noise_y + np.abs(h) ** 2 * noise_x) / px[exc]
        coh = np.abs(y) ** 2 / (np.abs(y) ** 2 + noise_y)
        meta = {"method": "sweep-dft", "n_averages": 1}
        frfs.append(_make_frf(freq[exc], h, inp, o, mode, coh, var, name, meta))
    est = FRFEstimate(name, "sweep-dft", frfs, [f.path for f in frfs], 1, fs / n)
    est.problems += _coherence_check(frfs)
    return est
