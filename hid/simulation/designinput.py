"""The gains a simulation takes from a design: a ``hid.design/1`` file or, in memory, a
:class:`hid.design.design.DesignResult`.

The file is read with :func:`hid.io.designfile.read_design`, and
:func:`~hid.io.designfile.check_params_match` makes a design made for another
parameter file an error. Used keys of ``[controller]``: ``scheme``, ``kp`` (coil V/m),
``k_i`` (I-modification stiffness, N/m), ``k_ff`` (ff_r/ff_x stiffness, N/m), ``dt``,
``unstable`` and ``unstable_reason`` (the design's UNSTABLE flag); from ``[options]`` the
specimen ``stiffness`` (and ``stiffness_range``) it was designed for; and from
``[hybrid]`` the stable I-modification interval ``k_i_min``..``k_i_max``. A
DesignResult gives the same dict through the same document
(:func:`~hid.io.designfile.design_to_dict`), so both paths agree.
"""

from __future__ import annotations

import os
from typing import Any

from hid.io.designfile import DesignFile, check_params_match, design_from_dict, read_design


def read_design_gains(path: str | os.PathLike, params_path: str | os.PathLike | None,
                      warnings: list[str]) -> dict[str, Any]:
    """{scheme, kp, k_i, k_ff?, dt?, stiffness?, stiffness_range?, unstable, ...} of the
    design file. Checks the design was made for ``params_path``."""
    d = read_design(path)
    if params_path is not None:
        check_params_match(d, params_path, str(path))
    else:
        warnings.append(f"{path}: parameters given in memory, so the design's parameter-file "
                        "hash was not checked")
    return gains_of(d, str(path))


def result_gains(result, params_sha256: str | None, warnings: list[str]) -> dict[str, Any]:
    """The same dict from a DesignResult in memory (its parameter-file hash checked when
    both sides come from files)."""
    from hid.errors import SchemaError
    from hid.io.designfile import design_to_dict

    want = result.inputs.params_sha256
    if want is not None and params_sha256 is not None and want != params_sha256:
        raise SchemaError(f"the design was made for parameter file "
                          f"{result.inputs.params!r}, not this one; redo the design "
                          "with these parameters")
    if want is None or params_sha256 is None:
        warnings.append("design given in memory: its parameter set was not checked against "
                        "this one")
    return gains_of(design_from_dict(design_to_dict(result)), "the design")


def gains_of(d: DesignFile, where: str) -> dict[str, Any]:
    ctl = d.controller
    out: dict[str, Any] = {"scheme": ctl["scheme"], "kp": float(ctl["kp"]),
                           "k_i": float(ctl.get("k_i", 0.0)),
                           "unstable": bool(ctl.get("unstable", False)),
                           "unstable_reason": str(ctl.get("unstable_reason", "")),
                           "where": where}
    for key in ("k_ff", "dt"):
        if key in ctl:
            out[key] = float(ctl[key])
    opts = d.options or {}
    if "stiffness" in opts:
        out["stiffness"] = float(opts["stiffness"])
    if opts.get("stiffness_range") is not None:
        out["stiffness_range"] = tuple(float(v) for v in opts["stiffness_range"])
    hyb = d.hybrid or {}
    if "k_i_min" in hyb and "k_i_max" in hyb and hyb.get("scheme", out["scheme"]) == out["scheme"]:
        out["k_i_bounds"] = (float(hyb["k_i_min"]), float(hyb["k_i_max"]))
    return out
