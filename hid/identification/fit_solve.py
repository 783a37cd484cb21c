"""One model's joint fit and its checks: the free parameters (c for c_m + K_d
when the data cannot split them), the multi-start least squares with re-estimated
weights, and the identifiability and singularity checks with what to measure instead.
"""

from __future__ import annotations

import numpy as np

from hid.errors import (
    Advice,
    ConvergenceError,
    Fix,
    IdentifiabilityError,
    SchemaError,
    joined,
)
from hid.identification.coil_models import COILS, wants_selection
from hid.identification.identifiability import (
    Identifiability,
    analyse,
    choose_free,
)
from hid.identification.joint_fit import Solution, residuals, solve
from hid.identification.problem import (
    DAMPING,
    DecayItem,
    FRFItem,
    Problem,
    is_delay,
    total_damping,
)

#: the weighted Jacobian at the optimum is singular if its condition number exceeds this
SINGULAR_COND = 1e12


#: perturbation (log-normal sigma) of the extra starting points
START_SPREAD = 0.3


def start_points(prob: Problem, n: int) -> list[np.ndarray]:
    t0 = prob.theta()
    rng = np.random.default_rng(0)
    out = [t0]
    phys = np.array([not is_delay(name) for name in prob.free])
    for _ in range(max(n - 1, 0)):
        out.append(t0 + phys * rng.normal(0.0, START_SPREAD, len(t0)))
    return out


def with_band(e: ConvergenceError, items: list[FRFItem], band) -> ConvergenceError:
    """A failed wide-band transducer fit, with the band around the resonance to fit."""
    from hid.identification.ts_classic import suggested_band

    b = suggested_band(items) if band is None and wants_selection(items) else None
    if b is None:
        return e
    return ConvergenceError(*e._pieces(), "; the resonance the classical reading finds suggests "
                            "fitting the band around it first: ",
                            Fix("band", f"({b[0]:g}, {b[1]:g})", f"{b[0]:g}:{b[1]:g}", ""),
                            fixes=e.fixes)


def refit(sub: Problem, max_nfev: int) -> dict[str, float]:
    """The values of ``sub`` refitted from its own values (one start, no selection)."""
    return sub.with_theta(solve(sub, [sub.theta()], max_nfev, multistart=False).theta)


def coil_option(coil: str, extended_coil: bool, argument: str = "coil") -> str:
    """The coil model fitted (``extended_coil`` is L2R2), or a SchemaError naming
    ``argument``."""
    if extended_coil and coil in ("auto", "L2R2"):
        return "L2R2"
    if coil not in ("auto",) + COILS:
        raise SchemaError(Fix(argument, f"'{coil}'", text=""),
                          f": use auto, {', '.join(COILS)}")
    return coil


def damping_names(names: list[str], items: list[FRFItem], decays: list[DecayItem],
                   kn: dict[str, float]) -> list[str]:
    """Replace c_m and K_d by their sum c when no measurement can split them."""
    split = decays or any(it.path[3] == "c" for it in items) or "c_m" in kn or "K_d" in kn
    if split or "c_m" not in names or "K_d" not in names:
        return names
    out = [n for n in names if n not in ("c_m", "K_d")]
    out.insert(names.index("c_m"), DAMPING)
    return out


def fit_model(prob: Problem, kn: dict[str, float], strict: bool, n_starts: int,
               max_nfev: int) -> tuple[Solution, list[str]]:
    """Identifiability, free parameters and the joint fit of one model."""
    names = [n for n in prob.all_names() if n not in kn]
    names = damping_names(names, prob.items, prob.decays, kn)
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
    sol = solve(prob, start_points(prob, n_starts), max_nfev)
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


def explain_damping(post: Identifiability, prob: Problem) -> None:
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


def check_mass_for_vas(post: Identifiability, prob: Problem, kn: dict[str, float],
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
