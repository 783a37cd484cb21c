"""Decays as structures really ring (issue 19): softening joints, amplitude-dependent
damping, hand-release spikes, impact ring-downs with higher modes.

Every record is integrated here by scipy's solve_ivp (ring_truth.py, independent of
hid); the truths are the closed-form first-order averaging backbone, a plain scipy
curve_fit of a damped sine on the same samples, and the peak-finding-and-fitting method
(Jin et al. 2020) written in ring_truth.py.
"""

import json
import warnings

import numpy as np
import pytest
from ring_truth import (
    IMPACT_FS,
    backbone_truth,
    damped_sine_fit,
    hand_release,
    impact,
    joint,
    pff,
    ring,
)
from typer.testing import CliRunner

from hid.cli.main import app
from hid.data.recording import Channel, Recording
from hid.errors import DataFormatError
from hid.identification.decay import analyse_recording

#: the issue's done-when: hid within this of curve_fit on the cantilevers
CF_F_HZ, CF_ZETA = 0.05, 0.002
#: ... and the impact backbone within this of the PFF method's
PFF_F_HZ, PFF_ZETA_REL = 0.3, 0.25
#: the Hilbert backbone against first-order averaging: noise-free displacement (the
#: averaging's own error is O(eps^2): 1e-4 relative here) ...
AVG_F_HZ, AVG_ZETA_REL = 0.005, 0.03
#: ... and an accelerometer with noise (per-window noise of a 4-cycle window)
AVG_F_HZ_NOISY, AVG_ZETA_REL_NOISY = 0.01, 0.2
#: a linear decay: the classic methods and the fit agree to this
OPINION_REL = 0.02
#: hand-release records: (name, f linear Hz, f at release Hz, zeta small, zeta at
#: release, damping power p (1: Iwan-like, zeta ~ a; 2: cubic damper), seconds)
BEAMS = (("steel", 7.90, 7.84, 0.004, 0.011, 1, 12.0),
         ("aluminium", 6.92, 6.86, 0.003, 0.0075, 1, 12.0),
         ("steel, cubic damper", 7.90, 7.84, 0.004, 0.011, 2, 25.0),
         # tuned so that curve_fit reads about the 7.85 Hz / 0.0097 and
         # 6.87 Hz / 0.0064 (it gives 7.868 / 0.0096 and 6.886 / 0.0066)
         ("steel, 8 s", 7.88, 7.83, 0.0075, 0.0125, 1, 8.0),
         ("aluminium, 8 s", 6.90, 6.85, 0.0048, 0.0085, 1, 8.0))
FS, T_REL, X0 = 1000.0, 1.3, 3e-3
runner = CliRunner()


def _rec(q, role="acceleration", fs=FS, name="beam"):
    unit = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}[role]
    return Recording(name, fs, [Channel("q", role, q, unit, unit)], "current-off", "decay")


def _beam(f_small, f_big, z_small, z_big, p, seconds, seed=1):
    j = joint(f_small, f_big, z_small, z_big, X0, p)
    t, acc = hand_release(FS, seconds, T_REL, X0, *j, noise=0.01, offset=0.15, spike=40.0,
                          seed=seed)
    return t, acc, j


@pytest.mark.parametrize("name, f_small, f_big, z_small, z_big, p, seconds", BEAMS)
def test_softening_cantilever_gets_the_curve_fit_answer_and_a_note(name, f_small, f_big,
                                                                   z_small, z_big, p,
                                                                   seconds):
    """Was: refused ('no decay is explained by the free-decay model')."""
    t, acc, j = _beam(f_small, f_big, z_small, z_big, p, seconds)
    after = t >= T_REL + 0.01                      # curve_fit told the release (+ spike)
    f_cf, z_cf = damped_sine_fit(t[after] - t[after][0], acc[after], f_big)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)     # nothing leaks from numpy
        (d,) = analyse_recording(_rec(acc)).decays
    assert d.reliable and d.t_start > T_REL + 0.0015       # after the release spike
    assert abs(d.omega_n / (2 * np.pi) - f_cf) < CF_F_HZ
    assert abs(d.zeta - z_cf) < CF_ZETA
    assert d.explained > 0.95 and d.residual_rms > 3 * d.noise_rms
    note = d.notes[0]
    assert "not linear" in note and "mode's own frequency" in note and "zeta" in note
    # the residual is the model's, not noise: robust std, and said so
    assert not d.whiteness["white"] and d.std_basis == "robust"
    assert any("the model, not the noise, limits the precision" in n for n in d.notes)
    # the backbone softens and its damping falls, as the averaging result says
    b = d.backbone
    f_avg, z_avg = backbone_truth(b.amplitude_m, *j)
    assert b.frequency_hz[0] < b.frequency_hz[-1] and b.damping_ratio[0] > b.damping_ratio[-1]
    assert np.max(np.abs(b.frequency_hz - f_avg)) < AVG_F_HZ_NOISY
    assert np.max(np.abs(b.damping_ratio / z_avg - 1)) < AVG_ZETA_REL_NOISY


@pytest.mark.parametrize("role, noise, p, f_tol, z_tol", [
    ("displacement", 0.0, 2, AVG_F_HZ, AVG_ZETA_REL),
    ("displacement", 0.0, 1, AVG_F_HZ, AVG_ZETA_REL),
    ("velocity", 1e-4, 1, AVG_F_HZ_NOISY, AVG_ZETA_REL_NOISY),
    ("acceleration", 0.01, 2, AVG_F_HZ_NOISY, AVG_ZETA_REL_NOISY)])
def test_backbone_follows_first_order_averaging(role, noise, p, f_tol, z_tol):
    """A Duffing joint with |x|^p x' damping, released from 3 mm: w(a) = w0 (1 + 3 k3 a^2
    / (8 w0^2)), zeta(a) = zeta0 + eps a^2 / (8 w0) (p = 2) or zeta0 + 2 eps a / (3 pi w0)
    (p = 1; derived in ring_truth.py); its frequency rises 7.84 -> 7.90 Hz and its
    damping falls 0.011 -> 0.004 as it decays."""
    j = joint(7.90, 7.84, 0.004, 0.011, X0, p)
    t = np.arange(int(25 * FS)) / FS
    q = ring(t, X0, *j)[["displacement", "velocity", "acceleration"].index(role)]
    q = q + np.random.default_rng(0).normal(0, noise, len(t)) if noise else q
    (d,) = analyse_recording(_rec(q, role)).decays
    b = d.backbone
    assert len(b) >= 20 and b.amplitude_m[-1] < 0.1 * X0
    f_avg, z_avg = backbone_truth(b.amplitude_m, *j)
    assert np.max(np.abs(b.frequency_hz - f_avg)) < f_tol
    assert np.max(np.abs(b.damping_ratio / z_avg - 1)) < z_tol
    assert b.unit == d.unit


@pytest.fixture(scope="module")
def hit():
    t, acc, j = impact()
    return t, acc, j, _rec(acc, fs=IMPACT_FS, name="hit")


def test_impact_ring_down_with_a_band_matches_pff(hit):
    """51.2 kHz, 130 k samples, DC offset, a hammer pulse, two higher modes; --band
    around the softening 181 Hz mode (zeta 0.0014-0.003): a linear f_n and zeta, and a
    backbone within 0.3 Hz and 25 % of the PFF method's."""
    t, acc, j, rec = hit
    band = (150.0, 210.0)
    (d,) = [d for d in analyse_recording(rec, band=band).decays if d.reliable]
    assert 180.0 < d.omega_n / (2 * np.pi) < 181.2 and 0.0014 <= d.zeta <= 0.003
    after = t >= 0.03
    amp, f_pff, z_pff = pff(t[after], acc[after], band)
    b = d.backbone
    inside = (amp < b.amplitude.max()) & (amp > b.amplitude.min())
    assert inside.sum() >= 10
    order = np.argsort(b.amplitude)
    f_hid = np.interp(amp[inside], b.amplitude[order], b.frequency_hz[order])
    z_hid = np.interp(amp[inside], b.amplitude[order], b.damping_ratio[order])
    assert np.max(np.abs(f_hid - f_pff[inside])) < PFF_F_HZ
    assert np.max(np.abs(z_hid / z_pff[inside] - 1)) < PFF_ZETA_REL


def test_impact_ring_down_without_a_band_lists_the_modes(hit):
    _, _, _, rec = hit
    an = analyse_recording(rec)
    freqs = [m["f_n_hz"] for m in an.modes()]
    assert len(freqs) >= 2 and abs(freqs[0] - 180.6) < 1.0 and abs(freqs[1] - 1130) < 1.0
    assert an.modes()[1]["zeta"] == pytest.approx(0.004, rel=0.02)
    assert an.determined()["f_n"]["value"] == pytest.approx(freqs[0])


def test_second_opinion_agrees_on_a_linear_decay():
    """Log decrement, half-power and Hilbert envelope on the same decay as the fit."""
    fn, zeta = 12.0, 0.01
    wn = 2 * np.pi * fn
    t = np.arange(int(20 * FS)) / FS
    a, wd = zeta * wn, wn * np.sqrt(1 - zeta ** 2)
    x = 2e-3 * np.exp(-a * t) * np.cos(wd * t) + np.random.default_rng(2).normal(0, 1e-6,
                                                                                  len(t))
    (d,) = analyse_recording(_rec(x, "displacement")).decays
    op = d.opinion.summary()
    assert set(op["methods"]) == {"log decrement", "half-power", "Hilbert envelope"}
    for m in op["methods"].values():
        assert m["f_n_hz"] == pytest.approx(fn, rel=OPINION_REL / 10)
        assert m["zeta"] == pytest.approx(zeta, rel=OPINION_REL)
    assert op["disagreements"] == [] and d.whiteness["white"] and d.std_basis == "noise"


def test_json_carries_backbone_and_second_opinion(tmp_path):
    """`hid fit --json` on a hand-release CSV: exit 0, one backbone and one second
    opinion per decay, the notes printed."""
    t, acc, _ = _beam(*BEAMS[0][1:])
    f = tmp_path / "steel.csv"
    lines = ["# mode: current-off", "# stimulus: decay", "time [s],acceleration [m/s^2]"]
    f.write_text("\n".join(lines + [f"{a:.6f},{b:.6g}" for a, b in zip(t, acc, strict=True)])
                 + "\n")
    res = runner.invoke(app, ["fit", str(f), "-o", str(tmp_path / "p.toml"), "--json"])
    out = res.stdout + (res.stderr or "")
    assert res.exit_code == 0, out
    (dec,) = json.loads(res.stdout)["diagnostics"]["decays"]["decays"]
    bb = dec["backbone"]
    assert len(bb["amplitude"]) == len(bb["frequency_hz"]) == len(bb["damping_ratio"]) > 10
    assert set(dec["second_opinion"]["methods"]) >= {"log decrement", "Hilbert envelope"}
    assert "not linear" in out and "RuntimeWarning" not in out


def test_report_shows_the_backbone_and_the_second_opinion(tmp_path):
    """`hid report` of a decay-only fit: a backbone figure per decay, the classic
    methods' table beside the fit, the nonlinearity note."""
    t, acc, _ = _beam(*BEAMS[0][1:])
    f = tmp_path / "steel.csv"
    lines = ["# mode: current-off", "# stimulus: decay", "time [s],acceleration [m/s^2]"]
    f.write_text("\n".join(lines + [f"{a:.6f},{b:.6g}" for a, b in zip(t, acc, strict=True)])
                 + "\n")
    res = runner.invoke(app, ["fit", str(f), "-o", str(tmp_path / "p.toml")])
    assert res.exit_code == 0, res.stdout
    res = runner.invoke(app, ["report", str(tmp_path / "p.toml"), "-o", str(tmp_path / "r.html")])
    assert res.exit_code == 0, res.stdout
    html = (tmp_path / "r.html").read_text()
    assert "Backbone of the decay" in html and "Second opinion" in html
    assert "half-power" in html and "Hilbert envelope" in html and "not linear" in html


@pytest.mark.parametrize("spike, width", [(40.0, 0.003), (40.0, 0.02), (200.0, 0.02),
                                          (1000.0, 0.003)])
@pytest.mark.parametrize("second", [None, "force", "acceleration"])
def test_release_is_found_after_the_hand_release_spike(spike, width, second):
    """Was: the release picked inside a hand-release spike (one or two channels). A
    random knock of +- ``width`` s (Hann-shaped, ``spike`` m/s^2 rms at its middle): the
    decay starts where the knock has fallen below a third of its peak, or later, and
    f_n and zeta stay within the curve_fit tolerance of the knock-free record's."""
    j = joint(7.90, 7.84, 0.004, 0.011, X0, 1)
    t, clean = hand_release(FS, 12.0, T_REL, X0, *j, noise=0.01, offset=0.15, spike=0.0,
                            seed=1)
    knock = (t >= T_REL - width) & (t < T_REL + width)
    acc = clean.copy()
    acc[knock] += spike * np.random.default_rng(5).normal(0, 1, knock.sum()) * \
        np.hanning(knock.sum())
    chans = [Channel("a", "acceleration", acc, "m/s^2", "m/s^2")]
    if second:
        chans.append(Channel("b", second, 0.3 * acc, chans[0].unit, chans[0].unit))
    (d,) = analyse_recording(Recording("beam", FS, chans, "current-off", "decay")).decays
    (ref,) = analyse_recording(_rec(clean)).decays
    assert d.t_start >= T_REL + 0.8 * width
    assert abs(d.omega_n - ref.omega_n) / (2 * np.pi) < CF_F_HZ
    assert abs(d.zeta - ref.zeta) < CF_ZETA


@pytest.mark.parametrize("kind", ["pure noise", "one cycle", "no motion"])
def test_a_refused_decay_leaks_no_numpy_warning(kind):
    """Was: raw 'RuntimeWarning: overflow' lines from damped_sine.py before the error."""
    rng = np.random.default_rng(4)
    t = np.arange(int(2 * FS)) / FS
    q = {"pure noise": rng.normal(0, 0.01, len(t)),
         "one cycle": np.where(t < 0.15, np.sin(2 * np.pi * 7 * t), 0.0) +
         rng.normal(0, 1e-3, len(t)),
         "no motion": np.full(len(t), 0.2)}[kind]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(DataFormatError):
            analyse_recording(_rec(q))
