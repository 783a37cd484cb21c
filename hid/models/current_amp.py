"""The current amplifier's finite bandwidth: an inner current loop around the coil.

In current mode (thesis section 5.1.2) the amplifier imposes the coil current ``G_c s``.
A real one does it with a voltage stage closing a current loop. As a proportional loop of
gain ``K_a`` (V/A) with the command scaled so that the DC gain stays ``G_c``::

    u = K_a (G_c (K_a + R) / K_a s - i),    Z_e(s) i = u - Bl x',
    (m s^2 + c_m s + k + S) x = Bl i - ...

so the current monitor over the stimulus (path ``is_c``) is, with the actuator's
current-mode input impedance ``Z_in = Z_e + Bl^2 s / (m s^2 + c_m s + k)``::

    i / s = G_c (K_a + R) / (K_a + Z_in(s)) = G_c / (1 + beta (Z_in(s) - R)),
    beta = 1 / (K_a + R) = 1 / (2 pi f_ic L)

``f_ic`` (Hz) is the loop's bandwidth with the coil blocked: ``i/s = G_c / (1 + s/w_c)``,
``w_c = (K_a + R) / L`` for the plain coil. The ideal amplifier is ``f_ic`` infinite
(``beta`` = 0: ``i/s = G_c`` at every frequency, hid's model without ``f_ic``).

With a finite loop the back EMF enters the current: at the current-mode resonance the
motional impedance ``Bl^2 / c_m`` is largest, so the monitor shows its feature there
(Fig 5.7) -- for this proportional loop a notch of depth ``1 + beta Bl^2 / c_m``, and
above it the first-order roll-off. The thesis describes the feature at the resonance as a
peak; its figure is not in the extracted text, so the sign cannot be checked here; the
model is the plain physical one, and the fit (:mod:`hid.identification.amp_bandwidth`)
says when the data resolve no finite bandwidth.

A displacement loop in current mode, ``s = Kp_c (r - x)`` (Kp_c in stimulus units per m),
has the characteristic polynomial (Z_e = N/D, Z_m = m s^2 + c_m s + k + S)::

    (K_a D + N) Z_m + Bl^2 s D + Kp_c Bl G_c (K_a + R) D

(:func:`current_loop_polys`); with the ideal amplifier ``Z_m + Kp_c Bl G_c``, stable for
every Kp_c without delay: the finite bandwidth is what bounds the gain.
"""

from __future__ import annotations

import numpy as np

from hid.models.coil import coil_impedance
from hid.models.electromagnetic import EMActuator
from hid.models.loop import LoopPolys
from hid.models.polynomial import padd, pmul, trim
from hid.models.specimens import Specimen


def is_ideal(f_ic: float | None) -> bool:
    """True for no finite bandwidth (None or infinite)."""
    return f_ic is None or not np.isfinite(f_ic)


def loop_gain(act: EMActuator, f_ic: float) -> float:
    """The inner loop's proportional gain K_a = 2 pi f_ic L - R (V/A) of bandwidth f_ic."""
    return 2 * np.pi * float(f_ic) * act.L - act.R


def beta(act: EMActuator, f_ic: float | None) -> float:
    """``1 / (K_a + R) = 1 / (2 pi f_ic L)`` (1/ohm); 0 for the ideal amplifier."""
    return 0.0 if is_ideal(f_ic) else 1.0 / (2 * np.pi * float(f_ic) * act.L)


def input_impedance(act: EMActuator, freq_hz) -> np.ndarray:
    """Z_in(jw) = Z_e + Bl^2 s / (m s^2 + c_m s + k(w)): the current-mode coil's load."""
    f = np.asarray(freq_hz, dtype=float)
    s = 2j * np.pi * f
    return act.coil_impedance(f) + act.Bl ** 2 * s / act.mech_impedance(f, "current")


def current_monitor(act: EMActuator, freq_hz, f_ic: float | None = None,
                    b: float | None = None) -> np.ndarray:
    """The current monitor over the stimulus in current mode, i/s (A per stimulus unit),
    without the path's delay; ``b`` gives beta directly (else from ``f_ic``)."""
    bb = beta(act, f_ic) if b is None else float(b)
    return act.G_c / (1.0 + bb * (input_impedance(act, freq_hz) - act.R))


def current_loop_polys(act: EMActuator, f_ic: float | None,
                       spec: Specimen | None = None) -> LoopPolys:
    """The current-mode P loop's ``plant + Kp_c fb1`` (module doc), highest power first.

    Parameters
    ----------
    act : EMActuator
        The actuator (its coil by :func:`hid.models.coil.coil_impedance`).
    f_ic : float or None
        The current loop's bandwidth, Hz; None or inf for the ideal amplifier.
    spec : Specimen, optional
        The rigidly attached linear specimen.

    Returns
    -------
    LoopPolys
        ``fb0`` is zero; ``fb1`` multiplies Kp_c (stimulus per m of error).
    """
    spec = spec or Specimen()
    zm = padd(act.mech_poly("current"), spec.poly())
    if is_ideal(f_ic):
        return LoopPolys(trim(zm), np.array([0.0]), np.array([act.Bl * act.G_c]))
    n, d = coil_impedance(act).polys()
    ka = loop_gain(act, f_ic)
    plant = padd(pmul(padd(ka * d, n), zm), pmul(np.array([act.Bl ** 2, 0.0]), d))
    return LoopPolys(trim(plant), np.array([0.0]),
                     trim(act.Bl * act.G_c * (ka + act.R) * d))


__all__ = ["current_monitor", "current_loop_polys", "input_impedance", "loop_gain", "beta",
           "is_ideal"]
