"""Ground motions for the hybrid simulation: records, multisines, sines, squares.

A :class:`GroundMotion` holds uniformly sampled ground acceleration in m/s^2.
:func:`ground_motion` builds one from a spec string::

    elcentro                          the bundled El Centro 1940 N-S record
    FILE.AT2 | FILE.csv               a PEER NGA record or a CSV accelerogram
    sine:f=1,a=0.5,T=10               amplitude a m/s^2, frequency f Hz, duration T s
    square:f=0.5,a=0.5,T=10
    multisine:f=0.5-20,a=0.5,T=20,seed=1,periods=3   random-phase multisine, RMS a m/s^2,
                                      period T, repeated (the FRF skips the first period)

:func:`on_grid` interpolates a record linearly onto the integration step ``dt``;
when ``dt`` does not divide the record step this resamples and says so in a warning.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hid.arguments import named
from hid.datasets.ground_motion import GroundMotion, el_centro, read_accel_csv, read_at2
from hid.errors import Advice, DataFormatError, SimulationError
from hid.limits import check_count

__all__ = ["GroundMotion", "el_centro", "ground_motion", "on_grid", "read_record",
           "synthetic", "scaled"]


def scaled(gm: GroundMotion, factor: float) -> GroundMotion:
    """A copy of ``gm`` with the acceleration multiplied by ``factor``."""
    return GroundMotion(gm.dt, gm.accel * float(factor), gm.name, gm.source,
                        gm.original_unit, {**gm.metadata, "scale": float(factor)})


def read_record(path: str | Path, unit: str | None = None, fs: float | None = None,
                column: int | str | None = None) -> GroundMotion:
    """A PEER .AT2 or CSV accelerogram (readers of :mod:`hid.datasets.ground_motion`);
    ``unit``, ``fs`` and ``column`` as :func:`~hid.datasets.ground_motion.read_accel_csv`
    takes them (a CSV record only)."""
    from hid.io.inputfile import regular_file

    p = Path(path)
    if not p.exists():
        raise DataFormatError(f"{p}: no such ground-motion file; give elcentro, a .AT2 or a "
                              ".csv file, or sine:/square:/multisine:")
    regular_file(p, "ground-motion file")   # a FIFO would block the reader
    if p.suffix.lower() == ".at2":
        return read_at2(p)
    return read_accel_csv(p, unit, fs, column)


#: the keys each synthetic ground motion takes
SYNTHETIC_KEYS = {"sine": ("f", "a", "T", "dt"), "square": ("f", "a", "T", "dt"),
                  "multisine": ("f", "a", "T", "dt", "seed", "periods")}


def _kv(text: str, where: str, kind: str) -> dict[str, str]:
    out = {}
    allowed = SYNTHETIC_KEYS[kind]
    for item in filter(None, text.split(",")):
        k, sep, v = item.partition("=")
        if not sep:
            raise SimulationError(f"ground motion '{where}': '{item}' is not key=value")
        if k.strip() not in allowed:
            raise SimulationError(f"ground motion '{where}': unknown key '{k.strip()}'; "
                                  f"{kind} takes {', '.join(allowed)}")
        out[k.strip()] = v.strip()
    return out


def _number(kv: dict[str, str], key: str, default, where: str, kind=float):
    try:
        return kind(kv.get(key, default))
    except ValueError:
        raise SimulationError(f"ground motion '{where}': {key}={kv[key]} is not "
                              f"{'a whole number' if kind is int else 'a number'}") from None


def _band(f: str, kind: str) -> tuple[float, float]:
    """The frequency (sine, square: one value) or band LO-HI (multisine) in Hz, checked."""
    lo, _, hi = f.partition("-") if kind == "multisine" else (f, "", "")
    try:
        lo_f, hi_f = float(lo), float(hi or lo)
    except ValueError:
        raise SimulationError(f"{kind}: f = '{f}' is not "
                              + ("LO-HI in Hz (for example f=0.5-20)" if kind == "multisine"
                                 else "a frequency in Hz (for example f=1)")) from None
    if not (np.isfinite(lo_f) and np.isfinite(hi_f) and 0 < lo_f <= hi_f):
        raise SimulationError(f"{kind}: f = '{f}' needs 0 < "
                              + ("LO <= HI (for example f=0.5-20)" if kind == "multisine"
                                 else "f (for example f=1)"))
    return lo_f, hi_f


def synthetic(kind: str, f: str = "1", a: float = 0.5, T: float = 10.0, dt: float = 1e-3,
              seed: int = 0, periods: int = 3) -> GroundMotion:
    """sine, square (f in Hz, duration T) or multisine (f = 'lo-hi' Hz band, a its RMS,
    period T, repeated ``periods`` times so the FRF can skip the first one)."""
    if not (0 < T < np.inf and 0 < dt < np.inf and periods >= 1):
        raise SimulationError(f"{kind}: T = {T}, dt = {dt} and periods = {periods} must be "
                              "finite and > 0 (for example T=10)")
    if kind not in SYNTHETIC_KEYS:
        raise SimulationError(f"unknown synthetic ground motion '{kind}'")
    if not np.isfinite(a):
        raise SimulationError(f"{kind}: a = {a} must be a finite acceleration in m/s^2")
    lo_f, hi_f = _band(str(f), kind)
    if hi_f >= 0.5 / dt:
        raise SimulationError(f"{kind}: f = {f} Hz reaches the Nyquist frequency {0.5 / dt:g} Hz "
                              f"of dt = {dt:g} s; give a lower frequency or a smaller dt")
    n = check_count("samples", round(T * (periods if kind == "multisine" else 1) / dt) + 1,
                    f"{kind} ground motion (T = {T:g} s at dt = {dt:g} s)")
    t = np.arange(n) * dt
    if kind in ("sine", "square"):
        x = np.sin(2 * np.pi * lo_f * t)
        acc = a * (x if kind == "sine" else np.sign(x))
    else:
        period = T
        df = 1.0 / period
        k = np.arange(max(1, int(np.ceil(lo_f / df))), int(np.floor(hi_f / df)) + 1)
        if k.size == 0:
            raise SimulationError(f"multisine: no line of the period T = {T:g} s (spacing "
                                  f"{df:g} Hz) lies in f = {f} Hz; widen the band or raise T")
        check_count("samples", float(n) * k.size, f"multisine of {k.size} lines over {n} "
                    "steps (lines x steps)")
        ph = np.random.default_rng(seed).uniform(0, 2 * np.pi, k.size)
        acc = np.zeros(n)
        for j in range(0, k.size, 64):  # 64 lines at a time: memory n x 64, not n x lines
            acc += np.cos(2 * np.pi * np.outer(t, k[j:j + 64] * df) + ph[j:j + 64]).sum(axis=1)
        acc *= a / np.sqrt(np.mean(acc[:-1] ** 2))
        return GroundMotion(dt, acc, f"multisine {lo_f:g}-{hi_f:g} Hz", "synthetic",
                            metadata={"lines_hz": (k * df).tolist(), "period": period,
                                      "periods": periods})
    return GroundMotion(dt, acc, f"{kind} {f} Hz", "synthetic")


def ground_motion(spec, dt: float = 1e-3, unit: str | None = None, fs: float | None = None,
                  column: int | str | None = None) -> GroundMotion:
    """A GroundMotion from a spec string (see the module doc), numpy samples with their dt,
    or pass one through; a record file is read with ``unit``, ``fs`` and ``column``
    (:func:`read_record`)."""
    from hid.simulation.motion_arg import in_memory

    if isinstance(spec, GroundMotion):
        return spec
    gm = in_memory(spec)   # numpy samples with their dt
    if gm is not None:
        return gm
    s = str(spec)
    if s.lower() == "elcentro":
        return el_centro()
    kind, sep, rest = s.partition(":")
    if sep and kind in ("sine", "square", "multisine"):
        kv = _kv(rest, s, kind)
        args = (kv.get("f", "1"), _number(kv, "a", 0.5, s), _number(kv, "T", 10.0, s),
                _number(kv, "dt", dt, s), _number(kv, "seed", 0, s, int),
                _number(kv, "periods", 3, s, int))
        try:
            return synthetic(kind, *args)
        except SimulationError as exc:
            raise SimulationError(f"ground motion '{s}': {exc}") from None
    return read_record(s, unit, fs, column)


def on_grid(gm: GroundMotion, dt: float, duration: float | None = None
            ) -> tuple[np.ndarray, list[str]]:
    """The acceleration at t = 0, dt, 2dt, ... by linear interpolation, and warnings."""
    warnings: list[str] = []
    ratio = gm.dt / dt
    if abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1.0) or round(ratio) < 1:
        warnings.append(f"dt = {dt:g} s does not divide the record step {gm.dt:g} s: the "
                        "record was resampled by linear interpolation")
    T = gm.duration if duration is None else min(float(duration), gm.duration)
    if duration is not None and float(duration) > gm.duration + gm.dt:
        warnings.append(Advice(named("run.duration"), f" = {float(duration):g} s is longer than "
                               f"the ground motion {gm.name or ''} ({gm.duration:g} s): the run "
                               f"stops at {T:g} s, where the record ends"))
    n = check_count("steps", np.floor(T / dt + 1e-9) + 1,
                    f"a {T:g} s run at dt = {dt:g} s")
    t = np.arange(n) * dt
    tr = np.arange(len(gm.accel)) * gm.dt
    return np.interp(t, tr, gm.accel), warnings
