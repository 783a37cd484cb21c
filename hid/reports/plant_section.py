"""The report section of a generic second-order plant fit (``hid fit --plant second-order``).

A table of fn, zeta and the static gain, each with its standard error and 95 % interval
(what the data did not determine says "not measured"), the fit's reduced chi-square and
what the data left open.
"""

from __future__ import annotations

from typing import Any

from hid.reports.document import Section


def _cell(value: Any, fmt: str = ".6g") -> str:
    return "-" if value is None else format(value, fmt)


def add_second_order(sec: Section, result: Any) -> None:
    """Add the plant's parameter table and notes to ``sec``."""
    s = result.summary()
    sec.para(f"Second-order plant fitted to {s['data']} data (output: {s['output']}); "
             f"reduced chi-square {s['reduced_chi2']:.3g} on {s['dof']} degrees of freedom.")
    rows = []
    for name, p in s["parameters"].items():
        ci = p["ci95"]
        rows.append([name, _cell(p["value"]), _cell(p["std"], ".2g"), p["unit"],
                     "-" if ci is None else f"{ci[0]:.6g} .. {ci[1]:.6g}", p["status"]])
    sec.table(["parameter", "value", "std", "unit", "95 % interval", "status"], rows,
              caption="fn, zeta and the static gain of the fitted plant (SI)")
    for note in s["notes"]:
        sec.para(note, kind="note")
