"""The rig's hard limits where the hardware enforces them: the amplifier's current limit and
the stroke's end stops (the hybrid run of :func:`hid.simulation.simulate.simulate`).

**Current limit** (voltage-mode amplifier): the amplifier cannot drive more than ``I`` A.
When the coil current reaches +-I and the coil voltage would push it further, the
amplifier lowers its output voltage so that the current stays at I: in the coil equation
``L i' = u - R i - Bl x'`` the derivative is set to 0 while ``|i| = I`` and it points
outwards (a clamp on the state, not a clip of the command; the current then follows the
demand again as soon as the demand falls back below I). The simulation has no
current-mode amplifier (the loop is voltage mode), so there is no commanded current to
clip.

**End stops**: beyond the stroke limit ``X`` the moving part meets a stiff elastic contact,
``F_stop = k_s (|x| - X)`` against the motion, acting between the actuator and the frame:
it is not in the load-cell force. ``k_s`` is :data:`STOP_STIFFNESS_RATIO` times the
stiffness the actuator works against (suspension plus the specimen's initial stiffness).
The stop has no damping of its own (the coil's and the controller's take the energy): a
damper in the contact makes its force jump at first touch, which RK4 resolves to first
order only.

**The step**: the actuator's exact step is taken first; when its start and end both lie
within :data:`MARGIN` of every limit, it stands (so a run that never comes near a limit
equals the unsaturated run exactly). Otherwise the step is integrated by classical RK4
with the clamp and the stop force on enough substeps to resolve the stop's contact
(:data:`STOP_RESOLUTION` rad per substep). Velocity and force limits are not enforced
(the rig trips on them): they are checked and listed (LIMIT), as are these two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hid.models.hardware import HardwareLimits
from hid.simulation.actuator import rk4_substeps

#: the end stop's stiffness over the stiffness the actuator works against
STOP_STIFFNESS_RATIO = 1000.0
#: a step whose start and end are within this fraction of every limit is taken exact
MARGIN = 0.02
#: radians of the stop's contact oscillation per RK4 substep (at most)
STOP_RESOLUTION = 0.1
#: a current within this fraction of the limit counts as held at it (saturated)
HELD = 1e-9


@dataclass(frozen=True)
class Saturation:
    """Current clamp (A) and end stops (m) of one discretised actuator; None: none."""

    current: float | None
    stroke: float | None
    k_stop: float
    substeps: int

    @classmethod
    def of(cls, limits: HardwareLimits, dact, K_spec: float = 0.0) -> Saturation | None:
        """The saturation of ``limits`` on the discretised actuator ``dact``
        (:class:`~hid.simulation.actuator.DiscreteActuator`); ``K_spec`` is the
        specimen stiffness not folded into ``dact`` (a nonlinear specimen's initial
        stiffness). None when neither a current nor a stroke limit is set, and with a
        lossy coil (its branch states): the clamp steps the plain coil's [x, x', i], so
        such a run is not clamped, only checked and listed (LIMIT)."""
        if dact is None or (limits.current is None and limits.stroke is None) \
                or getattr(dact, "n", 3) != 3:
            return None
        m = -1.0 / float(dact.B_F[1])                 # x'' = ... - F / m
        k_ref = max(-float(dact.A[1, 0]) * m + max(K_spec, 0.0), 1e-300)
        k_stop = STOP_STIFFNESS_RATIO * k_ref
        w = math.sqrt(k_stop / m)
        sub = max(int(dact.substeps), math.ceil(w * dact.h / STOP_RESOLUTION))
        return cls(limits.current, limits.stroke, k_stop, sub)

    def stop_force(self, x: float, v: float) -> float:
        """The end stop's force on the actuator (positive pushes back, as a specimen)."""
        X = self.stroke
        if X is None or -X <= x <= X:
            return 0.0
        return self.k_stop * (x - X if x > X else x + X)

    def near(self, q: np.ndarray) -> bool:
        """Whether the actuator state (x, x', i) is within MARGIN of a limit."""
        lo = 1.0 - MARGIN
        return ((self.stroke is not None and abs(q[0]) > lo * self.stroke)
                or (self.current is not None and abs(q[2]) > lo * self.current))

    def step(self, dact, q: np.ndarray, s_old: float, s_new: float, exact: bool,
             force) -> np.ndarray:
        """The actuator's step over [t_n, t_n+1) (module doc): ``exact`` takes the ZOH step
        of a linear specimen folded into ``dact``, else RK4 with ``force(x, v)``."""
        q1 = (dact.step_linear(q, s_old, s_new) if exact
              else dact.step_nonlinear(q, s_old, s_new, force))
        if not (self.near(q) or self.near(q1)):
            return q1
        return self.rk4(dact, q, s_old, s_new, (lambda x, v: 0.0) if exact else force)

    def rk4(self, dact, q, s_old: float, s_new: float, force) -> np.ndarray:
        """RK4 of the clamped actuator with the stop (scalar arithmetic, as
        :meth:`DiscreteActuator.step_nonlinear`)."""
        (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = dact.A.tolist()
        b0, b1, b2 = dact.B_s.tolist()
        f0, f1, f2 = dact.B_F.tolist()
        I = math.inf if self.current is None else self.current
        x, v, i = (float(c) for c in q)
        for T, s in ((dact.f * dact.h, s_old), ((1 - dact.f) * dact.h, s_new)):
            if T <= 0:
                continue
            dt = T / self.substeps

            def rhs(x, v, i, s=s):
                F = force(x, v) + self.stop_force(x, v)
                di = a20 * x + a21 * v + a22 * i + b2 * s + f2 * F
                if (i >= I and di > 0.0) or (i <= -I and di < 0.0):
                    di = 0.0                       # the amplifier holds the current
                return (a00 * x + a01 * v + a02 * i + b0 * s + f0 * F,
                        a10 * x + a11 * v + a12 * i + b1 * s + f1 * F, di)

            x, v, i = rk4_substeps(rhs, x, v, i, dt, self.substeps, I)
        return np.array([x, v, i])


def reaches(loop, limits: HardwareLimits, Z: np.ndarray) -> bool:
    """Whether the recorded histories ``Z`` of ``loop`` (columns as
    :meth:`~hid.simulation.hybrid.Layout.keep`) come within MARGIN of the current or
    stroke limit (or diverged): only then must the run be repeated with the clamp, so a
    run that stays clear of them is the unsaturated run, exactly."""
    from hid.simulation.hybrid import REGISTERS

    if loop.dact is None or len(Z) == 0:
        return False
    base = 3 * loop.lay.n
    for name, lim in (("x", limits.stroke), ("i", limits.current)):
        if lim is not None:
            y = np.abs(Z[:, base + REGISTERS.index(name)])
            if not np.all(y <= (1.0 - MARGIN) * lim):     # NaN counts as reached
                return True
    return False


def attach(loop, limits: HardwareLimits) -> bool:
    """Give the hybrid loop ``loop`` (:class:`~hid.simulation.hybrid.HybridLoop`) the
    saturation of ``limits``: it then runs per step on the Python path (the compiled
    kernel and the LTI fast path have no clamp). False (nothing done) without a current
    or stroke limit or with an ideal actuator."""
    K = 0.0 if loop.exact_plant else loop.spec.initial_stiffness
    sat = Saturation.of(limits, loop.dact, K)
    if sat is None:
        return False
    loop.sat, loop.linear = sat, False
    return True


def saturated_current(i: np.ndarray | None, limit: float | None) -> np.ndarray | None:
    """The current history as the limit check should see it: samples held at the limit
    count as past it (2 I), the others as 0; None without a current or a limit."""
    if i is None or limit is None:
        return None
    return np.where(np.abs(i) >= limit * (1 - HELD), 2 * limit, 0.0)


__all__ = ["Saturation", "attach", "reaches", "saturated_current", "STOP_STIFFNESS_RATIO"]
