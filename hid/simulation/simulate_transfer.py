"""`simulate_transfer`: the hybrid test of a structure through a linear transfer system.

The structure file (default: the thesis's 3-DOF chain) says what is physical: its marked
spring (``physical_stiffness``, ``physical_damping``) at ``b`` (the physical DOF, or the
two DOFs the spring joins). The numerical substructure is the structure without it, and
without the specimen's mass ``me`` when the transfer-system file names a ``[specimen]``
(the lab carries its inertia)::

    Mn = M - me b b^T,  Cn = C - c_phys b b^T,  Kn = K - k_phys b b^T
    Mn x'' + Cn x' + Kn x = -M r a_g - b fe_in

The transfer system (a ``hid.transfer/1`` file: tf, ss, the vRTHS servo-hydraulic plant
or the thesis's eq 3.12-3.13 form) and the tracking controller (a ``hid.controller/1``
file) run in the vRTHS loop of :mod:`hid.simulation.rths_loop`: target ``d = b @ x``,
RK4 at the loop rate for the numerical part, ZOH for the plant, the lab's converters,
sensor noise and force delay (the vRTHS benchmark's by default, each switchable).

``transfer_system="ideal"`` is perfect tracking (xm = d at every instant, no delay, no
noise): the specimen is then the structure's marked spring itself and the hybrid test is
the RK4 solution of the whole structure.

The purely numerical reference is the whole structure (M, C, K) discretised exactly
(first-order hold of a_g). Tracking metrics J1-J3 and the floor errors (J4-J9 for a
3-DOF structure, as the benchmark defines them) come from
:mod:`hid.simulation.vrths_criteria`.
"""

from __future__ import annotations

import numbers
import os
import time
from dataclasses import replace
from typing import Any

import numpy as np
from scipy import signal

from hid.arguments import check_numbers
from hid.errors import Advice, Fix, SchemaError, SimulationError
from hid.io.transferfile import read_transfer
from hid.models.loop_blocks import RK4, Substructure
from hid.models.structure import Structure
from hid.models.transfer_system import TransferSystem
from hid.simulation import vrths_criteria as crit
from hid.simulation.common import SimulationResult, Warnings, excitation, load_structure
from hid.simulation.histories import Histories
from hid.simulation.loop import assemble, numerical_rk4, substructure_ss
from hid.simulation.loop_builders import transfer_description
from hid.simulation.lti_fast import dlsim_modal, modes
from hid.simulation.options import (
    ActuatorOptions,
    Gains,
    RunOptions,
    SensorNoise,
    TransferOptions,
)
from hid.simulation.rk4 import linear_rk4
from hid.simulation.rths_linear import run_transfer
from hid.simulation.rths_loop import (
    DIVERGED,
    numerical_ag_response,
    numerical_fe_response,
)
from hid.simulation.rths_stability import loop_setup_radius
from hid.simulation.runconfig import LabSpecimen, TransferRunConfig
from hid.simulation.tfcontroller import TFController, read_controller
from hid.simulation.transfer_lab import Lab  # noqa: F401  (users import it from here)

IDEAL = "ideal"
#: the default loop rate (Hz): the vRTHS benchmark's
DEFAULT_RATE_HZ = 4096.0
#: the specimen of the transfer system and the structure's marked spring differ when
#: their stiffness (or damping) differs by more than this fraction
SPECIMEN_MATCH_RTOL = 0.01


class TransferResult(SimulationResult):
    """A SimulationResult with the benchmark-style criteria of a transfer-system run.

    Its ``histories`` have ``command`` (and no coil ``i``, ``u_coil``, nor ``r_sent``,
    ``x``, ``v_act``, ``F_meas``; ``F_ideal`` and ``E_err`` only when the specimen is
    known), its ``numerical`` only ``u``, ``v``, ``a``, its ``config`` is a
    :class:`~hid.simulation.runconfig.TransferRunConfig` and ``J`` the
    :class:`~hid.simulation.vrths_criteria.Criteria`.
    """

    J: crit.Criteria
    #: warnings the run itself found, after its verdict (also in ``warnings``)
    late_warnings: list[str]

    def summary(self) -> dict[str, Any]:
        out = super().summary()
        out.pop("peak_coil_voltage", None)
        command = self.histories.command
        out["peak_command"] = float(np.max(np.abs(command))) if len(command) else 0.0
        J = getattr(self, "J", None)
        out["J"] = {} if J is None else J.to_dict()
        if getattr(self, "perturbed", None):
            out["perturbed"] = self.perturbed
        return out

    def energy_error(self) -> float | None:
        """As for the electromagnetic path; None when the specimen is not known (kind ss)."""
        return super().energy_error() if self.histories.E_err is not None else None

    def headline(self) -> str:
        """One line: verdict, J1-J3, peak displacements."""
        s, J = self.summary(), getattr(self, "J", {})
        jt = ", ".join(f"{k} {J[k]:.4g}{' ms' if k == 'J1' else ' %'}" for k in
                       ("J1", "J2", "J3") if k in J and np.isfinite(J[k]))
        return (f"{'stable' if s['stable'] else 'UNSTABLE'}; {jt or 'no tracking metrics'}; "
                f"peak displacement {', '.join(f'{v:.4g}' for v in s['peak_displacement'])} m")


# -- inputs -------------------------------------------------------------------------

def _transfer(ts) -> TransferSystem | None:
    if isinstance(ts, TransferSystem):
        return ts
    if isinstance(ts, str) and ts.lower() == IDEAL:
        return None
    from hid.io.fileio import as_path

    return read_transfer(as_path(ts, "transfer_system", "a hid.transfer/1 file, a "
                                 "TransferSystem or 'ideal'"))


def _controller(ctrl, ideal: bool, warnings: list[str]) -> TFController | None:
    if ctrl is None:
        if ideal:
            return None
        raise SimulationError("transfer_system needs a tracking controller: give ",
                              Fix("controller", "FILE", text=""), " (a hid.controller/1 file "
                              "such as hid/datasets/benchmarks/vrths/sample_controller.toml)")
    if ideal:
        warnings.append("transfer_system = ideal tracks perfectly: the controller is not used")
        return None
    if isinstance(ctrl, TFController):
        return ctrl
    from hid.io.fileio import as_path

    return read_controller(as_path(ctrl, "controller", "a hid.controller/1 file or a "
                                   "TFController"))


def _partition(st: Structure, ts: TransferSystem | None, warnings: list[str]
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(Mn, Cn, Kn, b): the numerical substructure and the physical vector."""
    if st.physical is None and not st.physical_dofs:
        raise SchemaError("structure: it has no physical spring; mark one (physical_spring = "
                          "1, or physical_dofs and physical_stiffness)")
    b = st.physical_vector()
    M, Cn, Kn = st.numerical()
    if ts is None or ts.specimen is None:
        return M, Cn, Kn, b
    me, ce, ke = ts.specimen
    for what, lab, num in (("stiffness", ke, st.physical_stiffness),
                           ("damping", ce, st.physical_damping)):
        if abs(lab - num) > SPECIMEN_MATCH_RTOL * max(abs(lab), abs(num)):
            warnings.append(f"the transfer system's specimen {what} ({lab:.6g}) differs from "
                            f"the structure's physical {what} ({num:.6g}, SI): the hybrid "
                            "test represents another structure than the file's")
    Mn = M - me * np.outer(b, b)
    if np.min(np.linalg.eigvalsh(0.5 * (Mn + Mn.T))) <= 0:
        raise SchemaError(f"the specimen mass me = {me:g} kg of the transfer system is not "
                          "smaller than the structure's mass at the physical DOF")
    return Mn, Cn, Kn, b


def _state_space(Mn, Cn, Kn, M, r, b) -> tuple[np.ndarray, np.ndarray]:
    """z = [x, v], inputs [a_g, fe]: Mn x'' + Cn x' + Kn x = -M r a_g - b fe."""
    return substructure_ss(Substructure(Mn, Cn, Kn, b, r, RK4, M_load=M))


def reference_response(st: Structure, ag: np.ndarray, h: float) -> np.ndarray:
    """States [x, v] of the whole structure, exact for a_g linear between samples."""
    n = st.n
    A, B = _state_space(st.M, st.C, st.K, st.M, st.r, np.zeros(n))
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B[:, :1], np.eye(2 * n),
                                              np.zeros((2 * n, 1))), h, method="foh")
    return dlsim_modal(Ad, Bd, Cd, Dd, ag)


# -- the run ------------------------------------------------------------------------

def simulate_transfer(transfer_system, controller=None, structure=None,
                      ground_motion: Any = "elcentro", scale: float = 1.0,
                      dt: float | None = None, duration: float | None = None,
                      pad: float = 0.0, converters: bool = True, noise: bool = True,
                      force_delay: bool = True, seed: int = 0, on_warning=None,
                      progress=None, perturb: int = 0,
                      scheduler: str | None = None) -> TransferResult:
    """Run the hybrid test of ``structure`` with a transfer system and a controller.

    transfer_system: a ``hid.transfer/1`` path, a TransferSystem, or ``"ideal"``.
    controller: a ``hid.controller/1`` path or a TFController (not for ``"ideal"``).
    structure: a Structure or ``hid.structure/1`` path (default the thesis 3-DOF chain).
    ground_motion, scale: as :func:`hid.simulation.simulate.simulate`; ``pad`` seconds of
    zeros before and after the record (the vRTHS benchmark pads 5 s). dt: the loop step
    (default 1/4096 s). converters, noise (seeded by ``seed``), force_delay: the vRTHS
    benchmark's lab effects (:meth:`Lab.benchmark`). A run that diverges, or whose
    linear loop is unstable, has ``stable`` False and a message starting UNSTABLE.
    ``perturb``: also run that many perturbed plants, as the benchmark does
    (:mod:`hid.simulation.transfer_perturb`; a servo-hydraulic file); their stable count,
    mean and worst J are ``result.perturbed`` (a warning starting UNSTABLE names how many
    diverged). They run as Dask tasks on ``scheduler`` (:mod:`hid.engine`: None auto,
    ``"synchronous"``, ``"local"`` or a Dask address; the same seed, the same answer).
    """
    t0 = time.perf_counter()
    check_numbers(SimulationError, dt=dt, duration=duration, scale=scale, pad=pad)
    for name, v in (("seed", seed), ("perturb", perturb)):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0:
            raise SimulationError(f"{name} = {v!r} must be a whole number >= 0")
    dt = 1.0 / DEFAULT_RATE_HZ if dt is None else float(dt)
    for name, val in (("dt", dt), ("duration", duration)):
        if val is not None and not (np.isfinite(val) and val > 0):
            raise SimulationError(f"{name} = {val} must be a number > 0")
    if not np.isfinite(scale):
        raise SimulationError(f"scale = {scale} must be a finite number")
    if not (np.isfinite(pad) and pad >= 0):
        raise SimulationError(f"pad = {pad} must be a number >= 0 (seconds of zeros)")
    warnings = Warnings(on_warning)
    ts = _transfer(transfer_system)
    if perturb:     # refuse a file without the benchmark's uncertain parameters up front
        from hid.simulation.transfer_perturb import check_perturbable

        check_perturbable(transfer_system, seed, scheduler)
    ctrl = _controller(controller, ts is None, warnings)
    st = load_structure(structure)
    Mn, Cn, Kn, b = _partition(st, ts, warnings)
    gm, ag = excitation(ground_motion, scale, dt, duration, warnings)
    zeros = np.zeros(int(round(pad / dt)))
    ag = np.r_[zeros, ag, zeros]
    lab = Lab.benchmark(converters, noise, force_delay)
    if progress is not None:
        progress(0.1)
    A, B = _state_space(Mn, Cn, Kn, st.M, st.r, b)
    late: list[str] = []      # found by the run: reported after its verdict
    if ts is None:
        res, radius, stop = _run_ideal(st, ag, dt)
    else:
        desc = transfer_description(ts, ctrl, Mn, Cn, Kn, b, st.M, st.r, dt, lab)
        res, radius, stop = _run_loop(desc, ts, ag, lab, seed, late)
    if progress is not None:
        progress(0.9)
    out = _result(st, res, A, B, b, ag, dt, stop, radius, warnings,
                  _config(gm, scale, pad, dt, ts, ctrl, st, lab, seed))
    _attach_specimen_energy(out, ts, dt)
    _verdict(out, stop, len(ag), radius)
    out.late_warnings = late
    out.warnings += late
    if perturb:
        from hid.simulation.transfer_perturb import attach_perturbed

        attach_perturbed(simulate_transfer, out, transfer_system, ctrl, st, perturb, seed, dict(
            ground_motion=ground_motion, scale=scale, dt=dt, duration=duration, pad=pad,
            converters=converters, noise=noise, force_delay=force_delay), scheduler,
            None if progress is None else lambda done, total: progress(0.9 + 0.1 * done / total))
    out.elapsed_s = time.perf_counter() - t0
    if progress is not None:
        progress(1.0)
    return out


def _run_loop(desc, ts, ag, lab: Lab, seed: int, late: list[str]):
    """The vRTHS loop of the description (RK4 at the loop rate for the numerical part)."""
    setup = assemble(desc)
    Phi, G0, Gm, G1 = numerical_rk4(desc.substructure, desc.h)
    num, Cout = setup.numerical, setup.numerical.C
    try:
        modes(setup.plant.A)
    except SimulationError:
        raise SimulationError(f"transfer_system '{ts.name}': its sampled model is not "
                              "diagonalisable (repeated poles); separate repeated poles by a "
                              "fraction of a percent") from None
    x_ag = numerical_ag_response(Phi, G0, Gm, G1, Cout, ag)
    nx = nf = None
    if lab.noise_rms_v:
        rng = np.random.default_rng(seed)   # drawn as the benchmark draws them
        nx = lab.noise_rms_v * lab.disp_v * rng.standard_normal(len(ag))
        nf = lab.noise_rms_v * lab.force_v * rng.standard_normal(len(ag))
    from hid.simulation.vrths import saturation_counts

    lr = run_transfer(setup, x_ag[:, 0], nx, nf)
    for channel, count in saturation_counts(lr, setup).items():
        if count:
            late.append(Advice(f"the {channel} converter saturated at "
                               f"+-{lab.converters.range_v:g} V on {count} samples (raise its "
                               "m/V or N/V factor, or ", Fix("converters", "False", text="pass"),
                               ")"))
    stop = lr.stopped_at
    if stop < len(ag):   # the loop checks every CHECK_EVERY samples: stop at the first > 1 m
        over = np.flatnonzero(~(np.abs(lr.xm_meas[:stop]) < DIVERGED))
        stop = int(over[0]) if len(over) else stop
    states = x_ag[:, 1:].copy()
    if stop:
        fe_in = np.nan_to_num(lr.fe_in[:stop])
        states[:stop] += numerical_fe_response(num, fe_in)[:, 1:]
    hist = {"r": lr.target, "x_meas": lr.xm_meas, "F": lr.fe_meas, "F_fb": lr.fe_in,
            "command": lr.command, "states": states}
    return hist, loop_setup_radius(setup), stop


def _run_ideal(st: Structure, ag: np.ndarray, dt: float):
    """Perfect tracking: the whole structure by RK4; the force is the marked spring's."""
    n = st.n
    A, B = _state_space(st.M, st.C, st.K, st.M, st.r, np.zeros(n))
    Phi, G0, Gm, G1 = linear_rk4(A, B, dt)
    states = numerical_ag_response(Phi, G0, Gm, G1, np.eye(2 * n), ag)
    b = st.physical_vector()
    d, v = states[:, :n] @ b, states[:, n:] @ b
    F = st.physical_stiffness * d + st.physical_damping * v
    hist = {"r": d, "x_meas": d.copy(), "F": F, "F_fb": F.copy(), "command": d.copy(),
            "states": states}
    return hist, float(np.max(np.abs(np.linalg.eigvals(Phi)))), len(ag)


def _result(st, res, A, B, b, ag, dt, stop, radius, warnings,
            config: TransferRunConfig) -> TransferResult:
    """Histories truncated where the run stopped, with DOF accelerations and the
    whole structure's exact response as the purely numerical reference."""
    n, k = st.n, max(int(stop), 1)
    Z = res.pop("states")[:k]
    loop = {name: np.asarray(v)[:k] for name, v in res.items()}
    U = np.column_stack([ag[:k], np.nan_to_num(loop["F_fb"])])
    H = Histories(u=Z[:, :n], v=Z[:, n:], a=Z @ A[n:].T + U @ B[n:].T, ag=ag[:k], **loop)
    ref = reference_response(st, ag, dt)
    Aw, Bw = _state_space(st.M, st.C, st.K, st.M, st.r, np.zeros(n))
    numerical = Histories(u=ref[:k, :n], v=ref[:k, n:],
                          a=ref[:k] @ Aw[n:].T + np.outer(ag[:k], Bw[n:, 0]))
    out = TransferResult(np.arange(k) * dt, H, config, warnings=list(warnings),
                         loop_spectral_radius=radius, numerical=numerical)
    out.J = _criteria(H, b, ref[:, :n], dt, stop == len(ag))
    return out


def _criteria(H: Histories, b, ref, dt, complete: bool) -> crit.Criteria:
    """J1-J3; J4-J9 (3 DOFs) or per-DOF NRMS / peak errors against the reference."""
    if not complete:
        return crit.Criteria(**{f"J{i}": float("nan") for i in range(1, 10)})
    floors = H.u.copy()
    single = np.count_nonzero(b) == 1
    if single:
        floors[:, int(np.argmax(np.abs(b)))] = H.x_meas
    if floors.shape[1] == 3 and single and b[0] == 1.0:
        return crit.Criteria(**crit.criteria(H.r, H.x_meas, floors, ref, dt))
    dofs = range(floors.shape[1])
    return crit.Criteria(1e3 * crit.tracking_delay(H.r, H.x_meas, dt),
                         crit.nrms(H.x_meas, H.r), crit.peak(H.x_meas, H.r),
                         nrms_u=tuple(crit.nrms(floors[:, j], ref[:, j]) for j in dofs),
                         peak_u=tuple(crit.peak(floors[:, j], ref[:, j]) for j in dofs))


def _attach_specimen_energy(out: TransferResult, ts, dt: float) -> None:
    """F_ideal (the specimen's force at the target) and the energy error, eq 7.2."""
    from hid.simulation import metrics

    H = out.histories
    if ts is None:
        F_ideal = H.F.copy()
    elif ts.specimen is not None and len(H.r) >= 3:
        me, ce, ke = ts.specimen
        v = np.gradient(H.r, dt)
        F_ideal = ke * H.r + ce * v + me * np.gradient(v, dt)
    else:
        return      # kind ss: the specimen's own force is unknown, so is the energy error
    out.histories = replace(H, F_ideal=F_ideal, E_err=metrics.energy_history(
        np.nan_to_num(H.F_fb), H.r, F_ideal))


def _verdict(out: TransferResult, stop: int, n: int, radius: float) -> None:
    if stop < n:
        out.stable, out.diverged_at = False, float(stop * out.h)
        out.message = (f"UNSTABLE: the hybrid loop diverged at t = {stop * out.h:.4f} s "
                       "(|xm| exceeded 1 m); the run was stopped there. Retune the "
                       "controller file or check the transfer system")
    elif radius >= 1.0:
        out.stable = False
        out.message = (f"UNSTABLE: the hybrid loop is unstable (spectral radius "
                       f"{radius:.8f} >= 1) although the response stayed below 1 m "
                       "within the record")
    if out.message:
        out.warnings.insert(0, out.message)


def _config(gm, scale, pad, dt, ts, ctrl, st, lab: Lab, seed) -> TransferRunConfig:
    return TransferRunConfig(
        path="transfer-system", ground_motion=gm.name,
        ground_motion_source=gm.source, record_dt=gm.dt, scale=scale, pad_s=pad,
        integrator="rk4", dt=dt, rate_hz=1.0 / dt,
        transfer_system=IDEAL if ts is None else (ts.name or "transfer system"),
        specimen=None if ts is None or ts.specimen is None else LabSpecimen(*ts.specimen),
        controller=ctrl, lab=lab if ts is not None else None, seed=seed,
        n_dof=st.n, physical_dofs=list(st.physical_dofs),
        actuator="ideal" if ts is None else "transfer system",
    )


def dispatch(params, transfer: TransferOptions, *, design, structure, ground_motion,
             gains: Gains, actuator: ActuatorOptions, run: RunOptions, noise: SensorNoise,
             specimen, specimen_options, allow_unstable: bool, on_warning, progress
             ) -> TransferResult:
    """:func:`hid.simulation.simulate.simulate` with ``transfer``: refuse the
    electromagnetic path's inputs and options, then :func:`simulate_transfer`."""
    if params is not None:
        where = os.fspath(params) if isinstance(params, str | os.PathLike) else "params"
        raise SimulationError(f"{where}: a parameter file of the electromagnetic path cannot "
                              "be combined with ", Fix("transfer", text=""), ", which "
                              "replaces it: give one or the other")
    given = {"design": design, "specimen": specimen, "specimen_options": specimen_options,
             "allow_unstable": allow_unstable, "gains": gains, "actuator": actuator,
             "run": run, "noise": noise}
    used = [name for name, unset in EM_ONLY.items() if _option(given, name) not in unset]
    if used:
        raise SimulationError(f"{', '.join(used)}: option(s) of the electromagnetic path; "
                              "with transfer the controller file sets the tracking "
                              "and the integrator is rk4")
    if run.integrator not in (None, "caa", "rk4"):
        raise SimulationError(f"run.integrator '{run.integrator}': with transfer the "
                              "numerical substructure is integrated by rk4 only")
    return simulate_transfer(transfer.system, transfer.controller, structure, ground_motion,
                             run.scale, run.dt, run.duration, pad=transfer.pad,
                             converters=transfer.converters, noise=transfer.noise,
                             force_delay=transfer.force_delay, seed=noise.seed,
                             on_warning=on_warning, progress=progress,
                             perturb=transfer.perturb, scheduler=transfer.scheduler)


def _option(given: dict[str, Any], name: str) -> Any:
    """The value of ``name`` (``"gains.kp"``: the field of a group) among ``given``."""
    group, _, field = name.partition(".")
    return getattr(given[group], field) if field else given[group]


#: simulate's options that only the electromagnetic path takes, and their unset values
EM_ONLY: dict[str, tuple] = {
    "design": (None,), "gains.scheme": (None,), "gains.kp": (None,), "gains.k_i": (None,),
    "gains.pid_ki": (0.0,), "gains.pid_kd": (0.0,), "actuator.kind": ("model",),
    "actuator.delay": (None,), "actuator.u_max": (None,), "actuator.extrapolation": (0,),
    "actuator.extrapolation_lead": (None,), "noise.x": (0.0,), "noise.F": (0.0,),
    "run.alpha": (None,), "run.rho": (None,), "run.divergence_limit": (None,),
    "specimen": (None, "spring"), "specimen_options": (None,), "allow_unstable": (False,),
}

__all__ = ["simulate_transfer", "Lab", "TransferResult", "reference_response", "IDEAL"]
