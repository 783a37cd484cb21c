"""hid simulate --transfer-system --perturb: the benchmark's perturbed plants through the
general transfer-system path give the benchmark's own perturbed runs."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.simulation import vrths as V

runner = CliRunner()
TS = str(V.DATA / "transfer_servohydraulic.toml")
STRUCT = str(V.DATA / "structure_case1.toml")
#: the two paths build the same loop from the same numbers (as the nominal test's 1e-9)
BENCH_RTOL = 1e-9


def test_perturbed_simulate_runs_equal_the_benchmark_perturbed_runs(tmp_path):
    sim = runner.invoke(app, ["simulate", "--set", f"transfer.system={TS}", "--set",
                              f"transfer.controller={V.SAMPLE_CONTROLLER}", "--set",
                              f"structure.file={STRUCT}", "--scale", "0.4", "--set",
                              "transfer.pad=5", "--seed", "1", "--set", "transfer.perturb=2", "-o",
                              str(tmp_path / "r.mcap"), "--json"])
    assert sim.exit_code == 0, sim.output
    p = json.loads(sim.stdout)["perturbed"]
    assert p["n"] == p["n_stable"] == 2
    bench = V.run_benchmark(1, perturb=2, seed=1)
    runs = bench.cases[0]["perturbed"]["runs"]
    for mine, theirs in zip(p["runs"], runs, strict=True):
        for k in ("a3", "b1", "b2", "ke"):
            assert mine["plant"][k] == pytest.approx(theirs["plant"][k], rel=1e-12)
        for k, v in theirs["J"].items():
            assert mine["J"][k] == pytest.approx(v, rel=BENCH_RTOL), k


def test_perturb_needs_a_servohydraulic_file(tmp_path):
    ts = tmp_path / "tf.toml"
    ts.write_text('schema = "hid.transfer/1"\nkind = "tf"\nnum = [1e9]\n'
                  'den = [1.0, 3100.0, 3.14e6, 1.04e9]\n[specimen]\nme = 29.13\nce = 114.2\n'
                  'ke = 1.19e6\n')
    res = runner.invoke(app, ["simulate", "--set", f"transfer.system={ts}", "--set",
                              f"transfer.controller={V.SAMPLE_CONTROLLER}", "--set",
                              f"structure.file={STRUCT}", "--duration", "1",
                              "--set", "transfer.perturb=2", "-o", str(tmp_path / "r.mcap")])
    assert res.exit_code == 2 and "servohydraulic" in res.output
    assert "Traceback" not in res.output
