"""Routh-Hurwitz for polynomials whose coefficients are affine in a gain.

``routh_column`` builds the first column of the Routh array for many polynomials at once
(coefficients along the last axis, highest power first). ``stable_gain_intervals`` finds
every interval of a gain g for which ``p0(s) + g p1(s)`` is Hurwitz: the Routh column
can change sign only where a root crosses the imaginary axis, i.e. where ``p(j w) = 0``
for some real w, which for an affine family means ``Im(p0(jw) conj p1(jw)) = 0`` (a real
polynomial in w) with ``g = -Re(p0 conj p1)/|p1|^2``; ``w = 0`` is the constant-term
crossing and ``w -> inf`` the loss of the leading coefficient. Between consecutive
crossing gains stability is constant and is decided by the Routh column at the midpoint.
"""

from __future__ import annotations

import numpy as np

from hid.models.polynomial import padd

#: relative size below which an imaginary part of a frequency root counts as zero
_REAL_ROOT_TOL = 1e-7


def routh_column(coeffs: np.ndarray) -> np.ndarray:
    """First column of the Routh array; ``coeffs`` has shape (..., n + 1)."""
    a = np.asarray(coeffs, dtype=float)
    n1 = a.shape[-1]
    width = (n1 + 1) // 2
    r0 = np.zeros(a.shape[:-1] + (width + 1,))
    r1 = np.zeros_like(r0)
    r0[..., : len(range(0, n1, 2))] = a[..., 0::2]
    r1[..., : len(range(1, n1, 2))] = a[..., 1::2]
    col = [r0[..., 0], r1[..., 0]]
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(n1 - 2):
            r2 = np.zeros_like(r0)
            r2[..., :-1] = (r1[..., :1] * r0[..., 1:] - r0[..., :1] * r1[..., 1:]) / r1[..., :1]
            col.append(r2[..., 0])
            r0, r1 = r1, r2
    return np.stack(col[:n1], axis=-1)


def is_hurwitz(coeffs: np.ndarray) -> np.ndarray:
    """True where every root has a negative real part (strict Routh test)."""
    col = routh_column(coeffs)
    lead = np.sign(col[..., :1])
    with np.errstate(invalid="ignore"):
        return np.all(col * lead > 0, axis=-1) & (lead[..., 0] != 0)


def _jw(p: np.ndarray, n: int) -> np.ndarray:
    """Coefficients (in w) of p(j w), p padded to degree n."""
    p = padd(np.zeros(n + 1), p)
    return p * (1j ** np.arange(n, -1, -1))


def crossing_gains(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Real gains g at which ``p0 + g p1`` has a root on the imaginary axis (or loses
    its leading coefficient), sorted."""
    n = max(len(p0), len(p1)) - 1
    q0, q1 = _jw(p0, n), _jw(p1, n)
    im = np.polysub(np.polymul(q0.imag, q1.real), np.polymul(q0.real, q1.imag))
    gains = []
    if np.any(im != 0):
        w = np.roots(np.trim_zeros(im, "f")) if np.any(im) else np.array([])
        scale = max(1.0, float(np.max(np.abs(w)))) if len(w) else 1.0
        w = w[np.abs(w.imag) <= _REAL_ROOT_TOL * scale].real
        for wi in w[w >= 0]:
            v0, v1 = np.polyval(q0, wi), np.polyval(q1, wi)
            if abs(v1) > 0:
                gains.append(-(v0 * np.conj(v1)).real / abs(v1) ** 2)
    pp0, pp1 = padd(np.zeros(n + 1), p0), padd(np.zeros(n + 1), p1)
    for idx in (0, n):  # leading coefficient lost; constant term through zero
        if pp1[idx] != 0:
            gains.append(-pp0[idx] / pp1[idx])
    return np.unique(np.asarray(gains, dtype=float))


def stable_gain_intervals(p0: np.ndarray, p1: np.ndarray, lo: float = 0.0,
                          hi: float = np.inf) -> list[tuple[float, float]]:
    """Open intervals of g in (lo, hi) for which ``p0 + g p1`` is Hurwitz."""
    n = max(len(p0), len(p1)) - 1
    pp0, pp1 = padd(np.zeros(n + 1), p0), padd(np.zeros(n + 1), p1)
    g = crossing_gains(pp0, pp1)
    edges = np.unique(np.r_[lo, g[(g > lo) & (g < hi)], hi])
    finite = edges[np.isfinite(edges)]
    span = float(np.max(np.abs(finite))) if len(finite) else 1.0
    mids = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if np.isinf(b):
            mids.append(a + max(span, 1.0))
        elif np.isinf(a):
            mids.append(b - max(span, 1.0))
        else:
            mids.append(0.5 * (a + b))
    ok = is_hurwitz(pp0[None, :] + np.asarray(mids)[:, None] * pp1[None, :])
    out: list[tuple[float, float]] = []
    for (a, b), good in zip(zip(edges[:-1], edges[1:], strict=True), ok, strict=True):
        if good:
            if out and out[-1][1] == a:
                out[-1] = (out[-1][0], float(b))
            else:
                out.append((float(a), float(b)))
    return out
