"""hid simulate --reference (tracking mode) and the hardware limits, from the command line
and from the parameter file's [limits] table."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.io.mcap import read_session
from hid.io.paramfile import read_params, write_params
from hid.models.params import thesis_parameters

runner = CliRunner()
SQUARE = "square:a=0.001,f=0.25,T=4"


@pytest.fixture()
def files(tmp_path):
    """A no-delay thesis parameter file and a Kp = 1000, no-feedforward design for it."""
    ps = thesis_parameters()
    for name in [n for n in ps.parameters if n.startswith("tau_")]:
        del ps.parameters[name]
    p = tmp_path / "params.toml"
    write_params(ps, p)
    d = tmp_path / "design.toml"
    r = runner.invoke(app, ["design", str(p), "--stiffness", "1e4", "--scheme", "none",
                            "--kp", "1000", "-o", str(d)])
    assert r.exit_code == 0, r.stderr
    return p, d


def test_tracking_json_and_run_file(files, tmp_path):
    p, d = files
    out = tmp_path / "run.mcap"
    r = runner.invoke(app, ["simulate", str(p), "--design", str(d), "--reference", SQUARE,
                            "-o", str(out), "--json"])
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["mode"] == "tracking" and s["stable"]
    assert set(s["tracking"]) >= {"overshoot_pct", "steady_state_ratio", "rise_time_s",
                                  "settling_time_s", "delay_s", "nrms_error_pct"}
    assert s["tracking"]["steady_state_ratio"] == pytest.approx(0.4185, rel=0.01)
    assert s["limits_exceeded"] == [] and "LIMIT" not in r.stderr
    sess = read_session(out)
    assert [rec.name for rec in sess.recordings] == ["tracking"]
    assert sess.metadata["hid.simulation"]["mode"] == "tracking"


def test_stroke_limit_on_the_command_line_says_limit(files, tmp_path):
    p, d = files
    args = ["simulate", str(p), "--design", str(d), "--reference", SQUARE, "--force"]
    r = runner.invoke(app, [*args, "-o", str(tmp_path / "a.mcap"), "--set", "limits.stroke=3e-4"])
    assert r.exit_code == 0, r.stderr
    assert "LIMIT" in r.stderr and "stroke" in r.stderr
    meta = read_session(tmp_path / "a.mcap").metadata["hid.simulation"]
    assert [e["quantity"] for e in meta["limits_exceeded"]] == ["stroke"]
    r = runner.invoke(app, [*args, "-o", str(tmp_path / "b.mcap"), "--set", "limits.stroke=0.01"])
    assert r.exit_code == 0 and "LIMIT" not in r.stderr


def test_parameter_file_limits_are_read_and_the_command_line_wins(files, tmp_path):
    p, d = files
    text = p.read_text() + "\n[limits]\ncurrent = 0.05\nstroke = 0.02\n"
    p.write_text(text)
    assert read_params(p).limits == {"current": 0.05, "stroke": 0.02}
    r = runner.invoke(app, ["design", str(p), "--stiffness", "1e4", "--scheme", "none",
                            "--kp", "1000", "-o", str(d), "--force"])
    assert r.exit_code == 0, r.stderr
    args = ["simulate", str(p), "--design", str(d), "--reference", SQUARE, "--json", "--force",
            "-o", str(tmp_path / "c.mcap")]
    r = runner.invoke(app, args)
    s = json.loads(r.stdout)
    assert [e["quantity"] for e in s["limits_exceeded"]] == ["current"]
    assert "LIMIT" in r.stderr
    assert np.max(np.abs(read_session(tmp_path / "c.mcap").recordings[0].channel("current").data)) \
        <= 0.05 * 1.02
    r = runner.invoke(app, [*args, "--set", "limits.current=5"])
    assert json.loads(r.stdout)["limits_exceeded"] == []


def test_bad_limits_are_one_line_errors(files, tmp_path):
    p, d = files
    r = runner.invoke(app, ["simulate", str(p), "--design", str(d), "--reference", SQUARE,
                            "-o", str(tmp_path / "x.mcap"), "--set", "limits.current=-1"])
    assert r.exit_code == 2 and "--set limits.current" in r.stderr
    assert "Traceback" not in r.stderr
    p.write_text(p.read_text() + "\n[limits]\namps = 3\n")
    r = runner.invoke(app, ["simulate", str(p), "--reference", SQUARE,
                            "-o", str(tmp_path / "y.mcap")])
    assert r.exit_code == 2 and "amps" in r.stderr and "current" in r.stderr


def test_a_reference_file_in_the_labs_own_columns_follows_the_advice(files, tmp_path):
    """A reference CSV whose displacement column is 'V1' (no role, no unit): the error
    names the column and a --set that hid simulate accepts; following it runs the test
    on the file's numbers (mm), the same as the header naming them."""
    p, d = files
    t = np.arange(0, 4, 1e-3)
    r_mm = np.where((t % 4) < 2, 1.0, 0.0)
    raw = tmp_path / "ref_raw.csv"
    rows = "".join(f"{a:.4f},{b:.6f}\n" for a, b in zip(t, r_mm, strict=True))
    raw.write_text("time [s],V1\n" + rows)
    named = tmp_path / "ref_named.csv"
    named.write_text("time [s],displacement [mm]\n" + rows)
    base = ["simulate", str(p), "--design", str(d), "--json", "--force"]
    bad = runner.invoke(app, [*base, "-o", str(tmp_path / "bad.mcap"), "--reference",
                              str(raw)])
    assert bad.exit_code != 0 and "Traceback" not in bad.stderr
    line = bad.stderr.strip().splitlines()[-1]
    assert "V1" in line and "--set excitation.map=V1=" in line, line
    advice = line[line.index("--set excitation.map="):].split()[1]
    fixed = advice.rstrip(".;,").replace("ROLE:UNIT", "displacement:mm")
    fixed = fixed.replace("stimulus:V", "displacement:mm")
    ok = runner.invoke(app, [*base, "-o", str(tmp_path / "ok.mcap"), "--reference", str(raw),
                             "--set", fixed])
    assert ok.exit_code == 0, ok.stderr
    ref = runner.invoke(app, [*base, "-o", str(tmp_path / "ref.mcap"), "--reference",
                              str(named)])
    assert ref.exit_code == 0, ref.stderr
    a, b = json.loads(ok.stdout)["tracking"], json.loads(ref.stdout)["tracking"]
    assert a["steady_state_ratio"] == pytest.approx(b["steady_state_ratio"], rel=1e-12)
    assert a["overshoot_pct"] == pytest.approx(b["overshoot_pct"], rel=1e-12)
