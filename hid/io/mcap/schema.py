"""The names, schema text and metadata records of the ``hid.session/1`` MCAP layout.

The ros2msg schema text of a recording block and of an FRF, the ros2msg field names made
from channel names, and the JSON metadata records that carry their own CRC32 (see
:mod:`hid.io.mcap` for the whole layout).
"""

from __future__ import annotations

import json
import re
import zlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hid.data.finite import clean
from hid.errors import DataFormatError

FORMAT = "hid.session/1"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
MAGIC = b"\x89MCAP0\r\n"
#: the writer named in every file's provenance; a stable identifier, kept as it was
#: before the module moved to hid.io so old and new files record the same writer
WRITER_ID = "hid.datasets.mcap_io"
FRF_FIELDS = ("freq_hz", "real", "imag", "coherence", "variance")
FRF_SCHEMA = "hid_msgs/msg/FRF"


def _default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"metadata value of type {type(obj).__name__} cannot be stored")


def json_record(obj: Any, **keys: str) -> dict[str, str]:
    try:
        # through the one sanitiser: an Advice in the writer's words (flags from the CLI)
        text = json.dumps(clean(obj, "keep"), default=_default, sort_keys=True)
    except (TypeError, ValueError) as exc:
        what = keys.get("name", "session")
        raise DataFormatError(f"metadata of '{what}' cannot be stored ({exc}); use numbers, "
                              "strings, lists and dicts") from None
    return {**keys, "json": text, "crc32": str(zlib.crc32(text.encode()))}


def json_load(rec: Mapping[str, str], where: str) -> Any:
    text = rec.get("json")
    if text is None or rec.get("crc32") != str(zlib.crc32(text.encode())):
        raise DataFormatError(f"{where}: metadata record is corrupted (CRC mismatch)")
    return json.loads(text)


def field_name(name: str, taken: set[str]) -> str:
    """A ros2msg field identifier for a channel name, unique within ``taken``."""
    base = re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_") or "channel"
    if not base[0].isalpha():
        base = "ch_" + base
    out, i = base, 2
    while out in taken or out in ("t0", "dt", "first_sample"):
        out, i = f"{base}_{i}", i + 1
    taken.add(out)
    return out


def block_schema(fields: Sequence[str], header: dict[str, Any]) -> bytes:
    lines = [f"# hid recording block of '{header['name']}' ({header['mode']} mode, "
             f"{header['stimulus']}, fs {header['fs']} Hz); values in SI",
             "float64 t0  # time of the first sample (s)",
             "float64 dt  # sample interval (s)",
             "uint64 first_sample  # index of the first sample in the recording"]
    for f, ch in zip(fields, header["channels"], strict=True):
        lines.append(f"float64[] {f}  # {ch['role']} [{ch['unit']}]")
    return ("\n".join(lines) + "\n").encode()


def frf_schema() -> bytes:
    return ("# hid measured FRF: output/input in SI; coherence, variance empty if unknown\n"
            + "".join(f"float64[] {f}\n" for f in FRF_FIELDS)).encode()
