"""The tracking run on the one compiled engine: :func:`hid.simulation.loop_kernel.kernel`'s
flat-state step in tracking mode (:mod:`hid.simulation.tracking_step`) on the arguments of
a :class:`~hid.simulation.tracking_engine.TrackingStep`, the types of
:func:`hid.simulation.compiled.arguments` (one compiled signature for the hybrid loop and
the tracking test). The tracking loop has no substructure: its predictor and corrector are
zero maps of one DOF, which the tracking step does not read.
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


def run_compiled(step, W: np.ndarray, z0: np.ndarray, limit: float
                 ) -> tuple[np.ndarray, int]:
    """As :meth:`TrackingStep.run`, compiled: (states at t_0 .. t_k+1, k)."""
    from hid.simulation.loop_kernel import kernel, no_modal

    N, size = len(W), step.lay.size
    kps = np.full(N + 1, float(step.ctrl.kp))
    keep = np.arange(size, dtype=np.int64)
    check = np.array([step.lay.idx("x")], np.int64)
    Z = np.empty((N + 1, size))
    z = z0[None, :].copy()
    Z[0] = z0
    em = (z, np.ascontiguousarray(W, float), kps, step.amp.params(step.dact.G_v),
          *stack([arguments(step)]))
    k = int(kernel(no_modal(), em, False, 1, N, float(limit), 1, check, keep, Z))
    k = N - 1 if k < 0 else k
    kernel(no_modal(), em, False, k + 1, k + 2, math.inf, 1, check, keep, Z)
    return Z[:k + 2], k
