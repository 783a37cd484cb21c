"""The vRTHS benchmark's result: J1-J9 and PSI per case, formatted and written."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: samples kept per stored history sample in the result file (4096 Hz -> 128 Hz)
HISTORY_DECIMATION = 32


@dataclass
class BenchmarkResult:
    """J1-J9 and PSI per case: nominal plant, then mean and worst over perturbed plants."""

    cases: list[dict[str, Any]]
    meta: dict[str, Any]
    histories: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        return all(c["nominal"]["stable"] for c in self.cases)

    def to_dict(self, histories: bool = True) -> dict[str, Any]:
        out: dict[str, Any] = {"schema": "hid.benchmark-result/1", "benchmark": "vrths",
                               **self.meta, "cases": self.cases}
        if histories:
            out["histories"] = {str(c): {k: np.asarray(v).tolist() for k, v in h.items()}
                                for c, h in self.histories.items()}
        return out

    def write(self, path: str | os.PathLike, force: bool = False) -> Path:
        import json

        from hid.io.fileio import write_text_atomic
        from hid.io.finite import clean

        text = json.dumps(clean(self.to_dict(), "null"), indent=1)
        return write_text_atomic(path, text + "\n", force)

    def table(self) -> list[list[str]]:
        """Rows: case, plant set, J1..J9, PSI, stable count."""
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


HEADER = ["case", "plants", *[f"J{i}" for i in range(1, 10)], "PSI", "stability"]


def _fmt_j(d: dict[str, Any]) -> list[str]:
    J = d.get("J", d)
    vals = [J.get(f"J{i}") for i in range(1, 10)] + [d.get("PSI")]
    return ["–" if v is None or not np.isfinite(v) else f"{v:.3g}" for v in vals]


def summary_stats(runs: list[dict[str, Any]]) -> tuple[dict[str, float], dict[str, float]]:
    ok = [r for r in runs if r["stable"]]
    mean, worst = {}, {}
    for key in [f"J{i}" for i in range(1, 10)]:
        v = np.array([r["J"][key] for r in ok], float)
        mean[key] = float(np.mean(v)) if len(v) else float("nan")
        worst[key] = float(np.max(v)) if len(v) else float("nan")
    p = np.array([r["PSI"] for r in ok], float)
    mean["PSI"] = float(np.mean(p)) if len(p) else float("nan")
    worst["PSI"] = float(np.min(p)) if len(p) else float("nan")
    return mean, worst


def decimated(hist: dict[str, np.ndarray], h: float) -> dict[str, np.ndarray]:
    q = HISTORY_DECIMATION
    out = {"dt": np.array(h * q)}
    for k in ("target", "xm"):
        out[k] = hist[k][::q]
    for k in ("floors", "ref"):
        out[k] = hist[k][::q].T
    return out
