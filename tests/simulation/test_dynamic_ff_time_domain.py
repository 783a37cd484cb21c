"""The designed dynamic force feedforward runs in the simulated controller: the tracking
error with and without it, from the time-domain runs, agrees with the frequency-domain
prediction.

The truth is written here with scipy.signal: the sampled closed loop as a state space
(the actuator with its spring, zero-order hold at the controller step; the P law with the
static ff_if term R F / Bl; the dynamic term (L / Bl) s H(s) F, H the Butterworth low-pass,
by Tustin's map), its frequency response T at the sine's frequency, and the steady-state
error ratio |1 - T_with| / |1 - T_without|."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from hid.models.electromagnetic import thesis_actuator
from hid.models.params import thesis_parameters
from hid.simulation.simulate import simulate

K, KP, DT = 1e4, 1000.0, 1e-3
DESIGN = {"kp": KP, "scheme": "ff_if", "stiffness": K}
#: the time-domain ratio (rms over whole cycles of the steady part) against the prediction
RATIO_RTOL = 2e-3
pytestmark = pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")


def no_delay_params():
    ps = thesis_parameters()
    for name in [n for n in ps.parameters if n.startswith("tau_")]:
        del ps.parameters[name]
    return ps


def predicted_error(f_hz, order=None, cutoff_hz=None):
    """|1 - x/r| of the sampled closed loop at f_hz (with the filter when given)."""
    a = thesis_actuator()
    m, c, k, Bl, L, R = a.m, a.c_m + a.K_d, a.k + K, a.Bl, a.L, a.R
    Ac = np.array([[0, 1, 0], [-k / m, -c / m, Bl / m], [0, -Bl / L, -R / L]])
    Ad, Bd, *_ = signal.cont2discrete((Ac, np.array([[0], [0], [1 / L]]), np.eye(3),
                                       np.zeros((3, 1))), DT, method="zoh")
    if order is None:
        Af, Bf, Cf, Df = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1))
    else:
        b, den = signal.butter(order, 2 * np.pi * cutoff_hz, analog=True)
        Af, Bf, Cf, Df, _ = signal.cont2discrete(
            signal.tf2ss(np.polymul([L / Bl, 0.0], b), den), DT, method="bilinear")
    g = -KP + (R / Bl + Df[0, 0]) * K              # u = g x + Cf w + Kp r, F = K x
    n = Af.shape[0]
    A = np.zeros((3 + n, 3 + n))
    A[:3, :3] = Ad + Bd @ np.array([[g, 0.0, 0.0]])
    A[:3, 3:] = Bd @ Cf
    A[3:, 0] = Bf[:, 0] * K
    A[3:, 3:] = Af
    B = np.r_[Bd[:, 0] * KP, np.zeros(n)][:, None]
    C = np.r_[1.0, np.zeros(2 + n)][None, :]
    _, T = signal.dfreqresp(signal.dlti(A, B, C, np.zeros((1, 1)), dt=DT),
                            w=[2 * np.pi * f_hz * DT])
    return float(np.abs(1 - T[0]))


@pytest.mark.parametrize("f_hz", [2.0, 5.0])
def test_tracking_error_ratio_matches_the_sampled_closed_loop(f_hz):
    res = simulate(no_delay_params(), design=DESIGN, reference=f"sine:a=0.001,f={f_hz},T=6",
                   gains={"dynamic_ff": "2@40"})
    c = res.summary()["dynamic_ff"]
    assert (c["order"], c["cutoff_hz"]) == (2, 40.0)
    want = predicted_error(f_hz, 2, 40.0) / predicted_error(f_hz)
    assert c["ratio"] == pytest.approx(want, rel=RATIO_RTOL)
    # each run on its own: the steady error of a sine of 1 mm is |1 - T| 1 mm / sqrt 2
    assert c["error_rms_with_m"] == pytest.approx(
        predicted_error(f_hz, 2, 40.0) * 1e-3 / np.sqrt(2), rel=RATIO_RTOL)
    assert c["error_rms_without_m"] == pytest.approx(
        predicted_error(f_hz) * 1e-3 / np.sqrt(2), rel=RATIO_RTOL)


def test_without_the_option_nothing_changes_and_the_hybrid_run_compares_too():
    plain = simulate(no_delay_params(), design=DESIGN, reference="sine:a=0.001,f=5,T=2")
    assert "dynamic_ff" not in plain.summary()
    hyb = simulate(thesis_parameters(), gains={"kp": 925.0, "k_i": 4900.0, "scheme": "ff_if",
                                               "dynamic_ff": "2@40"}, run={"duration": 4.0})
    base = simulate(thesis_parameters(), gains={"kp": 925.0, "k_i": 4900.0,
                                                "scheme": "ff_if"}, run={"duration": 4.0})
    c = hyb.summary()["dynamic_ff"]
    H0 = base.histories
    k = int(len(H0.x) * 0.5)
    want = float(np.sqrt(np.mean((H0.r[k:] - H0.x[k:]) ** 2)))
    assert c["error_rms_without_m"] == pytest.approx(want, rel=1e-9)
    assert not np.array_equal(hyb.histories.x, base.histories.x)


def test_cli_reports_the_comparison_and_refuses_a_bad_filter(tmp_path):
    import json

    from typer.testing import CliRunner

    from hid.cli.main import app
    from hid.io.paramfile import write_params

    runner = CliRunner()
    p = tmp_path / "p.toml"
    write_params(no_delay_params(), p)
    d = tmp_path / "d.toml"
    assert runner.invoke(app, ["design", str(p), "--stiffness", "1e4", "--scheme", "ff_if",
                               "--kp", "1000", "-o", str(d)]).exit_code == 0
    args = ["simulate", str(p), "--design", str(d), "--reference", "sine:a=0.001,f=5,T=4"]
    r = runner.invoke(app, [*args, "--set", "controller.dynamic_ff=2@40", "-o",
                            str(tmp_path / "a.mcap")])
    assert r.exit_code == 0, r.stderr
    assert "dynamic feedforward (Butterworth 2, 40 Hz): tracking error rms" in r.stderr
    r = runner.invoke(app, [*args, "--set", "controller.dynamic_ff=2@40", "-o",
                            str(tmp_path / "b.mcap"), "--json"])
    s = json.loads(r.stdout)
    assert s["dynamic_ff"]["ratio"] == pytest.approx(
        predicted_error(5.0, 2, 40.0) / predicted_error(5.0), rel=RATIO_RTOL)
    r = runner.invoke(app, [*args, "--set", "controller.dynamic_ff=9@x", "-o",
                            str(tmp_path / "c.mcap")])
    assert r.exit_code != 0 and "controller.dynamic_ff" in r.stderr
    assert "Traceback" not in r.stderr


def test_the_amplifier_limit_clips_the_sum_in_the_hybrid_run():
    g = {"kp": 925.0, "k_i": 4900.0, "scheme": "ff_if", "dynamic_ff": "2@40"}
    free = simulate(thesis_parameters(), gains=g, run={"duration": 3.0})
    u_max = 0.5 * float(np.max(np.abs(free.histories.u_coil)))
    res = simulate(thesis_parameters(), gains=g, run={"duration": 3.0},
                   actuator={"u_max": u_max})
    u = res.histories.u_coil
    assert np.max(np.abs(u)) <= u_max * (1 + 1e-12)
    assert np.mean(np.abs(u) >= u_max * (1 - 1e-12)) > 0.01        # it did saturate
    assert res.config.u_max == u_max
