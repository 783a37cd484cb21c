"""The vRTHS benchmark's perturbed plants as Dask tasks (:mod:`hid.engine`).

``run_benchmark(perturb=N)`` runs every case on ``N`` random plants. The plants are the
benchmark's seeded draws (:func:`hid.simulation.vrths.perturbations`, one generator over
all ``N`` in order; plant ``i``'s sensor noise is seeded ``seed + 1 + i``), so what plant
``i`` is, and what its run gives, is fixed by ``seed`` and ``i`` alone. The plants are cut
into chunks of :data:`CHUNK` (fixed by ``N`` and the chunk size only); each chunk is one
task that runs its plants of every case as one batched loop. The runs are put back in
plant order as the chunks arrive, so the same seed gives the same answer in this process,
on the embedded local cluster or on an existing scheduler with any number of workers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hid import engine

#: plants per task (each case's plants of a chunk run as one batched loop)
CHUNK = 25


@dataclass(frozen=True)
class PerturbedCases:
    """What every chunk needs (picklable; sent to each worker once)."""

    defn: dict[str, Any]
    cases: tuple[int, ...]
    ctrls: dict[int, Any]
    refs: dict[int, np.ndarray]
    ag: np.ndarray
    realism: Any
    plants: tuple[dict[str, float], ...]
    seed: int
    chunk: int
    kit: tuple   # (CaseModel, with_psi, run_cases_batch) of hid.simulation.vrths


def evaluate_chunk(ctx: PerturbedCases, chunk: engine.Chunk) -> list[list[dict[str, Any]]]:
    """Run the chunk's plants on every case (a Dask task): ``[case][plant]`` summaries."""
    CaseModel, with_psi, run_cases_batch = ctx.kit
    start = chunk.index * ctx.chunk
    plants = ctx.plants[start:start + chunk.size]
    models, owner = [], []
    for o, case in enumerate(ctx.cases):
        for pl in plants:
            models.append(CaseModel.build(ctx.defn, case, pl))
            owner.append(o)
    seeds = [ctx.seed + 1 + start + i for i in range(len(plants))] * len(ctx.cases)
    mine = [ctx.ctrls[ctx.cases[o]] for o in owner]
    runs = run_cases_batch(models, mine, ctx.ag, ctx.defn, ctx.realism, seeds,
                           [ctx.refs[ctx.cases[o]] for o in owner])
    out: list[list[dict[str, Any]]] = [[] for _ in ctx.cases]
    for m, r, o, k in zip(models, runs, owner, mine, strict=True):
        out[o].append(with_psi(r, m, k, ctx.defn, ctx.realism))
    return out


def run_perturbed(out: list[dict[str, Any]], refs: dict[int, np.ndarray],
                  ctrls: dict[int, Any], ag: np.ndarray, defn: dict[str, Any], realism: Any,
                  plants: list[dict[str, float]], seed: int, kit: tuple,
                  scheduler: str | None = None, progress: Callable[[int, int], None] | None = None,
                  chunk: int | None = None) -> str:
    """Add mean, worst and the stable count over ``perturb`` plants to each case of ``out``.

    Parameters
    ----------
    out : list of dict
        The cases' entries (``"case"`` each); ``"perturbed"`` is added to each.
    refs, ctrls : dict
        Each case's reference response and controller.
    ag : numpy.ndarray
        The ground motion at the loop rate.
    defn : dict
        The benchmark definition.
    realism : Realism
        The lab effects.
    plants : list of dict
        The perturbed plants (:func:`hid.simulation.vrths.perturbations`).
    seed : int
        The seed of their draws (plant ``i``'s noise is seeded ``seed + 1 + i``).
    kit : tuple
        ``(CaseModel, with_psi, run_cases_batch)`` of :mod:`hid.simulation.vrths` (passed
        in: it calls this module).
    scheduler : str, optional
        Where the chunks run (:mod:`hid.engine`: None auto, ``"synchronous"``,
        ``"local"`` or a Dask address).
    progress : callable, optional
        ``progress(done_plants, total_plants)`` after each chunk.
    chunk : int, optional
        Plants per task (default :data:`CHUNK`).

    Returns
    -------
    str
        Where the chunks ran.
    """
    from hid.simulation.vrths_result import summary_stats

    chunk = CHUNK if chunk is None else chunk
    cases = tuple(entry["case"] for entry in out)
    ctx = PerturbedCases(defn, cases, {c: ctrls[c] for c in cases},
                         {c: refs[c] for c in cases}, ag, realism,
                         tuple(plants), seed, chunk, kit)
    got: dict[int, list[list[dict[str, Any]]]] = {}
    where = engine.run(evaluate_chunk, ctx, engine.plan(len(plants), seed, chunk),
                       got.__setitem__, scheduler, progress)
    for o, entry in enumerate(out):
        rs = [r for i in sorted(got) for r in got[i][o]]
        mean, worst = summary_stats(rs)
        entry["perturbed"] = {"n": len(rs), "n_stable": sum(r["stable"] for r in rs),
                              "mean": mean, "worst": worst, "runs": rs}
    return where
