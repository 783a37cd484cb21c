"""The plot topics: per-sample messages that Foxglove's Plot panel draws over time.

Read back with the ``mcap`` reader and Foxglove's own ros2 decoder (mcap-ros2-support):
one message per kept sample, log times on the sample times of the real clock, values
the recording's own samples, at least one message per 0.1 s of record.
"""

from datetime import datetime

import numpy as np
import pytest
from mcap.reader import make_reader

from hid.data.recording import Channel, Recording, Session
from hid.errors import DataFormatError
from hid.io.mcap import ChannelInfo, SessionWriter, read_session, write_session
from hid.io.mcap.plot import MAX_PLOT_MESSAGES, MIN_PLOT_HZ, PLOT_HZ

#: Foxglove's Plot panel needs a point at least this often (s of record)
MAX_GAP_S = 0.1
START = "2026-12-01T09:30:00.25+00:00"


def _decoded(path, topic):
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(m.log_time, m.publish_time, d)
                for _, _, m, d in reader.iter_decoded_messages(topics=[topic])]


def _recording(n, fs, t0=0.25, seed=0, name="run 1"):
    rng = np.random.default_rng(seed)
    return Recording(name, fs, [
        Channel("lvdt", "displacement", rng.normal(size=n) * 1e-3, "m", "mm"),
        Channel("coil current", "current", rng.normal(size=n), "A", "A")],
        "current", "multisine", t0, {"start_utc": START})


def test_plot_messages_follow_the_sample_times_and_values(tmp_path):
    rec = _recording(5000, 2000.0)
    p = write_session(Session([rec]), tmp_path / "s.mcap", chunk_samples=1500)
    got = _decoded(p, "/plot/run 1")
    step = round(rec.fs / PLOT_HZ)                      # 40: every 40th sample at 50 Hz
    idx = np.arange(0, rec.n_samples, step)
    assert len(got) == len(idx)
    epoch_ns = round(datetime.fromisoformat(START).timestamp() * 1e6) * 1000
    t = np.array([d.t for _, _, d in got])
    np.testing.assert_allclose(t, rec.t0 + idx / rec.fs, rtol=0, atol=1e-12)
    for (log_time, pub, _), ti in zip(got, t, strict=True):
        assert log_time == pub and abs(log_time - (epoch_ns + round(ti * 1e9))) <= 2
    np.testing.assert_array_equal([d.lvdt for *_, d in got], rec["displacement"][idx])
    np.testing.assert_array_equal([d.coil_current for *_, d in got], rec["current"][idx])
    gaps = np.diff([lt for lt, _, _ in got]) * 1e-9
    assert gaps.max() <= MAX_GAP_S + 1e-9 and (gaps > 0).all()


def test_a_long_recording_is_thinned_but_keeps_a_point_per_tenth_second(tmp_path):
    fs, seconds = 1000.0, 600.0                      # 60 000 messages at PLOT_HZ
    n = int(fs * seconds)
    rec = Recording("long", fs, [Channel("x", "displacement", np.sin(np.arange(n) * 1e-3),
                                         "m", "m")], "voltage", "other")
    p = write_session(Session([rec]), tmp_path / "l.mcap")
    got = _decoded(p, "/plot/long")
    assert len(got) <= MAX_PLOT_MESSAGES
    assert len(got) >= seconds * MIN_PLOT_HZ
    gaps = np.diff([lt for lt, _, _ in got]) * 1e-9
    assert gaps.max() <= MAX_GAP_S + 1e-9
    k = np.round(np.array([d.t for *_, d in got]) * fs).astype(int)
    np.testing.assert_array_equal([d.x for *_, d in got], rec["displacement"][k])


def test_ragged_streamed_blocks_keep_the_global_sample_step(tmp_path):
    rng = np.random.default_rng(3)
    x = rng.normal(size=4321)
    p = tmp_path / "r.mcap"
    with SessionWriter(p, chunk_samples=700) as w:
        w.add_recording_header("r", 1000.0, [ChannelInfo("x", "response", "m")])
        for k in range(0, len(x), 333):
            w.write_block("r", [x[k:k + 333]])
    got = _decoded(p, "/plot/r")
    np.testing.assert_array_equal([d.x for *_, d in got], x[::20])      # 1 kHz at 50 Hz
    np.testing.assert_allclose([d.t for *_, d in got], np.arange(0, len(x), 20) / 1000.0)


def test_files_without_plot_topics_read_the_same(tmp_path):
    """Old files (written before the plot topics) and new ones hold the same blocks."""
    s = Session([_recording(5000, 2000.0), _recording(777, 50.0, seed=1, name="slow")])
    new = write_session(s, tmp_path / "new.mcap")
    old = write_session(s, tmp_path / "old.mcap", plot_hz=None)
    with open(old, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert topics == {"/recordings/run 1", "/recordings/slow"}
    a, b = read_session(new), read_session(old)
    for ra, rb in zip(a.recordings, b.recordings, strict=True):
        for ca, cb in zip(ra.channels, rb.channels, strict=True):
            np.testing.assert_array_equal(ca.data, cb.data)
    slow = _decoded(new, "/plot/slow")              # below PLOT_HZ: every sample
    assert len(slow) == 777
    with pytest.raises(DataFormatError, match="plot_hz"):
        write_session(s, tmp_path / "bad.mcap", plot_hz=0)
