"""The current amplifier inside the joint fit: its current-mode paths with the finite loop.

The joint fit predicts every current-mode stimulus path (``xs_c``, ``vs_c``, ``as_c``,
``is_c``) by :class:`~hid.models.electromagnetic.EMActuator`, which contains the
amplifier's inner loop (:mod:`hid.models.current_amp`) when the values hold ``f_ic``
(and ``f_ia``). They do when the user gives them (``known``: held; a parameter file's
``f_ic`` without a recorded monitor is held too, :func:`carried_amplifier`), or when a
recorded current monitor resolves them:

1. :func:`amplifier_start` fits the amplifier to the ``is_c`` FRF
   (:func:`hid.identification.amp_bandwidth.fit_current_bandwidth`) on the initial
   guess, so that the joint fit starts with the loop's electrical damping in its
   current-mode paths (else c_m absorbs it, and K_d = c - c_m may leave its range);
2. :func:`amplifier_in_fit` refits the amplifier on the actuator the joint fit found --
   its law, P or PI by the F-test, or "not resolved" -- and the joint fit holding it,
   until the law and ``f_ic``, ``f_ia`` settle (:data:`ROUNDS`, :data:`REL_TOL`);
3. a resolved amplifier then becomes free in one last joint fit (``f_ic``, and ``f_ia``
   for the PI loop, as log-parameters), so the joint covariance carries its uncertainty
   into c_m, G_c and the rest. An ideal amplifier leaves the fit as it was.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hid.data.recording import FRF
from hid.errors import ConvergenceError, DesignError
from hid.identification.amp_bandwidth import PATH, BandwidthFit, fit_current_bandwidth
from hid.identification.joint_fit import Solution, solve
from hid.identification.problem import DELAY_PREFIX, Problem, em_actuator
from hid.models.params import ParameterSet

#: rounds of (amplifier fit, joint fit holding it) at most
ROUNDS = 4
#: f_ic and f_ia settled when they move less than this, relative
REL_TOL = 1e-3
#: the amplifier's parameters (Hz)
NAMES = ("f_ic", "f_ia")


def carried_amplifier(params_in: ParameterSet | None, kn: dict[str, float],
                      frfs: list[FRF]) -> dict[str, float]:
    """The amplifier a parameter file brings to a fit without a recorded monitor (its
    ``f_ic``, ``f_ia`` of any status, held), unless ``known`` gives its own; empty
    otherwise (a recorded monitor refits it)."""
    if params_in is None or "f_ic" in kn or "f_ic" not in params_in or _monitor(frfs):
        return {}
    return {n: float(params_in[n]) for n in NAMES if n in params_in}


def _monitor(frfs: list[FRF]) -> FRF | None:
    mon = [f for f in frfs if f.path == PATH]
    return mon[0] if mon else None


def _fit_amp(values: dict[str, float], mon: FRF) -> BandwidthFit | None:
    act = replace(em_actuator({k: v for k, v in values.items() if k not in NAMES}),
                  delays={PATH: values.get(DELAY_PREFIX + PATH, 0.0)})
    try:
        return fit_current_bandwidth(mon, act)
    except (DesignError, ValueError, np.linalg.LinAlgError):  # a model it cannot take
        return None


def _set(values: dict[str, float], amp: BandwidthFit | None) -> bool:
    """Write the amplifier of ``amp`` into ``values``; True if they changed."""
    old = {n: values.pop(n, None) for n in NAMES}
    if amp is not None and amp.resolved:
        values["f_ic"] = amp.f_ic
        if amp.law == "PI":
            values["f_ia"] = amp.f_ia
    changed = False
    for n in NAMES:
        new = values.get(n)
        if (old[n] is None) != (new is None):
            changed = True
        elif new is not None and abs(new - old[n]) > REL_TOL * abs(new):
            changed = True
    return changed


def amplifier_start(start: dict[str, float], kn: dict[str, float], frfs: list[FRF],
                    actuator: str) -> None:
    """Step 1 of the module doc: the amplifier fitted on the initial guess ``start``,
    written into it when resolved (nothing with a known ``f_ic`` or no monitor)."""
    mon = _monitor(frfs)
    if actuator == "electromagnetic" and "f_ic" not in kn and mon is not None:
        _set(start, _fit_amp(start, mon))


def amplifier_in_fit(prob: Problem, sol: Solution, names: list[str], kn: dict[str, float],
                     frfs: list[FRF], max_nfev: int) -> tuple[Solution, list[str]]:
    """Steps 2 and 3 of the module doc: the joint fit with the amplifier the recorded
    current monitor resolves on the fitted actuator, at last free.

    Parameters
    ----------
    prob : Problem
        The fitted problem (its values the optimum); updated in place (``amp``,
        ``amp_fit``, ``free``, ``values``).
    sol : Solution
        Its solution.
    names : list of str
        The names the fit varies (those the identifiability analysis takes).
    kn : dict of str to float
        The known values: a known ``f_ic`` is held and nothing is refitted.
    frfs : list of FRF
        Every FRF of the fit; the first ``is_c`` one is the monitor.
    max_nfev : int
        The joint fit's cap on evaluations per run.

    Returns
    -------
    (Solution, list of str)
        The joint fit with the resolved amplifier free and the names with its own, or
        the held/ideal fit and ``names``.
    """
    mon = _monitor(frfs)
    if prob.actuator != "electromagnetic" or "f_ic" in kn or mon is None:
        return sol, names
    for _ in range(ROUNDS):
        prob.amp_fit = _fit_amp(prob.values, mon)
        if not _set(prob.values, prob.amp_fit):
            break
        sol = _resolve(prob, max_nfev)
    amp = prob.amp_fit
    if amp is None or not amp.resolved:
        return sol, names
    free = NAMES if amp.law == "PI" else NAMES[:1]
    prob.amp = free
    prob.free = list(prob.free) + [n for n in free if n not in prob.free]
    try:
        sol = _resolve(prob, max_nfev)
    except ConvergenceError:             # the amplifier stays held at its own fit
        prob.amp, prob.free = (), [n for n in prob.free if n not in NAMES]
        return sol, names
    return sol, list(names) + [n for n in free if n not in names]


def _resolve(prob: Problem, max_nfev: int) -> Solution:
    sol = solve(prob, [prob.theta()], max_nfev, multistart=False)
    prob.values = prob.with_theta(sol.theta)
    return sol


__all__ = ["amplifier_in_fit", "amplifier_start", "carried_amplifier"]
