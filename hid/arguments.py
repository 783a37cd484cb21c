"""Checking a public function's arguments: the one place that says what "a number" is and
how an argument is named in a message (``kp`` from Python, ``--kp`` on the command line).

Used by :func:`hid.design.design.design`, :func:`hid.identification.fit.fit`, the option
objects of :mod:`hid.simulation.options` and
:func:`hid.simulation.simulate_transfer.simulate_transfer`.
"""

from __future__ import annotations

import numbers
from typing import Any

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
