"""The hybrid loop's batched gain scan (HybridLoop.max_real_many) against the same loop
built one gain at a time (HybridLoop.system, checked against time simulation in
test_design_hybrid), and the bounds found with and without it."""

import numpy as np
import pytest

import hid.design.hybrid as hybrid
from hid.models import thesis_actuator
from hid.models.electromagnetic import EMActuator
from hid.models.hybrid_loop import HybridLoop
from hid.models.params import thesis_parameters
from hid.models.structure import thesis_structure

#: the stacked matrices are the same arithmetic; BLAS may sum a 2-term product in
#: another order: equal to this fraction of the loop's spectral radius
SCAN_REL = 1e-12


def _lossy():
    ps = thesis_parameters()
    ps.set("L2", 2.0e-3)
    ps.set("R2", 3.0)
    return EMActuator.from_params(ps)


@pytest.mark.parametrize("act", [thesis_actuator(), _lossy()], ids=["L", "L2R2"])
@pytest.mark.parametrize("scheme", ["none", "ff_x", "ff_if"])
@pytest.mark.parametrize("delay", [0.0, 1e-3, 5e-3])
def test_the_batched_scan_is_the_loop_gain_by_gain(act, scheme, delay):
    loop = HybridLoop.prepare(act, thesis_structure(), scheme, 1.05)
    kp = np.r_[0.0, np.geomspace(1e-2, 1e4, 60)]
    for k_i in (0.0, 4900.0):
        one = [loop.system(g, k_i, delay) for g in kp]
        want = np.array([s.max_real() for s in one])
        radius = np.array([np.max(np.abs(s.eigenvalues())) for s in one])
        got = loop.max_real_many(kp, k_i, delay)
        assert np.all(np.abs(got - want) <= SCAN_REL * radius)
    ki = np.linspace(0.0, 3e5, 40)
    want = np.array([loop.system(3.0, g, delay).max_real() for g in ki])
    assert np.allclose(loop.max_real_many(3.0, ki, delay), want, rtol=0,
                       atol=SCAN_REL * np.max(np.abs(want)) + 1e-9)


def test_bounds_are_the_same_with_the_gain_by_gain_scan(monkeypatch):
    act, st = thesis_actuator(), thesis_structure()
    fast = hybrid.hybrid_bounds(act, st, 2.0, "ff_if", 4900.0, 1.05, delay=2e-3)

    def one_by_one(self, kp, k_i=0.0, delay=0.0):
        kp, k_i = np.broadcast_arrays(np.atleast_1d(kp), np.atleast_1d(k_i))
        return np.array([self.system(a, b, delay).max_real() for a, b in zip(kp, k_i,
                                                                             strict=True)])
    monkeypatch.setattr(HybridLoop, "max_real_many", one_by_one)
    slow = hybrid.hybrid_bounds(act, st, 2.0, "ff_if", 4900.0, 1.05, delay=2e-3)
    assert fast.kp_intervals == slow.kp_intervals and fast.kp_intervals
    assert fast.ki_intervals == slow.ki_intervals and fast.ki_intervals
    assert np.allclose(fast.kp_max_real, slow.kp_max_real, rtol=1e-9, atol=1e-9)


def test_an_empty_scan():
    loop = HybridLoop.prepare(thesis_actuator(), thesis_structure(), "ff_if")
    assert loop.max_real_many(np.zeros(0)).shape == (0,)
    assert loop.max_real_many(np.zeros(0), 0.0, 1e-3).shape == (0,)
