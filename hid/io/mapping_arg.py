"""The ``mapping`` argument of :func:`hid.read` and :func:`hid.fit`, in every shape a user
writes it: the command line's ``VAR=ROLE:UNIT`` texts (a list, or one text), a TOML file,
or the dictionary :func:`hid.io.mat_io.parse_map` builds. All go through ``parse_map``, so
Python and ``--map`` accept and refuse the same; any other type is one
:class:`~hid.errors.DataFormatError` naming ``mapping``."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from hid.errors import DataFormatError


def as_mapping(mapping: Any) -> dict[str, Any] | None:
    """``mapping`` as :func:`hid.io.mat_io.read_mat` takes it (validated), or None.

    Parameters
    ----------
    mapping : dict, list of str, str, os.PathLike or None
        ``["Fe.t=...", "x=displacement:mm", "fs=1000"]`` as ``--map`` takes them, one such
        text or a TOML file, or ``{"channels": {VAR: (ROLE, UNIT) or "ROLE:UNIT"},
        "fs": HZ, "time": VAR, "mode": ..., "stimulus": ..., "name": ...}``.

    Returns
    -------
    dict or None
        ``{"channels": {VAR: (ROLE, UNIT)}, ...}``; None for None.
    """
    from hid.io.mat_io import EXAMPLE, MAP, parse_map

    if mapping is None:
        return None
    if isinstance(mapping, str | os.PathLike):
        return parse_map(os.fspath(mapping))
    if isinstance(mapping, list | tuple) and all(isinstance(m, str) for m in mapping):
        return parse_map(list(mapping))
    if isinstance(mapping, Mapping):
        return parse_map(_items(mapping)) if mapping else {"channels": {}}
    raise DataFormatError(MAP, f" = {_short(mapping)}: not a mapping (a "
                          f"{type(mapping).__name__}); give a list of 'VAR=ROLE:UNIT' texts "
                          "or a dict, e.g. ", EXAMPLE)


def _items(mapping: Mapping) -> list[str]:
    """The dictionary as ``--map`` texts (so one parser checks both)."""
    from hid.io.mat_io import MAP

    items = []
    for key, value in mapping.items():
        if key == "channels":
            if not isinstance(value, Mapping):
                raise DataFormatError(MAP, f"['channels'] = {_short(value)}: give a dict of "
                                      "VAR -> (ROLE, UNIT)")
            for var, spec in value.items():
                items.append(f"{var}={_spec(var, spec)}")
        else:
            items.append(f"{key}={value}")
    return items


def _spec(var: Any, spec: Any) -> str:
    from hid.io.mat_io import MAP

    if isinstance(spec, str):
        return spec
    if isinstance(spec, list | tuple) and len(spec) == 2 and all(isinstance(s, str)
                                                                 for s in spec):
        return f"{spec[0]}:{spec[1]}"
    raise DataFormatError(MAP, f"['channels'][{var!r}] = {_short(spec)}: give (ROLE, UNIT), "
                          "e.g. ('acceleration', 'm/s^2')")


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
