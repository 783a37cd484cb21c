"""LabVIEW TDMS files (via npTDMS): each group is one recording.

* A channel's role is its ``hid_role`` property, else its name parsed like a CSV column
  (``displacement``, ``displacement [in]``, ``displacement:laser``); the unit is the
  ``unit_string`` property, else the bracket in the name.
* The sample rate is ``1 / wf_increment`` and the start ``wf_start_offset``; a group
  without them may carry a ``time`` channel (seconds) instead.
* Group properties ``mode``, ``stimulus``, ``added_mass`` (``"8.017 g"``) and ``name``
  describe the recording; other group properties are kept as metadata, root properties
  as session metadata.

A truncated or corrupted file is a :class:`~hid.errors.DataFormatError` (npTDMS only
warns and returns partial data; hid refuses it).
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

import numpy as np

from hid.data import validate as V
from hid.data.recording import Recording, Session
from hid.errors import DataFormatError, Fix
from hid.io.fileio import atomic_output
from hid.io.headers import column_spec, current_fs

_SKIP_GROUP_PROPS = {"mode", "stimulus", "name"}


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


#: bytes of a TDMS segment's lead-in: tag, ToC mask, version, next-segment and raw-data
#: offsets
LEAD_IN = 28
#: next-segment offset of a segment LabVIEW never finalised (read to the end of the file)
UNFINISHED = 0xFFFFFFFFFFFFFFFF


def check_segments(p: Path) -> None:
    """Walk the segment lead-ins: a file cut inside a lead-in or shorter than a segment
    declares is truncated (with the byte counts); npTDMS says nothing of the first.

    Parameters
    ----------
    p : pathlib.Path
        The TDMS file.

    Raises
    ------
    DataFormatError
        When the file ends inside a segment.
    """
    size, pos, k = p.stat().st_size, 0, 0
    with open(p, "rb") as fh:
        while pos < size:
            fh.seek(pos)
            lead = fh.read(LEAD_IN)
            if lead[:4] != b"TDSm":
                return   # not a segment here: npTDMS reports what is wrong
            if len(lead) < LEAD_IN:
                raise DataFormatError(
                    f"{p}: truncated TDMS file: segment {k + 1} at byte {pos} has only "
                    f"{len(lead)} of its {LEAD_IN} lead-in bytes (the file ends at byte "
                    f"{size}); the recording was cut short, copy or export it again")
            little = not (int.from_bytes(lead[4:8], "little") & (1 << 6))   # kTocBigEndian
            nxt = int.from_bytes(lead[12:20], "little" if little else "big")
            if nxt == UNFINISHED:
                return
            end = pos + LEAD_IN + nxt
            if end > size:
                raise DataFormatError(
                    f"{p}: truncated TDMS file: segment {k + 1} at byte {pos} declares "
                    f"{nxt} bytes but only {size - pos - LEAD_IN} follow its lead-in (the "
                    f"file ends at byte {size}); the recording was cut short, copy or "
                    "export it again")
            pos, k = end, k + 1


def _open(p: Path) -> Any:
    """Read a TDMS file fully; npTDMS warnings about truncation become errors."""
    from nptdms import TdmsFile
    from nptdms.log import log_manager

    check_segments(p)
    log = logging.getLogger("nptdms")
    handler, propagate = _Collect(), log.propagate
    console, level = log_manager.console_handler, log_manager.console_handler.level
    log.addHandler(handler)
    log.propagate = False
    console.setLevel(logging.CRITICAL + 1)   # npTDMS's own stderr lines: ours say it once
    try:
        f = TdmsFile.read(p)
    except (ValueError, EOFError, OSError, KeyError, IndexError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise DataFormatError(f"{p}: not a readable TDMS file ({_short(exc)}); the file is "
                              "corrupted or not TDMS, export it again") from None
    except Exception as exc:  # noqa: BLE001 - npTDMS raises struct.error and others
        raise DataFormatError(f"{p}: corrupted TDMS file ({type(exc).__name__}: "
                              f"{_short(exc)}); export it again") from None
    finally:
        log.removeHandler(handler)
        log.propagate = propagate
        console.setLevel(level)
    trunc = [m for m in handler.messages if "less data" in m or "incomplete" in m
             or "not a multiple" in m or "truncat" in m.lower()]
    if trunc:
        raise DataFormatError(f"{p}: truncated TDMS file ({trunc[0]}); the recording was cut "
                              "short, copy or export it again")
    return f


def _short(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:120] + ("..." if len(text) > 120 else "")


def read_tdms(path: str | os.PathLike, resample: bool = False) -> Session:
    """Read every group of a TDMS file as a :class:`Recording`."""
    p = Path(path)
    if p.exists() and p.stat().st_size == 0:
        raise DataFormatError(f"{p}: empty file; export the recording again")
    f = _open(p)
    groups = [g for g in f.groups() if g.channels()]
    if not groups:
        raise DataFormatError(f"{p}: no channels in any group (empty or truncated TDMS file); "
                              "export the recording again")
    recs = [_group(g, p, resample) for g in groups]
    meta = {k: _plain(v) for k, v in f.properties.items()}
    return Session(recordings=recs, metadata=meta, source=str(p))


def _group(g: Any, p: Path, resample: bool) -> Recording:
    where = f"{p}: group '{g.name}'"
    props = {k: _plain(v) for k, v in g.properties.items()}
    time_ch = [c for c in g.channels() if c.name.strip().lower().split(" [")[0] == "time"]
    chans = [c for c in g.channels() if c not in time_ch]
    lengths = {c.name: len(c) for c in g.channels()}
    if len(set(lengths.values())) > 1:
        raise DataFormatError(f"{where}: channels have different lengths {lengths} (a truncated "
                              "file?); export the recording again")
    V.check_not_empty(len(chans[0]) if chans else 0, where, "samples")
    fs, t0, note, t = _timebase(g, chans, time_ch, where, resample)
    channels = []
    for c in chans:
        cprops = {k: _plain(v) for k, v in c.properties.items()}
        role_text = str(cprops.pop("hid_role", c.name))
        spec = column_spec(role_text, f"{where}, channel '{c.name}'")
        if "hid_role" in c.properties and c.name != spec.role:
            spec.label = c.name
        unit = cprops.pop("unit_string", None) or spec.unit
        for k in ("wf_increment", "wf_start_offset", "wf_samples", "wf_xname", "wf_xunit_string",
                  "NI_ChannelName", "wf_start_time"):
            cprops.pop(k, None)
        original = cprops.pop("original_unit", None)
        ch = V.make_channel(spec, c[:], where, unit=unit, metadata=cprops,
                            place=f"{where}, channel '{c.name}'")
        if original:
            ch.original_unit = str(original)
        if t is not None and note is not None:
            ch.data = V.resample_uniform(t, ch.data, V.TimeBase(fs, t0, 0.0, True, 0))
        channels.append(ch)
    fs = _stated_fs(props.pop("fs", None), fs)
    start = chans[0].properties.get("wf_start_time") if chans else None
    if start is not None and "start_utc" not in props:   # the clock of sample 0 (UTC)
        props["start_utc"] = _iso_utc(start)
    kwargs = V.apply_recording_keys(props, where)
    problems = kwargs.pop("problems") + ([note] if note else [])
    old = props.pop("problems", [])
    name = str(props.pop("name", g.name))
    rec = Recording(name, fs, channels, t0=t0, metadata=props, source=str(p), **kwargs)
    rec.problems = list(dict.fromkeys([*(old if isinstance(old, list) else [old]), *problems]))
    return V.finish_recording(rec)


def _stated_fs(stated: Any, fs: float) -> float:
    """An exact ``fs`` group property written by hid wins over 1/wf_increment if they agree."""
    try:
        value = float(stated)
    except (TypeError, ValueError):
        return fs
    return value if abs(value - fs) <= 1e-9 * fs else fs


def _timebase(g: Any, chans: list, time_ch: list, where: str, resample: bool
              ) -> tuple[float, float, str | None, np.ndarray | None]:
    incs = {c.name: c.properties.get("wf_increment") for c in chans}
    known = {k: float(v) for k, v in incs.items() if v is not None}
    if known and not time_ch:
        if len(known) != len(incs):
            missing = [k for k, v in incs.items() if v is None]
            raise DataFormatError(f"{where}: channel(s) {missing} lack wf_increment; set it on "
                                  "every channel")
        if len(set(known.values())) > 1:
            raise DataFormatError(f"{where}: channels have different wf_increment {known}; put "
                                  "channels of different rates in different groups")
        inc = next(iter(known.values()))
        if not inc > 0:
            raise DataFormatError(f"{where}: wf_increment {inc} must be > 0")
        t0 = float(chans[0].properties.get("wf_start_offset", 0.0))
        return 1.0 / inc, t0, None, None
    if not time_ch and current_fs():
        return current_fs(), 0.0, None, None       # the user's fs (--fs)
    if not time_ch:
        raise DataFormatError(f"{where}: no wf_increment property and no 'time' channel; the "
                              "sample rate is unknown (set wf_increment = 1/fs or give ",
                              Fix("fs", "HZ", text=""), ")")
    tc = time_ch[0]
    unit = tc.properties.get("unit_string") or "s"
    from hid.units import quantity_factor

    t = np.asarray(tc[:], dtype=float) * quantity_factor(str(unit), "time", f"{where}: time")
    tb = V.check_time(t, where)
    note = V.require_uniform(tb, t, where, resample)
    return tb.fs, tb.t0, note, t


def _iso_utc(stamp: Any) -> str:
    """A TDMS timestamp (UTC; numpy datetime64 from npTDMS) as ISO 8601 with its zone."""
    text = np.datetime_as_string(np.datetime64(stamp, "us"), unit="us")
    return f"{text}+00:00"


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, str | int | float | bool) or v is None:
        if isinstance(v, str) and v[:1] in "[{":
            try:
                return json.loads(v)
            except ValueError:
                return v
        return v
    return str(v)


def write_tdms(session: Session, path: str | os.PathLike, force: bool = False,
               original_units: bool = False) -> Path:
    """Write each recording as a TDMS group (SI samples, or original units); atomic."""
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    from hid.units import unit_factor

    objects: list[Any] = [RootObject({k: _prop(v) for k, v in session.metadata.items()})]
    for rec in session.recordings:
        props = {k: _prop(v) for k, v in rec.metadata.items() if k != "added_mass"}
        props.update(mode=rec.mode, stimulus=rec.stimulus, name=rec.name, fs=float(rec.fs))
        if "added_mass" in rec.metadata:
            props["added_mass"] = f"{float(rec.metadata['added_mass'])!r} kg"
        if rec.problems:
            props["problems"] = json.dumps(rec.problems)
        objects.append(GroupObject(rec.name, properties=props))
        for ch in rec.channels:
            data, unit = ch.data, ch.unit
            if original_units:
                data = ch.data / unit_factor(ch.original_unit, ch.role)[0]
                unit = ch.original_unit
            cprops = {k: _prop(v) for k, v in ch.metadata.items()}
            cprops.update(hid_role=ch.role, unit_string=unit, original_unit=ch.original_unit,
                          wf_increment=1.0 / rec.fs, wf_start_offset=float(rec.t0))
            objects.append(ChannelObject(rec.name, ch.name, np.asarray(data, dtype=float),
                                         properties=cprops))
    with atomic_output(path, force) as tmp:
        with TdmsWriter(str(tmp)) as w:
            w.write_segment(objects)
    return Path(path)


def _prop(v: Any) -> Any:
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, str | int | float):
        return v
    return json.dumps(v, default=str)
