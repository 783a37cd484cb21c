"""hid simulate --set controller.amplifier=current: the current-mode tracking test from the
command line and from a plan file, against the library call and against scipy.signal.dlsim
of the zero-order-hold closed loop written here.

Independent state space (as tests/simulation/test_current_tracking.py): the actuator with
the design's spring K inside the amplifier's PI loop, ``u = K_a (e + w_i q)``,
``e = G_c s - i``, ``q' = e``, ``K_a = 2 pi f_ic L - R``, ``w_i = 2 pi f_ia``, states
[x, x', i, q]; sampled at dt with a zero-order hold (scipy.signal.cont2discrete) and closed
on the samples by ``s = Kp_c (r - x)``. Its overshoot and steady-state ratio are computed
here by the step-response standard per edge: initial = the response before the edge,
final = the mean over the segment's last 10 %, overshoot = (peak - final) / (final -
initial), ratio = (final - initial) / command step, averaged over the edges.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import signal
from typer.testing import CliRunner

from hid.cli.main import app
from hid.io.paramfile import read_params, write_params
from hid.models.params import Parameter, thesis_parameters
from hid.models.specimens import Specimen
from hid.simulation.current_tracking import track_current_mode

runner = CliRunner()
SQUARE = "square:a=0.001,f=0.25,T=8"
K, KP_C, DT, F_IC, F_IA = 1e4, 10.0, 1e-3, 200.0, 20.0
#: the CLI's numbers against the library call's (a JSON round trip of the same floats)
SAME = 1e-9
#: overshoot (percentage points) and ratio (relative) against the dlsim loop's, computed
#: here: the two responses agree to round-off, the only difference is the code
OVERSHOOT_PTS, RATIO_REL = 1e-6, 1e-9
#: the ratio against the closed form Kp_c Bl G_c / (k + K + Kp_c Bl G_c): the segment's
#: last 10 % still rings (current mode has no back-EMF damping)
CLOSED_FORM_REL = 0.02


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A no-delay thesis parameter file with a PI current amplifier (f_ic, f_ia) and a
    design for a 1e4 N/m spring."""
    tmp = tmp_path_factory.mktemp("cmode")
    ps = thesis_parameters()
    for name in [n for n in ps.parameters if n.startswith("tau_")]:
        del ps.parameters[name]
    ps.parameters["f_ic"] = Parameter("f_ic", F_IC, "Hz")
    ps.parameters["f_ia"] = Parameter("f_ia", F_IA, "Hz")
    p, d = tmp / "params.toml", tmp / "design.toml"
    write_params(ps, p)
    r = runner.invoke(app, ["design", str(p), "--stiffness", str(K), "--scheme", "none",
                            "--kp", "1000", "-o", str(d)])
    assert r.exit_code == 0, r.stderr
    return p, d


def cmode(p, d, kp=KP_C, *more):
    return runner.invoke(app, ["simulate", str(p), "--design", str(d), "--reference", SQUARE,
                               "--kp", str(kp), "--set", "controller.amplifier=current",
                               *more])


def plant_ss(ps):
    """(A, B) of the actuator on the spring K inside the PI current amplifier, states
    [x, x', i, integral of the current error], written here from the thesis' model."""
    m, c, k, Bl, L, R, Gc = (ps[n] for n in ("m", "c_m", "k", "Bl", "L", "R", "G_c"))
    Ka, wi, kk = 2 * np.pi * F_IC * L - R, 2 * np.pi * F_IA, k + K
    A = np.array([[0, 1, 0, 0], [-kk / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + Ka) / L, Ka * wi / L], [0, 0, -1.0, 0]])
    return A, np.array([[0], [0], [Ka * Gc / L], [Gc]])


def dlsim_loop(ps, r):
    """x of the ZOH-sampled current-mode loop, by scipy.signal.dlsim."""
    A, B = plant_ss(ps)
    Cx = np.array([[1.0, 0, 0, 0]])
    phi, gam, *_ = signal.cont2discrete((A, B, Cx, np.zeros((1, 1))), DT, method="zoh")
    _, y, _ = signal.dlsim((phi - KP_C * gam @ Cx, KP_C * gam, Cx, np.zeros((1, 1)), DT), r)
    Bl, Gc, kk = ps["Bl"], ps["G_c"], ps["k"] + K
    return y[:, 0], KP_C * Bl * Gc / (kk + KP_C * Bl * Gc)


def step_standard(r, x):
    """(mean overshoot %, mean steady-state ratio) per edge, written here; a segment cut
    short by the record's end (the square wave's last sample) is no complete step."""
    e = list(np.nonzero(np.diff(r))[0] + 1)
    if r[0] != 0:
        e = [0, *e]
    over, ratio = [], []
    for a, b in zip(e, [*e[1:], len(r)], strict=True):
        if b - a < 0.5 * np.max(np.diff([*e, len(r)])):
            continue
        seg = x[a:b]
        x0, before = (x[a - 1], r[a - 1]) if a else (0.0, 0.0)
        final = seg[int(0.9 * len(seg)):].mean()
        peak = seg.max() if final > x0 else seg.min()
        over.append(100 * (peak - final) / (final - x0))
        ratio.append((final - x0) / (r[a] - before))
    return float(np.mean(over)), float(np.mean(ratio))


def test_cli_run_is_the_library_call_and_the_dlsim_loop(files):
    p, d = files
    r = cmode(p, d, KP_C, "--json")
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["mode"] == "current" and s["stable"] and s["kp_c"] == KP_C
    assert s["amplifier"] == "PI current loop, f_ic = 200 Hz, f_ia = 20 Hz"
    lib = track_current_mode(read_params(p), KP_C, SQUARE, DT, Specimen(K=K))
    got, want = s["tracking"], lib.metrics.to_dict()
    for key in ("overshoot_pct", "steady_state_ratio", "rise_time_s", "settling_time_s",
                "delay_s", "nrms_error_pct"):
        assert got[key] == pytest.approx(want[key], rel=SAME, abs=SAME), key
    x, closed_form = dlsim_loop(read_params(p), lib.r)
    assert np.max(np.abs(lib.x - x)) < 1e-12
    over, ratio = step_standard(lib.r, x)
    print(f"overshoot: hid {got['overshoot_pct']:.4f} %, dlsim {over:.4f} %; ratio: hid "
          f"{got['steady_state_ratio']:.5f}, dlsim {ratio:.5f}, closed form {closed_form:.5f}")
    assert got["overshoot_pct"] == pytest.approx(over, abs=OVERSHOOT_PTS)
    assert got["steady_state_ratio"] == pytest.approx(ratio, rel=RATIO_REL)
    assert got["steady_state_ratio"] == pytest.approx(closed_form, rel=CLOSED_FORM_REL)
    assert 50 < over < 100     # no back-EMF damping: a large overshoot, not a defaulted 0


def test_text_summary_and_the_plan_file_field(files, tmp_path):
    p, d = files
    r = cmode(p, d)
    assert r.exit_code == 0, r.stderr
    assert "stable tracking; overshoot" in r.stderr and "NRMS error" in r.stderr
    assert "PI current loop, f_ic = 200 Hz, f_ia = 20 Hz" in r.stderr
    assert "UNSTABLE" not in r.stderr
    plan = tmp_path / "plan.toml"
    plan.write_text(f'schema = "hid.plan/1"\n[actuator]\nparams = "{p}"\n[controller]\n'
                    f'design = "{d}"\namplifier = "current"\nkp = {KP_C}\n[excitation]\n'
                    f'reference = "{SQUARE}"\n')
    a = runner.invoke(app, ["simulate", str(plan), "--json"])
    b = cmode(p, d, KP_C, "--json")
    assert a.exit_code == 0, a.stderr
    assert json.loads(a.stdout)["tracking"] == json.loads(b.stdout)["tracking"]


def test_unstable_gain_says_unstable_and_exits_as_the_voltage_mode(files, tmp_path):
    p, d = files
    bad = cmode(p, d, 1e4)
    volt = runner.invoke(app, ["simulate", str(p), "--design", str(d), "--reference",
                               "square:a=0.001,f=0.25,T=2", "--kp", "1e7", "-o",
                               str(tmp_path / "u.mcap")])
    assert "UNSTABLE" in volt.stderr
    assert bad.exit_code == volt.exit_code and "Traceback" not in bad.stderr
    assert "UNSTABLE tracking" in bad.stderr and "UNSTABLE: the sampled current-mode" \
        in bad.stderr
    s = json.loads(cmode(p, d, 1e4, "--json").stdout)
    assert s["stable"] is False and s["spectral_radius"] > 1
    assert s["tracking"]["overshoot_pct"] is None     # no step response to speak of


@pytest.mark.parametrize("args", [["--ground-motion", "elcentro"], []])
def test_a_hybrid_run_in_current_mode_is_refused_in_one_line(files, tmp_path, args):
    p, d = files
    r = runner.invoke(app, ["simulate", str(p), "--design", str(d), *args, "--kp", "10",
                            "--set", "controller.amplifier=current", "-o",
                            str(tmp_path / "run.mcap")])
    assert r.exit_code == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "controller.amplifier" in lines[0]
    assert "tracking test only" in lines[0] and "--reference" in lines[0]
    assert not (tmp_path / "run.mcap").exists()


def test_run_file_and_a_wrong_value_are_refused(files, tmp_path):
    p, d = files
    r = cmode(p, d, KP_C, "-o", str(tmp_path / "run.mcap"))
    assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "leave out -o" in r.stderr and not (tmp_path / "run.mcap").exists()
    r = runner.invoke(app, ["simulate", str(p), "--reference", SQUARE, "--set",
                            "controller.amplifier=amps"])
    assert r.exit_code == 2 and "must be voltage or current" in r.stderr
    r = cmode(p, d, KP_C, "--set", "limits.voltage=10")
    assert r.exit_code == 2 and "does not model limits.voltage" in r.stderr


def test_the_library_result_refuses_a_run_file_in_one_clear_error(tmp_path):
    from hid.errors import SimulationError
    from hid.models.params import thesis_parameters
    from hid.simulation.current_tracking import track_current_mode

    ps = thesis_parameters()
    ps.set("f_ic", 200.0)
    res = track_current_mode(ps, 10.0, "square:a=0.001,f=0.25,T=4")
    with pytest.raises(SimulationError, match="current-mode tracking run records"):
        res.write(tmp_path / "run.mcap")
    assert not (tmp_path / "run.mcap").exists()


def test_a_design_with_feedforward_says_it_is_not_applied(files, tmp_path):
    p, _ = files
    d = tmp_path / "ff.toml"
    r = runner.invoke(app, ["design", str(p), "--stiffness", str(K), "--scheme", "ff_if",
                            "--kp", "1000", "-o", str(d)])
    assert r.exit_code == 0, r.stderr
    r = cmode(p, d)
    assert r.exit_code == 0, r.stderr
    assert "ff_if feedforward (coil volts) is not applied in current mode" in r.stderr
    assert "not applied" not in cmode(p, files[1]).stderr       # scheme none: no warning


def _dlsim_peaks(ps, r):
    """Peak |x| and |i| of the ZOH-sampled current-mode loop, by scipy.signal.dlsim."""
    A, B = plant_ss(ps)
    C, D = np.eye(4), np.zeros((4, 1))
    phi, gam, *_ = signal.cont2discrete((A, B, C, D), DT, method="zoh")
    _, y, _ = signal.dlsim((phi - KP_C * gam @ C[:1], KP_C * gam, C, D, DT), r)
    return float(np.max(np.abs(y[:, 0]))), float(np.max(np.abs(y[:, 2])))


@pytest.mark.parametrize("quantity", ["current", "stroke"])
def test_a_run_past_the_rigs_current_or_stroke_says_limit(files, tmp_path, quantity):
    p, _ = files
    lib = track_current_mode(read_params(p), KP_C, SQUARE, DT, Specimen(K=K))
    x_peak, i_peak = _dlsim_peaks(read_params(p), lib.r)
    peak = {"current": i_peak, "stroke": x_peak}[quantity]
    for factor, passed in ((0.9, True), (1.1, False)):
        ps = read_params(p)
        ps.limits = {quantity: factor * peak, "voltage": 60.0}
        q = tmp_path / f"{quantity}_{factor}.toml"
        write_params(ps, q)
        dq = tmp_path / f"design_{quantity}_{factor}.toml"       # made for this file
        r = runner.invoke(app, ["design", str(q), "--stiffness", str(K), "--scheme", "none",
                                "--kp", "1000", "-o", str(dq)])
        assert r.exit_code == 0, r.stderr
        r = cmode(q, dq, KP_C, "--json")
        assert r.exit_code == 0, r.stderr
        ex = json.loads(r.stdout)["limits_exceeded"]
        assert ("LIMIT" in r.stderr) == passed and bool(ex) == passed
        assert "voltage limit(s) are not checked in current mode" in r.stderr
        if passed:
            assert ex[0]["quantity"] == quantity
            assert ex[0]["peak"] == pytest.approx(peak, rel=1e-9)   # against dlsim's


def test_the_plans_current_limit_is_checked_over_the_parameter_files(files, tmp_path):
    """limits.current of the plan (--set) is checked against the run's coil current, and
    takes the place of the parameter file's: LIMIT with it 10 % under the dlsim peak,
    none 10 % over, even when the file's own limit is under the peak."""
    p, d = files
    lib = track_current_mode(read_params(p), KP_C, SQUARE, DT, Specimen(K=K))
    _, i_peak = _dlsim_peaks(read_params(p), lib.r)
    ps = read_params(p)
    ps.limits = {"current": 0.5 * i_peak}
    q = tmp_path / "tight.toml"
    write_params(ps, q)
    dq = tmp_path / "design_tight.toml"                          # made for this file
    r = runner.invoke(app, ["design", str(q), "--stiffness", str(K), "--scheme", "none",
                            "--kp", "1000", "-o", str(dq)])
    assert r.exit_code == 0, r.stderr
    for file, des, factor, passed in ((p, d, 0.9, True), (p, d, 1.1, False),
                                      (q, dq, 1.1, False)):
        r = cmode(file, des, KP_C, "--json", "--set", f"limits.current={factor * i_peak!r}")
        assert r.exit_code == 0, r.stderr
        ex = json.loads(r.stdout)["limits_exceeded"]
        assert ("LIMIT" in r.stderr) == passed and bool(ex) == passed
        if passed:
            assert ex[0]["quantity"] == "current"
            assert ex[0]["peak"] == pytest.approx(i_peak, rel=1e-9)
