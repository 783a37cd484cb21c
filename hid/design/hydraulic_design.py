"""The design for a servo-hydraulic actuator (eq 3.12-3.16): Kp limits, delay
margin and robustness of the one scheme it has (``none``).
"""

from __future__ import annotations

import numpy as np

from hid.design.delay import delay_margin, kp_max_delay, robust_stability
from hid.design.design_result import N_STIFF, DesignResult, SchemeDesign, finite_or_none
from hid.design.result_types import (
    LimitCurve,
)
from hid.errors import DesignError, Fix
from hid.models.specimens import Specimen


def design_hydraulic(ps, stiffness, stiffness_range, scheme, kp, kp_fraction, delay,
                      inputs) -> DesignResult:
    from hid.design.hydraulic import hydraulic_kp_limits
    from hid.models.hydraulic import HydraulicActuator
    from hid.models.loop import LoopPolys

    if scheme not in ("none", "all"):
        raise DesignError(f"scheme {scheme} needs an electromagnetic actuator (R, L, Bl); the "
                          "parameter file is for a hydraulic actuator (K_act, p, zeta_a, "
                          "omega_a)", fix=Fix("scheme", "'none'", "none", "use"))
    h = HydraulicActuator.from_params(ps)
    lo = stiffness_range[0] if stiffness_range else stiffness
    gl = hydraulic_kp_limits(h, lo)
    nom = hydraulic_kp_limits(h, stiffness)
    kp = kp if kp is not None else kp_fraction * float(gl.kp_max)
    num, den = h.open_loop(stiffness)
    lp = LoopPolys(den, np.zeros(1), num)
    d = SchemeDesign("none", float("nan"), float(nom.kp_max), float("nan"), float(gl.kp_max),
                     kp, 0.0, note="hydraulic actuator (eq 3.12-3.16)")
    d.delay_margin = delay_margin(lp, kp)
    if delay is not None:
        d.kp_max_delay = finite_or_none(kp_max_delay(lp, delay))
        d.robust = robust_stability(lp, kp * num, np.polyadd(den, kp * num), kp, delay)
    hi = stiffness_range[1] if stiffness_range else max(2 * stiffness, 1.0)
    grid = np.linspace(stiffness_range[0] if stiffness_range else 0.0, hi, N_STIFF)
    g = hydraulic_kp_limits(h, grid)
    res = DesignResult("hydraulic", stiffness, stiffness_range, Specimen(stiffness), {"none": d},
                       "none", kp, kp_fraction, None, delay, "given" if delay else "none",
                       None, grid, {"none": LimitCurve(grid, g.kp_max, g.kp_min)},
                       inputs=inputs)
    return res
