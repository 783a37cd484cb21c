"""Decay analysis against analytic damped sinusoids and a Coulomb (dry-friction) decay."""

import numpy as np
import pytest
from fit_helpers import coulomb_decay, decay_signal

from hid.data.recording import Channel, Recording
from hid.errors import DataFormatError
from hid.identification.decay import analyse_recording, analyse_segment

FS = 2000.0
WN, ZETA = 9.608, 0.1144          # thesis current-off: sqrt(210/2.275), 5/(2 sqrt(210 m))
NOISE = 2e-6                      # m, LVDT noise
#: NLS estimates must sit within this many of their own standard errors of the truth
SIGMAS = 4.0
#: the exact log decrement on 50-sigma peaks is within this of the true zeta
LOGDEC_REL = 0.01
#: offset (m) and drift (m/s) of an 8 s record with 2 um noise: standard errors ~1e-8,
#: so 1e-6 only allows for the decay model's imperfect start
OFFSET_DRIFT_ABS = 1e-6
#: zeta_eq51 = delta / 2 pi and zeta_logdec = delta / sqrt(4 pi^2 + delta^2) come from the
#: same peaks up to their averaging: equal to 0.1 %
EQ51_REL = 1e-3
#: the thesis moving mass, stiffness and mechanical damping that WN and ZETA come from
THESIS_M, THESIS_K, THESIS_CM = 2.275, 210.0, 5.0
#: k = m w_n^2 from two 6 s decays: WN is rounded to 4 digits (6e-5) and w_n is measured
#: to ~1e-4; c_m = 2 m a: ZETA is rounded to 4 digits (3e-4) and a is measured to ~1e-3
MECH_K_REL, MECH_CM_REL = 1e-3, 5e-3


def _rec(x, mode="current-off", name="decay"):
    return Recording(name, FS, [Channel("d", "displacement", x, "m", "in")], mode, "decay")


def test_damped_sinusoid_with_offset_and_drift():
    rng = np.random.default_rng(1)
    t = np.arange(0, 8, 1 / FS)
    x = decay_signal(t, 4e-3, WN, ZETA, offset=1.3e-3, drift=2e-5) + rng.normal(0, NOISE,
                                                                              len(t))
    d = analyse_segment(t, x, FS)
    a, wd = ZETA * WN, WN * np.sqrt(1 - ZETA ** 2)
    assert abs(d.decay_rate - a) < SIGMAS * d.std["decay_rate"]
    assert abs(d.omega_d - wd) < SIGMAS * d.std["omega_d"]
    assert abs(d.zeta - ZETA) < SIGMAS * d.std["zeta"]
    assert abs(d.offset - 1.3e-3) < OFFSET_DRIFT_ABS
    assert abs(d.drift - 2e-5) < OFFSET_DRIFT_ABS
    assert abs(d.zeta_logdec - ZETA) < LOGDEC_REL * ZETA
    # eq 5.1 is the small-damping form: it overestimates by 1/sqrt(1 - zeta^2)
    assert d.zeta_eq51 == pytest.approx(d.zeta_logdec / np.sqrt(1 - d.zeta_logdec ** 2),
                                        rel=EQ51_REL)
    assert d.envelope_kind == "viscous"


def test_coulomb_decay_has_linear_envelope():
    """Dry friction F: each half cycle the amplitude drops by 2F/k (exact piecewise solution)."""
    wn, k, fc = 9.6, 210.0, 0.06
    t = np.arange(0, 6, 1 / FS)
    x = coulomb_decay(t, 4e-3, wn, fc / k)
    x += np.random.default_rng(2).normal(0, NOISE, len(t))
    d = analyse_segment(t, x, FS)
    assert d.envelope_kind == "coulomb"
    assert d.envelope_rss["coulomb"] < d.envelope_rss["viscous"]


def test_segments_mean_spread_and_mechanics():
    rng = np.random.default_rng(3)
    t = np.arange(0, 6, 1 / FS)
    parts = []
    for x0 in (3e-3, -2e-3):
        parts += [np.full(int(FS), x0), decay_signal(t, x0, WN, ZETA)]
    x = np.concatenate(parts)
    x = x + rng.normal(0, NOISE, len(x))
    an = analyse_recording(_rec(x))
    assert len(an.decays) == 2
    starts = [d.t_start for d in an.decays]
    # the analysis starts where the motion leaves the held value: within 20 ms of release
    assert 1.0 <= starts[0] < 1.02
    assert 8.0 <= starts[1] < 8.02
    mech = an.mechanical(THESIS_M)
    assert mech["k"] == pytest.approx(THESIS_K, rel=MECH_K_REL)
    assert mech["c_m"] == pytest.approx(THESIS_CM, rel=MECH_CM_REL)
    s = an.summary()
    assert s["n"] == 2
    # two unbiased estimates of one zeta: their spread is of the order of their errors
    err = max(d.std["zeta"] for d in an.decays)
    assert 0 < s["zeta"]["spread"] < SIGMAS * np.sqrt(2) * err
    assert abs(s["zeta"]["mean"] - ZETA) < SIGMAS * err


def test_too_short_decay_is_an_error():
    t = np.arange(0, 0.4, 1 / FS)  # less than one period of 0.65 s
    x = decay_signal(t, 3e-3, WN, ZETA) + np.random.default_rng(4).normal(0, NOISE, len(t))
    with pytest.raises(DataFormatError, match="too short to measure"):
        analyse_segment(t, x, FS, "short.csv")


def test_no_decay_in_noise():
    x = np.random.default_rng(5).normal(0, NOISE, 4000)
    with pytest.raises(DataFormatError):
        analyse_recording(_rec(x))


def test_decay_model_matches_current_off_eigenvalues():
    """a = c_m / 2m and w_d = sqrt(k/m - a^2) are the eigenvalues -a +- j w_d of A."""
    from hid.identification.problem import DecayItem, Problem
    from hid.models import thesis_actuator, thesis_parameters

    act = thesis_actuator()
    prob = Problem("electromagnetic", [], [], thesis_parameters().values())
    for mass in (0.0, 0.5):
        a, wd = prob.predict_decay(prob.values, DecayItem(0, 0, 1, 1, added_mass=mass))
        lam = np.linalg.eigvals(act.with_specimen(M=mass).state_space("current-off")[0])
        lam = lam[np.argmax(lam.imag)]
        assert a == pytest.approx(-lam.real, rel=1e-12)
        assert wd == pytest.approx(lam.imag, rel=1e-12)


@pytest.mark.parametrize("ramp, hold", [(1.0, 0.5), (2.0, 0.0), (3.0, 2.0), (5.0, 0.2)])
def test_push_then_release_starts_at_the_release(ramp, hold):
    """An engineer pushes the actuator slowly to the offset (a ramp), may hold, releases:
    the push is not part of the free decay, which is the analytic one from the release."""
    rng = np.random.default_rng(4)
    t = np.arange(0, 8 + ramp + hold, 1 / FS)
    x = decay_signal(np.clip(t - ramp - hold, 0, None), 3e-3, WN, ZETA)
    x = np.where(t < ramp, 3e-3 * t / ramp, x) + rng.normal(0, NOISE, len(t))
    (d,) = analyse_recording(_rec(x)).decays
    assert ramp + hold <= d.t_start < ramp + hold + 0.1  # after the release, within 0.1 s
    assert abs(d.zeta - ZETA) < SIGMAS * d.std["zeta"]
    assert abs(d.omega_d - WN * np.sqrt(1 - ZETA ** 2)) < SIGMAS * d.std["omega_d"]
