"""Kp limits of the sampled loop (controller step h; ZOH or Tustin; 0/1 step of delay).

The characteristic polynomial ``p0(z) + Kp p1(z)`` of :func:`hid.models.digital.
discrete_char_poly` is mapped to the w-plane with ``z = (1 + w)/(1 - w)`` (the Jury test
in Routh form: |z| < 1 <=> Re w < 0) and the stable Kp intervals follow from
:func:`hid.design.routh.stable_gain_intervals`. ``kp_limits_bisect`` finds the same
limit by bisection on the largest |z| of the closed-loop transition matrix (used to
cross-check).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.design.routh import stable_gain_intervals
from hid.models.digital import (
    BISECT_RTOL,
    bisect_gain_limit,
    discrete_char_poly,
    discrete_closed_loop_matrix,
    discrete_plant,
)
from hid.models.electromagnetic import EMActuator
from hid.models.specimens import Specimen, spring

__all__ = ["BISECT_RTOL", "bilinear_w", "DiscreteLimits", "discrete_kp_limits",
           "discrete_kp_max_array", "sampled_loop_radius", "kp_max_bisect",
           "kp_max_bisect_batch"]


def bilinear_w(p: np.ndarray) -> np.ndarray:
    """Coefficients in w of ``(1 - w)^n p((1 + w)/(1 - w))``."""
    p = np.asarray(p, dtype=float)
    n = len(p) - 1
    out = np.zeros(n + 1)
    for i, a in enumerate(p):  # a z^(n - i) -> a (1 + w)^(n - i) (1 - w)^i
        term = np.array([1.0])
        for _ in range(n - i):
            term = np.polymul(term, [1.0, 1.0])
        for _ in range(i):
            term = np.polymul(term, [-1.0, 1.0])
        out = np.polyadd(out, a * term)
    return np.asarray(out, dtype=float)


@dataclass(frozen=True)
class DiscreteLimits:
    kp_min: float
    kp_max: float
    h: float
    method: str
    delay_steps: int


def discrete_kp_limits(act: EMActuator, scheme: str, spec: Specimen | None, h: float,
                       method: str = "zoh", delay_steps: int = 0,
                       error_factor: float = 1.0) -> DiscreteLimits:
    """Stable Kp range of the sampled loop (the interval nearest Kp = 0 from above)."""
    dp = discrete_plant(act, spec, h, method)
    p0, p1 = discrete_char_poly(dp, act, scheme, spec, error_factor, delay_steps)
    n = max(len(p0), len(p1))
    p0 = np.r_[np.zeros(n - len(p0)), p0]
    p1 = np.r_[np.zeros(n - len(p1)), p1]
    iv = stable_gain_intervals(bilinear_w(p0), bilinear_w(p1), 0.0)
    if not iv:
        return DiscreteLimits(float("nan"), float("nan"), h, method, delay_steps)
    lo, hi = iv[0]
    return DiscreteLimits(lo if lo > 0 else float("nan"), hi, h, method, delay_steps)


def discrete_kp_max_array(act: EMActuator, scheme: str, K: np.ndarray, h: float,
                          method: str = "zoh", delay_steps: int = 0,
                          error_factor: float = 1.0) -> np.ndarray:
    """Discrete Kp_max for each specimen stiffness in ``K`` (loop over values)."""
    return np.array([discrete_kp_limits(act, scheme, spring(k), h, method, delay_steps,
                                        error_factor).kp_max for k in np.atleast_1d(K)])


def sampled_loop_radius(act: EMActuator, kp: float, scheme: str, spec: Specimen | None,
                        h: float, method: str = "zoh", delay_steps: int = 0,
                        error_factor: float = 1.0) -> float:
    """max |z| of the sampled actuator loop at ``kp`` (the spectral radius of its matrix)."""
    dp = discrete_plant(act, spec, h, method)
    a = discrete_closed_loop_matrix(dp, act, kp, scheme, spec, error_factor, delay_steps)
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def kp_max_bisect(act: EMActuator, scheme: str, spec: Specimen | None, h: float,
                  lo: float, hi: float, method: str = "zoh", delay_steps: int = 0,
                  error_factor: float = 1.0) -> float:
    """Bisection on max |z| = 1 between a stable ``lo`` and an unstable ``hi``."""
    def stable(kp):
        return sampled_loop_radius(act, float(kp), scheme, spec, h, method, delay_steps,
                                   error_factor) < 1

    lo, hi = bisect_gain_limit(stable, lo, hi, BISECT_RTOL)
    return float(0.5 * (lo + hi))


def kp_max_bisect_batch(act: EMActuator, scheme: str, K: np.ndarray, h: float,
                        delay_steps: int = 0, rtol: float = 1e-9) -> np.ndarray:
    """Vectorised ZOH Kp_max for many stiffnesses: bisection on max |z| = 1, all values at
    once (batched matrix exponential and eigenvalues).

    Brackets: a gain 1e-3 x the continuous limit (stable) and twice it (checked
    unstable); values whose bracket fails are NaN. Equals :func:`discrete_kp_limits`
    (Jury) where the stable interval starts at 0.
    """
    from hid.design.gain_limits import kp_limits
    from hid.models.digital import closed_loop_batch, displacement_feedback, zoh_plant_batch

    K = np.atleast_1d(np.asarray(K, dtype=float))
    kc = kp_limits(act, scheme, K).kp_max
    lo, hi = 1e-3 * kc, 2.0 * kc
    phi, gam = zoh_plant_batch(act, K, h)
    g = displacement_feedback(act, scheme, K)

    def rho(kp):
        mats = closed_loop_batch(phi, gam, g - kp, delay_steps)
        return np.max(np.abs(np.linalg.eigvals(mats)), axis=-1)

    ok = (rho(lo) < 1) & (rho(hi) >= 1)
    lo, hi = bisect_gain_limit(lambda kp: rho(kp) < 1, lo, hi, rtol)
    return np.where(ok, 0.5 * (lo + hi), np.nan)
