"""Convert and validate recordings into one session MCAP: :func:`ingest` (``hid ingest``).

Every input is read strictly (see :mod:`hid.io.readers`); the session is written
atomically with provenance in its metadata under ``provenance``: the input files with
their sha256, the hid version, the UTC date and the options.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from hid.data.recording import Session
from hid.datasets.info import frf_summary, recording_summary
from hid.display import Display
from hid.errors import DataFormatError
from hid.io.fileio import check_not_input, check_writable, sha256_file
from hid.version import __version__


@dataclass
class IngestResult(Display):
    """What :func:`ingest` wrote."""

    output: Path
    session: Session
    provenance: dict[str, Any] = field(default_factory=dict)

    @property
    def problems(self) -> list[str]:
        # joined with +, so a problem that names an argument keeps both wordings
        out = [f"recording '{r.name}': " + p for r in self.session.recordings
               for p in r.problems]
        return out + [f"FRF '{q.name}': " + p for q in self.session.frfs
                      for p in q.metadata.get("problems", [])]

    def summary(self) -> dict[str, Any]:
        """JSON-safe summary: output, inputs, recordings, FRFs, problems."""
        return {"output": str(self.output), "provenance": self.provenance,
                "recordings": [recording_summary(r) for r in self.session.recordings],
                "frfs": [frf_summary(q) for q in self.session.frfs],
                "problems": self.problems}

    def _shown(self) -> dict[str, Any]:
        """What a notebook shows first: where it wrote and how much, then the details."""
        d = self.to_dict()
        return {"output": d["output"], "recordings": len(d["recordings"]),
                "frfs": len(d["frfs"]), "inputs": len(self.provenance.get("inputs", [])),
                "problems": len(d["problems"]), "details": d}

    def render_text(self) -> str:
        """A few lines for the terminal."""
        s = self.session
        lines = [f"wrote {self.output}: {len(s.recordings)} recording(s), {len(s.frfs)} FRF(s) "
                 f"from {len(self.provenance['inputs'])} file(s)"]
        lines += [f"  problem: {p}" for p in self.problems]
        return "\n".join(lines)


def ingest(paths: Iterable[str | os.PathLike] | str | os.PathLike, output: str | os.PathLike,
           force: bool = False, resample: bool = False,
           progress: Callable[[float], None] | None = None, mapping=None,
           fs: float | None = None) -> IngestResult:
    """Read, validate and write ``paths`` into one session MCAP at ``output``.

    ``progress(fraction)`` is called after each input is read (reading is ~80 % of the
    work) and when the MCAP is written. ``mapping`` and ``fs`` name the columns (or MATLAB
    variables) and the sample rate the files do not (:func:`hid.io.read`), so a MATLAB
    file or a CSV without time column becomes a session too.
    """
    from hid.io import mcap
    from hid.io.readers import read_many

    if isinstance(paths, str | os.PathLike):
        paths = [paths]
    paths = [Path(p) for p in paths]
    if Path(output).suffix.lower() != ".mcap":
        raise DataFormatError(f"{output}: the session file must end in .mcap (for example "
                              "-o session.mcap)")
    check_not_input(output, paths, "output")
    out = check_writable(output, force)
    session = read_many(paths, resample,
                        progress=(lambda f: progress(0.8 * f)) if progress else None,
                        mapping=mapping, fs=fs)
    provenance = {
        "tool": "hid ingest", "hid_version": __version__,
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "options": {"resample": resample, **({"fs": fs} if fs is not None else {}),
                    **({"mapping": _plain_map(mapping)} if mapping is not None else {})},
        "inputs": [{"path": str(p), "sha256": sha256_file(p)} for p in paths],
    }
    session.metadata.pop("provenance", None)
    session.metadata["provenance"] = provenance
    mcap.write_session(session, out, force=force)
    if progress:
        progress(1.0)
    return IngestResult(out, session, provenance)


def _plain_map(mapping) -> object:
    """The mapping as the provenance stores it (JSON-safe)."""
    from hid.io.columnmap import as_mapping

    mp = as_mapping(mapping) or {}
    return {k: ({c: list(v) for c, v in val.items()} if k == "channels" else val)
            for k, val in mp.items()}
