"""The actuator physics against independent truths: state-space eigenvalues, scipy.signal."""

import numpy as np
import pytest
from scipy import signal

from hid.errors import DesignError
from hid.models import EMActuator, HydraulicActuator, closed_loop, spring, thesis_actuator
from hid.models.control import SCHEMES, coil_voltage, feedforward_stiffness

REL = 1e-9  # polynomial algebra vs linear algebra: round-off only
FREQS = np.array([0.2, 1.53, 6.0, 25.0, 90.0])
#: L2 = 1 pH, R2 = 1 MOhm add ~1e-10 relative to the coil impedance at 90 Hz
EXT_VANISH_REL = 1e-6
#: polynomial roots (np.roots of a 3rd/4th-order polynomial) vs eigvals: root conditioning
CL_POLE_REL = 1e-7


@pytest.mark.parametrize("mode", ["voltage", "current"])
@pytest.mark.parametrize("out", range(4))
def test_paths_match_state_space(mode, out):
    act = thesis_actuator()
    A, B, C, D = act.state_space(mode)
    sys = signal.StateSpace(A, B[:, :1], C[out:out + 1], D[out:out + 1, :1])
    _, h = signal.freqresp(sys, 2 * np.pi * FREQS)
    path = f"{'xvai'[out]}s_{mode[0]}"
    np.testing.assert_allclose(act.response(path, FREQS, delay=False), h, rtol=REL)


def test_thesis_eq_5_10_current_over_voltage():
    """i/u = G_v (m s^2 + c s + k) / (L m s^3 + (cL + mR) s^2 + (Bl^2 + kL + cR) s + kR)."""
    a = thesis_actuator()
    s = 2j * np.pi * FREQS
    c = a.c_m + a.K_d
    expect = a.G_v * (a.m * s**2 + c * s + a.k) / (
        a.L * a.m * s**3 + (c * a.L + a.m * a.R) * s**2 + (a.Bl**2 + a.k * a.L + c * a.R) * s
        + a.k * a.R)
    np.testing.assert_allclose(a.response("is_v", FREQS, delay=False), expect, rtol=REL)


def test_delay_is_pure_phase():
    a = thesis_actuator()
    h0 = a.response("xs_v", FREQS, delay=False)
    h1 = a.response("xs_v", FREQS)
    np.testing.assert_allclose(np.abs(h1), np.abs(h0), rtol=REL)
    np.testing.assert_allclose(np.angle(h1 / h0), -2 * np.pi * FREQS * a.delay("xs_v"),
                               atol=1e-12)


def test_impedance_is_coil_plus_motional():
    a = thesis_actuator()
    s = 2j * np.pi * FREQS
    z = a.R + a.L * s + a.Bl**2 * s / (a.m * s**2 + a.c * s + a.k)
    np.testing.assert_allclose(a.response("ui_v", FREQS), z, rtol=REL)


def test_extended_coil_reduces_to_plain_when_parallel_branch_vanishes():
    a = thesis_actuator()
    b = EMActuator(**{**a.__dict__, "L2": 1e-12, "R2": 1e6})
    np.testing.assert_allclose(b.response("xs_v", FREQS), a.response("xs_v", FREQS),
                               rtol=EXT_VANISH_REL)


def test_extended_coil_impedance_is_r2_parallel_l2_in_series():
    """Z = R + L s + (R2 || L2 s) + Bl^2 s / (m s^2 + c s + k), the parallel branch by
    admittances (an independent form of the model's (R2 L2 s) / (R2 + L2 s))."""
    a = thesis_actuator()
    b = EMActuator(**{**a.__dict__, "L2": 0.02, "R2": 15.0})
    s = 2j * np.pi * np.array([1.0, 40.0, 300.0, 2000.0])
    z = (a.R + a.L * s + 1 / (1 / 15.0 + 1 / (0.02 * s))
         + a.Bl ** 2 * s / (a.m * s ** 2 + a.c * s + a.k))
    np.testing.assert_allclose(b.response("ui_v", s.imag / (2 * np.pi)), z, rtol=REL)


def _closed_loop_state_matrix(act, kp, scheme, K, E_F=1.0):
    """Closed loop built from the state space and the time-domain control law."""
    A, B, C, D = act.state_space("voltage")
    k_ff = feedforward_stiffness(act, spring(K), E_F)
    # u_coil = G_v * s; the law gives coil volts as a linear function of x (r = 0)
    du_dx = coil_voltage(scheme, kp, 0.0, 1.0, K * 1.0, k_ff, act.R, act.Bl)
    Acl = A.copy()
    Acl[:, 0] += B[:, 0] / act.G_v * du_dx + B[:, 1] * K
    return Acl


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("K", [0.0, 5670.0, 1e5])
def test_closed_loop_poles_equal_state_space_eigenvalues(scheme, K):
    act = thesis_actuator()
    kp, E_F = 900.0, 1.7
    cl = closed_loop(act, kp, scheme, spring(K), error_factor=E_F)
    ev = np.sort_complex(np.linalg.eigvals(_closed_loop_state_matrix(act, kp, scheme, K, E_F)))
    np.testing.assert_allclose(np.sort_complex(cl.poles()), ev, rtol=CL_POLE_REL)


def test_hydraulic_closed_loop_matches_eq_3_15():
    h = HydraulicActuator(K_act=2e9, p=100.0, zeta_a=0.1, omega_a=150.0)
    k, kp = 30.0, 0.4
    num, den = h.closed_loop(k, kp)
    p, z, w = h.p, h.zeta_a, h.omega_a
    expect = [1, p + 2 * z * w, k + 2 * p * z * w + w**2, k * (p + 2 * z * w) + p * w**2,
              kp * h.K_act + 2 * z * w * p * k]
    np.testing.assert_allclose(den, expect, rtol=REL)
    # independent algebra (python-control): x = H_ux u - H_fx F, F = k x, u = Kp (r - x)
    control = pytest.importorskip("control")
    s = control.tf("s")
    oil = s ** 2 + 2 * z * w * s + w ** 2
    h_ux, h_fx = h.K_act / (s * (s + p) * oil), (s + 2 * z * w) / (s * oil)
    x_u = h_ux * control.feedback(1, k * h_fx)
    x_r = control.feedback(kp * x_u, 1)
    jw = 2j * np.pi * FREQS
    np.testing.assert_allclose(np.polyval(num, jw) / np.polyval(den, jw),
                               control.evalfr(x_r, jw), rtol=REL)


#: trapezoid integration of the hold kernels on 20001 points: error ~ (h/20000)^2 f^2
HOLD_QUAD_TOL = 1e-7


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_hold_response_is_the_fourier_transform_of_its_kernel(hold):
    from hid.models.hold import hold_response

    fs = 500.0
    h = 1 / fs
    f = np.array([0.0, 1.0, 37.5, 125.0, 249.0, 400.0])
    # ZOH: the held value of the sample at t = 0 is seen on [0, h) (box of height 1/h);
    # FOH: linear interpolation spreads it over the triangle 1 - |t|/h on [-h, h]
    t = np.linspace(0.0, h, 20001) if hold == "zoh" else np.linspace(-h, h, 20001)
    kernel = np.full_like(t, 1 / h) if hold == "zoh" else (1 - np.abs(t) / h) / h
    ft = np.trapezoid(kernel * np.exp(-2j * np.pi * f[:, None] * t), t, axis=1)
    np.testing.assert_allclose(hold_response(f, fs, hold), ft, atol=HOLD_QUAD_TOL)
    with pytest.raises(DesignError, match="unknown hold"):
        hold_response(f, fs, "soh")


@pytest.mark.parametrize("mode, mass", [("current-off", 0.0), ("current-off", 0.5),
                                        ("current", 0.0)])
def test_mechanics_from_poles_inverts_the_state_space_eigenvalues(mode, mass):
    from hid.models.electromagnetic import mechanics_from_poles

    act = thesis_actuator().with_specimen(M=mass)
    lam = np.linalg.eigvals(act.state_space(mode)[0])
    lam = lam[np.argmax(lam.imag)]
    c, k = mechanics_from_poles(act.m, -lam.real, abs(lam))
    assert c == pytest.approx(act.c_m, rel=REL) and k == pytest.approx(act.k, rel=REL)


@pytest.mark.parametrize("c", [5.0, 11.0, 60.0, 200.0])  # under- and overdamped (c_crit 43.7)
def test_decay_of_mechanics_gives_the_state_space_poles(c):
    from hid.models.electromagnetic import decay_of_mechanics, mechanics_from_poles

    act = thesis_actuator()
    A = np.array([[0.0, 1.0], [-act.k / act.m, -c / act.m]])
    lam = np.linalg.eigvals(A)
    a, wd = decay_of_mechanics(act.m, c, act.k)
    if wd >= 0:  # -a +- j w_d
        np.testing.assert_allclose(np.sort_complex(lam), [-a - 1j * wd, -a + 1j * wd],
                                   rtol=REL)
        assert mechanics_from_poles(act.m, a, np.hypot(a, wd)) == pytest.approx((c, act.k))
    else:  # overdamped: real roots -a -+ |w_d|
        np.testing.assert_allclose(np.sort(lam.real), [-a + wd, -a - wd], rtol=REL)
