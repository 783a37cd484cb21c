"""The data part of a report: what was recorded, in which units, and what looks wrong."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hid.data.recording import FRF, Recording
from hid.reports.document import Section
from hid.reports.fig_frf import frf_unit
from hid.reports.format import fmt
from hid.reports.plots import C_MEAS, TITLE_Y, decimate, mpl_text, new_figure, style_axes

#: at most this many channels are drawn per recording overview
MAX_CHANNELS = 4


def recording_rows(recs: list[Recording]) -> list[list[str]]:
    rows = []
    for r in recs:
        chans = ", ".join(f"{c.name} ({c.role}, {c.original_unit or c.unit})" for c in r.channels)
        rows.append([r.name, Path(r.source).name if r.source else "–", r.mode, r.stimulus,
                     fmt(r.fs), fmt(r.duration), chans])
    return rows


def mean_coherence(f: FRF) -> float | None:
    """The mean coherence of the lines an FRF measured. A line without input power (a
    band-limited random test's lines above its band) has no coherence, stored as 0
    (:mod:`hid.identification.spectra`); it is left out here as the low-coherence
    check leaves it out. None without coherence."""
    if f.coherence is None:
        return None
    coh = np.asarray(f.coherence, dtype=float)
    measured = coh[coh > 0]
    return float(np.mean(measured)) if measured.size else 0.0


def frf_rows(frfs: list[FRF]) -> list[list[str]]:
    rows = []
    for f in frfs:
        mean = mean_coherence(f)
        coh = "–" if mean is None else fmt(mean, 3)
        band = f"{fmt(f.freq_hz.min())} … {fmt(f.freq_hz.max())}" if f.freq_hz.size else "–"
        rows.append([f.name or f.path, f.path, Path(f.source).name if f.source else "–",
                     str(f.freq_hz.size), band, frf_unit(f), coh])
    return rows


def recording_figure(rec: Recording):
    """Stacked time histories of a recording's first channels (decimated for display)."""
    chans = rec.channels[:MAX_CHANNELS]
    fig = new_figure(0.9 + 1.15 * len(chans))
    axes = np.atleast_1d(fig.subplots(len(chans), 1, sharex=True))
    t = rec.time
    for ax, c in zip(axes, chans, strict=True):
        sl = decimate(len(t), 4000, [c.data])      # min/max per bucket: no peak lost
        ax.plot(t[sl], c.data[sl], lw=0.7, color=C_MEAS)
        name = c.role if c.name == c.role else f"{c.name} ({c.role})"
        style_axes(ax, ylabel=mpl_text(f"{name}\n[{c.unit}]"))
    axes[0].set_title(mpl_text(f"{rec.name}: {rec.mode} mode, {rec.stimulus}"), fontsize=10,
                      y=TITLE_Y)
    style_axes(axes[-1], xlabel="time [s]")
    return fig


def overview_figure(recs: list[Recording]):
    """One small panel per recording: its response channel (displacement if any)."""
    fig = new_figure(0.7 + 0.9 * len(recs))
    axes = np.atleast_1d(fig.subplots(len(recs), 1))
    for ax, r in zip(axes, recs, strict=True):
        c = next((ch for ch in r.channels if ch.role == "displacement"), r.channels[0])
        sl = decimate(r.n_samples, 3000, [c.data])
        scale, unit = (1e3, "mm") if c.unit == "m" else (1.0, c.unit)
        ax.plot(r.time[sl], c.data[sl] * scale, lw=0.6, color=C_MEAS)
        ax.set_ylabel(unit, fontsize=7)
        ax.tick_params(labelsize=7)
        ax.grid(True, color="#dddddd", linewidth=0.5)
        ax.set_title(mpl_text(f"{r.name} ({r.mode}, {r.stimulus}): {c.role}"), loc="left",
                     fontsize=7.5, pad=2, y=TITLE_Y)
    axes[-1].set_xlabel("time [s]", fontsize=8)
    return fig


def add_data(sec: Section, recs: list[Recording], frfs: list[FRF],
             problems: list[str] | None = None, overview: bool = True) -> None:
    """Tables of recordings and FRFs, the problems found in them, and time histories.

    ``overview``: one figure per recording; otherwise one compact figure of them all.
    """
    sec.heading("Data")
    if recs:
        sec.table(["recording", "file", "mode", "stimulus", "fs [Hz]", "duration [s]",
                   "channels (role, unit in file)"], recording_rows(recs),
                  caption=f"{len(recs)} recording(s)", align="llllrrl")
    if frfs:
        sec.table(["FRF", "path", "file", "lines", "band [Hz]", "unit",
                   "mean coherence (excited lines)"],
                  frf_rows(frfs), caption=f"{len(frfs)} FRF(s)", align="lllrrlr")
    if not recs and not frfs:
        sec.para("no recordings or FRFs were available for this report", "skipped")
    found = list(problems or []) + [r.name + ": " + p for r in recs for p in r.problems]
    if found:
        sec.heading("Detected problems")
        for p in found:
            sec.para(p, "warning")
    else:
        sec.para("no problems were detected in the data", "ok")
    drawable = [r for r in recs if r.channels and r.n_samples > 1]
    if drawable and not overview:
        sec.figure(overview_figure(drawable), "The recordings at a glance (displacement, or "
                   "the first channel, of each).", "recordings")
    if overview:
        for r in recs:
            if r.channels:
                sec.figure(recording_figure(r), f"Recording {r.name}"
                           + (f" from {Path(r.source).name}" if r.source else ""),
                           f"recording-{r.name}")
