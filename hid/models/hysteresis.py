"""Specimens with memory (hysteresis) in the simulated loops: the state they carry.

A memoryless specimen gives its force from the present motion, ``force(x, v, a)``. A
hysteretic one (the Bouc-Wen specimen of :class:`hid.models.identified_specimens.BoucWen`)
also needs its internal state (the hysteretic variable z, m), so it declares

* ``n_state`` — how many numbers its state has (> 0), and ``initial_state()``;
* ``at(state)`` — the memoryless specimen at that state (``force(x, v, a)``, the state
  frozen), which the actuator's step uses over one controller step;
* ``advance(state, x0, x1, dt)`` — the state after the displacement went from ``x0`` to
  ``x1`` at constant velocity over ``dt`` s.

Each loop (:class:`hid.simulation.hybrid.HybridLoop`,
:class:`hid.simulation.tracking_engine.TrackingStep`) keeps the state in its own step state and,
per controller step: drives the actuator with the specimen ``at`` the state of the step's
start, advances the state along the step's displacement, and records the force ``at`` the
new state. The recorded force is then the hysteresis evaluated along the (piecewise
linear) recorded displacement, as :meth:`BoucWen.force_history` evaluates it for a fit;
the actuator feels the state one step late, an error of order the step (the state moves
by ``x' h`` at most per step).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.models.specimens import Specimen


def n_state(specimen) -> int:
    """How many numbers of internal state ``specimen`` carries (0: memoryless)."""
    return int(getattr(specimen, "n_state", 0) or 0)


@dataclass(frozen=True)
class FrozenHysteresis:
    """A Bouc-Wen specimen at a fixed hysteretic state z: ``F = alpha k x + (1 - alpha) k z``."""

    k: float
    alpha: float
    z: float
    kind: str = "bouc_wen"

    def force(self, x: float, v: float = 0.0, a: float = 0.0) -> float:
        return self.alpha * self.k * x + (1.0 - self.alpha) * self.k * self.z

    @property
    def initial_stiffness(self) -> float:
        return self.k

    def linear(self) -> Specimen | None:
        return None


def advance_z(zdot, z: float, x0: float, x1: float, dt: float, substeps: int) -> float:
    """z after x went from x0 to x1 at constant velocity over dt (classical RK4 on
    ``substeps`` sub-steps of ``z' = zdot(z, x')``)."""
    if dt <= 0:
        return float(z)
    xd, h = (x1 - x0) / dt, dt / substeps
    zi = float(z)
    for _ in range(substeps):
        k1 = zdot(zi, xd)
        k2 = zdot(zi + 0.5 * h * k1, xd)
        k3 = zdot(zi + 0.5 * h * k2, xd)
        k4 = zdot(zi + h * k3, xd)
        zi += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return zi


def dissipated_per_cycle(t: np.ndarray, x: np.ndarray, F: np.ndarray, period: float
                         ) -> float | None:
    """The energy the specimen took in over the last whole period of the record, J:
    ``integral F dx`` (trapezoids); for a steady periodic motion the loop's area.
    None when the record is shorter than one period."""
    t, x, F = (np.asarray(v, float) for v in (t, x, F))
    if not period > 0 or len(t) < 3 or t[-1] - t[0] < period:
        return None
    k = int(np.searchsorted(t, t[-1] - period - 1e-12 * period))
    xs, Fs = x[k:], F[k:]
    return float(np.sum(0.5 * (Fs[1:] + Fs[:-1]) * np.diff(xs)))


__all__ = ["n_state", "FrozenHysteresis", "advance_z", "dissipated_per_cycle"]
