"""The compiled engine of the transfer-system loop (hid.simulation.transfer_engine) against
a per-sample loop written here from the block equations (real state space, no modes), on
the vRTHS benchmark's case 1: converters, noise, whole and fractional force delays,
divergence, and batches of unlike setups."""

from dataclasses import replace

import numpy as np
import pytest

from hid.simulation import vrths as V
from hid.simulation.rths_loop import CHECK_EVERY, DIVERGED
from hid.simulation.rths_stability import loop_setup_radius
from hid.simulation.transfer_engine import run_loop, run_loop_batch

#: real state space and modes are two roundings of one recurrence (sample controller:
#: 1.4e-12 of the peak over 12 s was measured)
RTOL = 1e-10
N = 4096 * 3
CHANNELS = ("xm_meas", "fe_meas", "fe_in", "target", "command")


def _convert(x, scale, conv):
    v = np.clip(x / scale, -conv.range_v, conv.range_v)
    return np.round(v / conv.lsb) * conv.lsb * scale


def reference_loop(s, xag1, nx, nf):
    """The loop of the rths_loop docstring, sample by sample, in plain state space."""
    blocks = {k: getattr(s, k) for k in ("plant", "numerical", "pre", "feedback",
                                         "feedforward") if getattr(s, k) is not None}
    z = {k: np.zeros(b.order) for k, b in blocks.items()}
    m = int(np.floor(s.delay_samples + 1e-12))
    alpha = s.delay_samples - m
    fe_hist = np.zeros(len(xag1) + m + 2)     # fe_hist[k + m + 1] = fe~_k
    out = {c: np.empty(len(xag1)) for c in CHANNELS}

    def y(name, u=0.0):
        b = blocks[name]
        return b.C @ z[name] + b.D[:, 0] * u

    for k in range(len(xag1)):
        xm, fe = y("plant")
        xmm, fem = xm + nx[k], fe + nf[k]
        if s.converters is not None:
            xmm, fem = _convert(xmm, s.disp_v, s.converters), _convert(fem, s.force_v,
                                                                       s.converters)
        d = xag1[k] + y("numerical")[0]
        r = y("pre", d)[0]
        e = r - xmm
        u = y("feedback", e)[0] + (y("feedforward", r)[0] if "feedforward" in blocks else 0)
        if s.converters is not None:
            u = _convert(u, s.disp_v, s.converters)
        fe_hist[k + m + 1] = fem
        fin = (1 - alpha) * fe_hist[k + 1] + alpha * fe_hist[k]
        for name, inp in (("plant", u), ("numerical", fin), ("pre", d), ("feedback", e),
                          ("feedforward", r)):
            if name in blocks:
                b = blocks[name]
                z[name] = b.A @ z[name] + b.B[:, 0] * inp
        for c, v in zip(CHANNELS, (xmm, fem, fin, d, u), strict=True):
            out[c][k] = v
    return out


@pytest.fixture(scope="module")
def case1():
    defn = V.load_definition()
    model = V.CaseModel.build(defn, 1)
    ag, _ = V.prepare_ground_motion(None, 0.4, model.h, 5.0)
    ag = ag[4096 * 5:4096 * 5 + N]            # the strong motion, without the padding
    return defn, model, ag, V.read_controller(V.SAMPLE_CONTROLLER)


def _prepared(case1, realism):
    defn, model, ag, ctrl = case1
    return V._prepare(model, ctrl, ag, defn, realism, 3)


def _compare(res, ref, lsb_x=None):
    assert res.stopped_at == N
    for c in CHANNELS:
        a, b = getattr(res, c), ref[c]
        err = np.abs(a - b)
        assert np.max(err) <= RTOL * np.max(np.abs(b)) or (
            # quantised channels: a value at a rounding threshold may land one step over
            lsb_x is not None and np.sum(err > RTOL * np.max(np.abs(b))) <= 3), c


@pytest.mark.parametrize("delay", [1.0, 1.4, 0.0, 3.75])
def test_engine_equals_the_state_space_loop_without_converters(case1, delay):
    p = _prepared(case1, V.Realism(converters=False))
    s = replace(p.setup, delay_samples=delay)
    res = run_loop(s, p.x_ag[:, 0], p.noise_x, p.noise_f)
    _compare(res, reference_loop(s, p.x_ag[:, 0], p.noise_x, p.noise_f))


def test_engine_equals_the_state_space_loop_with_converters_and_noise(case1):
    p = _prepared(case1, V.Realism())
    s = p.setup
    assert s.converters is not None and p.noise_x is not None
    res = run_loop(s, p.x_ag[:, 0], p.noise_x, p.noise_f)
    ref = reference_loop(s, p.x_ag[:, 0], p.noise_x, p.noise_f)
    # the channels are quantised: every A/D value is a whole number of steps
    steps = ref["xm_meas"] / (s.converters.lsb * s.disp_v)
    assert np.max(np.abs(steps - np.round(steps))) < 1e-6
    _compare(res, ref, lsb_x=s.converters.lsb * s.disp_v)


def test_a_diverging_loop_stops_at_the_check_and_is_nan_after(case1):
    p = _prepared(case1, V.Realism(converters=False, noise=False))
    s = replace(p.setup, delay_samples=300.0)     # the delay margin is 39.5 samples
    assert loop_setup_radius(s) > 1.0005
    xag = np.r_[p.x_ag[:, 0], np.zeros(4096 * 5)]
    res = run_loop(s, xag)
    assert res.diverged
    k = res.stopped_at
    assert (k + 1) % CHECK_EVERY == 0
    ref = reference_loop(s, xag[:k + 1], np.zeros(k + 1), np.zeros(k + 1))
    xm_true = ref["xm_meas"]            # no noise, no converters: the plant's output
    assert abs(xm_true[k]) >= DIVERGED
    # the check before it passed: |xm| was still below the limit there
    assert abs(xm_true[k - CHECK_EVERY]) < DIVERGED
    assert np.isnan(res.xm_meas[k:]).all() and np.isfinite(res.xm_meas[:k]).all()


def test_a_batch_is_each_run_by_the_engine_even_for_unlike_setups(case1):
    defn, model, ag, ctrl = case1
    models = [model, V.CaseModel.build(defn, 3), V.CaseModel.build(
        defn, 2, {"a3": 4.0, "b1": 430.0, "b2": 1.0e5, "ke": 1.2e6})]
    preps = [V._prepare(m, ctrl, ag, defn, V.Realism(), i) for i, m in enumerate(models)]
    setups = [p.setup for p in preps]
    setups[2] = replace(setups[2], delay_samples=2.5, converters=None)
    xag = np.array([p.x_ag[:, 0] for p in preps])
    nx, nf = np.array([p.noise_x for p in preps]), np.array([p.noise_f for p in preps])
    batch = run_loop_batch(setups, xag, nx, nf)
    for i, s in enumerate(setups):
        one = run_loop(s, xag[i], nx[i], nf[i])
        for c in CHANNELS:
            np.testing.assert_array_equal(getattr(batch[i], c), getattr(one, c))
    ref = reference_loop(setups[2], xag[2], nx[2], nf[2])
    _compare(batch[2], ref)


def test_bad_inputs_are_refused_with_the_argument_named(case1):
    from hid.errors import SimulationError

    p = _prepared(case1, V.Realism())
    with pytest.raises(SimulationError, match="noise_f: .* one value per sample"):
        run_loop(p.setup, p.x_ag[:, 0], p.noise_x, p.noise_f[:-1])
    with pytest.raises(SimulationError, match="delay_samples = -1"):
        run_loop(replace(p.setup, delay_samples=-1.0), p.x_ag[:, 0])
