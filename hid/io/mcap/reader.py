"""Read an MCAP session: its index, whole recordings, streamed blocks and FRFs."""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hid.data.recording import FRF, Channel, Recording, Session
from hid.data.validate import check_finite
from hid.errors import DataFormatError, MissingChannelError
from hid.io.mcap.cdr import BLOCK_HEAD, decode_arrays
from hid.io.mcap.chunks import Source, check_frame, guard, opened, topic_messages
from hid.io.mcap.schema import FORMAT, FRF_FIELDS, json_load


@dataclass
class SessionIndex:
    """What an MCAP session holds, without the samples."""

    path: Path
    recordings: dict[str, dict[str, Any]]
    frfs: dict[str, dict[str, Any]]
    metadata: dict[str, Any]
    provenance: dict[str, str]
    counts: dict[str, dict[str, int]]


def read_index(path: str | os.PathLike) -> SessionIndex:
    """Read the headers, FRF descriptions, metadata and counts of an MCAP session."""
    p = Path(path)
    with guard(p):
        check_frame(p)
    with opened(p) as src:
        return _read_index(p, src.reader)


def _read_index(p: Path, reader) -> SessionIndex:
    recs: dict[str, dict[str, Any]] = {}
    frfs: dict[str, dict[str, Any]] = {}
    meta: dict[str, Any] | None = None
    prov: dict[str, str] = {}
    counts: dict[str, dict[str, int]] | None = None
    fmt = None
    for md in reader.iter_metadata():
        where = f"{p}: {md.name} record"
        if md.name == "hid.format":
            fmt = md.metadata.get("format")
        elif md.name == "hid.recording":
            h = json_load(md.metadata, where)
            recs[h["name"]] = h
        elif md.name == "hid.frf":
            h = json_load(md.metadata, where)
            frfs[h["name"]] = h
        elif md.name == "hid.session":
            meta = json_load(md.metadata, where)
        elif md.name == "hid.provenance":
            prov = dict(md.metadata)
        elif md.name == "hid.index":
            counts = json_load(md.metadata, where)["recordings"]
    if fmt != FORMAT:
        raise DataFormatError(f"{p}: not an hid session (format {fmt!r}, expected "
                              f"{FORMAT!r}); convert the data with 'hid ingest'")
    if meta is None or counts is None:
        raise DataFormatError(f"{p}: hid session lacks its session/index records (incomplete "
                              "write?); write it again")
    _cross_check(p, reader, recs, frfs, counts)
    return SessionIndex(p, recs, frfs, meta, prov, counts)


def _cross_check(p: Path, reader, recs: dict, frfs: dict, counts: dict) -> None:
    if set(recs) != set(counts):
        raise DataFormatError(f"{p}: recording headers {sorted(recs)} do not match the index "
                              f"{sorted(counts)}; the file is damaged")
    summary = reader.get_summary()
    if summary is None:
        raise DataFormatError(f"{p}: MCAP file has no summary section; write it again")
    topics = {c.topic for c in summary.channels.values()}
    stats = summary.statistics
    per_channel = stats.channel_message_counts if stats is not None else {}
    for name, h in recs.items():
        cid = next((i for i, c in summary.channels.items() if c.topic == h["topic"]), None)
        if cid is None:
            raise DataFormatError(f"{p}: recording '{name}' has no topic {h['topic']}")
        if per_channel and per_channel.get(cid, 0) != counts[name]["n_blocks"]:
            raise DataFormatError(f"{p}: recording '{name}' has {per_channel.get(cid, 0)} "
                                  f"blocks, its index says {counts[name]['n_blocks']}")
    for name, h in frfs.items():
        if h["topic"] not in topics:
            raise DataFormatError(f"{p}: FRF '{name}' has no topic {h['topic']}")


def _block_views(src: Source, header: dict[str, Any]) -> Iterator[list[np.ndarray]]:
    """Decoded blocks of one recording, checked to be contiguous, in file order."""
    n_ch = len(header["channels"])
    expect = 0
    for k, payload in enumerate(topic_messages(src, header["topic"])):
        where = f"{src.path}: recording '{header['name']}' block {k}"
        head, arrays = decode_arrays(payload, BLOCK_HEAD.size, n_ch, where)
        _, _, first = BLOCK_HEAD.unpack(head)
        if first != expect or len({len(a) for a in arrays}) > 1:
            raise DataFormatError(f"{where}: starts at sample {first}, expected {expect}, "
                                  "or its channels differ in length; the file is damaged")
        expect += len(arrays[0]) if arrays else 0
        yield arrays


def _block_dict(header: dict[str, Any], arrays: list[np.ndarray],
                keep: list[int]) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for i in keep:
        ch = header["channels"][i]
        key = ch["role"] if ch["role"] not in out else ch["name"]
        out[key] = arrays[i].copy()
    return out


def iter_blocks(path: str | os.PathLike, recording_name: str,
                roles: Sequence[str] | None = None) -> Iterator[dict[str, np.ndarray]]:
    """Stream one recording block by block: dicts of role -> SI samples (bounded memory).

    Keys are channel roles (a second channel of the same role is keyed by its name).
    ``roles`` keeps only those roles; a role the recording lacks is a MissingChannelError.
    """
    p = Path(path)
    idx = read_index(p)
    header = _header(idx, recording_name)
    have = [c["role"] for c in header["channels"]]
    if roles is None:
        keep = list(range(len(have)))
    else:
        missing = [r for r in roles if r not in have]
        if missing:
            raise MissingChannelError(f"{p}: recording '{recording_name}' has no "
                                      f"{', '.join(missing)} channel (it has {', '.join(have)})")
        keep = [i for i, r in enumerate(have) if r in roles]
    return _iter_dicts(p, header, keep)


def _iter_dicts(p: Path, header: dict[str, Any], keep: list[int]) -> Iterator[dict]:
    with opened(p) as src:
        pos = 0
        for arrays in _block_views(src, header):
            for i in keep:
                check_finite(arrays[i], f"{p}: recording '{header['name']}', channel "
                             f"'{header['channels'][i]['name']}'", lambda j, _p=pos: f"sample "
                             f"{_p + j}")
            pos += len(arrays[0]) if arrays else 0
            yield _block_dict(header, arrays, keep)


def _header(idx: SessionIndex, name: str) -> dict[str, Any]:
    if name not in idx.recordings:
        raise DataFormatError(f"{idx.path}: no recording '{name}'; it holds "
                              f"{', '.join(idx.recordings) or 'no recordings'}")
    return idx.recordings[name]


def _read_recording(src: Source, header: dict[str, Any], n: int) -> Recording:
    p = src.path
    chans = header["channels"]
    data = np.empty((len(chans), n))
    pos = 0
    for arrays in _block_views(src, header):
        m = len(arrays[0]) if arrays else 0
        if pos + m > n:
            raise DataFormatError(f"{p}: recording '{header['name']}' holds more samples "
                                  f"than its index says ({n}); the file is damaged")
        for row, a in zip(data, arrays, strict=True):
            row[pos:pos + m] = a
        pos += m
    if pos != n:
        raise DataFormatError(f"{p}: recording '{header['name']}' has {pos} samples, its "
                              f"index says {n}; the file is damaged")
    for c, row in zip(chans, data, strict=True):
        check_finite(row, f"{p}: recording '{header['name']}', channel '{c['name']}'")
    channels = [Channel(c["name"], c["role"], row, c["unit"], c["original_unit"],
                        c["metadata"]) for c, row in zip(chans, data, strict=True)]
    return Recording(header["name"], header["fs"], channels, header["mode"],
                     header["stimulus"], header["t0"], header["metadata"],
                     header["source"] or str(p), list(header["problems"]))


def _read_frf(src: Source, header: dict[str, Any]) -> FRF:
    msgs = list(topic_messages(src, header["topic"]))
    where = f"{src.path}: FRF '{header['name']}'"
    if len(msgs) != 1:
        raise DataFormatError(f"{where}: expected one message, found {len(msgs)}")
    _, (f, re_, im, coh, var) = decode_arrays(msgs[0], 0, len(FRF_FIELDS), where)
    for name, arr in (("frequency", f), ("real", re_), ("imag", im), ("coherence", coh),
                      ("variance", var)):
        check_finite(arr, f"{where}: {name}")
    return FRF(f.copy(), re_ + 1j * im, header["input"], header["output"], header["mode"],
               coh.copy() if len(coh) else None, var.copy() if len(var) else None,
               header["name"], header["metadata"], header["source"] or str(src.path))


def read_recording(path: str | os.PathLike, name: str) -> Recording:
    """Read one recording of an MCAP session into memory."""
    p = Path(path)
    idx = read_index(p)
    header = _header(idx, name)
    with opened(p) as src:
        return _read_recording(src, header, idx.counts[name]["n_samples"])


def read_session(path: str | os.PathLike) -> Session:
    """Read a whole MCAP session (recordings, FRFs, metadata)."""
    p = Path(path)
    idx = read_index(p)
    with opened(p) as src:
        recs = [_read_recording(src, h, idx.counts[n]["n_samples"])
                for n, h in idx.recordings.items()]
        frfs = [_read_frf(src, h) for h in idx.frfs.values()]
    return Session(recs, frfs, idx.metadata, str(p))


def read_provenance(path: str | os.PathLike) -> dict[str, str]:
    """The writer's provenance record (hid version, time written, writer)."""
    return read_index(path).provenance


def read_frfs(path: str | os.PathLike, index: SessionIndex | None = None) -> list[FRF]:
    """The FRFs of an MCAP session, without reading its recordings.

    ``index`` is the session's :func:`read_index` when the caller already has it (the
    file is then not indexed a second time).
    """
    p = Path(path)
    idx = read_index(p) if index is None else index
    if not idx.frfs:
        return []
    with opened(p) as src:
        return [_read_frf(src, h) for h in idx.frfs.values()]


def read_frf(path: str | os.PathLike, name: str) -> FRF:
    """One FRF of an MCAP session by name."""
    p = Path(path)
    idx = read_index(p)
    if name not in idx.frfs:
        raise DataFormatError(f"{p}: no FRF '{name}'; it holds "
                              f"{', '.join(idx.frfs) or 'no FRFs'}")
    with opened(p) as src:
        return _read_frf(src, idx.frfs[name])
