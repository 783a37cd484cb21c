"""Kp limit of the servo-hydraulic actuator (thesis eq 3.12-3.16), derived with Routh.

Closed loop (eq 3.15): ``s^4 + a3 s^3 + a2 s^2 + a1 s + a0`` with
``a3 = p + 2 z w``, ``a2 = k + 2 p z w + w^2``, ``a1 = k (p + 2 z w) + p w^2``,
``a0 = Kp K_act + 2 z w p k`` (z = zeta_a, w = omega_a; k is the stiffness in the units
of eq 3.13's ``k H_fx``). Routh for a quartic: a3 > 0, ``b = a3 a2 - a1 > 0``,
``a1 b - a3^2 a0 > 0``, a0 > 0. Here ``b = 2 z w (p^2 + 2 p z w + w^2) > 0`` always, so::

    Kp_max = (a1 b / a3^2 - 2 z w p k) / K_act
           = 2 z w^3 p (p^2 + 2 p z w + w^2) / (K_act a3^2) + 2 z w^3 k / (K_act a3)

which is eq 3.16 as printed (checked term by term), and ``Kp_min = max(0, -2 z w p k /
K_act)`` = 0 for k >= 0.
"""

from __future__ import annotations

import numpy as np

from hid.design.gain_limits import GainLimits
from hid.models.hydraulic import HydraulicActuator


def hydraulic_kp_limits(h: HydraulicActuator, k) -> GainLimits:
    """Kp_min (NaN: none needed) and Kp_max of the hydraulic loop, vectorised over k."""
    k = np.asarray(k, dtype=float)
    p, z, w = h.p, h.zeta_a, h.omega_a
    a3 = p + 2 * z * w
    a2 = k + 2 * p * z * w + w ** 2
    a1 = k * a3 + p * w ** 2
    b = a3 * a2 - a1
    kp_max = (a1 * b / a3 ** 2 - 2 * z * w * p * k) / h.K_act
    kp_min = -2 * z * w * p * k / h.K_act
    lower = np.maximum(kp_min, 0.0)
    kp_max = np.where((b > 0) & (a1 > 0) & (kp_max > lower), kp_max, np.nan)
    return GainLimits(np.where(kp_min > 0, kp_min, np.nan), kp_max)


def hydraulic_kp_max_printed(h: HydraulicActuator, k) -> np.ndarray:
    """Eq 3.16 exactly as printed (second form), for comparison."""
    p, z, w = h.p, h.zeta_a, h.omega_a
    a3 = p + 2 * z * w
    k = np.asarray(k, dtype=float)
    return (2 * z * w ** 3 * p * (p ** 2 + 2 * p * z * w + w ** 2) / (h.K_act * a3 ** 2)
            + 2 * z * w ** 3 / (h.K_act * a3) * k)
