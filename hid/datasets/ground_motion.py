"""Ground-motion accelerograms: the bundled El Centro 1940 N-S record, PEER .AT2, CSV.

Every reader returns a :class:`GroundMotion` with the acceleration in m/s^2 and the
unit the file used. Accelerograms must be uniformly sampled: a missing, non-positive or
non-uniform time step is a :class:`~hid.errors.DataFormatError` naming the file and the
line, never a silent resampling.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hid.errors import DataFormatError, Fix
from hid.units import QUANTITIES

#: standard gravity used to convert records given in g (m/s^2)
G = 9.80665
#: relative time-step jitter accepted in a two-column file (printing rounds the times)
DT_RTOL = 1e-6
#: plausible steps of a recorded accelerogram, s (records are sampled at 50 Hz to 10 kHz)
MIN_DT, MAX_DT = 1e-5, 1.0
EXAMPLES = Path(__file__).resolve().parent / "examples"
EL_CENTRO_CSV = EXAMPLES / "elcentro_1940_ns.csv"
EL_CENTRO_NOTE = EXAMPLES / "elcentro_1940_ns.md"


@dataclass
class GroundMotion:
    """A uniformly sampled ground acceleration record (SI)."""

    dt: float
    accel: np.ndarray  # m/s^2
    name: str = ""
    source: str = ""
    original_unit: str = "m/s^2"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.accel = np.asarray(self.accel, dtype=float)
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise DataFormatError(f"{self.source or self.name}: time step {self.dt} must be > 0")
        if self.accel.ndim != 1 or len(self.accel) < 2:
            raise DataFormatError(f"{self.source or self.name}: needs at least two samples")
        if not np.all(np.isfinite(self.accel)):
            k = int(np.flatnonzero(~np.isfinite(self.accel))[0])
            raise DataFormatError(f"{self.source or self.name}: sample {k} is not finite")

    @property
    def n(self) -> int:
        return len(self.accel)

    @property
    def duration(self) -> float:
        return (self.n - 1) * self.dt

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.n) * self.dt

    @property
    def pga(self) -> float:
        """Peak ground acceleration |a|max (m/s^2)."""
        return float(np.max(np.abs(self.accel)))

    def summary(self) -> dict[str, Any]:
        return {"name": self.name, "source": self.source, "dt": self.dt, "npts": self.n,
                "duration_s": self.duration, "pga_m_s2": self.pga, "pga_g": self.pga / G,
                "original_unit": self.original_unit}


def _accel_factor(unit: str, where: str) -> float:
    u = unit.strip()
    if u.lower() == "g":
        return G
    table = QUANTITIES["acceleration"][1]
    if u in table:
        return table[u]
    if u in ("cm/s^2", "cm/s2", "cm/s²", "gal", "Gal"):
        return 1e-2
    raise DataFormatError(f"{where}: acceleration unit '{unit}' is not recognised; use g, "
                          "m/s^2, cm/s^2 or mm/s^2")


def el_centro() -> GroundMotion:
    """El Centro 1940 N-S (Chopra's version, dt 0.02 s) in m/s^2 with g = 9.80665."""
    gm = read_accel_csv(EL_CENTRO_CSV, unit="g")
    gm.name = "El Centro 1940 N-S (S00E), Chopra Appendix 6"
    gm.metadata["provenance"] = str(EL_CENTRO_NOTE)
    gm.metadata["g"] = G
    return gm


_AT2_HEAD = re.compile(r"NPTS\s*=?\s*(?P<n>\d+)\s*,?\s*DT\s*=?\s*(?P<dt>[-+.\dEe]+)",
                       re.IGNORECASE)
#: the older NGA layout: "5372   0.0100   NPTS, DT"
_AT2_OLD = re.compile(r"^\s*(?P<n>\d+)\s+(?P<dt>[-+.\dEe]+)\s+NPTS", re.IGNORECASE)


def read_at2(path: str | os.PathLike) -> GroundMotion:
    """Read a PEER NGA ``.AT2`` file (4 header lines, values in g)."""
    p = Path(path)
    lines = _read_lines(p)
    if len(lines) < 5:
        raise DataFormatError(f"{p}: a PEER .AT2 file has 4 header lines and data; this one "
                              f"has {len(lines)} lines")
    m = _AT2_HEAD.search(lines[3]) or _AT2_OLD.search(lines[3])
    if m is None:
        raise DataFormatError(f"{p}: line 4 must give 'NPTS= n, DT= dt' (found "
                              f"{lines[3].strip()[:60]!r})")
    try:
        n, dt = int(m.group("n")), float(m.group("dt"))
    except ValueError:
        raise DataFormatError(f"{p}: line 4: DT = '{m.group('dt')}' is not a number; fix the "
                              "header") from None
    if not dt > 0:
        raise DataFormatError(f"{p}: line 4: DT = {dt} must be > 0")
    if not MIN_DT <= dt <= MAX_DT:
        raise DataFormatError(f"{p}: line 4: DT = {dt:g} s is not a plausible record step "
                              f"({MIN_DT:g} to {MAX_DT:g} s); check the header")
    unit = "g" if re.search(r"\bG\b", lines[2].upper()) else _at2_unit(lines[2], p)
    values: list[float] = []
    for i, line in enumerate(lines[4:], start=5):
        for tok in line.split():
            try:
                values.append(float(tok))
            except ValueError:
                raise DataFormatError(f"{p}: line {i}: '{tok}' is not a number") from None
    if len(values) != n:
        raise DataFormatError(f"{p}: header says NPTS = {n} but the file holds {len(values)} "
                              "values; the file is truncated or its header is wrong")
    acc = np.array(values) * _accel_factor(unit, str(p))
    return GroundMotion(dt, acc, lines[1].strip() or p.stem, str(p), unit,
                        {"header": [s.rstrip() for s in lines[:4]]})


def _at2_unit(line: str, p: Path) -> str:
    low = line.lower().replace("sec", "s")
    for pattern, unit in (("cm/s/s", "cm/s^2"), ("cm/s^2", "cm/s^2"), ("cm/s2", "cm/s^2"),
                          ("m/s/s", "m/s^2"), ("m/s^2", "m/s^2"), ("m/s2", "m/s^2"),
                          ("gal", "gal")):
        if pattern in low:
            return unit
    raise DataFormatError(f"{p}: line 3 does not state the units (expected 'UNITS OF G')")


def _read_lines(p: Path) -> list[str]:
    """The lines of a record file through hid's one text decoder (UTF-16 and CR-only line
    ends read; a FIFO, device or folder refused before it is opened)."""
    from hid.io.text import read_text

    if not p.exists():
        raise DataFormatError(f"{p}: no such file")
    text = read_text(p, "ground-motion record")
    if not text.strip():
        raise DataFormatError(f"{p}: empty file")
    return text.splitlines()


_UNIT_IN_HEADER = re.compile(r"\[(?P<u>[^\]]+)\]|\((?P<p>[^)]+)\)|_(?P<s>g|m_s2|m_s\^2)$")


def read_accel_csv(path: str | os.PathLike, unit: str | None = None, fs: float | None = None,
                   column: int | str | None = None) -> GroundMotion:
    """Read an accelerogram: time (s) and acceleration columns, optional header row.

    Parameters
    ----------
    path : str or os.PathLike
        The record (CSV, semicolon, tab or blank separated).
    unit : str, optional
        The acceleration unit (``g``, ``m/s^2``, ``cm/s^2``, ``gal``); default: from the
        header (``accel [g]``, ``acc (g)``, ``accel_g``, ``accel_m_per_s2``); with neither
        it is an error.
    fs : float, optional
        The sample rate in Hz of a record without time column (every column is then an
        acceleration; the first, or ``column``, is read).
    column : int or str, optional
        The acceleration column: its header name or its position counted from 1
        (default: the second column, or the first without time column).

    Returns
    -------
    GroundMotion
        The record in m/s^2, uniformly sampled.
    """
    p = Path(path)
    lines = _read_lines(p)
    first, cols = 0, []
    if not _numeric(lines[0]):
        first = 1
        cols = [c.strip().strip('"') for c in re.split(r"[,;\t]", lines[0])]
    j = _accel_column(cols, column, fs, p)
    rows, line_no = _rows(lines, first, p, max(j + 1, 1 if fs is not None else 2))
    unit = unit or (_header_unit(cols[j]) if j < len(cols) else None)
    if unit is None:
        raise DataFormatError(f"{p}: the acceleration unit is not stated; name the column "
                              "'accel [g]' (or [m/s^2]), or give the unit: ",
                              Fix("PATH, unit", "'g'", "g", "",
                                  "hid.simulation.excitation.ground_motion",
                                  flag="--set excitation.ground_motion_unit="))
    a = rows[:, j]
    if fs is not None:
        if not (isinstance(fs, int | float) and 0 < fs < np.inf):
            raise DataFormatError(f"{p}: fs = {fs!r} must be a sample rate in Hz > 0")
        dt = 1.0 / float(fs)
    else:
        dt = _uniform_step(rows[:, 0], p, line_no)
    bad = ~np.isfinite(a)
    if bad.any():
        raise DataFormatError(f"{p}: line {line_no[int(np.argmax(bad))]}: the acceleration is "
                              "not finite; fix or remove that sample")
    return GroundMotion(dt, a * _accel_factor(unit, str(p)), p.stem, str(p), unit)


def _accel_column(cols: list[str], column: int | str | None, fs: float | None,
                  p: Path) -> int:
    """The 0-based index of the acceleration column."""
    if column is None:
        return 0 if fs is not None else 1
    if isinstance(column, str) and not column.strip().isdigit():
        if column not in cols:
            raise DataFormatError(f"{p}: no column '{column}' (the header has: "
                                  f"{', '.join(repr(c) for c in cols) or 'no names'})")
        return cols.index(column)
    j = int(column) - 1
    if j < 0 or (fs is None and j == 0):
        time = ", the first is time" if fs is None else ""
        raise DataFormatError(f"{p}: column {column} is not an acceleration column (counted "
                              f"from 1{time})")
    return j


def _fields(line: str) -> list[str]:
    """Split on ';', tabs or blanks; a lone comma in such a field is a decimal comma
    ('0,02;0,0063'); else commas separate the fields ('0.02,0.0063')."""
    parts = [x for x in re.split(r"[;\t ]+", line.strip()) if x]
    if len(parts) >= 2:
        return [x.replace(",", ".") if x.count(",") == 1 and "." not in x else x
                for x in parts]
    return [x for x in re.split(r"[,;\t ]+", line.strip()) if x]


def _numeric(line: str) -> bool:
    try:
        [float(x) for x in _fields(line)]
        return True
    except ValueError:
        return False


def _header_unit(col: str) -> str | None:
    m = _UNIT_IN_HEADER.search(col.strip())
    if m is not None:
        u = m.group("u") or m.group("p") or m.group("s")
        return {"m_s2": "m/s^2", "m_s^2": "m/s^2"}.get(u, u)
    from hid.io.headers import split_unit  # accel_m_per_s2, acc_cm_per_s2

    return split_unit(col)[1]


def _rows(lines: list[str], first: int, p: Path, need: int = 2
          ) -> tuple[np.ndarray, list[int]]:
    out, numbers = [], []
    for i, line in enumerate(lines[first:], start=first + 1):
        if not line.strip():
            continue
        toks = _fields(line)
        if len(toks) < need:
            raise DataFormatError(f"{p}: line {i}: expected time and acceleration, found "
                                  f"{len(toks)} value(s) of {need}; a time step is missing "
                                  "(a record without time column needs its sample rate fs)")
        try:
            out.append([float(t) for t in toks[:need]])
            numbers.append(i)
        except ValueError:
            raise DataFormatError(f"{p}: line {i}: '{line.strip()[:40]}' is not numeric") \
                from None
    if len(out) < 2:
        raise DataFormatError(f"{p}: needs at least two samples")
    return np.array(out), numbers


def _uniform_step(t: np.ndarray, p: Path, line_no: list[int]) -> float:
    steps = np.diff(t)
    if not np.all(np.isfinite(t)):
        raise DataFormatError(f"{p}: a time value is not finite")
    dt = float(np.median(steps))
    if not dt > 0:
        raise DataFormatError(f"{p}: time does not increase (median step {dt})")
    bad = np.flatnonzero(np.abs(steps - dt) > DT_RTOL * dt + 1e-9)
    if len(bad):
        k = int(bad[0])
        line = line_no[k + 1]
        what = "missing time step" if steps[k] > 1.5 * dt else "non-uniform time step"
        raise DataFormatError(
            f"{p}: line {line}: {what}: t = {t[k]!r} -> {t[k + 1]!r} (dt {dt!r}); "
            f"{len(bad)} step(s) deviate, max jitter {float(np.max(np.abs(steps - dt)))!r} s; "
            "resample the record uniformly first")
    return float((t[-1] - t[0]) / (len(t) - 1))
