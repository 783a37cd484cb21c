"""The test plan file, ``hid.plan/1``: one rehearsal of a hybrid or tracking test as TOML.

A plan names everything a run needs, so a lab can version, review and rerun it::

    schema = "hid.plan/1"
    seed = 0

    [structure]                  # the numerical substructure; its marked physical spring
    file = "structure.toml"      # is the partition (no file: the thesis 3-DOF chain)
    integrator = "caa"

    [actuator]                   # the identified electromagnetic actuator ...
    params = "params.toml"

    [transfer]                   # ... or a linear transfer system and its controller
    system = "transfer_servohydraulic.toml"
    controller = "sample_controller.toml"

    [controller]
    design = "design.toml"       # and/or kp, k_i, scheme ...

    [specimen]
    kind = "spring"      # or stiffening, contact, friction, msd, bouc_wen, a hid.specimen/1 file

    [excitation]
    ground_motion = "elcentro"   # or a .AT2/.csv file, sine:..., ...; or reference = WAVE
                                 # a .csv record: ground_motion_unit = "g" if its header
                                 # states none, ground_motion_fs, ground_motion_column;
                                 # map = "V1=displacement:mm", fs: a reference/measured file
    scale = 1.0

    [realism]                    # sensor noise; the transfer-system lab's converters, delay
    noise_x = 0.0

    [limits]                     # hardware limits (SI) and the run-size guards
    current = 8.0

    [monte_carlo]
    draws = 100

Every key is in :data:`FIELDS` (its type, default, the Python argument of
:func:`hid.simulation.simulate.simulate` it sets, and what it means); ``hid simulate
--set KEY=VALUE`` sets any one of them. A relative path is relative to the plan file's
folder. A wrong key or value is a one-line :class:`~hid.errors.SchemaError` naming the
file, the key and the fix. :func:`read_plan` returns the checked flat dict (key ->
value, paths absolute); :func:`write_plan` writes one atomically, never over an existing
file without ``force``.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

from hid.arguments import is_real
from hid.errors import SchemaError
from hid.limits import MAX_SAMPLES, MAX_STEPS

SCHEMA = "hid.plan/1"


class Field(NamedTuple):
    """One key of a plan: its kind (``path``, ``source`` = a file or a name, ``str``,
    ``float``, ``int``, ``bool``), default (None: left out), the Python argument of
    ``simulate`` it sets, its meaning, for a number its range (lo, hi, lo open), and
    for a string the values it may take (None: any)."""

    kind: str
    default: Any
    argument: str
    doc: str
    bounds: tuple | None = None
    choices: tuple | None = None


#: the plan's keys, ``section.key`` (``seed`` at the top)
FIELDS: dict[str, Field] = {
    "seed": Field("int", 0, "noise.seed", "seed of the sensor noise, the transfer-system "
                  "lab's noise and the Monte-Carlo draws", (0, None, False)),
    "structure.file": Field("path", None, "structure", "hid.structure/1 file; its marked "
                            "physical spring is the partition (none: the thesis 3-DOF chain "
                            "of Fig 7.1)"),
    "structure.integrator": Field("str", None, "run.integrator", "integrator (hid "
                                  "integrators; none: caa, or rk4 through a transfer system)"),
    "structure.alpha": Field("float", None, "run.alpha", "the integrator's alpha",
                             (-1.0, 1.0, False)),
    "structure.rho": Field("float", None, "run.rho", "the integrator's rho"),
    "structure.dt": Field("float", None, "run.dt", "controller and integration step, s "
                          "(none: 1e-3, or 1/4096 through a transfer system)", (0, 1.0, True)),
    "actuator.params": Field("path", None, "params", "hid.params/1 file of the identified "
                             "electromagnetic actuator (or give transfer.system)"),
    "actuator.kind": Field("str", "model", "actuator.kind", "model (the identified "
                           "actuator) or ideal (perfect tracking)"),
    "actuator.delay": Field("float", None, "actuator.delay", "loop delay tau_xs_v, s (none: "
                            "the parameter file's)", (0, None, False)),
    "actuator.u_max": Field("float", None, "actuator.u_max", "amplifier limit on the coil "
                            "voltage, V (saturation)"),   # its range: ActuatorOptions
    "actuator.extrapolation": Field("int", 0, "actuator.extrapolation", "Lagrange "
                                    "extrapolation order of the command (0: off)",
                                    (0, None, False)),
    "actuator.extrapolation_lead": Field("float", None, "actuator.extrapolation_lead",
                                         "extrapolation lead, s (none: the actuator delay)",
                                         (0, 1.0, False)),
    "transfer.system": Field("source", None, "transfer.system", "hid.transfer/1 file (tf, "
                             "ss, servohydraulic, hydraulic) or 'ideal', instead of "
                             "actuator.params"),
    "transfer.controller": Field("path", None, "transfer.controller", "hid.controller/1 "
                                 "tracking controller of the transfer system"),
    "transfer.pad": Field("float", 0.0, "transfer.pad", "seconds of zeros before and after "
                          "the record (the vRTHS benchmark pads 5)", (0, None, False)),
    "transfer.perturb": Field("int", 0, "transfer.perturb", "also run this many perturbed "
                              "plants (a servohydraulic file)", (0, None, False)),
    "controller.design": Field("path", None, "design", "hid.design/1 file (the gains, "
                               "scheme and K_I designed)"),
    "controller.scheme": Field("str", None, "gains.scheme", "none, ff_r, ff_x or ff_if "
                               "(none: the design's, else ff_if)"),
    "controller.kp": Field("float", None, "gains.kp", "proportional gain, coil V per m "
                           "(current mode: Kp_c, stimulus units per m)", (0, 1e12, True)),
    "controller.amplifier": Field("str", "voltage", "amplifier", "voltage or current: a "
                                  "tracking test (excitation.reference) in current mode "
                                  "runs inside the current amplifier's loop (f_ic, f_ia) "
                                  "with controller.kp as Kp_c, stimulus units per m",
                                  choices=("voltage", "current")),
    "controller.k_i": Field("float", None, "gains.k_i", "I-modification stiffness K_I, N/m",
                            (0, 1e12, False)),
    "controller.pid_ki": Field("float", 0.0, "gains.pid_ki", "PID integral gain, V/(m s)"),
    "controller.pid_kd": Field("float", 0.0, "gains.pid_kd", "PID derivative gain, V s/m"),
    "controller.gain_schedule": Field("str", None, "gains.gain_schedule", "vary Kp with "
                                      "the specimen's tangent stiffness: law or online"),
    "controller.dynamic_ff": Field("str", None, "gains.dynamic_ff", "run the filtered "
                                   "dynamic force feedforward (ff_if): design or "
                                   "ORDER@CUTOFF_HZ; compared with the run without it"),
    "controller.allow_unstable": Field("bool", False, "allow_unstable", "run a design "
                                       "flagged UNSTABLE anyway (refused otherwise)"),
    "specimen.kind": Field("source", "spring", "specimen", "spring, stiffening, contact, "
                           "friction, msd, bouc_wen, or a hid.specimen/1 file"),
    "excitation.ground_motion": Field("source", "elcentro", "ground_motion", "elcentro, a "
                                      ".AT2 or .csv file, sine:f=1,a=0.5,T=10, square:..., "
                                      "multisine:f=0.5-20,a=0.5,T=20"),
    "excitation.ground_motion_unit": Field("str", None, "ground_motion.unit", "the "
                                           "acceleration unit of a .csv ground motion "
                                           "whose header states none: g, m/s^2, cm/s^2, "
                                           "gal"),
    "excitation.ground_motion_fs": Field("float", None, "ground_motion.fs", "the sample "
                                         "rate, Hz, of a .csv ground motion without time "
                                         "column", (0, 1e7, True)),
    "excitation.ground_motion_column": Field("str", None, "ground_motion.column", "the "
                                             "acceleration column of a .csv ground motion: "
                                             "its header name or its position from 1"),
    "excitation.scale": Field("float", 1.0, "run.scale", "factor on the ground motion",
                              (-1e3, 1e3, False)),
    "excitation.duration": Field("float", None, "run.duration", "simulate only this long, s"),
    "excitation.reference": Field("source", None, "reference", "a tracking test of the "
                                  "actuator alone instead: square:a=0.001,f=0.25,T=8, "
                                  "sine:..., chirp:a=...,f=1-50,T=20 or a recording file"),
    "excitation.measured": Field("path", None, "measured", "with reference: a recorded lab "
                                 "response to compare with"),
    "excitation.map": Field("str", None, "mapping", "roles and units of the reference or "
                            "measured file's columns it does not name: COLUMN=ROLE:UNIT, "
                            "comma-separated (V1=displacement:mm,V2=skip)"),
    "excitation.fs": Field("float", None, "fs", "the sample rate, Hz, of a reference or "
                           "measured file without a time column", (0, 1e7, True)),
    "realism.noise_x": Field("float", 0.0, "noise.x", "displacement sensor noise std, m",
                             (None, 1.0, False)),
    "realism.noise_f": Field("float", 0.0, "noise.F", "load-cell noise std, N",
                             (None, 1e6, False)),
    "realism.lab_noise": Field("bool", True, "transfer.noise", "the transfer-system lab's "
                               "sensor noise"),
    "realism.converters": Field("bool", True, "transfer.converters", "the transfer-system "
                                "lab's A/D and D/A saturation and quantisation"),
    "realism.force_delay": Field("bool", True, "transfer.force_delay", "the transfer-system "
                                 "lab's one-sample delay of the measured force"),
    **{f"limits.{q}": Field("float", None, f"limits.{q}", f"{q} limit ({u}); over the "
                            "parameter file's [limits]", (0, None, True))
       for q, u in (("current", "A"), ("voltage", "V"), ("stroke", "m"),
                    ("velocity", "m/s"), ("force", "N"))},
    "limits.max_samples": Field("int", MAX_SAMPLES, "samples", "refuse a generated ground "
                                "motion of more samples than this", (1, None, False)),
    "limits.max_steps": Field("int", MAX_STEPS, "steps", "refuse a run of more time steps "
                              "than this", (1, None, False)),
    "monte_carlo.draws": Field("int", None, "monte_carlo", "also rehearse over this many "
                               "draws of the fit's uncertainty", (1, None, False)),
    "monte_carlo.scheduler": Field("str", None, "scheduler", "Dask scheduler: "
                                   "tcp://HOST:PORT, local or synchronous"),
}

_KINDS = {"path": "a file path (a string)", "source": "a name or a file path (a string)",
          "str": "a string", "float": "a number", "int": "a whole number",
          "bool": "true or false"}


def defaults() -> dict[str, Any]:
    """Every key with its default (None where the key is left out)."""
    return {k: f.default for k, f in FIELDS.items()}


def check_value(key: str, value: Any, where: str) -> Any:
    """``value`` checked (and an int made a float where a number is asked) for ``key``.

    Parameters
    ----------
    key : str
        The plan key (``controller.kp``).
    value : Any
        Its value (None: left out, the default).
    where : str
        Where the value came from, for the message (``plan.toml: controller.kp``).

    Returns
    -------
    Any
        The value.

    Raises
    ------
    SchemaError
        Naming ``where``, what was given, and what is allowed.
    """
    if key not in FIELDS:
        raise SchemaError(f"{where}: unknown plan key {key!r}{_near(key)}")
    f = FIELDS[key]
    if value is None:
        return None
    ok = {"path": isinstance(value, str | os.PathLike),
          "source": isinstance(value, str | os.PathLike), "str": isinstance(value, str),
          "float": is_real(value), "bool": isinstance(value, bool),
          "int": isinstance(value, int) and not isinstance(value, bool)}[f.kind]
    if not ok:
        raise SchemaError(f"{where} = {value!r}: must be {_KINDS[f.kind]} ({f.doc})")
    if f.kind == "float":
        value = float(value)
        if not math.isfinite(value):
            raise SchemaError(f"{where} = {value}: must be a finite number ({f.doc})")
    if f.choices and value not in f.choices:
        raise SchemaError(f"{where} = {value!r}: must be {' or '.join(f.choices)} ({f.doc})")
    if f.bounds and f.kind in ("float", "int"):
        lo, hi, lo_open = f.bounds
        if (lo is not None and (value <= lo if lo_open else value < lo)) or \
                (hi is not None and value > hi):
            rng = " and ".join(s for s in (
                "" if lo is None else f"{'>' if lo_open else '>='} {lo:g}",
                "" if hi is None else f"<= {hi:g}") if s)
            raise SchemaError(f"{where} = {value}: must be {rng} ({f.doc}); fix the value"
                              + (" or leave it out" if f.default is None else ""))
    return os.fspath(value) if f.kind in ("path", "source") else value


def parse_value(key: str, text: str, where: str) -> Any:
    """A ``KEY=VALUE`` value from the command line: a TOML value (``1e-3``, ``true``,
    ``"x"``), else the text itself as a string; checked for ``key``."""
    kind = FIELDS[key].kind if key in FIELDS else "str"
    if kind in ("path", "source", "str"):
        value: Any = text
    else:
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
    return check_value(key, value, where)


def _resolve(key: str, value: Any, base: Path) -> Any:
    """A relative path made absolute against ``base``; a source only if it is a file."""
    kind = FIELDS[key].kind
    if value is None or kind not in ("path", "source"):
        return value
    p = Path(value).expanduser()
    if p.is_absolute():
        return str(p)
    if kind == "path" or (base / p).is_file():
        return str((base / p).resolve())
    return value


def from_document(doc: Mapping[str, Any], where: str, base: Path) -> dict[str, Any]:
    """The flat, checked plan (key -> value) of a parsed ``hid.plan/1`` document."""
    if doc.get("schema") != SCHEMA:
        raise SchemaError(f"{where}: schema is {doc.get('schema')!r}; a test plan starts "
                          f"with schema = \"{SCHEMA}\"")
    flat = defaults()
    sections = {k.partition(".")[0] for k in FIELDS if "." in k}
    for name, value in doc.items():
        if name == "schema":
            continue
        if name in sections:
            if not isinstance(value, Mapping):
                raise SchemaError(f"{where}: [{name}] must be a table of keys")
            items = [(f"{name}.{k}", v) for k, v in value.items()]
        else:
            items = [(name, value)]
        for key, v in items:
            if key not in FIELDS:
                raise SchemaError(f"{where}: unknown key {key!r}{_near(key)}")
            flat[key] = _resolve(key, check_value(key, v, f"{where}: {key}"), base)
    return flat


def _near(key: str) -> str:
    """'; did you mean K?' for the plan key nearest a misspelt one (the same name in
    another section, else the closest spelling), else the list of every key."""
    import difflib

    near = [k for k in FIELDS if k.rpartition(".")[2] == key.rpartition(".")[2]]
    near = near or difflib.get_close_matches(key, list(FIELDS), n=1, cutoff=0.75)
    return (f"; did you mean {near[0]}?" if near
            else f"; the keys of {SCHEMA} are {', '.join(FIELDS)}")


def read_plan(path: str | os.PathLike) -> dict[str, Any]:
    """Read and check a ``hid.plan/1`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The plan file (TOML).

    Returns
    -------
    dict
        Key (``section.key``) -> value, every key of :data:`FIELDS`; paths absolute.
    """
    from hid.io.tomldoc import load_toml

    doc = load_toml(path, "test plan")
    return from_document(doc, str(path), Path(path).resolve().parent)


def to_document(flat: Mapping[str, Any], base: Path | None = None) -> dict[str, Any]:
    """The nested TOML document of a flat plan; a default is left out, and a path under
    ``base`` (the plan file's folder) is written relative to it."""
    doc: dict[str, Any] = {"schema": SCHEMA}
    for key, value in flat.items():
        f = FIELDS[key]
        if value is None or (value == f.default and key != "seed"):
            continue
        if f.kind in ("path", "source") and base is not None and Path(value).is_absolute():
            rel = os.path.relpath(value, base)
            value = rel if not rel.startswith("..") else value
        section, _, name = key.rpartition(".")
        (doc.setdefault(section, {}) if section else doc)[name] = value
    return doc


def write_plan(flat: Mapping[str, Any], path: str | os.PathLike, force: bool = False) -> Path:
    """Write a plan as ``hid.plan/1`` TOML, atomically; refuses to overwrite without ``force``.

    Parameters
    ----------
    flat : mapping
        Key -> value, as :func:`read_plan` returns.
    path : str or os.PathLike
        The file to write.
    force : bool, default False
        Overwrite an existing file.

    Returns
    -------
    Path
        The file written.
    """
    import tomli_w

    from hid.io.fileio import check_writable, write_text_atomic

    p = check_writable(path, force)
    text = ("# hid test plan: run it with `hid simulate " + p.name + "`\n"
            + tomli_w.dumps(to_document(flat, p.resolve().parent)))
    return write_text_atomic(p, text, force)


__all__ = ["SCHEMA", "FIELDS", "Field", "defaults", "check_value", "parse_value",
           "from_document", "read_plan", "to_document", "write_plan"]
