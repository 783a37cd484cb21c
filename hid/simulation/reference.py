"""Commanded displacements for a tracking test: square waves, sines, chirps or a file.

:func:`reference` builds a :class:`Reference` (displacement in m on the controller step)
from a spec string::

    square:a=0.001,f=0.25,T=8      levels +a / -a (m), frequency f (Hz), duration T (s);
                                   the actuator starts at rest at 0, so the first edge
                                   is the step 0 -> +a at t = 0
    sine:a=0.001,f=2,T=5           a sin(2 pi f t)
    chirp:a=0.0005,f=1-50,T=20     linear sweep f0 -> f1 of amplitude a, with a half-cosine
                                   fade in and out over FADE_PERIODS of f0 (the empirical
                                   closed-loop FRF is estimated from it)
    FILE                           a recording hid reads (CSV ``time [s],displacement
                                   [mm]`` ...): its displacement channel named
                                   command/reference, else its first displacement channel

T defaults to two periods (square, sine) or 20 s (chirp); a is in metres (SI).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hid.errors import DataFormatError, SimulationError
from hid.limits import check_count

#: the keys each synthetic reference takes
KEYS = {"square": ("a", "f", "T"), "sine": ("a", "f", "T"), "chirp": ("a", "f", "T")}
#: periods of the chirp's lowest frequency over which it fades in and out
FADE_PERIODS = 2.0
#: names of the channel that holds the command in a reference or measured file
COMMAND_NAMES = ("command", "reference", "r")


@dataclass(frozen=True)
class Reference:
    """A commanded displacement on the controller step.

    Parameters
    ----------
    dt : float
        Step, s.
    r : numpy.ndarray
        Commanded displacement at t = 0, dt, 2 dt, ..., m.
    kind : str
        ``square``, ``sine``, ``chirp``, ``file`` or ``array`` (samples in memory).
    name : str
        The spec (or file) it came from.
    band_hz : tuple of float, optional
        The chirp's band (f0, f1), Hz; None otherwise.
    metadata : dict, optional
        What the spec said (a, f, T).
    """

    dt: float
    r: np.ndarray
    kind: str
    name: str
    band_hz: tuple[float, float] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        return np.arange(len(self.r)) * self.dt


def _kv(rest: str, spec: str, kind: str) -> dict[str, str]:
    out = {}
    for item in filter(None, rest.split(",")):
        k, sep, v = item.partition("=")
        if not sep or k.strip() not in KEYS[kind]:
            raise SimulationError(f"reference '{spec}': '{item}' is not one of "
                                  f"{', '.join(k + '=...' for k in KEYS[kind])}")
        out[k.strip()] = v.strip()
    return out


def _num(text: str, key: str, spec: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise SimulationError(f"reference '{spec}': {key}={text} is not a number") from None
    if not (np.isfinite(v) and v > 0):
        raise SimulationError(f"reference '{spec}': {key}={text} must be a number > 0")
    return v


def synthetic(kind: str, a: float, f: tuple[float, float], T: float, dt: float,
              spec: str = "") -> Reference:
    """A square, sine or chirp reference (see the module doc); ``f`` is (f0, f1)."""
    f0, f1 = f
    if max(f0, f1) >= 0.5 / dt:
        raise SimulationError(f"reference '{spec}': f reaches the Nyquist frequency "
                              f"{0.5 / dt:g} Hz of dt = {dt:g} s; give a lower frequency")
    n = check_count("steps", np.floor(T / dt + 1e-9) + 1, f"a {T:g} s reference at dt = "
                    f"{dt:g} s")
    t = np.arange(n) * dt
    if kind == "square":
        r = np.where(np.mod(f0 * t, 1.0) < 0.5, a, -a)
    elif kind == "sine":
        r = a * np.sin(2 * np.pi * f0 * t)
    else:
        r = a * np.sin(2 * np.pi * (f0 * t + 0.5 * (f1 - f0) / T * t * t))
        fade = min(FADE_PERIODS / f0, T / 4)
        w = np.ones(n)
        up, down = t < fade, t > T - fade
        w[up] = 0.5 * (1 - np.cos(np.pi * t[up] / fade))
        w[down] = 0.5 * (1 - np.cos(np.pi * (T - t[down]) / fade))
        r = r * w
    return Reference(dt, r, kind, spec or kind, (f0, f1) if kind == "chirp" else None,
                     {"a": a, "f": [f0, f1] if kind == "chirp" else f0, "T": T})


def reference(spec: Any, dt: float) -> Reference:
    """A :class:`Reference` from a spec string or file (module doc), or one passed through.

    Parameters
    ----------
    spec : str, os.PathLike, Reference or tuple
        ``square:a=...,f=...,T=...``, ``sine:...``, ``chirp:a=...,f=F0-F1,T=...``, a
        recording file, a Reference (returned as it is), or samples in memory ``(r, dt)``
        / ``(r, dt, unit)`` (m without a unit; :mod:`hid.simulation.motion_arg`).
    dt : float
        The controller step, s.

    Returns
    -------
    Reference
        The command on the step grid.
    """
    from hid.simulation.motion_arg import samples

    if isinstance(spec, Reference):
        return spec
    got = samples(spec, "reference")
    if got is not None:   # numpy samples with their own step: onto the controller's
        step, r, _ = got
        return _on_grid(np.arange(len(r)) * step, r, dt, "array", "samples in memory")
    s = str(spec)
    kind, sep, rest = s.partition(":")
    if sep and kind in KEYS:
        kv = _kv(rest, s, kind)
        if "a" not in kv or "f" not in kv:
            raise SimulationError(f"reference '{s}': give a= (amplitude, m) and f= (Hz), for "
                                  "example square:a=0.001,f=0.25,T=8")
        lo, _, hi = kv["f"].partition("-") if kind == "chirp" else (kv["f"], "", "")
        if kind == "chirp" and not hi:
            raise SimulationError(f"reference '{s}': a chirp's f is F0-F1 in Hz (for example "
                                  "f=1-50)")
        f = (_num(lo, "f", s), _num(hi or lo, "f", s))
        T = _num(kv["T"], "T", s) if "T" in kv else (20.0 if kind == "chirp" else 2.0 / f[0])
        return synthetic(kind, _num(kv["a"], "a", s), f, T, dt, s)
    return from_file(s, dt)


def displacement_channel(path: str | Path, command: bool, mapping: Any = None,
                         fs: float | None = None):
    """(time, displacement) of a recording file: the command channel (named command /
    reference) when ``command``, else the response (any other displacement channel);
    ``mapping`` and ``fs`` as :func:`hid.io.readers.read` takes them."""
    from hid.io.readers import read

    p = Path(path)
    if not p.exists():
        raise DataFormatError(f"{p}: no such file; give square:a=...,f=...,T=..., sine:..., "
                              "chirp:... or a recording with a displacement channel")
    session = read(p, mapping=mapping, fs=fs)
    for rec in session.recordings:
        disp = [c for c in rec.channels if c.role == "displacement"]
        named = [c for c in disp if c.name.lower() in COMMAND_NAMES]
        rest = [c for c in disp if c not in named]
        pick = (named or rest) if command else (rest or named)
        if pick:
            return rec.time, np.asarray(pick[0].data, float)
    raise DataFormatError(f"{p}: no displacement channel; a reference or measured file needs "
                          "a column like 'displacement [mm]' beside 'time [s]'")


def from_file(path: str | Path, dt: float, mapping: Any = None,
              fs: float | None = None) -> Reference:
    """The command of a recording file, interpolated linearly onto the step ``dt``
    (``mapping`` and ``fs`` as :func:`hid.io.readers.read` takes them)."""
    t, r = displacement_channel(path, command=True, mapping=mapping, fs=fs)
    return _on_grid(t, r, dt, "file", str(path))


def _on_grid(t: np.ndarray, r: np.ndarray, dt: float, kind: str, name: str) -> Reference:
    T = float(t[-1] - t[0])
    n = check_count("steps", np.floor(T / dt + 1e-9) + 1, f"a {T:g} s reference at dt = "
                    f"{dt:g} s")
    grid = np.arange(n) * dt
    return Reference(dt, np.interp(grid, t - t[0], r), kind, name,
                     metadata={"T": T, "file_dt": float(np.median(np.diff(t)))})


__all__ = ["Reference", "reference", "synthetic", "from_file", "displacement_channel"]
