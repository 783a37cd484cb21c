"""Sweep: free decays from an independent closed-form generator (tests/identification/
decay_truth.py, not hid.datasets.synth) against a plain scipy curve_fit baseline.

Wherever the textbook fit (told the release time) gets k and c_m right, hid -- told
nothing -- must too, and its standard errors must cover the truth. A representative grid
runs here; the full grid is benchmarks/bench_decay_sweep.py.
"""

import itertools

import numpy as np
import pytest
from decay_truth import FS, QUANTUM, K, M, record, textbook

from hid.data.recording import Channel, Recording
from hid.identification.decay import analyse_recording

#: accuracy the issue asks for (k, c_m relative), and at 20 dB SNR
TOL = (0.01, 0.03)
TOL_20DB = (0.02, 0.10)
#: hid's interval must cover the truth within this many of its standard errors
#: (p = 0.3 % per case for Gaussian noise) ...
Z_COVER = 3.0
#: ... and within this many for 10 um quantisation, a deterministic error that is only
#: roughly white (curve_fit shows the same 0.07 % bias on the lightest, smallest decay)
Z_COVER_QUANT = 4.0
#: a noise-free decay is fitted to this relative error (round-off, not statistics)
EXACT = 1e-6

HOLDS = (0.0, 0.05, 0.5, 2.0)
NOISE = (None, "quantised", 60, 40, 30, 20)
DAMPING = (1.0, 5.0, 20.0)       # N s/m: zeta 0.023, 0.114, 0.457
X0 = (1e-3, 5e-3, 20e-3)         # m


def _grid():
    """Every (hold, noise) pair once, damping and release offset rotating through it."""
    for i, (hold, noise) in enumerate(itertools.product(HOLDS, NOISE)):
        yield hold, noise, DAMPING[i % 3], X0[(i // 3 + i) % 3]


def _hid(t, q, quantity="displacement"):
    rec = Recording("sweep", FS, [Channel("q", quantity, q, "m", "m")], "current-off", "decay")
    an = analyse_recording(rec)
    det = an.determined()
    return an, (M * det["k_over_m"]["value"], M * det["k_over_m"]["std"],
                M * det["c_over_m"]["value"], M * det["c_over_m"]["std"])


def _check(k, sk, cm, sc, c, tol, z):
    assert abs(k / K - 1) < tol[0], f"k {k:.6g} vs {K}"
    assert abs(cm / c - 1) < tol[1], f"c_m {cm:.6g} vs {c}"
    assert abs(k - K) <= z * sk or abs(k / K - 1) < EXACT, f"k {(k - K) / sk:.2f} sigma off"
    assert abs(cm - c) <= z * sc or abs(cm / c - 1) < EXACT, f"c_m {(cm - c) / sc:.2f} sigma"


@pytest.mark.parametrize("hold, noise, c, x0", list(_grid()))
def test_displacement_sweep(hold, noise, c, x0):
    rng = np.random.default_rng(int(1000 * hold) + 7 * int(c) + int(1e4 * x0))
    quant = noise == "quantised"
    t, q, t_rel = record(c, x0, hold, None if quant else noise, QUANTUM if quant else None,
                         rng=rng)
    tol = TOL_20DB if noise == 20 else TOL
    base = textbook(t, q, t_rel[0])
    an, (k, sk, cm, sc) = _hid(t, q)
    assert len(an.decays) == 1
    assert an.decays[0].t_start >= t_rel[0]            # the hold is never fitted
    if base is not None and abs(base[0] / K - 1) < tol[0] and abs(base[1] / c - 1) < tol[1]:
        _check(k, sk, cm, sc, c, tol, Z_COVER_QUANT if quant else Z_COVER)


@pytest.mark.parametrize("quantity", ["velocity", "acceleration"])
@pytest.mark.parametrize("hold, noise, c, x0", [(0.0, 40, 5.0, 5e-3), (0.5, 20, 1.0, 1e-3),
                                                (2.0, 30, 20.0, 20e-3)])
def test_velocity_and_acceleration_channels(quantity, hold, noise, c, x0):
    """The model is differentiated (not the data): same k and c_m from every sensor."""
    rng = np.random.default_rng(int(c) + len(quantity))
    t, q, t_rel = record(c, x0, hold, noise, quantity=quantity, rng=rng)
    tol = TOL_20DB if noise == 20 else TOL
    an, (k, sk, cm, sc) = _hid(t, q, quantity)
    assert an.decays[0].quantity == quantity
    _check(k, sk, cm, sc, c, tol, Z_COVER)


@pytest.mark.parametrize("hold, noise, quant", [(0.5, None, False), (0.0, None, False),
                                                (0.5, 30, False), (0.5, None, True)])
def test_three_releases_in_one_file(hold, noise, quant):
    """Each release is found and analysed; the mean is right (noise-free: exactly)."""
    t, q, t_rel = record(5.0, 5e-3, hold, noise, QUANTUM if quant else None, releases=3,
                         duration=6.0, rng=np.random.default_rng(11))
    an, (k, sk, cm, sc) = _hid(t, q)
    assert len(an.decays) == 3
    starts = np.array([d.t_start for d in an.decays])
    assert np.all(starts >= t_rel) and np.all(starts < t_rel + 0.1)
    _check(k, sk, cm, sc, 5.0, TOL, Z_COVER_QUANT if quant else Z_COVER)
    assert an.summary()["zeta"]["spread"] >= 0


@pytest.mark.parametrize("drift, hold, noise", [(0.5e-3, 0.5, 40), (1e-3, 0.0, 20),
                                                (1e-3, 2.0, None)])
def test_offset_and_drift(drift, hold, noise):
    """A DC offset and a drift up to 1 mm/s are fitted with the decay, not mistaken."""
    t, q, _ = record(5.0, 5e-3, hold, noise, drift=drift, offset=2e-3,
                     rng=np.random.default_rng(5))
    an, (k, sk, cm, sc) = _hid(t, q)
    _check(k, sk, cm, sc, 5.0, TOL_20DB if noise == 20 else TOL, Z_COVER)
    assert an.decays[0].drift == pytest.approx(drift, rel=0.05, abs=2e-5)
