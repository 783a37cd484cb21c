"""Structural identifiability: which parameters the supplied measurements determine.

The responses of every supplied path (relative: d log H / d log p, so each FRF counts
by shape, not by units) and the decay results are differentiated with respect to the
log-parameters at the estimate. A direction in the null space of that Jacobian changes
no prediction: the parameters with a component along it cannot be separated by these
data. Singular values below :data:`RANK_TOL` times the largest count as zero.

Examples (verified in the tests): current-mode displacement/stimulus alone determines
only ``Bl*G_c/m``, ``c_m/m`` and ``k/m``; an impedance curve alone determines R, L,
``Bl^2/m``, ``(c_m+K_d)/m`` and ``k/m`` but cannot separate Bl from m; an added-mass
impedance run, or a displacement recording, pins them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hid.data.recording import FRF
from hid.errors import Advice, Fix
from hid.identification.joint_fit import jacobian
from hid.identification.problem import DecayItem, FRFItem, Problem, predict_path

#: relative singular value below which a direction is structurally unobservable
#: (central differences are accurate to ~1e-10; genuine sensitivities are >= 1e-6)
RANK_TOL = 1e-7
#: a parameter with more than this weight in a null direction is not identifiable
NULL_TOL = 1e-3

#: lines per FRF used for the structural Jacobian (structure does not need every line)
STRUCT_LINES = 60

Grad = Callable[[dict[str, float]], dict[str, float]]


def _mono(**exps: float) -> Grad:
    return lambda v: dict(exps)


def _c_over_m(v: dict[str, float]) -> dict[str, float]:
    c = v["c_m"] + v["K_d"]
    return {"c_m": v["c_m"] / c, "K_d": v["K_d"] / c, "m": -1.0}


#: human-readable combinations: gradient of log(combination) w.r.t. log-parameters
COMBINATIONS: dict[str, Grad] = {
    "Bl*G_c/m": _mono(Bl=1, G_c=1, m=-1), "c_m/m": _mono(c_m=1, m=-1),
    "k/m": _mono(k=1, m=-1), "Bl^2/m": _mono(Bl=2, m=-1), "(c_m+K_d)/m": _c_over_m,
    "Bl*G_c/k": _mono(Bl=1, G_c=1, k=-1), "Bl/m": _mono(Bl=1, m=-1),
    "G_v*Bl/m": _mono(G_v=1, Bl=1, m=-1), "G_v/R": _mono(G_v=1, R=-1),
    "G_v/L": _mono(G_v=1, L=-1), "L/R": _mono(L=1, R=-1), "Bl^2/R": _mono(Bl=2, R=-1),
    "G_v*Bl/(m*L)": _mono(G_v=1, Bl=1, m=-1, L=-1), "R/L": _mono(R=1, L=-1),
    "K_act/omega_a^2": _mono(K_act=1, omega_a=-2), "c/m": _mono(c=1, m=-1),
    "Bl/c": _mono(Bl=1, c=-1), "Bl^2/c": _mono(Bl=2, c=-1),
}


@dataclass
class Identifiability:
    """Verdicts on the parameters of one fit."""

    names: list[str]
    rank: int
    singular_values: list[float]
    identifiable: list[str]
    unidentifiable: list[str]          # in a null direction (cannot be separated)
    unmeasured: list[str]              # no supplied measurement depends on them at all
    null_space: list[dict[str, float]]
    combinations: list[dict[str, Any]] = field(default_factory=list)
    suggestions: list[dict[str, Any]] = field(default_factory=list)
    explanations: list[str] = field(default_factory=list)
    rank_tol: float = RANK_TOL

    def status(self, name: str) -> str:
        return "estimated" if name in self.identifiable else "unidentifiable"

    def summary(self) -> dict[str, Any]:
        return {"rank": self.rank, "n_parameters": len(self.names), "rank_tol": self.rank_tol,
                "identifiable": list(self.identifiable),
                "unidentifiable": list(self.unidentifiable),
                "unmeasured": list(self.unmeasured), "null_space": self.null_space,
                "combinations": self.combinations, "suggestions": self.suggestions,
                "explanations": list(self.explanations)}


def structural_problem(prob: Problem, names: list[str]) -> Problem:
    """The problem with relative weights (sigma = |H_model| sqrt(n)) and free = names."""
    items = []
    for it in prob.items:
        if len(it.frf.freq_hz) > STRUCT_LINES:
            keep = np.unique(np.linspace(0, len(it.frf.freq_hz) - 1, STRUCT_LINES).astype(int))
            f = it.frf
            it = replace(it, frf=FRF(f.freq_hz[keep], f.response[keep], f.input, f.output,
                                     f.mode), sigma=it.sigma[keep])
        hp = prob.predict(prob.values, it)
        sig = np.abs(hp) * np.sqrt(len(hp)) + 1e-300
        items.append(replace(it, frf=replace(it.frf, response=hp), sigma=sig, scale=1.0))
    decays = []
    for d in prob.decays:
        a, wd = prob.predict_decay(prob.values, d)
        decays.append(replace(d, a=a, wd=wd, std_a=abs(a) or 1.0, std_wd=abs(wd) or 1.0))
    return Problem(prob.actuator, items, decays, dict(prob.values), list(names),
                   prob.coil, prob.creep)


def structural_jacobian(prob: Problem, names: list[str]) -> np.ndarray:
    sp = structural_problem(prob, names)
    return jacobian(sp, sp.theta(), log=False)


def _null(jac: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    if jac.shape[1] == 0:
        return np.zeros(0), np.zeros((0, 0)), 0
    if jac.shape[0] < jac.shape[1]:
        jac = np.vstack([jac, np.zeros((jac.shape[1] - jac.shape[0], jac.shape[1]))])
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    sv_full = np.zeros(jac.shape[1])
    sv_full[:len(sv)] = sv
    rank = int(np.sum(sv_full > RANK_TOL * max(sv_full.max(), 1e-300)))
    return sv_full, vt[rank:].T, rank


def analyse(prob: Problem, names: list[str], suggest: bool = True) -> Identifiability:
    """Rank and null space of the structural Jacobian over ``names`` at ``prob.values``."""
    jac = structural_jacobian(prob, names)
    col = np.linalg.norm(jac, axis=0) if jac.size else np.zeros(len(names))
    top = col.max() if len(col) else 0.0
    unmeasured = [n for n, c in zip(names, col, strict=True) if not c > RANK_TOL * top]
    measured = [n for n in names if n not in unmeasured]
    sub = jac[:, [names.index(n) for n in measured]]
    sv, null, rank = _null(sub)
    weight = np.linalg.norm(null, axis=1) if null.size else np.zeros(len(measured))
    unident = [n for n, w in zip(measured, weight, strict=True) if w > NULL_TOL]
    ident = [n for n in measured if n not in unident]
    ns = [{n: float(round(c, 6)) for n, c in zip(measured, null[:, j], strict=True)
           if abs(c) > NULL_TOL} for j in range(null.shape[1])]
    out = Identifiability(list(names), rank, [float(s) for s in sv], ident, unident,
                          unmeasured, ns)
    out.combinations = determined_combinations(prob.values, measured, null, unident)
    if suggest and (unident or unmeasured) and prob.actuator == "electromagnetic":
        out.suggestions = suggest_measurements(prob, names, unident + unmeasured)
    out.explanations = explain(out)
    return out


def combination_gradient(name: str, values: dict[str, float], names: list[str]) -> np.ndarray:
    """Gradient of log(combination) over ``names`` (log-parameters)."""
    g = COMBINATIONS[name](values)
    return np.array([g.get(n, 0.0) for n in names])


def combination_value(name: str, values: dict[str, float]) -> float:
    """The value of the combination ``name`` (a key of :data:`COMBINATIONS`)."""
    if name == "(c_m+K_d)/m":
        return (values["c_m"] + values["K_d"]) / values["m"]
    exps = COMBINATIONS[name](values)  # a monomial: its log-gradient is its exponents
    return float(np.prod([values[n] ** e for n, e in exps.items()]))


def determined_combinations(values: dict[str, float], measured: list[str], null: np.ndarray,
                            unident: list[str]) -> list[dict[str, Any]]:
    """Catalogue combinations that involve an unidentifiable parameter yet are determined."""
    out = []
    for name, fn in COMBINATIONS.items():
        try:
            g = fn(values)
        except KeyError:
            continue
        if not g or not set(g) <= set(measured) or not set(g) & set(unident):
            continue
        vec = np.array([g.get(n, 0.0) for n in measured])
        if null.size == 0 or np.linalg.norm(null.T @ vec) <= NULL_TOL * np.linalg.norm(vec):
            out.append({"name": name, "parameters": sorted(g)})
    return out


def _grid(prob: Problem) -> np.ndarray:
    if prob.items:
        lo = min(it.frf.freq_hz.min() for it in prob.items)
        hi = max(it.frf.freq_hz.max() for it in prob.items)
    else:
        lo, hi = 0.3, 50.0
    return np.geomspace(lo, hi, 40)


def _with_item(prob: Problem, names: list[str], path: str, added_mass: float = 0.0):
    f = _grid(prob)
    values = dict(prob.values)
    h = predict_path(prob.actuator, values, path, f, added_mass)
    roles = {"x": "displacement", "v": "velocity", "i": "current", "s": "stimulus",
             "u": "voltage"}
    mode = {"c": "current", "v": "voltage"}[path[3]]
    frf = FRF(f, h, roles[path[1]], roles[path[0]], mode)
    item = FRFItem(frf, np.abs(h), "relative", added_mass)
    new = list(names)
    if item.delay_name and item.delay_name not in new:
        new.append(item.delay_name)
        values.setdefault(item.delay_name, 1e-3)
    return Problem(prob.actuator, prob.items + [item], prob.decays, values, new,
                   prob.coil, prob.creep), new


def _candidates(prob: Problem, names: list[str]):
    m = prob.values["m"]
    yield "a known R (ohmmeter)", prob, [n for n in names if n != "R"]
    yield "a known moving mass m (weigh it)", prob, [n for n in names if n != "m"]
    for path, label in (("ui_v", "an impedance curve (ui_v)"),
                        ("is_v", "a voltage-mode current recording (is_v)"),
                        ("xs_v", "a voltage-mode displacement recording (xs_v)"),
                        ("xi_v", "a voltage-mode displacement/current FRF (xi_v)"),
                        ("vi_v", "a cone velocity per current measurement (laser, vi_v)"),
                        ("xs_c", "a current-mode displacement recording (xs_c)"),
                        ("is_c", "a current-mode current-monitor recording (is_c)")):
        p2, n2 = _with_item(prob, names, path)
        yield label, p2, n2
    p2, n2 = _with_item(prob, names, "ui_v", 0.25 * m)
    yield Advice("an impedance run with a known added mass (", Fix("added_mass", text=""),
                 ")"), p2, n2
    a, wd = prob.predict_decay(prob.values, DecayItem(0, 0, 1, 1))
    d = DecayItem(a, wd, abs(a), abs(wd))
    yield "a CURRENT OFF decay", replace(prob, decays=prob.decays + [d]), names


def suggest_measurements(prob: Problem, names: list[str], missing: list[str]) -> list[dict]:
    """Which extra measurement (or known value) would pin which missing parameters."""
    out = []
    for label, p2, n2 in _candidates(prob, names):
        res = analyse(p2, n2, suggest=False)
        pins = [n for n in missing if n in res.identifiable]
        if pins:
            out.append({"measurement": label, "pins": pins})
    out.sort(key=lambda d: -len(d["pins"]))
    return out


def explain(res: Identifiability) -> list[str]:
    """Plain-language verdicts."""
    out = []
    if res.unmeasured:
        out.append(f"no supplied measurement depends on {', '.join(res.unmeasured)}; "
                   "they are not estimated")
    if res.unidentifiable:
        combos = [c["name"] for c in res.combinations]
        out.append(f"the data cannot separate {', '.join(res.unidentifiable)}"
                   + (f"; they determine only {', '.join(combos)}" if combos else ""))
    for s in res.suggestions[:4]:
        out.append(s["measurement"] + f" would pin {', '.join(s['pins'])}")
    if not out:
        out.append("every fitted parameter is determined by the data")
    return out


#: which parameter of a null direction to hold fixed first: the overall scale (mass),
#: then the gains; a damping or stiffness is the last choice, so that a parameter the
#: data push towards zero still shows up (stuck at its bound) instead of hiding
FIX_PREFERENCE = ("m", "Bl", "G_c", "G_v", "L", "R", "L2", "R2", "K_s", "K_e", "creep", "k",
                  "c", "c_m", "K_d",
                  "K_act", "omega_a", "p", "zeta_a")


def choose_free(res: Identifiability, prob: Problem) -> list[str]:
    """An independent subset of the measured parameters to fit.

    Parameters of null directions are fixed in :data:`FIX_PREFERENCE` order while the
    rank stays the same. The fixed ones stay at their start values; they are reported as
    unidentifiable whatever value they hold.
    """
    measured = res.identifiable + res.unidentifiable
    names = [n for n in res.names if n in measured]
    if not res.unidentifiable:
        return names
    jac = structural_jacobian(prob, names)
    keep = list(range(len(names)))

    def rank(cols):
        sv = np.linalg.svd(jac[:, cols], compute_uv=False)
        return int(np.sum(sv > RANK_TOL * sv.max())) if len(sv) else 0

    order = sorted(res.unidentifiable, key=lambda n: FIX_PREFERENCE.index(n)
                   if n in FIX_PREFERENCE else len(FIX_PREFERENCE))
    for name in order:
        if len(keep) <= res.rank:
            break
        trial = [c for c in keep if names[c] != name]
        if rank(trial) == rank(keep):
            keep = trial
    return [names[c] for c in keep]
