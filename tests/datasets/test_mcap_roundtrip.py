"""MCAP sessions: exact round trips, streaming, and readability by the standard mcap tools."""

import json
import struct

import numpy as np
import pytest
from mcap.reader import make_reader

from hid.data.recording import FRF, Channel, Recording, Session
from hid.errors import DataFormatError, MissingChannelError, OutputExistsError
from hid.io.mcap import (
    ChannelInfo,
    SessionWriter,
    iter_blocks,
    read_index,
    read_provenance,
    read_recording,
    read_session,
    write_session,
)


def _session(n=5000, seed=0):
    rng = np.random.default_rng(seed)
    rec = Recording("run 1", 2000.0, [
        Channel("stimulus", "stimulus", rng.normal(size=n), "V", "V"),
        Channel("lvdt", "displacement", rng.normal(size=n) * 1e-3, "m", "in",
                {"m_per_unit": 0.0254}),
        Channel("current", "current", rng.normal(size=n), "A", "mA"),
    ], "current", "multisine", 0.25, {"added_mass": 0.008017, "notes": ["a", "b"]},
        "lab.csv", ["clipped at 9.9 V"])
    sim = Recording("sim/out", 1000.0, [
        Channel(r, r, rng.normal(size=777), u, u) for r, u in
        [("reference", "m"), ("voltage", "V"), ("response", "m"),
         ("ground_acceleration", "m/s^2"), ("other", "1")]], "voltage", "other")
    frf = FRF(np.linspace(1, 50, 40), rng.normal(size=40) + 1j * rng.normal(size=40),
              "stimulus", "displacement", "voltage", rng.uniform(size=40),
              rng.uniform(size=40), "H1 xs_v", {"averages": 12})
    frf2 = FRF(np.array([1.0, 2.0]), np.array([3 + 1j, 4 - 2j]), "current", "voltage",
               "voltage", name="Z")
    return Session([rec, sim], [frf, frf2], {"operator": "test", "temperature_C": 21.5})


def _assert_same(a: Session, b: Session):
    assert b.metadata == a.metadata
    assert [r.name for r in b.recordings] == [r.name for r in a.recordings]
    for ra, rb in zip(a.recordings, b.recordings, strict=True):
        assert (rb.fs, rb.mode, rb.stimulus, rb.t0) == (ra.fs, ra.mode, ra.stimulus, ra.t0)
        assert rb.metadata == ra.metadata and rb.problems == ra.problems
        for ca, cb in zip(ra.channels, rb.channels, strict=True):
            assert (cb.name, cb.role, cb.unit, cb.original_unit, cb.metadata) == (
                ca.name, ca.role, ca.unit, ca.original_unit, ca.metadata)
            np.testing.assert_array_equal(cb.data, ca.data)  # bit-exact
    for fa, fb in zip(a.frfs, b.frfs, strict=True):
        assert (fb.name, fb.input, fb.output, fb.mode, fb.metadata) == (
            fa.name, fa.input, fa.output, fa.mode, fa.metadata)
        np.testing.assert_array_equal(fb.freq_hz, fa.freq_hz)
        np.testing.assert_array_equal(fb.response, fa.response)
        for attr in ("coherence", "variance"):
            va, vb = getattr(fa, attr), getattr(fb, attr)
            assert (va is None) == (vb is None)
            if va is not None:
                np.testing.assert_array_equal(vb, va)


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
@pytest.mark.parametrize("chunk", [1000, 5000, 16384])
def test_round_trip_is_exact(tmp_path, compression, chunk):
    s = _session()
    path = write_session(s, tmp_path / "s.mcap", chunk_samples=chunk, compression=compression)
    _assert_same(s, read_session(path))


def test_existing_output_needs_force(tmp_path):
    p = write_session(_session(), tmp_path / "s.mcap")
    with pytest.raises(OutputExistsError):
        write_session(_session(), p)
    write_session(_session(seed=1), p, force=True)
    _assert_same(_session(seed=1), read_session(p))


def test_streaming_writer_with_ragged_blocks_equals_write_session(tmp_path):
    s = _session()
    rec = s.recordings[0]
    with SessionWriter(tmp_path / "st.mcap", chunk_samples=1024, metadata=s.metadata) as w:
        w.add_recording_header(rec.name, rec.fs, [ChannelInfo(c.name, c.role, c.unit,
                               c.original_unit, c.metadata) for c in rec.channels],
                               rec.mode, rec.stimulus, rec.t0, rec.metadata, rec.source,
                               rec.problems)
        cuts = [0, 1, 7, 1500, 1501, 4000, rec.n_samples]
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            w.write_block(rec.name, {c.name: c.data[a:b] for c in rec.channels})
        w.add_recording(s.recordings[1])
        for f in s.frfs:
            w.add_frf(f)
    _assert_same(s, read_session(tmp_path / "st.mcap"))
    idx = read_index(tmp_path / "st.mcap")
    assert idx.counts[rec.name] == {"n_samples": 5000, "n_blocks": 5}  # ceil(5000 / 1024)


def test_failed_streaming_write_leaves_nothing(tmp_path):
    target = tmp_path / "x.mcap"
    with pytest.raises(DataFormatError, match="lacks channel"):
        with SessionWriter(target) as w:
            w.add_recording_header("r", 10.0, [ChannelInfo("x", "displacement", "m")])
            w.write_block("r", {"current": np.ones(3)})
    assert list(tmp_path.iterdir()) == []


def test_iter_blocks_streams_the_recording(tmp_path):
    s = _session()
    p = write_session(s, tmp_path / "s.mcap", chunk_samples=600)
    blocks = list(iter_blocks(p, "run 1"))
    assert len(blocks) == 9 and max(len(b["stimulus"]) for b in blocks) == 600
    for c in s.recordings[0].channels:
        np.testing.assert_array_equal(np.concatenate([b[c.role] for b in blocks]), c.data)
    only = list(iter_blocks(p, "run 1", roles=["current"]))
    assert set(only[0]) == {"current"}
    with pytest.raises(MissingChannelError, match="force"):
        iter_blocks(p, "run 1", roles=["force"])
    with pytest.raises(DataFormatError, match="no recording 'nope'"):
        iter_blocks(p, "nope")
    np.testing.assert_array_equal(read_recording(p, "sim/out")["voltage"],
                                  s.recordings[1]["voltage"])


def _decode_cdr(schema: str, data: bytes) -> dict:
    """An independent CDR_LE decoder for the flat float64/uint64 schemas (ros2msg text)."""
    assert data[:4] == b"\x00\x01\x00\x00"
    off, out = 0, {}
    body = data[4:]
    for line in schema.splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        typ, name = line.split()
        if typ == "float64[]":
            off += (-off) % 4
            (n,) = struct.unpack_from("<I", body, off)
            off += 4
            off += (-off) % 8
            out[name] = np.frombuffer(body, "<f8", n, off)
            off += 8 * n
        else:
            off += (-off) % 8
            out[name] = struct.unpack_from({"float64": "<d", "uint64": "<Q"}[typ], body, off)[0]
            off += 8
    assert off == len(body)
    return out


def test_standard_mcap_reader_sees_declared_schemas(tmp_path):
    s = _session()
    p = write_session(s, tmp_path / "s.mcap", chunk_samples=2000)
    with open(p, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert {sc.encoding for sc in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        topics = {c.topic for c in summary.channels.values()}
        assert topics == {"/recordings/run 1", "/recordings/sim/out", "/frfs/H1 xs_v", "/frfs/Z",
                          "/plot/run 1", "/plot/sim/out"}   # hid.io.mcap.plot
        got = []
        for schema, _channel, msg in reader.iter_messages(topics=["/recordings/run 1"]):
            got.append(_decode_cdr(schema.data.decode(), msg.data))
        meta = {m.name for m in reader.iter_metadata()}
    assert {"hid.format", "hid.session", "hid.recording", "hid.frf", "hid.index"} <= meta
    rec = s.recordings[0]
    np.testing.assert_array_equal(np.concatenate([g["lvdt"] for g in got]), rec["displacement"])
    assert got[1]["t0"] == pytest.approx(rec.t0 + 2000 / rec.fs)
    assert got[1]["dt"] == 1 / rec.fs and got[2]["first_sample"] == 4000


def test_header_json_and_provenance(tmp_path):
    p = write_session(_session(), tmp_path / "s.mcap")
    idx = read_index(p)
    h = idx.recordings["run 1"]
    assert [c["role"] for c in h["channels"]] == ["stimulus", "displacement", "current"]
    assert h["channels"][1]["original_unit"] == "in"
    prov = read_provenance(p)
    assert prov["writer"] == "hid.datasets.mcap_io" and "written_utc" in prov
    with open(p, "rb") as f:
        fs = {m.metadata["name"]: json.loads(m.metadata["json"])["fs"]
              for m in make_reader(f).iter_metadata() if m.name == "hid.recording"}
    assert fs == {"run 1": 2000.0, "sim/out": 1000.0}


def test_duplicate_names_are_refused(tmp_path):
    s = _session()
    s.frfs[1].name = s.frfs[0].name
    with pytest.raises(DataFormatError, match="used twice"):
        write_session(s, tmp_path / "d.mcap")
    s = _session()
    s.recordings[1].name = s.recordings[0].name
    with pytest.raises(DataFormatError, match="declared twice"):
        write_session(s, tmp_path / "d.mcap")
    assert list(tmp_path.iterdir()) == []


def test_foxglove_ros2_decoder_reads_the_blocks(tmp_path):
    """mcap-ros2-support parses the declared ros2msg schemas and decodes the CDR blocks."""
    from mcap_ros2.decoder import DecoderFactory

    s = _session()
    p = write_session(s, tmp_path / "s.mcap", chunk_samples=1500)
    with open(p, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = {}
        for _, ch, _, msg in reader.iter_decoded_messages():
            decoded.setdefault(ch.topic, []).append(msg)
    rec = s.recordings[0]
    blocks = decoded["/recordings/run 1"]
    assert [b.first_sample for b in blocks] == [0, 1500, 3000, 4500]
    np.testing.assert_array_equal(np.concatenate([b.lvdt for b in blocks]), rec["displacement"])
    sim = decoded["/recordings/sim/out"]
    np.testing.assert_array_equal(np.concatenate([b.ground_acceleration for b in sim]),
                                  s.recordings[1]["ground_acceleration"])
    (z,) = decoded["/frfs/H1 xs_v"]
    np.testing.assert_array_equal(np.asarray(z.real) + 1j * np.asarray(z.imag),
                                  s.frfs[0].response)
    (z2,) = decoded["/frfs/Z"]
    assert len(z2.coherence) == 0 and len(z2.freq_hz) == 2


def test_read_frfs_without_recordings(tmp_path):
    from hid.io.mcap import read_frf, read_frfs

    s = _session()
    p = write_session(s, tmp_path / "s.mcap")
    got = read_frfs(p)
    assert [f.name for f in got] == ["H1 xs_v", "Z"]
    np.testing.assert_array_equal(got[0].variance, s.frfs[0].variance)
    again = read_frfs(p, read_index(p))  # with the caller's index: the same FRFs
    assert [f.name for f in again] == ["H1 xs_v", "Z"]
    np.testing.assert_array_equal(again[1].response, s.frfs[1].response)
    np.testing.assert_array_equal(read_frf(p, "Z").response, s.frfs[1].response)
    with pytest.raises(DataFormatError, match="no FRF 'Y'"):
        read_frf(p, "Y")


def test_interleaved_streams_empty_recordings_and_bad_metadata(tmp_path):
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=(2, 2600)), rng.normal(size=3100)
    p = tmp_path / "i.mcap"
    with SessionWriter(p, chunk_samples=500) as w:
        w.add_recording_header("A", 100.0, [ChannelInfo("r", "reference", "m"),
                                            ChannelInfo("y", "response", "m")])
        w.add_recording_header("B", 50.0, [ChannelInfo("g", "ground_acceleration", "m/s^2")])
        w.add_recording_header("empty", 10.0, [ChannelInfo("v", "voltage", "V")])
        for k in range(0, 3100, 310):  # both recordings grow together
            w.write_block("B", [b[k:k + 310]])
            if k < 2600:
                w.write_block("A", a[:, k:k + 310])
    s = read_session(p)
    np.testing.assert_array_equal(s.recordings[0]["response"], a[1])
    np.testing.assert_array_equal(s.recordings[1]["ground_acceleration"], b)
    assert s.recordings[2].n_samples == 0
    with pytest.raises(DataFormatError, match="metadata of 'r'"):
        write_session(Session([Recording("r", 1.0, [], metadata={"x": {1, 2}})]),
                      tmp_path / "bad.mcap")
    assert not (tmp_path / "bad.mcap").exists()
    with pytest.raises(DataFormatError, match="not open"):
        SessionWriter(tmp_path / "n.mcap").add_recording_header("x", 1.0, [])


def _log_times(path, topic):
    with open(path, "rb") as f:
        return [(m.log_time, _decode_cdr(sc.data.decode(), m.data))
                for sc, _, m in make_reader(f).iter_messages(topics=[topic])]


@pytest.mark.parametrize("start", ["2026-12-01T09:30:00.25+00:00", None])
def test_log_times_follow_the_sample_times_on_the_real_clock(tmp_path, start):
    """A viewer plotting over log time (Foxglove) sees the record on its own clock: the
    recording's start_utc when known, else the time of writing, plus each block's t0
    (it was the seconds since 1970 of the record's own t0)."""
    from datetime import UTC, datetime

    s = _session()
    if start is not None:
        s.recordings[0].metadata["start_utc"] = start
    before = datetime.now(UTC).timestamp()
    p = write_session(s, tmp_path / "s.mcap", chunk_samples=500)
    after = datetime.now(UTC).timestamp()
    rec = s.recordings[0]
    got = _log_times(p, "/recordings/run 1")
    epoch_ns = got[0][0] - round(got[0][1]["t0"] * 1e9)   # integers: 1e9 s of float is coarse
    first = epoch_ns * 1e-9
    if start is None:   # the time of writing, to the second it is stored with
        assert before - 1.0 <= first <= after
    else:
        assert first == pytest.approx(datetime.fromisoformat(start).timestamp(), abs=1e-6)
    for log_time, block in got:   # every block on that clock: epoch + t0 of its first sample
        assert block["t0"] == pytest.approx(rec.t0 + block["first_sample"] / rec.fs)
        assert abs(log_time - (epoch_ns + round(block["t0"] * 1e9))) <= 2
    assert len(got) == 10
    assert read_session(p).recordings[0].metadata.get("start_utc") == start


def test_a_tdms_recordings_start_time_is_its_sessions_clock(tmp_path):
    """LabVIEW stamps a waveform's first sample (wf_start_time, UTC): hid keeps it as
    start_utc and an MCAP written from it runs on that clock."""
    from datetime import datetime

    from nptdms import ChannelObject, GroupObject, TdmsWriter

    from hid.io.tdms_io import read_tdms

    src = tmp_path / "rig.tdms"
    with TdmsWriter(src) as w:
        w.write_segment([GroupObject("run"), ChannelObject(
            "run", "displacement", np.linspace(0, 1e-3, 500),
            properties={"wf_increment": 1e-3, "unit_string": "m",
                        "wf_start_time": np.datetime64("2026-12-01T09:30:00.250")})])
    s = read_tdms(src)
    assert s.recordings[0].metadata["start_utc"] == "2026-12-01T09:30:00.250000+00:00"
    p = write_session(s, tmp_path / "s.mcap")
    (log_time, block), *_ = _log_times(p, "/recordings/run")
    want = datetime.fromisoformat("2026-12-01T09:30:00.25+00:00").timestamp()
    assert log_time == round(want * 1e6) * 1000 and block["first_sample"] == 0
