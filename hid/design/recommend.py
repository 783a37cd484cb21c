"""The design rule of thesis section 7.6 turned into numbers and reasons.

1. Design Kp for the lowest known stiffness (free motion when it is unknown): a fraction
   (default 80 %) of the binding Kp limit of the case at hand — the lowest of the
   continuous, sampled, delay and hybrid-interval limits (:mod:`hid.design.safety`).
   FF_if's continuous Kp_max grows with stiffness, so no stiffer specimen lowers it.
2. Apply FF_if: gain R/Bl (coil volts per newton of measured force).
3. The I-modification (eq 7.15) with K_I = the estimated physical stiffness:

   * stiffness known well (``stiffness_error`` given and at most
     :data:`WELL_KNOWN_PERCENT`): applied when K_I stays inside the hybrid loop's K_I
     bounds for the nominal stiffness and both ends of its error band;
   * otherwise it is left off when the loop is stable without it; when it is not, a
     stable design is still recommended if one exists — K_I at the estimate, with its
     assumption stated (the range of true stiffness over which it stays stable).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.errors import Advice, Fix

#: a stiffness known to within this many percent counts as "known well" (section 7.6)
WELL_KNOWN_PERCENT = 20.0
#: the argument that tells hid the stiffness is known that well (in percent)
STIFFNESS_ERROR = Fix("stiffness_error", f"{WELL_KNOWN_PERCENT:g}", text="give")
#: true/estimated stiffness ratios scanned for the range a K_I stays stable over
TRUE_STIFFNESS_FACTORS = np.geomspace(0.1, 10.0, 81)


@dataclass
class Recommendation:
    """What to run and why."""

    scheme: str
    kp: float
    kp_fraction: float
    design_stiffness: float
    kp_max_at_design: float
    ff_gain: float
    k_i: float = 0.0
    k_i_bounds: tuple[float, float] | None = None
    reasons: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    assumption: str = ""
    valid_stiffness: tuple[float, float] | None = None

    def text(self, words: Callable[[str], str] = str) -> str:
        """The reasons, numbered, then the assumption and the warnings, one a line
        (``words``: how each is worded; the CLI names flags where they name arguments)."""
        lines = [f"{i}. {words(r)}" for i, r in enumerate(self.reasons, 1)]
        if self.assumption:
            lines.append(f"assumption: {self.assumption}")
        lines += [f"warning: {words(w)}" for w in self.warnings]
        return "\n".join(lines)

    def summary(self) -> dict[str, Any]:
        return {"scheme": self.scheme, "kp": self.kp, "kp_fraction": self.kp_fraction,
                "design_stiffness": self.design_stiffness,
                "kp_max_at_design_stiffness": self.kp_max_at_design,
                "ff_gain": self.ff_gain, "k_i": self.k_i,
                "k_i_bounds": None if self.k_i_bounds is None else list(self.k_i_bounds),
                "assumption": self.assumption or None,
                "valid_stiffness": None if self.valid_stiffness is None
                else list(self.valid_stiffness),
                "text": self.text(), "warnings": list(self.warnings)}


def recommend(scheme: str, kp: float, limit_text: str, binding_value: float,
              lowest_stiffness: float, ff_gain: float, kp_given: bool = False) -> Recommendation:
    """Steps 1 and 2 for the Kp already chosen below every limit (``limit_text`` says
    which binds); step 3 is :func:`assess_imod`."""
    frac = kp / binding_value if np.isfinite(binding_value) else float("nan")
    rec = Recommendation(scheme, kp, frac, lowest_stiffness, binding_value, ff_gain)
    where = ("free motion" if lowest_stiffness == 0 else
             f"the lowest known stiffness {lowest_stiffness:.4g} N/m")
    how = "given" if kp_given else "designed"
    rec.reasons.append(
        f"Kp = {kp:.4g} V/m ({how} at {where}): {limit_text}; every other limit computed "
        "for this case is higher.")
    if scheme == "ff_if":
        rec.reasons.append(
            f"Apply FF_if with gain R/Bl = {ff_gain:.4g} V/N: it cancels the static "
            "deformation from the measured force without knowing the stiffness, and softens "
            "the actuator for stiff specimens (no over- or undercompensation).")
    return rec


def assess_imod(rec: Recommendation, k_est: float, stiffness_error: float | None,
                ki_bounds_fn, stable_fn, k_true: float | None = None) -> None:
    """Step 3. ``k_est`` is the stiffness the I-modification would use, ``k_true`` the
    nominal true physical stiffness (default: the same); ``ki_bounds_fn(kp, k)`` gives
    the (lo, hi) stable K_I interval for a true physical stiffness k, and
    ``stable_fn(k_i, k)`` whether the hybrid loop at ``rec.kp`` is stable."""
    k_true = k_est if k_true is None else k_true
    rec.k_i, rec.assumption, rec.valid_stiffness = 0.0, "", None
    if stiffness_error is not None and stiffness_error <= WELL_KNOWN_PERCENT:
        _imod_band(rec, k_est, k_true, stiffness_error, ki_bounds_fn)
        if rec.k_i or stable_fn(0.0, k_true):
            return
        rec.reasons.pop()   # the band test failed, but the loop needs K_I: see below
    elif stable_fn(0.0, k_true):
        rec.reasons.append(Advice(
            "I-modification left off: the hybrid loop is stable without it and the physical "
            "stiffness is not known well (", STIFFNESS_ERROR, " (percent) or less to assess it); "
            "over-compensation can destabilise it."))
        return
    rec.k_i_bounds = ki_bounds_fn(rec.kp, k_true)
    lo, hi = rec.k_i_bounds
    if not np.isfinite(lo):
        rec.reasons.append("I-modification cannot stabilise the hybrid loop at this Kp: no "
                           "K_I is stable.")
        return
    k_i = _inside(k_est, lo, hi)
    rec.k_i = k_i
    band = _valid_band(k_i, k_true, stable_fn)
    rec.valid_stiffness = band
    what = ("the estimated physical stiffness" if k_i == k_est else
            f"the stable value nearest the estimate {k_est:.4g} N/m, which lies outside the "
            "range")
    rec.reasons.append(
        f"Apply I-modification K_I = {k_i:.4g} N/m ({what}): without it the hybrid loop is "
        f"unstable; the stable K_I range at this Kp is [{lo:.4g}, {hi:.4g}] N/m.")
    rec.assumption = (
        f"K_I = {k_i:.4g} N/m keeps the hybrid loop stable while the true physical "
        f"stiffness stays within {band[0]:.4g}..{band[1]:.4g} N/m (scanned "
        f"{TRUE_STIFFNESS_FACTORS[0]:g}x..{TRUE_STIFFNESS_FACTORS[-1]:g}x of "
        f"{k_true:.4g} N/m); check the specimen's stiffness is inside it before the test.")


#: a K_I moved into the stable range keeps this relative distance from its ends
KI_MARGIN = 0.1


def _inside(k: float, lo: float, hi: float) -> float:
    """``k`` when inside (lo, hi), else the nearest value the margin inside it (or the
    middle of a narrow interval)."""
    if lo < k < hi:
        return float(k)
    a, b = lo * (1 + KI_MARGIN), hi * (1 - KI_MARGIN)
    if a >= b:
        return 0.5 * (lo + hi)
    return float(min(max(k, a), b))


def _imod_band(rec: Recommendation, k_est: float, k_true: float, stiffness_error: float,
               ki_bounds_fn) -> None:
    e = stiffness_error / 100.0
    bands = [ki_bounds_fn(rec.kp, k_true * f) for f in (1 - e, 1.0, 1 + e)]
    lo = max(b[0] for b in bands)
    hi = min(b[1] for b in bands)
    rec.k_i_bounds = bands[1]
    if np.isfinite(lo) and lo <= k_est <= hi:
        rec.k_i = k_est
        rec.reasons.append(
            f"Apply I-modification K_I = {k_est:.4g} N/m (the estimated physical stiffness): it "
            f"lies inside the stable K_I range [{bands[1][0]:.4g}, {bands[1][1]:.4g}] N/m, and "
            f"stays inside it for a true stiffness {100 * e:g} % lower or higher.")
    else:
        rec.reasons.append(
            f"I-modification left off: K_I = {k_est:.4g} N/m is not inside the stable K_I "
            f"range for the whole ±{100 * e:g} % stiffness band (common range "
            f"[{lo:.4g}, {hi:.4g}] N/m).")


def _valid_band(k_i: float, k_true: float, stable_fn) -> tuple[float, float]:
    """The range of true stiffness around ``k_true`` where ``stable_fn(k_i, k)``."""
    ok = np.array([stable_fn(k_i, k_true * f) for f in TRUE_STIFFNESS_FACTORS])
    i = int(np.argmin(np.abs(TRUE_STIFFNESS_FACTORS - 1.0)))
    lo = hi = i
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(ok) - 1 and ok[hi + 1]:
        hi += 1
    if not ok[i]:
        return float("nan"), float("nan")
    return float(k_true * TRUE_STIFFNESS_FACTORS[lo]), float(k_true * TRUE_STIFFNESS_FACTORS[hi])
