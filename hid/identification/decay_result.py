"""A fit of free decays alone, without a known moving mass: what the decays determine.

A current-off decay measures the poles ``-a +- j w_d`` of ``m s^2 + c_m s + k``, hence
``f_d``, ``f_n``, ``zeta``, ``k/m = w_n^2`` and ``c_m/m = 2a`` -- never ``m``, ``c_m`` or
``k`` on their own. :func:`decay_only` reports those five with their standard errors and
marks ``m``, ``c_m`` and ``k`` unidentifiable, naming the measurement that pins them: the
moving mass (``known={'m': ...}``) or a second decay with a known added mass.
"""

from __future__ import annotations

import datetime as _dt
from typing import Any

from hid.errors import Advice, Fix
from hid.identification.fit_types import Combination, Convergence, FitMethod
from hid.identification.identifiability import Identifiability
from hid.models.params import ParameterSet, parameter_table, thesis_parameters

#: what pins m (and with it c_m and k) when only decays are given
PIN = Advice("give the moving mass (", Fix("known", "{'m': 2.275}", "m=2.275", ""),
             ", or weigh it) or a second decay with a known added mass (",
             Fix("added_mass", "{FILE: MASS}", "FILE=MASS", ""), ")")
MECH = ("m", "c_m", "k")
#: display names of what a decay determines
LABEL = {"f_d": "f_d", "f_n": "f_n", "zeta": "zeta", "k_over_m": "k/m", "c_over_m": "c_m/m"}


def determined_rows(det: dict[str, dict[str, float]]) -> list[tuple[str, float, float, str]]:
    """(label, value, std, unit) rows of :meth:`DecayAnalysis.determined`."""
    return [(LABEL[n], v["value"], v["std"], v["unit"]) for n, v in det.items()]


def decay_only(g, kn: dict[str, float], params_in: ParameterSet | None, actuator: str,
               problems: list[str], band, result_cls, mapping=None) -> Any:
    """A FitResult for decays without a mass: the determined ratios, m/c_m/k unidentifiable."""
    from hid.version import __version__

    det = g.decays.determined(0.0) or next(
        (g.decays.determined(d.added_mass) for d in g.decays.decays if d.reliable), {})
    ps = ParameterSet(actuator)
    base = {n: v for n, v in thesis_parameters().values().items()}
    names = [n for n in parameter_table(actuator) if n in base]
    unmeasured = [n for n in names if n not in MECH and n not in kn]
    for n in names:
        if n in kn:
            ps.set(n, kn[n], status="known")
            continue
        value = params_in[n] if params_in is not None and n in params_in else base[n]
        why = ("a decay fixes only k/m and c_m/m; " + PIN if n in MECH else
               "no supplied measurement depends on it")
        ps.set(n, value, status="unidentifiable",
               note=why + "; the value is a placeholder, not an estimate")
    combos = [{"name": LABEL[n], "value": v["value"], "std": v["std"], "unit": v["unit"],
               "spread": v["spread"], "n": v["n"]} for n, v in det.items()]
    text = (f"the decays determine {', '.join(LABEL[n] for n in det)} but not m, c_m or k; "
            + PIN)
    ident = Identifiability(names, 0, [], [], [n for n in MECH if n not in kn], unmeasured,
                            [], combos, [PIN], [text])
    ps.identifiability = ident.summary()
    ps.diagnostics = {"decays": g.decays.summary(), "determined": det,
                      "problems": list(problems), "combinations": combos}
    ps.sensors.update(dict(g.sensors))
    ps.provenance = {"inputs": [i.to_dict() for i in g.inputs], "hid_version": __version__,
                     "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
                     "options": {k: v for k, v in (("band", list(band) if band else None),
                                                   ("mapping", mapping)) if v},
                     "method": "free-decay fit only (no mass)"}
    method = FitMethod(
        estimator="damped-sinusoid least squares per decay (no mass: ratios only)")
    conv = Convergence(success=True, message="decays only; m not determined", nfev=0,
                       dof=0, reduced_chi2=float("nan"))
    return result_cls(list(g.inputs), method, conv, ps, [], g.decays, g.estimates, ident,
                      problems, [Combination.from_dict(c) for c in combos], g.frfs)
