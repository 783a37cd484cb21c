"""The result of a tracking run (:func:`hid.simulation.tracking.simulate_tracking`).

A :class:`TrackingResult` is a :class:`~hid.simulation.common.SimulationResult` whose one
"DOF" is the actuator: ``histories.u[:, 0]`` is its displacement, ``histories.r`` the
command, ``histories.u_coil`` the coil voltage the amplifier applied (``u_demand`` the
controller's, before saturation). Its ``summary()`` holds ``"mode": "tracking"``, the
``"tracking"`` metrics (:class:`~hid.simulation.tracking_metrics.TrackingMetrics`),
``"limits_exceeded"`` and, with a chirp, the empirical ``"closed_loop_frf"``; it is
written as a run file whose recording is ``tracking`` (and ``measured`` when a lab
recording was compared).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.data.recording import FRF, Channel, Recording
from hid.models.hardware import HardwareLimits, LimitExceeded
from hid.simulation.common import SimulationResult
from hid.simulation.runconfig import _Config
from hid.simulation.tracking_metrics import TrackingMetrics

#: log-spaced bands of the empirical closed-loop FRF over the chirp's band
BINS = 250


@dataclass(frozen=True)
class TrackingConfig(_Config):
    """The configuration of a tracking run (``summary()["config"]``; SI).

    Parameters
    ----------
    params_sha256 : str or None
        sha256 of the parameter file (None in memory).
    reference, reference_kind : str
        The command's spec (or file) and kind (square, sine, chirp, file).
    dt : float
        Controller step, s.
    scheme : str
        Feedforward scheme.
    kp, ki, kd : float
        Proportional (V/m), PID integral (V/(m s)) and derivative (V s/m) gains.
    k_ff : float
        Feedforward stiffness of ff_r / ff_x, N/m.
    specimen : str
        The specimen kind.
    specimen_initial_stiffness : float
        Its initial stiffness, N/m.
    delay_steps : float
        The actuator's loop delay in steps (whole plus fraction).
    u_max : float or None
        ``ActuatorOptions.u_max``, V.
    limits : dict
        The hardware limits in force (SI).
    noise_x, noise_F : float
        Sensor noise standard deviations, m and N.
    specimen_KCM : list of float or None
        A linear specimen's [K, C, M]; None for a nonlinear one.
    mode : str, default "tracking"
        What ran.
    """

    params_sha256: str | None
    reference: str
    reference_kind: str
    dt: float
    scheme: str
    kp: float
    ki: float
    kd: float
    k_ff: float
    specimen: str
    specimen_initial_stiffness: float
    delay_steps: float
    u_max: float | None
    limits: dict
    noise_x: float
    noise_F: float
    specimen_KCM: list | None
    mode: str = "tracking"
    excitation: None = None


def empirical_frf(r: np.ndarray, x: np.ndarray, h: float, band_hz: tuple[float, float]
                  ) -> FRF:
    """x / r from a chirp run: the whole record's spectra (the chirp fades in and out, so
    both start and end at rest and no window is needed), as ``sum X R* / sum |R|^2`` over
    BINS log-spaced bands of the chirp's band (a local H1); coherence from the same sums."""
    X, Rf = np.fft.rfft(np.asarray(x, float)), np.fft.rfft(np.asarray(r, float))
    f = np.fft.rfftfreq(len(r), h)
    edges = np.geomspace(band_hz[0], band_hz[1], BINS + 1)
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        k = (f >= lo) & (f < hi)
        if not np.any(k):
            continue
        Srr, Sxx = np.sum(np.abs(Rf[k]) ** 2), np.sum(np.abs(X[k]) ** 2)
        Sxr = np.sum(X[k] * np.conj(Rf[k]))
        if Srr > 0:
            rows.append((np.sum(f[k] * np.abs(Rf[k]) ** 2) / Srr, Sxr / Srr,
                         abs(Sxr) ** 2 / max(Srr * Sxx, 1e-300)))
    fr, H, coh = (np.array(c) for c in zip(*rows, strict=True))
    return FRF(fr, H, "reference", "displacement", coherence=np.clip(coh, 0, 1),
               name="tracking run x/r (chirp)")


def frf_dict(frf: FRF) -> dict[str, list[float]]:
    """``{"frequency_hz", "magnitude", "phase_deg"}`` of an FRF (phase unwrapped)."""
    return {"frequency_hz": frf.freq_hz.tolist(), "magnitude": np.abs(frf.response).tolist(),
            "phase_deg": np.degrees(np.unwrap(np.angle(frf.response))).tolist()}


@dataclass
class TrackingResult(SimulationResult):
    """A tracking run: the fields of :class:`SimulationResult` plus those below.

    Parameters
    ----------
    t, histories, config : numpy.ndarray, Histories, TrackingConfig
        Time (s), the histories (one "DOF": the actuator) and the configuration.
    stable, diverged_at, message, warnings, loop_spectral_radius, numerical, frfs, elapsed_s
        As for :class:`SimulationResult` (``frfs``: the chirp's empirical x/r).
    dynamic_ff : dict, optional
        As for :class:`SimulationResult`: the tracking error with and without the
        dynamic force feedforward (``gains.dynamic_ff``).
    reference : Reference, optional
        The command.
    u_demand : numpy.ndarray, optional
        Coil voltage the controller demanded (delayed as the amplifier sees it), V.
    limits : HardwareLimits
        The hardware limits in force.
    metrics : TrackingMetrics, optional
        The tracking metrics.
    limits_exceeded : list of LimitExceeded
        Every limit the run passed.
    measured : (numpy.ndarray, numpy.ndarray), optional
        A recorded lab response (t s, x m) compared with the prediction.
    prediction_error : dict, optional
        Prediction minus recording: rms_m, peak_m, nrms_pct, samples.
    recording : str, default "tracking"
        The run file's recording name.
    specimen_energy : dict, optional
        A specimen with memory under a periodic command: the energy it dissipated over
        the last whole period, ``{"dissipated_per_cycle_J", "period_s"}``.
    checked : dict of str to numpy.ndarray, optional
        The history each limit is checked on, by quantity (the amplifier's: demanded,
        the current as ``(u - Bl x') / R``, the current the voltage would drive).
    """

    reference: Any = None
    u_demand: np.ndarray | None = None
    limits: HardwareLimits = field(default_factory=HardwareLimits)
    metrics: TrackingMetrics | None = None
    limits_exceeded: list[LimitExceeded] = field(default_factory=list)
    measured: tuple[np.ndarray, np.ndarray] | None = None
    prediction_error: dict[str, float] | None = None
    checked: dict[str, np.ndarray] = field(default_factory=dict)
    recording: str = "tracking"
    specimen_energy: dict[str, float] | None = None

    def summary(self) -> dict[str, Any]:
        """JSON-safe summary (SI): mode, tracking, limits_exceeded, peaks, config."""
        H = self.histories

        def peak(y):
            return float(np.max(np.abs(y))) if y is not None and len(y) else 0.0

        out: dict[str, Any] = {
            "mode": "tracking", "stable": self.stable, "diverged_at": self.diverged_at,
            "message": self.message,
            "tracking": None if self.metrics is None else self.metrics.to_dict(),
            "limits": self.limits.to_dict(),
            "limits_exceeded": [e.to_dict() for e in self.limits_exceeded],
            "peak_displacement": [peak(H.x)], "peak_velocity": peak(H.v_act),
            "peak_current": peak(H.i), "peak_coil_voltage": peak(H.u_coil),
            "peak_coil_voltage_demanded": peak(self.u_demand), "peak_force": peak(H.F),
            "loop_spectral_radius": self.loop_spectral_radius,
            "steps": int(len(self.t) - 1), "elapsed_s": self.elapsed_s,
        }
        if self.frfs:
            out["closed_loop_frf"] = frf_dict(self.frfs[0])
        if self.prediction_error is not None:
            out["prediction_error"] = dict(self.prediction_error)
        if self.specimen_energy is not None:
            out["specimen_energy"] = dict(self.specimen_energy)
        if self.dynamic_ff is not None:
            out["dynamic_ff"] = dict(self.dynamic_ff)
        out["config"] = self.config.to_dict()
        out["warnings"] = list(self.warnings)
        return out

    def extra_recordings(self) -> list[Recording]:
        """The recorded lab response, as a recording ``measured``, when one was given."""
        if self.measured is None:
            return []
        t, x = self.measured
        fs = 1.0 / float(np.median(np.diff(t)))
        return [Recording("measured", fs, [Channel("x", "displacement", np.asarray(x), "m",
                                                   "m", {"description": "recorded lab "
                                                         "response"})],
                          t0=float(t[0]), metadata={"kind": "measured lab response"})]


__all__ = ["TrackingResult", "TrackingConfig", "empirical_frf", "frf_dict"]
