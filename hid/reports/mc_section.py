"""The Monte-Carlo part of a design report: P(unstable), limit histograms, the boundary.

Drawn from a :class:`hid.design.monte_carlo.DesignMonteCarlo` (in memory: ``hid.report([mc],
...)`` or ``mc.plot()``); the histograms show the first
:data:`hid.design.mc_stats.MAX_SAMPLE` draws, the table every draw.
"""

from __future__ import annotations

import numpy as np

from hid.reports.document import Section
from hid.reports.params_section import fmt
from hid.reports.plots import C_WARN, empty_note, legend, new_figure, style_axes

#: histogram bins
BINS = 40
#: limits drawn as histograms, with their words
SHOWN = {"kp_max": "Kp_max", "kp_min": "Kp_min", "kp_max_delay": "Kp_max with the delay",
         "kp_max_sampled": "Kp_max sampled (ZOH)", "delay_margin": "delay margin at Kp",
         "k_i_min": "K_I min", "k_i_max": "K_I max"}


def add_monte_carlo(sec: Section, mc) -> None:
    """The P(unstable) line, the statistics table and the two figures."""
    lo, hi = mc.p_unstable_ci
    sec.para(f"Monte-Carlo over {mc.n_valid} draws of {', '.join(mc.names)} from the fit's "
             f"uncertainty (seed {mc.seed}): P(unstable) = {fmt(mc.p_unstable)} (95 % "
             f"{fmt(lo)}-{fmt(hi)}), first-order {fmt(mc.p_unstable_delta)}; verdict "
             f"{mc.verdict}.", "warning" if mc.p_unstable > 0 else "text")
    for n in mc.notes:
        sec.para(n, "note")
    rows = [[SHOWN.get(k, k), s.unit, fmt(s.mean), fmt(s.std), fmt(s.quantiles.get("q05")),
             fmt(s.quantiles.get("q95")), fmt(s.delta_mean), fmt(s.delta_std)]
            for k, s in mc.limits.items() if s.count and k in SHOWN]
    sec.table(["limit", "unit", "mean", "std", "5 %", "95 %", "first-order mean",
               "first-order std"], rows, align="llrrrrrr",
              caption="Design limits over the draws (Monte-Carlo beside the delta method)")
    sec.figure(histogram_figure(mc), "Distribution of the design limits over the draws; the "
               "dashed line is the designed Kp.", "mc-histogram")
    sec.figure(boundary_figure(mc), "Drawn parameters, stable and unstable at the designed "
               "loop: the stability boundary in parameter space.", "mc-boundary")


def histogram_figure(mc):
    """One histogram per limit present in the draws."""
    keys = [k for k in SHOWN if mc.limits[k].count and len(mc.limits[k].samples)]
    return histograms({f"{SHOWN[k]} [{mc.limits[k].unit}]": (
        mc.limits[k].samples, mc.design.kp if mc.limits[k].unit == "V/m" else None)
        for k in keys}, "no limit was computed for the draws")


def histograms(panels: dict, empty: str):
    """Two columns of histograms: label -> (samples, a value marked dashed or None);
    ``empty`` is written when there is none."""
    fig = new_figure(2.6 * max(1, -(-len(panels) // 2)))
    if not panels:
        empty_note(fig.add_subplot(), empty)
        return fig
    for i, (label, (samples, mark)) in enumerate(panels.items()):
        ax = fig.add_subplot(-(-len(panels) // 2), 2, i + 1)
        ax.hist(samples[np.isfinite(samples)], bins=BINS, color="#4477aa", alpha=0.85)
        if mark is not None:
            ax.axvline(mark, color=C_WARN, ls="--", lw=1.2)
        style_axes(ax, label, "draws")
    return fig


def boundary_figure(mc):
    """Stable/unstable draws over the two most spread parameters (or one and Kp_max)."""
    fig = new_figure(4.0)
    ax = fig.add_subplot()
    rows, bad = mc.sample, np.asarray(mc.sample_unstable, bool)
    if len(rows) == 0:
        empty_note(ax, "no valid draw")
        return fig
    rel = mc.std / np.maximum(np.abs(np.array([mc.values[n] for n in mc.names])), 1e-300)
    order = np.argsort(rel)[::-1]
    i = order[0]
    if len(order) > 1:
        j = order[1]
        y, ylab = rows[:, j], f"{mc.names[j]}"
    else:
        y, ylab = mc.limits["kp_max"].samples[:len(rows)], "Kp_max [V/m]"
    ax.plot(rows[~bad, i], y[~bad], ".", ms=3, color="#4477aa", label="stable")
    ax.plot(rows[bad, i], y[bad], ".", ms=3, color=C_WARN, label="UNSTABLE")
    if len(order) == 1:
        ax.axhline(mc.design.kp, color="k", ls="--", lw=1, label="designed Kp")
    style_axes(ax, f"{mc.names[i]} (SI)", ylab + (" (SI)" if len(order) > 1 else ""),
               "Stability of the designed loop over the draws")
    legend(ax)
    return fig
