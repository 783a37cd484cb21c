"""Column headers as labs write them: a name and a unit, in the user's own spelling.

:func:`split_unit` separates the unit from the name, written in brackets
(``time [s]``), parentheses (``Time (s)``, ``Freq(Hz)``), after a slash (``f / Hz``) or as
a suffix (``time_s``, ``freq_hz``, ``accel_m_per_s2``, ``Z_re_ohm``). :func:`channel_role`
and :func:`frf_column` read the name: a channel role (``accel``, ``disp``, ``voltage``...,
with an optional label, ``accel_x``) or an FRF column (``freq``, ``re``, ``|Z|``, ``phase``).
:func:`canonical` rewrites a header cell as the readers' own spelling (``role:label [unit]``,
``time [s]``), with the user's ``mapping`` (:mod:`hid.io.columnmap`) first.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any

from hid.data.recording import ROLES
from hid.errors import DataFormatError, Fix, UnitError
from hid.units import QUANTITIES

#: unit spellings outside the channel quantities: FRF and impedance columns
_EXTRA_UNITS = ("ohm", "ohms", "Ohm", "Ohms", "Ω", "deg", "degree", "degrees", "rad", "dB",
                "db", "%")
_BRACKET = re.compile(r"^(?P<name>.*?)\s*(?:\[(?P<b>[^\]]*)\]|\((?P<p>[^)]*)\))\s*$")
_SLASH = re.compile(r"^(?P<name>[^/]+?)\s+/\s+(?P<unit>\S+)$")
#: role -> the words that name it (the first token of a header name, lower case)
ROLE_WORDS: dict[str, tuple[str, ...]] = {
    "displacement": ("displacement", "disp", "position", "pos", "x", "stroke"),
    "velocity": ("velocity", "vel", "speed"),
    "acceleration": ("acceleration", "accel", "acc", "accelerometer"),
    "current": ("current", "curr", "i", "coil_current"),
    "force": ("force", "load", "f_load"),
    "stimulus": ("stimulus", "stim", "voltage", "volt", "drive", "command", "cmd",
                 "excitation", "u"),
}
TIME_WORDS = ("time", "t", "zeit", "timestamp_s")
#: FRF column -> the words that name it (after a leading 'z_' or 'h_' is dropped)
FRF_WORDS: dict[str, tuple[str, ...]] = {
    "frequency": ("frequency", "freq", "f", "hz"),
    "real": ("real", "re", "z_re", "re_z", "zre", "resistance"),
    "imag": ("imag", "im", "imaginary", "z_im", "im_z", "zim", "reactance"),
    "magnitude": ("magnitude", "mag", "|z|", "|h|", "z", "zmag", "z_mag", "abs", "z_abs",
                  "impedance", "amplitude", "modulus", "h"),
    "phase": ("phase", "ph", "arg", "angle", "z_phase", "zphase", "phase_z", "z_ph"),
    "coherence": ("coherence", "coh", "gamma2"),
    "variance": ("variance", "var"),
}


def _known_unit(text: str) -> str | None:
    """``text`` as a unit hid knows (any quantity, ohm, deg, dB), in its table spelling."""
    if text in _EXTRA_UNITS:
        return text
    for _, table in QUANTITIES.values():
        if text in table:
            return text
    low = text.lower()
    for name in _EXTRA_UNITS:
        if name.lower() == low:
            return name
    for _, table in QUANTITIES.values():
        for name in table:
            if name.lower() == low:
                return name
    return None


def _suffix_unit(tokens: list[str]) -> str | None:
    """``['m', 'per', 's2']`` -> ``'m/s^2'``; None if the tokens are no unit."""
    text = "_".join(tokens).replace("_per_", "/").replace("_", "")
    text = re.sub(r"(?<=[a-zA-Z])([23])$", r"^\1", text)
    return _known_unit(text) or _known_unit(text.replace("^", ""))


def split_unit(text: str) -> tuple[str, str | None]:
    """A header cell as ``(name, unit)``; the unit is None when the cell states none.

    >>> split_unit("accel_m_per_s2")
    ('accel', 'm/s^2')
    >>> split_unit("Time (s)")
    ('Time', 's')
    """
    cell = text.strip().strip('"').strip("'").strip()
    m = _BRACKET.match(cell)
    if m and m.group("name").strip():
        unit = m.group("b") if m.group("b") is not None else m.group("p")
        return m.group("name").strip(), unit.strip()
    m = _SLASH.match(cell)
    if m and _known_unit(m.group("unit")):
        return m.group("name").strip(), m.group("unit")
    tokens = cell.split("_")
    for k in range(1, len(tokens)):
        unit = _suffix_unit(tokens[k:])
        if unit is not None and all(tokens[:k]):
            return "_".join(tokens[:k]), unit
    return cell, None


def _words(name: str) -> str:
    return re.sub(r"[\s\-.]+", "_", name.strip().lower())


def is_time(name: str) -> bool:
    """True if a header name (unit split off) names the time column."""
    return _words(name) in TIME_WORDS


def channel_role(name: str) -> tuple[str, str] | None:
    """``(role, label)`` of a time-series header name (unit split off), or None.

    ``accel`` -> ``('acceleration', '')``, ``accel_x`` -> ``('acceleration', 'x')``,
    ``displacement:laser`` -> ``('displacement', 'laser')``.
    """
    if ":" in name:
        role, _, label = name.partition(":")
        found = channel_role(role)
        return (found[0], label.strip()) if found and not found[1] else None
    words = _words(name)
    for role, spellings in ROLE_WORDS.items():
        for word in sorted(spellings, key=len, reverse=True):
            if words == word:
                return role, ""
            if words.startswith(word + "_") and len(word) > 1:
                return role, name.strip()[len(word) + 1:].strip()
    return None


def frf_column(name: str) -> str | None:
    """The FRF column a header name (unit split off) names, or None: ``Z_re`` -> ``real``."""
    words = _words(name)
    for cand in (words, re.sub(r"^(?:z|h|frf)_", "", words)):
        for col, spellings in FRF_WORDS.items():
            if cand in spellings:
                return col
    if words.startswith("freq"):
        return "frequency"
    return None


def mapped(text: str, mapping: dict[str, Any] | None) -> tuple[str, str | None] | None:
    """The ``(role, unit)`` the user's mapping gives a header cell, or None."""
    if not mapping:
        return None
    chans = mapping.get("channels", {})
    for key in (text, text.strip(), text.strip().strip('"')):
        if key in chans:
            return chans[key]
    if mapping.get("time") in (text, text.strip()):
        return "time", mapping.get("time_unit")
    return None


def canonical(text: str, mapping: dict[str, Any] | None = None) -> str:
    """A time-series header cell in the readers' spelling, ``role:label [unit]`` or
    ``time [unit]``; a cell neither the mapping nor the spellings place is returned as
    written (the reader then names it)."""
    name, unit = split_unit(text)
    given = mapped(text, mapping)
    if given is not None:
        role, map_unit = given
        unit = map_unit or unit
        if role == "time":
            return f"time [{unit or 's'}]"
        if role == "skip":
            return "skip"
        label = _label(text, role)
        head = role if not label else f"{role}:{label}"
        return f"{head} [{unit or _SI.get(role, '')}]" if (unit or role in _SI) else head
    if is_time(name):
        return f"time [{unit}]" if unit else "time"
    found = channel_role(name)
    if found is None:
        return text
    role, label = found
    head = role if not label else f"{role}:{label}"
    return f"{head} [{unit}]" if unit else head


def _label(text: str, role: str) -> str:
    name = split_unit(text)[0]
    return "" if name.lower() == role else re.sub(r"[\[\]:]", "_", name)


_SI = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2", "current": "A",
       "stimulus": "V", "force": "N"}


#: the mapping of the file being read (set by :func:`hid.io.readers.read` around a reader)
_CURRENT: ContextVar[dict[str, Any] | None] = ContextVar("hid_column_mapping", default=None)


@contextmanager
def reading_with(mapping: dict[str, Any] | None) -> Iterator[None]:
    """Inside the block, :func:`column_spec` and :func:`current_fs` see ``mapping``."""
    token = _CURRENT.set(mapping)
    try:
        yield
    finally:
        _CURRENT.reset(token)


def current_fs() -> float | None:
    """The sample rate the user gave for the file being read (``fs=``), or None."""
    mapping = _CURRENT.get()
    return float(mapping["fs"]) if mapping and mapping.get("fs") else None


def column_spec(text: str, where: str, extra_roles: tuple[str, ...] = ()) -> Any:
    """:func:`hid.data.validate.parse_column` of a channel name after the user's mapping
    and the common spellings (``accel_m_per_s2``, ``Time (s)``) are applied."""
    from hid.data import validate as V

    name = canonical(text, _CURRENT.get())
    try:
        return V.parse_column(name, where, extra_roles)
    except DataFormatError:
        raise UnitError(
            f"{where}: '{text}' has an unknown role; name it '<role> [unit]' or map it: ",
            Fix("mapping", repr([f"{text}=ROLE:UNIT"]), f"'{text}=ROLE:UNIT'", ""),
            f" (role one of: {', '.join(ROLES + extra_roles)})") from None
