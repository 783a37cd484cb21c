"""`ingest` of every format into one MCAP, provenance, `info`, and MCAP -> CSV -> MCAP."""

import hashlib

import numpy as np
import pytest

from hid.data.recording import FRF, Channel, Recording, Session
from hid.datasets.info import info
from hid.datasets.ingest import ingest
from hid.errors import OutputExistsError
from hid.io.csv_io import write_session_csv
from hid.io.frf_io import write_frf_csv, write_zma
from hid.io.lvm_io import write_lvm
from hid.io.mcap import read_session, write_session
from hid.io.readers import read, read_many
from hid.io.tdms_io import write_tdms
from hid.io.uff_io import write_uff


def _recording(name, n=800, fs=1000.0, seed=0):
    rng = np.random.default_rng(seed)
    return Recording(name, fs, [
        Channel("displacement", "displacement", rng.normal(size=n) * 1e-3, "m", "in"),
        Channel("current", "current", rng.normal(size=n), "A", "A"),
        Channel("stimulus", "stimulus", rng.normal(size=n), "V", "V"),
    ], mode="voltage", stimulus="random", metadata={"added_mass": 0.0})


def _impedance():
    f = np.linspace(1, 500, 60)
    return FRF(f, 3.58 + 2j * np.pi * f * 0.08, "current", "voltage", "voltage", name="z")


def _all_formats(tmp_path):
    """One file per format, each holding a distinct recording or FRF; returns paths, truth."""
    truth = {}
    paths = []
    for k, (fmt, writer) in enumerate([
            ("csv", lambda r, p: write_session_csv(Session([r]), p)[0]),
            ("tdms", lambda r, p: write_tdms(Session([r]), p / "r.tdms")),
            ("lvm", lambda r, p: write_lvm(r, p / "r.lvm")),
            ("uff", lambda r, p: write_uff(Session([r]), p / "r.uff")),
            ("mcap", lambda r, p: write_session(Session([r]), p / "r.mcap"))]):
        d = tmp_path / fmt
        d.mkdir()
        rec = _recording(f"run_{fmt}", seed=k)
        paths.append(writer(rec, d))
        truth[read(paths[-1]).recordings[0].name] = rec
    paths.append(write_zma(_impedance(), tmp_path / "coil.zma"))
    paths.append(write_frf_csv(_impedance(), tmp_path / "frf.csv"))
    return paths, truth


def test_ingest_every_format_into_one_session(tmp_path):
    paths, truth = _all_formats(tmp_path)
    out = tmp_path / "session.mcap"
    result = ingest(paths, out)
    back = read_session(out)
    assert len(back.recordings) == 5 and len(back.frfs) == 2
    for rec in back.recordings:
        ref = truth[rec.name]
        for a, b in zip(rec.channels, ref.channels, strict=True):
            assert a.role == b.role
            assert np.array_equal(a.data, b.data)  # every writer here stores SI exactly
    assert sorted(f.path for f in back.frfs) == ["ui_v", "ui_v"]
    prov = back.metadata["provenance"]
    assert prov["hid_version"] and prov["date"]
    assert [i["path"] for i in prov["inputs"]] == [str(p) for p in paths]
    assert prov["inputs"][0]["sha256"] == hashlib.sha256(paths[0].read_bytes()).hexdigest()
    assert result.summary()["output"] == str(out)


def test_ingest_refuses_existing_output_and_leaves_it_untouched(tmp_path):
    paths, _ = _all_formats(tmp_path)
    out = tmp_path / "s.mcap"
    out.write_bytes(b"keep me")
    with pytest.raises(OutputExistsError):
        ingest(paths[:1], out)
    assert out.read_bytes() == b"keep me"
    ingest(paths[:1], out, force=True)
    assert len(read_session(out).recordings) == 1


def test_mcap_csv_mcap_round_trip_is_exact(tmp_path):
    """MCAP -> CSV -> MCAP keeps every sample, the sample rate, t0 and the units."""
    rng = np.random.default_rng(3)
    n = 5000
    rec = Recording("sweep_c", 1024.0, [
        Channel("displacement", "displacement", rng.normal(size=n) * 1e-3, "m", "in"),
        Channel("laser", "displacement", rng.normal(size=n) * 1e-3, "m", "mm"),
        Channel("current", "current", rng.normal(size=n) * 1e-2, "A", "mA"),
        Channel("stimulus", "stimulus", rng.uniform(-1, 1, size=n), "V", "V"),
    ], mode="current", stimulus="sweep", t0=1.0 / 3.0, metadata={"added_mass": 0.008017})
    first = write_session(Session([rec], [_impedance()]), tmp_path / "a.mcap")
    csvs = write_session_csv(read_session(first), tmp_path / "csv")
    again = read_session(ingest(csvs, tmp_path / "b.mcap").output)
    r = again.recordings[0]
    assert (r.name, r.fs, r.t0, r.mode, r.stimulus) == (rec.name, rec.fs, rec.t0, rec.mode,
                                                        rec.stimulus)
    for a, b in zip(r.channels, rec.channels, strict=True):
        assert (a.name, a.role, a.unit, a.original_unit) == (b.name, b.role, b.unit,
                                                             b.original_unit)
        assert np.array_equal(a.data, b.data)
    assert r.metadata["added_mass"] == rec.metadata["added_mass"]
    z = _impedance()
    assert np.array_equal(again.frfs[0].freq_hz, z.freq_hz)
    assert np.array_equal(again.frfs[0].response, z.response)


def test_read_many_makes_names_unique(tmp_path):
    p = write_session_csv(Session([_recording("run")]), tmp_path)[0]
    s = read_many([p, p])
    assert [r.name for r in s.recordings] == ["run", "run_2"]


def test_info_reports_channels_frfs_and_clipping(tmp_path):
    t = np.arange(2000) / 1000.0
    x = np.clip(np.sin(2 * np.pi * 3 * t), -0.8, 0.8) * 0.01  # rails at +-8 mm, 6 cycles
    rec = Recording("clipped", 1000.0, [Channel("displacement", "displacement", x, "m", "mm")],
                    mode="current", stimulus="sine")
    p = write_session_csv(Session([rec], [_impedance()]), tmp_path)
    s = info(p).summary()
    r = s["files"][0]["recordings"][0]
    c = r["channels"][0]
    assert (c["role"], c["unit"], c["original_unit"]) == ("displacement", "m", "mm")
    assert c["max"] == pytest.approx(0.008) and c["min"] == pytest.approx(-0.008)
    assert r["fs"] == 1000.0 and r["duration_s"] == 2.0
    assert any("clipped" in q and "maximum" in q for q in s["problems"])
    assert any("clipped" in q and "minimum" in q for q in s["problems"])
    q = s["files"][1]["frfs"][0]
    assert (q["path"], q["f_min_hz"], q["f_max_hz"], q["n_lines"]) == ("ui_v", 1.0, 500.0, 60)


def test_unclipped_signals_and_a_held_decay_start_are_not_flagged(tmp_path):
    t = np.arange(4000) / 1000.0
    sine = np.round(np.sin(2 * np.pi * 1.5 * t), 4)  # coarse quantisation, 6 peaks
    decay = np.where(t < 0.5, 1.0, np.exp(-(t - 0.5)) * np.cos(2 * np.pi * 2 * (t - 0.5)))
    rec = Recording("ok", 1000.0, [Channel("displacement", "displacement", sine, "m", "m"),
                                   Channel("current", "current", decay, "A", "A")],
                    mode="current-off", stimulus="decay")
    p = write_session_csv(Session([rec]), tmp_path)
    assert info(p).problems == []
