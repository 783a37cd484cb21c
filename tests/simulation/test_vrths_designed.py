"""hid's designed tracking controller on the vRTHS benchmark: the issue's bar on every
case (J1 < 1 ms, J2 at most half the sample controller's, with noise and converters;
every perturbed plant stable), the controller file run unchanged by benchmark and
simulate, and its C function against the loop's own command, sample for sample."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.design.ccode import simulate_ss
from hid.simulation import vrths as V
from hid.simulation.rths_stability import loop_setup_radius
from hid.simulation.tfcontroller import controller_from_dict
from hid.simulation.transfer_engine import run_loop

runner = CliRunner()
DATA = V.DATA
#: the issue's bars
J1_MAX_MS, J2_FRACTION = 1.0, 0.5
#: one LSB of the benchmark's D/A on the command: 7.89 mm/V x 7.6 V / 2^18 (m)
LSB = 7.89e-3 * 7.6 / 2 ** 18
#: the C function against the controller's difference equations run in extended
#: precision here: double rounding (the PI's pole at z = 1 lets it random-walk, about
#: 2 nm over 15 s) must stay a tenth of what the D/A can resolve
C_TOL = 0.1 * LSB
#: the loop's own command against the same: its modal form rounds more (complex modes of
#: a companion matrix with clustered poles); still below one LSB
LOOP_TOL = LSB


def df2t_extended(b, a, x) -> np.ndarray:
    """y = b(z)/a(z) x by direct form II transposed in numpy's long double."""
    b, a = np.array(b, np.longdouble), np.array(a, np.longdouble)
    b, a = b / a[0], a / a[0]
    n = len(a) - 1
    s = np.zeros(n, np.longdouble)
    y = np.zeros(len(x), np.longdouble)
    for k, xk in enumerate(np.asarray(x, np.longdouble)):
        y[k] = b[0] * xk + s[0]
        for i in range(n):
            s[i] = b[i + 1] * xk - a[i + 1] * y[k] + (s[i + 1] if i + 1 < n else 0)
    return y


@pytest.fixture(scope="module")
def bench():
    defn = V.load_definition()
    ag, _ = V.prepare_ground_motion(None, 0.4, 1 / 4096, 5.0)
    return defn, ag


@pytest.mark.parametrize("case", V.CASES)
def test_designed_controller_meets_the_issue_bar(bench, case):
    defn, ag = bench
    model = V.CaseModel.build(defn, case)
    ref = model.reference_response(ag)
    d = V.design_case(defn, case, 20, seed=1)
    ctrl = controller_from_dict(d.controller_doc(), "designed")
    ours = V.run_case(model, ctrl, ag, defn, V.Realism(), 0, ref)
    sample = V.run_case(model, V.read_controller(V.SAMPLE_CONTROLLER), ag, defn, V.Realism(),
                        0, ref)
    assert ours.stable and not ours.limits_exceeded
    assert ours.J["J1"] < J1_MAX_MS
    assert ours.J["J2"] <= J2_FRACTION * sample.J["J2"]
    # the 20 perturbed plants the benchmark runs (seed 1): the whole loop stays stable
    for p in V.perturbations(defn, 20, 1):
        m = V.CaseModel.build(defn, case, p)
        s = V.loop_setup(m, ctrl, defn, V.Realism(converters=False, noise=False))
        assert loop_setup_radius(s) < 1.0, p
    assert d.stable and d.n_plants == 20 and d.worst.gain_margin_db > 6.0


HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include "ctl.c"
int main(void) {
    tracking_controller_state s; tracking_controller_reset(&s);
    double u[2], y[1] = {0.0};
    char a[64], b[64];
    while (scanf("%63s %63s", a, b) == 2) {
        u[0] = strtod(a, NULL); u[1] = strtod(b, NULL);
        tracking_controller_step(&s, u, y);
        printf("%a\n", y[0]);
    }
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("cc") is None, reason="no system C compiler (cc)")
def test_c_function_reproduces_the_recorded_command(bench, tmp_path):
    """Record the loop (case 1, sensor noise on, converters off so the command is the
    controller's own output), feed its target and measured xm to the compiled C."""
    defn, ag = bench
    model = V.CaseModel.build(defn, 1)
    d = V.design_case(defn, 1, 2, seed=1)
    ctrl = controller_from_dict(d.controller_doc(), "designed")
    p = V._prepare(model, ctrl, ag[: 4096 * 15], defn, V.Realism(converters=False), 0)
    rec = run_loop(p.setup, p.x_ag[:, 0], p.noise_x, p.noise_f)
    assert not rec.diverged
    d.c_function().write(tmp_path / "ctl.c")
    (tmp_path / "main.c").write_text(HARNESS)
    exe = tmp_path / "ctl"
    cc = subprocess.run(["cc", "-std=c99", "-O2", "-Wall", "-Werror", "-ffp-contract=off",
                         "-o", str(exe),
                         str(tmp_path / "main.c"), "-lm"], cwd=tmp_path, capture_output=True,
                        text=True)
    assert cc.returncode == 0, cc.stderr
    pairs = zip(rec.target.tolist(), rec.xm_meas.tolist(), strict=True)
    text = "\n".join(f"{a.hex()} {b.hex()}" for a, b in pairs) + "\n"
    out = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True)
    y = np.array([float.fromhex(t) for t in out.stdout.split()])
    assert len(y) == len(rec.command)
    (bf, af), (bb, ab) = d.feedforward, d.feedback
    truth = df2t_extended(bf, af, rec.target) + df2t_extended(bb, ab,
                                                              rec.target - rec.xm_meas)
    assert float(np.max(np.abs(y - truth))) < C_TOL
    assert np.array_equal(y, simulate_ss(*d.state_space(),
                                         np.column_stack([rec.target, rec.xm_meas]))[:, 0])
    assert float(np.max(np.abs(rec.command - truth))) < LOOP_TOL


def test_cli_designs_saves_and_the_file_runs_unchanged(tmp_path):
    ctl = tmp_path / "ctl.toml"
    res = runner.invoke(app, ["benchmark", "vrths", "--case", "1", "--controller",
                              "designed", "--save-controller", str(ctl), "--json"])
    assert res.exit_code == 0, res.output
    saved = tmp_path / "ctl_case1.toml"
    assert saved.is_file() and (tmp_path / "ctl_case1.c").is_file()
    doc = json.loads(res.stdout)
    assert doc["cases"][0]["design"]["n_plants"] == 20
    assert "worst feedback margins" in res.stderr
    again = runner.invoke(app, ["benchmark", "vrths", "--case", "1", "--controller",
                                str(saved), "--json"])
    assert again.exit_code == 0, again.output
    J0, J1 = doc["cases"][0]["nominal"]["J"], json.loads(again.stdout)["cases"][0]["nominal"]["J"]
    for k in J0:
        assert J1[k] == pytest.approx(J0[k], rel=1e-12)
    sim = runner.invoke(app, ["simulate", "--set",
                              f"transfer.system={DATA / 'transfer_servohydraulic.toml'}",
                              "--set", f"transfer.controller={saved}",
                              "--set", f"structure.file={DATA / 'structure_case1.toml'}",
                              "--scale", "0.4", "--set", "transfer.pad=5",
                              "-o", str(tmp_path / "r.mcap"), "--json"])
    assert sim.exit_code == 0, sim.output
    Js = json.loads(sim.stdout)["J"]
    for k in J0:
        assert Js[k] == pytest.approx(J0[k], rel=1e-9), k
    bad = runner.invoke(app, ["benchmark", "vrths", "--save-controller", str(ctl)])
    assert bad.exit_code == 2 and "--controller designed" in bad.output
