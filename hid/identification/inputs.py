"""Gather what a fit consumes: files, sessions, recordings and FRFs -> decays and FRFs.

Current-off recordings (and stimulus 'decay') go to the decay analysis; the others to
FRF estimation; FRF tables are used as they are. Recordings of an MCAP session larger
than :data:`STREAM_SAMPLES` are streamed block by block, never loaded whole.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hid.data.recording import FRF, Recording, Session
from hid.errors import DataFormatError, Fix
from hid.identification.decay import DecayAnalysis, analyse_recording
from hid.identification.fit_types import FitInput
from hid.identification.frf_estimation import FRFEstimate, estimate_frfs, estimate_from_blocks
from hid.io.fileio import sha256_file
from hid.io.inputfile import regular_file

#: recordings with more samples than this (per channel) are streamed from MCAP
STREAM_SAMPLES = 4_000_000


@dataclass
class Gathered:
    """Everything read from the inputs, before any fitting."""

    inputs: list[FitInput] = field(default_factory=list)            # path + sha256
    frfs: list[FRF] = field(default_factory=list)                   # every FRF (incl derived)
    fit_frfs: list[FRF] = field(default_factory=list)               # the ones to fit
    estimates: list[FRFEstimate] = field(default_factory=list)
    decays: DecayAnalysis = field(default_factory=DecayAnalysis)
    problems: list[str] = field(default_factory=list)
    sensors: dict[str, dict[str, Any]] = field(default_factory=dict)
    decay_band: tuple[float, float] | None = None                   # Hz, band-pass decays
    mapping: Any = None                                             # MATLAB variable roles


def _is_decay(rec: Recording) -> bool:
    """Current off, a decay stimulus, or only a motion channel (nothing drives it)."""
    motion_only = bool(rec.channels) and all(
        r in ("displacement", "velocity", "acceleration") for r in rec.roles)
    return rec.mode == "current-off" or rec.stimulus == "decay" or motion_only


class _MassTable(dict):
    """Added masses by input name; remembers which names matched an input."""

    def __init__(self, masses: dict[str, float]) -> None:
        super().__init__(masses)
        self.used: set[str] = set()

    def __getitem__(self, key: str) -> float:
        self.used.add(key)
        return super().__getitem__(key)


def _added(mapping: dict[str, float], *keys: str) -> float | None:
    for k in keys:
        if not k:
            continue
        for cand in (k, Path(k).name, Path(k).stem):
            if cand in mapping:
                return mapping[cand]
    return None


def _note_sensor(g: Gathered, rec: Recording) -> None:
    if not rec.has("displacement"):
        return
    ch = rec.channel("displacement")
    mpu = ch.metadata.get("m_per_unit")
    if ch.original_unit and ch.original_unit != "m" and mpu:
        g.sensors["displacement"] = {"unit": ch.original_unit, "m_per_unit": float(mpu)}


def check_samples(rec: Recording) -> None:
    """Refuse a recording holding a NaN or an infinity, by channel and sample (readers
    refuse them on reading; a Recording built in Python reaches the fit unchecked)."""
    for ch in rec.channels:
        bad = ~np.isfinite(ch.data)
        if bad.any():
            i = int(np.argmax(bad))
            kind = "NaN" if np.isnan(ch.data[i]) else "infinite"
            where = f"{rec.source}: " if rec.source else ""
            raise DataFormatError(
                f"{where}recording '{rec.name}', channel '{ch.name}': sample {i} (t = "
                f"{rec.t0 + i / rec.fs:.6g} s) is {kind} ({int(bad.sum())} non-finite in all); "
                "remove or interpolate those samples")


def add_recording(g: Gathered, rec: Recording, added_mass: dict[str, float], **opts) -> None:
    check_samples(rec)
    _note_sensor(g, rec)
    mass = _added(added_mass, rec.name, rec.source)
    if mass is not None:
        rec.metadata["added_mass"] = mass
    if _is_decay(rec):
        g.decays.decays.extend(analyse_recording(rec, band=g.decay_band).decays)
        return
    est = estimate_frfs(rec, **opts)
    _take(g, est)


def _take(g: Gathered, est: FRFEstimate) -> None:
    g.estimates.append(est)
    g.frfs.extend(est.frfs)
    g.fit_frfs.extend(f for f in est.frfs if f.path in est.fit_paths
                      and not f.metadata.get("derived"))
    g.problems.extend(est.problems)


#: a line whose coherence is at or below this carries no usable information
COHERENCE_USABLE = 0.0
#: warn when more than half of an FRF's lines have a coherence below this
COHERENCE_WARN = 0.5


def check_line_quality(frf: FRF, problems: list[str]) -> None:
    """Refuse an FRF whose stated coherence or variance leaves no usable line; note one
    whose lines are mostly poor (the fit weights each line by its coherence or variance)."""
    where = f"{frf.source or frf.name}: FRF '{frf.name}'"
    if frf.coherence is not None:
        coh = np.asarray(frf.coherence, float)
        if not (coh > COHERENCE_USABLE).any():
            raise DataFormatError(f"{where}: coherence is 0 on every line, so no line is "
                                  "usable; measure again (more averages, more excitation) or "
                                  "drop the coherence column if it is not measured")
        low = int((coh < COHERENCE_WARN).sum())
        if low > len(coh) / 2:
            problems.append(f"{where}: {low} of {len(coh)} lines have coherence below "
                            f"{COHERENCE_WARN:g}; they are weighted down and the fit rests "
                            "on the few good lines")
    if frf.variance is not None:
        var = np.asarray(frf.variance, float)
        if not (np.isfinite(var) & (var >= 0)).all():
            raise DataFormatError(f"{where}: the variance column holds a negative or "
                                  "non-finite value; a variance is a finite number >= 0")


def add_frf(g: Gathered, frf: FRF, added_mass: dict[str, float]) -> None:
    for what, arr in (("frequency", frf.freq_hz), ("response", frf.response)):
        bad = ~np.isfinite(arr)
        if bad.any():
            raise DataFormatError(f"{frf.source or frf.name}: FRF '{frf.name}': {what} at line "
                                  f"{int(np.argmax(bad))} (counted from 0) is not finite; "
                                  "remove that line")
    check_line_quality(frf, g.problems)
    mass = _added(added_mass, frf.name, frf.source)
    if mass is not None:
        frf.metadata["added_mass"] = mass
    g.frfs.append(frf)
    g.fit_frfs.append(frf)


def _stream_mcap(g: Gathered, path: Path, added_mass: dict[str, float], **opts) -> bool:
    """Stream the big recordings of an MCAP session; False if it holds none."""
    from hid.io.mcap import iter_blocks, read_frfs, read_index, read_recording

    idx = read_index(path)
    if all(c["n_samples"] <= STREAM_SAMPLES for c in idx.counts.values()):
        return False
    for name, h in idx.recordings.items():
        n = idx.counts[name]["n_samples"]
        if n <= STREAM_SAMPLES or h["mode"] == "current-off" or h["stimulus"] == "decay":
            add_recording(g, read_recording(path, name), added_mass, **opts)
            continue
        meta = dict(h["metadata"])
        est = estimate_from_blocks(lambda roles, _n=name: iter_blocks(path, _n, roles), h["fs"],
                                   h["mode"], [c["role"] for c in h["channels"]],
                                   name=f"{path}: {name}", stimulus=h["stimulus"],
                                   metadata=meta, n_samples=n, **opts)
        mass = _added(added_mass, name) if name else None
        for f in est.frfs:
            f.source = str(path)
            if mass is not None or "added_mass" in meta:
                f.metadata["added_mass"] = mass if mass is not None else meta["added_mass"]
        _take(g, est)
    for frf in read_frfs(path, idx):
        add_frf(g, frf, added_mass)
    return True


def gather(data, added_mass: dict[str, float] | None = None, progress=None,
           decay_band: tuple[float, float] | None = None, mapping=None, **opts) -> Gathered:
    """Read and pre-process every input (paths, Sessions, Recordings or FRFs).

    ``decay_band`` (Hz) band-passes the decays (zero phase) before their analysis;
    ``mapping`` names the roles and units of a MATLAB file's variables
    (:func:`hid.io.mat_io.parse_map`)."""
    items = data if isinstance(data, list | tuple) else [data]
    if not items:
        raise DataFormatError("no data given; pass recordings, FRF files or a session MCAP")
    added = _MassTable(added_mass or {})
    g = Gathered(decay_band=decay_band, mapping=mapping)
    for i, item in enumerate(items):
        _gather_one(g, item, added, **opts)
        if progress:
            progress((i + 1) / len(items))
    unused = sorted(set(added) - added.used)
    if unused:
        raise DataFormatError(
            Fix("added_mass", f"{{'{unused[0]}': ...}}", f"{unused[0]}=...", ""),
            f": '{unused[0]}' matches no input file, recording or FRF; use a file name given "
            "to hid fit or a name shown by 'hid info'")
    if not g.fit_frfs and not g.decays.decays:
        raise DataFormatError("the inputs hold no FRF and no decay to fit; give recordings "
                              "with a stimulus and a response, FRF tables or CURRENT OFF decays")
    return g


def _gather_one(g: Gathered, item, added: dict[str, float], **opts) -> None:
    if isinstance(item, str | os.PathLike):
        p = Path(item)
        from hid.io.readers import read

        regular_file(p, "recording file")   # before hashing: a FIFO would block
        g.inputs.append(FitInput(path=str(p), sha256=sha256_file(p)))
        if p.suffix.lower() == ".mcap" and _stream_mcap(g, p, added, **opts):
            return
        item = read(p, mapping=g.mapping)
    if isinstance(item, Session):
        for rec in item.recordings:
            add_recording(g, rec, added, **opts)
        for frf in item.frfs:
            add_frf(g, frf, added)
    elif isinstance(item, Recording):
        add_recording(g, item, added, **opts)
    elif isinstance(item, FRF):
        add_frf(g, item, added)
    else:
        raise DataFormatError(f"cannot fit a {type(item).__name__}; give file paths, a "
                              "Session, Recordings or FRFs")
