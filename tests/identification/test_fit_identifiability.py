"""Structural identifiability verdicts for the examples of issue 3, and the small
Monte-Carlo check that the reported standard errors match the actual spread."""

import numpy as np
import pytest
from fit_helpers import noisy_frf, thesis

from hid.data.recording import Session
from hid.identification.fit import fit
from hid.identification.identifiability import analyse
from hid.identification.problem import DecayItem, FRFItem, Problem
from hid.models.params import thesis_parameters

F = np.geomspace(0.3, 60.0, 80)
FZ = np.geomspace(1.0, 500.0, 80)
VALUES = {n: v for n, v in thesis_parameters().values().items()}
#: Monte-Carlo runs in the test (the benchmark runs 200)
MC_RUNS = 30
#: ratio of the MC spread to the mean reported std: the sample std of 30 normal draws has
#: a relative std of 1/sqrt(58) = 0.13, so +-3 sigma
MC_RATIO = (0.6, 1.4)


def _prob(paths, masses=(), decays=0):
    rng = np.random.default_rng(0)
    act = thesis()
    items = []
    for p in paths:
        f = FZ if p == "ui_v" else F
        frf = noisy_frf(act, p, f, 0.0, rng, VALUES.get(f"tau_{p}", 0.0))
        items.append(FRFItem(frf, np.abs(frf.response) * 0.01, "variance"))
    for mass in masses:
        frf = noisy_frf(act, "ui_v", FZ, 0.0, rng, added_mass=mass)
        items.append(FRFItem(frf, np.abs(frf.response) * 0.01, "variance", mass))
    dec = [DecayItem(1.1, 9.54, 1e-3, 1e-3) for _ in range(decays)]
    prob = Problem("electromagnetic", items, dec, dict(VALUES))
    return prob, [n for n in prob.all_names()]


def test_current_mode_displacement_alone_fixes_only_three_ratios():
    prob, names = _prob(["xs_c"])
    res = analyse(prob, names)
    assert set(res.unmeasured) == {"K_d", "L", "R", "G_v"}
    assert set(res.unidentifiable) == {"m", "c_m", "k", "Bl", "G_c"}
    assert res.identifiable == ["tau_xs_c"]
    assert {c["name"] for c in res.combinations} >= {"Bl*G_c/m", "c_m/m", "k/m"}
    assert "Bl^2/m" not in {c["name"] for c in res.combinations}


def test_impedance_alone_cannot_separate_bl_from_m():
    prob, names = _prob(["ui_v"])
    res = analyse(prob, names)
    assert {"R", "L"} <= set(res.identifiable)
    assert {"m", "Bl"} <= set(res.unidentifiable)
    combos = {c["name"] for c in res.combinations}
    assert {"Bl^2/m", "k/m", "(c_m+K_d)/m"} <= combos
    pins = {s["measurement"]: s["pins"] for s in res.suggestions}
    added = pins["an impedance run with a known added mass (added_mass)"]
    assert {"m", "Bl", "k"} <= set(added)
    assert "m" in pins["a known moving mass m (weigh it)"] or \
        "Bl" in pins["a known moving mass m (weigh it)"]
    assert any("cannot separate" in e for e in res.explanations)


def test_added_mass_run_separates_bl_and_m():
    prob, names = _prob(["ui_v"], masses=[0.5])
    res = analyse(prob, names)
    assert {"m", "Bl", "k", "R", "L"} <= set(res.identifiable)
    assert set(res.unidentifiable) == {"c_m", "K_d"}   # only their sum (voltage mode)


def test_voltage_mode_without_r_leaves_the_overall_scale_open():
    """xs_v, is_v, xs_c and a decay fix every ratio, but scaling m, Bl, k, c, L, R, G_v
    together changes nothing: a known R (or an impedance curve) pins the scale."""
    prob, names = _prob(["xs_v", "is_v", "xs_c"], decays=1)
    res = analyse(prob, names)
    assert set(res.unidentifiable) == {"m", "c_m", "K_d", "k", "Bl", "L", "R", "G_v"}
    assert "G_c" in res.identifiable
    pins = {s["measurement"]: set(s["pins"]) for s in res.suggestions}
    assert pins["a known R (ohmmeter)"] == set(res.unidentifiable) - {"R"}
    res_r = analyse(prob, [n for n in names if n != "R"])
    assert not res_r.unidentifiable and not res_r.unmeasured


def test_xs_v_alone_determines_ratios_and_an_added_mass_run_pins_the_scale():
    prob, names = _prob(["xs_v"])
    res = analyse(prob, names)
    assert "G_v" in res.unidentifiable and res.unmeasured == ["G_c"]
    combos = {c["name"] for c in res.combinations}
    # three poles fix three symmetric functions of c/m, R/L, k/m, Bl^2/(mL): not each one
    assert "G_v*Bl/(m*L)" in combos and not {"k/m", "R/L"} & combos
    pins = {s["measurement"]: set(s["pins"]) for s in res.suggestions}
    assert {"m", "Bl", "G_v"} <= pins["an impedance run with a known added mass (added_mass)"]


def _mc_once(seed):
    rng = np.random.default_rng(seed)
    act = thesis()
    frfs = [noisy_frf(act, p, F, 0.02, rng, VALUES[f"tau_{p}"]) for p in ("xs_c", "is_c")]
    frfs += [noisy_frf(act, "ui_v", FZ, 0.005, rng, name="z0"),
             noisy_frf(act, "ui_v", FZ, 0.005, rng, added_mass=0.5, name="z1")]
    r = fit(Session(frfs=frfs), n_starts=1, fit_delays=True)
    return {n: (p.value, p.std) for n, p in r.params.parameters.items() if p.std}


@pytest.mark.parametrize("name", ["m", "k", "Bl", "L", "G_c", "tau_xs_c"])
def test_reported_std_agrees_with_monte_carlo_spread(name, mc_runs=[]):  # noqa: B006
    if not mc_runs:  # computed once for all parameters of this test
        mc_runs.extend(_mc_once(100 + i) for i in range(MC_RUNS))
    vals = np.array([r[name][0] for r in mc_runs])
    stds = np.array([r[name][1] for r in mc_runs])
    ratio = vals.std(ddof=1) / stds.mean()
    assert MC_RATIO[0] < ratio < MC_RATIO[1], ratio
    inside = np.abs(vals - VALUES[name]) < 1.96 * stds
    assert inside.mean() >= 0.8  # 95 % intervals: >= 80 % of 30 (binomial 3-sigma)


#: central differences of log(value) in log-parameters with step 1e-6: error ~ 1e-12
LOG_GRAD_ABS = 1e-8
#: a product of a few floats: round-off only
VALUE_REL = 1e-12


def test_combination_gradients_are_the_derivatives_of_their_values():
    """Each catalogued gradient is d log(value) / d log(parameter), by central differences,
    and the values are the named ratios (e.g. (c_m + K_d)/m = 11/2.275 for the thesis)."""
    from hid.identification.identifiability import COMBINATIONS, combination_value

    v = dict(VALUES, K_act=2e9, omega_a=180.0, c=11.0)
    assert combination_value("(c_m+K_d)/m", v) == pytest.approx(11.0 / 2.275, rel=VALUE_REL)
    assert combination_value("Bl^2/R", v) == pytest.approx(26.31 ** 2 / 3.58, rel=VALUE_REL)
    for name, grad in COMBINATIONS.items():
        g = grad(v)
        for p in g:
            up, dn = dict(v), dict(v)
            up[p], dn[p] = v[p] * np.exp(1e-6), v[p] * np.exp(-1e-6)
            num = (np.log(combination_value(name, up)) - np.log(combination_value(name, dn)))
            assert num / 2e-6 == pytest.approx(g[p], abs=LOG_GRAD_ABS), (name, p)
