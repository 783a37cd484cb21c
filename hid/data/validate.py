"""Checks every reader runs on what it read, with messages that name the place.

Readers hand raw columns to these helpers: they parse a column name into role, label
and unit, convert to SI, refuse empty or non-finite data, non-monotonic, duplicated or
non-uniform time stamps (resampling only on request), and flag clipped signals as a
*problem* (a warning kept with the recording) rather than an error.

Column names: ``<role> [<unit>]`` such as ``displacement [in]``; a second channel of
the same role carries a label, ``<role>:<label> [<unit>]`` (``displacement:laser [mm]``),
which becomes the channel's name.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hid.data.recording import MODES, ROLES, STIMULI, Channel, Recording
from hid.errors import DataFormatError, Fix, UnitError
from hid.units import quantity_factor, unit_factor

#: relative deviation of a time stamp from the uniform grid, in sample periods, that is
#: still "uniform": time stamps printed with 6 decimals at 10 kHz deviate by up to 0.5 %
JITTER_TOL = 0.01
#: a flat run at the channel's extreme at least this long counts as clipping (a real
#: extremum of a smooth signal sampled well above its bandwidth repeats for a few
#: samples at most, even after 16-bit quantisation)
CLIP_MIN_RUN = 8
#: ...and at least this many separate runs (one hold at the start of a decay is not
#: clipping, a rail hit on every cycle is)
CLIP_MIN_RUNS = 2

_COLUMN = re.compile(r"^\s*(?P<role>[A-Za-z_]+)\s*(?::\s*(?P<label>[^\[]*?))?\s*"
                     r"(?:\[(?P<unit>[^\]]*)\])?\s*$")
_MODE_ALIASES = {"current off": "current-off", "current_off": "current-off",
                 "currentoff": "current-off", "off": "current-off"}


@dataclass
class ColumnSpec:
    """A parsed column name: role, optional label, optional unit."""

    role: str
    label: str
    unit: str | None

    @property
    def name(self) -> str:
        """Channel name: the label if given, else the role."""
        return self.label or self.role


def parse_column(text: str, where: str, extra_roles: tuple[str, ...] = ()) -> ColumnSpec:
    """Parse ``'displacement:laser [mm]'``; an unknown role raises :class:`UnitError`."""
    m = _COLUMN.match(text)
    role = m.group("role").lower() if m else ""
    if not m or role not in ROLES + extra_roles:
        allowed = ", ".join(ROLES + extra_roles)
        raise UnitError(
            f"{where}: column '{text.strip()}' has an unknown role; name it '<role> [unit]' "
            f"or '<role>:<label> [unit]' with role one of: {allowed}"
        )
    unit = m.group("unit")
    return ColumnSpec(role, (m.group("label") or "").strip(), unit.strip() if unit else None)


def make_channel(spec: ColumnSpec, values: np.ndarray, where: str,
                 unit: str | None = None, line_of: Callable[[int], str] | None = None,
                 metadata: dict[str, Any] | None = None, place: str | None = None) -> Channel:
    """Build an SI :class:`Channel` from raw values in ``unit`` (or the column's unit).

    ``place`` names the channel in messages (default ``"<where>: column '<name>'"``).
    """
    u = unit if unit is not None else spec.unit
    col = place or f"{where}: column '{spec.name}'"
    if not u:
        raise UnitError(f"{col} has no unit; name it '{spec.role} [unit]' (for example "
                        f"'{spec.role} [{_example_unit(spec.role)}]') or set the unit property "
                        "(TDMS unit_string, LVM Y_Unit_Label)")
    factor, si = unit_factor(u, spec.role, col)
    try:
        data = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise DataFormatError(f"{col} is not numeric; hid reads numeric samples only") from None
    check_finite(data, col, line_of)
    check_gain((metadata or {}).get("m_per_unit"), f"{col}: m_per_unit")
    return Channel(spec.name, spec.role, data * factor if factor != 1.0 else data, si,
                   u.strip(), dict(metadata or {}))


def check_gain(value: Any, where: str) -> None:
    """A sensor gain (``m_per_unit``) given must be a finite number > 0."""
    if value is None:
        return
    try:
        ok = not isinstance(value, bool) and 0 < float(value) < np.inf
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise DataFormatError(f"{where} = {value!r} must be a finite number > 0 (metres per "
                              "sensor unit, for example 0.0254 for inches)")


def _example_unit(role: str) -> str:
    return {"displacement": "mm", "velocity": "mm/s", "acceleration": "g", "current": "A",
            "force": "N", "stimulus": "V"}.get(role, "SI")


def check_finite(data: np.ndarray, col: str, line_of: Callable[[int], str] | None = None) -> None:
    """Raise :class:`DataFormatError` at the first NaN or infinite sample."""
    bad = ~np.isfinite(data)
    if bad.any():
        i = int(np.argmax(bad))
        place = line_of(i) if line_of else f"sample {i}"
        kind = "NaN (or an empty cell)" if np.isnan(data[i]) else "infinite"
        raise DataFormatError(
            f"{col}: value at {place} is {kind}; fix or remove that sample (hid needs "
            "finite, uniformly sampled data)"
        )


def check_not_empty(n_rows: int, where: str, what: str = "data rows") -> None:
    """Raise :class:`DataFormatError` if a file holds no samples."""
    if n_rows == 0:
        raise DataFormatError(f"{where}: no {what} (the file is empty or holds only a header); "
                              "export the recording again")
    if n_rows == 1:
        raise DataFormatError(f"{where}: only one sample; a recording needs at least two")


@dataclass
class TimeBase:
    """Sample rate and start time derived from time stamps."""

    fs: float
    t0: float
    jitter: float  # worst deviation from the uniform grid, in sample periods
    uniform: bool
    worst_index: int


def check_time(t: np.ndarray, where: str, line_of: Callable[[int], str] | None = None
               ) -> TimeBase:
    """Check time stamps are finite and strictly increasing; measure their jitter."""
    place = line_of or (lambda i: f"sample {i}")
    check_finite(t, f"{where}: time column", line_of)
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.argmax(dt <= 0)) + 1
        what = "duplicates the previous one" if dt[i - 1] == 0 else "goes backwards"
        raise DataFormatError(
            f"{where}: time stamp {float(t[i])!r} at {place(i)} {what}; time must increase "
            "strictly (remove the repeated or out-of-order rows)"
        )
    n = len(t)
    period = (t[-1] - t[0]) / (n - 1)
    dev = np.abs(t - (t[0] + np.arange(n) * period)) / period
    worst = int(np.argmax(dev))
    return TimeBase(snap_rate(1.0 / period), float(t[0]), float(dev[worst]),
                    dev[worst] <= JITTER_TOL, worst)


def snap_rate(fs: float) -> float:
    """``100.00000000000001`` -> ``100.0``: drop float noise of a rate from time stamps.

    Rounds to 12 significant digits when that moves the rate by less than 1e-11
    (relative), far below what printed time stamps can resolve.
    """
    r = float(f"{fs:.12g}")
    return r if abs(r - fs) <= 1e-11 * fs else fs


def require_uniform(tb: TimeBase, t: np.ndarray, where: str, resample: bool,
                    line_of: Callable[[int], str] | None = None) -> str | None:
    """Raise on non-uniform sampling unless ``resample``; return a problem note if resampled."""
    if tb.uniform:
        return None
    place = (line_of or (lambda i: f"sample {i}"))(tb.worst_index)
    dts = np.diff(t)
    desc = (f"non-uniform sampling: time stamps deviate from a uniform {tb.fs:.6g} Hz grid by "
            f"up to {tb.jitter:.3g} sample periods (at {place}; interval min {dts.min():.6g} s, "
            f"max {dts.max():.6g} s)")
    if not resample:
        raise DataFormatError(f"{where}: {desc}; fix the clock",
                              fix=Fix("resample", "True", text="or, to interpolate onto a "
                                      "uniform grid, read it with", command="ingest"))
    return f"{desc}; resampled linearly onto the uniform grid"


def resample_uniform(t: np.ndarray, data: np.ndarray, tb: TimeBase) -> np.ndarray:
    """Linear interpolation of ``data`` (sampled at ``t``) onto the uniform grid of ``tb``."""
    grid = tb.t0 + np.arange(len(t)) / tb.fs
    return np.interp(grid, t, data)


def normalize_mode(value: str, where: str) -> str:
    """Map a mode spelling to one of MODES, or raise naming the accepted ones."""
    v = str(value).strip().lower()
    v = _MODE_ALIASES.get(v, v)
    if v not in MODES:
        raise DataFormatError(f"{where}: mode '{value}' is not one of {', '.join(MODES)}")
    return v


def normalize_stimulus(value: str, where: str) -> str:
    """Map a stimulus spelling to one of STIMULI, or raise naming the accepted ones."""
    v = str(value).strip().lower()
    if v not in STIMULI:
        raise DataFormatError(f"{where}: stimulus '{value}' is not one of {', '.join(STIMULI)}")
    return v


def parse_added_mass(value: Any, where: str) -> float:
    """``'8.017 g'`` -> 0.008017 (kg); a bare number is kg; finite and >= 0."""
    if isinstance(value, bool):
        value = str(value)
    if isinstance(value, int | float):
        kg = float(value)
    else:
        parts = str(value).strip().split(None, 1)
        try:
            number = float(parts[0])
        except (ValueError, IndexError):
            raise UnitError(f"{where}: added_mass '{value}' is not '<number> <unit>' "
                            "(for example '8.017 g')") from None
        kg = number if len(parts) == 1 else number * quantity_factor(
            parts[1], "mass", f"{where}: added_mass")
    if not 0 <= kg < np.inf:
        raise DataFormatError(f"{where}: added_mass '{value}' must be a finite mass >= 0 "
                              "(for example '8.017 g')")
    return kg


def apply_recording_keys(meta: dict[str, Any], where: str) -> dict[str, Any]:
    """Pop mode/stimulus/added_mass from ``meta`` into Recording keyword arguments."""
    kwargs: dict[str, Any] = {}
    problems: list[str] = []
    if "mode" in meta:
        kwargs["mode"] = normalize_mode(meta.pop("mode"), where)
    else:
        problems.append("amplifier mode not stated (add '# mode: voltage|current|current-off'); "
                        "assumed voltage")
    if "stimulus" in meta:
        kwargs["stimulus"] = normalize_stimulus(meta.pop("stimulus"), where)
    if "added_mass" in meta:
        meta["added_mass"] = parse_added_mass(meta["added_mass"], where)
    kwargs["problems"] = problems
    return kwargs


def clipping_problems(rec: Recording) -> list[str]:
    """Problems for channels that sit flat at their own min or max (clipped, saturated)."""
    out: list[str] = []
    for ch in rec.channels:
        if ch.role == "stimulus" and rec.stimulus == "square":
            continue  # a square wave is flat at its extremes by design
        d = ch.data
        if len(d) < CLIP_MIN_RUN or d.min() == d.max():
            continue
        for side, value in (("maximum", d.max()), ("minimum", d.min())):
            runs = _flat_runs(d == value)
            long_runs = [(a, b) for a, b in runs if b - a >= CLIP_MIN_RUN and a > 0]
            if len(long_runs) >= CLIP_MIN_RUNS:
                n_at = int(sum(b - a for a, b in runs))
                out.append(
                    f"channel '{ch.name}' looks clipped or saturated: {n_at} samples sit at its "
                    f"{side} {value * 1.0:.6g} {ch.unit} in {len(long_runs)} flat runs (first at "
                    f"sample {long_runs[0][0]}); check the sensor range and amplifier"
                )
    return out


def _flat_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open index ranges where ``mask`` is true."""
    m = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(m))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def finish_recording(rec: Recording) -> Recording:
    """Run the checks that need the whole recording (clipping) and return it."""
    if not rec.channels:
        raise DataFormatError(f"{rec.source or rec.name}: recording '{rec.name}' has no "
                              "channels; add at least one '<role> [unit]' column")
    rec.problems.extend(clipping_problems(rec))
    return rec
