"""Dynamic force feedforward (thesis eq 4.5 / 6.1) in a proper, filtered form.

The feedforward that cancels the interface force completely is ``(R + L s) F / Bl``
coil volts (eq 6.1 times Kp): improper, so the thesis keeps only its static term R F/Bl
(ff_if). Here the static term is kept and the improper inductive term is made proper
with an n-th order Butterworth low-pass ``H = b / a`` (cutoff w_f)::

    u = Kp (r - x) + (R + L s H(s)) F / Bl = Kp (r - x) + Q F / (a Bl),  Q = R a + L s b

(a cutoff far below the loop's bandwidth is the static ff_if; H = 1 the full eq 6.1).
With the plant ``x P = Bl u - Z F``, ``Z = R + L s``, ``F = S x + F_ext``, the closed
loop (all polynomials, highest power first) is::

    x D = Bl Kp a r - (Z a - Q) F_ext,     D = a (P + Z S) - Q S + Bl Kp a

(H = 1 gives ``a (P + Bl Kp)``: the specimen disappears from the loop). A delay tau on
the coil voltage acts on ``-Q S + Bl Kp a``, so the loop in the form of
:class:`hid.models.loop.LoopPolys` is ``plant = a (P + Z S)``, ``fb0 = -Q S``,
``fb1 = Bl a``: the Kp limits (Routh), the delay margin and Kp_max with the delay follow
from :mod:`hid.design.routh` and :mod:`hid.design.delay` with the filter in the loop.
Load-cell noise n_F enters like F in the feedforward: ``x D = Q n_F``.

The formulas above are for the plain coil. The loop itself has the fitted coil's
``Z_e = N/D`` (a lossy coil, creep: :func:`hid.models.coil.coil_impedance`), with the
plant ``x P = Bl D u - N F`` (``P`` from :meth:`EMActuator.plant_poly`), while the
feedforward keeps ``Q`` (the controller's model of the coil is R + L s)::

    plant = a (P + N S),  fb0 = -D Q S,  fb1 = Bl D a,  x/F_ext = -(N a - D Q) / char

Designing the filter (:func:`design_dynamic_ff`): for each order in :data:`ORDERS`,
the highest cutoff on a grid up to a quarter of the sampling rate that keeps

* **noise** — the displacement noise the load-cell noise ``force_noise`` (N rms, white
  at the controller step) causes through the feedforward, ``x = Q n_F / D``, may exceed
  the static ff_if's (``R n_F / D_static``) by at most (in quadrature) the displacement
  noise the sensor noise ``displacement_noise`` (m rms) causes through the loop
  (``Bl Kp / D_static``); without both noises, at most :data:`NOISE_GROWTH` times the
  static ff_if's;
* **delay margin** — at least :data:`MARGIN_KEEP` of the static ff_if's (when that is
  infinite: :data:`MARGIN_DELAYS` loop delays, or :data:`MARGIN_STEPS` controller steps
  without a delay), and above the loop delay when one is given;

and of those the order with the smallest actuator deformation per external force
(``|x / F_ext| = |Z a - Q| / |D|``, what eq 6.1 exists to remove; ``L s / D_static`` for
the static ff_if) over the band below the free loop's bandwidth. The tracking error
``|1 - x/r|`` with and without the dynamic term is reported beside it. The variance of white
noise of standard deviation sigma at step h through G is ``sigma^2 h / pi int_0^{pi/h}
|G(jw)|^2 dw``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import signal
from scipy.integrate import trapezoid

from hid.arguments import named
from hid.design.delay import delay_margin, kp_max_delay
from hid.design.routh import stable_gain_intervals
from hid.errors import DesignError
from hid.models.coil import coil_impedance
from hid.models.control import closed_loop
from hid.models.electromagnetic import EMActuator
from hid.models.loop import LoopPolys
from hid.models.polynomial import padd, pmul
from hid.models.specimens import Specimen

#: Butterworth orders tried
ORDERS = (1, 2, 3)
#: cutoff grid: from this (Hz) to a quarter of the sampling rate (or MAX_CUTOFF_HZ)
MIN_CUTOFF_HZ, MAX_CUTOFF_HZ, N_CUTOFF = 1.0, 500.0, 40
#: the dynamic term may cost at most this fraction of the static ff_if's delay margin
MARGIN_KEEP = 0.9
#: without measured noises: at most this times the static ff_if's noise
NOISE_GROWTH = 2.0
#: the margin required when the static ff_if's is infinite: loop delays, or steps
MARGIN_DELAYS, MARGIN_STEPS = 2.0, 10.0
#: points of the frequency integrals
N_FREQ = 3000


@dataclass(frozen=True)
class FilteredFF:
    """One filter: order, cutoff, H = b/a, and the loop it makes at ``kp``."""

    order: int
    cutoff_hz: float
    b: np.ndarray
    a: np.ndarray

    def q(self, act: EMActuator) -> np.ndarray:
        """Q = R a + L s b: the feedforward is Q F / (a Bl) coil volts."""
        return padd(act.R * self.a, pmul(np.array([act.L, 0.0]), self.b))

    def loop(self, act: EMActuator, spec: Specimen) -> LoopPolys:
        """The loop with this feedforward, in the delay form of the module doc, with the
        actuator's coil Z_e = N/D (``plant = a (P + N S)``, ``fb0 = -D Q S``,
        ``fb1 = Bl D a``; D = 1 for the plain coil)."""
        S = spec.poly()
        _, zd = coil_impedance(act).polys()
        plant = pmul(self.a, act.plant_poly(S))
        return LoopPolys(plant, -pmul(zd, pmul(self.q(act), S)), act.Bl * pmul(zd, self.a))

    def closed_loop(self, act: EMActuator, spec: Specimen, kp: float):
        """(num_r, num_n, den): x = (num_r r + num_n n_F) / den (n_F: load-cell noise)."""
        lp = self.loop(act, spec)
        _, zd = coil_impedance(act).polys()
        return kp * lp.fb1, pmul(zd, self.q(act)), lp.char_poly(kp)


def _static_noise_num(act: EMActuator) -> np.ndarray:
    """x = D R n_F / den: the load-cell noise through the static ff_if (D of Z_e = N/D)."""
    return act.R * coil_impedance(act).polys()[1]


def butterworth(order: int, cutoff_hz: float) -> FilteredFF:
    """The n-th order analog Butterworth low-pass at ``cutoff_hz``."""
    b, a = signal.butter(order, 2 * np.pi * cutoff_hz, analog=True)
    return FilteredFF(order, float(cutoff_hz), np.atleast_1d(b), np.atleast_1d(a))


def noise_rms(num: np.ndarray, den: np.ndarray, sigma: float, h: float) -> float:
    """Output rms of white noise ``sigma`` (held at step h) through num/den."""
    w = np.linspace(0.0, np.pi / h, N_FREQ)
    g = np.abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)) ** 2
    return float(sigma * np.sqrt(h / np.pi * trapezoid(g, w)))


@dataclass
class DynamicFeedforward:
    """The designed dynamic force feedforward, its costs and the tracking it buys.

    Gains in V/m, delays in s, noise as displacement rms in m; ``freq_hz`` with the
    deformation per external force ``|x/F_ext|`` (m/N, ``compliance_*``) and tracking
    errors ``|1 - x/r|`` of the static ff_if and the dynamic one (``*_static``,
    ``*_dynamic``).
    """

    filter: FilteredFF
    kp: float
    kp_limits: tuple[float, float]
    kp_max_delay: float | None
    delay_margin: float
    delay_margin_static: float
    noise_x: float
    noise_x_static: float
    noise_x_sensor: float | None
    freq_hz: np.ndarray = field(repr=False)
    tracking_static: np.ndarray = field(repr=False)
    tracking_dynamic: np.ndarray = field(repr=False)
    compliance_static: np.ndarray = field(repr=False)
    compliance_dynamic: np.ndarray = field(repr=False)
    candidates: list[dict[str, Any]] = field(default_factory=list)
    note: str = ""
    band_hz: np.ndarray = field(default_factory=lambda: np.array([0.1, 10.0]), repr=False)
    coil: tuple[float, float, float] | None = None     # (R, L, Bl) of the actuator

    def band_rms(self, curve: np.ndarray) -> float:
        """rms of a curve on ``freq_hz`` over the band (0.1 Hz .. the free bandwidth)."""
        lo, hi = self.band_hz[0], self.band_hz[-1]
        m = (self.freq_hz >= lo) & (self.freq_hz <= hi)
        return _rms(curve[m]) if np.any(m) else float("nan")

    def summary(self) -> dict[str, Any]:
        f = self.filter
        return {"order": f.order, "cutoff_hz": f.cutoff_hz, "filter_num": list(f.b),
                "filter_den": list(f.a), "kp": self.kp, "kp_min": self.kp_limits[0],
                "kp_max": self.kp_limits[1], "kp_max_delay": self.kp_max_delay,
                "delay_margin": self.delay_margin,
                "delay_margin_static": self.delay_margin_static,
                "noise_x_rms": self.noise_x, "noise_x_rms_static": self.noise_x_static,
                "noise_x_rms_sensor": self.noise_x_sensor,
                "band_hz": [float(self.band_hz[0]), float(self.band_hz[-1])],
                "tracking_error_rms_static": self.band_rms(self.tracking_static),
                "tracking_error_rms_dynamic": self.band_rms(self.tracking_dynamic),
                "compliance_rms_static": self.band_rms(self.compliance_static),
                "compliance_rms_dynamic": self.band_rms(self.compliance_dynamic),
                "candidates": self.candidates, "note": self.note}


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.abs(v) ** 2)))


def noise_from_record(force: np.ndarray) -> float:
    """White-noise rms of a recorded channel from its first differences (robust: the
    median absolute deviation, so a slow signal underneath does not count)."""
    d = np.diff(np.asarray(force, float))
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / np.sqrt(2.0))


def _free_bandwidth(act: EMActuator, kp: float) -> np.ndarray:
    """The band 0.1 Hz .. the free loop's -3 dB frequency (at least 1 Hz)."""
    cl = closed_loop(act, kp, "none")
    f = np.logspace(-1, 3, 400)
    h = np.abs(np.polyval(cl.num_r, 2j * np.pi * f) / np.polyval(cl.den, 2j * np.pi * f))
    below = f[h >= h[0] / np.sqrt(2)]
    return np.logspace(-1, np.log10(max(1.0, float(below[-1]) if below.size else 1.0)), 200)


@dataclass(frozen=True)
class _Case:
    """What a filter is judged against: the static ff_if loop at the same Kp."""

    act: EMActuator
    spec: Specimen
    kp: float
    h: float
    delay: float | None
    sigma_f: float
    budget: float
    margin_static: float
    margin_needed: float
    band_hz: np.ndarray

    def judge(self, filt: FilteredFF) -> dict[str, Any]:
        num_r, num_n, den = filt.closed_loop(self.act, self.spec, self.kp)
        dm = delay_margin(filt.loop(self.act, self.spec), self.kp)
        noise = noise_rms(num_n, den, self.sigma_f, self.h) if dm > 0 else float("inf")
        ok = (dm >= self.margin_needed and noise <= self.budget
              and (self.delay is None or dm > self.delay))
        return {"order": filt.order, "cutoff_hz": filt.cutoff_hz, "delay_margin": dm,
                "noise_x_rms": noise, "ok": bool(ok),
                "compliance_rms": _rms(self.compliance(filt, self.band_hz))}

    def compliance(self, filt: FilteredFF | None, f_hz) -> np.ndarray:
        """|x / F_ext|, m/N: with ``filt``, or with the static ff_if (None)."""
        s = 2j * np.pi * np.asarray(f_hz, float)
        if filt is None:
            cl = closed_loop(self.act, self.kp, "ff_if", self.spec)
            return np.abs(np.polyval(cl.num_f, s) / np.polyval(cl.den, s))
        zn, zd = coil_impedance(self.act).polys()
        num = padd(pmul(zn, filt.a), -pmul(zd, filt.q(self.act)))
        den = filt.loop(self.act, self.spec).char_poly(self.kp)
        return np.abs(np.polyval(num, s) / np.polyval(den, s))


def design_dynamic_ff(act: EMActuator, spec: Specimen, kp: float, dt: float | None = None,
                      delay: float | None = None, force_noise: float | None = None,
                      displacement_noise: float | None = None,
                      freq_hz: np.ndarray | None = None) -> DynamicFeedforward | None:
    """Design the filtered dynamic force feedforward for ``act`` + ``spec`` at ``kp``.

    Parameters
    ----------
    act : EMActuator
        The actuator; the loop has its coil's Z_e(s) (the feedforward's model of the
        coil is R + L s, what the controller applies).
    spec : Specimen
        The specimen (stiffness, damping, mass).
    kp : float
        The proportional gain, V/m.
    dt : float, optional
        The controller step, s (the noise band is up to pi/dt); None for 1 ms.
    delay : float, optional
        The loop delay, s: the filtered loop's delay margin must exceed it.
    force_noise : float, optional
        The load-cell noise, N rms (e.g. :func:`noise_from_record` of a quiet record);
        None: the noise criterion is relative to the static ff_if (:data:`NOISE_GROWTH`).
    displacement_noise : float, optional
        The displacement-sensor noise, m rms: the feedforward may add at most the
        displacement noise it causes; None: relative to the static ff_if.
    freq_hz : numpy.ndarray, optional
        The frequency grid of the tracking curves, Hz.

    Returns
    -------
    DynamicFeedforward or None
        The design; None when no filter keeps the delay margin and the noise.
    """
    for name, v in (("kp", kp), ("force_noise", force_noise),
                    ("displacement_noise", displacement_noise), ("dt", dt)):
        if v is not None and not 0 < v < np.inf:
            raise DesignError(named(name), f" = {v} must be > 0 and finite")
    case = _case(act, spec, kp, 1e-3 if dt is None else dt, delay, force_noise,
                 displacement_noise)
    top = min(MAX_CUTOFF_HZ, 0.25 / case.h)
    cands, best = [], {}
    for n in ORDERS:
        for fc in np.geomspace(MIN_CUTOFF_HZ, top, N_CUTOFF):
            c = case.judge(butterworth(n, fc))
            cands.append(c)
            if c["ok"]:
                best[n] = c
    if not best:
        return None
    pick = min(best.values(), key=lambda c: c["compliance_rms"])
    return _result(case, butterworth(pick["order"], pick["cutoff_hz"]), list(best.values()),
                   displacement_noise, freq_hz)


def _case(act, spec, kp, h, delay, force_noise, displacement_noise) -> _Case:
    static = closed_loop(act, kp, "ff_if", spec)
    sigma = 1.0 if force_noise is None else force_noise
    x_static = noise_rms(_static_noise_num(act), static.den, sigma, h)
    if displacement_noise is not None and force_noise is not None:
        sensor = noise_rms(static.num_r, static.den, displacement_noise, h)
        budget = float(np.hypot(x_static, sensor))
    else:
        budget = NOISE_GROWTH * x_static
    from hid.models.loop import loop_polys

    dm = delay_margin(loop_polys(act, "ff_if", spec), kp)
    need = MARGIN_KEEP * dm if np.isfinite(dm) else (
        MARGIN_DELAYS * delay if delay else MARGIN_STEPS * h)
    return _Case(act, spec, kp, h, delay, sigma, budget, dm, need, _free_bandwidth(act, kp))


def _result(case: _Case, filt: FilteredFF, kept: list, displacement_noise,
            freq_hz) -> DynamicFeedforward:
    act, spec, kp = case.act, case.spec, case.kp
    lp = filt.loop(act, spec)
    iv = stable_gain_intervals(padd(lp.plant, lp.fb0), lp.fb1, 0.0)
    lim = next(((lo, hi) for lo, hi in iv if lo <= kp <= hi), iv[0] if iv else (np.nan,) * 2)
    num_r, num_n, den = filt.closed_loop(act, spec, kp)
    static = closed_loop(act, kp, "ff_if", spec)
    f = np.logspace(-1, np.log10(200.0), 300) if freq_hz is None else np.asarray(freq_hz)
    s = 2j * np.pi * f
    h_dyn = np.polyval(num_r, s) / np.polyval(den, s)
    h_st = np.polyval(static.num_r, s) / np.polyval(static.den, s)
    sensor = None if displacement_noise is None else noise_rms(
        static.num_r, static.den, displacement_noise, case.h)
    note = "" if displacement_noise is not None and case.sigma_f != 1.0 else (
        f"no measured noise given: the filter may at most {NOISE_GROWTH:g}x the static "
        "ff_if's load-cell noise in the displacement")
    return DynamicFeedforward(
        filt, kp, (float(lim[0]), float(lim[1])),
        None if case.delay is None else _finite(kp_max_delay(lp, case.delay)),
        delay_margin(lp, kp), case.margin_static,
        noise_rms(num_n, den, case.sigma_f, case.h),
        noise_rms(_static_noise_num(act), static.den, case.sigma_f, case.h), sensor, f,
        np.abs(1 - h_st), np.abs(1 - h_dyn), case.compliance(None, f),
        case.compliance(filt, f), kept, note, case.band_hz, (act.R, act.L, act.Bl))


def _finite(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None




def measured_noise(ps) -> tuple[float | None, float | None]:
    """(load-cell N rms, displacement m rms) from the parameter set's ``[sensors.force]``
    and ``[sensors.displacement]`` tables (key ``noise_rms``, SI); None where absent."""
    sens = getattr(ps, "sensors", {}) or {}
    out = []
    for name in ("force", "displacement"):
        v = (sens.get(name) or {}).get("noise_rms")
        out.append(float(v) if v is not None and float(v) > 0 else None)
    return out[0], out[1]


def annotate_dynamic_ff(res, act: EMActuator, ps) -> None:
    """Set ``res.dynamic_ff`` of a DesignResult whose scheme is ff_if (else None), and
    ``res.amplifier_gain`` (G_v, what the controller export divides the coil volts by)."""
    res.amplifier_gain = float(ps["G_v"]) if "G_v" in ps else None
    res.dynamic_ff = None
    if res.primary != "ff_if" or not np.isfinite(res.kp):
        return
    f_noise, x_noise = measured_noise(ps)
    res.dynamic_ff = design_dynamic_ff(act, res.specimen, res.kp, res.dt, res.delay,
                                       f_noise, x_noise, res.freq_hz)
    if res.dynamic_ff is not None:
        res.dynamic_ff.coil = (act.R, act.L, act.Bl)


def dynamic_summary(dff: DynamicFeedforward | None, scheme: str) -> dict[str, Any] | None:
    """The JSON of a design's dynamic feedforward, or why there is none (None: the
    design's scheme is not ff_if)."""
    if scheme != "ff_if":
        return None
    if dff is None:
        return {"recommended": False, "note": "no filter keeps the delay margin and the "
                "load-cell noise within bounds: use the static ff_if"}
    return {"recommended": True, **dff.summary()}


__all__ = ["FilteredFF", "DynamicFeedforward", "butterworth", "design_dynamic_ff",
           "noise_rms", "noise_from_record", "measured_noise", "annotate_dynamic_ff",
           "dynamic_summary", "ORDERS", "MARGIN_KEEP", "NOISE_GROWTH"]
