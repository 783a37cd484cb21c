"""Universal File Format (UFF) type 58, as written by modal analysers (via pyuff).

* Function type 1 (time response): one channel each. Records with the same ``id1``
  (recording name), ``id4`` (``mode=current; stimulus=sweep; added_mass=8 g``), start,
  increment and length form one recording.
* Function type 4 (FRF): one :class:`~hid.data.recording.FRF` each; the mode comes
  from ``id4``.

Roles come from the ordinate (and, for FRFs, denominator) axis label (``displacement``,
``displacement:laser``) or, failing that, the specific data type (8 displacement,
11 velocity, 12 acceleration, 9/13 force). Units come from the axis unit labels of the
data-characteristic records; a ``NONE`` label means SI. Coherence (function type 6) is
not read.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from hid.data import validate as V
from hid.data.recording import FRF, Recording, Session
from hid.errors import DataFormatError, UnitError
from hid.io.fileio import atomic_output
from hid.io.frf_io import FRF_ROLES, response_factor
from hid.io.headers import column_spec

SPEC_ROLE = {8: "displacement", 11: "velocity", 12: "acceleration", 9: "force", 13: "force"}
ROLE_SPEC = {"displacement": 8, "velocity": 11, "acceleration": 12, "force": 13}
#: the ASCII header prints the abscissa increment with 6 significant digits
INC_RTOL = 1e-5
SI = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2", "force": "N",
      "current": "A", "stimulus": "V", "voltage": "V"}


def _sets(p: Path) -> list[dict[str, Any]]:
    import pyuff

    if p.stat().st_size == 0:
        raise DataFormatError(f"{p}: empty file; export the data again")
    with open(p, "rb") as f:
        f.seek(max(0, p.stat().st_size - 64))
        tail = f.read().rstrip()
    if not tail.endswith(b"-1"):
        raise DataFormatError(f"{p}: truncated UFF file (it does not end with the '-1' data-set "
                              "delimiter); copy or export it again")
    try:
        u = pyuff.UFF(str(p))
        types = list(u.get_set_types())
        sets = u.read_sets() if types else []
    except Exception as exc:  # noqa: BLE001 - pyuff raises bare Exception
        raise DataFormatError(f"{p}: not a readable UFF file ({' '.join(str(exc).split())}); "
                              "the file is truncated or corrupted") from None
    if isinstance(sets, dict):
        sets = [sets]
    for i, s in enumerate(sets):
        declared = s.get("num_pts") if s.get("type") == 58 else None
        if declared is not None and "data" in s and len(s["data"]) != int(declared):
            name = str(s.get("id1", "")).strip() or f"#{i + 1}"
            raise DataFormatError(f"{p}: data set {i + 1} ('{name}') ends early: it holds "
                                  f"{len(s['data'])} of its {int(declared)} samples; the file is "
                                  "truncated or corrupted, copy or export it again")
    sets = [s for s in sets if s.get("type") == 58 and "data" in s]
    if not sets:
        raise DataFormatError(f"{p}: no complete type-58 data sets (found types {types}); hid "
                              "reads UFF 58 time responses and FRFs")
    return sets


def read_uff(path: str | os.PathLike, resample: bool = False) -> Session:
    """Read the type-58 time responses and FRFs of a UFF file."""
    p = Path(path)
    groups: dict[tuple, list[tuple[int, dict]]] = {}
    frfs = []
    for i, s in enumerate(_sets(p)):
        ft = int(s.get("func_type", 0))
        if ft == 1:
            key = (s.get("id1", ""), s.get("id4", ""), float(s.get("abscissa_min", 0.0)),
                   float(s.get("abscissa_inc", 0.0)), len(s["data"]))
            groups.setdefault(key, []).append((i, s))
        elif ft == 4:
            frfs.append(_frf(s, p, i))
    recs = [_recording(key, items, p, resample) for key, items in groups.items()]
    if not recs and not frfs:
        raise DataFormatError(f"{p}: no time responses (function type 1) or FRFs (type 4)")
    return Session(recordings=recs, frfs=frfs, source=str(p))


def _label(s: dict, prefix: str) -> str:
    text = str(s.get(f"{prefix}_axis_lab", "NONE")).strip()
    return "" if text.upper() == "NONE" else text


def _unit(s: dict, prefix: str) -> str:
    text = str(s.get(f"{prefix}_axis_units_lab", "NONE")).strip()
    return "" if text.upper() == "NONE" else text


def _spec(s: dict, prefix: str, where: str) -> V.ColumnSpec:
    label = _label(s, prefix)
    if label:
        return column_spec(label, where, extra_roles=("voltage",))
    role = SPEC_ROLE.get(int(s.get(f"{prefix}_spec_data_type", 0)))
    if role is None:
        raise UnitError(f"{where}: no axis label and specific data type "
                        f"{s.get(f'{prefix}_spec_data_type')} is not a known role; label the "
                        f"axis with one of: {', '.join(FRF_ROLES)}")
    return V.ColumnSpec(role, "", None)


def _id_meta(text: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for part in str(text).split(";"):
        key, sep, value = part.partition("=")
        if sep and key.strip():
            out[key.strip().lower()] = value.strip()
    return out


def _recording(key: tuple, items: list, p: Path, resample: bool) -> Recording:
    name, id4, t0, inc, n = key
    where = f"{p}: record {items[0][0] + 1}"
    V.check_not_empty(n, where, "samples")
    if not inc > 0:
        raise DataFormatError(f"{where}: abscissa increment {inc} must be > 0 (uneven time "
                              "axes are not supported)")
    channels = []
    for i, s in items:
        w = f"{p}: record {i + 1}"
        spec = _spec(s, "ordinate", w)
        unit = spec.unit or _unit(s, "ordinate") or SI.get(spec.role, "")
        data = np.asarray(s["data"], dtype=float)
        channels.append(V.make_channel(spec, data, w, unit=unit, place=f"{w} ({spec.name})"))
    meta: dict[str, Any] = dict(_id_meta(id4))
    kwargs = V.apply_recording_keys(meta, where)
    problems = kwargs.pop("problems")
    fs = 1.0 / inc
    try:
        stated = float(meta.pop("fs", "nan"))
    except ValueError:
        stated = float("nan")
    if abs(stated * inc - 1.0) <= INC_RTOL:
        fs = stated  # the exact rate hid wrote, not 1/(1/fs) with 6 digits
    label = str(name).strip()
    rec = Recording(label if label and label.upper() != "NONE" else f"{p.stem}_{items[0][0] + 1}",
                    fs, channels, t0=t0, metadata=meta, source=str(p), **kwargs)
    rec.problems = problems
    return V.finish_recording(rec)


def _frf(s: dict, p: Path, i: int) -> FRF:
    where = f"{p}: record {i + 1}"
    out, inp = _spec(s, "ordinate", where), _spec(s, "orddenom", where)
    x = np.asarray(s["x"], dtype=float)
    h = np.asarray(s["data"], dtype=complex)
    V.check_not_empty(len(h), where, "frequency lines")
    for arr, what in ((x, "frequency"), (h.real, "real part"), (h.imag, "imaginary part")):
        V.check_finite(arr, f"{where}: {what}", lambda k: f"line {k}")
    bad = np.flatnonzero(~(x > 0) | np.r_[False, np.diff(x) <= 0])
    if bad.size:
        k = int(bad[0])
        raise DataFormatError(f"{where}: frequency {x[k]:g} Hz at line {k} is not positive and "
                              "increasing; the data set is corrupted, export it again")
    num = out.unit or _unit(s, "ordinate")
    den = inp.unit or _unit(s, "orddenom")
    factor = response_factor(f"{num}/{den}", out.role, inp.role, where) if num and den else 1.0
    meta = _id_meta(s.get("id4", ""))
    mode = V.normalize_mode(meta.pop("mode"), where) if "mode" in meta else "voltage"
    if "added_mass" in meta:
        meta["added_mass"] = V.parse_added_mass(meta["added_mass"], where)
    name = str(s.get("id1", "")).strip()
    return FRF(x, h * factor, inp.role, out.role, mode, name=name if name.upper() != "NONE"
               else f"{p.stem}_{i + 1}", metadata=dict(meta), source=str(p))


def write_uff(session: Session, path: str | os.PathLike, force: bool = False) -> Path:
    """Write recordings (function type 1) and FRFs (type 4) as binary UFF 58; atomic."""
    import pyuff

    sets = []
    for rec in session.recordings:
        id4 = f"mode={rec.mode}; stimulus={rec.stimulus}; fs={float(rec.fs)!r}"
        if "added_mass" in rec.metadata:
            id4 += f"; added_mass={float(rec.metadata['added_mass'])!r} kg"
        for k, ch in enumerate(rec.channels):
            lab = ch.role if ch.name == ch.role else f"{ch.role}:{ch.name}"
            sets.append(_set58(1, rec.name, id4, k + 1, rec.time, ch.data, lab, ch.unit,
                               abscissa_min=float(rec.t0), abscissa_inc=1.0 / rec.fs,
                               spec=ROLE_SPEC.get(ch.role, 1)))
    for frf in session.frfs:
        sets.append(_set58(4, frf.name or frf.path, f"mode={frf.mode}", 1, frf.freq_hz,
                           frf.response, frf.output, SI.get(frf.output, "NONE"),
                           den=(frf.input, SI.get(frf.input, "NONE"))))
    with atomic_output(path, force) as tmp:
        tmp.unlink()
        u = pyuff.UFF(str(tmp))
        for s in sets:
            u.write_sets(s, mode="add")
    return Path(path)


def _set58(func_type: int, name: str, id4: str, node: int, x: np.ndarray, data: np.ndarray,
           label: str, unit: str, abscissa_min: float = 0.0, abscissa_inc: float = 0.0,
           spec: int = 1, den: tuple[str, str] | None = None) -> dict:
    import pyuff

    s = pyuff.prepare_58(
        binary=1, func_type=func_type, id1=name[:80], id4=id4[:80], rsp_node=node, rsp_dir=1,
        ref_node=1, ref_dir=1, num_pts=len(data), abscissa_spacing=1 if func_type == 1 else 0,
        abscissa_min=abscissa_min, abscissa_inc=abscissa_inc, data=data, x=x,
        abscissa_spec_data_type=17 if func_type == 1 else 18, ordinate_spec_data_type=spec,
        orddenom_spec_data_type=0, z_axis_spec_data_type=0,
        abscissa_axis_units_lab="s" if func_type == 1 else "Hz", ordinate_axis_units_lab=unit,
        orddenom_axis_units_lab=den[1] if den else "NONE")
    s["ordinate_axis_lab"] = label
    if den:
        s["orddenom_axis_lab"] = den[0]
    return s
