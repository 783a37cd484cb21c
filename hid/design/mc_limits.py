"""One draw of the actuator parameters: every design limit and the stability verdict.

The verdict is the design's own (:mod:`hid.design.safety`), evaluated for the drawn
actuator at the designed loop (scheme, Kp, feedforward gain as designed for the point
estimate, specimen at its nominal stiffness):

* continuous (Routh of the closed-loop cubic): unstable when Kp >= Kp_max or Kp <=
  Kp_min of the drawn actuator;
* with a loop delay: also when Kp >= Kp_max with the delay (the phase condition; the
  delay margin at Kp is below the delay);
* sampled (``dt`` given): also when Kp >= the ZOH loop's Kp_max (and with the delay in
  whole steps, as the design computes it);
* with a structure: also when the hybrid loop at (Kp, K_I) has an eigenvalue with a
  real part >= 0.

The feedforward gains are those the design computed from the point estimate: a drawn
actuator whose R or Bl differs meets the designed ``ff_x``/``ff_if`` gains as a real
feedforward mismatch (:func:`mismatched_loop`; the sampled check carries it for ff_x
through the error factor, and checks ff_if matched).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.design import discrete as dsc
from hid.design import safety
from hid.design.delay import delay_margin, kp_max_delay
from hid.design.hybrid import ki_bounds, max_real
from hid.design.routh import stable_gain_intervals
from hid.models.electromagnetic import EMActuator
from hid.models.hybrid_loop import hybrid_actuator
from hid.models.loop import LoopPolys, feedforward_gains, loop_polys_with_gains
from hid.models.params import DELAY_PREFIX, ParameterSet
from hid.models.polynomial import padd
from hid.models.specimens import Specimen
from hid.models.structure import Structure

#: every quantity of a draw, in this order (V/m, s, N/m; NaN where absent)
LIMITS = ("kp_min", "kp_max", "kp_max_delay", "delay_margin", "kp_max_sampled",
          "kp_max_sampled_delay", "k_i_min", "k_i_max", "hybrid_max_real")
UNITS = {"kp_min": "V/m", "kp_max": "V/m", "kp_max_delay": "V/m", "delay_margin": "s",
         "kp_max_sampled": "V/m", "kp_max_sampled_delay": "V/m", "k_i_min": "N/m",
         "k_i_max": "N/m", "hybrid_max_real": "1/s"}


@dataclass(frozen=True)
class DesignCase:
    """What one draw is evaluated on: the design's loop and the parameter template.

    Parameters
    ----------
    params : ParameterSet
        The point estimate (a draw replaces ``names`` in it).
    names : tuple of str
        The parameters drawn.
    scheme : str
        The designed scheme.
    kp : float
        The designed (or given) Kp, V/m.
    specimen : Specimen
        The nominal specimen.
    error_factor : float
        The design's E_F of ff_r/ff_x (the stiffness estimate); 1 for none.
    dt, delay : float or None
        The controller step and the loop delay, s (None: not analysed).
    delay_from_params : bool
        The delay is the parameter file's tau_xs_v (a drawn tau_xs_v changes it).
    structure : Structure, optional
        The hybrid structure (K_I bounds and the hybrid verdict); None without.
    k_i : float
        The recommended I-modification, N/m.
    suspension_stiffness : float or None
        With a structure whose spring holds the suspension: the stiffness the design
        actuator is built for (see ``hid.design.design._design_actuator``); else None.
    """

    params: ParameterSet
    names: tuple[str, ...]
    scheme: str
    kp: float
    specimen: Specimen
    error_factor: float = 1.0
    dt: float | None = None
    delay: float | None = None
    delay_from_params: bool = False
    structure: Structure | None = None
    k_i: float = 0.0
    suspension_stiffness: float | None = None

    def actuator(self, ps: ParameterSet) -> tuple[EMActuator, EMActuator]:
        """(the actuator the design sees, the plain one) for a parameter set."""
        act0 = EMActuator.from_params(ps)
        if self.structure is not None and self.suspension_stiffness is not None:
            return hybrid_actuator(act0, self.structure, self.suspension_stiffness), act0
        return act0, act0

    def loop_delay(self, ps: ParameterSet) -> float | None:
        if self.delay_from_params:
            return float(ps[DELAY_PREFIX + "xs_v"])
        return self.delay


def mismatched_loop(case: DesignCase, act: EMActuator) -> LoopPolys:
    """The drawn actuator's loop with the feedforward gains designed for the estimate.

    The plant and its coil Z_e(s) are the drawn actuator's; the gains ``g_x``, ``g_F``
    (volts per metre, per newton) are those :func:`hid.models.loop.feedforward_gains`
    gives for the point estimate, as the controller would apply them; the drawn Bl turns
    volts into force.
    """
    est, _ = case.actuator(case.params)
    spec = case.specimen
    return loop_polys_with_gains(act, spec,
                                 feedforward_gains(est, case.scheme, spec, case.error_factor))


def _sampled_error(case: DesignCase, act: EMActuator) -> float:
    """E_F of the sampled check: ff_x's designed gain on the drawn actuator is the
    stiffness ``E_F (k + K) (R_est/Bl_est) / (R/Bl)`` (exact for ff_r/ff_x; ff_if is
    checked matched, a stated approximation)."""
    if case.scheme not in ("ff_r", "ff_x"):
        return case.error_factor
    est, _ = case.actuator(case.params)
    K = case.specimen.K
    return case.error_factor * (est.R / est.Bl) / (act.R / act.Bl) * (est.k + K) / (act.k + K)


def _interval(lp: LoopPolys, kp: float) -> tuple[float, float]:
    """(Kp_min, Kp_max) of the stable interval holding ``kp`` (else the lowest one);
    Kp_min NaN when the interval starts at 0; (nan, 0) when no Kp is stable."""
    iv = stable_gain_intervals(padd(lp.plant, lp.fb0), lp.fb1, 0.0)
    if not iv:
        return float("nan"), 0.0
    lo, hi = next((i for i in iv if i[0] < kp < i[1]), iv[0])
    return (lo if lo > 0 else float("nan")), hi


def draw_limits(case: DesignCase, ps: ParameterSet) -> np.ndarray:
    """The quantities of :data:`LIMITS` for one parameter set (NaN where absent)."""
    out = dict.fromkeys(LIMITS, float("nan"))
    act, act0 = case.actuator(ps)
    spec, kp = case.specimen, case.kp
    lp = mismatched_loop(case, act)
    out["kp_min"], out["kp_max"] = _interval(lp, kp)
    out["delay_margin"] = delay_margin(lp, kp)
    delay = case.loop_delay(ps)
    if delay:
        out["kp_max_delay"] = kp_max_delay(lp, delay, np.nan_to_num(out["kp_min"], nan=0.0))
    if case.dt is not None:
        ef = _sampled_error(case, act)
        out["kp_max_sampled"] = dsc.discrete_kp_limits(act, case.scheme, spec, case.dt,
                                                       "zoh", 0, ef).kp_max
        steps = 0 if not delay else int(np.ceil(delay / case.dt - 1e-9))
        if 0 < steps <= safety.MAX_DELAY_STEPS:
            out["kp_max_sampled_delay"] = dsc.discrete_kp_limits(
                act, case.scheme, spec, case.dt, "zoh", steps, ef).kp_max
    if case.structure is not None:
        _hybrid_limits(case, act0, out, delay)
    return np.array([out[k] for k in LIMITS], float)


def _hybrid_limits(case: DesignCase, act0: EMActuator, out: dict, delay) -> None:
    hdelay = (delay or 0.0) + (0.5 * case.dt if case.dt else 0.0)
    iv, _, _ = ki_bounds(act0, case.structure, case.kp, case.scheme, case.error_factor,
                         delay=hdelay)
    inside = [i for i in iv if i[0] <= case.k_i <= i[1]] or iv[:1]
    if inside:
        out["k_i_min"], out["k_i_max"] = inside[0]
    out["hybrid_max_real"] = max_real(act0, case.structure, case.kp, case.scheme, case.k_i,
                                      case.error_factor, delay=hdelay)


def margins(case: DesignCase, values: np.ndarray) -> np.ndarray:
    """Stability margins of draws (rows of :data:`LIMITS` values), > 0 = stable: one
    column per verdict component (upper limits - Kp, Kp - Kp_min, -max real part)."""
    v = np.atleast_2d(values)
    col = {k: v[:, i] for i, k in enumerate(LIMITS)}
    kp = case.kp
    cols = [col["kp_max"] - kp, kp - np.nan_to_num(col["kp_min"], nan=-np.inf)]
    for k in ("kp_max_delay", "kp_max_sampled", "kp_max_sampled_delay"):
        cols.append(np.where(np.isfinite(col[k]), col[k] - kp, np.inf))
    if case.structure is not None:
        cols.append(-col["hybrid_max_real"])
    return np.column_stack(cols)


def margin_names(case: DesignCase) -> list[str]:
    names = ["continuous", "lower", "delay", "sampled", "sampled_delay"]
    return names + (["hybrid"] if case.structure is not None else [])


def unstable(case: DesignCase, values: np.ndarray) -> np.ndarray:
    """Is each draw's loop unstable (some margin <= 0, or the delay one is undefined)?"""
    m = margins(case, values)
    return np.any(~(m > 0), axis=1)
