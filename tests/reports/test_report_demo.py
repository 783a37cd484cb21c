"""`hid demo` end to end: every step runs, one combined report, outputs reusable by
`hid report`, refuses to overwrite; the report looked at in Chromium and as PDF pages.

The demo's runtime (< 60 s target) is measured by benchmarks/demo_runtime.py, not here.
"""

import re

import pytest
import visual  # test helper beside this file: headless Chromium and pdftoppm
from report_fixtures import check_region
from typer.testing import CliRunner

from hid.cli.main import app
from hid.errors import OutputExistsError
from hid.pipeline import FILES, demo
from hid.reports.report import build_document

SECTIONS = ["Overview", "Identification of the actuator",
            "Controller design for the bundled specimen", "Hybrid simulation: El Centro 1940"]
#: 3 decays + 10 fitted FRFs + correlation + 6 design + 4 simulation figures
MIN_FIGURES = 20
#: a PDF page with at least a heading and a few lines of text
PDF_PAGE_INK = 0.003
MAX_SHOT = 12000  # keeps the screenshot quick; figures below are checked by load state
#: MCAP stores float64 samples and the summary exactly: only round-off may differ
ROUND_TRIP = 1e-12
#: the same metric recomputed from the stored arrays (sums in another order)
RECOMPUTED = 1e-9


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "hid-demo"
    steps = []
    res = demo(out, progress=lambda f, text="": steps.append((f, text)))
    return res, steps


def test_demo_runs_every_step_and_writes_one_report(demo_run):
    res, steps = demo_run
    assert res.skipped == {}
    for key, name in FILES.items():
        assert (res.out_dir / name).is_file(), key
    fracs = [f for f, _ in steps]
    assert fracs == sorted(fracs) and fracs[0] == 0.0 and fracs[-1] == 1.0
    text = res.html.read_text(encoding="utf-8")
    titles = [re.sub(r"^\d+\. ", "", t) for t in re.findall(r"<h2>(.*?)</h2>", text)]
    assert titles == SECTIONS
    assert text.count("<img ") >= MIN_FIGURES
    assert 'class="skipped"' not in text
    # the recordings' LVDT is in inches: gains are also shown in controller V/in (eq 6.15)
    assert "Kp_max [V/in]" in text and "N/in" in text
    assert res.pdf.read_bytes().startswith(b"%PDF")
    summ = res.summary()
    assert summ["simulate"]["stable"] is True
    assert set(summ["timings_s"]) == {"ingest", "fit", "design", "simulate", "report"}


def test_demo_outputs_feed_hid_report(demo_run):
    res, _ = demo_run
    doc = build_document([res.files["params"], res.files["design"], res.files["run"]])
    kinds = [s.title.split(":")[0] for s in doc.sections]
    assert kinds == ["Identification", "Controller design", "Hybrid simulation"]
    names = {f.name for f in doc.figures}
    assert {"gain-limits", "robust", "closed-loop", "deformation", "sim-tracking",
            "sim-loop", "sim-frf", "correlation"} <= names
    doc.close()


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="no fork")
def test_hid_report_built_in_forked_sections_is_the_one_built_here(demo_run):
    """Each file's section built and drawn in its own forked process (jobs=2): the same
    sections, blocks and PNG bytes, in the same order, as one process builds and draws."""
    from hid.reports.document import FigureBlock
    from hid.reports.png import block_png
    from hid.reports.section_worker import DrawnFigure

    res, _ = demo_run
    files = [res.files["params"], res.files["design"], res.files["run"]]
    here = build_document(files, jobs=1)
    for block in here.figures:
        block_png(block)
    there = build_document(files, jobs=2)

    def blocks(doc):
        return [[(b.caption, b.name, b.png, tuple(b.figure.get_size_inches()))
                 if isinstance(b, FigureBlock) else b for b in sec.blocks]
                for sec in doc.sections]

    assert [s.title for s in there.sections] == [s.title for s in here.sections]
    assert all(isinstance(b.figure, DrawnFigure) for b in there.figures)
    assert len(there.figures) == len(here.figures) >= MIN_FIGURES
    assert blocks(there) == blocks(here)
    here.close()


def test_demo_refuses_to_overwrite(demo_run):
    res, _ = demo_run
    before = res.html.stat().st_mtime_ns
    with pytest.raises(OutputExistsError, match="force=True"):
        demo(res.out_dir)
    r = CliRunner().invoke(app, ["demo", "-o", str(res.out_dir)])
    assert r.exit_code == 2 and "--force" in r.output and "Traceback" not in r.output
    assert res.html.stat().st_mtime_ns == before


@pytest.mark.skipif(visual.chromium_binary() is None,
                    reason="chromium is not installed: apt-get install chromium (CI installs it)")
def test_demo_report_in_chromium(demo_run, tmp_path):
    res, _ = demo_run
    probe = visual.probe_html(res.html)
    assert len(probe.images) >= MIN_FIGURES
    assert all(im["ok"] and im["w"] > 0 for im in probe.images), "a figure did not load"
    shot = visual.screenshot_html(res.html, tmp_path / "demo.png",
                                  height=min(probe.height, MAX_SHOT))
    px = visual.read_png(shot)
    inside = [im for im in probe.images if im["y"] + im["height"] <= px.shape[0]]
    assert len(inside) >= 10
    for i, im in enumerate(inside):
        check_region(px, im["x"], im["y"], im["width"], im["height"], f"demo figure {i + 1}")


@pytest.mark.skipif(visual.pdftoppm_binary() is None,
                    reason="pdftoppm is not installed: apt-get install poppler-utils")
def test_demo_pdf_pages(demo_run, tmp_path):
    res, _ = demo_run
    pages = visual.pdf_to_pngs(res.pdf, tmp_path, dpi=30)
    assert len(pages) >= 8
    coloured = 0
    for p in pages:
        px = visual.read_png(p)
        assert visual.ink_fraction(px) > PDF_PAGE_INK, f"{p.name} is blank"
        coloured += visual.distinct_colours(px) > 64
    assert coloured >= len(pages) // 2  # the figure pages carry colour plots


def test_run_file_reads_back_as_the_simulated_run(demo_run):
    """The arrays the simulation section plots from run.mcap are the ones the metrics used."""
    from hid.io.mcap import read_session
    from hid.reports.sim_section import from_session
    from hid.simulation.metrics import tracking

    res, _ = demo_run
    run = from_session(read_session(res.files["run"]))
    want = res.summaries["simulate"]["tracking"]
    assert run.summary["tracking"] == pytest.approx(want, rel=ROUND_TRIP)
    assert tracking(run.r, run.x, run.h) == pytest.approx(want, rel=RECOMPUTED)
    assert run.energy is not None and run.energy[-1] == pytest.approx(
        res.summaries["simulate"]["energy_error"], rel=ROUND_TRIP, abs=ROUND_TRIP)
    assert run.u.shape[1] == len(res.summaries["simulate"]["peak_displacement"])


def test_missing_or_broken_steps_are_visible_notes(tmp_path):
    """A step that did not run, or a section that fails to draw, is a visible note."""
    from hid.pipeline import DemoResult
    from hid.reports.demo_report import demo_document
    from hid.reports.html import render_html

    res = DemoResult(tmp_path, {k: tmp_path / n for k, n in FILES.items()},
                     skipped={"fit": "hid fit is not available in this build",
                              "simulate": "not run because the design step did not complete"})
    doc, failed = demo_document(
        {"ingest": None, "fit": None, "design": object(), "simulate": None},
        out_dir=res.out_dir, files=res.files, commands=res.commands, timings=res.timings,
        summaries=res.summaries, skipped=res.skipped)
    text = render_html(doc)
    assert text.count('class="skipped"') >= 4  # overview list + three sections
    assert "hid fit is not available in this build" in text
    assert "could not be drawn (AttributeError" in text
    assert list(failed) == ["report design"] and "AttributeError" in failed["report design"]


def test_the_equivalent_design_command_gives_the_demos_design(demo_run, tmp_path):
    """The overview's 'equivalent command' for the design step, run as printed (with the
    bundled structure file), gives the same gain and recommendation as the demo."""
    import json
    import shlex

    from hid.datasets import example_structure_path

    res, _ = demo_run
    args = shlex.split(res.commands["design"])[1:]
    args = [str(example_structure_path()) if a == example_structure_path().name else
            str(res.out_dir / a) if a.endswith(".toml") and a != "design.toml" else a
            for a in args]
    args[args.index("-o") + 1] = str(tmp_path / "d.toml")
    r = CliRunner().invoke(app, [*args, "--json"])
    assert r.exit_code == 0, r.output
    mine = json.loads(r.stdout)
    assert mine["kp"] == res.summaries["design"]["kp"]
    assert mine["recommendation"] == res.summaries["design"]["recommendation"]
