"""A Monte-Carlo chunk's draws on the general compiled path run as one compiled call
(hid.simulation.batch_kernel): each draw's peaks, tracking error and verdict equal the
per-draw path's (compiled kernel, and the Python per-step loop) to 1e-9 relative, for
every specimen law and the exact-plant branch, diverging draws included."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hid import engine
from hid.design.draws import distribution, with_values
from hid.models.params import thesis_parameters
from hid.simulation import monte_carlo as MC
from hid.simulation.monte_carlo_batch import batchable, run_batch
from hid.simulation.simulate import simulate

STRUCTURE = "hid/datasets/examples/structure.toml"
GAINS = {"kp": 1400.0, "k_i": 4028.0, "scheme": "ff_if"}
RTOL = 1e-9
D = 12


def _params():
    ps = thesis_parameters()
    for name, rel in (("R", 0.03), ("Bl", 0.02), ("L", 0.05), ("m", 0.02)):
        ps.parameters[name] = replace(ps.parameters[name], std=rel * ps[name])
    return ps


def _setup(specimen, scale, duration, **extra):
    ps = _params()
    args = dict(structure=STRUCTURE, specimen=specimen, gains=GAINS,
                run={"scale": scale, "duration": duration}, **extra)
    dist = distribution(ps)
    case = MC._case(ps, dist, simulate(ps, **args), args)
    rows = dist.sample(D, engine.plan(D, 3, D)[0].rng())
    return case, [with_values(ps, dist.names, r) for r in rows]


def _compare(case, pss, want_bad=False):
    loops = {i: MC.draw_loop(case, p) for i, p in enumerate(pss)}
    assert all(batchable(lp, case.fast) for lp in loops.values())
    values = np.full((len(pss), len(case.quantities())), np.nan)
    bad = np.zeros(len(pss), bool)
    assert run_batch(case, loops, values, bad) == set(loops)
    for i, p in enumerate(pss):
        ref, ref_bad = MC.run_draw(case, p)
        assert bad[i] == ref_bad, i
        np.testing.assert_allclose(values[i], ref, rtol=RTOL, atol=0, equal_nan=True)
    if want_bad:
        assert 0 < bad.sum() < len(pss)      # the chunk mixes stable and diverging draws
    return values, bad


@pytest.mark.parametrize("specimen,scale", [("stiffening", 0.5), ("contact", 1.0),
                                            ("friction", 1.0)])
def test_batch_equals_the_per_draw_path(specimen, scale):
    _compare(*_setup(specimen, scale, 6.0))


def test_diverging_draws_stop_where_the_per_draw_path_stops():
    """El Centro x 0.5 on the stiffening specimen: some draws diverge (at their step)."""
    _compare(*_setup("stiffening", 0.5, 30.0), want_bad=True)


def test_exact_plant_branch_with_saturation():
    """A linear spring with a coil-voltage limit: the compiled path's exact plant."""
    _compare(*_setup("spring", 1.0, 6.0, actuator={"u_max": 40.0}))


def test_one_draw_equals_the_python_reference_loop():
    case, pss = _setup("stiffening", 0.5, 3.0)
    loops = {0: MC.draw_loop(case, pss[0])}
    values = np.full((1, len(case.quantities())), np.nan)
    run_batch(case, loops, values, np.zeros(1, bool))
    ref, _ = MC.run_draw(replace(case, fast=False), pss[0])
    np.testing.assert_allclose(values[0], ref, rtol=RTOL, equal_nan=True)


def test_chunks_use_the_batch(monkeypatch):
    """evaluate_chunk sends the compiled draws to the batch, not one by one."""
    case, _ = _setup("stiffening", 0.5, 3.0)
    calls = []
    monkeypatch.setattr(MC, "run_draw", lambda *a: calls.append(a) or (None, False))
    out = MC.evaluate_chunk((case, distribution(case.params)), engine.plan(6, 0, 6)[0])
    assert calls == [] and np.isfinite(out.values[out.valid, :-1]).all()


#: the batch and the single run step with the same functions (hid.simulation.em_step):
#: every state is the same double, only the rms sums in another order (sequential, pairwise)
RMS_RTOL = 1e-13


@pytest.mark.parametrize("specimen,scale,extra", [("stiffening", 0.5, {}),
                                                  ("friction", 1.0, {}),
                                                  ("spring", 1.0, {"actuator": {"u_max": 40.0}})])
def test_the_batch_is_the_single_run_bit_for_bit(specimen, scale, extra):
    case, pss = _setup(specimen, scale, 6.0, **extra)
    loops = {i: MC.draw_loop(case, p) for i, p in enumerate(pss)}
    values = np.full((len(pss), len(case.quantities())), np.nan)
    bad = np.zeros(len(pss), bool)
    run_batch(case, loops, values, bad)
    rms = loops[0].lay.n + 1                     # peaks of u_j, peak F, rms e, peak e
    for i, loop in loops.items():
        ref, ref_bad = MC.run_draw(case, pss[i], loop)
        assert bad[i] == ref_bad, i
        np.testing.assert_array_equal(np.delete(values[i], rms), np.delete(ref, rms))
        np.testing.assert_allclose(values[i, rms], ref[rms], rtol=RMS_RTOL)
