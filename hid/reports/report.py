"""``report(inputs, output)``: one HTML or PDF report from parameter, design, run and data files.

Each parameter file becomes an identification section (its input data re-read through
its provenance, model predictions recomputed from its values), each design file a
design section, each run a simulation section; data files not referred to by any of
them get a data section of their own.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from hid.arguments import shown
from hid.errors import DataFormatError
from hid.reports.document import Document, Section
from hid.reports.inputs import InputFile, check_inputs, classify, read_data
from hid.reports.render import check_output, write_document
from hid.reports.results import is_result, result_section
from hid.reports.section_worker import DrawnFigure
from hid.version import __version__


def report(inputs: Sequence[Any], output: str | os.PathLike, force: bool = False,
           progress: Callable[[float, str], None] | None = None,
           jobs: int | None = None, mapping: Any = None, fs: float | None = None) -> Path:
    """Write a report of ``inputs`` to ``output`` (.html or .pdf); returns the path.

    Parameters
    ----------
    inputs
        Files (parameter, design, run, structure or data files) and in-memory results
        (:class:`~hid.identification.fit.FitResult`,
        :class:`~hid.design.design.DesignResult`,
        :class:`~hid.simulation.simulate.SimulationResult`), in any mix.
    output
        The report file; its suffix (.html or .pdf) chooses the format.
    force
        Overwrite an existing ``output``; otherwise
        :class:`~hid.errors.OutputExistsError`.
    progress
        ``progress(fraction, text)`` called as the report advances (fraction 0..1; the
        figures are most of the time); None for silence.
    jobs
        Processes that draw the figures (:func:`hid.reports.prerender.render_figures`);
        None for the ``HID_JOBS`` environment variable, else the usable cores.
    mapping
        How the data files given are read (:func:`hid.io.readers.read`'s ``mapping``:
        ``["V1=stimulus:V"]``, a dict, a TOML file; with ``fs``, a file without time
        column); None reads the roles and units the files state. The data a parameter
        file lists are read as its fit read them.
    fs
        The sample rate in Hz of data files without time column (as :func:`hid.read`).

    Returns
    -------
    pathlib.Path
        The report file written.
    """
    if isinstance(inputs, str | os.PathLike) or is_result(inputs):
        inputs = [inputs]   # one file or result
    if not isinstance(inputs, list | tuple):
        raise DataFormatError(f"inputs = {shown(inputs)}: a {type(inputs).__name__} is not a "
                              "list of files and results")
    if not inputs:
        raise DataFormatError("no inputs: pass params.toml, design.toml, run.mcap or data files")
    check_output(output, force)
    from hid.io.columnmap import as_mapping

    mapping = as_mapping(mapping, fs)   # a bad item is refused before anything is read
    say = progress or (lambda fraction, text="": None)
    say(0.0, "reading the inputs")

    def built(done: int, total: int) -> None:   # sections built in forked processes
        say(DRAW_FROM + (DRAW_TO - DRAW_FROM) * done / max(total, 1),
            f"building the sections and drawing the figures ({done}/{total})")

    doc = build_document(inputs, mapping, jobs=jobs, progress=built)

    at = DRAW_TO if any(isinstance(b.figure, DrawnFigure) for b in doc.figures) else DRAW_FROM

    def drawn(done: int, total: int) -> None:
        say(min(DRAW_TO, at + (DRAW_TO - at) * done / max(total, 1)),
            f"drawing the figures ({done}/{total})")

    try:
        say(at, "drawing the figures")
        path = write_document(doc, output, force, jobs=jobs, progress=drawn)
        say(1.0, "done")
        return path
    finally:
        doc.close()


#: the share of a report's progress before and after the figures are drawn
DRAW_FROM, DRAW_TO = 0.2, 0.95


def _input_name(p: Any) -> str:
    return f"{type(p).__name__} (in memory)" if is_result(p) else Path(p).name


def new_document(title: str, inputs: Sequence[Any]) -> Document:
    """A document with the facts every report starts with."""
    names = ", ".join(_input_name(p) for p in inputs) or "–"
    return Document(title, facts=[("inputs", names), ("hid version", __version__),
                                  ("written", datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"))])


def build_document(inputs: Sequence[Any], mapping: Any = None, jobs: int | None = 1,
                   progress: Callable[[int, int], None] | None = None) -> Document:
    """Classify the inputs and add one section per result and per parameter, design, run
    and data file (the data files read with ``mapping``).

    With one process (``jobs``, default 1), the sections are built here and their figures
    left to draw. With more (None: ``HID_JOBS``, else the usable cores), each file's
    section is built and its figures drawn in a forked process of its own
    (:class:`hid.reports.section_worker.InBackground`), at most ``jobs + 1`` at a time,
    in the order of the document; ``progress(done, total)`` as each is ready."""
    from hid.io.fileio import as_path

    files = [classify(as_path(p, "inputs", "a file path or a FitResult, DesignResult or "
                              "SimulationResult")) for p in inputs if not is_result(p)]
    for f in files:
        f.mapping = mapping if f.kind == "data" else None
    doc = new_document("hid report", inputs)
    for r in (p for p in inputs if is_result(p)):
        doc.sections.append(result_section(r))
    doc.sections += _built(_section_tasks(files), jobs, progress)
    return doc


#: a file's section: (the file's kind, the section's title, build(section))
Task = tuple[str, str, Callable[[Section], None]]


def _section_tasks(files: list[InputFile]) -> list[Task]:
    """Every file's section task, in the document's order."""
    tasks: list[Task] = []
    used: set[Path] = set()
    for f in (f for f in files if f.kind == "params"):
        read = _params_inputs(f)           # read once: for ``used`` and for the section
        used |= {p.resolve() for p in read[1]}
        tasks.append(("params", f"Identification: {f.path.name}",
                      lambda sec, f=f, read=read: _params_section(sec, f, read)))
    builders = {"design": ("Controller design", lambda sec, f: _design_section(sec, f, files)),
                "run": ("Hybrid simulation", lambda sec, f: _run_section(sec, f, files)),
                "structure": ("Structure", _structure_section),
                "benchmark": ("Benchmark", _benchmark)}
    for f in (f for f in files if f.kind in builders):
        name, build = builders[f.kind]
        tasks.append((f.kind, f"{name}: {f.path.name}", lambda sec, f=f, b=build: b(sec, f)))
    for f in files:
        if f.kind in ("data", "session") and f.path.resolve() not in used:
            tasks.append((f.kind, f"Data: {f.path.name}",
                          lambda sec, f=f: _data_section(sec, f)))
    return tasks


def _built(tasks, jobs: int | None, progress) -> list[Section]:
    """The sections of ``tasks``: here, one after the other, with one process; else each
    in a forked process with its figures drawn, ``jobs + 1`` at most at a time."""
    from hid.reports.prerender import _check_jobs
    from hid.reports.section_worker import InBackground, draw_all

    say = progress or (lambda done, total: None)
    n = _check_jobs(jobs)
    if n <= 1 or len(tasks) == 0:
        return [_section(title, build) for _, title, build in tasks]
    _import_for(tasks)
    running: list = []
    out: list[Section] = []
    try:
        for _, title, build in tasks:
            if len(running) > n:
                out.append(running.pop(0).result())
                say(len(out), len(tasks))
            running.append(InBackground(lambda t=title, b=build: draw_all(_section(t, b))))
        while running:
            out.append(running.pop(0).result())
            say(len(out), len(tasks))
    finally:
        for job in running:
            job.close()
    return out


#: the modules the sections of a file kind import: imported here once before the
#: sections fork, not in every fork (hid.identification alone is 1 s of CPU)
SECTION_MODULES = {"params": ("hid.reports.fit_section", "hid.identification.inputs"),
                   "design": ("hid.design.design", "hid.reports.design_section"),
                   "run": ("hid.reports.sim_section",),
                   "data": ("hid.reports.data_section", "hid.reports.fig_frf"),
                   "session": ("hid.reports.data_section", "hid.reports.fig_frf")}


def _import_for(tasks) -> None:
    import importlib

    import hid.reports.plots  # noqa: F401  (matplotlib)

    for kind, _, _ in tasks:
        for name in SECTION_MODULES.get(kind, ()):
            importlib.import_module(name)


def _section(title: str, build: Callable[[Section], None]) -> Section:
    sec = Section(str(title))
    build(sec)
    return sec


def _benchmark(sec: Section, f: InputFile) -> None:
    from hid.reports.benchmark_section import add_benchmark_file

    add_benchmark_file(sec, f.path)


def _data_section(sec: Section, f: InputFile) -> None:
    from hid.reports.data_section import add_data

    session = read_data(f.path, f.mapping)
    add_data(sec, session.recordings, session.frfs)
    if session.frfs:
        from hid.reports.fig_frf import figure_names, frf_figure, frf_title

        for frf, name in zip(session.frfs, figure_names(session.frfs), strict=True):
            sec.figure(frf_figure(frf), frf_title(frf), name)


def _params_inputs(f: InputFile):
    """(the parameter set, the data files of its provenance found, warnings)."""
    from hid.io.paramfile import read_params

    ps = read_params(f.path)
    paths, warnings = check_inputs(ps.provenance, f.path)
    return ps, paths, warnings


def _params_section(sec: Section, f: InputFile, read=None) -> set[Path]:
    """Parameters with the data they came from (through the provenance); ``read``: the
    file's :func:`_params_inputs`, if read already."""
    from hid.reports.fit_section import add_fit

    ps, paths, warnings = read or _params_inputs(f)
    for w in warnings:
        sec.para(w, "warning")
    if not paths and not warnings:
        sec.para("the parameter file lists no input data in its provenance, so only the "
                 "parameters are shown", "note")
    recs: list = []
    for p in paths:
        recs += read_data(p).recordings
    opts = ps.provenance.get("options", {}) or {}
    frfs, decays, problems = prepare_fit_data(paths, opts.get("band"), opts.get("mapping"),
                                              opts.get("added_mass"))
    problems += [str(p) for p in ps.diagnostics.get("problems", []) if str(p) not in problems]
    add_fit(sec, ps, frfs, decays, recs, problems, f.path.name, what="the file's")
    return {p.resolve() for p in paths}


def prepare_fit_data(paths: list[Path], band=None, mapping=None,
                     added_mass: dict | None = None) -> tuple[list, list, list[str]]:
    """FRFs and decays from the data files exactly as the fit read them (no fitting):
    the fit's decay band, MATLAB variable mapping and added masses come from its
    provenance (each impedance curve is drawn with its own added mass). A mass named
    for a file that is no longer there is left out."""
    if not paths:
        return [], [], []
    from hid.identification.inputs import gather

    g = gather(list(paths), _present(added_mass, paths),
               decay_band=tuple(band) if band else None, mapping=mapping)
    return list(g.fit_frfs), list(g.decays.decays), list(g.problems)


def _present(added_mass: dict | None, paths: list[Path]) -> dict:
    """The added masses whose file is among ``paths`` (or that name no file at all: a
    recording or FRF inside one)."""
    names = {x for p in paths for x in (str(p), p.name, p.stem)}
    return {k: v for k, v in (added_mass or {}).items()
            if k in names or Path(k).name in names or not Path(k).suffix}


def _design_section(sec: Section, f: InputFile, files: list[InputFile]) -> None:
    """Re-run the design from a design file's recorded inputs and options, then report it."""
    from hid.design.design import design
    from hid.io.designfile import read_design
    from hid.io.fileio import sha256_file
    from hid.reports.design_section import add_design
    from hid.reports.inputs import locate

    path, params_paths = f.path, [x.path for x in files if x.kind == "params"]
    df = read_design(path)
    name = str(df.inputs.get("params", ""))
    params = locate(name, path) if name else None
    if params is None and params_paths:
        params = params_paths[0]
    if params is None:
        sec.para(f"the parameter file {name or '(none recorded)'} of this design was not "
                 "found; pass it as an input too", "skipped")
        return
    want = df.inputs.get("params_sha256")
    if want and sha256_file(params) != want:
        sec.para(f"{params} is not the parameter file this design was made for (sha256 "
                 "differs); the curves below are for the file as it is now", "warning")
    structure = df.inputs.get("structure")
    st_path = locate(str(structure), path) if structure else None
    opts = {k: v for k, v in df.options.items() if k in (
        "stiffness", "scheme", "kp", "kp_fraction", "dt", "delay", "stiffness_error",
        "specimen_mass", "specimen_damping", "stiffness_estimate")}
    if df.options.get("stiffness_from_structure") and st_path is not None:
        opts["stiffness"] = None     # the structure's marked spring, as when designed
    if "stiffness_range" in df.options:
        opts["stiffness_range"] = tuple(df.options["stiffness_range"])
    add_design(sec, design(params, structure=st_path, **opts), str(path),
               measured_closed_loop=_measured_closed_loops(files))


def _measured_closed_loops(files: list[InputFile]) -> list:
    """The FRFs of displacement over commanded displacement among the data files."""
    from hid.reports.fig_closed_loop import is_closed_loop

    out: list = []
    for f in files:
        if f.kind == "data":
            try:
                out += [frf for frf in read_data(f.path, f.mapping).frfs
                        if is_closed_loop(frf)]
            except DataFormatError:
                continue        # reported in the file's own data section
    return out


def _run_section(sec: Section, f: InputFile, files: list[InputFile]) -> None:
    from hid.reports.sim_section import add_run_file

    add_run_file(sec, f.path)


def _structure_section(sec: Section, f: InputFile) -> None:
    from hid.io.structfile import read_structure
    from hid.reports.format import fmt

    st = read_structure(f.path)
    sec.table(["DOF", "mass [kg]", "eigenfrequency [Hz]"],
              [[str(i + 1), fmt(st.M[i, i]), fmt(w)]
               for i, w in enumerate(st.eigenfrequencies_hz())], align="rrr")
    if st.physical is not None:
        sec.para(f"spring {st.physical + 1} ({fmt(st.physical_stiffness)} N/m) is the "
                 "physical specimen")
