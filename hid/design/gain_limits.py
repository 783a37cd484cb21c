"""Continuous-time Kp limits per scheme, closed forms derived with Routh, vectorised.

For a spring (or mass-spring-damper) specimen every scheme's closed loop (see
:mod:`hid.models.control`) has the cubic characteristic polynomial
``a3 s^3 + a2 s^2 + a1 s + a0`` with ``a0 = a00 + Bl Kp``. With
``m_t = m + M``, ``c_t = c + C``, ``k_t = k + K`` (actuator + specimen)::

    scheme   a3      a2              a1                    a00
    none     m_t L   m_t R + c_t L   k_t L + c_t R + Bl^2  k_t R
    ff_r     (same as none: the reference feedforward is outside the loop)
    ff_x     m_t L   m_t R + c_t L   k_t L + c_t R + Bl^2  (1 - E_F) k_t R
    ff_if    m_t L   m R + c_t L     k_t L + c R + Bl^2    k R

Routh for a cubic: all a_i > 0 and ``a2 a1 > a3 a0``, hence (derived, not copied)::

    Kp_max = (a2 a1 / a3 - a00) / Bl          Kp_min = max(0, -a00 / Bl)

For the spring-only case and ``none`` this is
``Kp_max = ((mR + cL)(Bl^2 + cR) + c k_t L^2) / (Bl m L)`` — eq 6.15 (eq 3.22 misprints
``ckL`` for ``ckL^2``); for ff_x with E_F = 1 it is ``(mR + cL)(k_t L + cR + Bl^2) /
(Bl m L)`` (eq 6.7); for ff_x with E_F > 1 ``Kp_min = (E_F - 1) k_t R / Bl`` (eq 6.11,
with k the total stiffness); the ff_if limit is eq 6.19. When ``Kp_max <= Kp_min`` no
gain is stable (returned as NaN).

Gains are the Kp of eq 3.21: coil volts per metre of displacement error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.errors import DesignError
from hid.models.coil import coil_impedance
from hid.models.control import SCHEMES
from hid.models.electromagnetic import EMActuator


@dataclass(frozen=True)
class CubicCoefficients:
    """Arrays a3, a2, a1, a00 (a0 at Kp = 0) of the closed-loop cubic."""

    a3: np.ndarray
    a2: np.ndarray
    a1: np.ndarray
    a00: np.ndarray


def cubic_coefficients(act: EMActuator, scheme: str, K, C=0.0, M=0.0,
                       error_factor=1.0) -> CubicCoefficients:
    """Coefficients of the closed-loop cubic for specimen stiffness K (arrays broadcast)."""
    if scheme not in SCHEMES:
        raise DesignError(f"unknown scheme '{scheme}'; use one of {', '.join(SCHEMES)}")
    K, C, M, E = (np.asarray(v, dtype=float) for v in (K, C, M, error_factor))
    m, c, k, Bl, L, R = act.m, act.c, act.k, act.Bl, act.L, act.R
    mt, ct, kt = m + M, c + C, k + K
    a3 = mt * L
    if scheme == "ff_if":
        a2 = m * R + ct * L
        a1 = kt * L + c * R + Bl ** 2
        a00 = k * R + 0.0 * K
    else:
        a2 = mt * R + ct * L
        a1 = kt * L + ct * R + Bl ** 2
        a00 = (1.0 - E) * kt * R if scheme == "ff_x" else kt * R
    return CubicCoefficients(*np.broadcast_arrays(a3, a2, a1, a00))


@dataclass(frozen=True)
class GainLimits:
    """Kp_min (NaN where none is needed), Kp_max (NaN where no Kp is stable), V/m."""

    kp_min: np.ndarray
    kp_max: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        return np.isfinite(self.kp_max)


def kp_limits(act: EMActuator, scheme: str, K, C=0.0, M=0.0, error_factor=1.0) -> GainLimits:
    """Continuous Kp_min and Kp_max of ``scheme`` for specimen (K, C, M), vectorised.

    The closed forms hold for the plain coil; a lossy coil (its Z_e(s) from
    :func:`hid.models.coil.coil_impedance`) takes :func:`lossy_kp_limits`.
    """
    if not coil_impedance(act).plain:
        return lossy_kp_limits(act, scheme, K, C, M, error_factor)
    co = cubic_coefficients(act, scheme, K, C, M, error_factor)
    with np.errstate(divide="ignore", invalid="ignore"):
        kp_max = (co.a2 * co.a1 / co.a3 - co.a00) / act.Bl
        kp_min = -co.a00 / act.Bl
    positive = (co.a3 > 0) & (co.a2 > 0) & (co.a1 > 0)
    lower = np.maximum(kp_min, 0.0)
    kp_max = np.where(positive & (kp_max > lower), kp_max, np.nan)
    kp_min = np.where(kp_min > 0, kp_min, np.nan)
    return GainLimits(kp_min, kp_max)


def lossy_kp_limits(act: EMActuator, scheme: str, K, C=0.0, M=0.0,
                    error_factor=1.0) -> GainLimits:
    """:func:`kp_limits` for a lossy coil: the lowest stable Kp interval of the loop
    polynomial ``plant + fb0 + Kp fb1`` (:func:`hid.models.loop.loop_polys`, with the
    coil's Z_e) by Routh (:func:`hid.design.routh.stable_gain_intervals`)."""
    from hid.design.routh import stable_gain_intervals
    from hid.models.loop import loop_polys
    from hid.models.specimens import Specimen

    if scheme not in SCHEMES:
        raise DesignError(f"unknown scheme '{scheme}'; use one of {', '.join(SCHEMES)}")
    K, C, M, E = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                       for v in (K, C, M, error_factor)))
    kp_min, kp_max = np.full(K.shape, np.nan), np.full(K.shape, np.nan)
    for idx in np.ndindex(K.shape):
        lp = loop_polys(act, scheme, Specimen(float(K[idx]), float(C[idx]), float(M[idx])),
                        float(E[idx]))
        iv = stable_gain_intervals(lp.char_poly(0.0), lp.fb1, lo=0.0)
        if iv:
            lo, hi = iv[0]
            kp_min[idx] = lo if lo > 0 else np.nan
            kp_max[idx] = hi
    return GainLimits(kp_min, kp_max)


def kp_max_continuous(act: EMActuator, scheme: str, K, error_factor=1.0) -> np.ndarray:
    """Shorthand: Kp_max for a spring of stiffness K."""
    return kp_limits(act, scheme, K, error_factor=error_factor).kp_max


def largest_mass(act: EMActuator, kp: float = 0.0, K: float = 0.0, C: float = 0.0) -> float:
    """Largest specimen mass M keeping the ff_if loop stable at ``kp`` (section 6.8).

    From ``a2 a1 > a3 a0`` with ``a3 = (m + M) L``: ``M < a2 a1 / (L (kR + Bl Kp)) - m``;
    at Kp -> 0 with C = K = 0 this is eq 6.20. Infinite when ``kR + Bl Kp = 0``.
    """
    co = cubic_coefficients(act, "ff_if", K, C, 0.0)
    a0 = float(co.a00) + act.Bl * kp
    if a0 <= 0:
        return float("inf")
    return float(co.a2 * co.a1 / (act.L * a0) - act.m)


def kp_to_lab(kp, g_v: float, m_per_unit: float):
    """Coil V/m -> controller volts per sensor unit (the thesis writes "in/V" for V/in)."""
    return np.asarray(kp, dtype=float) / g_v * m_per_unit


def gain_intervals(act: EMActuator, scheme: str, spec, vary: str = "kp", kp: float = 0.0,
                   ki: float = 0.0, kd: float = 0.0, error_factor: float = 1.0):
    """Stable intervals of one PID gain (``vary`` in kp, ki, kd), others fixed (Routh).

    The characteristic polynomial of eq 6.16 (with the scheme's feedforward) is affine in
    each gain, so :func:`hid.design.routh.stable_gain_intervals` applies.
    """
    from hid.design.routh import stable_gain_intervals
    from hid.models.control import closed_loop

    if vary not in ("kp", "ki", "kd"):
        raise DesignError(f"vary = {vary!r}; use kp, ki or kd")

    def den(v: float) -> np.ndarray:
        g = {"kp": kp, "ki": ki, "kd": kd, vary: v}
        d = closed_loop(act, g["kp"], scheme, spec, error_factor, ki=g["ki"], kd=g["kd"]).den
        integral = vary == "ki" or ki != 0.0
        if integral and (g["ki"] == 0.0 and g["kd"] == 0.0):
            d = np.polymul(d, [1.0, 0.0])      # keep the PID form's factor s
        if not integral and d[-1] == 0.0 and len(d) == 5:
            d = d[:-1]                         # PD: the factor s cancels
        return d

    d0, d1 = den(0.0), den(1.0)
    n = max(len(d0), len(d1))
    d0, d1 = (np.r_[np.zeros(n - len(d)), d] for d in (d0, d1))
    return stable_gain_intervals(d0, d1 - d0, 0.0)
