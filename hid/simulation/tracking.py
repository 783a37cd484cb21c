"""Tracking mode: the actuator alone following a commanded displacement (thesis chapter 6).

No numerical substructure: the identified actuator (exact zero-order-hold discretisation
with its delay, :mod:`hid.simulation.actuator`), the controller of the design (or of
``gains``; :mod:`hid.simulation.controller`) and the design's specimen (a spring of the
design's stiffness with its damping and mass, or a named nonlinear specimen of that
stiffness) follow a :class:`~hid.simulation.reference.Reference`: a square wave, sine,
chirp or a file. One controller step from t_n to t_n+1::

    x_m = x_n + noise,  F_m = F_n + noise                   (sensors)
    u_n = coil_voltage(r_n, x_m, F_m)                       (the control law, + PID)
    the amplifier applies u delayed by tau, saturated (below)
    q_n+1 = Phi q_n + G1 u_old / G_v + G0 u_new / G_v       (exact for a linear specimen)

The loop is the one hybrid loop's description without a substructure
(:func:`hid.simulation.loop_builders.tracking_description`), stepped by the one engine
(:mod:`hid.simulation.tracking_engine`: compiled, or its Python step for memory
specimens, a lossy coil, end stops and the dynamic feedforward); this module sets it up
and builds the result.

**Amplifier saturation** (where the hardware saturates, after the delay, i.e. at the
amplifier): the coil voltage is clipped at the voltage limit (and at
``ActuatorOptions.u_max``); with a current limit I the voltage is held within
``Bl x' +- R I``, the voltage that drives the current limit against the back EMF, so the
coil current cannot run past I at steady state (a current-limited voltage amplifier).
The stroke limit is an end stop (the stiff elastic contact of
:mod:`hid.simulation.saturation`, its exact step kept while clear of it); velocity and
load-cell force are not saturated (the rig trips); every quantity that passes its limit
is listed (LIMIT), the amplifier's with the demanded peak.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from hid.errors import Fix, SimulationError
from hid.io.specimenfile import is_specimen_file, read_specimen
from hid.models.coil_state import simulation_notes
from hid.models.electromagnetic import EMActuator
from hid.models.hardware import HardwareLimits, exceedances
from hid.models.hysteresis import dissipated_per_cycle, n_state
from hid.models.nonlinear import LinearSpecimen, make_specimen
from hid.simulation import tracking_engine
from hid.simulation.actuator import discretize
from hid.simulation.common import Warnings
from hid.simulation.controller import actuator_loop_radius
from hid.simulation.dynamic_ff_sim import comparison, make_dynamic_ff
from hid.simulation.histories import Histories
from hid.simulation.hwlimits import limits_of
from hid.simulation.loop import assemble
from hid.simulation.loop_builders import tracking_description
from hid.simulation.options import ActuatorOptions, Gains, RunOptions, SensorNoise, as_options
from hid.simulation.reference import Reference, displacement_channel, reference
from hid.simulation.saturation import Saturation
from hid.simulation.tracking_engine import Amplifier
from hid.simulation.tracking_metrics import prediction_error, tracking_metrics
from hid.simulation.tracking_result import TrackingConfig, TrackingResult, empirical_frf

#: a tracking run has diverged when |x| exceeds this many times the command's peak ...
DIVERGENCE_FACTOR = 100.0
#: ... and at least this (m)
DIVERGENCE_FLOOR = 0.01


def _tracking_specimen(specimen, specimen_options, des, warnings):
    """The design's specimen: a spring (its damping and mass) or a named kind of its K."""
    if is_specimen_file(specimen):
        return read_specimen(specimen)
    if specimen is not None and not isinstance(specimen, str):
        return specimen
    if des.stiffness is None:
        raise SimulationError("design: tracking needs the specimen the design was made for "
                              "(its stiffness); give a design file or DesignResult, or a "
                              "specimen object (hid.models.nonlinear)")
    K = float(des.stiffness)
    if specimen in (None, "spring") and not specimen_options:
        return LinearSpecimen(K=K, C=des.specimen_damping, M=des.specimen_mass)
    return make_specimen(specimen or "spring", K, **(specimen_options or {}))


def _tracking_actuator(act: EMActuator, des, spec_obj, warnings) -> EMActuator:
    """A structure's marked spring holds the suspension: its k is then not added again."""
    if des.stiffness_from_structure and spec_obj.initial_stiffness >= act.k:
        return replace(act, k=0.0)
    return act


def _measured(measured):
    """(t, x) of a recorded lab response: a file or a (t, x) pair; None for none."""
    if measured is None:
        return None
    if isinstance(measured, tuple) and len(measured) == 2:
        t, x = (np.asarray(v, float) for v in measured)
        if t.shape != x.shape or t.ndim != 1 or len(t) < 2:
            raise SimulationError("measured: (t, x) must be two 1-D arrays of one length")
        return t, x
    return displacement_channel(measured, command=False)


def _histories(H: dict[str, np.ndarray], r: np.ndarray) -> Histories:
    def col(k):
        return H[k][:, None]

    return Histories(u=col("x"), v=col("v"), a=col("a"), r=r[:len(H["x"])],
                     r_sent=r[:len(H["x"])], x=H["x"], v_act=H["v"], x_meas=H["x_meas"],
                     F=H["F"], F_meas=H["F_meas"], F_fb=H["F_meas"], i=H["i"],
                     u_coil=H["u_coil"])


def simulate_tracking(params, design=None, reference_spec=None, *,
                      gains: Gains | None = None, actuator: ActuatorOptions | None = None,
                      run: RunOptions | None = None, noise: SensorNoise | None = None,
                      specimen=None, specimen_options: dict | None = None,
                      limits: HardwareLimits | dict | None = None, measured=None,
                      allow_unstable: bool = False, on_warning=None,
                      saturate: bool = True) -> TrackingResult:
    """Run a tracking test in software: the actuator alone following ``reference_spec``
    (what :func:`hid.simulation.simulate.simulate` calls when given a ``reference``).

    Parameters
    ----------
    params : ParameterSet, FitResult, str or os.PathLike
        The identified electromagnetic actuator; its ``[limits]`` are used.
    design : str, os.PathLike, DesignResult, DesignGains or dict, optional
        The design: its scheme, Kp and specimen (stiffness, damping, mass); refused when
        flagged UNSTABLE unless ``allow_unstable``.
    reference_spec : str, os.PathLike or Reference
        The command (:func:`hid.simulation.reference.reference`).
    gains, actuator, run, noise : Gains, ActuatorOptions, RunOptions, SensorNoise or dict
        As for :func:`~hid.simulation.simulate.simulate` (the actuator ``kind`` must be
        ``"model"``; of the run only ``dt`` and ``duration`` apply).
    specimen : str or specimen object, optional
        None or ``"spring"`` for the design's linear specimen, a named nonlinear kind
        (``"stiffening"``, ``"contact"``, ``"friction"``, ``"bouc_wen"``) of its stiffness,
        a ``hid.specimen/1`` file (``.toml``, an identified specimen), or an object.
    specimen_options : dict, optional
        Options of a named specimen (SI).
    limits : HardwareLimits or dict, optional
        Hardware limits; they override the parameter file's ``[limits]``.
    measured : str, os.PathLike or (t, x), optional
        A recorded lab response to compare the prediction with.
    allow_unstable, on_warning : bool (default False), callable (optional)
        Run a design flagged UNSTABLE; ``on_warning(msg)`` for each warning as it arises.
    saturate : bool, default True
        Saturate the amplifier at its limits; False checks the limits only (a plan,
        :func:`hid.simulation.plan.check_plan`).

    Returns
    -------
    TrackingResult
        Histories, the ``tracking`` metrics, limits passed and the comparison.
    """
    from hid.simulation.em_setup import _check_flag, _load_params, load_design

    t0 = time.perf_counter()
    gains, act_opts = as_options(Gains, gains, "gains"), as_options(ActuatorOptions, actuator,
                                                                    "actuator")
    run, noise = as_options(RunOptions, run, "run"), as_options(SensorNoise, noise, "noise")
    if act_opts.kind != "model":
        raise SimulationError("actuator.kind: a tracking test needs the identified actuator "
                              "('model'); an ideal one follows any command exactly")
    dt = 1e-3 if run.dt is None else run.dt
    ps, sha = _load_params(params)
    warnings = Warnings(on_warning)
    des = load_design(design, None if sha is None else str(params), warnings, sha)
    _check_flag(des, allow_unstable, warnings)
    spec_obj = _tracking_specimen(specimen, specimen_options, des, warnings)
    fitted = EMActuator.from_params(ps)
    warnings += simulation_notes(fitted, ps.get("f_ic"))
    act = _tracking_actuator(fitted, des, spec_obj, warnings)
    lim = limits_of(ps, limits)
    ref = reference(reference_spec, dt)
    r = ref.r if run.duration is None else ref.r[:int(np.floor(run.duration / dt + 1e-9)) + 1]
    loop, ctrl, radius = _tracking_loop(act, spec_obj, des, gains, dt, act_opts.delay, warnings)
    dact = loop.dact
    nx, nF = _noises(noise, len(r))
    limit = max(DIVERGENCE_FLOOR, DIVERGENCE_FACTOR * float(np.max(np.abs(r), initial=0.0)))
    amp = _amplifier(act_opts.u_max, lim if saturate else HardwareLimits(), act, dact, spec_obj)
    dff = make_dynamic_ff(gains.dynamic_ff, ctrl.scheme, act, spec_obj.initial_stiffness,
                          ctrl.kp, dt, act_opts.delay, ps)
    args = (loop, amp, r, nx, nF, limit)
    H, k = tracking_engine.run_tracking(*args, dff=dff)
    res = _result(H, k, r, ref, _config(sha, ref, dt, ctrl, spec_obj, dact, act_opts, lim,
                                        noise), lim, radius, limit, warnings)
    _extras(res, spec_obj, ref, (r, H), dff, lambda: tracking_engine.run_tracking(*args)[0],
            _measured(measured))
    res.elapsed_s = time.perf_counter() - t0
    return res


def _config(sha, ref, dt, ctrl, spec_obj, dact, act_opts, lim, noise) -> TrackingConfig:
    """The run's configuration."""
    lin = spec_obj.linear()
    return TrackingConfig(sha, ref.name, ref.kind, dt, ctrl.scheme, ctrl.kp, ctrl.ki, ctrl.kd,
                          ctrl.k_ff, spec_obj.kind, spec_obj.initial_stiffness,
                          dact.d + dact.f, act_opts.u_max, lim.to_dict(), noise.x, noise.F,
                          None if lin is None else [lin.K, lin.C, lin.M])


def _noises(noise, n: int):
    """The displacement and load-cell noise samples (None where there is none)."""
    rng = np.random.default_rng(noise.seed)
    return (rng.normal(0, noise.x, n) if noise.x else None,
            rng.normal(0, noise.F, n) if noise.F else None)


def _amplifier(u_max, limits: HardwareLimits, act, dact, spec_obj) -> Amplifier:
    """The amplifier's saturation and the stroke's end stops (none without limits)."""
    amp = Amplifier(u_max, limits, act.R, act.Bl)
    folded = spec_obj.linear() is not None     # a linear specimen is inside dact
    amp.stop = Saturation.of(HardwareLimits(stroke=limits.stroke), dact,
                             0.0 if folded else spec_obj.initial_stiffness)
    return amp


def _extras(res, spec_obj, ref, rH, dff, without, meas) -> None:
    """The specimen's energy per cycle, the comparison without the dynamic feedforward
    (``without()``: that run's histories; ``rH``: the command and this run's) and the
    recorded lab response."""
    r, H = rH
    res.specimen_energy = _specimen_energy(spec_obj, ref, res.t, H)
    if dff is not None:    # the same run without the dynamic feedforward, compared
        res.dynamic_ff = comparison(dff, (r, H["x"]), (r, without()["x"]), float(res.t[-1]))
    if meas is not None:
        res.measured = meas
        res.prediction_error = prediction_error(res.t, H["x"], *meas)


def _tracking_loop(act, spec_obj, des, gains, dt: float, delay, warnings):
    """(the assembled TrackingLoop, controller, spectral radius of the sampled P loop or
    None with PID terms): the controller is checked on the actuator with the specimen's
    initial stiffness, the loop is the description's (hid.simulation.loop)."""
    from hid.simulation.em_setup import _controller

    probe = discretize(act, dt, delay, K=spec_obj.initial_stiffness)
    ctrl = _controller(act, probe, spec_obj, des, gains, None, warnings)
    loop = assemble(tracking_description(act, spec_obj, ctrl, dt, delay))
    radius = actuator_loop_radius(probe, ctrl.scheme, ctrl.kp, ctrl.k_ff, act.R, act.Bl,
                                  spec_obj.initial_stiffness) if not (ctrl.ki or ctrl.kd) else None
    return loop, ctrl, radius


def _result(H: dict[str, np.ndarray], k: int | None, r: np.ndarray, ref: Reference,
            config: TrackingConfig, lim: HardwareLimits, radius: float | None, limit: float,
            warnings: list[str]) -> TrackingResult:
    """The TrackingResult of the loop's histories: metrics, limits passed, verdict and,
    with a chirp, the empirical closed loop."""
    dt = config.dt
    t = np.arange(len(H["x"])) * dt
    res = TrackingResult(t, _histories(H, r), config, warnings=list(warnings),
                         loop_spectral_radius=radius, reference=ref,
                         u_demand=H["u_demand"], limits=lim,
                         checked={"current": H["i_demand"], "voltage": H["u_demand"],
                                  "stroke": H["x"], "velocity": H["v"], "force": H["F_meas"]})
    res.metrics = tracking_metrics(res.histories.r, H["x"], dt)
    res.limits_exceeded = exceedances(lim, t, res.checked)
    _verdict(res, k, radius, limit)
    if k is not None:   # a diverged run has no step response to speak of
        res.metrics = replace(res.metrics, overshoot_pct=None, steady_state_ratio=None,
                              rise_time_s=None, settling_time_s=None)
    if ref.band_hz is not None and res.stable:
        res.frfs = [empirical_frf(res.histories.r, H["x"], dt, ref.band_hz)]
    return res


def _specimen_energy(spec_obj, ref: Reference, t, H) -> dict[str, float] | None:
    """The energy a specimen with memory dissipated over the last period of a periodic
    (sine or square) command; None otherwise."""
    f = ref.metadata.get("f") if ref.kind in ("sine", "square") else None
    if not n_state(spec_obj) or not f:
        return None
    W = dissipated_per_cycle(t, H["x"], H["F"], 1.0 / float(f))
    return None if W is None else {"dissipated_per_cycle_J": W, "period_s": 1.0 / float(f)}


def dispatch(params, design, structure, reference_spec, gains, act_opts, run, noise, specimen,
             specimen_options, limits, measured, allow_unstable, on_warning) -> TrackingResult:
    """:func:`simulate`'s tracking mode (``reference`` given): refuse what a tracking run
    does not take, then :func:`simulate_tracking`."""
    if reference_spec is None:
        raise SimulationError("measured: a recorded response is compared with a tracking run; "
                              "give its command too", fix=Fix("reference", "WAVE|FILE"))
    if structure is not None:
        raise SimulationError("structure: a tracking run (reference) has no numerical "
                              "substructure; leave the structure out, or the reference out "
                              "for the hybrid test")
    for name, val in (("gains.k_i", gains.k_i), ("actuator.extrapolation",
                                                   act_opts.extrapolation)):
        if val:
            raise SimulationError(f"{name}: the I-modification and the command's "
                                  "extrapolation belong to the hybrid test; a tracking run "
                                  "(reference) takes neither")
    return simulate_tracking(params, design, reference_spec, gains=gains, actuator=act_opts,
                             run=run, noise=noise, specimen=specimen,
                             specimen_options=specimen_options, limits=limits,
                             measured=measured, allow_unstable=allow_unstable,
                             on_warning=on_warning)


def _verdict(res: TrackingResult, k: int | None, radius: float | None, limit: float) -> None:
    """UNSTABLE first, then one LIMIT line per limit passed."""
    msgs = [e.message() for e in res.limits_exceeded]
    if k is not None:
        res.stable, res.diverged_at = False, float(k * res.h)
        res.message = (f"UNSTABLE: the tracking loop diverged at t = {k * res.h:.4f} s (|x| "
                       f"exceeded {limit:.3g} m); the run was stopped there")
    elif radius is not None and radius > 1 + 1e-7:
        res.stable = False
        res.message = (f"UNSTABLE: the sampled tracking loop is unstable (spectral radius "
                       f"{radius:.8f} > 1); lower kp (hid design gives the limits)")
    elif msgs:
        res.message = msgs[0]
    res.warnings[:0] = ([res.message] if res.message.startswith("UNSTABLE") else []) + msgs


__all__ = ["simulate_tracking", "TrackingResult", "Reference"]
