"""The tracking run on the one compiled engine: :func:`hid.simulation.loop_kernel.kernel`'s
flat-state step in tracking mode (:mod:`hid.simulation.tracking_step`) on the arguments of
a :class:`~hid.simulation.tracking_engine.TrackingStep`, the types of
:func:`hid.simulation.compiled.arguments` (one compiled signature for the hybrid loop and
the tracking test). The tracking loop has no substructure: its predictor and corrector are
zero maps of one DOF, which the tracking step does not read. Only the histories' slots
are recorded (nine columns; :data:`NOW`, :data:`OUT`), not the whole flat state.
"""

from __future__ import annotations

import math

import numpy as np

from hid.simulation.compiled import _layout, _specimen_params, controller_array, stack


def arguments(step) -> tuple:
    """The kernel's arrays and scalars for the tracking loop ``step`` (a TrackingStep):
    those of :func:`hid.simulation.compiled.arguments` (the delay line's G_v slot 1: it
    holds volts, tracking_step's doc), and the amplifier block."""
    d, n = step.dact, 1
    ns = 3 * n + 2
    code, sp = _specimen_params(step.spec)
    act = (d.Phi, d.G0, d.G1, d.A, d.B_s, d.B_F, np.array([d.d, d.f, 1.0, d.substeps], float))
    zero = (np.zeros((n, ns)), np.zeros((3 * n + 1, ns)), np.zeros((3 * n + 1, n)),
            np.zeros(3 * n + 1), np.zeros(3 * n + 1), np.zeros(n), np.ones(1))
    return (*zero, 0, False, bool(step.linear), controller_array(step.ctrl, step.R, step.Bl),
            *act, code, sp, d.h, _layout(step), n)


def inputs(r: np.ndarray, noise_x=None, noise_F=None) -> np.ndarray:
    """The N steps' inputs: (r_m-1, noise on x_m, noise on F_m), m = 1..N."""
    N = len(r)
    W = np.zeros((N, 3))
    W[:, 0] = r
    if noise_x is not None:
        W[:N - 1, 1] = noise_x[1:]
    if noise_F is not None:
        W[:N - 1, 2] = noise_F[1:]
    return W


def initial(step, nx0: float = 0.0, nF0: float = 0.0) -> np.ndarray:
    """The flat state at t_0: at rest (the compiled step's specimens have no memory)."""
    L, z = step.lay, np.zeros(step.lay.size)
    F = step.spec.force(0.0, 0.0, 0.0)
    z[L.idx("F")] = F
    z[L.idx("x_meas")], z[L.idx("F_meas")] = 0.0 + nx0, F + nF0
    z[L.idx("F_fb")] = z[L.idx("F_meas")]
    return z


#: the histories of a tracking run
KEYS = ("x", "v", "a", "i", "F", "x_meas", "F_meas", "u_coil", "u_demand", "i_demand")
#: the recorded slots: the state at t_n (row n), the voltages of the step out of it (row
#: n + 1); tracking_engine's module doc
NOW = (("x", "x"), ("v", "v_act"), ("a", "a"), ("i", "i"), ("F", "F"), ("x_meas", "x_meas"),
       ("F_meas", "F_meas"))
OUT = (("u_coil", "u_coil"), ("u_demand", "r_sent"))


def run_compiled(step, r: np.ndarray, noise_x=None, noise_F=None, limit: float = math.inf
                 ) -> tuple[dict[str, np.ndarray], int | None]:
    """As :meth:`TrackingStep.run`, compiled: (histories, index of divergence or None)."""
    from hid.simulation.loop_kernel import kernel, no_modal

    L, N = step.lay, len(r)
    W = inputs(r, noise_x, noise_F)
    z0 = initial(step, 0.0 if noise_x is None else float(noise_x[0]),
                 0.0 if noise_F is None else float(noise_F[0]))
    keep = np.array([L.idx(name) for _, name in NOW + OUT], np.int64)
    check = np.array([L.idx("x")], np.int64)
    Z = np.empty((N + 1, len(keep)))
    z = z0[None, :].copy()
    Z[0] = z0[keep]
    em = (z, W, np.full(N + 1, float(step.ctrl.kp)), step.amp.params(step.dact.G_v),
          *stack([arguments(step)]))
    k = int(kernel(no_modal(), em, False, 1, N, float(limit), 1, check, keep, Z))
    diverged = k >= 0    # every sample checked (x_0 = 0 is never past the limit)
    k = N - 1 if k < 0 else k
    kernel(no_modal(), em, False, k + 1, k + 2, math.inf, 1, check, keep, Z)
    H = {key: Z[:k + 1, j].copy() for j, (key, _) in enumerate(NOW)}
    H.update({key: Z[1:k + 2, len(NOW) + j].copy() for j, (key, _) in enumerate(OUT)})
    H["i_demand"] = (H["u_demand"] - step.Bl * H["v"]) / step.R
    return {key: H[key] for key in KEYS}, (k if diverged else None)
