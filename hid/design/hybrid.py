"""Hybrid-loop stability bounds (thesis chapter 7) from the assembled state matrix.

The loop of :func:`hid.models.hybrid_loop.hybrid_system` (numerical substructure,
actuator closed loop, measured force, I-modification) is one linear system; a gain is
admissible when every eigenvalue of its state matrix has a negative real part. The
bounds are found by scanning the gain on a grid and refining every change of sign of
the largest real part by bisection (Brent):

* **Kp bounds** — lower: the actuator is too slow and its lag acts as negative damping
  ``c_eq = -k delta_t`` on the numerical model (eq 7.2); upper: the coupled loop itself
  goes unstable;
* **K_I bounds** at a given Kp (eq 7.15, Fig 7.10) — lower: too little compensation of
  the actuator delay; upper: a complex pair crosses into the right half plane.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from hid.design.gain_limits import kp_limits
from hid.models.electromagnetic import EMActuator
from hid.models.hybrid_loop import HybridLoop, hybrid_actuator, hybrid_system, physical_specimen
from hid.models.structure import Structure

#: scan points for a gain (log spaced for Kp, linear for K_I)
N_SCAN = 240
#: absolute tolerance of the bisection on the gain, relative to the scan span
XTOL = 1e-10
#: a stable Kp interval from 0 narrower than this fraction of the widest one is a sliver:
#: the gain is so low that the actuator barely moves (0-0.03 V/in for Table 7-1)
SLIVER_FRACTION = 0.1


def max_real(act: EMActuator, structure: Structure, kp: float, scheme: str, k_i: float,
             error_factor: float = 1.0, true_stiffness: float | None = None,
             delay: float = 0.0) -> float:
    """Largest real part of the hybrid loop's eigenvalues (1/s), with the loop delay."""
    return hybrid_system(act, structure, kp, scheme, k_i, error_factor,
                         true_stiffness, delay).max_real()


def _intervals(f, grid: np.ndarray, on_grid=None
               ) -> tuple[list[tuple[float, float]], np.ndarray]:
    """Intervals of grid where f < 0, edges refined by Brent, and f on the grid
    (``on_grid(grid)``, f of every point at once, when given)."""
    vals = on_grid(grid) if on_grid is not None else np.array([f(g) for g in grid])
    out: list[tuple[float, float]] = []
    start = grid[0] if vals[0] < 0 else None
    span = grid[-1] - grid[0]
    for i in range(len(grid) - 1):
        if (vals[i] < 0) != (vals[i + 1] < 0):
            edge = brentq(f, grid[i], grid[i + 1], xtol=XTOL * span)
            if vals[i] >= 0:
                start = edge
            else:
                out.append((float(start), float(edge)))
                start = None
    if start is not None:
        out.append((float(start), float("inf")))
    return out, vals


@dataclass
class HybridBounds:
    """Kp bounds (K_I fixed) and K_I bounds (Kp fixed) of the hybrid loop."""

    scheme: str
    kp_intervals: list[tuple[float, float]]
    ki_intervals: list[tuple[float, float]]
    kp: float
    k_i: float
    kp_grid: np.ndarray = field(repr=False)
    kp_max_real: np.ndarray = field(repr=False)
    ki_grid: np.ndarray = field(repr=False)
    ki_max_real: np.ndarray = field(repr=False)
    max_real_at_design: float = float("nan")
    kp_intervals_without_imod: list[tuple[float, float]] = field(default_factory=list)
    delay: float = 0.0
    error_factor: float = 1.0

    @staticmethod
    def _pick(iv: list[tuple[float, float]], at: float,
              widest: bool = True) -> tuple[float, float]:
        """The interval holding ``at``, else the widest (or the first); nan when none."""
        for lo, hi in iv:
            if lo <= at <= hi:
                return lo, hi
        if not iv:
            return float("nan"), float("nan")
        return max(iv, key=lambda i: i[1] - i[0]) if widest else iv[0]

    @property
    def kp_bounds(self) -> tuple[float, float]:
        """The stable Kp interval holding the design Kp, or the widest one."""
        return self._pick(self.kp_intervals, self.kp)

    def kp_slivers(self) -> list[bool]:
        """Per Kp interval: is it a sliver (see :data:`SLIVER_FRACTION`)?"""
        return slivers(self.kp_intervals)

    @property
    def ki_bounds(self) -> tuple[float, float]:
        """The stable K_I interval holding the design K_I, else the lowest one."""
        return self._pick(self.ki_intervals, self.k_i, widest=False)


def slivers(iv: list[tuple[float, float]]) -> list[bool]:
    """Intervals from Kp = 0 much narrower than the widest: the actuator barely moves."""
    widths = [hi - lo for lo, hi in iv]
    if not widths:
        return []
    top = max(widths)
    return [lo == 0.0 and w < SLIVER_FRACTION * top for (lo, _), w in zip(iv, widths,
                                                                          strict=True)]


def kp_bounds(act: EMActuator, structure: Structure, scheme: str = "ff_if", k_i: float = 0.0,
              error_factor: float = 1.0, kp_hi: float | None = None, delay: float = 0.0):
    """Stable Kp intervals of the hybrid loop and the scan (grid, max real part)."""
    spec = physical_specimen(structure)
    if kp_hi is None:
        kp_hi = 2.0 * float(np.nan_to_num(kp_limits(hybrid_actuator(act, structure), scheme,
                                                    spec.K, spec.C,
                                                    error_factor=error_factor).kp_max,
                                          nan=1e4))
    grid = np.r_[0.0, np.geomspace(kp_hi * 1e-4, kp_hi, N_SCAN)]
    loop = HybridLoop.prepare(act, structure, scheme, error_factor)

    def f(kp):
        return loop.system(kp, k_i, delay).max_real()

    iv, vals = _intervals(f, grid, lambda g: loop.max_real_many(g, k_i, delay))
    return iv, grid, vals


def ki_bounds(act: EMActuator, structure: Structure, kp: float, scheme: str = "ff_if",
              error_factor: float = 1.0, ki_hi: float | None = None,
              true_stiffness: float | None = None, delay: float = 0.0):
    """Stable K_I intervals of the hybrid loop at ``kp`` and the scan."""
    spec = physical_specimen(structure)
    if ki_hi is None:
        ki_hi = 20.0 * max(spec.K, float(np.max(np.diag(structure.K))))
    grid = np.linspace(0.0, ki_hi, N_SCAN)
    loop = HybridLoop.prepare(act, structure, scheme, error_factor, true_stiffness)

    def f(ki):
        return loop.system(kp, ki, delay).max_real()

    iv, vals = _intervals(f, grid, lambda g: loop.max_real_many(kp, g, delay))
    return iv, grid, vals


def first_ki_interval(act: EMActuator, structure: Structure, kp: float, scheme: str = "ff_if",
                      true_stiffness: float | None = None,
                      delay: float = 0.0) -> tuple[float, float]:
    """(lo, hi) of the lowest stable K_I interval; (nan, nan) when none."""
    iv, _, _ = ki_bounds(act, structure, kp, scheme, true_stiffness=true_stiffness,
                         delay=delay)
    return iv[0] if iv else (float("nan"), float("nan"))


def hybrid_bounds(act: EMActuator, structure: Structure, kp: float, scheme: str = "ff_if",
                  k_i: float = 0.0, error_factor: float = 1.0,
                  delay: float = 0.0) -> HybridBounds:
    """Kp intervals at ``k_i`` and K_I intervals at ``kp`` (with the loop ``delay``)."""
    kiv, kg, kr = kp_bounds(act, structure, scheme, k_i, error_factor, delay=delay)
    iiv, ig, ir = ki_bounds(act, structure, kp, scheme, error_factor, delay=delay)
    hb = HybridBounds(scheme, kiv, iiv, kp, k_i, kg, kr, ig, ir,
                      max_real(act, structure, kp, scheme, k_i, error_factor, delay=delay))
    hb.kp_intervals_without_imod = (kiv if k_i == 0 else kp_bounds(
        act, structure, scheme, 0.0, error_factor, delay=delay)[0])
    hb.delay, hb.error_factor = delay, error_factor
    return hb
