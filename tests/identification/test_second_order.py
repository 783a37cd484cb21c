"""The generic second-order plant (issue 21 item 3): a mass–spring–damper driven through a
gain, fitted from an FRF, an input/output record and a free decay.

Every generator is written HERE with scipy.signal (a TransferFunction through freqresp
and lsim, the free response of its StateSpace), independent of hid.models.second_order.
hid is compared with the textbook methods on the same data (scipy curve_fit of the
complex FRF; the half-power bandwidth of the magnitude), and its 95 % intervals must
cover the truth as often as they claim over 50 seeds.
"""

import json

import numpy as np
import pytest
from scipy import signal
from scipy.optimize import curve_fit
from typer.testing import CliRunner

from hid.cli.main import app
from hid.identification.second_order_fit import fit_decay, fit_frf, fit_io

FN, ZETA, GAIN = 12.0, 0.03, 2e-3           # Hz, 1, m/N
WN = 2 * np.pi * FN
TF = signal.TransferFunction([GAIN * WN ** 2], [1, 2 * ZETA * WN, WN ** 2])
SEEDS = 50
#: a 95 % interval holds the truth in at least 43 of 50 runs: P(X <= 42 | p = 0.95) = 0.08 %
MIN_HITS = 43
#: the stated std is within this factor of the spread over the seeds (honest, not padded)
STD_RATIO = (0.7, 1.4)
TRUTH = {"fn": FN, "zeta": ZETA, "gain": GAIN}
runner = CliRunner()


def frf_data(rng, rel=0.01, f=np.linspace(2.0, 30.0, 200)):
    _, h = signal.freqresp(TF, 2 * np.pi * f)
    e = rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)
    return f, h + rel * np.abs(h) * e / np.sqrt(2)


def io_data(rng, fs=200.0, seconds=20.0, snr=0.05):
    t = np.arange(0, seconds, 1 / fs)
    u = rng.standard_normal(t.size)
    _, y, _ = signal.lsim(TF, u, t)          # input linear between samples (interp)
    return u, y + snr * np.std(y) * rng.standard_normal(t.size), fs


def decay_data(rng, fs=200.0, seconds=10.0, noise=2e-3):
    t = np.arange(0, seconds, 1 / fs)
    ss = signal.StateSpace(TF)
    _, y, _ = signal.lsim(ss, np.zeros(t.size), t, X0=np.linalg.pinv(ss.C) @ [1e-3])
    y = y * 1e-3 / np.max(np.abs(y))
    return t, y + noise * 1e-3 * rng.standard_normal(t.size)


def textbook_curve_fit(f, h):
    """scipy curve_fit of the complex FRF (real and imaginary parts stacked)."""
    def model(ff, fn, zeta, gain):
        s = 2j * np.pi * ff[: ff.size // 2]
        w = 2 * np.pi * fn
        m = gain * w ** 2 / (s ** 2 + 2 * zeta * w * s + w ** 2)
        return np.r_[m.real, m.imag]
    p, cov = curve_fit(model, np.r_[f, f], np.r_[h.real, h.imag], p0=[11.0, 0.05, 1e-3],
                       sigma=np.r_[np.abs(h), np.abs(h)])
    return p, np.sqrt(np.diag(cov))


def half_power(f, h):
    """zeta = (f2 - f1) / (2 f_peak) at |H| = peak / sqrt(2) (linear interpolation)."""
    mag = np.abs(h)
    i = int(np.argmax(mag))
    lvl = mag[i] / np.sqrt(2)
    lo = np.interp(lvl, mag[:i + 1], f[:i + 1])
    hi = np.interp(lvl, mag[i:][::-1], f[i:][::-1])
    return (hi - lo) / (2 * f[i]), f[i]


def test_frf_fit_recovers_the_plant_and_agrees_with_curve_fit():
    f, h = frf_data(np.random.default_rng(1))
    r = fit_frf(f, h)
    p, sd = textbook_curve_fit(f, h)
    for i, name in enumerate(("fn", "zeta", "gain")):
        assert r.value(name) == pytest.approx(TRUTH[name], abs=4 * r.std[name]), name
        # the same least squares, weighted by the model's |H| (hid) or the measured |H|
        # (curve_fit here): they agree within 0.3 standard errors
        assert abs(r.value(name) - p[i]) < 0.3 * sd[i], (name, r.value(name), p[i])
        assert r.std[name] == pytest.approx(sd[i], rel=0.05), name


def test_frf_fit_agrees_with_the_half_power_bandwidth():
    """On a dense sweep the half-power reading is within 2 % of zeta; hid within 1 %."""
    f, h = frf_data(np.random.default_rng(2), rel=0.002, f=np.linspace(8, 16, 801))
    zeta_hp, f_peak = half_power(f, h)
    r = fit_frf(f, h)
    assert zeta_hp == pytest.approx(ZETA, rel=0.02)
    assert r.value("zeta") == pytest.approx(zeta_hp, rel=0.03)
    assert r.value("zeta") == pytest.approx(ZETA, rel=0.01)
    assert r.value("fn") == pytest.approx(f_peak / np.sqrt(1 - 2 * ZETA ** 2), abs=0.01)


def _coverage(fits):
    out = {}
    for name in ("fn", "zeta", "gain"):
        hits = sum(lo <= TRUTH[name] <= hi for lo, hi in (r.interval95(name) for r in fits))
        est = np.array([r.value(name) for r in fits])
        ratio = np.mean([r.std[name] for r in fits]) / np.std(est, ddof=1)
        out[name] = (hits, ratio)
    return out


@pytest.mark.parametrize("kind", ["frf", "input-output"])
def test_95_percent_intervals_are_honest_over_50_seeds(kind):
    fits = []
    for seed in range(SEEDS):
        rng = np.random.default_rng(1000 + seed)
        fits.append(fit_frf(*frf_data(rng)) if kind == "frf" else fit_io(*io_data(rng)))
    for name, (hits, ratio) in _coverage(fits).items():
        assert hits >= MIN_HITS, (kind, name, hits)
        assert STD_RATIO[0] < ratio < STD_RATIO[1], (kind, name, ratio)


def test_input_output_record_recovers_the_plant():
    r = fit_io(*io_data(np.random.default_rng(3)))
    for name, truth in TRUTH.items():
        assert r.value(name) == pytest.approx(truth, abs=4 * r.std[name]), name
    assert r.data == "input-output"


def test_free_decay_gives_fn_and_zeta_not_the_gain():
    fits = [fit_decay(*decay_data(np.random.default_rng(2000 + s))) for s in range(30)]
    for name in ("fn", "zeta"):
        hits = sum(lo <= TRUTH[name] <= hi for lo, hi in (r.interval95(name) for r in fits))
        assert hits >= 26, (name, hits)   # 30 runs: P(X <= 25 | 0.95) = 1.6 %
    r = fits[0]
    assert r.interval95("gain") is None and r.std["gain"] is None
    g = r.summary()["parameters"]["gain"]
    assert g["status"] == "not measured" and g["value"] is None
    # the textbook log decrement over whole periods on the same record
    t, y = decay_data(np.random.default_rng(2000))
    peaks = signal.find_peaks(y)[0][:20]
    delta = np.log(y[peaks[0]] / y[peaks[-1]]) / (len(peaks) - 1)
    zeta_ld = delta / np.sqrt(4 * np.pi ** 2 + delta ** 2)
    assert r.value("zeta") == pytest.approx(zeta_ld, rel=0.05)


def test_velocity_output():
    f = np.linspace(2.0, 30.0, 200)
    tf = signal.TransferFunction([GAIN * WN ** 2, 0.0], [1, 2 * ZETA * WN, WN ** 2])
    _, h = signal.freqresp(tf, 2 * np.pi * f)
    r = fit_frf(f, h * (1 + 0.01 * np.random.default_rng(4).standard_normal(f.size)),
                "velocity")
    for name, truth in TRUTH.items():
        assert r.value(name) == pytest.approx(truth, abs=4 * r.std[name]), name


def _csv(path, header, rows, meta=None):
    lines = [f"# {k}: {v}" for k, v in (meta or {}).items()] + [",".join(header)]
    lines += [",".join(f"{v:.10g}" for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_cli_fits_an_input_output_record_and_writes_hid_plant(tmp_path):
    from hid.io.plantfile import read_plant

    u, y, fs = io_data(np.random.default_rng(5))
    t = np.arange(u.size) / fs
    f = _csv(tmp_path / "rig.csv", ["time [s]", "force [N]", "displacement [m]"],
             np.c_[t, u, y], {"stimulus": "random"})
    out = tmp_path / "plant.toml"
    res = runner.invoke(app, ["fit", str(f), "-o", str(out), "--plant", "second-order",
                              "--json"])
    assert res.exit_code == 0, res.stdout + (res.stderr or "")
    s = json.loads(res.stdout)
    doc = read_plant(out)
    for name, truth in TRUTH.items():
        p = s["parameters"][name]
        assert p["ci95"][0] - 3 * p["std"] < truth < p["ci95"][1] + 3 * p["std"], name
        assert doc["parameters"][name]["value"] == pytest.approx(p["value"], rel=1e-12)
    assert doc["plant"] == "second-order" and doc["data"] == "input-output"
    res = runner.invoke(app, ["fit", str(f), "-o", str(out), "--plant", "second-order"])
    assert res.exit_code == 2 and "--force" in res.stdout + (res.stderr or "")


def test_cli_table_for_a_decay_says_gain_not_measured(tmp_path):
    t, y = decay_data(np.random.default_rng(6))
    f = _csv(tmp_path / "ring.csv", ["time [s]", "displacement [m]"], np.c_[t, y],
             {"stimulus": "decay", "mode": "current-off"})
    res = runner.invoke(app, ["fit", str(f), "-o", str(tmp_path / "p.toml"), "--plant",
                              "second-order"])
    text = res.stdout + (res.stderr or "")
    assert res.exit_code == 0, text
    assert "not measured: gain" in text and "zeta" in text and "fn" in text


def test_cli_plant_option_and_help_state_each_models_scope():
    res = runner.invoke(app, ["fit", "--help"], terminal_width=200)
    text = " ".join(res.stdout.split())
    assert "second-order" in text and "actuator" in text and "Silverbox" in text
    assert "voice-coil" in text and "servo-hydraulic" in text
    res = runner.invoke(app, ["fit", "x.csv", "-o", "y.toml", "--plant", "third-order"])
    assert res.exit_code == 2 and "--plant" in res.stdout + (res.stderr or "")
    res = runner.invoke(app, ["fit", "x.csv", "-o", "y.toml", "--plant", "second-order",
                              "--known", "R=3.5"])
    text = res.stdout + (res.stderr or "")
    assert res.exit_code == 2 and "--known R" in text and "Traceback" not in text


@pytest.mark.parametrize("extra", [["--added-mass", "x.csv=8 g"], ["--sd", "132 cm^2"],
                                   ["--units", "si"], ["--coil", "L2R2"]])
def test_cli_actuator_only_options_are_refused_not_ignored(tmp_path, extra):
    t, y = decay_data(np.random.default_rng(6))
    f = _csv(tmp_path / "ring.csv", ["time [s]", "displacement [m]"], np.c_[t, y],
             {"stimulus": "decay", "mode": "current-off"})
    out = tmp_path / "p.toml"
    res = runner.invoke(app, ["fit", str(f), "-o", str(out), "--plant", "second-order",
                              *extra])
    lines = (res.stderr or res.stdout).strip().splitlines()
    assert res.exit_code == 2 and len(lines) == 1, lines
    assert extra[0] in lines[0] and "--plant second-order" in lines[0]
    assert not out.exists()


def test_model_foh_equals_scipy_cont2discrete():
    from hid.models.second_order import SecondOrderPlant

    for output, power in (("displacement", 0), ("velocity", 1), ("acceleration", 2)):
        for zeta in (0.03, 0.7, 2.0):
            p = SecondOrderPlant(FN, zeta, GAIN, output)
            num = np.r_[GAIN * WN ** 2, np.zeros(power)]
            ref_n, ref_d, _ = signal.cont2discrete(
                (num, [1, 2 * zeta * WN, WN ** 2]), 1 / 200, method="foh")
            n, d = p.foh(1 / 200)
            np.testing.assert_allclose(n / d[0], np.squeeze(ref_n) / ref_d[0], rtol=1e-9,
                                       atol=1e-12 * np.max(np.abs(ref_n)))
            np.testing.assert_allclose(d / d[0], ref_d / ref_d[0], rtol=1e-12)


def test_cli_fits_an_frf_table_with_its_variance(tmp_path):
    """An analyser's table (real, imag, variance of H): the weights are its own."""
    from hid.data.recording import FRF
    from hid.io.frf_io import write_frf_csv

    rng = np.random.default_rng(7)
    f = np.linspace(2.0, 30.0, 200)
    _, h = signal.freqresp(TF, 2 * np.pi * f)
    sig = 1e-5 * np.ones(f.size)            # absolute noise, the same on every line
    hn = h + sig * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
    src = write_frf_csv(FRF(f, hn, "force", "displacement", "voltage",
                            variance=2 * sig ** 2, name="h"), tmp_path / "h.csv")
    res = runner.invoke(app, ["fit", str(src), "-o", str(tmp_path / "p.toml"), "--plant",
                              "second-order", "--json"])
    assert res.exit_code == 0, res.stdout + (res.stderr or "")
    s = json.loads(res.stdout)
    assert s["data"] == "frf"
    assert 0.7 < s["reduced_chi2"] < 1.3        # the stated variance is the noise's
    for name, truth in TRUTH.items():
        lo, hi = s["parameters"][name]["ci95"]
        assert lo - 2 * s["parameters"][name]["std"] < truth < hi + 2 * s["parameters"][
            name]["std"], name
