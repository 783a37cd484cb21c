"""Feedforward gains (continuous and sampled DC), the DC-impedance gain schedule, and
the largest attachable mass.

Gains are in the convention of :mod:`hid.models.control` (coil volts): ``g_r`` and
``g_x`` in V/m for ff_r and ff_x, ``g_F`` in V/N for ff_if. Derivation (DC, s = 0 or
z = 1): with the plant's static gain ``G0 = x/u = Bl / (k_t R)`` the loop
``x = G0 ((Kp + g_r) r - (Kp - g_x) x)`` has x = r exactly when
``g_r = 1/G0 = k_t R / Bl`` (ff_r) or ``g_x = 1/G0`` (ff_x); as multipliers of the
proportional action these are eq 7.7 ``ff_r = 1 + k_t R/(Bl Kp)`` and eq 7.8
``ff_x = k_t R/(Bl Kp)``. For ff_if the static force-to-displacement ratio of the plant
is ``(x/F)/(x/u) = R / Bl``, the gain that cancels the measured force (eq 6.1). A
zero-order hold and Tustin's map both keep the DC gain (z = 1 <-> s = 0), which
:func:`discrete_dc_gains` confirms numerically from the sampled plant.

Gain schedule (FF_r, eq 7.13): the DC impedance ``Bl Kp / R + k`` (eq 4.3 at s = 0) stays
constant as the stiffness changes from k1 to k when ``Kp = Kp1 - (R/Bl)(k - k1)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.design.gain_limits import kp_limits, largest_mass
from hid.models.coil import coil_impedance
from hid.models.control import feedforward_stiffness, volts_per_newton
from hid.models.digital import discrete_plant
from hid.models.electromagnetic import EMActuator
from hid.models.loop import feedforward_gains, plant_state_space
from hid.models.sampling import discretise
from hid.models.specimens import Specimen, spring

__all__ = ["ff_gains", "ff_ratios", "discrete_dc_gains", "GainSchedule", "gain_schedule",
           "largest_mass"]


def ff_gains(act: EMActuator, K: float, error_factor: float = 1.0) -> dict[str, float]:
    """Continuous feedforward gains per scheme (V/m for ff_r, ff_x; V/N for ff_if)."""
    out = {"none": 0.0}
    for scheme, attr in (("ff_r", "g_r"), ("ff_x", "g_x"), ("ff_if", "g_F")):
        out[scheme] = getattr(feedforward_gains(act, scheme, spring(K), error_factor), attr)
    return out


def ff_ratios(act: EMActuator, K: float, kp: float) -> dict[str, float]:
    """Eq 7.7 and 7.8 as dimensionless multipliers of the proportional action."""
    q = feedforward_gains(act, "ff_x", spring(K)).g_x / kp
    return {"ff_r": 1.0 + q, "ff_x": q}


def discrete_dc_gains(act: EMActuator, K: float, h: float, method: str = "zoh") -> dict:
    """Feedforward gains from the sampled plant's DC (z = 1); equal to the continuous.

    ff_r, ff_x: ``1 / (x/u)(z=1)`` of actuator + spring. ff_if: ``-(x/F)/(x/u)`` of the
    free actuator sampled with both inputs (u held, F held), the force cancellation gain.
    """
    dp = discrete_plant(act, spring(K), h, method)
    n = dp.Phi.shape[0]
    x_per_u = float((dp.Cd[0] @ np.linalg.solve(np.eye(n) - dp.Phi, dp.Gamma)).item()
                    + dp.Dd[0, 0])
    A, b, C = _voltage_and_force_inputs(act)
    if act.k > 0:
        phi, gam, cd, dd = discretise(A, b, C[:1], np.zeros((1, 2)), h, method)
        st = cd @ np.linalg.solve(np.eye(n) - phi, gam) + dd
        g_f = float(-st[0, 1] / st[0, 0])
    else:  # no static equilibrium without a centring spring: use the s-domain ratio
        g_f = feedforward_gains(act, "ff_if").g_F
    return {"ff_r": 1.0 / x_per_u, "ff_x": 1.0 / x_per_u, "ff_if": g_f}


def _voltage_and_force_inputs(act: EMActuator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the free actuator with inputs [coil voltage, interface force] and
    outputs [x, x', x'', i]: states [x, x', i] and, with a lossy coil, its branch states
    (:func:`hid.models.loop.plant_state_space`)."""
    ss = plant_state_space(act)
    if coil_impedance(act).plain:
        A, B, C, _ = act.state_space("voltage")      # inputs [stimulus, F], states [x, x', i]
        return A, np.column_stack([ss.B[:, 0], B[:, 1]]), C
    n = ss.A.shape[0]
    b_f = np.zeros(n)
    b_f[1] = -1.0 / act.m
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    return ss.A, np.column_stack([ss.B[:, 0], b_f]), C


@dataclass(frozen=True)
class GainSchedule:
    """Kp and ff_r gain along a nonlinear stiffness, keeping the DC impedance constant."""

    x: np.ndarray               # m, actuator displacement
    stiffness: np.ndarray       # N/m, K_sub(x)
    kp: np.ndarray              # V/m, eq 7.13
    ff_r: np.ndarray            # V/m, coil volts per metre of reference (g_r)
    dc_impedance: np.ndarray    # N/m, Bl Kp / R + k_total
    stable: np.ndarray          # Kp inside (0, Kp_max(k)) of FF_r
    kp_max: np.ndarray


def gain_schedule(act: EMActuator, k1: float, kp1: float, x: np.ndarray,
                  alpha: float = 2.0 / 0.0254) -> GainSchedule:
    """Eq 7.13 for ``K_sub = k1 (1 + alpha |x|)`` (default alpha: 2 per inch, as in the
    thesis's brass bar where x was in inches)."""
    x = np.asarray(x, dtype=float)
    k = k1 * (1 + alpha * np.abs(x))
    v_per_n = volts_per_newton(act.R, act.Bl)
    kp = kp1 - v_per_n * (k - k1)
    ff_r = v_per_n * feedforward_stiffness(act, Specimen(K=k))  # g_r of feedforward_gains
    imp = kp / v_per_n + act.k + k
    kp_max = kp_limits(act, "ff_r", k).kp_max
    return GainSchedule(x, k, kp, ff_r, imp, (kp > 0) & (kp < kp_max), kp_max)


def mass_limit_curve(act: EMActuator, kp: np.ndarray, K: float = 0.0,
                     C: float = 0.0) -> np.ndarray:
    """Largest attachable mass under ff_if versus Kp (section 6.8)."""
    return np.array([largest_mass(act, float(g), K, C) for g in np.atleast_1d(kp)])
