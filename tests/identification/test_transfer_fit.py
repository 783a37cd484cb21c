"""hid.identification.transfer_fit: a rational model of xm / u from an FRF, against a
known transfer function and against noisy lines."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from hid.errors import HidError
from hid.identification.transfer_fit import fit_transfer_frf

#: noise-free lines: the coefficients come back to rounding
EXACT_RTOL = 1e-7
#: 1 % complex noise per line: poles within 2 %
NOISY_POLE_RTOL = 0.02


def known():
    """A 4-pole, 1-zero system written here (poles at 5 Hz and 60 Hz, zero at 300 Hz)."""
    z = [-2 * np.pi * 300.0]
    p = [-2 * np.pi * 5 * (0.3 + 0.95j), -2 * np.pi * 5 * (0.3 - 0.95j),
         -2 * np.pi * 60 * (0.05 + 1j), -2 * np.pi * 60 * (0.05 - 1j)]
    num, den = signal.zpk2tf(z, p, 1.0)
    k = np.polyval(den, 0) / np.polyval(num, 0)
    return np.real(num) * k, np.real(den)


def test_noise_free_lines_give_the_coefficients_back():
    num, den = known()
    f = np.geomspace(0.5, 400, 300)
    _, H = signal.freqs(num, den, 2 * np.pi * f)
    fit = fit_transfer_frf(f, H, n_den=4, n_num=1)
    assert np.allclose(fit.den, den / den[0], rtol=EXACT_RTOL)
    assert np.allclose(fit.num, num / den[0], rtol=EXACT_RTOL)
    assert fit.residual_rms < 1e-8


def test_noisy_lines_give_the_poles_within_two_percent():
    num, den = known()
    f = np.arange(1.0, 400.0)
    _, H = signal.freqs(num, den, 2 * np.pi * f)
    rng = np.random.default_rng(2)
    Hn = H * (1 + 0.01 * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))))
    fit = fit_transfer_frf(f, Hn, n_den=4, n_num=1, weight=1 / np.abs(H))
    got = np.sort_complex(fit.poles)
    want = np.sort_complex(np.roots(den))
    assert np.all(np.abs(got - want) / np.abs(want) < NOISY_POLE_RTOL)


def test_fit_writes_a_transfer_file_the_loop_reads(tmp_path):
    from hid.io.transferfile import read_transfer

    num, den = signal.zpk2tf([], [-300, -400 + 300j, -400 - 300j], 1.2e8)
    f = np.geomspace(1, 300, 100)
    _, H = signal.freqs(num, den, 2 * np.pi * f)
    fit = fit_transfer_frf(f, H, n_den=3)
    p = fit.write(tmp_path / "ts.toml", 29.13, 114.2, 1.19e6)
    ts = read_transfer(p)
    assert np.allclose(ts.response(f), fit.response(f), rtol=1e-9)
    assert ts.specimen == (29.13, 114.2, 1.19e6)


@pytest.mark.parametrize("args, words", [
    (([1.0, 2.0], [1.0, 1.0], 2, 2), "below n_den"),
    (([1.0, 2.0], [1.0, np.nan], 2, 0), "finite"),
    (([1.0, 2.0, 3.0], [1.0, 1.0, 1.0], 5, 0), "lines"),
    (([1.0, 2.0], [1.0], 1, 0), "same length"),
])
def test_bad_input_says_what_to_change(args, words):
    with pytest.raises(HidError, match=words):
        fit_transfer_frf(*args)
