"""The recommended loop is never handed out unstable without UNSTABLE (issue 11).

Truths used here, independent of the design's own analysis: eigenvalues of the closed
loop (hid.models.loop, its state matrix), the Routh derivation of eq 6.10 written out
below, and the simulation's exact sampled hybrid loop (hid.simulation: ZOH, the
fractional delay, the integrator) whose one-step map's spectral radius decides
stability — the design analyses a continuous loop with Pade sections instead.
"""

import itertools
from dataclasses import replace

import numpy as np
import pytest

from hid.design.design import design
from hid.design.gain_limits import kp_limits
from hid.errors import DesignError
from hid.models import thesis_actuator, thesis_parameters
from hid.models.loop import closed_loop_matrix
from hid.models.nonlinear import LinearSpecimen
from hid.models.specimens import spring
from hid.models.structure import LB_PER_IN, LB_S2_PER_IN, LB_S_PER_IN, chain, thesis_structure
from hid.simulation.controller import ControllerSpec
from hid.simulation.hybrid import spectral_radius
from hid.simulation.integrators import integrator
from hid.simulation.simulate import build_loop

ACT = thesis_actuator()
PS = thesis_parameters()
STEP = 0.02          # relative step either side of a bound for the eigenvalue checks
RADIUS_TOL = 1e-9    # |z| above 1 + this is unstable (round-off of the eigensolve)
SIM_DT = 2e-4        # controller step of the "continuous" truth when the design has none


def max_real(A):
    return float(np.max(np.linalg.eigvals(A).real))


# -- eq 6.10 / 6.11: FF_x with a stiffness error E_F ---------------------------------

@pytest.mark.parametrize("E_F", [0.2, 0.5, 0.9, 1.0, 1.5, 2.0, 5.0])
@pytest.mark.parametrize("K", [0.0, 2e3, 1e4])
def test_ff_x_bounds_of_eq_6_10_against_eigenvalues(E_F, K):
    """Eq 6.10's cubic L m s^3 + (cL + mR) s^2 + (cR + kL + Bl^2) s + (1 - E_F) k R +
    Bl Kp (k the total stiffness) is stable for (E_F - 1) k R / Bl < Kp < (a2 a1 / a3 -
    (1 - E_F) k R) / Bl (Routh, derived here); the eigenvalues agree either side."""
    m, c, k, L, R, Bl = ACT.m, ACT.c, ACT.k + K, ACT.L, ACT.R, ACT.Bl
    a3, a2, a1, a00 = m * L, c * L + m * R, c * R + k * L + Bl ** 2, (1 - E_F) * k * R
    lo, hi = max(0.0, -a00 / Bl), (a2 * a1 / a3 - a00) / Bl
    gl = kp_limits(ACT, "ff_x", K, error_factor=E_F)
    assert float(gl.kp_max) == pytest.approx(hi, rel=1e-12)
    if E_F > 1:
        assert float(gl.kp_min) == pytest.approx((E_F - 1) * k * R / Bl, rel=1e-12)  # eq 6.11
    else:
        assert np.isnan(gl.kp_min)
    for kp, stable in ((hi * (1 - STEP), True), (hi * (1 + STEP), False),
                       (max(lo, 1.0) * (1 + STEP), True)):
        assert (max_real(closed_loop_matrix(ACT, kp, "ff_x", spring(K), E_F)) < 0) is stable
    if lo > 0:
        assert max_real(closed_loop_matrix(ACT, lo * (1 - STEP), "ff_x", spring(K), E_F)) > 0


def test_stiffness_estimate_sets_E_F_for_the_thesis_whole_spring():
    """Fig 6.7's over-compensation E_F = 5: with the structure's spring (which holds the
    actuator's suspension) as the specimen, E_F = K_e/K and Kp_min = (K_e - K) R/Bl."""
    st = thesis_structure()
    K = st.physical_stiffness
    r = design(PS, None, structure=st, scheme="ff_x", stiffness_estimate=5 * K)
    d = r.schemes["ff_x"]
    assert d.kp_min == pytest.approx(4 * K * ACT.R / ACT.Bl, rel=1e-12)
    whole = replace(ACT, k=0.0)
    for kp, stable in ((d.kp_min * (1 - STEP), False), (d.kp, True)):
        assert (max_real(closed_loop_matrix(whole, kp, "ff_x", spring(K), 5.0)) < 0) is stable
    assert r.stiffness_ff == pytest.approx(5 * K)


def test_stiffness_estimate_with_a_specimen_on_top_of_the_suspension():
    K, K_e = 1e4, 3e4
    d = design(PS, K, scheme="ff_x", stiffness_estimate=K_e).schemes["ff_x"]
    E_F = (ACT.k + K_e) / (ACT.k + K)
    assert d.kp_min == pytest.approx((E_F - 1) * (ACT.k + K) * ACT.R / ACT.Bl, rel=1e-12)
    assert d.kp_min == pytest.approx((K_e - K) * ACT.R / ACT.Bl, rel=1e-12)
    assert max_real(closed_loop_matrix(ACT, d.kp, "ff_x", spring(K), E_F)) < 0


# -- the cases ----------------------------------------------------------------

def test_long_delay_design_stays_below_the_delay_limit_and_simulates_stable(params):
    """Issue 11 item 3: --delay 0.1 --dt 1e-3 recommended 1591 V/m above kp_max_delay."""
    from hid.simulation.simulate import simulate

    r = design(params, None, structure=thesis_structure(), delay=0.1, dt=1e-3)
    d = r.schemes["ff_if"]
    assert r.kp < d.limits["delay"] and r.kp < d.kp_max_delay and not r.unstable
    assert all(r.kp < v for v in d.limits.values() if np.isfinite(v))
    run = simulate(params, design=r, actuator={"delay": 0.1},               # in memory
                   run={"dt": 1e-3, "duration": 2.0})
    assert run.stable and run.loop_spectral_radius < 1
    assert run.config["kp"] == pytest.approx(r.kp) and run.config["k_i"] == r.recommendation.k_i


def test_coarse_controller_step_stays_below_the_sampled_limit():
    r = design(PS, None, structure=thesis_structure(), dt=10.0)
    d = r.schemes["ff_if"]
    name, top = d.binding_limit
    assert name.startswith("sampled") and r.kp == pytest.approx(0.8 * top)
    assert "80 % of the binding limit" in r.recommendation.text()


def test_experiment_3_without_stiffness_error_is_not_handed_out_unstable():
    """Issue 11 item 2: K_I used to be left off (unstable, no warning); now the stable
    design is recommended — K_I at the estimate, its validity range stated."""
    st = thesis_structure()
    r = design(PS, None, structure=st)
    rec = r.recommendation
    assert rec.k_i == pytest.approx(st.physical_stiffness) and not r.unstable
    assert r.summary()["hybrid"]["stable_at_design"] is True
    lo, hi = rec.valid_stiffness
    assert lo < st.physical_stiffness < hi
    assert "assumption:" in rec.text() and f"{hi:.4g}" in rec.text()


def test_a_given_kp_beyond_a_limit_is_unstable_everywhere_the_user_looks(params, tmp_path):
    from typer.testing import CliRunner

    from hid.cli.main import app
    from hid.reports.design_section import add_design
    from hid.reports.document import Section

    runner = CliRunner()
    st = tmp_path / "st.toml"
    st.write_text('schema = "hid.structure/1"\nmasses = [3.502, 3.502, 3.502]\n'
                  "stiffnesses = [4028.0, 4028.0, 4028.0]\ndampings = [17.5, 17.5, 17.5]\n")
    r = design(params, None, structure=st, delay=0.1, kp=1591.0)
    assert r.unstable and r.warnings[0].startswith("UNSTABLE") and "What to do" in r.warnings[0]
    out = tmp_path / "d.toml"
    base = ["design", str(params), "--structure", str(st), "--delay", "0.1", "--kp", "1591"]
    res = runner.invoke(app, [*base, "-o", str(out)])
    assert res.exit_code == 0
    assert res.stderr.startswith("UNSTABLE") and res.stdout.startswith("UNSTABLE")
    js = runner.invoke(app, [*base, "--json"])
    import json

    s = json.loads(js.stdout)
    assert s["unstable"] and s["warnings"][0].startswith("UNSTABLE")
    sec = Section("design")
    add_design(sec, r)
    assert any(getattr(b, "kind", "") == "warning" and b.text.startswith("UNSTABLE")
               for b in sec.blocks)
    sim = ["simulate", str(params), "--design", str(out), "--set", f"structure.file={st}",
           "--set", "actuator.delay=0.1", "--duration", "2", "-o", str(tmp_path / "r.mcap")]
    refused = runner.invoke(app, sim)
    assert refused.exit_code == 2 and "UNSTABLE" in refused.stderr
    fix = "--set controller.allow_unstable=true"   # the advice, a command that works
    assert fix in refused.stderr and not (tmp_path / "r.mcap").exists()
    ran = runner.invoke(app, [*sim, *fix.split()])
    assert ran.exit_code == 0 and "UNSTABLE" in ran.stderr


# -- the sweep ------------------------------------------------------------------------

def _table_7_1():
    return chain([0.005 * LB_S2_PER_IN] * 3, [6.7 * LB_PER_IN] * 3, [0.1 * LB_S_PER_IN] * 3)


def _exp3_stiffer():
    st = thesis_structure()
    return chain(np.diag(st.M), [2 * st.physical_stiffness] * 3, [17.5] * 3)


CASES = list(itertools.product(
    [("table 7-1", _table_7_1), ("experiment 3", thesis_structure),
     ("stiffer", _exp3_stiffer)],
    ["none", "ff_x", "ff_if"],
    [0.002, 0.03],          # loop delay, s
    [None, 5e-3],           # controller step, s
    [1.0, 2.0],             # the estimate K_e over the true stiffness
))
#: every case would take minutes: a fixed, spread subset (every option value appears)
SWEEP = CASES[::7]


def sampled_radius(st, r, delay, dt):
    """The simulation's one-step map of the recommended hybrid loop: max |z|."""
    from hid.simulation.simulate import _sim_actuator

    spec = LinearSpecimen(K=st.physical_stiffness)
    act = _sim_actuator(ACT, st, spec, [])
    k_e = r.options.stiffness_estimate or st.physical_stiffness
    ctrl = ControllerSpec(r.primary, r.kp, 0.0, 0.0, act.k + k_e, r.recommendation.k_i)
    loop = build_loop(act, st, spec, ctrl, integrator("caa"), dt or SIM_DT, delay=delay)
    return spectral_radius(loop.lti()[0])


@pytest.mark.parametrize("case", SWEEP, ids=lambda c: "-".join(map(str, (c[0][0], *c[1:]))))
def test_every_recommendation_is_below_every_limit_or_flagged(case):
    (_, make), scheme, delay, dt, factor = case
    st = make()
    r = design(PS, None, structure=st, scheme=scheme, delay=delay, dt=dt,
               stiffness_estimate=factor * st.physical_stiffness)
    d = r.schemes[scheme]
    flagged = [w for w in r.warnings if w.startswith("UNSTABLE")]
    assert bool(flagged) is r.unstable is r.summary()["unstable"]
    if not flagged:
        for name, top in d.limits.items():
            assert not np.isfinite(top) or r.kp < top, (name, r.kp, top)
        assert r.kp > np.nan_to_num(d.kp_min_robust, nan=0.0)
        name, top = d.binding_limit
        assert f"{100 * r.kp / top:.0f} % of the binding limit" in r.recommendation.text()
    stable = sampled_radius(st, r, delay, dt) < 1 + RADIUS_TOL
    assert stable or flagged, "an unstable recommended loop without UNSTABLE"
    assert stable is (r.hybrid.max_real_at_design < 0)


@pytest.mark.parametrize("case", SWEEP[::4], ids=lambda c: "-".join(map(str, (c[0][0], *c[1:]))))
def test_a_given_kp_above_the_binding_limit_is_flagged(case):
    """The actuator loop (actuator + the spring, with its delay, sampled as the
    simulation runs it) is unstable above the binding limit, so the design says UNSTABLE
    (conservatively: the hybrid coupling may still hold it, see test_design_hybrid)."""
    from hid.simulation.actuator import discretize
    from hid.simulation.controller import actuator_loop_radius
    from hid.simulation.simulate import _sim_actuator

    (_, make), scheme, delay, dt, _ = case
    st = make()
    good = design(PS, None, structure=st, scheme=scheme, delay=delay, dt=dt)
    name, top = good.schemes[scheme].binding_limit
    try:
        bad = design(PS, None, structure=st, scheme=scheme, delay=delay, dt=dt, kp=1.05 * top)
    except DesignError as exc:   # beyond the continuous limit: refused outright
        assert 1.05 * top >= good.schemes[scheme].limits["continuous"]
        assert "outside the stable range" in str(exc)
        return
    assert bad.unstable and bad.warnings[0].startswith("UNSTABLE")
    K = st.physical_stiffness
    act = _sim_actuator(ACT, st, LinearSpecimen(K=K), [])
    dact = discretize(act, dt or SIM_DT, delay, K=K)
    if name != "hybrid":
        assert actuator_loop_radius(dact, scheme, bad.kp, act.k + K, act.R, act.Bl, K) > 1


def test_hybrid_summary_is_the_interval_holding_the_design_kp_and_names_the_sliver():
    """Issue 11: kp_min = kp_max = 0 came from the sliver [0, ~30 V/m] listed first."""
    r = design(PS, None, structure=_table_7_1(), scheme="none")
    h = r.summary()["hybrid"]
    assert h["kp_interval_is_sliver"][0] is True and h["kp_intervals"][0][0] == 0.0
    assert 0 < h["kp_min"] < r.kp < h["kp_max"]
    assert [h["kp_min"], h["kp_max"]] in h["kp_intervals"][1:]
