"""The simulation part of a report (thesis Figures 7.11-7.13): tracking, loops, FRF, energy.

Works from a :class:`hid.simulation.simulate.SimulationResult` or from the run MCAP it
wrote (recordings ``hybrid`` and ``numerical``, the summary in the session metadata);
both become a :class:`RunData` of plain arrays. Metrics are those hid.simulation computed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hid.reports.document import Section
from hid.reports.format import fmt
from hid.reports.plots import (
    C_MEAS,
    C_MODEL,
    TITLE_Y,
    decimate,
    empty_note,
    legend,
    new_figure,
    style_axes,
)

if TYPE_CHECKING:
    from hid.simulation.simulate import SimulationResult

#: an energy error below this fraction of peak force x peak displacement is round-off
ROUNDOFF = 1e-9
#: length of the zoomed window of the tracking figure (s)
ZOOM_S = 2.0


@dataclass
class RunData:
    """Time histories of one hybrid run (SI) and its summary."""

    t: np.ndarray
    r: np.ndarray
    x: np.ndarray
    F: np.ndarray
    F_fb: np.ndarray
    ag: np.ndarray | None
    u: np.ndarray                      # (samples, DOFs) hybrid
    u_num: np.ndarray | None           # (samples, DOFs) purely numerical
    summary: dict[str, Any] = field(default_factory=dict)
    frfs: list = field(default_factory=list)   # [(label, FRF)] ground acc. -> top DOF
    source: str = ""
    energy: np.ndarray | None = None           # J, cumulative energy error (eq 7.2)

    @property
    def h(self) -> float:
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else 1.0


def from_result(res: SimulationResult) -> RunData:
    """RunData of a SimulationResult (its own FRF estimates and energy history)."""
    H = res.histories
    num = None if res.numerical is None else np.asarray(res.numerical.u)
    u = np.asarray(H.u)
    frfs = []
    if u.ndim == 2 and u.shape[1] and hasattr(res, "frf") and H.ag is not None:
        top = u.shape[1] - 1
        frfs.append(("hybrid", res.frf(top)))
        if num is not None:
            frfs.append(("numerical", res.frf(top, numerical=True)))
    return RunData(res.t, H.r, H.x_meas, H.F, H.F_fb, H.ag, u, num,
                   res.summary(), frfs, energy=H.E_err)


def _dofs(rec) -> np.ndarray:
    cols = sorted((c for c in rec.channels if c.role == "response" and c.name.startswith("u")
                   and c.name[1:].isdigit()), key=lambda c: int(c.name[1:]))
    return np.column_stack([c.data for c in cols]) if cols else np.zeros((rec.n_samples, 0))


def from_session(session, source: str = "") -> RunData:
    """RunData of a run MCAP read back as a Session."""
    recs = {r.name: r for r in session.recordings}
    if "hybrid" not in recs:
        from hid.errors import DataFormatError

        raise DataFormatError(f"{source}: no 'hybrid' recording; not a hid simulate run")
    hy = recs["hybrid"]
    ch = {c.name: c.data for c in hy.channels}
    num = _dofs(recs["numerical"]) if "numerical" in recs else None
    u = _dofs(hy)
    frfs = []
    if ch.get("ag") is not None and u.shape[1]:
        from hid.simulation.metrics import frf_estimate

        frfs.append(("hybrid", frf_estimate(ch["ag"], u[:, -1], hy.time[1] - hy.time[0])))
        if num is not None and num.shape[1]:
            m = min(len(num), len(ch["ag"]))
            frfs.append(("numerical", frf_estimate(ch["ag"][:m], num[:m, -1],
                                                   hy.time[1] - hy.time[0])))
    return RunData(hy.time, ch["r"], ch.get("x_meas", ch.get("x")), ch["F"],
                   ch.get("F_fb", ch["F"]), ch.get("ag"), u, num,
                   dict(session.metadata.get("hid.simulation", {})), frfs, source,
                   ch.get("E_err"))


def tracking_figure(run: RunData):
    """Reference against applied displacement, whole record and a zoom (Figure 7.13)."""
    fig = new_figure(5.4)
    ax1, ax2, ax3 = fig.subplots(3, 1, gridspec_kw={"height_ratios": [2, 2, 1.3]})
    t, sl = run.t, decimate(len(run.t), 6000, [run.r, run.x, run.r - run.x])
    ax1.plot(t[sl], run.r[sl] * 1e3, color=C_MEAS, lw=0.8, label="reference r")
    ax1.plot(t[sl], run.x[sl] * 1e3, color=C_MODEL, lw=0.8, ls="--", label="applied x")
    style_axes(ax1, ylabel="displacement [mm]", title="Reference and applied displacement "
               "(as thesis Figure 7.13)")
    legend(ax1, loc="upper right")
    k = int(np.argmax(np.abs(run.r))) if len(run.r) else 0
    n = int(ZOOM_S / run.h)
    a, b = max(0, k - n // 2), min(len(t), k + n // 2)
    ax2.plot(t[a:b], run.r[a:b] * 1e3, color=C_MEAS, lw=1.2, label="reference r")
    ax2.plot(t[a:b], run.x[a:b] * 1e3, color=C_MODEL, lw=1.2, ls="--", label="applied x")
    style_axes(ax2, ylabel="displacement [mm]", title=f"Zoom on the peak ({fmt(ZOOM_S)} s)")
    e = (run.r - run.x) * 1e3
    ax3.plot(t[sl], e[sl], color="#444444", lw=0.7)
    style_axes(ax3, "time [s]", "r - x [mm]", "Tracking error")
    return fig


def loop_figure(run: RunData):
    """Interface force against applied displacement, and the energy put in by tracking error."""
    fig = new_figure(3.8)
    ax1, ax2 = fig.subplots(1, 2)
    sl = decimate(len(run.t), 8000)
    ax1.plot(run.x[sl] * 1e3, run.F[sl], color=C_MEAS, lw=0.6)
    style_axes(ax1, "applied displacement x [mm]", "interface force F [N]",
               "Force-displacement loop")
    if run.energy is not None and len(run.energy):
        e = np.asarray(run.energy)
        ax2.plot(run.t[sl], e[sl], color=C_MODEL, lw=1.0)
        ax2.axhline(0, color="#888888", lw=0.6)
        work = float(np.max(np.abs(run.F)) * np.max(np.abs(run.x))) if len(run.F) else 0.0
        if np.max(np.abs(e)) <= ROUNDOFF * max(work, 1e-300):
            ax2.text(0.5, 0.9, "zero to round-off", transform=ax2.transAxes, ha="center",
                     fontsize=8, color="#555555")
    else:
        empty_note(ax2, "this run has no energy-error history")
    style_axes(ax2, "time [s]", "energy [J]", "Energy added by tracking error (eq 7.2)")
    return fig


def response_figure(run: RunData):
    """Each DOF's displacement, hybrid against purely numerical."""
    n = run.u.shape[1]
    fig = new_figure(0.8 + 1.3 * max(n, 1))
    if n == 0:
        empty_note(fig.add_subplot(), "no DOF responses in this run")
        return fig
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True))
    sl = decimate(len(run.t), 6000)
    for j, ax in enumerate(axes):
        ax.plot(run.t[sl], run.u[sl, j] * 1e3, color=C_MODEL, lw=0.8, label="hybrid")
        if run.u_num is not None and run.u_num.shape[1] > j:
            m = min(len(run.t), len(run.u_num))
            ax.plot(run.t[:m][sl], run.u_num[:m][sl, j] * 1e3, color=C_MEAS, lw=0.8, ls="--",
                    label="numerical (ideal actuator)")
        style_axes(ax, ylabel=f"u{j + 1} [mm]")
    legend(axes[0], loc="upper right")
    axes[0].set_title("Relative displacement of each DOF", fontsize=10, y=TITLE_Y)
    style_axes(axes[-1], xlabel="time [s]")
    return fig


def frf_vs_numerical_figure(run: RunData):
    """FRF ground acceleration -> top DOF, hybrid against numerical (Figures 7.11, 7.12)."""
    fig = new_figure(4.4)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    j = run.u.shape[1] - 1
    styles = {"hybrid": (C_MODEL, "-"), "numerical": (C_MEAS, "--")}
    for label, frf in run.frfs:
        c, ls = styles.get(label, ("#333333", ":"))
        keep = (frf.freq_hz > 0) & (frf.freq_hz <= 0.25 / run.h)
        ax1.loglog(frf.freq_hz[keep], np.abs(frf.response[keep]), ls, color=c, lw=1.1,
                   label=label)
        ax2.semilogx(frf.freq_hz[keep], np.degrees(np.angle(frf.response[keep])), ls,
                     color=c, lw=1.1)
    style_axes(ax1, ylabel=f"|u{j + 1} / a_g| [s²]",
               title="FRF ground acceleration to the top DOF (as thesis Figures 7.11, 7.12)")
    style_axes(ax2, "frequency [Hz]", "phase [deg]")
    legend(ax1, loc="lower left")
    return fig


def summary_rows(s: dict[str, Any]) -> list[list[str]]:
    tr = s.get("tracking", {}) or {}
    cfg = s.get("config", {}) or {}
    rows = [["stable", str(s.get("stable"))],
            ["diverged at [s]", fmt(s.get("diverged_at"))],
            ["RMS tracking error [mm]", fmt((tr.get("rms_error") or 0) * 1e3)],
            ["peak tracking error [mm]", fmt((tr.get("peak_error") or 0) * 1e3)],
            ["delay of x behind r [ms]", fmt((tr.get("delay") or 0) * 1e3)],
            ["energy error (eq 7.2) [J]", fmt(s.get("energy_error"))],
            ["peak DOF displacement [mm]", ", ".join(fmt(v * 1e3) for v in
                                                     s.get("peak_displacement", []))],
            ["peak interface force [N]", fmt(s.get("peak_force"))],
            ["loop spectral radius", fmt(s.get("loop_spectral_radius"), 8)]]
    if "peak_coil_voltage" in s:
        rows.insert(-1, ["peak coil voltage [V]", fmt(s.get("peak_coil_voltage"))])
    for key, val in (s.get("J") or {}).items():     # a transfer-system run's criteria
        unit = "ms" if key == "J1" else "%"
        rows.append([f"{key} [{unit}]", fmt(val)])
    if s.get("peak_displacement_numerical"):
        rows.append(["peak DOF displacement, numerical [mm]",
                     ", ".join(fmt(v * 1e3) for v in s["peak_displacement_numerical"])])
    for key in ("ground_motion", "scale", "integrator", "dt", "actuator", "scheme", "kp",
                "k_i", "specimen", "transfer_system"):
        if key in cfg and not isinstance(cfg[key], dict):
            rows.append([key, fmt(cfg[key]) if isinstance(cfg[key], float) else str(cfg[key])])
    return rows


def add_run(sec: Section, run: RunData) -> None:
    """Summary table, warnings and the figures of one run."""
    s = run.summary
    if s.get("stable") is False:
        sec.para(s.get("message") or "the hybrid loop was unstable", "warning")
    for w in s.get("warnings", []):
        if w != s.get("message"):
            sec.para(w, "warning")
    sec.table(["quantity", "value"], summary_rows(s), align="lr",
              caption="Tracking metrics and configuration of the run")
    if len(run.t) < 4:
        sec.para("the run has too few samples to plot", "skipped")
        return
    sec.figure(tracking_figure(run), "Reference (integrator command) against applied "
               "displacement, and the tracking error.", "sim-tracking")
    sec.figure(loop_figure(run), "Interface force against applied displacement, and the "
               "energy the tracking error put into the hybrid system.", "sim-loop")
    sec.figure(response_figure(run), "Response of each DOF: hybrid simulation against the "
               "purely numerical solution (ideal actuator).", "sim-dofs")
    if run.frfs:
        sec.figure(frf_vs_numerical_figure(run), "FRF from ground acceleration to the top DOF "
                   "estimated from the hybrid and the numerical time histories.", "sim-frf")
    if s.get("stable") is False:
        sec.para("the run stopped when it diverged: the figures end there", "note")


def add_run_file(sec: Section, path: Path) -> None:
    """Report a run MCAP written by hid simulate."""
    from hid.io.mcap import read_session

    session = read_session(path)
    if session.metadata.get("hid.simulation", {}).get("mode") == "tracking":
        from hid.reports.tracking_section import add_tracking, from_tracking_session

        add_tracking(sec, from_tracking_session(session))
        return
    mc = session.metadata.get("hid.simulation", {}).get("monte_carlo")
    if mc:
        from hid.reports.sim_mc_section import add_summary

        add_summary(sec, mc)
    add_run(sec, from_session(session, str(path)))


__all__ = ["RunData", "from_result", "from_session", "add_run", "add_run_file"]
