"""The vRTHS benchmark's result: J1-J9, PSI and the loop delay margin per case."""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from hid.display import Display

#: samples kept per stored history sample in the result file (4096 Hz -> 128 Hz)
HISTORY_DECIMATION = 32


@dataclass
class BenchmarkResult(Display):
    """J1-J9, PSI (the partition's) and the controlled loop's delay margin (ms) per case:
    nominal plant, then mean and worst over perturbed plants."""

    cases: list[dict[str, Any]]
    meta: dict[str, Any]
    histories: dict[int, CaseHistories] = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        return all(c["nominal"]["stable"] for c in self.cases)

    def to_dict(self, histories: bool = True) -> dict[str, Any]:
        """JSON-safe (:func:`hid.jsonsafe.jsonable`): the cases, the run's facts and, with
        ``histories``, the decimated histories."""
        from hid.jsonsafe import jsonable

        out: dict[str, Any] = {"schema": "hid.benchmark-result/1", "benchmark": "vrths",
                               **self.meta, "cases": self.cases}
        if histories:
            out["histories"] = {str(c): {k: np.asarray(v).tolist() for k, v in h.items()}
                                for c, h in self.histories.items()}
        return jsonable(out)

    def write(self, path: str | os.PathLike, force: bool = False) -> Path:
        import json

        from hid.data.finite import clean
        from hid.io.fileio import write_text_atomic

        text = json.dumps(clean(self.to_dict(), "null"), indent=1)
        return write_text_atomic(path, text + "\n", force)

    def table(self) -> list[list[str]]:
        """Rows: case, plant set, J1..J9, PSI, loop delay margin (ms), stable count."""
        rows = []
        for c in self.cases:
            nom = c["nominal"]
            rows.append([str(c["case"]), "nominal", *_fmt_j(nom),
                         "stable" if nom["stable"] else "UNSTABLE"])
            pert = c.get("perturbed")
            if pert and pert["n"]:
                tag = f"{pert['n_stable']}/{pert['n']} stable"
                rows.append([str(c["case"]), "mean", *_fmt_j(pert["mean"]), tag])
                rows.append([str(c["case"]), "worst", *_fmt_j(pert["worst"]),
                             "" if pert["n_stable"] == pert["n"] else
                             f"UNSTABLE {pert['n'] - pert['n_stable']}"])
        return rows


HEADER = ["case", "plants", *[f"J{i}" for i in range(1, 10)], "PSI", "loop_margin_ms",
          "stability"]
#: the line under the table that says what its columns are
LEGEND = ("J1 in ms, J2-J9 in %; PSI = log10(tau_cr / 1 ms) of the partition alone "
          "(Silva et al. 2020 eq 8; > 0.7 slightly, 0-0.7 moderately, < 0 extremely "
          "sensitive); loop_margin_ms: the extra delay on fe that makes the controlled loop "
          "marginal")
#: the per-run keys summarised as mean and worst (worst: the smallest)
MARGINS = ("PSI", "loop_delay_margin_ms")


def _fmt_j(d: dict[str, Any]) -> list[str]:
    J = d.get("J", d)
    vals = [J.get(f"J{i}") for i in range(1, 10)] + [d.get(k) for k in MARGINS]
    return ["–" if v is None or not np.isfinite(v) else f"{v:.3g}" for v in vals]


def summary_stats(runs: list[dict[str, Any]]) -> tuple[dict[str, float], dict[str, float]]:
    ok = [r for r in runs if r["stable"]]
    mean, worst = {}, {}
    for key in [f"J{i}" for i in range(1, 10)]:
        v = np.array([r["J"][key] for r in ok], float)
        mean[key] = float(np.mean(v)) if len(v) else float("nan")
        worst[key] = float(np.max(v)) if len(v) else float("nan")
    for key in MARGINS:
        p = np.array([r[key] for r in ok], float)
        mean[key] = float(np.mean(p)) if len(p) else float("nan")
        worst[key] = float(np.min(p)) if len(p) else float("nan")
    return mean, worst


@dataclass(frozen=True, eq=False)
class CaseHistories(Mapping):
    """The nominal run of one case, decimated for the result file (SI).

    Also a read-only Mapping by name (``h["xm"]``), in the file's order.

    Parameters
    ----------
    dt : numpy.ndarray
        Sample interval of the stored histories, s (a 0-d array).
    target : numpy.ndarray
        Target displacement (numerical first floor), m.
    xm : numpy.ndarray
        Measured specimen displacement, m.
    floors : numpy.ndarray
        Floor displacements of the hybrid run, m (floors x samples).
    ref : numpy.ndarray
        Floor displacements of the reference structure, m (floors x samples).
    """

    dt: np.ndarray
    target: np.ndarray
    xm: np.ndarray
    floors: np.ndarray
    ref: np.ndarray

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in _CASE_FIELDS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(_CASE_FIELDS)

    def __len__(self) -> int:
        return len(_CASE_FIELDS)


_CASE_FIELDS = tuple(f.name for f in fields(CaseHistories))


def decimated(hist: dict[str, np.ndarray], h: float) -> CaseHistories:
    q = HISTORY_DECIMATION
    return CaseHistories(np.array(h * q), hist["target"][::q], hist["xm"][::q],
                         hist["floors"][::q].T, hist["ref"][::q].T)
