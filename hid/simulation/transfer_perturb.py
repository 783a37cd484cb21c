"""``simulate_transfer(..., perturb=N)``: the run repeated on N perturbed plants, as
``hid benchmark vrths --perturb`` does.

The uncertainty model is the vRTHS benchmark's (``benchmark.toml`` [uncertainty]): a3,
b1, b2 of a servo-hydraulic plant and the specimen's ke drawn normal around the FILE's
values with the benchmark's standard deviations, in the benchmark's order and seeding
(``numpy.random.default_rng(seed)``; run i's noise uses seed + 1 + i). The specimen keeps
its damping ratio (ce follows ke), and, as in the benchmark, the numerical partition
follows the drawn ke (the structure's physical spring becomes it), so the reference
structure is unchanged. Only a ``kind = "servohydraulic"`` file has these parameters.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hid.errors import Fix, SimulationError

KEYS = ("a3", "b1", "b2", "ke")


def perturbed_transfer_docs(path: str | os.PathLike, n: int, seed: int
                            ) -> list[dict[str, Any]]:
    """``n`` perturbed copies of a servo-hydraulic ``hid.transfer/1`` document."""
    from hid.io.tomldoc import load_toml
    from hid.simulation.vrths import load_definition

    doc = load_toml(path, "transfer-system file")
    if doc.get("kind") != "servohydraulic" or "specimen" not in doc:
        raise SimulationError(f"{os.fspath(path)}: perturbed plants need a kind = "
                              "\"servohydraulic\" transfer-system file with a [specimen] "
                              "(the benchmark's uncertainty is on a3, b1, b2 and ke); run "
                              "this file without ", Fix("transfer.perturb", "0", text=""))
    sd = load_definition()["uncertainty"]
    sp = doc["specimen"]
    me, ce, ke = (float(sp[k]) for k in ("me", "ce", "ke"))
    zeta = ce / (2 * np.sqrt(ke * me))
    nominal = {k: float(doc[k]) for k in KEYS[:3]} | {"ke": ke}
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        draw = {k: nominal[k] + float(sd[k]) * rng.standard_normal() for k in KEYS}
        if draw["ke"] <= 0:
            raise SimulationError(f"a perturbed ke = {draw['ke']:.4g} N/m is not positive")
        new_sp = {"me": me, "ke": draw["ke"], "ce": 2 * zeta * np.sqrt(draw["ke"] * me)}
        out.append({**doc, **{k: draw[k] for k in KEYS[:3]}, "specimen": new_sp,
                    "name": f"{doc.get('name', 'servohydraulic')} (perturbed)"})
    return out


#: perturbed plants per task (each is a whole simulate_transfer run)
CHUNK = 5


@dataclass(frozen=True)
class PerturbedPlants:
    """What every chunk needs (picklable; sent to each worker once)."""

    simulate: Any
    docs: tuple[dict[str, Any], ...]
    where: str
    controller: Any
    structure: Any
    seed: int
    run: dict[str, Any]
    chunk: int


def evaluate_chunk(ctx: PerturbedPlants, chunk) -> list[dict[str, Any]]:
    """Run the chunk's perturbed plants (a Dask task); plant ``i``'s noise is seeded
    ``seed + 1 + i`` whatever chunk or worker runs it."""
    from hid.models.transfer_system import transfer_from_dict

    start = chunk.index * ctx.chunk
    runs = []
    for i in range(start, start + chunk.size):
        doc = ctx.docs[i]
        ts = transfer_from_dict(doc, f"{ctx.where} (perturbed plant {i + 1})")
        me, ce, ke = ts.specimen
        st_i = replace(ctx.structure, physical_stiffness=ke, physical_damping=ce)
        res = ctx.simulate(ts, ctx.controller, st_i, seed=ctx.seed + 1 + i, **ctx.run)
        plant = {k: float(doc[k]) for k in KEYS[:3]} | {"ke": ke}
        runs.append({"stable": bool(res.stable), "J": res.J.to_dict(), "plant": plant})
    return runs


def run_perturbed(simulate, transfer_path, controller, structure, n: int, seed: int,
                  scheduler: str | None = None, progress=None, **run) -> dict[str, Any]:
    """The stable count, mean and worst J over ``n`` perturbed plants, and each run's J.

    ``simulate``: :func:`~hid.simulation.simulate_transfer.simulate_transfer` (passed in:
    it calls this module); ``run``: the keyword arguments of its nominal call (ground
    motion, scale, dt, duration, pad, converters, noise, force_delay). The plants run as
    Dask tasks of :data:`CHUNK` plants (:mod:`hid.engine`; ``scheduler`` None auto,
    ``"synchronous"``, ``"local"`` or a Dask address), put back in plant order as they
    arrive: the same seed, the same answer on any number of workers. ``progress``:
    ``progress(done, total)`` after each chunk.
    """
    from hid import engine
    from hid.simulation.common import load_structure

    docs = tuple(perturbed_transfer_docs(transfer_path, n, seed))
    ctx = PerturbedPlants(simulate, docs, os.fspath(transfer_path), controller,
                          load_structure(structure), seed, run, CHUNK)
    got: dict[int, list[dict[str, Any]]] = {}
    where = engine.run(evaluate_chunk, ctx, engine.plan(n, seed, CHUNK), got.__setitem__,
                       scheduler, progress)
    runs = [r for i in sorted(got) for r in got[i]]
    ok = [r for r in runs if r["stable"]]
    names = list(runs[0]["J"]) if runs else []
    mean = {k: float(np.mean([r["J"][k] for r in ok])) if ok else float("nan") for k in names}
    worst = {k: float(np.max([r["J"][k] for r in ok])) if ok else float("nan") for k in names}
    return {"n": n, "n_stable": len(ok), "seed": seed, "mean": mean, "worst": worst,
            "where": where, "runs": runs}


def check_perturbable(transfer_system, seed: int = 0, scheduler: str | None = None) -> None:
    """Refuse, before any run, a transfer system that cannot be perturbed (or an unknown
    ``scheduler``)."""
    from hid import engine

    engine.check_run(1, seed, scheduler, SimulationError)
    if not isinstance(transfer_system, str | os.PathLike) or \
            str(transfer_system).lower() == "ideal":
        raise SimulationError("perturb needs the transfer system as a hid.transfer/1 file "
                              "(kind servohydraulic), not an object or 'ideal'")
    perturbed_transfer_docs(transfer_system, 0, seed)


def attach_perturbed(simulate, out, transfer_system, ctrl, st, n: int, seed: int,
                     run: dict[str, Any], scheduler: str | None = None,
                     progress=None) -> None:
    """``out.perturbed``: the run on ``n`` perturbed plants (:func:`run_perturbed`); a
    warning starting UNSTABLE (also among ``out.late_warnings``) when any diverged."""
    out.perturbed = run_perturbed(simulate, transfer_system, ctrl, st, n, seed, scheduler,
                                  progress, **run)
    bad = n - out.perturbed["n_stable"]
    if bad:
        msg = f"UNSTABLE: {bad} of {n} perturbed plants diverged or were unstable"
        out.warnings.append(msg)
        out.late_warnings.append(msg)
