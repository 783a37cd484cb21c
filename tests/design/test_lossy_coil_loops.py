"""The Monte-Carlo draws' loop and the dynamic feedforward's loop take the fitted coil's
Z_e(s) like the design's own loop: checked against a state space written here with the
L2R2 branch as an extra state (i2, the current in L2: R2 (i - i2) = L2 di2/dt), by its
eigenvalues."""

import numpy as np
import pytest
from gain_oracle import largest_stable_gain, max_real
from scipy import signal

from hid.design.dynamic_ff import butterworth
from hid.design.mc_limits import DesignCase, draw_limits
from hid.models.electromagnetic import EMActuator
from hid.models.params import thesis_parameters
from hid.models.specimens import Specimen

K = 1e4                       # N/m, the specimen spring
KP = 1000.0                   # V/m
L2, R2 = 2.0e-3, 3.0          # the loss branch (H, ohm)
#: eigenvalues / limits of the two models agree to this (relative)
RTOL = 1e-7
#: the bisection of the written-out Kp_max stops at this relative width
BISECT = 1e-9


def _params(lossy: bool):
    ps = thesis_parameters()
    if lossy:
        ps.set("L2", L2)
        ps.set("R2", R2)
    return ps


def _coil_rows(a, n):
    """A's rows 0..3 of [x, v, i, i2, ...] without the control law (voltage u = 0)."""
    A = np.zeros((n, n))
    A[0, 1] = 1.0
    A[1, :3] = [-(a.k + K) / a.m, -(a.c_m + a.K_d) / a.m, a.Bl / a.m]
    A[2, 1:4] = [-a.Bl / a.L, -(a.R + R2) / a.L, R2 / a.L]
    A[3, 2:4] = [R2 / L2, -R2 / L2]
    return A


def _p_loop(kp):
    """The P loop (no feedforward) on [x, v, i, i2]: u = -Kp x."""
    a = EMActuator.from_params(_params(True))
    A = _coil_rows(a, 4)
    A[2, 0] = -kp / a.L
    return A


def _dynamic_ff_loop(filt, kp=KP):
    """[x, v, i, i2, filter z]: u = -Kp x + (R F + L y') / Bl, F = K x, y = H F."""
    a = EMActuator.from_params(_params(True))
    Af, Bf, Cf, Df = signal.tf2ss(filt.b, filt.a)
    assert np.allclose(Df, 0)
    n = 4 + Af.shape[0]
    A = _coil_rows(a, n)
    A[4:, 0] = Bf[:, 0] * K
    A[4:, 4:] = Af
    cb = (Cf @ Bf)[0, 0]
    A[2, 0] += (-kp + (a.R + a.L * cb) * K / a.Bl) / a.L
    A[2, 4:] += (Cf @ Af)[0] / a.Bl          # L (Cf Af z) / Bl over L
    return A


@pytest.mark.parametrize("order,fc", [(1, 20.0), (2, 40.0)])
def test_dynamic_ff_loop_has_the_lossy_coil(order, fc):
    filt = butterworth(order, fc)
    spec = Specimen(K)
    lossy = EMActuator.from_params(_params(True))
    plain = EMActuator.from_params(_params(False))
    _, _, den = filt.closed_loop(lossy, spec, KP)
    truth = np.linalg.eigvals(_dynamic_ff_loop(filt))
    np.testing.assert_allclose(np.sort_complex(np.roots(den)), np.sort_complex(truth),
                               rtol=RTOL)
    _, _, den_plain = filt.closed_loop(plain, spec, KP)
    assert len(den_plain) < len(den)         # the branch is in the loop: one more pole


def test_monte_carlo_draw_limit_is_the_lossy_coils_eigenvalue_limit():
    ps = _params(True)
    case = DesignCase(ps, ("R",), "none", KP, Specimen(K))
    kp_max = draw_limits(case, ps)[1]
    assert max_real(_p_loop(1.0)) < 0 < max_real(_p_loop(1e6))
    truth = largest_stable_gain(lambda kp: max_real(_p_loop(kp)), BISECT)
    assert kp_max == pytest.approx(truth, rel=1e-6)
    plain = draw_limits(DesignCase(_params(False), ("R",), "none", KP, Specimen(K)),
                        _params(False))[1]
    assert abs(plain - kp_max) > 1e-3 * kp_max          # the coil matters here
