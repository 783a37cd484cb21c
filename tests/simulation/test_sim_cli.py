"""hid simulate / hid integrators: outputs, and every bad input as a one-line exit-2 error."""

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.errors import DataFormatError, SchemaError
from hid.io.mcap import read_session
from hid.io.paramfile import write_params
from hid.models.params import ParameterSet, thesis_parameters
from hid.simulation.options import Gains
from hid.simulation.simulate import simulate

runner = CliRunner()


def _bad(result, *words):
    out = result.stdout + (result.stderr or "")
    assert result.exit_code == 2, out
    assert "Traceback" not in out
    lines = [ln for ln in result.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1
    for w in words:
        assert w in lines[0], lines[0]


def test_simulate_el_centro_ff_if_i_modification_json_and_mcap(params, tmp_path):
    out = tmp_path / "run.mcap"
    r = runner.invoke(app, ["simulate", str(params), "--set", "controller.k_i=4900", "--kp",
                            "925", "-o", str(out), "--json", "--csv", str(tmp_path / "csv")])
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["stable"] is True and s["diverged_at"] is None
    assert len(s["peak_displacement"]) == 3
    assert set(s["tracking"]) == {"rms_error", "peak_error", "delay"}
    assert s["energy_error"] < 0                 # K_I above the stiffness takes energy out
    sess = read_session(out)
    hyb = {rec.name: rec for rec in sess.recordings}["hybrid"]
    roles = {c.role for c in hyb.channels}
    assert {"reference", "displacement", "force", "current", "voltage", "response",
            "ground_acceleration"} <= roles
    u1 = next(c for c in hyb.channels if c.name == "u1")
    assert np.max(np.abs(u1.data)) == pytest.approx(s["peak_displacement"][0], rel=1e-12)
    assert (tmp_path / "csv" / "hybrid.csv").exists()
    again = runner.invoke(app, ["simulate", str(params), "-o", str(out)])
    _bad(again, "exists", "--force")


def test_nonuniform_accelerogram_is_exit_2(params, tmp_path):
    acc = tmp_path / "gm.csv"
    acc.write_text("time_s,accel_g\n0.00,0.0\n0.02,0.01\n0.05,0.02\n0.07,0.0\n")
    with pytest.raises(DataFormatError, match="line 4"):
        simulate(params, ground_motion=str(acc))
    r = runner.invoke(app, ["simulate", str(params), "--ground-motion", str(acc), "-o",
                            str(tmp_path / "r.mcap")])
    _bad(r, "gm.csv", "line 4")
    assert not (tmp_path / "r.mcap").exists()


def test_at2_with_missing_samples_is_exit_2(params, tmp_path):
    at2 = tmp_path / "rec.AT2"
    at2.write_text("PEER NGA\nrecord\nACCELERATION TIME SERIES IN UNITS OF G\n"
                   "NPTS=   6, DT=   .0100 SEC\n0.1 0.2 0.3\n0.1 0.0\n")
    r = runner.invoke(app, ["simulate", str(params), "--ground-motion", str(at2), "-o",
                            str(tmp_path / "r.mcap")])
    _bad(r, "rec.AT2", "NPTS")


def test_dt_not_dividing_the_record_step_resamples_with_a_warning(params, tmp_path):
    res = simulate(params, run={"dt": 3e-3, "duration": 2.0}, gains={"k_i": 4900.0, "kp": 925.0})
    assert any("does not divide" in w and "resampled" in w for w in res.warnings)
    r = runner.invoke(app, ["simulate", str(params), "--set", "structure.dt=3e-3",
                            "--duration", "2", "--set", "controller.k_i=4900", "--kp", "925",
                            "-o", str(tmp_path / "r.mcap")])
    assert r.exit_code == 0 and "does not divide" in r.stderr


def test_integrator_unstable_at_omega_warns_before_running(params, tmp_path):
    seen = []
    res = simulate(params, run={"integrator": "cd", "dt": 0.05, "duration": 3.0},
                   actuator={"kind": "ideal"}, on_warning=seen.append)
    assert seen and "unstable at Omega" in seen[0]     # reported first, during set-up
    assert not res.stable and res.diverged_at is not None
    r = runner.invoke(app, ["simulate", str(params), "--set", "structure.integrator=cd",
                            "--set", "structure.dt=0.05", "--duration", "3",
                            "--set", "actuator.kind=ideal", "-o",
                            str(tmp_path / "r.mcap")])
    assert r.exit_code == 0
    first = r.stderr.splitlines()[0]
    assert "unstable at Omega" in first and "Traceback" not in r.stderr


def test_design_for_another_parameter_file_is_exit_2(params, tmp_path):
    other = tmp_path / "other.toml"
    ps = thesis_parameters()
    ps.set("R", 3.7, status="known")
    write_params(ps, other)
    design = tmp_path / "design.toml"
    d = runner.invoke(app, ["design", str(other), "--stiffness", "4028", "--scheme", "ff_if",
                            "-o", str(design)])
    assert d.exit_code == 0, d.stderr
    with pytest.raises(SchemaError, match="sha256"):
        simulate(params, design=design)
    r = runner.invoke(app, ["simulate", str(params), "--design", str(design), "-o",
                            str(tmp_path / "r.mcap")])
    _bad(r, "design.toml", "sha256")
    ok = simulate(other, design=design, run={"duration": 1.0})
    assert ok.config["kp"] > 0 and ok.config["scheme"] == "ff_if"


@pytest.mark.parametrize("args,words", [
    (["--set", "structure.integrator=rk4"], ["unknown integrator", "caa"]),
    (["--set", "actuator.kind=perfect"], ["perfect", "ideal"]),
    (["--set", "controller.scheme=pd"], ["unknown scheme"]),
    (["--ground-motion", "nofile.csv"], ["nofile.csv"]),
    (["--ground-motion", "sine:f=x"], ["sine:f=x"]),
    (["--set", "structure.dt=-1e-3"], ["dt"]),
    (["--set", "realism.noise_x=-1"], ["--set realism.noise_x", ">= 0"]),
    (["--set", "actuator.extrapolation=-2"], ["extrapolation"]),
])
def test_other_bad_options_are_exit_2(params, tmp_path, args, words):
    r = runner.invoke(app, ["simulate", str(params), *args, "-o", str(tmp_path / "r.mcap")])
    _bad(r, *words)


def test_integrators_json_and_table():
    r = runner.invoke(app, ["integrators", "--omega-h", "0.1:3", "--points", "7", "--json"])
    assert r.exit_code == 0
    d = json.loads(r.stdout)
    cd = d["integrators"]["cd"]
    assert len(cd["omega_h"]) == 7 and cd["spectral_radius"][-1] > 1
    caa = d["integrators"]["caa"]
    assert max(abs(v - 1) for v in caa["spectral_radius"]) < 1e-12
    t = runner.invoke(app, ["integrators", "--points", "5"])
    assert t.exit_code == 0 and "chang" in t.stdout
    bad = runner.invoke(app, ["integrators", "--omega-h", "3:1"])
    _bad(bad, "--omega-h")


def test_unstable_actuator_gain_warns_before_running(params):
    seen = []
    res = simulate(params, gains=Gains(kp=5000.0, k_i=4900.0), run={"duration": 2.0},
                   on_warning=seen.append)
    assert any("unstable on its own" in w for w in seen)
    assert not res.stable


def test_k_i_outside_the_design_hybrid_bounds_warns(params, tmp_path):
    import hid.datasets

    design = tmp_path / "design.toml"
    structure = Path(hid.datasets.__file__).parent / "examples" / "structure.toml"
    d = runner.invoke(app, ["design", str(params), "--stiffness", "4028", "--scheme", "ff_if",
                            "--structure", str(structure), "-o", str(design)])
    assert d.exit_code == 0, d.stderr
    seen = []
    simulate(params, design=design, structure=structure, gains=Gains(k_i=0.0),
             run={"duration": 0.5}, on_warning=seen.append)
    assert any("outside the design's stable I-modification interval" in w for w in seen)
    seen.clear()
    simulate(params, design=design, structure=structure, gains=Gains(k_i=4900.0),
             run={"duration": 0.5}, on_warning=seen.append)
    assert not any("outside the design" in w for w in seen)


@pytest.mark.parametrize("spec,words", [
    ("sine:f=-1", ["f = '-1'", "0 < f"]),
    ("sine:g=1", ["unknown key 'g'", "f, a, T, dt"]),
    ("sine:f=abc", ["'abc'", "frequency in Hz"]),
    ("sine:a=x", ["a=x", "not a number"]),
    ("multisine:f=20-0.5", ["20-0.5", "LO <= HI"]),
    ("multisine:f=0.01-0.02,T=5", ["no line", "raise T"]),
    ("multisine:seed=1.5", ["seed=1.5", "whole number"]),
])
def test_bad_synthetic_ground_motions_are_exit_2(params, tmp_path, spec, words):
    r = runner.invoke(app, ["simulate", str(params), "--ground-motion", spec, "-o",
                            str(tmp_path / "r.mcap")])
    _bad(r, *words)
    assert "RuntimeWarning" not in r.stderr and not (tmp_path / "r.mcap").exists()


@pytest.mark.parametrize("args,words", [
    (["--set", "structure.integrator=caa", "--set", "structure.alpha=0.1"],
     ["caa takes no alpha", "hht"]),
    (["--duration", "0"], ["duration", "> 0", "whole record"]),
    (["--set", "actuator.u_max=0"], ["--set actuator.u_max", "> 0", "no amplifier limit"]),
])
def test_options_that_would_be_silently_wrong_are_exit_2(params, tmp_path, args, words):
    r = runner.invoke(app, ["simulate", str(params), *args, "-o", str(tmp_path / "r.mcap")])
    _bad(r, *words)


def test_synthetic_sine_is_the_sine_asked_for():
    from hid.simulation.excitation import ground_motion

    gm = ground_motion("sine:f=2,a=0.3,T=1", dt=1e-3)
    t = np.arange(len(gm.accel)) * gm.dt
    np.testing.assert_allclose(gm.accel, 0.3 * np.sin(2 * np.pi * 2 * t), atol=1e-12)


def test_hydraulic_parameter_file_is_refused_clearly(tmp_path):
    """hid simulate models the electromagnetic actuator only: say so, naming the file."""
    ps = ParameterSet("hydraulic")
    for name, value in (("K_act", 2e9), ("p", 100.0), ("zeta_a", 0.1), ("omega_a", 150.0)):
        ps.set(name, value, status="known")
    p = write_params(ps, tmp_path / "hyd.toml")
    res = CliRunner().invoke(app, ["simulate", str(p), "-o", str(tmp_path / "run.mcap")])
    assert res.exit_code == 2
    assert "hyd.toml" in res.stderr and "electromagnetic" in res.stderr
    assert not (tmp_path / "run.mcap").exists()
