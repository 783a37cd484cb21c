"""Bad input at library level: the exception type, and a message naming file and place."""

import re

import numpy as np
import pytest

from hid.data.recording import Channel, Recording, Session
from hid.errors import DataFormatError, UnitError
from hid.io.readers import read
from hid.io.tdms_io import write_tdms

HEADER = "time [s],displacement [in],current [A]"


def _rows(n=20, fs=100.0):
    return [f"{k / fs!r},{np.sin(k / 3):.6f},{np.cos(k / 3):.6f}" for k in range(n)]


def _csv(tmp_path, rows, header=HEADER, meta=("mode: current",), name="r.csv"):
    p = tmp_path / name
    p.write_text("\n".join([f"# {m}" for m in meta] + [header] + rows) + "\n")
    return p


def _raises(exc, path, *fragments):
    with pytest.raises(exc) as info:
        read(path)
    msg = str(info.value)
    assert str(path) in msg
    for frag in fragments:
        assert re.search(frag, msg), (frag, msg)
    return msg


@pytest.mark.parametrize("text", ["", "\n\n  \n", "# mode: current\n"])
def test_empty_csv(tmp_path, text):
    p = tmp_path / "e.csv"
    p.write_text(text)
    _raises(DataFormatError, p, "empty file")


@pytest.mark.parametrize("name, text", [("e.zma", ""), ("e.lvm", ""), ("e.tdms", ""),
                                        ("e.uff", "")])
def test_empty_other_formats(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    _raises(DataFormatError, p, "empty")


def test_header_only(tmp_path):
    _raises(DataFormatError, _csv(tmp_path, []), "no data rows", "header")


def test_header_only_lvm(tmp_path):
    p = tmp_path / "h.lvm"
    p.write_text("LabVIEW Measurement\t\nWriter_Version\t2\nX_Columns\tOne\n"
                 "***End_of_Header***\t\n\t\n")
    _raises(DataFormatError, p, "header only")


def test_single_frequency_line_frf(tmp_path):
    p = _csv(tmp_path, [], header="frequency [Hz],real,imag",
             meta=("input: stimulus", "output: displacement"))
    _raises(DataFormatError, p, "no frequency lines")


def test_non_numeric_cell_names_line_and_column(tmp_path):
    rows = _rows()
    rows[6] = rows[6].split(",")[0] + ",0.1,oops"
    # 1 metadata line + header = 2 lines, so data row 6 is on line 9
    _raises(DataFormatError, _csv(tmp_path, rows), r"line 9\b", "column 'current \\[A\\]'",
            "'oops' is not a number")


def test_non_numeric_cell_in_zma_and_lvm(tmp_path):
    z = tmp_path / "z.zma"
    z.write_text("* header\n1 3.6 0\n2 3.7 x1\n")
    _raises(DataFormatError, z, r"line 3\b", "column 'phase'", "'x1'")
    lvm = tmp_path / "n.lvm"
    lvm.write_text("LabVIEW Measurement\t\nX_Columns\tOne\n***End_of_Header***\t\n\t\n"
                   "Channels\t1\nDelta_X\t0.01\n***End_of_Header***\t\n"
                   "X_Value\tcurrent [A]\tComment\n0\t1\n0.01\tbad\n")
    _raises(DataFormatError, lvm, r"line 10\b", "column 'current \\[A\\]'", "'bad'")


def test_row_with_too_many_fields(tmp_path):
    rows = _rows()
    rows[3] += ",7"
    _raises(DataFormatError, _csv(tmp_path, rows), r"line 6\b", "4 fields")


@pytest.mark.parametrize("cell, kind", [("nan", "NaN"), ("inf", "infinite"), ("", "empty")])
def test_nan_inf_and_empty_cells_name_channel_and_line(tmp_path, cell, kind):
    rows = _rows()
    parts = rows[4].split(",")
    parts[1] = cell
    rows[4] = ",".join(parts)
    _raises(DataFormatError, _csv(tmp_path, rows), "column 'displacement'", r"line 7\b", kind)


def test_nan_in_tdms_names_channel_and_sample(tmp_path):
    x = np.zeros(50)
    x[17] = np.nan
    rec = Recording("g", 10.0, [Channel("current", "current", np.zeros(50), "A", "A")])
    rec.channels[0].data = x  # bypass nothing: write raw NaN into the file
    p = write_tdms(Session([rec]), tmp_path / "n.tdms")
    _raises(DataFormatError, p, "channel 'current'", "sample 17")


def test_non_monotonic_time(tmp_path):
    rows = _rows()
    rows[10], rows[11] = rows[11], rows[10]
    _raises(DataFormatError, _csv(tmp_path, rows), r"line 14\b", "goes backwards",
            "increase strictly")


def test_duplicated_time_stamp(tmp_path):
    rows = _rows()
    rows[8] = rows[7]
    _raises(DataFormatError, _csv(tmp_path, rows), r"line 11\b", "duplicates")


def test_non_uniform_sampling_reports_jitter_and_resamples_on_request(tmp_path):
    fs = 100.0
    t = np.arange(40) / fs
    t[12] += 0.25 / fs
    rows = [f"{a!r},{np.sin(a):.6f},{1.0:.6f}" for a in t.tolist()]
    p = _csv(tmp_path, rows)
    msg = _raises(DataFormatError, p, "non-uniform sampling", "0.25 sample periods",
                  r"line 15\b", "resample=True")
    assert "--" not in msg  # the library names the argument; the CLI words it --resample
    rec = read(p, resample=True).recordings[0]
    assert rec.fs == pytest.approx(fs)
    assert any("resampled" in q for q in rec.problems)


def test_unknown_role_names_column_and_roles(tmp_path):
    p = _csv(tmp_path, [r + ",1" for r in _rows()], header=HEADER + ",temperature [C]")
    msg = _raises(UnitError, p, "column 'temperature \\[C\\]'", "unknown role")
    assert "displacement" in msg and "acceleration" in msg


def test_unknown_unit_names_column_and_accepted_units(tmp_path):
    p = _csv(tmp_path, _rows(), header="time [s],displacement [furlong],current [A]")
    _raises(UnitError, p, "column 'displacement'", "'furlong'", r"\bmm\b", r"\bin\b")


def test_channel_without_unit(tmp_path):
    _raises(UnitError, _csv(tmp_path, _rows(), header="time [s],displacement,current [A]"),
            "column 'displacement' has no unit")


def test_unknown_mode(tmp_path):
    _raises(DataFormatError, _csv(tmp_path, _rows(), meta=("mode: turbo",)), "mode 'turbo'",
            "current-off")


def test_frf_without_roles(tmp_path):
    p = _csv(tmp_path, ["1,0.1,0.2", "2,0.1,0.2"], header="frequency [Hz],real,imag", meta=())
    _raises(DataFormatError, p, "# input: <role>")


def _tdms_bytes(tmp_path):
    rng = np.random.default_rng(0)
    rec = Recording("g", 100.0, [Channel("current", "current", rng.normal(size=5000), "A", "A"),
                                 Channel("stimulus", "stimulus", rng.normal(size=5000), "V",
                                         "V")])
    return write_tdms(Session([rec]), tmp_path / "ok.tdms").read_bytes()


@pytest.mark.parametrize("cut", [0.97, 0.5, 0.1, 0.001])
def test_truncated_tdms(tmp_path, cut):
    raw = _tdms_bytes(tmp_path)
    p = tmp_path / "cut.tdms"
    p.write_bytes(raw[:max(int(len(raw) * cut), 8)])
    _raises(DataFormatError, p, "truncated|corrupted|no channels")


def _segments(raw: bytes) -> list[int]:
    """Start of each TDMS segment, walked here from the lead-ins (independently of hid):
    28 bytes of lead-in, then the little-endian next-segment offset at bytes 12-20."""
    starts, pos = [], 0
    while pos < len(raw):
        starts.append(pos)
        pos += 28 + int.from_bytes(raw[pos + 12:pos + 20], "little")
    return starts


def _two_segment_tdms(tmp_path) -> bytes:
    from nptdms import ChannelObject, TdmsWriter

    p = tmp_path / "two.tdms"
    with TdmsWriter(p) as w:
        for k in range(2):
            w.write_segment([ChannelObject("g", "current", np.full(1000, float(k)),
                                           properties={"wf_increment": 0.01,
                                                       "unit_string": "A"})])
    return p.read_bytes()


def test_tdms_cut_in_a_lead_in_or_a_segment_says_where(tmp_path, capfd):
    raw = _two_segment_tdms(tmp_path)
    second = _segments(raw)[1]
    p = tmp_path / "cut.tdms"
    p.write_bytes(raw[:second + 10])            # 10 of the second lead-in's 28 bytes
    _raises(DataFormatError, p, "truncated TDMS file: segment 2 at byte "
            f"{second} has only 10 of its 28 lead-in bytes")
    p.write_bytes(raw[:len(raw) - 100])         # the second segment's data cut short
    declared = len(raw) - second - 28
    _raises(DataFormatError, p, f"segment 2 at byte {second} declares {declared} bytes but "
            f"only {declared - 100} follow")
    assert capfd.readouterr().err == ""         # npTDMS's own log lines are kept quiet
    p.write_bytes(raw[:second])                 # cut at a segment boundary: a shorter file
    assert read(p).recordings[0].n_samples == 1000


def test_corrupted_tdms(tmp_path):
    raw = bytearray(_tdms_bytes(tmp_path))
    raw[0:4] = b"XXXX"
    p = tmp_path / "bad.tdms"
    p.write_bytes(bytes(raw))
    _raises(DataFormatError, p, "not a readable TDMS|corrupted")


def test_missing_file(tmp_path):
    _raises(DataFormatError, tmp_path / "nope.csv", "no such file")


def test_unknown_extension(tmp_path):
    p = tmp_path / "r.xlsx"
    p.write_text("x")
    _raises(DataFormatError, p, "unknown file type '.xlsx'", r"\.tdms")


def test_non_uniform_tdms_time_channel_and_lvm_x_column(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    t = np.arange(100) / 50.0
    t[40] += 0.3 / 50.0
    p = tmp_path / "j.tdms"
    with TdmsWriter(str(p)) as w:
        w.write_segment([ChannelObject("g", "time", t),
                         ChannelObject("g", "current [A]", np.sin(t))])
    _raises(DataFormatError, p, "non-uniform sampling", "0.3 sample periods", "sample 40")
    rec = read(p, resample=True).recordings[0]
    np.testing.assert_allclose(rec["current"][:40], np.sin(np.arange(40) / 50.0))
    lvm = tmp_path / "j.lvm"
    rows = "\n".join(f"{a!r}\t{b!r}" for a, b in zip(t.tolist(), np.sin(t).tolist(),
                                                       strict=True))
    lvm.write_text("LabVIEW Measurement\t\nX_Columns\tOne\n***End_of_Header***\t\n\t\n"
                   "Channels\t1\n***End_of_Header***\t\nX_Value\tcurrent [A]\tComment\n"
                   + rows + "\n")
    _raises(DataFormatError, lvm, "non-uniform sampling", r"line 48\b")


def test_ingest_reports_progress_to_completion(tmp_path):
    from hid.datasets.ingest import ingest
    from hid.io.csv_io import write_recording_csv

    rec = Recording("r", 10.0, [Channel("current", "current", np.arange(5.0), "A", "A")],
                    mode="current")
    paths = [write_recording_csv(rec, tmp_path / f"{k}.csv") for k in range(3)]
    seen = []
    ingest(paths, tmp_path / "s.mcap", progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) == 4


@pytest.mark.parametrize("cut", [0.9, 0.3])
def test_truncated_uff(tmp_path, cut):
    from hid.io.uff_io import write_uff

    rec = Recording("r", 100.0, [Channel("current", "current", np.linspace(-1, 1, 3000), "A",
                                         "A")], mode="current")
    raw = write_uff(Session([rec]), tmp_path / "ok.uff").read_bytes()
    p = tmp_path / "cut.uff"
    p.write_bytes(raw[:int(len(raw) * cut)])
    _raises(DataFormatError, p, "truncated UFF")


def test_added_mass_with_spaces_in_key_and_bad_mass_unit(tmp_path):
    rows = _rows()
    rec = read(_csv(tmp_path, rows, meta=("mode: current", "Added mass: 12 g"))).recordings[0]
    assert rec.metadata["added_mass"] == pytest.approx(0.012)
    _raises(UnitError, _csv(tmp_path, rows, meta=("added_mass: 12 parsecs",)), "added_mass",
            "parsecs", r"\bkg\b")


def test_tdms_channel_with_unknown_role_or_no_unit(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    wf = {"wf_increment": 0.01}
    p = tmp_path / "daq.tdms"
    with TdmsWriter(str(p)) as w:
        w.write_segment([ChannelObject("g", "Dev1/ai0", np.zeros(10), properties=wf)])
    msg = _raises(UnitError, p, "channel 'Dev1/ai0'", "unknown role")
    assert "displacement" in msg
    with TdmsWriter(str(p)) as w:
        w.write_segment([ChannelObject("g", "Dev1/ai0", np.zeros(10),
                                       properties={**wf, "hid_role": "force"})])
    _raises(UnitError, p, "channel 'Dev1/ai0'", "has no unit")


def test_ingest_output_must_be_mcap(tmp_path):
    from hid.datasets.ingest import ingest

    p = _csv(tmp_path, _rows())
    with pytest.raises(DataFormatError, match=r"must end in \.mcap"):
        ingest([p], tmp_path / "out.csv")
    assert not (tmp_path / "out.csv").exists()
