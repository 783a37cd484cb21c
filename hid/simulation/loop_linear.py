"""The linear map of a loop step, and its spectral radius: the ground floor of the one
stability analysis (:mod:`hid.simulation.loop`).

Every loop of hid (:class:`~hid.simulation.hybrid.HybridLoop`, the transfer loop of
:mod:`hid.simulation.rths_loop`, the actuator's own sampled loop) is, without noise,
converters and saturation, a linear map ``z' = A z + B w`` of its flat state.
:func:`linear_map` reads (A, B) off the loop's own step applied to unit vectors, so there
is no second model of the loop to keep in step with the first.
"""

from __future__ import annotations

import numpy as np


def linear_map(step, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of a linear step ``z' = step(z, w)`` with n states and m inputs, column by
    column from unit vectors (the loop's own arithmetic: no second model to keep in step)."""
    A = np.empty((n, n))
    B = np.empty((n, m))
    zero_w = np.zeros(m)
    for i in range(n):
        e = np.zeros(n)
        e[i] = 1.0
        A[:, i] = step(e, zero_w)
    for j in range(m):
        w = np.zeros(m)
        w[j] = 1.0
        B[:, j] = step(np.zeros(n), w)
    return A, B


def spectral_radius(A: np.ndarray) -> float:
    """Largest |eigenvalue| (0 for an empty matrix)."""
    return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
