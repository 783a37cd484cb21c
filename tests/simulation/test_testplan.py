"""The test plan (hid.plan/1): `hid simulate --write-plan` then `hid simulate PLAN.toml`,
and `hid simulate run.mcap --replay`, reproduce a run bit for bit (every data array of
the run file exactly equal) for an electromagnetic hybrid run, a transfer-system run and
a tracking test; the plan from Python equals the library's simulate called directly with
the same option objects; a bad plan is one line naming the file, the key and the fix."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import hid
from hid.cli.main import app
from hid.io.mcap import read_session
from hid.io.paramfile import write_params
from hid.models.params import thesis_parameters
from hid.simulation.vrths import DATA

runner = CliRunner()
EXAMPLES = Path(hid.__file__).parent / "datasets" / "examples"
REHEARSAL = EXAMPLES / "rehearsal.toml"
TS, CTRL = str(DATA / "transfer_servohydraulic.toml"), str(DATA / "sample_controller.toml")
STRUCT_VRTHS = str(DATA / "structure_case1.toml")
SINE = "sine:f=1,a=0.5,T=2"
SQUARE = "square:a=0.001,f=0.25,T=4"


def _data(path: Path) -> list[tuple[str, str, np.ndarray]]:
    s = read_session(path)
    return [(r.name, c.name, c.data) for r in s.recordings for c in r.channels]


def assert_bit_equal(a: Path, b: Path) -> None:
    da, db = _data(a), _data(b)
    assert [x[:2] for x in da] == [x[:2] for x in db]
    for (rec, ch, x), (_, _, y) in zip(da, db, strict=True):
        assert x.dtype == y.dtype and np.array_equal(x, y), f"{rec}/{ch} differs"


def _ok(args) -> None:
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exit_code == 0, r.output


def _bad(args, *words) -> str:
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exit_code == 2, r.output
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in r.output, r.output
    for w in words:
        assert w in line, line
    return line


@pytest.fixture()
def files(tmp_path):
    """The thesis parameter file, and a no-delay copy with a Kp = 1000 design (tracking)."""
    p = tmp_path / "params.toml"
    write_params(thesis_parameters(), p)
    ps = thesis_parameters()
    for name in [n for n in ps.parameters if n.startswith("tau_")]:
        del ps.parameters[name]
    q = tmp_path / "nodelay.toml"
    write_params(ps, q)
    d = tmp_path / "design.toml"
    _ok(["design", q, "--stiffness", "1e4", "--scheme", "none", "--kp", "1000", "-o", d])
    return p, q, d


def _round_trip(tmp_path: Path, argv: list) -> None:
    """argv -o a.mcap; argv --write-plan plan.toml; plan.toml -o b.mcap; a.mcap --replay."""
    a, b, c, plan = (tmp_path / n for n in ("a.mcap", "b.mcap", "c.mcap", "plan.toml"))
    _ok(["simulate", *argv, "-o", a])
    _ok(["simulate", *argv, "--write-plan", plan])
    assert plan.is_file() and not b.exists()          # --write-plan does not run
    _ok(["simulate", plan, "-o", b])
    _ok(["simulate", a, "--replay", "-o", c])
    assert_bit_equal(a, b)
    assert_bit_equal(a, c)
    assert read_session(a).metadata["hid.plan"]["plan"]["schema"] == "hid.plan/1"


def test_em_hybrid_run_round_trips_bit_for_bit(files, tmp_path):
    p, _, _ = files
    _round_trip(tmp_path, [p, "--set", f"structure.file={EXAMPLES / 'structure.toml'}",
                           "--kp", "925", "--set", "controller.k_i=4900", "--duration", "2",
                           "--set", "realism.noise_x=1e-6", "--seed", "7",
                           "--set", "controller.scheme=ff_if"])


def test_transfer_system_run_round_trips_bit_for_bit(tmp_path):
    _round_trip(tmp_path, ["--set", f"transfer.system={TS}", "--set",
                           f"transfer.controller={CTRL}", "--set",
                           f"structure.file={STRUCT_VRTHS}", "--ground-motion", SINE,
                           "--seed", "3", "--set", "transfer.pad=0.5"])


def test_tracking_test_round_trips_bit_for_bit(files, tmp_path):
    _, q, d = files
    _round_trip(tmp_path, [q, "--design", d, "--reference", SQUARE,
                           "--set", "limits.stroke=3e-4"])


def test_plan_from_python_is_simulate_with_the_same_options(files, tmp_path):
    """The independent path: the library's simulate with option objects written here."""
    p, _, _ = files
    st = EXAMPLES / "structure.toml"
    plan = hid.TestPlan({"actuator.params": str(p), "structure.file": str(st),
                         "controller.kp": 925.0, "controller.k_i": 4900.0,
                         "excitation.duration": 1.0, "realism.noise_f": 0.01, "seed": 4})
    got = hid.simulate_plan(plan)
    want = hid.simulate(p, structure=st, gains=hid.Gains(kp=925.0, k_i=4900.0),
                        run=hid.RunOptions(duration=1.0, integrator=None),
                        noise=hid.SensorNoise(F=0.01, seed=4))
    for name in ("u", "x", "F_meas", "r"):
        assert np.array_equal(getattr(got.histories, name), getattr(want.histories, name))
    assert got.plan["plan"]["controller"] == {"kp": 925.0, "k_i": 4900.0}
    # and the plan read back from its file is the same plan
    plan.write(tmp_path / "p.toml")
    assert hid.TestPlan.read(tmp_path / "p.toml").values == plan.values


def test_the_readme_rehearsal_runs_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["simulate", str(REHEARSAL), "--duration", "1", "-o", "run.mcap"])
    assert r.exit_code == 0, r.output
    assert r.stderr.splitlines()[-1].startswith("stable;")
    rec = read_session(tmp_path / "run.mcap").metadata["hid.plan"]
    assert set(rec["inputs"]) == {"structure.file", "actuator.params"}
    assert rec["plan"]["controller"]["k_i"] == 4028.0


def test_help_lists_at_most_15_options():
    r = runner.invoke(app, ["simulate", "--help"], terminal_width=200)
    options = re.findall(r"^\s+(-o, )?(--[a-z-]+)", r.stdout.split("Options:")[1]
                         .split("Example:")[0], re.M)
    assert 10 <= len(options) <= 15, options


def test_write_plan_never_overwrites_without_force(files, tmp_path):
    p, _, _ = files
    plan = tmp_path / "plan.toml"
    plan.write_text("keep")
    _bad(["simulate", p, "--write-plan", plan], "exists", "--force")
    assert plan.read_text() == "keep"
    _ok(["simulate", p, "--write-plan", plan, "--force"])
    assert hid.TestPlan.read(plan)["actuator.params"] == str(p)


def test_replay_refuses_a_changed_input(files, tmp_path):
    p, _, _ = files
    run = tmp_path / "a.mcap"
    _ok(["simulate", p, "--duration", "0.2", "--kp", "900", "-o", run])
    p.write_text(p.read_text() + "\n# edited\n")
    _bad(["simulate", run, "--replay", "-o", tmp_path / "b.mcap"], "actuator.params",
         "changed", str(run))
    _bad(["simulate", run, "-o", tmp_path / "b.mcap"], "--replay")


@pytest.mark.parametrize("text, words", [
    ('schema = "hid.plan/1"\n[controler]\nkp = 1.0\n', ["controler", "unknown key"]),
    ('schema = "hid.plan/1"\n[controller]\nkpp = 1.0\n', ["controller.kpp", "unknown"]),
    ('schema = "hid.plan/1"\n[controller]\nkp = "high"\n', ["controller.kp", "a number"]),
    ('schema = "hid.plan/1"\n[controller]\nkp = -3.0\n', ["controller.kp", "> 0"]),
    ('schema = "hid.plan/1"\n[structure]\ndt = 5.0\n', ["structure.dt", "<= 1"]),
    ('schema = "hid.plan/1"\nseed = 1.5\n', ["seed", "whole number"]),
    ('schema = "hid.plan/1"\nexcitation = 3\n', ["[excitation]", "table"]),
    ('schema = "hid.plan/9"\n', ["hid.plan/9", "hid.plan/1"]),
    ('schema = "hid.plan/1"\n[controller\n', ["not valid TOML"]),
])
def test_bad_plan_file_is_one_line_naming_file_and_key(tmp_path, text, words):
    plan = tmp_path / "plan.toml"
    plan.write_text(text)
    out = tmp_path / "run.mcap"
    _bad(["simulate", plan, "-o", out], str(plan), *words)
    assert not out.exists()


@pytest.mark.parametrize("args, words", [
    (["--set", "controller.kpp=1"], ["controller.kpp", "unknown plan key"]),
    (["--set", "kp"], ["KEY=VALUE"]),
    (["--set", "structure.dt=fast"], ["--set structure.dt", "a number"]),
    (["--kp", "-1"], ["--kp", "> 0"]),
    (["--set", "realism.converters=false", "--kp", "900"], ["realism.converters",
                                                          "--set transfer.system=FILE"]),
    (["--reference", SQUARE, "--ground-motion", SINE], ["--reference", "--ground-motion"]),
    (["--set", "actuator.delay=0.5", "--set", "structure.dt=1e-4"],
     ["--set actuator.delay", "steps"]),
])
def test_bad_field_on_the_command_line_names_the_flag(files, tmp_path, args, words):
    p, _, _ = files
    out = tmp_path / "run.mcap"
    _bad(["simulate", p, *args, "-o", out], *words)
    assert not out.exists()


def test_advice_names_a_command_that_works(files, tmp_path):
    """An UNSTABLE design's refusal names --set controller.allow_unstable=true; it runs."""
    p, _, _ = files
    st = tmp_path / "st.toml"
    st.write_text('schema = "hid.structure/1"\nmasses = [3.502, 3.502, 3.502]\n'
                  "stiffnesses = [4028.0, 4028.0, 4028.0]\ndampings = [17.5, 17.5, 17.5]\n")
    d = tmp_path / "d.toml"
    _ok(["design", p, "--structure", st, "--delay", "0.1", "--kp", "1591", "-o", d])
    sim = ["simulate", p, "--design", d, "--set", f"structure.file={st}", "--set",
           "actuator.delay=0.1", "--duration", "0.5", "-o", tmp_path / "r.mcap"]
    line = _bad(sim, "UNSTABLE")
    fix = "--set controller.allow_unstable=true"
    assert fix in line
    r = runner.invoke(app, [str(a) for a in sim] + fix.split())
    assert r.exit_code == 0 and "UNSTABLE" in r.stderr, r.output


def test_fixes_word_plan_fields_only_for_hid_simulate():
    """A removed flag's argument is worded --set KEY=VALUE in hid simulate; another
    command's fix (hid design --structure) and the global wording stay as they were."""
    from hid.cli.cmd_simulate import sim_flags
    from hid.cli.common import FLAGS
    from hid.errors import Fix, HidError

    exc = HidError("x", fixes=[Fix("gains.k_i", "K_I", text=""),
                               Fix("allow_unstable", "True", text=""),
                               Fix("converters", "False", text=""),
                               Fix("structure", "FILE", text="", command="design"),
                               Fix("steps", "N", text="", command="hid.limits.raised",
                                   flag="--max-steps")])
    assert exc.cli_message(sim_flags()) == (
        "x; --set controller.k_i=K_I or --set controller.allow_unstable=true or "
        "--set realism.converters=false or hid design --structure FILE or "
        "--set limits.max_steps=N")
    assert exc.cli_message(FLAGS) == (
        "x; --k-i K_I or --allow-unstable or --no-converters or hid design --structure FILE "
        "or --max-steps N")


@pytest.mark.parametrize("key, near", [("controller.kpp", "controller.kp"),
                                       ("realism.kp", "controller.kp"),
                                       ("limits.stroak", "limits.stroke")])
def test_a_misspelt_key_names_the_nearest_one(key, near):
    from hid.errors import SchemaError
    from hid.io.planfile import check_value

    with pytest.raises(SchemaError, match=f"did you mean {near}"):
        check_value(key, 1.0, f"--set {key}")
