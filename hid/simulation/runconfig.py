"""The configuration of a hybrid run, typed: what ``result.config`` holds.

:class:`RunConfig` is the electromagnetic path's (:func:`hid.simulation.simulate.simulate`),
:class:`TransferRunConfig` the transfer-system path's
(:func:`hid.simulation.simulate_transfer.simulate_transfer`). Read them by attribute
(``res.config.kp``); ``to_dict()`` is the JSON form that ``summary()["config"]`` shows,
key for key as it always was, and for compatibility a config is also a read-only
Mapping of that form (``res.config["kp"]``).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hid.simulation.tfcontroller import TFController
    from hid.simulation.transfer_lab import Lab


def _plain(value: Any) -> Any:
    """The JSON form of one field: nested typed objects by their ``to_dict``."""
    if hasattr(value, "to_dict"):
        return value.to_dict()
    if isinstance(value, list):
        return list(value)
    return value


#: fields left out of ``to_dict`` when None
_OPTIONAL = ("excitation", "gain_schedule")


class _Config(Mapping):
    """``to_dict`` over the dataclass fields in order (``excitation`` only when set), and
    read-only Mapping access to that dict."""

    def to_dict(self) -> dict[str, Any]:
        """The configuration as the plain, JSON-safe dict of ``summary()["config"]``."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)
                if not (f.name in _OPTIONAL and getattr(self, f.name) is None)}

    def __getitem__(self, key: str) -> Any:
        return self.to_dict()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_dict())

    def __len__(self) -> int:
        return len(self.to_dict())


@dataclass(frozen=True)
class IntegratorParams:
    """The integrator's parameters (:func:`hid.simulation.integrators.integrator`).

    Parameters
    ----------
    alpha, beta, gamma, rho : float or None
        The scheme's alpha, Newmark beta and gamma, and spectral radius at infinity
        rho (None where the scheme has none).
    """

    alpha: float | None
    beta: float | None
    gamma: float | None
    rho: float | None

    def to_dict(self) -> dict[str, Any]:
        """``{"alpha", "beta", "gamma", "rho"}``."""
        return {"alpha": self.alpha, "beta": self.beta, "gamma": self.gamma, "rho": self.rho}


@dataclass(frozen=True)
class Excitation:
    """The multisine's lines, for the FRF estimates of a multisine run.

    Parameters
    ----------
    lines_hz : sequence of float
        Frequencies of the multisine's lines, Hz.
    period : float
        Period of the multisine, s.
    """

    lines_hz: Sequence[float]
    period: float

    def to_dict(self) -> dict[str, Any]:
        """``{"lines_hz", "period"}``."""
        return {"lines_hz": self.lines_hz, "period": self.period}


@dataclass(frozen=True)
class LabSpecimen:
    """The specimen a transfer-system file names (its mass, damping and stiffness).

    Parameters
    ----------
    me : float
        Specimen mass, kg.
    ce : float
        Specimen damping, N s/m.
    ke : float
        Specimen stiffness, N/m.
    """

    me: float
    ce: float
    ke: float

    def to_dict(self) -> dict[str, Any]:
        """``{"me", "ce", "ke"}``."""
        return {"me": self.me, "ce": self.ce, "ke": self.ke}


@dataclass(frozen=True, kw_only=True)
class RunConfig(_Config):
    """The configuration of an electromagnetic-path run (SI), as it was run.

    Parameters
    ----------
    params_sha256 : str or None
        sha256 of the parameter file; None for a parameter set given in memory.
    ground_motion : str
        Name of the ground motion.
    ground_motion_source : str
        Where it came from (file or generator).
    record_dt : float
        Sample interval of the record, s.
    scale : float
        Factor applied to the ground motion.
    integrator : str
        Name of the integrator.
    integrator_params : IntegratorParams
        Its alpha, beta, gamma and rho.
    dt : float
        Controller and integration step, s.
    actuator : str
        ``"model"`` (the identified actuator) or ``"ideal"``.
    scheme : str
        Feedforward scheme.
    kp : float
        Proportional gain, V/m.
    ki : float
        Integral gain of a PID controller, V/(m s).
    kd : float
        Derivative gain of a PID controller, V s/m.
    k_ff : float
        Feedforward stiffness, N/m.
    k_i : float
        I-modification stiffness, N/m (0 = off).
    u_max : float or None
        Coil-voltage limit, V; None for none.
    specimen : str
        Kind of specimen.
    specimen_initial_stiffness : float
        The specimen's initial stiffness, N/m.
    n_dof : int
        DOFs of the structure.
    physical_dofs : list of int
        The structure's physical DOFs.
    extrapolation_order : int
        Lagrange extrapolation order of the command (0 = none).
    extrapolation_lead : float
        Its lead time, s (0 without extrapolation).
    noise_x : float
        Standard deviation of the displacement-sensor noise, m.
    noise_F : float
        Standard deviation of the load-cell noise, N.
    divergence_limit : float
        Displacement at which the run counts as diverged, m.
    delay_steps : int or None
        The actuator model's delay in steps; None for the ideal actuator.
    path : str
        The kernel that ran: ``"lti-fft"`` or ``"per-step"``.
    excitation : Excitation, optional
        The multisine's lines (a multisine run only; left out of ``to_dict`` otherwise).
    gain_schedule : str, optional
        ``"law"`` or ``"online"`` when Kp followed the stiffness (eq 7.13); left out of
        ``to_dict`` otherwise.
    """

    params_sha256: str | None
    ground_motion: str
    ground_motion_source: str
    record_dt: float
    scale: float
    integrator: str
    integrator_params: IntegratorParams
    dt: float
    actuator: str
    scheme: str
    kp: float
    ki: float
    kd: float
    k_ff: float
    k_i: float
    u_max: float | None
    specimen: str
    specimen_initial_stiffness: float
    n_dof: int
    physical_dofs: list[int]
    extrapolation_order: int
    extrapolation_lead: float
    noise_x: float
    noise_F: float
    divergence_limit: float
    delay_steps: int | None
    path: str
    excitation: Excitation | None = None
    gain_schedule: str | None = None


@dataclass(frozen=True, kw_only=True)
class TransferRunConfig(_Config):
    """The configuration of a transfer-system run (SI), as it was run.

    Parameters
    ----------
    path : str
        Always ``"transfer-system"``.
    ground_motion : str
        Name of the ground motion.
    ground_motion_source : str
        Where it came from (file or generator).
    record_dt : float
        Sample interval of the record, s.
    scale : float
        Factor applied to the ground motion.
    pad_s : float
        Seconds of zeros before and after the record.
    integrator : str
        Always ``"rk4"``.
    dt : float
        Loop step, s.
    rate_hz : float
        Loop rate, Hz.
    transfer_system : str
        Name of the transfer system, or ``"ideal"``.
    specimen : LabSpecimen or None
        The transfer system's specimen; None when it names none (or ideal).
    controller : TFController or None
        The tracking controller; None for the ideal transfer system.
    lab : Lab or None
        Converters, sensors, noise and force delay; None for the ideal one.
    seed : int
        Seed of the sensor noise.
    n_dof : int
        DOFs of the structure.
    physical_dofs : list of int
        The structure's physical DOFs.
    actuator : str
        ``"transfer system"`` or ``"ideal"``.
    excitation : Excitation, optional
        The multisine's lines, when known (left out of ``to_dict`` when None).
    """

    path: str
    ground_motion: str
    ground_motion_source: str
    record_dt: float
    scale: float
    pad_s: float
    integrator: str
    dt: float
    rate_hz: float
    transfer_system: str
    specimen: LabSpecimen | None
    controller: TFController | None
    lab: Lab | None
    seed: int
    n_dof: int
    physical_dofs: list[int]
    actuator: str
    excitation: Excitation | None = None


def em_run_config(ps, sha, gm, scale, integ, dt, actuator, ctrl, spec_obj, st,
                  extrapolation, lead, noise_x, noise_F, limit, loop, fast) -> RunConfig:
    """The RunConfig of an electromagnetic run (moved here from simulate.py)."""
    return RunConfig(
        params_sha256=sha, ground_motion=gm.name, ground_motion_source=gm.source,
        record_dt=gm.dt, scale=scale, integrator=integ.name,
        integrator_params=IntegratorParams(integ.alpha, integ.beta, integ.gamma, integ.rho),
        dt=dt, actuator=actuator, scheme=ctrl.scheme, kp=ctrl.kp, ki=ctrl.ki,
        kd=ctrl.kd, k_ff=ctrl.k_ff, k_i=ctrl.k_i, u_max=ctrl.u_max,
        specimen=spec_obj.kind, specimen_initial_stiffness=spec_obj.initial_stiffness,
        n_dof=st.n, physical_dofs=list(st.physical_dofs),
        extrapolation_order=extrapolation, extrapolation_lead=lead if extrapolation else 0.0,
        noise_x=noise_x, noise_F=noise_F, divergence_limit=limit,
        delay_steps=None if loop.dact is None else loop.dact.d + loop.dact.f,
        path="lti-fft" if loop.linear and fast is not False else "per-step",
        gain_schedule=None if loop.sched is None else loop.sched.mode,
    )


__all__ = ["RunConfig", "TransferRunConfig", "IntegratorParams", "Excitation", "LabSpecimen",
           "em_run_config"]
