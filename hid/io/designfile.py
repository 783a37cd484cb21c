"""Read and write ``hid.design/1`` design files (TOML): what ``hid simulate`` runs.

Shape (SI; keys whose value does not exist are omitted, TOML has no null)::

    schema = "hid.design/1"
    hid_version = "0.1.0"
    created = "2026-12-15T03:00:00Z"

    [inputs]
    params = "params.toml"          # parameter file as given
    params_sha256 = "ab12..."       # its sha256: a design for another file is an error
    structure = "structure.toml"    # optional (hybrid design)
    structure_sha256 = "..."

    [options]                       # the design() arguments
    stiffness = 10000.0             # N/m, specimen stiffness K (0 = free motion)
    stiffness_range = [0.0, 1e5]    # optional
    scheme = "all"                  # requested: none | ff_r | ff_x | ff_if | all
    kp_fraction = 0.8
    dt = 0.001                      # optional, s
    delay = 0.002                   # optional, s
    stiffness_error = 5.0           # optional, percent
    specimen_mass = 0.0             # kg
    specimen_damping = 0.0          # N s/m

    [controller]                    # what to run
    scheme = "ff_if"                # the control law of hid.models.control
    kp = 1105.5                     # coil volts per metre of displacement error (eq 3.21)
    ff_gain = 0.136                 # g_r / g_x in V/m (ff_r, ff_x) or g_F in V/N (ff_if); 0 none
    ff_gain_unit = "V/N"
    k_ff = 10210.0                  # N/m, stiffness ff_r / ff_x compensate (k + K); absent else
    k_i = 4028.0                    # N/m, I-modification stiffness (0 = off)
    dt = 0.001                      # optional, controller step, s
    unstable = false                # true: the recommended loop is UNSTABLE (hid simulate
    unstable_reason = "UNSTABLE: ..."   # refuses it without controller.allow_unstable)
    kp_lab = 1.123                  # optional, controller volts per sensor unit
    lab_unit = "V/in"               # optional

    [limits.<scheme>]               # one table per designed scheme, V/m
    kp_max = 1528.9
    kp_min = 681.8                  # only where a lower bound exists
    kp_max_robust = 1381.9          # over the stiffness range and error band
    kp_min_robust = 681.8
    kp_max_discrete = 1494.0        # ZOH at dt, when dt given
    kp_max_delay = 1412.4           # with the delay, when given
    delay_margin = 0.0065           # s at kp (absent: infinite)
    ff_gain = 0.0

    [hybrid]                        # with a structure
    scheme = "ff_if"
    kp_min = 0.0
    kp_max = 2041.0
    k_i_min = 3089.5
    k_i_max = 12181.2
    stable_at_design = true
    partition = "physical: the marked spring ..."

    [recommendation]
    text = "1. ..."
    warnings = ["..."]              # every warning of the design (UNSTABLE lines first)
"""

from __future__ import annotations

import datetime as _dt
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from hid.data.finite import clean
from hid.errors import SchemaError
from hid.io.fileio import check_not_input, sha256_file, write_text_atomic
from hid.io.tomldoc import check_keys, check_schema, load_toml
from hid.limits import check_gain
from hid.models.control import SCHEMES

SCHEMA = "hid.design/1"
TOP_KEYS = {"schema", "hid_version", "created", "inputs", "options", "controller", "limits",
            "hybrid", "recommendation"}
CONTROLLER_REQUIRED = ("scheme", "kp", "ff_gain", "k_i")


@dataclass
class DesignFile:
    """The content of a design file (the [controller] table is what simulation uses).

    Each field is one table of the file (see the module docstring for the keys; SI).

    Parameters
    ----------
    controller : dict
        The [controller] table: scheme, kp (V/m), ff_gain, k_i (N/m), dt (s), unstable.
    inputs : dict, optional
        The [inputs] table: parameter and structure files with their sha256.
    options : dict, optional
        The [options] table: the :func:`hid.design.design.design` arguments.
    limits : dict of str to dict, optional
        The [limits.<scheme>] tables: gain limits of each designed scheme, V/m.
    hybrid : dict, optional
        The [hybrid] table (with a structure): the hybrid loop's gain ranges.
    recommendation : dict, optional
        The [recommendation] table: text and warnings.
    meta : dict, optional
        ``hid_version`` and ``created`` (UTC time stamp) of the file.
    """

    controller: dict[str, Any]
    inputs: dict[str, Any] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)
    limits: dict[str, dict[str, float]] = field(default_factory=dict)
    hybrid: dict[str, Any] = field(default_factory=dict)
    recommendation: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def scheme(self) -> str:
        return self.controller["scheme"]

    @property
    def kp(self) -> float:
        return float(self.controller["kp"])

    @property
    def ff_gain(self) -> float:
        return float(self.controller["ff_gain"])

    @property
    def k_i(self) -> float:
        return float(self.controller["k_i"])

    @property
    def dt(self) -> float | None:
        return self.controller.get("dt")


def design_to_dict(result) -> dict[str, Any]:
    """The design-file document of a :class:`hid.design.design.DesignResult`."""
    from hid.version import __version__

    s = result.summary()
    prim = s["schemes"][s["scheme"]]
    ctl: dict[str, Any] = {"scheme": s["scheme"], "kp": s["kp"], "kp_unit": "V/m",
                           "ff_gain": prim["ff_gain"], "ff_gain_unit": prim["ff_gain_unit"],
                           "k_i": (s["recommendation"] or {}).get("k_i", 0.0),
                           "dt": s["dt"], "unstable": result.unstable,
                           "unstable_reason": result.unstable_reason or None}
    if s["scheme"] in ("ff_r", "ff_x"):
        ctl["k_ff"] = result.stiffness_ff
    if "lab_units" in s:
        ctl["kp_lab"] = s["lab_units"]["kp"]
        ctl["lab_unit"] = s["lab_units"]["unit"]
    limits = {name: {k: d[k] for k in ("kp_max", "kp_min", "kp_max_robust", "kp_min_robust",
                                       "kp_max_discrete", "kp_max_delay", "delay_margin",
                                       "delay_margin_infinite", "ff_gain", "kp",
                                       "binding_limit", "kp_fraction_of_binding")}
              for name, d in s["schemes"].items()}
    hyb = s["hybrid"] or {}
    doc = {"schema": SCHEMA, "hid_version": __version__,
           "created": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
           "inputs": s["inputs"],
           "options": {} if result.options is None else result.options.to_dict(),
           "controller": ctl,
           "limits": limits,
           "hybrid": {k: hyb.get(k) for k in ("scheme", "kp", "k_i", "kp_min", "kp_max",
                                              "k_i_min", "k_i_max", "stable_at_design",
                                              "partition")} if hyb else {},
           "recommendation": {"text": (s["recommendation"] or {}).get("text", ""),
                              "warnings": list(s["warnings"])}}
    return clean(doc, "drop")


def write_design(result, path: str | os.PathLike, force: bool = False) -> Path:
    """Write ``result`` as a ``hid.design/1`` file (atomic; refuses to overwrite).

    Parameters
    ----------
    result : DesignResult
        The design to write (from :func:`hid.design.design.design`).
    path : str or os.PathLike
        The destination file.
    force : bool, default False
        Overwrite an existing file; otherwise :class:`~hid.errors.OutputExistsError`.
        The design's own parameter or structure file is never overwritten.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    inputs = result.inputs
    check_not_input(path, [] if inputs is None else [inputs.params, inputs.structure])
    return write_text_atomic(path, tomli_w.dumps(design_to_dict(result)), force)


def read_design(path: str | os.PathLike) -> DesignFile:
    """Read and validate a design file; :class:`SchemaError` names the key at fault.

    Parameters
    ----------
    path : str or os.PathLike
        A ``hid.design/1`` file (as written by :func:`write_design` or ``hid design``).

    Returns
    -------
    DesignFile
        The file's tables.
    """
    from hid.io.fileio import as_path

    p = as_path(path, "path", "a design file path (str or os.PathLike)")
    return design_from_dict(load_toml(p, "design file"), str(p))


def design_from_dict(doc: dict[str, Any], where: str = "<design>") -> DesignFile:
    check_schema(doc, SCHEMA, where)
    check_keys(doc, TOP_KEYS, where)
    ctl = doc.get("controller")
    if not isinstance(ctl, dict):
        raise SchemaError(f"{where}: missing [controller] table")
    missing = [k for k in CONTROLLER_REQUIRED if k not in ctl]
    if missing:
        raise SchemaError(f"{where}: [controller] lacks {', '.join(missing)}")
    if ctl["scheme"] not in SCHEMES:
        raise SchemaError(f"{where}: controller.scheme = {ctl['scheme']!r}; use one of "
                          f"{', '.join(SCHEMES)}")
    for key in ("kp", "ff_gain", "k_i", "dt"):
        if key in ctl and not (isinstance(ctl[key], int | float) and np.isfinite(ctl[key])):
            raise SchemaError(f"{where}: controller.{key} = {ctl[key]!r} is not a number")
    if not ctl["kp"] > 0 or ctl["k_i"] < 0 or ("dt" in ctl and not ctl["dt"] > 0):
        raise SchemaError(f"{where}: controller needs kp > 0, k_i >= 0 and dt > 0")
    for key in ("kp", "ff_gain", "k_i", "k_ff"):
        if key in ctl:
            check_gain(ctl[key], SchemaError, f"{where}: controller.{key}")
    if "dt" in ctl and ctl["dt"] > 1.0:
        raise SchemaError(f"{where}: controller.dt = {ctl['dt']:g} s; a controller step is at "
                          "most 1 s (check the unit)")
    return DesignFile(ctl, doc.get("inputs", {}), doc.get("options", {}), doc.get("limits", {}),
                      doc.get("hybrid", {}), doc.get("recommendation", {}),
                      {k: doc.get(k) for k in ("hid_version", "created")})


def check_params_match(design: DesignFile, params_path: str | os.PathLike,
                       where: str = "<design>") -> None:
    """Raise :class:`SchemaError` unless ``params_path`` is the file the design was made for.

    Parameters
    ----------
    design : DesignFile
        The design, whose ``inputs`` record the parameter file's sha256.
    params_path : str or os.PathLike
        The parameter file about to be used with it.
    where : str, default "<design>"
        The design's name (its path) for the error message.

    Returns
    -------
    None
        Returns only when the parameter file's sha256 matches the recorded one.
    """
    want = design.inputs.get("params_sha256")
    if want is None:
        raise SchemaError(f"{where}: the design records no parameter file hash; redo it "
                          "with hid design PARAMS.toml")
    got = sha256_file(params_path)
    if got != want:
        raise SchemaError(f"{where}: made for parameter file {design.inputs.get('params')!r} "
                          f"(sha256 {want[:12]}...), not {str(params_path)!r} (sha256 "
                          f"{got[:12]}...); redo hid design with this parameter file")
