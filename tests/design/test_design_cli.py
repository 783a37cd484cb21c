"""`hid design` end to end and every bad-input case (library error and CLI exit 2)."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.design.design import design
from hid.design.gain_limits import kp_limits
from hid.errors import DesignError, SchemaError
from hid.io.designfile import check_params_match, read_design
from hid.io.paramfile import write_params
from hid.models import ParameterSet, thesis_actuator, thesis_parameters

runner = CliRunner()


@pytest.fixture()
def structure(tmp_path):
    p = tmp_path / "structure.toml"
    p.write_text('schema = "hid.structure/1"\nmasses = [3.502, 3.502, 3.502]\n'
                 "stiffnesses = [4028.0, 4028.0, 4028.0]\ndampings = [17.5, 17.5, 17.5]\n"
                 "physical_spring = 1\n")
    return p


def run(*args):
    res = runner.invoke(app, ["design", *map(str, args)])
    return res, res.stdout + (res.stderr if res.stderr_bytes is not None else "")


def test_cli_json_and_design_file(params, structure, tmp_path):
    out = tmp_path / "design.toml"
    res, _ = run(params, "--stiffness", "1e4", "--stiffness-range", "0:1e5", "--dt", "1e-3",
                 "--delay", "2e-3", "--stiffness-error", "5", "--structure", structure,
                 "-o", out, "--json")
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert set(s["schemes"]) == {"none", "ff_r", "ff_x", "ff_if"}
    for d in s["schemes"].values():
        assert {"kp_max", "kp_min", "kp_max_discrete", "ff_gain"} <= set(d)
    assert {"stiffness", "kp", "delay_margin", "robust_stability", "hybrid",
            "recommendation"} <= set(s)
    # Kp designed for the lowest stiffness of the range (0: free motion), 80 % of FF_if's
    assert s["kp"] == pytest.approx(0.8 * float(kp_limits(thesis_actuator(), "ff_if", 0).kp_max))
    assert s["lab_units"]["kp"] == pytest.approx(s["kp"] / 25 * 0.0254)
    df = read_design(out)
    assert df.scheme == "ff_if" and df.kp == pytest.approx(s["kp"])
    assert df.k_i == pytest.approx(s["recommendation"]["k_i"]) and df.k_i > 0
    assert df.hybrid["k_i_min"] < df.k_i < df.hybrid["k_i_max"]
    check_params_match(df, params)
    res2, msg = run(params, "--stiffness", "1e4", "-o", out)
    assert res2.exit_code == 2 and "exists" in msg


def test_design_file_for_another_parameter_file_is_an_error(params, tmp_path):
    out = tmp_path / "d.toml"
    assert run(params, "--stiffness", "0", "-o", out)[0].exit_code == 0
    other = tmp_path / "other.toml"
    ps = thesis_parameters()
    ps.set("R", 3.7, status="known")
    write_params(ps, other)
    with pytest.raises(SchemaError, match="made for parameter file"):
        check_params_match(read_design(out), other)


def bad(args, match):
    res, msg = run(*args)
    assert res.exit_code == 2, msg
    assert match in msg and "Traceback" not in msg
    assert len(msg.strip().splitlines()) == 1


def test_negative_stiffness(params):
    bad([params, "--stiffness", "-5"], "negative")
    with pytest.raises(DesignError, match="negative"):
        design(thesis_parameters(), -5.0)


@pytest.mark.parametrize("value", ["0", "-0.002"])
def test_delay_not_positive(params, value):
    bad([params, "--stiffness", "1e3", "--delay", value], "not positive")
    with pytest.raises(DesignError, match="not positive"):
        design(thesis_parameters(), 1e3, delay=float(value))


def test_structure_spring_out_of_range(params, tmp_path):
    st = tmp_path / "bad.toml"
    st.write_text('schema = "hid.structure/1"\nmasses = [1.0, 1.0]\nstiffnesses = [10.0, 10.0]\n'
                  "physical_spring = 3\n")
    bad([params, "--stiffness", "10", "--structure", st], "out of range")
    with pytest.raises(SchemaError, match="out of range"):
        design(thesis_parameters(), 10.0, structure=st)


def test_unstable_for_every_kp(params):
    """FF_if with a mass beyond eq 6.20's limit: no Kp stabilises the loop."""
    bad([params, "--stiffness", "0", "--scheme", "ff_if", "--specimen-mass", "400"],
        "unstable for every Kp")
    with pytest.raises(DesignError, match="unstable for every Kp"):
        design(thesis_parameters(), 0.0, scheme="ff_if", specimen_mass=400.0)


def test_parameter_file_lacks_what_the_scheme_needs(tmp_path):
    hyd = ParameterSet("hydraulic")
    for name, v in (("K_act", 2e9), ("p", 100.0), ("zeta_a", 0.1), ("omega_a", 150.0)):
        hyd.set(name, v)
    p = tmp_path / "hyd.toml"
    write_params(hyd, p)
    bad([p, "--stiffness", "30", "--scheme", "ff_x"], "needs an electromagnetic actuator")
    res, _ = run(p, "--stiffness", "30", "--scheme", "none", "--json")
    assert res.exit_code == 0
    assert np.isfinite(json.loads(res.stdout)["schemes"]["none"]["kp_max"])
    ps = thesis_parameters()
    del ps.parameters["Bl"]
    with pytest.raises(DesignError, match="lacks Bl"):
        design(ps, 1e3)


def test_kp_and_fraction_together(params):
    bad([params, "--stiffness", "1e3", "--kp", "100", "--kp-fraction", "0.5"], "either")


def test_kp_above_the_limit(params):
    bad([params, "--stiffness", "1e3", "--scheme", "none", "--kp", "1e5"], "outside")


@pytest.mark.parametrize("args,words", [
    (["--stiffness", "nan"], ["stiffness", "not a finite number"]),
    (["--stiffness", "inf"], ["stiffness", "not a finite number"]),
    (["--stiffness", "1e4", "--kp", "inf"], ["kp", "finite"]),
    (["--stiffness", "1e4", "--dt", "inf"], ["dt", "not positive"]),
    (["--stiffness", "1e4", "--stiffness-range", "0:inf"], ["--stiffness-range", "HI < inf"]),
    (["--stiffness", "1e4", "--specimen-mass", "-1"], ["--specimen-mass", "kg", ">= 0"]),
    (["--stiffness", "1e4", "--specimen-damping", "-2"], ["--specimen-damping", "N s/m"]),
])
def test_non_finite_and_negative_numbers_name_the_option(params, args, words):
    for w in words:
        bad([params, *args], w)
    _, msg = run(params, *args)
    assert "negative; give K" not in msg or args[1] == "-1"   # nan/inf are not "negative"


def test_stiffness_defaults_to_the_structures_physical_spring(params, structure):
    """With the suspension on top of the marked spring, the implied stiffness is the same
    specimen as --stiffness 4028 (a specimen on top of the actuator's own k)."""
    structure.write_text(structure.read_text() + "suspension_in_spring = false\n")
    res, _ = run(params, "--structure", structure, "--stiffness-error", "10", "--json")
    assert res.exit_code == 0, res.stderr
    implied = json.loads(res.stdout)
    res, _ = run(params, "--structure", structure, "--stiffness-error", "10",
                 "--stiffness", "4028", "--json")
    given = json.loads(res.stdout)
    assert implied["stiffness"] == 4028.0
    assert "comes on top of it" in implied["hybrid"]["partition"]
    for key in ("kp", "recommendation", "hybrid", "schemes"):
        assert implied[key] == given[key], key


def test_no_stiffness_and_no_structure(params):
    bad([params], "--stiffness K or give --structure FILE")
    with pytest.raises(DesignError, match="give stiffness=K or give structure=FILE"):
        design(thesis_parameters(), None)


def test_text_output_shows_the_sampled_limits_when_dt_is_given(params):
    res, _ = run(params, "--stiffness", "1e4", "--dt", "1e-3", "--json")
    s = json.loads(res.stdout)
    text, _ = run(params, "--stiffness", "1e4", "--dt", "1e-3")
    assert text.exit_code == 0
    for name, d in s["schemes"].items():
        line = next(ln for ln in text.stdout.splitlines() if ln.split()[:1] == [name])
        assert f"sampled {d['kp_max_discrete']:.4g}" in line, line
        assert f"({d['kp_max_discrete_all']['zoh_delay']:.4g} with a 1-step delay)" in line
        assert d["kp_max_discrete"] < d["kp_max"]   # sampling with ZOH lowers the limit
    plain, _ = run(params, "--stiffness", "1e4")
    assert "sampled" not in plain.stdout
