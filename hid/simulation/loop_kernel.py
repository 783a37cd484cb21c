"""The one stepping engine of the hybrid loop: every per-step single run of the
electromagnetic loop, every compiled tracking test and every run of the transfer-system
loop (its batches too) is a call of :func:`kernel`, one compiled function (numba; compiled
once, cached on disk) with one loop over the samples. The linear fast paths
(:mod:`hid.simulation.loop`) and the Monte-Carlo batch of the electromagnetic loop
(:mod:`hid.simulation.batch_kernel`, its own compiled loop with the draws in lockstep, on
the same step functions) do not run it; nor do the Python steps of the cases the compiled
step does not take (:meth:`hid.simulation.hybrid.HybridLoop.step`,
:class:`hid.simulation.tracking_engine.TrackingStep`).

The loop description (:func:`hid.simulation.loop.assemble`) selects the step that the loop
takes at every sample:

* the flat-state step (``modal`` False): a substructure with a Newmark-family integrator
  (predictor, corrector with the force of the same step), extrapolation, the coil-voltage
  controller, the electromagnetic actuator (exact, RK4 with a nonlinear specimen, or
  ideal) with its delay line, the specimen law, measurement noise and force feedback:
  :mod:`hid.simulation.em_step`, on the arguments of :func:`hid.simulation.compiled.stack`
  (the Monte-Carlo batch, :mod:`hid.simulation.batch_kernel`, steps its draws in lockstep
  with the same functions); in tracking mode (the amplifier block ``trk`` of the flat
  arguments not empty: :mod:`hid.simulation.tracking_compiled`) the same step without a
  substructure, its command from the reference input and the tracking amplifier's
  voltage and current clamp applied to the delayed samples
  (:func:`hid.simulation.tracking_step.track`);
* the modal step (``modal`` True): a substructure integrated by RK4, the pre-compensator,
  a designed controller (feedback, feedforward), a state-space transfer system with the
  specimen inside, converters (saturation, quantisation), noise and the force fed back
  ``m + alpha`` samples late: :func:`hid.simulation.modal_step.sample`, on the arrays of
  :class:`hid.simulation.transfer_engine.ModalLoop`.

The loop over the samples, the recorded histories ``Z`` and the divergence check (at the
end of every ``every`` samples and at the last; the step's own test of its state) are
shared. The step's arithmetic is the one of the kernels it replaced, term by term and in
the same order, so the results are theirs bit for bit (tests/simulation/test_loop_golden.py,
benchmarks/compare_loop_outputs.py): the order is part of the result
(:mod:`hid.simulation.modal_step`). The blocks are not yet composable across the two steps
(an electromagnetic actuator with a modal designed controller, converters in the
flat-state step): each step's blocks are fixed.

Speed. The modal step's block sums are inlined by numba (``inline="always"``) and its loop
constants read once, before the loop: an earlier single kernel (04083b0) called the block
sums per sample and read the constants from their arrays in every sample, with numba's
reference counts of the step's arrays (NRT_incref/NRT_decref) inside the loop, and ran
the vRTHS case 1 loop (168 674 samples, best of 7 warm calls, CPU) in 48.4 ms freshly
compiled and 43.1 ms loaded from the disk cache, against 18.7 / 18.9 ms for the two
separate loops: 2.3-2.6x slower in both, not a cache effect (one signature, the same
whether compiled or loaded; no NUMBA_* setting anywhere). This kernel: 19.2 ms against
19.4 ms for the two loops, and the electromagnetic kernel cases 203.5 / 203.8 ms and
67.4 / 67.7 ms, alternated processes; freshly compiled 19.0 ms, loaded from the cache
18.8 and 18.9 ms, one signature for both steps (benchmarks/results/loop.md for the whole
runs). The order of the arguments no longer matters (the tuples after ``Z``: 18.5-18.7 ms
against 18.8-19.0 ms); it did with the per-sample calls (04083b0's loop: 49 ms with the
tuple last, 27 ms with it first). The tracking mode (one more tuple element, a branch per
sample) left the hybrid and vRTHS cases within the machine's scatter (best of 6-12
alternated rounds: 0.985-1.086 of 8ed7eb8's speed; bench_loop's best of 5 under a load of
5.4: 0.89-1.04 by CPU time, with wall-time ratios that disagree;
benchmarks/results/loop_tracking_vs_8ed7eb8.md) and runs the tracking test 10-40 times
faster than its Python loop did (benchmarks/results/tracking.md); compiling the kernel
afresh (no disk cache) takes about 1.5 s longer (16.2-17.6 s against 11.8-16.9 s, four
runs each on the shared cores).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hid.simulation.em_step import (
    _Q,
    _command,
    _correct,
    _diverged,
    _exact,
    _force,
    _ideal,
    _predict,
    _rk4,
    _store_plant,
)
from hid.simulation.modal_step import constants, sample
from hid.simulation.tracking_step import track


@njit(cache=True)
def kernel(tr, em, modal, n0, n1, limit, every, check, keep, Z):
    """Steps n0..n1-1 of the loop; the recorded values of step k go to ``Z``. Returns the
    first step at which the loop diverged, -1 when none.

    ``modal`` selects the step (module doc): the flat state's (``em``: the state z of
    shape (1, size), the step inputs W, Kp per step, the tracking amplifier's block
    (empty: the hybrid step; :data:`hid.simulation.compiled.NO_TRACKING`), then the
    stacked arguments; Z[k]
    gets z[0, keep]; diverged when a ``check`` state passes ``limit`` or is not finite)
    or the modal one (``tr``: the modal state, force history and
    :class:`~hid.simulation.transfer_engine.ModalLoop`'s arrays with the inputs; Z[:, k]
    gets xm~, fe~, fe_in, d, u~; diverged when |xm| reaches ``limit`` or is not finite).
    Divergence is checked at the end of every ``every`` steps and at the last. The other
    tuple is a placeholder of the same types (:func:`no_modal`, :func:`no_flat`).
    """
    (z, W, kps, trk, P, Cs, Cu, cF, cg, b, wts, p, ideal, linear, ctrl, Phi, G0, G1, A, Bs,
     BF, dpar, code, sp, h, lay, n) = em
    zr, zi, hist, lr, li, cx, Wm, offs, dgain, ff, xag, nx, nf, mm, fpar, conv, cpar = tr
    o, cv = constants(offs, fpar, cpar) if modal else _NO_CONSTANTS
    dl, f, substeps, q0 = 0, 0.0, 0, 0
    if not modal:
        dl, f, substeps, q0 = int(dpar[0, 0]), dpar[0, 1], int(dpar[0, 3]), lay[_Q]
    s, ut = np.empty((1, 3 * n + 2)), np.empty((1, n))
    z1, full, q = np.zeros_like(z), np.empty((1, dl + 2)), np.empty((1, 3))
    tracking, sent = trk.shape[0] > 0, np.empty((1, dl + 2))
    for m in range(n0, n1):
        if modal:
            xm = sample(m, zr, zi, hist, lr, li, cx, Wm, o, dgain, ff, xag, nx, nf, mm, cv,
                        conv, Z)
            past = not (-limit < xm < limit)
        else:
            w = W[m - 1]
            z1[0, :] = 0.0
            if tracking:     # the command from the reference, the amplifier's block
                track(z, z1, w, kps[m], trk, ctrl, Phi, G0, G1, A, Bs, BF, dpar, code, sp, h,
                      lay, linear, full, sent, q)
            else:
                r1, r_s = _predict(z, 0, P, b, wts, p, lay, n, s, ut)
                u_c = e_int = e = 0.0
                if ideal:
                    x1, v1, i1, F1 = _ideal(z, z1, 0, r_s, h, code, sp, lay)
                else:
                    u_c, e_int, e = _command(z, 0, r_s, kps[m], ctrl, dpar, h, lay, full)
                    if linear:
                        F1 = _exact(z, 0, Phi, G0, G1, A, BF, dl, code, sp, lay, full, q)
                    else:
                        q[0, 0], q[0, 1], q[0, 2] = _rk4(0, A, Bs, BF, z[0, q0], z[0, q0 + 1],
                                                         z[0, q0 + 2], f, h, substeps,
                                                         full[0, dl + 1], full[0, dl], code, sp)
                        F1 = _force(code, sp[0], q[0, 0], q[0, 1], 0.0)
                    x1, v1, i1 = q[0, 0], q[0, 1], q[0, 2]
                    _store_plant(z1, 0, q, full, dl, lay)
                _correct(z, z1, 0, w, r1, r_s, x1, v1, i1, F1, u_c, e_int, e, Cs, Cu, cF, cg,
                         ctrl, p, lay, n, s, ut)
            for j in range(keep.shape[0]):
                Z[m, j] = z[0, keep[j]]
            past = _diverged(z, 0, check, limit)
        if past and ((m + 1) % every == 0 or m == n1 - 1):
            return m
    return -1


#: :func:`~hid.simulation.modal_step.constants` of the flat-state step (unused)
_NO_CONSTANTS = ((0, 0, 0, 0, 0, 0),
                 (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, False, 0.0, 0.0, False))


def no_flat() -> tuple:
    """The flat-state arguments of :func:`kernel` when it runs the modal step: empty
    arrays of the types of :func:`hid.simulation.compiled.stack`'s (one compilation)."""
    if not _PLACEHOLDERS.get("flat"):
        e1, e2, e3 = np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0, 0))
        _PLACEHOLDERS["flat"] = (e2, e2, e1, e1, e3, e3, e3, e2, e2, e2, e2, 0, False, False,
                                 e2, e3, e2, e2, e3, e2, e2, e2, 0, e2, 0.0,
                                 np.zeros(0, np.int64), 0)
    return _PLACEHOLDERS["flat"]


def no_modal() -> tuple:
    """The modal arguments of :func:`kernel` when it runs the flat-state step: empty arrays
    of the types of :class:`~hid.simulation.transfer_engine.ModalLoop`'s."""
    if not _PLACEHOLDERS.get("modal"):
        e = np.zeros(0)
        _PLACEHOLDERS["modal"] = (e, e, e, e, e, np.zeros(0, bool), np.zeros((0, 2, 2)),
                                  np.zeros(1, np.int64), e, False, e, e, e, 0, e, False, e)
    return _PLACEHOLDERS["modal"]


_PLACEHOLDERS: dict = {}
