"""The types and ranges of :func:`hid.identification.fit.fit`'s arguments, checked before
any data is read: a wrong one is a one-line :class:`~hid.errors.SchemaError` naming the
argument (from a notebook as from the command line, which words it as the flag)."""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping
from typing import Any

from hid.arguments import is_real as _real
from hid.arguments import named as _arg
from hid.errors import Fix, SchemaError

#: the actuator kinds a fit knows
ACTUATORS = ("electromagnetic", "hydraulic")
#: the largest cone area taken, m^2 (a 2 m diameter diaphragm is 3 m^2)
SD_MAX = 10.0


def check_fit_args(known: Any, band: Any, added_mass: Any, params_in: Any, actuator: Any,
                   n_starts: Any, max_nfev: Any, sd: Any, mapping: Any,
                   estimation: Any = None, names: Mapping[str, str] | None = None
                   ) -> tuple[dict | None, float | None, dict | None]:
    """Raise :class:`SchemaError` naming the first argument of the wrong type or range.

    Parameters
    ----------
    known, band, added_mass, params_in, actuator, n_starts, max_nfev, sd, mapping, estimation
        As :func:`hid.identification.fit.fit` takes them.
    names : mapping, optional
        Flat keyword -> the argument it came from (``band`` -> ``reading.band``), named
        in the error; None names the flat keywords.

    Returns
    -------
    tuple
        ``(known, sd, mapping)`` in SI and as the fit takes them: the texts with a unit
        the command line accepts (``sd="103.869 cm^2"``, ``known={"m": "8 g"}``,
        ``mapping=["x=displacement:mm"]``) converted.
    """
    from hid.io.columnmap import as_mapping
    from hid.models.params import ParameterSet

    def n(name: str) -> str:
        return (names or {}).get(name, name)

    _mapping("known", known, "known={'m': 2.275}")
    known = None if known is None else {k: _known_si(k, v) for k, v in known.items()}
    sd = _unit_text(sd, "area", "sd")
    if not isinstance(mapping, list | tuple | str | os.PathLike):   # --map's texts pass
        _mapping(n("mapping"), mapping, "mapping=['V1=stimulus:V', 'V2=displacement:mm']")
    mapping = as_mapping(mapping)
    for name, value in (known or {}).items():
        _known_value(name, value)
    _mapping(n("added_mass"), added_mass, "added_mass={'impedance_mass.csv': 0.008017}")
    _mapping(n("estimation"), estimation, "estimation={'nperseg': 1024}")
    _estimation(estimation or {}, n("estimation"))
    if band is not None:
        _band(band, n("band"))
    if params_in is not None and not isinstance(params_in, ParameterSet | str | os.PathLike):
        raise SchemaError(_arg("params_in"), f": a {type(params_in).__name__} is not a "
                          "ParameterSet or a parameter-file path")
    if actuator is not None and actuator not in ACTUATORS:
        raise SchemaError(_arg(n("actuator")), f" = {actuator!r}: use one of "
                          f"{', '.join(ACTUATORS)} (or None to take the parameter file's)")
    for name, value in (("n_starts", n_starts), ("max_nfev", max_nfev)):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
            raise SchemaError(f"{n(name)} = {value!r} must be a whole number >= 1")
    if sd is not None and not (_real(sd) and 0 < sd <= SD_MAX):
        raise SchemaError(_arg("sd"), f" = {sd!r} must be the cone area in m^2, a number > 0 "
                          f"and at most {SD_MAX:g}")
    return known, sd, mapping


def _unit_text(value: Any, quantity: str, name: str | Fix) -> Any:
    """A text with a unit (``"103.869 cm^2"``, as on the command line) in SI; anything
    else as it is (checked by the caller)."""
    if not isinstance(value, str):
        return value
    from hid.errors import UnitError
    from hid.units import parse_quantity

    try:
        return parse_quantity(value, quantity)
    except UnitError as exc:
        raise SchemaError(_arg(name) if isinstance(name, str) else name,
                          f" = {value!r}: {exc}") from None


def _known_si(name: Any, value: Any) -> Any:
    """A known value given as text: a mass with a unit for ``m``, a time for a delay,
    else a plain number (as ``--known`` takes them)."""
    if not isinstance(value, str):
        return value
    where = Fix("known", f"['{name}']", str(name), "", sep="")
    if name == "m" or (isinstance(name, str) and name.startswith("tau_")):
        return _unit_text(value, "mass" if name == "m" else "time", where)
    try:
        return float(value)
    except ValueError:
        raise SchemaError(where,
                          f" = {value!r}: not a number (SI units; a unit is read for m "
                          "and the delays tau_*)") from None


def _known_value(name: Any, value: Any) -> None:
    """A known value is a finite number in its physical range: > 0 for a mass, a force
    constant, a coil's R and L, a gain; >= 0 for a damping or a stiffness; finite for a
    delay. Unknown names are :func:`hid.identification.fit_items.known_values`'s to name."""
    from hid.models.params import EM_PARAMETERS, HYD_PARAMETERS

    spec = EM_PARAMETERS.get(name) or HYD_PARAMETERS.get(name) if isinstance(name, str) \
        else None
    where = Fix("known", f"['{name}']", str(name), "", sep="")
    if not _real(value):
        raise SchemaError(where, f" = {value!r}: not a number (SI units, e.g. ",
                          Fix("known", "{'R': 3.58}", "R=3.58", ""), ")")
    x = float(value)
    if not math.isfinite(x):
        raise SchemaError(where, f" = {x!r}: a known value must be a finite number (SI "
                          "units); leave it out to fit it")
    if spec is None:
        return
    unit, what, positive, _ = spec
    if (positive and x <= 0) or x < 0:
        rel = "> 0" if positive else ">= 0"
        raise SchemaError(where, f" = {x!r} {unit}: the {what} must be {rel}")


#: the options of the FRF estimation (:func:`hid.identification.frf_estimation.estimate_frfs`)
ESTIMATION = {"method": str, "window": str, "nperseg": numbers.Integral, "estimator": str}


def _estimation(options: Mapping, argument: str = "estimation") -> None:
    for key, value in options.items():
        if key not in ESTIMATION:
            raise SchemaError(_arg(argument), f": unknown option {key!r}; the options are "
                              f"{', '.join(ESTIMATION)}")
        kind = ESTIMATION[key]
        if not (value is None and key == "nperseg") and (
                isinstance(value, bool) or not isinstance(value, kind)):
            what = "a whole number" if key == "nperseg" else "a str"
            raise SchemaError(_arg(argument), f"['{key}'] = {value!r} must be {what}")


def _mapping(name: str, value: Any, example: str) -> None:
    if value is not None and not isinstance(value, Mapping):
        raise SchemaError(_arg(name), f": a {type(value).__name__} is not a dict (e.g. "
                          f"{example})")


def _band(band: Any, argument: str = "band") -> None:
    ok = (isinstance(band, tuple | list) and len(band) == 2 and all(_real(b) for b in band)
          and 0 <= band[0] < band[1] < math.inf)
    if not ok:
        raise SchemaError(_arg(argument), f" = {band!r} must be (LO, HI) in Hz with 0 <= LO "
                          "< HI, e.g. ", Fix("band", "(1.0, 100.0)", "1:100", text=""))
