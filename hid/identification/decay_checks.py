"""Is a free decay measurable and is its fit to be trusted? One line says what to do.

No motion, pure noise, a clipped sensor, less than one cycle: :class:`DataFormatError`
naming what to record instead. A fit whose residual stands far above the sensor noise:
a warning naming the likely cause (dry friction, clipping, a wrong segment, another mode,
nonlinearity), and the decay is not used -- unless the fit explains nearly all of the
signal and the residual sits at the mode's own frequency: a structure that softens as it
decays, whose linear f_n and zeta are kept with a note.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hid.errors import Advice, DataFormatError, Fix
from hid.identification import release

if TYPE_CHECKING:
    from hid.identification.decay_types import DecayFit

#: a decay whose residual rms exceeds this many noise sigmas is not explained by the model
#: alone ...
RESIDUAL_RATIO = 3.0
#: ... but one whose fit explains this fraction of the signal's power, with the residual
#: at the mode's own frequency, is a measured nonlinear decay: its answer is kept
EXPLAINED = 0.95
#: the residual is at the mode's own frequency within this fraction of f_d or this many
#: half-power bandwidths (2 zeta f)
OWN_MODE, OWN_BANDWIDTHS = 0.03, 5.0
#: a record counts as clipped if its extreme value is held over this fraction of a period
CLIP_PERIODS = 0.75
UNIT = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}
#: the argument that picks one mode out of several
BAND = Fix("band", "(LO, HI)", "LO:HI", "")


def too_short(where: str, duration: float, period: float) -> DataFormatError:
    return DataFormatError(
        f"{where}: decay too short to measure ({duration:.3g} s of a {period:.3g} s period: "
        "less than one cycle stands above the noise); record longer after the release, or "
        "release from a larger offset")


def explained(data: np.ndarray, fit: np.ndarray, baseline: np.ndarray) -> float:
    """Fraction of the signal's power (about the fitted baseline) the fit explains."""
    u = np.asarray(data) - np.asarray(baseline)
    res = np.asarray(data) - np.asarray(fit)
    power = float(u @ u)
    return 1.0 - float(res @ res) / power if power > 0 else float("nan")


def _residual_peak(d: DecayFit) -> float:
    res = np.asarray(d.data) - np.asarray(d.fit)
    fs = 1.0 / float(d.t[1] - d.t[0])
    n = 1 << int(np.ceil(np.log2(4 * len(res))))
    f = np.fft.rfftfreq(n, 1 / fs)
    spec = np.abs(np.fft.rfft(res * np.hanning(len(res)), n))
    return float(f[1 + np.argmax(spec[1:])])


def misfit(d: DecayFit, where: str, band: tuple[float, float] | None = None
           ) -> tuple[list[str], list[str]]:
    """(warnings, notes) of a decay whose residual stands far above the noise.

    The fit is judged against the signal (the fraction of it explained) and against the
    noise apart. A decay explained to EXPLAINED whose residual sits at the mode's own
    frequency is a structure whose frequency and damping change with amplitude: its
    linear f_n and zeta are kept, with a note. Dry friction, clipping, a wrong segment, a
    decay explained less well, or another mode: a warning, and the decay is not used.
    """
    ratio = d.residual_rms / max(d.noise_rms, 1e-300)
    if ratio <= RESIDUAL_RATIO or d.residual_rms < 1e-9 * float(np.ptp(d.data)):
        return [], []
    period = 2 * np.pi / d.omega_d
    res = np.asarray(d.data) - np.asarray(d.fit)
    head = res[: max(int(len(res) * 0.1), 2)]
    fs = 1.0 / float(d.t[1] - d.t[0])
    share = f"{100 * d.explained:.1f} % of the signal explained"
    noted = f"{where}: the decay residual is {ratio:.3g} x the noise ({share}): "
    if d.envelope_kind == "coulomb":
        cause = "dry (Coulomb) friction: the peaks fall on a line, not an exponential"
    elif clipped(np.asarray(d.data), period * fs):
        cause = "the sensor clipped (flat tops at its range limit); reduce the release " \
                "offset or use a sensor with a larger range"
    elif np.sum(head ** 2) > 0.6 * np.sum(res ** 2) and d.explained < EXPLAINED:
        cause = "a wrong segment: the residual sits at the start (a hold, push or impact " \
                "in the free response); check the release"
    else:
        fr = _residual_peak(d)
        harm = fr / d.f_d
        own = abs(fr - d.f_d) < max(OWN_MODE * d.f_d, OWN_BANDWIDTHS * d.zeta * d.f_d)
        if own or (abs(harm - round(harm)) < 0.05 and round(harm) >= 2):
            what = (f"the residual sits at the mode's own frequency ({fr:.4g} Hz against "
                    f"f_d = {d.f_d:.4g} Hz)" if own else
                    f"the residual is at {round(harm)} x f_d = {fr:.4g} Hz")
            if d.explained >= EXPLAINED:
                return [], [noted + what + ": the structure is not linear (its frequency "
                            "and damping change with amplitude: see the backbone); f_n and "
                            "zeta are the best single damped sine over the decay"]
            cause = f"nonlinearity ({what})"
        else:
            other = f"another mode (residual at {fr:.4g} Hz, fitted f_d = {d.f_d:.4g} Hz)"
            cause = Advice(other, "; give ", BAND, " around the mode of interest") \
                if band is None else \
                Advice(other, f"; the band {band[0]:g}-{band[1]:g} Hz given still passes it: "
                       "narrow ", BAND, f" around {d.f_d:.4g} Hz, away from {fr:.4g} Hz")
    return [Advice(noted + "likely ", cause, "; this decay is not used")], []


def clipped(x: np.ndarray, period_n: float) -> bool:
    span = float(np.ptp(x))
    for ext in (x.max(), x.min()):
        hit = np.flatnonzero(np.abs(x - ext) <= 1e-9 * span)
        if len(hit) > 2 and hit[-1] - hit[0] > CLIP_PERIODS * period_n and \
                len(hit) > 0.02 * period_n:
            return True
    return False


def check_clipping(q: np.ndarray, period_n: float, where: str, role: str) -> None:
    """A sensor at its range limit: the record's extreme value is held on two swings less
    than 1.5 periods apart (a hold at the release offset is one run, not two)."""
    span = float(np.ptp(q))
    for ext in (float(q.max()), float(q.min())):
        at = np.abs(q - ext) <= 1e-9 * span
        d = np.diff(np.r_[0, at.astype(int), 0])
        starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
        keep = (stops - starts) >= 2
        a, b = starts[keep], stops[keep]
        if len(a) >= 2 and np.min(a[1:] - b[:-1]) < 1.5 * period_n:
            raise DataFormatError(
                f"{where}: the {role} is clipped at {ext:.6g} {UNIT[role]} (the sensor "
                "saturated on the swings); record with a larger sensor range or release "
                "from a smaller offset")


def no_decay(where: str, role: str, band) -> DataFormatError:
    inband = f" in the band {band[0]:g}:{band[1]:g} Hz" if band else ""
    return DataFormatError(f"{where}: no free decay found in the {role}{inband}; release the "
                           "moving part from an offset of several mm in CURRENT OFF mode and "
                           "record at least 3 cycles of the free response")


def check_motion(q: np.ndarray, fs: float, where: str, role: str, sigma: float) -> None:
    """No motion at all, or nothing but noise: say what to record instead."""
    if len(q) < 16 or float(np.ptp(q)) == 0.0:
        raise DataFormatError(f"{where}: the {role} does not move; release the moving part "
                              "from an offset of several mm in CURRENT OFF mode and record "
                              "its free response")
    f, _ = release.signal_band(q, fs, sigma)
    if not len(f):
        raise DataFormatError(f"{where}: the {role} is pure noise (nothing stands "
                              f"{release.SPECTRUM_SNR:g}x above it); release from a larger "
                              "offset or check that the sensor is connected")
