"""Continuous Kp limits: closed forms vs closed-loop eigenvalues and python-control;
the thesis's own checks (eq 6.15, 6.11, 6.20, 3.16)."""

import control
import numpy as np
import pytest

from hid.design.gain_limits import gain_intervals, kp_limits, kp_to_lab, largest_mass
from hid.design.hydraulic import hydraulic_kp_limits, hydraulic_kp_max_printed
from hid.design.routh import stable_gain_intervals
from hid.models import HydraulicActuator, closed_loop, thesis_actuator
from hid.models.control import SCHEMES
from hid.models.specimens import Specimen, spring

STEP = 1e-6     # relative step either side of a limit: far above round-off, far below 1
GM_REL = 1e-6   # python-control's gain margin vs our closed form (its own root finding)
M_PER_IN, G_V = 0.0254, 25.0
ACT = thesis_actuator()
STIFF = [0.0, 210.0, 5670.0, 3e4, 1e5]


def max_real(den):
    return float(np.max(np.roots(den).real))


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("K", STIFF)
@pytest.mark.parametrize("E_F", [1.0, 0.6, 1.8])
def test_kp_max_is_where_eigenvalues_cross(scheme, K, E_F):
    gl = kp_limits(ACT, scheme, K, error_factor=E_F)
    kmax = float(gl.kp_max)
    assert max_real(closed_loop(ACT, kmax * (1 - STEP), scheme, spring(K), E_F).den) < 0
    assert max_real(closed_loop(ACT, kmax * (1 + STEP), scheme, spring(K), E_F).den) > 0
    kmin = float(gl.kp_min)
    if np.isfinite(kmin):
        assert max_real(closed_loop(ACT, kmin * (1 - STEP), scheme, spring(K), E_F).den) > 0
        assert max_real(closed_loop(ACT, kmin * (1 + STEP), scheme, spring(K), E_F).den) < 0
    else:
        assert max_real(closed_loop(ACT, 1e-9, scheme, spring(K), E_F).den) < 0


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("K", [0.0, 1e4, 1e5])
def test_kp_max_matches_python_control_gain_margin(scheme, K):
    den0 = closed_loop(ACT, 0.0, scheme, spring(K)).den
    loop = control.tf([ACT.Bl], den0)  # Kp multiplies Bl / den(Kp = 0)
    gm, _, _, _, _, _ = control.stability_margins(loop)
    assert float(kp_limits(ACT, scheme, K).kp_max) == pytest.approx(gm, rel=GM_REL)
    cl = control.feedback(float(kp_limits(ACT, scheme, K).kp_max) * (1 - 1e-4) * loop, 1)
    assert np.max(control.poles(cl).real) < 0


def test_mass_spring_damper_specimen_limits():
    spec = Specimen(K=3000.0, C=40.0, M=1.5)
    for scheme in SCHEMES:
        kmax = float(kp_limits(ACT, scheme, spec.K, spec.C, spec.M).kp_max)
        assert max_real(closed_loop(ACT, kmax * (1 - STEP), scheme, spec).den) < 0
        assert max_real(closed_loop(ACT, kmax * (1 + STEP), scheme, spec).den) > 0


def test_vectorised_equals_scalar():
    K = np.linspace(0, 1e5, 101)
    vec = kp_limits(ACT, "ff_x", K, error_factor=1.3).kp_max
    one = [float(kp_limits(ACT, "ff_x", k, error_factor=1.3).kp_max) for k in K]
    np.testing.assert_allclose(vec, one, rtol=1e-15)


def test_routh_intervals_agree_with_closed_form():
    for scheme in SCHEMES:
        d0 = closed_loop(ACT, 0.0, scheme, spring(2e4), 1.4).den
        d1 = closed_loop(ACT, 1.0, scheme, spring(2e4), 1.4).den
        (lo, hi), = stable_gain_intervals(d0, d1 - d0, 0.0)
        gl = kp_limits(ACT, scheme, 2e4, error_factor=1.4)
        assert hi == pytest.approx(float(gl.kp_max), rel=1e-9)
        assert lo == pytest.approx(float(np.nan_to_num(gl.kp_min, nan=0.0)), abs=1e-6)


# -- eq 6.15 ------------------------------------------------------------------------
#: the printed coefficients carry 2-3 significant digits: half a unit of the last one
INTERCEPT_TOL = 0.05       # V/in ("1.4")
SLOPE_TOL_NONE = 0.05e-5   # V/in per N/m ("1.5e-5")
SLOPE_TOL_FFX = 0.005e-4   # V/in per N/m ("1.53e-4")


@pytest.mark.parametrize("scheme,intercept,slope,tol", [
    ("none", 1.4, 1.5e-5, SLOPE_TOL_NONE), ("ff_x", 1.4, 1.53e-4, SLOPE_TOL_FFX)])
def test_thesis_eq_6_15_in_volts_per_inch(scheme, intercept, slope, tol):
    """The thesis's k is the total stiffness (rubber bands 210 N/m + specimen): its
    formula is eq 3.20's, whose k is everything the actuator pushes against."""
    K = np.linspace(0, 1e5, 11)
    k_total = K + ACT.k
    lab = kp_to_lab(kp_limits(ACT, scheme, K).kp_max, G_V, M_PER_IN)
    fit_slope, fit_icpt = np.polyfit(k_total, lab, 1)
    assert fit_icpt == pytest.approx(intercept, abs=INTERCEPT_TOL)
    assert fit_slope == pytest.approx(slope, abs=tol)
    np.testing.assert_allclose(lab, np.polyval([fit_slope, fit_icpt], k_total), rtol=1e-12)


def test_eq_6_15_printed_form_equals_derived_with_total_stiffness():
    a = ACT
    k = ACT.k + np.array([0.0, 5670.0, 1e5])
    printed_none = a.Bl * a.R / a.L + a.c * (a.Bl**2 * a.L + k * a.L**2 + a.m * a.R**2
                                            + a.L * a.R * a.c) / (a.Bl * a.L * a.m)
    printed_ffx = (a.c * a.L + a.m * a.R) * (a.c * a.R + a.Bl**2 + k * a.L) / (a.Bl * a.L * a.m)
    np.testing.assert_allclose(kp_limits(a, "none", k - a.k).kp_max, printed_none, rtol=1e-12)
    np.testing.assert_allclose(kp_limits(a, "ff_x", k - a.k).kp_max, printed_ffx, rtol=1e-12)


def test_eq_6_11_lower_bound_for_overcompensation():
    E_F, K = 5.0, 1e4
    kmin = float(kp_limits(ACT, "ff_x", K, error_factor=E_F).kp_min)
    assert kmin == pytest.approx((ACT.k + K) * ACT.R * (E_F - 1) / ACT.Bl, rel=1e-12)
    assert max_real(closed_loop(ACT, kmin * 0.999, "ff_x", spring(K), E_F).den) > 0
    assert max_real(closed_loop(ACT, kmin * 1.001, "ff_x", spring(K), E_F).den) < 0


def test_eq_6_20_largest_mass_and_at_kp():
    a = ACT
    printed = (a.Bl**2 * a.c * a.L + a.Bl**2 * a.m * a.R + a.c * a.k * a.L**2
               + a.c * a.m * a.R**2 + a.L * a.R * a.c**2) / (a.k * a.L * a.R)
    assert largest_mass(a, 0.0) == pytest.approx(printed, rel=1e-12)
    for kp in (0.0, 500.0):
        mmax = largest_mass(a, kp)
        assert max_real(closed_loop(a, kp, "ff_if", Specimen(M=mmax * 0.999)).den) < 0
        assert max_real(closed_loop(a, kp, "ff_if", Specimen(M=mmax * 1.001)).den) > 0


@pytest.mark.parametrize("vary,fixed", [("ki", {"kp": 700.0}), ("kd", {"kp": 2000.0}),
                                        ("kp", {"ki": 1e4})])
def test_pid_gain_intervals_vs_eigenvalues(vary, fixed):
    spec = spring(1e4)
    iv = gain_intervals(ACT, "none", spec, vary, **fixed)
    assert iv
    for lo, hi in iv:
        for edge, inside in ((lo, 1 + 1e-4), (hi, 1 - 1e-4)):
            if not np.isfinite(edge) or edge == 0:
                continue
            for fac, stable in ((inside, True), (2 - inside, False)):
                g = {"kp": 0.0, "ki": 0.0, "kd": 0.0, **fixed, vary: edge * fac}
                den = closed_loop(ACT, g["kp"], "none", spec, ki=g["ki"], kd=g["kd"]).den
                den = den[:-1] if den[-1] == 0 else den
                assert (max_real(den) < 0) is stable


HYD = HydraulicActuator(K_act=2e9, p=100.0, zeta_a=0.1, omega_a=150.0)


@pytest.mark.parametrize("k", [0.0, 30.0, 1e4, 1e6])
def test_hydraulic_limit_vs_eigenvalues_and_printed_eq_3_16(k):
    kmax = float(hydraulic_kp_limits(HYD, k).kp_max)
    assert max_real(HYD.closed_loop(k, kmax * (1 - STEP))[1]) < 0
    assert max_real(HYD.closed_loop(k, kmax * (1 + STEP))[1]) > 0
    assert kmax == pytest.approx(float(hydraulic_kp_max_printed(HYD, k)), rel=1e-12)
    num, den = HYD.open_loop(k)
    gm = control.stability_margins(control.tf(num, den))[0]
    assert kmax == pytest.approx(gm, rel=GM_REL)


def test_eq_6_7_difference_is_kR_over_Bl_not_kR_over_BlL():
    """Eq 6.7 prints K_pmax,ffx = K_pmax + kR/(Bl L); the derived difference is k R / Bl
    (the printed L makes the units wrong)."""
    K = np.array([0.0, 1e4, 1e5])
    diff = kp_limits(ACT, "ff_x", K).kp_max - kp_limits(ACT, "none", K).kp_max
    np.testing.assert_allclose(diff, (ACT.k + K) * ACT.R / ACT.Bl, rtol=1e-10)


def test_eq_6_18_infinite_mass_limit():
    a = ACT
    big = float(kp_limits(a, "none", 0.0, M=1e9).kp_max)
    assert big == pytest.approx(a.Bl * a.R / a.L + a.c * a.R**2 / (a.Bl * a.L), rel=1e-6)


COEF_REL = 1e-12   # same polynomial, computed two ways: round-off only


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("spec,E_F", [(Specimen(K=0.0), 1.0), (Specimen(K=5670.0), 0.6),
                                      (Specimen(K=3000.0, C=40.0, M=1.5), 1.8)])
def test_cubic_coefficients_are_hid_models_closed_loop(scheme, spec, E_F):
    """The vectorised closed form is the characteristic polynomial of hid.models'
    closed loop (state space of section 3.4), not a separate derivation: at Kp = 0 and its
    slope in Kp (Bl on the constant term only)."""
    from hid.design.gain_limits import cubic_coefficients

    co = cubic_coefficients(ACT, scheme, spec.K, spec.C, spec.M, E_F)
    mine = np.array([co.a3, co.a2, co.a1, co.a00], dtype=float)
    den0 = np.asarray(closed_loop(ACT, 0.0, scheme, spec, E_F).den, float)
    den1 = np.asarray(closed_loop(ACT, 1.0, scheme, spec, E_F).den, float)
    scale = den0[0] / mine[0]
    np.testing.assert_allclose(den0, scale * mine, rtol=COEF_REL)
    np.testing.assert_allclose(den1 - den0, scale * np.array([0, 0, 0, ACT.Bl]),
                               rtol=COEF_REL, atol=COEF_REL * abs(scale * ACT.Bl))
