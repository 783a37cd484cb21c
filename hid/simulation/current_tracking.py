"""A tracking run in current mode, with the current amplifier's finite inner loop.

The displacement loop ``s = Kp_c (r - x)`` (Kp_c: stimulus units per m) is sampled at the
controller step ``dt`` and its output held (zero-order hold) around the actuator in
current mode inside its amplifier: the continuous state space of
:meth:`hid.models.electromagnetic.EMActuator.state_space` (``"current"``: the P or PI
current loop of :mod:`hid.models.current_amp` when the actuator has ``f_ic``, the ideal
``i = G_c s`` without), with the rigidly attached linear specimen. Between samples the
plant is advanced exactly (ZOH discretisation, :func:`hid.models.sampling.discretise`)::

    z[k+1] = Phi z[k] + Gamma s[k],    s[k] = Kp_c (r[k] - x[k])

The run reports the tracking metrics of :mod:`hid.simulation.tracking_metrics` (the
step-response standard per edge), the coil current and the largest closed-loop
eigenvalue modulus (the sampled loop is stable when it is below 1); an unstable run says
UNSTABLE.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.errors import DesignError, SimulationError
from hid.models.current_amp import describe
from hid.models.electromagnetic import EMActuator
from hid.models.hardware import LimitExceeded
from hid.models.params import ParameterSet
from hid.models.sampling import discretise
from hid.models.specimens import Specimen
from hid.simulation.reference import Reference, reference
from hid.simulation.tracking_metrics import TrackingMetrics, tracking_metrics


@dataclass
class CurrentTrackingResult:
    """A current-mode tracking run: the histories (SI), the metrics and the verdict."""

    t: np.ndarray
    r: np.ndarray
    x: np.ndarray
    i: np.ndarray
    s: np.ndarray
    metrics: TrackingMetrics
    kp_c: float
    amplifier: str
    spectral_radius: float
    warnings: list[str] = field(default_factory=list)
    #: the rig's limits this run passed (current, stroke), :func:`hid.models.hardware.exceedances`
    limits_exceeded: list[LimitExceeded] = field(default_factory=list)

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    def write(self, path: Any, **_: Any) -> None:
        """Refused: the run records x, i and s only, not a run file's histories."""
        raise SimulationError(
            f"{path}: a current-mode tracking run records the displacement, coil current "
            "and stimulus only, not the histories a run file holds; use summary() (or "
            "plot the arrays t, r, x, i, s), or write a run file from a voltage-mode run")

    def summary(self) -> dict[str, Any]:
        """JSON-safe dict of the run's numbers."""
        return {"mode": "current", "kp_c": self.kp_c, "amplifier": self.amplifier,
                "stable": self.stable, "spectral_radius": self.spectral_radius,
                "tracking": self.metrics.to_dict(),
                "peak_current_a": float(np.max(np.abs(self.i))) if self.i.size else 0.0,
                "limits_exceeded": [e.to_dict() for e in self.limits_exceeded],
                "warnings": list(self.warnings)}


def _actuator(params: ParameterSet | EMActuator, spec: Specimen) -> EMActuator:
    act = params if isinstance(params, EMActuator) else EMActuator.from_params(params)
    return act.with_specimen(spec.K, spec.C, spec.M)


def track_current_mode(params: ParameterSet | EMActuator, kp_c: float, reference_spec: Any,
                       dt: float = 1e-3, spec: Specimen | None = None) -> CurrentTrackingResult:
    """Follow a commanded displacement in current mode with the P loop ``Kp_c``.

    Parameters
    ----------
    params : ParameterSet or EMActuator
        The actuator, with its amplifier (``f_ic``, ``f_ia``) when it holds one.
    kp_c : float
        The loop gain, stimulus units per m (amperes per m over G_c).
    reference_spec : str, Reference or tuple
        The command (:func:`hid.simulation.reference.reference`: ``square:a=...`` etc.).
    dt : float, default 1e-3
        The controller step, s.
    spec : Specimen, optional
        The rigidly attached linear specimen.

    Returns
    -------
    CurrentTrackingResult
        Histories, metrics, the amplifier model and the stability verdict.
    """
    if not (np.isfinite(kp_c) and kp_c >= 0):
        raise DesignError(f"kp_c = {kp_c!r} must be a finite gain >= 0 (stimulus units per m)")
    spec = spec or Specimen()
    act = _actuator(params, spec)
    ref: Reference = reference(reference_spec, dt)
    A, B, C, D = act.state_space("current")
    phi, gam, _, _ = discretise(A, B[:, :1], C, D, ref.dt, "zoh")
    cx, ci = C[0], C[3]
    rho = float(np.max(np.abs(np.linalg.eigvals(phi - kp_c * gam @ cx[None, :]))))
    n = len(ref.r)
    z = np.zeros(len(A))
    x, i, s = np.empty(n), np.empty(n), np.empty(n)
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n):
            x[k] = cx @ z
            s[k] = kp_c * (ref.r[k] - x[k])
            i[k] = ci @ z + D[3, 0] * s[k]
            z = phi @ z + gam[:, 0] * s[k]
    warnings = [] if rho < 1.0 else [
        f"UNSTABLE: the sampled current-mode loop at Kp_c = {kp_c:.4g} per m has a "
        f"closed-loop eigenvalue of modulus {rho:.4g} >= 1 (lower the gain)"]
    return CurrentTrackingResult(ref.t, ref.r, x, i, s, tracking_metrics(ref.r, x, ref.dt),
                                 float(kp_c), describe(act.f_ic, act.f_ia), rho, warnings)


__all__ = ["CurrentTrackingResult", "track_current_mode"]
