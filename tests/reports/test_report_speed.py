"""Figures drawn once, in forked processes where the cores allow, with progress; long time
series decimated to min/max per bucket so no peak is lost.

The parallel drawing must give the very PNG bytes one process gives, stop its workers on
an interrupt, and honour ``jobs`` / ``HID_JOBS``. (Its speed is measured by
benchmarks/bench_demo.py, not here.)
"""

import multiprocessing as mp

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.errors import HidError
from hid.reports.document import Document
from hid.reports.plots import decimate, new_figure
from hid.reports.prerender import JOBS_ENV, default_jobs, render_figures

#: figures of the hand-made document (more than the workers, so each draws several)
N_FIGURES = 5


def _doc(n=N_FIGURES):
    doc = Document("t")
    sec = doc.section("s")
    x = np.linspace(0, 1, 500)
    for k in range(n):
        fig = new_figure(2.0)
        ax = fig.subplots()
        ax.plot(x, np.sin(2 * np.pi * (k + 1) * x))
        ax.set_title(f"figure {k}")
        sec.figure(fig, f"caption {k}", f"f{k}")
    return doc


def test_forked_workers_draw_the_same_bytes_as_one_process():
    one, two = _doc(), _doc()
    seen = []
    assert render_figures(one, jobs=1, progress=lambda d, t: seen.append((d, t))) == 1
    assert seen == [(k, N_FIGURES) for k in range(1, N_FIGURES + 1)]
    used = render_figures(two, jobs=2)
    assert used == (2 if "fork" in mp.get_all_start_methods() else 1)
    for a, b in zip(one.figures, two.figures, strict=True):
        assert a.png == b.png and a.png.startswith(b"\x89PNG")
    calls = []
    render_figures(two, jobs=2, progress=lambda d, t: calls.append(d))
    assert calls == []          # drawn once: nothing is drawn again


def test_an_interrupt_stops_the_workers_and_propagates():
    doc = _doc()

    def ctrl_c(done, total):
        raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        render_figures(doc, jobs=2, progress=ctrl_c)
    assert mp.active_children() == []


def test_jobs_from_the_argument_and_the_environment(monkeypatch):
    monkeypatch.setenv(JOBS_ENV, "1")
    assert default_jobs() == 1 and render_figures(_doc(2)) == 1
    monkeypatch.setenv(JOBS_ENV, "many")
    with pytest.raises(HidError, match=f"{JOBS_ENV}='many'.*{JOBS_ENV}=1"):
        default_jobs()
    monkeypatch.delenv(JOBS_ENV)
    assert default_jobs() >= 1
    for bad in (0, 1.5, True):
        with pytest.raises(HidError, match="jobs = "):
            render_figures(_doc(1), jobs=bad)


def test_min_max_decimation_keeps_every_buckets_peaks():
    rng = np.random.default_rng(1)
    n, limit = 100_003, 4000
    y = rng.normal(size=n)
    y[12_345], y[777], y[-1] = 50.0, -40.0, 7.0          # spikes, one at the very end
    z = np.cumsum(rng.normal(size=n))
    idx = decimate(n, limit, [y, z])
    assert len(idx) <= limit + 2 and np.all(np.diff(idx) > 0)
    assert idx[0] == 0 and idx[-1] == n - 1
    kept = set(idx.tolist())
    buckets = limit // 4
    edges = np.linspace(0, n, buckets + 1).astype(int)
    for a, b in zip(edges[:-1], edges[1:], strict=True):   # brute force, bucket by bucket
        for s in (y, z):
            assert a + int(np.argmax(s[a:b])) in kept and a + int(np.argmin(s[a:b])) in kept
    assert decimate(1000, limit, [y[:1000]]) == slice(None, None, 1)   # short: every point


def test_hid_report_prints_progress_lines_when_piped(tmp_path, monkeypatch):
    import hid.cli.common
    from hid.datasets import example_session_path

    # the quiet first seconds off: a fast machine draws the figures inside them
    monkeypatch.setattr(hid.cli.common, "PROGRESS_QUIET_S", 0.0)
    out = tmp_path / "r.html"
    res = CliRunner().invoke(app, ["report", str(example_session_path()), "-o", str(out)])
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("progress: hid report")]
    assert any("drawing the figures" in ln for ln in lines), res.stderr
    assert out.read_text(encoding="utf-8").count("<img ") >= 1


def test_report_progress_in_the_library(tmp_path):
    from hid.datasets import example_session_path
    from hid.reports.report import report

    steps = []
    report([example_session_path()], tmp_path / "r.pdf", jobs=1,
           progress=lambda f, text="": steps.append((f, text)))
    fracs = [f for f, _ in steps]
    assert fracs == sorted(fracs) and fracs[0] == 0.0 and fracs[-1] == 1.0
    assert any(t.startswith("drawing the figures (") for _, t in steps)
