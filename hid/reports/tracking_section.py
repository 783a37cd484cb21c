"""The tracking-test part of a report (thesis chapter 6, Figs 6.19-6.21: command, response, error).

Works from a :class:`hid.simulation.tracking_result.TrackingResult` or from the run file
it wrote (recording ``tracking``, and ``measured`` when a lab recording was compared;
the summary in the session metadata); both become a :class:`TrackingRun` of plain
arrays. Every number is the one hid.simulation computed; a limit passed is a LIMIT line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hid.reports.document import Section
from hid.reports.format import fmt
from hid.reports.plots import C_MEAS, C_MODEL, C_THIRD, C_WARN, decimate, legend, new_figure
from hid.reports.plots import style_axes as _style

#: the zoom of the tracking figure shows this many seconds from the first complete edge
ZOOM_S = 1.0


@dataclass
class TrackingRun:
    """Histories of one tracking run (SI) and its summary."""

    t: np.ndarray
    r: np.ndarray
    x: np.ndarray
    i: np.ndarray | None
    u_coil: np.ndarray | None
    summary: dict[str, Any] = field(default_factory=dict)
    measured: tuple[np.ndarray, np.ndarray] | None = None
    frf: Any = None                 # the empirical closed loop x/r (an FRF), chirp only


def from_tracking_result(res) -> TrackingRun:
    """TrackingRun of a TrackingResult."""
    H = res.histories
    return TrackingRun(res.t, H.r, H.x, H.i, H.u_coil, res.summary(), res.measured,
                       res.frfs[0] if res.frfs else None)


def from_tracking_session(session) -> TrackingRun:
    """TrackingRun of a tracking run file read back as a Session."""
    recs = {r.name: r for r in session.recordings}
    tr = recs["tracking"]
    ch = {c.name: c.data for c in tr.channels}
    meas = None
    if "measured" in recs:
        m = recs["measured"]
        meas = (m.time, m.channels[0].data)
    return TrackingRun(tr.time, ch["r"], ch["x"], ch.get("i"), ch.get("u_coil"),
                       dict(session.metadata.get("hid.simulation", {})), meas,
                       session.frfs[0] if session.frfs else None)


def _zoom(run: TrackingRun) -> slice:
    """A window from just before the second edge (the first is the start from rest)."""
    from hid.simulation.tracking_metrics import edges

    e = edges(run.r)
    h = float(run.t[1] - run.t[0]) if len(run.t) > 1 else 1.0
    k = int(e[1]) if len(e) > 1 else 0
    return slice(max(0, k - int(0.05 * ZOOM_S / h)), min(len(run.t), k + int(ZOOM_S / h)))


def tracking_figure(run: TrackingRun):
    """Command and response (and the recording), a zoom on one edge, and the error."""
    fig = new_figure(5.6)
    ax1, ax2, ax3 = fig.subplots(3, 1, gridspec_kw={"height_ratios": [2, 2, 1.3]})
    sl = decimate(len(run.t), 6000, [run.r, run.x, run.r - run.x])
    z = _zoom(run)
    for ax, s in ((ax1, sl), (ax2, z)):
        ax.plot(run.t[s], run.r[s] * 1e3, color=C_MEAS, lw=0.9, label="command r")
        ax.plot(run.t[s], run.x[s] * 1e3, color=C_MODEL, lw=0.9, label="predicted x")
        if run.measured is not None:
            tm, xm = run.measured
            keep = (tm >= run.t[s][0]) & (tm <= run.t[s][-1])
            ax.plot(tm[keep], xm[keep] * 1e3, color=C_THIRD, lw=0.8, ls="--",
                    label="measured x")
    _style(ax1, ylabel="displacement [mm]", title="Tracking test: command and response "
           "(as thesis Figures 6.19-6.21)")
    legend(ax1, loc="upper right")
    _style(ax2, ylabel="displacement [mm]", title=f"Zoom on an edge ({fmt(ZOOM_S)} s)")
    ax3.plot(run.t[sl], (run.r - run.x)[sl] * 1e3, color="#444444", lw=0.7, label="r - x")
    if run.measured is not None:
        tm, xm = run.measured
        xp = np.interp(tm - tm[0], run.t, run.x)
        ax3.plot(tm, (xp - xm) * 1e3, color=C_THIRD, lw=0.7, label="predicted - measured")
    _style(ax3, "time [s]", "error [mm]", "Tracking error")
    legend(ax3, loc="upper right")
    return fig


def amplifier_figure(run: TrackingRun):
    """Coil current and voltage against the amplifier's limits."""
    lim = run.summary.get("limits", {}) or {}
    fig = new_figure(3.4)
    axes = fig.subplots(1, 2)
    sl = decimate(len(run.t), 6000, [y for y in (run.i, run.u_coil) if y is not None])
    for ax, y, key, unit in ((axes[0], run.i, "current", "A"),
                             (axes[1], run.u_coil, "voltage", "V")):
        if y is not None:
            ax.plot(run.t[sl], np.asarray(y)[sl], color=C_MEAS, lw=0.8)
        if key in lim:
            for sgn in (1, -1):
                ax.axhline(sgn * lim[key], color=C_WARN, lw=0.9, ls="--",
                           label="limit" if sgn > 0 else None)
        _style(ax, "time [s]", f"coil {key} [{unit}]", f"Coil {key}")
        legend(ax, loc="upper right")
    return fig


def frf_figure(frf):
    """The empirical closed loop x/r of a chirp run: magnitude and phase."""
    fig = new_figure(4.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.loglog(frf.freq_hz, np.abs(frf.response), color=C_MODEL, lw=1.1,
               label="simulated chirp run")
    ax2.semilogx(frf.freq_hz, np.degrees(np.unwrap(np.angle(frf.response))), color=C_MODEL,
                 lw=1.1)
    _style(ax1, ylabel="|x / r|", title="Closed loop from the chirp tracking run")
    _style(ax2, "frequency [Hz]", "phase [deg]")
    legend(ax1, loc="lower left")
    return fig


def metric_rows(s: dict[str, Any]) -> list[list[str]]:
    """The tracking metrics, peaks and configuration as table rows."""
    tr = s.get("tracking") or {}
    cfg = s.get("config") or {}

    def ms(v):
        return fmt(None if v is None else v * 1e3)

    rows = [["stable", str(s.get("stable"))],
            ["overshoot (per edge, averaged) [%]", fmt(tr.get("overshoot_pct"))],
            ["steady-state ratio", fmt(tr.get("steady_state_ratio"))],
            ["rise time 10-90 % [ms]", ms(tr.get("rise_time_s"))],
            ["settling time 2 % [s]", fmt(tr.get("settling_time_s"))],
            ["delay (cross-correlation) [ms]", ms(tr.get("delay_s"))],
            ["NRMS error [%]", fmt(tr.get("nrms_error_pct"))],
            ["peak displacement [mm]", ms((s.get("peak_displacement") or [None])[0])],
            ["peak coil current [A]", fmt(s.get("peak_current"))],
            ["peak coil voltage [V] (demanded)", f"{fmt(s.get('peak_coil_voltage'))} "
             f"({fmt(s.get('peak_coil_voltage_demanded'))})"]]
    pe = s.get("prediction_error")
    if pe:
        rows.append(["prediction - recording: RMS [mm] / NRMS [%]",
                     f"{ms(pe.get('rms_m'))} / {fmt(pe.get('nrms_pct'))}"])
    for key in ("reference", "scheme", "kp", "k_ff", "specimen", "specimen_initial_stiffness",
                "delay_steps", "dt"):
        if key in cfg:
            rows.append([key, fmt(cfg[key]) if isinstance(cfg[key], float) else str(cfg[key])])
    return rows


def add_tracking(sec: Section, run: TrackingRun) -> None:
    """Verdict, LIMIT lines, the metrics table and the figures of one tracking run."""
    s = run.summary
    if s.get("stable") is False:
        sec.para(s.get("message") or "the tracking loop was unstable", "warning")
    for w in s.get("warnings", []):
        if w != s.get("message") or s.get("stable") is not False:
            sec.para(w, "warning")
    sec.table(["quantity", "value"], metric_rows(s), align="lr",
              caption="Tracking metrics (step-response standard per edge) and configuration")
    if len(run.t) < 4:
        sec.para("the run has too few samples to plot", "skipped")
        return
    sec.figure(tracking_figure(run), "Command, predicted response"
               + (" and the lab recording" if run.measured is not None else "")
               + ", a zoom on one edge, and the tracking error.", "tracking")
    sec.figure(amplifier_figure(run), "Coil current and voltage the amplifier delivered, "
               "with its limits.", "tracking-amplifier")
    if run.frf is not None:
        sec.figure(frf_figure(run.frf), "Closed loop x/r estimated from the chirp run "
                   "(compare the design's closed_loop_frf).", "tracking-frf")


__all__ = ["TrackingRun", "from_tracking_result", "from_tracking_session", "add_tracking"]
