"""What a report is made from: classify input files and follow their provenance.

A parameter file's ``[provenance]`` lists the files it was fitted from with their
sha256; a design file names its parameter file; a run names both. The report re-reads
those files (when they still exist), says so when a hash changed, and never refits.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hid.errors import DataFormatError
from hid.io.fileio import sha256_file

KINDS = ("params", "design", "structure", "session", "run", "benchmark", "data")


@dataclass
class InputFile:
    """One input: its path, kind and (after :func:`load`) what it holds."""

    path: Path
    kind: str
    notes: list[str] = field(default_factory=list)
    mapping: Any = None   #: a data file's column roles and sample rate (hid.read's)


def _toml_schema(p: Path) -> str:
    from hid.io.tomldoc import load_toml

    return str(load_toml(p, "TOML file", DataFormatError).get("schema", ""))


def _mcap_is_run(p: Path) -> bool:
    """True for a run MCAP of hid simulate (its session metadata holds 'hid.simulation')."""
    from hid.io.mcap import read_index

    return "hid.simulation" in read_index(p).metadata


def _is_benchmark(p: Path) -> bool:
    """True for a result file of hid benchmark (its schema is in the first bytes)."""
    with open(p, "rb") as fh:
        head = fh.read(200)
    return b'"hid.benchmark-result/1"' in head


def classify(path: str | os.PathLike) -> InputFile:
    """Decide what an input file is from its suffix and schema/format record."""
    p = Path(path)
    if not p.exists():
        raise DataFormatError(f"{p}: no such file; check the path")
    if p.is_dir():
        raise DataFormatError(f"{p}: is a directory; pass the files inside it")
    suffix = p.suffix.lower()
    if suffix == ".toml":
        schema = _toml_schema(p)
        kinds = {"hid.params/1": "params", "hid.design/1": "design",
                 "hid.structure/1": "structure"}
        if schema not in kinds:
            raise DataFormatError(f"{p}: schema {schema!r} is not one a report reads "
                                  f"({', '.join(kinds)})")
        return InputFile(p, kinds[schema])
    if suffix == ".json" and _is_benchmark(p):
        return InputFile(p, "benchmark")
    if suffix == ".mcap":
        return InputFile(p, "run" if _mcap_is_run(p) else "session")
    return InputFile(p, "data")


def provenance_inputs(prov: dict[str, Any]) -> list[dict[str, str]]:
    """The ``inputs`` of a provenance table as ``[{"path", "sha256"}]`` (tolerant of shape)."""
    raw = prov.get("inputs", prov.get("files", []))
    out: list[dict[str, str]] = []
    if isinstance(raw, dict):
        raw = [{"path": k, **(v if isinstance(v, dict) else {"sha256": v})} for k, v in
               raw.items()]
    for item in raw if isinstance(raw, list) else []:
        if isinstance(item, str):
            out.append({"path": item, "sha256": ""})
        elif isinstance(item, dict) and ("path" in item or "file" in item):
            out.append({"path": str(item.get("path", item.get("file"))),
                        "sha256": str(item.get("sha256", ""))})
    return out


def locate(name: str, relative_to: Path) -> Path | None:
    """A provenance path as written, or relative to the referring file's folder."""
    p = Path(name)
    for cand in ([p] if p.is_absolute() else [relative_to.parent / p, p,
                                               relative_to.parent / p.name]):
        if cand.exists():
            return cand
    return None


def check_inputs(prov: dict[str, Any], referrer: Path) -> tuple[list[Path], list[str]]:
    """Existing provenance inputs, and warnings for missing or changed ones."""
    found, warnings = [], []
    for item in provenance_inputs(prov):
        p = locate(item["path"], referrer)
        if p is None:
            warnings.append(f"{referrer.name}: input {item['path']} listed in its provenance "
                            "no longer exists; its data are not shown")
            continue
        if item["sha256"] and sha256_file(p) != item["sha256"]:
            warnings.append(f"{referrer.name}: input {p} changed since it was used (sha256 "
                            "differs from the provenance); the figures show the file as it "
                            "is now against the parameters as they were fitted")
        found.append(p)
    return found, warnings


def read_data(path: Path, mapping: Any = None):
    """Read any supported data file (or session MCAP) into a Session; ``mapping`` as
    :func:`hid.io.readers.read` takes it (the roles, units and sample rate a file does
    not state)."""
    from hid.data.recording import Session
    from hid.io.readers import read

    got = read(path, mapping=mapping)
    if isinstance(got, Session):
        return got
    from hid.data.recording import FRF

    return Session(frfs=[got]) if isinstance(got, FRF) else Session(recordings=[got])
