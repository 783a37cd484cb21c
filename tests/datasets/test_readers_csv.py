"""CSV time series: units to SI, dialects, labels, metadata, exact write/read round trip."""

import numpy as np
import pytest

from hid.data.recording import Channel, Recording
from hid.io.csv_io import read_timeseries_csv, write_recording_csv
from hid.io.readers import read

# independent truth: the definitions of the inch and of standard gravity
INCH_M = 0.0254
G_M_S2 = 9.80665
#: unit conversion is one multiplication: the result is within an ulp or two
CONV_RTOL = 1e-15


def _sine(n=400, fs=1000.0, f=7.0):
    t = np.arange(n) / fs
    return t, np.sin(2 * np.pi * f * t)


def _write(path, header, cols, meta=(), sep=",", fmt=repr):
    lines = [f"# {m}" for m in meta] + [sep.join(header)]
    lines += [sep.join(fmt(float(v)) for v in row) for row in zip(*cols, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_units_are_converted_to_si_and_original_units_kept(tmp_path):
    t, s = _sine()
    p = _write(tmp_path / "r.csv",
               ["time [s]", "displacement [in]", "velocity [mm/s]", "acceleration [g]",
                "force [lbf]", "current [mA]", "stimulus [V]"],
               [t, 0.1 * s, 50 * s, 2 * s, 3 * s, 500 * s, s],
               meta=["mode: current", "stimulus: sine", "added_mass: 8.017 g"])
    rec = read(p).recordings[0]
    assert rec.mode == "current" and rec.stimulus == "sine"
    assert rec.metadata["added_mass"] == pytest.approx(8.017e-3, rel=CONV_RTOL)
    np.testing.assert_allclose(rec["displacement"], 0.1 * s * INCH_M, rtol=CONV_RTOL)
    np.testing.assert_allclose(rec["velocity"], 50 * s * 1e-3, rtol=CONV_RTOL)
    np.testing.assert_allclose(rec["acceleration"], 2 * s * G_M_S2, rtol=CONV_RTOL)
    np.testing.assert_allclose(rec["force"], 3 * s * 4.4482216152605, rtol=CONV_RTOL)
    np.testing.assert_allclose(rec["current"], 0.5 * s, rtol=CONV_RTOL)
    units = {c.role: (c.unit, c.original_unit) for c in rec.channels}
    assert units["displacement"] == ("m", "in")
    assert units["acceleration"] == ("m/s^2", "g")
    assert units["force"] == ("N", "lbf")
    assert rec.fs == pytest.approx(1000.0, rel=1e-12)
    assert rec.problems == []


@pytest.mark.parametrize("sep", [",", ";", "\t"])
def test_delimiter_is_sniffed(tmp_path, sep):
    t, s = _sine(n=50)
    p = _write(tmp_path / "r.csv", ["time [s]", "displacement [mm]"], [t, s], sep=sep,
               meta=["mode: voltage"])
    rec = read(p).recordings[0]
    np.testing.assert_allclose(rec["displacement"], s * 1e-3, rtol=CONV_RTOL)


def test_semicolon_with_decimal_comma(tmp_path):
    t, s = _sine(n=50)
    p = _write(tmp_path / "r.csv", ["time [s]", "current [A]"], [t, s], sep=";",
               fmt=lambda v: repr(v).replace(".", ","), meta=["mode: current"])
    np.testing.assert_allclose(read(p).recordings[0]["current"], s, rtol=CONV_RTOL)


def test_time_in_milliseconds_and_labelled_channels(tmp_path):
    t, s = _sine(n=100, fs=2000.0)
    p = _write(tmp_path / "r.csv",
               ["time [ms]", "displacement:lvdt [in]", "displacement:laser [mm]"],
               [t * 1e3, s, 2 * s], meta=["mode: voltage"])
    rec = read(p).recordings[0]
    assert rec.fs == pytest.approx(2000.0, rel=1e-9)
    assert [c.name for c in rec.channels] == ["lvdt", "laser"]
    assert [c.role for c in rec.channels] == ["displacement", "displacement"]
    np.testing.assert_allclose(rec.channels[1].data, 2e-3 * s, rtol=CONV_RTOL)


def test_missing_mode_is_a_problem_not_an_error(tmp_path):
    t, s = _sine(n=20)
    rec = read(_write(tmp_path / "r.csv", ["time", "stimulus [V]"], [t, s])).recordings[0]
    assert rec.mode == "voltage"
    assert any("mode not stated" in p for p in rec.problems)


def test_free_metadata_and_channel_metadata(tmp_path):
    t, s = _sine(n=20)
    p = _write(tmp_path / "r.csv", ["time [s]", "displacement [in]"], [t, s],
               meta=["mode: current-off", "stimulus: decay", "notes: released at 5 mm",
                     "channel.displacement.calibration: 0.0254 m/in", "operator: A. Smith"])
    rec = read(p).recordings[0]
    assert rec.metadata["notes"] == "released at 5 mm"
    assert rec.metadata["operator"] == "A. Smith"
    assert rec.channels[0].metadata == {"calibration": "0.0254 m/in"}


def test_write_read_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(1)
    n = 3000
    rec = Recording("sweep 1", 2048.0, [
        Channel("displacement", "displacement", rng.normal(size=n) * 1e-3, "m", "in",
                {"serial": "LVDT-42"}),
        Channel("current", "current", rng.normal(size=n), "A", "mA"),
        Channel("ref", "stimulus", rng.normal(size=n), "V", "V"),
    ], mode="voltage", stimulus="sweep", t0=-0.125,
        metadata={"added_mass": 0.008017, "notes": "42", "list": [1, 2.5]},
        problems=["something noted earlier"])
    p = write_recording_csv(rec, tmp_path / "r.csv")
    back = read_timeseries_csv(p)
    assert back.name == rec.name and back.fs == rec.fs and back.t0 == rec.t0
    assert (back.mode, back.stimulus) == (rec.mode, rec.stimulus)
    for a, b in zip(back.channels, rec.channels, strict=True):
        assert (a.name, a.role, a.unit, a.original_unit) == (b.name, b.role, b.unit,
                                                             b.original_unit)
        assert np.array_equal(a.data, b.data)
        assert a.metadata == b.metadata
    assert back.metadata == rec.metadata
    assert back.problems == rec.problems


def test_write_refuses_to_overwrite(tmp_path):
    from hid.errors import OutputExistsError

    rec = Recording("r", 10.0, [Channel("current", "current", np.zeros(3), "A", "A")])
    p = write_recording_csv(rec, tmp_path / "r.csv")
    with pytest.raises(OutputExistsError):
        write_recording_csv(rec, p)
    write_recording_csv(rec, p, force=True)


def test_resample_interpolates_onto_uniform_grid(tmp_path):
    fs = 1000.0
    k = np.arange(200)
    t = k / fs + np.where(k % 7 == 3, 0.3 / fs, 0.0)  # every 7th stamp 0.3 periods late
    t[-1] = 199 / fs
    x = 2.0 * t + 1.0  # linear in time: interpolation reproduces it exactly
    p = _write(tmp_path / "r.csv", ["time [s]", "displacement [m]"], [t, x],
               meta=["mode: voltage"])
    rec = read(p, resample=True).recordings[0]
    np.testing.assert_allclose(rec["displacement"], 2.0 * rec.time + 1.0, rtol=1e-12)
    assert any("resampled" in q and "0.3" in q for q in rec.problems)


def test_excel_style_bom_crlf_quoted_header(tmp_path):
    p = tmp_path / "excel.csv"
    p.write_bytes(b'\xef\xbb\xbf# mode: current\r\n"time [s]";"current [A]"\r\n'
                  b"0;1,5\r\n0,01;2,5\r\n0,02;3\r\n")
    rec = read(p).recordings[0]
    assert rec.fs == pytest.approx(100.0, rel=1e-12) and rec.mode == "current"
    np.testing.assert_allclose(rec["current"], [1.5, 2.5, 3.0])


def test_numpy_metadata_is_written_as_plain_json(tmp_path):
    rec = Recording("np", 100.0, [Channel("x", "displacement", np.zeros(4), "m", "m")],
                    metadata={"gains": np.array([1.5, 2.0]), "n": np.int64(3),
                              "nested": {"g": np.float32(0.25)}})
    back = read_timeseries_csv(write_recording_csv(rec, tmp_path / "n.csv"))
    assert back.metadata == {"gains": [1.5, 2.0], "n": 3, "nested": {"g": 0.25}}
    assert type(back.metadata["n"]) is int
