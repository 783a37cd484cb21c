"""MATLAB ``.mat`` recordings: v5 (scipy.io.loadmat) and v7.3 (HDF5, h5py).

Lab rigs (dSPACE, Simulink, DAQ scripts) save arrays or structs of time and channels
under names only the lab knows, so the user names the roles and units::

    --map Fe.Out.Acc[1]=acceleration:m/s^2 --map time=Fe.t --map mode=current-off

``VAR`` is a dotted path through structs; ``[i]`` picks column (or row) i of a matrix,
counted from 1 as in MATLAB. ``time=VAR`` names the time vector (s), ``fs=HZ`` gives the
sample rate instead; ``mode``, ``stimulus`` and ``name`` set the recording's metadata.
The same keys may come from a small TOML file (``--map map.toml``)::

    time = "Fe.t"
    mode = "current-off"
    [channels]
    "Fe.Out.Acc[1]" = "acceleration:m/s^2"

:func:`variables` lists what a file holds (``hid info`` without ``--map``).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from hid.data.recording import Channel, Recording, Session
from hid.errors import Advice, DataFormatError, Fix
from hid.io.inputfile import reader_errors, regular_file
from hid.units import to_si

_VAR = re.compile(r"^([A-Za-z_][\w.]*)(?:\[(\d+)\])?$")
#: the argument that maps variables to roles (``--map`` on the command line)
MAP = Fix("mapping", text="")
FS = Fix("mapping", "{'fs': HZ}", "fs=HZ", "")


def parse_map(items: list[str] | str) -> dict[str, Any]:
    """``--map`` items (or one TOML file) -> {'channels': {VAR: (role, unit)}, meta...}
    (:func:`hid.io.columnmap.parse_map`, shared by every reader)."""
    from hid.io.columnmap import parse_map as parse

    return parse(items)


def _map_toml(path: Path) -> dict[str, Any]:
    from hid.io.columnmap import _map_toml as load

    return load(path)


_SI = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2", "current": "A",
       "stimulus": "V", "force": "N"}
#: a variable's role guessed from its last name, for the example in a hint
_GUESS = (("acc", "acceleration:m/s^2"), ("disp", "displacement:m"), ("pos", "displacement:m"),
          ("vel", "velocity:m/s"), ("curr", "current:A"), ("force", "force:N"),
          ("volt", "stimulus:V"), ("stim", "stimulus:V"), ("cmd", "stimulus:V"))


def example(names: dict[str, tuple[int, ...]]) -> Fix:
    """A ``mapping`` example built from the file's own variables (name -> shape)."""
    times = [n for n in names if n.rpartition(".")[2].lower() in ("t", "time")]
    data = [n for n in names if n not in times]
    if not data:
        return Fix("mapping", "['VAR=ROLE:UNIT']", "VAR=ROLE:UNIT", "")
    var = data[0]
    shape = [d for d in names[var] if d > 1]
    spec = f"{var}[1]" if len(shape) > 1 else var
    last = var.rpartition(".")[2].lower()
    role = next((r for key, r in _GUESS if key in last), "ROLE:UNIT")
    items = [f"{spec}={role}"] + ([f"time={times[0]}"] if times else ["fs=HZ"])
    return Fix("mapping", repr(items), text="", items=tuple(items))


# -- loading ----------------------------------------------------------------------------
def load(path: str | os.PathLike) -> dict[str, Any]:
    """Nested dict of the file's numeric arrays (structs -> dicts), v5 or v7.3."""
    p = regular_file(path, "MATLAB file")
    import h5py
    from scipy import io

    # a truncated or damaged file (v5: MatReadError, v7.3: h5py's OSError, KeyError...)
    with reader_errors(p, "MATLAB file", "save it again with save(..., '-v7') or '-v7.3'"):
        if h5py.is_hdf5(p):
            with h5py.File(p, "r") as f:
                return _h5(f)
        raw = io.loadmat(p, simplify_cells=True)
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _h5(group) -> dict[str, Any]:
    import h5py

    out: dict[str, Any] = {}
    for key, item in group.items():
        if key.startswith("#"):
            continue
        if isinstance(item, h5py.Group):
            out[key] = _h5(item)
        elif item.dtype.kind in "fiub":
            out[key] = np.asarray(item[()]).T      # MATLAB is column-major
    return out


def _flat(tree: dict[str, Any], prefix: str = "") -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flat(value, name + "."))
        else:
            arr = np.asarray(value)
            if arr.dtype.kind in "fiub" and arr.size:
                out[name] = arr
    return out


def variables(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Every numeric variable: dotted name, shape, and (vectors) min and max."""
    return [{"name": n, "shape": list(a.shape), "min": float(np.min(a)),
             "max": float(np.max(a))} for n, a in _flat(load(path)).items()]


def _column(flat: dict[str, np.ndarray], spec: str, where: str) -> np.ndarray:
    m = _VAR.match(spec)
    name, idx = (m.group(1), m.group(2)) if m else (spec, None)
    if name not in flat:
        raise DataFormatError(where + f": no variable '{name}' (the file holds: "
                              f"{', '.join(sorted(flat)) or 'none'}); see hid info")
    a = np.atleast_1d(np.squeeze(flat[name])).astype(float)
    if idx is None:
        if a.ndim != 1:
            raise DataFormatError(where + f": '{name}' is a {a.shape} matrix; pick a column, "
                                  f"e.g. {name}[1]")
        return a
    i = int(idx) - 1
    if a.ndim != 2:
        raise DataFormatError(where + f": '{name}' is not a matrix; drop the [{idx}]")
    long_axis = 0 if a.shape[0] >= a.shape[1] else 1
    n = a.shape[1 - long_axis]
    if not 0 <= i < n:
        raise DataFormatError(where + f": '{name}' has {n} columns; [{idx}] is out of range "
                              "(counted from 1)")
    return a[:, i] if long_axis == 0 else a[i, :]


def read_mat(path: str | os.PathLike, mapping: dict[str, Any] | None = None) -> Session:
    """A Session with one recording from the mapped variables (SI, validated)."""
    from hid.io.columnmap import as_mapping

    p = Path(path)
    mapping = as_mapping(mapping)
    if not mapping or not mapping.get("channels"):
        held = {v["name"]: tuple(v["shape"]) for v in variables(p)}
        raise DataFormatError(f"{p}: a MATLAB file names no roles; give them with ", MAP,
                              f" (the file holds: {', '.join(held) or 'none'}), e.g. ",
                              example(held))
    flat = _flat(load(p))
    chans = []
    for spec, (role, unit) in mapping["channels"].items():
        where = Advice(f"{p}: ", MAP, f" {spec}")
        if role not in _SI:
            raise DataFormatError(where, f": role '{role}' is not a channel of a recording; "
                                  f"use one of {', '.join(_SI)}")
        unit = unit or _SI[role]
        data = _column(flat, spec, where)
        values, si = to_si(data, unit, role, where)
        chans.append(Channel(spec, role, values, si, unit))
    lengths = {len(c.data) for c in chans}
    if len(lengths) > 1:
        raise DataFormatError(f"{p}: mapped channels have different lengths {sorted(lengths)}")
    fs, t0 = _rate(flat, mapping, p, lengths.pop())
    for c in chans:
        if not np.all(np.isfinite(c.data)):
            raise DataFormatError(f"{p}: channel {c.name} holds NaN or Inf samples")
    rec = Recording(mapping.get("name", p.stem), fs, chans, mapping.get("mode", "voltage"),
                    mapping.get("stimulus", "other"), t0, {"format": "mat"}, str(p))
    return Session([rec], source=str(p))


def _rate(flat, mapping, p: Path, n: int) -> tuple[float, float]:
    if "fs" in mapping:
        return float(mapping["fs"]), 0.0
    tname = mapping.get("time") or next((k for k in ("t", "time", "Time", "T")
                                         if k in flat), None)
    if tname is None:
        raise DataFormatError(f"{p}: no time vector; name it with ",
                              Fix("mapping", "{'time': VAR}", "time=VAR", ""), " or give ", FS)
    t = _column(flat, tname, Advice(f"{p}: ", Fix("mapping", f"{{'time': '{tname}'}}",
                                                  f"time={tname}", "")))
    if len(t) != n:
        raise DataFormatError(f"{p}: time '{tname}' has {len(t)} samples, the channels {n}")
    dt = np.diff(t)
    if len(dt) == 0 or not np.all(dt > 0):
        raise DataFormatError(f"{p}: time '{tname}' is not increasing")
    if np.ptp(dt) > 1e-6 * np.mean(dt) + 1e-12:
        raise DataFormatError(f"{p}: time '{tname}' is not uniformly sampled; resample it "
                              "or give ", FS)
    return 1.0 / float(np.mean(dt)), float(t[0])
