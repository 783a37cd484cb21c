"""Measured FRFs from CSV tables and ZMA electrical-impedance files, and their writers.

CSV FRF table::

    # input: stimulus
    # output: displacement
    # mode: current
    # added_mass: 8.017 g
    frequency [Hz],real [m/V],imag [m/V],coherence
    0.5,1.2e-3,-3.4e-5,0.99

Either ``real``/``imag`` or ``magnitude`` with ``phase [deg]`` / ``phase [rad]``. The
magnitude is linear, or ``magnitude [dB]`` (20 log10 of the SI ratio). A response unit
``<output unit>/<input unit>`` (``in/V``, ``mm/A``; ``dB in/V`` for a dB magnitude) is
converted to SI (``m/s/A``, ``(m/s)/V``, ``ohm`` for V/A too); no unit means SI.
``coherence`` and ``variance`` columns are optional.

ZMA (loudspeaker-tool impedance export): header lines starting with ``*``, then rows of
frequency [Hz], |Z| [ohm], phase [deg]. It becomes an FRF of output ``voltage`` over
input ``current`` in voltage mode: path ``ui_v``.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from hid.data import validate as V
from hid.data.recording import FRF, ROLES
from hid.errors import DataFormatError, Fix, HidNote, UnitError
from hid.io.csv_table import (
    CsvHead,
    format_meta_value,
    metadata_lines,
    parse_meta_value,
    read_table,
    scan_head,
)
from hid.io.fileio import write_text_atomic
from hid.io.headers import frf_column, mapped, split_unit
from hid.io.text import read_text
from hid.units import quantity_factor, unit_factor

FRF_ROLES = ROLES + ("voltage",)
_KNOWN = ("frequency", "real", "imag", "magnitude", "phase", "coherence", "variance")


def is_frf_header(header: list[str], mapping: dict[str, Any] | None = None) -> bool:
    """True if a CSV header row has a frequency column (an FRF table): ``frequency [Hz]``,
    ``freq_hz``, ``f [Hz]``, ``Freq(Hz)``..., or one the mapping calls ``frequency``."""
    from hid.units import QUANTITIES

    hz = {u.lower() for u in QUANTITIES["frequency"][1]}
    return any(name == "frequency" and (unit is None or unit.strip().lower() in hz)
               for name, unit in (_column_name(h, mapping) for h in header))


def _column_name(text: str, mapping: dict[str, Any] | None) -> tuple[str, str | None]:
    """The FRF column a header cell is (or its own name, lower case) and its unit."""
    name, unit = split_unit(text)
    given = mapped(text, mapping)
    if given is not None:
        return given[0], given[1] or unit
    col = frf_column(name)
    return (col or name.strip().lower()), unit


def read_frf_csv(path: str | os.PathLike, head: CsvHead | None = None,
                 mapping: Any = None) -> FRF:
    """Read a CSV FRF table into an :class:`FRF` (SI response); ``mapping`` may name the
    columns and the ``input``/``output`` roles (:mod:`hid.io.columnmap`)."""
    from hid.io.columnmap import as_mapping

    head = head or scan_head(path)
    mapping = as_mapping(mapping) or {}
    where = str(head.path)
    cols = _columns(head, mapping)
    table = read_table(head)
    V.check_not_empty(len(table), where, "frequency lines")
    meta = dict(head.meta)
    meta.update({k: mapping[k] for k in ("input", "output", "mode", "name") if k in mapping})
    if _is_impedance(cols) and "input" not in meta and "output" not in meta:
        meta.update(input="current", output="voltage")   # a table in ohm is V/A
    inp, out = _role(meta, "input", head), _role(meta, "output", head)
    stated = "mode" in head.meta or "mode" in mapping
    mode = V.normalize_mode(meta.pop("mode"), where) if "mode" in meta else "voltage"
    problems = [] if stated else ["amplifier mode not stated (add '# mode: ...'); "
                                  "assumed voltage"]
    freq = _frequency(table, cols, head)
    resp = _response(table, cols, head, out, inp)
    extra = {}
    for name in ("coherence", "variance"):
        if name in cols:
            extra[name] = table[:, cols[name][0]]
            V.check_finite(extra[name], f"{where}: column '{name}'", head.line_of)
    if "coherence" in extra:
        _check_coherence(extra["coherence"], head)
    if "variance" in extra and (extra["variance"] < 0).any():
        i = int(np.argmax(extra["variance"] < 0))
        raise DataFormatError(f"{where}: variance {float(extra['variance'][i]):g} at "
                              f"{head.line_of(i)} is negative; a variance is >= 0 (check the "
                              "column)")
    if "added_mass" in meta:
        meta["added_mass"] = V.parse_added_mass(meta["added_mass"], where)
    meta.pop("problems", None)
    if problems:
        meta["problems"] = problems
    name = str(meta.pop("name", head.path.stem))
    return FRF(freq, resp, inp, out, mode, extra.get("coherence"), extra.get("variance"),
               name, meta, where)


def _is_impedance(cols: dict[str, tuple[int, str | None]]) -> bool:
    units = [(u or "").strip().lower() for _, u in cols.values()]
    return any(u in ("ohm", "ohms", "Ω", "mohm", "kohm") for u in units)


def _columns(head: CsvHead, mapping: dict[str, Any] | None = None
             ) -> dict[str, tuple[int, str | None]]:
    cols: dict[str, tuple[int, str | None]] = {}
    for j, text in enumerate(head.header):
        name, unit = _column_name(text, mapping)
        if name == "skip":
            continue
        if name not in _KNOWN:
            raise UnitError(f"{head.path}: line {head.header_line}: column '{text}' is not an "
                            f"FRF column; use: {', '.join(_KNOWN)}, or map it: ",
                            Fix("mapping", repr([f"{text}=magnitude:ohm"]),
                                f"'{text}=magnitude:ohm'", ""))
        cols[name] = (j, unit)
    has_ri = "real" in cols and "imag" in cols
    has_mp = "magnitude" in cols and "phase" in cols
    if not (has_ri or has_mp):
        found = ", ".join(f"'{head.header[j]}' ({n})" for n, (j, _) in cols.items())
        pair = ("real", "imag") if any(n in cols for n in ("real", "imag")) else \
            ("magnitude", "phase")
        missing = " and ".join(n for n in pair if n not in cols)
        raise DataFormatError(f"{head.path}: line {head.header_line}: an FRF table needs "
                              "'real' and 'imag' columns, or 'magnitude' and 'phase [deg]'; "
                              f"found {found}, missing {missing}")
    return cols


def _role(meta: dict[str, Any], key: str, head: CsvHead) -> str:
    if key not in meta:
        cols = ", ".join(repr(c) for c in head.header)
        keys = [k for k in ("input", "output") if k not in meta] if key == "input" else [key]
        items = [f"{k}=ROLE" for k in keys]
        raise DataFormatError(f"{head.path}: an FRF table (columns {cols}) with no "
                              f"{' and no '.join(repr(f'# {k}: <role>') for k in keys)} line; "
                              f"state the FRF's {' and '.join(keys)} role, one of: "
                              f"{', '.join(FRF_ROLES)} (add the line, or give ",
                              Fix("mapping", repr(items), text="", items=tuple(items)), ")")
    role = str(meta.pop(key)).strip().lower()
    if role not in FRF_ROLES:
        raise UnitError(f"{head.path}: {key} role '{role}' is unknown; use one of: "
                        f"{', '.join(FRF_ROLES)}")
    return role


def _frequency(table: np.ndarray, cols: dict, head: CsvHead) -> np.ndarray:
    j, unit = cols["frequency"]
    f = table[:, j] * quantity_factor(unit or "Hz", "frequency", f"{head.path}: frequency")
    V.check_finite(f, f"{head.path}: column 'frequency'", head.line_of)
    _check_positive_freq(f, str(head.path), head.line_of)
    bad = np.diff(f) <= 0
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise DataFormatError(f"{head.path}: frequency {f[i]:g} Hz at {head.line_of(i)} does not "
                              "increase; sort the lines and remove duplicates")
    return f


def _check_positive_freq(f: np.ndarray, where: str, line_of) -> None:
    bad = ~(f > 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise DataFormatError(f"{where}: frequency {float(f[i]):g} Hz at {line_of(i)} is not "
                              "> 0; an FRF line needs a positive frequency (remove that line)")


#: spellings of the ohm, for an impedance table (output voltage over input current)
OHM = {"ohm": 1.0, "ohms": 1.0, "Ohm": 1.0, "Ω": 1.0, "mohm": 1e-3, "kohm": 1e3}


def _strip_parens(text: str) -> str:
    t = text.strip()
    while t.startswith("(") and t.endswith(")"):
        t = t[1:-1].strip()
    return t


def response_factor(unit: str | None, output: str, input: str, where: str) -> float:
    """SI factor of a response unit ``'<out>/<in>'`` (``None`` or ``''`` means SI).

    The output unit may itself hold a slash: ``m/s/A``, ``(m/s)/V``, ``mm/s/V`` (every
    split at a '/' is tried, parentheses dropped); ``ohm`` (or ``Ω``) is ``V/A``.
    """
    if not unit:
        return 1.0
    u = unit.strip()
    if u in OHM and output == "voltage" and input == "current":
        return OHM[u]
    cuts = [i for i, ch in enumerate(u) if ch == "/"]
    if not cuts:
        raise UnitError(f"{where}: response unit '{unit}' is not '<output unit>/<input unit>' "
                        "(for example 'in/V', 'm/s/A' or 'ohm')")
    for i in reversed(cuts):  # the last slash first: 'm/s/A' is (m/s)/A
        num, den = _strip_parens(u[:i]), _strip_parens(u[i + 1:])
        try:
            return unit_factor(num, output, where)[0] / unit_factor(den, input, where)[0]
        except UnitError:
            continue
    num, den = _strip_parens(u[:cuts[-1]]), _strip_parens(u[cuts[-1] + 1:])
    unit_factor(num, output, f"{where}: response unit '{unit}'")
    unit_factor(den, input, f"{where}: response unit '{unit}'")
    raise UnitError(f"{where}: response unit '{unit}' is not '<output unit>/<input unit>'")


def _response(table: np.ndarray, cols: dict, head: CsvHead, out: str, inp: str) -> np.ndarray:
    where = str(head.path)
    if "real" in cols and "imag" in cols:
        (jr, ur), (ji, ui) = cols["real"], cols["imag"]
        re_, im_ = table[:, jr], table[:, ji]
        for name, arr in (("real", re_), ("imag", im_)):
            V.check_finite(arr, f"{where}: column '{name}'", head.line_of)
        return (re_ * response_factor(ur, out, inp, f"{where}: column 'real'")
                + 1j * im_ * response_factor(ui, out, inp, f"{where}: column 'imag'"))
    (jm, um), (jp, up) = cols["magnitude"], cols["phase"]
    mag, ph = table[:, jm], table[:, jp]
    V.check_finite(mag, f"{where}: column 'magnitude'", head.line_of)
    V.check_finite(ph, f"{where}: column 'phase'", head.line_of)
    um = (um or "").strip()
    if um.lower().startswith("db"):
        mag = 10.0 ** (mag / 20.0) * response_factor(um[2:].strip(), out, inp, where)
    else:
        mag = mag * response_factor(um, out, inp, f"{where}: column 'magnitude'")
    return mag * np.exp(1j * ph * _phase_factor(up, where))


def _phase_factor(unit: str | None, where: str) -> float:
    u = (unit or "deg").strip().lower()
    if u in ("deg", "degree", "degrees", "°"):
        return np.pi / 180.0
    if u in ("rad", "radian", "radians"):
        return 1.0
    raise UnitError(f"{where}: column 'phase' unit '{unit}' is not accepted; use deg or rad")


def _check_coherence(coh: np.ndarray, head: CsvHead) -> None:
    bad = (coh < 0) | (coh > 1)
    if bad.any():
        i = int(np.argmax(bad))
        raise DataFormatError(f"{head.path}: coherence {coh[i]:g} at {head.line_of(i)} is "
                              "outside [0, 1]; check the column")


def write_frf_csv(frf: FRF, path: str | os.PathLike, force: bool = False) -> Path:
    """Write an FRF table (real/imag in SI, exact floats, roles as metadata); atomic."""
    lines = [f"# name: {format_meta_value(frf.name)}", f"# input: {frf.input}",
             f"# output: {frf.output}", f"# mode: {frf.mode}"]
    lines += metadata_lines({k: v for k, v in frf.metadata.items() if k != "problems"})
    names = ["frequency [Hz]", "real", "imag"]
    cols = [frf.freq_hz, frf.response.real, frf.response.imag]
    for name in ("coherence", "variance"):
        if getattr(frf, name) is not None:
            names.append(name)
            cols.append(getattr(frf, name))
    lines.append(",".join(names))
    lines += [",".join(repr(float(v)) for v in row) for row in zip(*cols, strict=True)]
    return write_text_atomic(path, "\n".join(lines) + "\n", force)


# ---------------------------------------------------------------- ZMA


def read_zma(path: str | os.PathLike) -> FRF:
    """Read a ZMA impedance file into the FRF voltage/current, voltage mode (path 'ui_v')."""
    p = Path(path)
    meta: dict[str, Any] = {}
    rows: list[list[float]] = []
    lines_no: list[int] = []
    for n, raw in enumerate(read_text(p, "ZMA file").split("\n"), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("*"):
            key, sep, value = line[1:].partition(":")
            if sep and key.strip():
                meta[key.strip()] = parse_meta_value(value.strip())
            continue
        rows.append(_zma_row(line, p, n))
        lines_no.append(n)
    if not rows and not meta:
        raise DataFormatError(f"{p}: empty file; export the impedance curve again")
    V.check_not_empty(len(rows), str(p), "frequency lines")
    table = np.array(rows)
    line_of = lambda i: f"line {lines_no[i]}"  # noqa: E731
    for j, name in enumerate(("frequency", "|Z|", "phase")):
        V.check_finite(table[:, j], f"{p}: column '{name}'", line_of)
    _check_positive_freq(table[:, 0], str(p), line_of)
    bad = np.diff(table[:, 0]) <= 0
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise DataFormatError(f"{p}: frequency at {line_of(i)} does not increase; sort the lines")
    z = table[:, 1] * np.exp(1j * np.deg2rad(table[:, 2]))
    meta.setdefault("format", "zma")
    return FRF(table[:, 0], z, "current", "voltage", "voltage", name=p.stem, metadata=meta,
               source=str(p))


def _zma_row(line: str, p: Path, n: int) -> list[float]:
    parts = _zma_fields(line)
    if len(parts) < 3:
        raise DataFormatError(f"{p}: line {n} has {len(parts)} values; a ZMA row is frequency "
                              "[Hz], |Z| [ohm], phase [deg]")
    out = []
    for name, text in zip(("frequency", "|Z|", "phase"), parts[:3], strict=True):
        try:
            out.append(float(text))
        except ValueError:
            raise DataFormatError(f"{p}: line {n}, column '{name}': '{text}' is not a number; "
                                  "fix the cell or remove the row") from None
    return out


def _zma_fields(line: str) -> list[str]:
    """Fields of a ZMA row: split on blanks or ';'; a comma inside a field of blank-separated
    numbers is a decimal comma ('1,5 3,2 45,0'), else commas separate the fields."""
    parts = [x for x in re.split(r"[\s;]+", line) if x]
    if len(parts) >= 3:
        return [x.replace(",", ".") if x.count(",") == 1 and "." not in x else x
                for x in parts]
    return [x for x in re.split(r"[\s,;]+", line) if x]


def write_zma(frf: FRF, path: str | os.PathLike, force: bool = False) -> Path:
    """Write an impedance FRF as ZMA text (frequency, |Z| ohm, phase deg); atomic."""
    lines = [f"* hid impedance export: {frf.name}", "* Freq(Hz)  Mag(ohm)  Phase(deg)"]
    lines += [f"{f!r} {abs(z)!r} {float(np.degrees(np.angle(z)))!r}"
              for f, z in zip(frf.freq_hz.tolist(), frf.response.tolist(), strict=True)]
    return write_text_atomic(path, "\n".join(lines) + "\n", force)


def looks_like_zma(path: str | os.PathLike) -> bool:
    """True if the first non-comment line of a text file has three numbers."""
    with warnings.catch_warnings():   # the reader notes a Latin-1 file, once
        warnings.simplefilter("ignore", HidNote)
        text = read_text(path, "text file")
    for raw in text.split("\n"):
        line = raw.strip()
        if line and not line.startswith("*"):
            try:
                [float(x) for x in _zma_fields(line)[:3]]
            except ValueError:
                return False
            return len(_zma_fields(line)) >= 3
    return True
