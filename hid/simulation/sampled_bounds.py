"""Table 7-1's "simulated" Kp bounds: bisection on the sampled, delayed hybrid loop itself.

The thesis finds its simulated bounds by trial and error on the Simulink model at the
lab's rate (section 7.5.1). Here the model is the time-stepping loop of
:class:`hid.simulation.hybrid.HybridLoop` at the controller step ``dt``: integrator,
exact ZOH actuator with its delay, specimen, controller and I-modification. For a
linear specimen one step is a linear map ``z' = A z`` (``HybridLoop.lti`` extracts A by
applying the very same step to unit vectors), so a gain is stable exactly when the
spectral radius of A is below 1. The Kp axis is scanned from 0 to twice the analytic
(continuous) upper bound, and every change of stability is refined by bisection to
:data:`RTOL`. Beside them: the analytic bounds of :func:`hid.design.hybrid.kp_bounds`
(continuous loop, no sampling), as the thesis tabulates both.

The thesis's own "simulated" column is not this sampled loop: its Simulink model (section
7.3) kept the controller continuous, discretised the actuator's closed loop X/R with
Tustin (eq 7.4-7.6) and solved the algebraic loop with the CAA integrator. That is Tustin
of the whole continuous loop, whose bounds are the analytic ones at any step (tests/
simulation/test_sampled_bounds.py rebuilds it: FF_r 1.0338 V/in vs the printed 1.03).
The ZOH-sampled controller here lags half a step more: its bounds lie O(dt) lower (FF_r
0.992 V/in at 1 ms, -4.0 %; halving dt halves the gap).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.design.gain_limits import kp_to_lab
from hid.design.hybrid import kp_bounds, slivers
from hid.models.control import SCHEMES, feedforward_stiffness
from hid.models.electromagnetic import EMActuator
from hid.models.hybrid_loop import hybrid_actuator
from hid.models.specimens import Specimen
from hid.result import Result
from hid.simulation.common import load_structure
from hid.simulation.controller import ControllerSpec
from hid.simulation.hybrid import spectral_radius
from hid.simulation.integrators import integrator
from hid.simulation.simulate import _load_params, build_loop
from hid.simulation.simulate import _specimen as sim_specimen

#: points of the Kp scan (log spaced above 0)
N_SCAN = 40
#: relative width of a bisected bound
RTOL = 1e-5
#: a loop is unstable above this spectral radius (round-off of the eigensolve)
RADIUS_TOL = 1e-9


@dataclass(frozen=True)
class SchemeBounds:
    """One scheme's stable Kp intervals, V/m: analytic (continuous) and simulated."""

    scheme: str
    analytic: list[tuple[float, float]]
    simulated: list[tuple[float, float]]
    analytic_slivers: list[bool] = field(default_factory=list)
    simulated_slivers: list[bool] = field(default_factory=list)

    @staticmethod
    def _main(iv, sl) -> tuple[float, float]:
        good = [i for i, s in zip(iv, sl, strict=True) if not s]
        return max(good, key=lambda i: i[1] - i[0]) if good else (float("nan"),) * 2

    @property
    def analytic_bounds(self) -> tuple[float, float]:
        """The widest analytic interval that is not a sliver (nan, nan: none)."""
        return self._main(self.analytic, self.analytic_slivers)

    @property
    def simulated_bounds(self) -> tuple[float, float]:
        """The widest simulated interval that is not a sliver (nan, nan: none)."""
        return self._main(self.simulated, self.simulated_slivers)


@dataclass(frozen=True)
class BoundsTable(Result):
    """Table 7-1: per scheme the analytic and the simulated Kp bounds at ``dt``.

    ``lab_per_si`` converts V/m to the lab's controller units ``lab_unit`` (volts per
    sensor unit, as :func:`hid.design.gain_limits.kp_to_lab`); None without a sensor
    calibration in the parameter set.
    """

    dt: float
    delay: float
    k_i: float
    integrator: str
    rows: dict[str, SchemeBounds]
    lab_per_si: float | None = None
    lab_unit: str | None = None

    def summary(self) -> dict[str, Any]:
        """JSON form (V/m): per scheme the bounds and every interval."""
        out: dict[str, Any] = {"dt": self.dt, "delay": self.delay, "k_i": self.k_i,
                               "integrator": self.integrator, "lab_per_si": self.lab_per_si,
                               "lab_unit": self.lab_unit, "schemes": {}}
        for s, r in self.rows.items():
            out["schemes"][s] = {
                "analytic": _opt2(r.analytic_bounds), "simulated": _opt2(r.simulated_bounds),
                "analytic_intervals": [list(i) for i in r.analytic],
                "simulated_intervals": [list(i) for i in r.simulated]}
        return out


def _opt2(b) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in b]


class _Case:
    """The sampled loop of one scheme at one Kp, as simulate() would assemble it."""

    def __init__(self, act: EMActuator, structure, scheme: str, dt: float, delay: float,
                 k_i: float, integ) -> None:
        self.structure, self.scheme, self.dt, self.delay, self.k_i = (
            structure, scheme, dt, delay, k_i)
        self.spec = sim_specimen(None, structure, None)
        self.act = hybrid_actuator(act, structure, self.spec.initial_stiffness)
        self.k_ff = feedforward_stiffness(self.act, Specimen(self.spec.initial_stiffness))
        self.integ = integ

    def radius(self, kp: float) -> float:
        ctrl = ControllerSpec(self.scheme, float(kp), k_ff=self.k_ff, k_i=self.k_i)
        loop = build_loop(self.act, self.structure, self.spec, ctrl, self.integ, self.dt,
                          delay=self.delay)
        return spectral_radius(loop.lti()[0])

    def stable(self, kp: float) -> bool:
        return self.radius(kp) < 1.0 + RADIUS_TOL


def _bisect(stable, a: float, b: float) -> float:
    """The stability change between ``a`` and ``b`` (stable(a) != stable(b))."""
    sa = stable(a)
    while abs(b - a) > RTOL * max(abs(a), abs(b)):
        m = 0.5 * (a + b)
        if stable(m) == sa:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def simulated_intervals(case: _Case, kp_hi: float) -> list[tuple[float, float]]:
    """Stable Kp intervals of the sampled loop on (0, kp_hi], edges bisected."""
    grid = np.r_[0.0, np.geomspace(kp_hi * 1e-4, kp_hi, N_SCAN)]
    ok = [case.stable(g) for g in grid]
    out, start = [], (0.0 if ok[0] else None)
    for i in range(len(grid) - 1):
        if ok[i] == ok[i + 1]:
            continue
        edge = _bisect(case.stable, grid[i], grid[i + 1])
        if ok[i + 1]:
            start = edge
        else:
            out.append((float(start), float(edge)))
            start = None
    if start is not None:
        out.append((float(start), float("inf")))
    return out


def kp_bounds_table(params, structure=None, schemes=("none", "ff_r", "ff_x", "ff_if"),
                    dt: float = 1e-3, delay: float | None = None, k_i: float = 0.0,
                    integrator_name: str = "caa") -> BoundsTable:
    """Table 7-1 for ``params`` (ParameterSet or parameter file) and ``structure``.

    Parameters
    ----------
    params : ParameterSet, FitResult, str or os.PathLike
        The identified electromagnetic actuator.
    structure : Structure or str or os.PathLike, optional
        The hybrid structure with its physical spring; None for the thesis's chain.
    schemes : sequence of str
        The feedforward schemes to tabulate.
    dt : float, default 1e-3
        The controller and integration step, s (the thesis's lab ran at 1 ms).
    delay : float, optional
        The actuator delay in the sampled loop, s; None for the parameter set's
        ``tau_xs_v``. The analytic bounds are those of the continuous loop without it.
    k_i : float, default 0.0
        The I-modification stiffness, N/m.
    integrator_name : str, default "caa"
        The integrator of the numerical substructure.

    Returns
    -------
    BoundsTable
        Per scheme the analytic and the simulated stable Kp intervals, V/m.
    """
    from hid.errors import SimulationError

    bad = [s for s in schemes if s not in SCHEMES]
    if bad:
        raise SimulationError(f"schemes: unknown {', '.join(bad)}; use {', '.join(SCHEMES)}")
    if not (isinstance(dt, int | float) and 0 < dt < np.inf):
        raise SimulationError(f"dt = {dt!r} s must be a number > 0")
    ps, _ = _load_params(params)
    act = EMActuator.from_params(ps)
    st = load_structure(structure)
    tau = act.delay("xs_v") if delay is None else float(delay)
    integ = integrator(integrator_name)
    rows = {}
    for s in schemes:
        iv, grid, _ = kp_bounds(act, st, s, k_i)
        case = _Case(act, st, s, dt, tau, k_i, integ)
        sim = simulated_intervals(case, float(grid[-1]))
        rows[s] = SchemeBounds(s, iv, sim, slivers(iv), slivers(sim))
    return BoundsTable(dt, tau, k_i, integ.name, rows, *_lab(ps))


def _lab(ps) -> tuple[float | None, str | None]:
    sens = ps.sensors.get("displacement", {})
    if "m_per_unit" not in sens or "G_v" not in ps:
        return None, None
    return (float(kp_to_lab(1.0, ps["G_v"], float(sens["m_per_unit"]))),
            f"V/{sens.get('unit', 'unit')}")


__all__ = ["BoundsTable", "SchemeBounds", "kp_bounds_table", "simulated_intervals"]
