"""The tests' own stability oracle: the largest gain at which a loop written out in a test
is stable, by bisection on its eigenvalues (independent of hid's Routh and Nyquist
limits)."""

import numpy as np


def max_real(A: np.ndarray) -> float:
    """The largest real part of A's eigenvalues."""
    return float(np.max(np.linalg.eigvals(A).real))


def largest_stable_gain(max_re, rtol: float = 1e-10) -> float:
    """The gain where ``max_re(kp)`` (the loop's largest eigenvalue real part at gain kp)
    first reaches 0: doubling from 1 to bracket it, then bisection to ``rtol``."""
    lo, hi = 0.0, 1.0
    while max_re(hi) < 0:
        lo, hi = hi, 2 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if max_re(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)
