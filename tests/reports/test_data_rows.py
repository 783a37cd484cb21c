"""The data table's mean coherence: over the lines the stimulus excited, as the
low-coherence check counts them (a band-limited random test's demo FRF read 0.08 over
all its lines, 0.996 over the 302 it excited)."""

import numpy as np
import pytest
from scipy import signal

from hid.data import FRF
from hid.reports.data_section import frf_rows, mean_coherence


def _frf(coh):
    n = 2 if coh is None else len(coh)
    f = np.linspace(1.0, 100.0, n)
    return FRF(f, np.ones(n, complex), "stimulus", "displacement", "voltage",
               coherence=None if coh is None else np.asarray(coh, float), name="r")


def test_unexcited_lines_are_left_out():
    assert mean_coherence(_frf([0.99, 0.97, 0.0, 0.0])) == pytest.approx(0.98, abs=1e-12)
    assert frf_rows([_frf([0.99, 0.97, 0.0, 0.0])])[0][-1] == "0.98"
    assert mean_coherence(_frf([0.0, 0.0])) == 0.0
    assert mean_coherence(_frf(None)) is None
    assert frf_rows([_frf(None)])[0][-1] == "–"


def test_a_band_limited_random_test_against_scipy():
    """scipy.signal.coherence on the same record, averaged over the excited band."""
    from hid.data import Channel, Recording
    from hid.identification.frf_estimation import estimate_frfs

    fs, n = 1000.0, 30_000
    rng = np.random.default_rng(4)
    spec = np.fft.rfft(rng.standard_normal(n))
    freq = np.fft.rfftfreq(n, 1 / fs)
    spec[freq > 40.0] = 0.0                       # stimulus band-limited to 40 Hz
    u = np.fft.irfft(spec, n)
    b, a = signal.butter(2, 30.0, fs=fs)
    x = signal.lfilter(b, a, u) + 0.02 * np.std(u) * rng.standard_normal(n)
    rec = Recording("rand", fs, [Channel("stimulus", "stimulus", u, "V", "V"),
                                 Channel("displacement", "displacement", x, "m", "m")],
                    mode="voltage", stimulus="random")
    est = estimate_frfs(rec)
    frf = next(f for f in est.frfs if f.output == "displacement")
    nper = int(round(fs / np.diff(frf.freq_hz[:2])[0]))
    fw, cw = signal.coherence(u, x, fs=fs, nperseg=nper)
    band = (fw > 0) & (fw < 40.0)
    assert mean_coherence(frf) == pytest.approx(float(np.mean(cw[band])), abs=0.02)
    assert mean_coherence(frf) > 0.9 > float(np.mean(frf.coherence))
