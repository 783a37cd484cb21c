"""One entry point for every recording format: :func:`read` and :func:`read_many`.

The format is chosen by extension, and by content where an extension is shared; the
formats, their extensions and how each is recognised are listed once, in
:data:`hid.io.formats.FORMATS` (``hid info --help`` and the README's "File formats" table
are made from it).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from typing import Any

from hid.data.recording import Session
from hid.errors import DataFormatError
from hid.io.formats import detect


def detect_format(path: str | os.PathLike) -> str:
    """The format name of a file: the ``name`` of its entry in
    :data:`hid.io.formats.FORMATS`."""
    return detect(path).name


def read(path: str | os.PathLike, resample: bool = False, mapping: Any = None,
         fs: float | None = None) -> Session:
    """Read any supported file into a :class:`Session` (SI samples, validated).

    Parameters
    ----------
    path : str or os.PathLike
        A recording or FRF file of any format in :data:`hid.io.formats.FORMATS`; the
        format is detected from the extension and the content.
    resample : bool, default False
        Interpolate non-uniformly sampled time series onto a uniform grid (noted in the
        recording's ``problems``) instead of raising.
    mapping : list of str, dict or str, optional
        Roles and units of columns (or MATLAB variables) the file does not name:
        ``["V1=stimulus:V", "V2=displacement:mm"]``, ``{"V1": "stimulus:V"}``, a TOML
        file, or :func:`hid.io.columnmap.parse_map`'s dict (see :mod:`hid.io.columnmap`).
        None reads the roles and units stored in the file.
    fs : float, optional
        The sample rate in Hz of a file without a time column (or time vector).

    Returns
    -------
    Session
        The recordings and FRFs in the file, converted to SI units.
    """
    from hid.io.columnmap import as_mapping
    from hid.io.headers import reading_with
    from hid.io.inputfile import regular_file

    p = regular_file(path, "recording file")
    mp = as_mapping(mapping, fs)
    fmt = detect(p)
    with reading_with(mp):
        session = fmt.reader(p, resample, mp)
    session.source = str(p)
    return session


def read_many(paths: Iterable[str | os.PathLike], resample: bool = False,
              progress: Callable[[float], None] | None = None, mapping: Any = None,
              fs: float | None = None) -> Session:
    """Read several files into one :class:`Session`; names are made unique.

    ``progress(fraction)`` is called after each file; ``mapping`` and ``fs`` are given to
    :func:`read` for each.
    """
    paths = list(paths)
    if not paths:
        raise DataFormatError("no input files given")
    out = Session(metadata={"sources": [str(p) for p in paths]})
    for k, p in enumerate(paths):
        s = read(p, resample, mapping, fs)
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
