"""The gains a simulation takes from a design file (``hid.design/1`` TOML).

Uses :func:`hid.design.designfile.read_design` when that module exists; otherwise reads
the TOML itself. Keys looked for (top level first, then the tables ``controller``,
``recommendation``, ``inputs``, ``provenance``): ``scheme``, ``kp``, ``ki``, ``kd``,
``k_i`` (I-modification stiffness; also ``K_I``), ``error_factor``, and
``params_sha256``, which must equal the sha256 of the parameter file being simulated.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

from hid.errors import SchemaError

SCHEMA = "hid.design/1"
TABLES = ("controller", "recommendation", "gains", "inputs", "provenance")
ALIASES = {"k_i": ("k_i", "K_I", "ki_mod", "imod_stiffness"), "kp": ("kp", "Kp"),
           "scheme": ("scheme",), "ki": ("ki",), "kd": ("kd",),
           "error_factor": ("error_factor", "stiffness_error"),
           "params_sha256": ("params_sha256",)}


def _find(doc: dict[str, Any], names: tuple[str, ...]) -> Any:
    for n in names:
        if n in doc and not isinstance(doc[n], dict):
            return doc[n]
    for t in TABLES:
        sub = doc.get(t)
        if isinstance(sub, dict):
            for n in names:
                if n in sub and not isinstance(sub[n], dict):
                    return sub[n]
    return None


def _read_doc(p: Path) -> dict[str, Any]:
    try:
        from hid.design import designfile  # type: ignore[attr-defined]

        d = designfile.read_design(p)
        doc = d.to_dict() if hasattr(d, "to_dict") else d
        if isinstance(doc, dict):
            return doc
    except ImportError:
        pass
    except AttributeError:
        pass
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SchemaError(f"{p}: no such design file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SchemaError(f"{p}: not valid TOML ({exc})") from None
    if doc.get("schema") != SCHEMA:
        raise SchemaError(f"{p}: schema is {doc.get('schema')!r}; expected {SCHEMA!r}")
    return doc


def read_design_gains(path: str | os.PathLike, params_sha: str | None) -> dict[str, Any]:
    """{scheme, kp, ki, kd, k_i, error_factor} present in the file; checks the params hash."""
    p = Path(path)
    doc = _read_doc(p)
    out = {k: v for k, names in ALIASES.items() if (v := _find(doc, names)) is not None}
    want = out.pop("params_sha256", None)
    if params_sha is not None and want is not None and str(want) != params_sha:
        raise SchemaError(f"{p}: this design was made for another parameter file (params_sha256 "
                          f"{str(want)[:12]}..., the given file is {params_sha[:12]}...); "
                          "re-run hid design on this parameter file")
    for k in ("kp", "ki", "kd", "k_i", "error_factor"):
        if k in out:
            try:
                out[k] = float(out[k])
            except (TypeError, ValueError):
                raise SchemaError(f"{p}: {k} = {out[k]!r} is not a number") from None
    return out
