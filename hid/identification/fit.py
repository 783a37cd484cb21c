"""`hid fit`: from decays, recordings and FRF tables to one physical parameter set.

:func:`fit` gathers the inputs (decay analysis of current-off recordings, FRF estimation
of the others, FRF tables as they are), builds one weighted least-squares problem
(:mod:`hid.identification.joint_fit`), starts it from an analytic guess
(:mod:`hid.identification.initial_guess`), checks what the data can determine
(:mod:`hid.identification.identifiability`), and returns a :class:`FitResult` whose
parameter set carries values, standard errors, status, correlations, diagnostics,
identifiability verdicts and provenance.
"""

from __future__ import annotations

import datetime as _dt
import os
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hid.datasets.recording import FRF
from hid.errors import (
    Advice,
    ConvergenceError,
    DataFormatError,
    Fix,
    IdentifiabilityError,
    SchemaError,
    joined,
)
from hid.identification.coil_models import COILS, wants_selection
from hid.identification.decay import DecayAnalysis
from hid.identification.fit_args import check_fit_args
from hid.identification.fit_types import (
    Combination,
    Convergence,
    FitInput,
    FitMethod,
    ModelCandidate,
    ThieleSmall,
)
from hid.identification.frf_estimation import FRFEstimate, amplitude_dependence
from hid.identification.honest_errors import assess, widen_by_subbands
from hid.identification.identifiability import (
    Identifiability,
    analyse,
    choose_free,
    combination_gradient,
    combination_value,
)
from hid.identification.initial_guess import initial_guess
from hid.identification.inputs import gather
from hid.identification.joint_fit import Solution, residuals, solve
from hid.identification.line_density import log_spaced
from hid.identification.line_density import note as line_note
from hid.identification.model_select import model_spread, select
from hid.identification.problem import (
    DAMPING,
    DELAY_SCALE,
    LOSSY_NAMES,
    DecayItem,
    FRFItem,
    Problem,
    is_delay,
    total_damping,
)
from hid.identification.thiele_small import thiele_small
from hid.identification.ts_classic import advice
from hid.identification.uncertainty import combination_std, correlation, covariance, si_std
from hid.identification.validation import FRFFit, frf_fit, leave_one_out
from hid.models.params import (
    ParameterSet,
    parameter_table,
    thesis_parameters,
)
from hid.result import Result

#: relative std assumed for FRF lines that carry neither variance nor coherence (only
#: the shape matters: the scale is re-estimated from the residuals)
RELATIVE_SIGMA = 0.01
#: the weighted Jacobian at the optimum is singular if its condition number exceeds this
SINGULAR_COND = 1e12
#: a negative delay within this many standard errors of zero is reported as zero
DELAY_ZERO_SIGMAS = 3.0
#: a negative delay shorter than this fraction of the sample period is noise (clamped)
DELAY_PERIOD_FRACTION = 0.1
#: perturbation (log-normal sigma) of the extra starting points
START_SPREAD = 0.3
HYDRAULIC_BASE = {"K_act": 1e9, "p": 100.0, "zeta_a": 0.2, "omega_a": 150.0}
#: how the joint fit is made (the result's ``method``)
JOINT_METHOD = FitMethod(
    estimator="weighted nonlinear least squares (scipy least_squares, trf)",
    stages=("log-ratio residual from several starts", "linear residual"),
    jacobian="central differences in log-parameters; exact for delays",
    uncertainty="s^2 (J^T J)^-1 at the optimum, s^2 = chi2/dof")


@dataclass
class FitResult(Result):
    """Everything a fit produced; ``params`` is what goes into the parameter file.

    Parameters
    ----------
    inputs : list of FitInput
        The input files fitted (path, sha256); data passed in memory are not listed.
    method : FitMethod
        How the fit was made: estimator, stages, Jacobian, uncertainty (text).
    convergence : Convergence
        The solver's report: success, status, message, nfev, chi2, dof, reduced_chi2,
        start_costs.
    params : ParameterSet
        The fitted parameters (SI) with standard deviations, correlation, diagnostics.
    frfs : list of FRFFit
        Each fitted FRF with the model's prediction and residuals.
    decays : DecayAnalysis
        The free-decay analysis (f_d, f_n, zeta of each decay).
    estimates : list of FRFEstimate
        The FRFs estimated from time recordings, with their coherence and blocks.
    identifiability : Identifiability
        Which parameters the data determine, which not, and what would fix them.
    problems : list of str, optional
        Warnings about the data and the fit.
    combinations : list of Combination, optional
        Identifiable parameter combinations (e.g. k/m) with value and std.
    all_frfs : list of FRF, optional
        Every FRF gathered, fitted or not.
    models : list of ModelCandidate, optional
        The candidate coil/creep models compared (BIC, reduced chi2, or why rejected).
    thiele_small : ThieleSmall, optional
        Thiele-Small parameters by name (value, std, unit) and notes; None without a
        coil impedance.
    """

    inputs: list[FitInput]
    method: FitMethod
    convergence: Convergence
    params: ParameterSet
    frfs: list[FRFFit]
    decays: DecayAnalysis
    estimates: list[FRFEstimate]
    identifiability: Identifiability
    problems: list[str] = field(default_factory=list)
    combinations: list[Combination] = field(default_factory=list)
    all_frfs: list[FRF] = field(default_factory=list)
    models: list[ModelCandidate] = field(default_factory=list)
    thiele_small: ThieleSmall | None = None

    def interval95(self, name: str) -> tuple[float, float] | None:
        return self.params.parameters[name].interval95()

    def summary(self) -> dict[str, Any]:
        """JSON-safe: parameters, correlation, identifiability, diagnostics."""
        ps = self.params
        out = {
            "parameters": {n: {"value": p.value, "unit": p.unit, "std": p.std,
                               "status": p.status} for n, p in ps.parameters.items()},
            "correlation": {"names": list(ps.correlation_names),
                            "matrix": None if ps.correlation is None
                            else np.asarray(ps.correlation).tolist()},
            "identifiability": ps.identifiability,
            "diagnostics": ps.diagnostics,
        }
        if self.thiele_small is not None:
            out["thiele_small"] = self.thiele_small.to_dict()
        return out

    def write(self, path: str | os.PathLike, force: bool = False):
        """Write the parameter file (hid.params/1) atomically; never over an input file
        of the fit, even with ``force``."""
        from hid.io.fileio import check_not_input
        from hid.io.paramfile import write_params

        check_not_input(path, [i.path for i in self.inputs])
        return write_params(self.params, path, force)


# -- inputs -> items -----------------------------------------------------------------
def _mass(value: Any, where: str) -> float:
    if isinstance(value, int | float):
        return float(value)
    from hid.units import parse_quantity

    try:
        return float(parse_quantity(str(value), "mass"))
    except Exception:  # noqa: BLE001
        raise DataFormatError(f"{where}: added_mass '{value}' is not a mass (e.g. 8.017 g)") \
            from None


def _sigma(f: FRF) -> tuple[np.ndarray, str]:
    mag = np.abs(f.response)
    if f.variance is not None and np.any(np.isfinite(f.variance) & (f.variance > 0)):
        if f.metadata.get("variance_approximate"):
            enbw = float(f.metadata.get("enbw_bins", 1.0))
            return np.sqrt(enbw * f.variance / 2), "welch"
        return np.sqrt(f.variance / 2), "variance"
    if f.coherence is not None and np.any(f.coherence > 0):
        n = float(f.metadata.get("n_averages", 1))
        coh = np.clip(f.coherence, 1e-9, 1 - 1e-9)
        return mag * np.sqrt((1 - coh) / (coh * n) / 2), "coherence"
    return RELATIVE_SIGMA * mag, "relative"


def has_time_base(f: FRF) -> bool:
    """True for an FRF estimated here from a recording (its delay is measurable)."""
    return "recording" in f.metadata or "fs" in f.metadata


def frf_items(frfs: list[FRF], band: tuple[float, float] | None,
              problems: list[str], actuator: str = "electromagnetic",
              fit_delays: bool | None = None,
              timed: set[int] | None = None) -> list[FRFItem]:
    """Band-limited fit items with per-line sigma; lines without a usable sigma dropped.

    ``fit_delays``: None fits a path delay for FRFs estimated from recordings only (an
    FRF table has no time base: its delay is fitted only when asked, True); False none.
    ``timed``: ids of the FRFs estimated from recordings (they have a time base).
    """
    from hid.models.electromagnetic import PATHS

    modelled = PATHS if actuator == "electromagnetic" else ("xs_v", "xs_c")
    items = []
    for f in frfs:
        if f.path not in modelled:
            problems.append(f"FRF '{f.name}' ({f.path}) is not a path the {actuator} model "
                            "predicts; it is not fitted")
            continue
        fb = f.band(*band) if band else f
        if len(fb.freq_hz) > 0 and not (has_time_base(f) or id(f) in (timed or ())):
            dense, fb = fb, log_spaced(fb)  # an analyser's table: every decade alike
            problems.extend(x for x in [line_note(dense, fb)] if x)
        if len(fb.freq_hz) == 0:
            problems.append(f"FRF '{f.name}' ({f.freq_hz.min():.3g}-{f.freq_hz.max():.3g} "
                            f"Hz) has no lines in the band {band[0]:g}:{band[1]:g} Hz; "
                            "it is not fitted")
            continue
        sig, src = _sigma(fb)
        ok = np.isfinite(sig) & (sig > 0) & np.isfinite(fb.response) & (fb.response != 0)
        if ok.sum() < 2:
            problems.append(f"FRF '{f.name}': fewer than two usable lines; not fitted")
            continue
        keep = FRF(fb.freq_hz[ok], fb.response[ok], fb.input, fb.output, fb.mode,
                   None if fb.coherence is None else fb.coherence[ok],
                   None if fb.variance is None else fb.variance[ok], fb.name,
                   fb.metadata, fb.source)
        mass = _mass(f.metadata.get("added_mass", 0.0) or 0.0, f"FRF '{f.name}'")
        delay = (has_time_base(f) or id(f) in (timed or ())) if fit_delays is None \
            else fit_delays
        items.append(FRFItem(keep, sig[ok], src, mass, fit_delay=delay))
    if frfs and not items and band:
        raise DataFormatError(
            f"no FRF has lines in the band {band[0]:g}:{band[1]:g} Hz (the FRFs span "
            f"{min(f.freq_hz.min() for f in frfs):.3g}-"
            f"{max(f.freq_hz.max() for f in frfs):.3g} Hz)",
            fix=Fix("band", "(LO, HI)", "LO:HI", "widen or move the band with"))
    return items


def decay_items(an: DecayAnalysis, problems: list[str] | None = None) -> list[DecayItem]:
    """Decay rows; their std is inflated when decays scatter more than their own std.

    A decay with a linear (Coulomb) envelope does not measure viscous damping: it is
    reported and left out.
    """
    items = []
    for d in an.decays:
        if problems is not None:
            problems.extend(list(d.warnings) + list(d.notes))
        if not d.reliable or d.mode:   # a further mode is reported, not used
            continue
        if d.envelope_kind == "coulomb":
            if problems is not None:
                problems.append(f"decay {d.recording}@{d.t_start:.2f}s has a linear "
                                "(Coulomb friction) envelope; it is not used for c_m and k")
            continue
        items.append(DecayItem(d.decay_rate, d.omega_d, d.std["decay_rate"],
                               d.std["omega_d"], d.added_mass,
                               f"{d.recording}@{d.t_start:.2f}s"))
    for key, skey in (("a", "std_a"), ("wd", "std_wd")):
        for mass in {d.added_mass for d in items}:
            grp = [d for d in items if d.added_mass == mass]
            if len(grp) < 2:
                continue
            x = np.array([getattr(d, key) for d in grp])
            s = np.array([getattr(d, skey) for d in grp])
            chi = np.sum(((x - np.average(x, weights=s ** -2)) / s) ** 2) / (len(grp) - 1)
            if chi > 1:
                for d in grp:
                    setattr(d, skey, getattr(d, skey) * np.sqrt(chi))
    return items


# -- known values, base values -----------------------------------------------------------
def _known(known: dict[str, Any] | None, params_in: ParameterSet | None,
           actuator: str) -> dict[str, float]:
    table = parameter_table(actuator)
    out: dict[str, float] = {}
    if params_in is not None:
        out.update({n: p.value for n, p in params_in.parameters.items() if p.status == "known"
                    and (n in table or is_delay(n))})
    for name, value in (known or {}).items():
        if name not in table and not is_delay(name):
            raise SchemaError(Fix("known", f"['{name}']", name, "", sep=""),
                              ": unknown parameter; known: "
                              f"{', '.join(table)} and tau_<path> delays")
        try:
            out[name] = float(value)
        except (TypeError, ValueError):
            raise SchemaError(Fix("known", f"['{name}']", name, "", sep=""),
                              f" = {value!r}: not a number (SI units, e.g. ",
                              Fix("known", "{'R': 3.58}", "R=3.58", ""), ")") from None
    return out


def _base(actuator: str, params_in: ParameterSet | None) -> dict[str, float]:
    if actuator == "hydraulic":
        base = dict(HYDRAULIC_BASE)
    else:
        base = {n: v for n, v in thesis_parameters().values().items() if not is_delay(n)}
    if params_in is not None:
        base.update({n: v for n, v in params_in.values().items() if n in base})
    return base


def _starts(prob: Problem, n: int) -> list[np.ndarray]:
    t0 = prob.theta()
    rng = np.random.default_rng(0)
    out = [t0]
    phys = np.array([not is_delay(name) for name in prob.free])
    for _ in range(max(n - 1, 0)):
        out.append(t0 + phys * rng.normal(0.0, START_SPREAD, len(t0)))
    return out


# -- the fit ---------------------------------------------------------------------------------
def fit(data, known: dict[str, Any] | None = None, band: tuple[float, float] | None = None,
        added_mass: dict[str, float] | None = None, params_in: ParameterSet | str | None = None,
        actuator: str | None = None, extended_coil: bool = False, n_starts: int = 3,
        max_nfev: int = 400, strict: bool = False, loo: bool = False,
        estimation: dict[str, Any] | None = None, progress=None, coil: str = "auto",
        creep: bool | None = None, fit_delays: bool | None = None,
        sd: float | None = None, mapping: Any = None) -> FitResult:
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
    n_starts : int, default 3
        Number of starting points of the multi-start least squares.
    max_nfev : int, default 400
        Cap on function evaluations of each least-squares run.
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
        A MATLAB file's variable roles: ``["VAR=ROLE:UNIT", ...]`` as ``--map`` takes
        them, or a dict (:func:`hid.io.mapping_arg.as_mapping`); None for other formats.

    Returns
    -------
    FitResult
        The parameters with uncertainties and every diagnostic of the fit.
    """
    known, sd, mapping = check_fit_args(known, band, added_mass, params_in, actuator,
                                        n_starts, max_nfev, sd, mapping, estimation)
    say = progress or (lambda frac, text="": None)
    if isinstance(params_in, str | os.PathLike):
        from hid.io.paramfile import read_params

        params_in = read_params(params_in)
    actuator = actuator or (params_in.actuator if params_in else "electromagnetic")
    coil = _coil_option(coil, extended_coil)
    say(0.0, "reading and estimating FRFs")
    g = gather(data, added_mass, decay_band=band, mapping=mapping, **(estimation or {}))
    problems = list(g.problems) + amplitude_dependence(g.fit_frfs)
    kn = _known(known, params_in, actuator)
    timed = {id(f) for e in g.estimates for f in e.frfs}
    items = frf_items(g.fit_frfs, band, problems, actuator, fit_delays, timed)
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
        return decay_only(g, kn, params_in, actuator, problems, band, FitResult, mapping)
    say(0.3, "initial guess and identifiability")
    start = initial_guess(actuator, items, decays, _base(actuator, params_in), kn)
    try:
        prob, sol, names, models, close = select(
            actuator, items, decays, start, kn, coil, creep,
            lambda p: _fit_model(p, kn, strict, n_starts, max_nfev), say)
    except ConvergenceError as e:
        raise _with_band(e, items, band) from None
    say(0.85, "uncertainty and validation")
    post = analyse(prob, names, suggest=True)
    _check_mass_for_vas(post, prob, kn, sd)
    _explain_damping(post, prob)
    cov, s2 = covariance(sol.jac, sol.fun)
    honest = None
    if wants_selection(prob.items, len(prob.decays)):  # transducer data: model error?
        cov, honest = assess(prob, sol.jac, sol.fun, cov)
        problems.extend(honest["notes"])
    result = _assemble(prob, sol, cov, s2, post, kn, params_in, g, problems, band,
                       dict(known=kn, band=band, added_mass=added_mass, n_starts=n_starts,
                            coil=coil, creep=creep, fit_delays=fit_delays, sd=sd,
                            strict=strict, mapping=mapping))
    result.models = models
    if honest is not None:
        result.method = replace(result.method, uncertainty=honest["method"])
        result.params.diagnostics["uncertainty"] = honest
    result.params.diagnostics["models"] = [m.to_dict() for m in models]
    if actuator == "electromagnetic" and any(it.path == "ui_v" for it in prob.items):
        result.thiele_small = ThieleSmall.from_dict({**thiele_small(prob, post, kn, cov, sd),
                                                     "uncertainty": honest})
        result.params.diagnostics["thiele_small"] = result.thiele_small.to_dict()
        problems += [advice(d) for d in result.thiele_small.disagreements]
        result.params.diagnostics["problems"] = [str(p) for p in problems]
    model_spread(result, prob, close, sd)
    if honest is not None and not honest["noise_like"] and result.thiele_small is not None:
        widen_by_subbands(result, prob, honest, lambda p: _refit(p, max_nfev), sd)
    if loo:
        _loo(result, prob, max_nfev)
    say(1.0, "done")
    return result


def _with_band(e: ConvergenceError, items: list[FRFItem], band) -> ConvergenceError:
    """A failed wide-band transducer fit, with the band around the resonance to fit."""
    from hid.identification.ts_classic import suggested_band

    b = suggested_band(items) if band is None and wants_selection(items) else None
    if b is None:
        return e
    return ConvergenceError(*e._pieces(), "; the resonance the classical reading finds suggests "
                            "fitting the band around it first: ",
                            Fix("band", f"({b[0]:g}, {b[1]:g})", f"{b[0]:g}:{b[1]:g}", ""),
                            fixes=e.fixes)


def _refit(sub: Problem, max_nfev: int) -> dict[str, float]:
    """The values of ``sub`` refitted from its own values (one start, no selection)."""
    return sub.with_theta(solve(sub, [sub.theta()], max_nfev, multistart=False).theta)


def _coil_option(coil: str, extended_coil: bool) -> str:
    if extended_coil and coil in ("auto", "L2R2"):
        return "L2R2"
    if coil not in ("auto",) + COILS:
        raise SchemaError(Fix("coil", f"'{coil}'", text=""), f": use auto, {', '.join(COILS)}")
    return coil


def _damping_names(names: list[str], items: list[FRFItem], decays: list[DecayItem],
                   kn: dict[str, float]) -> list[str]:
    """Replace c_m and K_d by their sum c when no measurement can split them."""
    split = decays or any(it.path[3] == "c" for it in items) or "c_m" in kn or "K_d" in kn
    if split or "c_m" not in names or "K_d" not in names:
        return names
    out = [n for n in names if n not in ("c_m", "K_d")]
    out.insert(names.index("c_m"), DAMPING)
    return out


def _fit_model(prob: Problem, kn: dict[str, float], strict: bool, n_starts: int,
               max_nfev: int) -> tuple[Solution, list[str]]:
    """Identifiability, free parameters and the joint fit of one model."""
    names = [n for n in prob.all_names() if n not in kn]
    names = _damping_names(names, prob.items, prob.decays, kn)
    if DAMPING in names:
        prob.values[DAMPING] = total_damping(prob.values)
    pre = analyse(prob, names, suggest=False)
    _check_identifiable(pre, prob, names, strict)
    prob.free = choose_free(pre, prob)
    sol = _solve(prob, n_starts, max_nfev)
    prob.values = prob.with_theta(sol.theta)
    _check_singular(sol, prob)
    return sol, names


def _solve(prob: Problem, n_starts: int, max_nfev: int) -> Solution:
    sol = solve(prob, _starts(prob, n_starts), max_nfev)
    rel = [it for it in prob.items if it.weight_source != "variance"]
    if rel:  # weights known only up to scale: estimate each FRF's noise level, refit
        r = residuals(prob, sol.theta)
        pos = 0
        for it in prob.items:
            n = 2 * len(it.frf.freq_hz)
            if it.weight_source != "variance":
                it.scale *= float(np.sqrt(np.mean(r[pos:pos + n] ** 2))) or 1.0
            pos += n
        sol = solve(prob, [sol.theta], max_nfev, multistart=False)
    return sol


def _explain_damping(post: Identifiability, prob: Problem) -> None:
    if DAMPING in prob.free:
        post.explanations.append(
            "the data see only the voltage-mode damping c = c_m + K_d (no current-mode "
            "measurement and no CURRENT OFF decay): c is estimated, the split is not")


#: why a lone impedance cannot give Bl (or Mms, Cms, Vas), and what to measure
NEED_MASS_SPLIT = Advice("impedance curves without an added mass determine only Bl^2/m, not "
                         "the force factor Bl and the moving mass m on their own: add an "
                         "impedance run with a known added mass (",
                         Fix("added_mass", "{FILE: MASS}", "FILE=MASS", ""), ") or a cone "
                         "velocity measurement (velocity per coil current, e.g. from a laser)")


def _impedance_only(prob: Problem) -> bool:
    return bool(prob.items) and all(it.path == "ui_v" for it in prob.items) \
        and not prob.decays


def _check_mass_for_vas(post: Identifiability, prob: Problem, kn: dict[str, float],
                        sd: float | None) -> None:
    if sd is not None and "m" not in kn and "m" not in post.identifiable:
        raise IdentifiabilityError("Vas (", Fix("sd", f"{sd:g}", text=""), " m^2) needs Cms: ",
                                   NEED_MASS_SPLIT)


def _check_identifiable(res: Identifiability, prob: Problem, names: list[str],
                        strict: bool) -> None:
    if not res.identifiable:
        combos = [c["name"] for c in res.combinations]
        only = f" (only the combinations {', '.join(combos)})" if combos else ""
        raise IdentifiabilityError(
            f"singular Jacobian: the supplied data determine none of {', '.join(names)} on "
            f"its own{only} (a decay needs the moving mass); add FRFs with a stimulus and a "
            "response", fix=Fix("known", "{'m': 2.275}", "m=2.275", "or fix one, e.g."))
    if strict and {"m", "Bl"} & set(res.unidentifiable) and _impedance_only(prob):
        raise IdentifiabilityError("singular Jacobian: ", NEED_MASS_SPLIT)
    if strict and (res.unidentifiable or res.unmeasured):
        full = analyse(prob, names, suggest=True)
        raise IdentifiabilityError("singular Jacobian: ", joined("; ", full.explanations))


def _check_singular(sol: Solution, prob: Problem) -> None:
    if sol.jac.size == 0:
        return
    col = np.linalg.norm(sol.jac, axis=0)
    dead = [n for n, c in zip(prob.free, col, strict=True) if not c > 0]
    sv = np.linalg.svd(sol.jac / np.where(col > 0, col, 1.0), compute_uv=False)
    if dead or sv[-1] < sv[0] / SINGULAR_COND:
        who = ", ".join(dead) if dead else "a combination of " + ", ".join(prob.free)
        raise IdentifiabilityError(
            f"singular Jacobian at the optimum: {who} has no effect on the weighted "
            "residuals; widen the band or add a measurement that depends on it",
            fix=Fix("known", f"{{'{(dead or prob.free)[0]}': VALUE}}",
                    f"{(dead or prob.free)[0]}=VALUE", "or fix it with"))


def _sample_period(prob: Problem, name: str) -> float:
    """The sample period behind a delay: the recording's, else 1/(2 f_max) of the table."""
    its = [it for it in prob.items if it.delay_name == name]
    if not its:
        return np.inf
    fs = its[0].frf.metadata.get("fs")
    return 1.0 / float(fs) if fs else 1.0 / (2.0 * float(its[0].frf.freq_hz.max()))


def _delay_check(name: str, value: float, std: float,
                 period: float = 0.0) -> tuple[float, str]:
    """(value, note): a negative delay within noise, or far below one sample period, is
    clamped at 0 with a note; a clearly negative one means swapped channels."""
    if value >= 0:
        return value, ""
    if -value <= DELAY_ZERO_SIGMAS * std or -value <= DELAY_PERIOD_FRACTION * period:
        return 0.0, (f"fitted {value * 1e6:.3g} us, clamped at 0: far below one sample "
                     "period, noise")
    raise ConvergenceError(
        f"{name} = {value * 1e3:.3f} ms is significantly negative: the response leads the "
        "stimulus; check that the channel roles (stimulus/response) are not swapped")


def _param_set(prob: Problem, std: dict[str, float], post: Identifiability,
               kn: dict[str, float], params_in: ParameterSet | None) -> ParameterSet:
    ps = ParameterSet(prob.actuator)
    table = parameter_table(prob.actuator)
    names = [n for n in table if n in prob.values] + prob.delay_names()
    for n in names:
        if n in LOSSY_NAMES and n not in prob.physical or n == DAMPING and n not in prob.free:
            continue
        v = prob.values[n]
        if n in kn:
            ps.set(n, kn[n], status="known")
        elif n in prob.free and n in post.identifiable:
            if is_delay(n):
                value, note = _delay_check(n, v, std[n], _sample_period(prob, n))
                ps.set(n, value, std=std[n], status="estimated", note=note)
            else:
                ps.set(n, v, std=std[n], status="estimated")
        elif params_in is not None and n in params_in and n in post.unmeasured:
            p = params_in.parameters[n]  # these data say nothing about it: keep the input's
            ps.parameters[n] = replace(p, note="no supplied measurement depends on it; "
                                       "carried from the input parameter file")
        elif n in ("c_m", "K_d") and DAMPING in prob.free:
            ps.set(n, v, status="unidentifiable",
                   note="the data see only c = c_m + K_d (no current-mode measurement, no "
                        "decay); c is estimated, the value is a placeholder share of it")
        else:
            why = "no supplied measurement depends on it" if n in post.unmeasured else \
                "the data cannot separate it from other parameters"
            start = "the input parameter file" if params_in is not None and n in params_in \
                else "the starting value"
            value = params_in[n] if start == "the input parameter file" else v
            ps.set(n, value, status="unidentifiable",
                   note=f"{why}; the value is {start}, not an estimate")
    return ps


def _derived_delays(ps: ParameterSet, prob: Problem, cov: np.ndarray) -> None:
    """tau_x i = tau_xs - tau_is (motion over current, as in the thesis) with its std."""
    for m in ("c", "v"):
        a, b, out = f"tau_xs_{m}", f"tau_is_{m}", f"tau_xi_{m}"
        if out in ps or not all(n in prob.free and ps.parameters.get(n) and
                                ps.parameters[n].status == "estimated" for n in (a, b)):
            continue
        i, j = prob.free.index(a), prob.free.index(b)
        g = np.zeros(len(prob.free))
        g[i], g[j] = 1.0, -1.0
        sd = combination_std(g, cov) * DELAY_SCALE  # theta holds delays in ms
        val, note = _delay_check(out, ps[a] - ps[b], sd)
        ps.set(out, val, std=sd, status="estimated",
               note=f"derived: {a} - {b}" + (f"; {note}" if note else ""))


def _combination_values(prob: Problem, post: Identifiability,
                        cov: np.ndarray) -> list[dict[str, Any]]:
    """Each determined combination with its value and std (``post.combinations`` too)."""
    v = prob.values
    out = []
    for c in post.combinations:
        grad = combination_gradient(c["name"], v, prob.free)
        value = combination_value(c["name"], v)
        sd = combination_std(grad, cov) * abs(value)  # grad is of log(value)
        out.append({**c, "value": value, "std": sd})
    post.combinations = out
    return out


def _assemble(prob, sol, cov, s2, post, kn, params_in, g, problems, band, options):
    from hid import __version__

    std = si_std(prob.free, prob.values, cov)
    ps = _param_set(prob, std, post, kn, params_in)
    _derived_delays(ps, prob, cov)
    est = [n for n in prob.free if ps.parameters.get(n) and
           ps.parameters[n].status == "estimated"]
    idx = [prob.free.index(n) for n in est]
    ps.correlation_names = est
    ps.correlation = correlation(cov[np.ix_(idx, idx)]) if idx else None
    combos = _combination_values(prob, post, cov)
    frfs = [frf_fit(prob, prob.values, it) for it in prob.items]
    n_res, n_par = sol.fun.size, len(prob.free)
    conv = Convergence(success=True, status=sol.status, message=sol.message, nfev=sol.nfev,
                       chi2=sol.chi2, dof=n_res - n_par, reduced_chi2=s2,
                       start_costs=tuple(sol.starts))
    ps.diagnostics = {**conv.to_dict(), "frfs": [f.summary() for f in frfs],
                      "decays": g.decays.summary() if g.decays.decays else {},
                      "problems": list(problems), "combinations": combos}
    ps.identifiability = post.summary()
    if params_in is not None:
        ps.sensors = dict(params_in.sensors)
    ps.sensors.update(_sensors(g))
    ps.provenance = {"inputs": [i.to_dict() for i in g.inputs], "hid_version": __version__,
                     "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
                     "options": _options(options), "method": JOINT_METHOD.estimator}
    return FitResult(list(g.inputs), JOINT_METHOD, conv, ps, frfs, g.decays, g.estimates,
                     post, problems, [Combination.from_dict(c) for c in combos], g.frfs)


def _sensors(g) -> dict[str, Any]:
    """How the lab read the displacement (LVDT unit), from the recordings' channels."""
    return dict(g.sensors)


def _options(o: dict[str, Any]) -> dict[str, Any]:
    out = {k: v for k, v in o.items() if v is not None and v != {}}
    if "band" in out:
        out["band"] = list(out["band"])
    return out


def _loo(result: FitResult, prob: Problem, max_nfev: int) -> None:
    if len(prob.items) < 2:
        return

    def refit(sub: Problem) -> tuple[dict[str, float], dict[str, Any]]:
        res = analyse(sub, sub.free, suggest=False)
        sub.free = choose_free(res, sub)
        s = solve(sub, [sub.theta()], max_nfev, multistart=False)
        return sub.with_theta(s.theta), {"held": res.unidentifiable + res.unmeasured}

    for f, r in zip(result.frfs, leave_one_out(prob, refit, prob.values), strict=True):
        f.loo = r
    result.params.diagnostics["frfs"] = [f.summary() for f in result.frfs]
