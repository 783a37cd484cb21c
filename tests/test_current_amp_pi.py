"""The current amplifier's inner loop, P or PI (issue 23 item 3), against state spaces
written here and evaluated by scipy.signal.

Independent generator: the amplifier is a voltage stage closing its current loop on the
coil, ``u = K_a (e + w_i q)``, ``e = g s - i``, ``q' = e`` (the PI's integrator state;
``w_i = 0`` and no ``q`` for the P loop), states [x, x', i, q]::

    m x'' = -k x - c_m x' + Bl i,    L i' = u - R i - Bl x',

K_a = 2 pi f_ic L - R; the command gain g makes the DC current G_c s (g = G_c for the PI,
G_c (K_a + R) / K_a for the P). The L2R2 coil adds the state i2 (the current in L2; R2
carries i - i2).
"""

import warnings
from dataclasses import replace

import numpy as np
import pytest
from scipy import signal

from hid.models.current_amp import describe
from hid.models.current_loop import current_loop_polys
from hid.models.electromagnetic import thesis_actuator

#: two exact evaluations of the same rational function (round-off only)
EXACT = 1e-8
ACT = thesis_actuator()
F = np.geomspace(0.05, 2000.0, 400)


def inner_loop_ss(act, f_ic, f_ia, L2R2=None):
    """(A, B) of actuator + amplifier, input the stimulus; states [x, x', i, q(, i2)]."""
    m, c, k, Bl, L, R, Gc = act.m, act.c_m, act.k, act.Bl, act.L, act.R, act.G_c
    Ka = 2 * np.pi * f_ic * L - R
    wi = 2 * np.pi * f_ia
    g = Gc if f_ia else Gc * (Ka + R) / Ka
    R2 = L2R2[1] if L2R2 else 0.0
    A = np.array([[0, 1, 0, 0], [-k / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + R2 + Ka) / L, Ka * wi / L], [0, 0, -1.0, 0]])
    B = np.array([0, 0, Ka * g / L, g])
    if L2R2:
        L2 = L2R2[0]
        A = np.pad(A, ((0, 1), (0, 1)))
        A[2, 4] = R2 / L
        A[4, 2], A[4, 4] = R2 / L2, -R2 / L2
        B = np.r_[B, 0.0]
    if not f_ia:                                # the P loop has no integrator state
        keep = [j for j in range(len(B)) if j != 3]
        A, B = A[np.ix_(keep, keep)], B[keep]
    return A, B


def scipy_frf(A, B, out, f):
    """scipy.signal.freqresp of output ``out`` (a row of C)."""
    sys = signal.StateSpace(A, B[:, None], np.atleast_2d(out), np.zeros((1, 1)))
    with warnings.catch_warnings():       # its tf's numerator has vanishing leading terms
        warnings.simplefilter("ignore", signal.BadCoefficients)
        return signal.freqresp(sys, 2 * np.pi * f)[1]


def _outputs(n):
    x, i, v = np.zeros(n), np.zeros(n), np.zeros(n)
    x[0], v[1], i[2] = 1.0, 1.0, 1.0
    return x, v, i


@pytest.mark.parametrize("f_ic, f_ia", [(200.0, 20.0), (60.0, 5.0), (200.0, 0.0),
                                        (40.0, 0.0)])
def test_current_mode_paths_are_the_state_space_of_the_inner_loop(f_ic, f_ia):
    act = replace(ACT, f_ic=f_ic, f_ia=f_ia)
    A, B = inner_loop_ss(ACT, f_ic, f_ia)
    x, v, i = _outputs(len(B))
    for path, out in (("is_c", i), ("xs_c", x), ("vs_c", v)):
        np.testing.assert_allclose(act.response(path, F, delay=False), scipy_frf(A, B, out, F),
                                   rtol=EXACT, err_msg=path)
    # the paths over the current monitor do not contain the amplifier
    np.testing.assert_allclose(act.response("xi_c", F), ACT.response("xi_c", F), rtol=EXACT)
    # the DC gain is G_c for either law
    assert abs(act.response("is_c", [1e-6], delay=False)[0]) == pytest.approx(ACT.G_c, rel=1e-5)


def test_lossy_coil_inside_the_inner_loop_both_evaluations():
    """The L2R2 coil (rational: tf) and the same with a tiny semi-inductance (direct
    evaluation) against the five-state state space."""
    L2, R2 = 0.03, 8.0
    act = replace(ACT, L2=L2, R2=R2, f_ic=150.0, f_ia=15.0)
    A, B = inner_loop_ss(ACT, 150.0, 15.0, (L2, R2))
    x, v, i = _outputs(len(B))
    for path, out in (("is_c", i), ("xs_c", x)):
        want = scipy_frf(A, B, out, F)
        np.testing.assert_allclose(act.response(path, F, delay=False), want, rtol=EXACT)
        direct = act._direct(path, F)             # the frequency-domain route (any coil)
        np.testing.assert_allclose(direct, want, rtol=EXACT)


def test_peak_for_the_pi_loop_notch_for_the_p_loop():
    """The documented feature at the current-mode resonance, on the state space: the PI
    loop's monitor peaks just below fn (1.05 at 1.36 Hz for f_ic 200, f_ia 20 Hz), the P
    loop's has a notch at fn and never exceeds G_c."""
    f = np.geomspace(0.5, 5.0, 20001)
    fn = np.sqrt(ACT.k / ACT.m) / (2 * np.pi)
    A, B = inner_loop_ss(ACT, 200.0, 20.0)
    pi = np.abs(scipy_frf(A, B, _outputs(4)[2], f)) / ACT.G_c
    assert pi.max() == pytest.approx(1.046, abs=0.002)
    assert f[pi.argmax()] == pytest.approx(1.36, abs=0.01) and f[pi.argmax()] < fn
    A, B = inner_loop_ss(ACT, 200.0, 0.0)
    p = np.abs(scipy_frf(A, B, _outputs(3)[2], f)) / ACT.G_c
    assert p.max() <= 1.0 + 1e-9
    assert f[p.argmin()] == pytest.approx(fn, rel=0.01) and p.min() < 0.9
    hid_pi = np.abs(replace(ACT, f_ic=200.0, f_ia=20.0).response("is_c", f, delay=False))
    assert hid_pi.max() / ACT.G_c == pytest.approx(pi.max(), rel=EXACT)


@pytest.mark.parametrize("f_ia", [0.0, 20.0])
def test_loop_polynomial_roots_are_the_closed_loop_eigenvalues(f_ia):
    """plant + Kp fb1 of the current-mode displacement loop s = Kp (r - x)."""
    kp = 3.0
    A, B = inner_loop_ss(ACT, 120.0, f_ia)
    x = _outputs(len(B))[0]
    eig = np.linalg.eigvals(A - kp * np.outer(B, x))
    lp = current_loop_polys(ACT, 120.0, f_ia=f_ia)
    np.testing.assert_allclose(np.sort_complex(np.roots(lp.plant + kp * np.pad(
        lp.fb1, (len(lp.plant) - len(lp.fb1), 0)))), np.sort_complex(eig), rtol=1e-7)


def test_bad_amplifier_parameters_are_one_line_errors():
    from hid.errors import DesignError

    with pytest.raises(DesignError, match="f_ic = 5.0 Hz must exceed R / \\(2 pi L\\)"):
        replace(ACT, f_ic=5.0)
    with pytest.raises(DesignError, match="f_ia = -1.0 Hz must be >= 0"):
        replace(ACT, f_ic=100.0, f_ia=-1.0)
    assert describe(200.0, 20.0) == "PI current loop, f_ic = 200 Hz, f_ia = 20 Hz"
    assert describe(None) == "ideal current amplifier"


def test_parameter_file_round_trips_the_amplifier(tmp_path):
    from hid.io.paramfile import read_params, write_params
    from hid.models.params import thesis_parameters

    ps = thesis_parameters()
    ps.set("f_ic", 210.0, std=4.0, status="estimated")
    ps.set("f_ia", 18.5, std=1.5, status="estimated")
    path = write_params(ps, tmp_path / "p.toml")
    text = path.read_text()
    assert "f_ia" in text and "Hz" in text
    back = read_params(path)
    assert back["f_ia"] == pytest.approx(18.5) and back["f_ia"].std == pytest.approx(1.5)
    act = type(ACT).from_params(back)
    assert (act.f_ic, act.f_ia) == (pytest.approx(210.0), pytest.approx(18.5))


@pytest.mark.parametrize("f_ia", [0.0, 20.0])
def test_current_mode_state_space_contains_the_amplifier(f_ia):
    """EMActuator.state_space('current') with the amplifier: its A, B against the test's
    state space (the same physics, written here), and its outputs' FRFs against the
    actuator's own current-mode paths; the force input is -1/m on x''."""
    act = replace(ACT, f_ic=200.0, f_ia=f_ia)
    A, B, C, D = act.state_space("current")
    A0, B0 = inner_loop_ss(ACT, 200.0, f_ia)
    np.testing.assert_allclose(A, A0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(B[:, 0], B0, rtol=1e-12, atol=1e-12)
    assert B[1, 1] == pytest.approx(-1 / ACT.m)
    for row, path in ((0, "xs_c"), (3, "is_c")):
        h = scipy_frf(A, B[:, 0], C[row], F) + D[row, 0]
        np.testing.assert_allclose(h, act.response(path, F, delay=False), rtol=EXACT)
    assert len(ACT.state_space("current")[0]) == 2          # the ideal amplifier


@pytest.mark.parametrize("f_ia", [0.0, 15.0])
def test_current_mode_state_space_with_the_lossy_coil(f_ia):
    """The L2R2 coil's branch state inside the amplifier's loop: the FRFs of
    EMActuator.state_space('current') against the test's five-state (four for P) system."""
    L2, R2 = 0.03, 8.0
    act = replace(ACT, L2=L2, R2=R2, f_ic=150.0, f_ia=f_ia)
    A, B, C, D = act.state_space("current")
    A0, B0 = inner_loop_ss(ACT, 150.0, f_ia, (L2, R2))
    x, _, i = _outputs(len(B0))
    np.testing.assert_allclose(scipy_frf(A, B[:, 0], C[0], F),
                               scipy_frf(A0, B0, x, F), rtol=EXACT)
    np.testing.assert_allclose(scipy_frf(A, B[:, 0], C[3], F),
                               scipy_frf(A0, B0, i, F), rtol=EXACT)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)),
                               np.sort_complex(np.linalg.eigvals(A0)), rtol=1e-9)
