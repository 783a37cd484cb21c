"""The options every reading command shares: ``--map COLUMN=ROLE[:UNIT]`` and ``--fs HZ``."""

from __future__ import annotations

from typing import Any

import typer

MAP_HELP = ("COLUMN=ROLE[:UNIT] for a column (or MATLAB variable) the file does not name, "
            "e.g. V1=stimulus:V, 'Time (s)=time:s', Fe.Out.Acc[1]=acceleration:g; also "
            "time=COLUMN, mode=..., input=/output=ROLE (FRF tables); or a TOML mapping "
            "file. Repeatable.")
FS_HELP = "Sample rate in Hz of a file without time column (or time vector)."


def map_option() -> Any:
    """The ``--map`` option (repeatable)."""
    return typer.Option(None, "--map", help=MAP_HELP)


def fs_option() -> Any:
    """The ``--fs`` option."""
    return typer.Option(None, "--fs", help=FS_HELP)


def mapping(items: list[str] | None, fs: float | None) -> dict | None:
    """The library's ``mapping`` from ``--map`` items and ``--fs`` (None if neither)."""
    from hid.io.columnmap import as_mapping

    return as_mapping(list(items) if items else None, fs)
