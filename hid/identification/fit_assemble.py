"""The fitted parameter set and :class:`~hid.identification.fit_result.FitResult`
from a solution: values, standard errors, statuses (known, estimated, unidentifiable),
delays checked for sign, derived delays, combinations, correlation, diagnostics,
provenance and the leave-one-out validation.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import replace
from typing import Any

import numpy as np

from hid.errors import (
    ConvergenceError,
)
from hid.identification.fit_result import FitResult
from hid.identification.fit_types import (
    Combination,
    Convergence,
    FitMethod,
)
from hid.identification.identifiability import (
    Identifiability,
    analyse,
    choose_free,
    combination_gradient,
    combination_value,
)
from hid.identification.joint_fit import solve
from hid.identification.problem import (
    DAMPING,
    DELAY_SCALE,
    LOSSY_NAMES,
    Problem,
    is_delay,
)
from hid.identification.uncertainty import combination_std, correlation, si_std
from hid.identification.validation import frf_fit, leave_one_out
from hid.models.params import (
    ParameterSet,
    parameter_table,
)

#: a negative delay within this many standard errors of zero is reported as zero
DELAY_ZERO_SIGMAS = 3.0


#: a negative delay shorter than this fraction of the sample period is noise (clamped)
DELAY_PERIOD_FRACTION = 0.1


#: how the joint fit is made (the result's ``method``)
JOINT_METHOD = FitMethod(
    estimator="weighted nonlinear least squares (scipy least_squares, trf)",
    stages=("log-ratio residual from several starts", "linear residual"),
    jacobian="central differences in log-parameters; exact for delays",
    uncertainty="s^2 (J^T J)^-1 at the optimum, s^2 = chi2/dof")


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


def record_in_fit(ps: ParameterSet, frfs, problems: list, prob: Problem) -> None:
    """The current amplifier: the joint fit's when it contained a resolved one
    (:mod:`hid.identification.amp_in_fit`; ``f_ia`` 0 for a P loop), else its fit to a
    recorded is_c FRF (:func:`hid.identification.amp_bandwidth.record_bandwidth`), with
    its warning; ``ps.diagnostics["amplifier_in_fit"]`` names the model the joint fit's
    current-mode paths contained."""
    from hid.identification.amp_bandwidth import fit_warning, record_bandwidth
    from hid.models.current_amp import describe

    v = prob.values
    ps.diagnostics["amplifier_in_fit"] = describe(v.get("f_ic"), v.get("f_ia"))
    if prob.amp:
        if "f_ia" not in prob.amp:
            ps.set("f_ia", 0.0, status="estimated", note="P loop: the F-test found no "
                   "integrator in the current monitor")
        amp = {**prob.amp_fit.summary(), "in_joint_fit": True, "model":
               ps.diagnostics["amplifier_in_fit"], "f_ic_hz": float(ps["f_ic"]),
               "std_hz": ps["f_ic"].std}
        if "f_ia" in prob.amp:
            amp.update(f_ia_hz=float(ps["f_ia"]), f_ia_std_hz=ps["f_ia"].std)
        amp["verdict"] = (f"current amplifier: {amp['model']}, fitted with the actuator "
                          f"(law by the F-test on {amp['frf']} alone, p = "
                          f"{amp['f_test']['p_value']:.2g})")
        ps.diagnostics["current_amplifier"] = amp
        return
    res = record_bandwidth(ps, frfs) if prob.amp_fit is None else prob.amp_fit
    if prob.amp_fit is not None:
        res.apply(ps)
    note = fit_warning(res, ps)
    if note:
        problems.append(note)
        ps.diagnostics["problems"] = list(problems)


def assemble(prob, sol, cov, s2, post, kn, params_in, g, problems, band, options):
    from hid.version import __version__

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
    record_in_fit(ps, g.frfs, problems, prob)  # the current amplifier (is_c)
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


def add_loo(result: FitResult, prob: Problem, max_nfev: int) -> None:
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
