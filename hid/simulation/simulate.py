"""`simulate`: rehearse a hybrid test in software from the identified parameter file.

The numerical substructure is the structure file (default: the thesis's 3-DOF chain of
Fig 7.1, experiment 3) with the physical spring removed from K; its dashpot stays in
the numerical C, as in eq 7.1, unless the structure gives a ``physical_damping``. The
physical part is the identified actuator (or an ideal one) carrying the specimen
(default: a linear spring of the physical stiffness, with that physical damping). When
the marked spring holds the actuator's own suspension (``suspension_in_spring``, the
default), the specimen is that whole spring and the actuator's k is not added to it
(:func:`hid.models.hybrid_loop.hybrid_actuator`, the same partition as ``hid design``).

Gains come from a design (a ``hid.design/1`` file, whose ``params_sha256`` must be the parameter
file's sha256, or a :class:`~hid.design.design.DesignResult` in memory) or from ``gains``
(:class:`~hid.simulation.options.Gains`); with neither, Kp is half the largest gain that keeps the
sampled actuator loop (with its delay) stable, and a warning says so. A design flagged UNSTABLE is
refused unless ``allow_unstable``; a run that diverges says UNSTABLE first.
"""

from __future__ import annotations

import os
import time
from dataclasses import replace

import numpy as np

from hid.arguments import check_mapping, named
from hid.errors import Advice, Fix, SchemaError, SimulationError
from hid.io.specimenfile import is_specimen_file, read_specimen
from hid.models.coil_state import simulation_notes
from hid.models.electromagnetic import EMActuator
from hid.models.hysteresis import n_state
from hid.models.nonlinear import LinearSpecimen, make_specimen, specimen_kinds
from hid.models.structure import Structure
from hid.simulation import compiled, dynamic_ff_sim, metrics, saturation
from hid.simulation.actuator import discretize
from hid.simulation.amplification import amplification_matrix, stability_limit
from hid.simulation.common import SimulationResult, Warnings, excitation, load_structure
from hid.simulation.controller import ControllerSpec
from hid.simulation.designinput import DesignGains
from hid.simulation.em_setup import (
    _check_flag,
    _controller,
    _load_params,
    _params_path,
    load_design,
)
from hid.simulation.excitation import GroundMotion
from hid.simulation.histories import Histories
from hid.simulation.hwlimits import add_exceedances, run_limits
from hid.simulation.hybrid import REGISTERS, HybridLoop, run_lti, spectral_radius
from hid.simulation.integrators import integrator
from hid.simulation.loop import assemble
from hid.simulation.loop_builders import hybrid_description
from hid.simulation.options import (
    ActuatorOptions,
    Gains,
    RunOptions,
    SensorNoise,
    TransferOptions,
    as_options,
)
from hid.simulation.runconfig import Excitation, em_run_config
from hid.simulation.schedule import loop_schedule

#: a run has diverged when a displacement exceeds this many times the numerical peak
DIVERGENCE_FACTOR = 100.0
#: ... and at least this (m), so a quiet record does not trip it
DIVERGENCE_FLOOR = 0.01
#: a purely numerical run that exceeds this (m) has diverged (and limits the hybrid run then)
NUMERICAL_LIMIT = 1e3
#: spectral radius above 1 + this is an unstable loop (round-off of the eigensolve)
RADIUS_TOL = 1e-7


# -- inputs -------------------------------------------------------------------------

def _specimen(specimen, structure: Structure, opts: dict | None):
    specimen = read_specimen(specimen) if is_specimen_file(specimen) else specimen
    if (specimen in (None, "spring") and not opts) and structure.physical_damping:
        return LinearSpecimen(K=structure.physical_stiffness, C=structure.physical_damping)
    if specimen is None or isinstance(specimen, str):
        opts = check_mapping(SimulationError, named("specimen_options"), opts, numbers=True)
        return make_specimen(specimen or "spring", structure.physical_stiffness, **opts)
    law = "at" if n_state(specimen) else "force"      # a specimen with memory: at(state)
    if not all(hasattr(specimen, a) for a in (law, "initial_stiffness", "linear", "kind")):
        raise SimulationError(f"specimen: a {type(specimen).__name__} is not a specimen; give "
                              f"one of {', '.join(specimen_kinds())} or a specimen object "
                              "of hid.models.nonlinear")
    return specimen


def _sim_actuator(act: EMActuator, structure: Structure, spec_obj,
                  warnings: list[str]) -> EMActuator:
    """The actuator with its suspension placed as the structure says (see module doc)."""
    if not structure.suspension_in_spring:
        return act
    if spec_obj.initial_stiffness < act.k:
        warnings.append(f"the specimen's stiffness ({spec_obj.initial_stiffness:.6g} N/m) is "
                        f"below the actuator's suspension ({act.k:.6g} N/m) the marked spring "
                        "is said to hold: the suspension is simulated on top of it")
        return act
    return replace(act, k=0.0)


# -- assembly -----------------------------------------------------------------------

STIFFNESS_MATCH_RTOL = 0.01   # a design within 1 % of the specimen's stiffness is "for it"


def _stiffness_warning(design: DesignGains, K: float) -> str | None:
    """A warning when the design was made for another specimen stiffness than this run's."""
    if design.stiffness is None:
        return None
    lo, hi = design.stiffness_range or (design.stiffness, design.stiffness)
    tol = STIFFNESS_MATCH_RTOL * max(abs(lo), abs(hi), abs(K), 1e-300)
    if lo - tol <= K <= hi + tol:
        return None
    return Advice(f"the design was made for a specimen stiffness of {design.stiffness:.6g} N/m"
                  + (f" (range {lo:.6g}..{hi:.6g} N/m)" if lo != hi else "")
                  + f", but this run's physical spring is {K:.6g} N/m; its gain limits do not "
                  "hold here (redesign with ", Fix("stiffness", f"{K:.6g}", text="",
                                                   command="design"),
                  " or ", Fix("structure", "FILE", text="", command="design"), ")")


def _omega_warning(spec, structure: Structure, dt: float) -> str | None:
    """A warning when the integrator is unstable at Omega = omega_i h of any mode."""
    w = 2 * np.pi * structure.eigenfrequencies_hz()
    bad = [wi * dt for wi in w if np.max(np.abs(np.linalg.eigvals(
        amplification_matrix(spec, wi * dt)))) > 1 + 1e-9]
    if not bad:
        return None
    lim = stability_limit(spec)
    hint = (f" (its limit is {lim:.4g}); reduce dt below {lim / np.max(w):.3g} s"
            if lim else "; choose another integrator or dt")
    return (f"integrator '{spec.name}' is unstable at Omega = omega h = "
            f"{', '.join(f'{b:.4g}' for b in bad)}{hint}")


def build_loop(act: EMActuator | None, structure: Structure, spec_obj, ctrl: ControllerSpec,
               integ, dt: float, extrapolation: int = 0, lead: float = 0.0,
               delay: float | None = None, schedule=None) -> HybridLoop:
    """The assembled hybrid loop (``act`` None: ideal actuator; ``delay`` overrides the
    parameter set's tau_xs_v; ``schedule``: a gain schedule, hid.simulation.schedule):
    :func:`hid.simulation.loop_builders.hybrid_description`, assembled."""
    return assemble(hybrid_description(act, structure, spec_obj, ctrl, integ, dt,
                                       extrapolation, lead, delay, schedule))


def _run(loop: HybridLoop, ag: np.ndarray, noise, limit: float, fast: bool | None,
         progress=None):
    W = loop.inputs(ag, *noise)
    L = loop.lay
    check = np.r_[np.arange(L.sl["u"].start, L.sl["u"].stop), L.idx("x")]
    radius = None
    keep = L.keep()
    if loop.linear:
        A, B, z0 = loop.lti()
        radius = spectral_radius(A)
        if fast is not False:
            Z, k = run_lti(A, B, z0 * ag[0], W, limit, check, keep, progress=progress)
            return Z, k, radius
    Z, k = compiled.per_step(loop, ag, W, limit, check, keep, fast, progress)  # numba
    return Z, k, radius


def _histories(loop: HybridLoop, Z: np.ndarray, ag: np.ndarray | None = None,
               spec_obj=None, dt: float = 0.0) -> Histories:
    """The histories of the recorded columns (see Layout.keep); with the ground motion
    ``ag`` (the hybrid run) also ``ag``, the ideal specimen force and the energy error."""
    n = loop.lay.n
    H = Histories(u=Z[:, :n], v=Z[:, n:2 * n], a=Z[:, 2 * n:3 * n],
                  **{name: Z[:, 3 * n + j] for j, name in enumerate(REGISTERS)})
    if ag is None:
        return H
    F_ideal = _ideal_force(spec_obj, H.r, dt)
    return replace(H, ag=ag[:len(Z)], F_ideal=F_ideal,
                   E_err=metrics.energy_history(H.F_fb, H.r, F_ideal))


def simulate(params=None, design=None, structure=None, ground_motion="elcentro", *,
             gains: Gains | dict | None = None, actuator: ActuatorOptions | dict | None = None,
             run: RunOptions | dict | None = None, noise: SensorNoise | dict | None = None,
             specimen=None, specimen_options: dict | None = None,
             transfer: TransferOptions | dict | str | os.PathLike | None = None,
             allow_unstable: bool = False, on_warning=None, progress=None,
             reference=None, limits=None, measured=None) -> SimulationResult:
    """Run a hybrid simulation; see the module doc and :mod:`hid.simulation.options`.

    Parameters
    ----------
    params : ParameterSet, FitResult, str or os.PathLike, optional
        The identified electromagnetic actuator (a set, a fit result or its parameter
        file); required unless ``transfer`` is given (then it must be None).
    design : str, os.PathLike, DesignResult, DesignGains or dict, optional
        A design file, a :class:`~hid.design.design.DesignResult` or its gains; a design
        flagged UNSTABLE raises unless ``allow_unstable``. None: Kp is half the largest
        gain that keeps the sampled actuator loop stable (warned).
    structure : Structure or str or os.PathLike, optional
        The structure or its file; None for the thesis's 3-DOF chain (Fig 7.1).
    ground_motion : str, GroundMotion or tuple, default "elcentro"
        ``"elcentro"``, a .AT2/.csv path, ``"sine:..."``, ``"square:..."``,
        ``"multisine:..."``, a GroundMotion or ``(accel, dt[, unit])`` in memory
        (m/s^2 without a unit; :mod:`hid.simulation.motion_arg`).
    gains, actuator, run, noise : Gains, ActuatorOptions, RunOptions, SensorNoise or dict
        The controller's scheme and gains (None fields take the design's); the actuator
        model, delay, voltage limit and extrapolation; step, duration, scale, integrator
        and kernel (default dt 1e-3 s, the whole record, caa); sensor noise and its seed.
        None for the defaults (:mod:`hid.simulation.options`).
    specimen : str or specimen object, optional
        ``"spring"`` (None), ``"msd"``, ``"stiffening"``, ``"contact"``, ``"friction"``
        or any registered specimen; its stiffness is the structure's physical spring.
    specimen_options : dict, optional
        A named specimen's options (``m``, ``c``; ``x_ref``; ``gap``; ``F_c``...; SI).
    transfer : TransferOptions, dict, str, os.PathLike or TransferSystem, optional
        Run the structure through a linear transfer system instead
        (:func:`hid.simulation.simulate_transfer.simulate_transfer`); a file, a system or
        ``"ideal"`` alone means ``TransferOptions(system=...)``. None: electromagnetic.
    allow_unstable, on_warning, progress : bool (default False), callable (optional)
        Run a design flagged UNSTABLE instead of raising; ``on_warning(msg)`` as each
        warning arises (all are in ``result.warnings``); ``progress(fraction)``, 0..1.
    reference, measured : optional
        Tracking mode (:func:`hid.simulation.tracking.simulate_tracking`): the actuator
        alone follows ``reference`` (``square:a=...,f=...,T=...``, ``sine:``, ``chirp:``,
        a file or ``(r, dt[, unit])``), compared with a recorded ``measured`` response
        (a file or ``(t, x)``). None for the hybrid test.
    limits : HardwareLimits or dict, optional
        Hardware limits (current, voltage, stroke, velocity, force; SI) over the
        parameter file's ``[limits]``; each one passed is listed (LIMIT).

    Returns
    -------
    SimulationResult or TransferResult
        The histories, configuration and verdict; a run that diverged or whose loop is
        unstable has ``stable`` False and a message starting with UNSTABLE.
    """
    gains = as_options(Gains, gains, "gains")
    act_opts = as_options(ActuatorOptions, actuator, "actuator")
    run = as_options(RunOptions, run, "run")
    noise = as_options(SensorNoise, noise, "noise")
    if transfer is not None:
        return _transfer_run(params, transfer, (reference, limits, measured), design=design,
                             structure=structure, ground_motion=ground_motion, gains=gains,
                             actuator=act_opts, run=run, noise=noise, specimen=specimen,
                             specimen_options=specimen_options, allow_unstable=allow_unstable,
                             on_warning=on_warning, progress=progress)
    if params is None:
        raise SimulationError("params: give a parameter file (the electromagnetic actuator) "
                              "or ", Fix("transfer", "FILE", text=""),
                              " with a controller")
    if reference is not None or measured is not None:
        from hid.simulation.tracking import dispatch

        return dispatch(params, design, structure, reference, gains, act_opts, run, noise,
                        specimen, specimen_options, limits, measured, allow_unstable,
                        on_warning)
    return _simulate_em(params, design, structure, ground_motion, gains, act_opts, run, noise,
                        specimen, specimen_options, allow_unstable, on_warning, progress,
                        limits)


def _transfer_run(params, transfer, em_only: tuple, **kw):
    """The transfer-system path; ``em_only`` (reference, limits, measured) must be None."""
    from hid.simulation.simulate_transfer import dispatch

    for name, val in zip(("reference", "limits", "measured"), em_only, strict=True):
        if val is not None:
            raise SimulationError(f"{name}: applies to the electromagnetic actuator (a "
                                  "parameter file); a transfer system takes none")
    if not isinstance(transfer, TransferOptions | dict):
        transfer = TransferOptions(transfer)
    return dispatch(params, as_options(TransferOptions, transfer, "transfer"), **kw)


def _simulate_em(params, design, structure, ground_motion, gains: Gains,
                 act_opts: ActuatorOptions, run: RunOptions, noise: SensorNoise, specimen,
                 specimen_options, allow_unstable: bool, on_warning, progress, limits=None
                 ) -> SimulationResult:
    """The electromagnetic path of :func:`simulate`."""
    dt = 1e-3 if run.dt is None else run.dt
    delay, kind, fast = act_opts.delay, act_opts.kind, run.fast
    t0 = time.perf_counter()
    ps, sha = _load_params(params)
    warnings = Warnings(on_warning)
    des, st, spec_obj = _design_and_specimen(design, _params_path(params), structure,
                                             specimen, specimen_options, dt, warnings, sha)
    _check_flag(des, allow_unstable, warnings)
    lim, act_opts = run_limits(ps, limits, act_opts)   # the voltage limit saturates (u_max)
    fitted = EMActuator.from_params(ps)
    warnings += simulation_notes(fitted, ps.get("f_ic")) if kind == "model" else []
    act = _sim_actuator(fitted, st, spec_obj, warnings)
    integ = integrator(run.integrator or "caa", alpha=run.alpha, rho=run.rho)
    msg = _omega_warning(integ, st, dt)
    if msg:
        warnings.append(msg)
    gm, ag = excitation(ground_motion, run.scale, dt, run.duration, warnings)
    dact_probe = (discretize(act, dt, delay, K=spec_obj.initial_stiffness)
                  if kind == "model" else None)
    ctrl = _controller(act, dact_probe, spec_obj, des, gains, act_opts.u_max, warnings)
    lead = ((act.delay("xs_v") if delay is None else delay)
            if act_opts.extrapolation_lead is None else act_opts.extrapolation_lead)
    rng = np.random.default_rng(noise.seed)
    noises = (rng.normal(0, noise.x, len(ag)) if noise.x else None,   # displacement sensor
              rng.normal(0, noise.F, len(ag)) if noise.F else None)   # load cell
    numerical, limit = None, run.divergence_limit
    if run.compare_numerical or limit is None:
        numerical, limit = _numerical_reference(st, spec_obj, ctrl, integ, dt, ag, fast, limit,
                                                warnings, _part(progress, 0.0, 0.5))
    def runs(dff):   # the loop (with the dynamic feedforward dff or without) and its run
        loop = build_loop(act if kind == "model" else None, st, spec_obj, ctrl, integ, dt,
                          act_opts.extrapolation, lead, delay, loop_schedule(
                              gains.gain_schedule, ctrl, spec_obj, act.k, act.R, act.Bl))
        dynamic_ff_sim.attach(loop, dff)
        return (loop, *_clamped_run(loop, lim, ag, noises, limit, fast,
                                    _part(progress, 0.5 if numerical is not None else 0.0, 1.0)))

    dff = (dynamic_ff_sim.make_dynamic_ff(gains.dynamic_ff, ctrl.scheme, act,
                                          spec_obj.initial_stiffness, ctrl.kp, dt,
                                          act.delay("xs_v") if delay is None else delay, ps)
           if kind == "model" else None)
    loop, Z, k, radius, clamped = runs(dff)
    H = _histories(loop, Z, ag, spec_obj, dt)
    config = em_run_config(ps, sha, gm, run.scale, integ, dt, kind, ctrl, spec_obj, st,
                     act_opts.extrapolation, lead, noise.x, noise.F, limit, loop, fast)
    res = SimulationResult(np.arange(len(Z)) * dt, H, config, warnings=list(warnings),
                           loop_spectral_radius=radius, numerical=numerical)
    _verdict(res, k, radius, limit, _unstable_hint(ctrl, kind, numerical, k))
    _attach_frfs(res, gm, st.n)
    add_exceedances(res, lim, clamped)
    if dff is not None:    # the same run without the dynamic feedforward, compared
        H0 = _histories(loop, runs(None)[1])
        res.dynamic_ff = dynamic_ff_sim.comparison(dff, (H.r, H.x), (H0.r, H0.x),
                                                   float(res.t[-1]))
    res.elapsed_s = time.perf_counter() - t0
    return res


def _clamped_run(loop, lim, ag, noises, limit, fast, progress):
    """(Z, k, radius, clamped) of :func:`_run`, again with the current clamp and end stops
    when the run comes near them (:mod:`hid.simulation.saturation`; the radius is the
    unclamped loop's)."""
    Z, k, radius = _run(loop, ag, noises, limit, fast, progress)
    clamped = saturation.reaches(loop, lim, Z) and saturation.attach(loop, lim)
    if clamped:
        Z, k, _ = _run(loop, ag, noises, limit, fast, progress)
    return Z, k, radius, clamped


def _design_and_specimen(design, params_path, structure, specimen, specimen_options,
                         dt: float, warnings: list[str], sha: str | None = None):
    """The design's gains, the structure and the specimen, with the warnings when the
    design was made for another dt or specimen stiffness."""
    des = load_design(design, params_path, warnings, sha)
    if des.dt is not None and abs(des.dt - dt) > 1e-12:
        warnings.append(f"the design was made for dt = {des.dt:g} s; simulating at {dt:g} s")
    st = load_structure(structure)
    if st.physical is None and not st.physical_dofs:
        raise SchemaError("the structure has no physical spring; mark one (physical_spring = 1)")
    spec_obj = _specimen(specimen, st, specimen_options)
    msg = _stiffness_warning(des, spec_obj.initial_stiffness)
    if msg:
        warnings.append(msg)
    return des, st, spec_obj


def _part(progress, lo: float, hi: float):
    """``progress`` mapped onto [lo, hi] of the whole (None stays None)."""
    if progress is None:
        return None
    return lambda fraction: progress(lo + (hi - lo) * fraction)


def _numerical_reference(st, spec_obj, ctrl, integ, dt, ag, fast, limit, warnings,
                         progress=None):
    """The purely numerical run (ideal actuator) and the divergence limit it implies."""
    nloop = build_loop(None, st, spec_obj, ctrl, integ, dt)
    Zn, kn, _ = _run(nloop, ag, (None, None), NUMERICAL_LIMIT, fast, progress)
    numerical = _histories(nloop, Zn)
    if kn is not None:
        warnings.append(f"the purely numerical solution (ideal actuator) itself diverges at "
                        f"t = {kn * dt:.4f} s: integrator '{integ.name}' is unstable for "
                        "this structure at this dt")
        return numerical, (NUMERICAL_LIMIT if limit is None else limit)
    if limit is None:
        limit = max(DIVERGENCE_FLOOR, DIVERGENCE_FACTOR * float(np.max(np.abs(numerical.u))))
    return numerical, limit


def _attach_frfs(res: SimulationResult, gm: GroundMotion, n_dof: int) -> None:
    """With a multisine: FRFs ground acceleration -> every DOF, hybrid and numerical."""
    if "lines_hz" not in gm.metadata:
        return
    res.config = replace(res.config, excitation=Excitation(gm.metadata["lines_hz"],
                                                           gm.metadata["period"]))
    if res.stable:
        res.frfs = [res.frf(j, num) for j in range(n_dof) for num in
                    ((False, True) if res.numerical is not None else (False,))]


def _ideal_force(spec_obj, r: np.ndarray, dt: float) -> np.ndarray:
    """The force the specimen would give at the target r (perfect tracking)."""
    if len(r) < 3:
        return np.zeros(len(r))
    v = np.gradient(r, dt)
    a = np.gradient(v, dt)
    lin = spec_obj.linear()
    if lin is not None:
        return lin.K * r + lin.C * v + lin.M * a
    if n_state(spec_obj):          # hysteresis: along the whole target history
        return spec_obj.force_history(np.arange(len(r)) * dt, r)
    return np.array([spec_obj.force(x, vi, ai) for x, vi, ai in zip(r, v, a, strict=True)])


def _unstable_hint(ctrl: ControllerSpec, actuator: str, numerical, k: int | None) -> str:
    """What to try when the hybrid loop (but not the numerical solution) is unstable."""
    if actuator != "model" or ctrl.k_i != 0.0 or numerical is None:
        return ""
    return Advice("; without I-modification the actuator's lag feeds energy into the "
                  "structure: give ", Fix("gains.k_i", "K_I", text=""), " (",
                  Fix("structure", "FILE", text="", command="design"),
                  " gives its stable range) or use ", Fix("design", "FILE", text=""))


def _verdict(res: SimulationResult, k: int | None, radius: float | None, limit: float,
             hint: str = "") -> None:
    if k is not None:
        res.stable, res.diverged_at = False, float(k * res.h)
        res.message = (f"UNSTABLE: the hybrid loop diverged at t = {k * res.h:.4f} s (a "
                       "displacement "
                       f"exceeded {limit:.3g} m); the run was stopped there" + hint)
        if res.numerical is not None:
            res.numerical = res.numerical.truncated(k + 1)
    elif radius is not None and radius > 1 + RADIUS_TOL:
        res.stable = False
        res.message = (f"UNSTABLE: the hybrid loop is unstable (spectral radius "
                       f"{radius:.8f} > 1) although "
                       "the response stayed below the divergence limit within the record"
                       + hint)
    if res.message:
        res.warnings.insert(0, res.message)


__all__ = ["simulate", "SimulationResult", "build_loop", "load_design", "LinearSpecimen"]
