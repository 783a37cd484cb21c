"""The ``hid.plant/1`` file: a fitted generic plant (second-order) in SI, as TOML.

::

    schema = "hid.plant/1"
    plant = "second-order"
    output = "displacement"
    data = "frf"
    [parameters.fn]
    value = 12.3
    std = 0.01
    unit = "Hz"
    ci95 = [12.28, 12.32]
    status = "estimated"

A parameter the data did not determine (the gain of a free decay) has status
``"not measured"`` and no value.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from hid.io.fileio import write_text_atomic
from hid.io.tomldoc import check_schema, load_toml

SCHEMA = "hid.plant/1"


def _clean(obj: Any) -> Any:
    """TOML has no null: drop None entries (recursively)."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    return obj


def write_plant(doc: dict[str, Any], path: str | os.PathLike, force: bool = False) -> Path:
    """Write a ``hid.plant/1`` document atomically (no overwrite without ``force``)."""
    import tomli_w

    return write_text_atomic(path, tomli_w.dumps(_clean({**doc, "schema": SCHEMA})), force)


def read_plant(path: str | os.PathLike) -> dict[str, Any]:
    """The ``hid.plant/1`` document of ``path`` (schema checked)."""
    doc = load_toml(path, "plant file")
    check_schema(doc, SCHEMA, str(path))
    return doc
