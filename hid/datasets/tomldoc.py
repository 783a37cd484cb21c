"""Reading hid's TOML documents: the file, its ``schema`` key and its allowed keys.

The parameter (``hid.params/1``) and structure (``hid.structure/1``) files share these
checks, so a missing file, broken TOML, a foreign schema or a misspelt key gives the
same one-line :class:`~hid.errors.SchemaError` naming the file and the fix.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from hid.errors import SchemaError


def load_toml(path: str | os.PathLike, kind: str) -> dict[str, Any]:
    """Parse the TOML file ``path``; ``kind`` names it in errors ("parameter file")."""
    p = Path(path)
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SchemaError(f"{p}: no such {kind}") from None
    except UnicodeDecodeError:
        raise SchemaError(f"{p}: is a binary file, not a {kind} (a TOML text file)") from None
    except tomllib.TOMLDecodeError as exc:
        raise SchemaError(f"{p}: not valid TOML ({exc}); fix the syntax") from None


def check_schema(doc: Mapping[str, Any], schema: str, where: str) -> None:
    """Raise :class:`SchemaError` unless ``doc["schema"]`` is ``schema``."""
    got = doc.get("schema")
    if got != schema:
        raise SchemaError(f"{where}: schema is {got!r}; this hid reads {schema!r}")


def check_keys(doc: Mapping[str, Any], allowed: Iterable[str], where: str) -> None:
    """Raise :class:`SchemaError` naming every key of ``doc`` not in ``allowed``."""
    allowed = set(allowed)
    extra = set(doc) - allowed
    if extra:
        raise SchemaError(f"{where}: unknown key(s) {', '.join(sorted(extra))}; "
                          f"allowed: {', '.join(sorted(allowed))}")
