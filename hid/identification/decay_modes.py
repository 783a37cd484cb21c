"""A record ringing in several modes, without a ``band``: every mode from one joint fit.

Each free response (an impact ring-down, a hand release) is found as the single-mode
path finds it (:mod:`hid.identification.release`): the activity peaks (over a period of
the lowest mode) give candidates;
the joint multi-mode model (:mod:`hid.identification.multimode`) fitted from there is
extrapolated back until the data leave it (the impact or the hold before the release),
a spike in its first period moves the start past it, and the segment ends where the
residual stands out for two periods (the next push).

Each mode is then reported as a :class:`DecayFit` of its own: the data with the other
modes' fitted sines removed, so that the log decrement, backbone and second opinion of
the single-mode path apply to it unchanged, and the joint fit's residual is its
residual. Its error bars are the joint fit's (they carry the coupling of close modes),
or the single-mode robust ones when those are larger.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hid.errors import DataFormatError
from hid.identification import damped_sine as ds
from hid.identification import multimode as mm
from hid.identification import release
from hid.identification.decay_checks import EXPLAINED, OWN_BANDWIDTHS, OWN_MODE
from hid.identification.decay_types import DecayAnalysis, DecayFit

#: the joint fit looks for modes up to this factor above the highest spectral peak
TOP = 1.5
#: at most this many segment adjustments (spike, end, back-extension)
MAX_STEPS = 5

__all__ = ["analyse_modes"]


def analyse_modes(q: np.ndarray, sigma: float, ctx, found: list[float],
                  build: Callable[..., DecayFit]) -> DecayAnalysis:
    """Every mode of every free response of ``q`` by the joint fit (empty if none).

    ``build`` makes a checked DecayFit of one damped sine (``decay.build``: the single-mode
    path's checks, log decrement, backbone and second opinion)."""
    rec, role, where, mass = ctx
    fs, order = rec.fs, ds.ORDER[role]
    out = DecayAnalysis()
    # the activity over a period of the lowest mode: the beating of the others is no
    # release; a candidate inside a segment already explained is not one either
    f0, f_top = min(found), min(TOP * max(found), 0.4 * fs)
    lower = 0
    for pk in release.candidates(q, fs, f0, sigma):
        if pk < lower:
            continue
        got = segment(q, fs, order, sigma, pk, lower, len(q), f0, f_top)
        if got is None:
            continue
        s, e, mf = got
        t0 = rec.t0 + s / fs
        decays = mode_decays(np.arange(e - s) / fs, q[s:e], mf, sigma,
                             f"{where} at t={t0:.2f} s", t0, role, build)
        for d in decays:
            d.recording, d.added_mass = rec.name, mass
        out.decays += decays
        lower = e
    return out


def segment(q: np.ndarray, fs: float, order: int, sigma: float, peak: int, lower: int,
            upper: int, f0: float, f_top: float):
    """``(start, stop, ModeFit)`` of the free response around activity ``peak``; None if
    no mode stands above the noise there."""
    period = max(int(fs / f0), 1)
    s, e, extended = max(int(peak), lower), upper, False
    mf = None
    for _ in range(MAX_STEPS):
        if e - s < max(2 * period, 16):
            return None
        t = np.arange(e - s) / fs
        mf = mm.fit_modes(t, q[s:e], order, sigma, f_top)
        if mf is None:
            return None
        res = q[s:e] - mm.model(mf.p, t, order)
        thr = release.RUN_SIGMAS * max(release.robust_rms(res), sigma, 1e-300)
        head = min(period, len(res))
        bad = np.abs(res[:head]) > thr
        rest = res[head:3 * head]
        local = len(rest) == 0 or np.sqrt(np.mean(res[:head] ** 2)) > \
            3 * np.sqrt(np.mean(rest ** 2))
        if release.first_run(bad) is not None and local:     # a spike or the impact
            s += int(np.flatnonzero(bad)[-1]) + 1
            continue
        mr = release._moving_rms(res, period)
        over = release._persistent(~(mr[head:] <= thr), 2 * period)
        if over is not None and head + over < len(res) - 2 * period:   # the next push
            e = s + head + over
            continue
        if not extended and s > lower:      # back to where the data leave the model
            extended = True
            lo = max(lower, s - period)
            with np.errstate(over="ignore", invalid="ignore"):
                rb = np.abs(q[lo:s] - mm.model(mf.p, (np.arange(lo, s) - s) / fs, order))
            j = release.first_run(~(rb[::-1] <= thr))
            back = len(rb) if j is None else j
            if back > 0:
                s -= back
                continue
        return s, e, mf
    return (s, e, mf) if mf is not None else None


def mode_decays(t: np.ndarray, q: np.ndarray, mf: mm.ModeFit, sigma: float, where: str,
                t_start: float, role: str, build: Callable[..., DecayFit]) -> list[DecayFit]:
    """One DecayFit per mode of the joint fit ``mf`` (mode 0 the lowest)."""
    fs = 1.0 / float(t[1] - t[0])
    joint = mm.model(mf.p, t, mf.order)
    baseline = mf.p[-2] + mf.p[-1] * t
    u = q - baseline
    explained = 1.0 - float(np.sum((q - joint) ** 2)) / max(float(u @ u), 1e-300)
    out: list[DecayFit] = []
    for i, md in enumerate(mf.modes):
        own = mm.oscillation(mf, i, t)
        x = q - (joint - baseline - own)          # the other modes removed
        cov = _block(mf, md)
        sf = ds.SineFit(np.array([md.a, md.omega_d, md.b, md.c, mf.p[-2], mf.p[-1]]), cov,
                        mf.rms, mf.order)
        label = f"{where}, mode {len(out)} ({md.f_n:.4g} Hz)"
        try:
            d = build(t, x, sf, sigma, label, t_start, role, None)
        except DataFormatError as exc:
            mf.rejected.append(f"{md.f_n:.4g} Hz: {exc}")
            continue
        if np.trace(md.cov) >= np.trace(d.cov):      # the joint one carries the coupling
            d.cov, d.std, d.std_basis = md.cov, md.std(), mf.std_basis
        d.mode, d.joint, d.explained = len(out), mf, explained
        _other_mode_residual(d, mf, i, fs)
        out.append(d)
    return out


def _block(mf: mm.ModeFit, md: mm.Mode) -> np.ndarray:
    """The 6x6 covariance of (a, w_d, b, c, q0, q1) of mode ``md`` in the joint fit."""
    i = next(k for k in range(len(mf.p) // 4) if mf.p[4 * k + 1] == md.omega_d)
    idx = [4 * i, 4 * i + 1, 4 * i + 2, 4 * i + 3, len(mf.p) - 2, len(mf.p) - 1]
    return np.array(mf.cov[np.ix_(idx, idx)])


def _other_mode_residual(d: DecayFit, mf: mm.ModeFit, i: int, fs: float) -> None:
    """A well-explained record whose residual sits at another fitted mode's frequency:
    that mode is not linear, this one's answer is kept (the warning becomes a note)."""
    if not d.warnings or not d.explained >= EXPLAINED:
        return
    res = np.asarray(d.data) - np.asarray(d.fit)
    n = 1 << int(np.ceil(np.log2(4 * len(res))))
    spec = np.abs(np.fft.rfft(res * np.hanning(len(res)), n))
    fr = float(np.fft.rfftfreq(n, 1 / fs)[1 + np.argmax(spec[1:])])
    for j, other in enumerate(mf.modes):
        f_d = other.omega_d / (2 * np.pi)
        if j != i and abs(fr - f_d) < max(OWN_MODE * f_d, OWN_BANDWIDTHS * other.zeta * f_d):
            d.notes.append(f"the residual ({d.residual_rms:.3g} {d.unit}) sits at the "
                           f"{f_d:.4g} Hz mode's frequency: that mode is not linear (see its "
                           "backbone); this mode's f_n and zeta are kept")
            d.warnings = []
            return
