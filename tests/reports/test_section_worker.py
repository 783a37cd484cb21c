"""A demo step's section built and drawn in a forked process is the section built here:
the same blocks, the same PNG bytes, the figure's size kept; a failed worker leaves it to
this process."""

import multiprocessing as mp

import pytest

from hid.reports.document import FigureBlock
from hid.reports.section_worker import DrawnFigure, SectionInBackground, build_and_draw

forks = pytest.mark.skipif("fork" not in mp.get_all_start_methods(), reason="no fork")


@pytest.fixture(scope="module")
def objects():
    from hid.datasets import example_session
    from hid.identification.fit import fit

    class Ingest:                 # what the demo's ingest step hands on
        session = example_session()

    return {"ingest": Ingest(), "fit": fit(Ingest.session, n_starts=1)}


def _blocks(sec):
    out = []
    for b in sec.blocks:
        if isinstance(b, FigureBlock):
            out.append(("figure", b.caption, b.name, b.png, b.figure.get_size_inches()))
        else:
            out.append(b)
    return out


@forks
def test_the_forked_section_is_the_one_built_here(objects):
    from hid.reports.demo_report import step_section
    from hid.reports.plots import block_png

    here, why_here = step_section("fit", objects, {})
    for b in here.figures:
        block_png(b)
    sizes = [tuple(b.figure.get_size_inches()) for b in here.figures]
    there, why = SectionInBackground("fit", objects, {}).result()
    assert why == why_here == {} and there.title == here.title
    assert len(there.figures) == len(here.figures) > 5
    assert all(isinstance(b.figure, DrawnFigure) for b in there.figures)
    assert [tuple(b.figure.get_size_inches()) for b in there.figures] == sizes
    got, want = _blocks(there), _blocks(here)
    assert [g[:4] if isinstance(g, tuple) else g for g in got] == \
        [w[:4] if isinstance(w, tuple) else w for w in want]
    assert mp.active_children() == []          # the worker is gone


@forks
def test_a_failed_worker_leaves_the_section_to_this_process(objects, monkeypatch):
    import hid.reports.section_worker as sw

    def broken(_):
        raise RuntimeError("worker died")

    monkeypatch.setattr(sw, "_run_job", broken)
    sec, why = SectionInBackground("fit", objects, {}).result()
    assert why == {} and sec.figures and all(b.png.startswith(b"\x89PNG") for b in sec.figures)


def test_built_and_drawn_here_figures_keep_their_size(objects):
    sec, _ = build_and_draw("fit", objects, {})
    block = sec.figures[0]
    w, h = block.figure.get_size_inches()
    assert w > 1 and h > 1 and block.figure.axes == [] and block.png.startswith(b"\x89PNG")
