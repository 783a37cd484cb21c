"""The displacement loop as plant + state feedback: the form delays, sampling and hybrid
coupling act on.

:func:`hid.models.control.closed_loop` gives the closed-loop polynomials; here the same
loop is split where a delay or a sampler sits (the coil-voltage command ``u``):

* **plant** (actuator in voltage mode with a rigidly attached specimen ``S = M s^2 + C s
  + K``), states ``[x, x', i]``, input the coil voltage ``u``, outputs ``[x, F]`` with F
  the interface force the load cell measures;
* **control law** ``u = (Kp + g_r) r - (Kp - g_x) x + g_F F`` whose feedforward gains
  ``g_r, g_x, g_F`` are read off :func:`hid.models.control.coil_voltage` (the one
  definition of the laws).

In the s-domain ``x P_S = Bl u`` with ``P_S = (R + L s)(m s^2 + c s + k) + Bl^2 s +
(R + L s) S`` and the characteristic polynomial is ``P_S + Bl (Kp - g_x - g_F S)``;
with a delay tau on ``u`` it is ``P_S + e^{-s tau} Bl (Kp - g_x - g_F S)``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hid.models.coil import coil_impedance
from hid.models.control import SCHEMES, coil_voltage, feedforward_stiffness
from hid.models.electromagnetic import EMActuator
from hid.models.polynomial import padd, pmul, trim
from hid.models.specimens import Specimen


@dataclass(frozen=True)
class FeedforwardGains:
    """Coil volts per unit r (g_r, V/m), per unit x (g_x, V/m), per unit F (g_F, V/N)."""

    g_r: float
    g_x: float
    g_F: float


def feedforward_gains(act: EMActuator, scheme: str, spec: Specimen | None = None,
                      error_factor: float = 1.0) -> FeedforwardGains:
    """The feedforward gains of ``scheme``, read off the time-domain control law."""
    spec = spec or Specimen()
    k_ff = feedforward_stiffness(act, spec, error_factor)

    def part(r: float, x: float, f: float) -> float:
        return coil_voltage(scheme, 0.0, r, x, f, k_ff, act.R, act.Bl)

    return FeedforwardGains(part(1, 0, 0), part(0, 1, 0), part(0, 0, 1))


@dataclass(frozen=True)
class LoopPolys:
    """Characteristic polynomial ``plant + e^{-s tau} (fb0 + Kp fb1)`` (highest power first)."""

    plant: np.ndarray
    fb0: np.ndarray
    fb1: np.ndarray

    def char_poly(self, kp: float) -> np.ndarray:
        """Delay-free characteristic polynomial at ``kp``."""
        return padd(self.plant, self.fb0, kp * self.fb1)


def loop_polys(act: EMActuator, scheme: str = "none", spec: Specimen | None = None,
               error_factor: float = 1.0) -> LoopPolys:
    """Plant and feedback polynomials of the P loop with the coil's Z_e = N/D
    (:func:`hid.models.coil.coil_impedance`): ``N (m s^2 + c s + k + S) + Bl^2 s D`` and
    ``Bl D (Kp - g_x - g_F S)``; D = 1 for the plain coil R + L s."""
    spec = spec or Specimen()
    return loop_polys_with_gains(act, spec, feedforward_gains(act, scheme, spec, error_factor))


def loop_polys_with_gains(act: EMActuator, spec: Specimen, g: FeedforwardGains) -> LoopPolys:
    """:func:`loop_polys` with given feedforward gains ``g`` (volts per metre and per
    newton, as a controller applies them): the plant and its coil Z_e are ``act``'s, so a
    controller designed for another actuator (a Monte-Carlo draw) meets this one."""
    coil = coil_impedance(act)
    if coil.plain:
        plant = act.plant_poly(spec.poly(), plain_coil=True)
        fb0 = -act.Bl * padd(np.array([g.g_x]), g.g_F * spec.poly())
        return LoopPolys(plant, fb0, np.array([act.Bl]))
    zn, zd = coil.polys()
    plant = loaded_plant_poly(act, spec, zn, zd)
    fb0 = -act.Bl * pmul(zd, padd(np.array([g.g_x]), g.g_F * spec.poly()))
    return LoopPolys(plant, fb0, act.Bl * zd)


def loaded_plant_poly(act: EMActuator, spec: Specimen, zn: np.ndarray, zd: np.ndarray
                      ) -> np.ndarray:
    """``Z_num (m s^2 + c s + k + S) + Bl^2 s Z_den``: the voltage-mode plant with the
    specimen and the coil Z_e = zn/zd (``x P = Bl zd u - zn F_ext``)."""
    mech = padd(act.mech_poly("voltage"), spec.poly())
    return trim(padd(pmul(zn, mech), pmul(np.array([act.Bl ** 2, 0.0]), zd)))


@dataclass(frozen=True)
class PlantSS:
    """Continuous plant ``x' = A x + B u``, outputs ``y = C x`` = [displacement, force]."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray


def plant_state_space(act: EMActuator, spec: Specimen | None = None) -> PlantSS:
    """States [x, x', i] of actuator + rigid specimen; input coil voltage; outputs [x, F].

    A lossy coil adds the states z of its loss branch after i
    (:meth:`hid.models.coil.CoilImpedance.branch_state_space`):
    ``L di/dt = u - Bl x' - (R + D_b) i - C_b z`` and ``z' = A_b z + B_b i``.
    """
    spec = spec or Specimen()
    coil = coil_impedance(act)
    if not coil.plain:
        return _lossy_plant(act, spec, coil)
    # the actuator's voltage-mode state space with the specimen attached (plain coil)
    loaded = replace(act, L2=None, R2=None, K_s=None, creep=None).with_specimen(
        spec.K, spec.C, spec.M)
    A = loaded.state_space("voltage")[0]
    B = np.array([[0.0], [0.0], [1.0 / act.L]])  # coil voltage drives L di/dt
    # F = M a + C v + K x, with a from the second row of A
    force = spec.M * A[1] + np.array([spec.K, spec.C, 0.0])
    C = np.vstack([[1.0, 0.0, 0.0], force])
    return PlantSS(A, B, C)


def _lossy_plant(act: EMActuator, spec: Specimen, coil) -> PlantSS:
    """:func:`plant_state_space` with the coil's loss-branch states [x, x', i, z]: the
    actuator's state space of :func:`hid.models.coil_state.voltage_state_space` (the one
    the simulation steps), driven by the coil voltage."""
    from hid.models.coil_state import voltage_state_space

    A = voltage_state_space(act.with_specimen(spec.K, spec.C, spec.M))[0]
    n = A.shape[0]
    B = np.zeros((n, 1))
    B[2, 0] = 1.0 / act.L                        # coil voltage drives L di/dt
    force = spec.M * A[1] + np.r_[spec.K, spec.C, np.zeros(n - 2)]
    return PlantSS(A, B, np.vstack([np.eye(n)[0], force]))


def feedback_row(act: EMActuator, kp: float, scheme: str, spec: Specimen | None = None,
                 error_factor: float = 1.0) -> np.ndarray:
    """Row vector K_y with ``u = K_y @ y`` (+ reference terms), y = [x, F]."""
    if scheme not in SCHEMES:
        from hid.errors import DesignError

        raise DesignError(f"unknown scheme '{scheme}'; use one of {', '.join(SCHEMES)}")
    g = feedforward_gains(act, scheme, spec, error_factor)
    return np.array([-kp + g.g_x, g.g_F])


def closed_loop_matrix(act: EMActuator, kp: float, scheme: str = "none",
                       spec: Specimen | None = None, error_factor: float = 1.0) -> np.ndarray:
    """Continuous closed-loop state matrix (states [x, x', i]), delay free."""
    ss = plant_state_space(act, spec)
    return ss.A + ss.B @ (feedback_row(act, kp, scheme, spec, error_factor) @ ss.C)[None, :]


def delayed_frf(act: EMActuator, kp: float, scheme: str, spec: Specimen | None,
                freq_hz: np.ndarray, delay: float = 0.0, error_factor: float = 1.0
                ) -> tuple[np.ndarray, np.ndarray]:
    """(closed loop x/r, loop gain) at ``freq_hz`` with a pure delay ``tau`` on ``u``.

    From the module's split: ``x P_S = Bl e^{-s tau} u`` and ``u = (Kp + g_r) r - (Kp -
    g_x) x + g_F F`` with ``F = S x`` give ``x/r = e^{-s tau} Bl (Kp + g_r) / (P_S +
    e^{-s tau} Bl (Kp - g_x - g_F S))``; the loop gain is ``e^{-s tau} (fb0 + Kp fb1) /
    P_S`` (:class:`LoopPolys`), so the closed loop's denominator is ``P_S (1 + loop
    gain)``. With ``delay`` 0 it is :func:`hid.models.control.closed_loop`'s N_r / D.
    """
    spec = spec or Specimen()
    s = 2j * np.pi * np.asarray(freq_hz, dtype=float)
    lp = loop_polys(act, scheme, spec, error_factor)
    g = feedforward_gains(act, scheme, spec, error_factor)
    e = np.exp(-s * float(delay))
    plant = np.polyval(lp.plant, s)
    fb = e * np.polyval(padd(lp.fb0, kp * lp.fb1), s)
    return e * act.Bl * (kp + g.g_r) / (plant + fb), fb / plant
