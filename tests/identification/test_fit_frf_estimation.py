"""FRF estimation against the state-space truth: H1/H2, periodic averaging and its variance,
streaming, and the detections (transient, distortion, Nyquist energy, low coherence)."""

import numpy as np
import pytest
from fit_helpers import multisine, recording, thesis, true_path

from hid.data.recording import Channel, Recording
from hid.errors import MissingChannelError
from hid.identification.frf_estimation import (
    blocks_of,
    estimate_frfs,
    estimate_from_blocks,
)

FS = 1000.0
P = 4000                      # samples per period (4 s, 0.25 Hz lines)
NOISE = {"displacement": 2e-6, "current": 5e-4}
DELAYS = {"displacement": 2e-3, "current": 1.5e-3}
#: mean over 80 lines of |H - H_true|^2 / var_hat, divided by its expectation 9/8 (var
#: estimated from 10 periods): an F(2, 18) mean, std 0.14 -> +-4 sigma band
CHI_BAND = (0.55, 1.45)
#: mean of 80 per-line variance estimates over theory, each from 40 periods (39 dof):
#: 1 sigma is about 2 %, so 5 % is 2.5 sigma
VAR_RATIO_TOL = 0.05
#: mean |H1 - H|^2 / var over ~480 lines: the Bendat-Piersol variance is first order and
#: counts 50 %-overlapping Hann segments as independent, so it is only good to tens of %
WELCH_CHI_BAND = (0.6, 1.6)
#: the same spectra summed in other block sizes: float64 round-off only
SAME_SUMS_REL, SAME_SUMS_ABS = 1e-10, 1e-12


def _ms_rec(mode="current", n_periods=10, seed=0, **kw):
    rng = np.random.default_rng(seed)
    u = np.tile(multisine(P, FS, 0.2, 40.0, rng, rms=0.05), n_periods)
    return recording(thesis(), mode, u, FS, NOISE, rng, DELAYS, **kw)


@pytest.mark.parametrize("mode", ["current", "voltage"])
def test_periodic_average_matches_truth_within_its_variance(mode):
    rec = _ms_rec(mode)
    est = estimate_frfs(rec)
    assert est.method == "periodic" and est.n_averages == 10
    letter = mode[0]
    taus = {f"xs_{letter}": DELAYS["displacement"], f"is_{letter}": DELAYS["current"]}
    for f in est.frfs:
        if f.path not in taus:
            continue
        h = true_path(thesis(), f.path, f.freq_hz, taus[f.path])
        chi = np.mean(np.abs(f.response - h) ** 2 / f.variance)
        # estimated variances from 10 periods: E[1/s^2] = (n-1)/(n-2) times the truth
        assert CHI_BAND[0] < chi / (9 / 8) < CHI_BAND[1], (f.path, chi)
    assert set(est.fit_paths) == {f"xs_{letter}", f"is_{letter}"}
    assert any(f.metadata.get("derived") for f in est.frfs)


def test_periodic_variance_equals_theory():
    """Output noise sigma only: var(H_k) = N sigma^2 / (n_p |X_k|^2) for a length-N period."""
    rng = np.random.default_rng(7)
    u = np.tile(multisine(P, FS, 0.2, 40.0, rng, rms=0.05), 40)
    sigma = 1e-5
    rec = recording(thesis(), "current", u, FS, {"displacement": sigma}, rng, {},
                    roles=("displacement",))
    est = estimate_frfs(rec)
    f = est.frfs[0]
    X = np.fft.rfft(u[:P])
    k = np.round(f.freq_hz * P / FS).astype(int)
    theory = P * sigma ** 2 / (40 * np.abs(X[k]) ** 2)
    ratio = np.mean(f.variance / theory)
    assert ratio == pytest.approx(1.0, abs=VAR_RATIO_TOL)


def test_start_transient_periods_dropped():
    rec = _ms_rec(n_periods=10)
    x = rec.channel("displacement").data
    t = np.arange(P) / FS
    x[:P] += 2e-3 * np.exp(-1.1 * t) * np.cos(9.5 * t)  # a decaying start transient
    est = estimate_frfs(rec)
    assert est.frfs[0].metadata["transient_periods_dropped"] >= 1
    assert any("start transient" in p for p in est.problems)


def _detection_rec(seed=0):
    rng = np.random.default_rng(seed)
    u = np.tile(multisine(P, FS, 0.2, 40.0, rng, rms=0.005, detection=True), 8)
    return recording(thesis(), "current", u, FS, NOISE, rng, DELAYS)


def test_nonlinear_distortion_at_unexcited_lines():
    rec = _detection_rec()
    x = rec.channel("displacement").data
    x += 3e3 * x ** 3  # cubic stiffening: energy at the odd lines left out (about -50 dB)
    est = estimate_frfs(rec)
    assert any("nonlinear distortion" in p and "displacement" in p for p in est.problems)
    clean = estimate_frfs(_detection_rec())
    assert not any("nonlinear distortion" in p for p in clean.problems)


def _random_rec(n=2 ** 17, seed=3, mode="voltage", noise=NOISE):
    """A long band-limited random signal as ONE period (exact periodic steady state)."""
    rng = np.random.default_rng(seed)
    u = multisine(n, FS, 0.2, 100.0, rng, rms=0.05, odd=False)
    return recording(thesis(), mode, u, FS, noise, rng, DELAYS, stimulus="random")


def test_welch_h1_matches_truth_and_h2_is_biased_by_output_noise():
    big = {"displacement": 4e-5, "current": 5e-4}
    rec = _random_rec(noise=big)
    e1 = estimate_frfs(rec, nperseg=8192)
    e2 = estimate_frfs(rec, nperseg=8192, estimator="H2")
    f1 = next(f for f in e1.frfs if f.path == "xs_v")
    f2 = next(f for f in e2.frfs if f.path == "xs_v")
    band = (f1.freq_hz > 1) & (f1.freq_hz < 60)
    h = true_path(thesis(), "xs_v", f1.freq_hz[band], DELAYS["displacement"])
    chi = np.mean(np.abs(f1.response[band] - h) ** 2 / f1.variance[band])
    assert WELCH_CHI_BAND[0] < chi < WELCH_CHI_BAND[1]
    # H2 = Syy/Syx overestimates |H| by 1/coherence where output noise matters
    bias2 = np.median(np.abs(f2.response[band] / h)) - 1
    bias1 = np.median(np.abs(f1.response[band] / h)) - 1
    assert bias2 > 5 * abs(bias1)


def test_streaming_is_independent_of_block_size():
    rec = _random_rec(n=2 ** 16)
    a = estimate_from_blocks(lambda r: blocks_of(rec, r, 1000), FS, rec.mode, rec.roles,
                             stimulus="random", nperseg=4096)
    b = estimate_from_blocks(lambda r: blocks_of(rec, r, 1 << 20), FS, rec.mode, rec.roles,
                             stimulus="random", nperseg=4096)
    for fa, fb in zip(a.frfs, b.frfs, strict=True):
        np.testing.assert_allclose(fa.response, fb.response, rtol=SAME_SUMS_REL)
        if fa.coherence is not None:
            np.testing.assert_allclose(fa.coherence, fb.coherence, atol=SAME_SUMS_ABS)


def test_energy_near_nyquist_and_low_coherence_flagged():
    rng = np.random.default_rng(4)
    n = 2 ** 15
    u = rng.normal(0, 0.05, n)  # white: a fifth of its power above 0.8 fs/2
    rec = recording(thesis(), "voltage", u, FS, {"displacement": 2e-6, "current": 5e-4},
                    rng, {}, stimulus="random")
    est = estimate_frfs(rec, nperseg=2048)
    assert any("energy near Nyquist" in p and "stimulus" in p for p in est.problems)
    assert any("low coherence" in p for p in est.problems)


def test_recording_without_response_channel_is_an_error():
    rec = Recording("only_stim", FS, [Channel("s", "stimulus", np.zeros(5000), "V", "V")],
                    "voltage", "random", source="run7.csv")
    with pytest.raises(MissingChannelError, match="displacement"):
        estimate_frfs(rec)


def test_leakage_wrong_period_and_coarse_resolution_flagged():
    rec = _ms_rec(n_periods=6)
    rec.metadata["period_s"] = 3.9  # not the true 4 s period
    est = estimate_frfs(rec)
    assert est.method.startswith("welch")
    assert any("leakage" in p and "does not repeat" in p for p in est.problems)
    # current mode resonance: 1.53 Hz, half-power band ~0.35 Hz; 1 s segments are too short
    coarse = estimate_frfs(_random_rec(mode="current"), nperseg=1000)
    assert any("leakage" in p and "resonance" in p for p in coarse.problems)
