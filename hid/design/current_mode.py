"""Gain limits of a displacement loop run in current mode, with the fitted current amplifier.

The loop ``s = Kp_c (r - x)`` (Kp_c: stimulus units per m; the amplifier makes
``G_c s`` amperes) around the actuator in current mode, with the amplifier's inner current
loop -- P of bandwidth ``f_ic``, or PI with the integrator corner ``f_ia`` as well
(:mod:`hid.models.current_amp`) -- and the coil's Z_e. Its characteristic polynomial is
:func:`hid.models.current_loop.current_loop_polys`; the
stable Kp_c are the Routh intervals of ``plant + Kp_c fb1``
(:func:`hid.design.routh.stable_gain_intervals`) and, with a pure delay on the stimulus,
the phase-condition limit of :func:`hid.design.delay.kp_max_delay`.

With the ideal amplifier the delay-free loop ``m s^2 + c_m s + k + S + Kp_c Bl G_c`` is
stable for every gain: the finite bandwidth is what bounds Kp_c, and the limit grows with
``f_ic``. The voltage-mode loops of :func:`hid.design.design` have no current amplifier in
them; these are the limits of the same test run in current mode.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hid.design.delay import kp_max_delay
from hid.design.routh import stable_gain_intervals
from hid.models.current_amp import amplifier_of, describe, is_ideal
from hid.models.current_loop import current_loop_polys
from hid.models.electromagnetic import EMActuator
from hid.models.params import ParameterSet
from hid.models.specimens import Specimen


@dataclass(frozen=True)
class CurrentModeLimits:
    """Largest stable Kp_c (stimulus per m) of the current-mode P loop.

    ``kp_max`` is delay free (inf when no gain destabilises it); ``kp_max_delay`` with
    the ``delay`` (s) on the stimulus (None without a delay).
    """

    f_ic: float
    kp_max: float
    delay: float
    kp_max_delay: float | None
    f_ia: float = 0.0

    def summary(self) -> dict[str, Any]:
        """JSON-safe dict (inf as None)."""
        def fin(v):
            return None if v is None or not np.isfinite(v) else float(v)

        return {"amplifier": describe(fin(self.f_ic), self.f_ia), "f_ic_hz": fin(self.f_ic),
                "f_ia_hz": self.f_ia, "kp_max": fin(self.kp_max), "delay_s": self.delay,
                "kp_max_delay": fin(self.kp_max_delay)}


def current_mode_limits(act: EMActuator | ParameterSet, f_ic: float | None = None,
                        spec: Specimen | None = None, delay: float = 0.0,
                        f_ia: float | None = None) -> CurrentModeLimits:
    """The current-mode P loop's gain limits with the current amplifier (P or PI loop).

    Parameters
    ----------
    act : EMActuator or ParameterSet
        The actuator; its own ``f_ic`` and ``f_ia`` (or the parameter set's) when it
        holds them.
    f_ic : float, optional
        Current-loop bandwidth, Hz; None takes the actuator's (ideal without one), inf
        the ideal amplifier.
    spec : Specimen, optional
        The rigidly attached linear specimen.
    delay : float, default 0.0
        Pure delay on the stimulus, s.
    f_ia : float, optional
        The PI loop's integrator corner, Hz; None takes the actuator's (a P loop without
        one), 0 the P loop.

    Returns
    -------
    CurrentModeLimits
        The delay-free and the delayed limits.
    """
    if isinstance(act, ParameterSet):
        act = EMActuator.from_params(act)
    fic, fia = amplifier_of(act, f_ic, f_ia)
    lp = current_loop_polys(act, float("inf") if fic is None else fic, spec, fia)
    iv = stable_gain_intervals(lp.plant, lp.fb1)
    kp_max = next((hi for lo, hi in iv if lo == 0.0), 0.0)
    kd = kp_max_delay(lp, float(delay)) if delay > 0 else None
    return CurrentModeLimits(float("inf") if fic is None else fic, float(kp_max),
                             float(delay), kd, fia if fic is not None else 0.0)


def bandwidth_note(ps: ParameterSet, spec: Specimen | None = None) -> str | None:
    """A line for the design when the parameter file holds a fitted ``f_ic``: the
    current-mode limit it sets (the voltage-mode loops do not contain it); None without."""
    f_ic = ps.get("f_ic")
    if is_ideal(f_ic):
        return None
    lim = current_mode_limits(ps, spec=spec)
    return (f"current amplifier: {describe(lim.f_ic, lim.f_ia)} (bandwidth f_ic = "
            f"{float(f_ic):.4g} Hz): run in current mode, a "
            f"P loop is stable below Kp_c = {lim.kp_max:.4g} per m (delay free; unbounded "
            "with an ideal amplifier); the voltage-mode loops designed here do not contain "
            "the current amplifier")


__all__ = ["CurrentModeLimits", "current_mode_limits", "bandwidth_note"]
