"""The report's tracking figure, LIMIT lines and the design's closed-loop FRF (issue 23)."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.data.recording import FRF
from hid.io.frf_io import write_frf_csv
from hid.io.paramfile import write_params
from hid.models.params import thesis_parameters
from hid.reports.report import build_document
from hid.simulation.simulate import simulate

runner = CliRunner()
DESIGN = {"kp": 1000.0, "scheme": "none", "stiffness": 1e4}


def _lines(fig, title):
    ax = next(a for a in fig.axes if a.get_title().startswith(title))
    return ax.get_lines()


def test_tracking_result_figures_and_limit_line():
    ps = thesis_parameters()
    base = simulate(ps, design=DESIGN, reference="square:a=0.001,f=0.25,T=4")
    res = simulate(ps, design=DESIGN, reference="square:a=0.001,f=0.25,T=4",
                   limits={"stroke": 4e-4}, measured=(base.t, base.histories.x))
    figs = res.figures()
    assert list(figs) == ["tracking", "tracking-amplifier"]
    lines = _lines(figs["tracking"], "Tracking test")
    assert [ln.get_label() for ln in lines] == ["command r", "predicted x", "measured x"]
    np.testing.assert_allclose(lines[1].get_ydata(), res.histories.x[:len(lines[1].get_ydata())]
                               * 1e3)
    doc = build_document([res])
    paras = [b.text for s in doc.sections for b in s.blocks if hasattr(b, "text")]
    assert any(p.startswith("LIMIT") and "stroke" in p for p in paras)
    doc.close()


def test_report_of_design_chirp_run_and_measured_closed_loop(tmp_path):
    p, d = tmp_path / "params.toml", tmp_path / "design.toml"
    write_params(thesis_parameters(), p)
    r = runner.invoke(app, ["design", str(p), "--stiffness", "1e4", "--scheme", "none",
                            "--kp", "1000", "-o", str(d)])
    assert r.exit_code == 0, r.stderr
    run = tmp_path / "chirp.mcap"
    r = runner.invoke(app, ["simulate", str(p), "--design", str(d), "--reference",
                            "chirp:a=0.0005,f=1-50,T=20", "-o", str(run)])
    assert r.exit_code == 0, r.stderr
    emp = simulate(p, design=d, reference="chirp:a=0.0005,f=1-50,T=20").frfs[0]
    meas = tmp_path / "closed_loop.csv"
    write_frf_csv(FRF(emp.freq_hz, emp.response, "displacement", "displacement",
                      name="lab"), meas)
    doc = build_document([p, d, run, meas])
    figs = {f.name: f.figure for f in doc.figures}
    assert {"closed-loop-frf", "tracking", "tracking-frf"} <= set(figs)
    from hid.design.design import design

    want = design(p, stiffness=1e4, scheme="none", kp=1000.0).summary()["closed_loop_frf"]
    design_line, measured_line = _lines(figs["closed-loop-frf"], "Closed loop x/r")[:2]
    np.testing.assert_allclose(design_line.get_ydata(), want["magnitude"], rtol=1e-12)
    np.testing.assert_allclose(measured_line.get_ydata(), np.abs(emp.response), rtol=1e-12)
    # the simulated chirp run and the design's loop agree where the chirp has energy
    f = np.asarray(want["frequency_hz"])
    np.testing.assert_allclose(np.abs(emp.response),
                               np.interp(emp.freq_hz, f, want["magnitude"]), rtol=0.1)
    doc.close()
    out = tmp_path / "r.html"
    r = runner.invoke(app, ["report", str(d), str(run), str(meas), "-o", str(out)])
    assert r.exit_code == 0, r.stderr
    assert out.stat().st_size > 10_000


@pytest.mark.parametrize("spec", ["square:a=0.001,f=0.25,T=4"])
def test_run_file_round_trip_keeps_the_summary(tmp_path, spec):
    res = simulate(thesis_parameters(), design=DESIGN, reference=spec, limits={"current": 0.1})
    out = res.write(tmp_path / "run.mcap")
    doc = build_document([out])
    paras = [b.text for s in doc.sections for b in s.blocks if hasattr(b, "text")]
    assert any(p.startswith("LIMIT") and "current" in p for p in paras)
    assert {f.name for f in doc.figures} == {"tracking", "tracking-amplifier"}
    doc.close()
