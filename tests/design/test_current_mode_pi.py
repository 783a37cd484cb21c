"""The current-mode P loop's gain limit with a PI current amplifier (issue 23 item 3),
against the eigenvalues of the closed loop written here.

Independent state space: the actuator (with the spring K) inside the amplifier's PI
current loop ``u = K_a (e + w_i q)``, ``e = G_c s - i``, ``q' = e``, states
[x, x', i, q]; the outer loop ``s = Kp (r - x)``. The limit is the largest Kp with every
eigenvalue of ``A - Kp B C_x`` in the left half plane, found by bisection.
"""

from dataclasses import replace

import numpy as np
import pytest
from gain_oracle import largest_stable_gain, max_real

from hid.design.current_mode import current_mode_limits
from hid.models.electromagnetic import thesis_actuator
from hid.models.params import thesis_parameters
from hid.models.specimens import Specimen

ACT = thesis_actuator()
#: the Routh limit against the eigenvalue bisection (bisection stops at 1e-10 relative)
LIMIT_REL = 1e-6


def closed_loop(f_ic, f_ia, K):
    m, c, k, Bl, L, R, Gc = ACT.m, ACT.c_m, ACT.k + K, ACT.Bl, ACT.L, ACT.R, ACT.G_c
    Ka, wi = 2 * np.pi * f_ic * L - R, 2 * np.pi * f_ia
    A = np.array([[0, 1, 0, 0], [-k / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + Ka) / L, Ka * wi / L], [0, 0, -1.0, 0]])
    B = np.array([0, 0, Ka * Gc / L, Gc])
    return A, B, np.array([1.0, 0, 0, 0])


def eig_limit(f_ic, f_ia, K):
    A, B, Cx = closed_loop(f_ic, f_ia, K)

    def max_re(kp):
        return max_real(A - kp * np.outer(B, Cx))

    assert max_re(1e-9) < 0                  # the loop is stable at zero gain
    return largest_stable_gain(max_re)


@pytest.mark.parametrize("f_ic, f_ia, K", [(200.0, 20.0, 0.0), (200.0, 20.0, 1e4),
                                           (60.0, 3.0, 0.0), (100.0, 30.0, 1e4)])
def test_pi_current_mode_limit_is_the_eigenvalue_limit(f_ic, f_ia, K):
    lim = current_mode_limits(ACT, f_ic, Specimen(K=K), f_ia=f_ia)
    assert lim.kp_max == pytest.approx(eig_limit(f_ic, f_ia, K), rel=LIMIT_REL)
    assert lim.summary()["amplifier"] == (f"PI current loop, f_ic = {f_ic:.4g} Hz, "
                                          f"f_ia = {f_ia:.4g} Hz")
    # the integrator moves the limit: it is not the P loop's
    p_loop = current_mode_limits(ACT, f_ic, Specimen(K=K), f_ia=0.0).kp_max
    assert abs(lim.kp_max / p_loop - 1) > 100 * LIMIT_REL


def test_the_parameter_set_and_the_actuator_carry_the_pi_amplifier():
    ps = thesis_parameters()
    ps.set("f_ic", 200.0)
    ps.set("f_ia", 20.0)
    want = eig_limit(200.0, 20.0, 1e4)
    assert current_mode_limits(ps, spec=Specimen(K=1e4)).kp_max == pytest.approx(
        want, rel=LIMIT_REL)
    act = replace(ACT, f_ic=200.0, f_ia=20.0)
    assert current_mode_limits(act, spec=Specimen(K=1e4)).kp_max == pytest.approx(
        want, rel=LIMIT_REL)
    assert current_mode_limits(act, float("inf")).kp_max == float("inf")   # ideal


@pytest.mark.parametrize("delay", [1e-3, 3e-3])
def test_pi_current_mode_limit_with_a_delay_is_the_nyquist_crossing(delay):
    """With a pure delay on the stimulus the limit is where Kp G(jw) e^{-jw tau} first
    reaches -1: the smallest 1/|G| over the frequencies where angle(G) - w tau is an odd
    multiple of -pi (G = x/s of the state space written here, phase unwrapped)."""
    A, B, Cx = closed_loop(200.0, 20.0, 1e4)
    w = np.geomspace(1.0, 2e4, 400001)
    G = np.array([Cx @ np.linalg.solve(1j * wk * np.eye(4) - A, B) for wk in w[::100]])
    # refine on the fine grid by interpolating the smooth |G| and unwrapped phase
    wc = w[::100]
    ph = np.interp(w, wc, np.unwrap(np.angle(G))) - w * delay
    mag = np.exp(np.interp(w, wc, np.log(np.abs(G))))
    k = np.floor((ph + np.pi) / (2 * np.pi))          # which odd multiple of pi
    cross = np.nonzero(np.diff(k) != 0)[0]
    want = np.min(1.0 / mag[cross])
    got = current_mode_limits(ACT, 200.0, Specimen(K=1e4), delay=delay, f_ia=20.0)
    assert got.kp_max_delay == pytest.approx(want, rel=1e-3)
    assert got.kp_max_delay < got.kp_max                # the delay costs gain
