"""Impedance curves as loudspeaker measurement tools export them as text.

REW, ARTA/LIMP, DATS and Klippel's dB-Lab all write a few lines of preamble (comment
lines starting with ``*``, ``#`` or ``;``, a title, ``key: value`` settings), often a
column-name line, then one row per frequency: frequency [Hz], |Z| [ohm] and phase [deg]
(or real and imaginary parts), separated by blanks, tabs, commas or semicolons, the
numbers with a decimal point or comma. For example REW's *Export measurement as text*::

    * Measurement data measured by REW V5.20.13
    * Source: impedance jig
    * Freq(Hz) Impedance(ohms) Phase(degrees)
    20.000000 6.54321 12.3456

The columns are found by their names (:mod:`hid.io.headers`: ``Freq(Hz)``, ``Frequency
[Hz]``, ``Impedance(ohms)``, ``|Z| [Ohm]``, ``Z measured [Ohm]``, ``Phase [deg]``, ``Re``,
``Im``...), a fitted model curve (``Z fitted``) is skipped, and without a column-name line
the order is frequency, |Z|, phase as in a ZMA file. The curve becomes the FRF voltage over
current in voltage mode (path ``ui_v``); the tool is kept as the ``format`` metadata.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from hid.data import validate as V
from hid.data.recording import FRF
from hid.errors import DataFormatError, Fix
from hid.io.headers import frf_column, mapped, split_unit
from hid.io.text import read_text

#: tool -> the words in its preamble that name it
SIGNATURES = {"rew": ("room eq wizard", "by rew", "rew v"), "arta": ("arta",),
              "limp": ("limp",), "dats": ("dats", "dayton audio"), "klippel": ("klippel",)}
_COMMENT = ("*", "#", ";", "//", "'")
_NUMBER = re.compile(r"^[-+]?(?:\d+[.,]?\d*|[.,]\d+)(?:[eE][-+]?\d+)?$")


def sniff_tool(path: str | os.PathLike, lines: int = 30) -> str | None:
    """The tool that wrote an impedance text file, from the words of its preamble."""
    head = "\n".join(_head(path).split("\n")[:lines]).lower()
    for tool, words in SIGNATURES.items():
        if any(re.search(r"(?<![a-z])" + re.escape(w) + r"(?![a-z])", head) for w in words):
            return tool
    return None


def looks_like_impedance_text(path: str | os.PathLike) -> bool:
    """True if a text file has a column-name line with a frequency column, its names
    separated by blanks, above numeric rows (an FRD-style export without a tool's name); a
    table separated by commas, semicolons or tabs, or one stating its FRF roles
    (``# input:``), is a CSV table."""
    for line in _head(path).split("\n")[:60]:
        body = _uncomment(line)
        if re.match(r"^\s*#\s*(?:input|output)\s*:", line, re.IGNORECASE):
            return False
        if not body:
            continue
        if any(sep in body for sep in (",", ";", "\t")) and _numbers(body) is None:
            return False
        if _numbers(body) is not None:
            return False
        names = _fields(body)
        if len(names) >= 2 and ":" not in body and \
                frf_column(split_unit(names[0])[0]) == "frequency":
            return True
    return False


def _text(path: str | os.PathLike) -> str:
    import warnings

    from hid.errors import HidNote

    with warnings.catch_warnings():   # the reader notes a Latin-1 file, once
        warnings.simplefilter("ignore", HidNote)
        return read_text(path, "impedance text file")


def _head(path: str | os.PathLike, size: int = 16384) -> str:
    """The decoded first ``size`` bytes of a file (enough to sniff it)."""
    import warnings

    from hid.errors import HidNote
    from hid.io.text import decode

    with open(path, "rb") as f:
        raw = f.read(size)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HidNote)
        try:
            return decode(raw, path)[0]
        except DataFormatError:   # not text: not this format (its own reader says why)
            return ""


def _uncomment(line: str) -> str:
    body = line.strip()
    for mark in _COMMENT:
        if body.startswith(mark):
            return body[len(mark):].strip()
    return body


def _fields(line: str) -> list[str]:
    """Fields of a column-name line: split at tabs, ';' or ',' if any, else at blanks with
    a bracketed unit kept with its name (``Frequency [Hz]``)."""
    for sep in ("\t", ";", ","):
        if sep in line:
            return [f.strip().strip('"') for f in line.split(sep) if f.strip().strip('"')]
    out: list[str] = []
    for tok in line.split():
        if out and (tok.startswith(("[", "(")) or out[-1].count("[") > out[-1].count("]")
                    or out[-1].count("(") > out[-1].count(")")):
            out[-1] += " " + tok
        else:
            out.append(tok)
    return out


def _numbers(line: str) -> list[float] | None:
    parts = [p.strip().strip('"') for p in re.split(r"[\s;\t]+", line) if p.strip()]
    if len(parts) == 1 and "," in parts[0]:
        parts = [p for p in parts[0].split(",") if p]
    if len(parts) < 2 or not all(_NUMBER.match(p) or p.lower() in ("nan", "inf", "-inf")
                                 for p in parts):
        return None
    return [float(p.replace(",", ".")) for p in parts]


def _columns(names: list[str], mapping: dict[str, Any] | None, p: Path, n: int
             ) -> dict[str, tuple[int, str | None]]:
    cols: dict[str, tuple[int, str | None]] = {}
    for j, text in enumerate(names):
        name, unit = split_unit(text)
        given = mapped(text, mapping)
        if given is not None:
            col, unit = given[0], given[1] or unit
        elif re.search(r"fit|model|sim", name, re.IGNORECASE):
            continue                          # a fitted curve beside the measured one
        else:
            base = re.sub(r"\b(?:measured|meas)\b", "", name, flags=re.IGNORECASE).strip()
            col = frf_column(base or name)
            if col is None and (unit or "").lower() in ("ohm", "ohms", "Ω"):
                col = "magnitude"
        if col and col != "skip" and col not in cols:
            cols[col] = (j, unit)
    if "frequency" not in cols or not ({"magnitude", "phase"} <= set(cols)
                                       or {"real", "imag"} <= set(cols)):
        found = ", ".join(f"'{names[j]}' ({c})" for c, (j, _) in cols.items()) or "none"
        missing = [c for c in ("frequency", "magnitude", "phase") if c not in cols]
        first = names[0] if names else "COLUMN"
        raise DataFormatError(
            f"{p}: line {n}: an impedance curve needs frequency, |Z| and phase (or real and "
            f"imaginary parts); found {found} in {names}, missing {', '.join(missing)}; "
            "export them all, or name the columns with ",
            Fix("mapping", repr([f"{first}=frequency"]), f"'{first}=frequency'", ""))
    return cols


def read_impedance_text(path: str | os.PathLike, tool: str | None = None,
                        mapping: Any = None) -> FRF:
    """Read an impedance text export into the FRF voltage/current (path ``ui_v``).

    Parameters
    ----------
    path : str or os.PathLike
        The export (``.txt``, ``.csv``, ``.dat``).
    tool : str, optional
        ``rew``, ``arta``, ``limp``, ``dats`` or ``klippel``, kept as the ``format``
        metadata; None sniffs it from the preamble (``text`` if no tool is named).
    mapping : optional
        Column names -> ``frequency``, ``magnitude``, ``phase``, ``real``, ``imag``
        (:mod:`hid.io.columnmap`), for a column-name line hid does not read.

    Returns
    -------
    FRF
        Impedance in ohm (V/A) at the exported frequencies, in voltage mode.
    """
    from hid.io.columnmap import as_mapping

    p = Path(path)
    mapping = as_mapping(mapping)
    tool = tool or sniff_tool(p) or "text"
    names: list[str] = []
    names_line = 0
    meta: dict[str, Any] = {"format": tool}
    rows: list[list[float]] = []
    lines_no: list[int] = []
    for n, raw in enumerate(_text(p).split("\n"), start=1):
        body = _uncomment(raw)
        if not body:
            continue
        values = _numbers(body)
        if values is not None:
            rows.append(values)
            lines_no.append(n)
            continue
        if rows:
            raise DataFormatError(f"{p}: line {n}: '{body[:40]}' is not a row of numbers "
                                  "below the data; remove it")
        fields = _fields(body)
        if len(fields) >= 2 and (any(mapped(f, mapping) for f in fields) or (
                ":" not in body and frf_column(split_unit(fields[0])[0]) == "frequency")):
            names, names_line = fields, n
        elif ":" in body:
            key, _, value = body.partition(":")
            if key.strip() and len(key) < 40:
                meta.setdefault(key.strip(), value.strip())
    if not rows:
        raise DataFormatError(f"{p}: no rows of numbers; export the impedance curve "
                              "(frequency, |Z|, phase) as text again")
    return _frf(p, rows, lines_no, names, names_line, mapping, meta)


def _frf(p: Path, rows: list[list[float]], lines_no: list[int], names: list[str],
         names_line: int, mapping, meta: dict[str, Any]) -> FRF:
    width = min(len(r) for r in rows)
    names = names or ["frequency [Hz]", "|Z| [ohm]", "phase [deg]"][:max(width, 2)]
    cols = _columns(names, mapping, p, names_line or lines_no[0])
    need = max(j for j, _ in cols.values()) + 1
    short = next((i for i, r in enumerate(rows) if len(r) < need), None)
    if short is not None:
        raise DataFormatError(f"{p}: line {lines_no[short]} has {len(rows[short])} values; the "
                              f"columns {names} need {need}")
    table = np.array([r[:need] for r in rows])
    line_of = lambda i: f"line {lines_no[i]}"  # noqa: E731
    for j, _ in cols.values():
        V.check_finite(table[:, j], f"{p}: column '{names[j]}'", line_of)
    f = table[:, cols["frequency"][0]] * _freq_factor(cols["frequency"][1], p)
    from hid.io.frf_io import _check_positive_freq, _phase_factor

    _check_positive_freq(f, str(p), line_of)
    bad = np.diff(f) <= 0
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise DataFormatError(f"{p}: frequency at {line_of(i)} does not increase; sort the lines")
    z = _impedance(table, cols, p, _phase_factor)
    return FRF(f, z, "current", "voltage", "voltage", name=p.stem, metadata=meta,
               source=str(p))


def _freq_factor(unit: str | None, p: Path) -> float:
    from hid.units import quantity_factor

    return quantity_factor(unit or "Hz", "frequency", f"{p}: frequency")


def _impedance(table: np.ndarray, cols, p: Path, phase_factor) -> np.ndarray:
    from hid.io.frf_io import OHM

    def ohm(unit: str | None, what: str) -> float:
        u = (unit or "ohm").strip()
        for name, factor in OHM.items():
            if u.lower() == name.lower():
                return factor
        raise DataFormatError(f"{p}: column '{what}' unit '{unit}' is not an impedance unit; "
                              "use ohm")

    if "real" in cols and "imag" in cols:
        (jr, ur), (ji, ui) = cols["real"], cols["imag"]
        return table[:, jr] * ohm(ur, "real") + 1j * table[:, ji] * ohm(ui, "imag")
    (jm, um), (jp, up) = cols["magnitude"], cols["phase"]
    mag = table[:, jm]
    if (um or "").strip().lower().startswith("db"):
        mag = 10.0 ** (mag / 20.0)             # dB re 1 ohm
    else:
        mag = mag * ohm(um, "magnitude")
    return mag * np.exp(1j * table[:, jp] * phase_factor(up, str(p)))
