"""Nonlinear specimens: force laws, and the hybrid loop applies them to what it records."""

import numpy as np
import pytest

from hid.models.nonlinear import INCH, Contact, CoulombFriction, StiffeningSpring, make_specimen
from hid.models.params import thesis_parameters
from hid.models.structure import thesis_structure
from hid.simulation.options import Gains, RunOptions
from hid.simulation.simulate import simulate

DERIV = 1e-6   # central difference of the force law vs its tangent stiffness (relative)


@pytest.mark.parametrize("x", [-0.02, -0.003, 0.001, 0.0254])
def test_stiffening_spring_tangent_is_k1_one_plus_two_abs_x_in_inches(x):
    s = StiffeningSpring(4028.0)
    dx = 1e-7
    slope = (s.force(x + dx) - s.force(x - dx)) / (2 * dx)
    assert slope == pytest.approx(s.tangent_stiffness(x), rel=DERIV)
    assert s.tangent_stiffness(INCH) == pytest.approx(3 * 4028.0)   # 1 in: k1 (1 + 2)


def test_contact_is_stiff_in_compression_and_free_in_tension():
    c = Contact()
    assert c.k == 5670.0
    assert c.force(-0.01) == 0.0 and c.force(0.002) == pytest.approx(5670.0 * 0.002)
    g = Contact(5670.0, gap=0.001)
    assert g.force(0.0005) == 0.0 and g.force(0.003) == pytest.approx(5670.0 * 0.002)


def test_friction_saturates_at_the_coulomb_force():
    f = CoulombFriction(9.0)
    v = np.array([-1.0, -0.01, 0.0, 0.01, 1.0])
    F = np.array([f.force(0.0, vi) for vi in v])
    np.testing.assert_allclose(F[[0, -1]], [-9.0, 9.0], rtol=1e-12)
    assert F[2] == 0.0 and np.all(np.abs(F) <= 9.0)


@pytest.mark.parametrize("kind", ["stiffening", "contact", "friction"])
def test_hybrid_loop_applies_the_specimen_law_to_the_recorded_motion(kind):
    res = simulate(thesis_parameters(), specimen=kind,
                   gains=Gains(kp=925.0, k_i=0.0 if kind == "friction" else 4028.0),
                   ground_motion="sine:f=1,a=0.8,T=3",
                   run=RunOptions(compare_numerical=False, divergence_limit=1.0))
    assert res.config["path"] == "per-step" and res.stable
    spec = make_specimen(kind, thesis_structure().physical_stiffness)
    H = res.histories
    law = np.array([spec.force(x, v) for x, v in zip(H["x"], H["v_act"], strict=True)])
    np.testing.assert_allclose(H["F"], law, atol=1e-9 * max(np.max(np.abs(law)), 1.0))
    if kind == "friction":   # a damper only takes energy out of the actuator
        assert np.sum(0.5 * (H["F"][1:] + H["F"][:-1]) * np.diff(H["x"])) > 0


def test_mass_spring_damper_specimen_rides_on_the_actuator_exactly():
    """An msd specimen is folded into the actuator model; the recorded force is its law."""
    opts = {"m": 0.5, "c": 20.0}
    res = simulate(thesis_parameters(), specimen="msd", specimen_options=opts,
                   gains=Gains(kp=925.0, k_i=4028.0), ground_motion="sine:f=1,a=0.5,T=3",
                   run=RunOptions(compare_numerical=False, divergence_limit=1.0))
    H = res.histories
    k = thesis_structure().physical_stiffness
    acc = np.gradient(H["v_act"], 1e-3)
    law = k * H["x"] + 20.0 * H["v_act"] + 0.5 * acc
    assert res.config["path"] == "lti-fft" and res.stable
    assert np.max(np.abs(H["F"] - law)) < 1e-2 * np.max(np.abs(H["F"]))
