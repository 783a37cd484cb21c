"""Actuator discretisation: ZOH vs scipy, fractional delay vs a fine-grid lsim, loop limits."""

import numpy as np
import pytest
from scipy import signal

from hid.design.delay import kp_max_delay
from hid.design.gain_limits import kp_limits
from hid.models.electromagnetic import thesis_actuator
from hid.models.loop import loop_polys
from hid.models.specimens import spring
from hid.simulation.actuator import discretize
from hid.simulation.controller import actuator_loop_radius, default_kp

EXACT = 1e-11      # two matrix-exponential routes: round-off
LIMIT_REL = 5e-3   # sampled loop at h = 10 us (half-sample lag) vs the continuous Routh limit
DELAY_REL = 2e-4   # half-sample equivalence is first order in h; h <= 0.1 ms keeps it tight


def test_zero_delay_matches_cont2discrete_zoh():
    act = thesis_actuator()
    h = 1e-3
    d = discretize(act, h, delay=0.0, K=4028.0)
    A, B, C, D = act.with_specimen(4028.0).state_space("voltage")
    Ad, Bd, *_ = signal.cont2discrete((A, B[:, :1], C, D[:, :1]), h, method="zoh")
    np.testing.assert_allclose(d.Phi, Ad, atol=EXACT)
    np.testing.assert_allclose(d.G0 + d.G1, Bd[:, 0], atol=EXACT)
    assert d.d == 0 and d.f == 0.0


@pytest.mark.parametrize("tau_steps", [0.0, 0.3, 1.0, 2.0, 2.7])
def test_fractional_delay_matches_fine_grid_lsim(tau_steps):
    """Held stimulus delayed by tau: the split-interval update vs lsim on a 0.1 h grid."""
    act = thesis_actuator()
    h, sub = 1e-3, 10
    d = discretize(act, h, delay=tau_steps * h)
    rng = np.random.default_rng(1)
    s = rng.normal(size=60)
    q = np.zeros(3)
    hist = np.zeros(d.d + 2)                     # s_n, s_{n-1}, ... (zeros before t = 0)
    xs = [0.0]
    for sn in s:
        hist = np.r_[sn, hist[:-1]]
        q = d.step_linear(q, hist[d.d + 1], hist[d.d])
        xs.append(q[0])
    A, B, _, _ = act.state_space("voltage")
    tf = np.arange(len(s) * sub + 1) * h / sub
    shift = int(round(tau_steps * sub))
    u = np.r_[np.zeros(shift), np.repeat(s, sub), 0.0][:len(tf)]
    sys = signal.StateSpace(A, B[:, :1], np.eye(3)[:1], np.zeros((1, 1)))
    _, y, _ = signal.lsim(sys, u, tf, interp=False)
    np.testing.assert_allclose(xs, y[::sub], atol=EXACT * np.max(np.abs(y)) * 1e3)


@pytest.mark.parametrize("scheme,K", [("none", 0.0), ("ff_if", 4028.0), ("none", 4028.0)])
def test_sampled_loop_limit_tends_to_the_continuous_routh_limit(scheme, K):
    act = thesis_actuator()
    h = 1e-5
    d = discretize(act, h, delay=0.0, K=K)
    k_ff = act.k + K
    _, kmax = default_kp(d, scheme, k_ff, act.R, act.Bl, K)
    cont = float(kp_limits(act, scheme, K).kp_max)
    assert kmax == pytest.approx(cont, rel=LIMIT_REL)
    assert kmax < cont   # the sample-and-hold lag only removes margin


@pytest.mark.parametrize("scheme,K", [("ff_if", 4028.0), ("none", 0.0)])
@pytest.mark.parametrize("h", [2e-4, 1e-4])
def test_sampled_delayed_loop_limit_matches_continuous_delay_plus_half_sample(scheme, K, h):
    """A ZOH loop with delay tau behaves like a continuous loop delayed by tau + h/2
    (hid.design.delay, exact delay phase condition)."""
    act = thesis_actuator()
    d = discretize(act, h, 2e-3, K=K)
    _, kmax = default_kp(d, scheme, act.k + K, act.R, act.Bl, K)
    cont = kp_max_delay(loop_polys(act, scheme, spring(K)), 2e-3 + h / 2)
    assert kmax == pytest.approx(cont, rel=DELAY_REL)
    r_over = actuator_loop_radius(d, scheme, 1.01 * kmax, act.k + K, act.R, act.Bl, K)
    assert r_over > 1.0
