"""`hid simulate --transfer-system`: a structure run through a linear transfer system.

Truths: scipy.signal.lsim of the whole structure (perfect tracking must reproduce it; a
fast transfer system must converge to it at first order in the loop step), and
`hid benchmark vrths --case 1` (the same problem through `hid simulate` gives the
same J1-J9). Bad input: one line, exit 2, nothing written.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import signal
from typer.testing import CliRunner

from hid.cli.main import app
from hid.models.structure import chain, thesis_structure
from hid.models.transfer_system import from_tf
from hid.simulation.options import TransferOptions
from hid.simulation.simulate import simulate
from hid.simulation.simulate_transfer import simulate_transfer
from hid.simulation.tfcontroller import controller_from_dict
from hid.simulation.vrths import DATA

runner = CliRunner()
TS = str(DATA / "transfer_servohydraulic.toml")
CTRL = str(DATA / "sample_controller.toml")
STRUCT = str(DATA / "structure_case1.toml")
PARAMS = str(DATA.parents[1] / "examples" / "example_params.toml")
SINE = "sine:f=3,a=0.5,T=4"

#: perfect tracking against lsim: RK4 at 1/4096 s on modes below 10 Hz, relative to peak
IDEAL_RTOL = 1e-7
#: hid simulate against hid benchmark vrths (the same arithmetic), relative
BENCH_RTOL = 1e-9
#: the loop's one-sample lag makes the error first order in h: halving h halves it
FIRST_ORDER = (1.8, 2.2)
#: Richardson extrapolation of two rates removes the first-order error to this fraction
RICHARDSON_FRACTION = 0.1


def _lsim_whole(st, ag: np.ndarray, h: float) -> np.ndarray:
    """Displacements of M x'' + C x' + K x = -M r a_g, written here from M, C, K."""
    n = st.n
    Minv = np.linalg.inv(st.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ st.K, -Minv @ st.C]])
    B = np.r_[np.zeros(n), -np.ones(n) if st.influence is None else -st.influence]
    t = np.arange(len(ag)) * h
    _, y, _ = signal.lsim((A, B[:, None], np.hstack([np.eye(n), np.zeros((n, n))]),
                           np.zeros((n, 1))), ag, t)
    return y


@pytest.mark.parametrize("st", [thesis_structure(),
                                chain([2.0, 3.0], [5000.0, 8000.0], [4.0, 6.0],
                                      physical_spring=2, physical_damping=6.0)],
                         ids=["thesis-chain", "spring-between-floors"])
def test_ideal_transfer_system_reproduces_the_whole_structure(st):
    res = simulate(transfer="ideal", structure=st, ground_motion=SINE)
    assert res.stable and res.message == ""
    ref = _lsim_whole(st, res.histories["ag"], res.h)
    u = res.histories["u"]
    assert np.max(np.abs(u - ref)) <= IDEAL_RTOL * np.max(np.abs(ref))
    # the target is the physical spring's deformation and is tracked exactly
    d = u @ st.physical_vector()
    assert np.array_equal(res.histories["r"], d) and res.J["J2"] == 0.0


def _fast_plant(st, rate: float):
    """A third-order Butterworth xm/u at half the loop rate: near-perfect tracking."""
    wc = np.pi * rate
    return from_tf([wc ** 3], np.polymul([1, wc], [1, wc, wc ** 2]), 0.0,
                   st.physical_damping, st.physical_stiffness)


def test_fast_transfer_system_converges_to_the_whole_structure_in_h():
    st = thesis_structure()
    ctrl = controller_from_dict({"schema": "hid.controller/1",
                                 "feedback": {"num": [0.0], "den": [1.0]},
                                 "feedforward": {"num": [1.0], "den": [1.0]}})
    runs = {rate: simulate_transfer(_fast_plant(st, rate), ctrl, st, SINE, dt=1 / rate,
                                    converters=False, noise=False, force_delay=False)
            for rate in (2048.0, 4096.0)}
    coarse, fine = runs[2048.0].histories["u"], runs[4096.0].histories["u"][::2]
    m = min(len(coarse), len(fine))
    ref = _lsim_whole(st, runs[2048.0].histories["ag"][:m], 1 / 2048)
    peak = np.max(np.abs(ref))
    e_coarse = np.max(np.abs(coarse[:m] - ref)) / peak
    e_fine = np.max(np.abs(fine[:m] - ref)) / peak
    assert FIRST_ORDER[0] <= e_coarse / e_fine <= FIRST_ORDER[1]
    richardson = np.max(np.abs(2 * fine[:m] - coarse[:m] - ref)) / peak
    assert richardson <= RICHARDSON_FRACTION * e_fine


def test_cli_benchmark_problem_matches_hid_benchmark_vrths(tmp_path):
    out = tmp_path / "run.mcap"
    sim = runner.invoke(app, ["simulate", "--set", f"transfer.system={TS}",
                              "--set", f"transfer.controller={CTRL}",
                              "--set", f"structure.file={STRUCT}", "--scale", "0.4",
                              "--set", "transfer.pad=5", "--seed", "0", "-o", str(out), "--json"])
    assert sim.exit_code == 0, sim.output
    bench = runner.invoke(app, ["benchmark", "vrths", "--case", "1", "--seed", "0",
                                "--json"])
    assert bench.exit_code == 0, bench.output
    J = json.loads(sim.stdout)["J"]
    Jb = json.loads(bench.stdout)["cases"][0]["nominal"]["J"]
    for k in ("J1", "J2", "J3", "J4", "J5", "J6", "J7", "J8", "J9"):
        assert J[k] == pytest.approx(Jb[k], rel=BENCH_RTOL), k
    assert "force converter saturated" in sim.stderr
    assert "or pass --set realism.converters=false)" in sim.stderr   # advice that works
    from hid.io.mcap import read_session

    hy = {r.name: r for r in read_session(out).recordings}["hybrid"]
    names = {c.name for c in hy.channels}
    assert {"r", "x_meas", "F", "F_fb", "command", "ag", "u1", "u2", "u3"} <= names
    assert hy.fs == pytest.approx(4096.0)
    html = tmp_path / "r.html"
    rep = runner.invoke(app, ["report", str(out), "-o", str(html)])
    assert rep.exit_code == 0, rep.output
    assert "J2 [%]" in html.read_text()


def test_unstable_run_says_unstable_first(tmp_path):
    hot = tmp_path / "hot.toml"
    hot.write_text('schema = "hid.controller/1"\n[feedback]\nnum = [2000.0]\nden = [1.0]\n')
    out = tmp_path / "run.mcap"
    res = runner.invoke(app, ["simulate", "--set", f"transfer.system={TS}",
                              "--set", f"transfer.controller={hot}",
                              "--set", f"structure.file={STRUCT}", "--ground-motion", SINE,
                              "-o", str(out), "--json"])
    assert res.exit_code == 0, res.output
    assert res.stderr.startswith("UNSTABLE")
    assert json.loads(res.stdout)["stable"] is False
    html = tmp_path / "r.html"
    assert runner.invoke(app, ["report", str(out), "-o", str(html)]).exit_code == 0
    assert "UNSTABLE" in html.read_text()


_TS = ["--set", f"transfer.system={TS}", "--set", f"transfer.controller={CTRL}"]


@pytest.mark.parametrize("argv, words", [
    (["--set", f"transfer.system={TS}"], "give --set transfer.controller=FILE"),
    (["--set", f"transfer.system={PARAMS}", "--set", f"transfer.controller={CTRL}"],
     "hid.transfer/1"),
    ([PARAMS, *_TS], "cannot be combined"),
    ([*_TS, "--kp", "1"], "kp"),
    ([*_TS, "--set", "structure.integrator=newmark"], "rk4"),
    ([PARAMS, "--set", "transfer.pad=5"], "--set transfer.system=FILE"),
    ([], "--set transfer.system=FILE"),   # the CLI names the plan field, not transfer
])
def test_bad_input_is_one_line_exit_2(tmp_path, argv, words):
    out = tmp_path / "run.mcap"
    res = runner.invoke(app, ["simulate", *argv, "--set", f"structure.file={STRUCT}", "-o",
                              str(out)])
    assert res.exit_code == 2, res.output
    assert words in res.stderr and "Traceback" not in res.output
    assert len(res.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_help_example_of_the_transfer_path_runs_as_printed(tmp_path, monkeypatch):
    import shlex
    from pathlib import Path

    import hid
    from hid.cli import cmd_simulate

    text = cmd_simulate.EPILOG.split("instead of the parameter file: ", 1)[1]
    words = shlex.split(text.split(" (the vRTHS")[0])
    assert words[:2] == ["hid", "simulate"] and words[2].endswith(".toml")
    monkeypatch.chdir(Path(hid.__file__).parents[1])
    assert hid.TestPlan.read(words[2])["transfer.system"] == TS
    words[words.index("-o") + 1] = str(tmp_path / "run.mcap")
    res = runner.invoke(app, words[1:])
    assert res.exit_code == 0, res.output
    assert "J2" in res.stderr and (tmp_path / "run.mcap").is_file()


def _lsim_coupled(st, ts, me: float, ag: np.ndarray, h: float) -> np.ndarray:
    """Displacements of the continuous hybrid system written here: the numerical part
    (Mn = M - me b b^T, K - k b b^T) driven by fe = C_fe q, the plant q' = A q + B b@x
    (the command is the target, u = d = b @ x)."""
    n, nq = st.n, ts.A.shape[0]
    b = st.physical_vector()
    Mi = np.linalg.inv(st.M - me * np.outer(b, b))
    Kn = st.K - st.physical_stiffness * np.outer(b, b)
    A = np.zeros((2 * n + nq, 2 * n + nq))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n], A[n:2 * n, n:2 * n] = -Mi @ Kn, -Mi @ st.C
    A[n:2 * n, 2 * n:] = -np.outer(Mi @ b, ts.C[1])
    A[2 * n:, :n], A[2 * n:, 2 * n:] = np.outer(ts.B[:, 0], b), ts.A
    B = np.r_[np.zeros(n), -Mi @ st.M @ np.ones(n), np.zeros(nq)]
    t = np.arange(len(ag)) * h
    _, y, _ = signal.lsim((A, B[:, None], np.eye(2 * n + nq)[:n], np.zeros((n, 1))), ag, t)
    return y


def test_thesis_hydraulic_transfer_system_converges_to_the_coupled_system():
    """Eq 3.12-3.13 form (servo loop Kp, specimen with mass) in the discrete loop against
    the continuous coupled system: first-order convergence in h, and far from ideal."""
    from hid.models.transfer_system import transfer_from_dict

    st, me = thesis_structure(), 0.05
    ts = transfer_from_dict({"schema": "hid.transfer/1", "kind": "hydraulic",
                             "K_act": 2e11, "p": 500.0, "zeta_a": 0.5,
                             "omega_a": 2 * np.pi * 150, "Kp": 1.0,
                             "specimen": {"me": me, "ce": 0.0,
                                          "ke": st.physical_stiffness}})
    ctrl = controller_from_dict({"schema": "hid.controller/1",
                                 "feedback": {"num": [0.0], "den": [1.0]},
                                 "feedforward": {"num": [1.0], "den": [1.0]}})
    runs = {rate: simulate_transfer(ts, ctrl, st, SINE, dt=1 / rate, converters=False,
                                    noise=False, force_delay=False)
            for rate in (4096.0, 8192.0)}
    coarse, fine = runs[4096.0].histories["u"], runs[8192.0].histories["u"][::2]
    m = min(len(coarse), len(fine))
    ref = _lsim_coupled(st, ts, me, runs[4096.0].histories["ag"][:m], 1 / 4096)
    peak = np.max(np.abs(ref))
    e_coarse = np.max(np.abs(coarse[:m] - ref)) / peak
    e_fine = np.max(np.abs(fine[:m] - ref)) / peak
    assert FIRST_ORDER[0] <= e_coarse / e_fine <= FIRST_ORDER[1]
    assert np.max(np.abs(2 * fine[:m] - coarse[:m] - ref)) / peak <= \
        RICHARDSON_FRACTION * e_fine
    # the plant matters: the whole structure (perfect tracking) is far from it
    ideal = runs[4096.0].numerical["u"][:m]
    assert np.max(np.abs(ideal - ref)) / peak > 5 * e_coarse


def test_diverging_run_stops_at_the_first_sample_beyond_the_limit():
    from hid.simulation.rths_loop import DIVERGED

    hot = controller_from_dict({"schema": "hid.controller/1",
                                "feedback": {"num": [2000.0], "den": [1.0]}})
    res = simulate(transfer=TransferOptions(TS, hot, converters=False), structure=STRUCT,
                   ground_motion="sine:f=2,a=1,T=1")
    assert not res.stable and res.message.startswith("UNSTABLE")
    assert res.warnings[0] == res.message and res.diverged_at is not None
    x = res.histories["x_meas"]
    assert np.all(np.abs(x) < DIVERGED) and len(x) == round(res.diverged_at / res.h)
    assert np.isnan(res.J["J2"]) and res.summary()["stable"] is False
