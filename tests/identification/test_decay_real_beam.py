"""A measured decay, not a synthetic one (issue 19, the cantilever rows of the table).

tests/data/cantilever_decay/: an aluminium cantilever plucked by hand, a MEMS accelerometer
read by a Raspberry Pi (non-uniform sampling, 0.244 mg quantisation, DC offset, a second
mode, a slightly nonlinear beam); MIT licence, provenance in the README there. hid is run as a user
would (CSV export, `hid ingest --resample`, `hid fit`) and compared with the textbook methods
computed here: scipy curve_fit of a damped sine with offset on the raw samples for the first
mode, a band-pass and the log decrement for the weak second one.
"""

import json
from pathlib import Path

import numpy as np
from scipy import signal
from scipy.optimize import curve_fit
from typer.testing import CliRunner

from hid.cli.main import app

DATA = Path(__file__).parents[1] / "data" / "cantilever_decay" / "aluminium_50cm_accelerometer.npy"
#: hid against curve_fit on the same decay: f_n to 0.005 Hz (the issue asks 0.05 Hz), zeta to
#: 5 % (the issue asks 0.002 absolute, i.e. 100 % here)
F_ABS, Z_REL = 0.005, 0.05
#: the weak second mode against band-pass + log decrement: 0.05 Hz, 25 % in zeta (the
#: classic method's own spread over windows is about 20 %)
F2_ABS, Z2_REL = 0.05, 0.25
runner = CliRunner()


def _curve_fit(t, a):
    """(f_n Hz, zeta) of a damped sine + offset fitted from 10 ms after the largest sample
    (the first large swing) on; the best of 8 starting phases."""
    start = t[np.argmax(np.abs(a - np.median(a)))] + 0.01
    keep = t >= start
    tt, aa = t[keep] - start, a[keep]
    spec = np.abs(np.fft.rfft(aa - aa.mean()))
    f0 = np.fft.rfftfreq(len(aa), float(np.mean(np.diff(tt))))[1 + np.argmax(spec[1:])]

    def fun(t, amp, al, wd, ph, off):
        return amp * np.exp(-al * t) * np.cos(wd * t + ph) + off

    best = None
    for ph in np.linspace(0, 2 * np.pi, 8, endpoint=False):
        try:
            p, _ = curve_fit(fun, tt, aa, p0=[np.ptp(aa) / 2, 0.05, 2 * np.pi * f0, ph,
                                              np.median(aa)], maxfev=20000)
        except RuntimeError:
            continue
        rss = float(np.sum((fun(tt, *p) - aa) ** 2))
        if best is None or rss < best[0]:
            best = (rss, p)
    assert best is not None, "the textbook fit did not converge"
    wn = float(np.hypot(best[1][1], best[1][2]))
    return wn / (2 * np.pi), best[1][1] / wn


def test_measured_cantilever_decay_agrees_with_curve_fit(tmp_path):
    t, a = np.load(DATA)
    f_ref, z_ref = _curve_fit(t, a)
    csv = tmp_path / "beam.csv"
    rows = "\n".join(f"{x!r},{y!r}" for x, y in zip(t.tolist(), a.tolist(), strict=True))
    csv.write_text("# mode: current-off\n# stimulus: decay\ntime_s,acceleration [g]\n" + rows)
    res = runner.invoke(app, ["ingest", str(csv), "--resample", "-o", str(tmp_path / "s.mcap")])
    assert res.exit_code == 0, res.stdout
    res = runner.invoke(app, ["fit", str(tmp_path / "s.mcap"), "-o", str(tmp_path / "p.toml"),
                              "--json"])
    assert res.exit_code == 0, res.stdout
    doc = json.loads(res.stdout)["diagnostics"]
    det = doc["determined"]
    f, z = det["f_n"]["value"], det["zeta"]["value"]
    assert abs(f - f_ref) < F_ABS, (f, f_ref)
    assert abs(z / z_ref - 1) < Z_REL, (z, z_ref)
    first = [d for d in doc["decays"]["decays"] if d["mode"] == 0]
    assert len(first) == 1 and first[0]["reliable"] and first[0]["t_start"] < 0.2
    # the beam's second bending mode rings too (0.03 g at the start, in the noise after
    # 4 s): the joint fit reports it; the textbook second opinion is a band-pass and the
    # log decrement of its peaks while it stands clear of the noise
    (m1,) = [m for m in doc["decays"]["modes"] if m["mode"] == 1]
    f2, z2 = _bandpass_logdec(t, a, (20.0, 45.0), (0.5, 3.0))
    assert abs(m1["f_n_hz"] - f2) < F2_ABS, (m1["f_n_hz"], f2)
    assert abs(m1["zeta"] / z2 - 1) < Z2_REL, (m1["zeta"], z2)


def _bandpass_logdec(t, a, band, window):
    """(f Hz, zeta) of a mode by a zero-phase Butterworth band-pass of the (linearly
    interpolated, 5 kHz) record and a line through the log of its peaks in ``window``."""
    fs = 5000.0
    tu = np.arange(t[0], t[-1], 1 / fs)
    y = signal.sosfiltfilt(signal.butter(4, band, "bandpass", fs=fs, output="sos"),
                           np.interp(tu, t, a) - np.mean(a))
    pk, _ = signal.find_peaks(y, distance=int(fs / (2 * band[1])))
    keep = (tu[pk] > window[0]) & (tu[pk] < window[1])
    tp, yp = tu[pk][keep], y[pk][keep]
    f = (len(tp) - 1) / (tp[-1] - tp[0])
    return f, -np.polyfit(tp, np.log(yp), 1)[0] / (2 * np.pi * f)
