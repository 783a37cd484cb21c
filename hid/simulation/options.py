"""The grouped options of :func:`hid.simulation.simulate.simulate`.

Instead of thirty keywords, ``simulate`` takes a few frozen option objects, each one
idea: the controller's :class:`Gains`, the :class:`ActuatorOptions`, the
:class:`RunOptions` of the integration, the :class:`SensorNoise`, and, for a run through
a linear transfer system, its :class:`TransferOptions`::

    simulate(params, design=des, gains=Gains(k_i=4900.0), run=RunOptions(duration=5.0))
    simulate(params, gains={"kp": 925.0}, noise={"x": 1e-6, "seed": 3})

Each group is also accepted as a plain dict of its fields (:func:`as_options`); an
unknown key, a value of the wrong type or out of range is a
:class:`~hid.errors.SimulationError` naming the argument (``gains.kp``, ``run.dt``).
The PID gains are ``pid_ki``/``pid_kd``, apart from the I-modification stiffness
``k_i`` (thesis eq 6.20).
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields
from typing import Any, TypeVar

from hid.arguments import is_real
from hid.arguments import named as _field
from hid.errors import Fix, SimulationError
from hid.limits import check_delay, check_gain

#: the actuator kinds of the electromagnetic path
ACTUATOR_KINDS = ("model", "ideal")

T = TypeVar("T")


def as_options(cls: type[T], value: Any, argument: str) -> T:
    """``value`` as an option object of class ``cls``.

    Parameters
    ----------
    cls : type
        The option class (a frozen dataclass such as :class:`Gains`).
    value : cls, dict or None
        The options: an instance, a dict of its fields, or None for the defaults.
    argument : str
        The Python argument the options came from, named in errors (``"gains"``).

    Returns
    -------
    cls
        The option object.

    Raises
    ------
    SimulationError
        On an unknown or missing key, or a value that is neither ``cls`` nor a dict.
    """
    if isinstance(value, cls):
        return value
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise SimulationError(f"{argument}: a {type(value).__name__} is not a {cls.__name__} "
                              f"(or a dict of its fields: {_names(cls)})")
    valid = [f.name for f in fields(cls)]
    unknown = [repr(k) for k in value if k not in valid]
    if unknown:
        raise SimulationError(f"{argument}: unknown key(s) {', '.join(unknown)}; the keys of "
                              f"{cls.__name__} are {_names(cls)}")
    missing = [f.name for f in fields(cls) if f.default is MISSING
               and f.default_factory is MISSING and f.name not in value]
    if missing:
        raise SimulationError(f"{argument}: {', '.join(missing)} is required ({cls.__name__}"
                              f" keys: {_names(cls)})")
    return cls(**value)


def _names(cls) -> str:
    return ", ".join(f.name for f in fields(cls))


def _real(where: str, val: Any, lo: float = -math.inf, optional: bool = True,
          positive: str = "") -> None:
    """A finite real number >= ``lo`` (None when ``optional``); with ``positive`` (what
    leaving it out means) also > 0."""
    if val is None and optional:
        return
    if not is_real(val):
        raise SimulationError(_field(where), f" = {val!r} must be a number")
    if not (math.isfinite(val) and val >= lo):
        bound = f" >= {lo:g}" if lo > -math.inf else ""
        raise SimulationError(_field(where), f" = {val} must be a "
                              f"{'finite ' * (not bound)}number{bound}")
    if positive and not val > 0:
        raise SimulationError(_field(where), f" = {val} must be > 0 (leave it out for "
                              f"{positive})")


def _kind(where: str, val: Any, types: tuple[type, ...], what: str) -> None:
    if not isinstance(val, types) or (isinstance(val, bool) and bool not in types):
        raise SimulationError(_field(where), f" = {val!r} must be {what}")


@dataclass(frozen=True)
class Gains:
    """The controller's gains; None takes the design's.

    Parameters
    ----------
    scheme : str, optional
        Feedforward scheme, one of :data:`hid.models.control.SCHEMES`; None takes the
        design's (``ff_if`` without a design).
    kp : float, optional
        Proportional gain, coil V per m; None takes the design's (without one, half the
        largest gain that keeps the sampled actuator loop stable, warned).
    k_i : float, optional
        I-modification stiffness K_I, N/m (0 = off); None takes the design's.
    pid_ki : float, default 0.0
        Integral gain of a PID controller, V/(m s).
    pid_kd : float, default 0.0
        Derivative gain of a PID controller, V s/m.
    gain_schedule : str, optional
        Vary Kp with the specimen's tangent stiffness (eq 7.13, see
        :mod:`hid.simulation.schedule`): ``"law"`` (the specimen's own stiffness law) or
        ``"online"`` (estimated from the measured force and displacement); None: fixed.
    dynamic_ff : str, optional
        Run the filtered dynamic force feedforward (ff_if only,
        :mod:`hid.simulation.dynamic_ff_sim`): ``"design"`` (designed as ``hid design``
        does) or ``"ORDER@CUTOFF_HZ"``; the run is repeated without it and the tracking
        errors compared. None: none.
    """

    scheme: str | None = None
    kp: float | None = None
    k_i: float | None = None
    pid_ki: float = 0.0
    pid_kd: float = 0.0
    gain_schedule: str | None = None
    dynamic_ff: str | None = None

    def __post_init__(self) -> None:
        if self.scheme is not None:
            _kind("gains.scheme", self.scheme, (str,), "a scheme name (none, ff_r, ff_x, "
                  "ff_if)")
        _real("gains.kp", self.kp, 0.0)
        _real("gains.k_i", self.k_i, 0.0)
        _real("gains.pid_ki", self.pid_ki, optional=False)
        _real("gains.pid_kd", self.pid_kd, optional=False)
        for name in ("kp", "k_i", "pid_ki", "pid_kd"):
            check_gain(getattr(self, name), SimulationError, _field(f"gains.{name}"))
        if self.gain_schedule is not None and self.gain_schedule not in ("law", "online"):
            raise SimulationError(_field("gains.gain_schedule"), f" = {self.gain_schedule!r}"
                                  " must be 'law' or 'online' (or left out: a fixed Kp)")
        if self.dynamic_ff is not None:
            _kind("gains.dynamic_ff", self.dynamic_ff, (str,), "'design' or "
                  "'ORDER@CUTOFF_HZ'")


@dataclass(frozen=True)
class ActuatorOptions:
    """The physical actuator of the electromagnetic path and its command.

    Parameters
    ----------
    kind : str, default "model"
        ``"model"`` (the identified actuator, exact ZOH, its delay) or ``"ideal"``
        (applies the command exactly).
    delay : float, optional
        The actuator's loop delay, s; None for the parameter set's ``tau_xs_v``.
    u_max : float, optional
        Coil-voltage limit (saturation), V; None for no amplifier limit.
    extrapolation : int, default 0
        Lagrange extrapolation order of the command (0 = none).
    extrapolation_lead : float, optional
        Lead time of the extrapolation, s; None for the actuator delay.
    """

    kind: str = "model"
    delay: float | None = None
    u_max: float | None = None
    extrapolation: int = 0
    extrapolation_lead: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in ACTUATOR_KINDS:
            raise SimulationError(_field("actuator.kind"), f" '{self.kind}' is not 'model' or "
                                  "'ideal'")
        _real("actuator.delay", self.delay, 0.0)
        check_delay(self.delay, SimulationError, _field("actuator.delay"))
        _real("actuator.u_max", self.u_max, 0.0, positive="no amplifier limit")
        _real("actuator.extrapolation", self.extrapolation, 0.0, optional=False)
        _real("actuator.extrapolation_lead", self.extrapolation_lead, 0.0)


@dataclass(frozen=True)
class RunOptions:
    """The run: step, length, excitation scale, integrator and how the run is checked.

    Parameters
    ----------
    dt : float, optional
        Controller and integration step, s; None for 1e-3 s (1/4096 s through a
        transfer system).
    duration : float, optional
        Simulate only this long, s; None for the whole record.
    scale : float, default 1.0
        Factor on the ground motion.
    integrator : str, default "caa"
        The integrator, a key of :data:`hid.simulation.integrators.METHODS`; None means
        ``"caa"`` (a transfer system takes ``"rk4"`` only).
    alpha, rho : float, optional
        Override the integrator's alpha and rho (see
        :func:`hid.simulation.integrators.integrator`); None keeps its defaults.
    fast : bool, optional
        None uses the LTI kernel when the loop is linear and the compiled per-step loop
        (:mod:`hid.simulation.compiled`) otherwise; False the Python per-step loop.
    divergence_limit : float, optional
        Displacement at which the run counts as diverged and stops, m; None for 100
        times the numerical peak (at least 0.01 m).
    compare_numerical : bool, default True
        Also run the purely numerical structure as a reference (it is run anyway when
        ``divergence_limit`` is None, to set that limit).
    """

    dt: float | None = None
    duration: float | None = None
    scale: float = 1.0
    integrator: str | None = "caa"
    alpha: float | None = None
    rho: float | None = None
    fast: bool | None = None
    divergence_limit: float | None = None
    compare_numerical: bool = True

    def __post_init__(self) -> None:
        _real("run.dt", self.dt, positive="the default step")
        _real("run.duration", self.duration, 0.0, positive="the whole record")
        _real("run.scale", self.scale, optional=False)
        if self.integrator is not None:
            _kind("run.integrator", self.integrator, (str,), "an integrator name (see hid "
                  "integrators)")
        _real("run.alpha", self.alpha)
        _real("run.rho", self.rho)
        if self.fast is not None:
            _kind("run.fast", self.fast, (bool,), "True, False or None")
        _real("run.divergence_limit", self.divergence_limit,
              positive="100 times the numerical peak")
        _kind("run.compare_numerical", self.compare_numerical, (bool,), "True or False")


@dataclass(frozen=True)
class SensorNoise:
    """White noise on the measured displacement and force, seeded.

    Parameters
    ----------
    x : float, default 0.0
        Standard deviation of the displacement-sensor noise, m.
    F : float, default 0.0
        Standard deviation of the load-cell noise, N.
    seed : int, default 0
        Seed of the noise generator (through a transfer system: of the lab's noise).
    """

    x: float = 0.0
    F: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        _real("noise.x", self.x, 0.0, optional=False)
        _real("noise.F", self.F, 0.0, optional=False)
        _kind("noise.seed", self.seed, (numbers.Integral,), "a whole number >= 0")
        if self.seed < 0:
            raise SimulationError(_field("noise.seed"), f" = {self.seed} must be a whole "
                                  "number >= 0")


@dataclass(frozen=True)
class TransferOptions:
    """A run through a linear transfer system instead of the electromagnetic actuator
    (:func:`hid.simulation.simulate_transfer.simulate_transfer`, whose options these are).

    Parameters
    ----------
    system : str, os.PathLike or TransferSystem
        A ``hid.transfer/1`` file, a TransferSystem, or ``"ideal"`` (perfect tracking).
    controller : str, os.PathLike or TFController, optional
        The tracking controller (a ``hid.controller/1`` file); not for ``"ideal"``.
    pad : float, default 0.0
        Seconds of zeros before and after the record (the vRTHS benchmark pads 5 s).
    converters : bool, default True
        The lab's A/D and D/A converters (saturation, quantisation).
    noise : bool, default True
        The lab's sensor noise (seeded by ``SensorNoise.seed``).
    force_delay : bool, default True
        The lab's one-sample delay of the measured force.
    perturb : int, default 0
        Also run this many perturbed plants, as the vRTHS benchmark does (a
        servo-hydraulic transfer-system file; :mod:`hid.simulation.transfer_perturb`).
    scheduler : str, optional
        Where the perturbed plants run as Dask tasks (:mod:`hid.engine`: None auto,
        ``"synchronous"``, ``"local"`` or ``tcp://HOST:PORT``).
    """

    system: Any
    controller: Any = None
    pad: float = 0.0
    converters: bool = True
    noise: bool = True
    force_delay: bool = True
    perturb: int = 0
    scheduler: str | None = None

    def __post_init__(self) -> None:
        from hid.models.transfer_system import TransferSystem
        from hid.simulation.tfcontroller import TFController

        if self.system is None:
            raise SimulationError("transfer.controller applies with a transfer system (",
                                  Fix("transfer", "FILE", text=""), "); the electromagnetic "
                                  "path takes design or gains.kp")
        _kind("transfer.system", self.system, (str, os.PathLike, TransferSystem),
              "a hid.transfer/1 file, a TransferSystem or 'ideal'")
        if self.controller is not None:
            _kind("transfer.controller", self.controller, (str, os.PathLike, TFController),
                  "a hid.controller/1 file or a TFController")
        if not (is_real(self.pad) and math.isfinite(self.pad) and self.pad >= 0):
            raise SimulationError(_field("transfer.pad"), f" = {self.pad} must be a number "
                                  ">= 0 (seconds of zeros)")
        for name in ("converters", "noise", "force_delay"):
            _kind(f"transfer.{name}", getattr(self, name), (bool,), "True or False")


__all__ = ["Gains", "ActuatorOptions", "RunOptions", "SensorNoise", "TransferOptions",
           "as_options", "ACTUATOR_KINDS"]
