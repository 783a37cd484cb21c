"""The one hybrid loop: assemble a :class:`~hid.models.loop_blocks.LoopDescription` into its
stepping form, and the loop's one stability analysis.

:func:`assemble` turns the description into the loop that runs it:

* a substructure with a Newmark-family integrator and the electromagnetic actuator (or an
  ideal one): the flat-state step of :class:`hid.simulation.hybrid.HybridLoop` (target from
  the predictor, force fed back into the corrector of the same step);
* a substructure integrated by RK4 with a state-space transfer system and a designed
  controller: a :class:`~hid.simulation.rths_loop.LoopSetup` (the force fed back
  ``delay_samples`` late), run by the compiled engine of
  :mod:`hid.simulation.transfer_engine`;
* no substructure (a tracking test) with the electromagnetic actuator: a
  :class:`TrackingLoop` (the actuator discretised with the specimen folded in, and the
  controller), run by :func:`hid.simulation.tracking_engine.run_tracking` on the same
  flat-state step (its command from the reference, the amplifier's clamps a block of
  the step).

The linear fast path is one for all of them: the blocked LTI kernel
:func:`hid.simulation.hybrid.run_lti` runs the electromagnetic loop with a linear specimen
and, through :func:`hid.simulation.rths_linear.run_transfer`, the transfer-system loop
without converters. The per-step engine is one, compiled by numba:
:func:`hid.simulation.loop_kernel.kernel`, whose step the loop selects: the flat-state step
of :class:`~hid.simulation.hybrid.HybridLoop` (:mod:`hid.simulation.em_step`, driven by
:mod:`hid.simulation.compiled`) for the Newmark-family loop with the electromagnetic
actuator and, in tracking mode (:mod:`hid.simulation.tracking_step`, driven by
:mod:`hid.simulation.tracking_compiled`), for the tracking test, or the modal step
(:mod:`hid.simulation.modal_step`, driven by :mod:`hid.simulation.transfer_engine`) for
the RK4 loop with a state-space transfer system,
converters and quantisation. The Monte-Carlo batch of the electromagnetic loop
(:mod:`hid.simulation.batch_kernel`) steps its draws in lockstep with the same step
functions; a batch of transfer-system runs is the engine once per run. Each step keeps
the arithmetic of the kernel it replaced, in the same order (the designed vRTHS
controller's loop turns any other order into 5e-6 of its peak).

Stability is one analysis for all of them: the loop without noise, converters and
saturation is a linear map ``z' = A z + B w`` of its flat state, read off the loop's own
step by :func:`linear_map` (the step applied to unit vectors); :func:`loop_radius` is the
spectral radius of A and :func:`critical_delay` the added delay at which it reaches 1
(bisection on the description's delay, :meth:`LoopDescription.with_delay`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.errors import SimulationError
from hid.models.loop_blocks import RK4, Controller, LoopDescription, StateSpace, Substructure
from hid.simulation.actuator import discretize
from hid.simulation.controller import ControllerSpec, tracking_loop_matrix
from hid.simulation.hybrid import HybridLoop
from hid.simulation.integrators import Stepper
from hid.simulation.loop_linear import linear_map, spectral_radius
from hid.simulation.rk4 import linear_rk4
from hid.simulation.rths_loop import Converters, DiscreteSS, LoopSetup, zoh
from hid.simulation.rths_stability import closed_loop_matrix

#: the bisection of the critical delay stops at this width (s)
DELAY_XTOL = 1e-9
#: the critical delay is searched up to this many seconds of added delay
DELAY_MAX = 1.0
#: whole samples of added delay scanned one by one before the delay doubles
SCAN_SAMPLES = 64


# -- assembly ---------------------------------------------------------------------------

@dataclass(frozen=True)
class TrackingLoop:
    """A tracking test's loop: the discretised actuator (specimen folded in when linear),
    the controller, the specimen and the coil's R and Bl."""

    dact: object
    ctrl: object
    specimen: object
    R: float
    Bl: float


def controller_spec(c: Controller, k_i: float = 0.0):
    """The coil-voltage law of the description (a ControllerSpec)."""
    return ControllerSpec(c.scheme, c.kp, c.ki, c.kd, c.k_ff, k_i, c.u_max)


def _discrete_actuator(desc: LoopDescription, dt: float):
    act, lin = desc.transfer.actuator, desc.specimen.linear()
    if lin is None:
        return discretize(act, dt, desc.transfer.delay)
    return discretize(act, dt, desc.transfer.delay, K=lin.K, C=lin.C, M=lin.M)


def assemble(desc: LoopDescription):
    """The runnable loop of ``desc``: HybridLoop, LoopSetup or TrackingLoop (module doc)."""
    kind = desc.transfer.kind
    if desc.substructure is None:
        if kind != "electromagnetic":
            raise SimulationError("transfer: a tracking test runs the electromagnetic actuator")
        act = desc.transfer.actuator
        return TrackingLoop(_discrete_actuator(desc, desc.h), controller_spec(desc.controller),
                            desc.specimen, act.R, act.Bl)
    if desc.substructure.integrator == RK4 or kind == "state_space":
        return _assemble_transfer(desc)
    return _assemble_em(desc)


def _assemble_em(desc: LoopDescription):
    sub, h = desc.substructure, desc.h
    stepper = Stepper(sub.integrator, sub.M, sub.C, sub.K, sub.b, sub.stiffness, h)
    em = desc.transfer.kind == "electromagnetic"
    if not em and desc.transfer.kind != "ideal":
        raise SimulationError("transfer: a Newmark-family substructure runs the "
                              "electromagnetic actuator or an ideal one")
    dact = _discrete_actuator(desc, h) if em else None
    R, Bl = (desc.transfer.actuator.R, desc.transfer.actuator.Bl) if em else (1.0, 1.0)
    ctrl = controller_spec(desc.controller, desc.feedback.k_i)
    M_load = sub.M if sub.M_load is None else sub.M_load
    return HybridLoop(stepper, M_load, sub.r, dact, desc.specimen, ctrl, R, Bl,
                      desc.command.extrapolation, desc.command.lead,
                      linear_specimen=desc.specimen.linear() is not None,
                      schedule=desc.schedule)


def substructure_ss(sub: Substructure) -> tuple[np.ndarray, np.ndarray]:
    """z = [x, v], inputs [a_g, f]: M x'' + C x' + K x = -M_load r a_g - b f."""
    n = sub.n
    Minv = np.linalg.inv(sub.M)
    M_load = sub.M if sub.M_load is None else sub.M_load
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ sub.K, -Minv @ sub.C]])
    B = np.zeros((2 * n, 2))
    B[n:, 0] = -Minv @ M_load @ sub.r
    B[n:, 1] = -Minv @ sub.b
    return A, B


def numerical_rk4(sub: Substructure, h: float):
    """(Phi, G0, Gm, G1) of one classical RK4 step of the substructure (inputs a_g, f)."""
    return linear_rk4(*substructure_ss(sub), h)


def numerical_block(sub: Substructure, h: float, rk=None):
    """f (held over the step) -> [target b.x, x, v], one RK4 step per sample."""
    Phi, G0, Gm, G1 = rk or numerical_rk4(sub, h)
    n2 = Phi.shape[0]
    C = np.vstack([np.r_[sub.b, np.zeros(sub.n)], np.eye(n2)])
    return DiscreteSS.make(Phi, (G0 + Gm + G1)[:, 1], C, np.zeros(n2 + 1))


def _discrete(b: StateSpace | None, h: float, default: float | None = None):
    """A description block as the modal loop's DiscreteSS (ZOH when continuous)."""
    if b is None:
        return None if default is None else DiscreteSS.gain(default)
    if b.dt is None:
        return zoh(b.A, b.B, b.C, b.D, h)
    if abs(b.dt - h) > 1e-12 * h:
        raise SimulationError(f"a discrete block at dt = {b.dt:g} s cannot run at {h:g} s")
    if b.order == 0:
        return DiscreteSS.gain(float(b.D[0, 0]))
    return DiscreteSS.make(b.A, b.B, b.C, b.D)


def _assemble_transfer(desc: LoopDescription, rk=None):
    c, lab, h = desc.controller, desc.lab, desc.h
    if desc.transfer.kind != "state_space" or not c.designed:
        raise SimulationError("transfer: an RK4 substructure runs a state-space transfer "
                              "system with a designed controller (feedback block)")
    conv = Converters(lab.bits, lab.range_v) if lab.converters else None
    return LoopSetup(h, _discrete(desc.transfer.plant, h),
                     numerical_block(desc.substructure, h, rk),
                     _discrete(desc.command.pre, h, 1.0), _discrete(c.feedback, h),
                     _discrete(c.feedforward, h), conv, lab.disp_v, lab.force_v,
                     desc.feedback.delay_samples)


# -- stability (every loop) -------------------------------------------------------------

def loop_matrix(loop) -> np.ndarray:
    """The state-transition matrix of an assembled loop without noise and converters."""
    if isinstance(loop, HybridLoop):
        return loop.lti()[0]
    if isinstance(loop, TrackingLoop):
        return tracking_loop_matrix(loop)
    return closed_loop_matrix(loop)


def loop_radius(desc_or_loop) -> float:
    """Spectral radius of the sampled linear loop (a description or an assembled loop)."""
    loop = (assemble(desc_or_loop) if isinstance(desc_or_loop, LoopDescription)
            else desc_or_loop)
    return spectral_radius(loop_matrix(loop))


def critical_delay(desc: LoopDescription, hi: float = DELAY_MAX,
                   xtol: float = DELAY_XTOL) -> float:
    """The smallest added delay (s) at which the sampled loop's spectral radius reaches 1.

    0 for a loop already unstable, inf when no delay up to ``hi`` destabilises it. The
    delay sits where :meth:`LoopDescription.with_delay` puts it (the EM actuator's command,
    else the force fed back, fractional samples by linear interpolation). Stability need
    not be monotonic in the delay (a loop can be unstable over a window of delays only),
    so the first SCAN_SAMPLES whole samples are scanned one by one, then the delay doubles;
    the first unstable bracket is bisected.
    """
    def stable(extra: float) -> bool:
        return loop_radius(desc.with_delay(extra)) < 1.0

    if not stable(0.0):
        return 0.0
    grid = [k * desc.h for k in range(1, SCAN_SAMPLES + 1)]
    while grid[-1] < hi:
        grid.append(min(2.0 * grid[-1], hi))
    lo = 0.0
    for tau in grid:
        if not stable(tau):
            return _bisect(stable, lo, tau, xtol)
        lo = tau
    return float("inf")


def _bisect(stable, lo: float, hi: float, xtol: float) -> float:
    while hi - lo > xtol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return 0.5 * (lo + hi)


__all__ = ["assemble", "loop_matrix", "loop_radius", "critical_delay", "linear_map",
           "spectral_radius", "TrackingLoop", "substructure_ss", "numerical_rk4",
           "numerical_block", "controller_spec"]
