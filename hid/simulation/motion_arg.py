"""A ground motion given in memory: numpy samples with their time step (and unit).

``simulate(..., ground_motion=(accel, dt))`` takes a record as a notebook holds it, as
``ground_motion="record.csv"`` takes a file: ``(accel, dt)`` or ``(accel, dt, unit)``
(the unit as a file's header would write it, ``"g"``, ``"mm/s^2"``; m/s^2 without),
a dict with ``accel``, ``dt`` and optionally ``unit``, or an ``(n, 2)`` array of time
(s) and acceleration (m/s^2) columns. Anything else is one
:class:`~hid.errors.SimulationError` naming ``ground_motion``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from hid.arguments import named
from hid.datasets.ground_motion import GroundMotion
from hid.errors import SimulationError

#: how the argument is written, for the messages
EXAMPLE = "(accel, dt) or (accel, dt, 'g'), e.g. ground_motion=(a, 0.01)"


def in_memory(spec: Any) -> GroundMotion | None:
    """The GroundMotion of an in-memory ``spec``; None for a name, a file or a GroundMotion.

    Parameters
    ----------
    spec : object
        The ``ground_motion`` argument of :func:`hid.simulation.simulate.simulate`.

    Returns
    -------
    GroundMotion or None
        The record in SI; None when ``spec`` is text, a path or already a GroundMotion.
    """
    if isinstance(spec, str | os.PathLike | GroundMotion):
        return None
    if isinstance(spec, Mapping):
        return _record(spec.get("accel"), spec.get("dt"), spec.get("unit"))
    if isinstance(spec, np.ndarray) and spec.ndim == 2 and spec.shape[1] == 2:
        return _columns(spec)
    if isinstance(spec, tuple | list) and len(spec) in (2, 3) and np.ndim(spec[0]) == 1:
        return _record(*spec)
    if _numeric(spec) and np.ndim(spec) == 1:
        raise SimulationError(named("ground_motion"), f": an array of {len(spec)} samples "
                              f"needs its time step; give {EXAMPLE}")
    raise SimulationError(named("ground_motion"), f" = {type(spec).__name__} object: not a "
                          f"ground motion; give a name, a file, a GroundMotion or {EXAMPLE}")


def _numeric(x: Any) -> bool:
    try:
        return np.asarray(x).dtype.kind in "biuf"
    except Exception:  # noqa: BLE001 - ragged or foreign objects
        return False


def _record(accel: Any, dt: Any, unit: Any = None) -> GroundMotion:
    if not _numeric(accel) or np.ndim(accel) != 1 or len(accel) < 2:
        raise SimulationError(named("ground_motion"), ": the acceleration must be a 1-D array "
                              f"of at least two numbers; give {EXAMPLE}")
    if isinstance(dt, bool) or not isinstance(dt, int | float | np.number) \
            or not np.isfinite(dt) or dt <= 0:
        raise SimulationError(named("ground_motion"), f": the time step dt = {dt!r} must be a "
                              f"number of seconds > 0; give {EXAMPLE}")
    a = np.asarray(accel, dtype=float)
    shown = "m/s^2"
    if unit is not None:
        from hid.units import to_si

        if not isinstance(unit, str):
            raise SimulationError(named("ground_motion"), f": the unit {unit!r} must be a "
                                  "text such as 'g' or 'm/s^2'")
        a, _ = to_si(a, unit, "acceleration", "ground_motion")
        shown = unit
    if not np.all(np.isfinite(a)):
        k = int(np.flatnonzero(~np.isfinite(a))[0])
        raise SimulationError(named("ground_motion"), f": sample {k} is not finite")
    return GroundMotion(float(dt), a, "record in memory", "", shown)


def _columns(table: np.ndarray) -> GroundMotion:
    t = np.asarray(table[:, 0], dtype=float)
    steps = np.diff(t)
    if len(t) < 2 or not np.all(steps > 0) or np.ptp(steps) > 1e-6 * steps.mean():
        raise SimulationError(named("ground_motion"), ": the time column of the (n, 2) array "
                              "must rise in equal steps; give (accel, dt) instead")
    return _record(table[:, 1], float(steps.mean()))
