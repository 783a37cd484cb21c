"""Table 7-1 in the report: the hybrid loop's Kp bounds, analytic (continuous loop) beside
simulated (bisection on the sampled, delayed time-stepping loop), from a
:class:`hid.simulation.sampled_bounds.BoundsTable`."""

from __future__ import annotations

import numpy as np

from hid.reports.params_section import fmt
from hid.reports.plots import SCHEME_COLOURS, SCHEME_LABELS, legend, new_figure, style_axes

#: why the thesis's "simulated" column is the analytic one here (tests/simulation/
#: test_sampled_bounds.py rebuilds the thesis's Simulink loop and checks it)
THESIS_METHOD_NOTE = (
    "thesis method (Table 7-1 'simulated': continuous controller, the actuator's closed "
    "loop discretised with Tustin, CAA, the loop solved implicitly) = the analytic "
    "columns at any step; hid's simulated columns sample the controller (ZOH) as the lab "
    "loop does and, without delay, differ by O(dt) (4 % lower at 1 ms on Table 7-1's chain)")


def bounds_rows(table) -> list[list[str]]:
    """Per scheme: analytic and simulated Kp_min, Kp_max (V/m, and lab units if known)."""
    f = table.lab_per_si
    rows = []
    for name, r in table.rows.items():
        vals = [*r.analytic_bounds, *r.simulated_bounds]
        row = [SCHEME_LABELS.get(name, name)] + [fmt(v if np.isfinite(v) else None)
                                                 for v in vals]
        if f:
            row += [fmt(v * f if np.isfinite(v) else None) for v in vals]
        rows.append(row)
    return rows


def bounds_figure(table):
    """Analytic and simulated stable Kp intervals per scheme, as bars."""
    fig = new_figure(2.2 + 0.5 * len(table.rows))
    ax = fig.add_subplot()
    for j, (name, r) in enumerate(table.rows.items()):
        c = SCHEME_COLOURS.get(name, "#000")
        for dy, (lo, hi), ls, lab in ((0.15, r.analytic_bounds, "-", "analytic"),
                                       (-0.15, r.simulated_bounds, "--", "simulated")):
            if np.isfinite(lo) and np.isfinite(hi):
                ax.plot([lo, hi], [j + dy, j + dy], ls, color=c, lw=4 if dy > 0 else 2,
                        label=f"{SCHEME_LABELS.get(name, name)} {lab}")
    ax.set_yticks(range(len(table.rows)), [SCHEME_LABELS.get(n, n) for n in table.rows])
    style_axes(ax, "Kp [V/m at the coil]", "", f"Stable Kp: continuous loop vs the loop "
               f"sampled at {fmt(table.dt)} s with {fmt(table.delay * 1e3)} ms delay")
    legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=2)
    return fig


def add_bounds(sec, table) -> None:
    """The Table 7-1 table and its figure."""
    head = ["scheme", "analytic Kp_min", "analytic Kp_max", "simulated Kp_min",
            "simulated Kp_max"]
    if table.lab_per_si:
        u = table.lab_unit
        head += [f"analytic min [{u}]", f"analytic max [{u}]", f"simulated min [{u}]",
                 f"simulated max [{u}]"]
    sec.para(f"hybrid loop with K_I = {fmt(table.k_i)} N/m, integrator {table.integrator}; "
             "analytic: eigenvalues of the continuous loop (no delay); simulated: bisection "
             f"on the time-stepping loop at dt = {fmt(table.dt)} s with the actuator delay "
             f"{fmt(table.delay * 1e3)} ms (spectral radius of its one-step map)", "note")
    sec.para(THESIS_METHOD_NOTE, "note")
    sec.table(head, bounds_rows(table), align="l" + "r" * (len(head) - 1),
              caption="Kp bounds of the hybrid loop, V/m (as thesis Table 7-1)")
    sec.figure(bounds_figure(table), "Stable Kp intervals, analytic and simulated.",
               "kp-bounds")
