"""One feedforward scheme's design at the nominal specimen: its Kp limits
(continuous over the stiffness range and the feedforward-error band, with the delay, sampled),
the designed Kp, the feedforward gains, the delay margin, the delay-robustness analysis and
the closed-loop FRF (:class:`~hid.design.design_result.SchemeDesign`).
"""

from __future__ import annotations

import numpy as np

from hid.design import discrete as dsc
from hid.design import safety
from hid.design.delay import delay_margin, kp_max_delay, robust_stability
from hid.design.design_result import FREQ_HZ, SchemeDesign, finite_or_none
from hid.design.feedforward import (
    discrete_dc_gains,
    ff_gains,
)
from hid.design.gain_limits import kp_limits
from hid.design.impedance import scheme_frf
from hid.design.result_types import (
    DiscreteKpMax,
)
from hid.models.control import closed_loop
from hid.models.digital import METHODS
from hid.models.electromagnetic import EMActuator
from hid.models.loop import loop_polys


def error_band(stiffness_error: float | None) -> np.ndarray:
    e = 0.0 if stiffness_error is None else stiffness_error / 100.0
    return np.array([1.0]) if e == 0 else np.array([1.0 - e, 1.0, 1.0 + e])


def error_factor(act: EMActuator, K, stiffness_estimate: float | None):
    """E_F of eq 6.10 for a true specimen stiffness K when the feedforward assumes the
    specimen is ``stiffness_estimate``: ``(k + K_e) / (k + K)`` (k the actuator's own,
    0 when the specimen spring holds it), so E_F = K_e/K for the thesis's whole spring."""
    if stiffness_estimate is None:
        return np.ones_like(np.asarray(K, float))
    total = act.k + np.asarray(K, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(total > 0, (act.k + stiffness_estimate) / total, np.inf)


def _robust_limits(act, scheme, spec, grid, band, estimate=None) -> tuple[float, float]:
    """Kp_min/Kp_max over the stiffness grid and the E_F band (worst case)."""
    ff = scheme in ("ff_r", "ff_x")
    kk, ee = np.meshgrid(grid, band if ff else [1.0])
    if ff:
        ee = ee * error_factor(act, kk, estimate)
    gl = kp_limits(act, scheme, kk, spec.C, spec.M, ee)
    if np.any(~np.isfinite(gl.kp_max)):
        return float("nan"), float("nan")
    lo = float(np.nanmax(gl.kp_min)) if np.any(np.isfinite(gl.kp_min)) else float("nan")
    hi = float(np.min(gl.kp_max))
    if np.isfinite(lo) and lo >= hi:
        return lo, float("nan")
    return lo, hi


def _scheme_limits(act, scheme, spec, nom, hi_r, opts) -> dict[str, float]:
    """Every upper Kp limit of the case at hand (see :mod:`hid.design.safety`)."""
    limits = {"continuous": hi_r}
    ef = float(error_factor(act, spec.K, opts["stiffness_estimate"])) \
        if scheme in ("ff_r", "ff_x") else 1.0
    delay, dt = opts["delay"], opts["dt"]
    if delay is not None:
        lp = loop_polys(act, scheme, spec, ef)
        limits["delay"] = kp_max_delay(lp, delay, np.nan_to_num(nom.kp_min, nan=0))
    if dt is not None:
        limits["sampled"] = dsc.discrete_kp_limits(act, scheme, spec, dt, "zoh", 0, ef).kp_max
        steps = 0 if delay is None else int(np.ceil(delay / dt - 1e-9))
        if 0 < steps <= safety.MAX_DELAY_STEPS:
            limits["sampled_delay"] = dsc.discrete_kp_limits(act, scheme, spec, dt, "zoh",
                                                             steps, ef).kp_max
    return {k: float(v) for k, v in limits.items()}


def scheme_design(act, scheme, spec, grid, opts) -> SchemeDesign:
    band = error_band(opts["stiffness_error"])
    est = opts["stiffness_estimate"]
    ef = float(error_factor(act, spec.K, est)) if scheme in ("ff_r", "ff_x") else 1.0
    nom = kp_limits(act, scheme, spec.K, spec.C, spec.M, ef)
    lo_r, hi_r = _robust_limits(act, scheme, spec, grid, band, est)
    k_ff_spec = spec.K if est is None else est
    ff = ff_gains(act, k_ff_spec)[scheme]
    d = SchemeDesign(scheme, float(nom.kp_min), float(nom.kp_max), lo_r, hi_r,
                     float("nan"), ff)
    if not d.feasible:
        d.note = ("no Kp is stable for every stiffness and stiffness error given"
                  if np.isfinite(nom.kp_max) else "unstable for every Kp at this specimen")
        return d
    d.limits = _scheme_limits(act, scheme, spec, nom, hi_r, opts)
    kp = opts["kp"] if opts["kp"] is not None else safety.choose_kp(
        d.limits, lo_r, opts["kp_fraction"])
    if not np.isfinite(kp):
        d.note = (f"no Kp lies above the lower limit {np.nan_to_num(lo_r, nan=0.0):.4g} V/m "
                  f"and below every upper limit ({safety.fraction_text(1.0, d.limits)})")
        d.kp = opts["kp_fraction"] * hi_r
        return d
    d.kp = float(kp)
    if not (np.nan_to_num(lo_r, nan=0.0) < kp < hi_r):
        d.note = (f"Kp = {kp:.4g} V/m is outside the stable range "
                  f"({np.nan_to_num(lo_r, nan=0.0):.4g}, {hi_r:.4g}) V/m")
        return d
    lp = loop_polys(act, scheme, spec, ef)
    d.delay_margin = delay_margin(lp, kp)
    d.frf = scheme_frf(act, kp, scheme, spec, FREQ_HZ, delay=opts["delay"] or 0.0)
    if opts["delay"] is not None:
        d.kp_max_delay = finite_or_none(d.limits.get("delay"))
        cl = closed_loop(act, kp, scheme, spec, ef)
        d.robust = robust_stability(lp, cl.num_r, cl.den, kp, opts["delay"])
    if opts["dt"] is not None:
        d.kp_max_discrete = DiscreteKpMax(**{
            f"{m}{'_delay' if n else ''}": finite_or_none(dsc.discrete_kp_limits(
                act, scheme, spec, opts["dt"], m, n, ef).kp_max)
            for m in METHODS for n in (0, 1)})
        if scheme != "none":
            d.ff_gain_discrete = discrete_dc_gains(act, k_ff_spec, opts["dt"])[scheme]
        else:
            d.ff_gain_discrete = 0.0
    return d
