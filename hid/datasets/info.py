"""What a recording file holds: :func:`info` (``hid info``).

For each file: its recordings (mode, stimulus, sample rate, duration, channels with
role, unit, original unit, min/max), its FRFs (input and output roles, mode, path,
frequency range, number of lines) and the problems found (clipping, assumed mode,
resampling...). Reading is the same strict path as ``hid ingest``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from hid.data.recording import FRF, Recording, Session, plain
from hid.display import Display
from hid.errors import Advice


@dataclass
class FileInfo:
    """One input file and the session read from it."""

    path: str
    format: str
    session: Session
    variables: list[dict[str, Any]] = field(default_factory=list)   # MATLAB files


@dataclass
class InfoResult(Display):
    """The result of :func:`info`: one :class:`FileInfo` per input file."""

    files: list[FileInfo] = field(default_factory=list)

    @property
    def problems(self) -> list[str]:
        """Every problem found, prefixed with its file and recording or FRF."""
        return [p for f in self.files for p in _file_problems(f)]

    def summary(self) -> dict[str, Any]:
        """JSON-safe description of every file."""
        return {"files": [_file_summary(f) for f in self.files], "problems": self.problems}

    def _shown(self) -> dict[str, Any]:
        """What a notebook shows first: the counts and formats, then every file."""
        d = self.to_dict()
        head = {"files": len(self.files),
                "recordings": sum(len(f["recordings"]) for f in d["files"]),
                "frfs": sum(len(f["frfs"]) for f in d["files"]),
                "formats": sorted({f["format"] for f in d["files"]}),
                "problems": len(d["problems"])}
        return {**head, "by_file": d["files"], "problem_texts": d["problems"]}

    def render_text(self, words: Callable[[str], str] = str) -> str:
        """A terminal rendering of :meth:`summary`.

        Parameters
        ----------
        words : callable, optional
            Words each problem (the CLI names flags where the text names arguments).

        Returns
        -------
        str
            One line per file, recording, channel, FRF, variable and problem.
        """
        lines: list[str] = []
        for f in self.summary()["files"]:
            lines.append(f"{f['path']} ({f['format']}): {len(f['recordings'])} recording(s), "
                         f"{len(f['frfs'])} FRF(s)")
            for r in f["recordings"]:
                lines.append(f"  recording '{r['name']}': mode {r['mode']}, stimulus "
                             f"{r['stimulus']}, fs {r['fs']:g} Hz, {r['n_samples']} samples, "
                             f"{r['duration_s']:.6g} s" + _mass(r))
                for c in r["channels"]:
                    own = f"  (column '{c['column']}')" if c.get("column") else ""
                    lines.append(f"    {c['name']:<16} {c['role']:<13} [{c['unit']}] from "
                                 f"[{c['original_unit']}]  min {c['min']:.6g}  max {c['max']:.6g}"
                                 + own)
            for q in f["frfs"]:
                lines.append(f"  FRF '{q['name']}': {q['output']}/{q['input']}, mode {q['mode']}, "
                             f"path {q['path']}, {q['f_min_hz']:g}-{q['f_max_hz']:g} Hz, "
                             f"{q['n_lines']} lines" + (", coherence" if q["coherence"] else ""))
            for v in f.get("variables", []):
                lines.append(f"  variable {v['name']:<24} {'x'.join(map(str, v['shape'])):>12}"
                             f"  min {v['min']:.6g}  max {v['max']:.6g}")
            for p in f["problems"]:
                lines.append(f"  problem: {words(p)}")
        if not any(f["problems"] for f in self.summary()["files"]):
            lines.append("no problems found")
        return "\n".join(lines)


def _mass(r: dict[str, Any]) -> str:
    m = r["metadata"].get("added_mass")
    return f", added mass {m * 1e3:.6g} g" if isinstance(m, int | float) else ""


def _file_problems(f: FileInfo) -> list[str]:
    # joined with +, so a problem that names an argument keeps both wordings
    out = [f"recording '{r.name}': " + p for r in f.session.recordings for p in r.problems]
    out += [f"FRF '{q.name}': " + p for q in f.session.frfs
            for p in q.metadata.get("problems", [])]
    return [f"{f.path}: " + p for p in out]


def _file_summary(f: FileInfo) -> dict[str, Any]:
    return {"path": f.path, "format": f.format,
            "recordings": [recording_summary(r) for r in f.session.recordings],
            "frfs": [frf_summary(q) for q in f.session.frfs],
            "problems": _file_problems(f) + _mat_hint(f),
            **({"variables": f.variables} if f.variables else {})}


def _mat_hint(f: FileInfo) -> list[str]:
    if f.format != "mat" or f.session.recordings:
        return []
    from hid.io.mat_io import MAP, example

    held = {v["name"]: tuple(v["shape"]) for v in f.variables}
    return [Advice(f"{f.path}: a MATLAB file names no roles; give them with ", MAP, ", e.g. ",
                   example(held))]


def recording_summary(r: Recording) -> dict[str, Any]:
    """JSON-safe description of one recording."""
    return {
        "name": r.name, "mode": r.mode, "stimulus": r.stimulus, "fs": float(r.fs),
        "t0": float(r.t0), "n_samples": r.n_samples, "duration_s": float(r.duration),
        "metadata": plain(r.metadata), "problems": list(r.problems),
        "channels": [{"name": c.name, "role": c.role, "unit": c.unit,
                      "original_unit": c.original_unit,
                      **({"column": str(c.metadata["column"])} if "column" in c.metadata
                         else {}),
                      "min": float(c.data.min()) if len(c.data) else None,
                      "max": float(c.data.max()) if len(c.data) else None}
                     for c in r.channels],
    }


def frf_summary(q: FRF) -> dict[str, Any]:
    """JSON-safe description of one FRF."""
    return {"name": q.name, "input": q.input, "output": q.output, "mode": q.mode,
            "path": q.path, "f_min_hz": float(q.freq_hz.min()),
            "f_max_hz": float(q.freq_hz.max()), "n_lines": int(len(q.freq_hz)),
            "coherence": q.coherence is not None,
            "metadata": plain({k: v for k, v in q.metadata.items() if k != "problems"})}


def info(paths: Iterable[str | os.PathLike] | str | os.PathLike, resample: bool = False,
         progress: Callable[[float], None] | None = None, mapping=None,
         fs: float | None = None) -> InfoResult:
    """Read each file (strictly, as ``ingest`` does) and describe what it holds.

    ``progress(fraction)`` is called after each file. A MATLAB file lists its variables;
    with ``mapping`` (roles and units) it is read as a recording too. ``mapping`` and
    ``fs`` name the columns and the sample rate a file does not (:func:`hid.io.read`).
    """
    from hid.io.columnmap import as_mapping
    from hid.io.readers import detect_format, read

    mapping = as_mapping(mapping, fs)

    if isinstance(paths, str | os.PathLike):
        paths = [paths]
    paths = list(paths)
    result = InfoResult()
    for k, p in enumerate(paths):
        if detect_format(p) == "mat":
            from hid.io.mat_io import variables

            s = read(p, mapping=mapping) if mapping and mapping.get("channels") else \
                Session(source=str(p))
            result.files.append(FileInfo(str(p), "mat", s, variables(p)))
        else:
            s = read(p, resample, mapping)
            result.files.append(FileInfo(str(p), detect_format(p), s))
        if progress:
            progress((k + 1) / len(paths))
    return result
