"""Synthetic lab data against independent truths: analytic decays, model FRFs, scipy lsim."""

import numpy as np
import pytest
from scipy import integrate, signal

from hid.datasets.synth import (
    NoiseLevels,
    Run,
    SynthPlan,
    channel_delays,
    delay_warnings,
    synthesize,
)
from hid.datasets.synth_sim import simulate_foh, simulate_nonlinear
from hid.models.electromagnetic import EMActuator
from hid.models.params import thesis_parameters

#: exact simulation vs closed forms: only floating-point round-off remains
EXACT_REL = 1e-9
#: delays estimated from noise-free phase: round-off in the per-line ratios only
DELAY_ABS = 1e-9  # s
#: with zero force the substep integrator is the exact linear one: round-off only
NONLINEAR_REL = 1e-9
#: second-order substep integrator (10 substeps per ms) on a 4 mm Duffing decay
DUFFING_REL = 1e-4
#: smoothed Coulomb friction (tanh, v_s = 0.1 mm/s) vs the ideal 4 F/k loss per cycle
COULOMB_REL = 0.02


def _params(tau_is=1.3e-3, tau_xs=2.0e-3, tau_xi=None):
    ps = thesis_parameters()
    for letter in "cv":
        ps.set(f"tau_is_{letter}", tau_is, status="known")
        ps.set(f"tau_xs_{letter}", tau_xs, status="known")
    ps.set("tau_xi_v", tau_xs - tau_is if tau_xi is None else tau_xi, status="known")
    return ps


def _quiet(runs, fs=1000.0):
    return SynthPlan(fs, runs, [], noise=None)


@pytest.mark.parametrize("offset", [2e-3, -3.5e-3])
def test_decay_is_the_analytic_damped_sinusoid(offset):
    ps = _params()
    rec = synthesize(ps, _quiet([Run("d", "current-off", "decay", 6.0, offset=offset)])
                     ).recordings[0]
    m, c, k = ps["m"], ps["c_m"], ps["k"]
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta ** 2)
    d_x = channel_delays(ps, "voltage")[1]
    t = np.clip(rec.time - d_x, 0.0, None)  # the LVDT shows the held offset before release
    x = offset * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    np.testing.assert_allclose(rec["displacement"], x, rtol=0, atol=EXACT_REL * abs(offset))
    assert rec.channel("displacement").original_unit == "in"
    assert rec.metadata["synthetic"] is True


def _line_ratio(rec, out):
    per = int(round(rec.metadata["period_s"] * rec.fs))
    lines = np.round(np.array(rec.metadata["lines_hz"]) * per / rec.fs).astype(int)
    Y = np.fft.rfft(rec[out][-per:])[lines]
    S = np.fft.rfft(rec["stimulus"][-per:])[lines]
    return np.array(rec.metadata["lines_hz"]), Y / S


@pytest.mark.parametrize("mode,paths", [("voltage", {"displacement": "xs_v", "current": "is_v"}),
                                        ("current", {"displacement": "xs_c", "current": "is_c"})])
def test_multisine_line_ratios_equal_the_model(mode, paths):
    ps = _params()
    rec = synthesize(ps, _quiet([Run("ms", mode, "multisine", period=2.0, n_periods=3,
                                     f_hi=60.0)])).recordings[0]
    act = EMActuator.from_params(ps)
    for out, path in paths.items():
        f, ratio = _line_ratio(rec, out)
        np.testing.assert_allclose(ratio, act.response(path, f), rtol=EXACT_REL)
    assert np.sqrt(np.mean(rec["displacement"] ** 2)) == pytest.approx(1.5e-3, rel=EXACT_REL)


def _delay_fit(f, ratio, model_no_delay):
    w = 2 * np.pi * f
    phase = np.unwrap(np.angle(ratio / model_no_delay))
    return -np.sum(w * phase) / np.sum(w ** 2)


def test_channel_delays_recover_the_path_delays():
    ps = _params(tau_is=1.3e-3, tau_xs=2.05e-3)
    rec = synthesize(ps, _quiet([Run("ms", "voltage", "multisine", period=2.0, n_periods=2,
                                     f_hi=80.0)])).recordings[0]
    act = EMActuator.from_params(ps)
    f, xs = _line_ratio(rec, "displacement")
    _, is_ = _line_ratio(rec, "current")
    assert _delay_fit(f, xs, act.response("xs_v", f, delay=False)) == pytest.approx(
        2.05e-3, abs=DELAY_ABS)
    assert _delay_fit(f, is_, act.response("is_v", f, delay=False)) == pytest.approx(
        1.3e-3, abs=DELAY_ABS)
    assert _delay_fit(f, xs / is_, act.response("xi_v", f, delay=False)) == pytest.approx(
        0.75e-3, abs=DELAY_ABS)


def test_inconsistent_xi_delay_is_warned_in_the_session():
    ps = _params(tau_is=1.5e-3, tau_xs=2.0e-3, tau_xi=1.0e-3)
    s = synthesize(ps, _quiet([]))
    assert len(delay_warnings(ps)) == 1
    assert "tau_xi_v" in s.metadata["warnings"][0]
    assert delay_warnings(_params()) == []


def test_foh_simulation_matches_scipy_lsim_with_fractional_delays():
    act = EMActuator.from_params(thesis_parameters())
    A, B, C, D = act.state_space("voltage")
    dt = 1e-3
    u = np.random.default_rng(3).normal(size=1200) * 0.01
    delays = [0.0, 0.37e-3, 1.71e-3, 2.0e-3]
    y = simulate_foh(A, B[:, 0], C, D[:, 0], u, dt, delays=delays)
    # oracle: scipy's FOH lsim of the delayed input on a grid 100x finer (delays on it)
    t = np.arange(len(u)) * dt
    tf = np.arange(0, t[-1], dt / 100)
    sys = signal.StateSpace(A, B[:, :1], C, D[:, :1])
    _, yf, _ = signal.lsim(sys, np.interp(tf, t, u), tf, interp=True)
    for j, d in enumerate(delays):
        ref = np.interp(t[:-3] - d, tf, yf[:, j], left=0.0)
        np.testing.assert_allclose(y[j, :-3], ref, rtol=0, atol=EXACT_REL * np.max(abs(ref)))


@pytest.mark.parametrize("mode", ["current", "voltage"])
def test_nonlinear_solver_reduces_to_the_exact_linear_one(mode):
    act = EMActuator.from_params(thesis_parameters())
    A, B, C, D = act.state_space(mode)
    u = np.random.default_rng(4).normal(size=800) * 0.005
    lin = simulate_foh(A, B[:, 0], C, D[:, 0], u, 1e-3, delays=[0.0, 0.0, 0.0, 1.2e-3])
    nl = simulate_nonlinear(A, B, C, D, u, 1e-3, lambda x, v: 0.0,
                            delays=[0.0, 0.0, 0.0, 1.2e-3])
    scale = np.max(np.abs(lin), axis=1, keepdims=True)
    assert np.all(np.abs(nl - lin) < NONLINEAR_REL * scale)


def test_coulomb_friction_decay_loses_4F_over_k_per_cycle():
    ps = _params()
    ps.set("c_m", 0.0, status="known")  # friction alone: a linear envelope
    fc = 0.05
    plan = SynthPlan(1000.0, [Run("d", "current-off", "decay", 3.0, offset=3e-3)], [],
                     noise=None, coulomb_friction=fc)
    x = synthesize(ps, plan).recordings[0]["displacement"]
    peaks = signal.find_peaks(x)[0]
    drops = -np.diff(x[peaks[:4]])
    np.testing.assert_allclose(drops, 4 * fc / ps["k"], rtol=COULOMB_REL)


def _upward_crossings(t, x):
    i = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


def test_cubic_stiffening_gives_the_duffing_period():
    """Undamped m x'' + k x + k3 x^3 = 0 from rest at A: T = 4 int_0^pi/2 dth / sqrt(...)."""
    ps = _params()
    ps.set("c_m", 0.0, status="known")
    amp, k3 = 4e-3, 5e6
    plan = SynthPlan(1000.0, [Run("d", "current-off", "decay", 5.0, offset=amp)], [],
                     noise=None, cubic_stiffness=k3)
    rec = synthesize(ps, plan).recordings[0]
    m, k = ps["m"], ps["k"]
    T = 4 * integrate.quad(lambda th: 1 / np.sqrt((k + 0.5 * k3 * amp**2 * (1 + np.sin(th)**2))
                                                  / m), 0, np.pi / 2)[0]
    tc = _upward_crossings(rec.time, rec["displacement"])
    assert (tc[-1] - tc[0]) / (len(tc) - 1) == pytest.approx(T, rel=DUFFING_REL)
    assert T < 2 * np.pi * np.sqrt(m / k) * 0.9  # the stiffening is large enough to matter
    assert np.max(rec["displacement"][100:]) == pytest.approx(amp, rel=DUFFING_REL)


def test_seeds_are_reproducible_and_distinct():
    ps = thesis_parameters()
    plan = SynthPlan(1000.0, [Run("r", "voltage", "random", 2.0)], [], NoiseLevels())
    a, b, c = (synthesize(ps, plan, seed=s).recordings[0] for s in (5, 5, 6))
    for role in ("stimulus", "current", "displacement"):
        np.testing.assert_array_equal(a[role], b[role])
        assert not np.array_equal(a[role], c[role])


#: sample std of 10 000 noise samples: relative std 1/sqrt(2 n) = 0.7 %, so 5 % is 7 sigma
#: (the LVDT's 0.25 um quantisation adds ~1e-4 relative to the 5 um noise)
NOISE_STD_REL = 0.05
#: displacement / (0.0254 m/in * 1e-5 in) is an integer up to float64 round-off
LSB_COUNT_ABS = 1e-6


def test_noise_levels_and_lvdt_resolution():
    noise = NoiseLevels(stimulus=1e-4, current=2e-3, displacement=5e-6, lvdt_lsb=1e-5)
    ps = thesis_parameters()
    run = [Run("d", "current-off", "decay", 10.0, offset=1e-3)]
    quiet = synthesize(ps, _quiet(run)).recordings[0]
    noisy = synthesize(ps, SynthPlan(1000.0, run, [], noise)).recordings[0]
    for role, std in (("stimulus", 1e-4), ("current", 2e-3), ("displacement", 5e-6)):
        assert np.std(noisy[role] - quiet[role]) == pytest.approx(std, rel=NOISE_STD_REL)
    counts = noisy["displacement"] / 0.0254 / 1e-5
    np.testing.assert_allclose(counts, np.round(counts), atol=LSB_COUNT_ABS)


def test_bad_run_is_a_schema_error():
    from hid.errors import SchemaError

    with pytest.raises(SchemaError, match="decay"):
        synthesize(thesis_parameters(), _quiet([Run("bad", "voltage", "decay")]))
    ps = _params(tau_is=2e-3, tau_xs=1e-3)
    with pytest.raises(SchemaError, match="tau_xs_c"):
        synthesize(ps, _quiet([Run("m", "current", "multisine", period=1.0, n_periods=1)]))


def test_extended_coil_impedance_and_its_time_series_limit():
    from hid.datasets.synth import ImpedanceRun
    from hid.errors import SchemaError

    ps = thesis_parameters()
    ps.set("L2", 0.02, status="known")
    ps.set("R2", 15.0, status="known")
    plan = SynthPlan(1000.0, [], [ImpedanceRun("z", 0.0, n_lines=50)], noise=None)
    z = synthesize(ps, plan).frfs[0]
    s = 2j * np.pi * z.freq_hz
    a = EMActuator.from_params(ps)
    expect = (a.R + a.L * s + a.R2 * a.L2 * s / (a.R2 + a.L2 * s)
              + a.Bl ** 2 * s / (a.m * s ** 2 + a.c * s + a.k))
    np.testing.assert_allclose(z.response, expect, rtol=EXACT_REL)
    with pytest.raises(SchemaError, match="extended coil"):
        synthesize(ps, _quiet([Run("v", "voltage", "random", 1.0)]))
    rec = synthesize(ps, _quiet([Run("c", "current", "random", 1.0)])).recordings[0]
    assert rec.n_samples == 1000  # current mode does not involve the coil


def test_plain_impedance_equals_the_closed_form():
    from hid.datasets.synth import ImpedanceRun

    ps = thesis_parameters()
    plan = SynthPlan(1000.0, [], [ImpedanceRun("z", 8.017e-3, n_lines=60)], noise=None)
    z = synthesize(ps, plan).frfs[0]
    s = 2j * np.pi * z.freq_hz
    a = EMActuator.from_params(ps)
    expect = a.R + a.L * s + a.Bl ** 2 * s / ((a.m + 8.017e-3) * s ** 2 + a.c * s + a.k)
    np.testing.assert_allclose(z.response, expect, rtol=EXACT_REL)
