"""Every mode of a record ringing in several, from one joint fit (issue 19 item 5).

The records are built here, from closed forms hid does not use: each mode is the free
response of ``x'' + 2 zeta w x' + w^2 x = 0`` (or, for the impact, of the same with a
half-sine force, discretised by scipy.signal.cont2discrete), and an accelerometer measures the
equation of motion's own ``x'' = -(2 zeta w x' + w^2 x)``, never a differentiated model.
The textbook baseline is scipy.optimize.curve_fit of the sum of damped sines started
from the true values, on the samples after the (known) release: hid must succeed where it
does and agree with it.
"""

import json

import numpy as np
import pytest
from scipy import signal
from scipy.optimize import curve_fit
from typer.testing import CliRunner

from hid.cli.main import app
from hid.data.recording import Channel, Recording
from hid.identification import multimode as mm
from hid.identification.decay import analyse_recording

#: f_n to 0.05 %, zeta to 3 % of the truth (three close modes at 43 dB and 4 mg-quantised)
F_REL, Z_REL = 5e-4, 0.03
#: hid and curve_fit agree within this many of their combined standard errors
AGREE = 4.0
#: the 95 % intervals must cover the truth in at least this many of N_SEEDS records
N_SEEDS, COVERED = 50, 43
runner = CliRunner()

CLOSE = ((40.0, 0.010, 1.0e-3), (44.0, 0.020, 0.8e-3), (47.0, 0.005, 0.5e-3))  # Hz, -, m


def _free(t, f, z, x0):
    """(x, v, acc) of one mode released from rest at x0 (t >= 0)."""
    w = 2 * np.pi * f
    a, wd = z * w, w * np.sqrt(1 - z * z)
    e = np.exp(-a * t)
    x = x0 * e * (np.cos(wd * t) + a / wd * np.sin(wd * t))
    v = -x0 * w ** 2 / wd * e * np.sin(wd * t)
    return x, v, -(2 * z * w * v + w * w * x)


def _hand_release(modes=CLOSE, fs=2000.0, seconds=8.0, hold=0.5, noise=0.05,
                  quantum=4e-3 * 9.81, offset=0.3, drift=0.01, rng=None):
    """Accelerometer on a structure released by hand: a hold (zero acceleration), a
    release spike, the free response of every mode, DC offset, drift, noise and
    quantisation. (t, acc, release time)."""
    rng = rng or np.random.default_rng(0)
    t = np.arange(int((hold + seconds) * fs)) / fs
    tau = t - hold
    acc = np.zeros_like(t)
    for f, z, x0 in modes:
        acc += np.where(tau >= 0, _free(np.clip(tau, 0, None), f, z, x0)[2], 0.0)
    i = int(hold * fs)
    acc[i - 3:i] += np.array([4.0, -9.0, 6.0])    # the hand leaving: a spike before release
    acc += offset + drift * t + rng.normal(0, noise, len(t))
    return t, np.round(acc / quantum) * quantum, hold


def _rec(q, role, fs, name="decay"):
    unit = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}[role]
    return Recording(name, fs, [Channel("q", role, q, unit, unit)], "current-off", "decay")


def _textbook(t, q, t_rel, modes, order):
    """curve_fit of the sum of damped sines (+ offset, drift) from the true values:
    [(f_n, zeta, std f_n, std zeta)] per mode."""
    keep = t >= t_rel
    tt, qq = t[keep] - t_rel, q[keep]

    def fun(t, *p):
        out = p[-2] + p[-1] * t
        for i in range(len(modes)):
            w, z, amp, ph = p[4 * i:4 * i + 4]
            out = out + amp * np.exp(-z * w * t) * np.cos(w * np.sqrt(1 - z * z) * t + ph)
        return out

    # amplitudes and phases for the true poles by linear least squares (numpy)
    cols = []
    for f, z, _ in modes:
        w = 2 * np.pi * f
        e = np.exp(-z * w * tt)
        cols += [e * np.cos(w * np.sqrt(1 - z * z) * tt), e * np.sin(w * np.sqrt(1 - z * z) * tt)]
    lin = np.linalg.lstsq(np.column_stack(cols), qq - np.median(qq), rcond=None)[0]
    p0 = []
    for i, (f, z, _) in enumerate(modes):
        p0 += [2 * np.pi * f, z, np.hypot(lin[2 * i], lin[2 * i + 1]),
               -np.arctan2(lin[2 * i + 1], lin[2 * i])]
    p, cov = curve_fit(fun, tt, qq, p0=[*p0, float(np.median(qq)), 0.0], maxfev=20000)
    sd = np.sqrt(np.diag(cov))
    return [(p[4 * i] / (2 * np.pi), p[4 * i + 1], sd[4 * i] / (2 * np.pi), sd[4 * i + 1])
            for i in range(len(modes))]


def _check(an, modes, baseline=None):
    got = an.modes()
    assert len(got) == len(modes), got
    for i, (m, (f, z, _)) in enumerate(zip(got, modes, strict=True)):
        assert m["reliable"], [d.warnings for d in an.decays]
        assert m["f_n_hz"] == pytest.approx(f, rel=F_REL)
        assert m["zeta"] == pytest.approx(z, rel=Z_REL)
        if baseline is not None:
            fb, zb, sfb, szb = baseline[i]
            assert abs(fb / f - 1) < F_REL and abs(zb / z - 1) < Z_REL    # textbook works
            assert abs(m["f_n_hz"] - fb) < AGREE * np.hypot(m["std_f_n_hz"], sfb)
            assert abs(m["zeta"] - zb) < AGREE * np.hypot(m["std_zeta"], szb)


def test_three_close_modes_released_by_hand_accelerometer():
    """Three modes 3-4 Hz apart (half-power bandwidths 0.5-1.8 Hz), zeta 0.005-0.02, an
    accelerometer with DC offset, drift, 4 mg quantisation and a release spike: each f_n
    and zeta from the joint fit, as curve_fit from the true values gets them."""
    t, acc, t_rel = _hand_release()
    an = analyse_recording(_rec(acc, "acceleration", 2000.0))
    _check(an, CLOSE, _textbook(t, acc, t_rel, CLOSE, 2))
    d = an.decays[0]
    assert abs(d.t_start - t_rel) < 0.01            # the free response, after the spike
    assert d.joint is not None and d.joint.summary()["n_modes"] == 3
    assert any("rings in 3 modes" in n for n in d.notes)


def _impact(fs=51200.0, n=130_000, rng=None):
    """An instrumented-hammer hit (0.4 ms half-sine, 200 N) on three modes: accelerometer
    with a DC offset, 0.1 s of pre-trigger. Each mode's modal equation discretised exactly
    (first-order hold) by scipy.signal.cont2discrete."""
    rng = rng or np.random.default_rng(5)
    modes = ((182.0, 0.0020, 0.05), (1240.0, 0.0040, 0.2), (3390.0, 0.0060, 0.4))  # 1/kg
    t = np.arange(n) / fs
    t_hit, width = 0.1, 4e-4
    force = np.where((t >= t_hit) & (t < t_hit + width),
                     200.0 * np.sin(np.pi * (t - t_hit) / width), 0.0)
    acc = np.zeros(n)
    truth = []
    for f, z, gain in modes:
        w = 2 * np.pi * f
        # acc / F = gain s^2 / (s^2 + 2 zeta w s + w^2), exact for a piecewise-linear F
        num, den, _ = signal.cont2discrete(([gain, 0, 0], [1, 2 * z * w, w * w]), 1 / fs,
                                           method="foh")
        acc += signal.lfilter(np.ravel(num), den, force)
        truth.append((f, z, None))
    return t, acc + 0.8 + rng.normal(0, 0.02, n), t_hit + width, truth


def test_impact_ring_down_at_51k2_lists_every_mode():
    """A hammer ring-down at 51.2 kHz, 130 k samples, DC offset, three modes from 182 Hz
    to 3.4 kHz: without a band, every mode with its f_n and zeta, from after the hit."""
    t, acc, t_end, truth = _impact()
    an = analyse_recording(_rec(acc, "acceleration", 51200.0))
    _check(an, truth, _textbook(t, acc, t_end, truth, 2))
    assert 0.1 <= an.decays[0].t_start < t_end + 0.002


def test_no_noise_modes_and_growing_poles_rejected():
    """Two modes in noise: exactly two (the pencil's order from the singular values, no
    noise poles); a growing oscillation is not reported as a mode."""
    fs = 1000.0
    t = np.arange(4000) / fs
    x = _free(t, 12.0, 0.01, 2e-3)[0] + _free(t, 31.0, 0.02, 1e-3)[0]
    rng = np.random.default_rng(2)
    mf = mm.fit_modes(t, x + rng.normal(0, 1e-6, len(t)), 0, 1e-6, 60.0)
    assert [round(m.f_n) for m in mf.modes] == [12, 31]
    assert mf.pencil_order <= 6          # two pairs, offset and drift
    grow = 2e-5 * np.exp(0.5 * t) * np.sin(2 * np.pi * 23.0 * t)
    mf = mm.fit_modes(t, x + grow + rng.normal(0, 1e-6, len(t)), 0, 1e-6, 60.0)
    assert [round(m.f_n) for m in mf.modes] == [12, 31]
    assert any("23" in r and "negative damping" in r for r in mf.rejected), mf.rejected


def test_intervals_cover_the_truth():
    """The 95 % intervals of f_n and zeta of both modes cover the truth in >= 43 of 50
    noisy records (independent noise; expected 47.5)."""
    fs, modes = 1000.0, ((12.0, 0.01, 2e-3), (15.0, 0.02, 1.5e-3))
    t = np.arange(6000) / fs
    x = sum(_free(t, f, z, x0)[0] for f, z, x0 in modes)
    hits = np.zeros((2, 2), int)
    for seed in range(N_SEEDS):
        q = x + 1e-3 + np.random.default_rng(seed).normal(0, 2e-5, len(t))
        got = analyse_recording(_rec(q, "displacement", fs)).modes()
        for i, (m, (f, z, _)) in enumerate(zip(got, modes, strict=True)):
            hits[i, 0] += m["f_n_hz_95"][0] <= f <= m["f_n_hz_95"][1]
            hits[i, 1] += m["zeta_95"][0] <= z <= m["zeta_95"][1]
    assert np.all(hits >= COVERED), hits


def test_cli_lists_every_mode_with_intervals(tmp_path):
    """`hid fit DECAY.csv`: every mode in the output, with its 95 % interval; in the JSON
    each mode's f_n, zeta, amplitude and intervals, and the joint fit's model order."""
    t, acc, _ = _hand_release()
    f = tmp_path / "release.csv"
    lines = ["# mode: current-off", "# stimulus: decay", "time_s,acceleration [m/s^2]"]
    f.write_text("\n".join(lines + [f"{a:.9g},{b:.9g}" for a, b in zip(t, acc, strict=True)]))
    res = runner.invoke(app, ["fit", str(f), "-o", str(tmp_path / "p.toml")])
    assert res.exit_code == 0, res.stdout
    for (fn, _, _), k in zip(CLOSE, range(3), strict=True):
        line = next(x for x in res.stdout.splitlines() if f"mode {k}: f_n" in x)
        assert f"{fn:.3g}" in line and "[" in line
    res = runner.invoke(app, ["fit", str(f), "-o", str(tmp_path / "q.toml"), "--json"])
    doc = json.loads(res.stdout)["diagnostics"]["decays"]
    assert [round(m["f_n_hz"]) for m in doc["modes"]] == [40, 44, 47]
    for m, (fn, z, _) in zip(doc["modes"], CLOSE, strict=True):
        assert m["f_n_hz_95"][0] < m["f_n_hz"] < m["f_n_hz_95"][1]
        assert m["f_n_hz"] == pytest.approx(fn, rel=F_REL)
        assert m["zeta"] == pytest.approx(z, rel=Z_REL) and m["amplitude_m"] > 0
    assert doc["decays"][0]["joint_fit"]["n_modes"] == 3


def test_softening_beam_with_a_second_mode_reports_both_from_the_release():
    """Was: the single damped sine took the tail after the stronger 31 Hz mode had died
    (from t = 2.4 s, four pieces) and never reported that mode. A softening first mode
    (Duffing, integrated by solve_ivp) and a linear second one: both modes, from the
    release, the nonlinear one kept with a note."""
    from scipy.integrate import solve_ivp

    fs, hold, w1, z1, gam = 2000.0, 0.5, 2 * np.pi * 7.87, 0.008, 2e3   # gam: 1/m^2
    t = np.arange(int(10 * fs)) / fs

    def rhs(_, y):
        return [y[1], -2 * z1 * w1 * y[1] - w1 ** 2 * y[0] * (1 - gam * y[0] ** 2)]

    sol = solve_ivp(rhs, (0, t[-1]), [5e-3, 0.0], t_eval=t, rtol=1e-9, atol=1e-12)
    x1, v1 = sol.y
    acc1 = -2 * z1 * w1 * v1 - w1 ** 2 * x1 * (1 - gam * x1 ** 2)
    acc = acc1 + _free(t, 31.0, 0.01, 1e-3)[2]
    q = np.r_[np.zeros(int(hold * fs)), acc] + np.random.default_rng(0).normal(0, 0.01,
                                                                            len(t) + 1000)
    an = analyse_recording(_rec(q, "acceleration", fs))
    got = an.modes()
    assert [round(m["f_n_hz"]) for m in got] == [8, 31] and all(m["reliable"] for m in got)
    assert got[1]["f_n_hz"] == pytest.approx(31.0, rel=F_REL)
    assert got[1]["zeta"] == pytest.approx(0.01, rel=Z_REL)
    # the linear limit of the softening mode (small amplitude) and its damping
    assert 7.7 < got[0]["f_n_hz"] < 7.87 and got[0]["zeta"] == pytest.approx(z1, rel=0.1)
    assert all(abs(d.t_start - hold) < 0.1 for d in an.decays)
    assert any("not linear" in n for d in an.decays for n in d.notes)
