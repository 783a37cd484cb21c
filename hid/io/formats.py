"""The one registry of the file formats hid reads: :data:`FORMATS`.

Each :class:`Format` has a name, its extensions, a sniff (for an extension several formats
share), its reader, a one-line description and an example. The registry feeds
:func:`hid.io.readers.detect_format` and :func:`hid.io.readers.read`, the help texts of
``hid info``, ``hid ingest`` and ``hid fit`` (:func:`names`), and the README's
"File formats" table (:func:`markdown_table`; a test checks the README against it).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:   # the registry is read by --help: no numpy until a file is read
    from hid.data.recording import Session


@dataclass(frozen=True)
class Format:
    """One file format: how it is recognised and read, and how it is documented."""

    name: str                        #: the format name ``hid info`` prints
    extensions: tuple[str, ...]      #: lower case, with the dot
    description: str                 #: one line, for the help texts and the README
    example: str                     #: a short example of the file's content (or a command)
    reader: Callable[[Path, bool, Any], Session]  #: (path, resample, mapping) -> Session
    sniff: Callable[[Path], bool] | None = None   #: content test where extensions overlap
    label: str = ""                  #: the name in prose ("REW"); default: upper-case name

    @property
    def title(self) -> str:
        return self.label or self.name.upper()


# -- readers (imported on use, so the registry stays light) ------------------------------
def _csv(p: Path, resample: bool, mapping: Any) -> Session:
    from hid.io.csv_io import read_csv

    return read_csv(p, resample, mapping)


def _zma(p: Path, resample: bool, mapping: Any) -> Session:
    from hid.data.recording import Session
    from hid.io.frf_io import read_zma

    return Session(frfs=[read_zma(p)], source=str(p))


def _tool(tool: str) -> Callable[[Path, bool, Any], Session]:
    def read(p: Path, resample: bool, mapping: Any) -> Session:
        from hid.data.recording import Session
        from hid.io.impedance_text import read_impedance_text

        return Session(frfs=[read_impedance_text(p, tool, mapping)], source=str(p))
    return read


def _tdms(p: Path, resample: bool, mapping: Any) -> Session:
    from hid.io.tdms_io import read_tdms

    return read_tdms(p, resample)


def _lvm(p: Path, resample: bool, mapping: Any) -> Session:
    from hid.io.lvm_io import read_lvm

    return read_lvm(p, resample)


def _uff(p: Path, resample: bool, mapping: Any) -> Session:
    from hid.io.uff_io import read_uff

    return read_uff(p, resample)


def _mcap(p: Path, resample: bool, mapping: Any) -> Session:
    from hid.io import mcap

    return mcap.read_session(p)


def _mat(p: Path, resample: bool, mapping: Any) -> Session:
    from hid.io.mat_io import read_mat

    return read_mat(p, mapping)


# -- sniffs --------------------------------------------------------------------------------
def _is_lvm(p: Path) -> bool:
    import warnings

    from hid.errors import HidNote
    from hid.io.lvm_io import MAGIC
    from hid.io.text import decode

    with open(p, "rb") as f:
        head = f.read(65536)
    with warnings.catch_warnings():   # the reader notes a Latin-1 file, once
        warnings.simplefilter("ignore", HidNote)
        return decode(head, p)[0].partition("\n")[0].startswith(MAGIC)


def _by(tool: str) -> Callable[[Path], bool]:
    def sniff(p: Path) -> bool:
        from hid.io.impedance_text import sniff_tool

        return sniff_tool(p) == tool
    return sniff


def _is_zma(p: Path) -> bool:
    from hid.io.frf_io import looks_like_zma

    return looks_like_zma(p)


def _is_impedance_text(p: Path) -> bool:
    from hid.io.impedance_text import looks_like_impedance_text

    return looks_like_impedance_text(p)


_IMPEDANCE = "frequency [Hz], |Z| [ohm], phase [deg]"
#: every format, in sniffing order (for a shared extension the first that sniffs wins; a
#: format without a sniff is the fallback of its extensions)
FORMATS: tuple[Format, ...] = (
    Format("lvm", (".lvm", ".txt"), "LabVIEW Measurement text (time series)",
           "LabVIEW Measurement / ... / ***End_of_Header*** / X_Value, displacement [mm]",
           _lvm, _is_lvm),
    Format("rew", (".txt", ".csv"), f"REW (Room EQ Wizard) impedance export: {_IMPEDANCE}",
           "* Measurement data measured by REW V5.20.13 / * Freq(Hz) Impedance(ohms) "
           "Phase(degrees) / 20.0 6.54 12.3", _tool("rew"), _by("rew"), "REW"),
    Format("arta", (".txt", ".csv"), f"ARTA impedance export: {_IMPEDANCE}",
           "ARTA impedance / Freq[Hz]  Mag[Ohm]  Phase[deg] / 20.0 6.54 12.3",
           _tool("arta"), _by("arta"), "ARTA"),
    Format("limp", (".txt", ".csv"), f"LIMP (ARTA suite) impedance export: {_IMPEDANCE}",
           "LIMP - Impedance / Frequency [Hz]  Impedance [Ohm]  Phase [deg] / 20.0 6.54 12.3",
           _tool("limp"), _by("limp"), "LIMP"),
    Format("dats", (".txt", ".csv"), f"DATS (Dayton Audio) impedance export: {_IMPEDANCE}",
           "Dayton Audio DATS / Frequency (Hz);Impedance (Ohms);Phase (Deg) / 20,0;6,54;12,3",
           _tool("dats"), _by("dats"), "DATS"),
    Format("klippel", (".csv", ".txt"), "Klippel dB-Lab impedance CSV: frequency, measured "
           "|Z| (a fitted curve is skipped), phase",
           "Klippel ... / Frequency [Hz];Z measured [Ohm];Z fitted [Ohm];Phase [deg]",
           _tool("klippel"), _by("klippel"), "Klippel"),
    Format("zma", (".zma", ".txt"), f"ZMA impedance curve: '*' comment lines, {_IMPEDANCE}",
           "* hid impedance export / 20.0 6.54 12.3", _zma, _is_zma),
    Format("impedance-text", (".txt",), "an impedance text export of another "
           f"tool with a column-name line: {_IMPEDANCE} (or Re, Im)",
           "Frequency  Magnitude  Phase / 20.0 6.54 12.3", _tool("text"), _is_impedance_text,
           "Impedance text"),
    Format("csv", (".csv", ".txt"), "CSV time series (time column, channels 'role [unit]') "
           "or FRF table (frequency column; real/imag or magnitude/phase)",
           "# mode: current / time [s],displacement [mm],current [A] / 0.0,0.012,0.51",
           _csv, None),
    Format("tdms", (".tdms",), "LabVIEW TDMS (one recording per group; npTDMS)",
           "hid info run.tdms", _tdms, None),
    Format("uff", (".uff", ".unv"), "UFF type 58 time responses and FRFs (pyuff)",
           "hid info modal.uff", _uff, None, "UFF58"),
    Format("mcap", (".mcap",), "hid's own session container (hid.session/1, Foxglove-"
           "readable)", "hid ingest *.csv -o session.mcap", _mcap, None, "MCAP"),
    Format("mat", (".mat",), "MATLAB .mat v5 / v7.3; the variables' roles given as a mapping "
           "VAR=ROLE:UNIT (hid info lists the variables)",
           "mapping Fe.Out.Acc[1]=acceleration:g, time=Fe.t", _mat, None, "MATLAB .mat"),
)
BY_NAME = {f.name: f for f in FORMATS}


def extensions() -> list[str]:
    """Every extension hid reads, sorted."""
    return sorted({e for f in FORMATS for e in f.extensions})


def names() -> str:
    """The formats in prose, for the help texts: ``"LVM, REW, ..., MATLAB .mat"``."""
    return ", ".join(f.title for f in FORMATS)


def detect(path: str | os.PathLike) -> Format:
    """The format of a file, by extension and, for a shared extension, by content.

    Raises
    ------
    DataFormatError
        An extension hid does not read.
    """
    from hid.errors import DataFormatError

    p = Path(path)
    ext = p.suffix.lower()
    candidates = [f for f in FORMATS if ext in f.extensions]
    if not candidates:
        raise DataFormatError(f"{p}: unknown file type '{p.suffix}'; hid reads "
                              f"{', '.join(extensions())}")
    if len(candidates) == 1:
        return candidates[0]
    from hid.io.inputfile import regular_file

    regular_file(p, "recording file")      # a missing file, FIFO or folder: never opened
    for f in candidates:
        if f.sniff is None or f.sniff(p):
            return f
    return candidates[-1]


def markdown_table() -> str:
    """The README's "File formats" table (a test keeps the README equal to it)."""
    rows = ["| Format | Extensions | What | Example |", "|---|---|---|---|"]
    for f in FORMATS:
        ext = ", ".join(f"`{e}`" for e in f.extensions)
        what, example = (t.replace("|", "\\|") for t in (f.description, f.example))
        rows.append(f"| {f.title} | {ext} | {what} | `{example}` |")
    return "\n".join(rows)
