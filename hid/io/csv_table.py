"""The CSV layer shared by every CSV reader and writer (time series and FRF tables).

The metadata lines (``# key: value``), the header row, delimiter and decimal-mark sniffing
and the numeric table, as used by :mod:`hid.io.csv_io` (time series) and
:mod:`hid.io.frf_io` (FRF tables). Both import from here, so neither imports the other
for its helpers (the FRF reader used to take them from ``csv_io`` while ``csv_io``
imported the FRF reader to dispatch).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hid.data.recording import plain
from hid.errors import DataFormatError
from hid.io.inputfile import regular_file
from hid.io.text import decode

RESERVED = ("mode", "stimulus", "added_mass", "fs", "name", "problems")


@dataclass
class CsvHead:
    """What precedes the data rows: metadata lines, the header row, the dialect; and the
    data rows' text (blank lines dropped, their file line numbers kept)."""

    path: Path
    meta: dict[str, Any] = field(default_factory=dict)
    comments: list[str] = field(default_factory=list)
    header: list[str] = field(default_factory=list)
    header_line: int = 0  # 1-based line number of the header row
    delimiter: str = ","
    decimal: str = "."
    first_data: str = ""
    n_fields: int = 0  # fields in the header row, trailing empty ones included
    encoding: str = "utf-8"  # as read: utf-8, utf-16-le..., 'latin-1' once not UTF-8
    body: str = ""  # the data rows under the header, one per line, blank lines dropped
    row_lines: list[int] = field(default_factory=list)  # file line of each body row

    def line_of(self, row: int) -> str:
        """The file line of data row ``row`` (0-based), as text for messages."""
        if 0 <= row < len(self.row_lines):
            return f"line {self.row_lines[row]}"
        return f"line {self.header_line + 1 + row}"


def scan_head(path: str | os.PathLike, comment: str = "#") -> CsvHead:
    """Read metadata lines and the header row; sniff delimiter and decimal mark.

    The file is decoded by :func:`hid.io.text.decode` (UTF-8, UTF-16/32, Latin-1; LF, CRLF
    or CR line ends); blank lines are skipped wherever they are.
    """
    p = regular_file(path, "CSV file")
    text, encoding = decode(p.read_bytes(), p, "CSV file")
    head = CsvHead(p, encoding=encoding)
    lines = text.split("\n")
    for n, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith(comment):
            _meta_line(head, line[len(comment):], n)
            continue
        head.header_line = n
        head.delimiter = sniff_delimiter(line)
        head.header = [c.strip().strip('"') for c in line.split(head.delimiter)]
        break
    if not head.header:
        raise DataFormatError(f"{p}: empty file (no header row, no data); export the "
                              "recording again")
    rows = [(n, ln) for n, ln in enumerate(lines[head.header_line:], head.header_line + 1)
            if ln.strip(" \t" + head.delimiter)]
    head.row_lines = [n for n, _ in rows]
    head.body = "\n".join(ln for _, ln in rows)
    first_data_line, head.first_data = (rows[0][0], rows[0][1].strip()) if rows else (0, "")
    head.decimal = _decimal_mark(head)
    data_delim = sniff_delimiter(head.first_data)
    if (head.first_data and head.delimiter not in head.first_data and len(head.header) > 1
            and data_delim != head.delimiter and data_delim in head.first_data):
        raise DataFormatError(f"{p}: line {first_data_line} separates its values with "
                              f"'{data_delim}' but the header (line {head.header_line}) with "
                              f"'{head.delimiter}'; use one delimiter throughout")
    head.n_fields = len(head.header)
    while head.header and head.header[-1] == "":
        head.header.pop()  # a trailing delimiter on every line
    return head


#: a number written with a decimal comma, quoted or not: '0,5', '"-1,25e-3"'
_COMMA_NUMBER = re.compile(r'^"?[-+]?\d*,\d+(?:[eE][-+]?\d+)?"?$')


def _decimal_mark(head: CsvHead) -> str:
    """',' when the first data row writes its numbers with decimal commas: with a ';' or
    tab delimiter any comma is one; with ',' only quoted fields ('"0,5","1,2"') can be."""
    row = head.first_data
    if head.delimiter in (";", "\t"):
        return "," if "," in row else "."
    if '"' in row:
        import csv

        fields = next(csv.reader([row], delimiter=",", quotechar='"'), [])
        quoted = [f.strip() for f in fields if f.strip()]
        if quoted and all(_COMMA_NUMBER.match(f) or _plain_number(f) for f in quoted) and \
                any("," in f for f in quoted):
            return ","
    return "."


def _plain_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _meta_line(head: CsvHead, text: str, n: int) -> None:
    key, sep, value = text.partition(":")
    key = key.strip()
    if key.lower().replace(" ", "_") in RESERVED:
        key = key.lower().replace(" ", "_")  # '# Added mass: 8 g' is added_mass too
    elif not sep or not key or " " in key:
        head.comments.append(text.strip())
        return
    head.meta[key] = parse_meta_value(value.strip())


def sniff_delimiter(line: str) -> str:
    """The most frequent of tab, semicolon and comma in a header line (comma if none)."""
    counts = {d: line.count(d) for d in ("\t", ";", ",")}
    best = max(counts, key=lambda d: counts[d])
    return best if counts[best] else ","


def parse_meta_value(text: str) -> Any:
    """JSON if it parses (numbers, lists, quoted strings), else the text itself."""
    try:
        return json.loads(text)
    except ValueError:
        return text


def format_meta_value(value: Any) -> str:
    """Inverse of :func:`parse_meta_value` (text that would parse as JSON is quoted)."""
    if isinstance(value, str):
        if "\n" in value or value != value.strip() or _parses(value):
            return json.dumps(value)
        return value
    if isinstance(value, float):
        return repr(value)
    return json.dumps(plain(value))


def _parses(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return False
    return True


def read_table(head: CsvHead) -> np.ndarray:
    """The numeric block under the header, shape (rows, columns); errors name the line."""
    import io

    import pandas as pd

    ncol = len(head.header)
    if not head.body:
        return np.empty((0, ncol))
    try:
        df = pd.read_csv(io.StringIO(head.body), sep=head.delimiter, header=None, dtype=float,
                         skip_blank_lines=False, decimal=head.decimal, engine="c")
    except pd.errors.EmptyDataError:
        df = pd.DataFrame(np.empty((0, ncol)))
    except pd.errors.ParserError as exc:
        m = re.search(r"Expected (\d+) fields in line (\d+), saw (\d+)", str(exc))
        if m:
            raise DataFormatError(
                f"{head.path}: {head.line_of(int(m.group(2)) - 1)} has {m.group(3)} fields "
                f"but the header has {ncol}; fix that row") from None
        raise DataFormatError(f"{head.path}: cannot parse the table "
                              f"({' '.join(str(exc).split())[:200]})") from None
    except ValueError:
        _raise_non_numeric(head, ncol)
        raise  # pragma: no cover - _raise_non_numeric always raises
    if df.shape[1] > max(head.n_fields, ncol):
        raise DataFormatError(f"{head.path}: {head.line_of(0)} has {df.shape[1]} "
                              f"fields but the header has {ncol}; fix that row")
    return df.to_numpy(dtype=float)[:, :ncol]


def _raise_non_numeric(head: CsvHead, ncol: int) -> None:
    import io

    import pandas as pd

    df = pd.read_csv(io.StringIO(head.body), sep=head.delimiter, header=None, dtype=str,
                     skip_blank_lines=False, keep_default_na=False)
    if df.shape[1] < ncol:
        raise DataFormatError(f"{head.path}: the rows have {df.shape[1]} field(s) but the header "
                              f"(line {head.header_line}) has {ncol}; fix the rows or the header")
    best: tuple[int, int, str] | None = None
    for j in range(ncol):
        col = df.iloc[:, j].str.strip()
        text = col.str.replace(",", ".") if head.decimal == "," else col
        num = pd.to_numeric(text, errors="coerce")
        bad = num.isna() & ~col.str.lower().isin(["", "nan", "inf", "-inf", "+inf"])
        if bad.any():
            i = int(np.argmax(bad.to_numpy()))
            if best is None or i < best[0]:
                best = (i, j, str(col.iloc[i]))
    if best is None:
        raise DataFormatError(f"{head.path}: the table is not numeric; check the delimiter")
    i, j, cell = best
    raise DataFormatError(
        f"{head.path}: {head.line_of(i)}, column '{head.header[j]}': '{cell}' is not a number; "
        "fix the cell or remove the row")


def metadata_lines(meta: dict[str, Any], comment_lines: bool = False) -> list[str]:
    """``# key: value`` lines for free metadata (read back by :func:`scan_head`).

    ``added_mass`` is written in kg with its unit; with ``comment_lines`` a ``comments``
    list becomes plain comment lines (as :func:`read_timeseries_csv` collects them).
    """
    meta = dict(meta)
    lines = []
    if "added_mass" in meta:
        lines.append(f"# added_mass: {float(meta.pop('added_mass'))!r} kg")
    for key, value in meta.items():
        if comment_lines and key == "comments" and isinstance(value, list):
            lines.extend(f"# {c}" for c in value)
        else:
            lines.append(f"# {key}: {format_meta_value(value)}")
    return lines
