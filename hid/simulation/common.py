"""What every kind of hybrid run shares: the result type, warnings reported as they arise,
the structure argument and the scaled ground motion on the integration grid.

Both :mod:`hid.simulation.simulate` (the electromagnetic actuator) and
:mod:`hid.simulation.simulate_transfer` (any transfer system) build on it, so neither
imports the other's internals.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hid.errors import SimulationError
from hid.models.structure import Structure, thesis_structure
from hid.result import Result
from hid.simulation import metrics
from hid.simulation.excitation import GroundMotion, ground_motion, on_grid, scaled
from hid.simulation.histories import Histories
from hid.simulation.runconfig import RunConfig, TransferRunConfig


@dataclass
class SimulationResult(Result):
    """Time histories (SI), metrics, warnings and the configuration of one run.

    Parameters
    ----------
    t : numpy.ndarray
        Time of each step, s.
    histories : Histories
        One attribute per history (:class:`~hid.simulation.histories.Histories`, units
        there): ``u``, ``v``, ``a`` (steps x DOFs; m, m/s, m/s^2 relative to the
        ground), the loop registers of :data:`hid.simulation.hybrid.REGISTERS` (target
        ``r`` and sent command ``r_sent``, actuator ``x`` and ``v_act``, measured
        ``x_meas``, specimen force ``F``, measured ``F_meas``, fed-back ``F_fb``, coil
        current ``i`` and voltage ``u_coil``), ground acceleration ``ag``, the ideal
        specimen force ``F_ideal`` and the energy error ``E_err`` (J, eq 7.2); also a
        read-only Mapping by name (``histories["u"]``).
    config : RunConfig or TransferRunConfig
        The run's configuration (:mod:`hid.simulation.runconfig`): ground motion,
        integrator, dt, gains, specimen, extrapolation, noise, divergence limit,
        kernel; ``config.to_dict()`` is ``summary()["config"]``.
    stable : bool, default True
        False when the run diverged or the loop's spectral radius exceeds 1.
    diverged_at : float, optional
        Time at which the run diverged and was stopped, s; None if it did not.
    message : str, default ""
        The UNSTABLE message when not stable; "" otherwise.
    warnings : list of str, optional
        Every warning of the run (the UNSTABLE message first).
    loop_spectral_radius : float, optional
        Spectral radius of the linear hybrid loop's step matrix; None for a nonlinear
        loop.
    numerical : Histories, optional
        The purely numerical reference run: ``u``, ``v``, ``a`` (and, on the
        electromagnetic path, the ideal-actuator loop's registers); None when not run.
    frfs : list of FRF, optional
        With a multisine: FRFs ground acceleration -> each DOF, hybrid and numerical.
    elapsed_s : float, default 0.0
        Wall-clock time of the call, s.
    limits_exceeded : list of LimitExceeded, optional
        The hardware limits the run passed (:mod:`hid.models.hardware`), each also a
        warning starting with LIMIT.
    dynamic_ff : dict, optional
        With ``gains.dynamic_ff``: the tracking error with and without the dynamic force
        feedforward, from the two time-domain runs
        (:func:`hid.simulation.dynamic_ff_sim.comparison`).
    """

    t: np.ndarray
    histories: Histories
    config: RunConfig | TransferRunConfig
    stable: bool = True
    diverged_at: float | None = None
    message: str = ""
    warnings: list[str] = field(default_factory=list)
    loop_spectral_radius: float | None = None
    numerical: Histories | None = None
    frfs: list = field(default_factory=list)
    elapsed_s: float = 0.0
    limits_exceeded: list = field(default_factory=list)
    dynamic_ff: dict | None = None

    @property
    def h(self) -> float:
        return float(self.config.dt)

    def peak_displacement(self) -> list[float]:
        u = self.histories.u
        return [float(v) for v in np.max(np.abs(u), axis=0)] if len(u) else []

    def tracking(self) -> dict[str, float]:
        """RMS and peak tracking error and the delay (:func:`hid.simulation.metrics.tracking`);
        computed once for the run's arrays (the run file, the summary and the report all ask)."""
        H, h = self.histories, self.h
        memo = self.__dict__.get("_tracking")
        if memo is None or memo[0] is not H.r or memo[1] is not H.x_meas or memo[2] != h:
            memo = (H.r, H.x_meas, h, metrics.tracking(H.r, H.x_meas, h))
            self.__dict__["_tracking"] = memo
        return dict(memo[3])

    def frf(self, dof: int = 0, numerical: bool = False):
        """FRF ground acceleration -> DOF ``dof`` displacement (multisine lines or Welch H1)."""
        H = self.numerical if numerical else self.histories
        if H is None:
            raise SimulationError("the purely numerical solution was not computed")
        ag = self.histories.ag
        n = min(len(H.u), len(ag))
        ex = self.config.excitation
        name = f"{'numerical' if numerical else 'hybrid'} u{dof + 1}/ag"
        return metrics.frf_estimate(ag[:n], H.u[:n, dof], self.h,
                                    None if ex is None else ex.lines_hz,
                                    None if ex is None else ex.period, name=name)

    def energy_error(self) -> float:
        """-int (F_fb - F_ideal) dr (J), eq 7.2; the history is ``histories.E_err``."""
        E = self.histories.E_err
        return float(E[-1]) if len(E) else 0.0

    def summary(self) -> dict[str, Any]:
        """JSON-safe summary (SI)."""
        out: dict[str, Any] = {
            "stable": self.stable, "diverged_at": self.diverged_at, "message": self.message,
            "peak_displacement": self.peak_displacement(), "tracking": self.tracking(),
            "energy_error": self.energy_error(),
            "loop_spectral_radius": self.loop_spectral_radius,
        }
        if self.numerical is not None:
            un = self.numerical.u
            out["peak_displacement_numerical"] = [float(v) for v in np.max(np.abs(un), axis=0)]
        H = self.histories
        out["peak_force"] = float(np.max(np.abs(H.F))) if len(H.F) else 0.0
        if H.u_coil is not None:
            out["peak_coil_voltage"] = float(np.max(np.abs(H.u_coil))) if len(H.F) else 0.0
        out["limits_exceeded"] = [e.to_dict() for e in self.limits_exceeded]
        if self.dynamic_ff is not None:
            out["dynamic_ff"] = dict(self.dynamic_ff)
        out["steps"] = int(len(self.t) - 1)
        out["elapsed_s"] = self.elapsed_s
        out["config"] = self.config.to_dict()
        out["warnings"] = list(self.warnings)
        return out

    def write(self, path: str | os.PathLike, force: bool = False, csv_dir=None) -> Path:
        """Write the run as an MCAP session (and CSV files into ``csv_dir`` if given)."""
        from hid.io.runfile import write_result

        return write_result(self, path, force, csv_dir)


class Warnings(list):
    """A list of warnings that also reports each one as it arises (before the run)."""

    def __init__(self, callback=None) -> None:
        super().__init__()
        self.callback = callback

    def append(self, msg: str) -> None:
        super().append(msg)
        if self.callback is not None:
            self.callback(msg)

    def __iadd__(self, msgs):
        for m in msgs:
            self.append(m)
        return self


def load_structure(structure) -> Structure:
    if structure is None:
        return thesis_structure()
    if isinstance(structure, Structure):
        return structure
    from hid.io.fileio import as_path
    from hid.io.structfile import read_structure

    return read_structure(as_path(structure, "structure",
                                  "a Structure or a structure-file path"))


def excitation(spec, scale: float, dt: float, duration: float | None,
                warnings: list[str]) -> tuple[GroundMotion, np.ndarray]:
    """The ground motion (scaled) and its acceleration on the integration grid."""
    gm = ground_motion(spec, dt)
    if scale != 1.0:
        gm = scaled(gm, scale)
    ag, w = on_grid(gm, dt, duration)
    warnings += w
    return gm, ag
