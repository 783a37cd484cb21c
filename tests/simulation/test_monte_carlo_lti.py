"""The linear fast path of Monte-Carlo draws (hid.simulation.lti_peaks): peaks and
tracking error without histories equal the blocked LTI kernel's (run_lti) and the Python
per-step loop's to 1e-9 relative; a loop whose spectral radius exceeds 1 is UNSTABLE
even when it has not yet diverged; a diverging draw stops where run_lti stops. Both of
its kernels (SIMD across draws, and one draw after another) equal an independent numpy
loop of the full state."""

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


def _systems(case, pss):
    loops = [MC.draw_loop(case, p) for p in pss]
    L = loops[0].lay
    W = loops[0].inputs(case.ag, *case.noise)
    systems = [(A, B, z0 * case.ag[0]) for A, B, z0 in (lp.lti() for lp in loops)]
    u = np.arange(L.sl["u"].start, L.sl["u"].stop)
    return systems, W, (u, L.idx("F"), L.idx("r"), L.idx("x"))


def _numpy_reference(systems, W, limit, u, iF, ir, ix, dtype=np.longdouble):
    """Written independently of hid.simulation.lti_peaks: the full recurrence
    z_(k+1) = A z_k + B w_k of every draw (no core split, numpy's own sums, in extended
    precision unless ``dtype``); a draw diverges at the first row k >= 1 where |u_j| or
    |x| exceeds the limit or is not finite; peaks and rms over the rows 0..that row (all
    rows if none)."""
    A, B, z = (np.array([s[i] for s in systems], dtype) for i in range(3))
    W = np.asarray(W, dtype)
    Z = np.empty((len(W) + 1, *z.shape), dtype)
    Z[0] = z
    with np.errstate(all="ignore"):
        for k, w in enumerate(W):
            z = np.einsum("dij,dj->di", A, z) + B @ w
            Z[k + 1] = z
        bad = ~np.all(np.abs(Z[:, :, np.r_[u, ix]]) <= limit, axis=2)
        bad[0] = False
        peaks, rms, stop = [], [], []
        for d in range(len(systems)):
            k = int(np.argmax(bad[:, d])) if bad[:, d].any() else -1
            Zd = Z[:k + 1 if k >= 0 else None, d]
            e = Zd[:, ir] - Zd[:, ix]
            peaks.append(np.r_[np.max(np.abs(Zd[:, u]), axis=0), np.max(np.abs(Zd[:, iF])),
                               np.max(np.abs(e))])
            rms.append(np.sqrt(np.mean(e * e)))
            stop.append(k)
    return np.array(peaks, float), np.array(rms, float), np.array(stop)


@pytest.mark.parametrize("lanes", [True, False])
def test_both_paths_equal_an_independent_numpy_loop(lanes):
    """Kp = 2100 V/m over 6 s: most draws diverge, each at its own step, the others do
    not; SIMD across draws (lanes) and one draw after another give the independent
    loop's divergence step exactly, its peaks and rms within 1e-9 relative (in fact
    1.3e-13: the truth is an extended-precision run)."""
    from hid.simulation.lti_peaks import run_peaks

    case, pss = _setup(2100.0, 6.0)
    systems, W, rows = _systems(case, pss)
    peaks, rms, stop = run_peaks(systems, W, case.limit, *rows, lanes=lanes)
    ref_peaks, ref_rms, ref_stop = _numpy_reference(systems, W, case.limit, *rows)
    np.testing.assert_array_equal(stop, ref_stop)
    assert 0 < (stop >= 0).sum() < len(stop)
    assert len(set(stop[stop >= 0])) > 1                   # at different steps
    np.testing.assert_allclose(peaks, ref_peaks, rtol=RTOL)
    np.testing.assert_allclose(rms, ref_rms, rtol=RTOL)


def test_lanes_over_several_blocks_equal_the_per_draw_path():
    """70 draws (more than one block of 64, not a multiple of the padding of 8): each
    lane's peaks, rms and divergence step are the per-draw path's (the same sums, term by
    term: equal to rounding), whatever its block and lane."""
    from hid.simulation import lti_lanes
    from hid.simulation.lti_peaks import run_peaks

    case, pss = _setup(2100.0, 6.0)
    systems, W, rows = _systems(case, pss)
    order = np.random.default_rng(3).integers(0, len(systems), 70)
    batch = [systems[i] for i in order]
    assert len(batch) > lti_lanes.BLOCK and len(batch) % lti_lanes.PAD
    one = run_peaks(systems, W, case.limit, *rows, lanes=False)
    many = run_peaks(batch, W, case.limit, *rows, lanes=True)
    np.testing.assert_array_equal(many[2], one[2][order])
    for got, want in zip(many[:2], one[:2], strict=True):
        np.testing.assert_allclose(got, want[order], rtol=1e-14, atol=0)


def _synthetic(D, rng):
    """Random loops with the structure of a hybrid loop's: five core states (u_1, u_2,
    x and two more), pure output registers F and r (zero columns), two inputs; half
    stable (spectral radius 0.95), half unstable (1.3: overflow near step 2700)."""
    systems = []
    for d in range(D):
        A = np.zeros((7, 7))
        core = rng.normal(size=(5, 5))
        A[:5, :5] = core * (0.95 if d % 2 else 1.3) / max(abs(np.linalg.eigvals(core)))
        A[5:, :5] = rng.normal(size=(2, 5))
        systems.append((A, rng.normal(size=(7, 2)), rng.normal(size=7)))
    return systems


@pytest.mark.parametrize("limit", [1e3, 1e300])
def test_nan_and_growth_stop_each_draw_at_its_own_step_on_both_paths(limit):
    """Stable draws, draws that grow past the limit (1e300: a few steps short of
    overflow) and two draws with a NaN in their initial state (NaN from step 1 on) in
    one batch: each stops at the independent numpy loop's step and leaves the other
    lanes alone; peaks (NaN where the reference's are) and rms as the reference's (in
    float64 as hid, whose sum of squares overflows past 1e154).
    (No limit at all is left out: where a state overflows, 0 * inf differs between a
    dense product, which the reference is, and one that skips the zero terms.)"""
    from hid.simulation.lti_peaks import run_peaks

    rng = np.random.default_rng(5)
    systems, W = _synthetic(40, rng), rng.normal(size=(3000, 2))
    for d in (4, 7):
        systems[d][2][3] = np.nan
    rows = (np.array([0, 1]), 5, 6, 2)                     # u, F, r, x
    ref = _numpy_reference(systems, W, limit, *rows, dtype=float)
    stable, grew = np.r_[1:7:2, 9:40:2], np.r_[0:4:2, 6:40:2]
    assert (ref[2][stable] < 0).all() and (ref[2][grew] > 1).all()
    assert len(set(ref[2][grew])) > 5                      # each at its own step
    assert ref[2][4] == ref[2][7] == 1
    for lanes in (True, False):
        peaks, rms, stop = run_peaks(systems, W, limit, *rows, lanes=lanes)
        np.testing.assert_array_equal(stop, ref[2])
        np.testing.assert_allclose(peaks, ref[0], rtol=RTOL, equal_nan=True)
        np.testing.assert_allclose(rms, ref[1], rtol=RTOL, equal_nan=True)
