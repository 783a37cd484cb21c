"""CSV time series: read (with line-exact errors) and write (exact round trip).

Layout::

    # mode: current
    # stimulus: multisine
    # added_mass: 8.017 g
    # notes: anything else is kept as free metadata
    time [s],displacement [in],current [A],stimulus [V]
    0.0,0.0123,0.51,1.0
    ...

* Leading ``# key: value`` lines are metadata. ``mode``, ``stimulus`` and ``added_mass``
  are understood (added mass is stored in kg); ``fs`` (Hz) and ``name`` too. Values that
  parse as JSON (numbers, lists, quoted strings) are read as JSON, others as text.
  ``# channel.<name>.<key>: value`` attaches metadata to one channel, for example
  ``# channel.displacement.original_unit: in``.
* The header row has a ``time`` column (``time [s]``, ``time [ms]``, ``t [s]``,
  ``Time (s)``, ``time_s``, ``time_ms``; bare ``time`` or ``t`` is seconds) and channel
  columns ``<role> [unit]`` or ``<role>:<label> [unit]`` (see :mod:`hid.data.validate`).
* The delimiter (comma, semicolon or tab) is sniffed from the header row; with a
  semicolon or tab delimiter a decimal comma is accepted, and with a comma delimiter in
  quoted fields (``"0,5","1,25"``). Quoted numbers and blank lines are read; the file may
  be UTF-8, UTF-16 or Latin-1 with LF, CRLF or CR line ends (:mod:`hid.io.text`).

:func:`write_recording_csv` writes SI samples with shortest round-trip float text, the
exact sample rate and the original units as metadata, so MCAP -> CSV -> MCAP is exact.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hid.data import validate as V
from hid.data.recording import FRF, ROLES, Recording, Session
from hid.errors import DataFormatError, Fix, UnitError
from hid.io.csv_table import (  # noqa: F401  (re-exported: csv_io's public helpers)
    RESERVED,
    CsvHead,
    format_meta_value,
    metadata_lines,
    parse_meta_value,
    read_table,
    scan_head,
    sniff_delimiter,
)
from hid.io.fileio import atomic_dir, atomic_output, check_writable
from hid.io.frf_io import is_frf_header, read_frf_csv, write_frf_csv
from hid.io.headers import canonical
from hid.units import quantity_factor

#: relative disagreement allowed between a stated ``fs`` and the time column's rate
FS_TOL = 1e-4
#: the time column: ``time`` or ``t``, its unit in brackets, parentheses or after an
#: underscore (``time [s]``, ``t [ms]``, ``Time (s)``, ``time_s``); bare: seconds
_TIME = re.compile(r"^\s*(?:time|t)\s*(?:\[(?P<unit>[^\]]*)\]|\((?P<paren>[^)]*)\)"
                   r"|_(?P<suffix>[^\W_]+))?\s*$", re.IGNORECASE)


def read_timeseries_csv(path: str | os.PathLike, resample: bool = False,
                        head: CsvHead | None = None, mapping: Any = None) -> Recording:
    """Read one CSV time-series file into a :class:`Recording` (SI samples).

    ``mapping`` (:mod:`hid.io.columnmap`) names the roles and units of columns the header
    does not, the time column, or the sample rate ``fs`` of a file without time column.
    """
    from hid.io.columnmap import as_mapping

    head = head or scan_head(path)
    mapping = as_mapping(mapping) or {"channels": {}}
    where = str(head.path)
    names = [canonical(c, mapping) for c in head.header]
    specs = _channel_specs(head, names)
    table = read_table(head)
    V.check_not_empty(len(table), where)
    meta = dict(head.meta)
    meta.update({k: mapping[k] for k in ("mode", "stimulus", "name") if k in mapping})
    t_col, t_factor = _time_column(head, names, mapping, meta)
    if t_col is None:
        t = np.arange(len(table)) / float(mapping.get("fs") or meta.get("fs"))
    else:
        t = table[:, t_col] * t_factor
    tb = V.check_time(t, where, head.line_of)
    note = V.require_uniform(tb, t, where, resample, head.line_of)
    stated = meta.pop("fs", None) if "fs" not in mapping else mapping["fs"]
    fs = _stated_fs(stated, tb, where) if note is None else tb.fs
    kwargs = V.apply_recording_keys(meta, where)
    chmeta = _channel_meta(meta)
    channels = []
    for j, spec in specs.items():
        own = {"column": head.header[j]} if names[j] != head.header[j] else {}
        ch = V.make_channel(spec, table[:, j], where, line_of=head.line_of,
                            metadata={**own, **(chmeta.get(spec.name) or {})} or None,
                            place=None if names[j] == head.header[j] else
                            f"{where}: column '{head.header[j]}'")
        ch.original_unit = str(ch.metadata.pop("original_unit", ch.original_unit))
        if note is not None:
            ch.data = V.resample_uniform(t, ch.data, tb)
        channels.append(ch)
    problems = kwargs.pop("problems")
    old = meta.pop("problems", [])
    name = str(meta.pop("name", head.path.stem))
    if head.comments:
        meta["comments"] = head.comments
    rec = Recording(name, fs, channels, t0=tb.t0, metadata=meta, source=where, **kwargs)
    old = old if isinstance(old, list) else [old]
    rec.problems = [*old, *problems, *([note] if note else [])]
    V.finish_recording(rec)
    rec.problems = list(dict.fromkeys(rec.problems))
    return rec


def _time_column(head: CsvHead, names: list[str], mapping: dict[str, Any],
                 meta: dict[str, Any]) -> tuple[int | None, float]:
    for j, name in enumerate(names):
        m = _TIME.match(name)
        if m:
            unit = (m.group("unit") or m.group("paren") or m.group("suffix") or "s").strip()
            return j, quantity_factor(unit, "time", f"{head.path}: column '{head.header[j]}'")
    if mapping.get("fs") or meta.get("fs"):
        return None, 1.0
    cols = ", ".join(repr(c) for c in head.header)
    first = head.header[0] if head.header else "COLUMN"
    raise DataFormatError(
        f"{head.path}: line {head.header_line}: no time column (columns {cols}); name it ",
        Fix("mapping", repr([f"{first}=time:s"]), f"'{first}=time:s'", ""),
        ", give the sample rate ", Fix("fs", "HZ", text=""),
        ", or add 'time [s]' as the first column")


def _channel_specs(head: CsvHead, names: list[str]) -> dict[int, V.ColumnSpec]:
    specs: dict[int, V.ColumnSpec] = {}
    seen: dict[str, str] = {}
    unknown = []
    for j, (name, text) in enumerate(zip(names, head.header, strict=True)):
        if _TIME.match(name) or name == "skip":
            continue
        try:
            spec = V.parse_column(name, f"{head.path}: line {head.header_line}")
        except DataFormatError:
            unknown.append(text)
            continue
        if spec.name in seen:
            raise DataFormatError(
                f"{head.path}: line {head.header_line}: columns '{seen[spec.name]}' and "
                f"'{text}' are both channel '{spec.name}'; label one, e.g. "
                f"'{spec.role}:second [{spec.unit or 'unit'}]'")
        seen[spec.name] = text
        specs[j] = spec
    if unknown:
        _raise_unknown(head, names, unknown)
    return specs


def _raise_unknown(head: CsvHead, names: list[str], unknown: list[str]) -> None:
    """One error for every column no role was found for, with the mapping that names them
    (and the sample rate, if there is no time column either)."""
    from hid.io.headers import split_unit

    guesses = iter(("stimulus:V", "displacement:mm", "current:A", "force:N"))
    items = [f"{c}=ROLE" if split_unit(c)[1] else f"{c}={next(guesses, 'ROLE:UNIT')}"
             for c in unknown]
    timed = any(_TIME.match(n) for n in names)
    which = (f"column '{unknown[0]}' has an unknown role" if len(unknown) == 1 else
             f"columns {', '.join(repr(c) for c in unknown)} have unknown roles")
    fixes = [Fix("mapping", repr(items), text="", items=tuple(items))]
    if not timed:
        fixes.append(Fix("fs", "HZ", text=""))
    raise UnitError(
        f"{head.path}: line {head.header_line}: {which}"
        + ("" if timed else " and there is no time column")
        + f"; name them '<role> [unit]' (role one of: {', '.join(ROLES)}) or map them "
        "(ROLE may be skip), e.g. ",
        *(p for k, f in enumerate(fixes) for p in ((" with ", f) if k else (f,))),
        "" if timed else " (the sample rate; or map a time column COLUMN=time:s)")


def _stated_fs(stated: Any, tb: V.TimeBase, where: str) -> float:
    if stated is None:
        return tb.fs
    try:
        fs = float(stated)
    except (TypeError, ValueError):
        raise DataFormatError(f"{where}: metadata fs '{stated}' is not a number (Hz)") from None
    if not abs(fs - tb.fs) <= FS_TOL * tb.fs:
        raise DataFormatError(f"{where}: metadata fs {fs:g} Hz disagrees with the time column "
                              f"({tb.fs:.6g} Hz); fix or remove the '# fs:' line")
    return fs


def _channel_meta(meta: dict[str, Any]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for key in [k for k in meta if k.startswith("channel.")]:
        name, _, sub = key[len("channel."):].rpartition(".")
        if name and sub:
            out.setdefault(name, {})[sub] = meta.pop(key)
    return out


def read_csv(path: str | os.PathLike, resample: bool = False, mapping: Any = None) -> Session:
    """Read a CSV file: a time series, or an FRF table if it has a frequency column
    (``mapping``: the roles and units of its columns, see :mod:`hid.io.columnmap`)."""
    from hid.io.columnmap import as_mapping

    head = scan_head(path)
    mapping = as_mapping(mapping)
    if is_frf_header(head.header, mapping):
        return Session(frfs=[read_frf_csv(path, head=head, mapping=mapping)], source=str(path))
    return Session(recordings=[read_timeseries_csv(path, resample, head=head, mapping=mapping)],
                   source=str(path))


# ---------------------------------------------------------------- writing


def column_name(role: str, name: str, unit: str) -> str:
    """Header text of a channel: ``role [unit]`` or ``role:name [unit]``."""
    return f"{role} [{unit}]" if name == role else f"{role}:{name} [{unit}]"


def recording_header_lines(rec: Recording) -> list[str]:
    """The ``# key: value`` lines that describe a recording."""
    lines = [f"# name: {format_meta_value(rec.name)}", f"# mode: {rec.mode}",
             f"# stimulus: {rec.stimulus}", f"# fs: {float(rec.fs)!r}"]
    lines += metadata_lines(rec.metadata, comment_lines=True)
    for ch in rec.channels:
        lines.append(f"# channel.{ch.name}.original_unit: {format_meta_value(ch.original_unit)}")
        for key, value in ch.metadata.items():
            lines.append(f"# channel.{ch.name}.{key}: {format_meta_value(value)}")
    if rec.problems:
        lines.append(f"# problems: {json.dumps(rec.problems)}")
    return lines


def write_recording_csv(rec: Recording, path: str | os.PathLike, force: bool = False,
                        progress: Callable[[float], None] | None = None) -> Path:
    """Write a recording as CSV (SI units, exact floats, metadata lines); atomic.

    Floats are written in Python's shortest round-trip form (``repr``), so reading the
    file back gives the same doubles bit for bit.
    """
    n = rec.n_samples
    header = ["time [s]"] + [column_name(c.role, c.name, c.unit) for c in rec.channels]
    with atomic_output(path, force) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write("\n".join(recording_header_lines(rec) + [",".join(header)]) + "\n")
            chunk = 100_000
            for start in range(0, n, chunk):
                stop = min(n, start + chunk)
                cols = [rec.t0 + np.arange(start, stop) / rec.fs]
                cols += [c.data[start:stop] for c in rec.channels]
                text = [list(map(repr, c.tolist())) for c in cols]
                f.write("\n".join(map(",".join, zip(*text, strict=True))) + "\n")
                if progress:
                    progress(stop / n)
    return Path(path)


def write_session_csv(session: Session, directory: str | os.PathLike, force: bool = False
                      ) -> list[Path]:
    """Write every recording (``<name>.csv``) and FRF (``frf_<name>.csv``) of a session."""
    d = Path(directory)
    targets = [(r, d / f"{_safe(r.name)}.csv") for r in session.recordings]
    targets += [(f, d / f"frf_{_safe(f.name or f.path)}.csv") for f in session.frfs]
    names = [t for _, t in targets]
    if len(set(names)) != len(names):
        raise DataFormatError(f"{d}: two recordings or FRFs share a name; rename them first")
    for _, target in targets:
        check_writable(target, force)
    with atomic_dir(d, force) as tmp:  # all files of this run move in together
        for obj, target in targets:
            if isinstance(obj, FRF):
                write_frf_csv(obj, tmp / target.name)
            else:
                write_recording_csv(obj, tmp / target.name)
    return names


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "recording"
