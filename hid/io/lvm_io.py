"""LabVIEW Measurement (LVM) text files: reader, and a small writer for tests.

An LVM file starts with ``LabVIEW Measurement``, a file header ending in
``***End_of_Header***``, then one or more segments: a channel header (``Channels``,
``Samples``, ``Y_Unit_Label``, ``X_Dimension``, ``X0``, ``Delta_X`` rows, one value per
channel) ending in ``***End_of_Header***``, a row of column names (``X_Value``, the
channel names, ``Comment``) and the data. Each segment becomes one recording.

Channel names follow the CSV convention (``displacement [in]``); the unit may instead be
given by ``Y_Unit_Label``. ``Separator`` (Tab or Comma), ``Decimal_Separator`` and
``X_Columns`` (No, One, Multi) are honoured. The amplifier mode, stimulus and added mass
are read from file-header keys ``mode``/``stimulus``/``added_mass`` or from a
``Description`` of the form ``mode: current; stimulus: sweep; added_mass: 8 g``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hid.data import validate as V
from hid.data.recording import Recording, Session
from hid.errors import DataFormatError, Fix
from hid.io.fileio import write_text_atomic
from hid.io.headers import column_spec, current_fs
from hid.io.text import read_text

MAGIC = "LabVIEW Measurement"
END = "***End_of_Header***"


@dataclass
class _Lines:
    path: Path
    lines: list[str]
    sep: str = "\t"
    decimal: str = "."
    pos: int = 0
    meta: dict[str, Any] = field(default_factory=dict)

    def fields(self, i: int) -> list[str]:
        return [f.strip() for f in self.lines[i].rstrip("\r\n").split(self.sep)]


def read_lvm(path: str | os.PathLike, resample: bool = False) -> Session:
    """Read an LVM file; each data segment is one :class:`Recording`."""
    p = Path(path)
    text = read_text(p, "LVM file")
    if not text.strip():
        raise DataFormatError(f"{p}: empty file; export the recording again")
    lines = text.splitlines()
    if not lines[0].startswith(MAGIC):
        raise DataFormatError(f"{p}: line 1 is not '{MAGIC}'; not an LVM file")
    doc = _Lines(p, lines, sep="," if lines[0][len(MAGIC):].startswith(",") else "\t")
    _file_header(doc)
    recs = []
    while _skip_blank(doc):
        recs.append(_segment(doc, len(recs), resample))
    if not recs:
        raise DataFormatError(f"{p}: header only, no channel header or data; export the "
                              "recording again")
    return Session(recordings=recs, source=str(p))


def _skip_blank(doc: _Lines) -> bool:
    while doc.pos < len(doc.lines) and not doc.lines[doc.pos].strip(doc.sep + " \r\n"):
        doc.pos += 1
    return doc.pos < len(doc.lines)


def _file_header(doc: _Lines) -> None:
    for i in range(1, len(doc.lines)):
        f = doc.fields(i)
        if f[0] == END:
            doc.pos = i + 1
            break
        if f[0] and len(f) > 1:
            doc.meta[f[0]] = f[1]
    else:
        raise DataFormatError(f"{doc.path}: no '{END}' line after the file header; the file is "
                              "truncated or not LVM")
    doc.decimal = "," if doc.meta.get("Decimal_Separator") == "," else "."
    desc = doc.meta.get("Description", "")
    for part in desc.split(";"):
        key, sep, value = part.partition(":")
        if sep and key.strip().lower() in ("mode", "stimulus", "added_mass"):
            doc.meta.setdefault(key.strip().lower(), value.strip())


def _segment(doc: _Lines, index: int, resample: bool) -> Recording:
    start = doc.pos + 1
    chead: dict[str, list[str]] = {}
    while doc.pos < len(doc.lines):
        f = doc.fields(doc.pos)
        doc.pos += 1
        if f[0] == END:
            break
        if f[0]:
            chead[f[0]] = f[1:]
    else:
        raise DataFormatError(f"{doc.path}: channel header starting at line {start} has no "
                              f"'{END}'; the file is truncated")
    if doc.pos >= len(doc.lines):
        raise DataFormatError(f"{doc.path}: header only, no column names or data after line "
                              f"{doc.pos}; export the recording again")
    names_line = doc.pos + 1
    names = doc.fields(doc.pos)
    doc.pos += 1
    rows, first = _data_rows(doc)
    return _build(doc, chead, names, names_line, rows, first, index, resample)


def _data_rows(doc: _Lines) -> tuple[list[str], int]:
    """The raw data lines of the current segment and the file line of the first one."""
    first = doc.pos + 1
    start = doc.pos
    while doc.pos < len(doc.lines):
        line = doc.lines[doc.pos]
        if not line.strip(doc.sep + " \r\n") or line.startswith("Channels"):
            break
        doc.pos += 1
    return doc.lines[start:doc.pos], first


def _build(doc: _Lines, chead: dict[str, list[str]], names: list[str], names_line: int,
           rows: list[str], first: int, index: int, resample: bool) -> Recording:
    where = str(doc.path)
    line_of = lambda i: f"line {first + i}"  # noqa: E731
    V.check_not_empty(len(rows), where)
    x_cols = doc.meta.get("X_Columns", "One")
    cols = [i for i, n in enumerate(names) if n and n != "Comment"]
    xi = [i for i in cols if names[i] == "X_Value"]
    yi = [i for i in cols if names[i] != "X_Value"]
    table = _numeric(rows, names, cols, doc, first)
    xdim = [d for d in chead.get("X_Dimension", []) if d]
    if xdim and any(d.lower() != "time" for d in xdim):
        raise DataFormatError(f"{where}: X_Dimension is {xdim[0]!r}, not Time; hid reads LVM time "
                              "series only (export spectra or FRFs as a CSV FRF table)")
    units = chead.get("Y_Unit_Label", [])
    deltas = chead.get("Delta_X", [])
    meta = {k: v for k, v in doc.meta.items() if k in ("mode", "stimulus", "added_mass")}
    kwargs = V.apply_recording_keys(meta, where)
    problems = kwargs.pop("problems")
    note, t = None, None
    if xi and x_cols != "No":
        t = table[:, cols.index(xi[0])]
        tb = V.check_time(t, where, line_of)
        note = V.require_uniform(tb, t, where, resample, line_of)
        fs, t0 = tb.fs, tb.t0
    if deltas and deltas[0] and note is None:
        dx = _num(deltas[0], doc, "Delta_X")
        if not 0 < dx < np.inf:
            raise DataFormatError(f"{where}: Delta_X {deltas[0]} must be a finite sample "
                                  "period > 0 s; fix the channel header")
        fs_d = 1.0 / dx
        if t is not None and not abs(fs_d - fs) <= 1e-4 * fs:
            raise DataFormatError(f"{where}: Delta_X {deltas[0]} disagrees with the X_Value "
                                  f"column ({1.0 / fs:.6g} s); fix the channel header")
        x0 = chead.get("X0", ["0"])
        fs, t0 = fs_d, (_num(x0[0], doc, "X0") if x0 and x0[0] else 0.0)
    elif t is None and current_fs():
        fs, t0 = current_fs(), 0.0                 # the user's fs (--fs)
    elif t is None:
        raise DataFormatError(f"{where}: no Delta_X in the channel header and no X_Value column; "
                              "the sample rate is unknown; give ", Fix("fs", "HZ", text=""))
    channels = []
    for k, j in enumerate(yi):
        spec = column_spec(names[j], f"{where}: line {names_line}")
        unit = spec.unit or (units[k] if k < len(units) and units[k] else None)
        ch = V.make_channel(spec, table[:, cols.index(j)], where, unit=unit, line_of=line_of)
        if note is not None and t is not None:
            ch.data = V.resample_uniform(t, ch.data, tb)
        channels.append(ch)
    extra = {k: v for k, v in doc.meta.items() if k not in meta and k not in kwargs}
    rec = Recording(f"{doc.path.stem}" + (f"_{index + 1}" if index else ""), fs, channels,
                    t0=t0, metadata={**extra, **meta}, source=where, **kwargs)
    rec.problems = problems + ([note] if note else [])
    return V.finish_recording(rec)


def _num(text: str, doc: _Lines, what: str) -> float:
    try:
        return float(text.replace(",", ".") if doc.decimal == "," else text)
    except ValueError:
        raise DataFormatError(f"{doc.path}: {what} '{text}' is not a number") from None


def _numeric(rows: list[str], names: list[str], cols: list[int], doc: _Lines,
             first: int) -> np.ndarray:
    """Parse the data lines (pandas), or find the first bad cell for the message."""
    import io

    import pandas as pd

    try:
        df = pd.read_csv(io.StringIO("\n".join(rows)), sep=doc.sep, header=None, dtype=float,
                         decimal=doc.decimal, names=range(max(len(names), max(cols) + 1)),
                         skip_blank_lines=False, engine="c")
        return df.to_numpy(dtype=float)[:, cols]
    except (ValueError, pd.errors.ParserError):
        pass
    out = np.empty((len(rows), len(cols)))
    for i, line in enumerate(rows):
        row = [f.strip() for f in line.split(doc.sep)]
        for k, j in enumerate(cols):
            cell = row[j] if j < len(row) else ""
            try:
                out[i, k] = float(cell.replace(",", ".") if doc.decimal == "," else cell)
            except ValueError:
                if cell == "":
                    out[i, k] = np.nan
                    continue
                raise DataFormatError(f"{doc.path}: line {first + i}, column '{names[j]}': "
                                      f"'{cell}' is not a number; fix the cell or remove the "
                                      "row") from None
    return out


def write_lvm(rec: Recording, path: str | os.PathLike, force: bool = False,
              x_column: bool = True) -> Path:
    """Write one recording as an LVM file (tab separated, SI units); atomic."""
    n = len(rec.channels)
    desc = f"mode: {rec.mode}; stimulus: {rec.stimulus}"
    if "added_mass" in rec.metadata:
        desc += f"; added_mass: {float(rec.metadata['added_mass'])!r} kg"
    head = [f"{MAGIC}\t", "Writer_Version\t2", "Reader_Version\t2", "Separator\tTab",
            "Decimal_Separator\t.", "Multi_Headings\tNo",
            f"X_Columns\t{'One' if x_column else 'No'}", "Time_Pref\tRelative",
            "Operator\thid", f"Description\t{desc}", f"{END}\t", "\t"]
    tab = "\t"
    head += [f"Channels\t{n}", "Samples\t" + tab.join([str(rec.n_samples)] * n),
             "Y_Unit_Label\t" + tab.join(c.unit for c in rec.channels),
             "X_Dimension\t" + tab.join(["Time"] * n), "X0\t" + tab.join([repr(rec.t0)] * n),
             "Delta_X\t" + tab.join([repr(1.0 / rec.fs)] * n), f"{END}\t"]
    names = [c.role if c.name == c.role else f"{c.role}:{c.name}" for c in rec.channels]
    head.append(tab.join((["X_Value"] if x_column else []) + names + ["Comment"]))
    cols = [c.data for c in rec.channels]
    if x_column:
        cols = [rec.time] + cols
    body = [tab.join(repr(float(v)) for v in row) for row in zip(*cols, strict=True)]
    return write_text_atomic(path, "\n".join(head + body) + "\n", force)
