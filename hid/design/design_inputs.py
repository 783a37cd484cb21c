"""The inputs of :func:`hid.design.design.design` and their validation: the
arguments' ranges, the parameter and structure files (with their sha256), the loop delay
(given or the parameter file's ``tau_xs_v``) and the lab units of the gains.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hid.arguments import is_pair
from hid.arguments import named as _named
from hid.design.result_types import (
    InputFiles,
    LabUnits,
)
from hid.errors import DesignError, Fix
from hid.limits import check_delay, check_gain
from hid.models.control import SCHEMES
from hid.models.params import ParameterSet, as_parameter_set
from hid.models.structure import Structure


def validate_args(stiffness, stiffness_range, kp, kp_fraction, dt, delay, stiffness_error,
                  scheme, names: Mapping[str, str] | None = None) -> None:
    """Each argument in its range, or a DesignError naming it (``names`` maps a flat
    keyword to the argument the value came from, e.g. ``kp`` -> ``gains.kp``)."""
    def _arg(name: str):
        return _named((names or {}).get(name, name))

    if not np.isfinite(stiffness) or stiffness < 0:
        raise DesignError(_arg("stiffness"), f" = {stiffness} N/m is " + ("negative" if
                          stiffness < 0 else "not a finite number") + "; give K >= 0 (0 is "
                          "free motion)")
    if stiffness_range is not None and not (is_pair(stiffness_range) and 0 <= stiffness_range[0]
                                            < stiffness_range[1] < np.inf):
        raise DesignError(_arg("stiffness_range"), f" = {stiffness_range} must be LO:HI "
                          "with 0 <= LO < HI < inf")
    for name, value in (("stiffness", stiffness), ("kp", kp), *(
            ("stiffness_range", v) for v in (stiffness_range or ()))):
        check_gain(value, DesignError, _arg(name))   # 1e300: nothing physical
    check_delay(delay, DesignError, _arg("delay"), positive=True)
    if dt is not None and not 0 < dt < np.inf:
        raise DesignError(_arg("dt"), f" = {dt} s is not positive; give the controller step "
                          "> 0 s")
    if kp is not None and not 0 < kp < np.inf:
        raise DesignError(_arg("kp"), f" = {kp} V/m must be > 0 and finite")
    if not 0 < kp_fraction < 1:
        raise DesignError(_arg("kp_fraction"), f" = {kp_fraction} must be between 0 and 1 "
                          "(e.g. 0.8)")
    if stiffness_error is not None and not 0 <= stiffness_error < 100:
        raise DesignError(_arg("stiffness_error"), f" = {stiffness_error} % must be in "
                          "[0, 100)")
    if scheme != "all" and scheme not in SCHEMES:
        if names and "scheme" in names:
            raise DesignError(_arg("scheme"), f" = '{scheme}' is unknown; use one of "
                              f"{', '.join(SCHEMES)} or all")
        raise DesignError(f"unknown scheme '{scheme}'; use one of {', '.join(SCHEMES)} or all")


def validate_estimate(stiffness_estimate: float | None, argument: str = "stiffness_estimate"
                      ) -> None:
    if stiffness_estimate is not None and not 0 < stiffness_estimate < np.inf:
        raise DesignError(_named(argument), f" = {stiffness_estimate} N/m must be "
                          "> 0 and finite (the stiffness the feedforward assumes)")


def validate_specimen(specimen_mass: float, specimen_damping: float,
                      names: Mapping[str, str] | None = None) -> None:
    for name, value, unit in (("specimen_mass", specimen_mass, "kg"),
                              ("specimen_damping", specimen_damping, "N s/m")):
        if not 0 <= value < np.inf:
            raise DesignError(_named((names or {}).get(name, name)), f" = {value} {unit} must "
                              "be >= 0 and finite (0: none)")


def physical_spring(structure: Structure, where: str) -> float:
    """The specimen stiffness a structure file implies: its physical spring."""
    if structure.physical is None and not structure.physical_dofs:
        raise DesignError(f"{where}: the structure has no physical spring; mark one "
                          "(physical_spring = 1)", fix=Fix("stiffness", "K", text="or give"))
    return float(structure.physical_stiffness)


def load_inputs(params, structure) -> tuple[ParameterSet, Structure | None, InputFiles]:
    from hid.io.fileio import sha256_file
    from hid.io.paramfile import read_params
    from hid.io.structfile import read_structure

    files: dict[str, Any] = {}
    ps = as_parameter_set(params)
    if ps is None:
        files["params"] = str(params)
        ps = read_params(params)
        files["params_sha256"] = sha256_file(params)
    if structure is not None and not isinstance(structure, Structure):
        from hid.io.fileio import as_path

        as_path(structure, "structure", "a Structure or a structure-file path")
    if isinstance(structure, (str, os.PathLike)):
        files["structure"] = str(structure)
        files["structure_sha256"] = sha256_file(structure) if Path(structure).exists() else None
        structure = read_structure(structure)
    return ps, structure, InputFiles(**files)


def loop_delay(ps: ParameterSet, delay: float | None) -> tuple[float | None, str]:
    if delay is not None:
        return float(delay), "given"
    tau = ps.delays.get("xs_v")
    if tau:
        return float(tau), "parameter file tau_xs_v"
    return None, "none"


def lab_units(ps: ParameterSet) -> LabUnits | None:
    sens = ps.sensors.get("displacement", {})
    if "m_per_unit" not in sens or "G_v" not in ps:
        return None
    unit = sens.get("unit", "unit")
    return LabUnits(f"V/{unit}", float(sens["m_per_unit"]) / ps["G_v"],
                    f"controller volts per {unit} of displacement error = Kp / G_v * "
                    f"m_per_unit (the thesis labels this unit '{unit}/V')")
