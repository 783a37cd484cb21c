"""The design rule of thesis section 7.6 turned into numbers and reasons.

1. Design Kp for the lowest known stiffness (free motion when it is unknown): a fraction
   (default 80 %) of FF_if's Kp_max there. FF_if's Kp_max grows with stiffness, so the
   gain stays below the limit for every stiffer specimen.
2. Apply FF_if: gain R/Bl (coil volts per newton of measured force).
3. Apply the I-modification (eq 7.15) with K_I = the estimated physical stiffness when
   the stiffness is known well (``stiffness_error`` given and at most
   :data:`WELL_KNOWN_PERCENT`) and K_I lies inside the hybrid loop's K_I bounds for the
   nominal stiffness and for both ends of its error band; otherwise leave it off.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.design.gain_limits import kp_limits
from hid.models.electromagnetic import EMActuator
from hid.models.structure import Structure

#: a stiffness known to within this many percent counts as "known well" (section 7.6)
WELL_KNOWN_PERCENT = 20.0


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

    def text(self) -> str:
        lines = [f"{i}. {r}" for i, r in enumerate(self.reasons, 1)]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def summary(self) -> dict[str, Any]:
        return {"scheme": self.scheme, "kp": self.kp, "kp_fraction": self.kp_fraction,
                "design_stiffness": self.design_stiffness,
                "kp_max_at_design_stiffness": self.kp_max_at_design,
                "ff_gain": self.ff_gain, "k_i": self.k_i,
                "k_i_bounds": None if self.k_i_bounds is None else list(self.k_i_bounds),
                "text": self.text(), "warnings": list(self.warnings)}


def recommend(act: EMActuator, lowest_stiffness: float, kp_fraction: float = 0.8,
              kp: float | None = None, structure: Structure | None = None,
              stiffness_error: float | None = None, ki_bounds_fn=None) -> Recommendation:
    """Section 7.6's three steps; ``ki_bounds_fn(kp, k_phys)`` gives the (lo, hi) K_I
    interval of the hybrid loop for a true physical stiffness ``k_phys``."""
    kmax = float(kp_limits(act, "ff_if", lowest_stiffness).kp_max)
    chosen = kp_fraction * kmax if kp is None else kp
    rec = Recommendation("ff_if", chosen, chosen / kmax, lowest_stiffness, kmax, act.R / act.Bl)
    where = ("free motion" if lowest_stiffness == 0 else
             f"the lowest known stiffness {lowest_stiffness:.4g} N/m")
    rec.reasons.append(
        f"Kp = {chosen:.4g} V/m ({100 * chosen / kmax:.0f} % of FF_if's Kp_max = {kmax:.4g} V/m "
        f"at {where}); Kp_max grows with stiffness, so no stiffer specimen can destabilise it.")
    rec.reasons.append(
        f"Apply FF_if with gain R/Bl = {rec.ff_gain:.4g} V/N: it cancels the static deformation "
        "from the measured force without knowing the stiffness, and softens the actuator "
        "for stiff specimens (no over- or undercompensation).")
    if kp is not None and chosen >= kmax:
        rec.warnings.append(f"the given Kp = {kp:.4g} V/m is not below Kp_max = {kmax:.4g} V/m")
    _imod(rec, structure, stiffness_error, ki_bounds_fn)
    return rec


def _imod(rec: Recommendation, structure, stiffness_error, ki_bounds_fn) -> None:
    if structure is None or ki_bounds_fn is None:
        rec.reasons.append("No hybrid structure given: I-modification not assessed.")
        return
    k_est = structure.physical_stiffness
    if stiffness_error is None or stiffness_error > WELL_KNOWN_PERCENT:
        rec.reasons.append(
            "I-modification left off: the physical stiffness is not known well "
            f"(give --stiffness-error <= {WELL_KNOWN_PERCENT:g} %); over-compensation can "
            "destabilise the hybrid loop.")
        return
    e = stiffness_error / 100.0
    bands = [ki_bounds_fn(rec.kp, k_est * f) for f in (1 - e, 1.0, 1 + e)]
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
