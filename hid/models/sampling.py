"""Discretisation of continuous systems: the one zero-order hold (and Tustin) of hid.

A zero-order hold keeps the input constant over a step ``h``, so ``x' = A x + B u``
becomes ``q_{n+1} = Phi q_n + Gamma u_n`` with ``Phi = e^{A h}`` and
``Gamma = int_0^h e^{A t} dt B``, both read off one augmented matrix exponential
``expm([[A, B], [0, 0]] h)``. Outputs ``y = C x + D u`` are unchanged. Tustin's rule
(``"tustin"``) is the bilinear map ``s = (2/h)(z - 1)/(z + 1)``.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg, signal

from hid.errors import DesignError

#: discretisations every sampled model in hid accepts
METHODS = ("zoh", "tustin")


def zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Phi, Gamma)`` of the zero-order hold over ``h`` (s); ``A`` may be batched (..., n, n)."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = A.shape[-1], B.shape[-1]
    aug = np.zeros(np.broadcast_shapes(A.shape[:-2], B.shape[:-2]) + (n + m, n + m))
    aug[..., :n, :n], aug[..., :n, n:] = A, B
    e = expm(aug * h)
    return e[..., :n, :n], e[..., :n, n:]


def expm(M: np.ndarray) -> np.ndarray:
    """``scipy.linalg.expm`` of ``M`` (..., n, n), a batch one matrix at a time.

    The same numbers, bit for bit (tests/models/test_sampling.py): scipy 1.17's batched
    call spent 0.95 s on 200 4 x 4 matrices that its calls one by one take 10 ms for (the
    design's 200-stiffness grids of the ZOH plant, :func:`hid.models.digital.zoh_plant_batch`)."""
    M = np.asarray(M, dtype=float)
    if M.ndim == 2:
        return linalg.expm(M)
    flat = M.reshape((-1,) + M.shape[-2:])
    out = np.empty_like(flat)
    for k, m in enumerate(flat):
        out[k] = linalg.expm(m)
    return out.reshape(M.shape)


def balance(A: np.ndarray, B: np.ndarray,
            C: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The same system with diagonally balanced states (scipy's ``matrix_balance``).

    Discretise this form of a companion realisation with coefficients of 1e14: ``expm``
    loses its fast poles otherwise.
    """
    A, B, C = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C))
    _, T = linalg.matrix_balance(A, permute=False)
    t = np.diag(T)
    return A * t[None, :] / t[:, None], B / t[:, None], C * t[None, :]


def discretise(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, h: float,
               method: str = "zoh") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(Phi, Gamma, Cd, Dd)`` of ``(A, B, C, D)`` at step ``h`` with ``method``."""
    if method not in METHODS:
        raise DesignError(f"unknown discretisation '{method}'; use zoh or tustin")
    if not h > 0:
        raise DesignError(f"step h = {h} s must be > 0")
    if method == "zoh":
        phi, gam = zoh(A, B, h)
        return phi, gam, np.asarray(C, dtype=float), np.asarray(D, dtype=float)
    phi, gam, cd, dd, _ = signal.cont2discrete((A, B, C, D), h, method="bilinear")
    return phi, gam, cd, dd


def discretise_tf(num: np.ndarray, den: np.ndarray, h: float,
                  method: str = "tustin") -> tuple[np.ndarray, np.ndarray]:
    """``(num_z, den_z)`` of the SISO transfer function ``num/den`` at step ``h``."""
    if method not in METHODS:
        raise DesignError(f"unknown discretisation '{method}'; use zoh or tustin")
    numd, dend, _ = signal.cont2discrete((num, den), h,
                                         method="bilinear" if method == "tustin" else "zoh")
    return np.atleast_1d(np.squeeze(numd)), np.asarray(dend, dtype=float)
