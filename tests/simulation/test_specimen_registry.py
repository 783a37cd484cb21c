"""A new specimen is one registration (issue 21, item 7).

The registered kind here is the section-7.3.2 stiffening spring written again as a class
hid has never seen, so the run takes the Python stepping path; the built-in
``"stiffening"`` takes the compiled kernel. The two paths are independent codings of the
same loop, so the registered specimen must reproduce the built-in run to round-off.
"""

from dataclasses import dataclass

import numpy as np
import pytest

import hid
from hid.errors import HidError
from hid.models import nonlinear

#: the two stepping paths differ by summation order only
RTOL = 1e-9


@dataclass(frozen=True)
class Bristle:
    k1: float
    x_ref: float
    kind: str = "bristle"

    def force(self, x, v=0.0, a=0.0):
        return self.k1 * x * (1.0 + abs(x) / self.x_ref)

    def tangent_stiffness(self, x):
        return self.k1 * (1.0 + 2.0 * abs(x) / self.x_ref)

    @property
    def initial_stiffness(self):
        return self.k1

    def linear(self):
        return None


@pytest.fixture
def registry(monkeypatch):
    monkeypatch.setattr(nonlinear, "_KINDS", dict(nonlinear._KINDS))
    nonlinear.register_specimen("bristle", lambda k, **o: Bristle(k, o.get("x_ref", 0.0254)),
                                "test spring", ("x_ref",))


def _run(specimen):
    p, st = hid.example_params(), hid.example_structure()
    des = hid.design(p, structure=st, dt=1e-3)
    return hid.simulate(p, design=des, structure=st, specimen=specimen,
                        run={"duration": 3.0})


def test_a_registered_specimen_runs_like_the_builtin_it_copies(registry):
    assert "bristle" in nonlinear.specimen_kinds()
    ours, builtin = _run("bristle"), _run("stiffening")
    assert ours.stable and builtin.stable
    a, b = ours.histories.u, builtin.histories.u
    assert a.shape == b.shape
    assert np.max(np.abs(a - b)) <= RTOL * np.max(np.abs(b))


def test_an_unknown_specimen_lists_every_registered_kind(registry):
    with pytest.raises(HidError, match="bristle"):
        _run("no-such-spring")
