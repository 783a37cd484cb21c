"""Excitation signals for lab runs: odd random-phase multisines, band-limited noise, sweeps.

A multisine here is periodic in an integer number of samples, so one period is an
inverse real FFT of its line spectrum and a system's exact periodic steady state is the
inverse FFT of ``H(f) * S(f)`` (see :mod:`hid.datasets.synth`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.errors import DataFormatError


@dataclass(frozen=True)
class Multisine:
    """An odd multisine: lines ``bins`` of a period of ``period_samples`` samples."""

    fs: float
    period_samples: int
    bins: np.ndarray  # excited FFT bins (odd multiples of the fundamental)
    amplitudes: np.ndarray  # cosine amplitude of each line
    phases: np.ndarray  # rad

    @property
    def freq_hz(self) -> np.ndarray:
        return self.bins * self.fs / self.period_samples

    @property
    def period_s(self) -> float:
        return self.period_samples / self.fs

    def spectrum(self) -> np.ndarray:
        """rfft of one period (length period_samples // 2 + 1)."""
        spec = np.zeros(self.period_samples // 2 + 1, dtype=complex)
        spec[self.bins] = 0.5 * self.period_samples * self.amplitudes * np.exp(1j * self.phases)
        return spec

    def period(self, gain: np.ndarray | None = None) -> np.ndarray:
        """One period of the signal, optionally through complex per-line ``gain``."""
        spec = self.spectrum()
        if gain is not None:
            spec[self.bins] *= gain
        return np.fft.irfft(spec, self.period_samples)

    def rms(self, gain: np.ndarray | None = None) -> float:
        a = self.amplitudes if gain is None else self.amplitudes * np.abs(gain)
        return float(np.sqrt(0.5 * np.sum(a ** 2)))


def odd_multisine(fs: float, period_s: float, f_lo: float, f_hi: float,
                  rng: np.random.Generator) -> Multisine:
    """Flat-amplitude (unit) odd random-phase multisine with lines in [f_lo, f_hi]."""
    n = int(round(period_s * fs))
    if n < 4 or abs(n / fs - period_s) > 1e-9 * period_s:
        raise DataFormatError(f"multisine period {period_s} s is not a whole number of "
                              f"samples at {fs} Hz; choose period * fs integer")
    f0 = fs / n
    k = np.arange(1, n // 2, 2)  # odd bins below Nyquist
    k = k[(k * f0 >= f_lo) & (k * f0 <= min(f_hi, 0.45 * fs))]
    if len(k) == 0:
        raise DataFormatError(f"no odd multisine line between {f_lo} and {f_hi} Hz with a "
                              f"{period_s} s period")
    return Multisine(fs, n, k, np.ones(len(k)), rng.uniform(0, 2 * np.pi, len(k)))


def band_noise(n: int, fs: float, f_lo: float, f_hi: float,
               rng: np.random.Generator) -> np.ndarray:
    """Unit-RMS Gaussian noise, band-limited to [f_lo, f_hi] by an FFT mask."""
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1 / fs)
    spec[(f < f_lo) | (f > f_hi)] = 0.0
    x = np.fft.irfft(spec, n)
    return x / np.sqrt(np.mean(x ** 2))


def log_sweep(n: int, fs: float, f_lo: float, f_hi: float, taper_s: float = 0.5) -> np.ndarray:
    """Unit-amplitude logarithmic sine sweep from f_lo to f_hi with cosine-tapered ends."""
    t = np.arange(n) / fs
    T = n / fs
    r = np.log(f_hi / f_lo)
    x = np.sin(2 * np.pi * f_lo * T / r * (np.exp(t / T * r) - 1.0))
    m = min(int(taper_s * fs), n // 4)
    if m > 0:
        w = 0.5 * (1 - np.cos(np.pi * np.arange(m) / m))
        x[:m] *= w
        x[n - m:] *= w[::-1]
    return x
