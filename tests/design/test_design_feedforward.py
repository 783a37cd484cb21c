"""Feedforward gains, eq 7.7/7.8, the eq 7.13 schedule, impedance and deformation curves."""

import numpy as np
import pytest

from hid.design.feedforward import ff_gains, ff_ratios, gain_schedule
from hid.design.gain_limits import kp_limits
from hid.design.impedance import deformation_per_force, root_locus, scheme_frf
from hid.models import closed_loop, thesis_actuator
from hid.models.loop import closed_loop_matrix
from hid.models.specimens import Specimen, spring

ACT = thesis_actuator()
REL = 1e-10  # polynomial evaluation vs closed forms: round-off only
F = np.array([0.3, 2.0, 11.0, 40.0, 150.0])


@pytest.mark.parametrize("K", [0.0, 5670.0, 1e5])
def test_ff_r_and_ff_x_make_dc_tracking_exact(K):
    for scheme in ("ff_r", "ff_x"):
        cl = closed_loop(ACT, 900.0, scheme, spring(K))
        assert np.polyval(cl.num_r, 0) / np.polyval(cl.den, 0) == pytest.approx(1.0, rel=REL)
    g = ff_gains(ACT, K)
    assert g["ff_r"] == pytest.approx((ACT.k + K) * ACT.R / ACT.Bl, rel=REL)
    assert g["ff_if"] == pytest.approx(ACT.R / ACT.Bl, rel=REL)


def test_ff_if_cancels_static_interface_force():
    cl = closed_loop(ACT, 900.0, "ff_if")          # free actuator, F as the input
    assert np.polyval(cl.num_f, 0.0) == 0.0
    assert np.polyval(closed_loop(ACT, 900.0, "none").num_f, 0) / np.polyval(
        closed_loop(ACT, 900.0, "none").den, 0) == pytest.approx(
        ACT.R / (ACT.Bl * 900.0 + ACT.k * ACT.R), rel=REL)   # eq 4.4 (with rubber bands)


def test_eq_7_7_7_8_ratios():
    kp, K = 700.0, 1e4
    r, g = ff_ratios(ACT, K, kp), ff_gains(ACT, K)
    assert r["ff_r"] * kp == pytest.approx(kp + g["ff_r"], rel=REL)
    assert r["ff_x"] * kp == pytest.approx(g["ff_x"], rel=REL)


def test_gain_schedule_keeps_dc_impedance_constant():
    k1 = 2000.0
    kp1 = 0.8 * float(kp_limits(ACT, "ff_r", k1).kp_max)
    gs = gain_schedule(ACT, k1, kp1, np.linspace(-0.01, 0.01, 41))
    # DC impedance from the closed loop itself: den(0) / num_f(0)
    imp = [np.polyval(closed_loop(ACT, kp, "ff_r", spring(k)).den, 0) /
           np.polyval(closed_loop(ACT, kp, "ff_r", spring(k)).num_f, 0)
           for kp, k in zip(gs.kp, gs.stiffness, strict=True)]
    np.testing.assert_allclose(imp, imp[20], rtol=REL)
    np.testing.assert_allclose(gs.dc_impedance, imp, rtol=REL)
    assert gs.stiffness[0] == pytest.approx(k1 * (1 + 2 * 0.01 / 0.0254))


def test_impedance_c6_and_c10():
    kp, K = 800.0, 3000.0
    s = 2j * np.pi * F
    a = ACT
    act_imp = (a.m * a.L * s**3 + (a.m * a.R + a.c * a.L) * s**2 + (a.c * a.R + a.Bl**2
               + a.k * a.L) * s + a.Bl * kp + a.k * a.R) / (a.R + a.L * s)  # k_act inside
    none = scheme_frf(a, kp, "none", spring(K), F)
    np.testing.assert_allclose(none.impedance, act_imp + K, rtol=REL)        # C6
    ffx = scheme_frf(a, kp, "ff_x", spring(K), F)
    np.testing.assert_allclose(ffx.impedance, none.impedance - a.R * (a.k + K)
                               / (a.R + a.L * s), rtol=REL)                 # C10
    np.testing.assert_allclose(none.impedance * none.compliance, 1.0, rtol=REL)


def test_deformation_ratio_is_independent_of_kp():
    s = 2j * np.pi * F
    expect = np.abs(ACT.L * s / (ACT.R + ACT.L * s))
    for kp in (400.0, 1200.0):
        np.testing.assert_allclose(deformation_per_force(ACT, kp, F).ratio, expect, rtol=REL)


def test_root_locus_equals_state_space_eigenvalues():
    kps = np.array([100.0, 900.0, 1500.0])
    for scheme in ("none", "ff_x", "ff_if"):
        rl = root_locus(ACT, scheme, spring(1e4), kps)
        for row, kp in zip(rl, kps, strict=True):
            ev = np.linalg.eigvals(closed_loop_matrix(ACT, kp, scheme, spring(1e4)))
            np.testing.assert_allclose(np.sort_complex(row), np.sort_complex(ev), rtol=1e-8)


def test_phase_lag_matches_eq_6_4_at_low_frequency():
    kp, K = 900.0, 1e4
    a = ACT
    fr = scheme_frf(a, kp, "none", spring(K), F[:2])
    w = 2 * np.pi * F[:2]
    kt = a.k + K
    theta = np.arctan(((kt * a.L + a.Bl**2 + a.c * a.R) * w - a.m * a.L * w**3)
                      / (kp * a.Bl + kt * a.R - (a.m * a.R + a.c * a.L) * w**2))
    np.testing.assert_allclose(np.radians(fr.phase_lag_deg), theta, rtol=1e-9)


def test_ff_if_leaves_only_the_rubber_band_dc_error():
    """FF_if cancels the specimen's force, not the actuator's own k: DC x/r is
    Bl Kp / (Bl Kp + k R) whatever the specimen (mass-spring-damper here)."""
    kp = 500.0
    fr = scheme_frf(ACT, kp, "ff_if", Specimen(K=800.0, C=5.0, M=0.5), np.array([1e-6]))
    expect = ACT.Bl * kp / (ACT.Bl * kp + ACT.k * ACT.R)
    assert abs(fr.h_cl[0]) == pytest.approx(expect, rel=1e-9)
