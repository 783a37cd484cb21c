"""A fully discrete tracking controller for a transfer system: filtered model-inverse
feedforward with delay compensation, plus PI feedback with stated margins.

From a model of the transfer system ``P(s) = xm / u`` (a ``hid.transfer/1`` file, one
identified by ``hid fit``, or a :class:`~hid.models.transfer_system.TransferSystem`)::

    u = FF(z) d + FB(z) (d - xm)          d: the target (numerical interface DOF)

* **Feedforward** ``FF(s) = F(s) / P(s)`` discretised by Tustin at the loop rate. ``F`` is
  a Bessel low-pass (distinct poles, flat group delay) of order ``r + q`` (``r`` the
  relative degree of P, so FF is proper) at ``cutoff_hz``, with a numerator of degree
  ``q`` = ``lead_terms`` that matches ``e^(s tau)`` to order q at s = 0: a delay
  compensator (polynomial extrapolation over ``tau``). ``tau`` is chosen so that the
  sampled chain (ZOH plant, one-sample command latency, feedback included) has zero
  phase delay at ``f_ref_hz``. Non-minimum-phase zeros of P are mirrored into the left
  half-plane before inversion (the magnitude is inverted, the all-pass left alone).
* **Feedback** ``FB(s) = kp + ki / s`` (Tustin) on the measured displacement: it corrects
  what the model gets wrong; its loop ``FB(z) P(z)`` has the gain, phase and delay margins
  stated in the result, for the nominal plant and the worst of ``plants`` (e.g. the
  benchmark's perturbed plants or draws from a fit's covariance).

The feedforward acts on the target, which carries no A/D noise; the feedback's gain on
the noisy measurement is kept low (kp = 1 by default), so converter and sensor noise
reach the command attenuated. Actuator limits (stroke, velocity, force) depend on the
record: the hybrid run checks them.

The result writes a ``hid.controller/1`` file (z-domain blocks at the design rate) that
``hid benchmark vrths --controller`` and ``hid simulate`` (a test plan's
``transfer.controller``) run unchanged, and beside it the C function
(:mod:`hid.design.ccode`) of the same difference equations with inputs ``u[0] = d``,
``u[1] = xm`` and output the command.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import optimize, signal

from hid.design.ccode import CFunction, c_from_ss
from hid.errors import DesignError

#: the vRTHS benchmark's loop rate (Hz)
RATE_HZ = 4096.0
#: the benchmark's bound on the controller's time delay (section 3.4, item 8)
MAX_DELAY_S = 10e-3
#: gain-margin and phase-margin floors below which the design warns
MIN_GAIN_MARGIN_DB = 6.0
MIN_PHASE_MARGIN_DEG = 30.0
#: frequency grid (Hz, fraction of Nyquist) of the margin search
_GRID = np.geomspace(1e-3, 0.999, 6000)


@dataclass(frozen=True)
class LoopMargins:
    """Margins of the feedback loop ``FB(z) P(z)`` (sampled plant, one-step latency).

    Parameters
    ----------
    stable : bool
        Closed feedback loop stable (all poles inside the unit circle).
    gain_margin_db : float
        Gain increase (dB) that makes the loop marginal (inf: none does).
    phase_margin_deg : float
        Smallest distance of the phase from -180 deg at any gain crossover (inf: |L| < 1
        everywhere).
    delay_margin_ms : float
        Extra pure delay (ms) that makes the loop marginal: the smallest over the gain
        crossovers of the phase lag it must add there over the frequency.
    crossover_hz : float
        The gain crossover that sets the delay margin (nan: none).
    """

    stable: bool
    gain_margin_db: float
    phase_margin_deg: float
    delay_margin_ms: float
    crossover_hz: float

    def to_dict(self) -> dict[str, Any]:
        return {"stable": self.stable, "gain_margin_db": self.gain_margin_db,
                "phase_margin_deg": self.phase_margin_deg,
                "delay_margin_ms": self.delay_margin_ms, "crossover_hz": self.crossover_hz}


@dataclass(frozen=True)
class TrackingDesign:
    """A designed tracking controller: z-domain blocks, margins, what it assumes."""

    rate_hz: float
    feedforward: tuple[tuple[float, ...], tuple[float, ...]]
    feedback: tuple[tuple[float, ...], tuple[float, ...]]
    cutoff_hz: float
    lead_terms: int
    lead_s: float
    kp: float
    ki: float
    predicted_delay_ms: float
    nominal: LoopMargins
    worst: LoopMargins
    n_plants: int
    n_stable: int
    plant_name: str = ""
    warnings: list[str] = field(default_factory=list)

    @property
    def stable(self) -> bool:
        return self.nominal.stable and self.n_stable == self.n_plants

    def controller_doc(self, name: str = "") -> dict[str, Any]:
        """The ``hid.controller/1`` document (z-domain blocks at ``rate_hz``)."""
        notes = (f"hid design: Bessel-filtered model inverse (cutoff {self.cutoff_hz:g} Hz, "
                 f"{self.lead_terms}-term delay compensation over {self.lead_s * 1e3:.4g} ms)"
                 f" + PI (kp {self.kp:g}, ki {self.ki:g} 1/s), Tustin at {self.rate_hz:g} Hz;"
                 f" nominal feedback margins {_margin_text(self.nominal)}; worst over "
                 f"{self.n_plants} plants {_margin_text(self.worst)}")
        blk = {"domain": "z", "rate_hz": self.rate_hz}
        return {"schema": "hid.controller/1",
                "name": name or f"hid tracking controller for {self.plant_name or 'plant'}",
                "notes": notes, "method": "tustin",
                "feedback": {"num": list(self.feedback[0]), "den": list(self.feedback[1]),
                             **blk},
                "feedforward": {"num": list(self.feedforward[0]),
                                "den": list(self.feedforward[1]), **blk}}

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One discrete system, inputs [d, xm], output u: the controller as it runs."""
        Af, Bf, Cf, Df = _tf2ss(*self.feedforward)
        Ab, Bb, Cb, Db = _tf2ss(*self.feedback)
        nf, nb = Af.shape[0], Ab.shape[0]
        A = np.block([[Af, np.zeros((nf, nb))], [np.zeros((nb, nf)), Ab]])
        B = np.block([[Bf, np.zeros((nf, 1))], [Bb, -Bb]])
        C = np.hstack([Cf, Cb])
        D = np.array([[Df[0, 0] + Db[0, 0], -Db[0, 0]]])
        return A, B, C, D

    def c_function(self, name: str = "tracking_controller") -> CFunction:
        """The controller as a self-contained C function (inputs d, xm; output u)."""
        A, B, C, D = self.state_space()
        return c_from_ss(A, B, C, D, name, rate_hz=self.rate_hz, description=(
            "Tracking controller designed by hid: u = FF(d) + FB(d - xm), SI (m).\n"
            "Inputs: u[0] = d, the target displacement; u[1] = xm, the measured one.\n"
            "Output: y[0] = the command displacement (m) before the D/A."))

    def write(self, path: str | os.PathLike, force: bool = False,
              c_name: str = "tracking_controller") -> tuple[Path, Path]:
        """Write the controller file and, beside it (same stem, ``.c``), its C function."""
        import tomli_w

        from hid.io.fileio import write_text_atomic

        p = Path(path)
        cpath = p.with_suffix(".c")
        if not force and cpath.exists():
            raise DesignError(f"{cpath} exists; pass force=True to overwrite it")
        out = write_text_atomic(p, tomli_w.dumps(self.controller_doc()), force)
        return out, self.c_function(c_name).write(cpath, force)

    def summary(self) -> dict[str, Any]:
        return {"rate_hz": self.rate_hz, "cutoff_hz": self.cutoff_hz,
                "lead_terms": self.lead_terms, "lead_ms": 1e3 * self.lead_s, "kp": self.kp,
                "ki": self.ki, "predicted_delay_ms": self.predicted_delay_ms,
                "nominal": self.nominal.to_dict(), "worst": self.worst.to_dict(),
                "n_plants": self.n_plants, "n_stable": self.n_stable, "stable": self.stable,
                "warnings": list(self.warnings)}


def _margin_text(m: LoopMargins) -> str:
    return (f"GM {m.gain_margin_db:.3g} dB, PM {m.phase_margin_deg:.3g} deg, delay margin "
            f"{m.delay_margin_ms:.3g} ms" + ("" if m.stable else " UNSTABLE"))


def _tf2ss(num, den):
    num, den = np.asarray(num, float), np.asarray(den, float)
    if len(np.trim_zeros(den, "f")) == 1:
        return (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                np.array([[num[-1] / den[-1]]]))
    return signal.tf2ss(num, den)


def plant_tf(transfer) -> tuple[np.ndarray, np.ndarray, str]:
    """(num, den, name) of xm / u from a TransferSystem, a path, or (num, den)."""
    from hid.io.transferfile import read_transfer
    from hid.models.transfer_system import TransferSystem

    if isinstance(transfer, str | os.PathLike):
        transfer = read_transfer(transfer)
    if isinstance(transfer, TransferSystem):
        num, den = signal.ss2tf(transfer.A, transfer.B, transfer.C[:1], np.zeros((1, 1)))
        num = np.asarray(num, float).ravel()
        num[np.abs(num) < 1e-12 * np.max(np.abs(num))] = 0.0
        return np.trim_zeros(num, "f"), np.asarray(den, float), transfer.name
    try:
        num, den = (np.trim_zeros(np.atleast_1d(np.asarray(x, float)), "f") for x in transfer)
    except (TypeError, ValueError):
        raise DesignError("transfer must be a hid.transfer/1 file, a TransferSystem or "
                          "(num, den) of xm / u") from None
    return num, den, ""


def bessel_denominator(order: int, cutoff_hz: float) -> np.ndarray:
    """Bessel low-pass denominator (descending powers of s), unit DC gain, -3 dB at cutoff."""
    _, p, _ = signal.bessel(order, 2 * np.pi * cutoff_hz, analog=True, output="zpk",
                            norm="mag")
    D = np.real(np.poly(p))
    return D / D[-1]


def lead_numerator(D: np.ndarray, tau: float, q: int) -> np.ndarray:
    """Degree-q N(s) with N / D = e^(s tau) + O(s^(q+1)): the Taylor terms of D e^(s tau)."""
    Da = np.asarray(D, float)[::-1]
    e = [tau ** k / math.factorial(k) for k in range(q + 1)]
    Na = [sum(Da[j] * e[k - j] for j in range(min(k, len(Da) - 1) + 1)) for k in range(q + 1)]
    return np.array(Na[::-1])


def _minimum_phase(num: np.ndarray) -> np.ndarray:
    z = np.roots(num) if len(num) > 1 else np.zeros(0)
    if not np.any(z.real > 0):
        return num
    mirrored = np.where(z.real > 0, -z.real + 1j * z.imag, z)
    out = np.real(np.poly(mirrored)) * num[0]
    return out * (np.polyval(num, 0.0) / np.polyval(out, 0.0))


def _sampled(num, den, h: float) -> tuple[np.ndarray, np.ndarray]:
    n, d, _ = signal.cont2discrete((num, den), h, method="zoh")
    return np.asarray(n, float).ravel(), np.asarray(d, float)


def _fr(num, den, z):
    return np.polyval(num, z) / np.polyval(den, z)


def loop_margins(fb: tuple, pd: tuple, h: float) -> LoopMargins:
    """Margins of ``L = FB(z) Pd(z)`` (z-domain (num, den) pairs) at step ``h``."""
    char = np.polyadd(np.polymul(fb[1], pd[1]), np.polymul(fb[0], pd[0]))
    stable = bool(np.all(np.abs(np.roots(char)) < 1.0))
    w = _GRID * np.pi / h
    z = np.exp(1j * w * h)
    L = _fr(*fb, z) * _fr(*pd, z)
    mag, pm, dm, wc = np.abs(L), [], [], []     # pm: to -180 deg, the shorter way round
    def gain(x: float) -> complex:
        zc = np.exp(1j * x * h)
        return complex(_fr(*fb, zc) * _fr(*pd, zc))

    for i in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0):
        w_c = optimize.brentq(lambda x: np.log(abs(gain(x))), w[i], w[i + 1], xtol=1e-12,
                              rtol=1e-12)
        Lc = gain(w_c)
        lag = np.mod(np.angle(Lc) + np.pi, 2 * np.pi)     # phase an extra delay must add
        pm.append(min(lag, 2 * np.pi - lag))
        dm.append(lag / w_c)
        wc.append(w_c)
    gm = []
    im = L.imag
    for i in np.flatnonzero(np.diff(np.sign(im)) != 0):
        if L.real[i] + L.real[i + 1] >= 0:
            continue
        w_p = optimize.brentq(lambda x: gain(x).imag, w[i], w[i + 1], xtol=1e-12, rtol=1e-12)
        re = gain(w_p).real
        if re < 0:
            gm.append(-20 * np.log10(-re))
    j = int(np.argmin(dm)) if dm else None
    return LoopMargins(stable, float(min(gm)) if gm else float("inf"),
                       float(np.degrees(min(pm))) if pm else float("inf"),
                       1e3 * float(dm[j]) if j is not None else float("inf"),
                       float(wc[j] / (2 * np.pi)) if j is not None else float("nan"))


def _feedforward(num, den, cutoff_hz: float, q: int, tau: float, h: float):
    """FF(z): Tustin of F(s) / P(s), F the delay-compensating Bessel low-pass."""
    r = len(den) - len(num)
    D = bessel_denominator(r + q, cutoff_hz)
    N = lead_numerator(D, tau, q)
    nz, dz = signal.bilinear(np.polymul(N, den), np.polymul(D, _minimum_phase(num)),
                             fs=1.0 / h)
    return np.asarray(nz, float), np.asarray(dz, float)


def _tracking(ff, fb, pd, z):
    """xm / d of the sampled chain: Pd (FF + FB) / (1 + Pd FB)."""
    P = _fr(*pd, z)
    B = _fr(*fb, z)
    return P * (_fr(*ff, z) + B) / (1 + P * B)


def _check_options(rate_hz, cutoff_hz, lead_terms, kp, ki, f_ref_hz) -> None:
    for name, v in (("rate_hz", rate_hz), ("cutoff_hz", cutoff_hz), ("kp", kp),
                    ("f_ref_hz", f_ref_hz)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not (
                np.isfinite(v) and v > 0):
            raise DesignError(f"{name} = {v!r} must be a number > 0")
    if isinstance(ki, bool) or not isinstance(ki, int | float) or not (
            np.isfinite(ki) and ki >= 0):
        raise DesignError(f"ki = {ki!r} must be a number >= 0")
    if not 0.5 * rate_hz > cutoff_hz:
        raise DesignError(f"cutoff_hz = {cutoff_hz:g} must be below the Nyquist frequency "
                          f"({0.5 * rate_hz:g} Hz); for example {rate_hz / 20:g}")
    if isinstance(lead_terms, bool) or lead_terms not in (0, 1, 2, 3):
        raise DesignError(f"lead_terms = {lead_terms!r} must be 0, 1, 2 or 3")


def design_tracking_controller(transfer, rate_hz: float = RATE_HZ, cutoff_hz: float = 200.0,
                               lead_terms: int = 2, kp: float = 1.0, ki: float = 50.0,
                               plants=(), f_ref_hz: float = 2.0) -> TrackingDesign:
    """Design the tracking controller of the module doc for the model ``transfer``.

    ``plants``: other models (same forms as ``transfer``) the feedback loop must also
    stabilise; the result states the worst margins over them. ``f_ref_hz``: where the
    delay compensation zeroes the tracking phase delay (below the structure's first mode).
    """
    _check_options(rate_hz, cutoff_hz, lead_terms, kp, ki, f_ref_hz)
    num, den, name = plant_tf(transfer)
    if len(num) == 0 or not np.all(np.isfinite(np.r_[num, den])):
        raise DesignError("the transfer-system model has no finite non-zero xm / u")
    h = 1.0 / rate_hz
    pd = _sampled(num, den, h)
    fb = tuple(np.asarray(x, float) for x in signal.bilinear([kp, ki], [1.0, 0.0],
                                                             fs=rate_hz))
    z_ref = np.exp(1j * 2 * np.pi * f_ref_hz * h)
    tau = 0.0
    for _ in range(6):      # the lead that zeroes the phase delay at f_ref (converges fast)
        ff = _feedforward(num, den, cutoff_hz, lead_terms, tau, h)
        delay = -np.angle(_tracking(ff, fb, pd, z_ref)) / (2 * np.pi * f_ref_hz)
        tau += delay
    ff = _feedforward(num, den, cutoff_hz, lead_terms, tau, h)
    delay = float(-np.angle(_tracking(ff, fb, pd, z_ref)) / (2 * np.pi * f_ref_hz))
    nominal = loop_margins(fb, pd, h)
    others = [loop_margins(fb, _sampled(*plant_tf(p)[:2], h), h) for p in plants]
    worst = _worst([nominal, *others])
    warnings = _warnings(nominal, worst, others, tau)
    return TrackingDesign(rate_hz, (tuple(ff[0]), tuple(ff[1])), (tuple(fb[0]), tuple(fb[1])),
                          float(cutoff_hz), int(lead_terms), float(tau), float(kp), float(ki),
                          1e3 * delay, nominal, worst, len(others),
                          sum(m.stable for m in others), name, warnings)


def _worst(ms: list[LoopMargins]) -> LoopMargins:
    k = int(np.argmin([m.delay_margin_ms for m in ms]))
    return LoopMargins(all(m.stable for m in ms), min(m.gain_margin_db for m in ms),
                       min(m.phase_margin_deg for m in ms), ms[k].delay_margin_ms,
                       ms[k].crossover_hz)


def _warnings(nominal: LoopMargins, worst: LoopMargins, others: list[LoopMargins],
              tau: float) -> list[str]:
    out = []
    if not nominal.stable:
        out.append("UNSTABLE: the feedback loop is unstable with the nominal plant; lower kp "
                   "or ki")
    bad = sum(not m.stable for m in others)
    if bad:
        out.append(f"UNSTABLE: the feedback loop is unstable with {bad} of {len(others)} "
                   "plants; lower kp or ki")
    if worst.gain_margin_db < MIN_GAIN_MARGIN_DB or worst.phase_margin_deg < \
            MIN_PHASE_MARGIN_DEG:
        out.append(f"thin margins: worst gain margin {worst.gain_margin_db:.3g} dB, phase "
                   f"margin {worst.phase_margin_deg:.3g} deg (aim for >= "
                   f"{MIN_GAIN_MARGIN_DB:g} dB and {MIN_PHASE_MARGIN_DEG:g} deg)")
    if abs(tau) > MAX_DELAY_S:
        out.append(f"LIMIT: the delay compensation spans {tau * 1e3:.3g} ms, more than the "
                   f"benchmark's {MAX_DELAY_S * 1e3:g} ms controller delay")
    return out
