"""Records given in memory: numpy samples with their time step (and unit).

``simulate(..., ground_motion=(accel, dt))`` takes a record as a notebook holds it, as
``ground_motion="record.csv"`` takes a file; so does ``reference=(r, dt)`` for a tracking
run. The shapes: ``(values, dt)`` or ``(values, dt, unit)`` (the unit as a file's header
would write it, ``"g"``, ``"mm"``; SI without), a dict with the values under ``accel``
(``r`` for a reference), ``dt`` and optionally ``unit``, or an ``(n, 2)`` array of time (s)
and value columns. Anything else is one :class:`~hid.errors.SimulationError` naming the
argument.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from hid.arguments import named
from hid.datasets.ground_motion import GroundMotion
from hid.errors import SimulationError

#: argument -> (channel role, the dict key of the values, how the argument is written)
KINDS = {"ground_motion": ("acceleration", "accel", "(accel, dt) or (accel, dt, 'g')"),
         "reference": ("displacement", "r", "(r, dt) or (r, dt, 'mm')")}


def in_memory(spec: Any) -> GroundMotion | None:
    """The GroundMotion of an in-memory ``spec``; None for a name, a file or a GroundMotion.

    Parameters
    ----------
    spec : object
        The ``ground_motion`` argument of :func:`hid.simulation.simulate.simulate`.

    Returns
    -------
    GroundMotion or None
        The record in SI (m/s^2); None when ``spec`` is text, a path or a GroundMotion.
    """
    if isinstance(spec, GroundMotion):
        return None
    got = samples(spec, "ground_motion")
    return None if got is None else GroundMotion(got[0], got[1], "record in memory", "",
                                                  got[2])


def samples(spec: Any, argument: str) -> tuple[float, np.ndarray, str] | None:
    """``(dt, values in SI, unit given)`` of an in-memory record; None for text or a path.

    Parameters
    ----------
    spec : object
        The argument's value.
    argument : str
        ``"ground_motion"`` or ``"reference"`` (:data:`KINDS`): its role and wording.

    Returns
    -------
    tuple or None
        The step (s), the samples (SI) and the unit they were given in.
    """
    if isinstance(spec, str | os.PathLike) or type(spec).__module__.startswith("hid."):
        return None
    _, key, example = KINDS[argument]
    if isinstance(spec, Mapping):
        return _record(argument, spec.get(key), spec.get("dt"), spec.get("unit"))
    if isinstance(spec, np.ndarray) and spec.ndim == 2 and spec.shape[1] == 2:
        return _columns(argument, spec)
    if isinstance(spec, tuple | list) and len(spec) in (2, 3) and np.ndim(spec[0]) == 1:
        return _record(argument, *spec)
    if _numeric(spec) and np.ndim(spec) == 1:
        raise SimulationError(named(argument), f": an array of {len(spec)} samples needs its "
                              f"time step; give {example}")
    raise SimulationError(named(argument), f" = {type(spec).__name__} object: not a record; "
                          f"give a name, a file or {example}")


def _numeric(x: Any) -> bool:
    try:
        return np.asarray(x).dtype.kind in "biuf"
    except Exception:  # noqa: BLE001 - ragged or foreign objects
        return False


def _record(argument: str, values: Any, dt: Any, unit: Any = None
            ) -> tuple[float, np.ndarray, str]:
    role, _, example = KINDS[argument]
    if not _numeric(values) or np.ndim(values) != 1 or len(values) < 2:
        raise SimulationError(named(argument), ": the samples must be a 1-D array of at least "
                              f"two numbers; give {example}")
    if isinstance(dt, bool) or not isinstance(dt, int | float | np.number) \
            or not np.isfinite(dt) or dt <= 0:
        raise SimulationError(named(argument), f": the time step dt = {dt!r} must be a "
                              f"number of seconds > 0; give {example}")
    a = np.asarray(values, dtype=float)
    from hid.units import to_si

    if unit is not None and not isinstance(unit, str):
        raise SimulationError(named(argument), f": the unit {unit!r} must be a text such as "
                              f"{example.rsplit(', ', 1)[-1][:-1]}")
    a, si = to_si(a, unit, role, argument) if unit is not None else (a, "")
    if not np.all(np.isfinite(a)):
        k = int(np.flatnonzero(~np.isfinite(a))[0])
        raise SimulationError(named(argument), f": sample {k} is not finite")
    return float(dt), a, unit or si or ("m/s^2" if role == "acceleration" else "m")


def _columns(argument: str, table: np.ndarray) -> tuple[float, np.ndarray, str]:
    t = np.asarray(table[:, 0], dtype=float)
    steps = np.diff(t)
    if len(t) < 2 or not np.all(steps > 0) or np.ptp(steps) > 1e-6 * steps.mean():
        raise SimulationError(named(argument), ": the time column of the (n, 2) array must "
                              "rise in equal steps; give (values, dt) instead")
    return _record(argument, table[:, 1], float(steps.mean()))
