"""The ZOH's matrix exponential of a batch: scipy's numbers bit for bit, and the
discretisation checked against a closed form (a mass on a spring, exact ZOH)."""

import numpy as np
from scipy import linalg

from hid.models.sampling import expm, zoh

#: the ZOH of a mass on a spring against its closed form: only round-off differs
CLOSED_FORM = 1e-12
#: ... and its Gamma, whose closed form cancels (1 - cos wh, wh = 1e-3: 6 digits lost)
CANCELLATION = 1e-9


def test_a_batch_is_scipys_expm_of_each_matrix_bit_for_bit():
    rng = np.random.default_rng(7)
    M = rng.normal(size=(3, 5, 4, 4)) * rng.choice([1e-3, 1.0, 30.0], size=(3, 5, 1, 1))
    M[0, 0] = np.triu(M[0, 0])                 # scipy's triangular branch too
    got = expm(M)
    assert got.shape == M.shape
    for idx in np.ndindex(M.shape[:-2]):
        assert np.array_equal(got[idx], linalg.expm(M[idx])), idx
    assert np.array_equal(expm(M[1, 2]), linalg.expm(M[1, 2]))


def test_zoh_of_a_batch_of_springs_is_the_closed_form():
    w = np.array([2.0, 15.0, 80.0])           # rad/s, unit mass
    h = 1e-3
    A = np.zeros((3, 2, 2))
    A[:, 0, 1], A[:, 1, 0] = 1.0, -w**2
    B = np.broadcast_to(np.array([[0.0], [1.0]]), (3, 2, 1))
    Phi, Gam = zoh(A, B, h)
    c, s = np.cos(w * h), np.sin(w * h)
    want_phi = np.stack([np.stack([c, s / w], -1), np.stack([-w * s, c], -1)], -2)
    want_gam = np.stack([(1 - c) / w**2, s / w], -1)[..., None]
    np.testing.assert_allclose(Phi, want_phi, rtol=CLOSED_FORM, atol=CLOSED_FORM)
    # (1 - cos wh) / w^2 loses digits to cancellation in the closed form itself
    np.testing.assert_allclose(Gam, want_gam, rtol=CANCELLATION, atol=CLOSED_FORM * h**2)
