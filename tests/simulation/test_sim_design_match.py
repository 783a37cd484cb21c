"""simulate with a design made for another specimen warns; progress is reported in order."""

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.cmd_simulate import sim_flags
from hid.cli.main import app
from hid.models.structure import thesis_structure
from hid.simulation.options import Gains
from hid.simulation.simulate import simulate

runner = CliRunner()


def _design(params, tmp_path, name, *args):
    out = tmp_path / name
    res = runner.invoke(app, ["design", str(params), *args, "-o", str(out)])
    assert res.exit_code == 0, res.stderr
    return out


def test_design_for_another_stiffness_warns(params, tmp_path):
    K = thesis_structure().physical_stiffness              # the default structure's spring
    other = _design(params, tmp_path, "d1e4.toml", "--stiffness", "1e4")
    res = simulate(params, design=other, run={"duration": 0.5})
    hits = [w for w in res.warnings if "design was made for" in w]
    assert len(hits) == 1 and "10000 N/m" in hits[0] and f"{K:.6g} N/m" in hits[0]


@pytest.mark.parametrize("args", [
    ["--stiffness", "4028"],                                # within 1 % of 4027.9 N/m
    ["--stiffness", "1e4", "--stiffness-range", "1000:2e4"],  # the range covers it
])
def test_design_for_this_stiffness_does_not_warn(params, tmp_path, args):
    d = _design(params, tmp_path, "d.toml", *args)
    res = simulate(params, design=d, run={"duration": 0.5})
    assert not [w for w in res.warnings if "design was made for" in w], res.warnings


def test_cli_prints_the_mismatch_before_the_summary(params, tmp_path):
    other = _design(params, tmp_path, "d1e4.toml", "--stiffness", "1e4")
    res = runner.invoke(app, ["simulate", str(params), "--design", str(other), "--duration",
                              "0.5", "-o", str(tmp_path / "r.mcap")])
    assert res.exit_code == 0, res.stderr
    lines = res.stderr.splitlines()
    first = next(i for i, ln in enumerate(lines) if "design was made for" in ln)
    assert lines[first].startswith("warning:") and first < len(lines) - 1


@pytest.mark.parametrize("specimen", ["spring", "stiffening"])   # LTI kernel / per-step loop
def test_progress_is_monotone_and_covers_both_runs(params, specimen):
    calls: list[float] = []
    simulate(params, gains=Gains(kp=925.0, k_i=4900.0), specimen=specimen,
             run={"duration": 3.0}, progress=calls.append)
    f = np.asarray(calls)
    assert f.size >= 2 and np.all(np.diff(f) >= 0) and f[0] >= 0 and f[-1] <= 1.0
    # the numerical reference fills the first half, the hybrid run the second
    assert np.any(f <= 0.5) and np.any(f > 0.5) and f[-1] == pytest.approx(1.0)


def test_unstable_without_i_modification_says_what_to_try(params):
    """The default 3-DOF chain diverges without K_I (the actuator lag adds energy, so the
    energy error is positive); the hint names gains.k_i (hid simulate: --set controller.k_i),
    and with K_I the
    same run is stable."""
    bare = simulate(params, gains=Gains(kp=925.0), run={"duration": 10.0})
    assert bare.stable is False and bare.energy_error() > 0
    assert "give gains.k_i=" in bare.message and "design(structure=" in bare.message
    assert "--" not in bare.message                    # Python words from Python
    cli = bare.message.cli_message(sim_flags())
    assert "--set controller.k_i=K_I" in cli and "hid design --structure FILE" in cli
    fixed = simulate(params, gains=Gains(kp=925.0, k_i=4900.0), run={"duration": 10.0})
    assert fixed.stable is True and fixed.message in ("", None)
    ideal = simulate(params, gains=Gains(kp=925.0), actuator={"kind": "ideal"},
                     run={"duration": 10.0})
    assert "k_i" not in (ideal.message or "")         # no actuator lag: no such hint


def test_a_design_result_in_memory_is_run_and_an_unstable_one_refused(params):
    from hid.design.design import design
    from hid.errors import SimulationError

    good = design(params, None, structure=thesis_structure())
    run = simulate(params, design=good, run={"duration": 0.5})      # no file in between
    assert run.config["kp"] == pytest.approx(good.kp)
    assert run.config["k_i"] == pytest.approx(good.recommendation.k_i)
    assert not [w for w in run.warnings if "not checked" in w]   # both from the same file
    bad = design(params, None, structure=thesis_structure(), delay=0.1, kp=1591.0)
    assert bad.unstable
    with pytest.raises(SimulationError, match="flagged UNSTABLE.*allow_unstable=True"):
        simulate(params, design=bad, run={"duration": 0.5})
    forced = simulate(params, design=bad, actuator={"delay": 0.1}, run={"duration": 0.5},
                      allow_unstable=True)
    assert forced.warnings[0].startswith("UNSTABLE")
