"""Read and write ``hid.specimen/1`` files: a specimen identified from its force-
displacement record (:mod:`hid.identification.specimen_fit`), for ``hid simulate`` (a
test plan's ``specimen.kind = FILE``, ``--set specimen.kind=FILE``).

Shape (SI)::

    schema = "hid.specimen/1"
    model = "polynomial"            # F = k1 x + k2 x|x| + k3 x^3   (or "bouc_wen")
    residual_rms_N = 0.05
    n_samples = 2001
    [values]                        # polynomial: k1, k2, k3 (N/m, N/m^2, N/m^3)
    k1 = 1173.0                     # bouc_wen: k, alpha, beta, gamma, n
    [stderr]                        # the standard errors, same keys
    k1 = 1.2
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from hid.data.finite import clean
from hid.errors import SchemaError
from hid.io.fileio import write_text_atomic
from hid.io.tomldoc import check_keys, check_schema, load_toml
from hid.models.identified_specimens import BoucWen, PolynomialSpring

SCHEMA = "hid.specimen/1"
#: the parameters of each model
MODEL_KEYS = {"polynomial": ("k1", "k2", "k3"),
              "bouc_wen": ("k", "alpha", "beta", "gamma", "n")}


def write_specimen(fit, path: str | os.PathLike, force: bool = False) -> Path:
    """Write a :class:`~hid.identification.specimen_fit.SpecimenFit` (atomic; refuses to
    overwrite without ``force``)."""
    doc: dict[str, Any] = {"schema": SCHEMA, "model": fit.model,
                           "residual_rms_N": fit.residual_rms, "n_samples": fit.n_samples,
                           "values": dict(fit.values), "stderr": dict(fit.stderr)}
    return write_text_atomic(path, tomli_w.dumps(clean(doc)), force)


def read_specimen(path: str | os.PathLike):
    """The specimen of a ``hid.specimen/1`` file (PolynomialSpring or BoucWen)."""
    doc = load_toml(path, "specimen file")
    where = str(path)
    check_schema(doc, SCHEMA, where)
    check_keys(doc, ("schema", "model", "residual_rms_N", "n_samples", "values", "stderr"),
               where)
    model = doc.get("model")
    if not isinstance(model, str) or model not in MODEL_KEYS:
        raise SchemaError(f"{where}: model = {model!r}; use one of {', '.join(MODEL_KEYS)}")
    vals = doc.get("values", {})
    if not isinstance(vals, dict):
        raise SchemaError(f"{where}: values must be a table of numbers ([values], for "
                          "example k1 = 4028.0)")
    need = MODEL_KEYS[model]
    missing = [k for k in need if k not in vals and (model == "bouc_wen" or k == "k1")]
    if missing:
        raise SchemaError(f"{where}: [values] lacks {', '.join(missing)}")
    try:
        nums = {k: float(vals.get(k, 0.0)) for k in need}
    except (TypeError, ValueError):
        raise SchemaError(f"{where}: [values] must hold numbers ({', '.join(need)})") from None
    bad = [k for k, v in nums.items() if not np.isfinite(v) or abs(v) > 1e15]
    if bad:
        raise SchemaError(f"{where}: [values] {', '.join(bad)} must be finite numbers of a "
                          "physical size (|value| <= 1e15)")
    return PolynomialSpring(**nums) if model == "polynomial" else BoucWen(**nums)


def is_specimen_file(value: object) -> bool:
    """Is ``value`` a path naming a ``.toml`` specimen file (not a specimen name)?"""
    return isinstance(value, str | os.PathLike) and str(value).lower().endswith(".toml")


__all__ = ["SCHEMA", "write_specimen", "read_specimen", "is_specimen_file"]
