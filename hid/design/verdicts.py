"""The design's verdicts: the primary scheme must be feasible (and a given Kp
inside its range), UNSTABLE lines for a recommended loop beyond a limit, and the warnings
about the parameter file (lab units, the feedforward stiffness).
"""

from __future__ import annotations

from hid.design import safety
from hid.design.current_mode import bandwidth_note
from hid.design.design_inputs import lab_units
from hid.design.design_result import DesignResult, SchemeDesign
from hid.errors import Advice, DesignError, Fix
from hid.models.coil import ERROR_BAND_HZ, SQRT_ERROR, coil_impedance
from hid.models.electromagnetic import EMActuator
from hid.models.params import ParameterSet
from hid.models.specimens import Specimen


def check_primary(pd: SchemeDesign, primary: str, spec: Specimen) -> None:
    """The scheme the design is for must have a stable Kp (and the given Kp inside it)."""
    if not pd.feasible:
        raise DesignError(f"scheme {primary} is unstable for every Kp with this specimen "
                          f"(K = {spec.K:g} N/m, M = {spec.M:g} kg): {pd.note}; "
                          "use another scheme or a lighter/stiffer specimen")
    if pd.note:
        raise DesignError(f"scheme {primary}: {pd.note}",
                          fixes=[Fix("kp", "KP", text="choose a gain inside it with"),
                                 Fix("kp_fraction", "0.8", text="use")])


def loop_warnings(res: DesignResult) -> None:
    """UNSTABLE lines for a recommended loop beyond a limit (a given ``kp``)."""
    d = res.schemes[res.primary]
    bad = safety.violated(res.kp, d.limits, d.kp_min_robust)
    if res.delay is not None and d.delay_margin <= res.delay:
        bad.append(f"delay-margin ({d.delay_margin * 1e3:.3g} ms < the loop delay "
                   f"{res.delay * 1e3:.3g} ms)")
    if bad:
        name, top = d.binding_limit
        res.warnings.insert(0, safety.unstable_line(
            f"Kp = {res.kp:.4g} V/m for {res.primary} breaks the {', '.join(bad)} limit",
            [Advice(f"use Kp below {top:.4g} V/m ({safety.LIMIT_NAMES.get(name, name)} limit), "
                    "e.g. leave out ", Fix("kp", text=""), " to get a fraction of it")]))


def annotate(res: DesignResult, ps: ParameterSet, act: EMActuator,
              stiffness_estimate: float | None = None) -> None:
    """Lab units, the feedforward stiffness and the warnings about the parameter file."""
    res.lab = lab_units(ps)
    coil = coil_impedance(act)
    if not coil.exact:
        res.warnings.append(f"the {coil.model} coil's sqrt(s) term enters the loops as a "
                            f"rational (Oustaloup) approximation, within {SQRT_ERROR:.0%} "
                            f"of sqrt(jw) over {ERROR_BAND_HZ[0]:g}-{ERROR_BAND_HZ[1]:g} Hz")
    amp = bandwidth_note(ps, Specimen(K=float(res.stiffness or 0.0)))
    if amp:
        res.warnings.append(amp)
    if act.creep:
        res.warnings.append("the parameter file's suspension creep is not used: the loop "
                            "models use the stiffness k")
    if res.lab is None:
        res.warnings.append("no lab units: the parameter file lacks "
                            "sensors.displacement.m_per_unit or G_v")
    res.stiffness_ff = act.k + (res.stiffness if stiffness_estimate is None
                                else stiffness_estimate)
