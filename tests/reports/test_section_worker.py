"""A demo step's section built and drawn in a forked process is the section built here:
the same blocks, the same PNG bytes, the figure's size kept; a failed worker leaves it to
this process."""

import multiprocessing as mp
import os

import pytest

from hid.reports.demo_report import SectionInBackground, build_and_draw
from hid.reports.document import FigureBlock
from hid.reports.section_worker import DrawnFigure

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
    from hid.reports.png import block_png

    here, why_here = step_section("fit", objects, {})
    for b in here.figures:
        block_png(b)
    sizes = [tuple(b.figure.get_size_inches()) for b in here.figures]
    job = SectionInBackground("fit", objects, {})
    pid = job.job.pid
    there, why = job.result()
    assert why == why_here == {} and there.title == here.title
    assert len(there.figures) == len(here.figures) > 5
    assert all(isinstance(b.figure, DrawnFigure) for b in there.figures)
    assert [tuple(b.figure.get_size_inches()) for b in there.figures] == sizes
    got, want = _blocks(there), _blocks(here)
    assert [g[:4] if isinstance(g, tuple) else g for g in got] == \
        [w[:4] if isinstance(w, tuple) else w for w in want]
    with pytest.raises(ChildProcessError):     # the worker is gone (reaped)
        os.waitpid(pid, os.WNOHANG)


@forks
def test_a_failed_worker_leaves_the_section_to_this_process(objects, monkeypatch):
    import hid.reports.demo_report as sw

    here, real = os.getpid(), sw.build_and_draw

    def broken(*args):
        if os.getpid() != here:
            raise RuntimeError("worker died")
        return real(*args)

    monkeypatch.setattr(sw, "build_and_draw", broken)
    sec, why = SectionInBackground("fit", objects, {}).result()
    assert why == {} and sec.figures and all(b.png.startswith(b"\x89PNG") for b in sec.figures)


def test_built_and_drawn_here_figures_keep_their_size(objects):
    sec, _ = build_and_draw("fit", objects, {})
    block = sec.figures[0]
    w, h = block.figure.get_size_inches()
    assert w > 1 and h > 1 and block.figure.axes == [] and block.png.startswith(b"\x89PNG")


@forks
def test_a_section_of_many_figures_is_shared_out_and_keeps_its_order(objects, monkeypatch):
    import hid.reports.section_worker as sw
    from hid.reports.demo_report import step_section
    from hid.reports.png import png_bytes

    sec, _ = step_section("fit", objects, {})
    want = [png_bytes(b.figure) for b in sec.figures]
    assert len(want) >= sw.SPLIT_AT                     # the split is exercised
    sec, _ = step_section("fit", objects, {})
    drawn_by = []
    real = sw._pngs

    def counted(blocks):
        drawn_by.append((os.getpid(), len(blocks)))
        return real(blocks)

    monkeypatch.setattr(sw, "_pngs", counted)
    sw.draw_all(sec)
    assert [b.png for b in sec.figures] == want         # each PNG at its own figure
    here = [n for pid, n in drawn_by if pid == os.getpid()]
    assert sum(here) == (len(want) + 1) // 2            # every second one drawn elsewhere


@forks
def test_an_error_of_hids_in_the_worker_is_raised_here_without_building_again():
    from hid.errors import DataFormatError
    from hid.reports.section_worker import InBackground

    calls = []

    def build():
        calls.append(os.getpid())
        raise DataFormatError("x.csv: line 3: not a number")

    job = InBackground(build)
    with pytest.raises(DataFormatError, match="x.csv: line 3"):
        job.result()
    assert calls == []          # the parent's list: the build ran in the fork only
