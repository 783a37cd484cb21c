"""The vRTHS hybrid loop: perfect transfer gives J ~ 0, the critical delay is marginal in
time simulation, the batched loop equals the single one, controllers discretise right."""

from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
import pytest

from hid.errors import SchemaError
from hid.simulation import rths_stability as S
from hid.simulation import vrths as V
from hid.simulation.tfcontroller import controller_from_dict, read_controller
from hid.simulation.transfer_engine import run_loop, run_loop_batch

#: J of a perfect transfer system: RK4 at 4096 Hz against the exact (FOH) reference (%)
PERFECT_J = 1e-6
#: envelope growth over 6 s accepted as "marginal" at tau_cr (decay 0.88 at 0.97 tau_cr)
MARGINAL = 0.02


@pytest.fixture(scope="module")
def setup1():
    defn = V.load_definition()
    ctrl = read_controller(V.SAMPLE_CONTROLLER)
    model = V.CaseModel.build(defn, 1)
    return defn, ctrl, model


@pytest.fixture(scope="module")
def ag(setup1):
    return V.prepare_ground_motion(None, 0.4, setup1[2].h, 5.0)[0]


def test_ground_motion_is_scaled_and_padded(setup1, ag):
    from hid.datasets.ground_motion import el_centro

    h, gm = setup1[2].h, el_centro()
    pad = int(round(5.0 / h))
    assert np.all(ag[:pad] == 0) and np.all(ag[-pad:] == 0)
    # linear interpolation onto 4096 Hz: record samples that fall on the grid are kept
    for sec in (1, 5, 10):
        assert ag[pad + 4096 * sec] == pytest.approx(0.4 * gm.accel[50 * sec], rel=1e-12)
    assert 0.99 * 0.4 * gm.pga < np.max(np.abs(ag)) <= 0.4 * gm.pga
    assert len(ag) * h == pytest.approx(gm.duration + 10.0, abs=2 * h)


def test_perfect_transfer_system_gives_zero_j(setup1, ag):
    run = V.run_perfect(setup1[2], ag)
    for k in ("J1", "J2", "J3"):
        assert run.J[k] == 0.0
    for k in ("J4", "J5", "J6", "J7", "J8", "J9"):
        assert run.J[k] < PERFECT_J, (k, run.J[k])


def test_reference_response_against_lsim(setup1):
    from scipy import signal

    model = setup1[2]
    t = np.arange(4096) * model.h
    ag = np.sin(2 * np.pi * 3 * t) * np.minimum(t, 0.3)
    A, B = model.ref.ss()
    C = np.hstack([np.eye(3), np.zeros((3, 3))])
    _, y, _ = signal.lsim((A, B[:, :1], C, np.zeros((3, 1))), ag, t)
    np.testing.assert_allclose(model.reference_response(ag), y,
                               atol=1e-8 * np.max(np.abs(y)))


def _growth(setup, delay_samples: float) -> float:
    n = 4096 * 12
    kick = np.zeros(n)
    kick[:200] = 1e-4
    r = run_loop(replace(setup, delay_samples=delay_samples), kick)
    y = r.xm_meas
    return float(np.max(np.abs(y[4096 * 10:])) / np.max(np.abs(y[4096 * 4:4096 * 6])))


def test_loop_delay_margin_is_marginal_in_time_simulation(setup1):
    defn, ctrl, model = setup1
    s = V.loop_setup(model, ctrl, defn, V.Realism(converters=False, noise=False))
    tau = S.loop_delay_margin(s)
    base = s.delay_samples
    assert base == 1.0
    m = tau / model.h
    assert abs(_growth(s, base + m) - 1.0) < MARGINAL
    assert _growth(s, base + 0.97 * m) < 1.0 - 2 * MARGINAL
    assert _growth(s, base + 1.03 * m) > 1.0 + 2 * MARGINAL
    # eigenvalues of the closed loop (integer delays) bracket the same limit
    lo, hi = int(np.floor(base + m)), int(np.ceil(base + m))
    assert np.max(np.abs(np.linalg.eigvals(S.closed_loop_matrix(s, lo)))) < 1.0
    assert np.max(np.abs(np.linalg.eigvals(S.closed_loop_matrix(s, hi)))) > 1.0


def test_batched_loop_equals_single_loop(setup1):
    defn, ctrl, _ = setup1
    models = [V.CaseModel.build(defn, c) for c in (1, 3)] + [
        V.CaseModel.build(defn, 2, {"a3": 4.0, "b1": 430.0, "b2": 1.0e5, "ke": 1.2e6})]
    setups = [V.loop_setup(m, ctrl, defn, V.Realism()) for m in models]
    n = 6000
    rng = np.random.default_rng(2)
    xag = 1e-3 * np.sin(np.arange(n)[:, None] * 0.004 * np.arange(1, 4))
    nx, nf = 1e-5 * rng.standard_normal((n, 3)), rng.standard_normal((n, 3))
    batch = run_loop_batch(setups, xag.T, nx.T, nf.T)
    for i, s in enumerate(setups):
        one = run_loop(s, xag[:, i], nx[:, i], nf[:, i])
        # a batch is the engine once per setup: the single runs, bit for bit
        for a, b in ((one.xm_meas, batch[i].xm_meas), (one.fe_in, batch[i].fe_in),
                     (one.command, batch[i].command)):
            np.testing.assert_array_equal(a, b)


def test_tustin_and_zoh_blocks_match_python_control():
    h = 1 / 4096
    doc = {"schema": "hid.controller/1",
           "pre_compensator": {"num": [50.8316, 8570.397], "den": [1.0, 8570.397]},
           "feedback": {"num": [2.0, 95.0], "den": [1.0, 0.0], "method": "zoh"}}
    c = controller_from_dict(doc)
    pre, fb, ff = c.discrete(h)
    assert ff is None
    z = np.exp(1j * 2 * np.pi * np.array([1.0, 10.0, 100.0]) * h)
    for blk, ss, method in ((doc["pre_compensator"], pre, "tustin"),
                            (doc["feedback"], fb, "zoh")):
        ref = control.sample_system(control.tf(blk["num"], blk["den"]), h, method=method)
        want = np.array([ref(zi) for zi in z]).ravel()
        np.testing.assert_allclose(ss.freqresp(z), want, rtol=1e-9)


def test_static_gain_blocks_add_no_state():
    doc = {"schema": "hid.controller/1", "feedback": {"num": [0.0], "den": [1.0]},
           "feedforward": {"num": [3.0], "den": [2.0]}}
    pre, fb, ff = controller_from_dict(doc).discrete(1 / 4096)
    assert (pre.order, fb.order, ff.order) == (0, 0, 0)
    assert (pre.D[0, 0], fb.D[0, 0], ff.D[0, 0]) == (1.0, 0.0, 1.5)


@pytest.mark.parametrize("doc, words", [
    ({"schema": "hid.controller/1"}, "[feedback] block is required"),
    ({"schema": "x"}, "schema must be"),
    ({"schema": "hid.controller/1", "feedback": {"num": [1, 2, 3], "den": [1, 0]}},
     "improper"),
    ({"schema": "hid.controller/1", "feedback": {"num": ["a"], "den": [1]}}, "list of numbers"),
    ({"schema": "hid.controller/1", "feedback": {"num": [1], "den": [1], "method": "euler"}},
     "method"),
    ({"schema": "hid.controller/1", "feedback": {"num": [1], "den": [1]}, "gain": 3},
     "unknown key"),
])
def test_controller_file_errors_name_the_block(doc, words):
    with pytest.raises(SchemaError, match=words.replace("[", r"\[").replace("]", r"\]")):
        controller_from_dict(doc, "c.toml")


def test_saturation_is_counted_per_converter(setup1):
    from hid.simulation.rths_loop import LoopResult

    defn, ctrl, model = setup1
    s = V.loop_setup(model, ctrl, defn, V.Realism())
    top_f, top_x = 3.8 * s.force_v, 3.8 * s.disp_v
    n = 10
    fe = np.zeros(n)
    fe[[2, 5, 7]] = [top_f, -top_f, 0.999 * top_f]
    xm = np.zeros(n)
    xm[4] = -top_x
    res = LoopResult(xm, fe, fe, np.zeros(n), np.zeros(n), n)
    assert V.saturation_counts(res, s) == {"displacement": 1, "force": 2, "command": 0}
    assert V.saturation_counts(res, V.loop_setup(model, ctrl, defn, V.Realism.off())) == {}


def test_perturbations_follow_the_stated_spread():
    defn = V.load_definition()
    draws = V.perturbations(defn, 4000, seed=5)
    sd = defn["uncertainty"]
    nominal = {**defn["plant"], "ke": defn["specimen"]["ke"]}
    for k in ("a3", "b1", "b2", "ke"):
        v = np.array([d[k] for d in draws])
        # standard errors: sd / sqrt(n) for the mean, sd / sqrt(2 n) for the spread
        assert abs(v.mean() - nominal[k]) < 4 * sd[k] / np.sqrt(len(v))
        assert abs(v.std() / sd[k] - 1) < 4 / np.sqrt(2 * len(v))
    assert V.perturbations(defn, 3, seed=5) == draws[:3]


def test_user_ground_motion_file_in_m_s2(tmp_path):
    from hid.datasets.ground_motion import el_centro

    gm = el_centro()
    p = tmp_path / "record.csv"
    rows = zip(gm.time, gm.accel, strict=True)
    p.write_text("".join(f"{t:.2f},{float(a)!r}\n" for t, a in rows))
    h = 1 / 4096
    mine, _ = V.prepare_ground_motion(p, 0.4, h, 5.0)
    bundled, _ = V.prepare_ground_motion("elcentro", 0.4, h, 5.0)
    np.testing.assert_allclose(mine, bundled, rtol=1e-12, atol=1e-15)


def test_tracking_delay_matches_the_continuous_loop(setup1, ag):
    # J1 of the discrete loop against the phase delay of the continuous tracking loop
    # xm / d = GT Gc P / (1 + Gc P) at 2 Hz (El Centro's energy is at 1-4 Hz)
    defn, ctrl, model = setup1
    run = V.run_case(model, ctrl, ag, defn, V.Realism(converters=False, noise=False))
    f = 2.0
    w = 2 * np.pi * f
    P = model.plant.response(np.array([f]))[0]
    G = ctrl.feedback.freqresp_s(np.array([w]))[0]
    GT = ctrl.pre_compensator.freqresp_s(np.array([w]))[0]
    tau = -np.angle(GT * G * P / (1 + G * P)) / w
    assert abs(run.J["J1"] * 1e-3 - tau) < 1.5 * model.h
