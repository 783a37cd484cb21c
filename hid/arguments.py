"""Checking a public function's arguments: the one place that says what "a number" is and
how an argument is named in a message (``kp`` from Python, ``--kp`` on the command line).

Used by the constructors of :mod:`hid.data.recording` and :mod:`hid.models`, by
:func:`hid.design.design.design`, :func:`hid.identification.fit.fit`, the option
objects of :mod:`hid.simulation.options` and
:func:`hid.simulation.simulate_transfer.simulate_transfer`.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from hid.errors import Fix, HidError


def named(argument: str) -> Fix:
    """The argument written inline in a message, as its reader names it.

    Parameters
    ----------
    argument : str
        The Python argument (``"stiffness"``, or an option field ``"run.dt"``).

    Returns
    -------
    Fix
        ``stiffness`` from Python, ``--stiffness`` on the command line.
    """
    return Fix(argument, text="")


def is_real(value: Any) -> bool:
    """True for a real number (Python or numpy); False for a bool, a str, None..."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_pair(value: Any) -> bool:
    """True for a tuple or list of two real numbers (a range LO, HI)."""
    return isinstance(value, tuple | list) and len(value) == 2 and all(map(is_real, value))


def check_numbers(error: type[HidError], **given: Any) -> None:
    """Each argument given (not None) is a real number, or ``error`` naming it.

    Parameters
    ----------
    error : type of HidError
        The error to raise (``DesignError``, ``SimulationError``...).
    **given
        argument name -> value.
    """
    for name, value in given.items():
        if value is not None and not is_real(value):
            raise error(named(name), f" = {value!r} must be a number")


def shown(value: Any, width: int = 60) -> str:
    """``repr(value)`` cut to ``width`` characters, for a message."""
    text = " ".join(repr(value).split())
    return text if len(text) <= width else text[:width - 3] + "..."


def check_real(error: type[HidError], argument: str | Fix, value: Any, *, where: str = "",
               low: float | None = None, high: float | None = None, low_open: bool = False,
               unit: str = "", finite: bool = True) -> float:
    """``value`` as a float, if it is a real number in range; else ``error`` naming it.

    Parameters
    ----------
    error : type of HidError
        The error to raise.
    argument : str or Fix
        The argument's name: a str for a constructor's field (``"fs"``), :func:`named`
        for a verb's argument (worded ``--dt`` on the command line).
    value : Any
        What was given.
    where : str, optional
        What the argument belongs to, before it (``"recording 'r': "``).
    low, high : float, optional
        The allowed range (inclusive; ``low_open``: ``value > low``).
    unit : str, optional
        The unit, named in the message (``"Hz"``).
    finite : bool, default True
        Refuse NaN and infinities.

    Returns
    -------
    float
        The value.
    """
    lo = "" if low is None else (f"> {low:g}" if low_open else f">= {low:g}")
    hi = "" if high is None else f"<= {high:g}"
    allowed = " and ".join(w for w in (("finite" if finite else ""), lo, hi) if w)
    what = f"a number{' in ' + unit if unit else ''}{', ' + allowed if allowed else ''}"
    if not is_real(value):
        raise error(where, argument, f" = {shown(value)}: a {type(value).__name__} is "
                    f"not {what}")
    x = float(value)
    bad = (finite and not math.isfinite(x)) or math.isnan(x) or \
        (low is not None and (x <= low if low_open else x < low)) or \
        (high is not None and x > high)
    if bad:
        raise error(where, argument, f" = {x!r} must be {what}")
    return x


def check_text(error: type[HidError], argument: str | Fix, value: Any, *, where: str = "",
               choices: tuple[str, ...] | list[str] | None = None) -> str:
    """``value`` if it is a str (one of ``choices`` when given); else ``error`` naming it."""
    if not isinstance(value, str):
        allowed = f"one of {', '.join(choices)}" if choices else "a str"
        raise error(where, argument, f" = {shown(value)}: a {type(value).__name__} is "
                    f"not {allowed}")
    if choices is not None and value not in choices:
        raise error(where, argument, f" = {value!r} is not one of {', '.join(choices)}")
    return value


def check_array(error: type[HidError], argument: str | Fix, value: Any, *, where: str = "",
                ndim: int | None = 1, kind: type = float) -> np.ndarray:
    """``value`` as a numpy array of ``kind`` (float or complex) with ``ndim`` dimensions;
    else ``error`` naming it (a str, a dict or text in a list is not numbers)."""
    what = f"{'a 1-D array' if ndim == 1 else 'an array'} of numbers"
    if isinstance(value, str | bytes | dict | set) or value is None:
        raise error(where, argument, f" = {shown(value)}: a {type(value).__name__} is "
                    f"not {what}")
    try:
        arr = np.asarray(value, dtype=kind)
    except (TypeError, ValueError, OverflowError):
        raise error(where, argument, f" = {shown(value)} is not {what} (it holds "
                    "something that is not a number)") from None
    if ndim is not None and arr.ndim != ndim:
        raise error(where, argument, f": an array of shape {arr.shape} is not {what}")
    return arr


def check_mapping(error: type[HidError], argument: str | Fix, value: Any, *,
                  numbers: bool = False) -> dict:
    """``value`` as a dict (None: empty), or ``error`` naming it; with ``numbers`` every
    value is a finite real number too."""
    from collections.abc import Mapping

    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise error(argument, f" = {shown(value)}: a {type(value).__name__} is not a dict")
    for key, item in value.items():
        if numbers and not (is_real(item) and math.isfinite(item)):
            raise error(argument, f"[{key!r}] = {shown(item)} must be a finite number")
    return dict(value)
