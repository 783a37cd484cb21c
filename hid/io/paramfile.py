"""Read and write ``hid.params/1`` parameter files (TOML), strictly validated.

Shape::

    schema = "hid.params/1"
    actuator = "electromagnetic"        # or "hydraulic"
    [parameters.m]
    value = 2.275
    unit = "kg"
    std = 0.004                          # optional
    status = "estimated"                 # estimated | known | assumed | unidentifiable
    [correlation]                        # optional
    names = ["m", "k"]
    matrix = [[1.0, 0.1], [0.1, 1.0]]
    [covariance]                         # optional: the estimates' covariance (SI^2),
    names = ["m", "k"]                   # used by Monte-Carlo draws instead of std and
    matrix = [[1.6e-5, 2e-4], [2e-4, 0.25]]  # correlation
    [sensors.displacement]               # optional: how the lab reads a sensor
    unit = "in"
    m_per_unit = 0.0254
    [provenance]                         # inputs with sha256, hid version, date, options
    [diagnostics]                        # fit diagnostics (free form)
    [identifiability]                    # identifiability verdicts (free form)
"""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from hid.arguments import shown
from hid.data.finite import clean
from hid.errors import SchemaError
from hid.io.fileio import write_text_atomic
from hid.io.tomldoc import check_keys, check_schema, load_toml
from hid.models.params import (
    DELAY_PREFIX,
    DELAY_UNIT,
    STATUSES,
    Parameter,
    ParameterSet,
    parameter_table,
)

SCHEMA = "hid.params/1"
TOP_KEYS = {"schema", "actuator", "parameters", "correlation", "covariance", "sensors",
            "provenance", "diagnostics", "identifiability", "limits"}
PARAM_KEYS = {"value", "unit", "std", "status", "note"}
#: plausible magnitudes of a non-zero parameter value, SI: beyond them a file holds a typo
#: (1e300, 1e-300) that would overflow or underflow the models downstream
PLAUSIBLE = (1e-15, 1e15)
#: the longest plausible path delay, s (an actuator loop delay is milliseconds)
MAX_DELAY_S = 10.0


def read_params(path: str | os.PathLike) -> ParameterSet:
    """Read and validate a parameter file; :class:`SchemaError` names the key at fault.

    Parameters
    ----------
    path : str or os.PathLike
        The parameter file (TOML, as written by :func:`write_params` or ``hid fit``).

    Returns
    -------
    ParameterSet
        The actuator type, the parameters (SI values with standard deviations), the
        correlation matrix and the sensor, provenance and diagnostics tables.
    """
    from hid.io.fileio import as_path

    p = as_path(path, "path", "a parameter file path (str or os.PathLike)")
    return params_from_dict(load_toml(p, "parameter file"), str(p))


def params_from_dict(doc: dict[str, Any], where: str = "<params>") -> ParameterSet:
    """Validate a parsed parameter document and build the :class:`ParameterSet`."""
    check_schema(doc, SCHEMA, where)
    check_keys(doc, TOP_KEYS, where)
    actuator = doc.get("actuator")
    if actuator not in ("electromagnetic", "hydraulic"):
        raise SchemaError(f"{where}: actuator is {actuator!r}; use 'electromagnetic' or "
                          "'hydraulic'")
    table = parameter_table(actuator)
    raw = doc.get("parameters")
    if not isinstance(raw, dict) or not raw:
        raise SchemaError(f"{where}: missing [parameters] table")
    ps = ParameterSet(actuator)
    for name, entry in raw.items():
        ps.parameters[name] = _parameter(name, entry, table, where)
    missing = [n for n, spec in table.items() if spec[3] and n not in ps.parameters]
    if missing:
        raise SchemaError(f"{where}: missing required parameter(s) {', '.join(missing)} for "
                          f"a {actuator} actuator; add [parameters.{missing[0]}]")
    _read_correlation(doc.get("correlation"), ps, where)
    _read_covariance(doc.get("covariance"), ps, where)
    for key in ("sensors", "provenance", "diagnostics", "identifiability"):
        val = doc.get(key, {})
        if not isinstance(val, dict):
            raise SchemaError(f"{where}: [{key}] must be a table")
        setattr(ps, key, val)
    if "limits" in doc:   # the rig's hardware limits, SI (checked: numbers > 0, known names)
        from hid.models.hardware import HardwareLimits

        ps.limits = HardwareLimits.of(doc["limits"], f"{where}: [limits]").to_dict()
    for sensor, table in ps.sensors.items():
        if isinstance(table, dict) and "m_per_unit" in table:
            from hid.data.validate import check_gain

            check_gain(table["m_per_unit"], f"{where}: sensors.{sensor}.m_per_unit")
    return ps


def _parameter(name: str, entry: Any, table: dict, where: str) -> Parameter:
    key = f"parameters.{name}"
    is_delay = name.startswith(DELAY_PREFIX) and len(name) > len(DELAY_PREFIX)
    if name not in table and not is_delay:
        raise SchemaError(f"{where}: unknown parameter [{key}]; known: "
                          f"{', '.join(table)} and tau_<path> delays")
    if not isinstance(entry, dict):
        raise SchemaError(f"{where}: [{key}] must be a table with value and unit")
    extra = set(entry) - PARAM_KEYS
    if extra:
        raise SchemaError(f"{where}: [{key}] has unknown key(s) {', '.join(sorted(extra))}")
    if "value" not in entry or "unit" not in entry:
        raise SchemaError(f"{where}: [{key}] needs both 'value' and 'unit'")
    value = entry["value"]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SchemaError(f"{where}: {key}.value = {value!r} is not a finite number")
    unit = DELAY_UNIT if is_delay else table[name][0]
    if entry["unit"] != unit:
        raise SchemaError(f"{where}: {key}.unit is {entry['unit']!r}; expected {unit!r} (SI)")
    positive = True if is_delay else table[name][2]
    if is_delay and value < 0:
        raise SchemaError(f"{where}: {key}.value = {value} must be >= 0 s")
    if not is_delay and positive and value <= 0:
        raise SchemaError(f"{where}: {key}.value = {value} is non-physical; it must be > 0")
    if not is_delay and not positive and value < 0:
        raise SchemaError(f"{where}: {key}.value = {value} is non-physical; it must be >= 0")
    _check_plausible(key, value, unit, is_delay, where)
    std = entry.get("std")
    if std is not None and (isinstance(std, bool) or not isinstance(std, int | float)
                            or not 0 <= std < math.inf):
        raise SchemaError(f"{where}: {key}.std = {std!r} must be a finite number >= 0 "
                          "(leave std out if it is not known)")
    status = entry.get("status", "estimated")
    if status not in STATUSES:
        raise SchemaError(f"{where}: {key}.status = {status!r}; use one of {', '.join(STATUSES)}")
    return Parameter(name, float(value), unit, None if std is None else float(std), status,
                     str(entry.get("note", "")))


def _check_plausible(key: str, value: float, unit: str, is_delay: bool, where: str) -> None:
    lo, hi = PLAUSIBLE
    if value != 0 and not lo <= abs(value) <= hi:
        raise SchemaError(f"{where}: {key}.value = {value:g} {unit} is implausible (outside "
                          f"{lo:g}..{hi:g} in SI); check the number and its unit")
    if is_delay and value > MAX_DELAY_S:
        raise SchemaError(f"{where}: {key}.value = {value:g} s is implausible for a loop delay "
                          f"(at most {MAX_DELAY_S:g} s); check the number (SI: seconds)")


def _read_correlation(corr: Any, ps: ParameterSet, where: str) -> None:
    if corr is None:
        return
    if not isinstance(corr, dict) or set(corr) != {"names", "matrix"}:
        raise SchemaError(f"{where}: [correlation] needs exactly 'names' and 'matrix'")
    names = list(corr["names"])
    bad = [n for n in names if n not in ps.parameters]
    if bad:
        raise SchemaError(f"{where}: correlation.names has unknown parameter(s) {bad}")
    try:
        mat = np.asarray(corr["matrix"], dtype=float)
    except (TypeError, ValueError):
        raise SchemaError(f"{where}: correlation.matrix is not a numeric matrix") from None
    if mat.shape != (len(names), len(names)):
        raise SchemaError(f"{where}: correlation.matrix is {mat.shape}; expected "
                          f"{len(names)}x{len(names)} for its names")
    if not np.allclose(mat, mat.T, atol=1e-9) or np.any(np.abs(mat) > 1 + 1e-9):
        raise SchemaError(f"{where}: correlation.matrix must be symmetric with |r| <= 1")
    ps.correlation_names, ps.correlation = names, mat


def _read_covariance(cov: Any, ps: ParameterSet, where: str) -> None:
    if cov is None:
        return
    if not isinstance(cov, dict) or set(cov) != {"names", "matrix"}:
        raise SchemaError(f"{where}: [covariance] needs exactly 'names' and 'matrix'")
    names = cov["names"]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise SchemaError(f"{where}: covariance.names must be a list of parameter names "
                          "(for example [\"R\", \"Bl\"])")
    bad = [n for n in names if n not in ps.parameters]
    if bad or len(set(names)) != len(names):
        raise SchemaError(f"{where}: covariance.names has unknown or repeated parameter(s) "
                          f"{bad or names}")
    try:
        mat = np.asarray(cov["matrix"], dtype=float)
    except (TypeError, ValueError):
        raise SchemaError(f"{where}: covariance.matrix is not a numeric matrix") from None
    if mat.shape != (len(names), len(names)) or not np.all(np.isfinite(mat)):
        raise SchemaError(f"{where}: covariance.matrix is {mat.shape}; expected a finite "
                          f"{len(names)}x{len(names)} matrix for its names")
    scale = max(float(np.max(np.abs(mat))), 1e-300)
    if not np.allclose(mat, mat.T, rtol=1e-9, atol=1e-12 * scale) or \
            np.min(np.linalg.eigvalsh(mat)) < -1e-9 * scale:
        raise SchemaError(f"{where}: covariance.matrix must be symmetric positive "
                          "semi-definite")
    ps.covariance_names, ps.covariance = names, mat


def params_to_toml(ps: ParameterSet) -> str:
    """The TOML text of a parameter set."""
    import tomli_w

    doc: dict[str, Any] = {"schema": SCHEMA}
    doc.update(clean(ps.summary(), "text"))
    return tomli_w.dumps(doc)


def write_params(ps: ParameterSet, path: str | os.PathLike, force: bool = False) -> Path:
    """Write a parameter file atomically (refuses to overwrite unless ``force``).

    The text is parsed back before writing, so a file that could not be read is never
    written.

    Parameters
    ----------
    ps : ParameterSet
        The parameters to write.
    path : str or os.PathLike
        The destination file.
    force : bool, default False
        Overwrite an existing file; otherwise :class:`~hid.errors.OutputExistsError`.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    from hid.io.fileio import as_path

    if not isinstance(ps, ParameterSet):
        raise SchemaError(f"ps = {shown(ps)}: a {type(ps).__name__} is not a ParameterSet; "
                          "give hid.read_params(path) or a FitResult's .params")
    as_path(path, "path", "a parameter file path (str or os.PathLike)")
    text = params_to_toml(ps)
    params_from_dict(tomllib.loads(text), str(path))  # never write what we cannot read
    return write_text_atomic(path, text, force)
