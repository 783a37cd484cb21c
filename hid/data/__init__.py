"""The ground floor: what a lab records, held in memory, and its checks.

:mod:`~hid.data.recording` holds the data types (:class:`Channel`, :class:`Recording`,
:class:`FRF`, :class:`Session`); :mod:`~hid.data.validate` the checks every reader runs
on what it read; :mod:`~hid.data.finite` the one sanitiser of numbers written into TOML,
JSON and metadata. Every reader and writer in :mod:`hid.io`, the examples in
:mod:`hid.datasets` and the stages import these from here; this package imports only
:mod:`hid.errors`, :mod:`hid.arguments` and :mod:`hid.units` (import-linter's layers
contract in ``pyproject.toml`` keeps it so).
"""

from __future__ import annotations

from hid.data.recording import FRF, MODES, ROLES, STIMULI, Channel, Recording, Session

__all__ = ["Channel", "Recording", "FRF", "Session", "ROLES", "MODES", "STIMULI"]
