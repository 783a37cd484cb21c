"""Thiele–Small parameters of a fitted electromagnetic transducer, with uncertainties.

The standard small-signal definitions (Small 1972; IEC 60268-5; AES2), computed from
whatever coil and suspension model the fit selected (the physics stays in
:mod:`hid.models.electromagnetic`). With the mechanical impedance
``Z_m(w) = j w Mms + c + k(w) / (j w)`` (``c = c_m + K_d``, ``k(w)`` complex under creep):

- f_s where the mechanical reactance vanishes, ``Im Z_m = 0``: ``w_s^2 Mms = Re k(w_s)``;
- Rms = ``Re Z_m(w_s) = c_m + K_d + Im k(w_s) / w_s``: the TOTAL mechanical loss at
  resonance, the creep's loss included;
- Cms = ``1 / Re k(w_s) = 1 / (w_s^2 Mms)``; Mms = m; Bl;
- Re = ``Z_e(0)``: the coil's DC limit, however the coil is modelled;
- Q_ms = w_s Mms / Rms, Q_es = w_s Mms Re / Bl^2, Q_ts = Q_ms Q_es / (Q_ms + Q_es);
- Le = Im Z_e(j 2 pi 1 kHz) / (2 pi 1 kHz) (the 1 kHz value of the fitted coil);
- Vas = rho c^2 Sd^2 Cms with the cone area Sd when given.

Standard errors come from the covariance of the fitted log-parameters through central
differences of each quantity (first order). A quantity that needs the moving mass on its
own (Bl, Mms, Cms, Rms, Vas) is given only when the data determine it. Each entry carries
its definition (:data:`DEFINITIONS`); the table also carries the classical reading of the
same curves (:mod:`hid.identification.ts_classic`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hid.errors import Advice, Fix
from hid.identification.coil_models import Candidate
from hid.identification.problem import Problem, em_actuator
from hid.identification.ts_classic import disagreements, second_opinion

#: air density (kg/m^3) and speed of sound (m/s) at 20 degC, 101.325 kPa (for Vas)
RHO_AIR, C_AIR = 1.204, 343.2
#: Le is reported at this frequency (Hz)
LE_FREQ = 1000.0
#: log-parameter step of the central differences
STEP = 1e-6

UNITS = {"fs": "Hz", "Qms": "1", "Qes": "1", "Qts": "1", "Re": "ohm", "Le": "H",
         "Bl": "T m", "Mms": "kg", "Cms": "m/N", "Rms": "kg/s", "Vas": "m^3"}
#: what each entry is, as the table states it
DEFINITIONS = {
    "fs": "resonance: mechanical reactance zero, w_s^2 Mms = Re k(w_s)",
    "Qms": "w_s Mms / Rms",
    "Qes": "w_s Mms Re / Bl^2",
    "Qts": "Qms Qes / (Qms + Qes)",
    "Re": "coil impedance at DC, Z_e(0) = R for every coil model",
    "Le": "Im Z_e / w of the fitted coil at 1 kHz",
    "Bl": "force factor",
    "Mms": "moving mass (driver diaphragm and air load as measured)",
    "Cms": "1 / Re k(w_s) = 1 / (w_s^2 Mms)",
    "Rms": "total mechanical resistance at f_s: c_m + K_d + Im k(w_s)/w_s (creep loss "
           "included)",
    "Vas": "rho c^2 Sd^2 Cms (air at 20 degC)",
}
#: Rms = w_s Mms / Qms needs the mass as much as Mms does (Qms does not)
NEED_MASS = ("Bl", "Mms", "Cms", "Rms", "Vas")


def resonance(values: dict[str, float]) -> tuple[float, float]:
    """(f_s, Cms): the frequency where ``w^2 m = Re k(w)`` and ``1 / Re k(w_s)``.

    Without creep ``k`` is real and this is ``sqrt(k/m) / 2 pi``; with creep the fixed
    point of ``w = sqrt(Re k(w) / m)`` (a contraction: ``Re k`` changes by a few % per
    decade), refined by a root search if it has not settled.
    """
    act = em_actuator(values)
    m = values["m"]

    def re_k(f: float) -> float:
        return float(np.real(act.stiffness(np.array([f]))[0]))

    f = np.sqrt(values["k"] / m) / (2 * np.pi)
    for _ in range(60):
        f_new = np.sqrt(max(re_k(f), 0.0) / m) / (2 * np.pi)
        if abs(f_new - f) < 1e-13 * f:
            break
        f = f_new
    else:
        from scipy.optimize import brentq

        f = brentq(lambda x: (2 * np.pi * x) ** 2 * m - re_k(x), f / 4, f * 4, xtol=1e-12)
    return float(f), 1.0 / re_k(float(f))


def quantities(values: dict[str, float], sd: float | None = None) -> dict[str, float]:
    """Every Thiele–Small quantity of a value set (SI), by the module's definitions."""
    fs, cms = resonance(values)
    ws = 2 * np.pi * fs
    act = em_actuator(values)
    m, bl = values["m"], values["Bl"]
    re = values["R"]  # Z_e(0): every coil model of hid.models tends to R at DC
    k_s = act.stiffness(np.array([fs]))[0]
    rms = values["c_m"] + values["K_d"] + float(k_s.imag) / ws
    ze = act.coil_impedance(np.array([LE_FREQ]))[0]
    qms, qes = ws * m / rms, ws * m * re / bl ** 2
    out = {"fs": fs, "Qms": qms, "Qes": qes, "Qts": qms * qes / (qms + qes), "Re": re,
           "Le": float(ze.imag) / (2 * np.pi * LE_FREQ), "Bl": bl, "Mms": m, "Cms": cms,
           "Rms": rms}
    if sd:
        out["Vas"] = RHO_AIR * C_AIR ** 2 * sd ** 2 * cms
    return out


def _gradients(prob: Problem, sd: float | None) -> dict[str, np.ndarray]:
    theta = prob.theta()
    grads: dict[str, list[float]] = {}
    for j in range(len(theta)):
        tp, tm = theta.copy(), theta.copy()
        tp[j] += STEP
        tm[j] -= STEP
        qp, qm = quantities(prob.with_theta(tp), sd), quantities(prob.with_theta(tm), sd)
        for n in qp:
            grads.setdefault(n, []).append((qp[n] - qm[n]) / (2 * STEP))
    return {n: np.array(g) for n, g in grads.items()}


def thiele_small(prob: Problem, post, known: dict[str, float], cov: np.ndarray,
                 sd: float | None = None) -> dict[str, Any]:
    """{name: {value, std, unit}} and 'notes' (what is missing and why)."""
    q = quantities(prob.values, sd)
    grads = _gradients(prob, sd) if len(prob.free) else {}
    mass_known = "m" in known or "m" in post.identifiable
    out: dict[str, Any] = {}
    notes = []
    for name, value in q.items():
        if name in NEED_MASS and not mass_known:
            continue
        g = grads.get(name)
        std = float(np.sqrt(max(g @ cov @ g, 0.0))) if g is not None and g.size else None
        out[name] = {"value": float(value), "std": std, "unit": UNITS[name],
                     "definition": DEFINITIONS[name]}
    if not mass_known:
        notes.append("Bl, Mms, Cms, Rms and Vas need the moving mass: add an impedance run "
                     "with a known added mass, or a cone velocity measurement")
    if sd is None:
        notes.append(Advice("Vas needs the cone area Sd (", Fix("sd", "AREA", text="give"),
                            " in m^2)"))
    if prob.creep:
        notes.append("with the LOG creep model the suspension stiffness is complex: Cms is "
                     "1/Re k at f_s and Rms includes its loss Im k(w_s)/w_s")
    out["notes"] = notes
    out["model"] = Candidate(prob.coil, prob.creep).label
    out["classic"] = second_opinion(prob.items, known.get("R"))
    out["disagreements"] = disagreements(out, out["classic"])
    return out
