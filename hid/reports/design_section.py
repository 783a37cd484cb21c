"""The design part of a report (thesis Figures 3.7, 3.8, 6.4, 6.6, 6.8, 6.10, 6.11, 7.10).

Everything is drawn from a :class:`hid.design.design.DesignResult`: its limit curves,
root loci, robust-stability curves, closed-loop FRFs and hybrid bounds. A design file is
reported by running :func:`hid.design.design.design` again with the file's own inputs and
options (deterministic; the file's parameter hash is checked).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from hid.reports.document import Section
from hid.reports.fig_dynamic_ff import add_dynamic_ff
from hid.reports.fig_loci import add_loci
from hid.reports.params_section import fmt
from hid.reports.plots import (
    C_WARN,
    SCHEME_COLOURS,
    SCHEME_LABELS,
    TITLE_Y,
    empty_note,
    legend,
    new_figure,
    style_axes,
)

if TYPE_CHECKING:
    from hid.design.design import DesignResult
    from hid.design.result_types import LabUnits

#: the robustness curves are drawn down to this value (they fall off steeply above the loop
#: bandwidth; only the region near 1 matters)
ROBUST_FLOOR = 1e-3
#: the hybrid-loop plots show up to this multiple of the largest stable bound
ZOOM_FACTOR = 2.5
#: the report's words for the attributes of :class:`hid.design.result_types.MassLimit`
MASS_LABELS = {"at_design_kp": "with FF_if at the design Kp",
               "at_kp0": "with FF_if as Kp tends to 0 (eq 6.20)"}


def lab_units(sensors: dict, g_v: float | None) -> LabUnits | None:
    """Lab gain units (controller V per sensor unit) from a sensor unit and G_v, as the
    design computes them (:func:`hid.design.gain_limits.kp_to_lab`)."""
    from hid.design.gain_limits import kp_to_lab
    from hid.design.result_types import LabUnits

    disp = (sensors or {}).get("displacement") or {}
    if not g_v or not disp.get("m_per_unit") or not disp.get("unit"):
        return None
    unit = disp["unit"]
    return LabUnits(f"V/{unit}", float(kp_to_lab(1.0, g_v, disp["m_per_unit"])),
                    f"lab units: controller volts per {unit} of displacement error = Kp / "
                    f"G_v x {fmt(disp['m_per_unit'])} m/{unit}; the parameter file has no "
                    f"[sensors] table, so the sensor unit comes from "
                    f"{disp.get('source', 'the recordings')} (the thesis labels this unit "
                    "upside down)")


def _lab(res) -> tuple[float, str] | None:
    return None if not res.lab else (float(res.lab.per_si), str(res.lab.unit))


def scheme_rows(res) -> list[list[str]]:
    """Per scheme: limits (SI and lab), feedforward gain, delay margin, notes."""
    lab = _lab(res)
    rows = []
    for name, d in res.schemes.items():
        disc = None if d.kp_max_discrete is None else d.kp_max_discrete.zoh
        margin = "∞" if np.isinf(d.delay_margin) else fmt(d.delay_margin * 1e3)
        kp_lab = "–" if lab is None or not np.isfinite(d.kp) else fmt(d.kp * lab[0])
        kpmax_lab = "–" if lab is None else fmt(d.kp_max * lab[0])
        rows.append([SCHEME_LABELS.get(name, name), fmt(d.kp_min if np.isfinite(d.kp_min)
                                                         else None),
                     fmt(d.kp_max), fmt(d.kp_max_robust), fmt(disc), fmt(d.kp_max_delay),
                     fmt(d.kp), kpmax_lab, kp_lab,
                     f"{fmt(d.ff_gain)} {'V/N' if name == 'ff_if' else 'V/m' if d.ff_gain else ''}",
                     margin, d.note or ""])
    return rows


def gain_limits_figure(res):
    """Kp_max (and Kp_min) against specimen stiffness for every scheme (Figure 6.4)."""
    fig = new_figure(4.2)
    ax = fig.add_subplot()
    for name, lim in res.limits_grid.items():
        c = SCHEME_COLOURS.get(name, "#000000")
        # uncompensated and FF_r share their limit (the reference feedforward is outside
        # the loop): draw the first wide so the second stays visible on top of it
        ax.plot(lim.stiffness, lim.kp_max, "-", color=c, lw=3.0 if name == "none" else 1.4,
                alpha=0.6 if name == "none" else 1.0, label=f"{SCHEME_LABELS[name]} Kp_max")
        kmin = np.asarray(lim.kp_min, float)
        if np.any(np.isfinite(kmin) & (kmin > 0)):
            ax.plot(lim.stiffness, kmin, "--", color=c, lw=1.1,
                    label=f"{SCHEME_LABELS[name]} Kp_min")
        if res.discrete_stiffness is not None and name in res.discrete_grid:
            ax.plot(res.discrete_stiffness, res.discrete_grid[name], "o", ms=3, color=c,
                    mfc="none", label=f"{SCHEME_LABELS[name]} sampled (ZOH, h = {fmt(res.dt)} s)")
    ax.plot([res.stiffness], [res.kp], "*", ms=11, color=C_WARN, label="design point")
    style_axes(ax, "specimen stiffness K [N/m]", "Kp [V/m at the coil]",
               "Stable proportional gains against stiffness (as thesis Figure 6.4)")
    lab = _lab(res)
    if lab is not None:
        sec = ax.secondary_yaxis("right", functions=(lambda y: y * lab[0], lambda y: y / lab[0]))
        sec.set_ylabel(f"Kp [{lab[1]} controller]", fontsize=9)
        sec.tick_params(labelsize=8)
    ax.set_ylim(bottom=0)
    legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    return fig


def root_locus_figure(res):
    """Closed-loop poles against Kp, stiffness, Ki and Kd (Figures 3.7, 6.6)."""
    fig = new_figure(6.2)
    axes = fig.subplots(2, 2).ravel()
    titles = {"kp": "Kp", "stiffness": "stiffness K [N/m]", "ki": "Ki (PID, uncompensated)",
              "kd": "Kd (PID, uncompensated)"}
    for ax, key in zip(axes, ("kp", "stiffness", "ki", "kd"), strict=True):
        if key not in res.root_loci:
            empty_note(ax, f"no root locus against {key}")
            continue
        values, poles = res.root_loci[key]
        poles = np.asarray(poles)
        vv = np.repeat(np.asarray(values, float)[:, None], poles.shape[1], axis=1)
        ok = np.isfinite(poles)
        sc = ax.scatter(poles.real[ok], poles.imag[ok], c=vv[ok], s=5, cmap="viridis")
        ax.axvline(0, color=C_WARN, lw=0.8)
        fig.colorbar(sc, ax=ax, shrink=0.85).ax.tick_params(labelsize=7)
        title = titles[key] if key in ("ki", "kd") else \
            f"{titles[key]} ({SCHEME_LABELS.get(res.primary, res.primary)})"
        style_axes(ax, "Re(s) [1/s]", "Im(s) [rad/s]", title)
        _zoom_poles(ax, poles[ok])
    return fig


def _zoom_poles(ax, poles: np.ndarray) -> None:
    """Zoom on the slow poles: a fast electrical pole would squash the rest to a dot."""
    if poles.size == 0:
        return
    mag = np.abs(poles)
    keep = poles[mag <= np.percentile(mag, 80) * 1.5] if poles.size > 10 else poles
    if keep.size:
        re, im = keep.real, keep.imag
        pad_r = 0.1 * (np.ptp(re) or abs(re).max() or 1.0)
        pad_i = 0.1 * (np.ptp(im) or abs(im).max() or 1.0)
        ax.set_xlim(min(re.min(), 0) - pad_r, max(re.max(), 0) + pad_r)
        ax.set_ylim(im.min() - pad_i, im.max() + pad_i)


def robust_figure(res):
    """Robust-stability curves and delay margins (Figure 3.8 style)."""
    fig = new_figure(4.6)
    ax, ax2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 2]})
    drew = False
    for name, d in res.schemes.items():
        rs = d.robust
        if rs is None:
            continue
        c = SCHEME_COLOURS.get(name, "#000")
        f = rs.omega / (2 * np.pi)
        ax.loglog(f, rs.thesis_curve, "-", color=c, lw=1.2,
                  label=f"{SCHEME_LABELS[name]} |H W| (eq 3.27)")
        ax.loglog(f, rs.small_gain_curve, ":", color=c, lw=1.2,
                  label=f"{SCHEME_LABELS[name]} |T||e^(-jωτ)-1|")
        drew = True
    if drew:
        ax.axhline(1.0, color=C_WARN, lw=0.9, ls="--")
        ax.set_ylim(ROBUST_FLOOR, None)
        style_axes(ax, "frequency [Hz]", "robustness measure (< 1: robust)",
                   f"Delay τ = {fmt((res.delay or 0) * 1e3)} ms")
        legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    else:
        empty_note(ax, "no delay given: robust-stability test not evaluated")
    k = res.stiffness_grid
    for name, dm in res.delay_margin_grid.items():
        kk = k[:: max(1, len(k) // 40)][: len(dm)]
        ax2.semilogy(kk, np.where(np.isfinite(dm), dm * 1e3, np.nan), "-",
                     color=SCHEME_COLOURS.get(name, "#000"), label=SCHEME_LABELS[name])
    if res.delay:
        ax2.axhline(res.delay * 1e3, color=C_WARN, lw=0.9, ls="--", label="loop delay")
    style_axes(ax2, "stiffness K [N/m]", "delay margin [ms]", "Delay margin at the design Kp")
    legend(ax2, loc="best")
    return fig


def closed_loop_figure(res):
    """x/r of every scheme at its Kp: magnitude, phase lag and tracking error (Figure 6.8)."""
    fig = new_figure(5.6)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    for name, d in res.schemes.items():
        if d.frf is None:
            continue
        c = SCHEME_COLOURS.get(name, "#000")
        lab = f"{SCHEME_LABELS[name]} (Kp = {fmt(d.kp)} V/m)"
        ax1.semilogx(d.frf.freq_hz, np.abs(d.frf.h_cl), color=c, lw=1.2, label=lab)
        ax2.semilogx(d.frf.freq_hz, d.frf.phase_lag_deg, color=c, lw=1.2)
        ax3.loglog(d.frf.freq_hz, d.frf.tracking_error, color=c, lw=1.2)
    style_axes(ax1, ylabel="|x / r|", title=f"Closed loop at K = {fmt(res.stiffness)} N/m "
               "(as thesis Figure 6.8)")
    style_axes(ax2, ylabel="phase lag [deg]")
    style_axes(ax3, "frequency [Hz]", "|1 - x/r|")
    legend(ax1, loc="lower left")
    return fig


def deformation_figure(res):
    """Actuator deformation per unit interface force, with and without FF_if (6.10, 6.11)."""
    d = res.deformation
    fig = new_figure(3.8)
    ax1, ax2 = fig.subplots(1, 2)
    ax1.loglog(d.freq_hz, np.abs(d.uncompensated), color=SCHEME_COLOURS["none"],
               label="uncompensated")
    ax1.loglog(d.freq_hz, np.abs(d.ff_if), color=SCHEME_COLOURS["ff_if"], label="FF_if")
    style_axes(ax1, "frequency [Hz]", "|x / F| [m/N]",
               f"Deformation per unit force, Kp = {fmt(res.kp)} V/m")
    legend(ax1, loc="lower left")
    ax2.loglog(d.freq_hz, d.ratio, color=SCHEME_COLOURS["ff_if"])
    style_axes(ax2, "frequency [Hz]", "|FF_if / uncompensated|", "Reduction by FF_if")
    return fig


def hybrid_figure(res):
    """Largest real part of the hybrid loop's poles against Kp and K_I (Figure 7.10)."""
    h = res.hybrid
    fig = new_figure(3.8)
    ax1, ax2 = fig.subplots(1, 2)
    for ax, g, mr, x0, lab, iv in (
            (ax1, h.kp_grid, h.kp_max_real, h.kp, "Kp [V/m]", h.kp_intervals),
            (ax2, h.ki_grid, h.ki_max_real, h.k_i, "K_I [N/m]", h.ki_intervals)):
        ax.plot(g, mr, color="#333333", lw=1.2)
        for lo, hi in iv:  # the stable intervals, shaded
            ax.axvspan(lo, min(hi, float(np.max(g))), color="#2b8a3e", alpha=0.12, lw=0)
        _zoom_interval(ax, g, iv, x0)
        ax.axhline(0, color=C_WARN, lw=0.9, ls="--")
        ax.axvline(x0, color=SCHEME_COLOURS["ff_if"], lw=0.9, label="design")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 3))
        ax.xaxis.get_offset_text().set_fontsize(7)
        style_axes(ax, lab, "max Re(pole) [1/s]")
        legend(ax, loc="best")
    ax1.set_title(f"Hybrid loop against Kp (K_I = {fmt(h.k_i)} N/m)", fontsize=10, y=TITLE_Y)
    ax2.set_title(f"Against the I-modification K_I (Kp = {fmt(h.kp)})", fontsize=10, y=TITLE_Y)
    return fig


def _zoom_interval(ax, grid: np.ndarray, intervals, at: float) -> None:
    """Show a few times the stable interval when it is a sliver of the whole grid."""
    ends = [hi for _, hi in intervals if np.isfinite(hi)] + [at]
    top = ZOOM_FACTOR * max(ends) if ends else float(np.max(grid))
    if 0 < top < float(np.max(grid)):
        ax.set_xlim(float(np.min(grid)), top)


SCHEME_HEADER = ["scheme", "Kp_min [V/m]", "Kp_max [V/m]", "robust Kp_max", "sampled Kp_max",
                 "Kp_max with delay", "Kp [V/m]", "Kp_max [lab]", "Kp [lab]", "feedforward",
                 "delay margin [ms]", "note"]


def add_design(sec: Section, res: DesignResult, source: str = "",
               lab: LabUnits | None = None, measured_closed_loop=()) -> None:
    """Tables, figures and the recommendation of one design result.

    ``lab`` (a :class:`~hid.design.result_types.LabUnits`, see :func:`lab_units`)
    supplies lab gain units when the design has none; ``measured_closed_loop`` (FRFs of
    displacement over commanded displacement) are drawn over the design's closed loop.
    """
    if res.lab is None and lab is not None:  # a copy: the caller's result is left as it was
        res = replace(res, lab=lab, warnings=[w for w in getattr(res, "warnings", [])
                                              if not str(w).startswith("no lab units")])
    lab = _lab(res)
    sec.para(f"specimen: K = {fmt(res.stiffness)} N/m, C = {fmt(res.specimen.C)} N s/m, "
             f"M = {fmt(res.specimen.M)} kg; designed scheme {SCHEME_LABELS[res.primary]} "
             f"with Kp = {fmt(res.kp)} V/m" + (f" = {fmt(res.kp * lab[0])} {lab[1]}" if lab else "")
             + (f"; loop delay {fmt(res.delay * 1e3)} ms ({res.delay_source})" if res.delay else "")
             + (f"; controller step {fmt(res.dt)} s" if res.dt else ""))
    if res.lab:
        sec.para(res.lab.note, "note")
    for w in getattr(res, "warnings", []):
        sec.para(w, "warning")
    partition = getattr(getattr(res, "options", None), "partition", None)
    if partition:
        sec.para(f"hybrid partition — {partition}", "note")
    rows, header, align = scheme_rows(res), list(SCHEME_HEADER), "lrrrrrrrrrrl"
    if lab is None:  # no sensor calibration: the lab columns would be empty
        rows = [r[:7] + r[9:] for r in rows]
        header, align = header[:7] + header[9:], align[:7] + align[9:]
    else:
        header[7], header[8] = f"Kp_max [{lab[1]}]", f"Kp [{lab[1]}]"
    if not any(r[-1] for r in rows):  # no scheme has a note
        rows, header, align = [r[:-1] for r in rows], header[:-1], align[:-1]
    sec.table(header, rows, align=align,
              caption="Gain limits per scheme (SI: coil volts per metre, eq 3.21)"
                      + (f"; lab units {lab[1]}" if lab else ""))
    add_recommendation(sec, res)
    sec.figure(gain_limits_figure(res), "Kp limits against specimen stiffness for every scheme; "
               "the star is the design point.", "gain-limits")
    if res.root_loci:
        sec.figure(root_locus_figure(res), "Root loci of the closed loop (colour: the varied "
                   "gain or stiffness), as thesis Figures 3.7 and 6.6.", "root-locus")
    add_loci(sec, res)
    add_dynamic_ff(sec, res)
    sec.figure(robust_figure(res), "Robust stability against the loop delay (eq 3.25-3.27 as "
               "printed, and the small-gain test) and the exact delay margin, as thesis "
               "Figure 3.8.", "robust")
    _robust_verdicts(sec, res)
    if any(d.frf is not None for d in res.schemes.values()):
        sec.figure(closed_loop_figure(res), "Closed-loop x/r with each feedforward scheme at "
                   "its own Kp.", "closed-loop")
    if getattr(res.schemes[res.primary].frf, "h_cl_delay", None) is not None:
        from hid.reports.fig_closed_loop import closed_loop_delay_figure

        sec.figure(closed_loop_delay_figure(res, measured_closed_loop), "The design's closed "
                   "loop x/r with the loop delay (closed_loop_frf of the design summary) and the "
                   "open loop beside it" + (", with the measured closed loop" if
                                            measured_closed_loop else "") + ".",
                   "closed-loop-frf")
    if res.deformation is not None:
        sec.figure(deformation_figure(res), "Actuator deformation per unit interface force, "
                   "as thesis Figures 6.10 and 6.11.", "deformation")
    if res.hybrid is not None:
        sec.figure(hybrid_figure(res), "Stability of the hybrid loop (numerical structure + "
                   "actuator + specimen) against Kp and the I-modification stiffness K_I, as "
                   "thesis Figure 7.10.", "hybrid")


def add_recommendation(sec: Section, res) -> None:
    rec = res.recommendation
    if rec is None:
        return
    sec.heading("Recommendation")
    for r in rec.reasons:
        sec.para(r, "ok")
    if getattr(rec, "assumption", ""):
        sec.para(f"assumption: {rec.assumption}", "warning")
    for w in rec.warnings:
        sec.para(w, "warning")
    h = getattr(res, "hybrid", None)
    if h is not None:
        iv = "; ".join(f"{fmt(lo)}–{fmt(hi)} V/m" + (" (a sliver: the actuator barely moves)"
                                                      if s else "")
                       for (lo, hi), s in zip(h.kp_intervals, h.kp_slivers(), strict=True))
        ok = h.max_real_at_design < 0
        sec.para(f"hybrid loop ({SCHEME_LABELS.get(h.scheme, h.scheme)}, K_I = {fmt(h.k_i)} "
                 f"N/m, delay {fmt(h.delay * 1e3)} ms): stable Kp {iv or 'none'}; "
                 + ("stable" if ok else "UNSTABLE") + f" at the design Kp = {fmt(h.kp)} V/m",
                 "ok" if ok else "warning")
    if res.mass_limit is not None:
        sec.para("largest attachable specimen mass: " + "; ".join(
            f"{label}: {fmt(getattr(res.mass_limit, a))} kg" for a, label in MASS_LABELS.items()))


def _robust_verdicts(sec: Section, res) -> None:
    rows = []
    for name, d in res.schemes.items():
        if d.robust is None:
            continue
        v = d.robust.verdicts()
        yes = {True: "robust", False: "not robust"}
        rows.append([SCHEME_LABELS[name], fmt(d.robust.kp), yes[v["thesis"]],
                     yes[v["small_gain"]], "stable" if v["exact"] else "unstable",
                     "∞" if np.isinf(d.robust.delay_margin) else fmt(d.robust.delay_margin * 1e3),
                     d.robust.disagreement()])
    if rows:
        sec.table(["scheme", "Kp", "thesis eq 3.27", "small gain", "exact (delay)",
                   "delay margin [ms]", "agreement"], rows, align="lrlllrl",
                  caption="Where the printed robust-stability test and the exact delay margin "
                          "disagree, the exact margin decides")
