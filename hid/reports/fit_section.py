"""The fit part of a report: data, decays, every FRF against the model, the parameters.

Model predictions come from :mod:`hid.models` evaluated at the parameter set's values
(the fitted values, or a parameter file's): the report never refits.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hid.data.recording import FRF, Recording
from hid.errors import HidError
from hid.identification.fit_types import ModelCandidate, ThieleSmall
from hid.models.params import ParameterSet
from hid.reports.data_section import add_data
from hid.reports.document import Section
from hid.reports.fig_backbone import OPINION_HEADER, backbone_figure, opinion_rows
from hid.reports.fig_decay import (
    DECAY_HEADER,
    DETERMINED_HEADER,
    MODES_HEADER,
    decay_figure,
    decay_rows,
    determined_table,
    mode_rows,
)
from hid.reports.fig_frf import figure_names, frf_figure, frf_title, normalised_residual
from hid.reports.format import fmt
from hid.reports.params_section import add_identifiability, add_parameters

if TYPE_CHECKING:
    from hid.identification.fit import FitResult


#: points of the fine model curve drawn over each FRF
DENSE_POINTS = 400
#: the fine curve is drawn only if hid.models reproduces the fit's model at the measured
#: lines this closely (median relative difference); else the fit's own points are joined
MODEL_AGREEMENT = 1e-6


def predict_dense(ps: ParameterSet, frf: FRF) -> FRF | None:
    """The model on a fine log grid over the FRF's band (for the model line)."""
    f = frf.freq_hz[frf.freq_hz > 0]
    if f.size < 2:
        return None
    grid = np.geomspace(f.min(), f.max(), DENSE_POINTS)
    shell = FRF(grid, np.zeros(grid.size), frf.input, frf.output, frf.mode,
                metadata=dict(frf.metadata))
    return predict(ps, shell)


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
    sec.table(DECAY_HEADER, decay_rows(decays), align="lrrrrrrrlrrl",
              caption="Log decrement (eq 5.1, exact and small-damping forms) and the "
                      "damped-sinusoid fit with offset and drift")
    for d in decays:
        for w in list(getattr(d, "warnings", [])) + list(getattr(d, "notes", [])):
            sec.para(w, "warning")
    rows = mode_rows(decays)
    if rows:
        sec.table(MODES_HEADER, rows, align="lllrrll",
                  caption="Every mode the record rang in, from one joint fit of the sum of "
                          "damped sines (matrix pencil, then least squares), with 95 % "
                          "intervals; mode 0 gives what the decays determine")
    rows = opinion_rows(decays)
    if rows:
        sec.table(OPINION_HEADER, rows, align="llrr",
                  caption="Second opinion: the classic methods on the same decay beside "
                          "hid's fit (log decrement over whole periods, half-power "
                          "bandwidth of the spectrum, one line through the Hilbert "
                          "envelope); a difference beyond their spread is a warning above")
    rows = determined_table(decays)
    if rows:
        sec.table(DETERMINED_HEADER, rows, align="llrrl",
                  caption="What the decays determine without a mass (inverse-variance mean "
                          "of the usable decays; m, c_m and k need the moving mass or an "
                          "added-mass decay)")
    disp = (sensors or {}).get("displacement") or {}
    # the lab's sensor unit when the file names one, else mm (readable for LVDT strokes)
    unit, per = (str(disp["unit"]), float(disp["m_per_unit"])) if disp.get("unit") and \
        disp.get("m_per_unit") else ("mm", 1e-3)
    for d in decays:
        sec.figure(decay_figure(d, unit, per),
                   f"Free decay of {d.recording or 'the recording'} with its fitted damped "
                   f"sinusoid and exponential envelope (as thesis Figure 5.3).",
                   f"decay-{d.recording}")
        if getattr(d, "backbone", None) is not None and len(d.backbone):
            sec.figure(backbone_figure(d),
                       f"Backbone of the decay of {d.recording or 'the recording'}: natural "
                       "frequency and damping ratio against the envelope amplitude "
                       "(Hilbert band-pass, FREEVIB), with the fit's and the classic "
                       f"methods' single values: {d.backbone.span()}.",
                       f"backbone-{d.recording}-{d.t_start:.2f}")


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
    for f, m, name in zip(frfs, models, figure_names(frfs), strict=True):
        sec.figure(frf_figure(f, m, f"model ({what} parameters)", predict_dense(ps, f)),
                   f"{frf_title(f)}: measured (dots) and model (line), coherence and "
                   "residual.", name)


def add_fit(sec: Section, ps: ParameterSet, frfs: list[FRF] | None = None,
            decays: list | None = None, recordings: list[Recording] | None = None,
            problems: list[str] | None = None, source: str = "", what: str = "fitted",
            overview: bool = False) -> None:
    """The whole fit section: data, problems, decays, FRFs, parameters and verdicts."""
    from hid.reports.params_section import sensors_from_recordings

    add_data(sec, list(recordings or []), list(frfs or []), problems, overview=overview)
    sensors = ps.sensors if ps.sensors.get("displacement", {}).get("unit") else \
        sensors_from_recordings(recordings)
    add_decays(sec, list(decays or []), sensors)
    add_frfs(sec, ps, list(frfs or []), what)
    add_parameters(sec, ps, source, with_verdicts=True, recordings=recordings)
    add_models(sec, [_candidate(m) for m in ps.diagnostics.get("models", [])])
    _add_amplifier(sec, ps)
    ts = ps.diagnostics.get("thiele_small")
    add_thiele_small(sec, ThieleSmall.from_dict(ts) if ts else None)


def _add_amplifier(sec: Section, ps: ParameterSet) -> None:
    """Which current-amplifier model the current-mode paths contain (when in question)."""
    from hid.identification.amp_words import amplifier_line

    line = amplifier_line(ps)
    if line:
        sec.para(line)


def _candidate(m: dict) -> ModelCandidate:
    """A parameter file's model row (hand-edited ones may lack keys) as a record."""
    return ModelCandidate.from_dict({"model": "", "coil": "", "creep": False, **m})


def add_models(sec: Section, models: list[ModelCandidate]) -> None:
    """The coil/creep models compared by the information criterion, the chosen one marked."""
    if len(models) < 2:
        return
    rows = [[m.model, fmt(m.bic) if m.bic is not None else "-",
             str(m.n_free) if m.n_free is not None else "-",
             "selected" if m.selected else (m.rejected or "")[:80]]
            for m in models]
    sec.table(["model", "BIC", "free parameters", "verdict"], rows,
              caption="Coil and creep models fitted; the lowest Bayesian information "
                      "criterion is kept")


def add_thiele_small(sec: Section, ts: ThieleSmall | None) -> None:
    """The Thiele–Small parameters as a data sheet prints them (Le in mH, Mms in g, Cms in
    mm/N, Vas in L; the SI value beside), with their standard errors and the classical
    IEC 60268-5 / Small reading of the same curves (the second opinion)."""
    if ts is None:
        return
    from hid.identification.domain_view import ts_rows

    si = {r.name: r for r in ts_rows(ts, "si")}
    rows = [[r.name, fmt(r.value), fmt(r.std) if r.std is not None else "-", r.unit,
             "-" if r.classic is None else fmt(r.classic),
             "-" if not r.classic else f"{100 * (r.value - r.classic) / r.classic:+.1f} %",
             f"{fmt(si[r.name].value)} {si[r.name].unit}", ts[r.name].definition or ""]
            for r in ts_rows(ts, "lab")]
    sec.heading("Thiele–Small parameters")
    model = f" {ts.model}" if ts.model else ""
    sec.table(["parameter", "model", "std", "unit", "classical (IEC)", "model − classical",
               "SI", "definition"], rows, align="lrrlrrrl",
              caption="Small-signal parameters from the fitted model" + model + ", beside "
                      "the classical reading of the same curve (IEC 60268-5 / Small 1972: Re "
                      "from the low-frequency asymptote, fs at the phase zero, f1 f2 at "
                      "sqrt(r0) Re; delta-mass Mms and Bl)")
    if ts.classic and "error" in ts.classic:
        sec.para("classical reading not possible: " + str(ts.classic["error"]), "note")
    if ts.classic and "not_read" in ts.classic:
        sec.para("classical reading: " + str(ts.classic["not_read"]["why"]), "note")
    for d in ts.disagreements:
        sec.para(str(d.get("message", d)), "warning")
    for line in (ts.uncertainty or {}).get("notes", []):
        sec.para(str(line), "note")
    for note in ts.notes:
        sec.para(note, "note")


def add_not_measured(sec: Section, result: FitResult) -> None:
    """Loudspeaker-style data: what no measurement determined, once, with the reason."""
    from hid.identification.domain_view import is_loudspeaker, not_measured

    missing = not_measured(result.params) if is_loudspeaker(result) else []
    if missing:
        sec.para("not measured: " + "; ".join(missing), "note")


_ROLE = {"x": "displacement", "v": "velocity", "a": "acceleration", "i": "current",
         "s": "stimulus", "u": "voltage"}
_MODE = {"c": "current", "v": "voltage", "o": "current-off"}


def frffit_pair(ff) -> tuple[FRF, FRF]:
    """(measured, model) FRFs of one :class:`hid.identification.validation.FRFFit`."""
    inp, out, mode = _ROLE[ff.path[1]], _ROLE[ff.path[0]], _MODE[ff.path[3]]
    meas = FRF(ff.freq_hz, ff.measured, inp, out, mode, ff.coherence, ff.variance, ff.name,
               {"added_mass": ff.added_mass}, ff.source)
    return meas, FRF(ff.freq_hz, ff.model, inp, out, mode, name=f"model {ff.path}")


def fit_quality_rows(frfs) -> list[list[str]]:
    """Per fitted FRF: lines, weights, normalised rms, whiteness of the residuals."""
    rows = []
    for ff in frfs:
        w = ff.whiteness or {}
        rows.append([ff.name, ff.path, str(len(ff.freq_hz)), ff.weight_source,
                     fmt(ff.added_mass * 1e3) if ff.added_mass else "–", fmt(ff.rms),
                     "white" if w.get("white") else f"not white (p = {fmt(w.get('p_value'))})",
                     "yes" if ff.used_in_fit else "no"])
    return rows


def _agrees(ps: ParameterSet, meas: FRF, model: FRF) -> bool:
    """hid.models at the fitted values reproduces the fit's own model at the lines."""
    here = predict(ps, meas)
    if here is None:
        return False
    rel = np.abs(here.response - model.response) / np.maximum(np.abs(model.response), 1e-300)
    return bool(np.median(rel) < MODEL_AGREEMENT)


def add_fit_frfs(sec: Section, frfs, ps: ParameterSet | None = None) -> None:
    """Every fitted FRF with the fit's own model curve and normalised residuals."""
    if not frfs:
        return
    sec.heading("Frequency responses: measured against the fitted model")
    sec.table(["FRF", "path", "lines", "weights", "added mass [g]", "normalised rms",
               "residuals", "fitted"], fit_quality_rows(frfs), align="llrlrrll",
              caption="Normalised rms of about 1 means the model explains the data to the "
                      "noise level; larger values mean model error or underestimated noise")
    for ff, name in zip(frfs, figure_names(frfs), strict=True):
        meas, model = frffit_pair(ff)
        dense = predict_dense(ps, meas) if ps is not None and _agrees(ps, meas, model) \
            else None
        # the fit's residual per line, complex over sigma per component: |r|/sqrt(2)
        # has the rms the table shows
        resid = np.abs(np.asarray(ff.residual)) / np.sqrt(2)
        sec.figure(frf_figure(meas, model, "fitted model", dense, resid),
                   f"{frf_title(meas)}: measured (dots), fitted model (line), coherence and "
                   "residual.", name)


def add_fit_result(sec: Section, result: FitResult,
                   recordings: list[Recording] | None = None) -> None:
    """The fit section of a :class:`hid.identification.fit.FitResult`."""
    ps = result.params
    conv = result.convergence
    sec.para(f"{result.method.estimator}: {conv.message} "
             f"({conv.nfev} evaluations, reduced χ² = {fmt(conv.reduced_chi2)}, "
             f"{conv.dof} degrees of freedom)", "note")
    add_data(sec, list(recordings or []), list(result.all_frfs), result.problems,
             overview=False)
    from hid.reports.params_section import sensors_from_recordings

    sensors = ps.sensors if ps.sensors.get("displacement", {}).get("unit") else \
        sensors_from_recordings(recordings)
    add_decays(sec, list(result.decays.decays), sensors)
    add_fit_frfs(sec, result.frfs, ps)
    from hid.identification.domain_view import determined, is_loudspeaker, quiet_identifiability

    speaker = is_loudspeaker(result)  # its own words: no rows for what was not measured
    add_parameters(sec, determined(ps) if speaker else ps, "the fit", recordings=recordings)
    add_models(sec, result.models)
    add_thiele_small(sec, result.thiele_small)
    add_not_measured(sec, result)
    add_identifiability(sec, quiet_identifiability(result) if speaker
                        else result.identifiability.summary())
