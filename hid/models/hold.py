"""Frequency responses of the holds that turn a sampled stimulus into a continuous one.

A generator that updates its output every ``1/fs`` seconds and keeps it constant in
between is a zero-order hold (ZOH): its impulse response is a box of width ``h = 1/fs``,
so ``G(f) = sinc(f h) exp(-j pi f h)`` (``sinc(x) = sin(pi x)/(pi x)``). A simulation
that interpolates the samples linearly is a first-order hold (FOH, non-causal triangle
of half-width ``h``): ``G(f) = sinc(f h)^2`` with zero phase. A measured FRF referred to
the sampled stimulus contains this factor; dividing by it removes it.
"""

from __future__ import annotations

import numpy as np

from hid.errors import DesignError

HOLDS = ("zoh", "foh")


def hold_response(freq_hz: np.ndarray, fs: float, hold: str) -> np.ndarray:
    """Complex response of a ``"zoh"`` or ``"foh"`` hold at rate ``fs`` (Hz), DC gain 1."""
    if hold not in HOLDS:
        raise DesignError(f"unknown hold '{hold}'; use {' or '.join(HOLDS)}")
    if not fs > 0:
        raise DesignError(f"sample rate fs = {fs} Hz must be > 0")
    r = np.asarray(freq_hz, dtype=float) / fs
    if hold == "foh":
        return np.sinc(r) ** 2 + 0j
    return np.sinc(r) * np.exp(-1j * np.pi * r)
