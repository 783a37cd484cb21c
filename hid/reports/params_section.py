"""The parameter part of a report: the table in SI and lab units, correlations, verdicts.

Lab units come from the parameter file's ``[sensors]``: with a displacement sensor read
in inches (``m_per_unit = 0.0254``), stiffness is also shown in N/in and damping in
N s/in; delays are shown in ms and inductances in mH.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hid.models.params import DELAY_PREFIX, ParameterSet, parameter_table
from hid.reports.document import Section
from hid.reports.format import fmt
from hid.reports.plots import TITLE_Y, new_figure

SUBUNIT = {"s": (1e3, "ms"), "H": (1e3, "mH")}


def lab_unit(unit: str, sensors: dict[str, dict[str, Any]]) -> tuple[float, str] | None:
    """(factor, unit) converting an SI unit to the lab's, or None when they are the same."""
    if unit in SUBUNIT:
        return SUBUNIT[unit]
    disp = sensors.get("displacement") or {}
    per = disp.get("m_per_unit")
    name = disp.get("unit")
    if not per or not name or name == "m":
        return None
    if unit.endswith("/m"):
        return float(per), unit[:-2] + "/" + str(name)
    if unit.startswith("m/"):
        return 1.0 / float(per), str(name) + unit[1:]
    return None


def sensors_from_recordings(recordings) -> dict[str, dict[str, Any]]:
    """The displacement sensor's unit as the lab's files wrote it (when not SI metres)."""
    from hid.errors import HidError
    from hid.units import quantity_factor

    for rec in recordings or []:
        for ch in rec.channels:
            unit = ch.original_unit
            if ch.role == "displacement" and unit and unit != "m":
                try:
                    where = f"the unit of channel '{ch.name}' in recording '{rec.name}'"
                    return {"displacement": {"unit": unit, "source": where,
                                             "m_per_unit": quantity_factor(unit, "length")}}
                except HidError:
                    continue
    return {}


def parameter_rows(ps: ParameterSet, sensors: dict | None = None) -> list[list[str]]:
    """One row per parameter: name, meaning, SI value, unit, 95 % interval, status, lab."""
    table = parameter_table(ps.actuator)
    sensors = ps.sensors if sensors is None else sensors
    rows = []
    for name, p in ps.parameters.items():
        meaning = ("delay of path " + name[len(DELAY_PREFIX):]) if name.startswith(
            DELAY_PREFIX) else table.get(name, ("", ""))[1]
        ci = p.interval95()
        interval = "–" if ci is None else f"{fmt(ci[0])} … {fmt(ci[1])}"
        lab = lab_unit(p.unit, sensors)
        if p.status == "unidentifiable":
            value, interval = "not identifiable", "–"
            lab_text = "–"
        else:
            value = fmt(p.value)
            lab_text = "same" if lab is None else f"{fmt(p.value * lab[0])} {lab[1]}"
            if lab is not None and ci is not None:
                lab_text += f" ({fmt(ci[0] * lab[0])} … {fmt(ci[1] * lab[0])})"
        rows.append([name, meaning, value, p.unit, interval, p.status, lab_text])
    return rows


def correlation_figure(names: list[str], matrix: np.ndarray):
    """Heat map of a correlation matrix, values written in the cells when they fit."""
    n = len(names)
    size = min(7.0, 2.2 + 0.42 * n)
    fig = new_figure(size - 0.4, size + 0.6)
    ax = fig.add_subplot()
    im = ax.imshow(matrix, cmap="RdBu_r", vmin=-1, vmax=1)
    ax.set_xticks(range(n), names, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(n), names, fontsize=8)
    if n <= 14:
        for i in range(n):
            for j in range(n):
                v = matrix[i, j]
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6.5,
                        color="white" if abs(v) > 0.6 else "black")
    fig.colorbar(im, ax=ax, shrink=0.8, label="correlation")
    ax.set_title("Parameter correlation matrix", fontsize=10, y=TITLE_Y)
    return fig


def add_parameters(sec: Section, ps: ParameterSet, source: str = "",
                   with_verdicts: bool = False, recordings=None) -> None:
    """Parameter table, correlation heat map, identifiability verdicts and warnings.

    Lab units follow the parameter set's displacement sensor, else the unit the
    recordings' displacement channels were written in.
    """
    sec.heading("Parameters")
    sensors = ps.sensors if ps.sensors.get("displacement", {}).get("unit") else (
        sensors_from_recordings(recordings) or ps.sensors)
    disp = sensors.get("displacement")
    lab_note = ("no sensor calibration in the file; lab units as SI" if not disp else
                f"lab units use the displacement sensor's {disp.get('unit')}"
                + (f" ({disp['source']})" if disp.get("source") else ""))
    sec.table(["name", "meaning", "value (SI)", "unit", "95 % interval", "status", "lab units"],
              parameter_rows(ps, sensors), caption=f"{ps.actuator} actuator parameters"
              + (f" from {source}" if source else "") + f"; {lab_note}", align="llrlrll")
    unident = [n for n, p in ps.parameters.items() if p.status == "unidentifiable"]
    if unident:
        sec.para("not determined by the measurements: " + ", ".join(unident), "warning")
    if ps.correlation is not None and len(ps.correlation_names) > 1:
        sec.figure(correlation_figure(ps.correlation_names, np.asarray(ps.correlation)),
                   "Correlation of the estimated parameters (from the Jacobian at the optimum)."
                   " |r| near 1 means the data cannot separate the two parameters.",
                   "correlation")
    if with_verdicts:
        add_identifiability(sec, ps.identifiability)


def add_identifiability(sec: Section, ident: dict) -> None:
    """Which parameters the data determine, which they cannot separate, and what would help."""
    if not ident:
        return
    sec.heading("Identifiability")
    groups = [("determined by the data", ident.get("identifiable", [])),
              ("not separable from other parameters", ident.get("unidentifiable", [])),
              ("no measurement depends on it", ident.get("unmeasured", []))]
    rows = [[verdict, ", ".join(map(str, names))] for verdict, names in groups if names]
    if rows:
        sec.table(["verdict", "parameters"], rows,
                  caption=f"Structural identifiability: rank {ident.get('rank')} of "
                          f"{ident.get('n_parameters')} (from the model's Jacobian)")
    for e in ident.get("explanations", []):
        sec.para(e, "ok" if not (ident.get("unidentifiable") or ident.get("unmeasured"))
                 else "warning")
    for c in ident.get("combinations", []):
        sec.para(f"determined only in combination: {c.get('name')} = {fmt(c.get('value'))}"
                 + (f" ± {fmt(c.get('std'))}" if c.get("std") is not None else ""), "note")
    for s in ident.get("suggestions", []):
        sec.para(f"to pin it down: {s}", "note")
