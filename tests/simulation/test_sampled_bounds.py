"""Table 7-1's simulated Kp bounds: bisection on the sampled hybrid loop, checked against
(1) the loop stepped by hand on either side of each bound (growth or decay of a free
response), (2) the analytic continuous bounds as the step shrinks, (3) the thesis's printed
"simulated" column for the labelled set (m = 0.005 lb s^2/in, k = 6.7 lb/in,
c = 0.1 lb s/in), (4) the thesis's own way of simulating them (section 7.3: Tustin of the
continuous actuator closed loop, CAA, the loop solved implicitly), rebuilt independently of
hid in ``simulink_oracle.py`` beside this file."""

import numpy as np
import pytest
import simulink_oracle as SL  # the thesis's Simulink model, beside this file
from scipy.signal import cont2discrete, ss2tf

from hid.models import thesis_parameters
from hid.models.electromagnetic import EMActuator
from hid.models.structure import LB_PER_IN, LB_S2_PER_IN, LB_S_PER_IN, chain
from hid.simulation.controller import ControllerSpec
from hid.simulation.integrators import integrator
from hid.simulation.sampled_bounds import _Case, kp_bounds_table
from hid.simulation.simulate import build_loop

PS = thesis_parameters()
ACT = EMActuator.from_params(PS)
#: the same actuator for the oracle (c = c_m + K_d, as EMActuator has it)
ACT_DICT = {"m": PS["m"], "c": PS["c_m"] + PS["K_d"], "Bl": PS["Bl"], "L": PS["L"],
            "R": PS["R"]}
#: controller volts per inch per coil V/m (m_per_unit / G_v of the thesis setup)
V_PER_IN = 0.0254 / 25.0
#: half a unit of the last printed digit of Table 7-1 (1.0 / 1.5: one decimal)
HALF_UNIT_1 = 0.05
#: half a unit of the last printed digit of 1.03 (two decimals)
HALF_UNIT_2 = 0.005
#: Table 7-1's printed simulated column for the labelled set, V/in
PRINTED = {"none": (1.0, 1.5), "ff_r": (1.03, 1.5)}
#: half a printed digit of each entry of PRINTED
PRINTED_TOL = {"none": (HALF_UNIT_1, HALF_UNIT_1), "ff_r": (HALF_UNIT_2, HALF_UNIT_1)}
#: the thesis's Simulink step is not stated; its lab loop ran at 1 ms (section 7.4)
H_THESIS = 1e-3
#: the oracle's Kp scan, V/in (NoFF's sliver below 0.03 V/in is left out, as in the table)
KP_SCAN_V_PER_IN = np.linspace(0.5, 2.0, 31)
#: two bisections (hid's RTOL = 1e-5 and the oracle's 1e-7) agree to this
BISECTED = 3e-5
#: the ZOH bound's error is first order in dt: gap(dt) / gap(dt/2) = 2 + O(dt); at 1 ms
#: the O(dt) part is 2-3 % of it (measured 1.95-1.96), this leaves it room
FIRST_ORDER = 0.1
#: at dt = 0.1 ms the sampled bounds are within this of the continuous ones (ZOH: O(h))
CONVERGED = 0.01
#: relative offset from a bound at which the stepped loop is judged
EDGE = 0.03


def labelled_set():
    return chain([0.005 * LB_S2_PER_IN] * 3, [6.7 * LB_PER_IN] * 3, [0.1 * LB_S_PER_IN] * 3)


@pytest.fixture(scope="module")
def table():
    return kp_bounds_table(PS, labelled_set(), ("none", "ff_r"), dt=1e-3, delay=0.0)


@pytest.fixture(scope="module")
def half_step():
    return kp_bounds_table(PS, labelled_set(), ("none", "ff_r"), dt=5e-4, delay=0.0)


@pytest.fixture(scope="module")
def thesis_method():
    """Bounds (V/in) of the thesis's Simulink loop, per scheme and coupling."""
    grid = KP_SCAN_V_PER_IN / V_PER_IN
    out = {}
    for coupling, method in (("implicit", "bilinear"), ("lagged", "bilinear"),
                             ("implicit", "zoh")):
        out[coupling, method] = {
            s: SL.bounds(s, ACT_DICT, labelled_set(), H_THESIS, grid, coupling=coupling,
                         method=method) * V_PER_IN for s in ("none", "ff_r")}
    return out


def test_eq_7_6_is_tustin_of_the_closed_loop():
    """eq 7.5/7.6 (damping terms restored) is scipy's bilinear X/R; the printed b_i are the
    c = 0 case of it."""
    st, kp, h = labelled_set(), 1.2 / V_PER_IN, H_THESIS
    k1 = st.physical_stiffness
    Ad, Bd, Cd, Dd, _ = cont2discrete(SL.actuator_closed_loop(kp, "none", ACT_DICT, k1), h,
                                      method="bilinear")
    num, den = ss2tf(Ad, Bd, Cd, Dd)
    a, b = SL.eq_7_6(kp, ACT_DICT, k1, h)
    np.testing.assert_allclose(num[0], a / b[0], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(den, b / b[0], rtol=1e-9)
    m, Bl, L, R = (ACT_DICT[q] for q in ("m", "Bl", "L", "R"))
    k = k1
    printed_b1 = 2 * (Bl * h) ** 2 + Bl * kp * h ** 3 + 2 * L * k * h ** 2 + 8 * L * m \
        + 4 * m * h * R + R * k * h ** 3
    printed_b4 = -2 * (Bl * h) ** 2 + Bl * kp * h ** 3 - 2 * L * k * h ** 2 - 8 * L * m \
        + 4 * m * h * R + R * k * h ** 3
    _, b0 = SL.eq_7_6(kp, {**ACT_DICT, "c": 0.0}, k1, h)
    np.testing.assert_allclose(b0[[0, 3]], [printed_b1, printed_b4], rtol=1e-12)
    assert abs(b[0] - printed_b1) > 1e-3 * abs(b[0])     # the c terms matter


def test_thesis_method_is_the_tustin_image_of_the_continuous_loop():
    """Tustin on the actuator and CAA (trapezoidal) on the structure, solved together, is
    Tustin of the whole continuous loop: every pole z of the one-step map (but the zeros
    of its redundant states a, x) is (1 + s h/2) / (1 - s h/2) of a continuous pole s.
    |z| = 1 exactly where Re s = 0, so its bounds are the continuous ones at any h."""
    st, kp, h = labelled_set(), 1.2 / V_PER_IN, H_THESIS
    M, Cn, Kn = st.numerical()
    bv, k1, n = st.physical_vector(), st.physical_stiffness, st.n
    Aa, Ba, Ca, _ = SL.actuator_closed_loop(kp, "ff_r", ACT_DICT, k1)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n), np.zeros((n, 3))],
                  [-Mi @ Kn, -Mi @ Cn, -Mi @ np.outer(bv, k1 * Ca[0])],
                  [Ba @ bv[None, :], np.zeros((3, n)), Aa]])
    z = np.linalg.eigvals(SL.one_step_map(kp, "ff_r", ACT_DICT, st, h))
    z = z[np.abs(z) > 1e-8]
    s = 2 / h * (z - 1) / (z + 1)
    sc = np.linalg.eigvals(A)
    assert len(s) == len(sc) == 2 * n + 3
    np.testing.assert_allclose(np.sort_complex(s), np.sort_complex(sc), rtol=1e-6)


def test_thesis_method_reproduces_the_printed_simulated_column(table, thesis_method):
    """The thesis's way (Tustin X/R with ff_r, CAA, algebraic loop solved) at 1 ms gives
    NoFF 1.0013-1.5178 and FF_r 1.0338-1.5194 V/in: the printed 1.0-1.5 and 1.03-1.5
    within half a printed digit, and hid's analytic bounds to the bisection tolerance
    (the image of the previous test). It can fail: the other readings of the thesis do not
    reproduce 1.03 -- the previous step's force (lagged) 1.0846-1.5691, ZOH instead of
    Tustin on X/R 1.0587-1.5442."""
    tm = thesis_method["implicit", "bilinear"]
    for s in ("none", "ff_r"):
        for got, want, tol in zip(tm[s], PRINTED[s], PRINTED_TOL[s], strict=True):
            assert got == pytest.approx(want, abs=tol), (s, got, want)
        np.testing.assert_allclose(tm[s], np.array(table.rows[s].analytic_bounds) * V_PER_IN,
                                   rtol=BISECTED)
    for variant in (("lagged", "bilinear"), ("implicit", "zoh")):
        lo = thesis_method[variant]["ff_r"][0]
        assert abs(lo - 1.03) > HALF_UNIT_2, (variant, lo)


def test_printed_simulated_column_of_table_7_1(table, half_step, thesis_method):
    """hid's sampled column (controller sampled, ZOH, at dt) beside the thesis's.

    At 1 ms, V/in: NoFF 0.960-1.452 (printed 1.0-1.5, within half a digit); FF_r
    0.992-1.447 against the thesis method's 1.0338-1.5194, i.e. -4.0 % and -4.8 %: the
    ZOH's half-step lag, which the thesis's Simulink model (continuous controller, Tustin
    closed loop) does not have. The gap is a sampling effect: it halves with the step
    (first order), and the extrapolation 2 B(dt/2) - B(dt) lands on the printed column
    within half a printed digit (FF_r 1.033-1.518)."""
    lo, hi = (v * V_PER_IN for v in table.rows["none"].simulated_bounds)
    assert lo == pytest.approx(1.0, abs=HALF_UNIT_1)
    assert hi == pytest.approx(1.5, abs=HALF_UNIT_1)
    tm = thesis_method["implicit", "bilinear"]
    for s in ("none", "ff_r"):
        b1 = np.array(table.rows[s].simulated_bounds) * V_PER_IN
        b2 = np.array(half_step.rows[s].simulated_bounds) * V_PER_IN
        gap1, gap2 = b1 - tm[s], b2 - tm[s]
        assert np.all(gap1 < 0) and np.all(gap2 < 0), (s, b1, b2, tm[s])
        np.testing.assert_allclose(gap1 / gap2, 2.0, rtol=FIRST_ORDER, err_msg=s)
        for got, want, tol in zip(2 * b2 - b1, PRINTED[s], PRINTED_TOL[s], strict=True):
            assert got == pytest.approx(want, abs=tol), (s, got, want)
    s = table.summary()["schemes"]["ff_r"]
    assert s["simulated"][0] == pytest.approx(table.rows["ff_r"].simulated_bounds[0])


def free_growth(kp, scheme, dt=1e-3, steps=30000):
    """log of the free response's growth over the last vs the first fifth, stepping the
    loop by hand (HybridLoop.step, the per-step path) from a displaced first storey."""
    st = labelled_set()
    case = _Case(ACT, st, scheme, dt, 0.0, 0.0, integrator("caa"))
    loop = build_loop(case.act, st, case.spec, ControllerSpec(scheme, kp, k_ff=case.k_ff),
                      case.integ, dt, delay=0.0)
    z = loop.initial(0.0)
    z[loop.lay.sl["u"].start] = 1e-3
    w = np.zeros(3)
    peak = np.empty(steps)
    u = loop.lay.sl["u"]
    for n in range(steps):
        z = loop.step(z, w)
        peak[n] = np.max(np.abs(z[u]))
    k = steps // 5
    return float(np.log(peak[-k:].max() / peak[:k].max()))


@pytest.mark.parametrize("scheme", ["none", "ff_r"])
def test_bisected_bounds_are_where_the_stepped_loop_changes(table, scheme):
    lo, hi = table.rows[scheme].simulated_bounds
    for kp, grows in ((lo * (1 - EDGE), True), (lo * (1 + EDGE), False),
                      (hi * (1 - EDGE), False), (hi * (1 + EDGE), True)):
        g = free_growth(kp, scheme)
        assert (g > 0) is grows, (scheme, kp, g)


def test_sampled_bounds_converge_to_the_analytic_ones(table):
    fine = kp_bounds_table(PS, labelled_set(), ("none",), dt=1e-4, delay=0.0)
    a = np.array(fine.rows["none"].analytic_bounds)
    f = np.array(fine.rows["none"].simulated_bounds)
    c = np.array(table.rows["none"].simulated_bounds)
    np.testing.assert_allclose(f, a, rtol=CONVERGED)
    assert np.all(np.abs(c - a) > np.abs(f - a))   # coarser step, farther off


def test_delay_lowers_the_upper_bound():
    """tau_xs_v = 2 ms of the thesis actuator in the sampled loop."""
    d = kp_bounds_table(PS, labelled_set(), ("none",), dt=1e-3)
    assert d.delay == pytest.approx(2e-3)
    nd = kp_bounds_table(PS, labelled_set(), ("none",), dt=1e-3, delay=0.0)
    assert d.rows["none"].simulated_bounds[1] < nd.rows["none"].simulated_bounds[1]


def test_report_section_and_bad_input():
    from hid.errors import SimulationError
    from hid.reports.results import result_section

    t = kp_bounds_table(PS, labelled_set(), ("none",), dt=2e-3, delay=0.0)
    assert "kp-bounds" in t.figures()
    notes = [b.text for b in result_section(t).blocks if getattr(b, "kind", "") == "note"]
    assert any(n.startswith("thesis method") for n in notes)   # why analytic = thesis
    with pytest.raises(SimulationError, match="unknown ff_q"):
        kp_bounds_table(PS, labelled_set(), ("ff_q",))
    with pytest.raises(SimulationError, match="dt"):
        kp_bounds_table(PS, labelled_set(), ("none",), dt=-1.0)


def test_cli_design_simulated_bounds(params, tmp_path):
    import json

    from typer.testing import CliRunner

    from hid.cli.main import app
    st = labelled_set()
    sf = tmp_path / "st.toml"
    sf.write_text('schema = "hid.structure/1"\n'
                  f"masses = {[float(m) for m in np.diag(st.M)]}\n"
                  f"stiffnesses = {[float(st.physical_stiffness)] * 3}\n"
                  f"dampings = {[float(0.1 * LB_S_PER_IN)] * 3}\nphysical_spring = 1\n")
    r = CliRunner().invoke(app, ["design", str(params), "--structure", str(sf), "--scheme",
                                 "none", "--dt", "1e-3", "--simulated-bounds", "--json"])
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)["simulated_bounds"]["schemes"]["none"]
    assert s["simulated"][0] < s["simulated"][1] and s["analytic"][0] < s["analytic"][1]
    bad = CliRunner().invoke(app, ["design", str(params), "--stiffness", "1e4",
                                   "--simulated-bounds"])
    assert bad.exit_code == 2 and "--structure" in bad.stderr
