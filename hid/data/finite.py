"""One sanitiser for what hid writes into TOML, JSON and metadata: :func:`clean`.

Every format calls it with its own policy for non-finite numbers, because the formats
differ (see :mod:`hid.io`): parameter files write ``"nan"`` text, design files drop the
entry, JSON results write ``null``, recording metadata keeps the number.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from hid.errors import worded

#: what :func:`clean` does with a NaN or an infinity
NONFINITE = ("text", "drop", "null", "keep")

Policy = Literal["text", "drop", "null", "keep"]

_DROP = object()


def clean(value: Any, nonfinite: Policy = "keep", other: Literal["keep", "str"] = "keep"
          ) -> Any:
    """A copy of ``value`` that TOML or JSON can hold: numpy to Python, keys to str.

    Parameters
    ----------
    value : Any
        A dict, list, tuple, numpy array or scalar, nested as deep as needed.
    nonfinite : {"keep", "text", "drop", "null"}, optional
        What a NaN or infinite float (Python or numpy) becomes:

        * ``"text"``: the text ``"nan"``, ``"inf"`` or ``"-inf"``; None is dropped from
          tables and arrays (TOML has no null) -- parameter files;
        * ``"drop"``: a table entry that is None or non-finite is dropped (an absent key
          means "not available"); inside an array the item stays, so positions keep their
          meaning -- design files;
        * ``"null"``: None -- JSON results;
        * ``"keep"``: the number itself (JSON ``NaN``) -- recording metadata.
    other : {"keep", "str"}, optional
        What a value of any other type (not dict, list, tuple, array, number, str, bool
        or None) becomes: itself, or its ``str()``.

    Returns
    -------
    Any
        The cleaned copy (dicts, lists and Python scalars only).
    """
    if nonfinite not in NONFINITE:
        raise ValueError(f"nonfinite={nonfinite!r}: use one of {', '.join(NONFINITE)}")
    return _clean(value, nonfinite, other, in_table=False)


def _clean(v: Any, policy: str, other: str, in_table: bool) -> Any:
    if isinstance(v, dict):
        out = {}
        for k, x in v.items():
            x = _clean(x, policy, other, in_table=True)
            if x is not _DROP:
                out[str(k)] = x
        return out
    if isinstance(v, list | tuple | np.ndarray):
        items = (_clean(x, policy, other, in_table=False) for x in
                 (v.tolist() if isinstance(v, np.ndarray) else v))
        return [x for x in items if x is not _DROP]
    if isinstance(v, str) and type(v) is not str:   # an Advice: in the writer's words
        return worded(v)
    if isinstance(v, np.generic):
        v = v.item()
    if v is None:
        return _DROP if policy == "text" or (policy == "drop" and in_table) else None
    if isinstance(v, float) and not math.isfinite(v):
        if policy == "text":
            return str(v)
        if policy == "null":
            return None
        if policy == "drop" and in_table:
            return _DROP
        return v
    if other == "str" and not isinstance(v, str | int | float | bool):
        return str(v)
    return v
