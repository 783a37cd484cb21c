"""Hardware limits in the hybrid run (:func:`hid.simulation.simulate.simulate`).

The limits are the parameter file's ``[limits]`` with the caller's over them
(:class:`hid.models.hardware.HardwareLimits`). In the hybrid loop the amplifier's voltage
limit saturates the coil voltage (it joins ``ActuatorOptions.u_max``, the lower one
winning); the current limit clamps the coil current and the stroke limit is an end stop
(:mod:`hid.simulation.saturation`); velocity and force are not enforced (the rig trips).
Every limit passed is listed with the word LIMIT: a saturated voltage or current as held
at its limit, the stroke with its peak (into the stop).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hid.models.hardware import HardwareLimits, LimitExceeded, exceedances
from hid.simulation.options import ActuatorOptions
from hid.simulation.saturation import saturated_current

#: a coil voltage within this fraction of the voltage limit has saturated
SATURATED = 1e-9


def limits_of(ps, limits) -> HardwareLimits:
    """The limits in force: the parameter set's ``[limits]`` with ``limits`` over them."""
    return HardwareLimits.of(ps.limits or None, "the parameter file's [limits]").merged(
        HardwareLimits.of(limits, "limits"))


def run_limits(ps, limits, act_opts: ActuatorOptions
               ) -> tuple[HardwareLimits, ActuatorOptions]:
    """(the limits in force, the actuator options with the voltage limit as u_max)."""
    lim = limits_of(ps, limits)
    if lim.voltage is not None:
        u_max = lim.voltage if act_opts.u_max is None else min(lim.voltage, act_opts.u_max)
        act_opts = replace(act_opts, u_max=u_max)
    return lim, act_opts


def add_exceedances(res, lim: HardwareLimits, clamped: bool = False) -> None:
    """List in ``res.limits_exceeded`` (and as LIMIT warnings) the limits the run passed;
    the saturated coil voltage counts as at its limit, and so does the coil current when
    ``clamped`` (the amplifier's current limit held it, :mod:`hid.simulation.saturation`)."""
    if not lim:
        return
    H = res.histories
    volts = None
    if lim.voltage is not None and H.u_coil is not None:
        volts = np.where(np.abs(H.u_coil) >= lim.voltage * (1 - SATURATED),
                         2 * lim.voltage, 0.0)      # saturated samples only
    amps = saturated_current(H.i, lim.current) if clamped else H.i
    found = exceedances(lim, res.t, {"current": amps, "voltage": volts, "stroke": H.x,
                                     "velocity": H.v_act, "force": H.F_meas})
    held = {"voltage": lim.voltage, "current": lim.current if clamped else None}
    res.limits_exceeded = [LimitExceeded(e.quantity, held[e.quantity], e.limit,
                                         e.first_time_s, True)
                           if held.get(e.quantity) is not None else e for e in found]
    at = 1 if res.message.startswith("UNSTABLE") else 0
    res.warnings[at:at] = [e.message() for e in res.limits_exceeded]


__all__ = ["run_limits", "add_exceedances", "limits_of"]
