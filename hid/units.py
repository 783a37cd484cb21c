"""Units at the file boundary.

hid computes in SI. Readers call :func:`to_si` with the unit a file states; the
original unit is kept in the channel's metadata. An unknown unit raises
:class:`~hid.errors.UnitError` naming the column and the accepted units.
"""

from __future__ import annotations

import math
import re
from typing import Any

from hid.errors import UnitError

#: a number (optionally with exponent, or inf/nan to reject them clearly) and a unit
_QUANTITY = re.compile(
    r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:inf|nan))\s*(.*?)\s*$",
    re.IGNORECASE)

G0 = 9.80665  # m/s^2, standard gravity
INCH = 0.0254  # m
LBF = 4.4482216152605  # N

#: quantity -> (SI unit, {accepted unit spelling: factor to SI})
QUANTITIES: dict[str, tuple[str, dict[str, float]]] = {
    "length": ("m", {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6,
                     "in": INCH, "inch": INCH, "cm": 1e-2}),
    "velocity": ("m/s", {"m/s": 1.0, "mm/s": 1e-3, "in/s": INCH, "um/s": 1e-6,
                         "µm/s": 1e-6}),
    "acceleration": ("m/s^2", {"m/s^2": 1.0, "m/s²": 1.0, "m/s2": 1.0, "g": G0,
                               "mm/s^2": 1e-3, "mm/s²": 1e-3, "in/s^2": INCH,
                               "in/s²": INCH}),
    "voltage": ("V", {"V": 1.0, "mV": 1e-3, "v": 1.0, "mv": 1e-3}),
    "current": ("A", {"A": 1.0, "mA": 1e-3, "a": 1.0, "ma": 1e-3}),
    "force": ("N", {"N": 1.0, "kN": 1e3, "lbf": LBF, "lb": LBF, "mN": 1e-3}),
    "frequency": ("Hz", {"Hz": 1.0, "hz": 1.0, "kHz": 1e3, "rad/s": 1.0 / (2 * 3.141592653589793)}),
    "time": ("s", {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6}),
    "mass": ("kg", {"kg": 1.0, "g": 1e-3, "gram": 1e-3, "grams": 1e-3, "lb": 0.45359237}),
    "area": ("m^2", {"m^2": 1.0, "m2": 1.0, "m²": 1.0, "cm^2": 1e-4, "cm2": 1e-4,
                     "cm²": 1e-4, "mm^2": 1e-6, "mm2": 1e-6, "mm²": 1e-6,
                     "in^2": INCH ** 2, "in2": INCH ** 2, "sq in": INCH ** 2}),
}

#: channel role -> quantities allowed for it (the stimulus is a command voltage; in
#: current mode labs often write it in amperes of requested current)
ROLE_QUANTITIES: dict[str, tuple[str, ...]] = {
    "stimulus": ("voltage", "current"),
    "displacement": ("length",),
    "velocity": ("velocity",),
    "acceleration": ("acceleration",),
    "current": ("current", "voltage"),
    "force": ("force",),
    "voltage": ("voltage",),
}


def accepted_units(role: str) -> list[str]:
    """The unit spellings accepted for a channel role."""
    names: list[str] = []
    for q in ROLE_QUANTITIES.get(role, ()):
        names.extend(QUANTITIES[q][1])
    return names


def unit_factor(unit: str, role: str, where: str = "") -> tuple[float, str]:
    """Return ``(factor, si_unit)`` converting ``unit`` for a channel of ``role`` to SI.

    ``where`` names the place (file and column) for the error message.
    """
    u = unit.strip()
    for q in ROLE_QUANTITIES.get(role, ()):
        si, table = QUANTITIES[q]
        if u in table:
            return table[u], si
    loc = where + ": " if where else ""
    raise UnitError(loc + f"unit '{unit}' is not accepted for a {role} channel; "
                    f"use one of: {', '.join(accepted_units(role))}")


def quantity_factor(unit: str, quantity: str, where: str = "") -> float:
    """Factor converting ``unit`` of ``quantity`` (e.g. 'mass') to SI."""
    si, table = QUANTITIES[quantity]
    u = unit.strip()
    if u in table:
        return table[u]
    loc = where + ": " if where else ""
    raise UnitError(loc + f"unit '{unit}' is not a {quantity} unit; use one of: "
                    f"{', '.join(table)}")


def parse_quantity(text: str, quantity: str, where: str = "") -> float:
    """Parse ``"8.017 g"`` or ``"8.017g"`` into SI (kg for mass). A bare number is SI."""
    match = _QUANTITY.match(str(text))
    if match is None:
        loc = where + ": " if where else ""
        raise UnitError(loc + f"cannot read a number from '{text}' (write e.g. '8.017 g')")
    value = float(match.group(1))
    if not math.isfinite(value):
        loc = where + ": " if where else ""
        raise UnitError(loc + f"'{text}' is not a finite number")
    unit = match.group(2).strip()
    return value * quantity_factor(unit, quantity, where) if unit else value


def to_si(values: Any, unit: str, role: str, where: str = "") -> tuple[Any, str]:
    """Convert ``values`` given in ``unit`` for a channel ``role``; return (values, si_unit)."""
    factor, si = unit_factor(unit, role, where)
    return values * factor, si
