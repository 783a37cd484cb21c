"""Thiele–Small parameters of a fitted electromagnetic transducer, with uncertainties.

What a loudspeaker engineer reads from REW or a Klippel LPM, from the physical
parameters of :mod:`hid.models.electromagnetic` (the physics stays there):

- Re = R (DC resistance), Le = Im Z_e(j 2 pi 1 kHz) / (2 pi 1 kHz) (the 1 kHz value of
  whatever coil model was fitted), Bl, Mms = m;
- Cms = Re(1 / k(w_s)) and f_s = 1 / (2 pi sqrt(Mms Cms)) (with creep, the fixed point);
- Rms = c_m + K_d (the mechanical resistance a voltage drive sees);
- Q_ms = w_s Mms / Rms, Q_es = w_s Mms Re / Bl^2, Q_ts = Q_ms Q_es / (Q_ms + Q_es);
- Vas = rho c^2 Sd^2 Cms with the cone area Sd when given.

Standard errors come from the covariance of the fitted log-parameters through central
differences of each quantity (first order). A quantity that needs the moving mass on its
own (Bl, Mms, Cms, Vas) is given only when the data determine it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hid.errors import Advice, Fix
from hid.identification.problem import Problem, em_actuator

#: air density (kg/m^3) and speed of sound (m/s) at 20 degC, 101.325 kPa (for Vas)
RHO_AIR, C_AIR = 1.204, 343.2
#: Le is reported at this frequency (Hz)
LE_FREQ = 1000.0
#: log-parameter step of the central differences
STEP = 1e-6

UNITS = {"fs": "Hz", "Qms": "1", "Qes": "1", "Qts": "1", "Re": "ohm", "Le": "H",
         "Bl": "T m", "Mms": "kg", "Cms": "m/N", "Rms": "kg/s", "Vas": "m^3"}
NEED_MASS = ("Bl", "Mms", "Cms", "Vas")


def resonance(values: dict[str, float]) -> tuple[float, float]:
    """(f_s, Cms): the fixed point of f_s = 1/(2 pi sqrt(m Cms(f_s)))."""
    act = em_actuator(values)
    f = np.sqrt(values["k"] / values["m"]) / (2 * np.pi)
    cms = 1.0 / values["k"]
    for _ in range(30):
        cms = float(np.real(1.0 / act.stiffness(np.array([f]))[0]))
        f_new = 1.0 / (2 * np.pi * np.sqrt(values["m"] * cms))
        if abs(f_new - f) < 1e-12 * f:
            break
        f = f_new
    return float(f), cms


def quantities(values: dict[str, float], sd: float | None = None) -> dict[str, float]:
    """Every Thiele–Small quantity of a value set (SI)."""
    fs, cms = resonance(values)
    ws = 2 * np.pi * fs
    m, bl, re = values["m"], values["Bl"], values["R"]
    rms = values["c_m"] + values["K_d"]
    ze = em_actuator(values).coil_impedance(np.array([LE_FREQ]))[0]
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
        out[name] = {"value": float(value), "std": std, "unit": UNITS[name]}
    if not mass_known:
        notes.append("Bl, Mms, Cms and Vas need the moving mass: add an impedance run with a "
                     "known added mass, or a cone velocity measurement")
    if sd is None:
        notes.append(Advice("Vas needs the cone area Sd (", Fix("sd", "AREA", text="give"),
                            " in m^2)"))
    if prob.creep:
        notes.append("Cms is the real compliance at f_s (LOG creep model)")
    out["notes"] = notes
    return out
