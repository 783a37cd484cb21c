"""Plain JSON values from a result's dictionary: what ``json.dumps(result.to_dict())`` needs.

A leaf module (numpy is looked up, never imported: a numpy value can only exist if numpy
was imported). The choices, the same as the command line's ``--json``:

- numpy scalars become Python numbers and bools, numpy arrays nested lists;
- a float that is NaN or infinite becomes ``None`` (JSON ``null``): strict JSON has no
  NaN, and ``null`` is how the results say "none" (an infinite gain limit is "no limit");
- a complex number becomes ``{"re": ..., "im": ...}``;
- tuples and sets become lists (sets sorted), mapping keys strings;
- a path becomes its text, an :class:`~hid.errors.Advice` its (Python) text;
- an object with its own ``to_dict()`` is replaced by it; anything else by ``str()``.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Mapping
from typing import Any


def jsonable(obj: Any, text: Callable[[str], str] = str) -> Any:
    """``obj`` with every value a plain JSON value (see the module doc for the choices).

    Parameters
    ----------
    obj : object
        A result's dictionary (or any value in one).
    text : callable, default str
        How a ``str`` subclass (an :class:`~hid.errors.Advice`) becomes text: its Python
        wording by default; the command line passes its own (the flags' wording).

    Returns
    -------
    object
        None, bool, int, float (finite), str, list or dict of str to those;
        ``json.dumps`` takes it with ``allow_nan=False``.
    """
    if obj is None or type(obj) in (bool, str):
        return obj
    if isinstance(obj, str):   # Advice and other str subclasses: their text
        return text(obj)
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, complex):
        return {"re": jsonable(obj.real, text), "im": jsonable(obj.imag, text)}
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v, text) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v, text) for v in obj]
    if isinstance(obj, set | frozenset):
        return [jsonable(v, text) for v in sorted(obj, key=str)]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    np = sys.modules.get("numpy")
    if np is not None:
        if isinstance(obj, np.ndarray):
            return jsonable(obj.tolist(), text)
        if isinstance(obj, np.generic):
            return jsonable(obj.item(), text)
    to_dict = getattr(obj, "to_dict", None)
    if callable(to_dict):
        return jsonable(to_dict(), text)
    return str(obj)
