"""Three ways to fill in the one loop description (:mod:`hid.models.loop_blocks`).

* :func:`hybrid_description`: the electromagnetic hybrid run of
  :func:`hid.simulation.simulate.simulate` (structure file, identified actuator or an
  ideal one, the coil-voltage law, I-modification, extrapolation, a gain schedule);
* :func:`transfer_description` and :func:`vrths_description`: the transfer-system run of
  :func:`hid.simulation.simulate_transfer.simulate_transfer` and a case of the vRTHS
  benchmark (RK4 substructure, a linear plant, a ``hid.controller/1`` controller,
  converters and the force delay);
* :func:`tracking_description`: the tracking test of
  :func:`hid.simulation.tracking.simulate_tracking` (no substructure).

:func:`hid.simulation.loop.assemble` turns each into the loop that runs it.
"""

from __future__ import annotations

import numpy as np

from hid.models.loop_blocks import (
    RK4,
    Command,
    Controller,
    ForceFeedback,
    Lab,
    LoopDescription,
    StateSpace,
    Substructure,
    Transfer,
)


def _law(ctrl) -> Controller:
    """The description's controller from a ControllerSpec (the coil-voltage law)."""
    return Controller(ctrl.scheme, ctrl.kp, ctrl.ki, ctrl.kd, ctrl.k_ff, ctrl.u_max)


def hybrid_description(act, structure, specimen, ctrl, integ, dt: float,
                       extrapolation: int = 0, lead: float = 0.0, delay: float | None = None,
                       schedule=None) -> LoopDescription:
    """The electromagnetic hybrid loop (``act`` None: an ideal actuator).

    ``ctrl`` is a ControllerSpec (its k_i is the I-modification of the force fed back),
    ``integ`` an IntegratorSpec, ``delay`` the command delay (None: the actuator's
    tau_xs_v), ``schedule`` a gain schedule (hid.simulation.schedule) or None.
    """
    M, C, K_num = structure.numerical()
    sub = Substructure(M, C, K_num, structure.physical_vector(), structure.r, integ,
                       stiffness=specimen.initial_stiffness)
    transfer = (Transfer("ideal") if act is None else
                Transfer("electromagnetic", act, "voltage", delay))
    return LoopDescription(dt, transfer, _law(ctrl), sub, Command(extrapolation, lead),
                           specimen, Lab(), ForceFeedback(k_i=ctrl.k_i), schedule)


def tracking_description(act, specimen, ctrl, dt: float, delay: float | None = None
                         ) -> LoopDescription:
    """The tracking test: the actuator alone following a reference (no substructure)."""
    return LoopDescription(dt, Transfer("electromagnetic", act, "voltage", delay), _law(ctrl),
                           None, Command(), specimen, Lab(), ForceFeedback(k_i=ctrl.k_i))


def _designed(tfctrl, h: float) -> tuple[Command, Controller]:
    """Pre-compensator, feedback and feedforward of a TFController, discrete at h."""
    pre, fb, ff = tfctrl.discrete(h)

    def ss(b):
        return None if b is None else StateSpace(b.A, b.B, b.C, b.D, h)

    return Command(pre=ss(pre)), Controller(feedback=ss(fb), feedforward=ss(ff),
                                            name=tfctrl.name)


def _lab(converters, disp_v: float, force_v: float) -> Lab:
    """The description's lab from a rths_loop.Converters (or None) and the sensor factors."""
    if converters is None:
        return Lab(disp_v=disp_v, force_v=force_v)
    return Lab(converters.bits, converters.range_v, disp_v, force_v)


def transfer_description(ts, tfctrl, Mn, Cn, Kn, b, M, r, dt: float, lab) -> LoopDescription:
    """The transfer-system run: substructure (Mn, Cn, Kn; ground load ``-M r a_g``) by RK4,
    the TransferSystem ``ts``, the TFController ``tfctrl`` and a simulate_transfer Lab."""
    sub = Substructure(Mn, Cn, Kn, b, r, RK4, M_load=M)
    plant = StateSpace(ts.A, ts.B, ts.C, np.zeros((2, 1)))
    command, controller = _designed(tfctrl, dt)
    return LoopDescription(dt, Transfer("state_space", plant=plant, name=ts.name), controller,
                           sub, command, None,
                           _lab(lab.converters, lab.disp_v, lab.force_v),
                           ForceFeedback(delay_samples=lab.force_delay_samples))


def vrths_substructure(model) -> Substructure:
    """The case's numerical substructure (the specimen at floor 1 removed), by RK4."""
    num = model.num
    b = np.zeros(num.n)
    b[0] = 1.0
    return Substructure(num.M, num.C, num.K, b, np.ones(num.n), RK4, M_load=model.ref.M)


def vrths_description(model, tfctrl, defn: dict, realism) -> LoopDescription:
    """A case of the vRTHS benchmark (a vrths.CaseModel) with a controller and its lab."""
    from hid.simulation.rths_loop import Converters

    sub = vrths_substructure(model)
    if model.transfer is not None:
        t = model.transfer
        plant = StateSpace(t.A, t.B, t.C, np.zeros((2, 1)))
    else:
        A, B, C, D = model.plant.ss()
        plant = StateSpace(A, B, C[[0, 2]], D[[0, 2]])
    command, controller = _designed(tfctrl, model.h)
    conv = (Converters(int(defn["converters"]["bits"]), float(defn["converters"]["range_v"]))
            if realism.converters else None)
    base = float(defn["loop"]["force_delay_samples"]) if realism.force_delay else 0.0
    lab = _lab(conv, float(defn["sensors"]["displacement_m_per_v"]),
               float(defn["sensors"]["force_n_per_v"]))
    return LoopDescription(model.h, Transfer("state_space", plant=plant), controller, sub,
                           command, None, lab,
                           ForceFeedback(delay_samples=base + realism.extra_delay / model.h))
