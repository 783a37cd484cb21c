"""The Monte-Carlo part of a rehearsal report: P(unstable), the spread of the peaks and of
the tracking error, the stability boundary in parameter space and the unstable draws.

Drawn from a :class:`hid.simulation.monte_carlo.SimulationMonteCarlo` (in memory:
``hid.report([mc], ...)`` or ``mc.plot()``); the histograms show the first draws kept
(:data:`hid.design.mc_stats.MAX_SAMPLE`), the table every draw.
"""

from __future__ import annotations

import numpy as np

from hid.reports.document import Section
from hid.reports.mc_section import histograms
from hid.reports.params_section import fmt
from hid.reports.plots import C_WARN, empty_note, legend, new_figure, style_axes

#: unstable draws listed in the table
UNSTABLE_ROWS = 10


def _label(key: str) -> str:
    if key.startswith("peak_u"):
        return f"peak displacement of DOF {key[len('peak_u'):]}"
    return {"peak_force": "peak specimen force", "rms_error": "RMS tracking error",
            "peak_error": "peak tracking error",
            "spectral_radius": "spectral radius of the loop"}.get(key, key)


def add_simulation_monte_carlo(sec: Section, mc) -> None:
    """The verdict line, the statistics table, the two figures and the unstable draws."""
    lo, hi = mc.p_unstable_ci
    line = (f"Monte-Carlo over {mc.n_valid} rehearsals with {', '.join(mc.names)} drawn from "
            f"the fit's uncertainty (seed {mc.seed}): P(unstable) = {fmt(mc.p_unstable)} "
            f"(95 % {fmt(lo)}-{fmt(hi)}), first-order {fmt(mc.p_unstable_delta)}.")
    if mc.p_unstable > 0:
        line = mc.warning() + ". " + line
    sec.para(line, "warning" if mc.p_unstable > 0 or mc.partial else "text")
    for n in mc.notes:
        sec.para(n, "note")
    stats = {k: s for k, s in mc.quantities.items() if s.count}
    rows = [[_label(k), s.unit, fmt(s.mean), fmt(s.std), fmt(s.quantiles.get("q05")),
             fmt(s.quantiles.get("q95")), fmt(s.max), fmt(s.delta_mean), fmt(s.delta_std)]
            for k, s in stats.items()]
    sec.table(["quantity", "unit", "mean", "std", "5 %", "95 %", "max", "first-order mean",
               "first-order std"], rows, align="llrrrrrrr",
              caption="Peaks and tracking error over the rehearsals (Monte-Carlo beside the "
              "delta method)")
    sec.figure(histogram_figure(mc), "Distribution of the peaks and of the tracking error "
               "over the rehearsals that stayed stable.", "mc-run-histogram")
    sec.figure(boundary_figure(mc), "Drawn parameters, rehearsals stable and UNSTABLE: the "
               "stability boundary in parameter space.", "mc-run-boundary")
    bad = np.asarray(mc.unstable_draws)
    if len(bad):
        sec.table(list(mc.names), [[fmt(v) for v in r] for r in bad[:UNSTABLE_ROWS]],
                  align="r" * len(mc.names),
                  caption=f"The first {min(len(bad), UNSTABLE_ROWS)} draws whose rehearsal "
                  "went UNSTABLE (SI)")


def add_summary(sec: Section, d: dict) -> None:
    """The same verdict and tables from a run file's ``monte_carlo`` summary (the draws
    themselves are not stored, so no figures)."""
    lo, hi = d.get("p_unstable_ci") or (float("nan"), float("nan"))
    p = d.get("p_unstable") or 0.0
    names = list(d.get("parameters") or {})
    line = (f"Monte-Carlo over {d.get('n_valid')} rehearsals with {', '.join(names)} drawn "
            f"from the fit's uncertainty (seed {d.get('seed')}): P(unstable) = {fmt(p)} "
            f"(95 % {fmt(lo)}-{fmt(hi)}), first-order {fmt(d.get('p_unstable_delta'))}.")
    if p > 0:
        line = f"UNSTABLE in {100 * p:.3g} % of the rehearsals. " + line
    sec.para(line, "warning" if p > 0 or d.get("partial") else "text")
    for n in d.get("notes", []):
        sec.para(n, "note")
    rows = [[_label(k), q.get("unit", ""), fmt(q.get("mean")), fmt(q.get("std")),
             fmt(q.get("q05")), fmt(q.get("q95")), fmt(q.get("max")),
             fmt(q.get("delta_mean")), fmt(q.get("delta_std"))]
            for k, q in (d.get("quantities") or {}).items()]
    sec.table(["quantity", "unit", "mean", "std", "5 %", "95 %", "max", "first-order mean",
               "first-order std"], rows, align="llrrrrrrr",
              caption="Peaks and tracking error over the rehearsals (Monte-Carlo beside the "
              "delta method)")
    bad = d.get("unstable_draws") or []
    if bad:
        sec.table(names, [[fmt(r.get(n)) for n in names] for r in bad[:UNSTABLE_ROWS]],
                  align="r" * len(names),
                  caption=f"The first {min(len(bad), UNSTABLE_ROWS)} draws whose rehearsal "
                  "went UNSTABLE (SI)")


def histogram_figure(mc):
    """One histogram per quantity with samples (the spectral radius marked at 1)."""
    q = {k: s for k, s in mc.quantities.items() if s.count and len(s.samples)}
    return histograms({f"{_label(k)} [{s.unit}]": (s.samples, 1.0 if k == "spectral_radius"
                                                    else None) for k, s in q.items()},
                      "no rehearsal finished")


def boundary_figure(mc):
    """Stable and unstable draws over the two parameters with the largest relative spread."""
    fig = new_figure(4.0)
    ax = fig.add_subplot()
    rows, bad = np.asarray(mc.sample), np.asarray(mc.sample_unstable, bool)
    if rows.ndim != 2 or len(rows) == 0:
        empty_note(ax, "no valid draw")
        return fig
    centre = np.array([mc.values[n] for n in mc.names])
    rel = np.asarray(mc.std) / np.maximum(np.abs(centre), 1e-300)
    order = np.argsort(rel)[::-1]
    i = order[0]
    if len(order) > 1:
        y, ylab = rows[:, order[1]], f"{mc.names[order[1]]} (SI)"
    else:
        rad = mc.quantities.get("spectral_radius")
        y = rad.samples[:len(rows)] if rad is not None and len(rad.samples) >= len(rows) \
            else np.zeros(len(rows))
        ylab = "spectral radius"
    ax.plot(rows[~bad, i], y[~bad], ".", ms=3, color="#4477aa", label="stable")
    ax.plot(rows[bad, i], y[bad], ".", ms=3, color=C_WARN, label="UNSTABLE")
    style_axes(ax, f"{mc.names[i]} (SI)", ylab, "Stability of the rehearsal over the draws")
    legend(ax)
    return fig


__all__ = ["add_simulation_monte_carlo", "add_summary", "histogram_figure", "boundary_figure"]
