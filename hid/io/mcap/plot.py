"""The plot topics of a session file: per-sample messages that Foxglove's Plot panel draws.

A recording's samples travel in blocks of ``chunk_samples`` (fast to read: one message
per 16 384 samples), so a viewer that plots one point per message saw two points per
channel. Each recording therefore also gets a topic ``/plot/<name>`` with one message per
sample at :data:`PLOT_HZ` samples per second (every k-th sample of the recording,
k = ceil(fs / PLOT_HZ); the values are the recording's own samples, not averages). A
long recording is thinned further, to at most :data:`MAX_PLOT_MESSAGES` messages but
never fewer than :data:`MIN_PLOT_HZ` per second (one per 0.1 s), so the plot topics
stay a small part of the file and of its writing time::

    float64 t        # the sample's time in the recording (s)
    float64 <field>  # one scalar per channel, SI units, the block's field names

Each message's ``log_time`` and ``publish_time`` are the sample's time on the real clock,
so the Plot panel draws the channels over time. The plot messages are written after all
blocks, in chunks of their own: readers of the blocks skip those chunks through the chunk
index, so reading a recording is as fast as before (measured in
``benchmarks/bench_mcap_plot.py``). Files without plot topics (written before) read as
before; hid's readers never need them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hid.io.mcap.schema import MESSAGE_ENCODING, SCHEMA_ENCODING

#: the rate of plot messages of a short recording (5 per 0.1 s of record; 100 Hz made
#: the bundled session 34 % larger and its writing 5x slower: benchmarks/bench_mcap_plot.py)
PLOT_HZ = 50.0
#: the lowest rate, for a long recording (one message per 0.1 s of record)
MIN_PLOT_HZ = 10.0
#: a recording longer than this many messages at PLOT_HZ is thinned (down to MIN_PLOT_HZ)
MAX_PLOT_MESSAGES = 20000
#: the CDR_LE encapsulation header of every message
_CDR_HEAD = b"\x00\x01\x00\x00"


def plot_topic(name: str) -> str:
    """The plot topic of recording ``name``."""
    return f"/plot/{name}"


def plot_step(fs: float, plot_hz: float = PLOT_HZ) -> int:
    """Every how many samples a plot message is written (1 up to ``plot_hz``)."""
    return max(1, math.ceil(fs / plot_hz - 1e-9))


def plot_schema(header: dict[str, Any], step: int) -> bytes:
    """The ros2msg schema text of a recording's plot messages (every ``step``-th sample)."""
    lines = [f"# hid plot samples of '{header['name']}' (one sample in {step} at fs "
             f"{header['fs']} Hz); values in SI",
             "float64 t  # time of the sample in the recording (s)"]
    for ch in header["channels"]:
        lines.append(f"float64 {ch['field']}  # {ch['role']} [{ch['unit']}]")
    return ("\n".join(lines) + "\n").encode()


class PlotBuffer:
    """The plot samples of one recording, gathered block by block while it is written."""

    def __init__(self, header: dict[str, Any], plot_hz: float = PLOT_HZ) -> None:
        self.header = header
        self.plot_hz = plot_hz
        self.step = plot_step(header["fs"], plot_hz)
        self.rows: list[np.ndarray] = []

    def add(self, first_sample: int, arrays: list[np.ndarray]) -> None:
        """Keep the samples of a block (starting at ``first_sample``) that fall on the step."""
        n = len(arrays[0]) if arrays else 0
        start = (-first_sample) % self.step
        if start >= n:
            return
        idx = np.arange(start, n, self.step)
        t = self.header["t0"] + (first_sample + idx) / self.header["fs"]
        self.rows.append(np.column_stack([t] + [np.asarray(a)[idx] for a in arrays]))

    def write(self, writer, index: int, epoch_ns: int) -> int:
        """Register the topic and write one message per kept sample; returns the count."""
        h = self.header
        rows = np.concatenate(self.rows) if self.rows else np.empty((0, 1))
        most = int(h["fs"] / (self.step * MIN_PLOT_HZ) + 1e-9)   # still >= MIN_PLOT_HZ
        thin = max(1, min(math.ceil(len(rows) / MAX_PLOT_MESSAGES), most))
        rows = np.ascontiguousarray(rows[::thin], dtype="<f8")
        sid = writer.register_schema(f"hid_msgs/msg/Plot{index}", SCHEMA_ENCODING,
                                     plot_schema(h, self.step * thin))
        cid = writer.register_channel(plot_topic(h["name"]), MESSAGE_ENCODING, sid,
                                      {"hid.plot": h["name"]})
        times = np.maximum(0, epoch_ns + np.round(rows[:, 0] * 1e9).astype(np.int64))
        raw = rows.tobytes()
        width = rows.shape[1] * 8
        add = writer.add_message
        for k, ns in enumerate(times.tolist()):
            add(cid, ns, _CDR_HEAD + raw[k * width:(k + 1) * width], ns, k)
        self.rows = []
        return len(times)
