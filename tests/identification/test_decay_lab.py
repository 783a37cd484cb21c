"""Decays as they come out of a lab (issue 9 'Why'): each failure once seen, as a test.

Records come from the independent closed-form generator in decay_truth.py or are built
here from closed forms; the CLI cases go through `hid fit` on CSV files.
"""

import json

import numpy as np
import pytest
from decay_truth import FS, QUANTUM, K, M, free, record
from typer.testing import CliRunner

from hid.cli.main import app
from hid.data.recording import Channel, Recording
from hid.errors import DataFormatError
from hid.identification.decay import analyse_recording
from hid.identification.fit import fit

#: accuracy of k and c_m the issue asks for
K_REL, C_REL = 0.01, 0.03
#: --band on a two-mode ring-down: zeta of the mode of interest to 1 %, f_n to 0.1 %
BAND_REL = 0.01
#: an estimate must lie within this many of its standard errors of the truth
Z_MAX = 4.0
runner = CliRunner()


def _rec(q, role="displacement", fs=FS, name="decay"):
    unit = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2"}[role]
    return Recording(name, fs, [Channel("q", role, q, unit, unit)], "current-off", "decay")


def _mech(an, c):
    det = an.determined()
    k, cm = M * det["k_over_m"]["value"], M * det["c_over_m"]["value"]
    assert abs(k / K - 1) < K_REL and abs(cm / c - 1) < C_REL, (k, cm)
    return det


def _csv(path, t, q, col, meta=None):
    meta = {"mode": "current-off", "stimulus": "decay", **(meta or {})}
    lines = [f"# {k}: {v}" for k, v in meta.items()] + [f"time [s],{col}"]
    lines += [f"{a:.9g},{b:.9g}" for a, b in zip(t, q, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


def _cli(*args):
    res = runner.invoke(app, [*map(str, args)])
    return res, res.stdout + (res.stderr or "")


def test_short_hold_at_40_db_is_measured():
    """Was: 'decay segment too short to measure (1 peak(s) ... need 3)'."""
    t, q, tr = record(5.0, 5e-3, hold=0.05, snr_db=40, rng=np.random.default_rng(1))
    _mech(analyse_recording(_rec(q)), 5.0)


@pytest.mark.parametrize("hold", [0.2, 0.7, 2.0])
@pytest.mark.parametrize("quantum", [None, QUANTUM])
def test_noise_free_or_quantised_hold_is_not_fitted(hold, quantum):
    """Was silently wrong (k 76 % low, c_m 107 % high, exit 0): the hold entered the fit."""
    t, q, tr = record(5.0, 5e-3, hold=hold, quantum=quantum, rng=np.random.default_rng(2))
    an = analyse_recording(_rec(q))
    assert an.decays[0].t_start >= tr[0]
    _mech(an, 5.0)


def test_drifting_offset_is_found():
    """Was: 'no free decay found' with a 0.5 mm/s drift on a DC offset."""
    t, q, _ = record(5.0, 5e-3, hold=0.5, snr_db=40, drift=0.5e-3, offset=3e-3,
                     rng=np.random.default_rng(3))
    _mech(analyse_recording(_rec(q)), 5.0)


def _cantilever(fs=5000.0, fn=12.0, zeta=0.012, seconds=12.0, t_rel=0.7, spike=50.0,
                seed=7):
    """A cantilever accelerometer decay released by hand: a 4 ms half-sine knock of
    ``spike`` m/s^2 and a 310 Hz fixture ring at the release, sensor noise and offset."""
    wn = 2 * np.pi * fn
    a, wd = zeta * wn, wn * np.sqrt(1 - zeta ** 2)
    t = np.arange(int(seconds * fs)) / fs
    tau = np.clip(t - t_rel, 0, None)
    x = 2e-3 * np.exp(-a * tau) * (np.cos(wd * tau) + a / wd * np.sin(wd * tau))
    v = -2e-3 * wn ** 2 / wd * np.exp(-a * tau) * np.sin(wd * tau)
    acc = np.where(t >= t_rel, -(2 * a * v + wn ** 2 * x), 0.0)
    knock = np.abs(t - t_rel) < 0.002
    acc[knock] += spike * np.sin(np.pi * (t[knock] - t_rel + 0.002) / 0.004)
    acc += np.where(t >= t_rel, 8 * np.exp(-60 * tau) * np.sin(2 * np.pi * 310 * tau), 0)
    acc += np.random.default_rng(seed).normal(0, 0.05, len(t)) + 0.02
    return t, acc, fn, zeta


def test_accelerometer_decay_with_release_spike_gives_fn_and_zeta(tmp_path):
    """Was: 'has no displacement channel'. Now: `hid fit` on an acceleration column with a
    50 m/s^2 hand-release spike gives f_n and zeta without a mass, exit 0."""
    t, acc, fn, zeta = _cantilever()
    f = _csv(tmp_path / "cantilever.csv", t, acc, "acceleration [m/s^2]")
    res, out = _cli("fit", f, "-o", tmp_path / "p.toml", "--json")
    assert res.exit_code == 0, out
    det = json.loads(res.stdout)["diagnostics"]["determined"]
    assert abs(det["f_n"]["value"] - fn) < Z_MAX * det["f_n"]["std"]
    assert abs(det["zeta"]["value"] - zeta) < Z_MAX * det["zeta"]["std"]


def test_accelerometer_any_window_of_one_record():
    """Was: one 5 s window worked (relabelled as displacement), another did not."""
    fs = 5000.0
    t, acc, fn, zeta = _cantilever(fs=fs, seconds=14.0)
    for a, b in ((0.0, 5.0), (2.0, 7.0), (3.5, 8.5)):
        sl = slice(int(a * fs), int(b * fs))
        (d,) = analyse_recording(_rec(acc[sl], "acceleration", fs)).decays
        assert abs(d.omega_n / (2 * np.pi) - fn) < Z_MAX * d.std["omega_n"] / (2 * np.pi)
        assert abs(d.zeta - zeta) < Z_MAX * d.std["zeta"]


def _impact(fs=10000.0):
    """An impact ring-down: the mode of interest at 151 Hz under a stronger one at 556 Hz."""
    t = np.arange(int(3 * fs)) / fs
    tau = np.clip(t - 0.2, 0, None)
    acc = np.zeros_like(t)
    for f, z, amp in ((151.0, 0.004, 20.0), (556.0, 0.002, 80.0)):
        wn = 2 * np.pi * f
        acc += np.where(t >= 0.2, amp * np.exp(-z * wn * tau) * np.sin(wn * np.sqrt(1 - z * z)
                                                                       * tau), 0.0)
    return t, acc + np.random.default_rng(3).normal(0, 0.05, len(t))


def test_two_mode_ring_down_lists_its_modes(tmp_path):
    """Was (issue 9): 556 Hz returned with a residual 250x the noise, no warning; then
    (issue 19) refused without --band. Now every mode is reported with its own f_n and
    zeta, the lowest gives what the decays determine, and a note names --band."""
    t, acc = _impact()
    an = analyse_recording(_rec(acc, "acceleration", 10000.0))
    modes = an.modes()
    assert [round(m["f_n_hz"]) for m in modes] == [151, 556]
    for m, (f, z) in zip(modes, ((151.0, 0.004), (556.0, 0.002)), strict=True):
        assert m["f_n_hz"] == pytest.approx(f, rel=BAND_REL / 10)
        assert m["zeta"] == pytest.approx(z, rel=BAND_REL)
    note = next(n for d in an.decays for n in d.notes if "rings in 2 modes" in n)
    assert "band=(LO, HI)" in note and "--band LO:HI" in note.cli_message()
    f = _csv(tmp_path / "impact.csv", t, acc, "acceleration [m/s^2]")
    res, out = _cli("fit", f, "-o", tmp_path / "p.toml", "--json")
    assert res.exit_code == 0, out
    doc = json.loads(res.stdout)["diagnostics"]
    assert doc["determined"]["f_n"]["value"] == pytest.approx(151.0, rel=BAND_REL / 10)
    assert len(doc["decays"]["modes"]) == 2 and "--band" in out
    res, out = _cli("fit", f, "-o", tmp_path / "q.toml", "--band", "100:250", "--json")
    assert res.exit_code == 0, out
    det = json.loads(res.stdout)["diagnostics"]["determined"]
    # the band-pass leaves a small systematic error (0.04 % in zeta here) beyond the
    # noise-only standard errors: the mode is checked to BAND_REL, not in sigmas
    assert det["f_n"]["value"] == pytest.approx(151.0, rel=BAND_REL / 10)
    assert det["zeta"]["value"] == pytest.approx(0.004, rel=BAND_REL)


def test_decays_with_known_mass_through_fit():
    """A velocity-sensor decay and --known m give c_m and k (the mechanics as before)."""
    t, q, _ = record(5.0, 5e-3, hold=0.5, snr_db=40, quantity="velocity",
                     rng=np.random.default_rng(9))
    r = fit(_rec(q, "velocity"), known={"m": M})
    for name, truth, rel in (("k", K, K_REL), ("c_m", 5.0, C_REL)):
        p = r.params.parameters[name]
        assert p.status == "estimated" and abs(p.value / truth - 1) < rel
        assert abs(p.value - truth) < Z_MAX * p.std


def _bad_record(kind):
    rng = np.random.default_rng(4)
    if kind == "no motion":
        return np.full(20000, 1.2e-3)
    if kind == "pure noise":
        return 1.2e-3 + rng.normal(0, 1e-5, 20000)
    t, q, _ = record(5.0, 5e-3, hold=0.5, snr_db=50, rng=rng)
    if kind == "clipped":
        return np.clip(q, -2e-3, 2e-3)
    return record(5.0, 5e-3, hold=0.5, snr_db=40, duration=0.4, rng=rng)[1]


@pytest.mark.parametrize("kind, needle", [("no motion", "does not move"),
                                          ("pure noise", "pure noise"),
                                          ("clipped", "clipped"),
                                          ("shorter than one cycle", "too short")])
def test_bad_decays_say_what_to_record(tmp_path, kind, needle):
    """One line saying what to record instead, exit 2, no output file, no traceback."""
    q = _bad_record(kind)
    f = _csv(tmp_path / "bad.csv", np.arange(len(q)) / FS, q, "displacement [m]")
    res, out = _cli("fit", f, "-o", tmp_path / "p.toml")
    assert res.exit_code == 2 and "Traceback" not in out, out
    assert needle in out and ("record" in out or "release" in out), out
    assert len([ln for ln in out.splitlines() if ln.startswith("error")]) == 1
    assert not (tmp_path / "p.toml").exists()
    with pytest.raises(DataFormatError, match=needle):
        analyse_recording(_rec(q))


def test_log_decrement_cross_checks_the_fit():
    """Thesis eq 5.1 (exact form) agrees with the fitted zeta on a clean decay."""
    t = np.arange(int(8 * FS)) / FS
    x = free(t, 4e-3, 5.0)[0] + np.random.default_rng(1).normal(0, 2e-6, len(t))
    (d,) = analyse_recording(_rec(x)).decays
    assert d.zeta_logdec == pytest.approx(d.zeta, rel=0.01)


def test_report_of_a_decay_only_fit_shows_what_it_determines(tmp_path):
    """The report re-reads the decay as the fit did and tables f_n, zeta, k/m, c_m/m."""
    t, acc, fn, zeta = _cantilever(seconds=6.0)
    f = _csv(tmp_path / "cantilever.csv", t, acc, "acceleration [m/s^2]")
    res, out = _cli("fit", f, "-o", tmp_path / "p.toml")
    assert res.exit_code == 0, out
    res, out = _cli("report", tmp_path / "p.toml", "-o", tmp_path / "r.html")
    assert res.exit_code == 0, out
    html = (tmp_path / "r.html").read_text()
    assert "What the decays determine" in html and "c_m/m" in html
    assert "m/s^2" in html                    # the decay table in the sensor's unit
