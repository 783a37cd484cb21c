"""`hid fit` and `hid report` say which current-amplifier model the fit found (issue 23
item 3): the PI loop with its two parameters, or "ideal: not resolved". The data are the
PI-amplifier session of test_amp_in_fit (state space written there), as FRF tables."""

import re
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.io.frf_io import write_frf_csv
from hid.io.paramfile import read_params

sys.path.insert(0, str(Path(__file__).parent))
from test_amp_in_fit import F_IA, F_IC, session  # noqa: E402

runner = CliRunner()


def _files(tmp_path, with_monitor):
    return [write_frf_csv(f, tmp_path / f"{f.name}.csv") for f in session(with_monitor).frfs]


def test_fit_and_report_name_the_pi_loop(tmp_path):
    out = tmp_path / "p.toml"
    res = runner.invoke(app, ["fit", *map(str, _files(tmp_path, True)), "-o", str(out),
                              "--no-fit-delays"])
    text = res.stdout + (res.stderr or "")
    assert res.exit_code == 0, text
    m = re.search(r"current amplifier: PI current loop, f_ic = ([\d.]+) Hz, "
                  r"f_ia = ([\d.]+) Hz \(fitted to is_c in the joint fit", text)
    assert m, text
    assert float(m.group(1)) == pytest.approx(F_IC, rel=0.01)
    assert float(m.group(2)) == pytest.approx(F_IA, rel=0.05)
    ps = read_params(out)
    assert ps.parameters["f_ia"].unit == "Hz" and ps.parameters["f_ic"].unit == "Hz"
    assert ps["f_ia"] == pytest.approx(float(m.group(2)), rel=1e-3)
    from hid.reports.report import report

    html = report([out], tmp_path / "r.html").read_text()
    assert "PI current loop, f_ic = " in html


def test_fit_without_a_finite_amplifier_says_not_resolved(tmp_path):
    """A flat monitor (an ideal amplifier's G_c) beside the PI session's displacement and
    impedance tables: the verdict is the monitor's."""
    import numpy as np

    from hid.data.recording import FRF

    f = np.geomspace(0.3, 300.0, 150)
    rng = np.random.default_rng(3)
    h = np.full(len(f), 4.25, complex)
    sd = 0.005 * np.abs(h)
    mon = FRF(f, h + sd * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f)))
              / np.sqrt(2), "stimulus", "current", "current", variance=sd ** 2, name="is_c")
    files = _files(tmp_path, False) + [write_frf_csv(mon, tmp_path / "m.csv")]
    out = tmp_path / "p.toml"
    res = runner.invoke(app, ["fit", *map(str, files), "-o", str(out), "--no-fit-delays"])
    text = res.stdout + (res.stderr or "")
    assert res.exit_code == 0, text
    assert "current amplifier: ideal: not resolved by is_c (f_ic > " in text
    assert "f_ic" not in read_params(out)
