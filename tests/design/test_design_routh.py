"""Routh-Hurwitz helpers against numpy root finding (an independent truth)."""

import numpy as np
import pytest

from hid.design.routh import is_hurwitz, routh_column, stable_gain_intervals

MARGIN = 1e-6  # skip random polynomials with a root this close to the imaginary axis
rng = np.random.default_rng(4)


def test_routh_column_of_known_cubic():
    # (s + 1)(s + 2)(s + 3) = s^3 + 6 s^2 + 11 s + 6: column 1, 6, 10, 6
    np.testing.assert_allclose(routh_column(np.array([1.0, 6, 11, 6])), [1, 6, 10, 6])


@pytest.mark.parametrize("degree", [2, 3, 4, 5, 6])
def test_is_hurwitz_matches_roots(degree):
    polys = []
    for _ in range(300):
        n_pairs = degree // 2
        re = rng.normal(-1.0, 0.8, size=n_pairs + degree % 2)
        im = rng.normal(0, 3, size=n_pairs)
        roots = np.r_[re[:n_pairs] + 1j * im, re[:n_pairs] - 1j * im, re[n_pairs:]]
        polys.append(np.real(np.poly(roots)) * rng.uniform(0.5, 5))
    polys = np.array(polys)
    real = np.array([np.max(np.roots(p).real) for p in polys])
    keep = np.abs(real) > MARGIN
    np.testing.assert_array_equal(is_hurwitz(polys[keep]), real[keep] < 0)
    assert np.any(real[keep] < 0) and np.any(real[keep] > 0)  # both verdicts exercised


def test_stable_gain_intervals_match_scan():
    # p0 + g p1 with a stable window away from zero: (s+1)^4 - g... built to have 2 edges
    p0 = np.array([1.0, 2.0, 3.0, 0.5, -0.2])
    p1 = np.array([0.0, 0.0, 0.0, 1.0, 0.5])
    iv = stable_gain_intervals(p0, p1, -10, 50)
    g = np.linspace(-10, 50, 6001)
    ok = np.array([np.max(np.roots(np.polyadd(p0, gi * p1)).real) < 0 for gi in g])
    predicted = np.zeros_like(ok)
    for lo, hi in iv:
        predicted |= (g > lo) & (g < hi)
    edge = np.zeros_like(ok)
    for lo, hi in iv:
        edge |= (np.abs(g - lo) < 0.02) | (np.abs(g - hi) < 0.02)
    np.testing.assert_array_equal(ok[~edge], predicted[~edge])
    assert iv, "the family has a stable window"
