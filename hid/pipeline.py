"""``demo()``: the whole hid pipeline on the bundled example, ending in one combined report.

Ingest the bundled example session, fit it, design the controller for the bundled
specimen (the physical first spring of the bundled 3-DOF structure, thesis Fig. 7.1),
simulate the hybrid test under El Centro 1940, and write ``report.html`` and
``report.pdf`` with every step's figures. Each step is one call into the library
function the CLI command of the same name uses, so the files it leaves
(``session.mcap``, ``params.toml``, ``design.toml``, ``run.mcap``) are exactly what
``hid ingest/fit/design/simulate`` would write.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hid.display import Display
from hid.errors import Advice, HidError
from hid.io.fileio import check_writable

#: the specimen's stiffness is taken as known within this percentage (a calibrated
#: spring), which is what lets the design recommend I-modification (thesis 7.6)
DEMO_STIFFNESS_ERROR = 5.0
#: controller step of the demo (s), as in the thesis's hybrid tests (1 kHz)
DEMO_DT = 1e-3
FILES = {"session": "session.mcap", "params": "params.toml", "design": "design.toml",
         "run": "run.mcap", "html": "report.html", "pdf": "report.pdf"}
#: (fraction of the run when the step starts, what it does)
#: (measured on a 2-core machine at load 3.5, figures drawn in the background while the
#: steps compute: design starts at 0.22-0.25 of the run, simulate 0.45-0.62, the report
#: 0.53-0.70, the HTML at 0.998: it embeds the figures the PDF waited for)
STEPS = {"ingest": (0.0, "ingesting the bundled example session"),
         "fit": (0.02, "fitting the actuator parameters"),
         "design": (0.23, "designing the controller for the bundled specimen"),
         "simulate": (0.5, "simulating the hybrid test under El Centro 1940"),
         "report": (0.6, "assembling the report (the figures are being drawn)")}
PDF_AT = 0.97
#: the command each step is equivalent to (shown in the report's overview)
COMMANDS = {"ingest": "hid ingest {example} -o {session}",
            "fit": "hid fit {session} -o {params}",
            "design": "hid design {params} --structure {structure} --dt {dt} "
                      "--stiffness-error {err} -o {design}",
            "simulate": "hid simulate {params} --design {design} "
                        "--set structure.file={structure} --ground-motion elcentro -o {run}"}

Progress = Callable[[float, str], None]


@dataclass
class DemoResult(Display):
    """Where the demo's files are, what each step concluded, and how long it took.

    Parameters
    ----------
    out_dir : pathlib.Path
        The folder the demo wrote into.
    files : dict of str to pathlib.Path
        Each output file by role (keys of :data:`FILES`: session, params, design, run,
        html, pdf).
    timings : dict of str to float, optional
        Wall-clock time of each step, s.
    summaries : dict, optional
        Each step's JSON-safe summary (the results' ``summary()``).
    skipped : dict of str to str, optional
        Each skipped step with the reason (the error that stopped it).
    commands : dict of str to str, optional
        The ``hid`` command each step is equivalent to.
    """

    out_dir: Path
    files: dict[str, Path]
    timings: dict[str, float] = field(default_factory=dict)
    summaries: dict[str, Any] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    commands: dict[str, str] = field(default_factory=dict)

    @property
    def html(self) -> Path:
        return self.files["html"]

    @property
    def pdf(self) -> Path:
        return self.files["pdf"]

    def summary(self) -> dict[str, Any]:
        """JSON-safe: paths, per-step timings and summaries, skipped steps with reasons."""
        return {"out_dir": str(self.out_dir), "report_html": str(self.html),
                "report_pdf": str(self.pdf),
                "files": {k: str(v) for k, v in self.files.items()},
                "timings_s": dict(self.timings), "total_s": sum(self.timings.values()),
                "skipped": dict(self.skipped), **self.summaries}


@dataclass
class _State:
    out: Path
    force: bool
    say: Progress
    result: DemoResult
    objects: dict[str, Any] = field(default_factory=dict)
    #: the report sections made as soon as their step ended (demo_report.step_section)
    built: dict[str, Any] = field(default_factory=dict)
    #: time spent building those sections (counted in the report step), s
    early: float = 0.0

    def run(self, step: str, func: Callable[[], Any]) -> Any:
        """Run one step, timing it; a hid error skips it visibly (anything else is a bug
        and propagates)."""
        frac, text = STEPS[step]
        self.say(frac, text)
        t0 = time.perf_counter()
        try:
            value = func()
        except HidError as exc:
            self.result.skipped[step] = Advice(f"{type(exc).__name__}: ", exc)
            value = None
        self.result.timings[step] = time.perf_counter() - t0
        self.objects[step] = value
        return value

    def section(self, step: str) -> None:
        """Build the report section of a step that ran, as soon as it ends: in a forked
        process that also draws its figures while the next steps compute
        (:class:`hid.reports.demo_report.SectionInBackground`); with one process, here,
        its figures drawn with the rest of the report."""
        if self.objects.get(step) is None:
            return
        t0 = time.perf_counter()
        if _forks():        # built and drawn by a forked process (hid.reports.demo_report)
            from hid.reports.demo_report import SectionInBackground

            self.built[step] = SectionInBackground(step, self.objects, self.result.skipped)
        else:
            from hid.reports.demo_report import step_section

            self.built[step] = step_section(step, self.objects, self.result.skipped)
        self.early += time.perf_counter() - t0

    def sections(self) -> dict[str, Any]:
        """The sections built so far, each waited for if a forked process builds it."""
        return {k: v.result() if hasattr(v, "result") else v for k, v in self.built.items()}

    def stop_drawing(self) -> None:
        """Stop the background drawing of figures nobody waited for (an interrupt, an
        error)."""
        for built in self.built.values():
            if hasattr(built, "close"):
                built.close()


def _forks() -> bool:
    """Whether report sections are built in forked processes: more than one drawing
    process allowed (``HID_JOBS``, default the usable cores) and ``fork`` available."""
    import multiprocessing as mp

    from hid.reports.prerender import _check_jobs

    return _check_jobs(None) > 1 and "fork" in mp.get_all_start_methods()


def demo(out_dir: str | os.PathLike = "hid-demo", force: bool = False,
         progress: Progress | None = None) -> DemoResult:
    """Run ingest -> fit -> design -> simulate -> report into ``out_dir``.

    Refuses to overwrite any of its files unless ``force``. A step that fails with a
    :class:`HidError` is skipped with a visible note in the report and listed in
    ``DemoResult.skipped``; the steps after it that need its output are skipped too.
    The report's figures are drawn once for its HTML and PDF: with more than one
    process allowed (the ``HID_JOBS`` environment variable; default: the usable cores),
    each step's report section is built and its figures drawn in a forked process as
    soon as the step ends, while the next steps compute. The
    steps run with one BLAS thread (their matrices are small).

    Parameters
    ----------
    out_dir : str or os.PathLike, default "hid-demo"
        The folder to write into (created if missing).
    force : bool, default False
        Overwrite the demo's files if they exist; otherwise
        :class:`~hid.errors.OutputExistsError` before anything is written.
    progress : callable, optional
        ``progress(fraction, text)`` called as the steps advance (fraction 0..1); None
        for silence.

    Returns
    -------
    DemoResult
        The files written, per-step timings and summaries, and the skipped steps.
    """
    from hid.io.fileio import as_path

    out = as_path(out_dir, "out_dir", "a folder")
    if out.exists() and not out.is_dir():
        raise HidError(f"{out}: exists and is not a folder; give -o a folder name "
                       "(for example hid-demo)")
    files = {k: out / name for k, name in FILES.items()}
    for p in files.values():
        check_writable(p, force)
    out.mkdir(parents=True, exist_ok=True)
    st = _State(out, force, progress or (lambda f, t="": None),
                DemoResult(out, files, commands=_commands(files)))
    from threadpoolctl import threadpool_limits

    # every matrix of the demo is small (a 12-column Jacobian, 10x10 loops): BLAS's thread
    # pool only costs here (a 1500 x 12 SVD took 0.3 s instead of 1 ms on a loaded machine)
    with threadpool_limits(1):
        try:
            st.run("ingest", lambda: _ingest(st))
            st.run("fit", lambda: _fit(st) if st.objects["ingest"] else _skip("ingest"))
            st.section("fit")
            st.run("design", lambda: _design(st) if st.objects["fit"] else _skip("fit"))
            st.section("design")
            st.run("simulate",
                   lambda: _simulate(st) if st.objects["design"] else _skip("design"))
            st.section("simulate")
            st.run("report", lambda: _report(st))
        finally:
            st.stop_drawing()
    st.result.timings["report"] += st.early
    st.say(1.0, "done")
    return st.result


def _commands(files: dict[str, Path]) -> dict[str, str]:
    """Each step as the command that does the same (file names as the demo writes them)."""
    from hid.datasets import example_session_path, example_structure_path

    names = {k: p.name for k, p in files.items()}
    return {step: cmd.format(example=example_session_path().name,
                             structure=example_structure_path().name, dt=DEMO_DT,
                             err=DEMO_STIFFNESS_ERROR, **names)
            for step, cmd in COMMANDS.items()}


def _skip(after: str):
    raise HidError(f"not run because the {after} step did not complete")


def _ingest(st: _State):
    from hid.datasets import example_session_path
    from hid.datasets.ingest import ingest

    res = ingest([example_session_path()], st.result.files["session"], force=st.force)
    st.result.summaries["ingest"] = {"recordings": len(res.session.recordings),
                                     "frfs": len(res.session.frfs),
                                     "problems": list(res.problems)}
    return res


def _fit(st: _State):
    from hid.identification.fit import fit

    res = fit([st.result.files["session"]])
    res.write(st.result.files["params"], force=st.force)
    st.result.summaries["fit"] = res.summary()
    return res


def _design(st: _State):
    from hid.datasets import example_structure_path
    from hid.design.design import design
    from hid.io.designfile import write_design

    # the specimen is the structure's marked spring (with the actuator's suspension in it)
    res = design(st.result.files["params"], stiffness=None, structure=example_structure_path(),
                 dt=DEMO_DT, stiffness_error=DEMO_STIFFNESS_ERROR)
    write_design(res, st.result.files["design"], force=st.force)
    st.result.summaries["design"] = res.summary()
    return res


def _simulate(st: _State):
    from hid.datasets import example_structure_path
    from hid.simulation.options import RunOptions
    from hid.simulation.simulate import simulate

    # the design in memory (its parameter-file hash is checked as a file's would be)
    res = simulate(st.result.files["params"], design=st.objects["design"],
                   structure=example_structure_path(), ground_motion="elcentro",
                   run=RunOptions(dt=DEMO_DT))
    res.write(st.result.files["run"], force=st.force)
    summ = res.summary()
    summ.pop("config", None)
    st.result.summaries["simulate"] = summ
    return res


def _report(st: _State):
    from hid.reports.demo_report import demo_document
    from hid.reports.render import write_document

    r = st.result
    doc, failed = demo_document(st.objects, out_dir=r.out_dir, files=r.files,
                                commands=r.commands, timings=r.timings,
                                summaries=r.summaries, skipped=dict(r.skipped),
                                built=st.sections())
    r.skipped.update(failed)
    start = STEPS["report"][0]
    at = [start]

    def say(done: int, total: int, text: str) -> None:   # the figures take most of it
        at[0] = max(at[0], min(PDF_AT, start + (PDF_AT - start) * done / max(total, 1)))
        st.say(at[0], f"{text} ({done}/{total})")

    def drawn(done: int, total: int) -> None:
        say(done, total, "drawing the figures")

    def placed(done: int, total: int) -> None:
        say(done, total, "placing the figures in the PDF report")

    try:
        # the PDF first: the sections built in forked processes come with their figures
        # drawn; any others are drawn first, in as many processes as allowed
        st.say(start, "drawing the figures and writing the PDF report")
        write_document(doc, st.result.files["pdf"], force=st.force, progress=drawn,
                       placed=placed)
        st.say(PDF_AT, "writing the HTML report")
        write_document(doc, st.result.files["html"], force=st.force)
    finally:
        doc.close()
    return True
