"""The gains a simulation takes from a design file (``hid.design/1``, :mod:`hid.design`).

The file is read with :func:`hid.design.designfile.read_design`, and
:func:`~hid.design.designfile.check_params_match` makes a design made for another
parameter file an error. Used keys of ``[controller]``: ``scheme``, ``kp`` (coil V/m),
``k_i`` (I-modification stiffness, N/m), ``k_ff`` (ff_r/ff_x stiffness, N/m), ``dt``;
from ``[options]`` the specimen ``stiffness`` (and ``stiffness_range``) it was designed for;
and from ``[hybrid]`` the stable I-modification interval ``k_i_min``..``k_i_max``.
"""

from __future__ import annotations

import os
from typing import Any

from hid.design.designfile import check_params_match, read_design


def read_design_gains(path: str | os.PathLike, params_path: str | os.PathLike | None,
                      warnings: list[str]) -> dict[str, Any]:
    """{scheme, kp, k_i, k_ff?, dt?, stiffness?, stiffness_range?} of the design.

    Checks the design was made for ``params_path``.
    """
    d = read_design(path)
    if params_path is not None:
        check_params_match(d, params_path, str(path))
    else:
        warnings.append(f"{path}: parameters given in memory, so the design's parameter-file "
                        "hash was not checked")
    ctl = d.controller
    out: dict[str, Any] = {"scheme": ctl["scheme"], "kp": float(ctl["kp"]),
                           "k_i": float(ctl.get("k_i", 0.0))}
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
