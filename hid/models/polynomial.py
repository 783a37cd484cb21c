"""Small helpers for polynomials in s (numpy order: highest power first)."""

from __future__ import annotations

import numpy as np


def padd(*polys: np.ndarray) -> np.ndarray:
    """Sum of polynomials of any lengths."""
    n = max(len(p) for p in polys)
    out = np.zeros(n)
    for p in polys:
        out[n - len(p):] += p
    return out


def pmul(*polys: np.ndarray) -> np.ndarray:
    """Product of polynomials."""
    out = np.array([1.0])
    for p in polys:
        out = np.convolve(out, p)
    return out


def trim(p: np.ndarray) -> np.ndarray:
    """Drop leading zero coefficients (keeps at least one)."""
    p = np.atleast_1d(np.asarray(p, dtype=float))
    nz = np.flatnonzero(p != 0)
    return p[nz[0]:] if len(nz) else p[-1:]


def freqresp(num: np.ndarray, den: np.ndarray, omega: np.ndarray,
             delay: float = 0.0) -> np.ndarray:
    """num(jw)/den(jw) * exp(-jw delay)."""
    s = 1j * np.asarray(omega, dtype=float)
    h = np.polyval(num, s) / np.polyval(den, s)
    if delay:
        h = h * np.exp(-s * delay)
    return h
