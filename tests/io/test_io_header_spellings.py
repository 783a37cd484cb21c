"""Issue 21, ingest that bends: header spellings, --map COLUMN=ROLE[:UNIT] and --fs.

Each file is written here, in the lab's own words, with samples from a generator in the
test (a 5 Hz sine); the read-back samples are compared with it in SI.
"""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import hid
from hid.cli.main import app
from hid.errors import DataFormatError
from hid.io.headers import canonical, split_unit

runner = CliRunner()
FS = 1000.0
N = 200


def _signals():
    t = np.arange(N) / FS
    return t, 1e-3 * np.sin(2 * np.pi * 5 * t), np.cos(2 * np.pi * 5 * t)


def _write(path, header, cols):
    rows = [",".join(repr(float(v)) for v in row) for row in zip(*cols, strict=True)]
    path.write_text(header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("header, factor", [
    ("time_s,displacement [mm],stimulus [V]", 1e-3),
    ("t,displacement [mm],stimulus [V]", 1e-3),
    ("Time (s),displacement (mm),stimulus (V)", 1e-3),
    ("time [s],disp_mm,voltage_V", 1e-3),
    ("time_s,accel_m_per_s2,volt [V]", 1.0),
])
def test_common_time_series_spellings_read_in_si(tmp_path, header, factor):
    t, x, v = _signals()
    p = _write(tmp_path / "r.csv", header, [t, x, v])
    (rec,) = hid.read(p).recordings
    assert rec.fs == pytest.approx(FS, rel=1e-9)
    np.testing.assert_allclose(rec.channels[0].data, x * factor, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(rec["stimulus"], v, rtol=1e-12)


@pytest.mark.parametrize("text, name, unit", [
    ("accel_m_per_s2", "accel", "m/s^2"), ("Z_re_ohm", "Z_re", "ohm"),
    ("freq_hz", "freq", "hz"), ("f [Hz]", "f", "Hz"), ("Time (s)", "Time", "s"),
    ("Freq(Hz)", "Freq", "Hz"), ("f / Hz", "f", "Hz"), ("V1", "V1", None),
    ("accel_x", "accel_x", None),
])
def test_split_unit(text, name, unit):
    assert split_unit(text) == (name, unit)


def test_canonical_keeps_a_label():
    assert canonical("accel_x") == "acceleration:x"
    assert canonical("displacement:laser [mm]") == "displacement:laser [mm]"


def test_no_time_column_and_unknown_names_ask_for_map_and_fs_in_the_files_words(tmp_path):
    t, x, v = _signals()
    p = _write(tmp_path / "daq.csv", "V1,V2", [v, x])
    res = runner.invoke(app, ["info", str(p)])
    assert res.exit_code == 2
    err = res.stderr
    assert "'V1', 'V2'" in err and "no time column" in err
    assert "--map V1=stimulus:V --map V2=displacement:mm" in err and "--fs HZ" in err
    # the advice, followed, works
    res = runner.invoke(app, ["info", str(p), "--json", "--map", "V1=stimulus:V",
                              "--map", "V2=displacement:mm", "--fs", "1000"])
    assert res.exit_code == 0, res.output
    rec = json.loads(res.stdout)["files"][0]["recordings"][0]
    assert rec["fs"] == 1000.0 and rec["n_samples"] == N
    (got,) = hid.read(p, mapping=["V1=stimulus:V", "V2=displacement:mm"], fs=FS).recordings
    np.testing.assert_allclose(got["displacement"], x * 1e-3, rtol=1e-12, atol=1e-18)


def test_map_names_the_time_column_and_a_unit(tmp_path):
    t, x, v = _signals()
    p = _write(tmp_path / "lab.csv", "Zeitstempel,Weg,Spannung", [t * 1e3, x, v])
    m = {"Zeitstempel": "time:ms", "Weg": "displacement:mm", "Spannung": "stimulus:V"}
    (rec,) = hid.read(p, mapping=m).recordings
    assert rec.fs == pytest.approx(FS, rel=1e-9)
    np.testing.assert_allclose(rec["displacement"], x * 1e-3, rtol=1e-12, atol=1e-18)


def test_fs_disagreeing_with_the_time_column_is_refused(tmp_path):
    t, x, v = _signals()
    p = _write(tmp_path / "r.csv", "time [s],displacement [mm]", [t, x])
    with pytest.raises(DataFormatError, match="disagrees"):
        hid.read(p, fs=2000)
    with pytest.raises(DataFormatError, match="fs must be a number of Hz > 0"):
        hid.read(p, fs=-1)


@pytest.mark.parametrize("header", ["freq_hz,Z_re_ohm,Z_im_ohm", "f [Hz],re [ohm],im [ohm]",
                                    "Frequency (Hz),|Z| (ohm),phase (deg)"])
def test_frf_tables_are_recognised_by_their_frequency_column(tmp_path, header):
    f = np.linspace(10, 1000, 40)
    z = 6.0 + 1j * 2 * np.pi * f * 1e-3
    cols = [f, abs(z), np.degrees(np.angle(z))] if "phase" in header else [f, z.real, z.imag]
    p = _write(tmp_path / "z.csv", header, cols)
    s = hid.read(p)
    assert not s.recordings and len(s.frfs) == 1
    (q,) = s.frfs
    assert (q.output, q.input) == ("voltage", "current")
    np.testing.assert_allclose(q.response, z, rtol=1e-12)


def test_frf_table_without_roles_names_its_columns_and_the_map(tmp_path):
    f = np.linspace(10, 100, 5)
    p = _write(tmp_path / "h.csv", "f [Hz],real,imag", [f, f, f])
    res = runner.invoke(app, ["info", str(p)])
    assert res.exit_code == 2
    assert "'f [Hz]', 'real', 'imag'" in res.stderr
    assert "--map input=ROLE --map output=ROLE" in res.stderr
    res = runner.invoke(app, ["info", str(p), "--map", "input=stimulus",
                              "--map", "output=displacement"])
    assert res.exit_code == 0, res.output
    assert "displacement/stimulus" in res.stdout


def test_frf_table_missing_a_column_says_which_in_the_users_words(tmp_path):
    f = np.linspace(10, 100, 5)
    p = _write(tmp_path / "h.csv", "freq_hz,Z_re_ohm", [f, f])
    with pytest.raises(DataFormatError, match=r"found 'freq_hz' \(frequency\), 'Z_re_ohm' "
                                              r"\(real\), missing imag"):
        hid.read(p)


def test_ingest_with_map_and_fs_writes_a_session(tmp_path):
    t, x, v = _signals()
    p = _write(tmp_path / "daq.csv", "V1,V2", [v, x])
    out = tmp_path / "s.mcap"
    res = runner.invoke(app, ["ingest", str(p), "-o", str(out), "--map", "V1=stimulus:V",
                              "--map", "V2=displacement:mm", "--fs", "1000"])
    assert res.exit_code == 0, res.output
    (rec,) = hid.read(out).recordings
    np.testing.assert_allclose(rec["displacement"], x * 1e-3, rtol=1e-12, atol=1e-18)


def test_mapping_of_the_wrong_type_is_a_one_line_error(tmp_path):
    t, x, v = _signals()
    p = _write(tmp_path / "r.csv", "time [s],displacement [mm]", [t, x])
    with pytest.raises(DataFormatError, match="mapping = 42"):
        hid.read(p, mapping=42)
    with pytest.raises(DataFormatError, match="role 'wobble'"):
        hid.read(p, mapping=["displacement [mm]=wobble"])


def test_fit_reads_a_decay_without_time_column_with_map_and_fs(tmp_path):
    """A laser decay logged as one unnamed column: hid fit --map ... --fs gives f_n."""
    fs = 1000.0
    t = np.arange(0, 8, 1 / fs)
    wn, z = 2 * np.pi * 4.0, 0.02
    a, wd = z * wn, wn * np.sqrt(1 - z * z)
    x_mm = 2.0 * np.exp(-a * t) * (np.cos(wd * t) + a / wd * np.sin(wd * t))
    x_mm += np.random.default_rng(1).normal(0, 1e-3, len(t))
    p = tmp_path / "decay.csv"
    p.write_text("Laser\n" + "\n".join(repr(float(v)) for v in x_mm) + "\n", encoding="utf-8")
    res = runner.invoke(app, ["fit", str(p), "-o", str(tmp_path / "p.toml"), "--json",
                              "--map", "Laser=displacement:mm", "--map", "mode=current-off",
                              "--fs", "1000"])
    assert res.exit_code == 0, res.output
    det = json.loads(res.stdout)["diagnostics"]["determined"]
    assert abs(det["f_n"]["value"] - 4.0) < 4 * det["f_n"]["std"]
    assert abs(det["zeta"]["value"] - 0.02) < 4 * det["zeta"]["std"]
