"""`simulate`: rehearse a hybrid test in software from the identified parameter file.

The numerical substructure is the structure file (default: the thesis's 3-DOF chain of
Fig 7.1, experiment 3) with the physical spring removed from K; its dashpot stays in
the numerical C, as in eq 7.1, unless the structure gives a ``physical_damping``. The
physical part is the identified actuator (or an ideal one) carrying the specimen
(default: a linear spring of the physical stiffness, with that physical damping). When
the marked spring holds the actuator's own suspension (``suspension_in_spring``, the
default), the specimen is that whole spring and the actuator's k is not added to it
(:func:`hid.models.hybrid_loop.hybrid_actuator`, the same partition as ``hid design``).

Gains come from a design (a ``hid.design/1`` file, whose ``params_sha256`` must be the
parameter file's sha256, or a :class:`~hid.design.design.DesignResult` in memory) or
from arguments; with neither, Kp is half the largest gain that keeps the sampled
actuator loop (with its delay) stable, and a warning says so. A design flagged
UNSTABLE is refused unless ``allow_unstable``; a run that diverges says UNSTABLE first.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hid.errors import Advice, Fix, SchemaError, SimulationError
from hid.models.control import feedforward_stiffness
from hid.models.electromagnetic import EMActuator
from hid.models.nonlinear import LinearSpecimen, make_specimen
from hid.models.params import ParameterSet, as_parameter_set
from hid.models.structure import Structure
from hid.simulation import metrics
from hid.simulation.actuator import discretize
from hid.simulation.amplification import amplification_matrix, stability_limit
from hid.simulation.common import SimulationResult, Warnings, excitation, load_structure
from hid.simulation.controller import ControllerSpec, actuator_loop_radius, default_kp
from hid.simulation.excitation import GroundMotion
from hid.simulation.hybrid import REGISTERS, HybridLoop, run_lti, spectral_radius
from hid.simulation.integrators import Stepper, integrator

#: a run has diverged when a displacement exceeds this many times the numerical peak
DIVERGENCE_FACTOR = 100.0
#: ... and at least this (m), so a quiet record does not trip it
DIVERGENCE_FLOOR = 0.01
#: a purely numerical run that exceeds this (m) has diverged (and limits the hybrid run then)
NUMERICAL_LIMIT = 1e3
#: spectral radius above 1 + this is an unstable loop (round-off of the eigensolve)
RADIUS_TOL = 1e-7


# -- inputs -------------------------------------------------------------------------

def _load_params(params) -> tuple[ParameterSet, str | None]:
    ps, sha = as_parameter_set(params), None
    if ps is None:
        from hid.io.fileio import sha256_file
        from hid.io.paramfile import read_params

        ps, sha = read_params(params), sha256_file(params)
    if ps.actuator != "electromagnetic":
        where = "parameter set" if sha is None else str(params)
        raise SimulationError(f"{where}: is for a {ps.actuator} actuator; the simulation "
                              "models electromagnetic actuators only; run a hydraulic "
                              "one as a transfer system (", Fix("transfer_system", "FILE", text=""),
                              ": a hid.transfer/1 file, kind = \"hydraulic\")")
    return ps, sha


def _params_path(params) -> str | None:
    return None if isinstance(params, ParameterSet) else str(params)


def load_design(design, params_path, warnings: list[str],
                params_sha256: str | None = None) -> dict[str, Any]:
    """Gains from a design file, a DesignResult or a dict; a design made for another
    parameter file is an error."""
    if design is None:
        return {}
    if isinstance(design, dict):
        return dict(design)
    from hid.design.design import DesignResult
    from hid.simulation.designinput import read_design_gains, result_gains

    if isinstance(design, DesignResult):
        return result_gains(design, params_sha256, warnings)
    return read_design_gains(design, params_path, warnings)


def _check_flag(des: dict, allow_unstable: bool, warnings: list[str]) -> None:
    """Refuse a design flagged UNSTABLE unless allowed (then say so first)."""
    if not des.get("unstable"):
        return
    reason = des.get("unstable_reason") or "UNSTABLE: the recommended loop is unstable"
    if not allow_unstable:
        raise SimulationError(f"{des.get('where', 'the design')} is flagged {reason} "
                              "Fix the design as it says",
                              fix=Fix("allow_unstable", "True", text="or, to rehearse the "
                                      "unstable loop anyway, pass"))
    warnings.append(f"{reason} (running it anyway: allow_unstable)")


def _specimen(specimen, structure: Structure, opts: dict | None):
    if (specimen in (None, "spring") and not opts) and structure.physical_damping:
        return LinearSpecimen(K=structure.physical_stiffness, C=structure.physical_damping)
    if specimen is None or isinstance(specimen, str):
        return make_specimen(specimen or "spring", structure.physical_stiffness, **(opts or {}))
    return specimen


def _sim_actuator(act: EMActuator, structure: Structure, spec_obj,
                  warnings: list[str]) -> EMActuator:
    """The actuator with its suspension placed as the structure says (see module doc)."""
    from dataclasses import replace

    if not structure.suspension_in_spring:
        return act
    if spec_obj.initial_stiffness < act.k:
        warnings.append(f"the specimen's stiffness ({spec_obj.initial_stiffness:.6g} N/m) is "
                        f"below the actuator's suspension ({act.k:.6g} N/m) the marked spring "
                        "is said to hold: the suspension is simulated on top of it")
        return act
    return replace(act, k=0.0)


# -- assembly -----------------------------------------------------------------------

def _controller(act, dact, spec_obj, design: dict, scheme, kp, ki, kd, k_i, u_max,
                warnings: list[str]) -> ControllerSpec:
    from hid.models.specimens import Specimen

    scheme = scheme or design.get("scheme") or "ff_if"
    K0 = spec_obj.initial_stiffness
    k_ff = design.get("k_ff", feedforward_stiffness(act, Specimen(K0)))
    kp = kp if kp is not None else design.get("kp")
    if kp is None and dact is not None:
        kp, kmax = default_kp(dact, scheme, k_ff, act.R, act.Bl, K0)
        warnings.append(f"no design file and no kp: using kp = {kp:.6g} V/m, half the largest "
                        f"gain ({kmax:.6g} V/m) that keeps the sampled actuator loop stable")
    elif dact is not None and actuator_loop_radius(dact, scheme, float(kp), k_ff, act.R, act.Bl,
                                                   K0) >= 1.0:
        warnings.append(f"UNSTABLE: kp = {float(kp):.6g} V/m makes the sampled actuator loop "
                        "(with its delay) unstable on its own; lower kp (hid design gives the "
                        "limits)")
    k_i = k_i if k_i is not None else design.get("k_i", 0.0)
    lo, hi = design.get("k_i_bounds", (None, None))
    if lo is not None and not lo <= float(k_i or 0.0) <= hi:
        warnings.append(f"K_I = {float(k_i or 0.0):.6g} N/m is outside the design's stable "
                        f"I-modification interval [{lo:.6g}, {hi:.6g}] N/m: expect instability")
    return ControllerSpec(scheme, float(kp or 0.0), float(ki or design.get("ki", 0.0)),
                          float(kd or design.get("kd", 0.0)), k_ff, float(k_i or 0.0), u_max)


STIFFNESS_MATCH_RTOL = 0.01   # a design within 1 % of the specimen's stiffness is "for it"


def _stiffness_warning(design: dict, K: float) -> str | None:
    """A warning when the design was made for another specimen stiffness than this run's."""
    if "stiffness" not in design:
        return None
    lo, hi = design.get("stiffness_range") or (design["stiffness"], design["stiffness"])
    tol = STIFFNESS_MATCH_RTOL * max(abs(lo), abs(hi), abs(K), 1e-300)
    if lo - tol <= K <= hi + tol:
        return None
    return Advice(f"the design was made for a specimen stiffness of {design['stiffness']:.6g} N/m"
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
               delay: float | None = None) -> HybridLoop:
    """The assembled hybrid loop (``act`` None for the ideal actuator; ``delay`` overrides
    the parameter set's tau_xs_v)."""
    M, C, K_num = structure.numerical()
    b = structure.physical_vector()
    stepper = Stepper(integ, M, C, K_num, b, spec_obj.initial_stiffness, dt)
    lin = spec_obj.linear()
    dact = None
    if act is not None:
        dact = (discretize(act, dt, delay, K=lin.K, C=lin.C, M=lin.M) if lin is not None
                else discretize(act, dt, delay))
    R, Bl = (act.R, act.Bl) if act is not None else (1.0, 1.0)
    return HybridLoop(stepper, M, structure.r, dact, spec_obj, ctrl, R, Bl, extrapolation, lead,
                      linear_specimen=lin is not None)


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
    Z, k = loop.run_loop(ag, W, limit, check, progress=progress)
    return Z[:, keep], k, radius


def _histories(loop: HybridLoop, Z: np.ndarray) -> dict[str, np.ndarray]:
    """Named histories from the recorded columns (see Layout.keep)."""
    n = loop.lay.n
    H = {"u": Z[:, :n], "v": Z[:, n:2 * n], "a": Z[:, 2 * n:3 * n]}
    for j, name in enumerate(REGISTERS):
        H[name] = Z[:, 3 * n + j]
    return H


def simulate(params=None, design=None, structure=None, ground_motion_spec="elcentro",
             scale: float = 1.0, integrator_name: str | None = "caa", dt: float | None = None,
             actuator: str = "model", scheme: str | None = None, kp: float | None = None,
             k_i: float | None = None, ki: float = 0.0, kd: float = 0.0,
             specimen=None, specimen_options: dict | None = None, extrapolation: int = 0,
             extrapolation_lead: float | None = None, noise_x: float = 0.0,
             noise_F: float = 0.0, u_max: float | None = None, duration: float | None = None,
             alpha: float | None = None, rho: float | None = None,
             divergence_limit: float | None = None, fast: bool | None = None, seed: int = 0,
             delay: float | None = None, on_warning=None, progress=None,
             compare_numerical: bool = True, allow_unstable: bool = False,
             transfer_system=None, controller=None, **aliases) -> SimulationResult:
    """Run a hybrid simulation; see the module doc. Accepts ``ground_motion=``, ``integrator=``.

    Parameters
    ----------
    params : ParameterSet, FitResult, str or os.PathLike, optional
        The identified electromagnetic actuator (a set, a fit result or its parameter
        file); required unless
        ``transfer_system`` is given (then it must be None).
    design : str, os.PathLike, DesignResult or dict, optional
        A design file, a :class:`~hid.design.design.DesignResult` (in memory) or a dict
        of gains; a design flagged UNSTABLE raises unless ``allow_unstable``. None: Kp
        is half the largest gain that keeps the sampled actuator loop stable (warned).
    structure : Structure or str or os.PathLike, optional
        The structure or structure file; None for the thesis's 3-DOF chain (Fig 7.1).
    ground_motion_spec : str or GroundMotion, default "elcentro"
        ``"elcentro"``, a .AT2/.csv path, ``"sine:..."``, ``"square:..."``,
        ``"multisine:..."`` or a GroundMotion (also accepted as ``ground_motion=``).
    scale : float, default 1.0
        Factor on the ground motion.
    integrator_name : str, default "caa"
        The integrator, a key of :data:`hid.simulation.integrators.METHODS` (also
        accepted as ``integrator=``); None means ``"caa"``.
    dt : float, optional
        Controller and integration step, s; None for 1e-3 s (1/4096 s with
        ``transfer_system``).
    actuator : str, default "model"
        ``"model"`` (the identified actuator, exact ZOH, delay ``tau_xs_v`` or
        ``delay``) or ``"ideal"`` (applies the command exactly).
    scheme : str, optional
        Feedforward scheme (one of :data:`hid.models.control.SCHEMES`); None takes the
        design's.
    kp : float, optional
        Proportional gain, coil V per m; None takes the design's.
    k_i : float, optional
        I-modification stiffness, N/m (0 = off); None takes the design's.
    ki : float, default 0.0
        Integral gain of a PID controller, V/(m s).
    kd : float, default 0.0
        Derivative gain of a PID controller, V s/m.
    specimen : str or specimen object, optional
        ``"spring"`` (the default for None), ``"msd"``, ``"stiffening"``,
        ``"contact"``, ``"friction"``, or a specimen object; the stiffness is the
        structure's physical spring.
    specimen_options : dict, optional
        Options of a named specimen (e.g. ``m``, ``c`` for msd; ``x_ref``; ``gap``;
        ``F_c``, ``v_s``, ``c``; SI); None for defaults.
    extrapolation : int, default 0
        Lagrange extrapolation order of the command (0 = none).
    extrapolation_lead : float, optional
        Lead time of the extrapolation, s; None for the actuator delay.
    noise_x : float, default 0.0
        Standard deviation of the displacement-sensor noise, m.
    noise_F : float, default 0.0
        Standard deviation of the load-cell noise, N.
    u_max : float, optional
        Coil-voltage limit (saturation), V; None for no amplifier limit.
    duration : float, optional
        Simulate only this long, s; None for the whole record.
    alpha, rho : float, optional
        Override the integrator's alpha and rho (see
        :func:`hid.simulation.integrators.integrator`); None keeps its defaults.
    divergence_limit : float, optional
        Displacement at which the run counts as diverged and stops, m; None for 100
        times the numerical peak (at least 0.01 m).
    fast : bool, optional
        None uses the LTI kernel when the loop is linear, False the per-step loop.
    seed : int, default 0
        Seed of the sensor-noise generator.
    delay : float, optional
        The actuator's loop delay, s; None for the parameter set's ``tau_xs_v``.
    on_warning : callable, optional
        ``on_warning(msg)`` called with each warning as soon as it arises, so problems
        found while setting up (an integrator unstable at the chosen Omega, resampling)
        are reported before the run starts; all warnings are also in
        ``result.warnings``.
    progress : callable, optional
        ``progress(fraction)`` called as the runs advance (fraction 0..1: the purely
        numerical reference run first, then the hybrid run); None for silence.
    compare_numerical : bool, default True
        Also run the purely numerical structure as a reference (it is run anyway when
        ``divergence_limit`` is None, to set that limit).
    allow_unstable : bool, default False
        Run a design flagged UNSTABLE instead of raising
        :class:`~hid.errors.SimulationError`.
    transfer_system : str, os.PathLike, TransferSystem or "ideal", optional
        A ``hid.transfer/1`` file, a TransferSystem or ``"ideal"``: run the structure
        through that transfer system instead, with ``controller``
        (:func:`hid.simulation.simulate_transfer.simulate_transfer`); the options of
        the electromagnetic path are then refused. None for the electromagnetic path.
    controller : str or os.PathLike, optional
        A ``hid.controller/1`` file, with ``transfer_system`` only.
    **aliases
        ``ground_motion=`` and ``integrator=``, the names the command line uses for
        ``ground_motion_spec`` and ``integrator_name``; with ``transfer_system`` also
        its options ``pad``, ``converters``, ``noise``, ``force_delay``. Any other
        keyword is a :class:`~hid.errors.SimulationError`.

    Returns
    -------
    SimulationResult or TransferResult
        The histories, configuration and verdict (a TransferResult with
        ``transfer_system``); a run that diverged or whose loop is unstable has
        ``stable`` False and a message starting with UNSTABLE.
    """
    if transfer_system is not None or controller is not None:
        from hid.simulation.simulate_transfer import dispatch

        return dispatch(params, transfer_system, controller, dict(locals()), aliases)
    if params is None:
        raise SimulationError("params: give a parameter file (the electromagnetic actuator) "
                              "or ", Fix("transfer_system", "FILE", text=""),
                              " with a controller")
    dt = 1e-3 if dt is None else dt
    ground_motion_spec = aliases.pop("ground_motion", ground_motion_spec)
    integrator_name = aliases.pop("integrator", integrator_name) or "caa"
    _check_args(actuator, dt, aliases, scale=(scale, -np.inf), extrapolation=(extrapolation, 0),
                noise_x=(noise_x, 0.0), noise_F=(noise_F, 0.0), u_max=(u_max, 0.0),
                duration=(duration, 0.0), delay=(delay, 0.0), kp=(kp, 0.0), k_i=(k_i, 0.0))
    t0 = time.perf_counter()
    ps, sha = _load_params(params)
    warnings = Warnings(on_warning)
    des, st, spec_obj = _design_and_specimen(design, _params_path(params), structure,
                                             specimen, specimen_options, dt, warnings, sha)
    _check_flag(des, allow_unstable, warnings)
    act = _sim_actuator(EMActuator.from_params(ps), st, spec_obj, warnings)
    integ = integrator(integrator_name, alpha=alpha, rho=rho)
    msg = _omega_warning(integ, st, dt)
    if msg:
        warnings.append(msg)
    gm, ag = excitation(ground_motion_spec, scale, dt, duration, warnings)
    dact_probe = (discretize(act, dt, delay, K=spec_obj.initial_stiffness)
                  if actuator == "model" else None)
    ctrl = _controller(act, dact_probe, spec_obj, des, scheme, kp, ki, kd, k_i, u_max, warnings)
    lead = ((act.delay("xs_v") if delay is None else delay) if extrapolation_lead is None
            else extrapolation_lead)
    rng = np.random.default_rng(seed)
    noise = (rng.normal(0, noise_x, len(ag)) if noise_x else None,   # displacement sensor
             rng.normal(0, noise_F, len(ag)) if noise_F else None)   # load cell
    numerical, limit = None, divergence_limit
    if compare_numerical or limit is None:
        numerical, limit = _numerical_reference(st, spec_obj, ctrl, integ, dt, ag, fast, limit,
                                                warnings, _part(progress, 0.0, 0.5))
    loop = build_loop(act if actuator == "model" else None, st, spec_obj, ctrl, integ, dt,
                      extrapolation, lead, delay)
    Z, k, radius = _run(loop, ag, noise, limit, fast,
                        _part(progress, 0.5 if numerical is not None else 0.0, 1.0))
    H = _histories(loop, Z)
    H["ag"] = ag[:len(Z)]
    H["F_ideal"] = _ideal_force(spec_obj, H["r"], dt)
    H["E_err"] = metrics.energy_history(H["F_fb"], H["r"], H["F_ideal"])
    config = _config(ps, sha, gm, scale, integ, dt, actuator, ctrl, spec_obj, st, extrapolation,
                     lead, noise_x, noise_F, limit, loop, fast)
    res = SimulationResult(np.arange(len(Z)) * dt, H, config, warnings=list(warnings),
                           loop_spectral_radius=radius, numerical=numerical)
    _verdict(res, k, radius, limit, _unstable_hint(ctrl, actuator, numerical, k))
    _attach_frfs(res, gm, st.n)
    res.elapsed_s = time.perf_counter() - t0
    return res


def _design_and_specimen(design, params_path, structure, specimen, specimen_options,
                         dt: float, warnings: list[str], sha: str | None = None):
    """The design's gains, the structure and the specimen, with the warnings when the
    design was made for another dt or specimen stiffness."""
    des = load_design(design, params_path, warnings, sha)
    if "dt" in des and abs(des["dt"] - dt) > 1e-12:
        warnings.append(f"the design was made for dt = {des['dt']:g} s; simulating at {dt:g} s")
    st = load_structure(structure)
    if st.physical is None and not st.physical_dofs:
        raise SchemaError("the structure has no physical spring; mark one (physical_spring = 1)")
    spec_obj = _specimen(specimen, st, specimen_options)
    msg = _stiffness_warning(des, spec_obj.initial_stiffness)
    if msg:
        warnings.append(msg)
    return des, st, spec_obj


#: options that must be > 0 when given, and what leaving them out means
POSITIVE_ARGS = {"duration": "the whole record", "u_max": "no amplifier limit"}


def _check_args(actuator: str, dt: float, aliases: dict, **nums) -> None:
    if aliases:
        raise SimulationError(f"simulate: unknown option(s) {', '.join(aliases)}")
    if actuator not in ("model", "ideal"):
        raise SimulationError(f"actuator '{actuator}' is not 'model' or 'ideal'")
    if not (np.isfinite(dt) and dt > 0):
        raise SimulationError(f"dt = {dt} must be > 0")
    for name, (val, lo) in nums.items():
        if val is not None and not (np.isfinite(val) and val >= lo):
            raise SimulationError(f"{name} = {val} must be a number >= {lo:g}")
    for name in POSITIVE_ARGS:
        val = nums.get(name, (None,))[0]
        if val is not None and not val > 0:
            raise SimulationError(f"{name} = {val} must be > 0 (leave it out for "
                                  f"{POSITIVE_ARGS[name]})")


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
        limit = max(DIVERGENCE_FLOOR, DIVERGENCE_FACTOR * float(np.max(np.abs(numerical["u"]))))
    return numerical, limit


def _attach_frfs(res: SimulationResult, gm: GroundMotion, n_dof: int) -> None:
    """With a multisine: FRFs ground acceleration -> every DOF, hybrid and numerical."""
    if "lines_hz" not in gm.metadata:
        return
    res.config["excitation"] = {"lines_hz": gm.metadata["lines_hz"],
                                "period": gm.metadata["period"]}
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
    return np.array([spec_obj.force(x, vi, ai) for x, vi, ai in zip(r, v, a, strict=True)])


def _unstable_hint(ctrl: ControllerSpec, actuator: str, numerical, k: int | None) -> str:
    """What to try when the hybrid loop (but not the numerical solution) is unstable."""
    if actuator != "model" or ctrl.k_i != 0.0 or numerical is None:
        return ""
    return Advice("; without I-modification the actuator's lag feeds energy into the "
                  "structure: give ", Fix("k_i", "K_I", text=""), " (",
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
            res.numerical = {n: v[:k + 1] for n, v in res.numerical.items()}
    elif radius is not None and radius > 1 + RADIUS_TOL:
        res.stable = False
        res.message = (f"UNSTABLE: the hybrid loop is unstable (spectral radius "
                       f"{radius:.8f} > 1) although "
                       "the response stayed below the divergence limit within the record"
                       + hint)
    if res.message:
        res.warnings.insert(0, res.message)


def _config(ps, sha, gm: GroundMotion, scale, integ, dt, actuator, ctrl, spec_obj, st,
            extrapolation, lead, noise_x, noise_F, limit, loop, fast) -> dict[str, Any]:
    return {
        "params_sha256": sha, "ground_motion": gm.name, "ground_motion_source": gm.source,
        "record_dt": gm.dt, "scale": scale, "integrator": integ.name,
        "integrator_params": {"alpha": integ.alpha, "beta": integ.beta, "gamma": integ.gamma,
                              "rho": integ.rho},
        "dt": dt, "actuator": actuator, "scheme": ctrl.scheme, "kp": ctrl.kp, "ki": ctrl.ki,
        "kd": ctrl.kd, "k_ff": ctrl.k_ff, "k_i": ctrl.k_i, "u_max": ctrl.u_max,
        "specimen": spec_obj.kind, "specimen_initial_stiffness": spec_obj.initial_stiffness,
        "n_dof": st.n, "physical_dofs": list(st.physical_dofs),
        "extrapolation_order": extrapolation, "extrapolation_lead": lead if extrapolation else 0.0,
        "noise_x": noise_x, "noise_F": noise_F, "divergence_limit": limit,
        "delay_steps": None if loop.dact is None else loop.dact.d + loop.dact.f,
        "path": "lti-fft" if loop.linear and fast is not False else "per-step",
    }


__all__ = ["simulate", "SimulationResult", "build_loop", "load_design", "LinearSpecimen"]
