"""Physical parameter sets: value, unit, standard deviation and status of each parameter.

This is the in-memory shape of a ``hid.params/1`` parameter file (see
:mod:`hid.io.paramfile` for reading and writing it). Values are SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.arguments import check_real, check_text, shown
from hid.display import Display
from hid.errors import SchemaError
from hid.value import ParameterValue

STATUSES = ("estimated", "known", "assumed", "unidentifiable")

#: electromagnetic actuator: name -> (SI unit, description, must be > 0, required)
EM_PARAMETERS: dict[str, tuple[str, str, bool, bool]] = {
    "m": ("kg", "moving mass", True, True),
    "c_m": ("N s/m", "mechanical damping (current mode)", False, True),
    "K_d": ("N s/m", "eddy-current damping; voltage-mode damping c = c_m + K_d", False, True),
    "k": ("N/m", "actuator stiffness (centring rubber bands)", False, True),
    "Bl": ("N/A", "force constant", True, True),
    "L": ("H", "coil inductance", True, True),
    "R": ("ohm", "coil resistance", True, True),
    "G_c": ("A/V", "amplifier gain in current mode (coil A per stimulus unit)", True, True),
    "G_v": ("V/V", "amplifier gain in voltage mode (coil V per stimulus V)", True, True),
    "L2": ("H", "extended coil model: parallel inductance", True, False),
    "R2": ("ohm", "extended coil model: parallel resistance", True, False),
    "K_s": ("ohm s^0.5", "semi-inductance coil model: Z_e = R + L s + K_s sqrt(s)", True,
            False),
    "K_e": ("ohm s^0.5", "L2R2K coil model: Z_e = R + L s + (L2 s || R2 || K_e sqrt(s))",
            True, False),
    "creep": ("1", "suspension creep (LOG model): 1/k(w) = (1/k)(1 - creep log10(jw/w_ref)),"
              " w_ref = 2 pi 1 Hz", True, False),
    "f_ic": ("Hz", "current amplifier bandwidth: its inner current loop's -3 dB frequency with "
             "the coil blocked (hid.models.current_amp); absent: ideal", True, False),
    "f_ia": ("Hz", "current amplifier's integrator corner: its inner loop K_a (1 + 2 pi f_ia / s) "
             "(hid.models.current_amp); 0 or absent: a P loop", False, False),
    "c": ("N s/m", "voltage-mode damping c = c_m + K_d (fitted when the data cannot split it)",
          False, False),   # >= 0 as c_m and K_d are: a negligible damping is fixed at 0
}

#: hydraulic actuator (thesis eq 3.12, 3.13)
HYD_PARAMETERS: dict[str, tuple[str, str, bool, bool]] = {
    "K_act": ("m/(V s^4)", "actuator gain K_actgain of eq 3.12", True, True),
    "p": ("1/s", "reciprocal of the inherent actuator delay", True, True),
    "zeta_a": ("1", "oil-column damping ratio", True, True),
    "omega_a": ("rad/s", "oil-column eigenfrequency", True, True),
}

DELAY_PREFIX = "tau_"
DELAY_UNIT = "s"


def parameter_table(actuator: str) -> dict[str, tuple[str, str, bool, bool]]:
    """The parameter table for an actuator kind ('electromagnetic' or 'hydraulic')."""
    return EM_PARAMETERS if actuator == "electromagnetic" else HYD_PARAMETERS


@dataclass
class Parameter:
    """One parameter: SI value, unit, optional standard deviation and status.

    Parameters
    ----------
    name : str
        The parameter's name, e.g. ``"Bl"`` or ``"tau_xs_v"`` (a path delay).
    value : float
        The value in SI units.
    unit : str
        The SI unit, e.g. ``"N/A"``.
    std : float, optional
        Standard deviation, same unit; None when not estimated.
    status : str, default "estimated"
        One of :data:`STATUSES`: estimated, known (given, not fitted), assumed or
        unidentifiable.
    note : str, default ""
        Free text, e.g. why the parameter is unidentifiable.
    """

    name: str
    value: float
    unit: str
    std: float | None = None
    status: str = "estimated"
    note: str = ""

    def __post_init__(self) -> None:
        E = SchemaError
        check_text(E, "Parameter name", self.name)
        where = f"parameter {self.name}: "
        self.value = check_real(E, "value", self.value, where=where, finite=False,
                                unit=self.unit if isinstance(self.unit, str) else "")
        check_text(E, "unit", self.unit, where=where)
        if self.std is not None:
            std = check_real(E, "std", self.std, where=where, finite=False)
            if std < 0:
                raise E(f"{where}std = {std!r} must be >= 0 (a standard deviation) or None")
            self.std = std
        check_text(E, "status", self.status, where=where, choices=STATUSES)
        check_text(E, "note", self.note, where=where)

    def as_value(self) -> ParameterValue:
        """The value as a float that carries std, unit, name and status."""
        return ParameterValue(self.value, self.std, self.unit, self.name, self.status)

    def ci(self, level: float = 0.95) -> tuple[float, float] | None:
        """Normal confidence interval at ``level`` (see :meth:`ParameterValue.ci`)."""
        return self.as_value().ci(level)

    def interval95(self) -> tuple[float, float] | None:
        if self.std is None:
            return None
        return (self.value - 1.96 * self.std, self.value + 1.96 * self.std)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"value": float(self.value), "unit": self.unit}
        if self.std is not None:
            d["std"] = float(self.std)
        d["status"] = self.status
        if self.note:
            d["note"] = self.note
        return d


@dataclass
class ParameterSet(Display):
    """The parameters of one actuator, with correlations, sensors and provenance.

    Parameters
    ----------
    actuator : str, default "electromagnetic"
        The actuator kind: ``"electromagnetic"`` or ``"hydraulic"``.
    parameters : dict of str to Parameter, optional
        The parameters by name (see :data:`EM_PARAMETERS`, :data:`HYD_PARAMETERS`).
    correlation_names : list of str, optional
        The names labelling the rows and columns of ``correlation``.
    correlation : numpy.ndarray, optional
        Correlation matrix of the estimated parameters; None when not estimated.
    covariance_names : list of str, optional
        The names labelling the rows and columns of ``covariance``.
    covariance : numpy.ndarray, optional
        A stored covariance matrix of the estimates (SI squared), used for Monte-Carlo
        draws instead of std and correlation; None when not stored.
    sensors : dict, optional
        Per-sensor tables, e.g. ``{"x": {"m_per_unit": ...}}`` (calibration gains).
    provenance : dict, optional
        Where the parameters came from: input files, method, software version.
    diagnostics : dict, optional
        Fit diagnostics: residuals, noise levels, convergence.
    identifiability : dict, optional
        The identifiability analysis of the fit.
    limits : dict of str to float, optional
        The rig's hardware limits (the file's ``[limits]`` table, SI; see
        :class:`hid.models.hardware.HardwareLimits`).
    """

    actuator: str = "electromagnetic"
    parameters: dict[str, Parameter] = field(default_factory=dict)
    correlation_names: list[str] = field(default_factory=list)
    correlation: np.ndarray | None = None
    covariance_names: list[str] = field(default_factory=list)
    covariance: np.ndarray | None = None
    sensors: dict[str, dict[str, Any]] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)
    diagnostics: dict[str, Any] = field(default_factory=dict)
    identifiability: dict[str, Any] = field(default_factory=dict)
    limits: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_text(SchemaError, "actuator", self.actuator, where="ParameterSet: ",
                   choices=("electromagnetic", "hydraulic"))
        if not isinstance(self.parameters, dict) or not all(
                isinstance(p, Parameter) for p in self.parameters.values()):
            raise SchemaError(f"ParameterSet: parameters = {shown(self.parameters)}: give a "
                              "dict of name -> Parameter")

    def __getitem__(self, name: str) -> ParameterValue:
        """The value of ``name``: a float with ``.std``, ``.unit`` and ``.ci(level)``."""
        return self.parameters[name].as_value()

    def __contains__(self, name: str) -> bool:
        return name in self.parameters

    def get(self, name: str, default: float | None = None) -> float | None:
        p = self.parameters.get(name)
        return default if p is None else p.as_value()

    def set(self, name: str, value: float, unit: str | None = None, std: float | None = None,
            status: str = "estimated", note: str = "") -> None:
        if unit is None:
            unit = DELAY_UNIT if name.startswith(DELAY_PREFIX) else parameter_table(
                self.actuator)[name][0]
        self.parameters[name] = Parameter(name, float(value), unit, std, status, note)

    @property
    def delays(self) -> dict[str, float]:
        """Per-path delays in seconds, keyed by path name ('xs_v', ...)."""
        return {n[len(DELAY_PREFIX):]: p.value for n, p in self.parameters.items()
                if n.startswith(DELAY_PREFIX)}

    def values(self) -> dict[str, float]:
        return {n: p.value for n, p in self.parameters.items()}

    def summary(self) -> dict[str, Any]:
        """JSON-safe dict of the same content as the parameter file."""
        out: dict[str, Any] = {
            "actuator": self.actuator,
            "parameters": {n: p.to_dict() for n, p in self.parameters.items()},
        }
        if self.correlation is not None:
            out["correlation"] = {"names": list(self.correlation_names),
                                  "matrix": np.asarray(self.correlation).tolist()}
        if self.covariance is not None:
            out["covariance"] = {"names": list(self.covariance_names),
                                 "matrix": np.asarray(self.covariance).tolist()}
        if self.sensors:
            out["sensors"] = self.sensors
        if self.identifiability:
            out["identifiability"] = self.identifiability
        if self.diagnostics:
            out["diagnostics"] = self.diagnostics
        if self.provenance:
            out["provenance"] = self.provenance
        if self.limits:
            out["limits"] = dict(self.limits)
        return out


def as_parameter_set(obj: Any, argument: str = "params") -> ParameterSet | None:
    """The parameter set of ``obj``: a :class:`ParameterSet` itself, or the ``params`` of a
    result that carries one (a fit result); None for a path (str or os.PathLike).

    Parameters
    ----------
    obj
        A ParameterSet, a result with a ``params`` ParameterSet, or a parameter-file path.
    argument
        The caller's argument name, for the error message.

    Returns
    -------
    ParameterSet or None
        The set, or None when ``obj`` is a path for the caller to read.
    """
    import os

    from hid.errors import SchemaError

    if isinstance(obj, ParameterSet):
        return obj
    if isinstance(getattr(obj, "params", None), ParameterSet):
        return obj.params
    if isinstance(obj, str | os.PathLike):
        return None
    raise SchemaError(f"{argument}: a {type(obj).__name__} is not a parameter set; pass a "
                      "ParameterSet, a fit result or a parameter-file path")


def thesis_parameters() -> ParameterSet:
    """The electromagnetic actuator identified in thesis chapter 5 (SI).

    m 2.275 kg, c_m 5 N s/m, c = c_m + K_d = 11 N s/m, k 210 N/m, Bl 26.31 N/A,
    R 3.58 ohm, L 0.08 H, G_c 4.25, G_v 25; delays of 2 ms from stimulus to displacement
    (1.5 ms amplifier + 0.5 ms LVDT conditioner), consistent across paths.

    Returns
    -------
    ParameterSet
        The values above, each with status "known", and the displacement sensor's
        calibration (inch, 0.0254 m per unit).
    """
    ps = ParameterSet("electromagnetic")
    for name, value in [("m", 2.275), ("c_m", 5.0), ("K_d", 6.0), ("k", 210.0),
                        ("Bl", 26.31), ("L", 0.08), ("R", 3.58), ("G_c", 4.25),
                        ("G_v", 25.0)]:
        ps.set(name, value, status="known")
    # channel delays: amplifier 1.5 ms, LVDT conditioner 0.5 ms, current monitor 0
    for path, tau in [("xs_c", 2.0e-3), ("is_c", 1.5e-3), ("xs_v", 2.0e-3), ("is_v", 1.5e-3),
                      ("xi_v", 0.5e-3)]:
        ps.set(DELAY_PREFIX + path, tau, status="known")
    ps.sensors["displacement"] = {"unit": "in", "m_per_unit": 0.0254}
    return ps
