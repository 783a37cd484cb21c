"""Displacement-control laws and their closed loops (thesis chapters 3, 4, 6; appendix C).

One definition of every controller, used by design (s-domain) and simulation (time
domain). ``Kp`` is in volts **at the coil** per metre of displacement error (eq 3.21);
the controller's own output is ``u_coil / G_v``.

Coil voltage for each scheme (r reference, x applied displacement, F measured
interface force, ``k_ff`` the stiffness the feedforward assumes)::

    none : u = Kp (r - x)
    ff_r : u = Kp (r - x) + (R/Bl) k_ff r        (section 6.1)
    ff_x : u = Kp (r - x) + (R/Bl) k_ff x        (section 6.2)
    ff_if: u = Kp (r - x) + (R/Bl) F             (section 6.4, load-cell force)

For ff_r and ff_x the assumed stiffness is the total static stiffness the actuator
works against, ``k_ff = E_F (k_actuator + K_specimen)`` (eq 6.10, 7.7, 7.8), with E_F the
over/under-estimation factor. ff_if compensates only the measured interface force
(Fig. 6.9, eq 6.19), so the actuator's own centring stiffness is left to the feedback.

With the plant ``x P(s) = Bl u - Z(s) F``, ``Z = R + L s``, ``P = Z (m s^2 + c s + k) +
Bl^2 s`` and ``F = S(s) x + F_ext``, ``S = M s^2 + C s + K``, the closed loop is
``x = (N_r r - N_f F_ext) / D`` with, for each scheme,

    none : D = P + Z S + Bl Kp                 N_r = Bl Kp           N_f = Z
    ff_r : D = P + Z S + Bl Kp                 N_r = Bl Kp + R k_ff  N_f = Z
    ff_x : D = P + Z S + Bl Kp - R k_ff        N_r = Bl Kp           N_f = Z
    ff_if: D = P + L s S + Bl Kp               N_r = Bl Kp           N_f = L s

PID (section 6.7) replaces ``Kp`` by ``Kp + Ki/s + Kd s``; the polynomials are then
multiplied through by s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.errors import DesignError
from hid.models.coil import coil_impedance
from hid.models.electromagnetic import EMActuator
from hid.models.polynomial import padd, pmul, trim
from hid.models.specimens import Specimen

SCHEMES = ("none", "ff_r", "ff_x", "ff_if")


def feedforward_stiffness(act: EMActuator, spec: Specimen, error_factor: float = 1.0) -> float:
    """k_ff = E_F (k_actuator + K_specimen), the stiffness ff_r and ff_x compensate."""
    return error_factor * (act.k + spec.K)


def volts_per_newton(R: float, Bl: float) -> float:
    """R/Bl: the coil voltage whose static force balances one newton (V/N).

    At DC the coil current is ``u / R`` and its force ``Bl u / R``; every feedforward gain
    is this ratio times the force it cancels (``k_ff r``, ``k_ff x`` or the measured F).
    """
    return R / Bl


def coil_voltage(scheme: str, kp: float, r: float, x: float, force: float, k_ff: float,
                 R: float, Bl: float) -> float:
    """The coil voltage a P controller with feedforward ``scheme`` applies (time domain).

    Parameters
    ----------
    scheme : str
        Feedforward scheme, one of :data:`SCHEMES`: ``"none"``, ``"ff_r"``, ``"ff_x"``,
        ``"ff_if"``.
    kp : float
        Proportional gain, V at the coil per m of displacement error.
    r : float
        Reference displacement, m.
    x : float
        Measured (applied) displacement, m.
    force : float
        Measured interface force, N (used by ``"ff_if"`` only).
    k_ff : float
        Stiffness the feedforward assumes, N/m (used by ``"ff_r"`` and ``"ff_x"``).
    R : float
        Coil resistance, ohm.
    Bl : float
        Force constant, N/A.

    Returns
    -------
    float
        The coil voltage, V.
    """
    u = kp * (r - x)
    if scheme == "none":
        return u
    if scheme == "ff_r":
        return u + volts_per_newton(R, Bl) * k_ff * r
    if scheme == "ff_x":
        return u + volts_per_newton(R, Bl) * k_ff * x
    if scheme == "ff_if":
        return u + volts_per_newton(R, Bl) * force
    raise DesignError(f"unknown scheme '{scheme}'; use one of {', '.join(SCHEMES)}")


@dataclass(frozen=True)
class ClosedLoop:
    """x = (num_r r - num_f F_ext) / den, polynomials in s (highest power first).

    Parameters
    ----------
    num_r : numpy.ndarray
        Numerator from the reference displacement r (m) to x (m).
    num_f : numpy.ndarray
        Numerator from the external force F_ext (N) to -x (m).
    den : numpy.ndarray
        The closed-loop characteristic polynomial.
    """

    num_r: np.ndarray
    num_f: np.ndarray
    den: np.ndarray

    def poles(self) -> np.ndarray:
        return np.roots(self.den)


def closed_loop(act: EMActuator, kp: float, scheme: str = "none",
                spec: Specimen | None = None, error_factor: float = 1.0,
                ki: float = 0.0, kd: float = 0.0) -> ClosedLoop:
    """The closed loop of ``act`` + specimen under a P/PID controller with ``scheme``.

    The actuator is in voltage mode with its coil's Z_e(s) = N/D
    (:func:`hid.models.coil.coil_impedance`; R + L s for the plain coil); delays are not
    included here (see :mod:`hid.design.delay`).

    Parameters
    ----------
    act : EMActuator
        The actuator (its creep is ignored: the suspension is k).
    kp : float
        Proportional gain, V at the coil per m.
    scheme : str, default "none"
        Feedforward scheme, one of :data:`SCHEMES`.
    spec : Specimen, optional
        The attached specimen; None for none (a free actuator).
    error_factor : float, default 1.0
        Over/under-estimation factor E_F of the feedforward stiffness (1 = exact).
    ki : float, default 0.0
        Integral gain of a PID controller, V/(m s); 0 with ``kd`` = 0 for a P controller.
    kd : float, default 0.0
        Derivative gain of a PID controller, V s/m.

    Returns
    -------
    ClosedLoop
        The numerators and denominator of ``x = (num_r r - num_f F_ext) / den``.
    """
    if scheme not in SCHEMES:
        raise DesignError(f"unknown scheme '{scheme}'; use one of {', '.join(SCHEMES)}")
    spec = spec or Specimen()
    coil = coil_impedance(act)
    if not coil.plain:
        return _lossy_closed_loop(act, coil, kp, scheme, spec, error_factor, ki, kd)
    Bl, R, L = act.Bl, act.R, act.L
    Z = np.array([L, R])
    k_ff = feedforward_stiffness(act, spec, error_factor)
    # controller C(s) = (kd s^2 + kp s + ki) / s when PID, else kp
    pid = ki != 0.0 or kd != 0.0
    ctrl_num = np.array([kd, kp, ki]) if pid else np.array([kp])
    sfac = np.array([1.0, 0.0]) if pid else np.array([1.0])
    base = act.plant_poly(spec.poly(), plain_coil=True)      # P + Z S
    nf = Z
    if scheme == "ff_if":  # the load-cell feedforward cancels R S of Z S
        base = padd(base, -R * spec.poly())
        nf = np.array([L, 0.0])
    ff_r = R * k_ff if scheme == "ff_r" else 0.0
    ff_x = R * k_ff if scheme == "ff_x" else 0.0
    den = padd(pmul(base, sfac), Bl * ctrl_num, -ff_x * sfac)
    num_r = padd(Bl * ctrl_num, ff_r * sfac)
    return ClosedLoop(trim(num_r), trim(pmul(nf, sfac)), trim(den))


def _lossy_closed_loop(act: EMActuator, coil, kp: float, scheme: str, spec: Specimen,
                       error_factor: float, ki: float, kd: float) -> ClosedLoop:
    """:func:`closed_loop` with Z_e = N/D: ``x [N (M + S) + Bl^2 s D] = Bl D u - N F_ext``;
    the ff_if load-cell term cancels ``R D S`` of ``N S``."""
    Bl, R = act.Bl, act.R
    zn, zd = coil.polys()
    k_ff = feedforward_stiffness(act, spec, error_factor)
    pid = ki != 0.0 or kd != 0.0
    ctrl_num = np.array([kd, kp, ki]) if pid else np.array([kp])
    sfac = np.array([1.0, 0.0]) if pid else np.array([1.0])
    mech = padd(act.mech_poly("voltage"), spec.poly())
    base = padd(pmul(zn, mech), pmul(np.array([Bl ** 2, 0.0]), zd))
    nf = zn
    if scheme == "ff_if":
        base = padd(base, -R * pmul(zd, spec.poly()))
        nf = padd(zn, -R * zd)
    ff_r = R * k_ff if scheme == "ff_r" else 0.0
    ff_x = R * k_ff if scheme == "ff_x" else 0.0
    den = padd(pmul(base, sfac), pmul(zd, padd(Bl * ctrl_num, -ff_x * sfac)))
    num_r = pmul(zd, padd(Bl * ctrl_num, ff_r * sfac))
    return ClosedLoop(trim(num_r), trim(pmul(nf, sfac)), trim(den))
