"""Every file format hid reads or writes, in one package.

Recordings: :mod:`~hid.io.csv_io`, :mod:`~hid.io.lvm_io`, :mod:`~hid.io.tdms_io`,
:mod:`~hid.io.uff_io` (UFF58), :mod:`~hid.io.mat_io`, :mod:`~hid.io.frf_io` (FRF CSV and
ZMA), :mod:`~hid.io.impedance_text` (REW, ARTA, LIMP, DATS, Klippel) and
:mod:`~hid.io.mcap` (the native ``hid.session/1`` MCAP), all reached through
:func:`~hid.io.readers.read` / :func:`~hid.io.readers.read_many`; the formats are listed
once, in :mod:`~hid.io.formats`. Column names in the lab's own spelling are read by
:mod:`~hid.io.headers`, and the user's ``mapping`` / ``fs`` by :mod:`~hid.io.columnmap`.
TOML documents:
:mod:`~hid.io.paramfile` (parameters), :mod:`~hid.io.structfile` (structures),
:mod:`~hid.io.designfile` (designs), :mod:`~hid.io.transferfile` (transfer systems),
with the shared helpers in :mod:`~hid.io.tomldoc`.
Run files: :mod:`~hid.io.runfile` (a simulation result as MCAP/CSV). Safe output:
:mod:`~hid.io.fileio` (atomic writes, no overwrite without ``force``;
:func:`~hid.io.fileio.check_output` refuses a bad output path before any work).

One helper each: every file hid writes goes through :mod:`~hid.io.fileio`
(:func:`~hid.io.fileio.atomic_output`, :func:`~hid.io.fileio.write_text_atomic`,
:func:`~hid.io.fileio.atomic_dir`: a temporary file moved into place, no overwrite
without ``force``), and the TOML documents are loaded and checked by
:mod:`~hid.io.tomldoc` (:func:`~hid.io.tomldoc.load_toml`,
:func:`~hid.io.tomldoc.check_schema`, :func:`~hid.io.tomldoc.check_keys`); the
other TOML files hid reads (the MAT channel map, the vRTHS benchmark definition and its
transfer-system and controller files, the report's input check) are parsed by the same
:func:`~hid.io.tomldoc.load_toml`, so a BOM, a Latin-1 file or broken TOML is handled
alike everywhere.

Non-finite numbers go through one sanitiser, :func:`hid.data.finite.clean` (numpy to
Python, keys to text), with one policy per format because the formats differ:

* parameter files (:func:`hid.io.paramfile.params_to_toml`, policy ``"text"``): a NaN or
  infinite *summary* value becomes the text ``"nan"``/``"inf"`` (the summary is free
  diagnostics, kept readable; parameter values themselves must be finite);
* design files (:func:`hid.io.designfile.design_to_dict`, ``"drop"``): a non-finite
  entry is dropped, because an absent key means "not available" to the reader
  (``DesignFile.limits.get``) and TOML has no null;
* vRTHS results (JSON, :mod:`hid.simulation.vrths_result`, ``"null"``): ``null``,
  because JSON has null but no NaN, and the tables print it as a dash;
* metadata stored in CSV/MCAP recordings (:func:`hid.data.recording.plain`,
  ``"keep"``): non-finite floats kept, as JSON ``NaN``; other objects as text.

The submodules are imported on first use (PEP 562), so ``import hid.io`` stays light.
Module names keep their ``_io`` suffix so none shadows a standard-library module
(``csv``, ``json``, ``io``) used inside the package.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: public name -> (module, attribute): imported on first access
_LAZY: dict[str, tuple[str, str]] = {
    "read": ("hid.io.readers", "read"),
    "read_many": ("hid.io.readers", "read_many"),
    "read_session": ("hid.io.mcap", "read_session"),
    "write_session": ("hid.io.mcap", "write_session"),
    "read_params": ("hid.io.paramfile", "read_params"),
    "write_params": ("hid.io.paramfile", "write_params"),
    "read_structure": ("hid.io.structfile", "read_structure"),
    "read_design": ("hid.io.designfile", "read_design"),
    "write_design": ("hid.io.designfile", "write_design"),
    "write_result": ("hid.io.runfile", "write_result"),
    "atomic_output": ("hid.io.fileio", "atomic_output"),
    "write_text_atomic": ("hid.io.fileio", "write_text_atomic"),
}

if TYPE_CHECKING:
    from hid.io.designfile import read_design, write_design
    from hid.io.fileio import atomic_output, write_text_atomic
    from hid.io.mcap import read_session, write_session
    from hid.io.paramfile import read_params, write_params
    from hid.io.readers import read, read_many
    from hid.io.runfile import write_result
    from hid.io.structfile import read_structure

__all__ = ["read", "read_many", "read_session", "write_session", "read_params",
           "write_params", "read_structure", "read_design", "write_design", "write_result",
           "atomic_output", "write_text_atomic"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hid.io' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
