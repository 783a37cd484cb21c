"""The linear fast path of Monte-Carlo draws (hid.simulation.lti_peaks): peaks and
tracking error without histories equal the blocked LTI kernel's (run_lti) and the Python
per-step loop's to 1e-9 relative; a loop whose spectral radius exceeds 1 is UNSTABLE
even when it has not yet diverged; a diverging draw stops where run_lti stops."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hid import engine
from hid.design.draws import distribution, with_values
from hid.models.params import thesis_parameters
from hid.simulation import monte_carlo as MC
from hid.simulation.monte_carlo_batch import run_batch
from hid.simulation.simulate import simulate

STRUCTURE = "hid/datasets/examples/structure.toml"
RTOL = 1e-9
D = 16


def _setup(kp, duration, ff="ff_if"):
    ps = thesis_parameters()
    ps.parameters["m"] = replace(ps.parameters["m"], std=0.04 * ps["m"])
    ps.parameters["L"] = replace(ps.parameters["L"], std=0.08 * ps["L"])
    ps.parameters["R"] = replace(ps.parameters["R"], std=0.03 * ps["R"])
    args = dict(structure=STRUCTURE, gains={"kp": kp, "k_i": 4028.0, "scheme": ff},
                run={"duration": duration}, allow_unstable=True)
    dist = distribution(ps)
    case = MC._case(ps, dist, simulate(ps, **args), args)
    rows = dist.sample(D, engine.plan(D, 11, D)[0].rng())
    return case, [with_values(ps, dist.names, r) for r in rows]


def _batch(case, pss):
    loops = {i: MC.draw_loop(case, p) for i, p in enumerate(pss)}
    assert all(lp.linear for lp in loops.values())
    values = np.full((len(pss), len(case.quantities())), np.nan)
    bad = np.zeros(len(pss), bool)
    assert run_batch(case, loops, values, bad) == set(loops)
    return values, bad


@pytest.mark.parametrize("kp,duration", [(1400.0, 20.0), (1840.0, 4.0)])
def test_equals_the_blocked_lti_kernel(kp, duration):
    """Kp = 1840 V/m is near the loop's limit: some draws are unstable."""
    case, pss = _setup(kp, duration)
    values, bad = _batch(case, pss)
    for i, p in enumerate(pss):
        ref, ref_bad = MC.run_draw(case, p)
        assert bad[i] == ref_bad, i
        np.testing.assert_allclose(values[i], ref, rtol=RTOL, equal_nan=True)
    if kp == 1840.0:
        assert 0 < bad.sum() < D


def test_equals_the_python_per_step_loop():
    case, pss = _setup(1400.0, 5.0)
    values, _ = _batch(case, pss[:2])
    loop = MC.draw_loop(case, pss[1])
    W = loop.inputs(case.ag, *case.noise)
    L = loop.lay
    check = np.r_[np.arange(L.sl["u"].start, L.sl["u"].stop), L.idx("x")]
    Z, k = loop.run_loop(case.ag, W, case.limit, check)
    assert k is None
    ref = MC._quantities(loop, Z[:, L.keep()], values[1, -1])
    np.testing.assert_allclose(values[1], ref, rtol=RTOL)


def test_unstable_radius_is_unstable_before_it_diverges():
    """A loop beyond its limit, run for too short a time to diverge: UNSTABLE by its
    spectral radius (> 1), as the per-draw path says."""
    case, pss = _setup(2600.0, 0.3)
    values, bad = _batch(case, pss)
    radius = values[:, -1]
    assert (radius > 1).any()
    np.testing.assert_array_equal(bad, radius > 1 + 1e-7)
    assert np.isfinite(values[:, :-1]).all()          # none diverged within 0.3 s
