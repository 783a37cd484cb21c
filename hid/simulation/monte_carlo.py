"""``simulate_monte_carlo()``: the hybrid test rehearsed over the fit's uncertainty.

The library behind a plan's ``monte_carlo.draws``. The run at the point estimate is
:func:`hid.simulation.simulate.simulate` as always (it fixes the gains, the divergence
limit and the excitation). Then ``n`` actuators are drawn from the fit's covariance
(:mod:`hid.design.draws`); each drawn actuator is the *plant* of the same loop, while the
controller keeps the gains and the feedforward's R/Bl of the point estimate (what the
lab's controller holds). Each draw reports whether the loop stayed stable (no divergence
beyond the limit; for a linear loop also the spectral radius <= 1), the peak displacement
of every DOF, the peak interface force and the tracking error (rms and peak of r - x).
The draws run as Dask tasks (:mod:`hid.engine`): the same seed, the same answer.

A first-order propagation (central differences at the estimate) of each quantity comes
beside it; for a linear loop also P(unstable) from the spectral-radius margin.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid import engine
from hid.design.draws import ParameterDistribution, distribution, with_values
from hid.design.mc_stats import Accumulator, LimitStats, binomial_ci
from hid.errors import SimulationError
from hid.models.electromagnetic import EMActuator
from hid.models.params import ParameterSet
from hid.result import Result
from hid.simulation import compiled
from hid.simulation.controller import ControllerSpec
from hid.simulation.hybrid import run_lti, spectral_radius

#: draws per task (a run is 10^4..10^5 steps: fewer draws per chunk than the design's)
CHUNK = 25
#: relative step (of each std) of the first-order propagation
DELTA_STEP = 0.01
RADIUS_TOL = 1e-7


@dataclass(frozen=True)
class SimCase:
    """Everything one draw's run needs (picklable; sent to each worker once)."""

    params: ParameterSet
    names: tuple[str, ...]
    structure: Any
    specimen: Any
    ctrl: ControllerSpec
    integ: Any
    dt: float
    extrapolation: int
    lead: float
    delay: float | None
    ag: np.ndarray
    noise: tuple
    limit: float
    fast: bool | None
    R: float          # the controller's R and Bl (the point estimate's)
    Bl: float

    def quantities(self) -> list[str]:
        n = self.structure.n
        return [f"peak_u{j + 1}" for j in range(n)] + [
            "peak_force", "rms_error", "peak_error", "spectral_radius"]


def draw_loop(case: SimCase, ps: ParameterSet):
    """The loop of one parameter set's run: the drawn actuator as plant, the
    controller's R and Bl the point estimate's."""
    from hid.simulation.simulate import _sim_actuator, build_loop

    act = _sim_actuator(EMActuator.from_params(ps), case.structure, case.specimen, [])
    loop = build_loop(act, case.structure, case.specimen, case.ctrl, case.integ, case.dt,
                      case.extrapolation, case.lead, case.delay)
    loop.R, loop.Bl = case.R, case.Bl          # the controller's estimate, not the plant's
    return loop


def run_draw(case: SimCase, ps: ParameterSet, loop=None) -> tuple[np.ndarray, bool]:
    """(quantities, unstable) of one parameter set's run (``loop``: its draw_loop)."""
    loop = draw_loop(case, ps) if loop is None else loop
    W = loop.inputs(case.ag, *case.noise)
    L = loop.lay
    check = np.r_[np.arange(L.sl["u"].start, L.sl["u"].stop), L.idx("x")]
    keep = L.keep()
    radius = float("nan")
    if loop.linear:
        A, B, z0 = loop.lti()
        radius = spectral_radius(A)
        Z, k = run_lti(A, B, z0 * case.ag[0], W, case.limit, check, keep)
    else:   # the general per-step loop, compiled (hid.simulation.compiled)
        Z, k = compiled.per_step(loop, case.ag, W, case.limit, check, keep, case.fast)
    return _quantities(loop, Z, radius), k is not None or radius > 1 + RADIUS_TOL


def _quantities(loop, Z: np.ndarray, radius: float) -> np.ndarray:
    from hid.simulation.hybrid import REGISTERS

    n = loop.lay.n
    reg = {name: Z[:, 3 * n + j] for j, name in enumerate(REGISTERS)}
    with np.errstate(invalid="ignore", over="ignore"):
        e = reg["r"] - reg["x"]
        peaks = np.max(np.abs(Z[:, :n]), axis=0)
        return np.r_[peaks, np.max(np.abs(reg["F"])), np.sqrt(np.mean(e * e)),
                     np.max(np.abs(e)), radius]


@dataclass
class SimChunk:
    rows: np.ndarray
    valid: np.ndarray
    values: np.ndarray
    unstable: np.ndarray


def evaluate_chunk(context: tuple[SimCase, ParameterDistribution],
                   chunk: engine.Chunk) -> SimChunk:
    """Draw ``chunk.size`` actuators from its seed and run each (a Dask task)."""
    case, dist = context
    rows = dist.sample(chunk.size, chunk.rng())
    valid = dist.valid(rows, case.params.actuator)
    values = np.full((chunk.size, len(case.quantities())), np.nan)
    bad = np.zeros(chunk.size, bool)
    loops = {int(i): draw_loop(case, with_values(case.params, dist.names, rows[i]))
             for i in np.flatnonzero(valid)}
    # imported here: its numba kernel takes a second to import, which hid demo and every
    # other command that only loads this module would pay for nothing
    from hid.simulation.monte_carlo_batch import run_batch

    done = run_batch(case, loops, values, bad)    # the compiled general path: one call
    for i, loop in loops.items():
        if i not in done:
            values[i], bad[i] = run_draw(case, None, loop)
    return SimChunk(rows, valid, values, bad)


@dataclass
class SimulationMonteCarlo(Result):
    """The run at the point estimate and its rehearsal over the fit's uncertainty.

    Parameters
    ----------
    nominal : SimulationResult
        The run at the point estimate.
    n : int
        Draws asked for.
    n_valid : int
        Draws inside every parameter's physical range (the others are left out).
    seed : int
        The seed of the draws.
    names : tuple of str
        The parameters drawn.
    std : numpy.ndarray
        Their standard deviations (SI).
    values : dict of str to float
        Their point estimates.
    p_unstable : float
        Fraction of valid draws whose run went unstable.
    p_unstable_ci : tuple of float
        Its 95 % Clopper-Pearson interval.
    p_unstable_delta : float
        The first-order estimate from the spectral-radius margin (NaN for a nonlinear
        loop).
    quantities : dict of str to LimitStats
        Peaks (m, N), tracking error (m), spectral radius over the draws, with the
        first-order mean and std beside them.
    unstable_draws : numpy.ndarray
        Parameter rows of the first unstable draws (columns ``names``).
    sample : numpy.ndarray
        The first draws' parameter rows.
    sample_unstable : numpy.ndarray
        Their verdicts (True: unstable).
    where : str
        Where the draws ran.
    chunk : int
        Draws per task.
    notes : list of str
        Invalid draws; where the first-order answer and Monte-Carlo disagree.
    partial : bool
        True when the run was interrupted (Ctrl-C, SIGTERM): the numbers are over the
        draws that finished (``n`` of them).
    """

    nominal: Any
    n: int
    n_valid: int
    seed: int
    names: tuple[str, ...]
    std: np.ndarray
    values: dict[str, float]
    p_unstable: float
    p_unstable_ci: tuple[float, float]
    p_unstable_delta: float
    quantities: dict[str, LimitStats]
    unstable_draws: np.ndarray
    sample: np.ndarray
    sample_unstable: np.ndarray
    where: str = "synchronous"
    chunk: int = CHUNK
    notes: list[str] = field(default_factory=list)
    #: interrupted (Ctrl-C, SIGTERM): the result over the draws that finished
    partial: bool = False

    def monte_carlo_summary(self) -> dict[str, Any]:
        """The ``monte_carlo`` member of the JSON."""
        return {"n": self.n, "n_valid": self.n_valid, "seed": self.seed, "chunk": self.chunk,
                "p_unstable": self.p_unstable, "p_unstable_ci": list(self.p_unstable_ci),
                "n_unstable": int(round(self.p_unstable * self.n_valid)),
                "p_unstable_delta": None if not np.isfinite(self.p_unstable_delta)
                else self.p_unstable_delta, "where": self.where,
                "parameters": {n: {"value": self.values[n], "std": float(s)}
                               for n, s in zip(self.names, self.std, strict=True)},
                "quantities": {k: v.to_dict() for k, v in self.quantities.items() if v.count},
                "unstable_draws": [dict(zip(self.names, map(float, r), strict=True))
                                   for r in self.unstable_draws],
                "notes": list(self.notes), "partial": self.partial}

    def warning(self) -> str:
        lo, hi = self.p_unstable_ci
        return (f"UNSTABLE in {100 * self.p_unstable:.3g} % of {self.n_valid} rehearsals "
                f"(95 % interval {100 * lo:.3g}-{100 * hi:.3g} %) of the actuator within its "
                "fit uncertainty")

    def summary(self) -> dict[str, Any]:
        out = self.nominal.summary()
        out["monte_carlo"] = self.monte_carlo_summary()
        return out

    def write(self, path, force: bool = False, csv_dir=None):
        """Write the nominal run with this ``monte_carlo`` summary in its metadata."""
        self.nominal.monte_carlo = self.monte_carlo_summary()
        return self.nominal.write(path, force=force, csv_dir=csv_dir)


def simulate_monte_carlo(params, n: int, seed: int = 0, scheduler: str | None = None,
                         progress: Callable[[int, int], None] | None = None,
                         chunk: int = CHUNK, **simulate_args: Any) -> SimulationMonteCarlo:
    """Simulate at the point estimate, then over ``n`` draws of the fit's uncertainty.

    Parameters
    ----------
    params : ParameterSet, FitResult, str or os.PathLike
        The identified actuator with its std (and correlation or covariance).
    n : int
        Number of draws.
    seed : int, default 0
        Seed of the draws (the same seed, the same answer on any number of workers).
    scheduler : str, optional
        None (auto), ``"synchronous"``, ``"local"`` or a Dask address (:mod:`hid.engine`).
    progress : callable, optional
        ``progress(done, total)`` after each chunk.
    chunk : int, default :data:`CHUNK`
        Draws per task.
    **simulate_args
        The arguments of :func:`hid.simulation.simulate.simulate` (design, structure,
        ground_motion, gains, actuator, run, noise, specimen, ...); not ``transfer``.

    Returns
    -------
    SimulationMonteCarlo
        The nominal run and the distributions over the draws.
    """
    from hid.simulation.simulate import _load_params, simulate

    engine.check_run(n, seed, scheduler, SimulationError, chunk)
    if simulate_args.get("transfer") is not None:
        raise SimulationError("Monte-Carlo runs draw the electromagnetic actuator's "
                              "parameters; a transfer system has none to draw (use the "
                              "vRTHS perturbed plants of hid benchmark)")
    ps, _ = _load_params(params)
    dist = distribution(ps)
    nominal = simulate(params, **simulate_args)
    case = _case(ps, dist, nominal, simulate_args)
    acc = Accumulator(len(case.quantities()), len(dist.names), chunk)
    try:
        where = engine.run(evaluate_chunk, (case, dist), engine.plan(n, seed, chunk),
                           acc.add, scheduler, progress)
    except engine.Interrupted as stop:   # keep what finished, labelled partial
        if stop.done:
            stop.partial = engine.label_partial(
                _result(nominal, case, dist, acc, stop.done, seed, "interrupted", chunk), stop)
        raise
    return _result(nominal, case, dist, acc, n, seed, where, chunk)


def _case(ps: ParameterSet, dist, nominal, args: dict) -> SimCase:
    from hid.simulation.common import Warnings, excitation, load_structure
    from hid.simulation.integrators import integrator
    from hid.simulation.options import ActuatorOptions, RunOptions, SensorNoise, as_options
    from hid.simulation.simulate import _specimen

    cfg = nominal.config
    if cfg.actuator != "model":
        raise SimulationError("Monte-Carlo runs need the identified actuator (actuator kind "
                              "'model'); an ideal actuator has no parameters to draw")
    run = as_options(RunOptions, args.get("run"), "run")
    act_opts = as_options(ActuatorOptions, args.get("actuator"), "actuator")
    noise = as_options(SensorNoise, args.get("noise"), "noise")
    st = load_structure(args.get("structure"))
    spec = _specimen(args.get("specimen"), st, args.get("specimen_options"))
    _, ag = excitation(args.get("ground_motion", "elcentro"), run.scale, cfg.dt, run.duration,
                       Warnings(None))
    rng = np.random.default_rng(noise.seed)
    noises = (rng.normal(0, noise.x, len(ag)) if noise.x else None,
              rng.normal(0, noise.F, len(ag)) if noise.F else None)
    ctrl = ControllerSpec(cfg.scheme, cfg.kp, cfg.ki, cfg.kd, cfg.k_ff, cfg.k_i, cfg.u_max)
    integ = integrator(cfg.integrator, alpha=run.alpha, rho=run.rho)
    act = EMActuator.from_params(ps)
    return SimCase(ps, dist.names, st, spec, ctrl, integ, cfg.dt, cfg.extrapolation_order,
                   cfg.extrapolation_lead, act_opts.delay, ag, noises, cfg.divergence_limit,
                   run.fast, act.R, act.Bl)


def delta_method(case: SimCase, dist: ParameterDistribution):
    """First-order (mean, std) of each quantity and P(unstable) from the radius margin."""
    from scipy.stats import norm

    def at(row):
        return run_draw(case, with_values(case.params, dist.names, row))[0]

    v0 = at(dist.mean)
    jac = np.zeros((len(v0), len(dist.names)))
    for j, s in enumerate(dist.std):
        if s <= 0:
            continue
        step = np.zeros(len(dist.names))
        step[j] = DELTA_STEP * s
        with np.errstate(invalid="ignore"):
            jac[:, j] = (at(dist.mean + step) - at(dist.mean - step)) / (2 * step[j])
    std = np.sqrt(np.einsum("ij,jk,ik->i", jac, dist.cov, jac))
    radius, sr = v0[-1], std[-1]
    p = float("nan")
    if np.isfinite(radius):
        p = float(norm.cdf((radius - 1) / sr)) if sr > 0 else float(radius > 1)
    return v0, std, p


def _result(nominal, case: SimCase, dist, acc: Accumulator, n, seed, where, chunk):
    d_mean, d_std, p_delta = delta_method(case, dist)
    units = {"peak_force": "N", "spectral_radius": "1"}
    stats = {k: acc.stats(i, d_mean[i], d_std[i], units.get(k, "m"))
             for i, k in enumerate(case.quantities())}
    k_bad, n_valid = acc.n_unstable, acc.n_valid
    out = SimulationMonteCarlo(
        nominal, n, n_valid, seed, dist.names, dist.std,
        dict(zip(dist.names, map(float, dist.mean), strict=True)),
        k_bad / n_valid if n_valid else float("nan"), binomial_ci(k_bad, n_valid), p_delta,
        stats, acc.unstable_rows(), *acc.sample(), where, chunk)
    if n - n_valid:
        out.notes.append(f"{n - n_valid} of {n} draws left a parameter's physical range and "
                         "were left out")
    lo, hi = out.p_unstable_ci
    if np.isfinite(p_delta) and not lo - 0.02 <= p_delta <= hi + 0.02:
        out.notes.append(f"P(unstable): first-order {p_delta:.3g} (spectral-radius margin) "
                         f"outside the Monte-Carlo interval [{lo:.3g}, {hi:.3g}]; trust the "
                         "Monte-Carlo")
    out.notes += [s.note(k) for k, s in stats.items() if s.disagrees() and out.p_unstable == 0]
    return out
