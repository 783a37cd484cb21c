"""The current-mode displacement loop with the current amplifier, as loop polynomials.

The physics is :func:`hid.models.current_amp.loop_polynomials` (P or PI inner current
loop, every rational coil); this wraps it as the :class:`~hid.models.loop.LoopPolys`
that the design's Routh limits and delay margins take (:mod:`hid.design.current_mode`).
"""

from __future__ import annotations

import numpy as np

from hid.models.current_amp import loop_polynomials
from hid.models.electromagnetic import EMActuator
from hid.models.loop import LoopPolys
from hid.models.specimens import Specimen


def current_loop_polys(act: EMActuator, f_ic: float | None = None,
                       spec: Specimen | None = None, f_ia: float | None = None) -> LoopPolys:
    """The current-mode P loop ``s = Kp_c (r - x)``: ``plant + Kp_c fb1``, highest power first.

    Parameters
    ----------
    act : EMActuator
        The actuator (its coil by :func:`hid.models.coil.coil_impedance`).
    f_ic : float, optional
        The current loop's bandwidth, Hz; None takes the actuator's (ideal without one),
        inf the ideal amplifier.
    spec : Specimen, optional
        The rigidly attached linear specimen.
    f_ia : float, optional
        The integrator corner, Hz; None takes the actuator's (the P loop without one).

    Returns
    -------
    LoopPolys
        ``fb0`` is zero; ``fb1`` multiplies Kp_c (stimulus per m of error).
    """
    spec = spec or Specimen()
    plant, fb1 = loop_polynomials(act, f_ic, spec.poly(), f_ia)
    return LoopPolys(plant, np.array([0.0]), fb1)


__all__ = ["current_loop_polys"]
