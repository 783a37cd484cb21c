"""Nonlinear specimens identified from a force-displacement record (the physics; the
fitting is :mod:`hid.identification.specimen_fit`).

* :class:`PolynomialSpring` — an odd stiffening law ``F = k1 x + k2 x|x| + k3 x^3``,
  tangent stiffness ``k1 + 2 k2 |x| + 3 k3 x^2``. The thesis's stiffening spring
  (section 7.3.2, ``F = k1 x (1 + |x|/x_ref)``) is ``k2 = k1 / x_ref``, ``k3 = 0``. A
  memoryless specimen: ``hid simulate`` runs it and the gain schedule uses its tangent.
* :class:`BoucWen` — hysteresis ``F = alpha k x + (1 - alpha) k z`` with
  ``z' = x' (1 - (beta sign(x' z) + gamma) |z|^n)`` (A = 1, Wen 1976); z has memory, so
  it is evaluated along a whole displacement history (:meth:`BoucWen.force_history`),
  and the simulated loops carry z as the specimen's state (:mod:`hid.models.hysteresis`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hid.models.hysteresis import FrozenHysteresis, advance_z
from hid.models.specimens import Specimen


@dataclass(frozen=True)
class PolynomialSpring:
    """F = k1 x + k2 x|x| + k3 x^3 (N, m); a specimen for the hybrid loop."""

    k1: float
    k2: float = 0.0
    k3: float = 0.0
    kind: str = "polynomial"

    def force(self, x: float, v: float = 0.0, a: float = 0.0) -> float:
        return self.k1 * x + self.k2 * x * abs(x) + self.k3 * x ** 3

    def tangent_stiffness(self, x: float) -> float:
        return self.k1 + 2.0 * self.k2 * abs(x) + 3.0 * self.k3 * x * x

    @property
    def initial_stiffness(self) -> float:
        return self.k1

    def linear(self) -> Specimen | None:
        return Specimen(self.k1) if self.k2 == 0.0 and self.k3 == 0.0 else None


#: RK4 sub-steps per sample of the Bouc-Wen evolution
BW_SUBSTEPS = 2
#: |z| is capped here (m) inside the evolution, so a wild trial parameter set of a fit
#: cannot overflow (a physical z stays below the yield displacement, mm)
Z_CAP = 1.0


@dataclass(frozen=True)
class BoucWen:
    """Bouc-Wen hysteresis (see the module doc); k in N/m, z in m."""

    k: float
    alpha: float
    beta: float
    gamma: float
    n: float = 1.0
    kind: str = "bouc_wen"

    def zdot(self, z: float, xdot: float) -> float:
        return xdot * (1.0 - (self.beta * math.copysign(1.0, xdot * z) + self.gamma)
                       * min(abs(z), Z_CAP) ** self.n)

    def force_history(self, t: np.ndarray, x: np.ndarray, z0: float = 0.0) -> np.ndarray:
        """F(t) along the displacement history x(t) (x' constant over each sample
        interval, RK4 on z with :data:`BW_SUBSTEPS` sub-steps; plain floats: fast)."""
        tt, xx = np.asarray(t, float).tolist(), np.asarray(x, float).tolist()
        z = [0.0] * len(xx)
        zi = z[0] = float(z0)
        for i in range(len(xx) - 1):
            zi = advance_z(self.zdot, zi, xx[i], xx[i + 1], tt[i + 1] - tt[i], BW_SUBSTEPS)
            z[i + 1] = zi
        return self.alpha * self.k * np.asarray(xx) + (1.0 - self.alpha) * self.k * np.asarray(z)

    @property
    def initial_stiffness(self) -> float:
        """The tangent at z = 0: alpha k + (1 - alpha) k = k."""
        return self.k

    # -- the state of the simulated loops (hid.models.hysteresis) -------------------
    #: the hysteretic variable z is the state
    n_state = 1

    def initial_state(self) -> np.ndarray:
        return np.zeros(1)

    def at(self, state) -> FrozenHysteresis:
        """The specimen with z frozen at ``state[0]``."""
        return FrozenHysteresis(self.k, self.alpha, float(state[0]))

    def advance(self, state, x0: float, x1: float, dt: float) -> np.ndarray:
        """z after x0 -> x1 at constant velocity over dt (as :meth:`force_history`)."""
        return np.array([advance_z(self.zdot, float(state[0]), x0, x1, dt, BW_SUBSTEPS)])

    def linear(self) -> Specimen | None:
        return None


__all__ = ["PolynomialSpring", "BoucWen"]
