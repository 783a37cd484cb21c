"""One description of a hybrid (or tracking) loop, as blocks.

hid had two hybrid loops, each with its own way of saying what is in it: the
electromagnetic one (``hid.simulation.simulate``: a Newmark-family integrator, the
identified voice-coil actuator, the coil-voltage control law) and the transfer-system one
(``hid.simulation.simulate_transfer`` and the vRTHS benchmark: RK4, a linear plant,
transfer-function controller blocks, converters). Both are the same loop of blocks; this
module is that loop as data, and the three ways of running it (a hybrid run, a vRTHS case,
a tracking test) are three ways of filling it in (:mod:`hid.simulation.loop_builders`).
:mod:`hid.simulation.loop` assembles it and serves its stability analysis.

One controller step h, from t_k to t_k+1::

    substructure    M x'' + C x' + K x = -M_load r a_g - b f_fb        (numerical part)
                    target d = b . x  (its integrator's predictor, or the state at k)
    command         r = PRE(extrapolate(d; order, lead))
    controller      u = law(r, x_m, F_m)     P, PI, PID, lead, feedforward, dynamic FF
                      or FB(r - x_m) + FF(r)  a designed discrete controller (state space)
                    u clipped at u_max (amplifier limit)
    converters      D/A of u; A/D of x_m, F_m (+-range, bits); sensor noise added first
    transfer        u -> x, F (delayed by the transfer's delay): the identified EM actuator
                    (amplifier in voltage mode, delay d + f samples, exact ZOH), a
                    servo-hydraulic plant, or any linear system (continuous or discrete)
    specimen        F = f(x, x', x'') linear (folded into the transfer), or a nonlinear
                    restoring force (stiffening, contact, friction, Bouc-Wen)
    force feedback  f_fb = F_m (delayed by delay_samples) + K_I (d - x_m)  (I-modification)

With ``substructure`` None the loop is a tracking test: the transfer system follows a
given reference, nothing is fed back.

Everything here is in SI and plain data (no simulation objects): the description can be
written to a plan file, compared, and rebuilt into a runnable loop by
:func:`hid.simulation.loop.assemble`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hid.errors import SimulationError

#: integrators of the numerical substructure: the Newmark family of
#: hid.simulation.integrators (by name), or "rk4" (classical, linear form)
RK4 = "rk4"
#: kinds of transfer system
TRANSFER_KINDS = ("electromagnetic", "state_space", "ideal")


@dataclass(frozen=True)
class StateSpace:
    """``x' = A x + B u`` (continuous, ``dt`` None) or ``x+ = A x + B u`` (step ``dt``);
    ``y = C x + D u``; single input, one or more outputs."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float | None = None

    @classmethod
    def make(cls, A, B, C, D, dt: float | None = None) -> StateSpace:
        """Shapes normalised: A (n, n), B (n, 1), C (p, n), D (p, 1)."""
        A = np.atleast_2d(np.asarray(A, float)) if np.size(A) else np.zeros((0, 0))
        n = A.shape[0]
        B = np.asarray(B, float).reshape(n, 1)
        D = np.atleast_1d(np.asarray(D, float))
        C = np.asarray(C, float).reshape(len(D.ravel()) if n == 0 else -1, n)
        return cls(A, B, C, D.reshape(C.shape[0], 1), dt)

    @classmethod
    def gain(cls, k: float, dt: float | None = None) -> StateSpace:
        """A static gain (no state)."""
        return cls(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[k]]), dt)

    @property
    def order(self) -> int:
        return self.A.shape[0]


@dataclass(frozen=True)
class Substructure:
    """The numerical substructure (the physical part already removed) and its integrator.

    ``b``: the physical vector (the target is ``b . x``; the fed-back force enters as
    ``-b f``). ``r``: the influence vector of the ground acceleration, whose load is
    ``-M_load r a_g`` (``M_load`` None: ``M``; the vRTHS partition keeps the whole
    structure's mass there). ``stiffness``: the physical stiffness an implicit integrator
    assumes (the specimen's initial stiffness).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    b: np.ndarray
    r: np.ndarray
    integrator: Any = "caa"     # a name, an IntegratorSpec (hid.simulation), or RK4
    M_load: np.ndarray | None = None
    stiffness: float = 0.0

    @property
    def n(self) -> int:
        return len(self.b)


@dataclass(frozen=True)
class Command:
    """Command processing: Lagrange extrapolation of the target (``order`` samples back,
    to ``lead`` seconds ahead) and a pre-compensator on it (None: unity)."""

    extrapolation: int = 0
    lead: float = 0.0
    pre: StateSpace | None = None


@dataclass(frozen=True)
class Controller:
    """The controller: a control law with gains, or a designed discrete controller.

    The law (``feedback`` None): ``scheme`` (none, ff_r, ff_x, ff_if: the feedforward of
    hid.models.control), proportional ``kp``, PID ``ki``, ``kd`` and feedforward ``k_ff``,
    in coil volts per metre (per m s, per m/s). A designed controller: ``u = FB(r - x_m) +
    FF(r)`` with ``feedback`` and ``feedforward`` state spaces (a lead, a dynamic
    feedforward, any discrete design). ``u_max``: the amplifier's limit (saturation).
    """

    scheme: str = "none"
    kp: float = 0.0
    ki: float = 0.0
    kd: float = 0.0
    k_ff: float = 0.0
    u_max: float | None = None
    feedback: StateSpace | None = None
    feedforward: StateSpace | None = None
    name: str = ""

    @property
    def designed(self) -> bool:
        """Whether this is a designed (state-space) controller rather than the law."""
        return self.feedback is not None


@dataclass(frozen=True)
class Transfer:
    """The transfer system from the command to the specimen's displacement and force.

    ``electromagnetic``: the identified actuator (an EMActuator, amplifier in voltage
    mode) with the command delay ``delay`` (s; None: its tau_xs_v). ``state_space``: the
    ``plant`` u -> [x_m, F_m] (continuous, sampled by ZOH, or already discrete); a
    servo-hydraulic plant or any identified linear system. ``ideal``: perfect tracking.
    """

    kind: str = "ideal"
    actuator: Any = None
    amplifier: str = "voltage"
    delay: float | None = None
    plant: StateSpace | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in TRANSFER_KINDS:
            raise SimulationError(f"transfer kind '{self.kind}': use one of "
                                  f"{', '.join(TRANSFER_KINDS)}")


@dataclass(frozen=True)
class Lab:
    """Converters, sensor factors, sensor noise and hardware limits.

    ``bits``, ``range_v``: the A/D and D/A (None: ideal converters); ``disp_v``,
    ``force_v``: m per V and N per V of the channels; ``noise_x``, ``noise_F``: sensor
    noise (rms, SI) drawn with ``seed``; ``limits``: hardware limits (a HardwareLimits).
    """

    bits: int | None = None
    range_v: float | None = None
    disp_v: float = 1.0
    force_v: float = 1.0
    noise_x: float = 0.0
    noise_F: float = 0.0
    seed: int = 0
    limits: Any = None

    @property
    def converters(self) -> bool:
        return self.bits is not None


@dataclass(frozen=True)
class ForceFeedback:
    """What the substructure is given: the measured force, ``delay_samples`` (whole and
    fraction, linear interpolation) late, plus the I-modification ``k_i (d - x_m)`` (N/m)."""

    k_i: float = 0.0
    delay_samples: float = 0.0


@dataclass(frozen=True)
class LoopDescription:
    """A hybrid loop (``substructure`` given) or a tracking test (None), block by block.

    ``specimen``: an object of hid.models.nonlinear (``force``, ``initial_stiffness``,
    ``linear``), or None when the transfer system's plant already holds it (a
    transfer-system file's [specimen]). ``schedule``: a gain schedule of Kp and k_ff
    (hid.simulation.schedule), None for fixed gains.
    """

    h: float
    transfer: Transfer
    controller: Controller = Controller()
    substructure: Substructure | None = None
    command: Command = Command()
    specimen: Any = None
    lab: Lab = Lab()
    feedback: ForceFeedback = ForceFeedback()
    schedule: Any = None

    @property
    def role(self) -> str:
        """``hybrid`` or ``tracking``."""
        return "tracking" if self.substructure is None else "hybrid"

    def with_delay(self, extra: float) -> LoopDescription:
        """The same loop with ``extra`` seconds more delay, where its delay sits: on the
        electromagnetic command (the amplifier input), else on the force fed back."""
        if self.transfer.kind == "electromagnetic":
            base = self.transfer.delay
            if base is None:
                base = self.transfer.actuator.delay("xs_v")
            return replace(self, transfer=replace(self.transfer, delay=base + extra))
        fb = self.feedback
        return replace(self, feedback=replace(fb, delay_samples=fb.delay_samples
                                              + extra / self.h))
