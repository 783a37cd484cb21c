"""The voltage-mode actuator as a state space with any coil: the states every simulated
loop steps.

:meth:`hid.models.electromagnetic.EMActuator.state_space` has the three states
``[x, x', i]`` of the plain coil ``R + L s``. A fitted lossy coil
(:func:`hid.models.coil.coil_impedance`: L2R2, LK, L2R2K, semi-inductance) has a loss
branch ``Z_b(s)`` in series with ``R + L s``; its realisation
(:meth:`~hid.models.coil.CoilImpedance.branch_state_space`, ``z' = A_b z + B_b i``,
``v_b = C_b z + D_b i``) adds the states z after i (section 3.4's equations with the
branch voltage in the coil circuit)::

    m x'' + c x' + k x = Bl i - F
    L di/dt = G_v s - Bl x' - (R + D_b) i - C_b z
    z'      = A_b z + B_b i

States ``[x, x', i, z]``, inputs ``[stimulus, F]``, outputs ``[x, x', x'', i]`` as
:meth:`EMActuator.state_space`. For the plain coil this *is* that state space (no
branch). The L2R2 branch is exact (one state: the current of the L2 branch); a
``sqrt(s)`` term is Oustaloup's rational approximation (:data:`hid.models.coil.BAND_HZ`).

Suspension creep is not in the state space: the LOG model of Knudsen and Jensen
(``1/k(w) = (1/k)(1 - lambda log10(jw/w_ref))``) is not rational in s and has no finite
state; the suspension is then its stiffness ``k`` at the reference frequency.
:func:`simulation_notes` says in words what a simulation models and what it does not.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hid.models.coil import BAND_HZ, ERROR_BAND_HZ, SQRT_ERROR, coil_impedance
from hid.models.electromagnetic import CREEP_REF_HZ, EMActuator


def plain_part(act: EMActuator) -> EMActuator:
    """``act`` with the plain coil ``R + L s`` and no creep (the three-state model)."""
    return replace(act, L2=None, R2=None, K_s=None, K_e=None, creep=None)


def voltage_state_space(act: EMActuator) -> tuple[np.ndarray, ...]:
    """Continuous (A, B, C, D) of the voltage-mode actuator with its coil's loss branch.

    Parameters
    ----------
    act : EMActuator
        The actuator (any coil model; creep is not modelled, see the module doc).

    Returns
    -------
    tuple of numpy.ndarray
        A (3 + n_b, 3 + n_b), B (3 + n_b, 2) with inputs [stimulus, interface force F],
        C (4, 3 + n_b) and D (4, 2) with outputs [x, x', x'', i]; n_b is the number of
        branch states (0 for the plain coil).
    """
    A3, B3, C3, D3 = plain_part(act).state_space("voltage")
    coil = coil_impedance(act)
    if coil.plain:
        return A3, B3, C3, D3
    Ab, Bb, Cb, Db = coil.branch_state_space()
    nb = Ab.shape[0]
    n = 3 + nb
    A = np.zeros((n, n))
    A[:3, :3] = A3
    A[2, 2] -= Db / act.L
    A[2, 3:] = -Cb[0] / act.L
    A[3:, 2] = Bb[:, 0]
    A[3:, 3:] = Ab
    B = np.zeros((n, 2))
    B[:3] = B3
    C = np.zeros((4, n))
    C[:, :3] = C3
    C[2] = A[1]
    return A, B, C, D3


def branch_states(act: EMActuator) -> int:
    """How many states the coil's loss branch adds to ``[x, x', i]`` (0: plain coil)."""
    coil = coil_impedance(act)
    return 0 if coil.plain else coil.branch_state_space()[0].shape[0]


def simulation_notes(act: EMActuator, f_ic: float | None = None) -> list[str]:
    """What a time-domain run of ``act`` models of its coil and suspension, in words.

    Empty for the plain coil without creep. A lossy coil says how many states its loss
    branch adds (and, for a ``sqrt(s)`` term, the Oustaloup band and error); creep says
    that it is not simulated and what is used instead; a fitted current-amplifier
    bandwidth ``f_ic`` (Hz, :mod:`hid.models.current_amp`) that the voltage-mode run has
    no current amplifier in it.
    """
    notes = []
    if f_ic is not None and np.isfinite(f_ic):
        notes.append(f"the current amplifier's fitted bandwidth (f_ic = {f_ic:.4g} Hz) is not "
                     "in this run: the simulated loop drives the coil in voltage mode")
    coil = coil_impedance(act)
    if not coil.plain:
        nb = branch_states(act)
        text = (f"the fitted {coil.model} coil is simulated with its loss branch "
                f"({nb} extra state{'s' if nb != 1 else ''} after the coil current")
        if coil.exact:
            notes.append(text + ", exact)")
        else:
            notes.append(text + f"; its sqrt(s) term as Oustaloup's rational approximation "
                         f"over {BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz, within {SQRT_ERROR:.0%} of "
                         f"sqrt(jw) over {ERROR_BAND_HZ[0]:g}-{ERROR_BAND_HZ[1]:g} Hz)")
    if act.creep:
        notes.append(f"the suspension's creep (LOG model, lambda = {act.creep:.3g}) is NOT "
                     "simulated: it is not rational in s and has no finite state; the "
                     f"suspension is its stiffness k = {act.k:.6g} N/m at {CREEP_REF_HZ:g} Hz "
                     "(a rational creep model, such as a standard linear solid, could be a "
                     "state; hid fits the LOG model only)")
    return notes


__all__ = ["voltage_state_space", "branch_states", "simulation_notes", "plain_part"]
