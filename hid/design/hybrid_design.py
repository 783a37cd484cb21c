"""The recommendation (section 7.6) and, with a structure, the hybrid loop's
Kp and K_I bounds of a design; the design Kp is moved inside the hybrid loop's stable
interval when it lies outside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.design import safety
from hid.design.design_result import DesignResult, SchemeDesign
from hid.design.hybrid import HybridBounds, hybrid_bounds, ki_bounds, max_real
from hid.design.recommend import STIFFNESS_ERROR, assess_imod, recommend
from hid.design.scheme_design import error_factor
from hid.errors import Advice, DesignError, Fix
from hid.models.electromagnetic import EMActuator
from hid.models.hybrid_loop import hybrid_actuator
from hid.models.structure import Structure


def add_hybrid(res: DesignResult, act: EMActuator, structure, stiffness_error, design_k,
            kp_given: float | None, stiffness_estimate: float | None = None) -> None:
    """Recommendation (section 7.6) and, with a structure, the hybrid-loop bounds at the
    recommended K_I (Kp bounds) and at the design Kp (K_I bounds); the design Kp is
    moved inside the hybrid loop's stable interval when it lies outside it."""
    d = res.schemes[res.primary]
    name, top = d.binding_limit
    res.recommendation = recommend(res.primary, res.kp, safety.fraction_text(res.kp, d.limits),
                                   top, design_k, d.ff_gain, kp_given is not None)
    if structure is None:
        res.recommendation.reasons.append(
            "No hybrid structure given: I-modification and the hybrid loop not assessed.")
        return
    if structure.physical_stiffness != res.stiffness:
        res.warnings.append(f"hybrid bounds use the structure's physical spring "
                            f"({structure.physical_stiffness:.6g} N/m), not the specimen "
                            f"stiffness {res.stiffness:.6g} N/m")
    res.recommendation.reasons.append(f"Partition: {structure.partition()}.")
    k_true = structure.physical_stiffness
    k_est = k_true if stiffness_estimate is None else stiffness_estimate
    ctx = _HybridCase(act, structure, res.primary, _hybrid_delay(res),
                      float(error_factor(hybrid_actuator(act, structure), k_true,
                                         stiffness_estimate)))
    n_reasons, kp0 = len(res.recommendation.reasons), res.kp
    for move in range(MAX_KP_MOVES + 1):
        _assess(res, ctx, stiffness_error, k_est, k_true)
        hb = ctx.bounds(res.kp, res.recommendation.k_i)
        kp = float("nan") if kp_given is not None or move == MAX_KP_MOVES else _next_kp(
            res, hb, d)
        if not np.isfinite(kp):
            break
        del res.recommendation.reasons[n_reasons:]
        res.recommendation.reasons.append(
            f"Kp moved from {kp0:.4g} to {kp:.4g} V/m: the hybrid loop's stable Kp interval "
            "binds.")
        _set_kp(res, kp)
    res.hybrid = hb
    iv = hb.kp_bounds
    d.limits["hybrid"] = float(iv[1]) if hb.max_real_at_design < 0 else float("nan")
    res.recommendation.reasons[0] = (
        f"Kp = {res.kp:.4g} V/m: {safety.fraction_text(res.kp, d.limits)}; the other "
        "limits computed for this case are higher")
    if hb.max_real_at_design >= 0:
        res.warnings.insert(0, _hybrid_unstable(res, hb))


@dataclass(frozen=True)
class _HybridCase:
    """The hybrid loop of one design: actuator, structure, scheme, delay, E_F."""

    act: EMActuator
    structure: Structure
    scheme: str
    delay: float
    error_factor: float

    def max_real(self, kp: float, k_i: float, k_true: float | None = None) -> float:
        return max_real(self.act, self.structure, kp, self.scheme, k_i, self.error_factor,
                        k_true, self.delay)

    def bounds(self, kp: float, k_i: float) -> HybridBounds:
        return hybrid_bounds(self.act, self.structure, kp, self.scheme, k_i,
                             self.error_factor, self.delay)


def _hybrid_delay(res: DesignResult) -> float:
    """The delay the hybrid loop is analysed with: the loop delay plus half a controller
    step (a zero-order hold delays by h/2 on average)."""
    return (res.delay or 0.0) + (0.5 * res.dt if res.dt else 0.0)


def _assess(res: DesignResult, ctx: _HybridCase, stiffness_error, k_est: float,
            k_true: float) -> None:
    kp = res.kp

    def ki_fn(kp_, k):
        try:
            iv, _, _ = ki_bounds(ctx.act, ctx.structure, kp_, ctx.scheme, ctx.error_factor,
                                 true_stiffness=k, delay=ctx.delay)
        except DesignError:   # a true stiffness below the suspension it holds
            return float("nan"), float("nan")
        return iv[0] if iv else (float("nan"), float("nan"))

    def stable_fn(k_i, k):
        try:
            return ctx.max_real(kp, k_i, k) < 0
        except DesignError:
            return False

    assess_imod(res.recommendation, k_est, stiffness_error, ki_fn, stable_fn, k_true)


#: how often the design Kp may be moved into the hybrid loop's interval (K_I follows it)
MAX_KP_MOVES = 3


#: a stable design Kp within this relative distance above the design fraction stays
MOVE_TOL = 0.01


def _next_kp(res: DesignResult, hb: HybridBounds, d: SchemeDesign) -> float:
    """The Kp to move to (nan: stay): inside the hybrid interval, the design fraction of
    the binding limit once the interval's top counts as a limit."""
    frac, kp = res.kp_fraction, res.kp
    if hb.max_real_at_design < 0:
        lo, hi = hb.kp_bounds
        want = safety.choose_kp({**d.limits, "hybrid": hi},
                                max(lo, np.nan_to_num(d.kp_min_robust, nan=0.0)), frac)
        return want if np.isfinite(want) and kp > want * (1 + MOVE_TOL) else float("nan")
    lower = np.nan_to_num(d.kp_min_robust, nan=0.0)
    for (lo, hi), sliver in sorted(zip(hb.kp_intervals, hb.kp_slivers(), strict=True),
                                   key=lambda p: p[0][1] - p[0][0], reverse=True):
        if sliver:
            continue
        kp = safety.choose_kp({**d.limits, "hybrid": hi}, max(lo, lower), frac)
        if np.isfinite(kp) and lo < kp < hi:
            return kp
    return float("nan")


def _set_kp(res: DesignResult, kp: float) -> None:
    res.kp = kp
    res.schemes[res.primary].kp = kp
    res.recommendation.kp = kp


def _hybrid_unstable(res: DesignResult, hb: HybridBounds) -> str:
    rec = res.recommendation
    todo = []
    lo, hi = hb.ki_bounds
    if np.isfinite(lo):
        todo.append(Advice(f"apply an I-modification K_I in [{lo:.4g}, {hi:.4g}] N/m (",
                           Fix("gains.k_i", "K_I", text="", command="simulate"), "), or ",
                           STIFFNESS_ERROR, " (percent) or less (the stiffness known that "
                           "well) so hid applies it"))
    good = [(a, b) for (a, b), s in zip(hb.kp_intervals, hb.kp_slivers(), strict=True)
            if not s]
    if good:
        todo.append("use Kp in " + " or ".join(f"({a:.4g}, {b:.4g})" for a, b in good)
                    + f" V/m at K_I = {rec.k_i:.4g} N/m")
    else:
        todo.append("lower Kp or add numerical damping; no Kp is stable at this K_I")
    return safety.unstable_line(
        f"the recommended hybrid loop ({res.primary}, Kp = {res.kp:.4g} V/m, K_I = "
        f"{rec.k_i:.4g} N/m) has an eigenvalue with real part {hb.max_real_at_design:+.3g} 1/s: "
        "it grows until the run is stopped (a destroyed specimen in the lab)", todo)
