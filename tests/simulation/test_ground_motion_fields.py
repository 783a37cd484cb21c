"""Issue 21 item 1: a ground motion read with the plan's unit, sample rate and column
(excitation.ground_motion_unit / _fs / _column; hid simulate --set KEY=VALUE).

The truth is arithmetic written here: a two-column file of numbers read in g is those
numbers times g = 9.80665 m/s^2 (the standard gravity, exact by definition); a file of one
column at fs Hz has the step 1/fs. The error without a unit is one line, and the command
it suggests runs."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

import hid
from hid.cli.main import app
from hid.errors import HidError
from hid.io.paramfile import write_params
from hid.models.params import thesis_parameters
from hid.simulation.excitation import ground_motion
from hid.simulation.testplan import TestPlan

runner = CliRunner()
G = 9.80665           # m/s^2 per g, standard gravity (exact)
DT = 0.01
VALUES = np.round(0.3 * np.sin(2 * np.pi * 1.5 * np.arange(200) * DT), 6)


@pytest.fixture()
def record(tmp_path):
    """time, acceleration: no header, so no unit."""
    p = tmp_path / "quake.csv"
    p.write_text("".join(f"{k * DT:.2f},{a:.6f}\n" for k, a in enumerate(VALUES)))
    return p


@pytest.fixture()
def params(tmp_path):
    p = tmp_path / "params.toml"
    write_params(thesis_parameters(), p)
    return p


def test_the_plan_reads_a_record_in_g(record):
    plan = TestPlan({"excitation.ground_motion": str(record),
                     "excitation.ground_motion_unit": "g"})
    gm = plan.simulate_args()["ground_motion"]
    assert gm.dt == pytest.approx(DT, rel=1e-12)
    np.testing.assert_allclose(gm.accel, VALUES * G, rtol=1e-12, atol=0)


def test_a_file_without_time_column_takes_the_fs_field(tmp_path):
    p = tmp_path / "one.csv"
    p.write_text("".join(f"{a:.6f}\n" for a in VALUES))
    plan = TestPlan({"excitation.ground_motion": str(p), "excitation.ground_motion_fs": 250.0,
                     "excitation.ground_motion_unit": "m/s^2"})
    gm = plan.simulate_args()["ground_motion"]
    assert gm.dt == pytest.approx(1 / 250.0, rel=1e-12)
    np.testing.assert_allclose(gm.accel, VALUES, rtol=1e-12, atol=0)
    # and the column field picks the second of two acceleration columns
    q = tmp_path / "two.csv"
    q.write_text("".join(f"{a:.6f},{2 * a:.6f}\n" for a in VALUES))
    plan = plan.set("excitation.ground_motion", str(q)).set(
        "excitation.ground_motion_column", "2")
    np.testing.assert_allclose(plan.simulate_args()["ground_motion"].accel, 2 * VALUES,
                               rtol=1e-12, atol=1e-12)


def test_without_the_unit_the_advice_is_one_line_and_it_works(record, params, tmp_path):
    out = tmp_path / "run.mcap"
    argv = ["simulate", str(params), "--ground-motion", str(record), "--duration", "1",
            "-o", str(out)]
    r = runner.invoke(app, argv)
    assert r.exit_code == 2, r.output
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in r.output, r.output
    assert str(record) in line and "unit" in line
    fix = "--set excitation.ground_motion_unit=g"
    assert fix in line and not out.exists()
    r = runner.invoke(app, argv + fix.split())
    assert r.exit_code == 0, r.output
    run = hid.read(out)
    assert "hid.plan" in run.metadata
    assert run.metadata["hid.plan"]["plan"]["excitation"]["ground_motion_unit"] == "g"
    again = tmp_path / "again.mcap"                  # the recorded plan reruns exactly
    r = runner.invoke(app, ["simulate", str(out), "--replay", "-o", str(again)])
    assert r.exit_code == 0, r.output
    for a, b in zip(run.recordings, hid.read(again).recordings, strict=True):
        for x, y in zip(a.channels, b.channels, strict=True):
            assert np.array_equal(x.data, y.data), f"{a.name}/{x.name}"


def test_from_python_the_advice_names_the_python_argument(record):
    with pytest.raises(HidError) as info:
        ground_motion(str(record))
    msg = str(info.value)
    assert "unit='g'" in msg and "--" not in msg
    gm = ground_motion(str(record), unit="g")      # the advice, followed
    np.testing.assert_allclose(gm.accel, VALUES * G, rtol=1e-12, atol=0)


@pytest.mark.parametrize("key, value, words", [
    ("excitation.ground_motion_fs", "0", "> 0"),
    ("excitation.ground_motion_fs", "fast", "a number"),
])
def test_a_bad_field_names_the_key(params, tmp_path, key, value, words):
    r = runner.invoke(app, ["simulate", str(params), "--set", f"{key}={value}", "-o",
                            str(tmp_path / "r.mcap")])
    assert r.exit_code == 2 and key in r.stderr and words in r.stderr, r.output


def test_the_fields_refuse_a_ground_motion_that_is_not_a_csv_record(params, tmp_path):
    r = runner.invoke(app, ["simulate", str(params), "--set",
                            "excitation.ground_motion_unit=g", "-o", str(tmp_path / "r.mcap")])
    assert r.exit_code == 2, r.output
    assert "excitation.ground_motion_unit" in r.stderr and "--ground-motion" in r.stderr
