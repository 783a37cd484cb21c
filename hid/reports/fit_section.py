"""The fit part of a report: data, decays, every FRF against the model, the parameters.

Model predictions come from :mod:`hid.models` evaluated at the parameter set's values
(the fitted values, or a parameter file's): the report never refits.
"""

from __future__ import annotations

import numpy as np

from hid.datasets.recording import FRF, Recording
from hid.errors import HidError
from hid.models.params import ParameterSet
from hid.reports.data_section import add_data
from hid.reports.document import Section
from hid.reports.fig_decay import DECAY_HEADER, decay_figure, decay_rows
from hid.reports.fig_frf import frf_figure, frf_title, normalised_residual
from hid.reports.params_section import add_parameters, fmt


def predict(ps: ParameterSet, frf: FRF) -> FRF | None:
    """The model's FRF at the measured lines, or None if the model has no such path."""
    if ps.actuator != "electromagnetic":
        return None
    from hid.models.electromagnetic import PATHS, EMActuator

    if frf.path not in PATHS:
        return None
    try:
        act = EMActuator.from_params(ps)
    except HidError:
        return None
    added = float(frf.metadata.get("added_mass", 0.0) or 0.0)
    if added:
        act = act.with_specimen(M=added)  # an added-mass run: the same actuator, heavier
    return act.frf(frf.path, frf.freq_hz)


def frf_quality_rows(frfs: list[FRF], models: list[FRF | None]) -> list[list[str]]:
    """Per FRF: lines, residual rms (in sigmas or relative), share of lines beyond 2 sigma."""
    rows = []
    for f, m in zip(frfs, models, strict=True):
        if m is None:
            rows.append([f.name or f.path, f.path, str(f.freq_hz.size), "no model path", "–",
                         "–"])
            continue
        res, label = normalised_residual(f, m.response)
        beyond = f"{100 * float(np.mean(res > 2)):.1f} %" if label.endswith("[σ]") else "–"
        rows.append([f.name or f.path, f.path, str(f.freq_hz.size), label,
                     fmt(float(np.sqrt(np.mean(res ** 2)))), beyond])
    return rows


def add_decays(sec: Section, decays: list, sensors: dict | None = None) -> None:
    """Decay table and one Figure-5.3-style plot per decay."""
    if not decays:
        return
    sec.heading("Free decays (current off)")
    sec.table(DECAY_HEADER, decay_rows(decays), align="lrrrrrrrlrr",
              caption="Log decrement (eq 5.1, exact and small-damping forms) and the "
                      "damped-sinusoid fit with offset and drift")
    disp = (sensors or {}).get("displacement") or {}
    unit, per = str(disp.get("unit", "m")), float(disp.get("m_per_unit", 1.0) or 1.0)
    for d in decays:
        sec.figure(decay_figure(d, unit, per),
                   f"Free decay of {d.recording or 'the recording'} with its fitted damped "
                   f"sinusoid and exponential envelope (as thesis Figure 5.3).",
                   f"decay-{d.recording}")


def add_frfs(sec: Section, ps: ParameterSet, frfs: list[FRF], what: str = "fitted") -> None:
    """Every FRF, magnitude and phase, measured against the model (Figures 5.5-5.15)."""
    if not frfs:
        return
    sec.heading("Frequency responses: measured against model")
    models = [predict(ps, f) for f in frfs]
    sec.table(["FRF", "path", "lines", "residual measure", "rms", "lines > 2σ"],
              frf_quality_rows(frfs, models), align="llrlrr",
              caption="Residuals of the model at the parameter values; white residuals of "
                      "about 1 σ mean the model explains the data to the noise level")
    for f, m in zip(frfs, models, strict=True):
        sec.figure(frf_figure(f, m, f"model ({what} parameters)"),
                   f"{frf_title(f)}: measured (dots) and model (line), coherence and "
                   "residual.", f"frf-{f.path}")


def add_fit(sec: Section, ps: ParameterSet, frfs: list[FRF] | None = None,
            decays: list | None = None, recordings: list[Recording] | None = None,
            problems: list[str] | None = None, source: str = "", what: str = "fitted",
            overview: bool = False) -> None:
    """The whole fit section: data, problems, decays, FRFs, parameters and verdicts."""
    add_data(sec, list(recordings or []), list(frfs or []), problems, overview=overview)
    add_decays(sec, list(decays or []), ps.sensors)
    add_frfs(sec, ps, list(frfs or []), what)
    add_parameters(sec, ps, source)
