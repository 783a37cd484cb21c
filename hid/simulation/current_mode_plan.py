"""A test plan's tracking test in current mode (plan field ``controller.amplifier``).

With ``controller.amplifier = "current"`` a tracking test (``excitation.reference``) runs
:func:`hid.simulation.current_tracking.track_current_mode`: the actuator inside its
current amplifier's loop (``f_ic``, ``f_ia`` of the parameter file; the ideal amplifier
without them), the design's linear specimen, and the sampled P loop with
``controller.kp`` as Kp_c (stimulus units per m; the design's kp is a coil voltage per m
and is not used). The hybrid test (a ground motion), and every plan field the
current-mode run does not model (feedforward, PID terms, delay, saturation, noise, a
recorded response, Monte-Carlo), are refused with one line naming the field.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from hid.errors import Fix, SimulationError
from hid.io.planfile import FIELDS
from hid.models.hardware import HardwareLimits, exceedances
from hid.simulation.current_tracking import CurrentTrackingResult, track_current_mode

#: the plan fields a current-mode tracking run does not model: refused when set
UNMODELLED = ("structure.file", "transfer.system", "transfer.controller",
              "controller.scheme", "controller.k_i", "controller.pid_ki", "controller.pid_kd",
              "controller.gain_schedule", "controller.dynamic_ff", "actuator.delay",
              "actuator.u_max", "actuator.extrapolation", "excitation.measured",
              "excitation.duration", "realism.noise_x", "realism.noise_f",
              "monte_carlo.draws", "specimen.kind",
              *(f"limits.{q}" for q in ("current", "voltage", "stroke", "velocity", "force")))


def is_current_mode(values: dict[str, Any]) -> bool:
    """Whether the plan's values ask for current mode."""
    return values.get("controller.amplifier") == "current"


def check_current_mode(values: dict[str, Any], source: str) -> None:
    """Refuse, in one line, what a current-mode plan cannot run."""
    mode = Fix("controller.amplifier", "current", text="")
    if values["excitation.reference"] is None:
        raise SimulationError(f"{source}: ", mode, " runs a tracking test only (give ",
                              Fix("excitation.reference", "square:a=0.001,f=0.25,T=8",
                                  text=""), "); the hybrid test (ground motion) runs in "
                              "voltage mode: ", Fix("controller.amplifier", "voltage",
                                                    text=""))
    used = [k for k in UNMODELLED if values[k] != FIELDS[k].default]
    if used:
        raise SimulationError(f"{source}: ", mode, f" does not model {', '.join(used)} (a "
                              "P loop Kp_c on the design's linear spring inside the current "
                              "amplifier's loop); leave them out, or run in voltage mode")
    if values["actuator.kind"] != "model":
        raise SimulationError(f"{source}: ", mode, " needs the identified actuator (",
                              Fix("actuator.kind", "model", text=""), ")")
    if values["controller.kp"] is None:
        raise SimulationError(f"{source}: ", mode, " needs its gain Kp_c in stimulus units "
                              "per m (the design's kp is coil volts per m): give ",
                              Fix("controller.kp", "KP_C", text=""))


def simulate_current_mode(values: dict[str, Any], reference: Any, source: str = "plan",
                          on_warning=None) -> CurrentTrackingResult:
    """The current-mode tracking run of a plan's values (checked by
    :func:`check_current_mode`).

    Parameters
    ----------
    values : dict
        The plan's values (:attr:`hid.simulation.testplan.TestPlan.values`).
    reference : str, os.PathLike or Reference
        The command (the plan's reference, a recording already read).
    source : str, default "plan"
        Where the plan came from, for messages.
    on_warning : callable, optional
        ``on_warning(msg)`` for each warning.

    Returns
    -------
    CurrentTrackingResult
        The run (``summary()["mode"] == "current"``).
    """
    from hid.models.electromagnetic import EMActuator
    from hid.models.specimens import Specimen
    from hid.simulation.em_setup import _load_params, load_design

    check_current_mode(values, source)
    params = values["actuator.params"]
    if params is None:
        raise SimulationError(f"{source}: current mode needs the identified actuator: give ",
                              Fix("actuator.params", "PARAMS.toml", text=""))
    ps, sha = _load_params(params)
    warnings: list[str] = []
    des = load_design(values["controller.design"], str(params), warnings, sha)
    if des.stiffness is None:
        raise SimulationError(f"{source}: a tracking test needs the specimen the design was "
                              "made for (its stiffness); give ",
                              Fix("controller.design", "DESIGN.toml", text=""))
    spec = Specimen(K=float(des.stiffness), C=des.specimen_damping, M=des.specimen_mass)
    act = EMActuator.from_params(ps)
    if des.stiffness_from_structure and spec.K >= act.k:   # the spring holds the suspension
        act = replace(act, k=0.0)
    if des.scheme not in (None, "none"):
        warnings.append(f"the design's {des.scheme} feedforward (coil volts) is not applied "
                        "in current mode: the loop is the plain P loop s = Kp_c (r - x)")
    dt = 1e-3 if values["structure.dt"] is None else values["structure.dt"]
    with np.errstate(all="ignore"):     # an unstable run's metrics overflow
        res = track_current_mode(act, values["controller.kp"], reference, dt, spec)
    if not res.stable:   # no step response to speak of (as the voltage mode's diverged run)
        res.metrics = replace(res.metrics, overshoot_pct=None, steady_state_ratio=None,
                              rise_time_s=None, settling_time_s=None)
    _check_limits(res, ps, params, warnings)
    res.warnings[:0] = warnings
    for w in res.warnings if on_warning is not None else ():
        on_warning(w)
    return res


#: the limits a current-mode run records the history of: its coil current and stroke
CHECKED = {"current": "i", "stroke": "x"}


def _check_limits(res: CurrentTrackingResult, ps, params, warnings: list[str]) -> None:
    """The parameter file's current and stroke limits against the run (a LIMIT line for
    each passed); the limits of what the run does not record are said to be unchecked."""
    lim = HardwareLimits.of(ps.limits or None, f"{params}: [limits]")
    res.limits_exceeded = exceedances(lim, res.t, {q: getattr(res, a)
                                                   for q, a in CHECKED.items()})
    warnings += [e.message() for e in res.limits_exceeded]
    rest = [q for q in ("voltage", "velocity", "force") if getattr(lim, q) is not None]
    if rest:
        warnings.append(f"the parameter file's {', '.join(rest)} limit(s) are not checked "
                        "in current mode (the run records the coil current and stroke)")


__all__ = ["check_current_mode", "is_current_mode", "simulate_current_mode", "UNMODELLED"]

