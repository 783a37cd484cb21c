"""A current-mode tracking run with the PI current amplifier (issue 23 item 3), against
scipy.signal.lsim of the continuous closed loop and dlsim of the sampled one, both
written here.

Independent state space: the actuator with the spring K inside the amplifier's PI loop,
``u = K_a (e + w_i q)``, ``e = G_c s - i``, ``q' = e``, states [x, x', i, q]; the
displacement loop ``s = Kp (r - x)``: continuous ``(A - Kp B C_x, Kp B)``, or sampled at
dt with a zero-order hold (scipy.signal.cont2discrete) and closed on the samples.
"""

from dataclasses import replace

import numpy as np
import pytest
from scipy import signal

from hid.design.current_mode import current_mode_limits
from hid.models.electromagnetic import thesis_actuator
from hid.models.specimens import Specimen
from hid.simulation.current_tracking import track_current_mode

ACT = thesis_actuator()
K, KP, DT = 1e4, 10.0, 1e-4
SQUARE = "square:a=0.001,f=0.25,T=8"
#: the sampled loop against the exact ZOH closed loop (round-off only), m
EXACT_M = 1e-12
#: the sampled loop against the continuous one: the hold's half-step lag, of the 1 mm step
CONTINUOUS_REL = 0.005
#: overshoot (percentage points) against the same metric of the continuous loop's response
OVERSHOOT_PTS = 0.5


def plant(f_ic, f_ia):
    m, c, k, Bl, L, R, Gc = ACT.m, ACT.c_m, ACT.k + K, ACT.Bl, ACT.L, ACT.R, ACT.G_c
    Ka, wi = 2 * np.pi * f_ic * L - R, 2 * np.pi * f_ia
    A = np.array([[0, 1, 0, 0], [-k / m, -c / m, Bl / m, 0],
                  [0, -Bl / L, -(R + Ka) / L, Ka * wi / L], [0, 0, -1.0, 0]])
    B = np.array([[0], [0], [Ka * Gc / L], [Gc]])
    return A, B, np.array([[1.0, 0, 0, 0]])


@pytest.fixture(scope="module")
def run():
    act = replace(ACT, f_ic=200.0, f_ia=20.0)
    return track_current_mode(act, KP, SQUARE, DT, Specimen(K=K))


def test_sampled_run_is_the_zoh_closed_loop(run):
    A, B, Cx = plant(200.0, 20.0)
    phi, gam, *_ = signal.cont2discrete((A, B, Cx, np.zeros((1, 1))), DT, method="zoh")
    cl = (phi - KP * gam @ Cx, KP * gam, Cx, np.zeros((1, 1)), DT)
    _, y, _ = signal.dlsim(cl, run.r)
    assert np.max(np.abs(run.x - y[:, 0])) < EXACT_M
    assert run.stable and run.amplifier == "PI current loop, f_ic = 200 Hz, f_ia = 20 Hz"


def test_run_follows_the_continuous_closed_loop(run):
    A, B, Cx = plant(200.0, 20.0)
    cl = signal.StateSpace(A - KP * B @ Cx, KP * B, Cx, np.zeros((1, 1)))
    _, y, _ = signal.lsim(cl, run.r, run.t)
    assert np.max(np.abs(run.x - y)) < CONTINUOUS_REL * 1e-3
    # current mode has no back-EMF damping: c_m alone, ~97 % overshoot (both computed by
    # the step-response standard of hid.simulation.tracking_metrics on the same command)
    from hid.simulation.tracking_metrics import tracking_metrics

    want = tracking_metrics(run.r, y, DT).overshoot_pct
    assert run.metrics.overshoot_pct == pytest.approx(want, abs=OVERSHOOT_PTS)
    # its steady state: Kp Bl G_c / (k + K + Kp Bl G_c), the PI loop has no DC current error
    kb = KP * ACT.Bl * ACT.G_c
    assert run.metrics.steady_state_ratio == pytest.approx(kb / (ACT.k + K + kb), rel=0.02)


def test_the_amplifier_changes_the_run_and_an_unstable_gain_says_so(run):
    ideal = track_current_mode(ACT, KP, SQUARE, DT, Specimen(K=K))
    assert ideal.amplifier == "ideal current amplifier"
    assert np.max(np.abs(ideal.x - run.x)) > 0.05 * 1e-3        # a visible difference
    lim = current_mode_limits(replace(ACT, f_ic=200.0, f_ia=20.0), spec=Specimen(K=K))
    bad = track_current_mode(replace(ACT, f_ic=200.0, f_ia=20.0), 1.2 * lim.kp_max,
                             "square:a=0.001,f=0.25,T=2", DT, Specimen(K=K))
    assert not bad.stable and any("UNSTABLE" in w for w in bad.warnings)
    assert bad.summary()["stable"] is False
