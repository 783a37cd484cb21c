"""The design loops take the fitted coil's Z_e(s) (hid.models.coil), checked against
computations written here: a state space with the L2R2 branch as an extra state, bisected
on Kp by its eigenvalues; python-control's gain margin of the same loop; and, for the
semi-inductance, the exact sqrt(jw) coil's Nyquist crossing (no approximation)."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from hid.design.design import design
from hid.models.coil import ERROR_BAND_HZ, SQRT_ERROR, coil_impedance, sqrt_error
from hid.models.electromagnetic import thesis_actuator
from hid.models.params import thesis_parameters

K = 3000.0                    # N/m, the specimen spring
L2, R2, K_S = 2.0e-3, 3.0, 0.05
#: the limits of a rational coil agree with the eigenvalue bisection to this (relative)
RATIONAL_RTOL = 1e-6


def _params(**extra):
    ps = thesis_parameters()
    for name, value in extra.items():
        ps.set(name, value)
    return ps


def _kp_max_by_eigenvalues(lossy: bool) -> float:
    """Kp_max of the P loop (scheme none) on [x, v, i, i2]: i2 the current in L2, the
    branch voltage R2 (i - i2) = L2 di2/dt; bisection on the largest real part."""
    a = thesis_actuator()
    m, c, kt, Bl, L, R = a.m, a.c_m + a.K_d, a.k + K, a.Bl, a.L, a.R

    def max_real(kp):
        r2 = R2 if lossy else 0.0          # R2 = 0 shorts the branch: the plain coil
        A = np.array([[0, 1, 0, 0],
                      [-kt / m, -c / m, Bl / m, 0],
                      [-kp / L, -Bl / L, -(R + r2) / L, r2 / L],
                      [0, 0, r2 / L2, -r2 / L2]])
        ev = np.linalg.eigvals(A if lossy else A[:3, :3])
        return float(np.max(ev.real))

    lo, hi = 1.0, 1e5
    assert max_real(lo) < 0 < max_real(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if max_real(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def test_the_l2r2_coil_moves_the_limit_by_what_the_eigenvalues_give():
    plain = design(_params(), K, scheme="none").schemes["none"].kp_max
    lossy = design(_params(L2=L2, R2=R2), K, scheme="none").schemes["none"].kp_max
    truth_plain, truth_lossy = _kp_max_by_eigenvalues(False), _kp_max_by_eigenvalues(True)
    assert plain == pytest.approx(truth_plain, rel=RATIONAL_RTOL)
    assert lossy == pytest.approx(truth_lossy, rel=RATIONAL_RTOL)
    moved, truth_moved = plain - lossy, truth_plain - truth_lossy
    assert abs(truth_moved) > 100 * RATIONAL_RTOL * truth_plain   # the coil matters here
    assert moved == pytest.approx(truth_moved, rel=1e-3)
    print(f"Kp_max plain {plain:.6g}, L2R2 {lossy:.6g} V/m; eigenvalues "
          f"{truth_plain:.6g}, {truth_lossy:.6g}")


def test_the_l2r2_limit_is_python_controls_gain_margin():
    control = pytest.importorskip("control")
    a = thesis_actuator()
    s = control.tf("s")
    z = a.R + a.L * s + R2 * L2 * s / (R2 + L2 * s)
    mech = a.m * s ** 2 + (a.c_m + a.K_d) * s + a.k + K
    loop = a.Bl / (z * mech + a.Bl ** 2 * s)          # x / u; u = -Kp x
    gm, _, _, _ = control.margin(loop)
    lossy = design(_params(L2=L2, R2=R2), K, scheme="none").schemes["none"].kp_max
    assert lossy == pytest.approx(gm, rel=1e-6)


def _kp_max_exact_semi() -> float:
    """Kp_max with the exact coil R + L s + K_s sqrt(s): the Nyquist crossing
    Im P(jw) = 0 of P = Z_e (m s^2 + c s + k_t) + Bl^2 s, Kp = -Re P / Bl there."""
    a = thesis_actuator()

    def p(w):
        s = 1j * w
        ze = a.R + a.L * s + K_S * np.sqrt(s)
        return ze * (a.m * s ** 2 + (a.c_m + a.K_d) * s + a.k + K) + a.Bl ** 2 * s

    w = np.logspace(0, 5, 20000)
    im = p(w).imag
    i = np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:]))[0]
    wc = brentq(lambda x: p(x).imag, w[i], w[i + 1], xtol=1e-14)
    assert ERROR_BAND_HZ[0] < wc / (2 * np.pi) < ERROR_BAND_HZ[1]
    return float(-p(wc).real / a.Bl)


def test_the_semi_inductance_limit_is_the_exact_coils_within_the_stated_error():
    plain = design(_params(), K, scheme="none").schemes["none"].kp_max
    res = design(_params(K_s=K_S), K, scheme="none")
    semi, truth = res.schemes["none"].kp_max, _kp_max_exact_semi()
    # the approximation's error on sqrt(s), SQRT_ERROR, bounds the error of Z_e; the
    # limit is off by far less (R + L s are exact)
    assert semi == pytest.approx(truth, rel=SQRT_ERROR)
    assert abs(truth - plain) > 3 * SQRT_ERROR * truth     # a move the test can see
    assert any("Oustaloup" in w for w in res.warnings)
    assert not any("is not used" in w for w in res.warnings)
    print(f"Kp_max plain {plain:.6g}, semi {semi:.6g}, exact {truth:.6g} V/m")


def test_the_approximation_error_is_as_stated():
    assert sqrt_error() <= SQRT_ERROR
    f = np.logspace(np.log10(ERROR_BAND_HZ[0]), np.log10(ERROR_BAND_HZ[1]), 400)
    for extra in ({"K_s": K_S}, {"L2": L2, "K_e": 0.05}, {"L2": L2, "R2": R2, "K_e": 0.05},
                  {"L2": L2, "R2": R2}):
        act = replace(thesis_actuator(), **extra)
        z = coil_impedance(act)
        exact = act.coil_impedance(f)
        err = np.max(np.abs(z(2j * np.pi * f) - exact) / np.abs(exact))
        assert err <= (1e-12 if z.exact else SQRT_ERROR), (z.model, err)
        # the branch's state space (the loops' extra states) is the same Z_e
        A, B, C, D = z.branch_state_space()
        s = 2j * np.pi * f
        zb = np.array([(C @ np.linalg.solve(si * np.eye(len(A)) - A, B))[0, 0] for si in s])
        ss = act.R + act.L * s + zb + D
        assert np.max(np.abs(ss - z(s)) / np.abs(z(s))) < 1e-9, z.model


def test_every_design_loop_sees_the_lossy_coil():
    """Delay, sampled and hybrid limits and the closed-loop FRF all move with L2R2."""
    from hid.datasets.examples import __path__ as ex

    structure = f"{ex[0]}/structure.toml"
    plain = design(_params(), K, delay=1e-3, dt=1e-3, structure=structure)
    lossy = design(_params(L2=L2, R2=R2), K, delay=1e-3, dt=1e-3, structure=structure)
    a, b = plain.schemes["ff_if"], lossy.schemes["ff_if"]
    for name in ("continuous", "delay", "sampled", "sampled_delay", "hybrid"):
        assert np.isfinite(b.limits[name]), name
        assert abs(b.limits[name] - a.limits[name]) > 1e-4 * a.limits[name], name
    assert not np.allclose(a.frf.h_cl, b.frf.h_cl, rtol=1e-6)
