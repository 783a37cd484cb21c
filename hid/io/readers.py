"""One entry point for every recording format: :func:`read` and :func:`read_many`.

The format is chosen by extension, and by content where an extension is shared:

========================  =================================================
``.csv``                  time series, or an FRF table if it has ``frequency``
``.zma``                  electrical impedance (FRF voltage/current, ``ui_v``)
``.txt``                  LVM, CSV or ZMA, sniffed from the first lines
``.tdms``                 LabVIEW TDMS
``.lvm``                  LabVIEW Measurement text
``.uff``, ``.unv``        UFF type 58 time responses and FRFs
``.mcap``                 hid's own session container
``.mat``                  MATLAB v5 / v7.3; roles named with ``mapping``
========================  =================================================
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path

from hid.datasets.recording import Session
from hid.errors import DataFormatError, HidNote

FORMATS = {".csv": "csv", ".zma": "zma", ".txt": "txt", ".tdms": "tdms", ".lvm": "lvm",
           ".uff": "uff", ".unv": "uff", ".mcap": "mcap", ".mat": "mat"}


def detect_format(path: str | os.PathLike) -> str:
    """The format name of a file: csv, zma, tdms, lvm, uff or mcap."""
    p = Path(path)
    fmt = FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise DataFormatError(f"{p}: unknown file type '{p.suffix}'; hid reads "
                              f"{', '.join(sorted(FORMATS))}")
    if fmt != "txt":
        return fmt
    from hid.io.frf_io import looks_like_zma
    from hid.io.lvm_io import MAGIC
    from hid.io.text import decode

    with open(p, "rb") as f:
        head = f.read(65536)
    with warnings.catch_warnings():   # the reader notes a Latin-1 file, once
        warnings.simplefilter("ignore", HidNote)
        first = decode(head, p)[0].partition("\n")[0]
    if first.startswith(MAGIC):
        return "lvm"
    return "zma" if looks_like_zma(p) else "csv"


def read(path: str | os.PathLike, resample: bool = False, mapping=None) -> Session:
    """Read any supported file into a :class:`Session` (SI samples, validated).

    Parameters
    ----------
    path : str or os.PathLike
        A recording: CSV, LVM, TDMS, UFF58, ZMA, MCAP or MATLAB ``.mat``; the format is
        detected from the content and extension.
    resample : bool, default False
        Interpolate non-uniformly sampled time series onto a uniform grid (noted in the
        recording's ``problems``) instead of raising.
    mapping : dict, list of str or str, optional
        Roles and units of a MATLAB file's variables: ``["VAR=ROLE:UNIT", ...]`` as
        ``--map`` takes them, a TOML file, or the dict :func:`hid.io.mat_io.parse_map`
        builds (:func:`hid.io.mapping_arg.as_mapping`); ignored for other formats. None
        reads the roles and units stored in the file.

    Returns
    -------
    Session
        The recordings and FRFs in the file, converted to SI units.
    """
    from hid.io.inputfile import regular_file
    from hid.io.mapping_arg import as_mapping

    mapping = as_mapping(mapping)
    p = regular_file(path, "recording file")
    fmt = detect_format(p)
    if fmt == "mat":
        from hid.io.mat_io import read_mat

        return read_mat(p, mapping)
    session = _READERS[fmt](p, resample)
    session.source = str(p)
    return session


def _csv(p: Path, resample: bool) -> Session:
    from hid.io.csv_io import read_csv

    return read_csv(p, resample)


def _zma(p: Path, resample: bool) -> Session:
    from hid.io.frf_io import read_zma

    return Session(frfs=[read_zma(p)], source=str(p))


def _tdms(p: Path, resample: bool) -> Session:
    from hid.io.tdms_io import read_tdms

    return read_tdms(p, resample)


def _lvm(p: Path, resample: bool) -> Session:
    from hid.io.lvm_io import read_lvm

    return read_lvm(p, resample)


def _uff(p: Path, resample: bool) -> Session:
    from hid.io.uff_io import read_uff

    return read_uff(p, resample)


def _mcap(p: Path, resample: bool) -> Session:
    from hid.io import mcap

    return mcap.read_session(p)


_READERS = {"csv": _csv, "zma": _zma, "tdms": _tdms, "lvm": _lvm, "uff": _uff, "mcap": _mcap}


def read_many(paths: Iterable[str | os.PathLike], resample: bool = False,
              progress: Callable[[float], None] | None = None) -> Session:
    """Read several files into one :class:`Session`; names are made unique.

    ``progress(fraction)`` is called after each file.
    """
    paths = list(paths)
    if not paths:
        raise DataFormatError("no input files given")
    out = Session(metadata={"sources": [str(p) for p in paths]})
    for k, p in enumerate(paths):
        s = read(p, resample)
        if progress:
            progress((k + 1) / len(paths))
        for key, value in s.metadata.items():
            if key not in ("sources", "provenance"):
                out.metadata.setdefault(key, value)
        out.extend(s)
    _unique([r for r in out.recordings])
    _unique([f for f in out.frfs])
    if len(paths) == 1:
        out.source = str(paths[0])
    return out


def _unique(items: list) -> None:
    seen: set[str] = set()
    for item in items:
        base = item.name or getattr(item, "path", "item")
        name, k = base, 2
        while name in seen:
            name, k = f"{base}_{k}", k + 1
        item.name = name
        seen.add(name)
