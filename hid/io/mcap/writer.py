"""Write a session to an MCAP file: the streaming :class:`SessionWriter` and
:func:`write_session` (atomic; nothing is left behind on error)."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from hid.data.recording import FRF, Channel, Recording, Session
from hid.errors import DataFormatError
from hid.io.fileio import atomic_output
from hid.io.mcap.cdr import BLOCK_HEAD, encode_arrays
from hid.io.mcap.plot import PLOT_HZ, PlotBuffer
from hid.io.mcap.schema import (
    FORMAT,
    FRF_SCHEMA,
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    WRITER_ID,
    block_schema,
    field_name,
    frf_schema,
    json_record,
)

DEFAULT_CHUNK_SAMPLES = 16384
#: target MCAP chunk size of the writer (bytes)
MCAP_CHUNK_BYTES = 4 << 20
COMPRESSIONS = ("none", "zstd", "lz4")


@dataclass
class ChannelInfo:
    """A channel's description without samples (for the streaming writer)."""

    name: str
    role: str
    unit: str
    original_unit: str = ""
    metadata: dict[str, Any] = field(default_factory=dict)


def _compression(name: str):
    from mcap.writer import CompressionType

    table = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
             "none": CompressionType.NONE}
    if name not in table:
        raise DataFormatError(f"compression '{name}' is not one of {', '.join(COMPRESSIONS)}")
    return table[name]


def _channel_dict(ch: Channel | ChannelInfo, fieldname: str) -> dict[str, Any]:
    return {"name": ch.name, "field": fieldname, "role": ch.role, "unit": ch.unit,
            "original_unit": ch.original_unit, "metadata": dict(ch.metadata)}


class _RecState:
    """Per-recording state of the streaming writer: buffer, counters and clock."""

    def __init__(self, header: dict[str, Any], channel_id: int, chunk: int,
                 epoch_ns: int, plot: PlotBuffer | None = None) -> None:
        self.header = header
        self.channel_id = channel_id
        self.epoch_ns = epoch_ns
        self.names = [c["name"] for c in header["channels"]]
        self.roles = [c["role"] for c in header["channels"]]
        self.buf = np.empty((len(self.names), chunk))
        self.fill = 0
        self.n_samples = 0
        self.n_blocks = 0
        self.plot = plot


class SessionWriter:
    """Stream a session into an MCAP file in bounded memory.

    Use as a context manager: the file appears atomically when the block ends without
    error (nothing is left behind otherwise)::

        with SessionWriter("s.mcap", force=True) as w:
            w.add_recording_header("run1", 2000.0, [ChannelInfo("x", "displacement", "m")])
            for block in blocks:
                w.write_block("run1", {"displacement": block})
            w.add_frf(frf)
    """

    def __init__(self, path: str | os.PathLike, force: bool = False,
                 chunk_samples: int = DEFAULT_CHUNK_SAMPLES, compression: str = "none",
                 metadata: dict[str, Any] | None = None, plot_hz: float | None = PLOT_HZ
                 ) -> None:
        if chunk_samples < 1:
            raise DataFormatError(f"chunk_samples = {chunk_samples} must be >= 1")
        if plot_hz is not None and not (isinstance(plot_hz, int | float) and plot_hz > 0):
            raise DataFormatError(f"plot_hz = {plot_hz!r} must be a number > 0 (the rate of "
                                  "the plot topics), or None for none")
        self.plot_hz = plot_hz
        self.path = Path(path)
        self.force = force
        self.chunk_samples = int(chunk_samples)
        self.compression = _compression(compression)
        self.metadata: dict[str, Any] = dict(metadata or {})
        self._recs: dict[str, _RecState] = {}
        self._frf_names: set[str] = set()
        self._stack: contextlib.ExitStack | None = None
        self._writer = None
        self._frf_schema_id: int | None = None
        self._epoch_ns = 0

    def __enter__(self) -> SessionWriter:
        from mcap.writer import Writer

        from hid.version import __version__

        self._stack = contextlib.ExitStack()
        try:
            tmp = self._stack.enter_context(atomic_output(self.path, self.force))
            stream = self._stack.enter_context(open(tmp, "wb"))
        except BaseException:
            self._stack.close()
            raise
        self._writer = Writer(stream, chunk_size=MCAP_CHUNK_BYTES, compression=self.compression,
                              enable_data_crcs=True)
        self._writer.start(profile="", library=f"hid {__version__}")
        self._writer.add_metadata("hid.format", {"format": FORMAT, "hid_version": __version__})
        now = datetime.now(UTC)
        self._epoch_ns = start_ns(self.metadata, default=now)
        self._writer.add_metadata("hid.provenance", {
            "hid_version": __version__, "writer": WRITER_ID,
            "written_utc": now.isoformat(timespec="seconds")})
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        assert self._stack is not None
        try:
            if exc_type is None:
                self._finish()
        except BaseException:
            self._stack.__exit__(*sys.exc_info())
            raise
        self._stack.__exit__(exc_type, exc, tb)

    def _finish(self) -> None:
        self._writer.add_metadata("hid.session", json_record(self.metadata))
        for name in self._recs:
            self._flush(name)
        if hasattr(self._writer, "flush"):   # end the blocks' chunk: plots in chunks of their own
            self._writer.flush()
        for i, st in enumerate(self._recs.values()):
            if st.plot is not None:
                st.plot.write(self._writer, i, st.epoch_ns)
        index = {n: {"n_samples": s.n_samples, "n_blocks": s.n_blocks}
                 for n, s in self._recs.items()}
        self._writer.add_metadata("hid.index", json_record(
            {"recordings": index, "frfs": sorted(self._frf_names)}))
        self._writer.finish()

    def _open(self):
        if self._writer is None:
            raise DataFormatError(f"{self.path}: SessionWriter is not open; use it as "
                                  "'with SessionWriter(path) as w:'")
        return self._writer

    def add_recording_header(self, name: str, fs: float,
                             channels: Sequence[Channel | ChannelInfo], mode: str = "voltage",
                             stimulus: str = "other", t0: float = 0.0,
                             metadata: dict[str, Any] | None = None, source: str = "",
                             problems: Sequence[str] = ()) -> None:
        """Declare a recording (its channels' roles, units and metadata) before its blocks."""
        self._open()
        if name in self._recs:
            raise DataFormatError(f"{self.path}: recording '{name}' is declared twice")
        Recording(name, fs, [], mode, stimulus)  # validates mode, stimulus and fs
        for ch in channels:
            Channel(ch.name, ch.role, np.empty(0), ch.unit, ch.original_unit)
        taken: set[str] = set()
        chans = [_channel_dict(ch, field_name(ch.name, taken)) for ch in channels]
        topic = f"/recordings/{name}"
        header = {"name": name, "fs": float(fs), "mode": mode, "stimulus": stimulus,
                  "t0": float(t0), "metadata": dict(metadata or {}), "source": source,
                  "problems": list(problems), "channels": chans, "topic": topic}
        schema_name = f"hid_msgs/msg/Block{len(self._recs)}"
        header["schema"] = schema_name
        sid = self._writer.register_schema(
            schema_name, SCHEMA_ENCODING, block_schema([c["field"] for c in chans], header))
        cid = self._writer.register_channel(topic, MESSAGE_ENCODING, sid,
                                            {"hid.recording": name})
        self._writer.add_metadata("hid.recording", json_record(header, name=name, topic=topic))
        plot = None if self.plot_hz is None else PlotBuffer(header, self.plot_hz)
        self._recs[name] = _RecState(header, cid, self.chunk_samples,
                                     start_ns(header["metadata"], default=self._epoch_ns), plot)

    def write_block(self, name: str,
                    block: Mapping[str, np.ndarray] | Sequence[np.ndarray] | np.ndarray) -> None:
        """Append samples to a recording: arrays keyed by channel name or role, or in order."""
        st = self._recs.get(name)
        if st is None:
            raise DataFormatError(f"{self.path}: write_block for undeclared recording '{name}'")
        arrays = self._arrays(st, block)
        n = len(arrays[0])
        done = 0
        while done < n:
            take = min(n - done, self.chunk_samples - st.fill)
            for row, a in zip(st.buf, arrays, strict=True):
                row[st.fill:st.fill + take] = a[done:done + take]
            st.fill += take
            done += take
            if st.fill == self.chunk_samples:
                self._flush(name)

    def _arrays(self, st: _RecState, block) -> list[np.ndarray]:
        if isinstance(block, Mapping):
            arrays = []
            for cname, role in zip(st.names, st.roles, strict=True):
                a = block.get(cname, block.get(role))
                if a is None:
                    raise DataFormatError(f"{self.path}: block for '{st.header['name']}' "
                                          f"lacks channel '{cname}' ({role})")
                arrays.append(np.asarray(a, dtype=float).ravel())
        else:
            arrays = [np.asarray(a, dtype=float).ravel() for a in block]
        if len(arrays) != len(st.names) or len({len(a) for a in arrays}) > 1:
            raise DataFormatError(f"{self.path}: block for '{st.header['name']}' needs "
                                  f"{len(st.names)} arrays of equal length")
        return arrays

    def _flush(self, name: str) -> None:
        st = self._recs[name]
        if st.fill == 0:
            return
        dt = 1.0 / st.header["fs"]
        t0 = st.header["t0"] + st.n_samples * dt
        head = BLOCK_HEAD.pack(t0, dt, st.n_samples)
        rows = [row[:st.fill] for row in st.buf]
        data = encode_arrays(head, rows)
        if st.plot is not None:
            st.plot.add(st.n_samples, rows)
        log_time = max(0, st.epoch_ns + int(round(t0 * 1e9)))
        self._writer.add_message(st.channel_id, log_time, data, log_time, st.n_blocks)
        st.n_samples += st.fill
        st.n_blocks += 1
        st.fill = 0

    def add_recording(self, rec: Recording) -> None:
        """Declare a whole in-memory recording and write it in blocks."""
        self.add_recording_header(rec.name, rec.fs, rec.channels, rec.mode, rec.stimulus,
                                  rec.t0, rec.metadata, rec.source, rec.problems)
        step = self.chunk_samples
        for k in range(0, rec.n_samples, step):
            self.write_block(rec.name, [c.data[k:k + step] for c in rec.channels])

    def add_frf(self, frf: FRF) -> None:
        """Store an FRF (one message plus its metadata record)."""
        self._open()
        name = frf.name or f"frf{len(self._frf_names)}"
        if name in self._frf_names:
            raise DataFormatError(f"{self.path}: FRF name '{name}' is used twice; rename one")
        self._frf_names.add(name)
        if self._frf_schema_id is None:
            self._frf_schema_id = self._writer.register_schema(FRF_SCHEMA, SCHEMA_ENCODING,
                                                               frf_schema())
        topic = f"/frfs/{name}"
        cid = self._writer.register_channel(topic, MESSAGE_ENCODING, self._frf_schema_id,
                                            {"hid.frf": name})
        empty = np.empty(0)
        arrays = [frf.freq_hz, frf.response.real, frf.response.imag,
                  empty if frf.coherence is None else frf.coherence,
                  empty if frf.variance is None else frf.variance]
        self._writer.add_message(cid, self._epoch_ns, encode_arrays(b"", arrays),
                                 self._epoch_ns)
        header = {"name": name, "input": frf.input, "output": frf.output, "mode": frf.mode,
                  "metadata": dict(frf.metadata), "source": frf.source, "topic": topic}
        self._writer.add_metadata("hid.frf", json_record(header, name=name, topic=topic))


def start_ns(metadata: Mapping[str, Any], default: datetime | int) -> int:
    """The clock of a session's or recording's messages: its ``start_utc`` metadata (ISO
    8601, the time of sample 0) when known, else ``default`` (the time of writing), as
    nanoseconds since 1970 UTC."""
    text = metadata.get("start_utc") if isinstance(metadata, Mapping) else None
    if isinstance(text, str):
        try:
            when = datetime.fromisoformat(text.replace("Z", "+00:00"))
        except ValueError:
            when = None
        if when is not None:
            when = when if when.tzinfo else when.replace(tzinfo=UTC)
            return max(0, int(round(when.timestamp() * 1e6)) * 1000)
    if isinstance(default, datetime):
        return int(round(default.timestamp() * 1e6)) * 1000
    return int(default)


def write_session(session: Session, path: str | os.PathLike, force: bool = False,
                  chunk_samples: int = DEFAULT_CHUNK_SAMPLES,
                  compression: str = "none", plot_hz: float | None = PLOT_HZ) -> Path:
    """Write a whole session to an MCAP file atomically; return the path (``plot_hz``:
    the rate of the per-sample plot topics, :mod:`hid.io.mcap.plot`; None for none)."""
    with SessionWriter(path, force, chunk_samples, compression, session.metadata,
                       plot_hz) as w:
        for rec in session.recordings:
            w.add_recording(rec)
        for frf in session.frfs:
            w.add_frf(frf)
    return Path(path)
