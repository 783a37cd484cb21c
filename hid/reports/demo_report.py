"""The combined report of ``hid demo``: overview, identification, design, simulation.

:func:`hid.pipeline.demo` hands this module its data (files, timings, summaries, skipped
steps, each step's result) and gets back the document and the sections that failed to
draw; nothing here imports the pipeline, which sits above the reports.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hid.reports.document import Document, Section
from hid.reports.format import fmt
from hid.reports.report import new_document
from hid.reports.section_worker import InBackground, draw_all

OUTPUT = {"ingest": "session", "fit": "params", "design": "design", "simulate": "run"}


#: each step's section title, in the report's order
TITLES = {"fit": "Identification of the actuator",
          "design": "Controller design for the bundled specimen",
          "simulate": "Hybrid simulation: El Centro 1940"}

Built = tuple[Section, dict[str, str]]


def demo_document(objects: Mapping[str, Any], *, out_dir: Path, files: Mapping[str, Path],
                  commands: Mapping[str, str], timings: Mapping[str, float],
                  summaries: Mapping[str, Any], skipped: Mapping[str, str],
                  built: Mapping[str, Built] | None = None
                  ) -> tuple[Document, dict[str, str]]:
    """The document of a demo run, and the sections that could not be drawn.

    ``objects`` holds each step's library result or None; ``files``, ``commands``,
    ``timings``, ``summaries`` and ``skipped`` are the demo's record (the fields of
    :class:`hid.pipeline.DemoResult`); ``built`` the sections already made by
    :func:`step_section` (as soon as their step ended, so that their figures could be
    drawn while the next steps ran). A section whose step did not run says why; a
    section that fails to draw says so in the report, and is returned as
    ``{"report <step>": why}`` for the caller to record, instead of losing the whole
    report.
    """
    doc = new_document("hid demo: from actuator recordings to a rehearsed hybrid test",
                       [files["session"]])
    doc.facts[0] = ("output folder", str(out_dir))
    _overview(doc, files, commands, timings, summaries, skipped)
    failed: dict[str, str] = {}
    for step in TITLES:
        sec, why = (built or {}).get(step) or step_section(step, objects, skipped)
        doc.sections.append(sec)
        failed.update(why)
    return doc, failed


def step_section(step: str, objects: Mapping[str, Any], skipped: Mapping[str, str]
                 ) -> Built:
    """The report section of ``step`` ('fit', 'design' or 'simulate') from the results of
    the steps so far, and ``{"report <step>": why}`` if it could not be drawn."""
    ing = objects.get("ingest")
    recs = ing.session.recordings if ing is not None else []
    fit = objects.get("fit")
    draw = {"fit": lambda sec: _fit(sec, fit, recs),
            "design": lambda sec: _design(sec, objects["design"], fit, recs),
            "simulate": lambda sec: _simulation(sec, objects["simulate"])}[step]
    sec = Section(TITLES[step])
    if objects.get(step) is None:
        sec.para(skipped.get(step, f"the {step} step did not run"), "skipped")
        return sec, {}
    try:
        draw(sec)
    except Exception as exc:  # noqa: BLE001 - keep the rest of the report
        why = f"this section could not be drawn ({type(exc).__name__}: {exc})"
        sec.blocks = [b for b in sec.blocks if not hasattr(b, "figure")]
        sec.para(why + "; please report it", "skipped")
        return sec, {f"report {step}": why}
    return sec, {}


def _fit(sec, fit, recs) -> None:
    from hid.reports.fit_section import add_fit_result

    add_fit_result(sec, fit, recs)


def _design(sec, des, fit, recs) -> None:
    from hid.reports.design_section import add_design, lab_units
    from hid.reports.params_section import sensors_from_recordings

    g_v = fit.params.get("G_v") if fit is not None else None
    add_design(sec, des, lab=lab_units(sensors_from_recordings(recs), g_v))


def _simulation(sec, sim) -> None:
    from hid.reports.sim_section import add_run, from_result

    add_run(sec, from_result(sim))


def _overview(doc: Document, files: Mapping[str, Path], cmds: Mapping[str, str],
              timings: Mapping[str, float], summ: Mapping[str, Any],
              skipped: Mapping[str, str]) -> None:
    sec = doc.section("Overview")
    sec.para("The bundled example session (synthetic recordings of the thesis's "
             "electromagnetic actuator: free decays, multisine, random and sweep tests in "
             "current and voltage mode, and impedance curves with and without an added "
             "mass) was ingested and fitted; the controller was designed for the bundled "
             "specimen, the physical first spring of the 3-DOF structure of thesis Figure "
             "7.1, whose stiffness is taken as known within ±5 %; and the hybrid test was "
             "rehearsed under the El Centro 1940 N-S record.")
    rows = []
    for step in ("ingest", "fit", "design", "simulate"):
        status = "skipped" if step in skipped else "done"
        rows.append([step, cmds.get(step, "–"), files[OUTPUT[step]].name,
                     fmt(timings.get(step)), status])
    sec.table(["step", "equivalent command", "output", "time [s]", "status"], rows,
              align="lllrl", caption="The steps the demo ran (each is one library call, the "
                                     "same as the command shown)")
    for step, why in skipped.items():
        sec.para(f"{step}: {why}", "skipped")
    sim = summ.get("simulate")
    if sim:
        tr = sim.get("tracking", {})
        verdict = "stable" if sim.get("stable") else "UNSTABLE"
        sec.para(f"Hybrid test: {verdict}; RMS tracking error "
                 f"{fmt(tr.get('rms_error', 0) * 1e3)} mm, peak "
                 f"{fmt(tr.get('peak_error', 0) * 1e3)} mm, delay "
                 f"{fmt(tr.get('delay', 0) * 1e3)} ms; energy error "
                 f"{fmt(sim.get('energy_error'))} J.", "ok" if sim.get("stable") else "warning")


def build_and_draw(step: str, objects: Mapping[str, Any], skipped: Mapping[str, str]
                   ) -> tuple[Section, dict[str, str]]:
    """The demo's section of ``step`` (:func:`step_section`) with every figure drawn to
    its PNG and replaced by a :class:`~hid.reports.section_worker.DrawnFigure`
    (:func:`~hid.reports.section_worker.draw_all`)."""
    sec, why = step_section(step, objects, skipped)
    return draw_all(sec), why


class SectionInBackground(InBackground[tuple[Section, dict[str, str]]]):
    """:func:`build_and_draw` for the demo's ``step`` in a forked process, started now
    (:class:`~hid.reports.section_worker.InBackground`)."""

    def __init__(self, step: str, objects: Mapping[str, Any],
                 skipped: Mapping[str, str]) -> None:
        import hid.reports.plots  # noqa: F401  (matplotlib: imported once here, not per fork)

        self.step = step
        objects, skipped = dict(objects), dict(skipped)
        super().__init__(lambda: build_and_draw(step, objects, skipped))
