"""Standard errors and correlations from the Jacobian at the optimum.

``cov(theta) = s^2 (J^T J)^-1`` with ``s^2 = chi^2 / (N - p)`` (the residual noise; close
to 1 when the line variances are right). Log-parameters convert to SI as
``std(x) = x std(log x)`` (first order), delays as ``std(tau) = 1e-3 std(tau_ms)``.
With known noise the unscaled ``(J^T J)^-1`` is the Cramér–Rao bound.
"""

from __future__ import annotations

import numpy as np

from hid.identification.problem import DELAY_SCALE, is_delay


def covariance(jac: np.ndarray, fun: np.ndarray | None = None,
               scale: bool = True) -> tuple[np.ndarray, float]:
    """(cov of theta, s^2) from the Jacobian; pseudo-inverse guards rank loss."""
    n, p = jac.shape
    s2 = 1.0
    if scale and fun is not None and n > p:
        s2 = float(fun @ fun) / (n - p)
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    keep = sv > sv[0] * 1e-14 if len(sv) else sv > 0
    inv = (vt[keep].T / sv[keep] ** 2) @ vt[keep]
    return inv * s2, s2


def si_std(names: list[str], values: dict[str, float], cov: np.ndarray) -> dict[str, float]:
    """Standard deviation of each parameter in SI units."""
    d = np.sqrt(np.clip(np.diag(cov), 0, None))
    return {n: float(d[i] * (DELAY_SCALE if is_delay(n) else values[n]))
            for i, n in enumerate(names)}


def correlation(cov: np.ndarray) -> np.ndarray:
    """Correlation matrix of a covariance matrix."""
    d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    r = cov / np.outer(d, d)
    return np.clip((r + r.T) / 2, -1.0, 1.0)


def combination_std(grad: np.ndarray, cov: np.ndarray) -> float:
    """Std of a function of theta with gradient ``grad`` (first order)."""
    return float(np.sqrt(max(grad @ cov @ grad, 0.0)))


def fisher(jac: np.ndarray) -> np.ndarray:
    """Fisher information J^T J of noise-normalised residuals (its inverse is the CRB)."""
    return jac.T @ jac
