"""Benchmark: the vRTHS benchmark's run times (issue 14 targets).

* one El Centro run (41.2 s with the 5 s padding, 4096 Hz, 168 674 samples) of case 1
  with the sample controller and full lab realism (noise, 18-bit converters, one-sample
  force delay): target < 1 s. Timed: the whole ``run_case`` (loop, numerical and
  reference responses, criteria) and the per-sample loop alone; best of 3.
* all four cases, nominal plus 20 perturbed plants each (84 runs, the perturbed ones as
  one batch of the compiled engine), PSI for every plant: target < 30 s. One run.
* the same 84 runs with hid's designed tracking controller (``--controller designed``,
  one design per case from its nominal plant), beside the sample controller's and the
  published Table 3 of Silva et al. (2020) (sample controller, El Centro, nominal plant).

BLAS is pinned to one thread. The machine's load average is recorded beside the times
(the machine is shared). Writes benchmarks/results/vrths.json and vrths.md.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from hid.simulation import vrths as V  # noqa: E402
from hid.simulation.transfer_engine import run_loop  # noqa: E402

OUT = Path(__file__).resolve().parent / "results"


def bench_single() -> dict:
    defn = V.load_definition()
    ctrl = V.read_controller(V.SAMPLE_CONTROLLER)
    model = V.CaseModel.build(defn, 1)
    ag, _ = V.prepare_ground_motion(None, 0.4, model.h, 5.0)
    ref = model.reference_response(ag)
    whole, loop, cpu = [], [], []
    for _ in range(3):
        t0, c0 = time.perf_counter(), time.process_time()
        run = V.run_case(model, ctrl, ag, defn, V.Realism(), 0, ref)
        whole.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        p = V._prepare(model, ctrl, ag, defn, V.Realism(), 0)
        t0 = time.perf_counter()
        run_loop(p.setup, p.x_ag[:, 0], p.noise_x, p.noise_f)
        loop.append(time.perf_counter() - t0)
    return {"samples": len(ag), "record_s": len(ag) * model.h, "run_case_s_best": min(whole),
            "run_case_s_all": whole, "run_case_cpu_s_best": min(cpu), "loop_s_best": min(loop),
            "loop_s_all": loop, "J": run.J}


#: Silva et al. (2020) Table 3: the sample controller, El Centro, J1 (ms), J2-J9 (%)
PUBLISHED_TABLE3 = {1: [4.6, 10.4, 11.5, 36.1, 19.0, 32.3, 32.4, 14.8, 14.8],
                    2: [4.6, 9.8, 11.1, 33.1, 17.1, 30.5, 30.5, 15.3, 15.2],
                    3: [4.6, 9.1, 10.2, 49.9, 36.7, 49.8, 49.8, 35.5, 35.6],
                    4: [4.6, 10.5, 11.3, 72.6, 35.2, 68.5, 68.7, 33.4, 33.3]}


def bench_all(controller: str | None = None) -> dict:
    t0, c0 = time.perf_counter(), time.process_time()
    res = V.run_benchmark([1, 2, 3, 4], perturb=20, seed=1, controller=controller)
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"runs": 4 * 21, "seconds": dt, "cpu_seconds": cpu,
            "stable": {c["case"]: f"{c['perturbed']['n_stable']}/{c['perturbed']['n']}"
                       for c in res.cases}, "table": res.table(),
            "nominal_J": {c["case"]: c["nominal"]["J"] for c in res.cases},
            "design": {c["case"]: c.get("design") for c in res.cases}}


def _bar(sample: dict, ours: dict) -> list[str]:
    """The issue's bar per case: J1 < 1 ms, J2 at most half the sample's, all stable."""
    out = []
    for c in (1, 2, 3, 4):
        s, o = sample["nominal_J"][c], ours["nominal_J"][c]
        ok = o["J1"] < 1.0 and o["J2"] <= 0.5 * s["J2"] and ours["stable"][c] == "20/20"
        out.append(f"| {c} | {o['J1']:.3g} | {o['J2']:.3g} | {0.5 * s['J2']:.3g} | "
                   f"{ours['stable'][c]} | {'met' if ok else 'NOT met'} |")
    return out


def _margins(ours: dict) -> list[str]:
    out = []
    for c in (1, 2, 3, 4):
        d = ours["design"][c]
        n, w = d["nominal"], d["worst"]
        out.append(f"| {c} | {n['gain_margin_db']:.3g} / {w['gain_margin_db']:.3g} | "
                   f"{n['phase_margin_deg']:.3g} / {w['phase_margin_deg']:.3g} | "
                   f"{n['delay_margin_ms']:.3g} / {w['delay_margin_ms']:.3g} | "
                   f"{d['n_stable']}/{d['n_plants']} |")
    return out


def main() -> None:
    load0 = os.getloadavg()[0]
    single = bench_single()
    allc = bench_all()
    ours = bench_all("designed")
    load1 = os.getloadavg()[0]
    out = {"single_run": single, "all_cases_20_perturbed": allc,
           "designed_all_cases_20_perturbed": ours, "published_table3": PUBLISHED_TABLE3,
           "load_average_before_after": [load0, load1], "cores": os.cpu_count(),
           "python": sys.version.split()[0], "machine": platform.machine()}
    OUT.mkdir(exist_ok=True)
    (OUT / "vrths.json").write_text(json.dumps(out, indent=1) + "\n")
    rows = "\n".join("| " + " | ".join(r) + " |" for r in allc["table"])
    ours_rows = "\n".join("| " + " | ".join(r) + " |" for r in ours["table"])
    pub_rows = "\n".join(f"| {c} | " + " | ".join(f"{v:g}" for v in js) + " |"
                         for c, js in PUBLISHED_TABLE3.items())
    head = ("| case | plants | J1 | J2 | J3 | J4 | J5 | J6 | J7 | J8 | J9 | PSI | "
            "loop margin (ms) | stability |\n| --- " * 1 + "| --- " * 13 + "|")
    md = f"""# bench_vrths

vRTHS benchmark, sample controller, El Centro 1940 N-S x 0.4 padded 5 s each end, 4096 Hz,
full lab realism (sensor noise, 18-bit A/D and D/A over +-3.8 V, one-sample force delay).

| what | wall time (s) | CPU time (s) | target (s) |
| --- | --- | --- | --- |
| one run of case 1 (`run_case`, {single['samples']} samples) | \
{single['run_case_s_best']:.3f} | {single['run_case_cpu_s_best']:.3f} | 1 |
| its per-sample loop alone | {single['loop_s_best']:.3f} | | |
| four cases x (nominal + 20 perturbed plants), with PSI | {allc['seconds']:.2f} | \
{allc['cpu_seconds']:.2f} | 30 |

CPU time is the process's own (it excludes the time other jobs held the cores); the
targets are wall times on an otherwise idle core, which CPU time approximates.

Load average before/after: {load0:.2f} / {load1:.2f} on {os.cpu_count()} cores shared with
other jobs; BLAS pinned to one thread.

Published (Silva et al. 2020, Table 3: sample controller, El Centro, nominal plant):

| case | J1 | J2 | J3 | J4 | J5 | J6 | J7 | J8 | J9 |
| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |
{pub_rows}

hid, the sample controller:
`hid benchmark vrths --case 1 --case 2 --case 3 --case 4 --perturb 20 --seed 1`
({allc['seconds']:.1f} s):

{head}
{rows}

hid, its designed tracking controller (one per case, from the case's nominal plant
model; filtered model-inverse feedforward with delay compensation + PI, 4096 Hz):
`hid benchmark vrths --case 1 --case 2 --case 3 --case 4 --perturb 20 --seed 1
--controller designed` ({ours['seconds']:.1f} s):

{head}
{ours_rows}

The issue's bar (nominal plant with noise and converters: J1 < 1 ms, J2 at most half the
sample controller's, all 20 perturbed plants stable):

| case | J1 (ms) | J2 (%) | half the sample's J2 (%) | perturbed stable | bar |
| --- | --- | --- | --- | --- | --- |
{chr(10).join(_bar(allc, ours))}

Margins of the designed feedback loop, nominal / worst over the 20 perturbed plants:

| case | gain margin (dB) | phase margin (deg) | delay margin (ms) | stable |
| --- | --- | --- | --- | --- |
{chr(10).join(_margins(ours))}

PSI = log10(tau_cr / 1 ms) of the partition alone (Silva et al. 2020 eq 8); the loop
margin is the extra delay on fe that makes the controlled loop marginal. J4-J9 of case 3
include the force A/D saturating at +-3.8 V (the specimen force exceeds 4165 N): the
published 49.9 % matches hid's case 3 without converters (PROVENANCE.md).
"""
    (OUT / "vrths.md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
