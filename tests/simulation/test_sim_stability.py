"""Chapter 7: actuator delay destabilises CAA; I-modification within the design bounds
restores it; metrics (delay, energy error, FRF) against analytic truths."""

import numpy as np
import pytest

from hid.design.hybrid import first_ki_interval
from hid.models.electromagnetic import thesis_actuator
from hid.models.hybrid_loop import hybrid_system
from hid.models.params import thesis_parameters
from hid.models.structure import LB_PER_IN, LB_S2_PER_IN, chain, thesis_structure
from hid.simulation import metrics
from hid.simulation.options import Gains, RunOptions
from hid.simulation.simulate import simulate

KP = 925.0
SINE = "sine:f=1,a=0.5,T=20"
DELAY_TOL = 0.05     # samples: parabolic refinement of the correlation peak
ENERGY_REL = 1e-3    # trapezoid sum over 1000 samples per cycle vs pi k A^2 sin(w delta)
FRF_REL = 0.02       # CAA at 0.5 ms: frequency warping Omega^2/12 near the sharp resonances
HYB_FRF_MEDIAN = 2e-3  # sampled (ZOH + CAA at 0.2 ms) vs continuous loop: O(h) half-sample lag
HYB_FRF_MAX = 1e-2     # worst line: the first resonance (2.4 Hz), where phase errors matter most


def _undamped():
    m, k = 0.02 * LB_S2_PER_IN, 23 * LB_PER_IN
    return chain([m] * 3, [k] * 3, [0.0] * 3)


def test_caa_undamped_with_delayed_actuator_goes_unstable():
    res = simulate(thesis_parameters(), structure=_undamped(), gains=Gains(kp=KP, k_i=0.0),
                   ground_motion=SINE)
    assert not res.stable
    assert res.diverged_at is not None and 0 < res.diverged_at < 20
    assert res.loop_spectral_radius > 1.0
    assert "diverged at t =" in res.message
    assert np.all(np.isfinite(res.histories["u"]))           # stopped, not a file of NaNs
    assert len(res.t) == int(round(res.diverged_at / 1e-3)) + 1


def test_i_modification_within_design_bounds_restores_stability():
    st = _undamped()
    lo, hi = first_ki_interval(thesis_actuator(), st, KP)    # continuous design bounds
    assert 0 < lo < hi < np.inf
    mid = simulate(thesis_parameters(), structure=st, gains=Gains(kp=KP, k_i=0.5 * (lo + hi)),
                   ground_motion=SINE)
    assert mid.stable and mid.diverged_at is None and mid.loop_spectral_radius < 1.0
    over = simulate(thesis_parameters(), structure=st, gains=Gains(kp=KP, k_i=2.0 * hi),
                    ground_motion=SINE)
    assert not over.stable                                   # over-compensation (Fig 7.10)


def test_ideal_actuator_with_undamped_structure_is_marginal():
    res = simulate(thesis_parameters(), structure=_undamped(), actuator={"kind": "ideal"},
                   ground_motion=SINE)
    assert res.stable and res.loop_spectral_radius == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("lag", [0.0, 2.37, 11.5])
def test_delay_estimate_recovers_a_fractional_lag(lag):
    h = 1e-3
    t = np.arange(20000) * h
    f = np.array([0.7, 1.9, 3.1])
    def sig(tt):
        return np.sum(np.sin(2 * np.pi * np.outer(tt, f) + [0.3, 1.0, 2.0]), axis=1)
    est = metrics.delay_estimate(sig(t), sig(t - lag * h), h)
    assert est / h == pytest.approx(lag, abs=DELAY_TOL)


def test_energy_error_of_a_lagging_spring_is_eq_7_2():
    """Energy in per cycle: pi k A^2 sin(w delta) (eq 7.2 for small delta: k A^2 pi w delta);
    zero when the I-modification uses the true stiffness, negative when it over-compensates."""
    k, A, f, delta, h = 4000.0, 0.01, 1.0, 0.004, 1e-3
    w = 2 * np.pi * f
    t = np.arange(int(5 / f / h) + 1) * h           # five whole cycles
    r = A * np.sin(w * t)
    x = A * np.sin(w * (t - delta))
    E = metrics.energy_error(k * x, r, k * r)
    assert E == pytest.approx(5 * np.pi * k * A * A * np.sin(w * delta), rel=ENERGY_REL)
    assert abs(metrics.energy_error(k * x + k * (r - x), r, k * r)) < 1e-12
    assert metrics.energy_error(k * x + 2 * k * (r - x), r, k * r) == pytest.approx(-E, rel=1e-9)


def test_energy_error_sign_follows_the_loop_stability():
    """Without I-modification the lag adds energy; K_I above the stiffness removes it."""
    kw = dict(ground_motion=SINE,
              run=RunOptions(duration=4.0, compare_numerical=False, divergence_limit=10.0))
    lagging = simulate(thesis_parameters(), gains=Gains(kp=KP, k_i=0.0), **kw)
    imod = simulate(thesis_parameters(), gains=Gains(kp=KP, k_i=6000.0), **kw)
    assert lagging.energy_error() > 0 > imod.energy_error()
    H = imod.histories
    assert H["E_err"][-1] == imod.energy_error() == imod.summary()["energy_error"]


def test_multisine_frf_of_numerical_solution_matches_structure_frf():
    st = thesis_structure()
    res = simulate(thesis_parameters(), actuator={"kind": "ideal"}, run={"dt": 5e-4},
                   ground_motion="multisine:f=0.5-15,a=0.5,T=10,seed=2,periods=3")
    frf = res.frf(0)
    exact = metrics.structure_frf(st.M, st.C, st.K, st.r, frf.freq_hz, 0)
    rel = np.abs(frf.response - exact) / np.abs(exact)
    assert np.median(rel) < FRF_REL / 4 and np.max(rel) < FRF_REL
    assert len(res.frfs) == 2 * st.n                      # hybrid and numerical, every DOF


def test_hybrid_frf_matches_continuous_hybrid_model():
    """Sampled hybrid loop (actuator model, FF_if, I-modification, no delay, h = 0.2 ms) vs
    the continuous loop of hid.models.hybrid_loop (independent assembly). The physical
    spring carries no dashpot here, because that model moves it onto the specimen."""
    m, k, c = 0.02 * LB_S2_PER_IN, 23 * LB_PER_IN, 17.5
    st = chain([m] * 3, [k] * 3, [0.0, c, c])
    res = simulate(thesis_parameters(), structure=st, gains=Gains(kp=KP, k_i=4900.0),
                   actuator={"delay": 0.0}, run={"dt": 2e-4},
                   ground_motion="multisine:f=0.5-12,a=0.3,T=10,seed=4,periods=3")
    frf = res.frf(0)
    hs = hybrid_system(thesis_actuator(), st, KP, "ff_if", 4900.0)
    cq = np.zeros(hs.A.shape[0])
    cq[0] = 1.0
    eye = np.eye(len(cq))
    H = np.array([cq @ np.linalg.solve(2j * np.pi * f * eye - hs.A, hs.B[:, 0])
                  for f in frf.freq_hz])
    rel = np.abs(frf.response - H) / np.abs(H)
    assert res.stable and np.median(rel) < HYB_FRF_MEDIAN and np.max(rel) < HYB_FRF_MAX
