"""Sampled-loop Kp limits: Jury (w-plane Routh) vs bisection on max |z|, vs python-control,
and Tustin without delay reproducing the continuous limit (bilinear map property)."""

import control
import numpy as np
import pytest

from hid.design.discrete import discrete_kp_limits, kp_max_bisect, sampled_loop_radius
from hid.design.feedforward import discrete_dc_gains, ff_gains
from hid.design.gain_limits import kp_limits
from hid.models import thesis_actuator
from hid.models.control import SCHEMES
from hid.models.loop import plant_state_space
from hid.models.specimens import spring

ACT = thesis_actuator()
H = 1e-3
TUSTIN_REL = 1e-7   # bilinear map is exact; the difference is eigen/round-off only
JURY_REL = 1e-6     # bisection tolerance (1e-9) plus eigenvalue round-off near |z| = 1
PC_STEP = 1e-4      # relative step for the python-control cross-check


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("K", [0.0, 1e4, 1e5])
def test_tustin_without_delay_equals_continuous(scheme, K):
    d = discrete_kp_limits(ACT, scheme, spring(K), H, "tustin", 0)
    assert d.kp_max == pytest.approx(float(kp_limits(ACT, scheme, K).kp_max), rel=TUSTIN_REL)


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("method,steps", [("zoh", 0), ("zoh", 1), ("tustin", 1)])
def test_jury_equals_bisection_on_spectral_radius(scheme, method, steps):
    spec = spring(5670.0)
    d = discrete_kp_limits(ACT, scheme, spec, H, method, steps)
    b = kp_max_bisect(ACT, scheme, spec, H, 1.0, 2 * d.kp_max, method, steps)
    assert d.kp_max == pytest.approx(b, rel=JURY_REL)
    assert sampled_loop_radius(ACT, d.kp_max * 0.999, scheme, spec, H, method, steps) < 1


def test_one_step_delay_lowers_the_limit():
    for K in (0.0, 1e4):
        z0 = discrete_kp_limits(ACT, "none", spring(K), H, "zoh", 0).kp_max
        z1 = discrete_kp_limits(ACT, "none", spring(K), H, "zoh", 1).kp_max
        assert z1 < z0 < float(kp_limits(ACT, "none", K).kp_max)


@pytest.mark.parametrize("K", [0.0, 1e4])
def test_zoh_limit_matches_python_control_sampled_loop(K):
    """python-control samples the plant (its own ZOH) and closes the loop; state-space
    form, because near z = 1 the transfer-function coefficients are ill-conditioned."""
    ss = plant_state_space(ACT, spring(K))
    g = control.sample_system(control.ss(ss.A, ss.B, ss.C[:1], 0), H, method="zoh")
    kmax = discrete_kp_limits(ACT, "none", spring(K), H, "zoh", 0).kp_max
    for fac, stable in ((1 - PC_STEP, True), (1 + PC_STEP, False)):
        poles = control.poles(control.feedback(kmax * fac * g, 1))
        assert bool(np.max(np.abs(poles)) < 1) is stable
    delay = control.ss(control.tf([1], [1, 0], H))  # one step of computation delay
    kd = discrete_kp_limits(ACT, "none", spring(K), H, "zoh", 1).kp_max
    for fac, stable in ((1 - PC_STEP, True), (1 + PC_STEP, False)):
        poles = control.poles(control.feedback(kd * fac * g * delay, 1))
        assert bool(np.max(np.abs(poles)) < 1) is stable


@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_discrete_dc_feedforward_equals_continuous(method):
    for K in (0.0, 5670.0, 1e5):
        c, d = ff_gains(ACT, K), discrete_dc_gains(ACT, K, H, method)
        for s in ("ff_r", "ff_x", "ff_if"):
            assert d[s] == pytest.approx(c[s], rel=1e-8)


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("steps", [0, 1])
def test_vectorised_bisection_equals_jury(scheme, steps):
    from hid.design.discrete import kp_max_bisect_batch

    K = np.linspace(0.0, 1e5, 6)
    batch = kp_max_bisect_batch(ACT, scheme, K, H, steps)
    jury = [discrete_kp_limits(ACT, scheme, spring(k), H, "zoh", steps).kp_max for k in K]
    np.testing.assert_allclose(batch, jury, rtol=JURY_REL)
