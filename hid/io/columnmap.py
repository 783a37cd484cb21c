"""Column (or variable) roles and units named by the user: ``mapping=`` (``--map``).

Every reader takes the same mapping; on the command line it is ``--map COLUMN=ROLE[:UNIT]``
(repeatable) and ``--fs HZ``::

    --map V1=stimulus:V --map V2=displacement:mm --fs 2000     # a CSV without time column
    --map "Time (s)=time:s" --map Acc=acceleration:g            # a CSV with its own names
    --map Fe.Out.Acc[1]=acceleration:m/s^2 --map time=Fe.t      # a MATLAB file's variables
    --map freq=frequency --map Zmag=magnitude:ohm --map input=current --map output=voltage

``COLUMN`` is a column name as the file writes it (or a MATLAB variable path); ``ROLE`` is a
channel role, ``time``, an FRF column (``frequency``, ``real``, ``imag``, ``magnitude``,
``phase``, ``coherence``) or ``skip``; ``UNIT`` defaults to the column's own unit, else SI.
The keys ``time``, ``fs``, ``mode``, ``stimulus``, ``name``, ``input`` and ``output`` set
the time column (or variable), the sample rate and the recording's metadata. The same keys
may come from a TOML file (``--map map.toml``)::

    fs = 1000
    mode = "current-off"
    [channels]
    "Fe.Out.Acc[1]" = "acceleration:m/s^2"

In Python, ``mapping`` is that list of strings, the TOML path, a dict ``{COLUMN: "ROLE:UNIT"}``
(with the keys above) or the parsed dict ``{"channels": {COLUMN: (ROLE, UNIT)}, ...}`` that
:func:`parse_map` returns.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hid.data.recording import MODES, ROLES, STIMULI
from hid.errors import Advice, DataFormatError, Fix

#: keys that set metadata, the time base or FRF roles rather than a column's role
META_KEYS = ("time", "fs", "mode", "stimulus", "name", "input", "output")
#: roles a column may be given besides the channel roles
COLUMN_ROLES = ("time", "frequency", "real", "imag", "magnitude", "phase", "coherence",
                "variance", "skip")
#: the FRF roles an ``input``/``output`` key may name
FRF_ROLES = ROLES + ("voltage",)
#: the argument (``--map`` on the command line)
MAP = Fix("mapping", text="")
#: an example of it
EXAMPLE = Fix("mapping", "['V1=stimulus:V', 'V2=displacement:mm']", text="",
              items=("V1=stimulus:V", "V2=displacement:mm"))


def parse_map(items: list[str] | tuple[str, ...] | str) -> dict[str, Any]:
    """``--map`` items (or one TOML file) -> ``{'channels': {COLUMN: (role, unit)}, meta...}``.

    Parameters
    ----------
    items : list of str or str
        ``COLUMN=ROLE[:UNIT]`` or ``KEY=VALUE`` items, or the path of one TOML mapping.

    Returns
    -------
    dict
        ``channels`` (column -> (role, unit or None)) and the metadata keys given.
    """
    items = [items] if isinstance(items, str) else list(items)
    if len(items) == 1 and str(items[0]).lower().endswith(".toml"):
        return _map_toml(Path(items[0]))
    out: dict[str, Any] = {"channels": {}}
    for it in items:
        if not isinstance(it, str):
            raise DataFormatError(MAP, f" {it!r}: an item is a text COLUMN=ROLE[:UNIT], e.g. ",
                                  EXAMPLE)
        key, sep, value = it.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise DataFormatError(MAP, f" {it}: write COLUMN=ROLE[:UNIT] (VAR=ROLE:UNIT for "
                                  "a MATLAB variable), e.g. ", EXAMPLE)
        _put(out, key, value, Advice(MAP, f" {it}"))
    return out


def as_mapping(value: Any, fs: Any = None) -> dict[str, Any] | None:
    """``mapping`` in any accepted form (see the module) with ``fs`` merged; None if neither.

    Raises
    ------
    DataFormatError
        An item that is not ``COLUMN=ROLE[:UNIT]``, an unknown role or a bad ``fs``.
    """
    if value is None:
        out: dict[str, Any] | None = None
    elif isinstance(value, str | os.PathLike) and not isinstance(value, bytes):
        out = parse_map([os.fspath(value)])
    elif isinstance(value, list | tuple):
        out = parse_map(list(value))
    elif isinstance(value, Mapping):
        out = _from_dict(value)
    else:
        raise DataFormatError(MAP, f" = {value!r}: a {type(value).__name__} is not a list of "
                              "'COLUMN=ROLE[:UNIT]' texts nor a dict; e.g. ", EXAMPLE)
    if fs is not None:
        out = out if out is not None else {"channels": {}}
        out["fs"] = _fs(fs, Fix("fs", text=""))
    return out


def _from_dict(value: Mapping) -> dict[str, Any]:
    out: dict[str, Any] = {"channels": {}}
    for key, item in value.items():
        where = Advice(MAP, f"[{key!r}]")
        if key == "channels" and isinstance(item, Mapping):
            for col, spec in item.items():
                spec = ":".join(str(s) for s in spec if s) if isinstance(spec, list | tuple) \
                    else str(spec)
                _put(out, str(col), spec, Advice(MAP, f"['channels'][{col!r}]"))
        elif key in META_KEYS:
            _put(out, key, item if key == "fs" else str(item), where)
        elif key == "time_unit":   # as parse_map writes it for 'COLUMN=time:UNIT'
            out["time_unit"] = str(item)
        else:
            spec = ":".join(str(s) for s in item if s) if isinstance(item, list | tuple) \
                else str(item)
            _put(out, str(key), spec, where)
    return out


def _map_toml(path: Path) -> dict[str, Any]:
    from hid.io.tomldoc import load_toml

    if not path.exists():
        raise DataFormatError(MAP, f" {path}: no such file; give a TOML mapping or "
                              "COLUMN=ROLE[:UNIT]")
    doc = load_toml(path, "column map", DataFormatError)
    out: dict[str, Any] = {"channels": {}}
    for key, value in doc.items():
        if key == "channels" and isinstance(value, dict):
            for var, spec in value.items():
                _put(out, var, str(spec), f"{path}: [channels] {var}")
        else:
            _put(out, key, value if key == "fs" else str(value), f"{path}: {key}")
    return out


def _fs(value: Any, where: object) -> float:
    try:
        fs = float(value)
    except (TypeError, ValueError):
        fs = math.nan
    if isinstance(value, bool) or not (0 < fs < math.inf):
        raise DataFormatError(where, f" {value!r}: fs must be a number of Hz > 0 (e.g. 1000)")
    return fs


def _put(out: dict[str, Any], key: str, value: Any, where: object) -> None:
    if key in META_KEYS:
        if key == "fs":
            out["fs"] = _fs(value, where)
        elif key == "mode" and value not in MODES:
            raise DataFormatError(where, f": mode must be one of {', '.join(MODES)}")
        elif key == "stimulus" and value not in STIMULI:
            raise DataFormatError(where, f": stimulus must be one of {', '.join(STIMULI)}")
        elif key in ("input", "output") and value not in FRF_ROLES:
            raise DataFormatError(where, f": {key} must be one of {', '.join(FRF_ROLES)}")
        else:
            out[key] = value
        return
    role, _, unit = str(value).partition(":")
    role = role.strip().lower()
    if role not in ROLES + COLUMN_ROLES:
        raise DataFormatError(where, f": role '{role}' is not one of "
                              f"{', '.join(ROLES + COLUMN_ROLES)}")
    if role == "time":
        out["time"] = key
        if unit.strip():
            out["time_unit"] = unit.strip()
        return
    out["channels"][key] = (role, unit.strip() or None)
