"""``design()``: gain limits, feedforward, delay robustness, hybrid bounds and a
recommendation for one identified actuator and specimen — the library behind
``hid design``.

The steps live in their own modules: the inputs and their validation
(:mod:`~hid.design.design_inputs`, the option groups in :mod:`~hid.design.options`), one
scheme's limits, feedforward and delay robustness (:mod:`~hid.design.scheme_design`,
built on :mod:`~hid.design.gain_limits`, :mod:`~hid.design.feedforward`,
:mod:`~hid.design.delay`), the curves against stiffness (:mod:`~hid.design.design_curves`),
the hybrid bounds and recommendation (:mod:`~hid.design.hybrid_design`), the verdicts
(:mod:`~hid.design.verdicts`, :mod:`~hid.design.safety`), the hydraulic actuator's design
(:mod:`~hid.design.hydraulic_design`) and the result (:mod:`~hid.design.design_result`,
whose docstring describes every curve).

Conventions: SI throughout; Kp in coil volts per metre (eq 3.21); ``stiffness`` is the
specimen's stiffness K (N/m, zero = free motion) — the actuator's own k from the
parameter file (centring rubber bands) is added by the models; ``stiffness_error`` is a
percentage: the feedforward's assumed stiffness may be off by ``E_F = 1 ± error/100``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hid.arguments import check_numbers
from hid.design.design_curves import add_curves
from hid.design.design_inputs import (
    load_inputs,
    loop_delay,
    physical_spring,
    validate_args,
    validate_estimate,
    validate_specimen,
)
from hid.design.design_result import (  # noqa: F401  (the names users import from here)
    FF_UNITS,
    FREQ_HZ,
    N_STIFF,
    N_STIFF_DISCRETE,
    DesignResult,
    SchemeDesign,
)
from hid.design.dynamic_ff import annotate_dynamic_ff
from hid.design.hybrid_design import MAX_KP_MOVES, MOVE_TOL, add_hybrid  # noqa: F401
from hid.design.hydraulic_design import design_hydraulic
from hid.design.options import DesignGains, DesignLoop, DesignSpecimen, resolve
from hid.design.result_types import DesignOptions
from hid.design.root_loci import annotate_loci
from hid.design.scheme_design import error_factor, scheme_design
from hid.design.verdicts import annotate, check_primary, loop_warnings
from hid.errors import DesignError, Fix
from hid.models.control import SCHEMES
from hid.models.electromagnetic import EMActuator
from hid.models.hybrid_loop import hybrid_actuator
from hid.models.specimens import Specimen

__all__ = ["DesignResult", "SchemeDesign", "design", "error_factor", "DesignSpecimen",
           "DesignGains", "DesignLoop"]


def design(params, stiffness: float | None = None,
           stiffness_range: tuple[float, float] | None = None,
           scheme: str = "all", kp: float | None = None, kp_fraction: float = 0.8,
           dt: float | None = None, delay: float | None = None,
           stiffness_error: float | None = None, structure=None,
           specimen_mass: float = 0.0, specimen_damping: float = 0.0,
           stiffness_estimate: float | None = None, *,
           specimen: DesignSpecimen | dict | None = None,
           gains: DesignGains | dict | None = None,
           loop: DesignLoop | dict | None = None) -> DesignResult:
    """Design the displacement loop for ``params`` (ParameterSet or parameter-file path).

    A given ``stiffness`` is a specimen on top of the actuator's own k; taken from a
    structure whose marked spring holds the suspension (the default), it is that whole
    spring.

    Parameters
    ----------
    params : ParameterSet, FitResult, str or os.PathLike
        The identified actuator parameters: a set, a fit result, or a parameter file.
    stiffness : float or None
        The specimen's stiffness K, N/m (0 = free motion); None takes the physical
        spring of ``structure`` (one of the two is needed).
    stiffness_range : tuple of float, optional
        (lo, hi) the specimen stiffness may take, N/m; Kp is designed for lo. None for
        the nominal stiffness only.
    scheme : str, default "all"
        The feedforward scheme (``none``, ``ff_r``, ``ff_x``, ``ff_if``), or ``all``
        to design every scheme and recommend ff_if.
    kp : float, optional
        The proportional gain, V/m; None takes ``kp_fraction`` times the binding
        (lowest) Kp limit.
    kp_fraction : float, default 0.8
        The fraction (0..1) of the binding Kp limit used when ``kp`` is None.
    dt : float, optional
        The controller step, s, for the sampled-loop limits; None for continuous only.
    delay : float, optional
        The loop delay, s, for the delay limits; None takes the parameter file's
        ``tau_xs_v`` (no delay limits without one).
    stiffness_error : float, optional
        The feedforward stiffness uncertainty, percent (0..100); None for none.
    structure : Structure or str or os.PathLike, optional
        The structure (or structure file) of a hybrid test: adds the hybrid-loop Kp and
        k_i bounds; None for none.
    specimen_mass : float, default 0.0
        Specimen mass, kg.
    specimen_damping : float, default 0.0
        Specimen damping, N s/m.
    stiffness_estimate : float, optional
        The specimen stiffness K_e the feedforward (ff_r, ff_x) and the I-modification
        assume, N/m, so E_F = K_e/K may be anything > 0; None assumes K exactly.
    specimen, gains, loop : DesignSpecimen, DesignGains, DesignLoop or dict, optional
        The same inputs grouped (:mod:`hid.design.options`); a group replaces its flat
        keywords (stiffness... ; scheme, kp, kp_fraction; dt, delay), which must then be
        left out.

    Returns
    -------
    DesignResult
        Gain limits, the designed gains, curves, warnings (UNSTABLE first) and the
        recommendation.
    """
    a, names = resolve(dict(
        stiffness=stiffness, stiffness_range=stiffness_range, scheme=scheme, kp=kp,
        kp_fraction=kp_fraction, dt=dt, delay=delay, stiffness_error=stiffness_error,
        specimen_mass=specimen_mass, specimen_damping=specimen_damping,
        stiffness_estimate=stiffness_estimate), dict(specimen=specimen, gains=gains,
                                                     loop=loop))
    ps, structure, inputs, from_structure = _inputs(params, structure, a, names)
    if ps.actuator == "hydraulic":
        return design_hydraulic(ps, a["stiffness"], a["stiffness_range"], a["scheme"],
                                a["kp"], a["kp_fraction"], a["delay"], inputs)
    return _design_em(ps, structure, inputs, from_structure, a)


def _inputs(params, structure, a: dict[str, Any], names: dict[str, str]):
    """The parameter set, structure and input files, with every argument checked; the
    stiffness taken from the structure's physical spring when not given (in ``a``)."""
    if a["stiffness"] is None and structure is None:
        raise DesignError("no specimen stiffness (N/m), nor a structure whose physical spring "
                          "is the specimen", fixes=[Fix(names["stiffness"], "K"),
                                                    Fix("structure", "FILE")])
    check_numbers(DesignError, **{names[k]: a[k] for k in (
        "stiffness", "kp", "kp_fraction", "dt", "delay", "stiffness_error",
        "stiffness_estimate", "specimen_mass", "specimen_damping")})
    validate_estimate(a["stiffness_estimate"], names["stiffness_estimate"])
    from_structure = a["stiffness"] is None
    checked = ("stiffness", "stiffness_range", "kp", "kp_fraction", "dt", "delay",
               "stiffness_error", "scheme")
    if not from_structure:
        a["stiffness"] = float(a["stiffness"])
        validate_args(*(a[k] for k in checked), names=names)
    validate_specimen(a["specimen_mass"], a["specimen_damping"], names)
    ps, structure, inputs = load_inputs(params, structure)
    if from_structure:
        a["stiffness"] = physical_spring(structure, inputs.structure or "the structure")
        validate_args(*(a[k] for k in checked), names=names)
    return ps, structure, inputs, from_structure


def _design_em(ps, structure, inputs, from_structure: bool, a: dict[str, Any]
               ) -> DesignResult:
    """The design of an electromagnetic actuator from the checked arguments ``a``."""
    stiffness, stiffness_range, scheme = a["stiffness"], a["stiffness_range"], a["scheme"]
    act0 = EMActuator.from_params(ps)
    act = _design_actuator(act0, structure if from_structure else None, stiffness,
                           stiffness_range)
    spec = Specimen(stiffness, a["specimen_damping"], a["specimen_mass"])
    delay, source = loop_delay(ps, a["delay"])
    lo, hi = stiffness_range if stiffness_range is not None else (stiffness, stiffness)
    design_k = min(lo, stiffness)
    robust_grid = np.linspace(design_k, max(hi, stiffness), 41)
    opts = {"kp": a["kp"], "kp_fraction": a["kp_fraction"], "dt": a["dt"], "delay": delay,
            "stiffness_error": a["stiffness_error"],
            "stiffness_estimate": a["stiffness_estimate"]}
    names = list(SCHEMES) if scheme == "all" else [scheme]
    schemes = {s: scheme_design(act, s, spec, robust_grid, opts) for s in names}
    primary = "ff_if" if scheme == "all" else scheme
    pd = schemes[primary]
    check_primary(pd, primary, spec)
    top = max(hi, 2 * stiffness, 1e4) if stiffness_range is None else hi
    grid = np.linspace(0.0 if stiffness_range is None else lo, top, N_STIFF)
    res = DesignResult("electromagnetic", stiffness, stiffness_range, spec, schemes, primary,
                       pd.kp, a["kp_fraction"], a["dt"], delay, source, a["stiffness_error"],
                       grid, {}, inputs=inputs)
    annotate(res, ps, act, a["stiffness_estimate"])
    res.options = DesignOptions(
        stiffness, None if stiffness_range is None else tuple(stiffness_range), scheme,
        a["kp"], a["kp_fraction"], a["dt"], delay, a["stiffness_error"],
        a["stiffness_estimate"], a["specimen_mass"], a["specimen_damping"],
        None if structure is None else structure.partition(), from_structure)
    add_curves(res, act, spec)
    add_hybrid(res, act0, structure, a["stiffness_error"], design_k, a["kp"],
               a["stiffness_estimate"])
    annotate_loci(res, act, act0, spec, structure,
                  float(error_factor(act, spec.K, a["stiffness_estimate"])))
    annotate_dynamic_ff(res, act, ps)
    loop_warnings(res)
    return res


def _design_actuator(act: EMActuator, structure, stiffness: float,
                     stiffness_range) -> EMActuator:
    """The actuator the design sees: when the specimen is a structure's marked spring
    that holds the suspension, its k is part of the specimen stiffness (k = 0 here)."""
    if structure is None or not structure.suspension_in_spring:
        return act
    lo = stiffness if stiffness_range is None else min(stiffness, stiffness_range[0])
    return hybrid_actuator(act, structure, lo)
