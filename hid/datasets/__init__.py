"""Bundled examples and synthetic lab data, and the readers that load them.

The in-memory data types (``Recording``, ``Session``, ``FRF``) live in :mod:`hid.data`.
:func:`read` reads any recording file; :func:`read_params`, :func:`write_params` and
:func:`read_structure` the parameter and structure files. They are imported on first
use, so ``import hid.datasets`` stays light.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hid.data.recording import Session
    from hid.datasets.ground_motion import GroundMotion
    from hid.io.paramfile import read_params, write_params
    from hid.io.readers import read
    from hid.io.structfile import read_structure
    from hid.models.params import ParameterSet
    from hid.models.structure import Structure

EXAMPLES_DIR = Path(__file__).resolve().parent / "examples"

__all__ = ["EXAMPLES_DIR", "example_session", "example_session_path", "example_params",
           "example_params_path", "example_structure", "example_structure_path", "el_centro",
           "el_centro_path", "read", "read_params", "write_params", "read_structure"]

#: public name -> module: imported on first access (PEP 562)
_LAZY = {"read": "hid.io.readers", "read_params": "hid.io.paramfile",
         "write_params": "hid.io.paramfile", "read_structure": "hid.io.structfile"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hid.datasets' has no attribute {name!r}")


def example_session_path() -> Path:
    """Path of the bundled synthetic example session (MCAP).

    Returns
    -------
    pathlib.Path
        The MCAP file (read it with :func:`example_session` or :func:`read`).
    """
    return EXAMPLES_DIR / "example_session.mcap"


def example_session() -> Session:
    """The bundled synthetic example session (thesis parameters; see examples/build.py).

    Returns
    -------
    Session
        Its recordings, in SI units.
    """
    from hid.io.mcap import read_session

    return read_session(example_session_path())


def example_params_path() -> Path:
    """Path of the parameter file that generated the example session.

    Returns
    -------
    pathlib.Path
        The parameter file (TOML).
    """
    return EXAMPLES_DIR / "example_params.toml"


def example_params() -> ParameterSet:
    """The parameter set that generated the example session (thesis chapter 5 values).

    Returns
    -------
    ParameterSet
        As read by :func:`read_params`.
    """
    from hid.io.paramfile import read_params

    return read_params(example_params_path())


def example_structure_path() -> Path:
    """Path of the bundled structure file (thesis Fig. 7.1 3-DOF, experiment 3).

    Returns
    -------
    pathlib.Path
        The structure file (TOML).
    """
    return EXAMPLES_DIR / "structure.toml"


def example_structure() -> Structure:
    """The bundled 3-DOF structure of thesis Fig. 7.1 (experiment 3).

    Returns
    -------
    Structure
        As read by :func:`read_structure`.
    """
    from hid.io.structfile import read_structure

    return read_structure(example_structure_path())


def el_centro_path() -> Path:
    """Path of the bundled El Centro 1940 N-S CSV (its provenance note is beside it).

    Returns
    -------
    pathlib.Path
        The CSV file of ground accelerations.
    """
    return EXAMPLES_DIR / "elcentro_1940_ns.csv"


def el_centro() -> GroundMotion:
    """El Centro 1940 N-S ground acceleration in m/s^2 (g = 9.80665).

    Returns
    -------
    GroundMotion
        The record (dt 0.02 s, m/s^2) with its provenance in ``metadata``.
    """
    from hid.datasets.ground_motion import el_centro as _el_centro

    return _el_centro()
