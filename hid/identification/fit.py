"""`hid fit`: from decays, recordings and FRF tables to one physical parameter set.

:func:`fit` gathers the inputs (decay analysis of current-off recordings, FRF estimation
of the others, FRF tables as they are) into weighted items
(:mod:`hid.identification.fit_items`), builds one weighted least-squares problem
(:mod:`hid.identification.joint_fit`), starts it from an analytic guess
(:mod:`hid.identification.initial_guess`), chooses the coil and creep model
(:mod:`hid.identification.model_select`) fitting each by
:mod:`hid.identification.fit_solve`, checks what the data can determine
(:mod:`hid.identification.identifiability`), and assembles
(:mod:`hid.identification.fit_assemble`) a :class:`FitResult`
(:mod:`hid.identification.fit_result`) whose parameter set carries values, standard
errors, status, correlations, diagnostics, identifiability verdicts and provenance. The
option groups are in :mod:`hid.identification.fit_options`.
"""

from __future__ import annotations

import os
from dataclasses import replace
from typing import Any

from hid.errors import ConvergenceError, DataFormatError, IdentifiabilityError, joined
from hid.identification.amp_in_fit import (
    amplifier_in_fit,
    amplifier_start,
    carried_amplifier,
)
from hid.identification.coil_models import wants_selection
from hid.identification.fit_args import check_fit_args
from hid.identification.fit_assemble import JOINT_METHOD, add_loo, assemble  # noqa: F401
from hid.identification.fit_items import (  # noqa: F401  (the names users import from here)
    RELATIVE_SIGMA,
    base_values,
    decay_items,
    frf_items,
    has_time_base,
    known_values,
)
from hid.identification.fit_options import FitModel, FitReading, FitSolver, resolve
from hid.identification.fit_result import FitResult
from hid.identification.fit_solve import (
    check_mass_for_vas,
    coil_option,
    explain_damping,
    fit_model,
    refit,
    with_band,
)
from hid.identification.fit_types import ThieleSmall
from hid.identification.frf_estimation import amplitude_dependence
from hid.identification.honest_errors import assess, widen_by_subbands
from hid.identification.identifiability import analyse
from hid.identification.initial_guess import initial_guess
from hid.identification.inputs import gather
from hid.identification.model_select import model_spread, select
from hid.identification.thiele_small import thiele_small
from hid.identification.ts_classic import advice
from hid.identification.uncertainty import covariance
from hid.models.params import ParameterSet

__all__ = ["fit", "FitResult", "frf_items", "decay_items", "has_time_base", "FitModel",
           "FitSolver", "FitReading"]


def fit(data, known: dict[str, Any] | None = None, band: tuple[float, float] | None = None,
        added_mass: dict[str, float] | None = None, params_in: ParameterSet | str | None = None,
        actuator: str | None = None, extended_coil: bool = False, n_starts: int = 3,
        max_nfev: int = 400, strict: bool = False, loo: bool = False,
        estimation: dict[str, Any] | None = None, progress=None, coil: str = "auto",
        creep: bool | None = None, fit_delays: bool | None = None,
        sd: float | None = None, mapping: Any = None, *,
        model: FitModel | dict | None = None, solver: FitSolver | dict | None = None,
        reading: FitReading | dict | None = None) -> FitResult:
    """Fit one physical parameter set to every supplied measurement.

    Decays without a known mass give f_d, f_n, zeta, k/m and c_m/m only (m, c_m, k
    unidentifiable).

    Parameters
    ----------
    data : str, os.PathLike, Session, Recording or FRF, or a list of them
        The measurements: recording or FRF files, or data already read.
    known : dict of str to float, optional
        Fixed values by name, SI (``{"R": 3.58}``; m and delays also as ``"8 g"``,
        ``"2 ms"``), added to every 'known' parameter of ``params_in``; None for none.
    band : tuple of float, optional
        (lo, hi) frequency band fitted, Hz; also the zero-phase band-pass of the decays.
        None for all lines.
    added_mass : dict of str to float, optional
        Added mass by file or FRF/recording name, kg; None for none.
    params_in : ParameterSet or str, optional
        A previous parameter set (or file): its 'known' parameters are held, its values
        start the fit and its sensor tables are kept. None starts from the thesis values.
    actuator : str, optional
        ``"electromagnetic"`` or ``"hydraulic"``; None takes ``params_in``'s, else
        electromagnetic.
    extended_coil : bool, default False
        Fit the L2R2 coil (the same as ``coil="L2R2"``).
    n_starts, max_nfev : int, default 3 and 400
        Starting points of the multi-start least squares; its cap on evaluations per run.
    strict : bool, default False
        Raise :class:`~hid.errors.IdentifiabilityError` if any parameter is not
        determined, instead of marking it unidentifiable.
    loo : bool, default False
        Leave-one-out validation: refit without each FRF and predict it.
    estimation : dict, optional
        Options of the FRF estimation from recordings (``method``, ``window``,
        ``nperseg``, ``estimator``; see
        :func:`hid.identification.frf_estimation.estimate_frfs`); None for defaults.
    progress : callable, optional
        ``progress(fraction, text)`` called as the fit advances; None for silence.
    coil : str, default "auto"
        Coil model: ``"auto"`` (chosen by an information criterion when an impedance
        is fitted), ``"L"``, ``"L2R2"``, ``"LK"``, ``"L2R2K"`` or ``"semi"`` (see
        :mod:`hid.models.electromagnetic`).
    creep : bool, optional
        Fit the LOG creep model; None lets the information criterion decide.
    fit_delays : bool, optional
        Fit a pure delay per path: None for FRFs estimated from recordings only, True
        for every FRF, False for none (see :func:`frf_items`).
    sd : float or str, optional
        Cone area for Vas, m^2 or a text with a unit (``"103.869 cm^2"``); None omits Vas.
    mapping : dict, list of str or str, optional
        Roles and units of columns or MATLAB variables the files do not name:
        ``["V1=stimulus:V", "VAR=ROLE:UNIT", ...]`` as ``--map`` takes them, a TOML file
        or a dict (:func:`hid.io.columnmap.as_mapping`); None reads the files' own.
    model, solver, reading : FitModel, FitSolver, FitReading or dict, optional
        The same options grouped (:mod:`hid.identification.fit_options`): a group
        replaces its flat keywords (actuator, coil, extended_coil, creep, fit_delays;
        n_starts, max_nfev, strict, loo; band, added_mass, mapping, estimation), which
        must then be left out.

    Returns
    -------
    FitResult
        The parameters with uncertainties and every diagnostic of the fit.
    """
    a, names = resolve(dict(
        band=band, added_mass=added_mass, actuator=actuator, extended_coil=extended_coil,
        n_starts=n_starts, max_nfev=max_nfev, strict=strict, loo=loo, estimation=estimation,
        coil=coil, creep=creep, fit_delays=fit_delays, mapping=mapping),
        dict(model=model, solver=solver, reading=reading))
    return _checked(data, known, params_in, sd, progress, a, names)


def _checked(data, known, params_in, sd, progress, a: dict[str, Any],
             names: dict[str, str]) -> FitResult:
    """Check the arguments (naming each as given: ``band`` or ``reading.band``), read
    ``params_in`` and run the fit."""
    known, sd, a["mapping"] = check_fit_args(
        known, a["band"], a["added_mass"], params_in, a["actuator"], a["n_starts"],
        a["max_nfev"], sd, a["mapping"], a["estimation"], names)
    if isinstance(params_in, str | os.PathLike):
        from hid.io.paramfile import read_params

        params_in = read_params(params_in)
    a["actuator"] = a["actuator"] or (params_in.actuator if params_in else "electromagnetic")
    a["coil"] = coil_option(a["coil"], a["extended_coil"], names["coil"])
    return _fit(data, known, params_in, sd, a, progress or (lambda frac, text="": None))


def _fit(data, known, params_in: ParameterSet | None, sd: float | None, a: dict[str, Any],
         say) -> FitResult:
    """The fit of the checked arguments ``a`` (flat keyword -> value)."""
    actuator, band, strict = a["actuator"], a["band"], a["strict"]
    say(0.0, "reading and estimating FRFs")
    g = gather(data, a["added_mass"], decay_band=band, mapping=a["mapping"],
               **(a["estimation"] or {}))
    problems = list(g.problems) + amplitude_dependence(g.fit_frfs)
    kn = known_values(known, params_in, actuator)
    timed = {id(f) for e in g.estimates for f in e.frfs}
    items = frf_items(g.fit_frfs, band, problems, actuator, a["fit_delays"], timed)
    decays = decay_items(g.decays, problems) if actuator == "electromagnetic" else []
    if not items and not decays:
        if g.decays.decays:
            raise DataFormatError("no decay is explained by the free-decay model (see the "
                                  "warnings: ", joined("; ", problems), ")")
        raise DataFormatError("nothing left to fit (no FRF in the band, no decay)")
    if not items and "m" not in kn and len({d.added_mass for d in decays}) < 2:
        from hid.identification.decay_result import PIN, decay_only

        if strict:
            raise IdentifiabilityError("singular Jacobian: decays alone fix only k/m and "
                                       "c_m/m, not m, c_m or k; " + PIN)
        return decay_only(g, kn, params_in, actuator, problems, band, FitResult,
                          a["mapping"])
    say(0.3, "initial guess and identifiability")
    kn.update(carried_amplifier(params_in, kn, g.frfs))     # held without a monitor
    start = initial_guess(actuator, items, decays, base_values(actuator, params_in), kn)
    amplifier_start(start, kn, g.frfs, actuator)             # its loop from the first fit on
    try:
        prob, sol, names, models, close = select(
            actuator, items, decays, start, kn, a["coil"], a["creep"],
            lambda p: fit_model(p, kn, strict, a["n_starts"], a["max_nfev"]), say)
    except ConvergenceError as e:
        raise with_band(e, items, band) from None
    sol, names = amplifier_in_fit(prob, sol, names, kn, g.frfs, a["max_nfev"])  # is_c
    say(0.85, "uncertainty and validation")
    result, post, cov, honest = _result(prob, sol, names, kn, params_in, g, problems, sd, a)
    result.models = models
    result.params.diagnostics["models"] = [m.to_dict() for m in models]
    _transducer(result, prob, close, kn, sd, a["max_nfev"], post, cov, honest)
    if a["loo"]:
        add_loo(result, prob, a["max_nfev"])
    say(1.0, "done")
    return result


def _result(prob, sol, names, kn, params_in, g, problems, sd, a):
    """The fit result of the selected model: identifiability, covariance (widened for
    model error on transducer data) and the parameter set: (result, identifiability,
    covariance, the model-error assessment or None)."""
    post = analyse(prob, names, suggest=True)
    check_mass_for_vas(post, prob, kn, sd)
    explain_damping(post, prob)
    cov, s2 = covariance(sol.jac, sol.fun)
    honest = None
    if wants_selection(prob.items, len(prob.decays)):  # transducer data: model error?
        cov, honest = assess(prob, sol.jac, sol.fun, cov)
        problems.extend(honest["notes"])
    result = assemble(prob, sol, cov, s2, post, kn, params_in, g, problems, a["band"],
                      dict(known=kn, band=a["band"], added_mass=a["added_mass"],
                           n_starts=a["n_starts"], coil=a["coil"], creep=a["creep"],
                           fit_delays=a["fit_delays"], sd=sd, strict=a["strict"],
                           mapping=a["mapping"]))
    if honest is not None:
        result.method = replace(result.method, uncertainty=honest["method"])
        result.params.diagnostics["uncertainty"] = honest
    return result, post, cov, honest


def _transducer(result: FitResult, prob, close, kn, sd, max_nfev: int, post, cov,
                honest) -> None:
    """Thiele-Small parameters (with a coil impedance), the model spread and, when the
    residuals are not noise, the sub-band widened errors."""
    problems = result.problems
    if prob.actuator == "electromagnetic" and any(it.path == "ui_v" for it in prob.items):
        result.thiele_small = ThieleSmall.from_dict({**thiele_small(prob, post, kn, cov, sd),
                                                     "uncertainty": honest})
        result.params.diagnostics["thiele_small"] = result.thiele_small.to_dict()
        problems += [advice(d) for d in result.thiele_small.disagreements]
        result.params.diagnostics["problems"] = [str(p) for p in problems]
    model_spread(result, prob, close, sd)
    if honest is not None and not honest["noise_like"] and result.thiele_small is not None:
        widen_by_subbands(result, prob, honest, lambda p: refit(p, max_nfev), sd)
